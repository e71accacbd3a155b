"""The one composed steer controller: law + sliding surface + integral action + feed-forward + actuator + drive.

Every steer controller of the paper is the same sampled-data law with different parts switched on
(:class:`SteerController`):

- the **sliding surface** s̄ = −s = ė + λe (eq. (5), (10)), e = γ_d − γ [rad], ė = ω_d − ω [rad/s];
- the **law** (:mod:`stablefuzzy.controllers.laws`) maps the surface to a torque [N·m]. A law of one input
  (the SMC's :class:`~stablefuzzy.controllers.laws.SwitchingLaw`, eq. (9), or the fuzzy SMC, eq. (10)-(11)) is
  fed s̄; a law of two normalised inputs (Table 1, eq. (13)) is fed (ê̇, ê) = (ė, λe)/N_s — the fuzzy PD;
- optional **integral action** (kᵢ > 0, section "Integral action"): the normalised surface is redefined as
  ŝ = ê + (ê̇ + kᵢ∫ê dt) and a two-input law is fed (ê, ê̇ + kᵢ∫ê) — the fuzzy P(I+D); a three-input law is
  fed (ê, ê̇, kᵢ∫ê) — the 3-input fuzzy PID. Our reading of the P(I+D)'s wiring: input 1 = ê (the P part),
  input 2 = ê̇ + kᵢ∫ê (the I+D part): the name pairs I with D; the sum, so the switching surface and Table 1,
  is the same under either grouping; the P input stays the fuzzy PD's ê. Anti-windup: the integral is frozen
  while the steer command is saturated in the direction ê would push it (conditional integration) and clamped
  to |kᵢ∫ê| ≤ 1, the input's range;
- optional **computed-torque feed-forward** M̂u + Q̂ (steer row of eq. (3)) from a nominal vehicle model;
- the **actuator inverse** (:class:`~stablefuzzy.controllers.actuation.SteerMotorInverse`): torque → voltage
  on the nominal servo, clipped to the command limit;
- the **drive loop** (:class:`~stablefuzzy.controllers.actuation.SpeedLoop`) holding the scenario speed.

The same object is simulated (:func:`stablefuzzy.simulate`), certified (:func:`stablefuzzy.certify` reads its
``law``) and exported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._arrays import clip, fitted
from stablefuzzy._checks import check_nonnegative, check_positive
from stablefuzzy.controllers.actuation import (
    SpeedLoop,
    SpeedState,
    SteerMotorInverse,
    check_one_period,
    steer_and_drive,
    steer_errors,
)
from stablefuzzy.controllers.base import DEFAULT_SLIDING_LAMBDA, FRICTION_ESTIMATE_BAND, Measurement
from stablefuzzy.controllers.laws import SteerLaw
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import DRIVE, STEER, standstill_weight
from stablefuzzy.plant.params import PlantParams, VehicleParams
from stablefuzzy.references import Reference

__all__ = ["FRICTION_ESTIMATE_BAND", "SteerController", "SteerState", "computed_torque"]


class SteerState(NamedTuple):
    """∫ê dt [s] per member (normalised steer error; zeros without integral action) and the drive loop's state."""

    integral: NDArray[np.float64]
    drive: SpeedState


