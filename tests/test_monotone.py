"""The slope enclosure of the exact centroid and the mean-value forms on it (stability.monotone).

Soundness is checked against the definition, independently of the kernel: for any two points x, y of a box,
u(y) − u(x) = ⟨ξ, y − x⟩ with ξ in the Clarke gradient somewhere between them (Lebourg), so the difference
of two exact evaluations must lie in the interval dot product of the bounds with y − x. The boxes are aimed at
the hard places: the input terms' vertices, the crossings of two memberships (where a min or a max switches
and two output heights tie) and boxes reaching beyond the input range; tightness is checked against central
differences, so bounds that were merely unbounded would fail.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from _stability_designs import SMC, default_fpd_band, dense_fpd_grid, fpd_margins
from stablefuzzy.fuzzy import FuzzySystem, LinguisticVariable, Rule, dense_partition, partition_from_centres
from stablefuzzy.fuzzy.rules import diagonal_rule_table, rules_from_table
from stablefuzzy.stability import certify_fpd
from stablefuzzy.stability.monotone import corner_lower, edge_lower, slopes, supports_slopes
from stablefuzzy.stability.slope import clipped_sector, law_sector, origin_slope, secant_floor
from test_stability import PHI, _random_fpd, _terms, random_systems


def _min_max(system: FuzzySystem) -> FuzzySystem:
    return dataclasses.replace(system, implication="min", aggregation="max")


def _critical_points(system: FuzzySystem, i: int) -> np.ndarray:
    """Where input i's memberships have kinks or cross (pairs of rising/falling pieces), in its range."""
    p = system.compiled.in_p[i, : system.inputs[i].n_terms]
    pts = list(p.ravel())
    x = np.linspace(-1.0, 1.0, 4001)
    mu = np.stack([system.inputs[i].terms[t].mf(x) for t in range(p.shape[0])])
    for a in range(mu.shape[0]):
        for b in range(a + 1, mu.shape[0]):
            d = mu[a] - mu[b]
            k = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)
            pts += list(x[k] - d[k] * (x[k + 1] - x[k]) / (d[k + 1] - d[k]))
    return np.array(pts)


def _tie_point(system: FuzzySystem, rng: np.random.Generator) -> np.ndarray:
    """A point where the two clauses of a rule have the same value (its min or max switches there, and its
    strength may tie with another rule's: two output heights)."""
    x = rng.uniform(-1.0, 1.0, system.n_inputs)
    pairs = [r for r in system.rules if sum(a is not None for a in r.antecedent) == 2]
    if not pairs:
        return x
    rule = pairs[rng.integers(len(pairs))]
    (i, ta), (j, tb) = [(k, t) for k, t in enumerate(rule.antecedent) if t is not None]
    a, b, c, d = system.compiled.in_p[i, ta]
    x[i] = rng.uniform(max(a, -1.0), min(d, 1.0)) if min(d, 1.0) > max(a, -1.0) else rng.uniform(-1.0, 1.0)
    m = float(system.inputs[i].terms[ta].mf(x[i:i + 1])[0])
    m = 1.0 - m if rule.negated[i] else m
    m = 1.0 - m if rule.negated[j] else m  # the value clause j's own membership must take
    a, b, c, d = system.compiled.in_p[j, tb]
    x[j] = a + m * (b - a) if rng.uniform() < 0.5 else d - m * (d - c)
    return x


