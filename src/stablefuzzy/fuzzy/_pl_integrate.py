"""Exact integrals of aggregated piecewise-linear implied sets (the closed-form centroid of eq. (11)).

Each implied set is a trapezoid of height h. Between consecutive breakpoints (the range ends and every vertex)
every set is linear, so ``sum`` aggregation integrates exactly by the trapezoid rule, ``max`` aggregation is
the upper envelope of lines (linear between pairwise crossings, which are added), and ``probor`` is a
polynomial of degree m integrated exactly by Gauss–Legendre. Compiled with numba; used by
:mod:`stablefuzzy.fuzzy._pl_kernel`.
"""

from __future__ import annotations

import numba as nb

AGG_MAX = 0
AGG_SUM = 1
AGG_PROBOR = 2
#: Sum over the implied set of every rule, duplicates not merged: eq. (11)'s area-weighted centres.
AGG_SUM_PER_RULE = 3


@nb.njit(cache=True)
def _segment_moments(x0, y0, x1, y1, lo, hi):
    """∫y and ∫t·y over [x0, x1] ∩ [lo, hi] of the line through (x0, y0), (x1, y1)."""
    if x1 <= x0:
        return 0.0, 0.0
    xl = x0 if x0 > lo else lo
    xr = x1 if x1 < hi else hi
    if xr <= xl:
        return 0.0, 0.0
    s = (y1 - y0) / (x1 - x0)
    yl = y0 + s * (xl - x0)
    yr = y0 + s * (xr - x0)
    w = xr - xl
    return 0.5 * w * (yl + yr), w / 6.0 * (xl * (2.0 * yl + yr) + xr * (yl + 2.0 * yr))


@nb.njit(cache=True)
def _trapezoid_moments(x0, x1, x2, x3, h, lo, hi):
    """∫y and ∫t·y over [lo, hi] of the trapezoid (x0, x1, x2, x3) of height h: its three edges."""
    a1, m1 = _segment_moments(x0, 0.0, x1, h, lo, hi)
    a2, m2 = _segment_moments(x1, h, x2, h, lo, hi)
    a3, m3 = _segment_moments(x2, h, x3, 0.0, lo, hi)
    return a1 + a2 + a3, m1 + m2 + m3


@nb.njit(cache=True)
def _set_value(xa, xb, x0, x1, x2, x3, h):
    """Values at xa and xb of the implied trapezoid (x0, x1, x2, x3; height h) on a breakpoint interval.

    [xa, xb] contains no vertex inside, so one linear piece holds there; it is chosen at the midpoint.
    """
    xm = 0.5 * (xa + xb)
    if xm < x1:
        return h * (xa - x0) / (x1 - x0), h * (xb - x0) / (x1 - x0)
    if xm <= x2:
        return h, h
    return h * (x3 - xa) / (x3 - x2), h * (x3 - xb) / (x3 - x2)


@nb.njit(cache=True)
def integrate(terms, levels, m, p, lo, hi, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts, tx):
    """∫μ and ∫yμ over [lo, hi] of the aggregate of m implied sets (term index, level).

    Each implied set is a trapezoid of height h: with min implication the term clipped at h, vertices
    (a, a + h(b − a), d − h(d − c), d); with prod implication the term scaled by h, vertices (a, b, c, d).
    ``bp``, ``fa``, ``fb``, ``ts``, ``tx`` are scratch buffers (≥ 3 + 4m, ≥ m, ≥ m, ≥ m(m−1)/2 + 2, (m, 4)).
    """
    area, moment, _, _ = integrate_split(terms, levels, m, p, lo, hi, hi, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts,
                                         tx)
    return area, moment


