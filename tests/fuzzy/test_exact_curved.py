"""Curved output terms: every family × implication × aggregation × defuzzifier against converged references.

The reference is computed here with plain NumPy, independently of the engine's piece splitting: the aggregate
(``inference.aggregate``) on a uniform grid of 4m + 1 points, integrated cell by cell (4 intervals a cell) by
Boole's rule; a cell where Simpson with step h and with step 2h disagree by more than 1e-16 holds a kink and is
integrated instead by the trapezoid rule on 4001 points of its own. Boole's error on an analytic cell is
O(h⁶) ≈ 1e-27; a kink of slope jump J costs ≤ J·(4h/4000)²/8 ≈ 1e-18·J on the dense sub-grid, and an undetected
kink (J h² ≲ 1e-16) costs less than 1e-16. So the reference is good to ≈ 1e-15 of the range, well below the
1e-12 asserted.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.fuzzy import (
    SMF,
    ZMF,
    DSigMF,
    FuzzySystem,
    Gauss2MF,
    GaussMF,
    GbellMF,
    LinguisticVariable,
    PiMF,
    PSigMF,
    Rule,
    SigMF,
    Term,
    TrapMF,
    TriMF,
    inference,
)
from stablefuzzy.fuzzy.defuzzify import QuadratureError

CELLS = 4096  # reference cells over the range (4 intervals each)
SUB = 4001  # points of the dense sub-grid of a kinked cell


def _random_mf(rng: np.random.Generator, family: str, lo: float, hi: float):
    w = hi - lo
    c = rng.uniform(lo, hi)
    s = rng.uniform(0.06, 0.25) * w
    if family == "gaussmf":
        return GaussMF((s, c))
    if family == "gauss2mf":
        return Gauss2MF((s, c, rng.uniform(0.06, 0.25) * w, c + rng.uniform(0.0, 0.2) * w))
    if family == "gbellmf":
        return GbellMF((s, rng.choice([0.75, 1.0, 1.5, 2.5]), c))
    if family == "sigmf":
        return SigMF((rng.choice([-1, 1]) * rng.uniform(3.0, 15.0) / w, c))
    if family == "dsigmf":
        a = rng.uniform(5.0, 15.0) / w
        a2 = a if rng.random() < 0.5 else a * rng.uniform(0.6, 1.5)  # equal slopes: closed form; else bracketed
        return DSigMF((a, c - s, a2, c + s))
    if family == "psigmf":
        a = rng.uniform(5.0, 15.0) / w
        a2 = -a if rng.random() < 0.5 else -a * rng.uniform(0.6, 1.5)
        return PSigMF((a, c - s, a2, c + s))
    if family == "pimf":
        return PiMF((c - 2 * s, c - s * rng.uniform(0.2, 1.0), c + s * rng.uniform(0.0, 0.8), c + 2 * s))
    if family == "smf":
        return SMF((c - s, c + s))
    if family == "zmf":
        return ZMF((c - s, c + s))
    if family == "trimf":
        return TriMF((c - s, c + rng.uniform(-0.5, 0.5) * s, c + 1.5 * s))
    return TrapMF((c - 2 * s, c - s, c + 0.5 * s, c + 1.5 * s))


FAMILIES = ("gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "pimf", "smf", "zmf", "trimf", "trapmf")


def _system(family: str, implication: str, aggregation: str, defuzz: str, seed: int) -> FuzzySystem:
    rng = np.random.default_rng(seed)
    inputs = tuple(
        LinguisticVariable(name, (-1.0, 1.0), tuple(Term(f"{name}{k}", GaussMF((0.35, c))) for k, c in
                                                    enumerate(np.linspace(-1, 1, 3))))
        for name in ("a", "b")
    )
    lo, hi = -2.0, 3.0
    terms = [Term(f"y{k}", _random_mf(rng, family, lo, hi)) for k in range(3)]
    terms.append(Term("g", GaussMF((rng.uniform(0.3, 1.0), rng.uniform(lo, hi)))))  # a second family beside it
    out = LinguisticVariable("y", (lo, hi), tuple(terms))
    rules = tuple(
        Rule((int(rng.integers(3)), int(rng.integers(3))), (int(rng.integers(4)),), weight=float(rng.uniform(0.5, 1)))
        for _ in range(6)
    )
    return FuzzySystem(inputs, (out,), rules, implication=implication, aggregation=aggregation,
                       defuzzification=defuzz, no_fire="midpoint", name=f"{family}-{implication}-{aggregation}")


def _cells(system: FuzzySystem, w: np.ndarray, agg: str):
    """Per cell (a, b, area, moment) of the aggregate of one row, as described in the module docstring."""
    lo, hi = system.outputs[0].range

    def f(y: np.ndarray) -> np.ndarray:
        return inference.aggregate(system, w[None, :], 0, y, aggregation=agg)[0]

    y = np.linspace(lo, hi, 4 * CELLS + 1)
    v = f(y)
    h = (hi - lo) / (4 * CELLS)
    c = [v[k : 4 * CELLS + k : 4] if k < 4 else v[4::4] for k in range(5)]
    yc = [y[k : 4 * CELLS + k : 4] if k < 4 else y[4::4] for k in range(5)]
    simpson_h = h / 3 * (c[0] + 4 * c[1] + 2 * c[2] + 4 * c[3] + c[4])
    simpson_2h = 2 * h / 3 * (c[0] + 4 * c[2] + c[4])
    boole = 2 * h / 45 * (7 * c[0] + 32 * c[1] + 12 * c[2] + 32 * c[3] + 7 * c[4])
    boole_m = 2 * h / 45 * sum(k * vv * yy for k, vv, yy in zip((7, 32, 12, 32, 7), c, yc, strict=True))
    area, moment = boole.copy(), boole_m.copy()
    a, b = yc[0], yc[4]
    for i in np.flatnonzero(np.abs(simpson_h - simpson_2h) > 1e-16):
        ys = np.linspace(a[i], b[i], SUB)
        vs = f(ys)
        area[i] = np.trapezoid(vs, ys)
        moment[i] = np.trapezoid(vs * ys, ys)
    return a, b, area, moment, f


def reference(system: FuzzySystem, x: np.ndarray) -> dict[str, float]:
    """Converged centroid and bisector of one input row (and the dense-grid maximisers for mom/som/lom)."""
    w = inference.firing_strengths(system, system.clip_inputs(x[None, :]))[0]
    agg = "sum" if system.defuzzification == "area_weighted" else system.aggregation
    a, b, area, moment, f = _cells(system, w, agg)
    total = area.sum()
    out = {"centroid": moment.sum() / total}
    cum = np.cumsum(area)
    i = int(np.searchsorted(cum, 0.5 * total))
    ys = np.linspace(a[i], b[i], 200_001)  # cumulative trapezoid inside the cell: position error ≪ 1e-13
    vs = f(ys)
    part = np.concatenate(([0.0], np.cumsum(0.5 * (vs[1:] + vs[:-1]) * np.diff(ys))))
    out["bisector"] = float(np.interp(0.5 * total - (cum[i] - area[i]), part, ys))
    out["area"], out["mu_at_bisector"] = total, float(f(np.array([out["bisector"]]))[0])
    return out


COMBOS = [(imp, agg) for imp in ("min", "prod") for agg in ("max", "sum", "probor")]


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize(("implication", "aggregation"), COMBOS)
def test_centroid_and_bisector_against_converged_reference(family, implication, aggregation):
    seed = FAMILIES.index(family) * 10 + COMBOS.index((implication, aggregation))
    system = _system(family, implication, aggregation, "centroid", seed)
    bis = _system(family, implication, aggregation, "bisector", seed)
    x = np.random.default_rng(seed).uniform(-1, 1, (3, 2))
    ours_c, ours_b = system.evaluate(x)[:, 0], bis.evaluate(x)[:, 0]
    width = 5.0
    for k in range(x.shape[0]):
        ref = reference(system, x[k])
        # ≤ 1e-12 of the range: the acceptance of issue 10 (the reference is good to ≈ 1e-15, module docstring).
        assert abs(ours_c[k] - ref["centroid"]) <= 1e-12 * width, (k, ours_c[k], ref["centroid"])
        # The bisector's position is conditioned by 1/μ there: an area error of 1e-15·A (rounding of either
        # integral) moves it by 1e-15·A/μ, which matters where the half is reached on a thin tail.
        tol_b = 1e-12 * width + 1e-15 * ref["area"] / ref["mu_at_bisector"]
        assert abs(ours_b[k] - ref["bisector"]) <= tol_b, (k, ours_b[k], ref["bisector"])


def _one_gauss(implication: str, method: str, sigma: float = 0.4, centre: float = 0.7) -> FuzzySystem:
    inp = LinguisticVariable("x", (0.0, 1.0), (Term("lo", TriMF((-1.0, 0.0, 1.0))), Term("hi", TriMF((0.0, 1.0, 2.0)))))
    out = LinguisticVariable("y", (-2.0, 3.0), (Term("g", GaussMF((sigma, centre))),))
    return FuzzySystem((inp,), (out,), (Rule((0,), (0,)),), implication=implication, defuzzification=method)


@pytest.mark.parametrize("method", ["mom", "som", "lom"])
def test_maximisers_closed_forms(method):
    # x = 0.3: the rule fires at h = 0.7. min: the clipped Gaussian is flat on c ± σ√(−2 ln h), so
    # mom = c, som = the edge nearer 0, lom = the farther one; prod: a single peak at c.
    h, s, c = 0.7, 0.4, 0.7
    r = s * math.sqrt(-2.0 * math.log(h))
    expected = {"mom": c, "som": c - r, "lom": c + r}[method]  # c − r = 0.3224 > 0: nearer 0
    assert _one_gauss("min", method).evaluate([0.3])[0] == pytest.approx(expected, abs=1e-14)  # closed form
    assert _one_gauss("prod", method).evaluate([0.3])[0] == pytest.approx(c, abs=1e-12)  # slope root, bisected


def test_max_crossing_of_two_curves_is_a_breakpoint():
    # Two Gaussians scaled (prod) at 0.9 and 0.6: the max envelope has a kink where 0.9 g₁ = 0.6 g₂,
    # y* solving (y − c₁)²/(2σ²) − (y − c₂)²/(2σ²) = ln(0.9/0.6) (equal σ: linear in y).
    sigma, c1, c2 = 0.3, 0.0, 1.0
    inp = LinguisticVariable("x", (0.0, 1.0), (Term("lo", TriMF((-1.0, 0.0, 1.0))), Term("hi", TriMF((0.0, 1.0, 2.0)))))
    out = LinguisticVariable("y", (-1.0, 2.0), (Term("a", GaussMF((sigma, c1))), Term("b", GaussMF((sigma, c2)))))
    system = FuzzySystem((inp,), (out,), (Rule((0,), (0,)), Rule((1,), (1,))), implication="prod", aggregation="max")
    x = np.array([0.4])  # lo 0.6, hi 0.4
    ref = reference(system, x)["centroid"]
    assert system.evaluate(x)[0] == pytest.approx(ref, abs=1e-12 * 3.0)  # as above: ≤ 1e-12 of the range


def test_non_convergence_raises_a_named_error():
    # quad_tol = 1e-300 cannot be met (rounding alone is ≈ 1e-16 of the area): a named error, never a value.
    system = FuzzySystem(_one_gauss("min", "centroid").inputs, _one_gauss("min", "centroid").outputs,
                         (Rule((0,), (0,)),), quad_tol=1e-300)
    with pytest.raises(QuadratureError, match="did not reach quad_tol"):
        system.evaluate([0.3])


def test_exact_defuzzifiers_on_piecewise_linear_terms():
    # As the sampled test in test_system.py, now exact: one rule fires the triangle (−0.2, 0.4, 1) fully:
    # its left part holds (y + 0.2)²/1.2 of area, half of 0.6 at y = 0.4 = the peak = mom = som = lom.
    out = LinguisticVariable(
        "y", (-1.0, 1.0), (Term("t", TriMF((-0.2, 0.4, 1.0))), Term("p", TrapMF((-0.9, -0.5, 0.3, 0.6))))
    )
    inp = LinguisticVariable("x", (-1.0, 1.0), tuple(Term(f"x{k}", TriMF((c - 1, c, c + 1))) for k, c in
                                                     enumerate((-1.0, 0.0, 1.0))))

    def make(method: str) -> FuzzySystem:
        return FuzzySystem((inp,), (out,), (Rule((1,), (0,)), Rule((2,), (1,))), defuzzification=method)

    for method in ("bisector", "mom", "som", "lom"):
        assert make(method).evaluate([0.0])[0] == pytest.approx(0.4, abs=1e-14), method  # closed form
    # Only the plateau rule: maximisers [−0.5, 0.3]; som the smallest in magnitude (0 lies inside), lom −0.5,
    # mom −0.1; the bisector of the trapezoid (areas 0.2 | 0.8 | 0.15, total 1.15) at −0.5 + (0.575 − 0.2) = −0.125.
    expected = {"som": 0.0, "lom": -0.5, "mom": -0.1, "bisector": -0.125}
    for method, value in expected.items():
        assert make(method).evaluate([1.0])[0] == pytest.approx(value, abs=1e-14), method


@given(
    st.sampled_from(["gaussmf", "gbellmf", "pimf", "gauss2mf"]),
    st.floats(0.05, 0.9),
    st.floats(0.02, 0.99),
    st.sampled_from(["min", "prod"]),
    st.sampled_from(["centroid", "bisector", "mom"]),
)
def test_symmetric_term_on_symmetric_range_gives_its_centre(family, spread, level, implication, method):
    # One symmetric term centred at c on a range symmetric about c, fired at any level: by symmetry the
    # centroid, the bisector and the mean of maxima are c exactly (rounding aside: 1e-13 of the range).
    c, half = 0.3, 1.0
    mf = {
        "gaussmf": GaussMF((spread, c)),
        "gbellmf": GbellMF((spread, 1.5, c)),
        "pimf": PiMF((c - spread - 0.05, c - 0.05, c + 0.05, c + spread + 0.05)),
        "gauss2mf": Gauss2MF((spread, c - 0.1, spread, c + 0.1)),
    }[family]
    inp = LinguisticVariable("x", (0.0, 1.0), (Term("on", TriMF((-1.0, 0.0, 1.0))),))
    out = LinguisticVariable("y", (c - half, c + half), (Term("t", mf),))
    system = FuzzySystem((inp,), (out,), (Rule((0,), (0,)),), implication=implication, defuzzification=method)
    assert abs(system.evaluate([1.0 - level])[0] - c) <= 1e-13 * 2 * half


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize(("implication", "aggregation"), [("min", "max"), ("prod", "sum"), ("min", "probor")])
def test_maximisers_against_a_dense_grid(family, implication, aggregation):
    seed = 500 + FAMILIES.index(family)
    x = np.random.default_rng(seed).uniform(-1, 1, (2, 2))
    base = _system(family, implication, aggregation, "mom", seed)
    y = np.linspace(-2.0, 3.0, 200_001)
    mu = inference.aggregate(base, inference.firing_strengths(base, x), 0, y)
    for method in ("mom", "som", "lom"):
        ours = _system(family, implication, aggregation, method, seed).evaluate(x)[:, 0]
        for k in range(2):
            top = y[mu[k] >= mu[k].max() * (1 - 1e-12)]  # MATLAB's maximisers, on the grid
            if method == "mom":
                ref = top.mean()
            else:
                ref = top[np.argmin(np.abs(top))] if method == "som" else top[np.argmax(np.abs(top))]
            # The grid's maximisers are within one spacing (2.5e-5) of the true ones (measured: the gap shrinks
            # tenfold, to 2.5e-6, on 2,000,001 points): two spacings.
            assert abs(ours[k] - ref) <= 2 * 5.0 / 200_000, (method, k, ours[k], ref)
