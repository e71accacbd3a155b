"""Sampled-data certificate: what runs — the law sampled every Ts with ZOH, driving the DC servo — is stable.

Eq. (12)/(14) prove the continuous-time sliding condition. What runs is the law sampled every Ts through the
quasi-static inverse motor, holding a voltage on an R–L servo. Near s̄ = 0 a steep law times Ts makes that
discrete loop unstable (a limit cycle: chatter), whatever the continuous condition says. This module proves
(or refutes) stability of the sampled loop over the declared uncertainty box (docs/stability.md, *Theorem S*):

1. the axis in the linear region, discretised exactly over Ts (:mod:`.axis`), at every vertex of its effective
   parameter box (Mω, k = η n Kt, R, c = Cs2·v) and at the nominal point — and, for S1, at the vertices of
   sub-boxes with a sound bound of what their hull misses, which covers every point of the box (:mod:`.box`,
   :mod:`.lmi_box`; tried first, ``region["plant_box"]`` says which);
2. the law replaced by its sound sector τ = κ s̄ + ν, κ ∈ [α, β] on |s̄| ≤ Y (:mod:`.slope`);
3. condition S1: a common quadratic V = xᵀPx found by an SDP and verified with NumPy (:mod:`.lmi`): the level
   set V ≤ c_max stays in the region where 1-2 are valid and is attracted to V ≤ 1, whose |s̄| extent is the
   band Δ; failing that, condition S2: the ℓ1 small-gain peak bound about the sector's centre (:mod:`.peak`):
   from an initial box the state stays in the region and |s̄| ends within Δ.

Verdict ``holds`` (with Δ and the region), ``small_signal_unstable`` — the loop linearised at the equilibrium
with the law's slope at s̄ = 0 has an eigenvalue outside the unit circle at a plant vertex (the witness): the
equilibrium of the *friction-free* sampled loop is unstable there, which the loop that runs turns into a small
limit cycle or, where dry friction quenches it, not (so it is not called "violated": no witness of the loop that
runs) — or ``undecided`` (neither S1 nor S2 for any of the sector candidates: nothing is proven either way).

Assumptions stated in the certificate: dry friction is not in w — so what is proven is the friction-free loop:
on the ramps the plant's friction is a bias of up to τsf (22.5 N·m on the default box), 3.5× w̄, which as a
bounded input S1 and S2 cannot carry at the default design (issue 21, open); the rate governor and the
current limiter inactive at every instant, also between samples (|ω| ≤ ω_max, |i| ≤ I_max and the limiter's
own condition, :mod:`.between`: checked), the command unsaturated and,
for the P(I+D), the integral clamp inactive (checked on the region); the reference with γ̈_d = 0 and
|ω_d| ≤ the envelope's ω_max − |ė|max.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ParamSpec, TypeVar, cast

import numpy as np
from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.controllers.laws import FuzzyPDLaw
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.steer_shape import shape_bounds
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.stability.axis import AxisParams, SampledLoop, axis_params, discretise
from stablefuzzy.stability.between import BetweenRows, between_rows, sample_bounds
from stablefuzzy.stability.box import AxisFamily, ParamBox, remainder
from stablefuzzy.stability.certificate import FrozenDict, Verdict
from stablefuzzy.stability.lmi import Invariance, check, invariance, with_columns
from stablefuzzy.stability.lmi_box import BoxProof, box_invariance
from stablefuzzy.stability.peak import PeakBound, PointRows, peak_bound
from stablefuzzy.stability.region import BoxRegion, EllipsoidRegion
from stablefuzzy.stability.sampled_text import (
    ASSUMPTIONS,
    COVERAGE,
    box_words,
    peak_region,
    region_of,
    sector_dict,
)
from stablefuzzy.stability.slope import (
    LawSector,
    clipped_sector,
    law_sector,
    origin_slope,
    secant_floor,
)

_P = ParamSpec("_P")
_R = TypeVar("_R")

__all__ = ["SampledCertificate", "axis_vertices", "back_emf_offset", "certify_sampled", "edot_allowance", "layer_of",
           "small_signal_radius", "smallest_region"]

#: Sector intervals tried, as multiples of the law's layer (|s̄| ≤ Y = m·layer), smallest first.
LAYER_MULTIPLES = (1.0, 1.5, 2.0, 3.0)
#: θ of the whole-box search (:mod:`.lmi_box`): the vertices' LMIs are asked to hold with GᵀPG ⪯ (1 − θ) diag(aP, μ),
#: leaving 1 − √(1 − θ) of the gain for the hull's remainder. Larger: fewer sub-boxes, a wider band.
BOX_MARGIN = 0.02
_VERTICES = {"coverage": "vertices"}
#: Largest number of sub-boxes of the whole-box proof before S1 on the box counts as failed.
BOX_BUDGET = 64
#: Two-input laws: (Y as a multiple of the layer, [α, β] as multiples of the slope at s̄ = 0) tried after the law's
#: own secant ranges, with the ripple outside [α, β] as the bounded torque ν
#: (:func:`~stablefuzzy.stability.slope.clipped_sector`). The last, narrower one is where S2 proves the P(I+D).
CLIPPED_SECTORS = ((1.0, (0.67, 1.5)), (1.5, (0.67, 1.5)), (0.75, (0.75, 1.33)))


@dataclass(frozen=True, slots=True)
class SampledCertificate:
    """The verdict of the sampled-data certificate (module docstring).

    Attributes
    ----------
    verdict : Verdict
        ``holds``, ``small_signal_unstable`` or ``undecided``.
    band : float
        Ultimate bound |s̄| ≤ Δ [rad/s] (NaN unless holds).
    period : float
        Ts [s].
    sector : Mapping
        α, β [N·m·s/rad], Y, s₀ [rad/s], ν̄ [N·m], the slope at 0 [N·m·s/rad].
    region : Mapping
        The certified region V = xᵀPx ≤ c_max: its extents in physical units (|e| [rad], |ė| [rad/s], |s̄| [rad/s],
        |i| [A]), ``state_names`` (x = (e, ė, i) [+ z] [+ held pair]), ``lyapunov_matrix`` P and
        ``lyapunov_level`` c_max, and the limits assumed (rate, current, voltage, disturbance w̄).
    witness : Mapping or None
        ``small_signal_unstable``: the plant vertex and the eigenvalue of the linearised loop outside the unit
        circle; ``violated`` (only from :func:`stablefuzzy.witness.with_search`): the plant point where the full
        plant chatters in simulation, with its HF fraction and voltage TV.
    spectral_radius : float
        Largest |eigenvalue| of the loop linearised at s̄ = 0 over the plant points [-].
    method : str
        How the verdict was reached.
    assumptions : tuple of str
        What the proof rests on.
    search : Mapping or None
        Where the proof leaves the loop open (not ``holds``), the result of an adversarial simulation of the
        full plant (:func:`stablefuzzy.witness.with_search`); None when none was made.
    """

    verdict: Verdict
    band: float
    period: float
    sector: Mapping[str, float]
    region: Mapping[str, Any]
    witness: Mapping[str, Any] | None
    spectral_radius: float
    method: str
    assumptions: tuple[str, ...]
    search: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "verdict", Verdict(self.verdict))
        object.__setattr__(self, "sector", FrozenDict(self.sector))
        object.__setattr__(self, "region", FrozenDict(self.region))
        if self.witness is not None:
            object.__setattr__(self, "witness", FrozenDict(self.witness))
        if self.search is not None:
            object.__setattr__(self, "search", FrozenDict(self.search))

    @property
    def holds(self) -> bool:
        """True when Theorem S proves the loop (S1 or S2) at this Ts."""
        return self.verdict is Verdict.HOLDS

    def typed_region(self) -> EllipsoidRegion | BoxRegion | None:
        """The proven region as an object (:mod:`.region`): S1's ellipsoid or S2's initial box; None where the
        certificate does not hold."""
        if not self.holds:
            return None
        return EllipsoidRegion(self.region) if self.region["condition"] == "S1" else BoxRegion(self.region)

    @property
    def coverage(self) -> dict[str, str]:
        """What the verdict covers, in words (``certificates.json``): the plant box, time, friction, inputs."""
        out = dict(COVERAGE)
        box = self.region.get("plant_box")
        if box is not None and box["coverage"] == "whole box":
            out["plant_box"] = (f"every point of the box of (Mω, η, Kt, R, Cs2·v), Kb moving with Kt: the vertices "
                                f"of {box['sub_boxes']} sub-boxes with a sound bound of what their hull misses "
                                "(Lemma H, stability.box)")
        return out

    @property
    def box_coverage(self) -> str:
        """The plant box the verdict covers, in a few words: "every point (k sub-boxes)", "vertices" or "—"."""
        return box_words(self.region)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``certificates.json``: the ``sampled`` entry of each law)."""
        return {"verdict": self.verdict.value, "holds": self.holds, "band": self.band, "period": self.period,
                "coverage": self.coverage,
                "sector": dict(self.sector), "region": dict(self.region),
                "witness": None if self.witness is None else dict(self.witness),
                "spectral_radius": self.spectral_radius, "method": self.method,
                "assumptions": list(self.assumptions),
                "search": None if self.search is None else dict(self.search)}


