"""Certified tuning (issue 26, item 3): search a law's design space; return only a fully certified design.

:func:`tune` searches the :class:`~.space.DesignSpace` of one law with scipy's ``differential_evolution``
(seeded, one process, ``polish=False``; the default design's point is in its first population) or, for an
honest comparison, with seeded uniform random search (``method="random"``) on the same budget. Each candidate
(:mod:`.objective`):

1. is built (valid by construction) with the output scale that meets the margin on a grid;
2. passes the cheap necessary filters — peak torque within the actuator's capacity, the friction-free ZOH loop's
   spectral radius < 1 at every plant point — or is rejected with a penalty cost;
3. is simulated on the seeded population (nominal + box draws) and costed; a chattering run (HF ≥ 0.3) is rejected;
4. only if it would become the incumbent (cost below the incumbent's): the full certificate — eq. (12)/(14) to the
   design margin (lifting the output scale once where the proof falls short, then re-simulated) and the
   sampled-data certificate of Theorem S; the candidate becomes the incumbent only if both hold.

So the design returned is always fully certified; with none, :class:`TuningError`. ``budget`` counts candidates
(simulations); ``certificates`` in the result counts the full certifications spent. With ``store`` (a JSON-lines
file), every evaluated candidate is appended as it is done and a rerun with the same arguments replays them from
the file (resume): the search is deterministic, so the same seed gives the same candidates, the same design and the
same bytes. The final incumbent is certified again when it came from the file (a store is not trusted as proof).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import differential_evolution

from stablefuzzy.errors import ParameterError, StableFuzzyError
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import ReferenceTrajectory, default_reference
from stablefuzzy.stability.sampled import (
    SampledCertificate,
    certify_sampled,
    edot_allowance,
    small_signal_radius,
    smallest_region,
)
from stablefuzzy.suite import DesignSpec, design_controllers
from stablefuzzy.synthesis import input_peaks, output_centres
from stablefuzzy.tuning.objective import (
    CHATTER_HF,
    HardGoals,
    candidate_law,
    population,
    region_torque,
    soft_goals,
    weighted_cost,
)
from stablefuzzy.tuning.space import Candidate, DesignSpace

__all__ = ["DEFAULT_WEIGHTS", "Evaluation", "TuningError", "TuningResult", "tune"]

#: The default objective: tracking RMS and voltage TV, equally weighted (each relative to the default design).
DEFAULT_WEIGHTS: Mapping[str, float] = {"rms_error_deg": 1.0, "voltage_tv_per_s": 1.0}
#: Cost of a rejected candidate: above any feasible one (a feasible cost is Σw × a ratio to the default).
_PENALTY = 1e6
_LIFT = 1.0 + 1e-9
#: The statuses of a fully certified candidate.
_CERTIFIED = ("incumbent", "front")


class TuningError(StableFuzzyError, RuntimeError):
    """No candidate of the budget was fully certified: nothing is returned (exit code 1 on the command line).

    ``history`` holds the candidates evaluated and ``certificates`` the full certifications spent."""

    def __init__(self, message: str, *, history: tuple[Evaluation, ...] = (), certificates: int = 0) -> None:
        super().__init__(message)
        self.history = history
        self.certificates = certificates


@dataclass(frozen=True, slots=True)
class Evaluation:
    """One candidate: its point, cost, status and goals (``status``: ``rejected: <goal>``, ``simulated`` (not
    better than the incumbent), ``incumbent`` — fully certified and best so far —, ``front`` — fully certified,
    not dominated, not the best cost (``front=True``) —, ``not certified: <why>`` or ``certified, not better
    after the lift``)."""

    x: tuple[float, ...]
    cost: float
    status: str
    goals: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> str:
        """One line of the store: x as exact hex floats."""
        return json.dumps({"x": [float(v).hex() for v in self.x], "cost": self.cost, "status": self.status,
                           "goals": dict(self.goals)}, sort_keys=True, allow_nan=True)

    @staticmethod
    def from_json(line: str) -> Evaluation | None:
        """The evaluation of a store line, or None when the line is not one (it is then recomputed)."""
        try:
            d = json.loads(line)
            return Evaluation(tuple(float.fromhex(v) for v in d["x"]), float(d["cost"]), str(d["status"]),
                              {str(k): float(v) for k, v in d["goals"].items()})
        except (ValueError, KeyError, TypeError, AttributeError):
            return None


@dataclass(frozen=True, slots=True)
class TuningResult:
    """The tuned, fully certified design and how it was found.

    Attributes
    ----------
    law_name : str
        ``fsmc``, ``fpd`` or ``fpid``.
    law : FuzzySMCLaw or FuzzyPDLaw
        The tuned law (its output scale the proven one).
    certificate : Certificate
        Its eq. (12)/(14) certificate (holds, proven lower bound ≥ the design margin).
    sampled : SampledCertificate
        Its sampled-data certificate (holds).
    goals, default_goals : Mapping
        Soft goals (population means) of the tuned and the default design; ``cost`` / ``default_cost`` their costs.
    evaluations, certificates : int
        Candidates evaluated and full certifications spent.
    history : tuple of Evaluation
        Every candidate, in order.
    front : tuple of Evaluation
        The certified designs no other certified one dominates in the weighted goals (with ``front=False``, the
        incumbents that remain undominated).
    """

    law_name: str
    law: Any
    certificate: Any
    sampled: SampledCertificate
    goals: Mapping[str, float]
    default_goals: Mapping[str, float]
    cost: float
    default_cost: float
    evaluations: int
    certificates: int
    method: str
    seed: int
    history: tuple[Evaluation, ...]
    front: tuple[Evaluation, ...] = ()


class _Budget(Exception):
    """Raised inside the optimiser's objective when the budget is spent."""


