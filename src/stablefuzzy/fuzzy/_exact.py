"""Exact defuzzification for any membership family: split where the aggregate is not smooth, then integrate.

For each batch row and output the output range is split at every point where the aggregated set may fail to be
analytic:

1. the kinks of every term of the output (:func:`~stablefuzzy.fuzzy._shapes.kinks`), and cuts on each curved
   term's own scale (:func:`~stablefuzzy.fuzzy._shapes.landmarks`: its centre and c ± s·2^k), so that no
   quadrature interval is wide enough for a narrow term to fall between its nodes;
2. with ``min`` implication, where each implied term meets its firing level: μ(y) = α, in closed form
   (:func:`~stablefuzzy.fuzzy._shapes.level_points`), or, where the family has no closed form for its
   parameters, every root of μ − α by the complete root isolation of :mod:`stablefuzzy.fuzzy._roots`;
3. with ``max`` aggregation, every point where the largest implied set changes: every root of v_j − v_k of the
   pairs that can be on top, by the same isolation (subdivision until a curvature bound proves "no root" or
   "monotone", then a sign test; tangencies become breakpoints 1e-11 of the range apart).
   (``sum`` and ``probor`` are analytic functions of analytic sets: their crossings are no kinks.)

Each piece is then analytic and is integrated by adaptive Gauss–Kronrod (7–15) until |K15 − G7| of ∫μ and of
∫(y − m)μ is below ``quad_tol`` times (the row's area × the piece's share of the range + the piece's own area)
(times the range for the moment): the errors add up to ≤ 2·quad_tol·area, the centroid is good to ≈ 4·quad_tol
of the range (the estimate |K15 − G7| is pessimistic for analytic integrands; the Kronrod value is far better).
An interval ending at a bell's cusp (gbellmf with |b| < 1, :func:`~stablefuzzy.fuzzy._shapes.cusps`), whose
error shrinks only as L^(1 + 2b), gets a fixed share of the budget instead, and intervals within 1e-9 of the
range of a cusp a share in proportion to their width in that zone (together ≤ ¾·quad_tol × the row's area).
A row that has not converged after the last round raises
:class:`~stablefuzzy.fuzzy.defuzzify.QuadratureError` — never a silent unconverged value.

From the converged pieces: **centroid** ∫yμ/∫μ; **bisector** the smallest y with ∫_lo^y μ = ½∫μ (Newton's
method with bisection safeguard inside the piece where the half is reached, ∫ on it by Gauss–Kronrod);
**mom / som / lom** from the smooth pieces directly (no integral): every maximiser, in closed form where the
family has one and by a complete search bounded by the curvature otherwise (:mod:`stablefuzzy.fuzzy._maxima`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy import _shapes
from stablefuzzy.fuzzy._maxima import maximisers
from stablefuzzy.fuzzy._roots import isolate
from stablefuzzy.fuzzy.defuzzify import QuadratureError, gauss_kronrod_15
from stablefuzzy.fuzzy.membership import MembershipFunction

if TYPE_CHECKING:
    from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["exact_defuzzify"]

Array = NDArray[np.float64]
#: Undecided intervals narrower than this fraction of the range count as tangencies (see _roots): the slope jump
#: of the aggregate there is ≤ (M_j + M_k)·w, so the quadrature error of a piece of width w about it is
#: ≈ (M_j + M_k)·w³ ≤ 1e-33·M·range³: nothing.
_W_MIN = 1e-11
#: Pairs whose sets stay below this fraction of the row's largest sampled value are skipped: a missed switch there
#: moves ∫μ by less than 1e-25 · max μ · range.
_FLOOR = 1e-25
_ONE_PAIR = (np.array([0], dtype=np.intp), np.array([1], dtype=np.intp))
_MAX_ROUNDS = 60  # Gauss–Kronrod bisection rounds
#: Half-width (a fraction of the range) of the zone about a bell's cusp where the error budget is spread over the
#: zone instead of the range: so close to the cusp the bell is so steep (μ' ∝ |y − c|^(2b − 1)) that the rounding of
#: the nodes' positions alone keeps |K15 − G7| above an error budget in proportion to the interval's width.
_CUSP_ZONE = 1e-9
_MAX_OPEN = 1 << 18  # open intervals at once (a tolerance that cannot be met must not exhaust memory)


class _Sets:
    """The implied sets of one output for every batch row: rule columns, their terms, levels (batch, n)."""

    def __init__(self, system: FuzzySystem, firing: Array, output: int, aggregation: str) -> None:
        con = system.compiled.con[:, output]
        on = np.flatnonzero(con >= 0)
        self.var = system.outputs[output]
        self.terms = con[on]
        self.levels = firing[:, on]
        self.prod = system.implication == "prod"
        self.aggregation = aggregation
        if aggregation == "max" and on.size:  # max of sets of one function is that function at the largest level
            mfs = [t.mf for t in self.var.terms]
            first = {t: next(u for u in range(len(mfs)) if mfs[u] == mfs[t]) for t in np.unique(self.terms)}
            key = np.array([first[int(t)] for t in self.terms])  # equal functions (under any name) merge too
            uniq, inv = np.unique(key, return_inverse=True)
            merged = np.zeros((firing.shape[0], uniq.size))
            np.maximum.at(merged.T, inv, self.levels.T)
            self.terms, self.levels = uniq, merged

    def values(self, rows: NDArray[np.int64], y: Array) -> Array:
        """Implied set values at points y (P,) of rows (P,): shape (P, n_sets)."""
        mu = self.var.membership(y)[:, self.terms]
        h = self.levels[rows]
        return h * mu if self.prod else np.minimum(h, mu)

    def local(self, rows: NDArray[np.int64], lo: Array, hi: Array) -> tuple[Array, Array, Array]:
        """At the middles of [lo, hi] (inside pieces): the sets' values, slopes and bounds of |v''| on [lo, hi]."""
        m = 0.5 * (lo + hi)
        mfs = [t.mf for t in self.var.terms]
        mu = self.var.membership(m)[:, self.terms]
        dmu = np.stack([_shapes.derivative(mfs[t], m) for t in self.terms], axis=1)
        bound = np.stack([_shapes.curvature_bound(mfs[t], lo, hi) for t in self.terms], axis=1)
        h = self.levels[rows]
        if self.prod:
            with np.errstate(invalid="ignore"):
                return h * mu, h * dmu, np.where(h > 0.0, h * bound, 0.0)
        clipped = mu >= h  # inside a piece an implied set is its level throughout or its term throughout
        return np.minimum(h, mu), np.where(clipped, 0.0, dmu), np.where(clipped, 0.0, bound)

    def aggregate(self, rows: NDArray[np.int64], y: Array) -> Array:
        """The aggregated set at points y of rows: shape (P,)."""
        v = self.values(rows, y)
        if self.aggregation == "sum":
            return v.sum(axis=1)
        if self.aggregation == "probor":  # 1 − Π(1 − v) without cancellation where every v is small
            with np.errstate(divide="ignore"):
                return -np.expm1(np.log1p(-v).sum(axis=1))
        return v.max(axis=1, initial=0.0)

    def slope(self, rows: NDArray[np.int64], y: Array) -> Array:
        """d/dy of the aggregate at y inside smooth pieces (max: the slope of the top set)."""
        mfs = [t.mf for t in self.var.terms]
        mu = self.var.membership(y)[:, self.terms]
        dmu = np.stack([_shapes.derivative(mfs[t], y) for t in self.terms], axis=1)
        h = self.levels[rows]
        v, dv = (h * mu, h * dmu) if self.prod else (np.minimum(h, mu), np.where(mu < h, dmu, 0.0))
        if self.aggregation == "sum":
            return dv.sum(axis=1)
        if self.aggregation == "probor":
            one = 1.0 - v
            total = np.prod(one, axis=1, keepdims=True)
            with np.errstate(divide="ignore", invalid="ignore"):
                others = np.where(one > 0.0, total / one, 0.0)
            return (dv * others).sum(axis=1)
        return np.take_along_axis(dv, np.argmax(v, axis=1)[:, None], axis=1)[:, 0]