@nb.njit(cache=True, inline="always")
def integrate_split(terms, levels, m, p, lo, split, hi, imp_prod, agg, gl_x, gl_w, bp, fa, fb, ts, tx):
    """(∫μ, ∫yμ over [lo, split], ∫μ, ∫yμ over [split, hi]) in one pass (lo ≤ split ≤ hi; see :func:`integrate`).

    ``split`` is one more breakpoint: each side's pieces, and the order they are summed in, are those of
    :func:`integrate` over that side alone (the same numbers), with the sets and breakpoints prepared once.
    """
    for k in range(m):
        t = terms[k]
        a, b, c, d = p[t, 0], p[t, 1], p[t, 2], p[t, 3]
        h = levels[k]
        tx[k, 0] = a
        tx[k, 3] = d
        if imp_prod or h >= 1.0:
            tx[k, 1] = b
            tx[k, 2] = c
        else:
            tx[k, 1] = a + h * (b - a)
            tx[k, 2] = d - h * (d - c)
    area = 0.0
    moment = 0.0
    if agg == AGG_SUM or agg == AGG_SUM_PER_RULE or m == 1:
        # Linear in the sets: the sum of the closed-form integrals of the three edges of each trapezoid.
        right_a = 0.0
        right_m = 0.0
        for k in range(m):
            h = levels[k]
            x0, x1, x2, x3 = tx[k, 0], tx[k, 1], tx[k, 2], tx[k, 3]
            if split > lo:
                da, dm = _trapezoid_moments(x0, x1, x2, x3, h, lo, split)
                area += da
                moment += dm
            if hi > split:
                da, dm = _trapezoid_moments(x0, x1, x2, x3, h, split, hi)
                right_a += da
                right_m += dm
        return area, moment, right_a, right_m

    # Breakpoints: the range ends and every vertex inside; then insertion sort (nearly sorted input).
    nb_ = 0
    bp[nb_] = lo
    nb_ += 1
    for k in range(m):
        for j in range(4):
            v = tx[k, j]
            if lo < v < hi and (j == 0 or v > tx[k, j - 1]):
                bp[nb_] = v
                nb_ += 1
    if lo < split < hi:
        bp[nb_] = split
        nb_ += 1
    bp[nb_] = hi
    nb_ += 1
    for i in range(1, nb_):
        v = bp[i]
        j = i - 1
        while j >= 0 and bp[j] > v:
            bp[j + 1] = bp[j]
            j -= 1
        bp[j + 1] = v

    left_a = 0.0
    left_m = 0.0
    switched = False
    for i in range(nb_ - 1):
        xa = bp[i]
        xb = bp[i + 1]
        if not switched and xa >= split:  # the first piece right of the split: the left side is done
            left_a, left_m, area, moment, switched = area, moment, 0.0, 0.0, True
        if xb <= xa:
            continue
        active = 0
        for k in range(m):
            if xb <= tx[k, 0] or xa >= tx[k, 3]:
                continue
            fa[active], fb[active] = _set_value(xa, xb, tx[k, 0], tx[k, 1], tx[k, 2], tx[k, 3], levels[k])
            active += 1
        if active == 0:
            continue
        w = xb - xa
        if active == 1:
            ya = fa[0]
            yb = fb[0]
            area += 0.5 * w * (ya + yb)
            moment += w / 6.0 * (xa * (2.0 * ya + yb) + xb * (ya + 2.0 * yb))
        elif agg == AGG_MAX:
            # Upper envelope of lines: linear between the pairwise crossings inside (0, 1), which are added.
            nt = 0
            ts[nt] = 0.0
            nt += 1
            for k in range(active):
                for j in range(k + 1, active):
                    da = fa[k] - fa[j]
                    db = fb[k] - fb[j]
                    if da * db < 0.0:
                        ts[nt] = da / (da - db)
                        nt += 1
            ts[nt] = 1.0
            nt += 1
            for q in range(2, nt - 1):
                v = ts[q]
                j = q - 1
                while j >= 1 and ts[j] > v:
                    ts[j + 1] = ts[j]
                    j -= 1
                ts[j + 1] = v
            y0 = fa[0]
            for k in range(1, active):
                if fa[k] > y0:
                    y0 = fa[k]
            x0 = xa
            for q in range(1, nt):
                t1 = ts[q]
                y1 = 0.0
                for k in range(active):
                    v1 = fa[k] + (fb[k] - fa[k]) * t1
                    if v1 > y1:
                        y1 = v1
                x1 = xb if q == nt - 1 else xa + w * t1
                ww = x1 - x0
                area += 0.5 * ww * (y0 + y1)
                moment += ww / 6.0 * (x0 * (2.0 * y0 + y1) + x1 * (y0 + 2.0 * y1))
                x0 = x1
                y0 = y1
        else:
            # probor: 1 − Π(1 − f_k), a polynomial of degree `active`; Gauss–Legendre with
            # ceil((active + 2) / 2) nodes integrates it and y times it exactly.
            n_gl = min((active + 3) // 2, gl_x.shape[0])
            for q in range(n_gl):
                t = gl_x[n_gl - 1, q]
                prod = 1.0
                for k in range(active):
                    prod *= 1.0 - (fa[k] + (fb[k] - fa[k]) * t)
                y = 1.0 - prod
                x = xa + w * t
                area += w * gl_w[n_gl - 1, q] * y
                moment += w * gl_w[n_gl - 1, q] * x * y
    if not switched:  # every piece left of the split
        return area, moment, 0.0, 0.0
    return left_a, left_m, area, moment
