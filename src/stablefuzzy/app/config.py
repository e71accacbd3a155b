"""The experiment configuration: one TOML file for plant, effects, uncertainty, scenario and controllers.

Validated with pydantic (``extra="forbid"`` everywhere: an unknown key is an error); every failure becomes a
:class:`~stablefuzzy.errors.ConfigError` whose one-line message names the file, the dotted key and the value.
:data:`DEFAULT_CONFIG_TOML` is the complete default configuration, commented (``stablefuzzy init-config``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from stablefuzzy.app._defaults import BOUNDARY_LAYER_WIDTHS, MF_SPACINGS
from stablefuzzy.controllers.gains import OperatingEnvelope
from stablefuzzy.errors import ConfigError, StableFuzzyError
from stablefuzzy.plant.effects import (
    Backlash,
    Disturbance,
    Effects,
    MeasurementNoise,
    Quantisation,
    RateLimit,
    RoadGrade,
    SteerStops,
)
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantParams
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Trapezoid
from stablefuzzy.suite import DesignSpec

__all__ = ["BOUNDARY_LAYER_WIDTHS", "DEFAULT_CONFIG_TOML", "MAX_PLANT_STEPS", "MAX_RECORD_BYTES", "MF_SPACINGS",
           "Config", "load_config"]

# BOUNDARY_LAYER_WIDTHS and MF_SPACINGS: stablefuzzy.app._defaults (imported above), the sweeps' points.
#: Largest number of plant (RK4) steps of one simulated run: t_final / plant_dt (memory and time stay bounded).
MAX_PLANT_STEPS = 10_000_000
#: Largest memory the run's recorded trajectories may take [bytes]: every plant of the claims' populations is
#: simulated in one batch with ``record="full"`` (4 GiB: a sixth of this 23 GB machine, 5× the default run).
MAX_RECORD_BYTES = 4 * 2**30
#: Floats that ``record="full"`` keeps per member and control sample, rounded up: 8 states, 4 measurements, 6
#: reference, 2 each of error, voltage, current, torque and s, 1 Lyapunov value (29).
_FULL_FLOATS = 32

# Strict: TOML's ``true`` is not the number 1 and ``"yes"`` is not a boolean (an int is still a float).
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, strict=True)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False, strict=True)]
Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
Flag = Annotated[bool, Field(strict=True)]
Seed = Annotated[int, Field(ge=0, strict=True)]


def _default(cls: type, name: str) -> Any:
    """The default of field ``name`` of the core dataclass ``cls``: the one source of every default."""
    return {f.name: f for f in dataclasses.fields(cls)}[name].default


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def _check_names(values: dict[str, float], what: str) -> dict[str, float]:
    for name, x in values.items():
        if name not in PARAMETER_NAMES:
            raise ValueError(f"unknown parameter {name!r} in {what}")
        if not math.isfinite(x):
            raise ValueError(f"{what}[{name!r}] = {x!r} is not finite")
    return values


class PlantSection(_Model):
    """``[plant]``: the parameter file ("" = packaged estimates) and per-parameter overrides."""

    parameters: str = ""
    overrides: dict[str, Finite] = Field(default_factory=dict)

    @field_validator("overrides")
    @classmethod
    def _names(cls, v: dict[str, float]) -> dict[str, float]:
        return _check_names(v, "plant.overrides")


class PerturbedSection(_Model):
    """``[perturbed]``: the perturbed plant of the comparison (factors multiply, values replace)."""

    factors: dict[str, Positive] = Field(
        default_factory=lambda: {"vehicle.steer_inertia": 1.5, "vehicle.mass": 1.3, "vehicle.drive_mass": 1.3}
    )
    values: dict[str, Finite] = Field(default_factory=lambda: {"vehicle.steer_friction_rolling": 40.0})

    @field_validator("factors", "values")
    @classmethod
    def _names(cls, v: dict[str, float]) -> dict[str, float]:
        return _check_names(v, "perturbed")


class EffectsSection(_Model):
    """``[effects]``: each effect on or off (parameters at their documented defaults)."""

    rate_limit: Flag = True
    backlash: Flag = False
    steer_stops: Flag = False
    quantisation: Flag = False
    noise: Flag = False
    delay: Flag = False
    road_grade: Flag = False
    steer_disturbance: NonNegative = 0.0
    seed: Seed = 0

    def build(self) -> Effects:
        """The :class:`Effects` object."""
        dist = Disturbance(constant=(0.0, self.steer_disturbance)) if self.steer_disturbance else None
        return Effects(
            rate_limit=RateLimit() if self.rate_limit else None,
            backlash=Backlash() if self.backlash else None,
            stops=SteerStops() if self.steer_stops else None,
            quantisation=Quantisation() if self.quantisation else None,
            noise=MeasurementNoise() if self.noise else None,
            delay=self.delay,
            road_grade=RoadGrade() if self.road_grade else None,
            disturbance=dist,
        )


class ProfileSection(_Model):
    """``[scenario.profile]``: the trapezoidal steer-angle profile.

    Defaults are :class:`~stablefuzzy.references.Trapezoid`'s. The experiment measures the hold error on both
    plateaus, so it needs ``hold`` and ``final_hold`` > 0 (a Trapezoid by itself accepts 0).
    """

    start: NonNegative = _default(Trapezoid, "start")
    ramp_time: Positive = _default(Trapezoid, "ramp_time")
    amplitude: Finite = _default(Trapezoid, "amplitude")
    hold: Positive = _default(Trapezoid, "hold")
    return_time: Positive = _default(Trapezoid, "return_time")
    final_hold: Positive = _default(Trapezoid, "final_hold")

    @field_validator("amplitude")
    @classmethod
    def _steerable(cls, v: float) -> float:
        """0 < |amplitude| ≤ the vehicle's largest steer angle (its stops, :class:`SteerStops`)."""
        stop = _default(SteerStops, "angle")
        if v == 0:
            raise ValueError("the steer manoeuvre needs a non-zero amplitude (the errors are measured against it)")
        if abs(v) > stop:
            raise ValueError(f"|amplitude| must be at most {stop:g} rad, the vehicle's largest steer angle (its "
                             "stops)")
        return v