def _pieces(rows: NDArray[np.int64], x: Array, lo: float, hi: float, batch: int) -> tuple:
    """Sorted distinct breakpoints per row (range ends added, clipped to the range) → pieces (rows, a, b)."""
    keep = np.isfinite(x) & (x > lo) & (x < hi)
    rows = np.concatenate((rows[keep], np.arange(batch), np.arange(batch)))
    x = np.concatenate((x[keep], np.full(batch, lo), np.full(batch, hi)))
    order = np.lexsort((x, rows))
    rows, x = rows[order], x[order]
    same = (rows[1:] == rows[:-1]) & (x[1:] > x[:-1])
    return rows[:-1][same], x[:-1][same], x[1:][same]


def _level_breakpoints(sets: _Sets, lo: float, hi: float) -> tuple[NDArray[np.int64], Array]:
    """Kinks of the terms and, for min implication, the points where each term meets its level."""
    batch = sets.levels.shape[0]
    rows_out, x_out = [], []
    mfs = [t.mf for t in sets.var.terms]
    for t in np.unique(sets.terms):  # kinks, and cuts on each curved term's own scale (see _shapes.landmarks)
        k = np.concatenate((np.array(_shapes.kinks(mfs[t]), dtype=np.float64), _shapes.landmarks(mfs[t], lo, hi)))
        rows_out.append(np.repeat(np.arange(batch), k.size))
        x_out.append(np.tile(k, batch))
    if sets.prod:
        return np.concatenate(rows_out), np.concatenate(x_out)
    numeric = []
    for j, t in enumerate(sets.terms):
        r = np.flatnonzero((sets.levels[:, j] > 0.0) & (sets.levels[:, j] < 1.0))
        if r.size == 0:
            continue
        pts = _shapes.level_points(mfs[t], sets.levels[r, j])
        if pts is None:
            numeric.append((j, t, r))
            continue
        rows_out.append(np.repeat(r, pts.shape[1]))
        x_out.append(pts.ravel())
    width = hi - lo
    for j, t, r in numeric:  # every root of μ − h on the pieces between the kinks (and earlier level points)
        prow, pa, pb = _pieces(np.concatenate(rows_out), np.concatenate(x_out), lo, hi, batch)
        sel = np.isin(prow, r)
        lev, mf = sets.levels[:, j], mfs[t]

        def local(rr: NDArray[np.int64], a: Array, b: Array, mf: MembershipFunction = mf, lev: Array = lev) -> tuple:
            m = 0.5 * (a + b)
            zero = np.zeros_like(m)
            bound = _shapes.curvature_bound(mf, a, b)
            return (np.stack((mf(m), lev[rr]), axis=1), np.stack((_shapes.derivative(mf, m), zero), axis=1),
                    np.stack((bound, zero), axis=1))

        def at(rr: NDArray[np.int64], y: Array, mf: MembershipFunction = mf, lev: Array = lev) -> Array:
            return np.stack((mf(y), lev[rr]), axis=1)

        rr, xx = isolate(local, at, prow[sel], pa[sel], pb[sel], _ONE_PAIR, prune=False, w_min=_W_MIN * width,
                         floor=np.zeros(batch), what=f"output {sets.var.name!r}: where term {t + 1} meets its level")
        rows_out.append(rr)
        x_out.append(xx)
    return np.concatenate(rows_out), np.concatenate(x_out)