@dataclass(slots=True, kw_only=True)
class _Search:
    """The state of one tuning run (one process; nothing global)."""

    name: str
    space: DesignSpace
    uncertainty: ParameterUncertainty
    spec: DesignSpec
    effects: Effects | None
    weights: Mapping[str, float]
    plants: Any
    default_goals: Mapping[str, float]
    base: Any  # the default controller: the tuned ones are it with another law
    smc: Any
    domain: float  # the fuzzy SMC's N, the two-input laws' reference N₀ [rad/s]
    budget: int
    max_certificates: float  # stop once this many full certifications were spent (math.inf: no limit)
    reference: ReferenceTrajectory
    replay: dict[tuple[float, ...], Evaluation]
    store: Path | None
    progress: Callable[[int, int, float, str], None] | None
    history: list[Evaluation] = field(default_factory=list)
    best: tuple[float, Any, Any, Any, dict[str, float]] | None = None  # cost, law, eq. cert, sampled, goals
    best_from_store: NDArray[np.float64] | None = None
    default_law: Any = None
    last_cert: Any = None  # the eq. (12)/(14) certificate of the last lifted law (:func:`_proven`)
    default_x: tuple[float, ...] | None = None  # the point that stands for the hand design exactly (or None)
    front: bool = False
    archive: list[Evaluation] = field(default_factory=list)  # the certified designs (incumbents and front)
    certificates_done: int = 0  # full certifications the history stands for (replayed ones included)

    def controller(self, law: Any) -> Any:
        return dataclasses.replace(self.base, law=law)

    def law_at(self, x: NDArray[np.float64]) -> Any:
        if self.default_x is not None and np.allclose(x, self.default_x, rtol=0.0, atol=1e-12):
            return self.default_law  # the hand design itself (the optimiser's box mapping moves x0 by ulps)
        return candidate_law(self.space, self.space.decode(x), smc=self.smc, margin=self.spec.margin,
                             domain=self.domain)

    def simulate(self, law: Any) -> dict[str, float]:
        return soft_goals(self.controller(law), self.plants, self.reference,
                          control_period=self.spec.control_period,
                          voltage_limit=self.uncertainty.nominal.steer_motor.command_limit)

    def cheap(self, law: Any) -> HardGoals:
        ctl = self.controller(law)
        fx = Effects() if self.effects is None else self.effects
        env = self.spec.envelope
        rate_max = env.steer_rate_max if fx.rate_limit is None else min(env.steer_rate_max, fx.rate_limit.max_rate)

        def allowance(torque: float) -> float:
            return edot_allowance(ctl, torque, rate_max=rate_max, reference_rate=env.reference_rate_max)

        torque = 1.0 - allowance(region_torque(law, smallest_region(ctl))) / allowance(0.0)
        if not torque < 1.0:
            return HardGoals(torque=torque, small_signal=math.nan)
        return HardGoals(torque=torque, small_signal=small_signal_radius(ctl, uncertainty=self.uncertainty,
                                                                         envelope=env, effects=self.effects,
                                                                         speed=self.spec.speed))

    def __call__(self, x: NDArray[np.float64]) -> float:
        key = tuple(float(v) for v in x)
        if len(self.history) >= self.budget or self.certificates_done >= self.max_certificates:
            raise _Budget
        got = self.replay.get(key)
        if got is None:
            got = self.evaluate(np.asarray(key))
            if self.store is not None:
                _append(self.store, got.to_json())
        else:
            if got.status == "incumbent":
                self.best = (got.cost, None, None, None, dict(got.goals))
                self.best_from_store = np.asarray(key)
            if got.status in _CERTIFIED:
                self.archive.append(got)
        if got.status in _CERTIFIED or got.status.startswith(("not certified", "certified")):
            self.certificates_done += 1
        self.history.append(got)
        if self.progress is not None:
            self.progress(len(self.history), self.budget, math.inf if self.best is None else self.best[0], got.status)
        return got.cost

    def evaluate(self, x: NDArray[np.float64]) -> Evaluation:
        key = tuple(float(v) for v in x)
        law = self.law_at(x)
        hard = self.cheap(law)
        if not hard.met:
            failed = hard.failed() or "torque"
            return Evaluation(key, _PENALTY * (1.0 + min(getattr(hard, failed), 1e3)), f"rejected: {failed}",
                              {"torque": hard.torque, "small_signal": hard.small_signal})
        goals = self.simulate(law)
        hard = dataclasses.replace(hard, chatter=goals["hf_max"] / CHATTER_HF)
        if not hard.met or not math.isfinite(goals["rms_error_deg"]):
            return Evaluation(key, _PENALTY * 2.0, "rejected: chatter", goals)
        cost = weighted_cost(goals, self.default_goals, self.weights)
        if not self.leads(cost, goals):
            return Evaluation(key, cost, "simulated", goals)
        proven = self.certify(law, goals)
        if isinstance(proven, str):
            return Evaluation(key, cost + _PENALTY, f"not certified: {proven}", goals)
        law, cert, sampled, goals = proven
        cost = weighted_cost(goals, self.default_goals, self.weights)
        if not self.leads(cost, goals):  # the lift cost it the lead
            return Evaluation(key, cost, "certified, not better after the lift", goals)
        if self.best is not None and cost >= self.best[0]:  # on the certified front, not the best cost
            got = Evaluation(key, cost, "front", goals)
        else:
            self.best, self.best_from_store = (cost, law, cert, sampled, goals), None
            got = Evaluation(key, cost, "incumbent", goals)
        self.archive.append(got)
        return got

    def leads(self, cost: float, goals: Mapping[str, float]) -> bool:
        """Whether a simulated candidate earns a full certificate: a lower cost than the incumbent's or, with
        ``front``, not dominated (every weighted goal ≥, one >) by a design already certified."""
        if self.best is None or cost < self.best[0]:
            return True
        if not self.front:
            return False
        keys = [k for k, w in self.weights.items() if w > 0]
        return not any(all(e.goals[k] <= goals[k] for k in keys) for e in self.archive)

    def certify(self, law: Any, goals: dict[str, float]) -> tuple[Any, Any, SampledCertificate, dict[str, float]] | str:
        """The full certificate (module docstring, step 4): (law, eq. cert, sampled cert, goals) or why not.

        Theorem S first — the usual failure, and the cheaper one to find — then eq. (12)/(14) to the margin;
        where that proof falls short the law is lifted once and Theorem S is proven again for the lifted law.
        (Theorem S alone: the adversarial search that ``sampled_certificates`` adds where it does not hold only
        names the failure, and a candidate that fails is dropped whatever its name.)"""
        m = self.spec.margin
        for attempt in range(2):
            sampled = certify_sampled(self.controller(law), uncertainty=self.uncertainty,
                                      envelope=self.spec.envelope, effects=self.effects, speed=self.spec.speed)
            if not sampled.holds:
                return f"sampled-data {sampled.verdict}"
            if attempt == 1:
                break
            suite = design_controllers(self.uncertainty, self.spec, effects=self.effects, laws={self.name: law},
                                       only=(self.name,))
            cert = suite.certificates[self.name]
            if cert.holds and cert.certified_lower_bound >= m:
                break
            lifted = _rescaled(law, (1.0 + m) / (1.0 + cert.certified_lower_bound) * _LIFT)
            if not cert.holds or not _proven(self, lifted, m):
                return f"eq. ({'12' if self.name == 'fsmc' else '14'}) {cert.verdict}, proven " \
                       f"{cert.certified_lower_bound:.3g} < {m:g}"
            law, goals = lifted, self.simulate(lifted)
            cert = self.last_cert
        return law, cert, sampled, goals


