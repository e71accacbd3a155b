"""The full coupled AGV plant as the steer response of a path tracker (issue 27).

:class:`PlantSteer` runs the plant of eq. (1) with its motors and effects under one of the project's
controllers (any :class:`~stablefuzzy.controllers.base.Controller`: the steer controllers of the suite, a
PID), batched over plants. Every control sample t_k it does what :func:`stablefuzzy.simulate.simulate` does —
the sensors read the true state, the controller maps measurement and reference to voltages, the voltages are
held (ZOH; one sample late with ``Effects(delay=True)``) while the compiled RK4 kernel
:func:`~stablefuzzy.plant.kernel.rk4_interval` advances the plant — except that the reference is the outer loop's
command, known only online: γ_d(t_k) = the command, ω_d = its change over Ts, ω̇_d = 0, and the drive
reference x_d = v t, v_d = v. The plant is stepped one RK4 step at a time so that the pose integrates the
steer angle and the distance of every step (tan γ by the trapezoid rule).

``simulate`` takes a :class:`~stablefuzzy.references.ReferenceTrajectory` evaluated before the run, so it
cannot serve an outer loop; this module repeats its per-sample loop (measurement, controller, ZOH, divergence)
on the same compiled kernel and effect arrays instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._checks import check_positive
from stablefuzzy.controllers.base import Controller, Measurement
from stablefuzzy.errors import ParameterError, SimulationDiverged
from stablefuzzy.plant.agv import GAMMA, GAMMA_MOTOR, N_STATE, POSITION, VELOCITY, V, X, cruise_state
from stablefuzzy.plant.effects import DEFAULT_EFFECTS, Effects, MeasurementModel, check_plant, plant_arrays
from stablefuzzy.plant.kernel import rk4_interval
from stablefuzzy.plant.params import P_MASS, P_R, PlantBatch
from stablefuzzy.plant.steer_shape import shape_tables
from stablefuzzy.references import Reference
from stablefuzzy.simulate import StateBounds
from stablefuzzy.tracking.response import Motion, ResponseState

__all__ = ["PlantSteer"]


class _PlantInner(NamedTuple):
    values: NDArray[np.float64]
    state: NDArray[np.float64]  # (batch, N_STATE), advanced in place by the kernel (a copy of the start's)
    controller: Any  # the controller's state
    measure: MeasurementModel
    arrays: tuple[NDArray[np.float64], ...]  # fx, dist, grade, shapes
    n_sub: int
    dt: float
    held: NDArray[np.float64] | None  # the previous sample's voltages (computation delay)
    speed: float  # the drive reference v_d [m/s]


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class PlantSteer:
    """The coupled plant under a steer controller (module docstring).

    Attributes
    ----------
    controller : Controller
        Steer (and drive) controller; its ``control_period`` is the outer loop's Ts.
    effects : Effects
        Plant and sensor effects (default: the steer rate limit only, as :func:`~stablefuzzy.simulate.simulate`).
    plant_dt : float
        RK4 step [s]; must divide Ts (default 1 ms, as ``simulate``'s).
    seed : int or None
        Seed of the random effects (required when one is on).
    bounds : StateBounds
        Divergence bounds.
    """

    controller: Controller
    effects: Effects = DEFAULT_EFFECTS
    plant_dt: float = 1e-3
    seed: int | None = None
    bounds: StateBounds = field(default_factory=StateBounds)

    def __post_init__(self) -> None:
        if not (callable(getattr(self.controller, "reset", None)) and callable(getattr(self.controller, "step", None))):
            raise TypeError(f"PlantSteer.controller must be a Controller (reset and step), got "
                            f"{type(self.controller).__name__}")
        check_positive("PlantSteer", plant_dt=self.plant_dt)
        if self.effects.random and self.seed is None:
            raise ParameterError("PlantSteer: the effects draw random numbers (noise or road grade): pass a seed")

    def start(self, plant: PlantBatch, *, speed: NDArray[np.float64], period: float,
              steer: NDArray[np.float64]) -> ResponseState:
        """Cruise at ``speed`` [m/s] (one value for the batch: the drive loop's) with γ = ω = 0 but
        γ(0) = ``steer`` [rad], for the plants ``plant``; Ts = ``period`` [s] must be the controller's."""
        own = float(self.controller.control_period)
        if abs(own - period) > 1e-12 * period:
            raise ParameterError(f"PlantSteer: control_period = {period!r} differs from the controller's {own!r}")
        n_sub = round(period / self.plant_dt)
        if n_sub < 1 or abs(n_sub * self.plant_dt - period) > 1e-9 * period:
            raise ParameterError(f"PlantSteer: plant_dt = {self.plant_dt!r} must divide control_period = {period!r}")
        v = np.asarray(speed, dtype=float)
        if np.ptp(v) > 0:
            raise ParameterError("PlantSteer: one speed for the whole batch (the drive loop's), got several")
        values = plant.values
        check_plant(self.effects, values)
        x = cruise_state(plant, float(v[0]))
        x[:, GAMMA] = x[:, GAMMA_MOTOR] = steer
        arrays = (*plant_arrays(self.effects, values[:, P_MASS], values[:, P_R], self.seed, 0),
                  shape_tables(values))
        measure = MeasurementModel(self.effects, plant.size, self.seed, 0)
        inner = _PlantInner(values, np.ascontiguousarray(x), self.controller.reset(plant.size), measure, arrays,
                            n_sub, period / n_sub, None, float(v[0]))
        return ResponseState(x[:, GAMMA].copy(), x[:, V].copy(), None, inner)

    def _reference(self, t: float, command: NDArray, rate: NDArray, speed: float) -> Reference:
        batch = command.shape[0]
        position = np.stack([np.full(batch, speed * t), command], axis=1)
        velocity = np.stack([np.full(batch, speed), rate], axis=1)
        return Reference(position, velocity, np.zeros((batch, 2)))

    def interval(self, state: ResponseState, t: float, command: NDArray[np.float64],
                 rate: NDArray[np.float64]) -> tuple[Motion, ResponseState]:
        """The controller's voltages at ``t`` [s] for the steer reference ``command`` [rad] rising at ``rate``
        [rad/s], held over the period while the plant advances one RK4 step at a time."""
        inner: _PlantInner = state.inner
        x = inner.state
        y = Measurement(*inner.measure(x[:, POSITION].copy(), x[:, VELOCITY].copy()))
        r = self._reference(t, command, rate, inner.speed)
        u, cstate = self.controller.step(inner.controller, t, y, r)
        u = np.ascontiguousarray(u, dtype=float)
        if u.shape != (x.shape[0], 2) or not np.all(np.isfinite(u)):
            bad = int(np.argmax(~np.all(np.isfinite(u), axis=-1))) if u.shape == (x.shape[0], 2) else 0
            raise SimulationDiverged(f"controller output at t = {t:.6g} s is not finite or not (batch, 2)",
                                     time=t, batch_index=bad)
        applied = inner.held if (self.effects.delay and inner.held is not None) else u
        motion = self._advance(inner, applied, t)
        inner = inner._replace(controller=cstate, held=u)
        return motion, ResponseState(x[:, GAMMA].copy(), x[:, V].copy(), u, inner)

    def _advance(self, inner: _PlantInner, voltage: NDArray, t: float) -> Motion:
        x = inner.state
        batch = x.shape[0]
        fx, dist, grade, shapes = inner.arrays
        status = np.zeros(batch, dtype=np.int64)
        fail_time = np.full(batch, np.nan)
        work = np.empty((5, batch, N_STATE))
        distance = np.empty((batch, inner.n_sub))
        tan_mean = np.empty_like(distance)
        tan_prev = np.tan(x[:, GAMMA])
        bounds = self.bounds.array()
        for j in range(inner.n_sub):
            start = x[:, X].copy()
            rk4_interval(x, voltage, inner.values, fx, dist, grade, shapes, t + j * inner.dt, inner.dt, 1,
                         bounds, status, fail_time, work)
            if status.any():
                b = int(np.argmax(status != 0))
                raise SimulationDiverged(f"simulation diverged at t = {float(fail_time[b]):.6g} s in batch member "
                                         f"{b} (status {int(status[b])})", time=float(fail_time[b]), batch_index=b)
            tan_now = np.tan(x[:, GAMMA])
            distance[:, j] = x[:, X] - start
            tan_mean[:, j] = 0.5 * (tan_prev + tan_now)
            tan_prev = tan_now
        if not math.isfinite(float(np.sum(distance))):
            raise SimulationDiverged(f"non-finite motion after t = {t:.6g} s", time=t, batch_index=0)
        return Motion(distance, tan_mean)
