"""Compiled exact Mamdani inference for piecewise-linear terms (the engine's fast path).

Every piecewise-linear term is a trapezoid ``(a, b, c, d)`` (a triangle has b = c; a = b or c = d is a vertical
shoulder), so its membership is one of four linear pieces: 0, rising, 1, falling. With min or prod implication
each implied set is piecewise linear with known breakpoints (its vertices and, for min, the two points where it
crosses its clip level). Between consecutive breakpoints every implied set is linear, so

- ``sum`` aggregation is linear there and integrates exactly by the trapezoid rule (∫μ and ∫yμ);
- ``max`` aggregation is the upper envelope of lines, linear between the pairwise crossings, which are added;
- ``probor`` aggregation is a polynomial of degree m (the number of sets), integrated exactly by Gauss–Legendre
  with enough nodes.

No grid is involved: the centroid ∫yμ/∫μ is exact up to rounding. Only the implied sets with a positive level
are visited, and for a rule base that is a complete AND grid (as Table 1 of the paper) only the rules whose
terms are all active are visited: with triangular strong partitions at most 2 terms per input are non-zero,
so at most 4 of the 81 Table-1 rules fire and at most 3 output terms are involved.

The array layout (built by :mod:`stablefuzzy.fuzzy.system`):

``in_p``   (n_in, max_terms, 4)   trapezoid parameters of the input terms
``in_n``   (n_in,)                number of terms per input
``in_rng`` (n_in, 2)              input ranges (inputs are clipped to them)
``ant``    (n_rules, n_in)        antecedent term index, −1 = don't care
``neg``    (n_rules, n_in)        1 = NOT
``is_or``  (n_rules,)             1 = OR connective
``wt``     (n_rules,)             rule weights
``con``    (n_rules, n_out)       consequent term index, −1 = none
``grid``   (prod n_terms,)        rule index of each AND combination (row-major), −1 = none; empty = no grid
``out_p``  (n_out, max_terms, 4)  trapezoid parameters of the output terms
``out_rng`` (n_out, 2)            output ranges (the defuzzification interval)
``ops``    (4,)                   and_prod, or_probor, imp_prod, agg (0 max, 1 sum, 2 probor, 3 sum per rule)
``gl_x``, ``gl_w`` (n_gl, n_gl)  Gauss–Legendre nodes/weights on [0, 1]; row k−1 has k nodes
"""

from __future__ import annotations

import functools

import numba as nb
import numpy as np

from stablefuzzy.fuzzy._chunks import run_rows
from stablefuzzy.fuzzy._pl_integrate import AGG_MAX, AGG_SUM, AGG_SUM_PER_RULE, integrate


@nb.njit(cache=True, inline="always")
def _trap(x, a, b, c, d):
    """Trapezoid membership with MATLAB's conventions at shoulders (value 1 on the jump)."""
    if x < a or x > d:
        return 0.0
    if x < b:
        return (x - a) / (b - a)
    if x <= c:
        return 1.0
    return (d - x) / (d - c)


@nb.njit(cache=True, inline="always")
def _box_membership(xl, xh, a, b, c, d):
    """Bounds of a trapezoid's membership over [xl, xh]: unimodal, so between its values at the ends (1 where the
    interval meets the plateau)."""
    vl = _trap(xl, a, b, c, d)
    vh = _trap(xh, a, b, c, d)
    return min(vl, vh), (1.0 if (xl <= c and xh >= b) else max(vl, vh))


@nb.njit(cache=True, inline="always")
def _and_or(ant, neg, is_or, r, mu, n_in, and_prod, or_probor):
    """Firing strength of rule r (without its weight) from the membership degrees mu[i, term]."""
    if is_or[r]:
        acc = 0.0
        for i in range(n_in):
            t = ant[r, i]
            if t < 0:
                continue
            v = mu[i, t]
            if neg[r, i]:
                v = 1.0 - v
            acc = acc + v - acc * v if or_probor else (v if v > acc else acc)
        return acc
    acc = 1.0
    for i in range(n_in):
        t = ant[r, i]
        if t < 0:
            continue
        v = mu[i, t]
        if neg[r, i]:
            v = 1.0 - v
        if and_prod:
            acc *= v
        elif v < acc:
            acc = v
    return acc


