"""Peak bounds of the sampled Lur'e loop by the ℓ1 small-gain theorem (Theorem S, condition S2).

The loop of :mod:`.axis` with the law's sector (:mod:`.slope`) is, at one plant point,

    x⁺ = A₀ x + B q + D̃ d,   q = (κ − κ₀) s̄,   s̄ = C x,   |κ − κ₀| ≤ δ̄,   ‖d‖∞ ≤ 1,

with A₀ = A + κ₀ B C the loop closed at the sector's centre κ₀ = (α + β)/2, δ̄ = (β − α)/2 and D̃ the bounded
inputs of :mod:`.lmi` (the band torque ν̄, the sub-interval means of w and what they miss), each scaled to 1.
For an output row r let, over k ≥ 0,

    γ_r = Σ |r A₀ᵏ B|,   η_r = Σ ‖r A₀ᵏ D̃‖₁,   φ_r = sup_k Σⱼ |(r A₀ᵏ)ⱼ| hⱼ

(h the half-widths of the initial box). **Lemma.** If A₀ is Schur and γ_C δ̄ < 1, then for x₀ in θ·box and
every admissible κ, d, as long as the model holds,

    |s̄_k| ≤ S(θ) = (θ φ_C + η_C) / (1 − γ_C δ̄),   |r x_k| ≤ θ φ_r + γ_r δ̄ S(θ) + η_r,

and limsup |s̄_k| ≤ Δ = η_C / (1 − γ_C δ̄). *Proof:* the convolution sum of the LTI loop bounds the first N
samples' peak S_N ≤ θφ_C + γ_C δ̄ S_N + η_C for every N (causality), so S_N ≤ S(θ); the same sum bounds every
row. If every row's bound is ≤ its region bound bⱼ the model holds at step N too: by induction, for all k.
The sums are taken to K = 3000 samples (the powers A₀ᵏ built as (A₀⁵⁰)ʲ A₀ᵇ and summed in one batch); the
rest is bounded by ‖r‖ ‖·‖ T q / (1 − q) with q = ‖A₀ᴷ‖₂ < 1
and T = Σ_{t<K} ‖A₀ᵗ‖_F (A₀^{jK+t} = (A₀ᴷ)ʲ A₀ᵗ); a relative allowance of 10⁻⁹ covers the rounding of the sums.

Where the common quadratic Lyapunov function (:mod:`.lmi`, condition S1) must hold one ellipsoid against
every time scale at once, this bound follows each output's own impulse response: it is much tighter for the
P(I+D), whose integral mode is 50× slower than its surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.stability.axis import SampledLoop
from stablefuzzy.stability.lmi import disturbance_columns

__all__ = ["PeakBound", "PointRows", "peak_bound"]

_HORIZON = 3000
_BLOCK = 50  # A₀ᵏ = (A₀ᴮ)ʲ A₀ᵇ: the K powers in two batched stages
_ROUNDING = 1e-9


@dataclass(frozen=True, slots=True)
class PeakBound:
    """What condition S2 proves (module docstring).

    Attributes
    ----------
    proven : bool
        Every plant point: A₀ Schur, γ_C δ̄ < 1 and every row within its bound for θ > 0.
    band : float
        Δ, the ultimate bound of |s̄| [rad/s] (worst plant point).
    loop_gain : float
        max γ_C δ̄ over the plant points [-].
    centre : float
        κ₀ [N·m·s/rad].
    scale : float
        θ: the initial box is θ × the half-widths given [-].
    initial_box, peaks, band_peaks : dict
        By state name (and ``s_bar``): the initial box's half-widths, the guaranteed bounds of |state| from it,
        and the ultimate ones (θ = 0).
    """

    proven: bool
    band: float
    loop_gain: float
    centre: float
    scale: float
    initial_box: dict[str, float]
    peaks: dict[str, float]
    band_peaks: dict[str, float]


def _powers(a0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A₀ᵏ for k = 0 … K−1 (K, n, n), as A₀^(jB) A₀^b (B = 50 blocks of B), and A₀ᴷ."""
    n = a0.shape[0]
    small = np.empty((_BLOCK, n, n))
    small[0] = np.eye(n)
    for b in range(1, _BLOCK):
        small[b] = small[b - 1] @ a0
    step = small[-1] @ a0
    big = np.empty((_HORIZON // _BLOCK, n, n))
    big[0] = np.eye(n)
    for j in range(1, big.shape[0]):
        big[j] = big[j - 1] @ step
    return np.einsum("jik,bkl->jbil", big, small).reshape(_HORIZON, n, n), big[-1] @ step


def _sums(loop: SampledLoop, a0: NDArray[np.float64], rows: NDArray[np.float64], d: NDArray[np.float64],
          half: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...] | None:
    """γ, η, φ per row (module docstring), with the sound tail; None when ‖A₀ᴷ‖ ≥ 1/2."""
    powers, last = _powers(a0)
    q = float(np.linalg.norm(last, 2))
    if not q < 0.5:
        return None
    n, nr = a0.shape[0], len(rows)

    def by_rows(cols: NDArray[np.float64]) -> NDArray[np.float64]:  # rows A₀ᵏ cols for every k: one product
        return rows @ (powers @ cols).transpose(1, 0, 2).reshape(n, -1)

    g = np.abs(by_rows(loop.b[:, None])).sum(axis=1)
    eta = np.abs(by_rows(d)).sum(axis=1)
    phi = (np.abs(rows @ powers.transpose(1, 0, 2).reshape(n, -1)).reshape(nr, -1, n) @ half).max(axis=1)
    frob = float(np.linalg.norm(powers, axis=(1, 2)).sum())
    tail = frob * q / (1.0 - q)
    r = np.linalg.norm(rows, axis=1)
    g += r * np.linalg.norm(loop.b) * tail
    eta += r * np.linalg.norm(d, axis=0).sum() * tail
    phi += r * np.linalg.norm(half) * tail
    return g * (1 + _ROUNDING), eta * (1 + _ROUNDING), phi * (1 + _ROUNDING)


def peak_bound(
    loops: list[SampledLoop], *, kappas: tuple[float, float], rows: list[tuple[NDArray[np.float64], float]],
    w_bar: float, nu_bar: float, half_widths: NDArray[np.float64],
    point_rows: list[PointRows] | None = None,
) -> PeakBound:
    """Condition S2 over the plant points ``loops`` (module docstring).

    Parameters
    ----------
    loops : list of SampledLoop
        The discrete loops of the plant points.
    kappas : (float, float)
        The sector [α, β] [N·m·s/rad].
    rows : list of (row, bound)
        The region |row·x| ≤ bound where the sector and the linear model hold.
    w_bar, nu_bar : float
        Bounds of w and of the band torque ν [N·m].
    half_widths : ndarray (n,)
        The initial box's half-widths at θ = 1, per state [state units].
    point_rows : list of PointRows, optional
        Per plant point, more rows |row·x_k| + feed·|q_k| ≤ bound (q = (κ − κ₀) s̄, |q| ≤ δ̄ |s̄|): the rows between
        samples (:mod:`.between`), whose value also depends on the torque τ_k = κ₀ s̄_k + q_k + ν_k of the sample.
    """
    alpha, beta = kappas
    centre, spread = 0.5 * (alpha + beta), 0.5 * (beta - alpha)
    n = loops[0].a.shape[0]
    theta, gain = 1.0, 0.0
    per_point = []
    for j, loop in enumerate(loops):
        extra = point_rows[j] if point_rows is not None else PointRows(np.zeros((0, n)), np.zeros(0), np.zeros(0))
        out = np.vstack([loop.c, *(r for r, _ in rows), extra.rows, np.eye(n)])
        bounds = np.concatenate([[b for _, b in rows], extra.bounds])
        feed = np.concatenate([np.zeros(len(rows)), extra.feed])
        nr = bounds.size
        sums = _sums(loop, loop.closed(centre), out, disturbance_columns(loop, w_bar, nu_bar), half_widths)
        if sums is None or sums[0][0] * spread >= 1.0:
            return _failed(centre, loops[0].names)
        g, eta, phi = sums
        gain = max(gain, g[0] * spread)
        amp = 1.0 / (1.0 - g[0] * spread)
        coupling = (g[1:nr + 1] + feed) * spread * amp  # per unit of the s̄ peak's θ = 1 and θ = 0 parts
        fixed = coupling * eta[0] + eta[1:nr + 1]  # row bounds at θ = 0
        slope = phi[1:nr + 1] + coupling * phi[0]
        room = bounds - fixed
        if np.any(room <= 0):
            return _failed(centre, loops[0].names)
        theta = min(theta, float(np.min(room / np.maximum(slope, 1e-300))))
        per_point.append((g, eta, phi, amp, nr))
    names = (*loops[0].names, "s_bar")

    def state_bounds(th: float) -> dict[str, float]:
        worst = np.zeros(n + 1)
        for g, eta, phi, amp, nr in per_point:
            s = (th * phi[0] + eta[0]) * amp
            states = th * phi[nr + 1:] + g[nr + 1:] * spread * s + eta[nr + 1:]
            worst = np.maximum(worst, np.append(states, s))
        return {k: float(v) for k, v in zip(names, worst, strict=True)}

    ult = state_bounds(0.0)
    return PeakBound(proven=theta > 0, band=ult["s_bar"], loop_gain=gain, centre=centre, scale=theta,
                     initial_box={k: float(theta * h) for k, h in zip(loops[0].names, half_widths, strict=True)},
                     peaks=state_bounds(theta), band_peaks=ult)


@dataclass(frozen=True, slots=True)
class PointRows:
    """Rows of one plant point: |rows·x| + feed·|q| ≤ bounds (:func:`peak_bound`)."""

    rows: NDArray[np.float64]
    bounds: NDArray[np.float64]
    feed: NDArray[np.float64]


def _failed(centre: float, names: tuple[str, ...]) -> PeakBound:
    nan = float("nan")
    return PeakBound(proven=False, band=nan, loop_gain=nan, centre=centre, scale=0.0, initial_box={},
                     peaks=dict.fromkeys((*names, "s_bar"), nan), band_peaks={})
