"""Compiled kernel of the slope enclosure: sound bounds of the centroid's gradient over boxes of inputs.

The crisp output u(x) of an exact Mamdani system with min (clipping) implication and max aggregation is
Lipschitz on a box of inputs, and by Lebourg's mean-value theorem u(y) − u(x) = ⟨ξ, y − x⟩ for some ξ in its
Clarke gradient at a point between them. This kernel encloses that gradient, componentwise, over the whole box;
:mod:`stablefuzzy.stability.monotone` turns it into the bounds of second order the certificates need.

The chain, each link an interval enclosure (hulls where the pieces or the arguments of a min/max may switch):

1. *Memberships.* A trapezoid's slope over the open interval (x_lo, x_hi): the hull of the slopes of the pieces
   it meets (0, 1/(b − a), 0, −1/(d − c), 0); a vertical shoulder inside the box makes it unbounded.
2. *Firing strengths.* min / max: the hull of the gradients of the clauses that may be the least / the largest
   on the box (their value intervals overlap the result's); prod / probor: the product rule; NOT negates;
   weights scale.
3. *Heights.* The height h_k of output term k is the max of its rules' strengths (max aggregation): the hull of
   the gradients of the rules that may be the largest.
4. *Centroid.* With A = ∫μ, M = ∫yμ and μ(y) = max_k min(h_k, B_k(y)), ∂A/∂h_k = |P_k| and ∂M/∂h_k = ∫_{P_k} y,
   where P_k is the set on which term k's clipped plateau is the aggregate; so ∂C/∂h_k = ∫_{P_k}(y − C) dy / A.
   Over the box of heights, P_k lies between an inner set L_k (term k's cut at its largest height, minus where
   any other term may reach its least height) and an outer set U_k (its cut at its least height, minus where
   another term surely exceeds its largest height); with C between the enclosure's bounds, ∫_{P_k}(y − C)
   is bounded by closed forms on the pieces of L_k and U_k, and A by its values at the least and the largest
   heights (monotone); the bounds of C are the enclosure's (:func:`~stablefuzzy.stability.enclose`).
5. ∂C/∂x_i = Σ_k ∂C/∂h_k · ∂h_k/∂x_i by interval products, widened for rounding.

Only what the certificates' laws use is supported (min implication, max aggregation); other systems get
status 1 and unbounded slopes.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from stablefuzzy.fuzzy._pl_bounds import _split_moments_into
from stablefuzzy.fuzzy._pl_integrate import AGG_MAX
from stablefuzzy.fuzzy._pl_kernel import _box_membership, _decode_ops, _scratch, _unpack

_WIDEN = 1e-12  # relative widening of every slope bound, far above the rounding of these few operations


@nb.njit(cache=True)
def _hull_piece(xl, xh, p, q, slope, lo, hi):
    """Add ``slope`` to the hull [lo, hi] when the open interval (xl, xh) meets the piece (p, q)."""
    if max(xl, p) < min(xh, q):
        return min(lo, slope), max(hi, slope)
    return lo, hi


@nb.njit(cache=True)
def _trap_slopes(xl, xh, a, b, c, d):
    """Hull of the trapezoid's slope over the open interval (xl, xh) (empty hull: (inf, -inf))."""
    lo, hi = np.inf, -np.inf
    lo, hi = _hull_piece(xl, xh, -np.inf, a, 0.0, lo, hi)
    if b > a:
        lo, hi = _hull_piece(xl, xh, a, b, 1.0 / (b - a), lo, hi)
    elif xl < a < xh:
        hi = np.inf  # a vertical rise inside the box
    lo, hi = _hull_piece(xl, xh, b, c, 0.0, lo, hi)
    if d > c:
        lo, hi = _hull_piece(xl, xh, c, d, -1.0 / (d - c), lo, hi)
    elif xl < d < xh:
        lo = -np.inf
    lo, hi = _hull_piece(xl, xh, d, np.inf, 0.0, lo, hi)
    return lo, hi


@nb.njit(cache=True)
def _imul(a, b, c, d):
    """[a, b] × [c, d]."""
    p1, p2, p3, p4 = a * c, a * d, b * c, b * d
    return min(min(p1, p2), min(p3, p4)), max(max(p1, p2), max(p3, p4))


@nb.njit(cache=True)
def _cut(p, t, h, rlo, rhi):
    """{y : B_t(y) ≥ h} ∩ [rlo, rhi] for the trapezoid t (h ∈ [0, 1]; h = 0: its support)."""
    a, b, c, d = p[t, 0], p[t, 1], p[t, 2], p[t, 3]
    hh = min(h, 1.0)
    return max(a + hh * (b - a), rlo), min(d - hh * (d - c), rhi)