@nb.njit(cache=True, inline="always")
def _add_set(o, term, level, agg, sets_t, sets_h, counts):
    """Add an implied set to output o; merge with the same term where the aggregation allows."""
    n = counts[o]
    if agg == AGG_MAX or agg == AGG_SUM:
        for k in range(n):
            if sets_t[o, k] == term:
                if agg == AGG_MAX:
                    if level > sets_h[o, k]:
                        sets_h[o, k] = level
                else:
                    sets_h[o, k] += level  # sum with prod implication only (checked by the caller)
                return
    sets_t[o, n] = term
    sets_h[o, n] = level
    counts[o] = n + 1


@nb.njit(cache=True, inline="always")
def _decode_ops(ops):
    """(and_prod, or_probor, imp_prod, agg, merge_agg) from the packed operator codes.

    ``merge_agg`` is how implied sets of the same term merge: by max for max aggregation, by sum only with
    prod implication (Σ w_r μ = (Σ w_r) μ); otherwise every rule keeps its own set.
    """
    imp_prod = ops[2] != 0
    agg = ops[3]
    merge_agg = AGG_SUM_PER_RULE if (agg == AGG_SUM and not imp_prod) else agg
    return ops[0] != 0, ops[1] != 0, imp_prod, agg, merge_agg


@nb.njit(cache=True)
def _one(
    xrow,
    wrow,
    have_firing,
    in_p,
    in_n,
    in_rng,
    ant,
    neg,
    is_or,
    wt,
    con,
    grid,
    strides,
    out_p,
    out_rng,
    ops,
    gl_x,
    gl_w,
    out,
    mu,
    act,
    nact,
    sets_t,
    sets_h,
    counts,
    bp,
    fa,
    fb,
    ts,
    tx,
):
    n_in = in_n.shape[0]
    n_out = out_p.shape[0]
    n_rules = ant.shape[0]
    and_prod, or_probor, imp_prod, agg, merge_agg = _decode_ops(ops)
    for o in range(n_out):
        counts[o] = 0
    if have_firing:
        for r in range(n_rules):
            w = wrow[r]
            if w > 0.0:
                for o in range(n_out):
                    t = con[r, o]
                    if t >= 0:
                        _add_set(o, t, w, merge_agg, sets_t, sets_h, counts)
    else:
        for i in range(n_in):
            x = xrow[i]
            if x < in_rng[i, 0]:
                x = in_rng[i, 0]
            elif x > in_rng[i, 1]:
                x = in_rng[i, 1]
            nact[i] = 0
            for t in range(in_n[i]):
                v = _trap(x, in_p[i, t, 0], in_p[i, t, 1], in_p[i, t, 2], in_p[i, t, 3])
                mu[i, t] = v
                if v > 0.0:
                    act[i, nact[i]] = t
                    nact[i] += 1
        if grid.shape[0] > 0:
            # Complete AND grid: visit only combinations of active terms (mixed-radix counter).
            total = 1
            for i in range(n_in):
                total *= nact[i]
            for combo in range(total):
                rem = combo
                idx = 0
                acc = 1.0
                for i in range(n_in - 1, -1, -1):
                    k = rem % nact[i]
                    rem //= nact[i]
                    t = act[i, k]
                    idx += t * strides[i]
                    v = mu[i, t]
                    if and_prod:
                        acc *= v
                    elif v < acc:
                        acc = v
                r = grid[idx]
                if r < 0:
                    continue
                w = acc * wt[r]
                if w > 0.0:
                    for o in range(n_out):
                        t = con[r, o]
                        if t >= 0:
                            _add_set(o, t, w, merge_agg, sets_t, sets_h, counts)
        else:
            for r in range(n_rules):
                w = _and_or(ant, neg, is_or, r, mu, n_in, and_prod, or_probor) * wt[r]
                if w > 0.0:
                    for o in range(n_out):
                        t = con[r, o]
                        if t >= 0:
                            _add_set(o, t, w, merge_agg, sets_t, sets_h, counts)
    for o in range(n_out):
        if counts[o] == 0:
            out[o] = np.nan
            continue
        area, moment = integrate(
            sets_t[o],
            sets_h[o],
            counts[o],
            out_p[o],
            out_rng[o, 0],
            out_rng[o, 1],
            imp_prod,
            agg,
            gl_x,
            gl_w,
            bp,
            fa,
            fb,
            ts,
            tx,
        )
        out[o] = moment / area if area > 0.0 else np.nan