def _proven(search: _Search, law: Any, margin: float) -> bool:
    """Whether eq. (12)/(14) proves ``margin`` for ``law`` (its certificate kept in ``search.last_cert``)."""
    suite = design_controllers(search.uncertainty, search.spec, effects=search.effects, laws={search.name: law},
                               only=(search.name,))
    search.last_cert = suite.certificates[search.name]
    return bool(search.last_cert.holds and search.last_cert.certified_lower_bound >= margin)


def _rescaled(law: Any, factor: float) -> Any:
    return dataclasses.replace(law, output_scale=law.output_scale * factor)


def _append(store: Path, line: str) -> None:
    """Append one record; a partial last line (an interrupted write) is closed first, so only it is lost."""
    with store.open("a+", encoding="utf-8") as fh:
        fh.seek(0, 2)
        if fh.tell() > 0:
            fh.seek(fh.tell() - 1)
            if fh.read(1) != "\n":
                fh.write("\n")
        fh.write(line + "\n")


def _header(**what: Any) -> str:
    """The store's first line: a hash of everything the replayed costs depend on (not the budget)."""
    from stablefuzzy._version import __version__

    text = repr(sorted((k, repr(v)) for k, v in {**what, "version": __version__}.items()))
    return json.dumps({"tuning_store": hashlib.sha256(text.encode()).hexdigest()})


