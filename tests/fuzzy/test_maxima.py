"""Exact mom / som / lom: closed-form maximisers, equal maxima, plateaus, and a dense-sampling reference.

MATLAB's definitions (``defuzz``): the maximisers are the points where the aggregate attains its maximum; mom
is their mean (for a plateau, its midpoint; beside a plateau an isolated point has no weight in the limit of
fine sampling), som / lom the one of smallest / largest magnitude (of equal magnitudes the first, the most
negative). Expected values are derived in closed form below, or by a root of the aggregate's derivative written
here independently of the engine (scipy's brentq), or on a dense grid of the independent reference aggregate
(``_reference.Aggregate``) within its spacing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from stablefuzzy.fuzzy import (
    DSigMF,
    FuzzySystem,
    Gauss2MF,
    GaussMF,
    LinguisticVariable,
    PiMF,
    PSigMF,
    Rule,
    Term,
    TrapMF,
    TriMF,
)

from ._reference import Aggregate, firing
from .test_exact_curved import COMBOS, FAMILIES, _system

LO, HI = -2.0, 3.0
WIDTH = HI - LO
ALL = LinguisticVariable("x", (0.0, 1.0), (Term("all", TrapMF((-1.0, -0.5, 1.5, 2.0))),))  # degree 1 on [0, 1]
METHODS = ("mom", "som", "lom")


def fired(mfs, levels, implication="prod", aggregation="max", method="mom"):
    """One rule per output term, fired at its level (the rule weight; the input term is 1 at x = 0.5)."""
    out = LinguisticVariable("y", (LO, HI), tuple(Term(f"t{k}", mf) for k, mf in enumerate(mfs)))
    rules = tuple(Rule((0,), (k,), weight=h) for k, h in enumerate(levels))
    return FuzzySystem((ALL,), (out,), rules, implication=implication, aggregation=aggregation,
                       defuzzification=method)


def ours(mfs, levels, **kw) -> dict[str, float]:
    return {m: float(fired(mfs, levels, method=m, **kw).evaluate([0.5])[0]) for m in METHODS}


def by_matlab(points: list[float]) -> dict[str, float]:
    """mom / som / lom of isolated maximisers (MATLAB: mean; min / max of |x|, the first in ascending order)."""
    xs = sorted(points)
    return {"mom": sum(xs) / len(xs), "som": min(xs, key=abs), "lom": max(xs, key=abs)}


# Every closed-form expectation holds to rounding: 1e-15 of the range (a point from a formula, or a plateau end
# from a level point computed in closed form).
EXACT = 1e-15 * WIDTH


@pytest.mark.parametrize("implication", ["prod", "min"])
def test_one_scaled_gaussian(implication):
    # gaussmf(σ, c) fired at 0.7. prod: one peak at c, so mom = som = lom = c. min: clipped flat on
    # c ± σ√(−2 ln 0.7): mom = c, som the end nearer 0, lom the farther.
    s, c, h = 0.4, 0.9, 0.7
    got = ours([GaussMF((s, c))], [h], implication=implication)
    r = s * math.sqrt(-2.0 * math.log(h))
    expected = {"mom": c, "som": c, "lom": c} if implication == "prod" else {"mom": c, "som": c - r, "lom": c + r}
    for m in METHODS:
        assert got[m] == pytest.approx(expected[m], abs=EXACT), m


def test_gauss2_with_overlapping_halves_peaks_inside_a_piece():
    # gauss2mf(σ₁, c₁, σ₂, c₂) with c₁ > c₂: on (c₂, c₁) both halves act, exp(−(y − c₁)²/2σ₁² − (y − c₂)²/2σ₂²),
    # whose peak (c₁σ₂² + c₂σ₁²)/(σ₁² + σ₂²) lies strictly inside the piece (c₂, c₁) (no kink, no landmark there).
    s1, c1, s2, c2 = 0.5, 1.3, 0.8, 0.2
    peak = (c1 * s2 * s2 + c2 * s1 * s1) / (s1 * s1 + s2 * s2)
    got = ours([Gauss2MF((s1, c1, s2, c2))], [0.55])
    for m in METHODS:
        assert got[m] == pytest.approx(peak, abs=EXACT), m


@pytest.mark.parametrize(("tri", "h"), [((-1.5, -0.2, 2.5), 0.35), ((0.3, 1.1, 2.0), 0.8), ((-1.9, -1.0, -0.4), 0.5)])
def test_clipped_triangle_plateau(tri, h):
    # trimf (a, b, c) clipped at h: flat on [a + h(b − a), c − h(c − b)]; mom its midpoint, som the end nearer 0
    # (0 itself when the plateau holds it), lom the end farther from 0.
    a, b, c = tri
    left, right = a + h * (b - a), c - h * (c - b)
    got = ours([TriMF(tri)], [h], implication="min")
    som = 0.0 if left <= 0.0 <= right else min(left, right, key=abs)
    assert got["mom"] == pytest.approx(0.5 * (left + right), abs=EXACT)
    assert got["som"] == pytest.approx(som, abs=EXACT)
    assert got["lom"] == pytest.approx(max(left, right, key=abs), abs=EXACT)


@pytest.mark.parametrize("centres", [(-1.2, 1.2), (-0.5, 1.4), (0.3, 2.1)])
def test_two_equal_peaks(centres):
    # Two Gaussians far apart (the tail of one at the other's peak is < 1e-8 of it), equal level: two isolated
    # maximisers, exactly the centres. mom their mean; som / lom by magnitude, the more negative on a tie (±1.2).
    mfs = [GaussMF((0.3, centres[0])), GaussMF((0.3, centres[1]))]
    got = ours(mfs, [0.6, 0.6])
    for m, v in by_matlab(list(centres)).items():
        assert got[m] == pytest.approx(v, abs=EXACT), m
    # A hair lower (1e-9 relative, far above rounding): the other peak is the only maximiser.
    got = ours(mfs, [0.6, 0.6 * (1 - 1e-9)])
    for m in METHODS:
        assert got[m] == pytest.approx(centres[0], abs=EXACT), m


def test_a_plateau_outweighs_an_isolated_peak():
    # prod: trapmf's top [b, c] scaled by 0.8 is a plateau at 0.8; a Gaussian scaled by 0.8 peaks at 0.8 at 2.4.
    # mom: the plateau's midpoint (the point has no weight beside an interval); som / lom over {b, c, 2.4}.
    b, c = -1.1, -0.3
    got = ours([TrapMF((-1.6, b, c, 0.2)), GaussMF((0.2, 2.4))], [0.8, 0.8])
    assert got["mom"] == pytest.approx(0.5 * (b + c), abs=EXACT)
    assert got["som"] == pytest.approx(c, abs=EXACT)
    assert got["lom"] == pytest.approx(2.4, abs=EXACT)


def _gauss(s, c, y):
    return math.exp(-0.5 * ((y - c) / s) ** 2)


def _dgauss(s, c, y):
    return -(y - c) / (s * s) * _gauss(s, c, y)


@pytest.mark.parametrize("aggregation", ["sum", "probor"])
def test_sum_and_probor_of_two_overlapping_gaussians(aggregation):
    # Two overlapping Gaussians (prod, levels 0.9 and 0.6) make one bump whose top is not at either centre: the
    # root of the aggregate's derivative, h₁g₁' + h₂g₂' (sum) or h₁g₁'(1 − h₂g₂) + h₂g₂'(1 − h₁g₁) (probor), on
    # (c₁, c₂), found by brentq to 1e-15. Curvature there is ≈ 1/σ², so that bounds the position error.
    (s1, c1, h1), (s2, c2, h2) = (0.5, 0.1, 0.9), (0.6, 0.9, 0.6)

    def slope(y):
        v1, v2 = h1 * _gauss(s1, c1, y), h2 * _gauss(s2, c2, y)
        d1, d2 = h1 * _dgauss(s1, c1, y), h2 * _dgauss(s2, c2, y)
        return d1 + d2 if aggregation == "sum" else d1 * (1 - v2) + d2 * (1 - v1)

    peak = brentq(slope, c1, c2, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    got = ours([GaussMF((s1, c1)), GaussMF((s2, c2))], [h1, h2], aggregation=aggregation)
    for m in METHODS:
        # Position of a maximum known to ±1e-15; the engine's is bisected to the last bit: 1e-13 of the range.
        assert got[m] == pytest.approx(peak, abs=1e-13 * WIDTH), m


def _sig(a, c, y):
    return 1.0 / (1.0 + math.exp(-a * (y - c)))


@pytest.mark.parametrize(
    ("mf", "slope", "bracket"),
    [
        # dsigmf, unequal slopes: μ' = a₁s₁(1 − s₁) − a₂s₂(1 − s₂) on the side where s₁ > s₂.
        (DSigMF((6.0, -0.5, 3.0, 1.0)),
         lambda y: 6 * _sig(6, -0.5, y) * (1 - _sig(6, -0.5, y)) - 3 * _sig(3, 1.0, y) * (1 - _sig(3, 1.0, y)),
         (-0.5, 1.0)),
        # psigmf, other slopes: (log μ)' = a₁(1 − s₁) + a₂(1 − s₂), strictly decreasing: one root.
        (PSigMF((5.0, -0.3, -2.0, 1.4)),
         lambda y: 5 * (1 - _sig(5, -0.3, y)) - 2 * (1 - _sig(-2, 1.4, y)),
         (-0.3, 1.4)),
    ],
)
def test_families_without_a_closed_form_peak(mf, slope, bracket):
    # No closed form: the engine's bounded search finds the peak; the reference is the root of the slope written
    # above (independently of the engine), by brentq to 1e-15.
    peak = brentq(slope, *bracket, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    got = ours([mf], [0.75])
    for m in METHODS:
        assert got[m] == pytest.approx(peak, abs=1e-13 * WIDTH), m


def test_pimf_with_overlapping_parts_against_a_dense_grid():
    # pimf with b > c: smf and zmf overlap, their product peaks between c and b (no closed form used). On 2,000,001
    # points of the independent membership the grid's maximiser is within one spacing (2.5e-6) of the true one.
    mf = PiMF((-1.0, 0.8, 0.2, 1.5))
    system = fired([mf], [0.6])
    y = np.linspace(LO, HI, 2_000_001)
    mu = Aggregate(system, firing(system, np.array([[0.5]])))(np.array([0]), y[None, :])[0]
    ref = y[np.argmax(mu)]
    for m in METHODS:
        assert ours([mf], [0.6])[m] == pytest.approx(ref, abs=2 * WIDTH / 2_000_000), m


def _grid_maximisers(system: FuzzySystem, x: np.ndarray, y: np.ndarray) -> list[tuple[np.ndarray, list]]:
    """Per row: the grid's maximisers (within 8 ulps of its maximum: the engine's tie tolerance) and the runs of
    consecutive near-maxima holding them, each marked as a plateau when every sample in it is exactly the maximum."""
    mu = Aggregate(system, firing(system, x))(np.arange(x.shape[0]), np.broadcast_to(y, (x.shape[0], y.size)))
    dx = y[1] - y[0]
    eps = np.finfo(float).eps
    out = []
    for k in range(x.shape[0]):
        top = y[mu[k] >= mu[k].max() * (1 - 8 * eps)]
        # Runs of the samples within 64 ulps (wider, so that rounding noise about the 8-ulp threshold does not cut a
        # run of near-maxima in two), those holding a maximiser.
        near = mu[k] >= mu[k].max() * (1 - 64 * eps)
        ys, vs = y[near], mu[k][near]
        cut = np.flatnonzero(np.diff(ys) > 1.5 * dx) + 1
        runs = [(r[0], r[-1], bool(np.all(v == mu[k].max()) and r.size > 1))
                for r, v in zip(np.split(ys, cut), np.split(vs, cut), strict=True)
                if np.any((top >= r[0]) & (top <= r[-1]))]
        out.append((top, runs))
    return out


def _tolerance(runs: list, ref: float, method: str, dx: float) -> float:
    """How far the grid's answer may be from the exact one: two spacings, plus, for a run of maximisers that is
    not a plateau (a peak flat to within 8 ulps: gbellmf with b = 2.5 is 1 − u⁵, within 8 ulps for |u| < 1e-3;
    a clipped top beside a tail that varies by an ulp or so), its span: the grid sees a run, the truth is a point.
    mom with several runs: the grid weights them by their samples, so the spans of all."""
    if method == "mom":
        return 2 * dx + (sum(hi - lo for lo, hi, _ in runs) if len(runs) > 1 else
                         sum(hi - lo for lo, hi, flat in runs if not flat))
    lo, hi, flat = next(r for r in runs if r[0] - dx <= ref <= r[1] + dx)
    return 2 * dx + (0.0 if flat else hi - lo)


@settings(max_examples=40)
@given(st.sampled_from(FAMILIES), st.sampled_from(COMBOS), st.integers(0, 2**32 - 1))
def test_maximisers_against_dense_sampling(family, combo, seed):
    # Random systems (test_exact_curved's generator: three terms of the family and a Gaussian beside them, six
    # rules) at three inputs; the reference: the maximisers on 200,001 points of the independent aggregate.
    # The grid's maximisers are within one spacing (2.5e-5) of the true ones, and so are their mean and the
    # extreme ones: two spacings (and the span of a peak flat to rounding, see _tolerance).
    implication, aggregation = combo
    x = np.random.default_rng(seed).uniform(-1, 1, (3, 2))
    y = np.linspace(LO, HI, 200_001)
    dx = WIDTH / 200_000
    tops = _grid_maximisers(_system(family, implication, aggregation, "mom", seed), x, y)
    for method in METHODS:
        got = _system(family, implication, aggregation, method, seed).evaluate(x)[:, 0]
        for k, (top, runs) in enumerate(tops):
            ref = {"mom": top.mean(), "som": top[np.argmin(np.abs(top))], "lom": top[np.argmax(np.abs(top))]}[method]
            assert abs(got[k] - ref) <= _tolerance(runs, ref, method, dx), (method, k, got[k], ref, top.size)