class ScenarioSection(_Model):
    """``[scenario]``: speed, duration, sampling."""

    speed: Positive = _default(DesignSpec, "speed")
    t_final: Positive = 12.0
    control_period: Positive = _default(DesignSpec, "control_period")
    plant_dt: Positive = 0.001
    profile: ProfileSection = Field(default_factory=ProfileSection)

    def reference(self) -> ReferenceTrajectory:
        """The drive (constant speed) and steer (trapezoid) reference."""
        return ReferenceTrajectory(drive=ConstantVelocity(self.speed), steer=Trapezoid(**self.profile.model_dump()))

    @model_validator(mode="after")
    def _sampling(self) -> ScenarioSection:
        """t_final a multiple of control_period, plant_dt dividing it, and a bounded number of steps."""
        n_sub = round(self.control_period / self.plant_dt)
        if n_sub < 1 or abs(n_sub * self.plant_dt - self.control_period) > 1e-9 * self.control_period:
            raise ValueError(f"scenario.plant_dt = {self.plant_dt:g} s must divide scenario.control_period = "
                             f"{self.control_period:g} s")
        n = round(self.t_final / self.control_period)
        if n < 1 or abs(n * self.control_period - self.t_final) > 1e-9 * self.t_final:
            raise ValueError(f"scenario.t_final = {self.t_final:g} s must be a multiple of scenario.control_period "
                             f"= {self.control_period:g} s")
        if n * n_sub > MAX_PLANT_STEPS:
            raise ValueError(f"scenario.t_final / scenario.plant_dt = {n * n_sub} plant steps exceeds "
                             f"{MAX_PLANT_STEPS}: shorten t_final or lengthen plant_dt")
        return self

    @property
    def holds(self) -> list[tuple[float, float]]:
        """The two hold phases of the trapezoid (plateau, final) [s]."""
        p = self.profile
        t1 = p.start + p.ramp_time
        t2 = t1 + p.hold
        t3 = t2 + p.return_time
        return [(t1, t2), (t3, min(t3 + p.final_hold, self.t_final))]

    @property
    def ramps_end(self) -> list[float]:
        """End times of the two ramps [s]."""
        return [h[0] for h in self.holds]


class EnvelopeSection(_Model):
    """``[design.envelope]``: the operating envelope of the SMC gain computation (eq. (8))."""

    speed_min: NonNegative = _default(OperatingEnvelope, "speed_min")
    speed_max: Positive = _default(OperatingEnvelope, "speed_max")
    drive_accel_max: Positive = _default(OperatingEnvelope, "drive_accel_max")
    steer_rate_max: Positive = _default(OperatingEnvelope, "steer_rate_max")
    steer_rate_error_max: Positive = _default(OperatingEnvelope, "steer_rate_error_max")
    steer_accel_ref_max: NonNegative = _default(OperatingEnvelope, "steer_accel_ref_max")
    steer_angle_error_max: Positive = _default(OperatingEnvelope, "steer_angle_error_max")
    steer_rate_ref_max: Positive = _default(OperatingEnvelope, "steer_rate_ref_max")
    steer_angle_max: Positive = _default(OperatingEnvelope, "steer_angle_max")


