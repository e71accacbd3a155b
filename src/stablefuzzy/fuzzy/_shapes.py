"""Analytic facts about each membership family: where it is not smooth, where it equals a level, its slope.

The exact curved-term defuzzification (:mod:`stablefuzzy.fuzzy._exact`) splits the output axis wherever the
aggregate may not be smooth. For each family this module gives

- :func:`kinks` — the abscissae where μ is not analytic (vertices, the joints of two-sided and spline functions,
  the zero of |sig₁ − sig₂|, the centre of a bell |u|^(2b));
- :func:`level_points` — the x where μ(x) = h, in closed form: trimf/trapmf (linear), gaussmf
  c ± σ√(−2 ln h), gauss2mf, gbellmf c ± a((1 − h)/h)^(1/(2b)), sigmf c + ln(h/(1 − h))/a, dsigmf with equal
  slopes and psigmf with opposite slopes (a quadratic in e^(−a(x − c₁))), smf/zmf (square roots), pimf (b ≤ c).
  ``None`` where the family has no closed form for these parameters: the caller then brackets the roots
  numerically;
- :func:`derivative` — dμ/dx where μ is smooth;
- :func:`peaks` — the maxima of μ between its kinks, in closed form (``None`` where the family has none for
  these parameters: the caller then searches with :func:`curvature_bound`);
- :func:`landmarks` — where to cut the axis so that no quadrature interval is much wider than a curved term's
  own scale near it (a feature narrower than the spacing of 15 Gauss–Kronrod nodes is invisible to them).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy.membership import (
    SMF,
    ZMF,
    DSigMF,
    Gauss2MF,
    GaussMF,
    GbellMF,
    MembershipFunction,
    PiMF,
    PSigMF,
    SigMF,
    TrapMF,
    TriMF,
    sigmoid_q,
)

__all__ = ["curvature_bound", "cusps", "derivative", "kinks", "landmarks", "level_points", "peaks"]

Array = NDArray[np.float64]


def kinks(mf: MembershipFunction) -> tuple[float, ...]:
    """Abscissae where ``mf`` is not analytic (may include points where it is; never misses one)."""
    p = mf.params
    if isinstance(mf, TriMF | TrapMF | Gauss2MF):
        return tuple(p) if not isinstance(mf, Gauss2MF) else (p[1], p[3])
    if isinstance(mf, GbellMF):
        return (p[2],)
    if isinstance(mf, DSigMF):
        a1, c1, a2, c2 = p
        return ((a1 * c1 - a2 * c2) / (a1 - a2),) if a1 != a2 else ()
    if isinstance(mf, SMF | ZMF):
        return (p[0], 0.5 * (p[0] + p[1]), p[1])
    if isinstance(mf, PiMF):
        a, b, c, d = p
        return (a, 0.5 * (a + b), b, c, 0.5 * (c + d), d)
    return ()  # gaussmf, sigmf, psigmf: analytic everywhere


def peaks(mf: MembershipFunction) -> tuple[float, ...] | None:
    """Every point where μ has a local maximum between its kinks (a stationary point, not a plateau), or None.

    Between consecutive kinks (:func:`kinks`) each family is monotone, constant, or has these maxima: gaussmf
    its centre c; gauss2mf with c₁ > c₂ the peak of the product of its two halves on (c₂, c₁), at
    (c₁σ₂² + c₂σ₁²)/(σ₁² + σ₂²); dsigmf with equal slopes (c₁ + c₂)/2 (μ' = a(q₁ − q₂) vanishes only where
    a(x − c₁) = −a(x − c₂)); psigmf with opposite slopes (c₁ + c₂)/2 (the same argument for (log μ)'). trimf,
    trapmf, gbellmf (monotone on each side of its centre, a kink), sigmf, smf, zmf and pimf with b ≤ c have none.
    None — no closed form — for dsigmf with unequal slopes, psigmf with other slopes and pimf with b > c.
    """
    p = mf.params
    if isinstance(mf, GaussMF):
        return (p[1],)
    if isinstance(mf, Gauss2MF):
        s1, c1, s2, c2 = p
        return ((c1 * s2 * s2 + c2 * s1 * s1) / (s1 * s1 + s2 * s2),) if c1 > c2 else ()
    if isinstance(mf, DSigMF):
        return (0.5 * (p[1] + p[3]),) if p[0] == p[2] and p[0] != 0.0 else (() if p[0] == p[2] else None)
    if isinstance(mf, PSigMF):
        return (0.5 * (p[1] + p[3]),) if p[2] == -p[0] and p[0] != 0.0 else (() if p[0] == p[2] == 0.0 else None)
    if isinstance(mf, PiMF):
        return () if p[1] <= p[2] else None
    if isinstance(mf, TriMF | TrapMF | GbellMF | SigMF | SMF | ZMF):
        return ()
    return None


def cusps(mfs: list[MembershipFunction]) -> Array:
    """Centres of the bells among ``mfs`` whose |u|^(2b) is not smooth enough for Gauss–Kronrod: 0 < |b| < 1.

    Near its centre a bell is 1 − |u|^(2b) + … (b > 0; |u|^(2|b|) − … for b < 0): on an interval [c, c + L]
    the 15-point rule and its 7-point sub-rule both err by ∝ L^(1 + 2|b|), so the error estimate is faithful
    but shrinks only as fast as L^(1 + 2|b|) — slower than the L-proportional budget of the adaptive bisection
    when 2|b| < 1 (the cusp, b < ½, where μ' is unbounded); it meets a fixed budget once L ≲ (1e-13)^(1/(1 + 2|b|)),
    ≥ 1e-13 of the range for every b > 0. (2|b| = 1 is analytic on each side; 1 < 2|b| < 2 converges by
    itself, listed for safety; b ≥ 1 is smooth enough.)
    """
    out = [mf.params[2] for mf in mfs if isinstance(mf, GbellMF) and 0.0 < abs(mf.params[1]) < 1.0]
    return np.unique(np.array(out, dtype=np.float64))


def _features(mf: MembershipFunction) -> tuple[tuple[float, float], ...]:
    """(centre, scale) of each curved feature of ``mf``: where it changes, and over what width."""
    p = mf.params
    if isinstance(mf, GaussMF):
        return ((p[1], abs(p[0])),)
    if isinstance(mf, Gauss2MF):
        return ((p[1], abs(p[0])), (p[3], abs(p[2])))
    if isinstance(mf, GbellMF):
        return ((p[2], abs(p[0])),)
    if isinstance(mf, SigMF):
        return ((p[1], 1.0 / abs(p[0])),) if p[0] != 0.0 else ()
    if isinstance(mf, DSigMF | PSigMF):
        return tuple((c, 1.0 / abs(a)) for a, c in ((p[0], p[1]), (p[2], p[3])) if a != 0.0)
    return ()  # piecewise polynomial between its kinks: 15 nodes integrate a quadratic exactly


def landmarks(mf: MembershipFunction, lo: float, hi: float) -> Array:
    """Cut points in (lo, hi) at c and c ± s·2^k (k ≥ −1, up to the range) for each curved feature (c, s).

    Between two consecutive cut points a term hides no feature narrower than the interval: it is monotone there
    (its centre is at least one interval away) or its turning point lies in an interval no wider than its
    scale, so a 15-point Gauss–Kronrod rule and its 7-point Gauss sub-rule both see it, and their difference
    is a faithful error estimate (the adaptive bisection continues where it is not yet small). Without the cuts
    a term 0.05 wide in a kink-free piece 4 wide (psigmf with slopes ±300) fell between all 15 nodes: both
    rules agreed on the area without it (issue 20, seed 38154: the bisector 0.1 of the range off).
    """
    width = hi - lo
    out = []
    for c, s in _features(mf):
        if not (np.isfinite(c) and np.isfinite(s) and s > 0.0):
            continue
        n = max(int(np.ceil(np.log2(max(width, abs(c - lo), abs(c - hi)) / s))) + 2, 1)
        steps = s * 2.0 ** np.arange(-1, min(n, 1100))
        out.append(np.concatenate(([c], c - steps, c + steps)))
    x = np.concatenate(out) if out else np.zeros(0)
    return x[(x > lo) & (x < hi)]


def _smf_level(a: float, b: float, h: Array) -> Array:
    """x with smf(x; a, b) = h (one per h; NaN for h ∉ (0, 1) or a step)."""
    if a >= b:
        return np.full(h.shape, np.nan)
    low = a + (b - a) * np.sqrt(np.clip(h, 0.0, 0.5) / 2.0)
    high = b - (b - a) * np.sqrt(np.clip(1.0 - h, 0.0, 0.5) / 2.0)
    return np.where(h <= 0.5, low, high)


def _quadratic_u(qa: Array, qb: Array, qc: Array) -> Array:
    """Positive roots of qa·u² + qb·u + qc = 0 (two columns, NaN where absent)."""
    disc = qb * qb - 4.0 * qa * qc
    sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    # Numerically stable pair: q = −(b + sign(b)√disc)/2, roots q/a and c/q.
    q = -0.5 * (qb + np.copysign(sq, qb))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.stack((q / qa, qc / q), axis=-1)
    return np.where(r > 0.0, r, np.nan)


def level_points(mf: MembershipFunction, h: Array) -> Array | None:
    """Points where ``mf`` equals each level h ∈ (0, 1): shape (len(h), k), NaN where absent; None: no closed form."""
    p = mf.params
    h = np.asarray(h, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if isinstance(mf, TriMF):
            a, b, c = p
            return np.stack((a + h * (b - a), c - h * (c - b)), axis=-1)
        if isinstance(mf, TrapMF):
            a, b, c, d = p
            return np.stack((a + h * (b - a), d - h * (d - c)), axis=-1)
        if isinstance(mf, GaussMF | Gauss2MF):
            r = np.sqrt(-2.0 * np.log(h))
            if isinstance(mf, GaussMF):
                s, c = abs(p[0]), p[1]
                return np.stack((c - s * r, c + s * r), axis=-1)
            s1, c1, s2, c2 = abs(p[0]), p[1], abs(p[2]), p[3]
            return np.stack((c1 - s1 * r, c2 + s2 * r), axis=-1) if c1 <= c2 else None
        if isinstance(mf, GbellMF):
            a, b, c = p
            if b <= 0.0:
                return None
            r = abs(a) * ((1.0 - h) / h) ** (1.0 / (2.0 * b))
            return np.stack((c - r, c + r), axis=-1)
        if isinstance(mf, SigMF):
            a, c = p
            return (c + np.log(h / (1.0 - h)) / a)[:, None] if a != 0.0 else np.full((h.size, 1), np.nan)
        if isinstance(mf, DSigMF):
            a1, c1, a2, c2 = p
            if a1 != a2 or a1 == 0.0:
                return None
            k = np.exp(a1 * (c2 - c1))  # e^(−a(x − c₂)) = k·u with u = e^(−a(x − c₁))
            cols = [_quadratic_u(d * k, d * (1.0 + k) - (k - 1.0), d) for d in (h, -h)]  # s₁ − s₂ = ±h
            u = np.concatenate(cols, axis=-1)
            return None if not np.isfinite(k) else c1 - np.log(u) / a1
        if isinstance(mf, PSigMF):
            a1, c1, a2, c2 = p
            if a2 != -a1 or a1 == 0.0:
                return None
            k = np.exp(a1 * (c1 - c2))  # u·v = k with u = e^(−a₁(x − c₁)), v = e^(−a₂(x − c₂))
            u = _quadratic_u(h, h * (1.0 + k) - 1.0, h * k)
            return None if not np.isfinite(k) else c1 - np.log(u) / a1
        if isinstance(mf, SMF):
            return _smf_level(p[0], p[1], h)[:, None]
        if isinstance(mf, ZMF):
            return -_smf_level(-p[1], -p[0], h)[:, None]
        if isinstance(mf, PiMF):
            a, b, c, d = p
            if b > c:
                return None
            return np.stack((_smf_level(a, b, h), -_smf_level(-d, -c, h)), axis=-1)
    return None


def _smf_slope(a: float, b: float, x: Array) -> Array:
    if a >= b:
        return np.zeros_like(x)
    mid = 0.5 * (a + b)
    s = 4.0 / (b - a) ** 2
    return np.where((x > a) & (x <= mid), s * (x - a), np.where((x > mid) & (x < b), s * (b - x), 0.0))


def derivative(mf: MembershipFunction, x: Array) -> Array:
    """dμ/dx at x (one-sided at kinks; the caller only asks inside smooth pieces)."""
    p = mf.params
    x = np.asarray(x, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        if isinstance(mf, TriMF | TrapMF):
            xs, _ = mf.vertices()
            a, b, c, d = xs
            zero = np.zeros_like(x)
            up = np.where((x > a) & (x < b), 1.0 / (b - a), 0.0) if b > a else zero
            down = np.where((x > c) & (x < d), -1.0 / (d - c), 0.0) if d > c else zero
            return np.zeros_like(x) + up + down
        mu = mf(x)
        if isinstance(mf, GaussMF):
            return -(x - p[1]) / (p[0] * p[0]) * mu
        if isinstance(mf, Gauss2MF):
            s1, c1, s2, c2 = p
            g = np.where(x < c1, -(x - c1) / (s1 * s1), 0.0) + np.where(x > c2, -(x - c2) / (s2 * s2), 0.0)
            return g * mu
        if isinstance(mf, GbellMF):
            a, b, c = p
            u = (x - c) / a
            t = np.abs(u) ** (2.0 * b - 1.0) * np.sign(u)
            return np.where(u == 0.0, 0.0, -mu * mu * 2.0 * b * t / a)
        if isinstance(mf, SigMF):
            return np.asarray(p[0] * sigmoid_q(p[0], p[1], x), dtype=np.float64)
        if isinstance(mf, DSigMF | PSigMF):
            a1, c1, a2, c2 = p
            g1, g2 = np.asarray(SigMF((a1, c1))(x)), np.asarray(SigMF((a2, c2))(x))
            dg1, dg2 = a1 * sigmoid_q(a1, c1, x), a2 * sigmoid_q(a2, c2, x)
            if isinstance(mf, PSigMF):
                return np.asarray(dg1 * g2 + g1 * dg2, dtype=np.float64)
            sign = np.sign(a1 * (x - c1) - a2 * (x - c2))  # sig is increasing: sign(sig(z₁) − sig(z₂))
            return np.asarray(sign * (dg1 - dg2), dtype=np.float64)
        if isinstance(mf, SMF):
            return _smf_slope(p[0], p[1], x)
        if isinstance(mf, ZMF):
            return -_smf_slope(-p[1], -p[0], -x)
        if isinstance(mf, PiMF):
            a, b, c, d = p
            s, z = SMF((a, b))(x), ZMF((c, d))(x)
            return _smf_slope(a, b, x) * z - s * _smf_slope(-d, -c, -x)
    raise TypeError(f"{mf.matlab_name}: no derivative")


# ------------------------------------------------------------------------------------------------ curvature bounds
#: max over s ∈ [0, 1] of s(1 − s)|1 − 2s| = 1/(6√3) ≈ 0.0962: |sig''| ≤ a²·min(q, this) with q = sup s(1 − s).
_SIG_CURVE = 1.0 / (6.0 * np.sqrt(3.0))


def _gauss_sups(s: float, c: float, lo: Array, hi: Array) -> tuple[Array, Array, Array]:
    """Sound sups of |g|, |g'|, |g''| of exp(−u²/2), u = (x − c)/s, over [lo, hi] (g'' = (u² − 1)g/s²)."""
    ua, ub = (lo - c) / s, (hi - c) / s
    umin2 = np.where((ua <= 0.0) & (ub >= 0.0), 0.0, np.minimum(ua * ua, ub * ub))
    umax2 = np.maximum(ua * ua, ub * ub)
    top = np.exp(-0.5 * umin2)  # g is largest at the point of [lo, hi] nearest c
    s2 = s * s
    return top, np.sqrt(umax2) / abs(s) * top, np.maximum(np.abs(umin2 - 1.0), np.abs(umax2 - 1.0)) / s2 * top


def _sig_sups(a: float, c: float, lo: Array, hi: Array) -> tuple[Array, Array, Array]:
    """Sups of |σ|, |σ'| = |a|q, |σ''| = a²q|1 − 2σ| (q = σ(1 − σ), unimodal with its peak at c)."""
    sa, sb = SigMF((a, c))(lo), SigMF((a, c))(hi)
    q = sigmoid_q(a, c, np.clip(c, lo, hi))  # accurate where σ rounds to 1 (σ(1 − σ) would give 0: unsound)
    return np.maximum(sa, sb), abs(a) * q, a * a * np.minimum(q, _SIG_CURVE)


def _spline_sups(a: float, b: float, lo: Array, hi: Array) -> tuple[Array, Array, Array]:
    """smf(a, b) (and a mirrored zmf): |μ'| ≤ 2/(b − a), |μ''| = 4/(b − a)² where [lo, hi] meets (a, b), else 0."""
    inside = (hi > a) & (lo < b) if b > a else np.zeros(lo.shape, dtype=bool)
    w = b - a if b > a else 1.0
    return np.ones_like(lo), np.where(inside, 2.0 / w, 0.0), np.where(inside, 4.0 / (w * w), 0.0)


def _product(f: tuple[Array, Array, Array], g: tuple[Array, Array, Array]) -> tuple[Array, Array, Array]:
    """Sups for a product: |fg| ≤ F0G0, |(fg)'| ≤ F1G0 + F0G1, |(fg)''| ≤ F2G0 + 2F1G1 + F0G2."""
    return f[0] * g[0], f[1] * g[0] + f[0] * g[1], f[2] * g[0] + 2.0 * f[1] * g[1] + f[0] * g[2]


def _bell_curvature(a: float, b: float, c: float, lo: Array, hi: Array) -> Array:
    """Bound of |μ''| for gbellmf on [lo, hi].

    With u = |x − c|/|a|, t = u^(2b), μ = 1/(1 + t): |μ''| = 2|b|·t/((1 + t)²u²)·|(2b − 1) − 4bt/(1 + t)|/a²
    ≤ 2|b|(|2b − 1| + 4|b|)/a² · G, where G = sup t/((1 + t)²u²) ≤ min(1/(4u²), u^(−2|b|−2), u^(2|b|−2))
    (t/(1 + t)² ≤ min(¼, t, 1/t)), each taken at the end of [u_lo, u_hi] where it is largest.
    """
    if b == 0.0:
        return np.zeros_like(lo)
    ua, ub = np.abs(lo - c) / abs(a), np.abs(hi - c) / abs(a)
    u_lo = np.where((lo <= c) & (hi >= c), 0.0, np.minimum(ua, ub))
    u_hi = np.maximum(ua, ub)
    bb = abs(b)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        g = np.minimum(0.25 / (u_lo * u_lo), u_lo ** (-2.0 * bb - 2.0))
        g = np.minimum(g, u_hi ** (2.0 * bb - 2.0) if bb >= 1.0 else u_lo ** (2.0 * bb - 2.0))
    return 2.0 * bb * (abs(2.0 * b - 1.0) + 4.0 * bb) / (a * a) * g


def curvature_bound(mf: MembershipFunction, lo: Array, hi: Array) -> Array:
    """A sound upper bound of |μ''| on each interval [lo, hi] that holds no kink of ``mf`` (inf where unbounded).

    Local, so that it shrinks with μ in the tails (a global bound would make a root search in a Gaussian's tail
    subdivide without end). Derived per family from the closed-form second derivative; products by the product
    rule on sups of |f|, |f'|, |f''|.
    """
    p = mf.params
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    mid = 0.5 * (lo + hi)
    one = (np.ones_like(lo), np.zeros_like(lo), np.zeros_like(lo))
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        if isinstance(mf, TriMF | TrapMF):
            return np.zeros_like(lo)
        if isinstance(mf, GaussMF):
            return _gauss_sups(p[0], p[1], lo, hi)[2]
        if isinstance(mf, Gauss2MF):  # left factor active below c1, right above c2 (pieces split there)
            left = _gauss_sups(p[0], p[1], lo, hi)
            right = _gauss_sups(p[2], p[3], lo, hi)
            f = tuple(np.where(mid < p[1], x, y) for x, y in zip(left, one, strict=True))
            g = tuple(np.where(mid > p[3], x, y) for x, y in zip(right, one, strict=True))
            return _product(f, g)[2]  # type: ignore[arg-type]
        if isinstance(mf, GbellMF):
            return _bell_curvature(p[0], p[1], p[2], lo, hi)
        if isinstance(mf, SigMF):
            return _sig_sups(p[0], p[1], lo, hi)[2]
        if isinstance(mf, DSigMF):
            return _sig_sups(p[0], p[1], lo, hi)[2] + _sig_sups(p[2], p[3], lo, hi)[2]
        if isinstance(mf, PSigMF):
            return _product(_sig_sups(p[0], p[1], lo, hi), _sig_sups(p[2], p[3], lo, hi))[2]
        if isinstance(mf, SMF):
            return _spline_sups(p[0], p[1], lo, hi)[2]
        if isinstance(mf, ZMF):
            return _spline_sups(p[0], p[1], lo, hi)[2]
        if isinstance(mf, PiMF):
            return _product(_spline_sups(p[0], p[1], lo, hi), _spline_sups(p[2], p[3], lo, hi))[2]
    raise TypeError(f"{mf.matlab_name}: no curvature bound")
