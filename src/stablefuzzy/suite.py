"""The controller suite of the paper's comparison, designed from the plant and its uncertainty.

:func:`design_controllers` builds, for one design specification:

- ``pid`` (and ``pi``, ``pd``): pole-placement tuned baselines (:func:`~stablefuzzy.controllers.pid.tune_pid`);
- ``smc``: the boundary-layer SMC without computed torque, K₁ from the bounds with ψ̄ = |Ω| (the law the
  fuzzy SMC fuzzifies, section 4);
- ``smc_ct``: the full computed-torque SMC of eq. (3), K₁ from the mismatch bounds ψ̄ = |Ω − Ω̂|;
- ``fsmc``: the fuzzy SMC synthesised from ``smc`` and certified (eq. (12));
- ``fpd``: the Table-1 fuzzy PD synthesised from ``smc`` and certified (eq. (14));
- ``fpid``: the fuzzy P(I+D). Its law is the fuzzy PD's law — the same Table-1 function of (x₁, x₂) on the
  same normalised box — so the eq. (14) certificate of ``fpd`` is its certificate too; only the wiring of the
  inputs (x₁ = ê, x₂ = ê̇ + kᵢ∫ê) differs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse, check_positive
from stablefuzzy.controllers.fuzzy_pd import FuzzyPD, FuzzyPID
from stablefuzzy.controllers.fuzzy_smc import FuzzySMC
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.controllers.pid import tune_pid
from stablefuzzy.controllers.smc import OperatingEnvelope, SMCGains, SteerSMC, smc_gains
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.stability import Certificate, certify_fpd, certify_fsmc
from stablefuzzy.synthesis import SynthesisResult, synthesize_fpd, synthesize_fsmc

__all__ = ["ControllerSuite", "DesignSpec", "actuator_region", "design_controllers"]


@dataclass(frozen=True, slots=True)
class DesignSpec:
    """Design choices of the controller suite.

    Attributes
    ----------
    lambda_ : float
        λ of the sliding surface s̄ = ė + λe [1/s] (notes: 5–10).
    boundary_layer : float
        Φ of the SMC [rad/s] (notes: Φ ≳ 0.2–0.3 at Ts = 10 ms; narrower layers chatter).
    delta : float
        δ of eq. (8) [N·m].
    n_terms : int
        Terms per fuzzy variable (9: NVL … PVL).
    spacing : float
        Membership density exponent near zero (1 = uniform) [-].
    margin : float
        Stability margin requested of the fuzzy laws (eq. (12), (14)) [-].
    integral_gain : float
        kᵢ of the fuzzy P(I+D) [1/s].
    pid_bandwidth : float
        ω_c of the PID tuning [rad/s].
    speed : float
        Scenario drive speed [m/s].
    control_period : float
        [s].
    envelope : OperatingEnvelope
        Where the SMC gains bound the regressor.
    """

    lambda_: float = 5.0
    boundary_layer: float = 0.4
    delta: float = 2.0
    n_terms: int = 9
    spacing: float = 1.0
    margin: float = 0.05
    integral_gain: float = 1.0
    pid_bandwidth: float = 8.0
    speed: float = 1.0
    control_period: float = 0.01
    envelope: OperatingEnvelope = field(default_factory=OperatingEnvelope)

    def __post_init__(self) -> None:
        check_positive(
            "DesignSpec",
            lambda_=self.lambda_,
            boundary_layer=self.boundary_layer,
            delta=self.delta,
            spacing=self.spacing,
            integral_gain=self.integral_gain,
            pid_bandwidth=self.pid_bandwidth,
            speed=self.speed,
            control_period=self.control_period,
        )
        if not (isinstance(self.n_terms, int) and self.n_terms >= 3 and self.n_terms % 2 == 1):
            raise ParameterError(f"DesignSpec.n_terms = {self.n_terms!r}: must be an odd integer ≥ 3")
        if not self.margin >= 0:
            raise ParameterError(f"DesignSpec.margin = {self.margin!r}: must be ≥ 0")


@dataclass(frozen=True, slots=True)
class ControllerSuite:
    """The designed controllers with their gains, syntheses and certificates.

    Attributes
    ----------
    controllers : dict
        name → controller (``pi``, ``pd``, ``pid``, ``smc``, ``smc_ct``, ``fsmc``, ``fpd``, ``fpid``).
    gains : dict
        ``smc`` / ``smc_ct`` → :class:`SMCGains`.
    syntheses : dict
        ``fsmc`` / ``fpd`` → :class:`SynthesisResult`.
    spec : DesignSpec
        What it was designed for.
    """

    controllers: dict[str, Any]
    gains: dict[str, SMCGains]
    syntheses: dict[str, SynthesisResult]
    spec: DesignSpec

    @property
    def certificates(self) -> dict[str, Certificate]:
        """``fsmc`` (eq. 12), ``fpd`` and ``fpid`` (eq. 14; the same law), those that were designed."""
        out = {}
        if "fsmc" in self.syntheses:
            out["fsmc"] = self.syntheses["fsmc"].certificate
        if "fpd" in self.syntheses:
            out["fpd"] = self.syntheses["fpd"].certificate
            out["fpid"] = self.syntheses["fpd"].certificate
        return out


def _given(smc: SwitchingLaw, law: Any, spec: DesignSpec) -> SynthesisResult:
    """A given law with its certificate (no synthesis): eq. (12) for one input, eq. (14) for two."""
    if law.system.n_inputs == 1:
        cert = certify_fsmc(smc, law, domain=law.input_scale)
    else:
        cert = certify_fpd(smc, law)
    return SynthesisResult(law, cert, spec.margin, float("nan"), float("nan"), float("nan"), 0)


def design_controllers(
    uncertainty: ParameterUncertainty,
    spec: DesignSpec = DesignSpec(),
    *,
    effects: Effects | None = None,
    only: tuple[str, ...] | None = None,
    laws: dict[str, Any] | None = None,
) -> ControllerSuite:
    """Design the suite for the nominal plant of ``uncertainty`` (module docstring).

    Parameters
    ----------
    uncertainty : ParameterUncertainty
        Nominal plant and parameter box (the SMC gains come from it).
    spec : DesignSpec
        Design choices.
    effects : Effects, optional
        Enabled disturbances, for d̄.
    only : tuple of str, optional
        Build only these controllers (and what they depend on).
    laws : dict, optional
        Given fuzzy laws (``fsmc``: FuzzySMCLaw, ``fpd``: FuzzyPDLaw) used instead of synthesising; they are
        certified all the same.
    """
    laws = laws or {}
    plant = uncertainty.nominal
    ts = spec.control_period
    drive = SpeedLoop.from_plant(plant, spec.speed, control_period=ts, voltage_limit=plant.drive_motor.command_limit)
    act = SteerMotorInverse(plant.steer_motor)
    want = set(only) if only is not None else {"pi", "pd", "pid", "smc", "smc_ct", "fsmc", "fpd", "fpid"}
    controllers: dict[str, Any] = {}
    for kind in ("pi", "pd", "pid"):
        if kind in want:
            controllers[kind] = tune_pid(
                plant, kind.upper(), drive=drive, bandwidth=spec.pid_bandwidth, control_period=ts
            )
    gains = {
        "smc": smc_gains(
            uncertainty, spec.envelope, lambda_=spec.lambda_, computed_torque=False, delta=spec.delta, effects=effects
        ),
        "smc_ct": smc_gains(
            uncertainty, spec.envelope, lambda_=spec.lambda_, computed_torque=True, delta=spec.delta, effects=effects
        ),
    }
    law = SwitchingLaw(gains["smc"].k1, gains["smc"].k2, spec.boundary_layer)
    if "smc" in want:
        controllers["smc"] = SteerSMC(law, spec.lambda_, act, drive, None, ts)
    if "smc_ct" in want:
        law_ct = SwitchingLaw(gains["smc_ct"].k1, gains["smc_ct"].k2, spec.boundary_layer)
        controllers["smc_ct"] = SteerSMC(law_ct, spec.lambda_, act, drive, plant.vehicle, ts)
    syntheses: dict[str, SynthesisResult] = {}
    if "fsmc" in want:
        if "fsmc" in laws:
            syntheses["fsmc"] = _given(law, laws["fsmc"], spec)
        else:
            syntheses["fsmc"] = synthesize_fsmc(
                law, domain=spec.envelope.s_bar_max(spec.lambda_), n_terms=spec.n_terms, spacing=spec.spacing,
                margin=spec.margin,
            )
        controllers["fsmc"] = FuzzySMC(syntheses["fsmc"].law, spec.lambda_, act, drive, ts)
    if want & {"fpd", "fpid"}:
        if "fpd" in laws:
            syntheses["fpd"] = _given(law, laws["fpd"], spec)
        else:
            syntheses["fpd"] = synthesize_fpd(law, n_terms=spec.n_terms, spacing=spec.spacing, margin=spec.margin)
        if "fpd" in want:
            controllers["fpd"] = FuzzyPD(syntheses["fpd"].law, spec.lambda_, act, drive, ts)
        if "fpid" in want:
            controllers["fpid"] = FuzzyPID(syntheses["fpd"].law, spec.lambda_, spec.integral_gain, act, drive, ts)
    region = actuator_region(law, act, spec)
    syntheses = {
        k: dataclasses.replace(v, certificate=dataclasses.replace(v.certificate, extra={"actuator_region": region}))
        for k, v in syntheses.items()
    }
    return ControllerSuite(controllers, gains, syntheses, dataclasses.replace(spec))


def actuator_region(law: SwitchingLaw, actuator: SteerMotorInverse, spec: DesignSpec) -> dict[str, Any]:
    """Where the certificates' guarantee survives the actuator limits, in the (e, ė) plane.

    With the command saturated, the delivered torque is min(|τ_fuzzy|, τ_cap(ω)); since |τ_fuzzy| ≥ |τ_smc|,
    V̇ ≤ 0 is kept wherever |τ_smc(s̄)| ≤ τ_cap(ω), i.e. |ė + λe| ≤ s̄_lim = τ_smc⁻¹(τ_cap). τ_cap is the
    nominal actuator's quasi-static torque at the envelope's largest steer rate (current and voltage limits).
    """
    omega = spec.envelope.steer_rate_max
    cap = float(actuator.torque_capacity(omega))
    top = law.k1 + law.k2 * spec.envelope.s_bar_max(spec.lambda_)
    s_lim = float(law.inverse(cap)) if cap < top else float("inf")
    return {
        "torque_capacity_nm": cap,
        "at_steer_rate_rad_per_s": omega,
        "s_bar_limit_rad_per_s": s_lim,
        "lambda_per_s": spec.lambda_,
        "region": f"|ė + {spec.lambda_:g}·e| ≤ {s_lim:.4g} rad/s (e [rad], ė [rad/s]) for |ω| ≤ {omega:g} rad/s"
        if s_lim != float("inf") else f"the whole (e, ė) plane for |ω| ≤ {omega:g} rad/s (K₁ ≤ τ_cap)",
    }
