"""Condition S1 on the whole parameter box: the vertices' LMIs with room for the hull's remainder (:mod:`.box`).

**Lemma S1-box.** Let P ≻ 0, a, μ be as in :mod:`.lmi`, N = diag(aP, μ)^{1/2}, and G(q, κ) = [A_κ(q), D̃(q)]
the loop of plant point q with the disturbance's sub-interval error ε taken as the box's own bound (a constant
column, :func:`box_columns`). If on a sub-box Q, for κ = α and κ = β,

    max_v ‖P^{1/2} G(v, κ) N⁻¹‖₂ + ‖ |P^{1/2}| R_G(κ) |N⁻¹| ‖₂ < 1          (v the vertices of Q)

with R_G ≥ |G(q, κ) − Σ_v λ_v(q) G(v, κ)| entrywise (Lemma H), then the S-procedure LMI of :mod:`.lmi`,
G(q, κ)ᵀ P G(q, κ) ⪯ diag(aP, μ), holds at every q in Q and every κ in [α, β]. *Proof.* The LMI is
‖P^{1/2} G N⁻¹‖₂ ≤ 1; the norm is convex in G, G(q, κ) = Σ_v λ_v G(v, κ) + R with λ a convex combination, and
‖M R N⁻¹‖₂ ≤ ‖|M| |R| |N⁻¹|‖₂ (the spectral norm is monotone on non-negative matrices); G is affine in κ. ∎

The rows between samples (:mod:`.between`) enter c_max as ‖P^{-1/2} c(q)ᵀ‖ ≤ b(q)/√c_max: the extent is bounded
by its vertices' largest plus the remainder's (a norm, convex), the bound b(q) by its vertices' worst less the
remainders of its kernel and torque terms, with the curvature allowance from sup |F| over the box.

An SDP solved to optimality leaves no room (its margin is ~10⁻⁷), so the search asks for
G_vᵀ P G_v ⪯ (1 − θ) diag(aP, μ) at the vertices (``margin`` θ of :func:`~stablefuzzy.stability.lmi.invariance`):
a gain ≤ √(1 − θ) there, 1 − √(1 − θ) left for the remainder.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from stablefuzzy.stability.axis import SampledLoop, hull_remainder
from stablefuzzy.stability.between import BetweenRows
from stablefuzzy.stability.box import ParamBox, Remainder
from stablefuzzy.stability.lmi import (
    RATES,
    SUB_INTERVALS,
    Invariance,
    centre_columns,
    disturbance_columns,
    invariance,
    with_level,
)

__all__ = ["BoxLoops", "BoxProof", "BoxVerdict", "box_columns", "box_invariance", "check_box"]


@dataclass(frozen=True, slots=True)
class BoxLoops:
    """A sub-box: its remainder bounds and its vertices' loops and rows between samples."""

    box: ParamBox
    remainder: Remainder
    loops: list[SampledLoop]
    between: list[BetweenRows]


@dataclass(frozen=True, slots=True)
class BoxVerdict:
    """Lemma S1-box on each sub-box: the worst gain (< 1 proves the LMI there) and c_max of the rows."""

    gains: list[float]
    c_max: float
    split_axis: list[int]  # per sub-box, the axis whose remainder costs most

    @property
    def failing(self) -> list[int]:
        return [j for j, g in enumerate(self.gains) if not g < 1.0]


def box_columns(loop: SampledLoop, rem: Remainder) -> SampledLoop:
    """``loop`` with the sub-interval error ε bounded over the box instead of at its point (every component
    of ∫_sub |g(t) − g(t_c)| dt ≤ sup|g'|·h²/4, summed over the sub-intervals: Ts·h/4 · sup |F e^{Ft} E|)."""
    h = loop.period / SUB_INTERVALS
    eps = loop.period * h / 4.0 * rem.column_slope[:3]
    return dataclasses.replace(loop, columns=(centre_columns(loop), eps))


