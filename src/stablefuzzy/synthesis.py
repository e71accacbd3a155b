"""Automatic synthesis: SMC → stable fuzzy SMC (eq. (10)-(12)) → stable fuzzy PD / P(I+D) (eq. (13)-(14)).

Both syntheses place the output membership centres so that the fuzzy law dominates the SMC law it comes from
with a requested relative margin, |τ_fuzzy| ≥ (1 + margin)|τ_smc|, while staying tight, and return the law
with its (sound) certificate from :mod:`stablefuzzy.stability`.

Method (both). The crisp output is G·u, where the shape u depends only on the *normalised* output centres
c₁ < … < c_h = 1 (odd symmetric design) and G scales it exactly. So the synthesis (1) chooses the shape that
makes the ratio ρ = |τ_fuzzy|/|τ_smc| as flat as possible — it minimises max ρ / min ρ on a dense grid
(max taken outside a small neighbourhood of 0, min everywhere), over c parametrised by positive increments
(Nelder–Mead on their logarithms, started from the SMC law sampled at the input peaks); then (2) sets G so
that min ρ = 1 + margin exactly; then (3) certifies soundly. If the certificate finds a lower margin than the
grid did (a dip between grid points), G is raised by the missing factor and the certificate repeated.

Why not simply put each centre at (1 + margin)·τ_smc of its input peak: with min–max–centroid inference the
small-signal gain near s̄ = 0 depends on how far the PS term reaches beyond Z, i.e. on the *spacing* of the
output centres; centres following a saturated SMC law crowd together and the gain at zero collapses.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.controllers.wiring import Wiring
from stablefuzzy.errors import ParameterError, SynthesisError
from stablefuzzy.fuzzy._moving import MovingOutputs
from stablefuzzy.fuzzy.partitions import (
    STANDARD_TERM_NAMES,
    dense_partition,
    partition_from_centres,
)
from stablefuzzy.fuzzy.rules import Rule, diagonal_rule_table, rules_from_table
from stablefuzzy.fuzzy.system import FuzzySystem
from stablefuzzy.stability import Certificate, Verdict, certify_fpd, certify_fsmc

_Law = TypeVar("_Law", FuzzySMCLaw, FuzzyPDLaw)

__all__ = ["SynthesisResult", "check_margin", "fpd_law", "fsmc_law", "input_peaks", "output_centres", "prove_margin",
           "synthesize_fpd", "synthesize_fsmc"]


@dataclass(frozen=True, slots=True)
class SynthesisResult:
    """A synthesised fuzzy law with its certificate and how tight it is.

    Attributes
    ----------
    law : FuzzySMCLaw or FuzzyPDLaw
        The synthesised law.
    certificate : Certificate
        Its stability certificate (eq. (12) or (14)).
    margin : float
        The margin requested [-].
    max_ratio : float
        Largest |τ_fuzzy|/|τ_smc| found densely outside the neighbourhood of 0 (``tight_from``) [-].
    slack : float
        ``max_ratio − (1 + margin)`` [-].
    tight_from : float
        |s̄| [rad/s] (fuzzy SMC) or |ŝ| [-] (fuzzy PD) from which ``max_ratio`` is measured.
    iterations : int
        Fixed-point iterations used.
    """

    law: Any
    certificate: Certificate
    margin: float
    max_ratio: float
    slack: float
    tight_from: float
    iterations: int


def _names(n: int) -> tuple[str, ...] | None:
    return STANDARD_TERM_NAMES.get(n)


_GAP_FLOOR = 0.1  # relative floor of every gap between output centres: no lopsided, crowded terms


def _shape(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Normalised positive centres from log-increments: strictly increasing, the last equal to 1."""
    c = np.cumsum(np.exp(theta - theta.max()) + _GAP_FLOOR)  # every gap ≥ _GAP_FLOOR of the largest
    return c / c[-1]


def _odd_centres(c_pos: NDArray[np.float64]) -> NDArray[np.float64]:
    """The output centres (−c_h, …, −c₁, 0, c₁, …, c_h) of the positive ones."""
    return np.concatenate((-c_pos[::-1], [0.0], c_pos))


