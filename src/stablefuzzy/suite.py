"""The controller suite of the paper's comparison: one registry of recipes, designed from the plant's uncertainty.

:data:`RECIPES` is the one list of the suite's controllers (name, title, condition, builder), in report order:

- ``pi``, ``pd``, ``pid``: pole-placement tuned baselines (:func:`~stablefuzzy.controllers.pid.tune_pid`);
- ``smc``: the boundary-layer SMC without computed torque, K₁ from the bounds with ψ̄ = |Ω| (the law the
  fuzzy SMC fuzzifies, section 4);
- ``smc_ct``: the full computed-torque SMC of eq. (3), K₁ from the mismatch bounds ψ̄ = |Ω − Ω̂|;
- ``fsmc``: the fuzzy SMC synthesised from ``smc`` and certified (eq. (12));
- ``fpd``: the Table-1 fuzzy PD synthesised from ``smc`` and certified (eq. (14));
- ``fpid``: the fuzzy P(I+D), certified against **its own** SMC: the SMC of the integral surface
  s̄_I = ė + λe + kᵢλ∫e (``gains['fpid']``, K₁ with the extra kᵢλe of ṡ_I, :func:`smc_gains`), synthesised
  like the fuzzy PD (Table 1) with the inputs named what it is fed (x₁ = ê, x₂ = ê̇ + kᵢ∫ê) and its own
  eq. (14) certificate.

Every steer controller but the PID family is a :class:`~stablefuzzy.controllers.steer.SteerController`.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, cast

from stablefuzzy._checks import check_nonnegative, check_positive
from stablefuzzy._constants import CONTROLLER_NAMES, SAMPLED_LAWS, SPACING_LAWS
from stablefuzzy._pool import SharedPool, own_or_shared, quiet_pool
from stablefuzzy.cache import ResultCache
from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse
from stablefuzzy.controllers.base import Controller
from stablefuzzy.controllers.gains import OperatingEnvelope, SMCGains, smc_gains
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.controllers.pid import tune_pid
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.controllers.wiring import PD, PI_D
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.regions import actuator_region, certified_region
from stablefuzzy.stability import Certificate, Condition, SampledCertificate, certify, certify_sampled
from stablefuzzy.synthesis import FIRST_TARGET, SynthesisResult, synthesize_fpd, synthesize_fsmc
from stablefuzzy.witness import with_search

__all__ = [
    "CONTROLLER_NAMES",
    "RECIPES",
    "SAMPLED_LAWS",
    "SPACING_LAWS",
    "ControllerSuite",
    "DesignSpec",
    "Recipe",
    "actuator_region",
    "certify_controllers",
    "design_controllers",
    "quiet_pool",
    "sampled_certificates",
    "sampled_controllers",
    "start_certify_controllers",
]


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
    first_target : float
        Where the fuzzy SMC's synthesis aims its first design: the least ratio at 1 + first_target·margin, in
        (0, 1] [-] (:func:`~stablefuzzy.synthesis.synthesize_fsmc`).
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
    first_target: float = FIRST_TARGET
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
        check_nonnegative("DesignSpec", margin=self.margin)
        if not 0.0 < self.first_target <= 1.0:
            raise ParameterError(f"DesignSpec.first_target = {self.first_target!r}: must be in (0, 1]")


@dataclass(frozen=True, slots=True)
class ControllerSuite:
    """The designed controllers with their gains, syntheses and certificates.

    Attributes
    ----------
    controllers : Mapping
        name → controller, in :data:`RECIPES` order (those that were designed).
    gains : Mapping
        ``smc`` / ``smc_ct`` / ``fpid`` (the integral surface's SMC) → :class:`SMCGains`.
    syntheses : Mapping
        ``fsmc`` / ``fpd`` / ``fpid`` → :class:`SynthesisResult` (the law and its certificate, with the actuator
        region).
    spec : DesignSpec
        What it was designed for.
    """

    controllers: Mapping[str, Controller]
    gains: Mapping[str, SMCGains]
    syntheses: Mapping[str, SynthesisResult]
    spec: DesignSpec

    @property
    def smc_law(self) -> SwitchingLaw:
        """The SMC law the fuzzy laws are certified against (eq. (9), no computed torque)."""
        g = self.gains["smc"]
        return SwitchingLaw(k1=g.k1, k2=g.k2, boundary_layer=self.spec.boundary_layer)

    def smc_for(self, name: str) -> SwitchingLaw:
        """The SMC law a controller's law is certified against: the integral surface's for ``fpid``."""
        g = self.gains[RECIPES[name].against]
        return SwitchingLaw(k1=g.k1, k2=g.k2, boundary_layer=self.spec.boundary_layer)

    @property
    def certificates(self) -> dict[str, Certificate]:
        """name → certificate, for every designed controller whose recipe has a condition (eq. (12) / (14))."""
        return {
            name: self.syntheses[RECIPES[name].synthesis].certificate  # type: ignore[index]
            for name in self.controllers
            if RECIPES[name].condition is not None
        }


@dataclass(frozen=True, slots=True)
class _Design:
    """What the recipes build from: the nominal plant's parts, the SMC laws and the (lazy) syntheses."""

    uncertainty: ParameterUncertainty
    spec: DesignSpec
    gains: Mapping[str, SMCGains]
    syntheses: dict[str, SynthesisResult]
    laws: Mapping[str, FuzzySMCLaw | FuzzyPDLaw]
    drive: SpeedLoop
    actuator: SteerMotorInverse
    cache: ResultCache | None = None
    ready: dict[str, SynthesisResult] = dataclasses.field(default_factory=dict)  # prefetched, not yet asked for

    def switching(self, name: str) -> SwitchingLaw:
        g = self.gains[name]
        return SwitchingLaw(k1=g.k1, k2=g.k2, boundary_layer=self.spec.boundary_layer)

    @property
    def torque_limit(self) -> float:
        """The nominal actuator's torque capacity at the envelope's largest steer rate [N·m]."""
        return float(self.actuator.torque_capacity(self.spec.envelope.steer_rate_max))

    def steer(self, law: Any, **options: Any) -> SteerController:
        return SteerController(law=law, lambda_=self.spec.lambda_, actuator=self.actuator, drive=self.drive,
                               control_period=self.spec.control_period, **options)

    def synthesis(self, name: str) -> SynthesisResult:
        """The certified fuzzy law ``fsmc``, ``fpd`` or ``fpid``: the given one (certified) or a new synthesis."""
        if name in self.syntheses:
            return self.syntheses[name]
        if name in self.ready:  # computed by prefetch
            self.syntheses[name] = self.ready.pop(name)
        else:
            job = self.synthesis_job(name)
            self.syntheses[name] = (_synthesise(job) if self.cache is None else
                                    self.cache.get_or_compute("synthesis", job, lambda: _synthesise(job)))
        return self.syntheses[name]

    def synthesis_job(self, name: str) -> tuple[Any, ...]:
        """What :func:`_synthesise` needs for ``name`` (also the synthesis's cache key)."""
        return (name, self.switching(RECIPES[name].against), self.laws.get(name), self.spec, self.torque_limit)

    def prefetch(self, names: list[str], pool: SharedPool) -> None:
        """The syntheses ``names`` read from the cache, and those not there computed in ``pool``'s processes
        at once (each is deterministic: the same as :meth:`synthesis` computes in this one); :meth:`synthesis` hands
        them out in the order the recipes ask (as without them)."""
        jobs = {n: self.synthesis_job(n) for n in names if n not in self.syntheses}
        if self.cache is None:
            self._compute(jobs, pool)
            return
        with self.cache.locked([("synthesis", job) for job in jobs.values()]):  # another process on them: wait
            self.ready.update({n: c for n in jobs if (c := self.cache.lookup("synthesis", jobs[n])) is not None})
            for n in self._compute({n: j for n, j in jobs.items() if n not in self.ready}, pool):
                self.cache.store("synthesis", jobs[n], self.ready[n])

    def _compute(self, jobs: dict[str, tuple[Any, ...]], pool: SharedPool) -> list[str]:
        """The jobs computed into ``ready`` in a pool when there are several (else left to :meth:`synthesis`)."""
        if pool.workers <= 1 or len(jobs) <= 1:
            return []
        self.ready.update(zip(jobs, pool.map(_synthesise, list(jobs.values())), strict=True))
        return list(jobs)


def _synthesise(job: tuple[Any, ...]) -> SynthesisResult:
    """The certified law of a :meth:`_Design.synthesis_job`: the given law certified, or a new synthesis."""
    name, smc, given, spec, torque_limit = job
    if given is not None:
        law = given
        if RECIPES[name].integral:  # a given P(I+D) law: the fuzzy PD's function fed (ê, ê̇ + kᵢ∫ê)
            law = cast(FuzzyPDLaw, law).rewired(PI_D, *_PI_D_NAMES)
        nan = float("nan")
        # proven to the margin the law was designed for (its design_margin; issue 21)
        return SynthesisResult(law, certify(law, against=smc), law.design_margin, nan, nan, nan, 0)
    recipe = RECIPES[name]
    if recipe.condition is Condition.EQ12:
        return synthesize_fsmc(smc, domain=spec.envelope.s_bar_max(spec.lambda_), n_terms=spec.n_terms,
                               spacing=spec.spacing, margin=spec.margin, torque_limit=torque_limit,
                               first_target=spec.first_target)
    names, wiring = (_PI_D_NAMES, PI_D) if recipe.integral else (("edot", "e"), PD)
    return synthesize_fpd(smc, n_terms=spec.n_terms, spacing=spec.spacing, margin=spec.margin, names=names,
                          torque_limit=torque_limit, wiring=wiring)


def _pid(kind: str) -> Callable[[_Design], Controller]:
    def build(d: _Design) -> Controller:
        return tune_pid(d.uncertainty.nominal, kind, drive=d.drive, bandwidth=d.spec.pid_bandwidth,
                        control_period=d.spec.control_period)

    return build


#: The P(I+D)'s input names (its FIS inputs), wired as :data:`~stablefuzzy.controllers.wiring.PI_D`.
_PI_D_NAMES = ("e", "edot_plus_integral")


def _fpid(d: _Design) -> Controller:
    return d.steer(d.synthesis("fpid").law, integral_gain=d.spec.integral_gain)


@dataclass(frozen=True, slots=True)
class Recipe:
    """How the suite builds one controller.

    Attributes
    ----------
    name : str
        Key in results and configuration.
    title : str
        What the report calls it.
    condition : Condition or None
        The paper's stability condition certified for its law (None: not a fuzzy law).
    synthesis : str or None
        Which certified law it uses (its own name: ``fsmc`` / ``fpd`` / ``fpid``).
    build : callable
        ``build(design) -> controller``.
    against : str
        The gains (``gains`` key) of the SMC law its law is synthesised from and certified against: ``smc``, or
        ``fpid`` for the P(I+D)'s own integral-surface SMC.
    integral : bool
        Fed the integral of the error (the P(I+D): inputs ê and ê̇ + kᵢ∫ê, integral gain kᵢ).
    """

    name: str
    title: str
    condition: Condition | None
    synthesis: str | None
    build: Callable[[_Design], Controller]
    against: str = "smc"
    integral: bool = False


#: The one registry of the suite, in report order.
RECIPES: Mapping[str, Recipe] = MappingProxyType({r.name: r for r in (
    Recipe("pi", "PI", None, None, _pid("PI")),
    Recipe("pd", "PD", None, None, _pid("PD")),
    Recipe("pid", "PID", None, None, _pid("PID")),
    Recipe("smc", "SMC with boundary layer (no computed torque)", None, None, lambda d: d.steer(d.switching("smc"))),
    Recipe("smc_ct", "SMC with computed torque, eq. (3)", None, None,
           lambda d: d.steer(d.switching("smc_ct"), feedforward=d.uncertainty.nominal.vehicle)),
    Recipe("fsmc", "fuzzy SMC", Condition.EQ12, "fsmc",
           lambda d: d.steer(d.synthesis("fsmc").law)),
    Recipe("fpd", "fuzzy PD (Table 1)", Condition.EQ14, "fpd", lambda d: d.steer(d.synthesis("fpd").law)),
    Recipe("fpid", "fuzzy P(I+D)", Condition.EQ14, "fpid", _fpid, against="fpid", integral=True),
)})
if any(r.synthesis not in (None, r.name) for r in RECIPES.values()):  # a synthesis is keyed by its recipe's name
    raise ImportError("suite.RECIPES: a recipe's synthesis must be its own name")
if tuple(RECIPES) != CONTROLLER_NAMES:  # the light copy the command line reads (stablefuzzy._constants)
    raise ImportError(f"stablefuzzy._constants.CONTROLLER_NAMES {CONTROLLER_NAMES} != the recipes {tuple(RECIPES)}")


def design_controllers(
    uncertainty: ParameterUncertainty,
    spec: DesignSpec | None = None,
    *,
    effects: Effects | None = None,
    only: tuple[str, ...] | None = None,
    laws: Mapping[str, FuzzySMCLaw | FuzzyPDLaw] | None = None,
    cache: ResultCache | None = None,
    workers: int = 1,
    pool: SharedPool | None = None,
) -> ControllerSuite:
    """Design the suite for the nominal plant of ``uncertainty`` (module docstring).

    Parameters
    ----------
    uncertainty : ParameterUncertainty
        Nominal plant and parameter box (the SMC gains come from it).
    spec : DesignSpec, optional
        Design choices (default ``DesignSpec()``).
    effects : Effects, optional
        Enabled disturbances, for d̄.
    only : tuple of str, optional
        Build only these controllers (and what they depend on), names from :data:`CONTROLLER_NAMES`.
    laws : mapping, optional
        Given fuzzy laws (``fsmc``: FuzzySMCLaw, ``fpd`` / ``fpid``: FuzzyPDLaw) used instead of synthesising;
        they are certified all the same.
    cache : ResultCache, optional
        Where syntheses (and the certificates of given laws) already computed from the same inputs by the same
        code are read from and kept (:mod:`stablefuzzy.cache`); None computes afresh.
    workers : int
        > 1: the syntheses (and the certificates of given laws) computed in that many spawned processes at once;
        the results are those of one process.
    pool : SharedPool, optional
        Processes to use instead (``workers`` is then ignored): a command's one pool, shared by its phases.
    """
    spec = DesignSpec() if spec is None else spec
    unknown = sorted(set(only or ()) - set(RECIPES))
    if unknown:
        raise ParameterError(f"design_controllers: unknown controller {unknown[0]!r}; known: {', '.join(RECIPES)}")
    plant = uncertainty.nominal
    ts = spec.control_period
    gains = {
        name: smc_gains(uncertainty, spec.envelope, lambda_=spec.lambda_, computed_torque=ct, delta=spec.delta,
                        effects=effects, integral_gain=ki)
        for name, ct, ki in (("smc", False, 0.0), ("smc_ct", True, 0.0), ("fpid", False, spec.integral_gain))
    }
    design = _Design(
        uncertainty=uncertainty, spec=spec, gains=gains, syntheses={}, laws=dict(laws or {}),
        drive=SpeedLoop.from_plant(plant, spec.speed, control_period=ts, voltage_limit=plant.drive_motor.command_limit),
        actuator=SteerMotorInverse(plant.steer_motor), cache=cache,
    )
    want = CONTROLLER_NAMES if only is None else tuple(n for n in CONTROLLER_NAMES if n in only)
    synthesised = {r for n in want if (r := RECIPES[n].synthesis) is not None} - set(design.laws)
    _check_deliverable(spec, {n: design.switching(RECIPES[n].against) for n in synthesised},
                       design.actuator)
    with own_or_shared(pool, workers) as processes:
        design.prefetch(list(dict.fromkeys(r for n in want if (r := RECIPES[n].synthesis) is not None)), processes)
    controllers = {name: RECIPES[name].build(design) for name in want}
    syntheses = {k: dataclasses.replace(v, certificate=_with_regions(design, k, v))
                 for k, v in design.syntheses.items()}
    return ControllerSuite(MappingProxyType(controllers), MappingProxyType(gains), MappingProxyType(syntheses), spec)


def _with_regions(design: _Design, name: str, synthesis: SynthesisResult) -> Certificate:
    """The synthesis's certificate with its actuator region and certified region (against its own SMC)."""
    spec, smc = design.spec, design.switching(RECIPES[name].against)
    ki = spec.integral_gain if RECIPES[name].integral else 0.0
    act = actuator_region(smc, design.actuator, envelope=spec.envelope, lambda_=spec.lambda_, margin=spec.margin)
    region = certified_region(synthesis.certificate, synthesis.law, actuator_limits=act, actuator=design.actuator,
                              envelope=spec.envelope, lambda_=spec.lambda_, integral_gain=ki,
                              control_period=spec.control_period)
    return dataclasses.replace(synthesis.certificate, actuator_region=act, region=region)


# SAMPLED_LAWS (the laws Theorem S covers) and SPACING_LAWS (those whose design depends on the spacing):
# stablefuzzy._constants, imported above.


def sampled_certificates(suite: ControllerSuite, *, uncertainty: ParameterUncertainty,
                         effects: Effects | None = None, workers: int = 1, cache: ResultCache | None = None,
                         pool: SharedPool | None = None) -> dict[str, SampledCertificate]:
    """The sampled-data certificate (Theorem S) of each of :data:`SAMPLED_LAWS` that ``suite`` designed; where it
    does not hold, with the adversarial simulation search of the full plant (:func:`~stablefuzzy.witness.
    with_search`: ``violated`` with a witness when the loop that runs chatters, else the search attached).

    Each certifies the very controller that is simulated, at the spec's Ts, over ``uncertainty``'s box with the
    spec's envelope and drive speed. ``workers`` > 1 certifies them in that many spawned processes (the
    certificates are deterministic: the same as in one process); or ``pool``'s processes (a command's one pool).
    With a ``cache``, a certificate already computed from the same inputs by the same code is read instead
    (:mod:`stablefuzzy.cache`). :func:`start_certify_controllers` of :func:`sampled_controllers` begins them only.
    """
    return certify_controllers(sampled_controllers(suite), spec=suite.spec, uncertainty=uncertainty, effects=effects,
                               workers=workers, cache=cache, pool=pool)


def sampled_controllers(suite: ControllerSuite) -> dict[str, Controller]:
    """The controllers of :func:`sampled_certificates`: those of :data:`SAMPLED_LAWS` that ``suite`` designed."""
    return {n: suite.controllers[n] for n in SAMPLED_LAWS if n in suite.controllers}


def certify_controllers(controllers: Mapping[str, Any], *, spec: DesignSpec, uncertainty: ParameterUncertainty,
                        effects: Effects | None = None, workers: int = 1, cache: ResultCache | None = None,
                        pool: SharedPool | None = None) -> dict[str, SampledCertificate]:
    """:func:`sampled_certificates` for any named steer controllers (a sweep's variants, say) at ``spec``'s
    envelope and drive speed."""
    return start_certify_controllers(controllers, spec=spec, uncertainty=uncertainty, effects=effects,
                                     workers=workers, cache=cache, pool=pool)()


def start_certify_controllers(controllers: Mapping[str, Any], *, spec: DesignSpec, uncertainty: ParameterUncertainty,
                              effects: Effects | None = None, workers: int = 1, cache: ResultCache | None = None,
                              pool: SharedPool | None = None) -> Callable[[], dict[str, SampledCertificate]]:
    """:func:`certify_controllers` begun: those not in the ``cache`` queued to the processes now (ahead of any
    job queued later), their cache entries locked until the result is called for the certificates (a command
    queues its later jobs meanwhile; ≤ 1 missing: computed in this process, then)."""
    jobs = {n: dict(controller=c, uncertainty=uncertainty, envelope=spec.envelope, effects=effects,
                    speed=spec.speed) for n, c in controllers.items()}
    stack = contextlib.ExitStack()
    if cache is not None:  # another process on them: wait
        stack.enter_context(cache.locked([(_SAMPLED, job) for job in jobs.values()]))
    processes = stack.enter_context(own_or_shared(pool, workers))
    done = {n: c for n in jobs if cache is not None and (c := cache.lookup(_SAMPLED, jobs[n])) is not None}
    # the integral's (longest) first; the workers ignore SIGINT: a Ctrl-C reaches this process only, whose
    # KeyboardInterrupt leaves the `with` of the pool's owner, which terminates the pool (no worker tracebacks)
    order = sorted((n for n in jobs if n not in done), key=lambda n: not (n in RECIPES and RECIPES[n].integral))
    computed = processes.imap(_certify_job, [jobs[n] for n in order])

    def results() -> dict[str, SampledCertificate]:
        with stack:
            fresh = dict(zip(order, computed, strict=True))
            for n, cert in fresh.items():
                if cache is not None:
                    cache.store(_SAMPLED, jobs[n], cert)
        return {n: done.get(n) or fresh[n] for n in jobs}

    return results


#: The cache kind of a sampled-data certificate (its inputs: :func:`~stablefuzzy.stability.certify_sampled`'s).
_SAMPLED = "sampled-certificate"


def _certify_job(job: dict[str, Any]) -> SampledCertificate:
    """Theorem S, and where it proves nothing the adversarial search of the full plant (:mod:`.witness`)."""
    cert = certify_sampled(**job)
    return with_search(cert, job["controller"], uncertainty=job["uncertainty"], effects=job["effects"])


def _check_deliverable(spec: DesignSpec, laws: Mapping[str, SwitchingLaw], actuator: SteerMotorInverse) -> None:
    """Refuse, before any synthesis, a margin the actuator cannot deliver anywhere outside the boundary layer.

    A synthesised law promises |τ_fuzzy| ≥ (1 + margin)|τ_smc| (eq. (12)/(14)); at the layer's edge |s̄| = Φ that
    is (1 + margin)(K₁ + K₂Φ). Above the nominal actuator's torque capacity τ_cap at the envelope's largest
    steer rate (:func:`actuator_region`) the margin is delivered nowhere beyond the layer, so the design is an
    error naming the configuration key (``design.margin``; ``design.boundary_layer`` when the SMC law alone
    already exceeds τ_cap there).

    Raises
    ------
    ParameterError
        The key, the torque demanded at the layer's edge and τ_cap.
    """
    cap = float(actuator.torque_capacity(spec.envelope.steer_rate_max))
    for name, law in sorted(laws.items()):
        edge = float(law.torque(law.boundary_layer))
        if edge > cap:
            raise ParameterError(f"design.boundary_layer = {spec.boundary_layer:g}: the SMC law of {name} demands "
                                 f"{edge:.4g} N·m at |s̄| = Φ, above the actuator's {cap:.4g} N·m")
        if (1.0 + spec.margin) * edge > cap:
            raise ParameterError(f"design.margin = {spec.margin:g}: {name} would need (1 + margin)·τ_smc(Φ) = "
                                 f"{(1.0 + spec.margin) * edge:.4g} N·m, above the actuator's torque capacity "
                                 f"{cap:.4g} N·m (at most {cap / edge - 1.0:.3g})")