@nb.njit(cache=True)
def _remove(pa, pb, n, x1, x2, qa, qb):
    """The pieces [pa, pb] (n of them) minus (x1, x2), into qa, qb; returns their number."""
    m = 0
    for k in range(n):
        p, q = pa[k], pb[k]
        if x2 <= p or x1 >= q:
            qa[m], qb[m] = p, q
            m += 1
            continue
        if x1 > p:
            qa[m], qb[m] = p, x1
            m += 1
        if x2 < q:
            qa[m], qb[m] = x2, q
            m += 1
    return m


@nb.njit(cache=True)
def _moment_about(pa, pb, n, c, above):
    """Σ over the pieces of ∫(y − c) dy on their part above c (``above`` > 0, a float) or below it."""
    s = 0.0
    for k in range(n):
        p, q = pa[k], pb[k]
        if above > 0.0:
            p = max(p, c)
        else:
            q = min(q, c)
        if q > p:
            s += 0.5 * ((q - c) * (q - c) - (p - c) * (p - c))
    return s


@nb.njit(cache=True)
def _plateau_set(p, o_terms, n_terms, k, h_start, h_lo, h_hi, outer, rlo, rhi, pa, pb, qa, qb):
    """The pieces of U_k (``outer`` > 0) or L_k (module docstring, step 4) into pa, pb; returns their number.

    ``outer`` is a float, not a bool: numba compiles a call once per literal argument.
    """
    t = o_terms[k]
    lo, hi = _cut(p, t, h_start, rlo, rhi)
    if not hi > lo:
        return 0
    pa[0], pb[0] = lo, hi
    n = np.int64(1)  # not a literal: one compiled _remove (numba specialises calls on literal arguments)
    for j in range(n_terms):
        if j == k:
            continue
        if outer > 0.0:
            if not h_lo[j] > h_hi[k]:
                continue
            x1, x2 = _cut(p, o_terms[j], h_hi[k], rlo, rhi)
        else:
            if not h_hi[j] >= h_lo[k]:
                continue
            x1, x2 = _cut(p, o_terms[j], h_lo[k], rlo, rhi)
        if x2 > x1:
            n = _remove(pa, pb, n, x1, x2, qa, qb)
            for q in range(n):
                pa[q], pb[q] = qa[q], qb[q]
    return n


@nb.njit(cache=True)
def _centroid_slope(p, o_terms, n_terms, k, h_lo, h_hi, c_lo, c_hi, a_lo, a_hi, rlo, rhi, buf):
    """Bounds of ∂C/∂h_k over the box of heights (module docstring, step 4)."""
    pa, pb, qa, qb, ua, ub = buf[0], buf[1], buf[2], buf[3], buf[4], buf[5]
    nl = _plateau_set(p, o_terms, n_terms, k, h_hi[k], h_lo, h_hi, 0.0, rlo, rhi, pa, pb, qa, qb)
    nu = _plateau_set(p, o_terms, n_terms, k, h_lo[k], h_lo, h_hi, 1.0, rlo, rhi, ua, ub, qa, qb)
    i_lo = _moment_about(pa, pb, nl, c_hi, 1.0) + _moment_about(ua, ub, nu, c_hi, 0.0)
    i_hi = _moment_about(ua, ub, nu, c_lo, 1.0) + _moment_about(pa, pb, nl, c_lo, 0.0)
    s_lo = i_lo / a_hi if i_lo >= 0.0 else i_lo / a_lo
    s_hi = i_hi / a_lo if i_hi >= 0.0 else i_hi / a_hi
    if h_lo[k] <= 0.0:  # the term may not fire on part of the box
        s_lo = min(s_lo, 0.0)
        s_hi = max(s_hi, 0.0)
    pad = _WIDEN * ((rhi - rlo) + abs(s_lo) + abs(s_hi))
    return s_lo - pad, s_hi + pad


@nb.njit(cache=True, inline="always")
def _surely_zero(r, ant, neg, n_in, mu, mu_hi):
    """Whether an AND rule has a clause that is 0 on the whole box (then so is its strength, min or prod)."""
    for i in range(n_in):
        t = ant[r, i]
        if t >= 0 and ((1.0 - mu[i, t]) if neg[r, i] else mu_hi[i, t]) <= 0.0:
            return True
    return False


