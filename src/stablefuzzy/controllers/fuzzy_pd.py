"""Fuzzy PD (eq. (13), Table 1) and fuzzy P(I+D) (section "Integral action") steer controllers.

Fuzzy PD: the switching surface split into its two normalised state variables, ŝ = ê̇ + ê with
ê̇ = ė/N_s and ê = λe/N_s (eq. (13)); the diagonal rule base of Table 1 maps the pair to the torque term that
the fuzzy SMC assigns to their sum.

Fuzzy P(I+D): the surface redefined with integral action, ŝ = ê + (ê̇ + kᵢ∫ê dt). The typesetting of the
paper lost which normalised signal feeds which input; our reading: **input 1 = ê (the P part), input 2 =
ê̇ + kᵢ∫ê dt (the I+D part)**. Reasons: (a) the name P(I+D) pairs I with D and leaves P alone; (b) the sum, and
so the switching surface and the rule base of Table 1, is the same under either grouping, so the certificate
of eq. (14) and the synthesis are shared with the fuzzy PD; (c) grouping I with D keeps the P input identical
to the fuzzy PD's ê, so the two controllers differ only in their second input. kᵢ [1/s] is the integral gain
the paper leaves implicit (ê is dimensionless, ∫ê dt has units of time).

Anti-windup of the integral: it is frozen while the steer command is saturated in the direction the error
would push it (conditional integration), and clamped to |kᵢ ∫ê| ≤ 1, the input's range (beyond it the fuzzy
input is clipped and integrating further would only delay the recovery).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.actuation import (
    STEER,
    SpeedLoop,
    SpeedState,
    SteerMotorInverse,
    check_positive,
    steer_and_drive,
)
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.laws import FuzzyPDLaw
from stablefuzzy.references import Reference

__all__ = ["FuzzyPD", "FuzzyPID"]


def _errors(y: Measurement, r: Reference) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    e = r.position[..., STEER] - y.position[:, STEER]
    de = r.velocity[..., STEER] - y.velocity[:, STEER]
    return np.broadcast_to(e, de.shape), de


class FuzzyPDState(NamedTuple):
    """The drive loop's state (the fuzzy PD is static)."""

    drive: SpeedState


@dataclass(frozen=True, slots=True)
class FuzzyPD:
    """Fuzzy PD steer controller, inputs (ê̇, ê) = (ė, λe)/N_s.

    Attributes
    ----------
    law : FuzzyPDLaw
        Table-1 system, N_s, output scale.
    lambda_ : float
        λ [1/s].
    actuator : SteerMotorInverse
        Torque → voltage.
    drive : SpeedLoop
        Drive speed loop.
    control_period : float
        [s].
    """

    law: FuzzyPDLaw
    lambda_: float
    actuator: SteerMotorInverse
    drive: SpeedLoop
    control_period: float = 0.01

    def __post_init__(self) -> None:
        check_positive("FuzzyPD", lambda_=self.lambda_, control_period=self.control_period)

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        return np.array([5.0, self.lambda_])

    def reset(self, batch: int) -> FuzzyPDState:
        return FuzzyPDState(self.drive.reset(batch))

    def inputs(self, y: Measurement, r: Reference) -> NDArray[np.float64]:
        """Normalised inputs (batch, 2) = (ė/N_s, λe/N_s)."""
        e, de = _errors(y, r)
        return np.stack((de, self.lambda_ * e), axis=1) / self.law.surface_scale

    def step(
        self, state: FuzzyPDState, t: float, y: Measurement, r: Reference
    ) -> tuple[NDArray[np.float64], FuzzyPDState]:
        tau = self.law.torque(self.inputs(y, r))
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)
        return out, FuzzyPDState(drive)


class FuzzyPIDState(NamedTuple):
    """∫ê dt [s] per member, and the drive loop's state."""

    integral: NDArray[np.float64]
    drive: SpeedState


@dataclass(frozen=True, slots=True)
class FuzzyPID:
    """Fuzzy P(I+D) steer controller, inputs (ê, ê̇ + kᵢ∫ê dt) (module docstring).

    Attributes
    ----------
    law : FuzzyPDLaw
        The same Table-1 structure as the fuzzy PD, synthesised for these inputs.
    lambda_ : float
        λ [1/s].
    integral_gain : float
        kᵢ [1/s].
    actuator : SteerMotorInverse
        Torque → voltage.
    drive : SpeedLoop
        Drive speed loop.
    control_period : float
        [s].
    """

    law: FuzzyPDLaw
    lambda_: float
    integral_gain: float
    actuator: SteerMotorInverse
    drive: SpeedLoop
    control_period: float = 0.01

    def __post_init__(self) -> None:
        check_positive(
            "FuzzyPID", lambda_=self.lambda_, integral_gain=self.integral_gain, control_period=self.control_period
        )

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        return np.array([5.0, self.lambda_])

    def reset(self, batch: int) -> FuzzyPIDState:
        return FuzzyPIDState(np.zeros(batch), self.drive.reset(batch))

    def step(
        self, state: FuzzyPIDState, t: float, y: Measurement, r: Reference
    ) -> tuple[NDArray[np.float64], FuzzyPIDState]:
        e, de = _errors(y, r)
        ns = self.law.surface_scale
        e_hat = self.lambda_ * e / ns
        x = np.stack((e_hat, de / ns + self.integral_gain * state.integral), axis=1)
        tau = self.law.torque(x)
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)
        limit = self.actuator.motor.command_limit
        saturated = (np.abs(out[:, STEER]) >= limit) & (np.sign(out[:, STEER]) == np.sign(e_hat))
        integral = np.where(saturated, state.integral, state.integral + e_hat * self.control_period)
        bound = 1.0 / self.integral_gain
        return out, FuzzyPIDState(np.clip(integral, -bound, bound), drive)
