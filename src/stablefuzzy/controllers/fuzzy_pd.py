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

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.actuation import (
    IntegralSteerController,
    SpeedLoop,
    StaticSteerController,
    SteerMotorInverse,
    check_positive,
    steer_errors,
)
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.laws import FuzzyPDLaw
from stablefuzzy.references import Reference

__all__ = ["FuzzyPD", "FuzzyPID"]


@dataclass(frozen=True, slots=True)
class FuzzyPD(StaticSteerController):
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

    def inputs(self, y: Measurement, r: Reference) -> NDArray[np.float64]:
        """Normalised inputs (batch, 2) = (ė/N_s, λe/N_s)."""
        e, de = steer_errors(y, r)
        return np.stack((de, self.lambda_ * e), axis=1) / self.law.surface_scale

    def steer_torque(self, y: Measurement, r: Reference) -> NDArray[np.float64]:
        """τ_fpd (batch,) [N·m]."""
        return self.law.torque(self.inputs(y, r))


@dataclass(frozen=True, slots=True)
class FuzzyPID(IntegralSteerController):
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
    def surface_scale(self) -> float:
        """N_s of the law [rad/s]."""
        return self.law.surface_scale

    def integral_torque(
        self, e_hat: NDArray[np.float64], edot_hat: NDArray[np.float64], i_hat: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """τ at inputs (ê, ê̇ + kᵢ∫ê) [N·m]."""
        return self.law.torque(np.stack((e_hat, edot_hat + i_hat), axis=1))
