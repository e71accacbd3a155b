"""Compiled kernels of the stability certificates: split moments and sound centroid bounds over input boxes.

Built on the exact Mamdani kernel (:mod:`stablefuzzy.fuzzy._pl_kernel`, same packed layout); used by
:meth:`stablefuzzy.fuzzy.system.FuzzySystem.split_moments` and :func:`stablefuzzy.stability.enclose`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from stablefuzzy.fuzzy._pl_integrate import integrate_split
from stablefuzzy.fuzzy._pl_kernel import _add_set, _box_membership, _decode_ops, _scratch, _unpack


@nb.njit(cache=True)
def _split_moments_into(dest, o, sets_t, sets_h, counts, out_p, out_rng, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts, tx):
    """dest[0:4] = (A₋, M₋, A₊, M₊) of output o's aggregate, split at 0 (clamped to the range)."""
    for q in range(4):
        dest[q] = 0.0
    if counts[o] == 0:
        return
    lo = out_rng[o, 0]
    hi = out_rng[o, 1]
    split = min(max(0.0, lo), hi)
    dest[0], dest[1], dest[2], dest[3] = integrate_split(
        sets_t[o], sets_h[o], counts[o], out_p[o], lo, split, hi, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts, tx
    )


@nb.njit(cache=True)
def mamdani_split_moments(w, fl, it):
    """From rule firing strengths ``w`` (batch, n_rules): ∫μ and ∫yμ of each aggregated output set over the part
    of its range below zero and the part above, ``(batch, n_out, 4)`` = (A₋, M₋, A₊, M₊).

    The aggregate is non-decreasing in every firing strength, so these four are monotone in them (A₋, A₊, M₊
    non-decreasing, M₋ non-increasing): the stability certificates bound the centroid over a box of inputs
    from the moments at the lower and upper firing strengths.
    """
    _, in_n, _, ant, _, _, _, con, _, _, out_p, out_rng, ops, gl_x, gl_w = _unpack(fl, it)
    _, _, _, sets_t, sets_h, counts, bp, fa, fb, ts, tx = _scratch(in_n.shape[0], 1, out_p.shape[0], ant.shape[0])
    batch = w.shape[0]
    n_out = out_p.shape[0]
    _, _, imp_prod, agg, merge_agg = _decode_ops(ops)
    out = np.zeros((batch, n_out, 4))
    for b in range(batch):
        for o in range(n_out):
            counts[o] = 0
        for r in range(ant.shape[0]):
            level = w[b, r]
            if level > 0.0:
                for o in range(n_out):
                    t = con[r, o]
                    if t >= 0:
                        _add_set(o, t, level, merge_agg, sets_t, sets_h, counts)
        for o in range(n_out):
            _split_moments_into(
                out[b, o], o, sets_t, sets_h, counts, out_p, out_rng, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts, tx
            )
    return out