def layer_of(controller: SteerController) -> float:
    """The law's boundary layer in s̄ [rad/s]: Φ, or the first positive input peak × the input scale."""
    return controller.law.layer


def axis_vertices(uncertainty: ParameterUncertainty, envelope: OperatingEnvelope, nominal: AxisParams,
                  speed: float) -> list[tuple[dict[str, Any], AxisParams]]:
    """The nominal axis and the vertices of the effective box (Mω(γ), η, Kt, R, c = Cs2·v) [labelled].

    Kt sets k = η n Kt and, with it, the plant's back-EMF Kb n = K̂b n Kt/K̂t (one constant in SI units,
    :data:`~stablefuzzy.plant.uncertainty.TIED_PARAMETERS`); the inverse keeps the nominal K̂b. The inertia's range
    is that of Mω h(γ) over the box and |γ| ≤ ``steer_angle_max`` (the linkage's shape,
    :func:`~stablefuzzy.plant.steer_shape.shape_bounds`), not Mω(0)'s; its Christoffel torque is in w̄.
    """
    def rng(name: str) -> tuple[float, float]:
        return uncertainty.interval(name)

    (m_lo, m_hi), (r_lo, r_hi), cs2 = rng("vehicle.steer_inertia"), rng("steer_motor.resistance"), rng("vehicle.cs2")
    shape = shape_bounds(uncertainty.nominal.vehicle, envelope.steer_angle_max)
    mw = (m_lo * shape.low, m_hi * shape.high)
    motor = uncertainty.nominal.steer_motor
    n = motor.gear_ratio
    cs = (cs2[0] * envelope.speed_min, cs2[1] * envelope.speed_max)
    out: list[tuple[dict[str, Any], AxisParams]] = [({"point": "nominal", "speed": speed}, nominal)]
    for m, eta, kt, r, c in itertools.product(mw, rng("steer_motor.efficiency"), rng("steer_motor.torque_constant"),
                                              (r_lo, r_hi), cs):
        kb_n = motor.back_emf_constant * (kt / motor.torque_constant) * n
        label = {"steer_inertia": m, "efficiency": eta, "torque_constant": kt, "resistance": r, "damping": c,
                 "torque_per_amp": eta * n * kt, "back_emf": kb_n}
        out.append((label, dataclasses.replace(nominal, inertia=m, torque_per_amp=eta * n * kt, resistance=r,
                                               damping=c, back_emf=kb_n)))
    return out


