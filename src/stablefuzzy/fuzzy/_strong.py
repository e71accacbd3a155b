"""Closed-form Mamdani inference for strong (Ruspini) triangular partitions — the paper's case (Table 1).

A variable is a *strong triangular partition* when its terms are triangles whose peaks c₀ < c₁ < … < c_{n−1}
are strictly increasing and each term's feet lie at the neighbouring peaks (the outer feet anywhere). Write its
*extended breakpoints* E = (a₀, c₀, c₁, …, c_{n−1}, d_{n−1}) (a₀ the left foot of the first term, d_{n−1} the
right foot of the last). On the piece [E_q, E_{q+1}], with t = (y − E_q)/(E_{q+1} − E_q), exactly two terms can
be non-zero: the one peaking at E_q falls as 1 − t and the one peaking at E_{q+1} rises as t.

Inputs: one binary search finds the piece holding x, so the (at most two) active terms of each input and their
degrees are known without evaluating the others; for a complete AND rule grid only the 2^n_in combinations of
active terms are visited (≤ 4 of the 81 Table-1 rules).

Outputs, ``max`` aggregation: merging the implied sets of one term by max is exact (max(min(h₁, μ), min(h₂, μ)) =
min(max(h₁, h₂), μ); the same for prod), so each term carries one level h. On a piece the aggregate is
g(t) = max(f_A(t), f_B(t)) with f_A = min(h_A, 1 − t), f_B = min(h_B, t) (``min`` implication; h_A(1 − t) and h_B t
for ``prod``). g is piecewise linear and every kink lies in {1 − h_A, h_B, ½, h_A, 1 − h_B} (the kinks of f_A and
f_B and the crossings falling/rising, level/rising, falling/level), respectively {h_A/(h_A + h_B)}: evaluating g
there and integrating the polyline is exact. ``sum`` aggregation (and eq. (11)'s area-weighted centres) is linear
in the sets: the sum of each implied triangle's closed-form moments.

Kernels raise :class:`KernelRefused` where the checked path must take over to report the culprit (a non-finite
input, a wrong shape, nothing fired under ``no_fire="raise"``); the other no-fire policies are applied in the
kernel. So the fast path costs no Python-side check.

Packed layout (built by :func:`strong_layout`): ``it`` int64 = header (n_in, n_out, max_in, max_out, n_rules,
aggregation 0 max / 1 sum, and_prod, imp_prod, fill 0/1, n_grid), then in_n (n_in), in_term (n_in, max_in; the
term at each sorted position), strides (n_in), grid (n_grid), con (n_rules, n_out), out_n (n_out), out_pos
(n_out, max_out; the sorted position of each term); ``fl`` float64 = in_rng (n_in, 2), in_e (n_in, max_in + 2),
wt (n_rules), out_rng (n_out, 2), out_e (n_out, max_out + 2), fill (n_out).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba as nb
import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy._pl_integrate import _segment_moments
from stablefuzzy.fuzzy.membership import TriMF

if TYPE_CHECKING:
    from stablefuzzy.fuzzy.partitions import LinguisticVariable
    from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["KernelRefused", "strong_breakpoints", "strong_layout", "strong_one", "strong_parallel", "strong_serial"]

_HEAD = 10


class KernelRefused(Exception):
    """The kernel cannot return a value here; the checked Python path takes over and names the culprit."""


def strong_breakpoints(var: LinguisticVariable) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """Extended breakpoints E and the term at each sorted position, or None if ``var`` is not a strong partition."""
    if not var.terms or not all(type(t.mf) is TriMF for t in var.terms):
        return None
    p = np.array([t.mf.params for t in var.terms])
    order = np.argsort(p[:, 1], kind="stable")
    a, c, d = p[order, 0], p[order, 1], p[order, 2]
    if np.any(np.diff(c) <= 0) or np.any(a[1:] != c[:-1]) or np.any(d[:-1] != c[1:]):
        return None
    return np.concatenate(([a[0]], c, [d[-1]])), order.astype(np.int64)


def strong_layout(system: FuzzySystem, grid: NDArray[np.int64], strides: NDArray[np.int64]) -> tuple | None:
    """The packed arrays ``(fl, it)`` of the closed-form kernel, or None when ``system`` does not qualify.

    Qualifies: Mamdani, centroid or area-weighted, max or sum aggregation, every input and output a strong
    triangular partition, rules a complete AND grid (``grid`` non-empty).
    """
    if system.kind != "mamdani" or system.defuzzification not in ("centroid", "area_weighted") or grid.size == 0:
        return None
    agg = 1 if (system.aggregation == "sum" or system.defuzzification == "area_weighted") else 0
    if system.aggregation == "probor" and agg == 0:
        return None
    found_in = [strong_breakpoints(v) for v in system.inputs]
    found_out = [strong_breakpoints(v) for v in system.outputs]
    ins = [b for b in found_in if b is not None]
    outs = [b for b in found_out if b is not None]
    if len(ins) < len(found_in) or len(outs) < len(found_out):
        return None
    n_in, n_out, n_rules = len(ins), len(outs), len(system.rules)
    max_in = max(v.n_terms for v in system.inputs)
    max_out = max(v.n_terms for v in system.outputs)
    in_e = np.zeros((n_in, max_in + 2))
    in_term = np.zeros((n_in, max_in), dtype=np.int64)
    for i, (e, order) in enumerate(ins):
        in_e[i, : e.size] = e
        in_term[i, : order.size] = order
    out_e = np.zeros((n_out, max_out + 2))
    out_pos = np.zeros((n_out, max_out), dtype=np.int64)
    for o, (e, order) in enumerate(outs):
        out_e[o, : e.size] = e
        out_pos[o, order] = np.arange(order.size)
    con = np.array([[-1 if c is None else c for c in r.consequent] for r in system.rules], dtype=np.int64)
    if isinstance(system.no_fire, str):  # "raise" (the checked path raises) or "midpoint"
        fill_on, fill = int(system.no_fire == "midpoint"), np.array([sum(v.range) / 2 for v in system.outputs])
    else:
        fill_on, fill = 1, np.full(n_out, float(system.no_fire))
    head = [n_in, n_out, max_in, max_out, n_rules, agg, int(system.and_method == "prod"),
            int(system.implication == "prod"), fill_on, grid.size]
    it = np.concatenate([np.asarray(head, dtype=np.int64), [v.n_terms for v in system.inputs], in_term.ravel(),
                         strides, grid, con.ravel(), [v.n_terms for v in system.outputs], out_pos.ravel()])
    fl = np.concatenate([np.ravel([v.range for v in system.inputs]), in_e.ravel(),
                         [r.weight for r in system.rules], np.ravel([v.range for v in system.outputs]),
                         out_e.ravel(), fill])
    return np.ascontiguousarray(fl, dtype=np.float64), np.ascontiguousarray(it, dtype=np.int64)


@nb.njit(cache=True, inline="always")
def _unpack(fl, it):
    n_in, n_out, max_in, max_out, n_rules, n_grid = it[0], it[1], it[2], it[3], it[4], it[9]
    j = _HEAD
    in_n = it[j : j + n_in]
    j += n_in
    in_term = it[j : j + n_in * max_in].reshape((n_in, max_in))
    j += n_in * max_in
    strides = it[j : j + n_in]
    j += n_in
    grid = it[j : j + n_grid]
    j += n_grid
    con = it[j : j + n_rules * n_out].reshape((n_rules, n_out))
    j += n_rules * n_out
    out_n = it[j : j + n_out]
    j += n_out
    out_pos = it[j : j + n_out * max_out].reshape((n_out, max_out))
    k = 0
    in_rng = fl[k : k + 2 * n_in].reshape((n_in, 2))
    k += 2 * n_in
    in_e = fl[k : k + n_in * (max_in + 2)].reshape((n_in, max_in + 2))
    k += n_in * (max_in + 2)
    wt = fl[k : k + n_rules]
    k += n_rules
    out_rng = fl[k : k + 2 * n_out].reshape((n_out, 2))
    k += 2 * n_out
    out_e = fl[k : k + n_out * (max_out + 2)].reshape((n_out, max_out + 2))
    k += n_out * (max_out + 2)
    fill = fl[k : k + n_out]
    return in_n, in_term, strides, grid, con, out_n, out_pos, in_rng, in_e, wt, out_rng, out_e, fill


@nb.njit(cache=True, inline="always")
def _g(t, ha, hb, imp_prod):
    """The aggregate max(f_A, f_B) on a piece, at t ∈ [0, 1]."""
    if imp_prod:
        fa = ha * (1.0 - t)
        fb = hb * t
    else:
        fa = min(ha, 1.0 - t)
        fb = min(hb, t)
    return max(fa, fb)


@nb.njit(cache=True, inline="always")
def _seg(t0, t1, ha, hb, imp_prod):
    """∫g dt and ∫t·g dt over [t0, t1], where g is linear."""
    g0 = _g(t0, ha, hb, imp_prod)
    g1 = _g(t1, ha, hb, imp_prod)
    dt = t1 - t0
    return 0.5 * dt * (g0 + g1), dt / 6.0 * (t0 * (2.0 * g0 + g1) + t1 * (g0 + 2.0 * g1))


@nb.njit(cache=True, inline="always")
def _piece(e0, e1, ha, hb, imp_prod, lo, hi):
    """∫g and ∫y·g over [e0, e1] ∩ [lo, hi] of the max-aggregate of two neighbouring terms (exact).

    f_A falls and f_B rises, so g = f_A before their crossing t* and f_B after it. ``min`` implication:
    t* = h_A if h_A ≤ min(h_B, ½), 1 − h_B if h_B ≤ min(h_A, ½), else ½; f_A has its kink at 1 − h_A and f_B
    at h_B, so g is linear between tl ≤ min(1 − h_A, t*) ≤ t* ≤ max(h_B, t*) ≤ th (each clamped to [tl, th],
    the part of the piece inside the range) — sorted by construction, no branch on the data. ``prod``:
    t* = h_A/(h_A + h_B), g linear on both sides.
    """
    w = e1 - e0
    if w <= 0.0 or (ha <= 0.0 and hb <= 0.0):
        return 0.0, 0.0
    tl = max(0.0, (lo - e0) / w)
    th = min(1.0, (hi - e0) / w)
    if th <= tl:
        return 0.0, 0.0
    if imp_prod:
        ts = min(max(ha / (ha + hb), tl), th)
        a1, m1 = _seg(tl, ts, ha, hb, imp_prod)
        a2, m2 = _seg(ts, th, ha, hb, imp_prod)
        area = a1 + a2
        mom = m1 + m2
    else:
        if ha <= min(hb, 0.5):
            tc = ha
        elif hb <= min(ha, 0.5):
            tc = 1.0 - hb
        else:
            tc = 0.5
        p2 = min(max(tc, tl), th)
        p1 = min(max(min(1.0 - ha, tc), tl), th)
        p3 = min(max(max(hb, tc), tl), th)
        a1, m1 = _seg(tl, p1, ha, hb, imp_prod)
        a2, m2 = _seg(p1, p2, ha, hb, imp_prod)
        a3, m3 = _seg(p2, p3, ha, hb, imp_prod)
        a4, m4 = _seg(p3, th, ha, hb, imp_prod)
        area = a1 + a2 + a3 + a4
        mom = m1 + m2 + m3 + m4
    return w * area, w * (e0 * area + w * mom)


@nb.njit(cache=True, inline="always")
def _triangle_moments(a, b, c, h, imp_prod, lo, hi):
    """∫ and ∫y over [lo, hi] of the triangle (a, b, c) implied at level h."""
    if imp_prod or h >= 1.0:
        x1 = b
        x2 = b
    else:
        x1 = a + h * (b - a)
        x2 = c - h * (c - b)
    a1, m1 = _segment_moments(a, 0.0, x1, h, lo, hi)
    a2, m2 = _segment_moments(x1, h, x2, h, lo, hi)
    a3, m3 = _segment_moments(x2, h, c, 0.0, lo, hi)
    return a1 + a2 + a3, m1 + m2 + m3


@nb.njit(cache=True, inline="always")
def _active(x, e, i, n):
    """The piece s of input i holding x (E[s] ≤ x ≤ E[s+1]) and the degrees there of the terms at sorted
    positions s − 1 (falling) and s (rising); s = −1 when x lies outside the terms' support."""
    if x < e[i, 0] or x > e[i, n + 1]:
        return -1, 0.0, 0.0
    s = 0  # the largest s ≤ n with e[s] ≤ x: branch-free binary search
    step = 1
    while step * 2 <= n:
        step *= 2
    while step > 0:
        mid = s + step
        s = mid if (mid <= n and e[i, mid] <= x) else s
        step >>= 1
    w = e[i, s + 1] - e[i, s]
    if w > 0.0:
        return s, (e[i, s + 1] - x) / w, (x - e[i, s]) / w
    return s, 1.0, 1.0


