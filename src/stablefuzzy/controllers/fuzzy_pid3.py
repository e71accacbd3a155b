"""Three-input fuzzy PID with a 7 × 7 × 7 rule base on (ê, ê̇, kᵢ∫ê dt), for the complexity comparison.

The paper's "Integral action" section: adding the integral of the error as a separate input turns the 7 × 7
rule base into 7 × 7 × 7 = 343 rules, "more complex and computationally expensive", whereas the P(I+D) keeps
7 × 7 = 49 by summing I into D. The rule table generalises Table 1: output term
``clamp(i + j + k − 2·(n − 1)/2, 0, n − 1)``, i.e. the term of ŝ = ê + ê̇ + kᵢ∫ê. Inputs and output use the
same partitions and scales as the 7 × 7 P(I+D) it is compared with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.actuation import (
    IntegralSteerController,
    SpeedLoop,
    SteerMotorInverse,
    check_positive,
)
from stablefuzzy.controllers.laws import FuzzyPDLaw
from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.rules import Rule
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["FuzzyPID3", "three_input_system"]


def three_input_system(law: FuzzyPDLaw) -> FuzzySystem:
    """The 3-input system built from a 2-input Table-1 law: same input partition ×3, same output, n³ rules."""
    base = law.system
    inp = base.inputs[0]
    n = inp.n_terms
    if n % 2 == 0:
        raise ParameterError(f"three_input_system: needs an odd number of terms, got {n}")
    c = (n - 1) // 2
    rules = tuple(
        Rule(antecedent=(i, j, k), consequent=(min(max(i + j + k - 2 * c, 0), n - 1),))
        for i in range(n)
        for j in range(n)
        for k in range(n)
    )
    names = ("e", "edot", "integral")
    inputs = tuple(type(inp)(name, inp.range, inp.terms) for name in names)
    return FuzzySystem(inputs, base.outputs, rules, name="fuzzy_pid3")


@dataclass(frozen=True, slots=True)
class FuzzyPID3(IntegralSteerController):
    """Three-input fuzzy PID steer controller (module docstring).

    Attributes
    ----------
    system : FuzzySystem
        Three inputs (ê, ê̇, kᵢ∫ê), one output; see :func:`three_input_system`.
    surface_scale : float
        N_s [rad/s].
    output_scale : float
        [N·m per unit output].
    lambda_ : float
        λ [1/s].
    integral_gain : float
        kᵢ [1/s].
    actuator : SteerMotorInverse
    drive : SpeedLoop
    control_period : float
        [s].
    """

    system: FuzzySystem
    surface_scale: float
    output_scale: float
    lambda_: float
    integral_gain: float
    actuator: SteerMotorInverse
    drive: SpeedLoop
    control_period: float = 0.01

    def __post_init__(self) -> None:
        if self.system.n_inputs != 3:
            raise ParameterError(f"FuzzyPID3.system must have three inputs, got {self.system.n_inputs}")
        check_positive(
            "FuzzyPID3",
            surface_scale=self.surface_scale,
            output_scale=self.output_scale,
            lambda_=self.lambda_,
            integral_gain=self.integral_gain,
            control_period=self.control_period,
        )

    @property
    def n_rules(self) -> int:
        """Size of the rule base."""
        return len(self.system.rules)

    def integral_torque(
        self, e_hat: NDArray[np.float64], edot_hat: NDArray[np.float64], i_hat: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """τ at inputs (ê, ê̇, kᵢ∫ê) [N·m]."""
        return self.output_scale * self.system.evaluate(np.stack((e_hat, edot_hat, i_hat), axis=1))[:, 0]