class DesignSection(_Model):
    """``[design]``: the controller design (see :class:`~stablefuzzy.suite.DesignSpec`)."""

    lambda_: Positive = Field(_default(DesignSpec, "lambda_"), alias="lambda")
    boundary_layer: Positive = _default(DesignSpec, "boundary_layer")
    delta: Positive = _default(DesignSpec, "delta")
    n_terms: Annotated[int, Field(ge=3, le=15, strict=True)] = _default(DesignSpec, "n_terms")
    spacing: Positive = _default(DesignSpec, "spacing")
    margin: NonNegative = _default(DesignSpec, "margin")
    first_target: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False, strict=True)] = _default(
        DesignSpec, "first_target")
    integral_gain: Positive = _default(DesignSpec, "integral_gain")
    pid_bandwidth: Positive = _default(DesignSpec, "pid_bandwidth")
    envelope: EnvelopeSection = Field(default_factory=EnvelopeSection)
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @field_validator("n_terms")
    @classmethod
    def _odd(cls, v: int) -> int:
        if v % 2 == 0:
            raise ValueError(f"n_terms must be odd, got {v}")
        return v


class FuzzyLawSection(_Model):
    """``[controllers.fsmc]`` / ``[controllers.fpd]`` / ``[controllers.fpid]``: a synthesised law (by ``synth``).

    With it, ``run`` and ``verify`` use this law (and certify it) instead of synthesising one.
    """

    output_centres: list[Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]]
    input_scale: Positive
    output_scale: Positive
    #: The margin of eq. (12)/(14) the law was designed for (``synth`` writes it); absent: ``design.margin``.
    design_margin: NonNegative | None = None
    #: The positive input peaks on [−1, 1] (``tune`` writes them); absent: ``dense_partition(design.spacing)``.
    input_peaks: list[Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]] | None = None

    @field_validator("output_centres", "input_peaks")
    @classmethod
    def _increasing(cls, v: list[float] | None, info: Any) -> list[float] | None:
        if v is not None and (len(v) < 1 or any(b <= a for a, b in itertools.pairwise(v)) or v[-1] != 1.0):
            raise ValueError(f"{info.field_name} must increase strictly to 1.0, got {v}")
        return v

    @model_validator(mode="after")
    def _same_terms(self) -> FuzzyLawSection:
        if self.input_peaks is not None and len(self.input_peaks) != len(self.output_centres):
            raise ValueError(f"input_peaks has {len(self.input_peaks)} values, output_centres "
                             f"{len(self.output_centres)}: one per positive term each")
        return self


class ControllersSection(_Model):
    """``[controllers]``: optional fixed fuzzy laws (the fuzzy SMC, the fuzzy PD, the fuzzy P(I+D))."""

    fsmc: FuzzyLawSection | None = None
    fpd: FuzzyLawSection | None = None
    fpid: FuzzyLawSection | None = None


def law_section(law: Any, *, with_inputs: bool = False) -> dict[str, Any]:
    """The ``[controllers.NAME]`` table of a synthesised fuzzy law (what :meth:`Config.fixed_laws` reads back);
    ``with_inputs``: with its input peaks (a tuned law's partition is not the design's spacing)."""
    from stablefuzzy.synthesis import input_peaks, output_centres

    out = {"output_centres": output_centres(law).tolist(), "input_scale": law.input_scale,
           "output_scale": law.output_scale, "design_margin": law.design_margin}
    return {**out, "input_peaks": input_peaks(law).tolist()} if with_inputs else out


def _sweep_values(values: list[float], what: str) -> list[float]:
    if len(values) < 6 or len(set(values)) != len(values):
        raise ValueError(f"{what} needs at least 6 distinct values to show a trend, got {values}")
    return sorted(values)


def _distinct(values: list[float], what: str) -> list[float]:
    if len(set(values)) != len(values):
        raise ValueError(f"{what} = {values}: the values must be distinct")
    return sorted(values)