def computed_torque(model: VehicleParams, y: Measurement, r: Reference, lambdas: NDArray[np.float64]) -> NDArray:
    """Steer row of M̂u + Q̂ (eq. (3)) [N·m]: N̂ u_d + M̂ω u_s + Ĉs1 ω² + Ĉs2 v ω + τ̂sf(v) sat(ω/0.05).

    u = θ̈_d + Λ(θ̇_d − θ̇) with Λ = diag(``lambdas``) [1/s]. The friction estimate uses a saturation of width
    :data:`FRICTION_ESTIMATE_BAND` instead of sgn(ω) so that the estimate does not chatter at rest.
    """
    v = y.velocity[:, DRIVE]
    w = y.velocity[:, STEER]
    u = r.acceleration + lambdas * (r.velocity - y.velocity)
    b = standstill_weight(v, model.friction_blend_speed)
    tsf = model.steer_friction_rolling * (1 - b) + model.steer_friction_standstill * b
    return (
        model.coupling_inertia * u[..., DRIVE]
        + model.steer_inertia * u[..., STEER]
        + model.cs1 * w * w
        + model.cs2 * v * w
        + tsf * clip(w / FRICTION_ESTIMATE_BAND, -1.0, 1.0)
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class SteerController:
    """The composed sampled-data steer controller (module docstring) with a drive speed loop.

    Attributes
    ----------
    law : SteerLaw
        Inputs → torque [N·m]; its ``wiring`` (:mod:`.wiring`) says which inputs it is fed.
    lambda_ : float
        λ of s̄ = ė + λe [1/s].
    actuator : SteerMotorInverse
        Torque → voltage on the nominal servo.
    drive : SpeedLoop
        Drive speed loop.
    control_period : float
        Ts [s].
    integral_gain : float
        kᵢ [1/s] of the integral action; 0 (default) switches it off. Needs a law of normalised inputs.
    feedforward : VehicleParams or None
        Nominal vehicle of the computed-torque part of eq. (3); None drops it.
    """

    law: SteerLaw
    lambda_: float
    actuator: SteerMotorInverse
    drive: SpeedLoop
    control_period: float = 0.01
    integral_gain: float = 0.0
    feedforward: VehicleParams | None = None

    def __post_init__(self) -> None:
        check_positive("SteerController", lambda_=self.lambda_, control_period=self.control_period)
        check_one_period("SteerController", self.control_period, self.drive)
        check_nonnegative("SteerController", integral_gain=self.integral_gain)
        wiring = self.law.wiring
        if wiring.integral != (self.integral_gain > 0):
            raise ParameterError(
                f"SteerController: integral_gain = {self.integral_gain!r} with a law wired as {wiring.name!r}: a "
                "wiring with the integral (ê, ê̇ + kᵢ∫ê or ê, ê̇, kᵢ∫ê; FuzzyPDLaw.rewired(PI_D)) needs "
                "integral_gain > 0, any other needs 0")

    @classmethod
    def for_plant(
        cls,
        plant: PlantParams,
        *,
        law: SteerLaw,
        lambda_: float,
        speed: float,
        control_period: float = 0.01,
        integral_gain: float = 0.0,
        computed_torque: bool = False,
    ) -> SteerController:
        """The controller for a (nominal) plant: its servo's inverse, a drive loop at ``speed`` [m/s], and
        with ``computed_torque`` its vehicle as the feed-forward model."""
        drive = SpeedLoop.from_plant(
            plant, speed, control_period=control_period, voltage_limit=plant.drive_motor.command_limit
        )
        return cls(
            law=law,
            lambda_=lambda_,
            actuator=SteerMotorInverse(plant.steer_motor),
            drive=drive,
            control_period=control_period,
            integral_gain=integral_gain,
            feedforward=plant.vehicle if computed_torque else None,
        )

    @property
    def sliding_lambda(self) -> NDArray[np.float64]:
        """(drive, steer) λ [1/s] of the reported sliding variables (eq. (5))."""
        return np.array([DEFAULT_SLIDING_LAMBDA, self.lambda_])

    def reset(self, batch: int) -> SteerState:
        return SteerState(np.zeros(batch), self.drive.reset(batch))

    def law_inputs(
        self, e: NDArray[np.float64], de: NDArray[np.float64], integral: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The law's inputs by its wiring (:mod:`.wiring`): (batch,) s̄ [rad/s] for a one-input law, else
        (batch, n_inputs) normalised."""
        return self.law.wiring.values(e, de, integral, lambda_=self.lambda_, scale=self.law.input_scale,
                                      integral_gain=self.integral_gain)

    def steer_torque(
        self, y: Measurement, r: Reference, integral: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Commanded steer torque (batch,) [N·m]: the law at the surface, plus the feed-forward if any.

        ``integral`` is the state's ∫ê dt (default 0).
        """
        e, de = steer_errors(y, r)
        tau = self.law.torque(self.law_inputs(e, de, np.zeros_like(e) if integral is None else integral))
        if self.feedforward is not None:
            tau = tau + computed_torque(self.feedforward, y, r, self.sliding_lambda)
        return tau

    def step(self, state: SteerState, t: float, y: Measurement, r: Reference) -> tuple[NDArray[np.float64], SteerState]:
        """Command voltages (batch, 2) [V] and the next state."""
        tau = self.steer_torque(y, r, state.integral)
        out, drive = steer_and_drive(tau, self.actuator, self.drive, state.drive, y.velocity, r)
        if self.integral_gain == 0:
            return out, SteerState(state.integral, drive)
        e = fitted(r.position[..., STEER] - y.position[:, STEER], out.shape[:1])
        e_hat = self.lambda_ * e / self.law.input_scale
        limit = self.actuator.motor.command_limit
        saturated = (np.abs(out[:, STEER]) >= limit) & (np.sign(out[:, STEER]) == np.sign(e_hat))
        integral = np.where(saturated, state.integral, state.integral + e_hat * self.control_period)
        bound = 1.0 / self.integral_gain
        return out, SteerState(clip(integral, -bound, bound), drive)