def _strength_tie(system: FuzzySystem, rng: np.random.Generator) -> np.ndarray:
    """A point where two rules fire equally (> 0): the max of one output term's rules switches there, or the
    plateaus of two output terms trade places (their heights tie). Found along a random line by bisection."""
    n_rules = len(system.rules)
    if n_rules < 2:
        return rng.uniform(-1.0, 1.0, system.n_inputs)
    r1, r2 = rng.permutation(n_rules)[:2]
    x0, x1 = rng.uniform(-1.0, 1.0, (2, system.n_inputs))
    t = np.linspace(0.0, 1.0, 2001)

    def gap(tt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = system.firing_strengths(x0 + tt[:, None] * (x1 - x0))
        return w[:, r1] - w[:, r2], np.minimum(w[:, r1], w[:, r2])

    d, both = gap(t)
    k = np.flatnonzero((np.sign(d[:-1]) * np.sign(d[1:]) < 0) & (both[:-1] > 0))
    if k.size == 0:
        return x0
    a, b = t[k[0]], t[k[0] + 1]
    for _ in range(60):
        m = 0.5 * (a + b)
        if np.sign(gap(np.array([m]))[0][0]) == np.sign(d[k[0]]):
            a = m
        else:
            b = m
    return x0 + 0.5 * (a + b) * (x1 - x0)


def _pair_bounds(g_lo: np.ndarray, g_hi: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with np.errstate(invalid="ignore"):
        a, b = np.where(d == 0, 0.0, g_lo * d), np.where(d == 0, 0.0, g_hi * d)
    return np.minimum(a, b).sum(axis=-1), np.maximum(a, b).sum(axis=-1)


@settings(max_examples=100, deadline=None)
@given(random_systems(), st.integers(0, 2**32 - 1), st.sampled_from([1e-9, 1e-5, 1e-3, 0.05, 0.3, 1.0]),
       st.sampled_from(["uniform", "critical", "tie"]))
def test_slopes_bound_the_difference_of_any_two_points_of_the_box(system, seed, width, where) -> None:
    system = _min_max(system)
    assert supports_slopes(system)
    rng = np.random.default_rng(seed)
    if where == "critical":  # on a kink or a crossing of each input's memberships
        centre = np.array([rng.choice(_critical_points(system, i)) for i in range(system.n_inputs)])
    elif where == "tie":  # on a crossing of two inputs' memberships
        centre = _tie_point(system, rng)
    else:
        centre = rng.uniform(-1.3, 1.3, system.n_inputs)
    if where != "uniform":
        centre += rng.normal(0, width / 4, centre.shape)
    lo = centre - width * rng.uniform(0, 1, system.n_inputs)
    hi = centre + width * rng.uniform(0, 1, system.n_inputs)
    g_lo, g_hi = slopes(system, lo[None, :], hi[None, :])
    x = rng.uniform(lo, hi, (120, system.n_inputs))
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(system.n_inputs, -1).T
    x = np.vstack((x, corners, centre[None, :].clip(lo, hi)))
    y = system.evaluate(x)  # (n, n_out)
    i, j = rng.integers(0, x.shape[0], (2, 400))
    for o in range(y.shape[1]):
        b_lo, b_hi = _pair_bounds(g_lo[0, o], g_hi[0, o], x[j] - x[i])
        diff = y[j, o] - y[i, o]
        tol = 1e-10
        assert np.all(diff >= b_lo - tol) and np.all(diff <= b_hi + tol)


@st.composite
def two_clause_systems(draw) -> FuzzySystem:
    """Two inputs, every rule with both clauses (AND or OR, NOT drawn): where the ties of :func:`_tie_point` bite."""
    inputs = tuple(LinguisticVariable(f"x{i}", (-1.0, 1.0), _terms(draw, f"a{i}_", draw(st.integers(1, 3)), 0.05))
                   for i in range(2))
    out = LinguisticVariable("y", (-1.0, 1.0), _terms(draw, "b_", draw(st.integers(2, 3)), 0.05))
    rules = tuple(Rule(antecedent=(draw(st.integers(0, inputs[0].n_terms - 1)),
                                   draw(st.integers(0, inputs[1].n_terms - 1))),
                       consequent=(draw(st.integers(0, out.n_terms - 1)),),
                       negated=(draw(st.booleans()), draw(st.booleans())),
                       connective=draw(st.sampled_from(["and", "or"])), weight=draw(st.floats(0.3, 1.0)))
                  for _ in range(draw(st.integers(1, 4))))
    return FuzzySystem(inputs, (out,), rules, and_method=draw(st.sampled_from(["min", "prod"])),
                       or_method=draw(st.sampled_from(["max", "probor"])), no_fire="midpoint")


@settings(max_examples=200, deadline=None)
@given(st.one_of(two_clause_systems(), random_systems(min_width=0.05).map(_min_max)), st.integers(0, 2**32 - 1),
       st.sampled_from([1e-7, 1e-4, 1e-2]), st.sampled_from(["clauses", "strengths"]))
def test_slopes_hold_across_a_tie(system: FuzzySystem, seed: int, width: float, tie: str) -> None:
    # Along each axis through the tie the difference quotient is the mean of the slopes on both sides of it:
    # a hull that missed one side (the clause or the rule that is not the min / max there, the plateau an
    # output term loses to another) is caught.
    rng = np.random.default_rng(seed)
    centre = _tie_point(system, rng) if tie == "clauses" else _strength_tie(system, rng)
    lo, hi = centre - width / 2, centre + width / 2
    g_lo, g_hi = slopes(system, lo[None, :], hi[None, :])
    for d in (*np.eye(system.n_inputs), np.ones(system.n_inputs), rng.normal(size=system.n_inputs)):
        step = width / 2 * d
        diff = system.evaluate((centre + step)[None, :])[0] - system.evaluate((centre - step)[None, :])[0]
        for o in range(diff.size):
            b_lo, b_hi = _pair_bounds(g_lo[0, o], g_hi[0, o], 2 * step)
            assert b_lo - 1e-10 <= diff[o] <= b_hi + 1e-10


def _table1(n: int = 9, spacing: float = 1.0, centres: np.ndarray | None = None) -> FuzzySystem:
    c = np.linspace(-1.0, 1.0, n) if centres is None else centres
    out = partition_from_centres("tau", c)
    ins = tuple(dense_partition(name, n, (-1.0, 1.0), spacing=spacing) for name in ("x1", "x2"))
    return FuzzySystem(ins, (out,), rules_from_table(diagonal_rule_table(n)), name="t1")


@pytest.mark.parametrize("spacing", [1.0, 1.6])
def test_slopes_are_tight_on_small_boxes_and_hold_the_central_difference(spacing: float) -> None:
    system = _table1(spacing=spacing, centres=np.array([-1, -0.7, -0.45, -0.2, 0, 0.25, 0.5, 0.72, 1.0]))
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.95, 0.95, (400, 2))
    h = 1e-6
    g_lo, g_hi = slopes(system, x - h, x + h)
    fd = np.stack([(system.evaluate(x + h * e) - system.evaluate(x - h * e))[:, 0] / (2 * h) for e in np.eye(2)], 1)
    assert np.all(fd >= g_lo[:, 0] - 1e-6) and np.all(fd <= g_hi[:, 0] + 1e-6)
    width = (g_hi - g_lo)[:, 0].max(axis=1)
    scale = np.abs(fd).max()
    # Away from the kinks (lines where a min, a max or a piece switches: a few boxes of 400), the enclosure
    # of the gradient is of the order of the box: far below the gradient itself.
    assert np.quantile(width, 0.9) <= 1e-3 * scale


def test_corner_and_edge_forms_bound_a_known_function() -> None:
    # f(x) = x1 + 2 x2 − 0.5 x1² on [0, 1]²: ∇f = (1 − x1, 2) ∈ [0, 1] × [2, 2].
    lo, hi = np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]])
    g_lo, g_hi = np.array([[0.0, 2.0]]), np.array([[1.0, 2.0]])
    v, loss = corner_lower(g_lo, g_hi, lo, hi)
    np.testing.assert_array_equal(v, [[0.0, 0.0]])  # monotone: the least corner, no loss
    assert loss[0] == 0.0
    # On the part x1 + x2 ≥ 1 of the box, from a point on the edge: f ≥ f(v) + loss must hold at every point.
    v, loss = edge_lower(g_lo, g_hi, lo, hi, side=np.array([1.0]), edge=1.0)
    assert v.sum() == pytest.approx(1.0)

    def f(p):
        return p[:, 0] + 2 * p[:, 1] - 0.5 * p[:, 0] ** 2

    grid = np.stack(np.meshgrid(np.linspace(0, 1, 101), np.linspace(0, 1, 101)), -1).reshape(-1, 2)
    part = grid[grid.sum(axis=1) >= 1.0]
    assert f(part).min() >= f(v)[0] + loss[0] - 1e-12
    assert loss[0] <= 0.0