@nb.njit(cache=True)
def _scratch(it):
    n_in, n_out, max_out = it[0], it[1], it[3]
    return (np.empty((n_in, 2)), np.empty((n_in, 2), dtype=np.int64), np.empty(n_in, dtype=np.int64),
            np.zeros((n_out, max_out + 2)), np.empty((n_out, 2)), np.empty(n_out, dtype=np.int64),
            np.empty(n_out, dtype=np.int64))


@nb.njit(cache=True)
def _rows(x, out, start, stop, fl, it):
    """Evaluate rows start … stop − 1 of x into out; returns 0, or 1 where the checked path must take over.

    One function body for the whole loop (no arrays passed per row: that would cost reference counting).
    ``lev[o, 1 + p]`` is the level of sorted output position p and is zero between rows; lev[o, 0] and
    lev[o, 1 + n] stay 0 (the positions beyond the ends).
    """
    in_n, in_term, strides, grid, con, out_n, out_pos, in_rng, in_e, wt, out_rng, out_e, fill = _unpack(fl, it)
    deg, tix, nact, lev, sacc, pmin, pmax = _scratch(it)
    n_in, n_out, agg, and_prod, imp_prod, fill_on = it[0], it[1], it[5], it[6] != 0, it[7] != 0, it[8] != 0
    status = 0
    for b in range(start, stop):
        bad = False
        for i in range(n_in):
            x0 = x[b, i]
            if not x0 - x0 == 0.0:  # nan or ±inf
                bad = True
            xi = min(max(x0, in_rng[i, 0]), in_rng[i, 1])
            s, fall, rise = _active(xi, in_e, i, in_n[i])
            m = 0
            if s >= 1 and fall > 0.0:
                deg[i, m] = fall
                tix[i, m] = in_term[i, s - 1]
                m += 1
            if 0 <= s < in_n[i] and rise > 0.0:
                deg[i, m] = rise
                tix[i, m] = in_term[i, s]
                m += 1
            nact[i] = m
        if bad:
            status = 1
            continue
        for o in range(n_out):
            sacc[o, 0] = 0.0
            sacc[o, 1] = 0.0
            pmin[o] = out_n[o]
            pmax[o] = -1
        for combo in range(1 << n_in):  # ≤ 2 active terms per input: one bit each
            idx = 0
            h = 1.0
            for i in range(n_in):
                k = (combo >> i) & 1
                if k >= nact[i]:
                    h = -1.0
                    break
                idx += tix[i, k] * strides[i]
                v = deg[i, k]
                h = h * v if and_prod else min(h, v)
            if h < 0.0 or grid[idx] < 0:
                continue
            r = grid[idx]
            h *= wt[r]
            if h <= 0.0:
                continue
            for o in range(n_out):
                t = con[r, o]
                if t < 0:
                    continue
                p = out_pos[o, t]
                if agg == 1:
                    a, mm = _triangle_moments(out_e[o, p], out_e[o, p + 1], out_e[o, p + 2], h, imp_prod,
                                              out_rng[o, 0], out_rng[o, 1])
                    sacc[o, 0] += a
                    sacc[o, 1] += mm
                else:
                    lev[o, 1 + p] = max(lev[o, 1 + p], h)
                    pmin[o] = min(pmin[o], p)
                    pmax[o] = max(pmax[o], p)
        for o in range(n_out):
            area = sacc[o, 0]
            mom = sacc[o, 1]
            # max: piece q lies between E[q] and E[q+1] (the terms at positions q − 1 and q); only the pieces
            # next to a touched position can be non-zero.
            for q in range(pmin[o], pmax[o] + 2):
                a, mm = _piece(out_e[o, q], out_e[o, q + 1], lev[o, q], lev[o, 1 + q], imp_prod,
                               out_rng[o, 0], out_rng[o, 1])
                area += a
                mom += mm
            for p in range(pmin[o], pmax[o] + 1):
                lev[o, 1 + p] = 0.0
            if area > 0.0:
                out[b, o] = mom / area
            elif fill_on:
                out[b, o] = fill[o]
            else:
                status = 1
    return status