@nb.njit(cache=True)
def _scratch(n_in, max_in_terms, n_out, max_sets):
    return (
        np.empty((n_in, max_in_terms)),
        np.empty((n_in, max_in_terms), dtype=np.int64),
        np.empty(n_in, dtype=np.int64),
        np.empty((n_out, max_sets), dtype=np.int64),
        np.empty((n_out, max_sets)),
        np.empty(n_out, dtype=np.int64),
        np.empty(3 + 4 * max_sets),
        np.empty(max_sets),
        np.empty(max_sets),
        np.empty(max_sets * (max_sets - 1) // 2 + 2),
        np.empty((max_sets, 4)),
    )


@nb.njit(cache=True)
def _run(
    x,
    w,
    have_firing,
    start,
    stop,
    in_p,
    in_n,
    in_rng,
    ant,
    neg,
    is_or,
    wt,
    con,
    grid,
    strides,
    out_p,
    out_rng,
    ops,
    gl_x,
    gl_w,
    out,
):
    mu, act, nact, sets_t, sets_h, counts, bp, fa, fb, ts, tx = _scratch(
        in_n.shape[0], in_p.shape[1], out_p.shape[0], ant.shape[0]
    )
    for b in range(start, stop):
        _one(
            x[0] if have_firing else x[b],
            w[b] if have_firing else w[0],
            have_firing,
            in_p,
            in_n,
            in_rng,
            ant,
            neg,
            is_or,
            wt,
            con,
            grid,
            strides,
            out_p,
            out_rng,
            ops,
            gl_x,
            gl_w,
            out[b],
            mu,
            act,
            nact,
            sets_t,
            sets_h,
            counts,
            bp,
            fa,
            fb,
            ts,
            tx,
        )


@nb.njit(cache=True, inline="always")
def _unpack(fl, it):
    """Views of the packed arrays (see :func:`pack`)."""
    n_in, t_in, n_out, t_out, n_rules, n_gl, n_grid = it[0], it[1], it[2], it[3], it[4], it[5], it[6]
    o = 0
    in_p = fl[o : o + n_in * t_in * 4].reshape((n_in, t_in, 4))
    o += n_in * t_in * 4
    in_rng = fl[o : o + 2 * n_in].reshape((n_in, 2))
    o += 2 * n_in
    wt = fl[o : o + n_rules]
    o += n_rules
    out_p = fl[o : o + n_out * t_out * 4].reshape((n_out, t_out, 4))
    o += n_out * t_out * 4
    out_rng = fl[o : o + 2 * n_out].reshape((n_out, 2))
    o += 2 * n_out
    gl_x = fl[o : o + n_gl * n_gl].reshape((n_gl, n_gl))
    o += n_gl * n_gl
    gl_w = fl[o : o + n_gl * n_gl].reshape((n_gl, n_gl))
    j = 7
    ops = it[j : j + 4]
    j += 4
    in_n = it[j : j + n_in]
    j += n_in
    ant = it[j : j + n_rules * n_in].reshape((n_rules, n_in))
    j += n_rules * n_in
    neg = it[j : j + n_rules * n_in].reshape((n_rules, n_in))
    j += n_rules * n_in
    is_or = it[j : j + n_rules]
    j += n_rules
    con = it[j : j + n_rules * n_out].reshape((n_rules, n_out))
    j += n_rules * n_out
    grid = it[j : j + n_grid]
    j += n_grid
    strides = it[j : j + n_in]
    return in_p, in_n, in_rng, ant, neg, is_or, wt, con, grid, strides, out_p, out_rng, ops, gl_x, gl_w


def pack(**arrays):
    """Pack the system arrays into one float64 and one int64 vector (few arguments: cheap kernel calls).

    ``arrays`` by name: in_p, in_n, in_rng, ant, neg, is_or, wt, con, grid, strides, out_p, out_rng, ops, gl_x,
    gl_w (what :func:`_unpack` returns, in that order).
    """
    a = arrays
    fl = np.concatenate([np.ravel(a[k]).astype(np.float64) for k in ("in_p", "in_rng", "wt", "out_p", "out_rng",
                                                                     "gl_x", "gl_w")])
    head = [a["in_p"].shape[0], a["in_p"].shape[1], a["out_p"].shape[0], a["out_p"].shape[1], a["ant"].shape[0],
            a["gl_x"].shape[0], a["grid"].size]
    it = np.concatenate(
        [np.asarray(head, dtype=np.int64)]
        + [np.ravel(a[k]).astype(np.int64) for k in ("ops", "in_n", "ant", "neg", "is_or", "con", "grid", "strides")]
    )
    return np.ascontiguousarray(fl), np.ascontiguousarray(it)


@nb.njit(cache=True, nogil=True)
def mamdani_rows(x, w, have_firing, start, stop, fl, it, out):
    """Exact Mamdani outputs of rows start … stop − 1 into ``out`` (batch, n_out) (NaN where nothing fired).

    ``x`` is ``(batch, n_in)`` (inputs) unless ``have_firing``, when ``w`` is ``(batch, n_rules)`` (firing
    strengths computed elsewhere, e.g. for curved input terms) and ``x`` a ``(1, n_in)`` dummy.
    ``fl``, ``it``: the system packed by :func:`pack`. Returns 0 (a status, for :func:`run_rows`).
    """
    in_p, in_n, in_rng, ant, neg, is_or, wt, con, grid, strides, out_p, out_rng, ops, gl_x, gl_w = _unpack(fl, it)
    _run(x, w, have_firing, start, stop, in_p, in_n, in_rng, ant, neg, is_or, wt, con, grid, strides, out_p,
         out_rng, ops, gl_x, gl_w, out)
    return 0


def mamdani_evaluate(x, w, have_firing: bool, fl, it):
    """As :func:`mamdani_rows` over the whole batch, large batches on several threads; returns (batch, n_out).

    ``x`` and ``w`` C-contiguous, writeable float64 and ``fl``, ``it`` the system's read-only packed arrays: the
    one signature the kernel is compiled for.
    """
    batch = w.shape[0] if have_firing else x.shape[0]
    out = np.empty((batch, int(it[2])))
    run_rows(lambda start, stop: mamdani_rows(x, w, have_firing, start, stop, fl, it, out), batch)
    return out


@functools.lru_cache(maxsize=64)
def gauss_legendre_table(n_max: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [0, 1]: row k−1 holds the k-node rule (zero padded); read-only, cached."""
    gx = np.zeros((n_max, n_max))
    gw = np.zeros((n_max, n_max))
    for k in range(1, n_max + 1):
        xk, wk = np.polynomial.legendre.leggauss(k)
        gx[k - 1, :k] = 0.5 * (xk + 1.0)
        gw[k - 1, :k] = 0.5 * wk
    gx.flags.writeable = False
    gw.flags.writeable = False
    return gx, gw