def _replay(store: Path | None, header: str) -> dict[tuple[float, ...], Evaluation]:
    """The evaluations of a store written by the same search; a new store gets its header. A store of another
    search (other law, seed, population, weights, space, design, reference or version) is refused by name."""
    if store is None:
        return {}
    lines = store.read_text(encoding="utf-8").splitlines() if store.exists() else []
    if not lines:
        store.write_text(header + "\n", encoding="utf-8")
        return {}
    if lines[0] != header:
        raise ParameterError(f"tune: store {store} was written by another search (its header {lines[0][:80]!r} "
                             f"is not this search's); delete it or name another --store")
    out: dict[tuple[float, ...], Evaluation] = {}
    for line in lines[1:]:
        ev = Evaluation.from_json(line)
        if ev is not None:
            out[ev.x] = ev
    return out


def _default_point(space: DesignSpace, law: Any, smc: Any, spec: DesignSpec) -> tuple[NDArray[np.float64], bool]:
    """The default design's representative in the space (ratio 1, its headroom from the grid; clipped into the
    box) and whether it stands for the design exactly (not clipped): x = 0 but for the headroom when the space is
    centred on it (:meth:`DesignSpace.around`)."""
    cand = Candidate(input_peaks(law), output_centres(law), 1.0, 1.0)
    unit = candidate_law(space, cand, smc=smc, margin=spec.margin, domain=law.input_scale)
    headroom = law.output_scale / unit.output_scale
    kept = min(max(headroom, 1.0), space.headroom_max)
    x = space.encode(dataclasses.replace(cand, headroom=kept))
    box = np.asarray(space.bounds())
    clipped = np.clip(x, box[:, 0], box[:, 1])
    return clipped, bool(kept == headroom and np.all(clipped == x))