def _odd_partition(c_pos: NDArray[np.float64], names: tuple[str, ...] | None):
    return partition_from_centres("tau", _odd_centres(c_pos), range=(-1.0, 1.0), names=names)


def _torque_at(parts: FuzzySystem, x: NDArray[np.float64], law_torque: Callable[[NDArray[np.float64]], NDArray]):
    """c_pos ↦ the torque at the inputs ``x`` of the law with output scale 1 and output centres c_pos:
    ``law_torque(c_pos)`` (the law built from ``parts``, :func:`_law_from`), bit for bit, from the kernel's arrays
    alone where they suffice (:class:`~stablefuzzy.fuzzy._moving.MovingOutputs`; a scale of 1 multiplies by 1)."""
    moving = MovingOutputs(parts, x)

    def torque(c_pos: NDArray[np.float64]) -> NDArray:
        out = moving((_odd_centres(c_pos),))
        return law_torque(c_pos) if out is None else out[:, 0]

    return torque


def _input_partition(name: str, n: int, spacing: float, input_peaks: ArrayLike | None,
                     names: tuple[str, ...] | None):
    """``dense_partition(n, spacing)`` on [−1, 1], or the odd partition with the given positive peaks
    (0 < p₁ < … < p_h = 1, h = (n − 1)/2)."""
    if input_peaks is None:
        return dense_partition(name, n, (-1.0, 1.0), spacing=spacing, names=names)
    p = np.asarray(input_peaks, dtype=np.float64).ravel()
    if p.size != n // 2 or p[-1] != 1.0 or p[0] <= 0.0:
        raise ParameterError(f"variable {name!r}: input_peaks must be {n // 2} increasing values in (0, 1] ending "
                             f"at 1.0, got {p.tolist()}")
    return partition_from_centres(name, np.concatenate((-p[::-1], [0.0], p)), range=(-1.0, 1.0), names=names)


def fsmc_law(
    output_centres: ArrayLike, *, spacing: float = 1.0, input_scale: float, output_scale: float,
    design_margin: float = 0.0, input_peaks: ArrayLike | None = None,
) -> FuzzySMCLaw:
    """The fuzzy SMC law with the given positive normalised output centres (0 < c₁ < … < c_h = 1).

    n = 2h + 1 terms per variable; input partition ``dense_partition(n, spacing)`` on [−1, 1], or the one with
    the positive peaks ``input_peaks`` (0 < p₁ < … < p_h = 1, mirrored; e.g. a tuner's, :mod:`stablefuzzy.tuning`);
    odd output; ``design_margin`` the margin of eq. (12) it was designed for.
    """
    c_pos = np.asarray(output_centres, dtype=np.float64)
    return _law_from(FuzzySMCLaw, _fsmc_parts(2 * c_pos.size + 1, spacing, input_peaks), c_pos,
                     input_scale=input_scale, output_scale=output_scale, design_margin=design_margin)


def _fsmc_parts(n: int, spacing: float, input_peaks: ArrayLike | None) -> FuzzySystem:
    """What a fuzzy SMC law's output centres do not change (its input partition and its n rules), as the system
    with evenly spaced output centres whose outputs :func:`_law_from` replaces."""
    names, h = _names(n), (n - 1) // 2
    rules = tuple(Rule(antecedent=(k,), consequent=(k,)) for k in range(n))
    return FuzzySystem((_input_partition("s_bar", n, spacing, input_peaks, names),),
                       (_odd_partition(np.arange(1, h + 1) / h, names),), rules, name="fsmc")


