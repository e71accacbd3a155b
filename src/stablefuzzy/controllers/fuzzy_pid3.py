"""Three-input fuzzy PID with a 7 × 7 × 7 rule base on (ê, ê̇, kᵢ∫ê dt), for the complexity comparison.

The paper's "Integral action" section: adding the integral of the error as a separate input turns the 7 × 7
rule base into 7 × 7 × 7 = 343 rules, "more complex and computationally expensive", whereas the P(I+D) keeps
7 × 7 = 49 by summing I into D. The rule table generalises Table 1: output term
``clamp(i + j + k − 2·(n − 1)/2, 0, n − 1)``, i.e. the term of ŝ = ê + ê̇ + kᵢ∫ê. Inputs and output use the
same partitions and scales as the 7 × 7 P(I+D) it is compared with.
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
from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.rules import Rule
from stablefuzzy.fuzzy.system import FuzzySystem
from stablefuzzy.references import Reference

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


class FuzzyPID3State(NamedTuple):
    """∫ê dt [s] per member, and the drive loop's state."""

    integral: NDArray[np.float64]
    drive: SpeedState


@dataclass(frozen=True, slots=True)
class FuzzyPID3:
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

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        return np.array([5.0, self.lambda_])

    def reset(self, batch: int) -> FuzzyPID3State:
        return FuzzyPID3State(np.zeros(batch), self.drive.reset(batch))

    def step(
        self, state: FuzzyPID3State, t: float, y: Measurement, r: Reference
    ) -> tuple[NDArray[np.float64], FuzzyPID3State]:
        e = r.position[..., STEER] - y.position[:, STEER]
        de = r.velocity[..., STEER] - y.velocity[:, STEER]
        e = np.broadcast_to(e, de.shape)
        e_hat = self.lambda_ * e / self.surface_scale
        x = np.stack((e_hat, de / self.surface_scale, self.integral_gain * state.integral), axis=1)
        tau = self.output_scale * self.system.evaluate(x)[:, 0]
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)
        limit = self.actuator.motor.command_limit
        saturated = (np.abs(out[:, STEER]) >= limit) & (np.sign(out[:, STEER]) == np.sign(e_hat))
        integral = np.where(saturated, state.integral, state.integral + e_hat * self.control_period)
        bound = 1.0 / self.integral_gain
        return out, FuzzyPID3State(np.clip(integral, -bound, bound), drive)