def back_emf_offset(points: list[tuple[dict[str, Any], AxisParams]], reference_rate: float) -> float:
    """τ̄_b = max |K̂b n − Kb n| ω_ref / g [N·m]: the reference rate's back-EMF the inverse misses, as a held torque
    (:mod:`.axis`), over the plant points."""
    return max(abs(ax.compensated_back_emf - ax.back_emf) * reference_rate / ax.inverse_gain for _, ax in points)


def _disturbance_bound(uncertainty: ParameterUncertainty, envelope: OperatingEnvelope, lambda_: float,
                       effects: Effects | None, reference_rate: float) -> float:
    """w̄ [N·m]: coupling N v̇, Cs1 ω², the linkage's Christoffel torque ½ Mω h' ω², the disturbance d̄, c ω_d
    (from the terms of eq. (8), friction left out)."""
    terms = smc_gains(uncertainty, envelope, lambda_=lambda_, computed_torque=False, effects=effects).terms
    c_max = uncertainty.interval("vehicle.cs2")[1] * envelope.speed_max
    return float(terms["coupling N·v̇"] + terms["Cs1·ω²"] + terms["linkage ½Mω h'ω²"] + terms["disturbance d̄"]
                 + c_max * reference_rate)


def _rows(controller: SteerController, loop: SampledLoop, y: float, edot_limit: float, current: float):
    """The region's rows: |s̄| ≤ Y, |i| ≤ I_max, |ė| ≤ its limit, and each law input within its range (1 for
    normalised inputs, N for s̄; a law without an input range adds none) — the inputs from the law's wiring —
    and the integral's clamp."""
    rows = [(loop.c, y), (loop.row("i"), current), (loop.row("edot"), edot_limit)]
    law = controller.law
    bound = 1.0 if law.wiring.normalised else law.input_scale
    if np.isfinite(bound):
        inputs = law.wiring.rows(loop.row, loop.c, lambda_=controller.lambda_, scale=law.input_scale,
                                 integral_gain=controller.integral_gain)
        rows += [(r, bound) for r in inputs]
    if law.wiring.integral:  # the integral's clamp |kᵢ I| ≤ 1 inactive
        rows.append((loop.row("z") * controller.integral_gain, 1.0))
    return rows


