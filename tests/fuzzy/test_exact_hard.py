"""The exact curved-term defuzzifier against an independent reference, on cases aimed at its weak points.

The reference (``_reference.py``) shares no code with the engine. The strategies aim at what a sampling
crossing search misses: a line (a triangle's edge) or a Gaussian tuned to cross a scaled curved set twice
within δ (δ from 1e-7 of the range up), swept through the tangency where the two crossings merge; near-tangent
peaks; very narrow (2e-3 of the range) and very wide (3× the range) terms; terms running past the range; every
family × implication × aggregation × defuzzifier (centroid, area-weighted, bisector). Each example evaluates
its system at several inputs; the default run makes a few thousand evaluations, the slow one (``-m slow``)
over ten thousand. Every one must agree with the reference to 1e-12 of the range.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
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
)

from ._reference import membership, reference

FAMILIES = ("gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "pimf", "smf", "zmf", "trimf", "trapmf")
LO, HI = -2.0, 3.0
WIDTH = HI - LO
# Fired fully on [0, 1] (rule weight = level) and fired at exactly x (trimf (0, 1, 2): (x − 0)/1).
ALL = Term("all", TrapMF((-1.0, -0.5, 1.5, 2.0)))
UP = Term("up", TriMF((0.0, 1.0, 2.0)))
INPUT = LinguisticVariable("x", (0.0, 1.0), (ALL, UP))
# Offsets of the input around the designed one: through the tangency where two crossings merge or part.
SWEEP = np.array([0.0, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3, 3e-2, -3e-2])


def random_mf(rng: np.random.Generator, family: str, scale: str, past: bool):
    """A term of ``family``: narrow (2e-3 … 2e-2 of the range), normal or wide (up to 3×); inside or past the range."""
    s = WIDTH * {"narrow": rng.uniform(2e-3, 2e-2), "normal": rng.uniform(0.05, 0.3), "wide": rng.uniform(0.5, 3.0)}[
        scale
    ]
    c = rng.uniform(HI, HI + 0.5 * WIDTH) if past and rng.random() < 0.5 else rng.uniform(LO, HI)
    if past and c < HI:
        c = rng.uniform(LO - 0.5 * WIDTH, LO)
    u = rng.uniform(-0.5, 1.0)
    if family == "gaussmf":
        return GaussMF((s, c))
    if family == "gauss2mf":  # u < 0: c1 > c2, the two halves overlap
        return Gauss2MF((s, c, s * rng.uniform(0.3, 2.0), c + s * u))
    if family == "gbellmf":
        return GbellMF((s, float(rng.choice([0.6, 0.75, 1.0, 1.5, 2.5, 6.0])), c))
    if family == "sigmf":
        return SigMF((float(rng.choice([-1.0, 1.0])) * rng.uniform(1.0, 8.0) / s, c))
    if family == "dsigmf":
        a = rng.uniform(2.0, 8.0) / s
        return DSigMF((a, c - s, a if rng.random() < 0.5 else a * rng.uniform(0.5, 2.0), c + s))
    if family == "psigmf":
        a = rng.uniform(2.0, 8.0) / s
        return PSigMF((a, c - s, -a if rng.random() < 0.5 else -a * rng.uniform(0.5, 2.0), c + s))
    if family == "pimf":  # b > c when u + v < 0 (the S and Z parts overlap)
        return PiMF((c - 2 * s, c - s * u, c + s * rng.uniform(-0.5, 1.0), c + 2 * s))
    if family == "smf":
        return SMF((c - s, c + s))
    if family == "zmf":
        return ZMF((c - s, c + s))
    if family == "trimf":
        return TriMF((c - s, c + 0.9 * s * u, c + 1.5 * s))
    return TrapMF((c - 2 * s, c - s, c + 0.5 * s * max(u, -0.5) + 0.5 * s, c + 1.5 * s))


def implied(mf, level: float, implication: str, y: np.ndarray) -> np.ndarray:
    mu = membership(mf.matlab_name, mf.params, y)
    return level * mu if implication == "prod" else np.minimum(level, mu)


def chord_triangle(mf, level: float, implication: str, y1: float, y2: float, rng: np.random.Generator):
    """A triangle whose implied set is, on [y1, y2] and around, the chord of the implied curve through y1 and y2.

    Returns (triangle, its rule weight) or None when the chord is too flat or too high to be a triangle's edge.
    """
    v1, v2 = implied(mf, level, implication, np.array([y1, y2]))
    slope = (v2 - v1) / (y2 - y1)
    top = max(v1, v2)
    if abs(slope) < 1e-3 / WIDTH or top > 0.98 or min(v1, v2) <= 0.0:
        return None
    h = top + (1.0 - top) * rng.uniform(0.05, 1.0)
    foot = y1 - v1 / slope  # the chord is 0 there
    run = (h if implication == "prod" else 1.0) / abs(slope)  # from foot to peak (prod: scaled to h at the peak)
    if slope < 0:
        return TriMF((foot - run - rng.uniform(0.01, 1.0) * run, foot - run, foot)), h
    return TriMF((foot, foot + run, foot + run + rng.uniform(0.01, 1.0) * run)), h


def gauss_pair(level: float, y1: float, y2: float, rng: np.random.Generator):
    """prod: a Gaussian B (σ_B, c_B) and its level h_B with h_A g_A = h_B g_B exactly at y1 and y2.

    ln(h_A g_A / h_B g_B) = k (y − y1)(y − y2) with k = 1/(2σ_B²) − 1/(2σ_A²): matching the coefficients gives
    c_B = σ_B²(c_A/σ_A² + k(y1 + y2)) and ln(h_A/h_B) = k y1 y2 + c_A²/(2σ_A²) − c_B²/(2σ_B²).
    """
    sa, ca = rng.uniform(0.1, 1.0) * WIDTH, rng.uniform(LO, HI)
    sb = sa * rng.uniform(0.3, 0.9) if rng.random() < 0.5 else sa * rng.uniform(1.1, 3.0)
    k = 0.5 / sb**2 - 0.5 / sa**2
    cb = sb**2 * (ca / sa**2 + k * (y1 + y2))
    log_ratio = k * y1 * y2 + ca**2 / (2 * sa**2) - cb**2 / (2 * sb**2)
    hb = level * np.exp(-log_ratio)
    if not 1e-3 < hb <= 1.0 or abs(cb) > 1e3:
        return None
    return GaussMF((sa, ca)), GaussMF((sb, cb)), hb


def _system(terms, rules, implication, aggregation, defuzz) -> FuzzySystem:
    out = LinguisticVariable("y", (LO, HI), tuple(Term(f"t{k}", mf) for k, mf in enumerate(terms)))
    return FuzzySystem((INPUT,), (out,), tuple(rules), implication=implication, aggregation=aggregation,
                       defuzzification=defuzz, no_fire="midpoint")


def assert_matches_reference(system: FuzzySystem, x: np.ndarray, focus: tuple[float, float] | None = None) -> int:
    """Engine vs reference at the inputs x (n,) or (n, n_in): every one within 1e-12 of the output range."""
    x = np.asarray(x, dtype=float)
    x = np.clip(x, 0.0, 1.0)[:, None] if x.ndim == 1 else x
    lo, hi = system.outputs[0].range
    ours = system.evaluate(x)[:, 0]
    ref = reference(system, x, focus=focus)
    key = "bisector" if system.defuzzification == "bisector" else "centroid"
    tol = 1e-12 * (hi - lo)  # the acceptance of issue 20 (the reference is good to ≈ 1e-15 of the range)
    if key == "bisector":  # an area error of 1e-15·A (rounding of either integral) moves it by 1e-15·A/μ there
        mu = np.array([np.interp(b, *_sampled(system, x[i])) for i, b in enumerate(ref["bisector"])])
        with np.errstate(invalid="ignore", divide="ignore"):
            tol = tol + np.nan_to_num(1e-15 * ref["area"] / mu)
    expected = np.where(ref["area"] > 0.0, ref[key], 0.5 * (lo + hi))  # nothing in the range: no_fire="midpoint"
    err = np.abs(ours - expected)
    assert np.all(err <= tol), (system.defuzzification, x, ours - expected)
    return x.shape[0]


def _sampled(system: FuzzySystem, x: np.ndarray):
    from ._reference import Aggregate, firing

    y = np.linspace(*system.outputs[0].range, 100_001)
    return y, Aggregate(system, firing(system, x[None, :]))(np.array([0]), y[None, :])[0]


def _focus(y1: float, delta: float) -> tuple[float, float]:
    """The designed crossings, for the reference to look closer than its grid (near the design the sweep moves
    them within [y1, y1 + δ]: they part outwards, where the grid sees them, or merge inside)."""
    return (y1, y1 + delta)


def _hard_case(draw_args) -> tuple[FuzzySystem, np.ndarray, tuple[float, float] | None] | None:
    family, shape, scale, past, log_delta, implication, aggregation, defuzz, n_distractors, seed = draw_args
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(0.3, 1.0)
    delta = 10.0**log_delta * WIDTH
    if shape == "gauss-gauss":
        if implication != "prod":
            return None
        y1 = rng.uniform(LO, HI - delta)
        pair = gauss_pair(x0, y1, y1 + delta, rng)  # rule A fires at x0 (weight), B at its level (weight)
        if pair is None:
            return None
        a, b, hb = pair
        terms, rules = [a, b], [Rule((1,), (0,)), Rule((0,), (1,), weight=float(hb))]
        focus = _focus(y1, delta)
    elif shape == "chord":
        mf = random_mf(rng, family, scale, past)
        grid = np.linspace(LO, HI - delta, 2001)
        vals = implied(mf, x0, implication, grid)
        ok = np.flatnonzero((vals > 1e-3) & (implied(mf, x0, implication, grid + delta) > 1e-3))
        if ok.size == 0:
            return None
        y1 = float(grid[rng.choice(ok)])
        tri = chord_triangle(mf, x0, implication, y1, y1 + delta, rng)
        if tri is None:
            return None
        terms, rules = [mf, tri[0]], [Rule((1,), (0,)), Rule((0,), (1,), weight=float(tri[1]))]
        focus = _focus(y1, delta)
    else:  # near-tangent peaks: the same family, shifted by δ and widened a little, at nearly equal heights
        mf = random_mf(rng, family, scale, past)
        p = np.array(mf.params)
        twin = type(mf)(tuple(p + delta * rng.uniform(0.5, 1.0)))
        level = float(x0 * (1 + rng.uniform(-1, 1) * 1e-6))
        terms, rules = [mf, twin], [Rule((1,), (0,)), Rule((0,), (1,), weight=level)]
        focus = None
    for _ in range(n_distractors):
        terms.append(random_mf(rng, str(rng.choice(FAMILIES)), "normal", False))
        rules.append(Rule((int(rng.integers(2)),), (len(terms) - 1,), weight=float(rng.uniform(0.05, 0.6))))
    return _system(terms, rules, implication, aggregation, defuzz), np.clip(x0 * (1 + SWEEP), 0.0, 1.0), focus


HARD = st.tuples(
    st.sampled_from(FAMILIES),
    st.sampled_from(["chord", "chord", "gauss-gauss", "twin"]),
    st.sampled_from(["narrow", "normal", "normal", "wide"]),
    st.booleans(),
    st.floats(-7.0, -0.7),
    st.sampled_from(["prod", "min"]),
    st.sampled_from(["max", "max", "sum", "probor"]),
    st.sampled_from(["centroid", "centroid", "area_weighted", "bisector"]),
    st.integers(0, 2),
    st.integers(0, 2**32 - 1),
)


def _run_hard(args) -> None:
    case = _hard_case(args)
    if case is not None:
        assert_matches_reference(*case)


@settings(max_examples=250)
@given(HARD)
def test_hard_cases_against_the_independent_reference(args):
    _run_hard(args)


@pytest.mark.slow
@settings(max_examples=1000)
@given(HARD)
def test_hard_cases_against_the_independent_reference_long(args):
    _run_hard(args)


def test_the_issue_case_three_crossings():
    # Issue 20: a triangle scaled by ≈ 1.0 and a Gaussian by ≈ 0.52 (prod, max) cross twice 0.18 apart on the
    # triangle's falling edge (and once more further on); the sampling search returned the centroid 1.2e-5 off.
    g = GaussMF((0.8, 0.0))
    rng = np.random.default_rng(20)
    tri, h = chord_triangle(g, 0.52, "prod", 0.9, 1.08, rng)
    system = _system([g, tri], [Rule((1,), (0,)), Rule((0,), (1,), weight=h)], "prod", "max", "centroid")
    assert assert_matches_reference(system, np.array([0.52])) == 1


def random_system(seed: int) -> tuple[FuzzySystem, np.ndarray]:
    """A random Mamdani system with curved output terms and 20 random inputs, all from one seeded generator."""
    rng = np.random.default_rng(seed)
    inputs = []
    for name in ("a", "b"):
        cs = np.sort(rng.uniform(0.0, 1.0, 3))
        terms = [Term(f"{name}{k}", GaussMF((rng.uniform(0.1, 0.5), c)) if rng.random() < 0.5 else
                      TriMF((c - rng.uniform(0.2, 0.8), c, c + rng.uniform(0.2, 0.8)))) for k, c in enumerate(cs)]
        inputs.append(LinguisticVariable(name, (0.0, 1.0), tuple(terms)))
    n_out = int(rng.integers(3, 7))
    scales = ["narrow", "normal", "normal", "normal", "wide"]
    terms = [Term(f"y{k}", random_mf(rng, str(rng.choice(FAMILIES)), str(rng.choice(scales)), rng.random() < 0.15))
             for k in range(n_out)]
    rules = []
    for _ in range(int(rng.integers(3, 10))):
        ant = [None if rng.random() < 0.2 else int(rng.integers(3)) for _ in range(2)]
        if all(a is None for a in ant):
            ant[0] = 0
        rules.append(Rule(tuple(ant), (int(rng.integers(n_out)),), tuple(bool(rng.random() < 0.15) for _ in ant),
                          "and" if rng.random() < 0.7 else "or", float(rng.uniform(0.2, 1.0))))
    out = LinguisticVariable("y", (LO, HI), tuple(terms))
    system = FuzzySystem(tuple(inputs), (out,), tuple(rules), and_method=str(rng.choice(["min", "prod"])),
                         or_method=str(rng.choice(["max", "probor"])), implication=str(rng.choice(["min", "prod"])),
                         aggregation=str(rng.choice(["max", "max", "sum", "probor"])),
                         defuzzification=str(rng.choice(["centroid", "centroid", "area_weighted", "bisector"])),
                         no_fire="midpoint")
    return system, rng.uniform(0.0, 1.0, (20, 2))


#: Seeds on which the engine and the reference once disagreed (issue 20): regression cases. 38339 has rows that
#: barely fire (levels 1e-9, min implication, probor) a triangle whose clip points lie 2e-10 to 6e-10 from its
#: feet; the reference's fixed-depth trapezoid stepped over them and erred by 8.6e-10 of the range, the engine
#: agreed with an mpmath quadrature split at every kink to 1e-16 of the range. The reference now refines to
#: convergence relative to each row's area. 38154 was the engine's: a psigmf 0.05 wide (slopes ±300) inside a
#: kink-free piece 4 wide fell between all 15 Gauss–Kronrod nodes, and the bisector came out 0.1 of the range off
#: (mpmath on 400 pieces agreed with the reference to 1e-16); the engine now cuts on each curved term's scale.
REGRESSIONS = (38154, 38339)


@settings(max_examples=30)  # make test; the slow twin below draws 250
@given(st.integers(0, 2**63 - 1))
def test_random_systems_against_the_independent_reference(seed):
    assert_matches_reference(*random_system(seed))


@pytest.mark.slow
@settings(max_examples=250)
@given(st.integers(0, 2**63 - 1))
def test_random_systems_against_the_independent_reference_long(seed):
    assert_matches_reference(*random_system(seed))


@pytest.mark.parametrize("seed", REGRESSIONS)
def test_former_disagreements_with_the_reference(seed):
    assert_matches_reference(*random_system(seed))


def _polygon_centroid(xs: np.ndarray, ys: np.ndarray) -> float:
    """Centroid of the region under a piecewise-linear function through (xs, ys): exact up to rounding."""
    dx = np.diff(xs)
    area = np.sum(dx * (ys[:-1] + ys[1:])) / 2
    moment = np.sum(dx * (xs[:-1] * (2 * ys[:-1] + ys[1:]) + xs[1:] * (ys[:-1] + 2 * ys[1:]))) / 6
    return float(moment / area)


@pytest.mark.parametrize("levels", [(1e-9, 6e-10), (1e-5, 0.3), (0.4, 0.7), (1e-12, 1e-3)])
@pytest.mark.parametrize("aggregation", ["max", "sum"])
def test_reference_and_engine_against_a_closed_form(levels, aggregation):
    # Two triangles clipped at their levels (min implication): the aggregate is piecewise linear with kinks at the
    # vertices, the clip points (h·(b − a) from a foot: 3e-10 at level 1e-9) and, under max, the crossings; its
    # centroid is the polygon's. The reference must hit it to 1e-14 of the range (a barely fired rule next to a
    # full one is how seed 38339 fooled the fixed-depth reference), the engine to the acceptance 1e-12.
    tris = [TriMF((-1.2345678, 0.1111111, 0.4567891)), TriMF((-0.3333333, 1.4142135, 2.7182818))]
    rules = [Rule((0,), (k,), weight=h) for k, h in enumerate(levels)]
    system = _system(tris, rules, "min", aggregation, "centroid")
    # Each clipped triangle through its 4 vertices (np.interp: exactly h at the clip points, which a membership
    # evaluated there misses by ≈ 1e-7 of h, an ulp of x over the 3e-10 ramp).
    shapes = [(np.array([a, a + h * (b - a), c - h * (c - b), c]), np.array([0.0, h, h, 0.0]))
              for (a, b, c), h in zip((t.params for t in tris), levels, strict=True)]
    xs = np.sort(np.concatenate([[LO, HI], *(x for x, _ in shapes)]))
    if aggregation == "max":  # the crossings: where the ordering of the two flips between vertices
        d = np.interp(xs, *shapes[0]) - np.interp(xs, *shapes[1])
        i = np.flatnonzero(d[:-1] * d[1:] < 0)
        xs = np.sort(np.concatenate((xs, xs[i] + (xs[i + 1] - xs[i]) * d[i] / (d[i] - d[i + 1]))))
    parts = [np.interp(xs, *shape) for shape in shapes]
    ys = np.maximum(*parts) if aggregation == "max" else parts[0] + parts[1]
    expected = _polygon_centroid(xs, ys)
    x = np.array([[0.5]])
    assert abs(reference(system, x)["centroid"][0] - expected) <= 1e-14 * WIDTH  # exact up to rounding
    assert abs(system.evaluate(x)[0, 0] - expected) <= 1e-12 * WIDTH  # the acceptance of issue 20


@settings(max_examples=300)
@given(st.sampled_from(FAMILIES), st.sampled_from(["narrow", "normal", "wide"]), st.booleans(),
       st.floats(0.0, 1.0), st.floats(-6.0, 0.0), st.integers(0, 2**32 - 1))
def test_curvature_bound_is_never_below_the_curvature(family, scale, past, where, log_width, seed):
    # The completeness of the crossing search rests on curvature_bound ≥ |μ''| on every interval without a kink:
    # checked against central second differences of the reference's own μ on 2,001 points of the interval.
    from stablefuzzy.fuzzy._shapes import curvature_bound, kinks

    rng = np.random.default_rng(seed)
    mf = random_mf(rng, family, scale, past)
    cuts = np.unique(np.clip(np.array([LO, HI, *kinks(mf)], dtype=float), LO, HI))
    k = min(int(where * (cuts.size - 1)), cuts.size - 2)
    p_lo, p_hi = cuts[k], cuts[k + 1]
    w = (p_hi - p_lo) * 10.0**log_width
    lo = max(p_lo + rng.uniform(0.0, 1.0) * (p_hi - p_lo - w), p_lo)
    hi = min(lo + w, p_hi)  # never an ulp past the kink
    if not w > 1e-6:
        return
    y = np.linspace(lo, hi, 2001)
    h = y[1] - y[0]
    f = membership(mf.matlab_name, mf.params, y)
    second = (f[2:] - 2 * f[1:-1] + f[:-2]) / (h * h)
    bound = float(curvature_bound(mf, np.array([lo]), np.array([hi]))[0])
    # The second difference is a mean of μ'' over [y − h, y + h] (so never above its sup), up to rounding: 4
    # rounding errors of μ, each an ulp of μ ≤ 1 plus |μ'| times an ulp of y (the grid's own rounding), over h².
    slope = np.max(np.abs(np.diff(f))) / h
    rounding = 8 * 2.3e-16 * (1.0 + slope * max(abs(lo), abs(hi), 1.0)) / (h * h)
    assert np.max(np.abs(second)) <= bound * (1 + 1e-9) + rounding, (mf, lo, hi, bound)
