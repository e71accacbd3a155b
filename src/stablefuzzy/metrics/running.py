"""Streaming reductions of a simulation (``record="summary"``): the definitions of :mod:`.signals`, incrementally."""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

from stablefuzzy.metrics.signals import SATURATION_TOL
from stablefuzzy.plant.agv import N_STATE

__all__ = ["RunningSummary", "SimulationSummary"]


@dataclass(frozen=True, slots=True, eq=False)
class SimulationSummary:
    """Reductions over every control sample of each member (before any divergence), channels (drive, steer).

    Attributes
    ----------
    rms_error, max_abs_error, final_error : numpy.ndarray
        (batch, 2) of e = θ_d − θ [m, rad]; the RMS is :func:`~stablefuzzy.metrics.rms` (trapezoid rule).
    integral_abs_error : numpy.ndarray
        (batch, 2) ∫|e| dt by the trapezoid rule [m·s, rad·s] (:func:`~stablefuzzy.metrics.iae`).
    voltage_total_variation : numpy.ndarray
        (batch, 2) Σ |u_{k+1} − u_k| [V] (chatter; :func:`~stablefuzzy.metrics.total_variation`).
    voltage_square_integral : numpy.ndarray
        (batch, 2) ∫u² dt by the trapezoid rule [V²·s] (:func:`~stablefuzzy.metrics.energy`).
    max_abs_voltage : numpy.ndarray
        (batch, 2) [V].
    saturated_fraction : numpy.ndarray
        (batch, 2) share of samples with |u| ≥ limit − tol, the plant's command limit
        (:func:`~stablefuzzy.metrics.saturated_fraction`) [1].
    max_abs_current : numpy.ndarray
        (batch, 2) [A].
    max_lyapunov : numpy.ndarray
        (batch,) max V = ½ sᵀ M s (eq. (6)).
    final_state : numpy.ndarray
        (batch, N_STATE) at t_final (or at divergence).
    samples : numpy.ndarray
        (batch,) number of control samples accumulated.
    """

    rms_error: NDArray[np.float64]
    max_abs_error: NDArray[np.float64]
    final_error: NDArray[np.float64]
    integral_abs_error: NDArray[np.float64]
    voltage_total_variation: NDArray[np.float64]
    voltage_square_integral: NDArray[np.float64]
    max_abs_voltage: NDArray[np.float64]
    saturated_fraction: NDArray[np.float64]
    max_abs_current: NDArray[np.float64]
    max_lyapunov: NDArray[np.float64]
    final_state: NDArray[np.float64]
    samples: NDArray[np.int64]


#: Rows of :class:`RunningSummary`'s (rows, batch, 2) accumulator, one per reduction of the two channels.
E2, E_MAX, E_ABS, E_FINAL, TV, U2, U_MAX, SAT, I_MAX, E_FIRST, U_FIRST, U_LAST = range(12)


class RunningSummary:
    """The :class:`SimulationSummary` accumulated one control sample at a time (O(batch) memory).

    Each reduction is the definition of the function of :mod:`stablefuzzy.metrics.signals` it names, applied
    incrementally: trapezoid integrals are the sum of the samples times Ts less half the first and the last
    (``tests/test_simulate.py`` checks equality with the functions on recorded trajectories).
    """

    def __init__(self, batch: int) -> None:
        self.acc = np.zeros((12, batch, 2))  # the rows E2 … U_LAST
        self.v_max, self.x_final = np.zeros(batch), np.zeros((batch, N_STATE))
        self.count = np.zeros(batch, dtype=np.int64)
        self._all = np.ones(batch, dtype=bool)
        self.dt = 0.0

    def add(self, part: slice, *, alive: NDArray | None, e: NDArray, u: NDArray, u_prev: NDArray, first: bool,
            limit: NDArray, current: NDArray, lyap: NDArray, state: NDArray, dt: float) -> None:
        """Accumulate one control sample; members not ``alive`` (None: all alive) are left out (their samples
        count as zeros in the sums, which then do not change, and their last sample is kept)."""
        self.dt = dt
        masked = alive is not None
        _accumulate(self.acc, self.v_max, self.count, self.x_final, part.start or 0,
                    alive if masked else self._all[part], masked, e, u, u_prev, limit,
                    np.ascontiguousarray(current), lyap, state, first, dt, SATURATION_TOL)  # one signature: C arrays

    def result(self) -> SimulationSummary:
        c = np.maximum(self.count, 1)[:, None]
        a = self.acc
        # Trapezoid rule: every sample weighs Ts but the first and the last, which weigh Ts/2.
        ends_e2 = 0.5 * (a[E_FIRST]**2 + a[E_FINAL]**2)
        e_abs = a[E_ABS] - 0.5 * self.dt * (np.abs(a[E_FIRST]) + np.abs(a[E_FINAL]))
        u2 = a[U2] - 0.5 * self.dt * (a[U_FIRST]**2 + a[U_LAST]**2)
        with np.errstate(invalid="ignore", divide="ignore"):
            rms = np.sqrt(np.maximum(a[E2] - ends_e2, 0.0) / np.maximum(c - 1, 1))
        return SimulationSummary(
            rms_error=rms, max_abs_error=a[E_MAX].copy(), final_error=a[E_FINAL].copy(),
            integral_abs_error=e_abs, voltage_total_variation=a[TV].copy(), voltage_square_integral=u2,
            max_abs_voltage=a[U_MAX].copy(), saturated_fraction=a[SAT] / c, max_abs_current=a[I_MAX].copy(),
            max_lyapunov=self.v_max, final_state=self.x_final, samples=self.count,
        )


@nb.njit(cache=True, inline="always")
def _larger(a, b):  # pragma: no cover - compiled
    """np.maximum(a, b): ``a`` where a ≥ b or a is NaN, else ``b`` (so a NaN of either wins)."""
    return a if (a >= b or a != a) else b


@nb.njit(cache=True, error_model="numpy")
def _accumulate(acc, v_max, count, x_final, start, alive, masked, e, u, u_prev, limit, current, lyap, state,
                first, dt, tol):  # pragma: no cover - compiled
    """One sample of :meth:`RunningSummary.add` for the chunk whose first member is ``start``: per element the
    operations of the NumPy definitions, in their order (a member not alive where ``masked``: its inputs read as
    0, its last sample kept, its count unchanged)."""
    for b in range(e.shape[0]):
        live = alive[b] or not masked
        g = start + b
        for j in range(2):
            ej = e[b, j] if live else 0.0
            uj = u[b, j] if live else 0.0
            ae = abs(ej)
            au = abs(uj)
            acc[E2, g, j] += ej * ej
            acc[E_ABS, g, j] += ae * dt
            acc[E_MAX, g, j] = _larger(acc[E_MAX, g, j], ae)
            if not first:
                acc[TV, g, j] += abs(uj - (u_prev[b, j] if live else 0.0))
            acc[U2, g, j] += uj * uj * dt
            acc[U_MAX, g, j] = _larger(acc[U_MAX, g, j], au)
            acc[SAT, g, j] += 1.0 if au >= limit[b, j] - tol else 0.0
            if first:
                acc[E_FIRST, g, j] = ej
                acc[U_FIRST, g, j] = uj
            acc[I_MAX, g, j] = _larger(acc[I_MAX, g, j], abs(current[b, j] if live else 0.0))
            if live:
                acc[E_FINAL, g, j] = ej
                acc[U_LAST, g, j] = uj
        v_max[g] = _larger(v_max[g], lyap[b] if live else 0.0)
        if live:
            for j in range(state.shape[1]):
                x_final[g, j] = state[b, j]
            count[g] += 1