def _split(sets: _Sets, lo: float, hi: float) -> tuple[NDArray[np.int64], Array, Array]:
    """The analytic pieces (rows, a, b) of every row's aggregate over [lo, hi]."""
    batch = sets.levels.shape[0]
    rows, x = _level_breakpoints(sets, lo, hi)
    prow, pa, pb = _pieces(rows, x, lo, hi, batch)
    n = sets.terms.size
    if sets.aggregation == "max" and n > 1:  # every switch of the largest set: complete by the curvature bounds
        j, k = np.triu_indices(n, 1)
        m = 0.5 * (pa + pb)
        peak = np.zeros(batch)  # a lower bound of each row's largest value (its samples), for the floor
        for y in (pa, m, pb):
            np.maximum.at(peak, prow, sets.aggregate(prow, y))
        crow, cx = isolate(sets.local, sets.values, prow, pa, pb, (j, k), prune=True, w_min=_W_MIN * (hi - lo),
                           floor=_FLOOR * peak, what=f"output {sets.var.name!r}: crossings")
        if cx.size:
            prow, pa, pb = _pieces(np.concatenate((rows, crow)), np.concatenate((x, cx)), lo, hi, batch)
    return prow, pa, pb


def _integrate(sets: _Sets, pieces: tuple, lo: float, hi: float, quad_tol: float) -> tuple:
    """Adaptive Gauss–Kronrod on the pieces → accepted intervals (rows, a, b, area, moment about the middle)."""
    rows, a, b = pieces
    batch = sets.levels.shape[0]
    width, mid = hi - lo, 0.5 * (lo + hi)
    cusps = _shapes.cusps([sets.var.terms[t].mf for t in np.unique(sets.terms)])
    cusps = cusps[(cusps > lo) & (cusps < hi)]
    # Budgets at a cusp (see the module docstring), each a part of quad_tol × the row's area: an interval ending
    # at one, ¼ split among the cusps (one such interval is accepted per side: ≤ ½ in all); an interval in the
    # zone of ±_CUSP_ZONE·width about one, in proportion to its overlap with the zone (≤ ¼ in all). So the errors
    # add up to ≤ 2.75·quad_tol·area.
    n_cusps = max(cusps.size, 1)
    zone = _CUSP_ZONE * width
    done: list[tuple] = []
    accepted = np.zeros(batch)
    scale = np.zeros(batch)
    for _ in range(_MAX_ROUNDS):
        ka, ga, km, gm = gauss_kronrod_15(lambda y, r: sets.aggregate(r, y), rows, a, b, mid)
        # Tolerance relative to each row's area (best estimate so far) and to each interval's own area.
        scale = np.maximum(scale, accepted + np.bincount(rows, weights=ka, minlength=batch))
        # Each interval may err by quad_tol × (its share of the row's area by width + its own area): the sum stays
        # ≤ 2·quad_tol·area, and an interval holding most of the area in a sliver of the range (a narrow term)
        # is not asked for more than its own rounding allows.
        allowed = quad_tol * (scale[rows] * (b - a) / width + np.abs(ka))
        if cusps.size:
            ends = np.isin(a, cusps) | np.isin(b, cusps)
            inside = np.clip(np.minimum(b[:, None], cusps + zone) - np.maximum(a[:, None], cusps - zone), 0.0, None)
            cusp_allowed = quad_tol * scale[rows] * np.where(ends, 0.25 / n_cusps, 0.0) + quad_tol * scale[rows] * (
                inside.sum(axis=1) / (8.0 * n_cusps * zone))
            allowed = np.maximum(allowed, cusp_allowed)
        ok = (np.abs(ka - ga) <= allowed) & (np.abs(km - gm) <= allowed * width)
        done.append((rows[ok], a[ok], b[ok], ka[ok], km[ok]))
        accepted += np.bincount(rows[ok], weights=ka[ok], minlength=batch)
        if ok.all():
            break
        rows, a, b = rows[~ok], a[~ok], b[~ok]
        if rows.size > _MAX_OPEN or np.min(b - a) <= 1e-14 * width:
            break
        c = 0.5 * (a + b)
        rows, a, b = np.concatenate((rows, rows)), np.concatenate((a, c)), np.concatenate((c, b))
    if not ok.all():
        raise QuadratureError(
            f"output {sets.var.name!r}: adaptive Gauss–Kronrod did not reach quad_tol={quad_tol:g} (bisected to "
            f"{np.min(b - a):.3g} wide, {rows.size} intervals open) at batch index {int(rows[0])} "
            f"(first of {np.unique(rows).size} rows)"
        )
    return tuple(np.concatenate(parts) for parts in zip(*done, strict=True))


