"""The controller protocol (explicit state, batch-first) and two simple controllers.

A controller is an immutable object with a ``control_period`` [s]; its state is explicit, so one object runs
a whole batch, and the same object can be certified, simulated and exported::

    state = controller.reset(batch)
    voltage, state = controller.step(state, t, y, r)     # every control period

``y`` is a :class:`Measurement` (what the controller sees: after noise, quantisation), ``r`` a
:class:`~stablefuzzy.references.Reference` sample; both carry (batch or 1, 2) arrays with the last axis
(drive, steer). The output is the command voltage, (batch, 2) [V], columns ``DRIVE`` and ``STEER``.

A controller may expose ``sliding_lambda`` (2,) [1/s], the λ of its sliding surfaces s = ė-form of eq. (5)
per channel; the simulator uses it to report s and V = ½ sᵀ M s (eq. (6)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, TypeAlias, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._checks import check_finite, check_positive
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import DRIVE, STEER
from stablefuzzy.references import Reference

__all__ = [
    "DEFAULT_SLIDING_LAMBDA",
    "DRIVE",
    "FRICTION_ESTIMATE_BAND",
    "STEER",
    "Controller",
    "Measurement",
    "OpenLoop",
    "State",
    "SteerPD",
]

#: λ [1/s] used for a channel whose controller defines no sliding surface (notes sec. 4: λ = 5–10 1/s).
DEFAULT_SLIDING_LAMBDA = 5.0
#: Width of the saturation replacing sgn(ω) in the computed torque's friction estimate τ̂sf(v)·sat(ω/β) [rad/s]
#: (the default plant's stick band ω_w; :func:`~stablefuzzy.controllers.gains.smc_gains` bounds what it misses).
FRICTION_ESTIMATE_BAND = 0.05

#: A controller's state: any immutable value (a tuple or NamedTuple of (batch, …) arrays).
State: TypeAlias = Any


class Measurement(NamedTuple):
    """What the controller sees: measured θ = (x [m], γ [rad]) and θ̇ = (v [m/s], ω [rad/s]).

    Each array is (batch, 2) in a control step, (batch, n_time, 2) in a :class:`SimulationResult`.
    """

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]


@runtime_checkable
class Controller(Protocol):
    """A discrete-time controller with explicit state, batch-first."""

    @property
    def control_period(self) -> float:
        """Sampling period [s]."""
        ...

    def reset(self, batch: int) -> State:
        """Initial state for ``batch`` members."""
        ...

    def step(self, state: State, t: float, y: Measurement, r: Reference) -> tuple[NDArray[np.float64], State]:
        """Command voltages (batch, 2) [V] and the next state, from the measurement and reference at ``t``."""
        ...


@dataclass(frozen=True, slots=True, eq=False)
class OpenLoop:
    """Open loop: a constant voltage pair (drive, steer) [V], or a function of time returning one.

    Attributes
    ----------
    control_period : float
        [s].
    voltage : array_like or callable
        (2,) or (batch, 2) [V], or ``voltage(t) -> array_like`` of those shapes.
    """

    control_period: float
    voltage: ArrayLike | Callable[[float], ArrayLike] = (0.0, 0.0)

    def __post_init__(self) -> None:
        check_positive("OpenLoop", control_period=self.control_period)
        if not callable(self.voltage):
            v = np.array(self.voltage, dtype=float)
            if v.shape[-1:] != (2,) or v.ndim > 2 or not np.all(np.isfinite(v)):
                raise ParameterError(f"OpenLoop.voltage must be finite with shape (2,) or (batch, 2), got {v.shape}")
            v.flags.writeable = False
            object.__setattr__(self, "voltage", v)

    def reset(self, batch: int) -> State:
        return ()

    def step(self, state: State, t: float, y: Measurement, r: Reference) -> tuple[NDArray[np.float64], State]:
        v = self.voltage(t) if callable(self.voltage) else self.voltage
        batch = y.position.shape[0]
        return np.array(np.broadcast_to(np.asarray(v, dtype=float), (batch, 2))), state


@dataclass(frozen=True, slots=True, eq=False)
class SteerPD:
    """Plain PD on the steer angle; the drive gets a fixed voltage plus an optional speed P loop.

    u_steer = clip(kp e + kd ė, ±voltage_limit),  e = γ_d − γ_meas,  ė = ω_d − ω_meas;
    u_drive = clip(drive_voltage + speed_gain (v_d − v_meas), ±voltage_limit).

    Attributes
    ----------
    control_period : float
        [s].
    kp : float
        Proportional gain [V/rad].
    kd : float
        Derivative gain [V·s/rad] (on the measured rate).
    drive_voltage : float
        Drive feed-forward voltage [V] (e.g. :func:`~stablefuzzy.plant.agv.cruise_command`).
    speed_gain : float
        Drive speed gain [V·s/m] (0: fixed drive voltage).
    voltage_limit : float
        Output clip [V] (the ±10 V command range of the notes).
    """

    control_period: float
    kp: float
    kd: float
    drive_voltage: float = 0.0
    speed_gain: float = 0.0
    voltage_limit: float = 10.0

    def __post_init__(self) -> None:
        check_positive("SteerPD", control_period=self.control_period, voltage_limit=self.voltage_limit)
        check_finite("SteerPD", kp=self.kp, kd=self.kd, drive_voltage=self.drive_voltage, speed_gain=self.speed_gain)

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        """(drive, steer) [1/s]: the PD is kd (ė + (kp/kd) e), a sliding surface with λ = kp/kd on the steer
        channel; the drive has none (:data:`DEFAULT_SLIDING_LAMBDA`)."""
        steer = self.kp / self.kd if self.kd > 0 and self.kp > 0 else DEFAULT_SLIDING_LAMBDA
        return np.array([DEFAULT_SLIDING_LAMBDA, steer])

    def reset(self, batch: int) -> State:
        return ()

    def step(self, state: State, t: float, y: Measurement, r: Reference) -> tuple[NDArray[np.float64], State]:
        e = r.position[..., STEER] - y.position[:, STEER]
        de = r.velocity[..., STEER] - y.velocity[:, STEER]
        out = np.empty((y.position.shape[0], 2))
        out[:, STEER] = self.kp * e + self.kd * de
        out[:, DRIVE] = self.drive_voltage + self.speed_gain * (r.velocity[..., DRIVE] - y.velocity[:, DRIVE])
        np.clip(out, -self.voltage_limit, self.voltage_limit, out=out)
        return out, state
