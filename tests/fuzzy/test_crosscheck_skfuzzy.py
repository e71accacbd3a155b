"""Cross-check against scikit-fuzzy (optional `bench` extra): random Mamdani min/max/centroid systems.

scikit-fuzzy integrates the aggregate piecewise linearly on its universe, adding the points where a clipped
term crosses its level but not every crossing between two terms; on a 20,001-point universe its error is
O(h²) ≈ 1e-8 relative to the range, well inside the 1e-6 this test asks.
"""

import numpy as np
import pytest

skfuzzy = pytest.importorskip(
    "skfuzzy", reason="scikit-fuzzy not installed (pip install -e '.[bench]'; it needs networkx and packaging)"
)
from skfuzzy import control as ctrl  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")  # inside scikit-fuzzy 0.5.0

from stablefuzzy.fuzzy import FuzzySystem, LinguisticVariable, Rule, Term, TriMF  # noqa: E402


def _random_system(rng):
    def var(name, n):
        peaks = np.sort(rng.uniform(-1, 1, n))
        terms = tuple(
            Term(f"{name}{k}", TriMF((p - rng.uniform(0.1, 0.8), p, p + rng.uniform(0.1, 0.8))))
            for k, p in enumerate(peaks)
        )
        return LinguisticVariable(name, (-1.0, 1.0), terms)

    a, b, y = var("a", 3), var("b", 4), var("y", 5)
    rules = tuple(
        Rule(antecedent=(int(rng.integers(3)), int(rng.integers(4))), consequent=(int(rng.integers(5)),))
        for _ in range(8)
    )
    return FuzzySystem((a, b), (y,), rules, no_fire="midpoint")


def _to_skfuzzy(system, n_points):
    universe = np.linspace(-1, 1, n_points)
    ants = [ctrl.Antecedent(universe, v.name) for v in system.inputs]
    out = ctrl.Consequent(universe, system.outputs[0].name, defuzzify_method="centroid")
    for sk, v in zip([*ants, out], [*system.inputs, system.outputs[0]], strict=True):
        for t in v.terms:
            sk[t.name] = skfuzzy.trimf(universe, list(t.mf.params))
    rules = []
    for r in system.rules:
        i, j = r.antecedent
        rules.append(
            ctrl.Rule(
                ants[0][system.inputs[0].terms[i].name] & ants[1][system.inputs[1].terms[j].name],
                out[system.outputs[0].terms[r.consequent[0]].name],
            )
        )
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


@pytest.mark.parametrize("seed", range(5))
def test_random_mamdani_agrees_with_skfuzzy(seed):
    rng = np.random.default_rng(100 + seed)
    system = _random_system(rng)
    sim = _to_skfuzzy(system, 20_001)
    x = rng.uniform(-1, 1, (15, 2))
    ours = system.evaluate(x)[:, 0]
    w = system.firing_strengths(x)
    checked = 0
    for k in range(x.shape[0]):
        if not (w[k] > 0).any():
            continue  # nothing fired: scikit-fuzzy raises, we apply the policy
        sim.input[system.inputs[0].name] = x[k, 0]
        sim.input[system.inputs[1].name] = x[k, 1]
        sim.compute()
        assert abs(sim.output["y"] - ours[k]) <= 1e-6
        checked += 1
    assert checked >= 5