def _bisector(sets: _Sets, acc: tuple, batch: int) -> Array:
    """The smallest y with ∫_lo^y μ = ½ ∫μ, per row (NaN where the area is 0)."""
    rows, a, b, area, _ = acc
    order = np.lexsort((a, rows))
    rows, a, b, area = rows[order], a[order], b[order], area[order]
    total = np.bincount(rows, weights=area, minlength=batch)
    start = np.concatenate(([0], np.flatnonzero(rows[1:] != rows[:-1]) + 1))
    rank = np.arange(rows.size) - np.repeat(start, np.diff(np.append(start, rows.size)))
    padded = np.zeros((batch, int(rank.max()) + 1))
    padded[rows, rank] = area
    incl = np.cumsum(padded, axis=1)[rows, rank]  # the row's area up to the end of each interval (per row)
    before = incl - area
    half = 0.5 * total
    # The first interval of positive area whose end reaches half the row's area (the last one if rounding
    # leaves the running sum a hair below half).
    pos = area > 0.0
    key = np.where(pos & (incl >= half[rows]), 0, np.where(pos, 1, 2))
    pick = np.lexsort((np.where(key == 1, -np.arange(rows.size), np.arange(rows.size)), key, rows))
    first = pick[np.concatenate(([True], rows[pick][1:] != rows[pick][:-1]))]
    idx = first[key[first] < 2]
    r, lo_, hi_, target = rows[idx], a[idx], b[idx], half[rows[idx]] - before[idx]
    left, right = lo_.copy(), hi_.copy()
    y = 0.5 * (left + right)
    for _ in range(60):
        f = gauss_kronrod_15(lambda z, rr: sets.aggregate(rr, z), r, lo_, y, 0.0)[0] - target
        left, right = np.where(f < 0.0, y, left), np.where(f < 0.0, right, y)
        mu = sets.aggregate(r, y)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = y - f / mu
        inside = (newton > left) & (newton < right)
        y_new = np.where(inside, newton, 0.5 * (left + right))
        if np.all(y_new == y):
            break
        y = y_new
    out = np.full(batch, np.nan)
    out[r] = y
    return out


def exact_defuzzify(system: FuzzySystem, firing: Array, output: int, method: str, quad_tol: float) -> Array:
    """Exact centroid / area-weighted / bisector / mom / som / lom of one Mamdani output, per batch row.

    ``firing`` (batch, n_rules) are the weighted firing strengths; NaN where nothing fired (area 0).
    """
    aggregation = "sum" if method == "area_weighted" else system.aggregation
    sets = _Sets(system, firing, output, aggregation)
    batch = firing.shape[0]
    if sets.terms.size == 0:
        return np.full(batch, np.nan)
    lo, hi = system.outputs[output].range
    pieces = _split(sets, lo, hi)
    if method in ("mom", "som", "lom"):  # from the smooth pieces themselves: no integral needed
        return maximisers(sets, pieces, lo, hi, method)
    acc = _integrate(sets, pieces, lo, hi, quad_tol)
    if method in ("centroid", "area_weighted"):
        area = np.bincount(acc[0], weights=acc[3], minlength=batch)
        moment = np.bincount(acc[0], weights=acc[4], minlength=batch)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(area > 0.0, 0.5 * (lo + hi) + moment / area, np.nan)
    return _bisector(sets, acc, batch)