def _vertex_loops(controller: SteerController, uncertainty: ParameterUncertainty, env: OperatingEnvelope,
                  fx: Effects, speed: float) -> tuple[list[tuple[dict[str, Any], AxisParams]], list[SampledLoop]]:
    """The plant points (nominal axis and box vertices) and their exact ZOH loops at the controller's Ts."""
    motor = controller.actuator.motor
    points = axis_vertices(uncertainty, env, axis_params(uncertainty.nominal, motor, speed=speed), speed)
    loops = [_loop_with_columns(ax, controller.control_period, controller.lambda_, fx.delay, controller.integral_gain,
                                _integral_scale(controller)) for _, ax in points]
    return points, loops


def _integral_scale(controller: SteerController) -> float:
    """The loops' normalisation of the integral state: N_s where the law's wiring integrates, else 1."""
    law = controller.law
    return float(law.input_scale) if law.wiring.integral else 1.0


# What does not depend on the law is kept per process (pure functions of hashable inputs, each value the one a
# fresh computation gives): a run certifies ≈ 15 laws — the design's and the sweeps' — on the same plant points.
@functools.lru_cache(maxsize=512)
def _loop_with_columns(ax: AxisParams, period: float, lambda_: float, delay: bool, integral_gain: float,
                       input_scale: float) -> SampledLoop:
    return with_columns(discretise(ax, period=period, lambda_=lambda_, delay=delay, integral_gain=integral_gain,
                                   input_scale=input_scale))


@functools.lru_cache(maxsize=16)
def _box_memo(key: tuple[Any, ...]) -> dict[str, Any]:
    """:func:`box_invariance`'s memo for the plant family, box, Ts, λ, delay, kᵢ, the integral's normalisation
    and the current loop's bandwidth of ``key`` (what its loops, rows and remainders depend on)."""
    return {}


def small_signal_radius(controller: SteerController, *, uncertainty: ParameterUncertainty,
                        envelope: OperatingEnvelope | None = None, effects: Effects | None = None,
                        speed: float = 1.0) -> float:
    """The largest spectral radius over the plant points of the friction-free sampled loop linearised at s̄ = 0
    with the law's slope there — :func:`certify_sampled`'s first test (> 1: ``small_signal_unstable``).

    A necessary condition only, and cheap (one 3-6-wide eigenvalue problem per plant point): what a tuner
    filters its candidates with before any certificate (:mod:`stablefuzzy.tuning`).
    """
    env = OperatingEnvelope() if envelope is None else envelope
    with threadpool_limits(limits=1, user_api="blas"):  # 3-6-wide matrices (see _one_blas_thread)
        points, loops = _vertex_loops(controller, uncertainty, env, Effects() if effects is None else effects, speed)
        slope = origin_slope(controller.law, s_max=LAYER_MULTIPLES[0] * layer_of(controller))
        return _witness(loops, [p[0] for p in points], slope)[0]


def edot_allowance(controller: SteerController, torque_max: float, *, rate_max: float,
                   reference_rate: float) -> float:
    """|ė| a region may allow [rad/s]: |u| ≤ (g |τ|max + Kb n (ω_ref + |ė|)) / G ≤ u_max, |ω| ≤ ω_ref + |ė| ≤ ω_max.

    ≤ 0 when the law's largest torque on the region, ``torque_max`` [N·m], already takes the whole voltage: then
    no region exists and Theorem S proves nothing with that law model (:func:`certify_sampled` skips it).
    """
    motor = controller.actuator.motor
    g = motor.resistance / (motor.efficiency * motor.gear_ratio * motor.torque_constant)
    bemf = motor.back_emf_constant * motor.gear_ratio
    edot_volt = (motor.amplifier_gain * motor.command_limit - g * torque_max) / bemf
    return min(rate_max - reference_rate, edot_volt - reference_rate)