def fpd_law(
    output_centres: ArrayLike,
    *,
    spacing: float = 1.0,
    input_scale: float,
    output_scale: float,
    names: tuple[str, str] = ("edot", "e"),
    design_margin: float = 0.0,
    wiring: Wiring | None = None,
    input_peaks: ArrayLike | None = None,
) -> FuzzyPDLaw:
    """The Table-1 fuzzy PD law with the given positive normalised output centres (see :func:`fsmc_law`, also for
    ``input_peaks``, shared by both inputs); ``wiring`` :data:`~stablefuzzy.controllers.wiring.PI_D` makes it the
    P(I+D)'s (default: the fuzzy PD's)."""
    c_pos = np.asarray(output_centres, dtype=np.float64)
    return _law_from(FuzzyPDLaw, _fpd_parts(2 * c_pos.size + 1, spacing, input_peaks, names), c_pos,
                     input_scale=input_scale, output_scale=output_scale, design_margin=design_margin, wiring=wiring)


def _fpd_parts(n: int, spacing: float, input_peaks: ArrayLike | None, names: tuple[str, str]) -> FuzzySystem:
    """What a Table-1 law's output centres do not change (its two input partitions and its n × n rules), as the
    system with evenly spaced output centres whose outputs :func:`_law_from` replaces."""
    term_names, h = _names(n), (n - 1) // 2
    return FuzzySystem((_input_partition(names[0], n, spacing, input_peaks, term_names),
                        _input_partition(names[1], n, spacing, input_peaks, term_names)),
                       (_odd_partition(np.arange(1, h + 1) / h, term_names),), rules_from_table(diagonal_rule_table(n)),
                       name="fpd")


def _law_from(kind: type[_Law], parts: FuzzySystem, c_pos: NDArray[np.float64], *, input_scale: float,
              output_scale: float, design_margin: float, **options: Any) -> _Law:
    """The law of ``kind`` (:func:`fsmc_law`, :func:`fpd_law`) from its parts (:func:`_fsmc_parts`,
    :func:`_fpd_parts`; built once where only the output centres move: the inputs and rules are neither checked
    nor compiled again, :meth:`~stablefuzzy.fuzzy.system.FuzzySystem.with_outputs`)."""
    system = parts.with_outputs((_odd_partition(c_pos, _names(2 * c_pos.size + 1)),))
    return kind(system=system, input_scale=float(input_scale), output_scale=float(output_scale),
                design_margin=float(design_margin), **options)