def _scaled(law, factor):
    return dataclasses.replace(law, output_scale=law.output_scale * factor)


def test_eq14_threshold_is_where_the_exact_margin_says() -> None:
    """The slope test decides the boxes next to the band; scaled just below the exact least margin the law
    must not be certified, just above it must be."""
    law = _random_fpd(1.0, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 1.3)
    cert = certify_fpd(SMC, law, margin=0.05)
    assert cert.verdict == "holds"
    band = default_fpd_band(SMC, law)
    r = fpd_margins(SMC, law, dense_fpd_grid(band))
    r_min = min(float(r.min()), cert.min_margin)
    below = certify_fpd(SMC, _scaled(law, 1.05 / (1 + r_min) * (1 - 1e-4)), margin=0.05)
    assert below.verdict == "violated"
    above = certify_fpd(SMC, _scaled(law, 1.05 / (1 + r_min) * (1 + 2e-2)), margin=0.05)
    assert above.verdict == "holds" and above.certified_lower_bound >= 0.05


@pytest.mark.parametrize("factor", [0.9, 1.0, 1.3])
def test_eq14_with_and_without_the_slope_test_agree(factor: float) -> None:
    law = _random_fpd(1.4, [0.5, 0.3, 0.2], [0.4, 0.4, 0.2], factor)
    fast = certify_fpd(SMC, law, margin=0.02)
    plain = certify_fpd(SMC, law, margin=0.02, slope_test=False, max_boxes=2_000_000)
    assert fast.verdict == plain.verdict
    if fast.verdict == "holds":
        assert fast.certified_lower_bound >= 0.02 and plain.certified_lower_bound >= 0.02
        assert fast.n_boxes <= plain.n_boxes


