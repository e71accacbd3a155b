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
The sums are taken to the first K = 50 j with ‖A₀ᴷ‖₂ ≤ 10⁻¹⁶, at most 3000 samples (the powers A₀ᵏ built as
(A₀⁵⁰)ʲ A₀ᵇ and summed in blocks of 250 powers); the rest is bounded by ‖r‖ ‖·‖ T q / (1 − q) with q = ‖A₀ᴷ‖₂ < 1
and T = Σ_{t<K} ‖A₀ᵗ‖_F (A₀^{jK+t} = (A₀ᴷ)ʲ A₀ᵗ); a relative allowance of 10⁻⁹ covers the rounding of the sums.

Where the common quadratic Lyapunov function (:mod:`.lmi`, condition S1) must hold one ellipsoid against
every time scale at once, this bound follows each output's own impulse response: it is much tighter for the
P(I+D), whose integral mode is 50× slower than its surface.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.stability.axis import SampledLoop
from stablefuzzy.stability.lmi import disturbance_columns

__all__ = ["PeakBound", "PointRows", "peak_bound"]

_HORIZON = 3000
_BLOCK = 50  # A₀ᵏ = (A₀ᴮ)ʲ A₀ᵇ: the K powers in two batched stages
_ROUNDING = 1e-9
_TAIL_NORM = 1e-16  # ‖A₀ᴷ‖₂ at which the sums stop (the rest is bounded, :func:`_sums`)
_CHUNK = 250  # powers per product in the sums (:func:`_abs_products`)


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
    """A₀ᵏ for k = 0 … K−1 (K, n, n), as A₀^(jB) A₀^b (B = 50 blocks of B), and A₀ᴷ.

    K is the first multiple of B with ‖A₀ᴷ‖₂ ≤ :data:`_TAIL_NORM`, at most :data:`_HORIZON`: a fast loop needs a few
    hundred samples, not 3,000; the sound tail then moves the sums by < 10⁻¹⁰ relative against 3,000 samples
    (``tests/test_sampled.py``), the default bands by 2·10⁻¹¹.
    """
    n = a0.shape[0]
    small = np.empty((_BLOCK, n, n))
    small[0] = np.eye(n)
    for b in range(1, _BLOCK):
        small[b] = small[b - 1] @ a0
    step = small[-1] @ a0
    big = [np.eye(n)]
    last = step
    while len(big) < _HORIZON // _BLOCK and not np.linalg.norm(last, 2) <= _TAIL_NORM:
        big.append(last)
        last = last @ step
    return np.einsum("jik,bkl->jbil", np.array(big), small).reshape(len(big) * _BLOCK, n, n), last


@dataclass(frozen=True, slots=True)
class _Sums:
    """γ and η per output row of one plant point, with what φ needs (the powers and the tail's factor)."""

    g: NDArray[np.float64]
    eta: NDArray[np.float64]
    powers: NDArray[np.float64]
    tail: NDArray[np.float64]  # ‖r‖ T q/(1 − q) per row

    def phi(self, rows: NDArray[np.float64], half: NDArray[np.float64]) -> NDArray[np.float64]:
        """φ per row for the half-widths ``half``, with the sound tail."""
        phi = np.zeros(len(rows))
        for block in _abs_products(rows, self.powers, None):  # sup over k of Σⱼ |(r A₀ᵏ)ⱼ| hⱼ
            phi = np.maximum(phi, (block.reshape(len(rows), -1, half.size) @ half).max(axis=1))
        return (phi + self.tail * np.linalg.norm(half)) * (1 + _ROUNDING)


def _sums(loop: SampledLoop, a0: NDArray[np.float64], rows: NDArray[np.float64],
          d: NDArray[np.float64]) -> _Sums | None:
    """γ, η per row (module docstring), with the sound tail; None when ‖A₀ᴷ‖ ≥ 1/2."""
    powers, last = _powers(a0)
    q = float(np.linalg.norm(last, 2))
    if not q < 0.5:
        return None

    def abs_sums(cols: NDArray[np.float64]) -> NDArray[np.float64]:  # Σₖ Σ_c |r A₀ᵏ c| per row r
        return sum((block.sum(axis=1) for block in _abs_products(rows, powers, cols)), np.zeros(len(rows)))

    frob = float(np.linalg.norm(powers, axis=(1, 2)).sum())
    tail = np.linalg.norm(rows, axis=1) * frob * q / (1.0 - q)
    g = abs_sums(loop.b[:, None]) + tail * np.linalg.norm(loop.b)
    eta = abs_sums(d) + tail * np.linalg.norm(d, axis=0).sum()
    return _Sums(g * (1 + _ROUNDING), eta * (1 + _ROUNDING), powers, tail)