class DesignGridSection(_Model):
    """``[claims.design_grid]``: the designs the similarity claims are judged at besides the run's own (issue 22):
    every (margin, first target) pair at the design's Φ and spacing, then each Φ and each spacing alone."""

    #: The first plants of the box the grid is simulated on; None: min(50, claims.plants).
    plants: Annotated[int, Field(ge=5, le=1000, strict=True)] | None = None
    margins: list[NonNegative] = Field(default_factory=lambda: [0.02, 0.05, 0.1])
    first_targets: list[Annotated[float, Field(gt=0, le=1, allow_inf_nan=False, strict=True)]] = Field(
        default_factory=lambda: [0.1, 0.5, 1.0])
    boundary_layers: list[Positive] = Field(default_factory=lambda: [0.3, 0.5])
    spacings: list[Positive] = Field(default_factory=lambda: [0.8, 1.25])

    @field_validator("margins", "first_targets", "boundary_layers", "spacings")
    @classmethod
    def _unique(cls, v: list[float], info: Any) -> list[float]:
        return _distinct(v, f"claims.design_grid.{info.field_name}")


class ClaimsSection(_Model):
    """``[claims]``: the Monte Carlo behind the verdicts on the paper's claims (``stablefuzzy run``)."""

    plants: Annotated[int, Field(ge=10, le=5000, strict=True)] = 200
    outside_plants: Annotated[int, Field(ge=10, le=5000, strict=True)] = 100
    outside_spread: Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False, strict=True)] = 0.1
    sweep_plants: Annotated[int, Field(ge=5, le=1000, strict=True)] = 100
    settle_hold: Annotated[float, Field(gt=0, le=600, allow_inf_nan=False, strict=True)] = 60.0
    hold_readouts: list[Positive] = Field(default_factory=lambda: [10.0, 30.0])
    seed: Seed = 1
    bootstrap: Annotated[int, Field(ge=100, le=100_000, strict=True)] = 2000
    level: Annotated[float, Field(gt=0, lt=1, strict=True)] = 0.95
    similar: Annotated[float, Field(gt=0, lt=1, strict=True)] = 0.3
    boundary_layers: list[Positive] = Field(default_factory=lambda: list(BOUNDARY_LAYER_WIDTHS))
    spacings: list[Positive] = Field(default_factory=lambda: list(MF_SPACINGS))
    design_grid: DesignGridSection = Field(default_factory=DesignGridSection)

    @field_validator("boundary_layers")
    @classmethod
    def _widths(cls, v: list[float]) -> list[float]:
        return _sweep_values(v, "claims.boundary_layers")

    @field_validator("spacings")
    @classmethod
    def _spacings(cls, v: list[float]) -> list[float]:
        return _sweep_values(v, "claims.spacings")

    @model_validator(mode="after")
    def _readouts(self) -> ClaimsSection:
        r = self.hold_readouts
        if any(b <= a for a, b in itertools.pairwise(r)) or (r and r[-1] >= self.settle_hold):
            raise ValueError(f"claims.hold_readouts = {r}: must increase and stay below claims.settle_hold = "
                             f"{self.settle_hold:g} s (the hold simulated, read out last)")
        if self.design_grid.plants is not None and self.design_grid.plants > self.plants:
            raise ValueError(f"claims.design_grid.plants = {self.design_grid.plants}: the grid's plants are the "
                             f"first of the box, at most claims.plants = {self.plants}")
        return self

    def grid_plants(self) -> int:
        """The plants the design grid is simulated on (the first of the box): ``design_grid.plants``, by default
        min(50, ``plants``)."""
        return self.design_grid.plants if self.design_grid.plants is not None else min(50, self.plants)

    def hold_lengths(self) -> list[float]:
        """The hold lengths at which the hold-error claim is read [s]: the read-outs, then ``settle_hold``."""
        return [*self.hold_readouts, self.settle_hold]