@nb.njit(cache=True)
def _rule_slopes(r, ant, neg, is_or, wt, n_in, mu, mu_hi, dmu_lo, dmu_hi, and_prod, or_probor, g_lo, g_hi):
    """(w_lo, w_hi) of rule r over the box and, into g_lo[r], g_hi[r], the hull of its gradient."""
    # Values of the clauses over the box, and the result's interval.
    use_or = is_or[r] != 0
    w_lo = 0.0 if use_or else 1.0
    w_hi = w_lo
    for i in range(n_in):
        g_lo[r, i] = 0.0
        g_hi[r, i] = 0.0
        t = ant[r, i]
        if t < 0:
            continue
        vl, vh = (1.0 - mu_hi[i, t], 1.0 - mu[i, t]) if neg[r, i] else (mu[i, t], mu_hi[i, t])
        if use_or:
            if or_probor:
                w_lo, w_hi = w_lo + vl - w_lo * vl, w_hi + vh - w_hi * vh
            else:
                w_lo, w_hi = max(w_lo, vl), max(w_hi, vh)
        elif and_prod:
            w_lo, w_hi = w_lo * vl, w_hi * vh
        else:
            w_lo, w_hi = min(w_lo, vl), min(w_hi, vh)
    if not w_hi > 0.0:
        return 0.0, 0.0
    n_cand = 0
    for i in range(n_in):
        t = ant[r, i]
        if t < 0:
            continue
        vl, vh = (1.0 - mu_hi[i, t], 1.0 - mu[i, t]) if neg[r, i] else (mu[i, t], mu_hi[i, t])
        dl, dh = (-dmu_hi[i, t], -dmu_lo[i, t]) if neg[r, i] else (dmu_lo[i, t], dmu_hi[i, t])
        if use_or and not or_probor:
            cand = vh >= w_lo
        elif not use_or and not and_prod:
            cand = vl <= w_hi
        else:
            # Product rule: dᵢ × the product of the others (1 − v for probor).
            o_lo, o_hi = 1.0, 1.0
            for j in range(n_in):
                tj = ant[r, j]
                if j == i or tj < 0:
                    continue
                ul, uh = (1.0 - mu_hi[j, tj], 1.0 - mu[j, tj]) if neg[r, j] else (mu[j, tj], mu_hi[j, tj])
                if use_or:
                    ul, uh = 1.0 - uh, 1.0 - ul
                o_lo, o_hi = o_lo * ul, o_hi * uh
            g_lo[r, i], g_hi[r, i] = _imul(dl, dh, o_lo, o_hi)
            continue
        if cand:
            n_cand += 1
            g_lo[r, i] = dl
            g_hi[r, i] = dh
        else:
            g_lo[r, i] = np.inf  # marks "not a candidate" until the candidates are counted
    if (use_or and not or_probor) or (not use_or and not and_prod):
        for i in range(n_in):
            if ant[r, i] < 0:
                continue
            if g_lo[r, i] == np.inf:
                g_lo[r, i] = 0.0
                g_hi[r, i] = 0.0
            elif n_cand > 1:  # another clause may be the one that sets the value: its gradient is 0 here
                g_lo[r, i] = min(g_lo[r, i], 0.0)
                g_hi[r, i] = max(g_hi[r, i], 0.0)
    for i in range(n_in):
        g_lo[r, i] *= wt[r]
        g_hi[r, i] *= wt[r]
    return w_lo * wt[r], w_hi * wt[r]