def tune(
    law: str,
    *,
    uncertainty: ParameterUncertainty,
    spec: DesignSpec | None = None,
    effects: Effects | None = None,
    budget: int = 60,
    weights: Mapping[str, float] | None = None,
    plants: int = 16,
    seed: int = 0,
    method: str = "de",
    space: DesignSpace | None = None,
    store: str | Path | None = None,
    progress: Callable[[int, int, float, str], None] | None = None,
    reference: ReferenceTrajectory | None = None,
    max_certificates: int | None = None,
    front: bool = False,
) -> TuningResult:
    """Tune ``law`` (``fsmc``, ``fpd``, ``fpid``) under every certificate (module docstring).

    Parameters
    ----------
    law : str
        Which law.
    uncertainty : ParameterUncertainty
        The plant box: the gains, the certificates and the population come from it.
    spec : DesignSpec, optional
        The design the law is part of (Φ, λ, margin, Ts, envelope); default ``DesignSpec()``.
    effects : Effects, optional
        Enabled disturbances (for d̄ and the certificates).
    budget : int
        Candidates to evaluate (≥ 1).
    weights : mapping, optional
        Soft-goal weights (:data:`~.objective.SOFT_GOALS` keys); default :data:`DEFAULT_WEIGHTS`.
    plants : int
        Population size (the nominal plant and ``plants`` − 1 draws from the box with ``seed``).
    seed : int
        The one seed of the search and of the population.
    method : str
        ``"de"`` (differential evolution) or ``"random"`` (uniform random search, the default design first).
    space : DesignSpace, optional
        Default ``DesignSpace.around(law, the hand design)``: centred on the synthesised law, which is then the
        point x = 0 (with its headroom) and the first candidate.
    store : path, optional
        JSON-lines file of evaluations: appended as they are done, replayed on a rerun (resume).
    progress : callable, optional
        ``progress(done, budget, incumbent_cost, status)`` after each candidate.
    reference : ReferenceTrajectory, optional
        The run the soft goals are measured on (its steer profile a Trapezoid); default the paper's
        (:func:`~stablefuzzy.references.default_reference` at the spec's speed).
    max_certificates : int, optional
        Stop, before the budget, once this many candidates were fully certified (held or not): a comparison at
        equal certification cost (``study tuning``).
    front : bool
        Also certify every simulated candidate no certified design dominates in the weighted goals: the
        result's ``front`` is then a certified Pareto front (more certificates, the same returned design rule).
    """
    spec = DesignSpec() if spec is None else spec
    if space is not None and space.law != law:
        raise ParameterError(f"tune: space.law = {space.law!r} but law = {law!r}")
    if int(budget) != budget or budget < 1:
        raise ParameterError(f"tune: budget = {budget!r}: must be a positive integer")
    if max_certificates is not None and (int(max_certificates) != max_certificates or max_certificates < 1):
        raise ParameterError(f"tune: max_certificates = {max_certificates!r}: must be a positive integer")
    if method not in ("de", "random"):
        raise ParameterError(f"tune: method = {method!r}: not 'de' or 'random'")
    weights = dict(DEFAULT_WEIGHTS if weights is None else weights)
    if not weights or any(not (math.isfinite(w) and w >= 0) for w in weights.values()) or sum(weights.values()) <= 0:
        raise ParameterError(f"tune: weights = {weights}: need finite weights ≥ 0, not all 0")
    weighted_cost(dict.fromkeys(weights, 1.0), dict.fromkeys(weights, 1.0), weights)  # names the unknown goal
    suite = design_controllers(uncertainty, spec, effects=effects, only=(law,))
    default_law = suite.syntheses[law].law
    space = DesignSpace.around(law, default_law) if space is None else space
    pop = population(uncertainty, plants, seed=seed)
    ref = default_reference(spec.speed) if reference is None else reference
    search = _Search(name=law, space=space, uncertainty=uncertainty, spec=spec, effects=effects, weights=weights,
                     plants=pop, default_goals={}, base=suite.controllers[law], smc=suite.smc_for(law),
                     domain=suite.syntheses[law].law.input_scale,
                     budget=int(budget), max_certificates=math.inf if max_certificates is None else max_certificates,
                     reference=ref, replay=_replay(None if store is None else Path(store), _header(
                         law=law, method=method, seed=seed, plants=plants, weights=sorted(weights.items()),
                         space=space, spec=spec, effects=effects, reference=ref, front=front,
                         uncertainty=uncertainty)),
                     store=None if store is None else Path(store), progress=progress, front=front)
    search.default_goals = search.simulate(default_law)
    x0, exact = _default_point(space, default_law, search.smc, spec)
    if exact:
        search.default_law, search.default_x = default_law, tuple(float(v) for v in x0)
    _run(search, x0, method=method, seed=seed)
    return _result(search, method=method, seed=seed, default_cost=weighted_cost(search.default_goals,
                                                                               search.default_goals, weights))