@nb.njit(cache=True)
def mamdani_enclose(lo, hi, fl, it):
    """Sound bounds of the centroid over boxes of inputs [lo, hi] (batch, n_in) → (batch, n_out, 2).

    Memberships of trapezoids over an interval lie between their values at its ends (1 where it meets the
    plateau); firing strengths are monotone in the memberships (NOT swaps the bounds); the aggregate is
    monotone in the firing strengths, so A, M₊ and M₋ at the lower and upper strengths bound them, and the
    centroid (M₋ + M₊)/A is enclosed by interval division. Where nothing may fire, the output range is returned.
    """
    in_p, in_n, in_rng, ant, neg, is_or, wt, con, grid, strides, out_p, out_rng, ops, gl_x, gl_w = _unpack(fl, it)
    mu, act, nact, sets_t, sets_h, counts, bp, fa, fb, ts, tx = _scratch(
        in_n.shape[0], in_p.shape[1], out_p.shape[0], ant.shape[0]
    )
    mu_hi = np.empty_like(mu)
    n_in = in_n.shape[0]
    n_out = out_p.shape[0]
    n_rules = ant.shape[0]
    and_prod, or_probor, imp_prod, agg, merge_agg = _decode_ops(ops)
    batch = lo.shape[0]
    out = np.empty((batch, n_out, 2))
    mom = np.zeros((2, n_out, 4))
    for b in range(batch):
        for i in range(n_in):
            xl = min(max(lo[b, i], in_rng[i, 0]), in_rng[i, 1])
            xh = min(max(hi[b, i], in_rng[i, 0]), in_rng[i, 1])
            for t in range(in_n[i]):
                pa, pb, pc, pd = in_p[i, t, 0], in_p[i, t, 1], in_p[i, t, 2], in_p[i, t, 3]
                mu[i, t], mu_hi[i, t] = _box_membership(xl, xh, pa, pb, pc, pd)
        for side in range(2):
            for o in range(n_out):
                counts[o] = 0
            if grid.shape[0] > 0:
                # A complete AND grid (no NOT): only the combinations of terms that may fire on the box, in the
                # rules' own order (a mixed-radix counter, as the point kernel; written out here: the two sharing
                # one inlined helper measured 20 % slower per box).
                total = 1
                for i in range(n_in):
                    nact[i] = 0
                    for t in range(in_n[i]):
                        if (mu[i, t] if side == 0 else mu_hi[i, t]) > 0.0:
                            act[i, nact[i]] = t
                            nact[i] += 1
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
                        v = mu[i, t] if side == 0 else mu_hi[i, t]
                        if and_prod:
                            acc *= v
                        elif v < acc:
                            acc = v
                    r = grid[idx]
                    if r < 0:
                        continue
                    level = acc * wt[r]
                    if level > 0.0:
                        for o in range(n_out):
                            t = con[r, o]
                            if t >= 0:
                                _add_set(o, t, level, merge_agg, sets_t, sets_h, counts)
            else:
                for r in range(n_rules):
                    # Lower strengths use the lower memberships (upper ones under NOT), and vice versa.
                    if is_or[r]:
                        acc = 0.0
                    else:
                        acc = 1.0
                    for i in range(n_in):
                        t = ant[r, i]
                        if t < 0:
                            continue
                        if neg[r, i]:
                            v = 1.0 - (mu_hi[i, t] if side == 0 else mu[i, t])
                        else:
                            v = mu[i, t] if side == 0 else mu_hi[i, t]
                        if is_or[r]:
                            acc = acc + v - acc * v if or_probor else (v if v > acc else acc)
                        elif and_prod:
                            acc *= v
                        elif v < acc:
                            acc = v
                    level = acc * wt[r]
                    if level > 0.0:
                        for o in range(n_out):
                            t = con[r, o]
                            if t >= 0:
                                _add_set(o, t, level, merge_agg, sets_t, sets_h, counts)
            for o in range(n_out):
                _split_moments_into(
                    mom[side, o],
                    o,
                    sets_t,
                    sets_h,
                    counts,
                    out_p,
                    out_rng,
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
        for o in range(n_out):
            a_lo = mom[0, o, 0] + mom[0, o, 2]
            a_hi = mom[1, o, 0] + mom[1, o, 2]
            n_lo = mom[0, o, 3] + mom[1, o, 1]
            n_hi = mom[1, o, 3] + mom[0, o, 1]
            rlo = out_rng[o, 0]
            rhi = out_rng[o, 1]
            if not a_lo > 0.0:
                out[b, o, 0] = rlo
                out[b, o, 1] = rhi
                continue
            c_lo = n_lo / a_hi if n_lo >= 0.0 else n_lo / a_lo
            c_hi = n_hi / a_lo if n_hi >= 0.0 else n_hi / a_hi
            out[b, o, 0] = max(c_lo, rlo)
            out[b, o, 1] = min(c_hi, rhi)
    return out