class Config(_Model):
    """The whole configuration."""

    plant: PlantSection = Field(default_factory=PlantSection)
    perturbed: PerturbedSection = Field(default_factory=PerturbedSection)
    effects: EffectsSection = Field(default_factory=EffectsSection)
    scenario: ScenarioSection = Field(default_factory=ScenarioSection)
    design: DesignSection = Field(default_factory=lambda: DesignSection.model_validate({}))
    #: What is read from the parameter file, once (:meth:`uncertainty`).
    _resolved: dict[str, Any] = PrivateAttr(default_factory=dict)
    controllers: ControllersSection = Field(default_factory=ControllersSection)
    claims: ClaimsSection = Field(default_factory=ClaimsSection)

    @model_validator(mode="after")
    def _bounded(self) -> Config:
        """λ within the scenario's time scales and the run's recorded trajectories within memory."""
        sc, lam = self.scenario, self.design.lambda_
        # s = ė + λe decays e with the time constant 1/λ: one sample or less is beyond what Ts can resolve,
        # longer than the whole scenario never shows in it.
        if not 1.0 / sc.t_final <= lam <= 1.0 / sc.control_period:
            raise ValueError(f"design.lambda = {lam:g} 1/s: its time constant 1/λ must lie between "
                             f"scenario.control_period = {sc.control_period:g} s and scenario.t_final = "
                             f"{sc.t_final:g} s (λ in [{1.0 / sc.t_final:g}, {1.0 / sc.control_period:g}])")
        p, ref = sc.profile, self.design.envelope.steer_rate_ref_max
        ramp = abs(p.amplitude) / min(p.ramp_time, p.return_time)
        if ramp > ref:  # the sampled-data certificates assume |ω_d| ≤ this (OperatingEnvelope.steer_rate_ref_max)
            raise ValueError(f"scenario.profile ramps at {ramp:g} rad/s (|amplitude| / ramp_time or return_time), "
                             f"above design.envelope.steer_rate_ref_max = {ref:g} rad/s, which the certificates "
                             "assume: slow the ramps or raise the bound")
        env = self.design.envelope
        if abs(p.amplitude) + env.steer_angle_error_max > env.steer_angle_max:
            raise ValueError(f"scenario.profile.amplitude = {p.amplitude:g} rad plus design.envelope."
                             f"steer_angle_error_max = {env.steer_angle_error_max:g} rad exceeds design.envelope."
                             f"steer_angle_max = {env.steer_angle_max:g} rad, over which the gains bound Mω(γ)")
        c, per_sample = self.claims, _FULL_FLOATS * 8
        batches = (  # the run's two largest batches: every population on the scenario, the long holds' plants
            (c.plants + c.outside_plants + 2, sc.t_final, "scenario.t_final", "claims.plants / claims.outside_plants"),
            (c.sweep_plants, self.settle_scenario().scenario.t_final, "claims.settle_hold", "claims.sweep_plants"),
        )
        for plants, duration, key, count in batches:
            samples = round(duration / sc.control_period) + 1
            need = plants * samples * per_sample
            if need > MAX_RECORD_BYTES:
                value = sc.t_final if key == "scenario.t_final" else c.settle_hold
                raise ValueError(f"{key} = {value:g} s: the run would record {plants} plants × {samples} samples ≈ "
                                 f"{need / 1e9:.3g} GB of trajectories, above its {MAX_RECORD_BYTES / 2**30:g} GiB "
                                 f"budget; shorten {key} or lower {count}")
        return self

    def fixed_laws(self) -> dict[str, Any]:
        """The fuzzy laws given in ``[controllers]`` (name → law), built with the design's spacing."""
        from stablefuzzy.controllers.wiring import PD, PI_D
        from stablefuzzy.synthesis import fpd_law, fsmc_law

        laws: dict[str, Any] = {}
        c, sp = self.controllers, self.design.spacing

        def margin(section: FuzzyLawSection) -> float:
            return self.design.margin if section.design_margin is None else section.design_margin

        if c.fsmc is not None:
            laws["fsmc"] = fsmc_law(c.fsmc.output_centres, spacing=sp, input_scale=c.fsmc.input_scale,
                                    output_scale=c.fsmc.output_scale, design_margin=margin(c.fsmc),
                                    input_peaks=c.fsmc.input_peaks)
        for name, section, inputs, wiring in (("fpd", c.fpd, ("edot", "e"), PD),
                                              ("fpid", c.fpid, ("e", "edot_plus_integral"), PI_D)):
            if section is not None:
                laws[name] = fpd_law(section.output_centres, spacing=sp, input_scale=section.input_scale,
                                     output_scale=section.output_scale, names=inputs, design_margin=margin(section),
                                     wiring=wiring, input_peaks=section.input_peaks)
        return laws

    def uncertainty(self) -> ParameterUncertainty:
        """Nominal plant (with overrides) and its uncertainty box, from the parameter file — read and validated
        once per configuration (a run asks for it many times; ``settle_scenario`` shares it: same plant)."""
        if "uncertainty" not in self._resolved:
            self._resolved["uncertainty"] = self._read_uncertainty()
        return self._resolved["uncertainty"]

    def _read_uncertainty(self) -> ParameterUncertainty:
        unc = ParameterUncertainty.load(self.plant.parameters or None)
        if self.plant.overrides:
            for name, value in self.plant.overrides.items():
                if name in unc.bounds and not unc.bounds[name].low <= value <= unc.bounds[name].high:
                    b = unc.bounds[name]
                    group, field = name.split(".", 1)
                    raise ConfigError(
                        f"plant.overrides[{name!r}] = {value:g} lies outside the uncertainty box [{b.low:g}, "
                        f"{b.high:g}] the SMC gains are designed for; widen [uncertainty.{group}.{field}] in a copy "
                        "of the parameter file (plant.parameters = \"that file\") or use [perturbed] to test a plant "
                        "outside the box")
            unc = ParameterUncertainty(unc.nominal.with_values(self.plant.overrides), unc.bounds)
        return unc

    def nominal_plant(self) -> PlantParams:
        """The nominal plant."""
        return self.uncertainty().nominal

    def perturbed_plant(self) -> PlantParams:
        """The perturbed plant of the comparison."""
        base = self.nominal_plant()
        arr = dict(zip(PARAMETER_NAMES, base.to_array(), strict=True))
        values = {k: arr[k] * f for k, f in self.perturbed.factors.items()} | dict(self.perturbed.values)
        return base.with_values(values)

    def settle_scenario(self) -> Config:
        """This configuration with both holds lengthened to ``claims.settle_hold`` (the hold-error claim's)."""
        sc = self.scenario
        hold = self.claims.settle_hold
        profile = sc.profile.model_copy(update={"hold": hold, "final_hold": hold})
        span = profile.start + profile.ramp_time + hold + profile.return_time + hold
        t_final = math.ceil(span / sc.control_period - 1e-9) * sc.control_period
        return self.model_copy(update={"scenario": sc.model_copy(update={"profile": profile, "t_final": t_final})})

    def design_spec(self) -> DesignSpec:
        """The :class:`DesignSpec`."""
        d = self.design  # its fields are DesignSpec's (by name), the speed and Ts come from the scenario
        return DesignSpec(**d.model_dump(exclude={"envelope"}), speed=self.scenario.speed,
                          control_period=self.scenario.control_period,
                          envelope=OperatingEnvelope(**d.envelope.model_dump()))


