"""Conventional PI, PD and PID steer controllers (the paper's baselines, section 1).

u = kp e + ki ∫e dt − kd ω_f,  e = γ_d − γ,  ω_f the steer rate through a first-order filter (derivative on the
measurement, so a reference ramp corner does not kick), plus kd ω_d feed-forward of the reference rate;
anti-windup by back-calculation: the integral is corrected by (u_sat − u)/T_t.

Tuning (:func:`tune_pid`): pole placement on the linearised nominal steer channel. With the motor's
quasi-static torque τ = k_u u − k_ω ω (k_u = η n Kt G / R [N·m/V], k_ω = η n² Kt Kb / R [N·m·s/rad]) and
Mω γ̈ = τ (friction and L neglected), γ/u = k_u / (s (Mω s + k_ω)). The closed-loop characteristic polynomials
are matched to

- PD:  Mω (s² + 2ζω_c s + ω_c²):  kp = Mω ω_c²/k_u,  kd = (2ζω_c Mω − k_ω)/k_u;
- PID: Mω (s + ω_c)³:            kp = 3Mω ω_c²/k_u, ki = Mω ω_c³/k_u, kd = (3ω_c Mω − k_ω)/k_u;
- PI:  Mω (s + p)³ with 3p = k_ω/Mω fixed by the plant (no derivative to move it): kp = 3Mω p²/k_u,
  ki = Mω p³/k_u.

A negative kd (the motor's own damping already exceeds the target) is set to 0 and reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._arrays import clip, fitted
from stablefuzzy._checks import check_finite, check_positive
from stablefuzzy.controllers.actuation import SpeedLoop, SpeedState, check_one_period
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import DRIVE, STEER
from stablefuzzy.plant.params import PlantParams
from stablefuzzy.references import Reference

__all__ = ["PIDState", "SteerPID", "tune_pid"]


class PIDState(NamedTuple):
    """Integral of the steer error [rad·s], filtered steer rate [rad/s], drive loop state."""

    integral: NDArray[np.float64]
    rate: NDArray[np.float64]
    drive: SpeedState


@dataclass(frozen=True, slots=True)
class SteerPID:
    """Discrete PI / PD / PID steer controller with a drive speed loop.

    Attributes
    ----------
    kind : {"PI", "PD", "PID"}
        Which terms are on (the absent gains must be 0).
    kp : float
        Proportional gain [V/rad].
    ki : float
        Integral gain [V/(rad·s)].
    kd : float
        Derivative gain [V·s/rad].
    drive : SpeedLoop
        The drive speed loop.
    control_period : float
        [s].
    derivative_filter : float
        Time constant of the rate filter [s].
    tracking_time : float
        Back-calculation time constant T_t [s].
    voltage_limit : float
        Command limit [V].
    """

    kind: str
    kp: float
    ki: float
    kd: float
    drive: SpeedLoop
    control_period: float = 0.01
    derivative_filter: float = 0.02
    tracking_time: float = 0.2
    voltage_limit: float = 10.0

    def __post_init__(self) -> None:
        if self.kind not in ("PI", "PD", "PID"):
            raise ParameterError(f"SteerPID.kind = {self.kind!r}: must be 'PI', 'PD' or 'PID'")
        check_finite("SteerPID", kp=self.kp, ki=self.ki, kd=self.kd)
        check_positive(
            "SteerPID",
            control_period=self.control_period,
            derivative_filter=self.derivative_filter,
            tracking_time=self.tracking_time,
            voltage_limit=self.voltage_limit,
        )
        check_one_period("SteerPID", self.control_period, self.drive)
        if (self.kind == "PD" and self.ki != 0) or (self.kind == "PI" and self.kd != 0):
            raise ParameterError(f"SteerPID: a {self.kind} controller must have the other gain 0, got {self}")

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        """(drive, steer) λ [1/s] used to report s: kp/kd for the steer when kd > 0, else 5."""
        return np.array([5.0, self.kp / self.kd if self.kd > 0 else 5.0])

    def reset(self, batch: int) -> PIDState:
        return PIDState(np.zeros(batch), np.zeros(batch), self.drive.reset(batch))

    def step(self, state: PIDState, t: float, y: Measurement, r: Reference) -> tuple[NDArray[np.float64], PIDState]:
        e = r.position[..., STEER] - y.position[:, STEER]
        omega = y.velocity[:, STEER]
        a = self.control_period / (self.derivative_filter + self.control_period)
        rate = state.rate + a * (omega - state.rate)
        raw = self.kp * e + self.ki * state.integral + self.kd * (r.velocity[..., STEER] - rate)
        u = clip(raw, -self.voltage_limit, self.voltage_limit)
        integral = state.integral
        if self.ki != 0:
            integral = integral + self.control_period * (e + (u - raw) / (self.ki * self.tracking_time))
        out = np.empty((y.position.shape[0], 2))
        out[:, STEER] = u
        out[:, DRIVE], drive = self.drive.step(state.drive, y.velocity[:, DRIVE], r)
        return out, PIDState(fitted(integral, e.shape).copy(), rate, drive)


def tune_pid(
    plant: PlantParams,
    kind: str,
    *,
    drive: SpeedLoop,
    bandwidth: float = 8.0,
    damping: float = 1.0,
    control_period: float = 0.01,
) -> SteerPID:
    """Pole-placement tuning on the linearised nominal steer channel (module docstring).

    Parameters
    ----------
    plant : PlantParams
        The nominal plant.
    kind : {"PI", "PD", "PID"}
    drive : SpeedLoop
        The drive loop to pair with.
    bandwidth : float
        ω_c [rad/s] (PD, PID); the PI's pole is fixed by the plant.
    damping : float
        ζ of the PD [-].
    control_period : float
        Ts of the discrete controller [s].
    """
    check_positive("tune_pid", bandwidth=bandwidth, damping=damping)
    mw = plant.vehicle.steer_inertia
    ku = plant.steer_motor.torque_per_volt
    kw = plant.steer_motor.back_emf_damping
    ki = kd = 0.0
    if kind == "PD":
        kp = mw * bandwidth**2 / ku
        kd = (2 * damping * bandwidth * mw - kw) / ku
    elif kind == "PID":
        kp = 3 * mw * bandwidth**2 / ku
        ki = mw * bandwidth**3 / ku
        kd = (3 * bandwidth * mw - kw) / ku
    elif kind == "PI":
        p = kw / (3 * mw)
        kp = 3 * mw * p * p / ku
        ki = mw * p**3 / ku
    else:
        raise ParameterError(f"tune_pid: kind = {kind!r}: must be 'PI', 'PD' or 'PID'")
    return SteerPID(
        kind=kind,
        kp=kp,
        ki=ki,
        kd=max(kd, 0.0),
        drive=drive,
        control_period=control_period,
        voltage_limit=plant.steer_motor.command_limit,
    )