def smallest_region(controller: SteerController) -> float:
    """The least |s̄| extent Y [rad/s] of any law model :func:`certify_sampled` tries (the sectors' first multiple
    of the layer, the clipped sectors' least): the law's torque there bounds every model's torque from below."""
    least = min([LAYER_MULTIPLES[0], *(m for m, _ in CLIPPED_SECTORS)] if controller.law.n_inputs > 1
                else [LAYER_MULTIPLES[0]])
    return least * layer_of(controller)


def _witness(loops, labels, slope: float) -> tuple[float, dict[str, Any] | None]:
    radius, witness = 0.0, None
    for loop, label in zip(loops, labels, strict=True):
        ev = np.linalg.eigvals(loop.closed(slope))
        j = int(np.argmax(np.abs(ev)))
        if abs(ev[j]) > radius:
            radius = float(abs(ev[j]))
            if radius > 1.0:
                witness = {"plant": label, "eigenvalue": [float(ev[j].real), float(ev[j].imag)],
                           "modulus": radius, "gain_n_m_s_per_rad": slope}
    return radius, witness


def _one_blas_thread(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run ``fn`` under one BLAS thread: every matrix here is 3-6 wide, so threads only lose (they spin against
    the other processes of a 2-core machine: the disturbance columns' expm took 5-9 s instead of 0.2 s)."""
    @functools.wraps(fn)
    def wrapped(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)
    return wrapped


@_one_blas_thread
def certify_sampled(
    controller: SteerController,
    *,
    uncertainty: ParameterUncertainty,
    envelope: OperatingEnvelope | None = None,
    effects: Effects | None = None,
    speed: float = 1.0,
    multiples: tuple[float, ...] = LAYER_MULTIPLES,
) -> SampledCertificate:
    """Certify the sampled loop of ``controller`` at its control period over the uncertainty box (Theorem S).

    Parameters
    ----------
    controller : SteerController
        What is simulated: its law, λ, kᵢ, Ts and the nominal motor of its inverse.
    uncertainty : ParameterUncertainty
        The declared box.
    envelope : OperatingEnvelope, optional
        Speed range (for c = Cs2 v), the rate bound ω_max and the disturbance terms (default envelope).
    effects : Effects, optional
        The delay flag, the rate governor's ω_max and the disturbance bound d̄ (default ``Effects()``).
    speed : float
        Drive speed of the nominal point [m/s].
    multiples : tuple of float
        Y = m·layer tried for the sector, smallest first; the first verified one is kept.
    """
    if not isinstance(controller, SteerController):
        raise TypeError(f"certify_sampled: needs a SteerController (law, λ, Ts and motor inverse), got a "
                        f"{type(controller).__name__}")
    env = OperatingEnvelope() if envelope is None else envelope
    fx = Effects() if effects is None else effects
    rate_max = env.steer_rate_max if fx.rate_limit is None else min(env.steer_rate_max, fx.rate_limit.max_rate)
    ref_rate = env.reference_rate_max
    points, loops = _vertex_loops(controller, uncertainty, env, fx, speed)
    labels = [p[0] for p in points]
    layer = layer_of(controller)
    w_bar = _disturbance_bound(uncertainty, env, controller.lambda_, fx, ref_rate)
    slope0 = origin_slope(controller.law, s_max=multiples[0] * layer)
    first_sector: list[LawSector] = []

    def first() -> LawSector:  # the sector on the first interval: a branch and bound, only when needed
        if not first_sector:
            first_sector.append(law_sector(controller.law, s_max=multiples[0] * layer))
        return first_sector[0]

    radius, witness = _witness(loops, labels, slope0)
    base: dict[str, Any] = {"period": controller.control_period, "spectral_radius": radius, "assumptions": ASSUMPTIONS}
    if witness is not None:
        return SampledCertificate(verdict=Verdict.SMALL_SIGNAL_UNSTABLE, band=float("nan"),
                                  sector=sector_dict(first()), region={}, witness=witness,
                                  method="friction-free loop linearised at s̄ = 0 (law's slope there): eigenvalue "
                                         "outside |z| = 1 (small-signal instability, not a witness of the loop "
                                         "with friction)",
                                  **base)
    family = AxisFamily(nominal=points[0][1], gear_ratio=uncertainty.nominal.steer_motor.gear_ratio,
                        back_emf_per_torque_constant=points[1][1].back_emf / points[1][0]["torque_constant"])
    problem = _Problem(controller=controller, loops=loops, points=points, w_bar=w_bar, rate_max=rate_max,
                       ref_rate=ref_rate, offset=back_emf_offset(points, ref_rate), base=base,
                       family=family,
                       full_box=family.box(labels[1:]), delay=fx.delay)
    attempt, edot_bound = problem.attempt, problem.edot_bound
    for law_model in _models(controller, first, slope0, layer, multiples, usable=lambda tau: edot_bound(tau) > 0):
        got = attempt(law_model)
        if got is not None:
            return got
    return SampledCertificate(verdict=Verdict.UNDECIDED, band=float("nan"), sector=sector_dict(first()), region={},
                              witness=None, method="neither S1 (invariant ellipsoid) nor S2 (ℓ1 small gain) for the "
                                                   "sector intervals tried", **base)


@dataclass(frozen=True, slots=True, kw_only=True)
class _Problem:
    """What :func:`certify_sampled` tries each law model against: the plant points' loops and the limits."""

    controller: SteerController
    loops: list[SampledLoop]
    points: list[tuple[dict[str, Any], AxisParams]]
    w_bar: float  # [N·m]
    rate_max: float  # ω_max [rad/s]
    ref_rate: float  # |ω_d| max [rad/s]
    offset: float  # τ_b [N·m]
    base: dict[str, Any]
    cache: dict[str, Any] = dataclasses.field(default_factory=dict)  # what is built once, when first needed
    family: AxisFamily  # the axes of the box (:mod:`.box`)
    full_box: ParamBox  # the declared box in the coordinates of :mod:`.box`
    delay: bool  # Effects.delay

    @property
    def between(self) -> list[BetweenRows]:
        """The rows between samples of each plant point (:mod:`.between`); not built where the whole box holds."""
        if "between" not in self.cache:
            kc = self.controller.actuator.motor.current_loop_bandwidth
            self.cache["between"] = [between_rows(loop, current_loop_bandwidth=kc) for loop in self.loops]
        return cast(list[BetweenRows], self.cache["between"])

    def loop_at(self, q: tuple[float, ...]) -> SampledLoop:
        """The exact ZOH loop of the plant point q of :mod:`.box` (no disturbance columns yet)."""
        ctl = self.controller
        return discretise(self.family.axis(q), period=ctl.control_period, lambda_=ctl.lambda_, delay=self.delay,
                          integral_gain=ctl.integral_gain, input_scale=_integral_scale(ctl))

    def box_s1(self, model: _Model, rows, limits: dict[str, float], torque: float) -> BoxProof | None:
        """S1 on the whole box (Lemma S1-box, :mod:`.lmi_box`), searched from its fastest and slowest corners."""
        kc = self.controller.actuator.motor.current_loop_bandwidth
        fam, period = self.family, self.controller.control_period
        corners = self.full_box.vertices()
        speed = [fam.axis(q).torque_per_amp / (fam.axis(q).inertia * fam.axis(q).resistance) for q in corners]
        first = [q for q, v in zip(corners, speed, strict=True) if v in (max(speed), min(speed))]
        return box_invariance(self.full_box, make_loop=self.loop_at,
                              make_rows=lambda loop: between_rows(loop, current_loop_bandwidth=kc),
                              make_remainder=lambda b: remainder(fam, b, period=period, current_loop_bandwidth=kc),
                              first=first, kappas=model.kappas, rows=rows, w_bar=self.w_bar, nu_bar=model.nu_bar,
                              limits=limits, torque_max=torque, margin=BOX_MARGIN, max_boxes=BOX_BUDGET,
                              memo=_box_memo((fam, self.full_box, period, self.controller.lambda_, self.delay,
                                              self.controller.integral_gain, _integral_scale(self.controller), kc)))

    def edot_bound(self, torque_max: float) -> float:
        """|ė| allowed [rad/s] (:func:`edot_allowance`)."""
        return edot_allowance(self.controller, torque_max, rate_max=self.rate_max, reference_rate=self.ref_rate)

    def attempt(self, law_model: _Model) -> SampledCertificate | None:
        """``holds`` by S1, else by S2, for the law model (τ_b added to its ν̄), or None."""
        motor, loops, ctl = self.controller.actuator.motor, self.loops, self.controller
        model = dataclasses.replace(law_model, nu_bar=law_model.nu_bar + self.offset,
                                    described={**law_model.described, "back_emf_offset_n_m": self.offset})
        edot_limit = self.edot_bound(model.torque_max)
        if edot_limit <= 0 or model.alpha <= 0:
            return None
        rows = _rows(ctl, loops[0], model.s_max, edot_limit, motor.current_limit)
        assumed = {"steer_rate_max_rad_per_s": self.rate_max, "reference_rate_max_rad_per_s": self.ref_rate,
                   "current_limit_a": motor.current_limit, "command_limit_v": motor.command_limit,
                   "disturbance_n_m": self.w_bar}
        limits = {"edot": self.rate_max - self.ref_rate, "i": motor.current_limit, "limiter": motor.current_limit}
        torque = model.torque_max + self.offset
        whole = self.box_s1(model, rows, limits, torque)
        if whole is not None:
            plant_box = {"coverage": "whole box", "sub_boxes": len(whole.boxes), "box": self.full_box.describe(),
                         "search_margin": BOX_MARGIN, "largest_gain": max(whole.gains), "held_torque_max_n_m": torque}
            return SampledCertificate(verdict=Verdict.HOLDS, band=whole.invariance.band, sector=model.described,
                                      region={**region_of(whole.invariance, assumed, self.ref_rate, lam=ctl.lambda_,
                                                          names=loops[0].names), "plant_box": plant_box},
                                      witness=None,
                                      method=f"{model.kind} + S1: common quadratic invariant ellipsoid (SDP, verified "
                                             f"with numpy) on the whole box ({len(whole.boxes)} sub-boxes, Lemma H)",
                                      **self.base)
        more = sample_bounds(self.between, limits, kappas=model.kappas, c=loops[0].c, nu_bar=model.nu_bar,
                             torque_max=torque, w_bar=self.w_bar)
        inv = _invariance(loops, model.kappas, model.nu_bar, rows, self.w_bar, _extremes(self.points), more)
        if inv is not None:
            return SampledCertificate(verdict=Verdict.HOLDS, band=inv.band, sector=model.described,
                                      region={**region_of(inv, assumed, self.ref_rate, lam=ctl.lambda_,
                                                          names=loops[0].names), "plant_box": _VERTICES},
                                      witness=None,
                                      method=f"{model.kind} + S1: common quadratic invariant ellipsoid (SDP, "
                                             "verified with numpy) over the plant vertices", **self.base)
        centre = 0.5 * sum(model.kappas)
        point_rows = [PointRows(r.x + centre * np.outer(r.b, loops[0].c),
                                r.reduced(limits, torque_max=torque, w_bar=self.w_bar) - np.abs(r.b) * model.nu_bar,
                                np.abs(r.b)) for r in self.between]
        first = _extremes(self.points)  # where a model fails soonest: the same bound in any order (max over points)
        order = first + [j for j in range(len(loops)) if j not in first]
        peak = _peak([loops[j] for j in order], model, rows, self.w_bar, [point_rows[j] for j in order])
        if peak is not None:
            return SampledCertificate(verdict=Verdict.HOLDS, band=peak.band, sector=model.described,
                                      region={**peak_region(peak, assumed, self.ref_rate, lam=ctl.lambda_,
                                                            names=loops[0].names), "plant_box": _VERTICES},
                                      witness=None,
                                      method=f"{model.kind} + S2: ℓ1 small gain about the sector's centre "
                                             f"(loop gain {peak.loop_gain:.3g}) over the plant vertices", **self.base)
        return None


def _peak(loops: list[SampledLoop], model: _Model, rows, w_bar: float, point_rows: list[PointRows]) -> PeakBound | None:
    """Condition S2, its initial box shaped like the ultimate bounds (:func:`.peak.peak_bound`'s default)."""
    got = peak_bound(loops, kappas=model.kappas, rows=rows, w_bar=w_bar, nu_bar=model.nu_bar, point_rows=point_rows)
    return got if got.proven else None


def _extremes(points: list[tuple[dict[str, Any], AxisParams]]) -> list[int]:
    """Indices of the nominal point and of the fastest and slowest axes (k/(Mω R) largest, smallest), c low and high."""
    speed = [ax.torque_per_amp / (ax.inertia * ax.resistance) for _, ax in points[1:]]
    fast, slow = max(speed), min(speed)
    return [0] + [i + 1 for i, x in enumerate(speed) if x in (fast, slow)]


def _invariance(loops: list[SampledLoop], kappas: tuple[float, float], nu_bar: float, rows,
                w_bar: float, extreme_points: list[int], more_rows) -> Invariance | None:
    """Search P on a few extreme plant points, verify on all; add the points it fails at and search again.

    A P infeasible on a subset of the plant points is infeasible on all of them: no search on the full set then.
    """
    chosen = list(extreme_points)  # nominal, fastest and slowest (c low, high)
    for _ in range(_CUTS):
        inv = invariance([loops[i] for i in chosen], kappas=kappas, rows=rows, w_bar=w_bar, nu_bar=nu_bar,
                         more_rows=more_rows)
        if inv is None:
            return None
        failing = [i for i, loop in enumerate(loops) if i not in chosen
                   and not check([loop], inv, kappas=kappas, rows=rows, w_bar=w_bar, nu_bar=nu_bar).proven]
        if not failing:
            return check(loops, inv, kappas=kappas, rows=rows, w_bar=w_bar, nu_bar=nu_bar, more_rows=more_rows)
        chosen += failing
    return invariance(loops, kappas=kappas, rows=rows, w_bar=w_bar, nu_bar=nu_bar, more_rows=more_rows)


#: Rounds of adding the plant points a P fails at before the search runs on all of them.
_CUTS = 3


@dataclass(frozen=True, slots=True)
class _Model:
    """The law on the region as gains and a bounded torque: what the LMI is solved for."""

    kind: str
    kappas: tuple[float, float]  # sector ends α, β [N·m·s/rad]
    nu_bar: float  # [N·m]
    torque_max: float  # |τ| on the region [N·m]
    s_max: float  # Y [rad/s]
    alpha: float  # least gain [N·m·s/rad]
    described: dict[str, Any]


def _models(controller: SteerController, first: Callable[[], LawSector], slope0: float, layer: float,
            multiples: tuple[float, ...], *, usable: Callable[[float], bool]):
    """The law's sectors on |s̄| ≤ m·layer; for two-input laws first the clipped sectors of
    :data:`CLIPPED_SECTORS`, then the law's own (issue 23, fourth round: the ripple of a Table-1 law makes its
    own sector fail where a clipped one holds, and its branch and bound costs more than a clipped sector's).

    A model is only built where its torque bound (≥ |τ| and ≥ (τ/s̄)·Y at a grid of points and along the band's
    edges, :func:`~stablefuzzy.stability.slope.secant_floor`) is ``usable``. (Until issue 23's fourth round a
    clipped sector's branch and bound cost ≈ 3 s and was only run where S1 or S2 held with the least ν̄ it can
    have; with the slope bounds it costs ≈ 0.2 s, less than that attempt.)"""
    def law_sectors():
        for m in multiples:
            if controller.law.n_inputs > 1:
                _, hi_k, tau_max = secant_floor(cast(FuzzyPDLaw, controller.law), m * layer)
                if not usable(max(tau_max, hi_k * m * layer)):
                    continue  # its torque bound β·Y + ν̄ ≥ this floor leaves no rate margin: no branch and bound
            sec = first() if m == multiples[0] else law_sector(controller.law, s_max=m * layer)
            yield _Model("sector", (sec.alpha, sec.beta), sec.band_torque, sec.beta * sec.s_max + sec.band_torque,
                         sec.s_max, sec.alpha, sector_dict(sec))

    if controller.law.n_inputs == 1:
        yield from law_sectors()
        return
    law = cast(FuzzyPDLaw, controller.law)
    for m, (lo, hi) in CLIPPED_SECTORS:
        if not usable(hi * slope0 * m * layer):
            continue
        sec = clipped_sector(law, alpha=lo * slope0, beta=hi * slope0, s_max=m * layer)
        yield _Model("clipped sector (ripple as ν)", (sec.alpha, sec.beta), sec.band_torque,
                     sec.beta * sec.s_max + sec.band_torque, sec.s_max, sec.alpha, sector_dict(sec))
    yield from law_sectors()  # a Table-1 law's ripple rarely leaves its own sector usable: tried last