def _describe(err: ValidationError, where: str) -> str:
    first = err.errors()[0]
    key = ".".join(str(p) for p in first["loc"])
    value = first.get("input")
    msg = first["msg"]
    if first["type"] == "extra_forbidden":
        return f"{where}: unknown key {key!r}"
    if isinstance(value, dict):  # a check across the keys of a table: its message names them
        return f"{where}: {msg.removeprefix('Value error, ')}"
    return f"{where}: {key} = {value!r}: {msg.removeprefix('Value error, ')}"


def load_config(path: str | Path | None = None) -> Config:
    """Read and validate a configuration file (None: the defaults).

    Raises
    ------
    ConfigError
        Unreadable file, TOML syntax error (with line), unknown key, wrong type, unphysical value — the
        message names the file, the key and the value.
    """
    if path is None:
        return Config()
    p = Path(path)
    try:
        raw: dict[str, Any] = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such configuration file") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not a TOML text file: byte {exc.start} is "
                          f"{exc.object[exc.start : exc.start + 1]!r}, not UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: TOML syntax error: {exc}") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read: {exc.strerror}") from None
    try:
        config = Config.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_describe(exc, str(p))) from None
    try:
        config.uncertainty()
    except StableFuzzyError as exc:  # the parameter file (its message names it)
        raise ConfigError(f"{p}: plant.parameters: {exc}" if config.plant.parameters else f"{p}: {exc}") from None
    try:
        # Build what the file describes so that physical errors surface here with the file's name.
        config.nominal_plant()
        config.perturbed_plant()
        config.design_spec()
        config.effects.build()
        config.scenario.reference()
        config.fixed_laws()
    except ValidationError as exc:
        raise ConfigError(_describe(exc, str(p))) from None
    except StableFuzzyError as exc:
        raise ConfigError(f"{p}: {exc}") from None
    return config


#: The complete default configuration, commented (``stablefuzzy init-config``; ``data/default_config.toml``).
DEFAULT_CONFIG_TOML = resources.files("stablefuzzy").joinpath("data/default_config.toml").read_text(encoding="utf-8")
