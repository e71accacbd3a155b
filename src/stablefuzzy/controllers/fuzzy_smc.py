"""Fuzzy sliding-mode steer controller, eq. (10)-(11): IF s̄ is Aᵏ THEN τ is Bᵏ.

s̄ = ė + λe (eq. (10)), normalised by the law's input scale, one-input Mamdani system (nine triangular terms
NVL … PVL by default, singleton fuzzification, min–max inference, exact centroid — or eq. (11)'s
area-weighted centres), output scaled to torque and turned into a voltage by the nominal inverse motor. The
law comes from :func:`stablefuzzy.synthesis.synthesize_fsmc`, which makes it satisfy eq. (12) against the SMC
it fuzzifies, with a certificate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.actuation import (
    SpeedLoop,
    StaticSteerController,
    SteerMotorInverse,
    check_positive,
    steer_errors,
)
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.laws import FuzzySMCLaw
from stablefuzzy.references import Reference

__all__ = ["FuzzySMC"]


@dataclass(frozen=True, slots=True)
class FuzzySMC(StaticSteerController):
    """Fuzzy SMC steer controller.

    Attributes
    ----------
    law : FuzzySMCLaw
        τ_fsmc(s̄).
    lambda_ : float
        λ of s̄ = ė + λe [1/s].
    actuator : SteerMotorInverse
        Torque → voltage.
    drive : SpeedLoop
        Drive speed loop.
    control_period : float
        [s].
    """

    law: FuzzySMCLaw
    lambda_: float
    actuator: SteerMotorInverse
    drive: SpeedLoop
    control_period: float = 0.01

    def __post_init__(self) -> None:
        check_positive("FuzzySMC", lambda_=self.lambda_, control_period=self.control_period)

    def steer_torque(self, y: Measurement, r: Reference) -> NDArray[np.float64]:
        """τ_fsmc(s̄) (batch,) [N·m]."""
        e, de = steer_errors(y, r)
        s_bar = de + self.lambda_ * e  # eq. (10)
        return self.law.torque(s_bar)