@nb.njit(cache=True)
def strong_one(x, fl, it):
    """One evaluation: x (n_in,) → (n_out,)."""
    if x.shape[0] != it[0]:
        raise KernelRefused("shape")
    out = np.empty((1, it[1]))
    if _rows(x.reshape((1, x.shape[0])), out, 0, 1, fl, it):
        raise KernelRefused("checked path")
    return out[0]


@nb.njit(cache=True)
def strong_serial(x, fl, it):
    """A batch on one thread: x (batch, n_in) → (batch, n_out)."""
    if x.shape[1] != it[0]:
        raise KernelRefused("shape")
    out = np.empty((x.shape[0], it[1]))
    if _rows(x, out, 0, x.shape[0], fl, it):
        raise KernelRefused("checked path")
    return out


@nb.njit(cache=True, parallel=True)
def strong_parallel(x, fl, it, n_chunks):
    """As :func:`strong_serial`, the batch split into ``n_chunks`` chunks run on the available threads."""
    if x.shape[1] != it[0]:
        raise KernelRefused("shape")
    batch = x.shape[0]
    out = np.empty((batch, it[1]))
    n_chunks = max(1, min(batch, n_chunks))
    size = (batch + n_chunks - 1) // n_chunks
    status = np.zeros(n_chunks, dtype=np.int64)
    for ch in nb.prange(n_chunks):
        start = ch * size
        status[ch] = _rows(x, out, start, min(batch, start + size), fl, it)
    if status.any():
        raise KernelRefused("checked path")
    return out
