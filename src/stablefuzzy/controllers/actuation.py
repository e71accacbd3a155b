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

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._arrays import clip, fitted
from stablefuzzy._checks import check_finite, check_positive
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import DRIVE, STEER, cruise_command
from stablefuzzy.plant.params import DcMotorParams, PlantParams
from stablefuzzy.references import Reference

if TYPE_CHECKING:
    from stablefuzzy.controllers.base import Measurement

__all__ = ["DRIVE", "STEER", "SpeedLoop", "SpeedState", "SteerMotorInverse", "check_one_period", "steer_and_drive",
           "steer_errors"]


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
        return clip(u / m.amplifier_gain, -m.command_limit, m.command_limit)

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
        u = clip(raw, -self.voltage_limit, self.voltage_limit)
        # Conditional integration: integrate unless saturated and the error would push further into it.
        pushing = (np.abs(raw) >= self.voltage_limit) & (np.sign(err) == np.sign(raw))
        integral = np.where(pushing, state.integral, state.integral + err * self.control_period)
        return u, SpeedState(integral if integral.shape == v.shape else np.broadcast_to(integral, v.shape).copy())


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


def steer_errors(y: Measurement, r: Reference) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """e = γ_d − γ [rad] and ė = ω_d − ω [rad/s], (batch,) each."""
    de = r.velocity[..., STEER] - y.velocity[:, STEER]
    return fitted(r.position[..., STEER] - y.position[:, STEER], de.shape), de


def check_one_period(who: str, control_period: float, drive: SpeedLoop) -> None:
    """Refuse a steer controller whose drive loop runs at another Ts: one controller samples at one period (the
    simulation, the certificates and the C export read the controller's), ParameterError naming both."""
    if drive.control_period != control_period:
        raise ParameterError(f"{who}: control_period = {control_period!r} s, but its drive loop runs at "
                             f"{drive.control_period!r} s; one controller has one Ts (build the drive with "
                             "SpeedLoop.from_plant(…, control_period=the same))")

