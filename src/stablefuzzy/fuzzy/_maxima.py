"""mom / som / lom exactly: every maximiser of the aggregate, piece by piece.

The exact path (:mod:`stablefuzzy.fuzzy._exact`) splits the output range into pieces on which the aggregate is
smooth: the kinks of every term, the points where a term meets its level (``min`` implication) and every switch
of the largest implied set (``max`` aggregation) are piece ends. So on a piece

- with ``max`` aggregation the aggregate *is* one implied set, the largest at the piece's middle: its level h
  (clipped), h·μ (prod) or μ (min, unclipped); its maximum on the piece is a **plateau** (the whole piece, when
  the set is constant there: a clipped top, trapmf's top, gauss2mf between its centres), a **peak** in closed form
  (:func:`~stablefuzzy.fuzzy._shapes.peaks`: a Gaussian's centre, …) inside the piece, or a piece **end**;
- with ``sum`` or ``probor`` aggregation (several sets at once), and for the few families with no closed-form
  peak, a **complete search** finds every local maximum that can reach the row's maximum: on an interval
  [m − r, m + r] with M a sound bound of |g''| (from :func:`~stablefuzzy.fuzzy._shapes.curvature_bound`),
  g ≤ g(m) + r|g'(m)| + r²M/2 (an interval below the best value found is dropped) and |g'| ≥ |g'(m)| − rM (an
  interval where that is positive holds no stationary point: dropped, its ends are examined as piece ends or
  by its neighbours); the others are halved down to 1e-11 of the range, where a slope going from + to − between
  the ends is bisected to the last bit. An interval where g is linear with zero slope (to rounding) is a plateau.

The maximisers are the candidates (plateaus, peaks, piece ends) whose value is within ``_TIE`` (8 ulps,
relative) of the row's largest: equal maxima of different pieces computed along different formulas differ by
a few ulps, a genuinely lower maximum by more. Then, as MATLAB's ``defuzz`` on a fine grid (``mom`` the mean of
the sampled maximisers, ``som`` / ``lom`` the one smallest / largest in magnitude, the first — the most negative
— of equal magnitudes): mom is the mean over the plateaus weighted by their length when a plateau is among the
maximisers (in the limit of fine sampling an isolated point holds no weight beside an interval), else the mean
of the isolated maximisers; som / lom the maximiser (plateau ends, 0 inside a plateau, points) of smallest /
largest magnitude.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy import _shapes
from stablefuzzy.fuzzy._roots import bisect
from stablefuzzy.fuzzy.defuzzify import QuadratureError

if TYPE_CHECKING:
    from stablefuzzy.fuzzy._exact import _Sets

__all__ = ["maximisers"]

Array = NDArray[np.float64]
Rows = NDArray[np.int64]
#: Relative tolerance for equal maxima: 8 ulps of the peak.
_TIE = 8.0 * np.finfo(np.float64).eps
#: A piece on which the aggregate provably varies by at most this fraction of its value is a plateau: its
#: points are equal to within the tie tolerance, as a clipped top is exactly (a term 1e-24 below it beside a
#: clipped one changes no bit of the sum, and sampling sees a plateau there too).
_FLAT = _TIE
#: Search intervals narrower than this fraction of the range are final (their slope's sign change is bisected).
_W_MIN = 1e-11
_MAX_ROUNDS = 120  # halvings (w_min is reached after ≤ 37 from a piece no wider than the range)
_MAX_OPEN = 1 << 18
# Rounding margins of the bounds, as in _roots: values to 1e-13 relative, slopes to 1e-11.
_REL_V = 1e-13
_REL_S = 1e-11


def _local_aggregate(sets: _Sets, top: NDArray[np.intp] | None) -> Callable[..., tuple[Array, Array, Array]]:
    """local(rows, lo, hi, piece) → the aggregate's value and slope at the middles and a bound of |g''|.

    max: the piece's top set alone; sum: the sums; probor: g = 1 − Π(1 − v_k), g' = Σ v_k' Π_{j≠k}(1 − v_j),
    |g''| ≤ Σ M_k + Σ_{j≠k} S_j S_k with S_k = |v_k'(m)| + rM_k ≥ sup |v_k'| (every 1 − v_j is in [0, 1]).
    """

    def local(rows: Rows, lo: Array, hi: Array, piece: NDArray[np.intp]) -> tuple[Array, Array, Array]:
        v, s, bound = sets.local(rows, lo, hi)
        if top is not None:
            k = top[piece][:, None]
            return (np.take_along_axis(v, k, axis=1)[:, 0], np.take_along_axis(s, k, axis=1)[:, 0],
                    np.take_along_axis(bound, k, axis=1)[:, 0])
        if sets.aggregation == "sum":
            return v.sum(axis=1), s.sum(axis=1), bound.sum(axis=1)
        one = 1.0 - v
        total = np.prod(one, axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            others = np.where(one > 0.0, total / one, 0.0)
            g = -np.expm1(np.log1p(-v).sum(axis=1))
            sup = np.abs(s) + 0.5 * (hi - lo)[:, None] * bound
            cross = sup.sum(axis=1) ** 2 - (sup * sup).sum(axis=1)
            total_bound = bound.sum(axis=1) + np.maximum(cross, 0.0)
        # An unbounded curvature (a bell's cusp at the interval's end) makes inf − inf above: it is unbounded.
        return g, (s * others).sum(axis=1), np.where(np.isnan(total_bound), np.inf, total_bound)

    return local


def _flat(g: Array, d: Array, bound: Array, r: Array, r_min: float) -> NDArray[np.bool_]:
    """A plateau on [m − r, m + r]: g linear with zero slope to rounding, or, on an interval wider than 2·r_min,
    provably varying by at most ``_FLAT`` of its value (r|g'(m)| + r²M/2 ≤ _FLAT·g(m)).

    The width condition keeps the top of a smooth peak a point: on an interval 1e-8 wide about it a Gaussian
    varies by less than 8 ulps too, but halving about a peak must find the peak, not a plateau 1e-8 wide.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        change = r * np.abs(d) + 0.5 * r * r * bound
        return (change <= _FLAT * np.abs(g)) & ((bound == 0.0) | (r > r_min))


def _search(sets: _Sets, local: Callable[..., tuple[Array, Array, Array]], pieces: tuple, best: Array,
            w_min: float) -> tuple[tuple[Rows, Array], tuple[Rows, Array, Array]]:
    """Every local maximum inside the pieces that can reach ``best`` (updated in place): points and plateaus."""
    rows, lo, hi = pieces
    piece = np.arange(rows.size)
    finals: list[tuple[Rows, Array, Array]] = []
    flats: list[tuple[Rows, Array, Array]] = []
    for _ in range(_MAX_ROUNDS):
        if rows.size == 0:
            break
        if rows.size > _MAX_OPEN:
            break
        r = 0.5 * (hi - lo)
        g, d, bound = local(rows, lo, hi, piece)
        np.maximum.at(best, rows, g)
        with np.errstate(invalid="ignore", over="ignore"):
            upper = g + r * np.abs(d) + 0.5 * r * r * bound
            upper = np.where(np.isnan(upper), np.inf, upper)  # an unbounded interval can always hold the top
            can_top = upper * (1.0 + _REL_V) >= best[rows] * (1.0 - _TIE)
            no_turn = np.abs(d) - r * bound > _REL_S * np.abs(d)
        flat = _flat(g, d, bound, r, np.inf)  # linear pieces only: see _flat
        flats.append((rows[flat & can_top], lo[flat & can_top], hi[flat & can_top]))
        keep = can_top & ~no_turn & ~flat
        small = hi - lo <= w_min
        fin = keep & small
        finals.append((rows[fin], lo[fin], hi[fin]))
        go = keep & ~small
        rows, lo, hi, piece = rows[go], lo[go], hi[go], piece[go]
        mid = 0.5 * (lo + hi)
        rows, piece = np.concatenate((rows, rows)), np.concatenate((piece, piece))
        lo, hi = np.concatenate((lo, mid)), np.concatenate((mid, hi))
    if rows.size:
        raise QuadratureError(f"output {sets.var.name!r}: the search for the maximum did not converge "
                              f"({rows.size} intervals open) at batch index {int(rows[0])}")
    fr, flo, fhi = _joined(finals)
    turn = (sets.slope(fr, flo) > 0.0) & (sets.slope(fr, fhi) <= 0.0) if fr.size else np.zeros(0, dtype=bool)
    rr = fr[turn]  # the slope goes from + to −: a maximum inside, bisected to the last bit
    y = bisect(lambda z: sets.slope(rr, z), flo[turn], fhi[turn]) if rr.size else np.zeros(0)
    return (rr, y), _joined(flats)


def _joined(parts: list[tuple[Rows, Array, Array]]) -> tuple[Rows, Array, Array]:
    """Concatenated (rows, lo, hi) of a list of interval sets (empty arrays for none)."""
    if not parts:
        return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
    r, a, b = (np.concatenate(x) for x in zip(*parts, strict=True))
    return r.astype(np.int64), a, b


def _candidates(sets: _Sets, pieces: tuple, lo: float, hi: float) -> tuple[tuple, tuple]:
    """Points (rows, y) and plateaus (rows, a, b) that may hold a row's maximum."""
    rows, a, b = pieces
    batch = sets.levels.shape[0]
    m = 0.5 * (a + b)
    mfs = [t.mf for t in sets.var.terms]
    pr, py = [rows, rows], [a, b]  # every piece end
    every = np.arange(rows.size)
    r_min = 0.5 * _W_MIN * (hi - lo)  # pieces narrower than the search's final intervals count as points
    if sets.aggregation == "max":
        top = np.argmax(sets.values(rows, m), axis=1)
        local = _local_aggregate(sets, top)
        flat = _flat(*local(rows, a, b, every), 0.5 * (b - a), r_min)
        search = np.zeros(rows.size, dtype=bool)
        for k, t in enumerate(sets.terms):
            on = (top == k) & ~flat
            found = _shapes.peaks(mfs[t])
            if found is None:
                search |= on
                continue
            for p in found:
                inside = on & (a < p) & (p < b)
                pr.append(rows[inside])
                py.append(np.full(int(inside.sum()), p))
    else:
        local = _local_aggregate(sets, None)
        flat = _flat(*local(rows, a, b, every), 0.5 * (b - a), r_min)
        search = ~flat
    best = np.zeros(batch)
    points = (np.concatenate(pr), np.concatenate(py))
    np.maximum.at(best, points[0], sets.aggregate(*points))
    np.maximum.at(best, rows[flat], sets.aggregate(rows[flat], m[flat]))
    sel = np.flatnonzero(search)
    (sr, sy), (fr, fa, fb) = _search(sets, lambda r_, l_, h_, p_: local(r_, l_, h_, sel[p_]),
                                     (rows[sel], a[sel], b[sel]), best, _W_MIN * (hi - lo))
    points = (np.concatenate((points[0], sr)), np.concatenate((points[1], sy)))
    plateaus = (np.concatenate((rows[flat], fr)), np.concatenate((a[flat], fa)), np.concatenate((b[flat], fb)))
    return points, plateaus


def maximisers(sets: _Sets, pieces: tuple, lo: float, hi: float, method: str) -> Array:
    """mom, som or lom of every row from its smooth pieces (rows, a, b); NaN where the aggregate is 0."""
    batch = sets.levels.shape[0]
    (pr, py), (fr, fa, fb) = _candidates(sets, pieces, lo, hi)
    pv = sets.aggregate(pr, py)
    fv = sets.aggregate(fr, 0.5 * (fa + fb))
    top = np.zeros(batch)
    np.maximum.at(top, pr, pv)
    np.maximum.at(top, fr, fv)
    floor = top * (1.0 - _TIE)
    on_p = (pv >= floor[pr]) & (top[pr] > 0.0)
    on_f = (fv >= floor[fr]) & (top[fr] > 0.0)
    pr, py = pr[on_p], py[on_p]
    fr, fa, fb = fr[on_f], fa[on_f], fb[on_f]
    # A point shared by two pieces (their common end) or a peak on a piece end is one maximiser.
    order = np.lexsort((py, pr))
    pr, py = pr[order], py[order]
    new = np.concatenate((np.ones(min(pr.size, 1), dtype=bool), (pr[1:] != pr[:-1]) | (py[1:] != py[:-1])))
    pr, py = pr[new], py[new]
    out = np.full(batch, np.nan)
    if method == "mom":
        length = np.bincount(fr, weights=fb - fa, minlength=batch)
        first = np.bincount(fr, weights=0.5 * (fb - fa) * (fa + fb), minlength=batch)  # Σ (b² − a²)/2
        count = np.bincount(pr, minlength=batch)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_p = np.bincount(pr, weights=py, minlength=batch) / count
            out = np.where(length > 0.0, first / length, np.where(count > 0, mean_p, np.nan))
        return np.where(top > 0.0, out, np.nan)
    # som / lom: over plateau ends, 0 where a plateau holds it, and the points; equal magnitudes: the most negative.
    xr = np.concatenate((fr, fr, fr, pr))
    xy = np.concatenate((fa, fb, np.clip(0.0, fa, fb), py))
    key = np.abs(xy) if method == "som" else -np.abs(xy)
    pick = np.lexsort((xy, key, xr))
    first_of_row = np.concatenate((np.ones(min(pick.size, 1), dtype=bool), xr[pick][1:] != xr[pick][:-1]))
    out[xr[pick][first_of_row]] = xy[pick][first_of_row]
    return np.where(top > 0.0, out, np.nan)