def _run(search: _Search, x0: NDArray[np.float64], *, method: str, seed: int) -> None:
    bounds = search.space.bounds()
    try:
        if method == "random":
            rng = np.random.default_rng(seed)
            box = np.asarray(bounds)
            search(x0)
            while True:
                search(rng.uniform(box[:, 0], box[:, 1]))
        d = len(bounds)
        per_generation = max(5, 2 * d)
        differential_evolution(search, bounds, x0=x0, seed=seed, popsize=max(1, per_generation // d),
                               maxiter=10**6, tol=0.0, atol=0.0, polish=False, init="latinhypercube",
                               updating="immediate", workers=1)
    except _Budget:
        pass


def _result(search: _Search, *, method: str, seed: int, default_cost: float) -> TuningResult:
    if search.best is None:
        raise TuningError(
            f"tune {search.name}: none of the {len(search.history)} candidates was fully certified "
            f"({search.certificates_done} full certifications tried; statuses: "
            f"{', '.join(sorted({e.status for e in search.history}))}); no design written — raise --budget or "
            f"widen the design", history=tuple(search.history), certificates=search.certificates_done)
    if search.best_from_store is not None:  # trust no store: certify the final incumbent again
        law = search.law_at(search.best_from_store)
        proven = search.certify(law, search.simulate(law))
        if isinstance(proven, str):
            raise TuningError(f"tune {search.name}: the stored incumbent does not certify again ({proven}); "
                              f"delete the store and rerun")
        law, cert, sampled, goals = proven
        search.best = (weighted_cost(goals, search.default_goals, search.weights), law, cert, sampled, goals)
    cost, law, cert, sampled, goals = search.best
    return TuningResult(law_name=search.name, law=law, certificate=cert, sampled=sampled, goals=goals,
                        default_goals=dict(search.default_goals), cost=cost, default_cost=default_cost,
                        evaluations=len(search.history), certificates=search.certificates_done, method=method,
                        seed=seed, history=tuple(search.history), front=_non_dominated(search))


def _non_dominated(search: _Search) -> tuple[Evaluation, ...]:
    keys = [k for k, w in search.weights.items() if w > 0]

    def beaten(e: Evaluation) -> bool:
        return any(all(o.goals[k] <= e.goals[k] for k in keys) and any(o.goals[k] < e.goals[k] for k in keys)
                   for o in search.archive)

    return tuple(e for e in search.archive if not beaten(e))
