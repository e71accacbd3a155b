"""Closed-form Mamdani inference for strong (Ruspini) triangular partitions — the paper's case (Table 1).

A variable is a *strong triangular partition* when its terms are triangles whose peaks c₀ < c₁ < … < c_{n−1}
are strictly increasing and each term's feet lie at the neighbouring peaks (the outer feet anywhere). Write its
*extended breakpoints* E = (a₀, c₀, c₁, …, c_{n−1}, d_{n−1}) (a₀ the left foot of the first term, d_{n−1} the
right foot of the last). On the piece [E_q, E_{q+1}], with t = (y − E_q)/(E_{q+1} − E_q), exactly two terms can
be non-zero: the one peaking at E_q falls as 1 − t and the one peaking at E_{q+1} rises as t.

Inputs: a lookup table over the input's support and a step or two compared with E (:func:`_piece_table`) find
the piece holding x — the same piece a binary search finds — so the (at most two) active terms of each input and
their degrees are known without evaluating the others; for a complete AND rule grid only the 2^n_in combinations
of active terms are visited (≤ 4 of the 81 Table-1 rules).

Outputs, ``max`` aggregation: merging the implied sets of one term by max is exact (max(min(h₁, μ), min(h₂, μ)) =
min(max(h₁, h₂), μ); the same for prod), so each term carries one level h. On a piece the aggregate is
g(t) = max(f_A(t), f_B(t)) with f_A = min(h_A, 1 − t), f_B = min(h_B, t) (``min`` implication; h_A(1 − t) and h_B t
for ``prod``). g is piecewise linear and every kink lies in {1 − h_A, h_B, ½, h_A, 1 − h_B} (the kinks of f_A and
f_B and the crossings falling/rising, level/rising, falling/level), respectively {h_A/(h_A + h_B)}: evaluating g
there and integrating the polyline is exact. ``sum`` aggregation (and eq. (11)'s area-weighted centres) is linear
in the sets: the sum of each implied triangle's closed-form moments.

Speed (issue 20): the row loop is one function body whose helpers take numbers only — an array passed to a
helper, even one numba inlines, costs two reference-count calls per row, which were ≈ 40 % of the time; what does
not depend on the row (each output piece's part inside the range, in t) is computed once by
:func:`strong_layout`; a piece next to an unfired term integrates its one ramp (the other segments are empty:
leaving out their +0 changes no bit); the packed arrays are read flat (a reshape costs a call). Every result is
bit for bit the one of the straightforward form.

Kernels raise :class:`KernelRefused` where the checked path must take over to report the culprit (a non-finite
input, a wrong shape, nothing fired under ``no_fire="raise"``); the other no-fire policies are applied in the
kernel. So the fast path costs no Python-side check.

Packed layout (built by :func:`strong_layout`): ``it`` int64 = header (n_in, n_out, max_in, max_out, n_rules,
aggregation 0 max / 1 sum, and_prod, imp_prod, fill 0/1, n_grid, n_tab), then in_n (n_in), in_term (n_in, max_in;
the term at each sorted position), strides (n_in), grid (n_grid), con (n_rules, n_out), out_n (n_out), out_pos
(n_out, max_out; the sorted position of each term), in_tab (n_in, n_tab; see :func:`_piece_table`); ``fl``
float64 = in_rng (n_in, 2), in_e (n_in, max_in + 2), wt (n_rules), out_rng (n_out, 2), out_e (n_out,
max_out + 2), fill (n_out), in_scale (n_in), out_tl, out_th (n_out, max_out + 1; the part [tl, th] of each
output piece inside the range, in the piece's own coordinate t: computed once here, not per row).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numba as nb
import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy._chunks import PARALLEL_THRESHOLD, run_rows
from stablefuzzy.fuzzy._pl_integrate import _segment_moments
from stablefuzzy.fuzzy.membership import TriMF

if TYPE_CHECKING:
    from stablefuzzy.fuzzy.partitions import LinguisticVariable
    from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["KernelRefused", "StrongInputs", "outputs_layout", "strong_breakpoints", "strong_evaluate", "strong_inputs",
           "strong_layout"]

_HEAD = 11
#: Cells of the lookup table that starts the search for an input's piece, per piece of the partition.
_TAB_PER_PIECE = 8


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


def _piece_table(e: NDArray[np.float64], n_tab: int) -> tuple[NDArray[np.int64], float]:
    """A lookup table starting the search for the piece s (the largest s ≤ n with e[s] ≤ x) of x ∈ [e₀, e_{n+1}].

    Cell k = ⌊(x − e₀)·scale⌋ covers [e₀ + k/scale, e₀ + (k + 1)/scale); its entry is the piece of the cell's start.
    The kernel then steps forward while e[s + 1] ≤ x and back while e[s] > x (rounding of the cell index): at most
    one step when no piece is narrower than a cell (1/``_TAB_PER_PIECE`` of the mean piece), more for a partition
    packed that densely, and always the piece a binary search finds, since the steps compare with e itself.
    """
    n = e.size - 2
    width = e[-1] - e[0]
    scale = n_tab / width if width > 0.0 else 0.0
    start = e[0] + np.arange(n_tab) / scale if scale > 0.0 else np.full(n_tab, e[0])
    tab = np.searchsorted(e[: n + 1], start, side="right") - 1
    return np.clip(tab, 0, n).astype(np.int64), float(scale)


def _piece_limits(e: NDArray[np.float64], n: int, lo: float, hi: float) -> tuple[NDArray[np.float64], ...]:
    """For each piece q ∈ 0 … n of an output: tl, th = the part of [E_q, E_{q+1}] inside [lo, hi], in t ∈ [0, 1].

    The same operations as the kernel did per row (max(0, (lo − E_q)/w), min(1, (hi − E_q)/w)); a piece of zero
    width gets tl = 1, th = 0 (empty).
    """
    tl, th = np.ones(n + 1), np.zeros(n + 1)
    for q in range(n + 1):
        w = e[q + 1] - e[q]
        if w > 0.0:
            tl[q], th[q] = max(0.0, (lo - e[q]) / w), min(1.0, (hi - e[q]) / w)
    return tl, th


class StrongInputs(NamedTuple):
    """The part of :func:`strong_layout` that the inputs, rules and methods fix (the outputs do not): built once
    for the systems of a synthesis that move only the output centres
    (:meth:`~stablefuzzy.fuzzy.system.FuzzySystem.with_outputs`)."""

    head: tuple[int, ...]  # n_in, max_in, n_rules, aggregation, and_prod, imp_prod, n_grid, n_tab
    it_inputs: NDArray[np.int64]  # in_n, in_term, strides, grid, con (the packed ``it`` after the header)
    in_tab: NDArray[np.int64]
    fl_inputs: NDArray[np.float64]  # in_rng, in_e, wt (the packed ``fl`` up to the outputs)
    in_scale: NDArray[np.float64]


def strong_inputs(system: FuzzySystem, grid: NDArray[np.int64], strides: NDArray[np.int64]) -> StrongInputs | None:
    """The inputs' and rules' part of the closed-form layout, or None when they do not qualify (:func:`strong_layout`;
    ``grid``, ``strides``: the compiled rule grid)."""
    if system.kind != "mamdani" or system.defuzzification not in ("centroid", "area_weighted") or grid.size == 0:
        return None
    agg = 1 if (system.aggregation == "sum" or system.defuzzification == "area_weighted") else 0
    if system.aggregation == "probor" and agg == 0:
        return None
    found_in = [strong_breakpoints(v) for v in system.inputs]
    ins = [b for b in found_in if b is not None]
    if len(ins) < len(found_in):
        return None
    n_in, n_rules = len(ins), len(system.rules)
    max_in = max(v.n_terms for v in system.inputs)
    in_e = np.zeros((n_in, max_in + 2))
    in_term = np.zeros((n_in, max_in), dtype=np.int64)
    for i, (e, order) in enumerate(ins):
        in_e[i, : e.size] = e
        in_term[i, : order.size] = order
    n_tab = _TAB_PER_PIECE * (max_in + 1)
    in_tab = np.zeros((n_in, n_tab), dtype=np.int64)
    in_scale = np.zeros(n_in)
    for i, (e, _) in enumerate(ins):
        in_tab[i], in_scale[i] = _piece_table(e, n_tab)
    con = np.array([[-1 if c is None else c for c in r.consequent] for r in system.rules], dtype=np.int64)
    head = (n_in, max_in, n_rules, agg, int(system.and_method == "prod"), int(system.implication == "prod"),
            int(grid.size), n_tab)
    it_inputs = np.concatenate([np.asarray([v.n_terms for v in system.inputs], dtype=np.int64), in_term.ravel(),
                                strides, grid, con.ravel()]).astype(np.int64)
    fl_inputs = np.concatenate([np.ravel([v.range for v in system.inputs]), in_e.ravel(),
                                [r.weight for r in system.rules]]).astype(np.float64)
    return StrongInputs(head, it_inputs, in_tab.ravel(), fl_inputs, in_scale)


def strong_layout(system: FuzzySystem, grid: NDArray[np.int64], strides: NDArray[np.int64],
                  inputs: StrongInputs | None = None) -> tuple | None:
    """The packed arrays ``(fl, it)`` of the closed-form kernel, or None when ``system`` does not qualify.

    Qualifies: Mamdani, centroid or area-weighted, max or sum aggregation, every input and output a strong
    triangular partition, rules a complete AND grid (``grid`` non-empty). ``inputs``: :func:`strong_inputs` of a
    system with these inputs, rules and methods (default: computed here).
    """
    inputs = strong_inputs(system, grid, strides) if inputs is None else inputs
    if inputs is None:
        return None
    found_out = [strong_breakpoints(v) for v in system.outputs]
    outs = [b for b in found_out if b is not None]
    if len(outs) < len(found_out):
        return None
    return outputs_layout(inputs, outs, [v.range for v in system.outputs], system.no_fire)


def outputs_layout(inputs: StrongInputs, outs: list[tuple[NDArray[np.float64], NDArray[np.int64]]],
                   ranges: list[tuple[float, float]], no_fire: str | float) -> tuple:
    """The packed ``(fl, it)`` of :func:`strong_layout` from its inputs' part and, per output, its extended
    breakpoints and term order (:func:`strong_breakpoints`), range and the system's ``no_fire`` — the part a
    synthesis that moves only the output centres builds per candidate
    (:class:`~stablefuzzy.fuzzy._moving.MovingOutputs`).
    """
    n_in, max_in, n_rules, agg, and_prod, imp_prod, n_grid, n_tab = inputs.head
    n_out = len(outs)
    max_out = max(order.size for _, order in outs)
    out_e = np.zeros((n_out, max_out + 2))
    out_pos = np.zeros((n_out, max_out), dtype=np.int64)
    out_tl, out_th = np.ones((n_out, max_out + 1)), np.zeros((n_out, max_out + 1))
    for o, (e, order) in enumerate(outs):
        out_e[o, : e.size] = e
        out_pos[o, order] = np.arange(order.size)
        limits = _piece_limits(e, order.size, *ranges[o])
        out_tl[o, : order.size + 1], out_th[o, : order.size + 1] = limits
    if isinstance(no_fire, str):  # "raise" (the checked path raises) or "midpoint"
        fill_on, fill = int(no_fire == "midpoint"), np.array([sum(r) / 2 for r in ranges])
    else:
        fill_on, fill = 1, np.full(n_out, float(no_fire))
    head = [n_in, n_out, max_in, max_out, n_rules, agg, and_prod, imp_prod, fill_on, n_grid, n_tab]
    it = np.concatenate([np.asarray(head, dtype=np.int64), inputs.it_inputs, [order.size for _, order in outs],
                         out_pos.ravel(), inputs.in_tab])
    fl = np.concatenate([inputs.fl_inputs, np.ravel(ranges), out_e.ravel(), fill,
                         inputs.in_scale, out_tl.ravel(), out_th.ravel()])
    return np.ascontiguousarray(fl, dtype=np.float64), np.ascontiguousarray(it, dtype=np.int64)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _unpack(fl, it):
    """Views of the packed arrays, all flat: a reshape costs a call (≈ 70 ns, which a single evaluation feels);
    row r of a (rows, width) table starts at r·width (widths: in_term max_in, con n_out, out_pos max_out,
    in_rng / out_rng 2, in_e max_in + 2, out_e max_out + 2, in_tab n_tab, out_tl / out_th max_out + 1)."""
    n_in, n_out, max_in, max_out, n_rules, n_grid, n_tab = it[0], it[1], it[2], it[3], it[4], it[9], it[10]
    j = _HEAD
    in_n = it[j : j + n_in]
    j += n_in
    in_term = it[j : j + n_in * max_in]
    j += n_in * max_in
    strides = it[j : j + n_in]
    j += n_in
    grid = it[j : j + n_grid]
    j += n_grid
    con = it[j : j + n_rules * n_out]
    j += n_rules * n_out
    out_n = it[j : j + n_out]
    j += n_out
    out_pos = it[j : j + n_out * max_out]
    j += n_out * max_out
    in_tab = it[j : j + n_in * n_tab]
    k = 0
    in_rng = fl[k : k + 2 * n_in]
    k += 2 * n_in
    in_e = fl[k : k + n_in * (max_in + 2)]
    k += n_in * (max_in + 2)
    wt = fl[k : k + n_rules]
    k += n_rules
    out_rng = fl[k : k + 2 * n_out]
    k += 2 * n_out
    out_e = fl[k : k + n_out * (max_out + 2)]
    k += n_out * (max_out + 2)
    fill = fl[k : k + n_out]
    k += n_out
    in_scale = fl[k : k + n_in]
    k += n_in
    out_tl = fl[k : k + n_out * (max_out + 1)]
    k += n_out * (max_out + 1)
    out_th = fl[k : k + n_out * (max_out + 1)]
    return (in_n, in_term, strides, grid, con, out_n, out_pos, in_tab, in_rng, in_e, wt, out_rng, out_e, fill,
            in_scale, out_tl, out_th)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _g(t, ha, hb, imp_prod):
    """The aggregate max(f_A, f_B) on a piece, at t ∈ [0, 1]."""
    if imp_prod:
        fa = ha * (1.0 - t)
        fb = hb * t
    else:
        fa = min(ha, 1.0 - t)
        fb = min(hb, t)
    return max(fa, fb)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _seg(t0, g0, t1, g1):
    """∫g dt and ∫t·g dt over [t0, t1] of the line through (t0, g0), (t1, g1)."""
    dt = t1 - t0
    return 0.5 * dt * (g0 + g1), dt / 6.0 * (t0 * (2.0 * g0 + g1) + t1 * (g0 + 2.0 * g1))


@nb.njit(cache=True, inline="always", error_model="numpy")
def _piece(e0, w, tl, th, ha, hb, imp_prod):
    """∫g and ∫y·g over the part [tl, th] (in t) inside the range of the piece [e0, e0 + w] (exact).

    f_A falls and f_B rises, so g = f_A before their crossing t* and f_B after it. ``min`` implication:
    t* = h_A if h_A ≤ min(h_B, ½), 1 − h_B if h_B ≤ min(h_A, ½), else ½ — that is min(h_A, ½) if h_A ≤ h_B, else
    max(1 − h_B, ½), one select; f_A has its kink at 1 − h_A and f_B at h_B, so g is linear between
    tl ≤ min(1 − h_A, t*) ≤ t* ≤ max(h_B, t*) ≤ th (each clamped to [tl, th]) — sorted by construction, no branch
    on the data. ``prod``: t* = h_A/(h_A + h_B), g linear on both sides. g is evaluated once at each of these
    points.
    """
    if th <= tl or (ha <= 0.0 and hb <= 0.0):
        return 0.0, 0.0
    gl = _g(tl, ha, hb, imp_prod)
    gh = _g(th, ha, hb, imp_prod)
    if hb <= 0.0:  # a falling ramp alone: the segments after t* (= 1 ≥ th) are empty; their +0 is left out
        if imp_prod:
            area, mom = _seg(tl, gl, th, gh)
        else:
            p1 = min(max(1.0 - ha, tl), th)
            g1 = _g(p1, ha, hb, imp_prod)
            a1, m1 = _seg(tl, gl, p1, g1)
            a2, m2 = _seg(p1, g1, th, gh)
            area = a1 + a2
            mom = m1 + m2
    elif ha <= 0.0:  # a rising ramp alone: the segments before t* (= 0 ≤ tl) are empty
        if imp_prod:
            area, mom = _seg(tl, gl, th, gh)
        else:
            p3 = min(max(hb, tl), th)
            g3 = _g(p3, ha, hb, imp_prod)
            a3, m3 = _seg(tl, gl, p3, g3)
            a4, m4 = _seg(p3, g3, th, gh)
            area = a3 + a4
            mom = m3 + m4
    elif imp_prod:
        ts = min(max(ha / (ha + hb), tl), th)
        gs = _g(ts, ha, hb, imp_prod)
        a1, m1 = _seg(tl, gl, ts, gs)
        a2, m2 = _seg(ts, gs, th, gh)
        area = a1 + a2
        mom = m1 + m2
    else:
        tc = min(ha, 0.5) if ha <= hb else max(1.0 - hb, 0.5)
        p2 = min(max(tc, tl), th)
        p1 = min(max(min(1.0 - ha, tc), tl), th)
        p3 = min(max(max(hb, tc), tl), th)
        g1 = _g(p1, ha, hb, imp_prod)
        g2 = _g(p2, ha, hb, imp_prod)
        g3 = _g(p3, ha, hb, imp_prod)
        a1, m1 = _seg(tl, gl, p1, g1)
        a2, m2 = _seg(p1, g1, p2, g2)
        a3, m3 = _seg(p2, g2, p3, g3)
        a4, m4 = _seg(p3, g3, th, gh)
        area = a1 + a2 + a3 + a4
        mom = m1 + m2 + m3 + m4
    return w * area, w * (e0 * area + w * mom)


@nb.njit(cache=True, inline="always", error_model="numpy")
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


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _rows(x, out, start, stop, fl, it):
    """Evaluate rows start … stop − 1 of x into out; returns 0, or 1 where the checked path must take over (also
    for a wrong number of inputs).

    One function body for the whole loop: arrays passed to a helper, even an inlined one, cost two
    reference-count calls each per row (≈ 40 % of the kernel's time), so the helpers take numbers only. Per
    input i, ``deg[2i]``, ``tix[2i]`` are the degree and term of the falling term of x's piece and ``deg[2i + 1]``,
    ``tix[2i + 1]`` of the rising one (degree 0 where there is none: such a combination never fires). The rules
    fired (``fh`` their levels, ``fr`` their indices, in combination order) are then merged per output.
    ``lev[o·(max_out + 2) + 1 + p]`` is the level of sorted output position p, zero between rows; the positions
    beyond the ends (0 and 1 + n) stay 0.
    """
    (in_n, in_term, strides, grid, con, out_n, out_pos, in_tab, in_rng, in_e, wt, out_rng, out_e, fill, in_scale,
     out_tl, out_th) = _unpack(fl, it)
    n_in, n_out, max_in, max_out, agg = it[0], it[1], it[2], it[3], it[5]
    if x.shape[1] != n_in:  # the checked path names the shape
        return 1
    and_prod, imp_prod, fill_on, n_tab = it[6] != 0, it[7] != 0, it[8] != 0, it[10]
    ne, me, n_combo = max_in + 2, max_out + 2, 1 << n_in
    scratch = np.zeros(2 * n_in + n_combo + n_out * me)  # one allocation each for floats and integers
    deg, fh, lev = scratch[: 2 * n_in], scratch[2 * n_in : 2 * n_in + n_combo], scratch[2 * n_in + n_combo :]
    iscratch = np.zeros(2 * n_in + n_combo, dtype=np.int64)
    tix, fr = iscratch[: 2 * n_in], iscratch[2 * n_in :]
    status = 0
    for b in range(start, stop):
        bad = False
        for i in range(n_in):
            x0 = x[b, i]
            if not x0 - x0 == 0.0:  # nan or ±inf
                bad = True
                break
            xi = min(max(x0, in_rng[2 * i]), in_rng[2 * i + 1])
            # The piece s holding xi: the largest s ≤ n with E[s] ≤ xi (s = −1 outside the terms' support). The
            # lookup table (:func:`_piece_table`) gives a start; the steps after it compare with E, so s is
            # exactly a binary search's.
            n = in_n[i]
            e = i * ne  # E of input i: in_e[e], …, in_e[e + n + 1]
            s = -1
            fall = 0.0
            rise = 0.0
            if in_e[e] <= xi <= in_e[e + n + 1]:
                s = in_tab[i * n_tab + min(int((xi - in_e[e]) * in_scale[i]), n_tab - 1)]
                while s < n and in_e[e + s + 1] <= xi:
                    s += 1
                while s > 0 and in_e[e + s] > xi:
                    s -= 1
                w = in_e[e + s + 1] - in_e[e + s]
                if w > 0.0:  # the degrees of the terms at sorted positions s − 1 (falling) and s (rising)
                    fall = (in_e[e + s + 1] - xi) / w
                    rise = (xi - in_e[e + s]) / w
                else:
                    fall = 1.0
                    rise = 1.0
            has_fall = s >= 1
            has_rise = 0 <= s < n
            deg[2 * i] = fall if has_fall else 0.0
            tix[2 * i] = in_term[i * max_in + s - 1] if has_fall else 0
            deg[2 * i + 1] = rise if has_rise else 0.0
            tix[2 * i + 1] = in_term[i * max_in + s] if has_rise else 0
        if bad:
            status = 1
            continue
        nf = 0
        for combo in range(n_combo):  # ≤ 2 active terms per input: one bit each
            idx = 0
            h = 1.0
            for i in range(n_in):
                k = 2 * i + ((combo >> i) & 1)
                idx += tix[k] * strides[i]
                v = deg[k]
                h = h * v if and_prod else min(h, v)
            r = grid[idx]
            if h > 0.0 and r >= 0:
                h *= wt[r]
                if h > 0.0:
                    fh[nf] = h
                    fr[nf] = r
                    nf += 1
        for o in range(n_out):
            area = 0.0
            mom = 0.0
            pmin = out_n[o]
            pmax = -1
            rlo, rhi = out_rng[2 * o], out_rng[2 * o + 1]
            oe, ol = o * me, o * me + 1  # E of output o at out_e[oe …]; its levels at lev[ol + p]
            for f in range(nf):
                t = con[fr[f] * n_out + o]
                if t < 0:
                    continue
                p = out_pos[o * max_out + t]
                if agg == 1:
                    a, mm = _triangle_moments(out_e[oe + p], out_e[oe + p + 1], out_e[oe + p + 2], fh[f], imp_prod,
                                              rlo, rhi)
                    area += a
                    mom += mm
                else:
                    lev[ol + p] = max(lev[ol + p], fh[f])
                    pmin = min(pmin, p)
                    pmax = max(pmax, p)
            # max: piece q lies between E[q] and E[q+1] (the terms at positions q − 1 and q); only the pieces
            # next to a touched position can be non-zero.
            for q in range(pmin, pmax + 2):
                e0 = out_e[oe + q]
                pq = o * (max_out + 1) + q
                a, mm = _piece(e0, out_e[oe + q + 1] - e0, out_tl[pq], out_th[pq], lev[ol + q - 1], lev[ol + q],
                               imp_prod)
                area += a
                mom += mm
            for p in range(pmin, pmax + 1):
                lev[ol + p] = 0.0
            if area > 0.0:
                out[b, o] = mom / area
            elif fill_on:
                out[b, o] = fill[o]
            else:
                status = 1
    return status


def strong_evaluate(x: NDArray[np.float64], fl: NDArray[np.float64], it: NDArray[np.int64]) -> NDArray[np.float64]:
    """Outputs for x (n_in,) → (n_out,) or (batch, n_in) → (batch, n_out); x C-contiguous, writeable float64.

    Raises :class:`KernelRefused` for a wrong shape or where the checked path must take over. Large batches run
    on several threads (:func:`~stablefuzzy.fuzzy._chunks.run_rows`).
    """
    if x.ndim == 1:
        rows = x[None]
    elif x.ndim == 2:
        rows = x
    else:
        raise KernelRefused("shape")
    batch = rows.shape[0]
    out = np.empty((batch, it[1]))
    if batch < PARALLEL_THRESHOLD:  # the common case, without the closure
        status = _rows(rows, out, 0, batch, fl, it)
    else:
        status = run_rows(lambda start, stop: _rows(rows, out, start, stop, fl, it), batch)
    if status:
        raise KernelRefused("checked path")
    return out[0] if x.ndim == 1 else out