def _dense(law, s_max: float, n: int = 801) -> tuple[np.ndarray, np.ndarray]:
    g = np.linspace(-1.0, 1.0, n)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    s = x.sum(axis=1) * law.input_scale
    keep = (np.abs(s) <= s_max) & (s != 0)
    return law.torque(x[keep]), s[keep]


def _cone_distance(tau: np.ndarray, s: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """dist(τ, [α s̄, β s̄]) (the clipped sector's |ν|), written out from its definition."""
    t, a = np.sign(s) * tau, np.abs(s)
    return np.maximum(0.0, np.maximum(t - beta * a, alpha * a - t))


def test_clipped_sector_with_and_without_the_slope_test_bounds_the_dense_ripple() -> None:
    law = _random_fpd(1.4, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 1.1)
    k0 = origin_slope(law, s_max=PHI)
    tau, s = _dense(law, PHI)
    dist = _cone_distance(tau, s, 0.8 * k0, 1.3 * k0)
    fast = clipped_sector(law, alpha=0.8 * k0, beta=1.3 * k0, s_max=PHI)
    plain = clipped_sector(law, alpha=0.8 * k0, beta=1.3 * k0, s_max=PHI, slope_test=False)
    assert dist.max() <= fast.band_torque and dist.max() <= plain.band_torque
    # The supremum, nearly: the grid refined 20-fold around its 40 largest excesses.
    top = np.argsort(dist)[-40:]
    g = np.linspace(-1.0, 1.0, 801)
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    grid = grid[(np.abs(grid.sum(axis=1)) * law.input_scale <= PHI) & (grid.sum(axis=1) != 0)]
    d = np.linspace(-1.0 / 400, 1.0 / 400, 41)
    local = (grid[top][:, None, None, :] + np.stack(np.meshgrid(d, d, indexing="ij"), -1)[None]).reshape(-1, 2)
    local = local[(np.abs(local.sum(axis=1)) * law.input_scale <= PHI) & (np.abs(local) <= 1).all(axis=1)]
    sl, tl = local.sum(axis=1) * law.input_scale, law.torque(local)
    sup = _cone_distance(tl, sl, 0.8 * k0, 1.3 * k0)
    assert sup.max() <= fast.band_torque <= 1.03 * sup.max()  # nu_rtol = 2 % of an evaluated excess
    assert fast.n_boxes < plain.n_boxes


def test_law_sector_of_a_two_input_law_holds_every_dense_ratio() -> None:
    law = _random_fpd(1.4, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 1.1)
    sec = law_sector(law, s_max=PHI)
    tau, s = _dense(law, PHI)
    out = np.abs(s) >= sec.band
    r = tau[out] / s[out]
    assert sec.alpha <= r.min() and r.max() <= sec.beta
    assert np.abs(tau[~out]).max(initial=0.0) <= sec.band_torque
    lo, hi, _ = secant_floor(law, PHI)  # the grid and the band's edges: inside the proven sector
    assert sec.alpha <= lo and hi <= sec.beta
    # Not loose: the enclosures alone gave [60, 1433] N·m·s/rad here, a third and 2.3 times the dense extremes
    # (the budget ends the refinement next to the band); the slope bounds [127, 766].
    assert sec.alpha >= 0.6 * r.min() and sec.beta <= 1.3 * r.max()


@settings(max_examples=200, deadline=None)
@given(st.floats(1.0, 100.0), st.floats(0.0, 20.0), st.floats(0.05, 2.0), st.floats(-3.0, 3.0),
       st.one_of(st.just(0.0), st.floats(1e-6, 3.0)), st.booleans())
@example(1.0, 0.0, 1.0, 1e-6, 1.0, False)  # a sliver of 1e-6 beyond Φ: in the range, narrower than the grid's cells
def test_switching_law_slope_range_holds_every_difference_quotient(k1, k2, phi, a, width, at_kink) -> None:
    # τ(s̄) = sat(s̄/Φ)(K₁ + K₂|s̄|): every difference quotient over [s_lo, s_hi] lies in the slope range (mean
    # value), and the range is reached (the ends of each smooth piece): the eq. (14) slope test relies on both.
    from stablefuzzy.controllers.laws import SwitchingLaw

    law = SwitchingLaw(k1=k1, k2=k2, boundary_layer=phi)
    lo_s = phi - width / 2 if at_kink else a  # straddling the kink at Φ, or anywhere (0 and −Φ included)
    hi_s = lo_s + width
    d_lo, d_hi = law.slope_range(np.array([lo_s]), np.array([hi_s]))
    assert d_lo[0] <= d_hi[0]
    if width == 0.0:
        return
    s = np.linspace(lo_s, hi_s, 2001)
    tau = law.torque(s)
    q = np.diff(tau) / np.diff(s)
    tol = 1e-9 * (k1 / phi + k2) + 8 * np.finfo(float).eps * np.abs(tau).max() / (width / 2000)  # rounding
    assert np.all(q >= d_lo[0] - tol) and np.all(q <= d_hi[0] + tol)
    # Within a grid cell the slope moves by at most 2K₂/Φ per unit of s̄ (inside the layer): the range is reached —
    # where each smooth piece holds a few cells (a sliver beyond the kink at ±Φ is in the range, not in the grid).
    cell = width / 2000
    if all(min(k - lo_s, hi_s - k) >= 3 * cell for k in (-phi, phi) if lo_s < k < hi_s):
        reach = 4 * k2 / phi * cell + tol  # (two cells: the grid need not meet the kink)
        assert q.min() <= d_lo[0] + reach and q.max() >= d_hi[0] - reach
