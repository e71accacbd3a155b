"""gbellmf with b < ½: a cusp at its centre, integrated exactly (``_shapes.cusps``).

Near its centre a bell is 1 − |u|^(2b) + …, whose slope is unbounded for b < ½: adaptive Gauss–Kronrod errs by
∝ L^(1 + 2b) on the interval [c, c + L] touching it, so the interval gets a fixed share of the error budget.
The reference is independent of the engine: on each side of c the substitution y = c ± L·s^m with m = 1/(2b)
(an integer: b = ½, ¼, ⅙, ⅛, 1/10, 1/20) maps |y − c|^(2b) to a multiple of s, so the bell becomes
1/(1 + K·s) — analytic — and the Jacobian m·L·s^(m−1) a polynomial; scipy's quad then converges to rounding.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from stablefuzzy.fuzzy import FuzzySystem, GaussMF, GbellMF, LinguisticVariable, Rule, Term, TrapMF

from ._reference import Aggregate, firing
from .test_exact_hard import HI as HI_H
from .test_exact_hard import LO as LO_H
from .test_exact_hard import assert_matches_reference, random_system

LO, HI = -2.0, 3.0
ALL = LinguisticVariable("x", (0.0, 1.0), (Term("all", TrapMF((-1.0, -0.5, 1.5, 2.0))),))  # degree 1 on [0, 1]
A, C = 0.7, 0.4  # the bell's width and centre
H_BELL, H_GAUSS = 0.8, 0.5  # rule weights: the implied levels
S, CG = 0.5, 1.8  # the Gaussian beside it


def _aggregate(y: float, b: float, aggregation: str) -> float:
    v1 = H_BELL / (1.0 + abs((y - C) / A) ** (2.0 * b))
    v2 = H_GAUSS * np.exp(-0.5 * ((y - CG) / S) ** 2)
    return v1 + v2 if aggregation == "sum" else v1 + v2 - v1 * v2


def _reference(b: float, aggregation: str) -> tuple[float, float]:
    """∫μ and ∫yμ over [LO, HI], each side of the cusp by the substitution of the module docstring."""
    m = round(1.0 / (2.0 * b))
    area = moment = 0.0
    for end in (LO, HI):
        length = abs(end - C)
        sign = 1.0 if end > C else -1.0

        def f(s, power, sign=sign, length=length):
            y = C + sign * length * s**m
            return y**power * _aggregate(y, b, aggregation) * m * length * s ** (m - 1)

        kw = dict(epsabs=1e-16, epsrel=1e-13, limit=200)
        area += quad(f, 0.0, 1.0, args=(0,), **kw)[0]
        moment += quad(f, 0.0, 1.0, args=(1,), **kw)[0]
    return area, moment


@pytest.mark.parametrize("b", [0.5, 0.25, 1 / 6, 0.125, 0.1, 0.05])
@pytest.mark.parametrize("aggregation", ["sum", "probor"])
def test_centroid_of_a_bell_with_a_cusp(b, aggregation):
    out = LinguisticVariable("y", (LO, HI), (Term("bell", GbellMF((A, b, C))), Term("g", GaussMF((S, CG)))))
    rules = (Rule((0,), (0,), weight=H_BELL), Rule((0,), (1,), weight=H_GAUSS))
    system = FuzzySystem((ALL,), (out,), rules, implication="prod", aggregation=aggregation)
    area, moment = _reference(b, aggregation)
    # ≤ 1e-12 of the range, the engine's acceptance (the reference is good to ≈ 1e-15 of it).
    assert abs(system.evaluate([0.5])[0] - moment / area) <= 1e-12 * (HI - LO)
    # The bisector too: the smallest y with ∫_LO^y μ = ½∫μ (the same substitution, on the side holding it).
    bis = FuzzySystem((ALL,), (out,), rules, implication="prod", aggregation=aggregation, defuzzification="bisector")
    y = bis.evaluate([0.5])[0]
    lo_side = _reference_partial(b, aggregation, y)
    assert abs(lo_side - 0.5 * area) <= 1e-12 * area


def _reference_partial(b: float, aggregation: str, y: float) -> float:
    """∫_LO^y μ by the substitution (y may lie on either side of the cusp)."""
    m = round(1.0 / (2.0 * b))

    def side(end: float, stop: float) -> float:  # ∫ from C towards end, up to |stop − C| (a fraction of the side)
        length = abs(end - C)
        sign = 1.0 if end > C else -1.0
        top = (abs(stop - C) / length) ** (1.0 / m)
        return quad(lambda s: _aggregate(C + sign * length * s**m, b, aggregation) * m * length * s ** (m - 1),
                    0.0, top, epsabs=1e-16, epsrel=1e-13, limit=200)[0]

    left = side(LO, LO)
    return left - side(LO, y) if y <= C else left + side(HI, y)


def cusp_system(seed: int, aggregation: str | None = None) -> tuple[FuzzySystem, np.ndarray]:
    """A random system (as test_exact_hard.random_system) whose output holds one or two bells with b < ½."""
    rng = np.random.default_rng(seed)
    system, x = random_system(seed)
    out = system.outputs[0]
    terms = list(out.terms)
    for k in rng.choice(len(terms), size=min(len(terms), int(rng.integers(1, 3))), replace=False):
        s = (HI_H - LO_H) * float(rng.choice([rng.uniform(2e-3, 2e-2), rng.uniform(0.05, 0.3), rng.uniform(0.5, 3.0)]))
        terms[k] = Term(terms[k].name, GbellMF((s, float(rng.uniform(0.03, 0.49)), float(rng.uniform(LO_H, HI_H)))))
    out = LinguisticVariable(out.name, out.range, tuple(terms))
    aggregation = aggregation or system.aggregation
    return dataclasses.replace(system, outputs=(out,), aggregation=aggregation), x


@settings(max_examples=25)
@given(st.integers(0, 2**63 - 1), st.sampled_from(["sum", "probor"]))
def test_random_systems_with_cusps_against_the_independent_reference(seed, aggregation):
    # Every operator × defuzzifier (centroid, area-weighted, bisector) with bells of b ∈ [0.03, 0.49], narrow to
    # wide, against the independent reference of test_exact_hard (its cells refine until Boole on h and 2h agree
    # relative to the row's area: they do at a cusp too, the error shrinking as h^(1 + 2b)): 1e-12 of the range.
    # sum and probor: with max, a narrow bell's cusp on top defeats that reference (2e-7 off where scipy's quad
    # and the engine agree to 1e-16: the test below).
    assert_matches_reference(*cusp_system(seed, aggregation))


#: Random max systems (seeds of cusp_system) where test_exact_hard's reference is off by 2e-9 to 2e-7 of the range
#: at a narrow bell's cusp (b ≈ 0.08 to 0.2, a ≈ 0.01 to 0.05), and scipy's quad too without graded cuts; the
#: third needs the cuts ⅛ decade apart (½ decade: quad 2e-11 of the range off; the other reference agrees there).
MAX_SEEDS = (7058161316207414730, 8337160827889892534, 4061068266374749122)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")  # quad's rounding notes at 1e-13
@pytest.mark.parametrize(
    ("seed", "n_rows"),
    [(MAX_SEEDS[0], 2)] + [pytest.param(seed, 8, marks=pytest.mark.slow) for seed in MAX_SEEDS],  # ≈ 10 s a row
)
def test_max_aggregation_at_cusps_against_quad(seed, n_rows):
    # The reference: scipy's quad of the independent aggregate between consecutive kinks of every term
    # (vertices, bell centres; no crossing is needed, quad adapts to them) and cuts graded towards each bell's
    # centre, c ± a·10^(−k) for k = −1, −⅞, …, 15. Without the grading quad is silently 1.1e-6 of the range off
    # here (its error estimate misses the cusp of a narrow bell under a crossing), as test_exact_hard's reference.
    system, x = cusp_system(seed)
    x = np.clip(x[:n_rows], 0.0, 1.0)  # the rows where the other reference is off are among the first 8 (1 first)
    ours = system.evaluate(x)[:, 0]
    f = Aggregate(system, firing(system, x))
    terms = system.outputs[0].terms
    graded = [t.mf.params[2] + side * t.mf.params[0] * 10.0**-k for t in terms if t.mf.matlab_name == "gbellmf"
              for side in (-1.0, 1.0) for k in np.arange(-1.0, 15.5, 0.125)]
    cuts = [k for t in terms for k in _kinks(t.mf)] + graded
    cuts = np.unique(np.clip([LO_H, HI_H, *cuts], LO_H, HI_H))
    for row in range(x.shape[0]):
        def g(y, power, row=row):
            return y**power * f(np.array([row]), np.array([[y]]))[0, 0]

        kw = dict(epsabs=1e-17, epsrel=1e-13, limit=500)
        area = sum(quad(g, p, q, args=(0,), **kw)[0] for p, q in itertools.pairwise(cuts))
        if area == 0.0:
            continue
        moment = sum(quad(g, p, q, args=(1,), **kw)[0] for p, q in itertools.pairwise(cuts))
        # 1e-12 of the range, as everywhere (quad to 1e-13 relative: the centroid to ≈ 1e-13 of the range).
        assert abs(ours[row] - moment / area) <= 1e-12 * (HI_H - LO_H), row


def _kinks(mf) -> tuple[float, ...]:
    """Where each family is not analytic, from MATLAB's definitions (written here, not the engine's)."""
    p = mf.params
    name = mf.matlab_name
    if name in ("trimf", "trapmf"):
        return tuple(p)
    if name == "gbellmf":
        return (p[2],)
    if name == "gauss2mf":
        return (p[1], p[3])
    if name in ("smf", "zmf"):
        return (p[0], 0.5 * (p[0] + p[1]), p[1])
    if name == "pimf":
        return (p[0], 0.5 * (p[0] + p[1]), p[1], p[2], 0.5 * (p[2] + p[3]), p[3])
    if name == "dsigmf" and p[0] != p[2]:
        return ((p[0] * p[1] - p[2] * p[3]) / (p[0] - p[2]),)
    return ()