def _sqrt_pair(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    w, v = np.linalg.eigh(0.5 * (p + p.T))
    return (v * np.sqrt(w)) @ v.T, (v / np.sqrt(w)) @ v.T


def _g_remainder(loop: SampledLoop, rem: Remainder, r_phi: NDArray[np.float64], kappa: float, *,
                 w_bar: float, nu_bar: float) -> NDArray[np.float64]:
    r_a, r_b = hull_remainder(loop, r_phi)
    h = loop.period / SUB_INTERVALS
    n_w = SUB_INTERVALS
    r_d = np.repeat((loop.embed @ (h * rem.column[:3]))[:, None], n_w, axis=1)
    return np.hstack((r_a + abs(kappa) * np.outer(r_b, np.abs(loop.c)), nu_bar * r_b[:, None], w_bar * r_d,
                      np.zeros((len(loop.names), 3))))


def _gain(ph: NDArray[np.float64], g: NDArray[np.float64], n_inv: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(ph @ g @ n_inv, 2))


def check_box(
    boxes: list[BoxLoops], *, p: NDArray[np.float64], contraction: float, mu: NDArray[np.float64],
    kappas: tuple[float, float], w_bar: float, nu_bar: float, limits: dict[str, float], torque_max: float,
) -> BoxVerdict:
    """Lemma S1-box on every sub-box, and c_max of the rows between samples over the whole box (module docstring).

    ``limits`` are the rows' bounds ("edot", "i", "limiter"); ``torque_max`` bounds |τ_h| on the region.
    """
    ph, ph_inv = _sqrt_pair(p)
    n = p.shape[0]
    if mu.min() <= 0:
        return BoxVerdict([np.inf] * len(boxes), 0.0, [0] * len(boxes))
    n_inv = np.zeros((n + mu.size, n + mu.size))
    n_inv[:n, :n] = _sqrt_pair(contraction * p)[1]
    n_inv[n:, n:] = np.diag(1.0 / np.sqrt(mu))
    gains, splits, c_max = [], [], np.inf
    for bl in boxes:
        worst = 0.0
        for k in kappas:
            vert = max(_gain(ph, np.hstack((lp.closed(k), disturbance_columns(lp, w_bar, nu_bar))), n_inv)
                       for lp in bl.loops)
            rest = _gain(np.abs(ph), _g_remainder(bl.loops[0], bl.remainder, bl.remainder.sample, k, w_bar=w_bar,
                                                  nu_bar=nu_bar), np.abs(n_inv))
            worst = max(worst, vert + rest)
        gains.append(worst)
        share = [max(_gain(np.abs(ph), _g_remainder(bl.loops[0], bl.remainder, bl.remainder.sample_axes[i], k,
                                                    w_bar=w_bar, nu_bar=nu_bar), np.abs(n_inv)) for k in kappas)
                 * (bl.box.widths[i] > 0) for i in range(5)]
        splits.append(int(np.argmax(share)))
        c_max = min(c_max, _rows_level(bl, ph_inv, kappas=kappas, w_bar=w_bar, nu_bar=nu_bar, limits=limits,
                                       torque_max=torque_max))
    return BoxVerdict(gains, float(c_max), splits)


def _rows_level(bl: BoxLoops, ph_inv: NDArray[np.float64], *, kappas: tuple[float, float], w_bar: float,
                nu_bar: float, limits: dict[str, float], torque_max: float) -> float:
    """min over the rows between samples of (bound over the box / extent over the box)² (module docstring)."""
    rem, loop = bl.remainder, bl.loops[0]
    assert loop.lift is not None and loop.lift_b is not None
    fam = bl.between[0].family
    delta = loop.period / (len(fam) // 3 - 1)
    f_abs = rem.f_abs
    curv = delta**2 / 8.0 * (rem.r_abs @ f_abs @ f_abs) @ expm(f_abs * delta)
    big = np.array([0.0, limits["edot"], limits["i"], torque_max, limits["edot"]])
    bound_f = np.array([limits[f] for f in ("edot", "i", "limiter")]) - curv @ big
    kernel = np.max([b.kernel for b in bl.between], axis=0) + loop.period * rem.kernel[fam]
    torque = np.max([np.abs(b.b) for b in bl.between], axis=0) + rem.flow[fam] @ np.abs(loop.lift_b)
    bound = bound_f[fam] - w_bar * kernel - nu_bar * torque
    level = np.inf
    for k in kappas:
        ext = np.max([np.linalg.norm((b.x + k * np.outer(b.b, loop.c)) @ ph_inv, axis=1) for b in bl.between], axis=0)
        spread = rem.flow[fam] @ (np.abs(loop.lift) + abs(k) * np.outer(np.abs(loop.lift_b), np.abs(loop.c)))
        ext = ext + np.linalg.norm(spread @ np.abs(ph_inv), axis=1)
        level = min(level, float(np.min(np.where(bound > 0, bound, 0.0) ** 2 / ext**2)))
    return level


@dataclass(frozen=True, slots=True)
class BoxProof:
    """S1 proven on the whole box: the verified ellipsoid (c_max over the box) and the sub-boxes it took."""

    invariance: Invariance
    boxes: list[ParamBox]
    gains: list[float]


def box_invariance(
    full: ParamBox, *, make_loop: Callable[[tuple[float, ...]], SampledLoop],
    make_rows: Callable[[SampledLoop], BetweenRows], make_remainder: Callable[[ParamBox], Remainder],
    first: list[tuple[float, ...]], kappas: tuple[float, float], rows, w_bar: float, nu_bar: float,
    limits: dict[str, float], torque_max: float, margin: float, max_boxes: int = 64,
    memo: dict[str, Any] | None = None,
) -> BoxProof | None:
    """Search P with the margin θ on a few plant points, then prove Lemma S1-box on sub-boxes of ``full``.

    The contraction rate is chosen among :data:`~stablefuzzy.stability.lmi.RATES` on the first search and kept
    when points are added. A sub-box that fails at a vertex (its gain beyond √(1 − θ)) adds that vertex; one
    that fails only by its remainder is halved along the axis that costs most, up to ``max_boxes`` sub-boxes.
    The disturbance's sub-interval error is the whole box's bound at every vertex (:func:`box_columns`).
    ``memo``: where the plant points' loops, rows and the sub-boxes' remainders are kept between calls on the
    same box, Ts and plant family (they depend on nothing else: another law model reuses them).
    """
    memo = {} if memo is None else memo
    rems: dict[ParamBox, Remainder] = memo.setdefault("remainders", {})
    if full not in rems:
        rems[full] = make_remainder(full)
    rem_full = rems[full]
    loops: dict[tuple[float, ...], SampledLoop] = memo.setdefault("loops", {})
    between: dict[tuple[float, ...], BetweenRows] = memo.setdefault("between", {})

    def loop_at(q: tuple[float, ...]) -> SampledLoop:
        if q not in loops:
            loops[q] = box_columns(make_loop(q), rem_full)
            between[q] = make_rows(loops[q])
        return loops[q]

    chosen = list(first)
    boxes = [full]
    rates: tuple[float, ...] = RATES
    solved: tuple[list[tuple[float, ...]], Invariance] | None = None  # the last search and its points
    for _ in range(4 * max_boxes):
        if solved is None or solved[0] != chosen:  # only split boxes since: the same SDP, the same P
            got = invariance([loop_at(q) for q in chosen], kappas=kappas, rows=rows, w_bar=w_bar, nu_bar=nu_bar,
                             margin=margin, rates=rates)
            if got is None:
                return None
            solved = (list(chosen), got)
        inv = solved[1]
        period = loops[chosen[0]].period
        rates = (min(RATES, key=lambda r: abs(np.exp(-2.0 * r * period) - inv.contraction)),)  # the rate found
        parts = []
        for b in boxes:
            if b not in rems:
                rems[b] = make_remainder(b)
            vs = b.vertices()
            parts.append(BoxLoops(b, rems[b], [loop_at(q) for q in vs], [between[q] for q in vs]))
        verdict = check_box(parts, p=inv.p, contraction=inv.contraction, mu=inv.mu, kappas=kappas, w_bar=w_bar,
                            nu_bar=nu_bar, limits=limits, torque_max=torque_max)
        if not verdict.failing:
            c_max = min(inv.c_max, verdict.c_max)
            if c_max <= 1:
                return None
            return BoxProof(with_level(inv, c_max, loop_at(chosen[0])), boxes, verdict.gains)
        new_points = [q for j in verdict.failing for q in _off_margin(parts[j], inv, kappas, w_bar, nu_bar, margin)
                      if q not in chosen]
        if new_points:
            chosen += list(dict.fromkeys(new_points))
            continue
        if len(boxes) + len(verdict.failing) > max_boxes:
            return None
        keep = [b for j, b in enumerate(boxes) if j not in verdict.failing]
        for j in verdict.failing:
            keep += list(boxes[j].split(verdict.split_axis[j]))
        boxes = keep
    return None


def _off_margin(bl: BoxLoops, inv: Invariance, kappas, w_bar: float, nu_bar: float,
                margin: float) -> list[tuple[float, ...]]:
    """The vertices of a sub-box where P's gain exceeds √(1 − θ) (the search did not see them)."""
    ph, _ = _sqrt_pair(inv.p)
    n = inv.p.shape[0]
    n_inv = np.zeros((n + inv.mu.size, n + inv.mu.size))
    n_inv[:n, :n] = _sqrt_pair(inv.contraction * inv.p)[1]
    n_inv[n:, n:] = np.diag(1.0 / np.sqrt(inv.mu))
    top = np.sqrt(1.0 - margin) * (1.0 + 1e-6)
    return [q for q, lp in zip(bl.box.vertices(), bl.loops, strict=True)
            if any(_gain(ph, np.hstack((lp.closed(k), disturbance_columns(lp, w_bar, nu_bar))), n_inv) > top
                   for k in kappas)]
