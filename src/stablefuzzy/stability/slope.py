"""Sound sector bounds of a steer law on an interval of its surface: τ(x) = κ·s̄ + ν, κ ∈ [α, β], |ν| ≤ ν̄.

The sampled-data certificate (:mod:`stablefuzzy.stability.sampled`) replaces the law by a gain that may
change every sample. On the region it certifies — |s̄| ≤ Y (and, for the two-input laws, the normalised box
|x₁|, |x₂| ≤ 1 where the inputs are not clipped) — every value of the law is written as

    τ = κ s̄ + ν,    α ≤ κ ≤ β  where |s̄| ≥ s₀,      ν = τ − β s̄,  |ν| ≤ ν̄  where |s̄| < s₀,

i.e. a sector [α, β] of the secant gain τ/s̄ outside a thin origin band |s̄| < s₀, and there a bounded torque.
The bounds are **sound**, as for eq. (12)/(14):

- :class:`~stablefuzzy.controllers.laws.SwitchingLaw`: in closed form. τ/s̄ = (K₁ + K₂|s̄|)/Φ inside the layer
  (increasing), K₁/|s̄| + K₂ outside (decreasing): β = K₁/Φ + K₂, α = min(K₁/Φ, τ(Y)/Y); no band.
- fuzzy laws: branch and bound on boxes of the inputs with the interval enclosures of the exact centroid
  (:func:`~stablefuzzy.stability.continuous.enclose`). On a box with s̄ ∈ [a, b], 0 < a, and τ ∈ [f_lo, f_hi],
  τ/s̄ ∈ [f_lo/b or f_lo/a, f_hi/a or f_hi/b] (by the signs); the negative side likewise. Boxes whose bounds are
  looser than ``rtol`` against the exact ratio at the midpoints are split, within a budget; the final α, β are
  the extremes over all boxes — an outer bound, never a sample. Boxes that reach into the band (or are too
  small to split) contribute |τ| + β|s̄| to ν̄. For the two-input laws a box those bounds would split is first
  tried by the mean-value bounds on the slope enclosure of the centroid (:mod:`.monotone`): τ − k s̄ as one
  function, of second order in the box.

``slope_at_origin`` is the law's small-signal gain dτ/ds̄ at 0 (closed form for the SMC, the secant at
10⁻⁹·Φ by exact evaluation for the fuzzy laws): the gain of the loop linearised at the equilibrium, used for
the witness of a violation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._checks import check_positive
from stablefuzzy.controllers.laws import ClosedFormLaw, FuzzyPDLaw, FuzzySMCLaw, SteerLaw
from stablefuzzy.errors import ParameterError
from stablefuzzy.stability.continuous import enclose
from stablefuzzy.stability.monotone import corner_lower, slopes, supports_slopes

__all__ = ["LawSector", "clipped_sector", "law_sector", "origin_slope", "secant_floor"]


@dataclass(frozen=True, slots=True)
class LawSector:
    """Sector of the secant gain τ/s̄ of a law on |s̄| ≤ ``s_max`` (module docstring).

    Attributes
    ----------
    alpha, beta : float
        α ≤ τ/s̄ ≤ β for s₀ ≤ |s̄| ≤ Y [N·m·s/rad].
    s_max : float
        Y [rad/s].
    band : float
        s₀ [rad/s] (0: none).
    band_torque : float
        ν̄ [N·m].
    slope_at_origin : float
        dτ/ds̄ at 0 [N·m·s/rad].
    n_boxes : int
        Boxes examined.
    """

    alpha: float
    beta: float
    s_max: float
    band: float
    band_torque: float
    slope_at_origin: float
    n_boxes: int


def _ratio_bounds(f_lo: NDArray, f_hi: NDArray, a: NDArray, b: NDArray) -> tuple[NDArray, NDArray]:
    """Bounds of τ/s for τ ∈ [f_lo, f_hi], |s| ∈ [a, b] on the positive side (0 < a ≤ b)."""
    lo = np.where(f_lo >= 0, f_lo / b, f_lo / a)
    hi = np.where(f_hi >= 0, f_hi / a, f_hi / b)
    return lo, hi


def _closed_form_sector(law: ClosedFormLaw, s_max: float) -> LawSector:
    alpha, beta = law.secant(s_max)
    return LawSector(alpha=alpha, beta=beta, s_max=s_max, band=0.0, band_torque=0.0,
                     slope_at_origin=law.origin_slope, n_boxes=0)


def origin_slope(law: SteerLaw, *, s_max: float) -> float:
    """dτ/ds̄ at 0 [N·m·s/rad] (module docstring): K₁/Φ for the SMC; for a fuzzy law the secant over
    ±10⁻⁹·Y (along the diagonal x₁ = x₂ of a two-input law), by exact evaluation."""
    if law.system is None:
        return _closed_form(law, "origin_slope").origin_slope
    if law.n_inputs == 2:
        ns = law.input_scale
        eps = 1e-9 * s_max / ns
        t = law.torque(np.array([[eps / 2, eps / 2], [-eps / 2, -eps / 2]]))
        return float(t[0] - t[1]) / (2 * eps * ns)
    if law.n_inputs == 1:
        eps = 1e-9 * min(s_max, law.input_scale)
        t = law.torque(np.array([eps, -eps]))
        return float(t[0] - t[1]) / (2 * eps)
    raise TypeError(f"origin_slope: no slope for a {type(law).__name__} with {law.n_inputs} inputs")


def _closed_form(law: SteerLaw, what: str) -> ClosedFormLaw:
    if not isinstance(law, ClosedFormLaw):
        raise TypeError(f"{what}: a law without a fuzzy system must be a ClosedFormLaw (secant, origin_slope, "
                        f"c_code), got a {type(law).__name__}")
    return law


def _refine(lo, hi, r_mid, rtol):
    """Which boxes to split: their bound is looser than rtol against the exact extremes at the midpoints."""
    best_hi, best_lo = float(r_mid.max()), float(r_mid.min())
    return (hi > best_hi * (1 + rtol)) | (lo < best_lo * (1 - rtol))


def _sector_1d(law: FuzzySMCLaw, s_max: float, band: float, rtol: float, max_boxes: int) -> LawSector:
    n_scale, g = law.input_scale, law.output_scale
    edges = np.geomspace(band, s_max, 400)
    boxes = np.concatenate((np.stack((edges[:-1], edges[1:]), 1), -np.stack((edges[1:], edges[:-1]), 1)))
    alpha, beta, n_boxes = np.inf, -np.inf, 0
    while boxes.size:
        n_boxes += boxes.shape[0]
        f_lo, f_hi = enclose(law.system, (boxes[:, :1] / n_scale), (boxes[:, 1:] / n_scale))
        f_lo, f_hi = g * f_lo[:, 0], g * f_hi[:, 0]
        pos = boxes[:, 0] > 0
        a, b = np.abs(boxes).min(axis=1), np.abs(boxes).max(axis=1)
        # Negative side: τ/s = (−τ)/|s| with −τ ∈ [−f_hi, −f_lo].
        lo, hi = _ratio_bounds(np.where(pos, f_lo, -f_hi), np.where(pos, f_hi, -f_lo), a, b)
        mid = boxes.mean(axis=1)
        split = _refine(lo, hi, law.torque(mid) / mid, rtol) & (b - a > 1e-9 * b) & (n_boxes < max_boxes)
        done = ~split
        alpha, beta = min(alpha, float(lo[done].min(initial=np.inf))), max(beta, float(hi[done].max(initial=-np.inf)))
        rest = boxes[split]
        m = rest.mean(axis=1)
        boxes = np.concatenate((np.stack((rest[:, 0], m), 1), np.stack((m, rest[:, 1]), 1)))
    f_lo, f_hi = enclose(law.system, np.array([[-band / n_scale]]), np.array([[band / n_scale]]))
    nu = g * max(abs(float(f_lo[0, 0])), abs(float(f_hi[0, 0]))) + beta * band
    return LawSector(alpha=alpha, beta=beta, s_max=s_max, band=band, band_torque=nu,
                     slope_at_origin=origin_slope(law, s_max=s_max), n_boxes=n_boxes)


def _sector_2d(law: FuzzyPDLaw, s_max: float, band: float, rtol: float, max_boxes: int) -> LawSector:
    """Sector on the box [−1, 1]² ∩ {|ŝ| ≤ Y/N_s}; boxes reaching into |ŝ| < s₀/N_s go to the band torque."""
    ns, g = law.input_scale, law.output_scale
    y_hat, b_hat = s_max / ns, band / ns
    use_slopes = supports_slopes(law.system)
    grid = np.linspace(-1.0, 1.0, 65)
    g1, g2 = np.meshgrid(np.arange(64), np.arange(64), indexing="ij")
    boxes = np.stack((grid[g1.ravel()], grid[g1.ravel() + 1], grid[g2.ravel()], grid[g2.ravel() + 1]), axis=1)
    alpha, beta, nu_abs, nu_s, n_boxes = np.inf, -np.inf, 0.0, 0.0, 0
    while boxes.size:
        s_lo, s_hi = boxes[:, 0] + boxes[:, 2], boxes[:, 1] + boxes[:, 3]
        keep = (s_lo <= y_hat) & (s_hi >= -y_hat)  # beyond |ŝ| > Y: outside the region
        boxes, s_lo, s_hi = boxes[keep], s_lo[keep], s_hi[keep]
        if not boxes.size:
            break
        n_boxes += boxes.shape[0]
        u_box = enclose(law.system, boxes[:, [0, 2]], boxes[:, [1, 3]])
        f_lo, f_hi = g * u_box[0][:, 0], g * u_box[1][:, 0]
        pos, neg = s_lo >= b_hat, s_hi <= -b_hat
        side = pos | neg
        a = np.where(pos, s_lo, -s_hi)
        b = np.minimum(np.where(pos, s_hi, -s_lo), y_hat)
        lo, hi = _ratio_bounds(np.where(pos, f_lo, -f_hi), np.where(pos, f_hi, -f_lo), np.maximum(a, b_hat),
                               np.maximum(b, b_hat))
        lo, hi = lo / ns, hi / ns  # τ/ŝ → τ/s̄
        mid = np.stack((boxes[:, [0, 1]].mean(axis=1), boxes[:, [2, 3]].mean(axis=1)), axis=1)
        s_mid = mid.sum(axis=1) * ns
        ok = np.abs(s_mid) > band
        r_mid = law.torque(mid[ok]) / s_mid[ok] if ok.any() else np.array([1.0])
        width = np.maximum(boxes[:, 1] - boxes[:, 0], boxes[:, 3] - boxes[:, 2])
        inside = (s_lo > -b_hat) & (s_hi < b_hat)
        small = (width < 1e-4) | (n_boxes >= max_boxes) | inside
        loose = _refine(np.where(side, lo, np.inf), np.where(side, hi, -np.inf), r_mid, rtol)
        open_ = np.flatnonzero(side & loose)
        if use_slopes and open_.size:
            # The refinement's targets (or the box's own midpoint ratio ± rtol beyond them): where the slope
            # bounds prove τ/s̄ within them they replace the enclosure's (loose next to the band, where they
            # would split the box to its end).
            r_own = law.torque(mid[open_]) / s_mid[open_]
            a_t = np.minimum(float(r_mid.min()), r_own) * (1 - rtol)
            b_t = np.maximum(float(r_mid.max()), r_own) * (1 + rtol)
            above, below = _secant_uppers(law, boxes[open_], (u_box[0][open_], u_box[1][open_]), pos[open_],
                                          ((b_t, 1.0), (a_t, -1.0)))
            lo[open_] = np.where(below <= 0, np.maximum(lo[open_], a_t), lo[open_])
            hi[open_] = np.where(above <= 0, np.minimum(hi[open_], b_t), hi[open_])
            loose = _refine(np.where(side, lo, np.inf), np.where(side, hi, -np.inf), r_mid, rtol)
        split = ~small & (~side | loose)
        fin_side = side & ~split
        alpha = min(alpha, float(lo[fin_side].min(initial=np.inf)))
        beta = max(beta, float(hi[fin_side].max(initial=-np.inf)))
        fin_band = ~side & ~split  # straddles the band and cannot be split further: a bounded torque
        if fin_band.any():
            nu_abs = max(nu_abs, float(np.maximum(np.abs(f_lo), np.abs(f_hi))[fin_band].max()))
            nu_s = max(nu_s, float(np.maximum(np.abs(s_lo), np.abs(s_hi))[fin_band].max()) * ns)
        boxes = _halves(boxes[split])
    return LawSector(alpha=alpha, beta=beta, s_max=s_max, band=max(band, nu_s), band_torque=nu_abs + beta * nu_s,
                     slope_at_origin=origin_slope(law, s_max=s_max), n_boxes=n_boxes)


def law_sector(
    law: SteerLaw, *, s_max: float, band: float | None = None, rtol: float = 0.01, max_boxes: int = 400_000
) -> LawSector:
    """Sound sector [α, β] of τ/s̄ on |s̄| ≤ ``s_max`` with the origin band and its torque (module docstring).

    Parameters
    ----------
    law : SteerLaw
        A closed-form law (its ``secant``), or a fuzzy law of one or two inputs; a two-input law's sector is over
        its normalised box [−1, 1]², s̄ = N_s (x₁ + x₂).
    s_max : float
        Y [rad/s].
    band : float, optional
        s₀ [rad/s]; default 10⁻³·Y for the fuzzy SMC, 2·10⁻³·Y for the fuzzy PD.
    rtol : float
        Relative looseness of the bounds against the midpoint extremes below which a box is not split.
    max_boxes : int
        Budget; beyond it the bounds are kept as they are (still sound, looser).
    """
    check_positive("law_sector", s_max=s_max, rtol=rtol)
    if law.system is None:
        return _closed_form_sector(_closed_form(law, "law_sector"), s_max)
    if law.n_inputs == 1:
        return _sector_1d(cast(FuzzySMCLaw, law), min(s_max, law.input_scale), 1e-3 * s_max if band is None else band,
                          rtol, max_boxes)
    if law.n_inputs == 2:
        return _sector_2d(cast(FuzzyPDLaw, law), s_max, 2e-3 * s_max if band is None else band, rtol, max_boxes)
    raise TypeError(f"law_sector: no sector for a {type(law).__name__} with {law.n_inputs} inputs")


def clipped_sector(law: FuzzyPDLaw, *, alpha: float, beta: float, s_max: float, nu_tol: float = 0.02,
                   nu_rtol: float = 0.02, min_width: float = 1e-5, max_boxes: int = 2_000_000,
                   slope_test: bool = True) -> LawSector:
    """A two-input law in a *given* sector: τ = κ s̄ + ν, κ ∈ [α, β], with a sound bound ν̄ of what leaves it.

    The sector of :func:`law_sector` is the law's whole secant range, which the ripple of a Table-1 law along
    the anti-diagonals widens to 3.4× its slope at 0 (docs/stability.md). Here [α, β] is chosen and the
    excess is bounded instead: at x with s̄ > 0, |ν| = dist(τ, [α s̄, β s̄]); on a box of x with
    s̄ ∈ [a, b] (a > 0) and the enclosure τ ∈ [f_lo, f_hi] (:func:`~stablefuzzy.stability.continuous.enclose`)
    |ν| ≤ max(0, f_hi − β a, α b − f_lo), the negative side by symmetry of the signs; on a box that straddles
    s̄ = 0, |ν| ≤ max|f| + β max|s̄| (κ = β). No origin band: both sides vanish at 0 and the bound shrinks
    with the box. Boxes of [−1, 1]² ∩ {|s̄| ≤ Y} whose bound exceeds ``nu_tol`` [N·m], the largest final bound so
    far and (1 + ``nu_rtol``) × the largest excess at an evaluated midpoint (a lower bound of the true supremum)
    are split (longer side) down to ``min_width`` or the budget; ν̄ (``band_torque``) is the largest bound over the
    final boxes — sound, and within ``nu_rtol`` of the supremum where the budget is not reached.

    ``slope_test``: a box on one side of s̄ = 0 that this bound would split is first bounded by the mean-value
    form of σ(τ − β s̄) and σ(α s̄ − τ) on the slope enclosure of the centroid (:mod:`.monotone`), of second
    order in the box; the smaller of the two sound bounds is kept (False: the enclosure alone).
    """
    check_positive("clipped_sector", alpha=alpha, s_max=s_max, nu_tol=nu_tol)
    if not beta >= alpha:
        raise ParameterError(f"clipped_sector: need beta ≥ alpha, got {alpha}, {beta}")
    ns, g = law.input_scale, law.output_scale
    y_hat = s_max / ns
    use_slopes = slope_test and supports_slopes(law.system)
    grid = np.linspace(-1.0, 1.0, 65)
    g1, g2 = np.meshgrid(np.arange(64), np.arange(64), indexing="ij")
    boxes = np.stack((grid[g1.ravel()], grid[g1.ravel() + 1], grid[g2.ravel()], grid[g2.ravel() + 1]), axis=1)
    nu, excess, n_boxes = 0.0, 0.0, 0
    while boxes.size:
        s_lo, s_hi = boxes[:, 0] + boxes[:, 2], boxes[:, 1] + boxes[:, 3]
        keep = (s_lo <= y_hat) & (s_hi >= -y_hat)
        boxes, s_lo, s_hi = boxes[keep], s_lo[keep] * ns, np.minimum(s_hi[keep], y_hat) * ns
        s_lo = np.maximum(s_lo, -s_max)
        if not boxes.size:
            break
        n_boxes += boxes.shape[0]
        u_box = enclose(law.system, boxes[:, [0, 2]], boxes[:, [1, 3]])
        f_lo, f_hi = g * u_box[0][:, 0], g * u_box[1][:, 0]
        pos, neg = s_lo > 0, s_hi < 0
        a, b = np.where(pos, s_lo, -s_hi), np.where(pos, s_hi, -s_lo)
        top, bottom = np.where(pos, f_hi, -f_lo), np.where(pos, f_lo, -f_hi)  # sign(s̄)·τ ∈ [bottom, top]
        side = np.maximum(0.0, np.maximum(top - beta * a, alpha * b - bottom))
        across = np.maximum(np.abs(f_lo), np.abs(f_hi)) + beta * np.maximum(np.abs(s_lo), np.abs(s_hi))
        viol = np.where(pos | neg, side, across)
        width = np.maximum(boxes[:, 1] - boxes[:, 0], boxes[:, 3] - boxes[:, 2])
        # A box whose bound is below what ν̄ will be anyway (the largest final bound so far) or within nu_rtol of
        # the largest excess at an evaluated midpoint (ν̄ ≥ the true supremum ≥ that) is not split.
        excess = max(excess, _midpoint_excess(law, boxes, alpha, beta, s_max))
        floor = max(nu_tol, nu, (1.0 + nu_rtol) * excess)
        open_ = np.flatnonzero((viol > floor) & (pos | neg))
        if use_slopes and open_.size:  # the mean-value bound, where the enclosure's would split the box
            viol[open_] = np.minimum(viol[open_], _slope_excess(
                law, boxes[open_], (u_box[0][open_], u_box[1][open_]), pos[open_], alpha, beta))
        split = (viol > floor) & (width > min_width) & (n_boxes < max_boxes)
        nu = max(nu, float(viol[~split].max(initial=0.0)))
        boxes = _halves(boxes[split])
    return LawSector(alpha=float(alpha), beta=float(beta), s_max=float(s_max), band=0.0, band_torque=nu,
                     slope_at_origin=origin_slope(law, s_max=s_max), n_boxes=n_boxes)


def _secant_uppers(law: FuzzyPDLaw, boxes: NDArray[np.float64], centroid: tuple[NDArray[np.float64], ...],
                   positive: NDArray[np.bool_], gains: tuple[tuple[NDArray[np.float64] | float, float], ...]
                   ) -> list[NDArray[np.float64]]:
    """Upper bounds of ψ = ρ·σ(τ − k s̄) over boxes on one side σ of s̄ = 0, for each (k, ρ) of ``gains``, by
    :func:`~stablefuzzy.stability.monotone.corner_lower` on the slope enclosure (ψ ≤ ψ(v) − loss of −ψ)."""
    ns, g = law.input_scale, law.output_scale
    lo, hi = boxes[:, [0, 2]], boxes[:, [1, 3]]
    u_lo, u_hi = slopes(law.system, lo, hi, centroid=(centroid[0], centroid[1]))
    sign = np.where(positive, 1.0, -1.0)
    width = g * float(np.ptp(law.system.compiled.out_rng[0]))
    out = []
    for k, rho in gains:
        kk = np.broadcast_to(np.asarray(k, dtype=np.float64), sign.shape)[:, None]
        flip = (rho * sign)[:, None]
        d_lo, d_hi = g * u_lo[:, 0, :] - kk * ns, g * u_hi[:, 0, :] - kk * ns
        p_lo, p_hi = np.where(flip > 0, d_lo, -d_hi), np.where(flip > 0, d_hi, -d_lo)
        v, loss = corner_lower(-p_hi, -p_lo, lo, hi)
        lin = kk[:, 0] * ns * v.sum(axis=1)
        psi = flip[:, 0] * (law.torque(v) - lin)
        out.append(psi - loss + 1e-12 * (width + np.abs(lin)))
    return out


def _slope_excess(law: FuzzyPDLaw, boxes: NDArray[np.float64], centroid: tuple[NDArray[np.float64], ...],
                  positive: NDArray[np.bool_], alpha: float, beta: float) -> NDArray[np.float64]:
    """Upper bounds of |ν| = max(0, σ(τ − β s̄), σ(α s̄ − τ)) over boxes on one side σ of s̄ = 0."""
    above, below = _secant_uppers(law, boxes, centroid, positive, ((beta, 1.0), (alpha, -1.0)))
    return np.maximum(0.0, np.maximum(above, below))


def _midpoint_excess(law: FuzzyPDLaw, boxes: NDArray[np.float64], alpha: float, beta: float, s_max: float) -> float:
    """The largest |ν| = dist(τ, [α s̄, β s̄]) at the boxes' midpoints in the region |s̄| ≤ Y (exact evaluation): a
    lower bound of the supremum there. (A midpoint beyond Y, of a box that straddles it, may exceed it: counting
    those stopped the refinement up to 5 % above the supremum before issue 23's fourth round.)"""
    mid = np.stack((boxes[:, [0, 1]].mean(axis=1), boxes[:, [2, 3]].mean(axis=1)), axis=1)
    return _excess(law, mid[np.abs(mid.sum(axis=1)) * law.input_scale <= s_max], alpha, beta)


def _excess(law: FuzzyPDLaw, x: NDArray[np.float64], alpha: float, beta: float) -> float:
    s = x.sum(axis=1) * law.input_scale
    tau = law.torque(x)
    t, a = np.sign(s) * tau, np.abs(s)
    excess = np.where(s == 0, np.abs(tau), np.maximum(0.0, np.maximum(t - beta * a, alpha * a - t)))
    return float(excess.max(initial=0.0))


def _region_grid(law: FuzzyPDLaw, s_max: float, points: int) -> NDArray[np.float64]:
    """The points of a ``points``² grid of [−1, 1]² with |s̄| = N_s |x₁ + x₂| ≤ ``s_max``."""
    g = np.linspace(-1.0, 1.0, points)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return x[np.abs(x.sum(axis=1)) * law.input_scale <= s_max]


def secant_floor(law: FuzzyPDLaw, s_max: float, *, points: int = 129) -> tuple[float, float, float]:
    """At a grid of points of [−1, 1]² ∩ {|s̄| ≤ Y = ``s_max``}, by exact evaluation: the least and the largest
    τ/s̄ outside the default band of :func:`law_sector` (so α ≤ the first, β ≥ the second) and the largest |τ|.

    The grid also holds 2049 points along each of the lines |s̄| = 2 s₀ next to the band, where the ripple makes
    the secant range widest (a grid alone misses it: for the default fuzzy PD it gave 470 N·m·s/rad where the
    enclosures alone proved 661 and the slope bounds 501); at twice the band, so that they stay outside it where
    the branch and bound widens it by its straddling boxes."""
    x = _region_grid(law, s_max, points)
    edge = 4e-3 * s_max / law.input_scale
    x1 = np.linspace(-1.0, 1.0, 2049)
    for t in (edge, -edge):
        on = np.stack((x1, t - x1), axis=1)
        x = np.vstack((x, on[np.abs(on[:, 1]) <= 1.0]))
    s = x.sum(axis=1) * law.input_scale
    tau = law.torque(x)
    out = np.abs(s) >= 2e-3 * s_max
    ratio = tau[out] / s[out]
    return float(ratio.min(initial=np.inf)), float(ratio.max(initial=0.0)), float(np.abs(tau).max(initial=0.0))


def _halves(rest: NDArray[np.float64]) -> NDArray[np.float64]:
    """Boxes (x1_lo, x1_hi, x2_lo, x2_hi) split in two along their longer side."""
    along1 = (rest[:, 1] - rest[:, 0]) >= (rest[:, 3] - rest[:, 2])
    m1, m2 = rest[:, [0, 1]].mean(axis=1), rest[:, [2, 3]].mean(axis=1)
    left, right = rest.copy(), rest.copy()
    left[along1, 1], right[along1, 0] = m1[along1], m1[along1]
    left[~along1, 3], right[~along1, 2] = m2[~along1], m2[~along1]
    return np.concatenate((left, right))
