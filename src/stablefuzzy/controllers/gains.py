"""The SMC's gains, eq. (8)-(9), computed from the uncertainty bounds over a declared operating envelope.

The SMC controller itself is a :class:`~stablefuzzy.controllers.steer.SteerController` whose law is a
:class:`~stablefuzzy.controllers.laws.SwitchingLaw` (built by ``SwitchingLaw.from_bounds``), with the
computed-torque part of eq. (3) as an optional feed-forward. With ``computed_torque=False`` the bracket
M̂u + Q̂ is dropped and K₁, K₂ are made "large enough to eliminate the need for the computed torque
component" (section 4): this is the SMC the fuzzy SMC fuzzifies.

Gains (:func:`smc_gains`), eq. (8): with M(θ̈ − u) = τ_smc − (W(θ, θ̇, u) ψ + d) (eq. (4)), ψ = Ω − Ω̂,

    K₁ = max over ρ ∈ {ρ_min, ρ_max} of (Σⱼ W̄ⱼ ψ̄ⱼ + d̄ + δ + |ρ − 1| T̄_ct + S̄_ct) / ρ + max (ē_emf / ρ),
    K₂ = bound|Ṁω| / (2 ρ_min),      bound|Ṁω| = max Mω · max|h'(γ)| · ω_max,

- W̄ⱼ bounds |W_steer,j| over the declared :class:`OperatingEnvelope` (W's steer row is v̇, h(γ) u_s + ½ h'(γ) ω²,
  ω², vω and the two friction columns sgn(ω)(1 − b(v)), sgn(ω) b(v), b the standstill weight; each entry is a
  product or sum of products of envelope variables, so its bound follows from theirs; h, h' are the steering
  linkage's inertia shape, bounded soundly over |γ| ≤ ``steer_angle_max`` by
  :func:`~stablefuzzy.plant.steer_shape.shape_bounds`). The Mω column is split in the terms into
  ``inertia Mω·u`` (h u_s) and its Christoffel part ``linkage ½Mω h'ω²``;
- K₂: with V = ½ Mω(γ) s̄² (eq. (6)) V̇ = s̄ Mω ṡ̄ + ½ Ṁω s̄², and K₂|s̄| s̄ in τ (eq. (9)), delivered as ρ K₂|s̄| s̄,
  dominates the second term; Ṁω = Mω h'(γ) ω is the only entry of Ṁ that is not 0 (the drive–steer coupling N
  is constant; :func:`inertia_rate_bound`). The paper's K₂ = Σ bound|Ṁ|/2 is this with an exact motor (ρ = 1);
  :func:`~stablefuzzy.stability.reaching.certify_reaching` proves the resulting reaching condition for a law;
- ψ̄ⱼ = max over the uncertainty box of |Ω_j − Ω̂_j| with computed torque, of |Ω_j| without (Ω̂ = 0);
- the steer friction, which the regressor's sgn(ω) does not describe inside the stick band, is bounded over
  *every* ω, the band included (:func:`_friction_bound`): hi(v) without computed torque, hi(v) + τ̂sf(v) with
  it (its estimate τ̂sf·sat(ω/0.05) is ≈ 0 near rest while the plant's friction is at full level, and of either
  sign against the push in the band);
- d̄: the disturbance bound of the enabled effects; δ > 0 the reaching margin;
- ρ_min: the smallest ratio of actual to nominal motor torque per ampere-volt, η Kt / R over the box against
  the nominal (the inverse motor scales the delivered torque by ρ); ē_emf the back-EMF compensation error
  |(η n Kt / R) n (K̂b − Kb)| ω_max, with Kb moving with Kt (one constant in SI units:
  :data:`~stablefuzzy.plant.uncertainty.TIED_PARAMETERS`); ē_emf/ρ = (η̂ n K̂t / R̂) n |K̂b − Kb| ω_max does not
  depend on η or R (:func:`_motor_mismatch`);
- T̄_ct: with computed torque, the bound of the bracket |M̂u + Q̂| (steer row) over the envelope. The inverse
  motor scales the *whole* command by ρ, so the delivered-minus-needed torque is
  ρ τ_smc + (ρ − 1)(M̂u + Q̂) − (W ψ + d) + emf: the sliding condition ρ K₁ ≥ Σ + |ρ − 1| T̄_ct must hold at
  both ends of ρ's range (it is linear in ρ between them); 0 without computed torque;
- with integral action (the P(I+D)'s surface s̄_I = ė + λe + kᵢλ∫e) ṡ_I has the extra kᵢλe, so the
  inertia term's u_s = γ̈_d + λ ė + kᵢ λ e is bounded by γ̈_d + λ|ė| + kᵢ λ |e| (the integral clamp and the
  conditional integration only ever stop the integral, which removes the term);
- S̄_ct: with computed torque, the bracket's M̂ω u_s misses the shape: the mismatch of the Mω column is
  (Mω − M̂ω)(h u_s + ½ h' ω²) + M̂ω ((h − 1) u_s + ½ h' ω²), whose second part is S̄_ct (0 without computed torque,
  where the whole column is in W̄ψ̄).

Not in the bound (assumptions): the servo's electrical lag (the inverse is quasi-static; the sampled-data
certificate, :mod:`stablefuzzy.stability.sampled`, models it exactly) and the rate governor (inactive while
|ω| ≤ ω_max, the envelope's steer_rate_max).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stablefuzzy._checks import check_finite, check_nonnegative, check_positive
from stablefuzzy.controllers.base import FRICTION_ESTIMATE_BAND
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import OMEGA_DEPENDENCIES, OMEGA_NAMES, STEER, parameter_vector, standstill_weight
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.params import VehicleParams
from stablefuzzy.plant.steer_shape import shape_bounds
from stablefuzzy.plant.uncertainty import ParameterUncertainty

__all__ = ["OperatingEnvelope", "SMCGains", "inertia_rate_bound", "smc_gains", "standstill_weight"]


@dataclass(frozen=True, slots=True)
class OperatingEnvelope:
    """The region of operation over which the SMC gains bound the regressor (eq. (8)).

    Attributes
    ----------
    speed_min, speed_max : float
        Drive speed range [m/s] (the standstill steer friction applies below the blend speed).
    drive_accel_max : float
        |v̇| bound [m/s²].
    steer_rate_max : float
        |ω| bound [rad/s] (the steer rate limit).
    steer_rate_error_max : float
        |ω_d − ω| bound [rad/s]. 0.4 by default (issue 21): with Kb tied to Kt, 0.5 made the P(I+D)'s K₁ with the
        design margin exceed the actuator's torque capacity (≈ 104 N·m); the trapezoid's runs stay far inside.
    steer_accel_ref_max : float
        |γ̈_d| bound [rad/s²] (0 a.e. for a sharp trapezoid).
    steer_angle_error_max : float
        |γ_d − γ| bound [rad]; with the rate error it bounds |s̄| ≤ rate error + λ·angle error.
    steer_rate_ref_max : float
        |ω_d| bound [rad/s] of the reference (the default trapezoid ramps at 0.175 rad/s). The sampled-data
        certificate assumes min(this, steer_rate_max − steer_rate_error_max): the viscous term Cs2·v·ω_d and
        the back-EMF the inverse misses of ω_d scale with it.
    steer_angle_max : float
        |γ| bound [rad] (0.5 by default: the steer stops): where the linkage's inertia shape h(γ) is bounded (K₂,
        the Mω range of the certificates).
    """

    speed_min: float = 0.5
    speed_max: float = 1.5
    drive_accel_max: float = 1.0
    steer_rate_max: float = 1.0
    steer_rate_error_max: float = 0.4
    steer_accel_ref_max: float = 0.5
    steer_angle_error_max: float = 0.1
    steer_rate_ref_max: float = 0.3
    steer_angle_max: float = 0.5

    def __post_init__(self) -> None:
        check_finite("OperatingEnvelope", speed_min=self.speed_min)
        check_positive(
            "OperatingEnvelope",
            speed_max=self.speed_max,
            drive_accel_max=self.drive_accel_max,
            steer_rate_max=self.steer_rate_max,
            steer_rate_error_max=self.steer_rate_error_max,
            steer_angle_error_max=self.steer_angle_error_max,
            steer_rate_ref_max=self.steer_rate_ref_max,
            steer_angle_max=self.steer_angle_max,
        )
        check_finite("OperatingEnvelope", steer_accel_ref_max=self.steer_accel_ref_max)
        if not 0 <= self.speed_min <= self.speed_max:
            raise ParameterError(f"OperatingEnvelope: need 0 ≤ speed_min ≤ speed_max, got {self}")

    @property
    def reference_rate_max(self) -> float:
        """|ω_d| bound the sampled-data certificate assumes [rad/s]: leaves |ė| room below ω_max."""
        return min(self.steer_rate_ref_max, self.steer_rate_max - self.steer_rate_error_max)

    def s_bar_max(self, lambda_: float) -> float:
        """Largest |s̄| = |ė + λe| in the envelope [rad/s]."""
        return self.steer_rate_error_max + lambda_ * self.steer_angle_error_max


@dataclass(frozen=True, slots=True)
class SMCGains:
    """K₁, K₂ of eq. (8)-(9) and how they were obtained.

    Attributes
    ----------
    k1 : float
        [N·m].
    k2 : float
        [N·m·s/rad].
    terms : dict
        The contributions to K₁ before the division by ρ [N·m], by name; ``back-EMF mismatch / ρ`` [N·m], added
        after it; ``rho_min``, ``rho_max`` [-].
    """

    k1: float
    k2: float
    terms: dict[str, float] = field(default_factory=dict)


def smc_gains(
    uncertainty: ParameterUncertainty,
    envelope: OperatingEnvelope,
    *,
    lambda_: float,
    computed_torque: bool,
    delta: float = 2.0,
    effects: Effects | None = None,
    integral_gain: float = 0.0,
) -> SMCGains:
    """K₁ and K₂ of the steer channel from the uncertainty bounds (module docstring, eq. (8)).

    Parameters
    ----------
    uncertainty : ParameterUncertainty
        Nominal plant and parameter box.
    envelope : OperatingEnvelope
        Where the bounds must hold.
    lambda_ : float
        λ of the sliding surface [1/s].
    computed_torque : bool
        True: ψ̄ is the mismatch |Ω − Ω̂|; False: |Ω| (no computed-torque part).
    delta : float
        δ > 0 [N·m].
    effects : Effects, optional
        For the disturbance bound d̄ (none by default).
    integral_gain : float
        kᵢ [1/s] of an integral surface s̄_I = ė + λe + kᵢλ∫e (0: the PD surface of eq. (5)).
    """
    check_positive("smc_gains", lambda_=lambda_, delta=delta)
    check_nonnegative("smc_gains", integral_gain=integral_gain)
    env = envelope
    nominal = uncertainty.nominal
    if computed_torque:
        psi = uncertainty.psi_bar()
    else:
        psi = np.zeros(len(OMEGA_NAMES))
        est = np.abs(uncertainty.parameter_estimate())
        for j, deps in enumerate(OMEGA_DEPENDENCIES):
            names = tuple(d for d in deps if d in uncertainty.bounds)
            psi[j] = float(np.max(np.abs(parameter_vector(uncertainty.vertices(names))[:, j]))) if names else est[j]
    col = {name: j for j, name in enumerate(OMEGA_NAMES)}
    u_s = (env.steer_accel_ref_max + lambda_ * env.steer_rate_error_max
           + integral_gain * lambda_ * env.steer_angle_error_max)
    friction = _friction_bound(uncertainty, env, computed_torque=computed_torque)
    shape = shape_bounds(nominal.vehicle, env.steer_angle_max)
    christoffel = 0.5 * shape.slope * env.steer_rate_max**2  # bound of ½ |h'| ω²
    terms = {
        "coupling N·v̇": env.drive_accel_max * psi[col["N"]],
        "inertia Mω·u": shape.high * u_s * psi[col["Mw"]],
        "linkage ½Mω h'ω²": christoffel * psi[col["Mw"]],
        "Cs1·ω²": env.steer_rate_max**2 * psi[col["Cs1"]],
        "Cs2·vω": env.speed_max * env.steer_rate_max * psi[col["Cs2"]],
        "steer friction": friction,
    }
    dbar = 0.0 if effects is None else float(uncertainty.disturbance_bound(effects)[STEER])
    terms["disturbance d̄"] = dbar
    terms["margin δ"] = float(delta)
    rho_min, rho_max, emf = _motor_mismatch(uncertainty, env)
    if computed_torque:
        spread = max(shape.high - 1.0, 1.0 - shape.low)
        terms["linkage shape vs M̂ω (S̄_ct)"] = nominal.vehicle.steer_inertia * (spread * u_s + christoffel)
    total = sum(terms.values())
    ct = _bracket_bound(nominal.vehicle, env, u_s) if computed_torque else 0.0
    k1 = max((total + abs(rho - 1.0) * ct) / rho for rho in (rho_min, rho_max)) + emf
    terms["back-EMF mismatch / ρ"] = emf
    terms["computed-torque bracket T̄_ct"] = ct
    terms["rho_min"] = rho_min
    terms["rho_max"] = rho_max
    k2 = 0.5 * inertia_rate_bound(uncertainty, env) / rho_min  # module docstring
    return SMCGains(k1=k1, k2=k2, terms=terms)


def inertia_rate_bound(uncertainty: ParameterUncertainty, envelope: OperatingEnvelope) -> float:
    """A sound bound of |Ṁω| = Mω |h'(γ)| |ω| over the box and the envelope [kg·m²/s] (K₂ of eq. (8)).

    max Mω over the box × the linkage shape's proven slope bound over |γ| ≤ ``steer_angle_max``
    (:func:`~stablefuzzy.plant.steer_shape.shape_bounds`) × ω_max.
    """
    slope = shape_bounds(uncertainty.nominal.vehicle, envelope.steer_angle_max).slope
    return float(uncertainty.interval("vehicle.steer_inertia")[1]) * slope * envelope.steer_rate_max


def _motor_mismatch(uncertainty: ParameterUncertainty, env: OperatingEnvelope) -> tuple[float, float, float]:
    """ρ_min, ρ_max and the back-EMF mismatch over ρ, ē_emf/ρ [N·m], over the box (module docstring).

    The delivered torque is ρ τ + q n (K̂b − Kb) ω with q = η n Kt / R and ρ = q / q̂, so the reaching condition
    ρ K₁ ≥ Σ + |ρ − 1| T̄_ct + q n |K̂b − Kb| ω_max is K₁ ≥ (Σ + |ρ − 1| T̄_ct)/ρ + q̂ n |K̂b − Kb| ω_max: the
    back-EMF term over ρ does not depend on q. The first part is largest at an end of ρ's range (it is convex in
    1/ρ), the second at an end of Kt's (Kb = K̂b Kt/K̂t, :data:`~stablefuzzy.plant.uncertainty.TIED_PARAMETERS`),
    so their sum of maxima bounds the maximum over the box — and is attained when both ends are the weak motor's.
    """
    m = uncertainty.nominal.steer_motor
    names = tuple(f"steer_motor.{f}" for f in ("resistance", "torque_constant", "efficiency")
                  if f"steer_motor.{f}" in uncertainty.bounds)
    if not names:
        return 1.0, 1.0, 0.0
    verts = uncertainty.vertices(names)  # Kb moves with Kt
    q = verts.column("steer_motor.efficiency") * verts.column("steer_motor.torque_constant") / verts.column(
        "steer_motor.resistance")
    rho = q / (m.efficiency * m.torque_constant / m.resistance)
    q_hat = m.efficiency * m.gear_ratio * m.torque_constant / m.resistance
    kb = verts.column("steer_motor.back_emf_constant")
    emf = q_hat * m.gear_ratio * np.abs(m.back_emf_constant - kb) * env.steer_rate_max
    return float(rho.min()), float(rho.max()), float(emf.max())


def _friction_bound(uncertainty: ParameterUncertainty, env: OperatingEnvelope, *, computed_torque: bool) -> float:
    """Bound of the steer friction the law must overcome, over every ω and the speed range [N·m].

    The plant's friction f (:mod:`stablefuzzy.plant.agv`) is τsf(v)·sgn ω while slipping (|ω| ≥ ω_w) and, in the
    stick band |ω| < ω_w, the torque that brings the steer to rest limited to ±τsf(v): when the law pushes, it
    opposes the push at up to the full level, whatever the sign of ω. With τsf ∈ [lo(v), hi(v)] over the box:

    - without computed torque |f| ≤ hi(v);
    - with it, the estimate ĉ = τ̂sf(v)·sat(ω/β) is subtracted. In the band |f − ĉ| ≤ hi + τ̂sf·sat(ω_w/β) (the
      friction at full level against the push, the estimate of the other sign — a push reversing ω); slipping,
      |τsf − τ̂sf·sat(ω/β)| ≤ max(hi − τ̂sf·sat(ω_w/β), τ̂sf − lo), never more than the band's value (τ̂sf ≤ hi).
      So the estimate cannot lower the worst case below hi: near rest it is ≈ 0 while the plant's friction is
      at full level (issue 21; the ω = ±1 corners alone give only |τsf − τ̂sf|).

    hi, lo and τ̂sf are blends (1 − b) τsf_roll + b τsf_stand, linear in b = b(v) ∈ [b(v_max), b(v_min)]: the
    bound is taken at both ends.
    """
    vehicle = uncertainty.nominal.vehicle
    blend = vehicle.friction_blend_speed
    ends = (float(standstill_weight(env.speed_max, blend)), float(standstill_weight(env.speed_min, blend)))
    roll, stand = uncertainty.interval("vehicle.steer_friction_rolling"), uncertainty.interval(
        "vehicle.steer_friction_standstill")
    reach = min(1.0, vehicle.steer_stick_rate / FRICTION_ESTIMATE_BAND) if computed_torque else 0.0
    estimate = (vehicle.steer_friction_rolling, vehicle.steer_friction_standstill)
    return max(roll[1] * (1 - b) + stand[1] * b + reach * (estimate[0] * (1 - b) + estimate[1] * b) for b in ends)


def _bracket_bound(model: VehicleParams, env: OperatingEnvelope, u_s: float) -> float:
    """T̄_ct ≥ |M̂u + Q̂| (steer row, :func:`~stablefuzzy.controllers.steer.computed_torque`) over the envelope [N·m].

    |N̂ u_d| ≤ |N̂| v̇_max, |M̂ω u_s| ≤ M̂ω u_s, |Ĉs1 ω²| ≤ |Ĉs1| ω_max², |Ĉs2 v ω| ≤ |Ĉs2| v_max ω_max and the
    friction estimate τ̂sf(v)·sat(ω/0.05) ≤ max over the speed range of τ̂sf(v) (b is monotone in |v|).
    """
    blend = model.friction_blend_speed
    tsf = max(model.steer_friction_rolling * (1 - b) + model.steer_friction_standstill * b
              for b in (float(standstill_weight(env.speed_min, blend)), float(standstill_weight(env.speed_max, blend))))
    return (abs(model.coupling_inertia) * env.drive_accel_max + model.steer_inertia * u_s
            + abs(model.cs1) * env.steer_rate_max**2 + abs(model.cs2) * env.speed_max * env.steer_rate_max + tsf)
