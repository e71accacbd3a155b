"""What every steer controller shares: the nominal inverse of the steer servo, and the drive speed loop.

The paper's controllers compute a steer *torque* (eq. (3), (9), (11)); the AGV's steer is driven by a DC
servo, so the command is a *voltage*. :class:`SteerMotorInverse` turns a torque into the command that
delivers it on the nominal motor (quasi-static: the electrical time constant L/R ≈ 5 ms is below the 10 ms
control period):

    i = τ / (η n Kt),   Vm = R i + Kb n ω,   u = Vm / G,   clipped to ±u_max,

and also says how much torque the actuator can deliver at a given steer rate (voltage and current limits).

:class:`SpeedLoop` holds the scenario speed while steering — a PI on the measured speed with the nominal
cruise voltage as feed-forward and clamping anti-windup — so that the drive–steer coupling of eq. (1) acts
(issue 4, item 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import cruise_command
from stablefuzzy.plant.params import DcMotorParams, PlantParams
from stablefuzzy.references import Reference

__all__ = ["DRIVE", "STEER", "SpeedLoop", "SteerMotorInverse", "check_finite", "check_positive"]

DRIVE, STEER = 0, 1


def check_positive(owner: str, **values: float) -> None:
    """Raise ParameterError naming the first value that is not a finite number > 0."""
    for name, x in values.items():
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x) or not x > 0:
            raise ParameterError(f"{owner}.{name} = {x!r}: must be a finite number > 0")


def check_finite(owner: str, **values: float) -> None:
    """Raise ParameterError naming the first value that is not a finite number."""
    for name, x in values.items():
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ParameterError(f"{owner}.{name} = {x!r}: must be a finite number")


@dataclass(frozen=True, slots=True)
class SteerMotorInverse:
    """Nominal inverse of the steer DC servo: torque [N·m] → command voltage [V].

    Attributes
    ----------
    motor : DcMotorParams
        The nominal steer motor (its amplifier gain G, R, Kt, Kb, n, η, command limit).
    """

    motor: DcMotorParams

    def voltage(self, torque: ArrayLike, omega: ArrayLike) -> NDArray[np.float64]:
        """Command u = (R τ/(η n Kt) + Kb n ω) / G, clipped to ±u_max [V], for steer rate ω [rad/s]."""
        m = self.motor
        i = np.asarray(torque, dtype=np.float64) / (m.efficiency * m.gear_ratio * m.torque_constant)
        u = m.resistance * i + m.back_emf_constant * m.gear_ratio * np.asarray(omega, dtype=np.float64)
        return np.clip(u / m.amplifier_gain, -m.command_limit, m.command_limit)

    def torque_capacity(self, omega: ArrayLike) -> NDArray[np.float64]:
        """Largest torque magnitude the nominal actuator delivers quasi-statically at steer rate ω [N·m].

        min(η n Kt I_max, η n Kt (V_max − Kb n |ω|)/R), V_max = min(G u_max, supply): the torque against
        the motion (the SMC's braking direction) is larger, so this is the conservative one.
        """
        m = self.motor
        k = m.efficiency * m.gear_ratio * m.torque_constant
        vmax = m.max_terminal_voltage
        by_voltage = k * (vmax - m.back_emf_constant * m.gear_ratio * np.abs(np.asarray(omega, dtype=np.float64)))
        return np.maximum(np.minimum(k * m.current_limit, by_voltage / m.resistance), 0.0)


class SpeedState(NamedTuple):
    """Integral of the speed error [m] per batch member."""

    integral: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SpeedLoop:
    """Drive speed PI with feed-forward: u_d = u_ff(v_d) + kp (v_d − v) + ki ∫(v_d − v) dt, clipped.

    Attributes
    ----------
    feedforward : float
        Cruise voltage at the scenario speed on the nominal plant [V] (:func:`from_plant`).
    reference_speed : float
        The speed the feed-forward was computed for [m/s]; the feed-forward scales linearly with v_d.
    kp : float
        Proportional gain [V·s/m].
    ki : float
        Integral gain [V/m].
    voltage_limit : float
        Command limit [V]; the integral is frozen while the output is saturated (anti-windup).
    control_period : float
        [s].
    """

    feedforward: float
    reference_speed: float
    kp: float = 20.0
    ki: float = 10.0
    voltage_limit: float = 10.0
    control_period: float = 0.01

    def __post_init__(self) -> None:
        check_finite("SpeedLoop", feedforward=self.feedforward, kp=self.kp, ki=self.ki)
        check_positive("SpeedLoop", voltage_limit=self.voltage_limit, control_period=self.control_period)
        check_finite("SpeedLoop", reference_speed=self.reference_speed)

    @classmethod
    def from_plant(cls, plant: PlantParams, speed: float, *, control_period: float, **gains: float) -> SpeedLoop:
        """Feed-forward from the nominal plant's cruise voltage at ``speed`` [m/s]."""
        ff = float(cruise_command(plant, speed)[0])
        return cls(feedforward=ff, reference_speed=float(speed), control_period=control_period, **gains)

    def reset(self, batch: int) -> SpeedState:
        return SpeedState(np.zeros(batch))

    def step(self, state: SpeedState, v: NDArray[np.float64], r: Reference) -> tuple[NDArray[np.float64], SpeedState]:
        """Drive command (batch,) [V] and the next state, for measured speed v (batch,) [m/s]."""
        vd = r.velocity[..., DRIVE]
        err = vd - v
        scale = vd / self.reference_speed if self.reference_speed != 0 else 0.0
        raw = self.feedforward * scale + self.kp * err + self.ki * state.integral
        u = np.clip(raw, -self.voltage_limit, self.voltage_limit)
        # Conditional integration: integrate unless saturated and the error would push further into it.
        pushing = (np.abs(raw) >= self.voltage_limit) & (np.sign(err) == np.sign(raw))
        integral = np.where(pushing, state.integral, state.integral + err * self.control_period)
        return u, SpeedState(np.broadcast_to(integral, v.shape).copy())


def steer_and_drive(
    steer_torque: NDArray[np.float64],
    actuator: SteerMotorInverse,
    drive: SpeedLoop,
    drive_state: SpeedState,
    velocity: NDArray[np.float64],
    r: Reference,
) -> tuple[NDArray[np.float64], SpeedState]:
    """Command voltages (batch, 2): the steer torque through the inverse motor, the drive from its loop."""
    out = np.empty((velocity.shape[0], 2))
    out[:, STEER] = actuator.voltage(steer_torque, velocity[:, STEER])
    out[:, DRIVE], state = drive.step(drive_state, velocity[:, DRIVE], r)
    return out, state


class DriveState(NamedTuple):
    """State of a controller whose steer law is static: only the drive loop's."""

    drive: SpeedState


class IntegralState(NamedTuple):
    """∫ê dt [s] per member (normalised steer error), and the drive loop's state."""

    integral: NDArray[np.float64]
    drive: SpeedState


def steer_errors(y: Any, r: Reference) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """e = γ_d − γ [rad] and ė = ω_d − ω [rad/s], (batch,) each."""
    de = r.velocity[..., STEER] - y.velocity[:, STEER]
    return np.broadcast_to(r.position[..., STEER] - y.position[:, STEER], de.shape), de


class StaticSteerController:
    """Mixin of the controllers whose steer torque is a static function of (y, r): SMC, fuzzy SMC, fuzzy PD.

    The subclass (a frozen dataclass) provides ``lambda_``, ``actuator``, ``drive`` and ``steer_torque(y, r)``.
    """

    __slots__ = ()

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        """(drive, steer) λ [1/s] of the reported sliding variables (eq. (5))."""
        return np.array([5.0, self.lambda_])  # type: ignore[attr-defined]

    def reset(self, batch: int) -> DriveState:
        return DriveState(self.drive.reset(batch))  # type: ignore[attr-defined]

    def step(self, state: DriveState, t: float, y: Any, r: Reference) -> tuple[NDArray[np.float64], DriveState]:
        tau = self.steer_torque(y, r)  # type: ignore[attr-defined]
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)  # type: ignore[attr-defined]
        return out, DriveState(drive)