@nb.njit(cache=True)
def mamdani_slopes(lo, hi, centroid, fl, it):
    """Bounds of the centroid's gradient over boxes [lo, hi] (batch, n_in) → ((batch, n_out, n_in, 2), status).

    ``centroid`` (batch, n_out, 2) bounds the centroid over each box (the enclosure's).

    Status 1: the system's operators are not supported (module docstring); ``out`` is then not filled.
    Where nothing may fire on a box, its slopes are unbounded too.
    """
    in_p, in_n, in_rng, ant, neg, is_or, wt, con, _, _, out_p, out_rng, ops, gl_x, gl_w = _unpack(fl, it)
    n_in = in_n.shape[0]
    n_out = out_p.shape[0]
    n_rules = ant.shape[0]
    t_out = out_p.shape[1]
    batch = lo.shape[0]
    out = np.empty((batch, n_out, n_in, 2))
    and_prod, or_probor, imp_prod, agg, _ = _decode_ops(ops)
    if imp_prod or agg != AGG_MAX:
        return out, 1
    mu, _, _, sets_t, sets_h, counts, bp, fa, fb, ts, tx = _scratch(n_in, in_p.shape[1], n_out, max(t_out, 1))
    mu_hi = np.empty_like(mu)
    dmu_lo = np.empty_like(mu)
    dmu_hi = np.empty_like(mu)
    w_lo = np.empty(n_rules)
    w_hi = np.empty(n_rules)
    live = np.empty(n_rules, dtype=np.int64)
    g_lo = np.empty((n_rules, n_in))
    g_hi = np.empty((n_rules, n_in))
    h_lo = np.empty(t_out)
    h_hi = np.empty(t_out)
    hg_lo = np.empty((t_out, n_in))
    hg_hi = np.empty((t_out, n_in))
    o_terms = np.empty(t_out, dtype=np.int64)
    hl = np.empty(t_out)
    hh = np.empty(t_out)
    buf = np.empty((6, t_out + 2))
    mom = np.zeros((2, 4))
    a_side = np.zeros(2)
    for b in range(batch):
        for i in range(n_in):
            xl = min(max(lo[b, i], in_rng[i, 0]), in_rng[i, 1])
            xh = min(max(hi[b, i], in_rng[i, 0]), in_rng[i, 1])
            beyond = lo[b, i] < in_rng[i, 0] or hi[b, i] > in_rng[i, 1]
            for t in range(in_n[i]):
                pa, pb, pc, pd = in_p[i, t, 0], in_p[i, t, 1], in_p[i, t, 2], in_p[i, t, 3]
                mu[i, t], mu_hi[i, t] = _box_membership(xl, xh, pa, pb, pc, pd)
                if xh > xl:
                    sl, sh = _trap_slopes(xl, xh, pa, pb, pc, pd)
                    if beyond:  # the clipped part of the box: slope 0
                        sl, sh = min(sl, 0.0), max(sh, 0.0)
                else:
                    sl, sh = 0.0, 0.0  # a box of no width along this input: its slope is never used
                dmu_lo[i, t] = sl
                dmu_hi[i, t] = sh
        n_live = 0
        for r in range(n_rules):
            if is_or[r] == 0 and _surely_zero(r, ant, neg, n_in, mu, mu_hi):
                w_lo[r] = 0.0
                w_hi[r] = 0.0
                continue
            w_lo[r], w_hi[r] = _rule_slopes(r, ant, neg, is_or, wt, n_in, mu, mu_hi, dmu_lo, dmu_hi, and_prod,
                                            or_probor, g_lo, g_hi)
            if w_hi[r] > 0.0:
                live[n_live] = r
                n_live += 1
        for o in range(n_out):
            for t in range(t_out):
                h_lo[t] = 0.0
                h_hi[t] = 0.0
                for i in range(n_in):
                    hg_lo[t, i] = np.inf
                    hg_hi[t, i] = -np.inf
            for q in range(n_live):
                r = live[q]
                t = con[r, o]
                if t >= 0:
                    h_lo[t] = max(h_lo[t], w_lo[r])
                    h_hi[t] = max(h_hi[t], w_hi[r])
            for q in range(n_live):
                r = live[q]
                t = con[r, o]
                if t >= 0 and w_hi[r] >= h_lo[t]:  # r may be the largest of term t's rules
                    for i in range(n_in):
                        hg_lo[t, i] = min(hg_lo[t, i], g_lo[r, i])
                        hg_hi[t, i] = max(hg_hi[t, i], g_hi[r, i])
            n_terms = np.int64(0)  # not a literal (see _plateau_set)
            for t in range(t_out):
                if h_hi[t] > 0.0:
                    o_terms[n_terms] = t
                    hl[n_terms] = h_lo[t]
                    hh[n_terms] = h_hi[t]
                    n_terms += 1
            for side in range(2):
                m = 0
                for k in range(n_terms):
                    level = hl[k] if side == 0 else hh[k]
                    if level > 0.0:
                        sets_t[o, m] = o_terms[k]
                        sets_h[o, m] = level
                        m += 1
                counts[o] = m
                _split_moments_into(mom[side], o, sets_t, sets_h, counts, out_p, out_rng, imp_prod, agg, gl_x, gl_w,
                                    bp, fa, fb, ts, tx)
                a_side[side] = mom[side, 0] + mom[side, 2]
            a_lo = a_side[0]
            a_hi = a_side[1]
            rlo = out_rng[o, 0]
            rhi = out_rng[o, 1]
            for i in range(n_in):
                out[b, o, i, 0] = 0.0
                out[b, o, i, 1] = 0.0
            if not a_lo > 0.0:
                for i in range(n_in):
                    out[b, o, i, 0] = -np.inf
                    out[b, o, i, 1] = np.inf
                continue
            c_lo = max(centroid[b, o, 0], rlo)
            c_hi = min(centroid[b, o, 1], rhi)
            for k in range(n_terms):
                s_lo, s_hi = _centroid_slope(out_p[o], o_terms, n_terms, k, hl, hh, c_lo, c_hi, a_lo, a_hi, rlo,
                                             rhi, buf)
                t = o_terms[k]
                for i in range(n_in):
                    p_lo, p_hi = _imul(s_lo, s_hi, hg_lo[t, i], hg_hi[t, i])
                    out[b, o, i, 0] += p_lo
                    out[b, o, i, 1] += p_hi
            for i in range(n_in):
                pad = _WIDEN * (abs(out[b, o, i, 0]) + abs(out[b, o, i, 1]))
                out[b, o, i, 0] -= pad
                out[b, o, i, 1] += pad
    return out, 0