def output_centres(law: FuzzySMCLaw | FuzzyPDLaw) -> NDArray[np.float64]:
    """The positive normalised output centres of a synthesised law (what :func:`fsmc_law` / :func:`fpd_law` take)."""
    var = law.system.outputs[0]
    peaks = np.array([t.mf.peak for t in var.terms])
    return peaks[var.n_terms // 2 + 1 :]


def input_peaks(law: FuzzySMCLaw | FuzzyPDLaw) -> NDArray[np.float64]:
    """The positive peaks of a law's (first) input partition on [−1, 1] (what ``input_peaks=`` takes)."""
    var = law.system.inputs[0]
    peaks = np.array([t.mf.peak for t in var.terms])
    return peaks[var.n_terms // 2 + 1 :]


def _optimise_shape(ratio_of, theta0: NDArray[np.float64], max_evaluations: int):
    """Minimise log(max ρ / min ρ) over the log-increments; returns (theta, min ρ, max ρ) for scale 1."""

    def spread(theta: NDArray[np.float64]) -> float:
        r_min, r_max = ratio_of(_shape(theta))
        return float(np.log(r_max / r_min)) if r_min > 0 else 1e6

    from scipy.optimize import minimize  # deferred: `import stablefuzzy` must not load scipy.optimize

    res = minimize(spread, theta0, method="Nelder-Mead",
                   options={"maxfev": max_evaluations, "xatol": 1e-4, "fatol": 1e-6})
    theta = res.x if res.fun <= spread(theta0) else theta0
    return theta, res.nfev


def _initial_theta(targets: NDArray[np.float64]) -> NDArray[np.float64]:
    inc = np.diff(np.concatenate(([0.0], targets)))
    floor = 0.05 * targets[-1] / targets.size  # keep every gap open (see the module docstring)
    return np.log(np.maximum(inc, floor))


#: The first fuzzy SMC aims the grid's least ratio at 1 + a tenth of the margin (``first_target``: a design knob,
#: :class:`~stablefuzzy.suite.DesignSpec`); the proof lifts the rest. (The fuzzy PD aims at the whole margin, and at
#: least at :data:`FPD_FIRST_FLOOR`: its ratio dips next to the origin band, and a lower first target leaves the
#: certificate of r ≥ 0 undecided within its box budget — at margin 0.02 it did.)
FIRST_TARGET = 0.1
#: The least relative margin the fuzzy PD's first design aims at [-].
FPD_FIRST_FLOOR = 0.05
#: Designs tried before :func:`prove_margin` gives up.
_PROVE_ATTEMPTS = 4
_LIFT = 1.0 + 1e-9  # each lift overshoots by 1e-9: the scaled bounds are then ≥ the margin despite rounding


def prove_margin(law_at, certify_at, scale: float, margin: float, who: str):
    """The law at the smallest tried output scale whose certificate *proves* r ≥ ``margin`` (issue 11).

    The relative margin r = sign(s̄)·τ_fuzzy/|τ_smc| − 1 (eq. (12)/(14)) scales exactly with the output scale:
    G → f·G maps r to f·(1 + r) − 1 at every point and every box's lower bound (whose enclosure is positive)
    likewise. So from a certificate of r ≥ 0 with proven lower bound L, the law scaled by
    f = (1 + margin)/(1 + L) has every certified box's bound ≥ margin; this is *verified* by certifying it with
    ``margin`` as the target (the same boxes then decide) — or, where the lifted law differs from the certified
    one only in its output scale, by mapping each box's bound of that very certificate (:meth:`Certificate.scaled
    <stablefuzzy.stability.Certificate.scaled>`: one branch and bound instead of two). A violated certificate (a dip
    below the target between grid points) lifts by the least margin seen instead.

    Parameters
    ----------
    law_at : callable
        ``law_at(scale)`` → the law with output scale ``scale`` [N·m].
    certify_at : callable
        ``certify_at(law, target)`` → its certificate of r ≥ target.
    scale : float
        The first output scale tried [N·m].
    margin : float
        The margin that must be proven [-].
    who : str
        The synthesis, for the error message.

    Raises
    ------
    SynthesisError
        No proof after :data:`_PROVE_ATTEMPTS` designs, or an undecided certificate (budget exhausted).
    """
    target = 0.0
    for _ in range(_PROVE_ATTEMPTS):
        law = law_at(scale)
        cert = certify_at(law, target)
        if cert.holds and cert.certified_lower_bound >= margin:
            return law, cert
        if cert.verdict is Verdict.UNDECIDED:
            break
        reached = cert.certified_lower_bound if cert.holds else cert.min_margin
        factor = (1.0 + margin) / (1.0 + reached) * _LIFT
        scale *= factor
        target = margin
        if cert.holds and _rescaled_only(law, lifted := law_at(scale)):
            return lifted, cert.scaled(factor, margin=margin)  # the same boxes prove it (Certificate.scaled)
    raise SynthesisError(f"{who}: could not prove the margin {margin:g} (last certificate {cert.verdict.value}, "
                         f"proven lower bound {cert.certified_lower_bound:.3g}, least seen {cert.min_margin:.3g}, "
                         f"output scale {scale:.4g} N·m)")


def _rescaled_only(law: object, other: object) -> bool:
    """``other`` is ``law`` with only its output scale changed (the same fuzzy system, input scale, wiring)."""
    return (type(law) is type(other) and isinstance(law, (FuzzySMCLaw, FuzzyPDLaw))
            and dataclasses.replace(law, output_scale=other.output_scale) == other)  # type: ignore[attr-defined]


def check_margin(smc: SwitchingLaw, margin: float, torque_limit: float | None, who: str) -> None:
    """Refuse, before any work, a margin that is not a finite number ≥ 0 or that the actuator cannot deliver.

    A synthesised law promises |τ_fuzzy| ≥ (1 + margin)|τ_smc|; at the layer's edge |s̄| = Φ that is
    (1 + margin)(K₁ + K₂Φ). Above ``torque_limit`` [N·m] (the actuator's capacity) it is delivered nowhere
    beyond the boundary layer.

    Raises
    ------
    ParameterError
        Naming the margin, the torque it demands and the limit.
    """
    if not (math.isfinite(margin) and margin >= 0):
        raise ParameterError(f"{who}: margin must be a finite number ≥ 0, got {margin}")
    if torque_limit is None:
        return
    edge = float(smc.torque(smc.boundary_layer))
    if (1.0 + margin) * edge > torque_limit:
        raise ParameterError(f"{who}: margin = {margin:g} needs (1 + margin)·τ_smc(Φ) = {(1.0 + margin) * edge:.4g} "
                             f"N·m, above the actuator's torque_limit = {torque_limit:.4g} N·m (margin at most "
                             f"{torque_limit / edge - 1.0:.3g})")


def synthesize_fsmc(
    smc: SwitchingLaw,
    *,
    domain: float,
    n_terms: int = 9,
    spacing: float = 1.0,
    margin: float = 0.05,
    samples: int = 2049,
    max_evaluations: int = 600,
    torque_limit: float | None = None,
    first_target: float = FIRST_TARGET,
) -> SynthesisResult:
    """Fuzzy SMC that satisfies eq. (12) with ``margin`` on |s̄| ≤ ``domain``.

    Parameters
    ----------
    smc : SwitchingLaw
        The SMC law to fuzzify.
    domain : float
        s̄ range of the fuzzy input, N [rad/s]: the certificate covers |s̄| ≤ N (inputs saturate beyond).
    n_terms : int
        Odd number of terms per variable (9: NVL … PVL).
    spacing : float
        Exponent of :func:`~stablefuzzy.fuzzy.partitions.dense_partition` (> 1 packs terms near zero) [-].
    margin : float
        Requested relative margin ≥ 0 [-].
    samples : int
        Grid of s̄ in (0, N] for the shape optimisation (geometric near 0, uniform beyond).
    max_evaluations : int
        Budget of the shape optimisation (Nelder–Mead function evaluations).
    torque_limit : float, optional
        The actuator's torque capacity [N·m]: a margin it cannot deliver is refused before any work
        (:func:`check_margin`; :func:`~stablefuzzy.suite.design_controllers` passes the nominal motor's).
    first_target : float
        The first design's output scale puts the grid's least ratio at 1 + first_target·margin [-], in (0, 1]:
        the proof (:func:`prove_margin`) lifts the law to the margin from there, so a lower first target ends nearer
        the margin (a design knob; the claims are judged across it, issue 22).
    """
    if not 0.0 < first_target <= 1.0:
        raise ParameterError(f"synthesize_fsmc: first_target = {first_target!r}: must be in (0, 1]")
    if n_terms < 3 or n_terms % 2 == 0:
        raise ParameterError(f"synthesize_fsmc: n_terms must be odd and ≥ 3, got {n_terms}")
    check_margin(smc, margin, torque_limit, "synthesize_fsmc")
    domain, spacing = float(domain), float(spacing)
    parts = _fsmc_parts(n_terms, spacing, None)
    s, tau, outer, tight_from = _fsmc_grid(smc, domain, parts, samples)

    def law_for(c_pos: NDArray[np.float64], scale: float) -> FuzzySMCLaw:
        return _law_from(FuzzySMCLaw, parts, c_pos, input_scale=domain, output_scale=scale, design_margin=margin)

    c_pos, n_eval = _fsmc_shape(smc, domain, n_terms, spacing, samples, max_evaluations)
    r_min = float((law_for(c_pos, 1.0).torque(s) / tau).min())
    law, cert = prove_margin(lambda scale: law_for(c_pos, scale),
                       lambda law, m: certify_fsmc(smc, law, domain=domain, margin=m),
                       (1.0 + first_target * margin) / r_min, margin, "synthesize_fsmc")
    r = law.torque(s) / tau
    max_ratio = float(r[outer].max())
    return SynthesisResult(law, cert, margin, max_ratio, max_ratio - (1 + margin), tight_from, n_eval)


def _fsmc_grid(smc: SwitchingLaw, domain: float, parts: FuzzySystem, samples: int):
    """The fuzzy SMC's design grid of s̄ in (0, N] (:func:`synthesize_fsmc`; ``parts``: :func:`_fsmc_parts`): s̄,
    τ_smc(s̄), s̄ ≥ the first input peak (where the largest ratio is measured) and that peak [rad/s]."""
    terms = parts.inputs[0].terms
    tight_from = float(terms[len(terms) // 2 + 1].mf.peak * domain)
    kink = [smc.boundary_layer] if smc.boundary_layer < domain else []  # where the ratio is least
    s = np.unique(np.concatenate((np.geomspace(1e-4 * tight_from, tight_from, samples // 4),
                                  np.linspace(tight_from, domain, samples), kink)))
    return s, smc.torque(s), s >= tight_from, tight_from


# The shape optimisations are memoised per process: the objective reads neither the margin nor the first target,
# so the design grid's fuzzy SMCs (and fuzzy PDs) that differ only there share one optimisation — the same
# centres and evaluation count as their own (a test compares with a fresh optimisation).
@functools.lru_cache(maxsize=16)
def _fsmc_shape(smc: SwitchingLaw, domain: float, n_terms: int, spacing: float, samples: int,
                max_evaluations: int) -> tuple[NDArray[np.float64], int]:
    """The fuzzy SMC's output centres minimising the spread of its ratio to the SMC (:func:`_optimise_shape`),
    and the objective's evaluations."""
    parts = _fsmc_parts(n_terms, spacing, None)
    s, tau, outer, _ = _fsmc_grid(smc, domain, parts, samples)
    law_torque = lambda c_pos: _law_from(FuzzySMCLaw, parts, c_pos, input_scale=domain, output_scale=1.0,  # noqa: E731
                                         design_margin=0.0).torque(s)
    torque_at = _torque_at(parts, s.reshape(-1, 1) / domain, law_torque)

    def ratio_of(c_pos: NDArray[np.float64]) -> tuple[float, float]:
        r = torque_at(c_pos) / tau
        return float(r.min()), float(r[outer].max())

    peaks = np.array([t.mf.peak for t in parts.inputs[0].terms]) * domain
    theta, n_eval = _optimise_shape(ratio_of, _initial_theta(smc.torque(peaks[n_terms // 2 + 1 :])), max_evaluations)
    c_pos = _shape(theta)
    c_pos.flags.writeable = False  # shared by the syntheses of this process
    return c_pos, n_eval


def synthesize_fpd(
    smc: SwitchingLaw,
    *,
    n_terms: int = 9,
    spacing: float = 1.0,
    margin: float = 0.05,
    input_scale: float | None = None,
    grid: int = 121,
    max_evaluations: int = 400,
    names: tuple[str, str] = ("edot", "e"),
    torque_limit: float | None = None,
    wiring: Wiring | None = None,
) -> SynthesisResult:
    """Table-1 fuzzy PD (or P(I+D)) that satisfies eq. (14) with ``margin`` on its input box [−1, 1]².

    Parameters
    ----------
    smc : SwitchingLaw
        The SMC law (through the fuzzy SMC) it is derived from.
    n_terms : int
        Odd number of terms per variable (9 × 9 rules as Table 1; 7 × 7 supported).
    spacing : float
        Exponent of the input partitions (> 1 packs terms near zero) [-].
    margin : float
        Requested relative margin ≥ 0 [-].
    input_scale : float, optional
        N_s of eq. (13) [rad/s]; default Φ / (first input peak), so that the Z → PS transition of ŝ spans the
        SMC's boundary layer.
    grid : int
        Points per axis of the dense grid of the shape optimisation.
    max_evaluations : int
        Budget of the shape optimisation (Nelder–Mead function evaluations).
    names : (str, str)
        Input names (``("edot", "e")`` for the fuzzy PD, ``("e", "edot_plus_integral")`` for the P(I+D)).
    torque_limit : float, optional
        The actuator's torque capacity [N·m] (see :func:`synthesize_fsmc`).
    wiring : Wiring, optional
        The law's inputs (:mod:`stablefuzzy.controllers.wiring`): ``PI_D`` for the P(I+D); default the fuzzy PD's.
    """
    if n_terms < 3 or n_terms % 2 == 0:
        raise ParameterError(f"synthesize_fpd: n_terms must be odd and ≥ 3, got {n_terms}")
    check_margin(smc, margin, torque_limit, "synthesize_fpd")
    spacing = float(spacing)
    parts = _fpd_parts(n_terms, spacing, None, names)
    ns, x, tau, outer, tight_from = _fpd_grid(smc, parts, input_scale, grid)

    def law_for(c_pos: NDArray[np.float64], scale: float) -> FuzzyPDLaw:
        return _law_from(FuzzyPDLaw, parts, c_pos, input_scale=ns, output_scale=scale, design_margin=margin,
                         wiring=wiring)

    c_pos, n_eval = _fpd_shape(smc, n_terms, spacing, input_scale, grid, names, max_evaluations)
    r_min = float((law_for(c_pos, 1.0).torque(x) / tau).min())
    law, cert = prove_margin(lambda scale: law_for(c_pos, scale),
                       lambda law, m: certify_fpd(smc, law, margin=m),
                       (1.0 + max(margin, FPD_FIRST_FLOOR)) / r_min, margin, "synthesize_fpd")
    r = law.torque(x) / tau
    max_ratio = float(r[outer].max())
    return SynthesisResult(law, cert, margin, max_ratio, max_ratio - (1 + margin), tight_from, n_eval)


def _fpd_grid(smc: SwitchingLaw, parts: FuzzySystem, input_scale: float | None, grid: int):
    """The Table-1 law's design grid (:func:`synthesize_fpd`; ``parts``: :func:`_fpd_parts`): N_s, the grid's
    inputs (x₁ ≥ x₂, ŝ > 0), τ_smc(N_s ŝ), ŝ ≥ the first input peak and that peak [-]."""
    terms = parts.inputs[0].terms
    peak = terms[len(terms) // 2 + 1].mf.peak
    ns = float(smc.boundary_layer / peak) if input_scale is None else float(input_scale)
    g = np.linspace(-1.0, 1.0, grid)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    # Both inputs share one partition and Table 1 is symmetric, so u(x₁, x₂) = u(x₂, x₁): half the grid.
    x = x[(x.sum(axis=1) > 1e-9) & (x[:, 0] >= x[:, 1])]
    s_hat = x.sum(axis=1)
    return ns, x, smc.torque(ns * s_hat), s_hat >= peak, float(peak)


@functools.lru_cache(maxsize=16)  # per process, as :func:`_fsmc_shape`
def _fpd_shape(smc: SwitchingLaw, n_terms: int, spacing: float, input_scale: float | None, grid: int,
               names: tuple[str, str], max_evaluations: int) -> tuple[NDArray[np.float64], int]:
    """The Table-1 law's output centres minimising the spread of its ratio to the SMC, and the evaluations."""
    parts = _fpd_parts(n_terms, spacing, None, names)
    ns, x, tau, outer, _ = _fpd_grid(smc, parts, input_scale, grid)
    law_torque = lambda c_pos: _law_from(FuzzyPDLaw, parts, c_pos, input_scale=ns, output_scale=1.0,  # noqa: E731
                                         design_margin=0.0).torque(x)
    torque_at = _torque_at(parts, x, law_torque)

    def ratio_of(c_pos: NDArray[np.float64]) -> tuple[float, float]:
        r = torque_at(c_pos) / tau
        return float(r.min()), float(r[outer].max())

    peaks = np.array([t.mf.peak for t in parts.inputs[0].terms])
    s_of = np.concatenate((peaks[n_terms // 2 + 1 : -1], [2.0]))  # output term k stands for ŝ = peak k; the last 2
    theta, n_eval = _optimise_shape(ratio_of, _initial_theta(smc.torque(ns * s_of)), max_evaluations)
    c_pos = _shape(theta)
    c_pos.flags.writeable = False  # shared by the syntheses of this process
    return c_pos, n_eval