class IntegralSteerController:
    """Mixin of the fuzzy controllers with integral action: P(I+D) and the three-input fuzzy PID.

    The subclass provides ``lambda_``, ``integral_gain``, ``actuator``, ``drive``, ``surface_scale`` and
    ``integral_torque(e_hat, edot_hat, i_hat)`` (normalised ê = λe/N_s, ê̇ = ė/N_s, kᵢ∫ê → torque [N·m]).
    Anti-windup: the integral is frozen while the steer command is saturated in the direction ê would push it
    (conditional integration) and clamped to |kᵢ∫ê| ≤ 1, the input's range.
    """

    __slots__ = ()

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        """(drive, steer) λ [1/s] of the reported sliding variables (eq. (5))."""
        return np.array([5.0, self.lambda_])  # type: ignore[attr-defined]

    def reset(self, batch: int) -> IntegralState:
        return IntegralState(np.zeros(batch), self.drive.reset(batch))  # type: ignore[attr-defined]

    def step(self, state: IntegralState, t: float, y: Any, r: Reference) -> tuple[NDArray[np.float64], IntegralState]:
        e, de = steer_errors(y, r)
        ns = self.surface_scale  # type: ignore[attr-defined]
        ki = self.integral_gain  # type: ignore[attr-defined]
        e_hat = self.lambda_ * e / ns  # type: ignore[attr-defined]
        tau = self.integral_torque(e_hat, de / ns, ki * state.integral)  # type: ignore[attr-defined]
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)  # type: ignore[attr-defined]
        limit = self.actuator.motor.command_limit  # type: ignore[attr-defined]
        saturated = (np.abs(out[:, STEER]) >= limit) & (np.sign(out[:, STEER]) == np.sign(e_hat))
        integral = np.where(saturated, state.integral, state.integral + e_hat * self.control_period)  # type: ignore[attr-defined]
        return out, IntegralState(np.clip(integral, -1.0 / ki, 1.0 / ki), drive)
