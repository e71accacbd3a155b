"""Between two samples: the servo's linear region at every instant, not only at the sampling instants.

Theorem S's model (:mod:`.axis`) needs the rate governor and the current limiter inactive *all the time*. Over
one period the continuous state with the held pair, y = (e, ė, i, τ_h, ė_h), obeys y' = F y + E w exactly
(:attr:`~stablefuzzy.stability.axis.SampledLoop.augmented`), from y(0) = lift x_k + lift_b τ_k. For a row r
of y and t in [0, Ts]

    r y(t) = ρ(t) (lift x_k + lift_b τ_k) + ∫₀ᵗ r e^{F(t−u)} E w(u) du,   ρ(t) = r e^{F t}.

**Lemma B.** On a grid t_q = q δ (δ = Ts/Q), with |ė(t_q)| ≤ B_ė, |i(t_q)| ≤ B_i (rows of this module, so
checked), |τ_h| ≤ τ_max and |ė_h| ≤ B_ė,

    sup_t |r y(t)| ≤ max_q |ρ(t_q) y(0)| + δ²/8 Σⱼ (|r F²| e^{|F| δ})ⱼ Bⱼ + w̄ ∫₀^Ts |r e^{F u} E| du.

*Proof.* On [t_q, t_q+δ] the deterministic part ρ(t) y(0) differs from its chord between the cell's ends by at
most δ²/8 sup |ρ''(t) y(0)| (the interpolation error of a C² function), with ρ''(t) y(0) = r F² e^{F(t−t_q)}
y_det(t_q) and |e^{F s}| ≤ e^{|F| s} elementwise; the chord's largest |·| is at an end. The column of e in F
is zero, so no bound of e is needed. The disturbance integral is bounded by w̄ times the integral of the
kernel's modulus, over the whole period (it only grows with t); that integral is bounded soundly on
``_CELLS`` cells from each cell's start value and the modulus of the derivative there, times e^{|F| cell}. ∎

The rows: |ė| ≤ ω_max − |ω_d|max (the rate governor off), |i| ≤ I_max, and the current limiter's own condition.
The limiter (:mod:`stablefuzzy.plant.actuator`) clips L i' = Vm − R i − Kb n ω to [k_c(−I_max − i), k_c(I_max − i)],
so it is inactive exactly when |i + i'/k_c| ≤ I_max with i' the linear model's (row F_i of F: the back-EMF the
inverse misses of the reference rate is carried in τ_h as a bounded torque, :mod:`.axis`). It acts below I_max
when the current rises fast: the condition is not |i| ≤ I_max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from stablefuzzy.errors import ParameterError
from stablefuzzy.stability.axis import CUR, EDOT, SampledLoop

__all__ = ["GRID", "BetweenRows", "between_rows", "sample_bounds"]

#: Grid intervals per period for the rows between samples (Lemma B: the allowance falls as 1/Q²).
GRID = 40
_CELLS = 400  # cells of the disturbance kernel's integral
_FAMILIES = ("edot", "i", "limiter")


@dataclass(frozen=True, slots=True)
class BetweenRows:
    """The rows of one plant point on the grid, as functions of the sample (Lemma B).

    Attributes
    ----------
    x, b : ndarray (R, n), (R,)
        ρ(t_q) lift and ρ(t_q) lift_b: the row at t_q is x·x_k + b·τ_k (plus the disturbance's part).
    family : ndarray (R,) of int
        Index in ("edot", "i", "limiter").
    curvature : ndarray (R, 5)
        δ²/8 (|r F²| e^{|F| δ}) of the row's family: times the grid bounds B, the allowance.
    kernel : ndarray (R,)
        ∫₀^Ts |r e^{F u} E| du [row units per N·m].
    """

    x: NDArray[np.float64]
    b: NDArray[np.float64]
    family: NDArray[np.int64]
    curvature: NDArray[np.float64]
    kernel: NDArray[np.float64]

    def reduced(self, limits: dict[str, float], *, torque_max: float, w_bar: float) -> NDArray[np.float64]:
        """Each row's bound less its allowance and the disturbance's part (what |x·x_k + b·τ_k| must stay within)."""
        big = np.array([0.0, limits["edot"], limits["i"], torque_max, limits["edot"]])
        bound = np.array([limits[f] for f in _FAMILIES])[self.family]
        return bound - self.curvature @ big - w_bar * self.kernel


def _family_rows(f: NDArray[np.float64], current_loop_bandwidth: float) -> NDArray[np.float64]:
    rows = np.zeros((3, 5))
    rows[0, EDOT] = 1.0
    rows[1, CUR] = 1.0
    rows[2] = f[CUR] / current_loop_bandwidth
    rows[2, CUR] += 1.0
    return rows


def _uniform_exponentials(f: NDArray[np.float64], step: float, count: int) -> NDArray[np.float64]:
    """e^{F k h} for k = 0 … count−1 (count, n, n), as products of e^{F h}'s powers in two batched stages
    ((e^{F h m})ʲ e^{F h b}, m ≈ √count): two matrix exponentials instead of ``count``."""
    n = f.shape[0]
    m = max(1, int(np.ceil(np.sqrt(count))))
    small = np.empty((m, n, n))
    small[0] = np.eye(n)
    one = expm(f * step)
    for b in range(1, m):
        small[b] = small[b - 1] @ one
    stride = expm(f * (step * m))
    big = np.empty((-(-count // m), n, n))
    big[0] = np.eye(n)
    for j in range(1, big.shape[0]):
        big[j] = big[j - 1] @ stride
    return np.einsum("jik,bkl->jbil", big, small).reshape(-1, n, n)[:count]


def _kernel_integral(f: NDArray[np.float64], e: NDArray[np.float64], rows: NDArray[np.float64],
                     period: float) -> NDArray[np.float64]:
    """Sound upper bounds of ∫₀^Ts |r e^{F u} E| du per row (module docstring)."""
    cell = period / _CELLS
    starts = _uniform_exponentials(f, cell, _CELLS)  # (cells, 5, 5)
    value = np.abs(np.einsum("ri,cij,j->cr", rows, starts, e))
    slope = np.einsum("ri,cij->crj", np.abs(rows @ f), np.abs(starts)) @ (expm(np.abs(f) * cell) @ np.abs(e))
    return cell * (value + cell * slope).sum(axis=0)


def between_rows(loop: SampledLoop, *, current_loop_bandwidth: float, grid: int = GRID) -> BetweenRows:
    """The rows of Lemma B on the grid t_q = q Ts/Q, q = 0 … Q, for the plant point of ``loop``."""
    if loop.augmented is None or loop.lift is None or loop.lift_b is None:
        raise ParameterError("between_rows: the loop has no augmented matrix (build it with axis.discretise)")
    f, ts = loop.augmented, loop.period
    delta = ts / grid
    fam = _family_rows(f, current_loop_bandwidth)
    e = np.zeros(5)
    e[EDOT] = loop.disturbance[EDOT]
    rho = np.einsum("ri,qij->qrj", fam, _uniform_exponentials(f, delta, grid + 1))
    rho = rho.reshape(-1, 5)
    curv = delta**2 / 8.0 * np.abs(fam @ f @ f) @ expm(np.abs(f) * delta)
    curv[:, 0] = 0.0  # F's column of e is zero: no bound of e enters (module docstring)
    family = np.tile(np.arange(3), grid + 1)
    return BetweenRows(x=rho @ loop.lift, b=rho @ loop.lift_b, family=family, curvature=curv[family],
                       kernel=_kernel_integral(f, e, fam, ts)[family])


def sample_bounds(rows: list[BetweenRows], limits: dict[str, float], *, kappas: tuple[float, ...], c: NDArray,
                  nu_bar: float, torque_max: float, w_bar: float) -> list[tuple[NDArray[np.float64], float]]:
    """Rows on x_k alone, |row·x_k| ≤ bound, for every κ of ``kappas`` (τ_k = κ s̄_k + ν, |ν| ≤ ν̄): what the
    invariant ellipsoid (S1) must satisfy between samples (convex in κ: the sector's two ends suffice)."""
    out: list[tuple[NDArray[np.float64], float]] = []
    for r in rows:
        bound = r.reduced(limits, torque_max=torque_max, w_bar=w_bar) - np.abs(r.b) * nu_bar
        for k in kappas:
            mats = r.x + k * np.outer(r.b, c)
            out += list(zip(mats, bound, strict=True))
    return out
