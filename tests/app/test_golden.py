"""Golden numbers: what ``stablefuzzy run`` measures, split into what the simulator fixes and what an optimiser does.

``tests/data/golden_run_e39a022.json`` was written by ``stablefuzzy run`` (default configuration) at commit
e39a022, before issue 9's redesign; its ``changes`` list every deliberate change since. Two different facts are
pinned, each at the tolerance its computation allows across the releases ``pyproject.toml`` admits (issue 18):

- **The simulator.** The golden file stores the synthesised fuzzy laws (``laws``: centres and scales); those exact
  laws are simulated with every other controller of the suite on the nominal and the perturbed plant, and every
  metric must come out at :data:`SIM_RTOL`. The loop is the same operations in the same order under every
  release; what a release may change is the last bits of the transcendental functions (numpy's and numba's
  ``sin``, ``exp``, ``tanh``: a few ulp, ≈ 1e-15 relative per call). :func:`test_the_tolerance_covers_a_thousand_
  times_the_rounding` measures how the closed loop propagates a perturbation: a relative change of 1e-12 of every
  law's output scale (a thousand times the rounding) moves no metric by more than :data:`SIM_RTOL`.
- **The synthesis.** The fuzzy laws come from a Nelder–Mead search that stops when its simplex is
  ``xatol = 1e-4`` wide in the log-increments θ; another scipy may stop elsewhere in that simplex. The centres
  are c_k = Σ_{j≤k} w_j / Σ w_j with w_j = exp(θ_j − max θ) + floor, so |∂c_k/∂θ_j| ≤ (w_j − floor)/Σ w and
  Σ_j |∂c_k/∂θ_j| < 1: a θ-step of xatol moves no centre by more than xatol (:data:`CENTRE_ATOL`). The output scale
  G ∝ 1/min ρ(c) follows ρ, a ratio of centroids of those centres, whose relative change is at most
  |Δc| / c₁ ≈ 2·xatol (c₁ ≈ 0.51, the smallest centre) before the proof loop's exact lift: :data:`SCALE_RTOL`
  is 5 times that. The certified lower bound is set by the proof loop itself, (1 + margin)(1 + 1e-9) − 1
  (``synthesis._LIFT``), whatever the end point: it is compared to that closed form.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from stablefuzzy.app.config import Config, law_section
from stablefuzzy.app.experiments.paper import comparison_plants, run_rows
from stablefuzzy.app.experiments.population import simulate_sets
from stablefuzzy.suite import CONTROLLER_NAMES, ControllerSuite, design_controllers

GOLDEN = json.loads((Path(__file__).resolve().parents[1] / "data" / "golden_run_e39a022.json").read_text())
# The full default run against these numbers (slow tier): tests/app/experiments/test_paper.py, which holds the
# session's one paper run (pytest-xdist --dist loadfile keeps a module on one worker).
FUZZY = ("fsmc", "fpd", "fpid")
#: See the module docstring: rounding (≈ 1e-15) times the loop's measured amplification, with a factor 1000 spare.
SIM_RTOL = 1e-9
SIM_ATOL = 1e-12  # metrics that are 0 exactly (overshoot, saturated fraction) stay within rounding of 0
CENTRE_ATOL = 1e-4  # = Nelder–Mead's xatol on θ (module docstring)
SCALE_RTOL = 1e-3  # 5 × 2·xatol (module docstring)
LIFT = 1.0 + 1e-9  # synthesis._LIFT, restated: the test derives the proven bound, it does not read it


def pinned_config(scale: float = 1.0) -> Config:
    """The default configuration with the golden laws given under [controllers] (output scales × ``scale``)."""
    laws = {n: {**{k: GOLDEN["laws"][n][k] for k in ("output_centres", "input_scale")},
                "output_scale": GOLDEN["laws"][n]["output_scale"] * scale} for n in FUZZY}
    return Config.model_validate({"controllers": laws})


def pinned_runs(config: Config) -> dict:
    """``metrics.json``'s ``runs`` of every controller on the comparison plants, with the configured laws."""
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                               laws=config.fixed_laws())
    measured, _ = simulate_sets(config, suite, {"runs": comparison_plants(config)}, controllers=CONTROLLER_NAMES,
                                keep="runs")
    return run_rows(measured["runs"])


def _same(golden: float | None, value: float | None, rtol: float = SIM_RTOL) -> bool:
    if golden is None:  # metrics.json writes a non-finite number (never settled: inf) as null
        return value is None or not math.isfinite(value)
    return value is not None and math.isclose(golden, value, rel_tol=rtol, abs_tol=SIM_ATOL)


def golden_diffs(runs: dict, rtol: float = SIM_RTOL, names: tuple[str, ...] = CONTROLLER_NAMES) -> list[tuple]:
    """(plant, controller, metric, golden, value) of every metric of ``runs`` off the golden numbers."""
    return [(plant, name, key, value, runs[plant][name][key])
            for plant, rows in GOLDEN["runs"].items() for name, row in rows.items() if name in names
            for key, value in row.items() if not _same(value, runs[plant][name][key], rtol)]


def assert_laws_near_golden(syntheses) -> None:
    """Each synthesised fuzzy law within the synthesis's stopping rule of the golden law (module docstring)."""
    for name in FUZZY:
        law, golden = law_section(syntheses[name].law), GOLDEN["laws"][name]
        assert np.max(np.abs(np.subtract(law["output_centres"], golden["output_centres"]))) <= CENTRE_ATOL, name
        assert law["input_scale"] == golden["input_scale"], name  # Φ / first input peak: no optimiser involved
        assert math.isclose(law["output_scale"], golden["output_scale"], rel_tol=SCALE_RTOL), name


@pytest.fixture(scope="module")
def runs() -> dict:
    return pinned_runs(pinned_config())


def test_the_pinned_laws_give_the_golden_metrics(runs: dict) -> None:
    assert golden_diffs(runs) == []


@pytest.mark.slow  # end to end (make test measured 6:08 on a slow day, over its 5-min goal)
def test_the_tolerance_covers_a_thousand_times_the_rounding(runs: dict) -> None:
    """Output scales × (1 + 1e-12): every metric moves, by less than SIM_RTOL (the loop's amplification)."""
    nudged = pinned_runs(pinned_config(1.0 + 1e-12))
    moved = [abs(nudged[p][n][k] - v) / max(abs(v), SIM_ATOL) for p, rows in runs.items() for n, row in rows.items()
             if n in FUZZY for k, v in row.items() if isinstance(v, float) and math.isfinite(v) and v != 0.0]
    assert max(moved) > 0.0  # the perturbation is seen: the check is not vacuous
    assert max(moved) < SIM_RTOL


def test_the_synthesis_ends_within_its_stopping_rule_of_the_golden_laws(suite: ControllerSuite) -> None:
    assert_laws_near_golden(suite.syntheses)


def test_the_certificates_prove_the_margin_the_proof_loop_aims_at(suite: ControllerSuite) -> None:
    margin = suite.spec.margin
    for name, golden in GOLDEN["certificates"].items():
        cert = suite.certificates[name]
        assert (cert.verdict, cert.condition) == (golden["verdict"], golden["condition"]), name
        assert math.isclose(cert.certified_lower_bound, (1 + margin) * LIFT - 1, rel_tol=1e-12), name


def test_the_smc_gains_are_the_golden_ones(suite: ControllerSuite) -> None:
    """K₁ is a closed form of the bounds (no optimiser): rounding only."""
    for name, golden in GOLDEN["smc_gains"].items():
        assert math.isclose(suite.gains[name].k1, golden["k1"], rel_tol=1e-12), name
