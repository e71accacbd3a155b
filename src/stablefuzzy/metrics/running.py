"""Streaming reductions of a simulation (``record="summary"``): the definitions of :mod:`.signals`, incrementally."""

from __future__ import annotations

from dataclasses import dataclass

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


class RunningSummary:
    """The :class:`SimulationSummary` accumulated one control sample at a time (O(batch) memory).

    Each reduction is the definition of the function of :mod:`stablefuzzy.metrics.signals` it names, applied
    incrementally: trapezoid integrals are the sum of the samples times Ts less half the first and the last
    (``tests/test_simulate.py`` checks equality with the functions on recorded trajectories).
    """

    def __init__(self, batch: int) -> None:
        z = lambda *s: np.zeros((batch, *s))  # noqa: E731
        self.e2, self.e_max, self.e_abs, self.e_final = z(2), z(2), z(2), z(2)
        self.tv, self.u2, self.u_max, self.sat, self.i_max = z(2), z(2), z(2), z(2), z(2)
        self.v_max, self.x_final = z(), z(N_STATE)
        self.e_first, self.u_first, self.u_last = z(2), z(2), z(2)
        self.count = np.zeros(batch, dtype=np.int64)
        self.dt = 0.0

    def add(self, part: slice, *, alive: NDArray | None, e: NDArray, u: NDArray, u_prev: NDArray, first: bool,
            limit: NDArray, current: NDArray, lyap: NDArray, state: NDArray, dt: float) -> None:
        """Accumulate one control sample; members not ``alive`` (None: all alive) are left out."""
        if alive is not None:  # mask out frozen members (rare: only with on_divergence="stop")
            a = alive[:, None]
            e, u, u_prev, current, state = (np.where(a, x, 0.0) for x in (e, u, u_prev, current, state))
            lyap = np.where(alive, lyap, 0.0)
        self.dt = dt
        ae = np.abs(e)
        au = np.abs(u)
        self.e2[part] += e * e
        self.e_abs[part] += ae * dt
        np.maximum(self.e_max[part], ae, out=self.e_max[part])
        if not first:
            self.tv[part] += np.abs(u - u_prev)
        self.u2[part] += u * u * dt
        np.maximum(self.u_max[part], au, out=self.u_max[part])
        self.sat[part] += au >= limit - SATURATION_TOL
        if first:
            self.e_first[part], self.u_first[part] = e, u
        np.maximum(self.i_max[part], np.abs(current), out=self.i_max[part])
        np.maximum(self.v_max[part], lyap, out=self.v_max[part])
        if alive is None:
            self.e_final[part] = e
            self.u_last[part] = u
            self.x_final[part] = state
            self.count[part] += 1
        else:
            self.e_final[part] = np.where(alive[:, None], e, self.e_final[part])
            self.u_last[part] = np.where(alive[:, None], u, self.u_last[part])
            self.x_final[part] = np.where(alive[:, None], state, self.x_final[part])
            self.count[part] += alive

    def result(self) -> SimulationSummary:
        c = np.maximum(self.count, 1)[:, None]
        # Trapezoid rule: every sample weighs Ts but the first and the last, which weigh Ts/2.
        ends_e2 = 0.5 * (self.e_first**2 + self.e_final**2)
        e_abs = self.e_abs - 0.5 * self.dt * (np.abs(self.e_first) + np.abs(self.e_final))
        u2 = self.u2 - 0.5 * self.dt * (self.u_first**2 + self.u_last**2)
        with np.errstate(invalid="ignore", divide="ignore"):
            rms = np.sqrt(np.maximum(self.e2 - ends_e2, 0.0) / np.maximum(c - 1, 1))
        return SimulationSummary(
            rms_error=rms, max_abs_error=self.e_max, final_error=self.e_final,
            integral_abs_error=e_abs, voltage_total_variation=self.tv, voltage_square_integral=u2,
            max_abs_voltage=self.u_max, saturated_fraction=self.sat / c, max_abs_current=self.i_max,
            max_lyapunov=self.v_max, final_state=self.x_final, samples=self.count,
        )