def _abs_products(rows: NDArray[np.float64], powers: NDArray[np.float64],
                  cols: NDArray[np.float64] | None) -> Iterator[NDArray[np.float64]]:
    """|rows A₀ᵏ cols| (or |rows A₀ᵏ| for ``cols`` None) for the powers k in runs of :data:`_CHUNK`, each as
    (rows, run × columns), k-major. Every run's product is written into one buffer, reused (read each before
    asking for the next): one product over all K allocated ≈ 25 MB of fresh pages per plant point, and the
    kernel's page faults cost more than the arithmetic (the S2 sums of the P(I+D) went 0.7 → 0.3 s). φ is the
    same; the sums differ from one product's by rounding only (≈ 1e-16 relative), which :data:`_ROUNDING` covers
    in any order."""
    n = powers.shape[1]
    width = n if cols is None else cols.shape[1]
    buf = np.empty((len(rows), _CHUNK * width))
    for k in range(0, powers.shape[0], _CHUNK):
        block = powers[k:k + _CHUNK] if cols is None else powers[k:k + _CHUNK] @ cols
        right = block.transpose(1, 0, 2).reshape(n, -1)
        out = buf if right.shape[1] == buf.shape[1] else np.empty((len(rows), right.shape[1]))
        np.matmul(rows, right, out=out)
        yield np.abs(out, out=out)


def peak_bound(
    loops: list[SampledLoop], *, kappas: tuple[float, float], rows: list[tuple[NDArray[np.float64], float]],
    w_bar: float, nu_bar: float, half_widths: NDArray[np.float64] | None = None,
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
    half_widths : ndarray (n,), optional
        The initial box's half-widths at θ = 1, per state [state units]; default: shaped like the ultimate
        bounds (the states' bounds at θ = 0, which do not depend on the box).
    point_rows : list of PointRows, optional
        Per plant point, more rows |row·x_k| + feed·|q_k| ≤ bound (q = (κ − κ₀) s̄, |q| ≤ δ̄ |s̄|): the rows between
        samples (:mod:`.between`), whose value also depends on the torque τ_k = κ₀ s̄_k + q_k + ν_k of the sample.
    """
    alpha, beta = kappas
    centre, spread = 0.5 * (alpha + beta), 0.5 * (beta - alpha)
    n = loops[0].a.shape[0]
    per_point = []
    for j, loop in enumerate(loops):
        extra = point_rows[j] if point_rows is not None else PointRows(np.zeros((0, n)), np.zeros(0), np.zeros(0))
        out = np.vstack([loop.c, *(r for r, _ in rows), extra.rows, np.eye(n)])
        bounds = np.concatenate([[b for _, b in rows], extra.bounds])
        feed = np.concatenate([np.zeros(len(rows)), extra.feed])
        nr = bounds.size
        sums = _sums(loop, loop.closed(centre), out, disturbance_columns(loop, w_bar, nu_bar))
        if sums is None or sums.g[0] * spread >= 1.0:
            return _failed(centre, loops[0].names)
        g, eta = sums.g, sums.eta
        amp = 1.0 / (1.0 - g[0] * spread)
        coupling = (g[1:nr + 1] + feed) * spread * amp  # per unit of the s̄ peak's θ = 1 and θ = 0 parts
        room = bounds - (coupling * eta[0] + eta[1:nr + 1])  # row bounds less their θ = 0 part
        if np.any(room <= 0):
            return _failed(centre, loops[0].names)
        per_point.append((sums, out, amp, nr, coupling, room))
    names = (*loops[0].names, "s_bar")

    def state_bounds(th: float, phis: list[NDArray[np.float64]]) -> dict[str, float]:
        worst = np.zeros(n + 1)
        for (sums, _, amp, nr, _, _), phi in zip(per_point, phis, strict=True):
            s = (th * phi[0] + sums.eta[0]) * amp
            states = th * phi[nr + 1:] + sums.g[nr + 1:] * spread * s + sums.eta[nr + 1:]
            worst = np.maximum(worst, np.append(states, s))
        return {k: float(v) for k, v in zip(names, worst, strict=True)}

    ult = state_bounds(0.0, [np.zeros(p[1].shape[0]) for p in per_point])
    half = np.array([ult[k] for k in loops[0].names]) if half_widths is None else np.asarray(half_widths, float)
    phis = [sums.phi(out, half) for sums, out, *_ in per_point]
    theta = 1.0
    for (_, _, _, nr, coupling, room), phi in zip(per_point, phis, strict=True):
        slope = phi[1:nr + 1] + coupling * phi[0]
        theta = min(theta, float(np.min(room / np.maximum(slope, 1e-300))))
    gain = max(p[0].g[0] * spread for p in per_point)
    return PeakBound(proven=theta > 0, band=ult["s_bar"], loop_gain=gain, centre=centre, scale=theta,
                     initial_box={k: float(theta * h) for k, h in zip(loops[0].names, half, strict=True)},
                     peaks=state_bounds(theta, phis), band_peaks=ult)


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
