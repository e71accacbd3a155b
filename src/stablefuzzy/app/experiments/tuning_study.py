"""The tuning study (issue 26, item 4): per fuzzy law, the hand (default) design against the certified tuner with
differential evolution and against seeded random search given the same number of full certificates.

Per law of ``laws``:

1. **DE**: :func:`~stablefuzzy.tuning.tune` with ``method="de"`` and ``budget`` candidates, on the *search*
   population (:func:`~stablefuzzy.tuning.population`: the nominal plant and ``plants`` − 1 draws, seed ``seed``),
   with ``front=True``: every simulated candidate no certified design dominates is certified, so the certified
   points of the figure are a certified front, not only the incumbents.
2. **Random**: ``method="random"`` with up to 10 × ``budget`` candidates, stopped once it has spent as many full
   certificates as the DE run (``max_certificates``): the comparison at equal certification cost, the expensive
   part of a search. Finding nothing certified is a result of the study ("random search: no certified design
   within N certificates"), not its failure. Both searches start at the default design's point.
3. **Evaluation** on a population distinct from the search one (``eval_plants``, seed ``seed + 1``) with
   :func:`~stablefuzzy.tuning.member_goals`: per design the means of the tracking RMS [deg], the voltage total
   variation [V/s] and the hold error [deg], each with its 95 % percentile bootstrap interval
   (:func:`~.claims.bootstrap`: 2000 resamples, seed ``seed``; none below :data:`~.claims.MIN_PLANTS` plants);
   per tuned design the *paired* per-plant differences tuned − default of RMS and TV, judged (:func:`verdict`):
   ``dominates`` when both intervals lie below 0, ``does not dominate`` when either lies above 0, else
   ``inconclusive``. DE − random is judged likewise.
4. **Proof**: each design's eq. (12)/(14) certificate (its proven lower bound on the margin) and its sampled-data
   certificate (Theorem S, its band): the tuned designs' from the tuner, the default's computed here.

Every candidate of both searches that was simulated (the rejected ones have no usable goals) is kept with its
search-population goals and status, and the non-dominated front of them in (RMS, TV) (:func:`pareto_front`):
a front of *simulated* candidates — only those with a certified status are proven.

Stores: ``DIR/stores/LAW_de.jsonl`` and ``DIR/stores/LAW_random.jsonl``, the tuner's JSON-lines stores. With
``resume`` they are replayed when ``DIR/manifest.json`` matches (configuration, seed, search population,
objective; not the budget: a larger one continues the searches), else :class:`~stablefuzzy.errors.
StudyResumeError`; without it they are cleared. The results — ``tuning.json``, ``tuning.csv`` and what
``render`` adds (the figures, ``tuning.html``) — are replaced as a whole set in ``DIR/results/``
(:func:`~stablefuzzy._atomic.atomic_directory`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_directory, atomic_write
from stablefuzzy.app.config import Config, law_section
from stablefuzzy.app.experiments.claims import bootstrap
from stablefuzzy.app.experiments.store import open_store
from stablefuzzy.app.experiments.studies import Progress, _check_count, _report, _write_document, config_hash
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.suite import design_controllers, sampled_certificates
from stablefuzzy.tuning import (
    DEFAULT_WEIGHTS,
    SOFT_GOALS,
    TUNABLE_LAWS,
    TuningError,
    TuningResult,
    member_goals,
    population,
    tune,
)

__all__ = ["BOOTSTRAP_RESAMPLES", "COMPARED", "DESIGNS", "RANDOM_FACTOR", "check_options", "pareto_front",
           "tuning_study", "verdict"]

#: The designs of each law: the hand (default) design and the two searches' results.
DESIGNS = ("default", "de", "random")
#: The goals the paired comparisons judge (both must improve for ``dominates``).
COMPARED = ("rms_error_deg", "voltage_tv_per_s")
#: The random search's candidate budget relative to the DE run's (its real limit: the DE run's certificates).
RANDOM_FACTOR = 10
BOOTSTRAP_RESAMPLES = 2000
_METHODS = {"de": "differential evolution", "random": "random search"}
_FORMAT = 1

#: ``render(directory, doc)``: draw into the result set before it replaces the previous one.
Render = Callable[[Path, dict[str, Any]], object]


# ------------------------------------------------------------------------------------------ options
def check_options(config: Config, *, laws: Sequence[str], budget: int, plants: int, eval_plants: int, seed: int,
                  weights: Mapping[str, float] | None) -> tuple[tuple[str, ...], dict[str, float]]:
    """Every option checked (ParameterError naming it) before any long work: the laws and the objective."""
    names = tuple(laws)
    if not names or len(set(names)) != len(names) or any(n not in TUNABLE_LAWS for n in names):
        raise ParameterError(f"laws = {list(names)}: need distinct names among {', '.join(TUNABLE_LAWS)}")
    for name, value, least in (("budget", budget, 1), ("plants", plants, 1), ("eval_plants", eval_plants, 1),
                               ("seed", seed, 0)):
        _check_count(name, value, minimum=least)
    w = dict(DEFAULT_WEIGHTS if weights is None else weights)
    unknown = [k for k in w if k not in SOFT_GOALS]
    if unknown or not w or not all(math.isfinite(v) and v >= 0 for v in w.values()) or sum(w.values()) <= 0:
        raise ParameterError(f"objective = {w}: need goals among {', '.join(SOFT_GOALS)} with finite weights ≥ 0, "
                             "not all 0")
    config.scenario.reference()  # the goals need its trapezoid (a configuration always has one)
    return names, w


# ------------------------------------------------------------------------------------------ statistics
def _mean_ci(x: NDArray[np.float64], seed: int) -> dict[str, Any]:
    """Mean and 95 % percentile bootstrap interval of per-plant values (None where not finite or too few)."""
    if not np.all(np.isfinite(x)):
        return {"mean": None, "ci": [None, None]}
    mean, (lo, hi) = bootstrap([x], lambda a: np.mean(a, axis=-1), seed=seed, n_boot=BOOTSTRAP_RESAMPLES)
    return {"mean": mean, "ci": [None if math.isnan(lo) else lo, None if math.isnan(hi) else hi]}


def verdict(differences: Mapping[str, Mapping[str, Any]]) -> str:
    """The verdict on paired differences tuned − reference (each ``{"mean", "ci"}``) of :data:`COMPARED`:
    ``dominates`` when every upper end is < 0, ``does not dominate`` when some lower end is > 0, else
    ``inconclusive`` (also without intervals)."""
    ends = [differences[k]["ci"] for k in COMPARED]
    if all(hi is not None and hi < 0.0 for _, hi in ends):
        return "dominates"
    if any(lo is not None and lo > 0.0 for lo, _ in ends):
        return "does not dominate"
    return "inconclusive"


def _compare(tuned: str, against: str, members: Mapping[str, Mapping[str, NDArray[np.float64]]],
             laws: Mapping[str, Mapping[str, Any] | None], seed: int) -> dict[str, Any]:
    """The paired comparison of two designs on the evaluation population (module notes, step 3); ``same design``
    when both are one law (:func:`_same_law`: their differences are rounding, no verdict is read from them)."""
    row: dict[str, Any] = {"design": tuned, "against": against}
    if tuned not in members or against not in members:
        return {**row, **{k: {"mean": None, "ci": [None, None]} for k in COMPARED}, "verdict": "not compared",
                "note": f"{tuned if tuned not in members else against}: no certified design"}
    diverged = [d for d in (tuned, against) if not all(np.all(np.isfinite(members[d][k])) for k in COMPARED)]
    diffs = {k: _mean_ci(members[tuned][k] - members[against][k], seed) for k in COMPARED}
    if _same_law(laws[tuned], laws[against]):
        return {**row, **diffs, "verdict": "same design", "note": f"{tuned} is the law of {against}"}
    if tuned in diverged:
        return {**row, **diffs, "verdict": "does not dominate", "note": f"{tuned} diverged on the evaluation plants"}
    if diverged:
        return {**row, **diffs, "verdict": "inconclusive", "note": f"{against} diverged on the evaluation plants"}
    n = next(iter(members[tuned].values())).size
    return {**row, **diffs, "verdict": verdict(diffs),
            "note": "" if diffs[COMPARED[0]]["ci"][0] is not None else f"{n} plants: too few for intervals"}


def _same_law(a: Mapping[str, Any] | None, b: Mapping[str, Any] | None) -> bool:
    """Whether two laws' sections (:func:`~stablefuzzy.app.config.law_section`) are one law. rtol 1e-9: the
    searches start at the default design's point, rebuilt through logarithms of its increments and a ratio of
    output scales (a few ulps off); a real change of the design moves them by far more."""
    if a is None or b is None or a.keys() != b.keys():
        return False
    return all(np.shape(a[k]) == np.shape(b[k]) and np.allclose(a[k], b[k], rtol=1e-9, atol=0.0) for k in a)


def pareto_front(points: NDArray[np.float64]) -> list[int]:
    """Indices of the non-dominated rows of ``points`` (n, 2), both coordinates minimised, by increasing first
    coordinate (of equal points, the first)."""
    order = np.lexsort((np.arange(points.shape[0]), points[:, 1], points[:, 0]))
    out: list[int] = []
    best = math.inf
    for i in order:
        if points[i, 1] < best:
            out.append(int(i))
            best = float(points[i, 1])
    return out


# ------------------------------------------------------------------------------------------ the searches
@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class _Setting:
    """What every search and evaluation of a study shares (resolved once from the configuration)."""

    config: Config
    budget: int
    plants: int
    seed: int
    weights: Mapping[str, float]
    stores: Path
    progress: Progress | None

    def search(self, law: str, method: str, *, budget: int, max_certificates: int | None = None) -> TuningResult:
        """One run of the tuner with the study's store for (law, method), its progress reported."""
        config = self.config

        def step(done: int, total: int, _cost: float, status: str) -> None:
            _report(self.progress, done, total, f"{law} {method}: {status}")

        return tune(law, uncertainty=config.uncertainty(), spec=config.design_spec(), effects=config.effects.build(),
                    budget=budget, weights=self.weights, plants=self.plants, seed=self.seed, method=method,
                    store=self.stores / f"{law}_{method}.jsonl", progress=step,
                    reference=config.scenario.reference(), max_certificates=max_certificates, front=True)


def _searched(law: str, res: TuningResult) -> dict[str, Any]:
    """A search's design: what it spent, its search goals, its certificates and the law itself."""
    return {"design": res.method, "method": _METHODS[res.method], "status": "certified",
            "candidates": res.evaluations, "certificates": res.certificates,
            "rejected": sum(e.status.startswith("rejected") for e in res.history),
            "search_goals": dict(res.goals), "search_cost": res.cost,
            **_proof(law, res.certificate, res.sampled), "law": law_section(res.law, with_inputs=True)}


#: The proof's entries of a design (:func:`_proof`), all None for a search that certified nothing.
_NO_PROOF = dict.fromkeys(("condition", "proven_margin", "eq_holds", "eq_certificate", "sampled_verdict",
                           "sampled_holds", "sampled_band_rad_per_s", "sampled_certificate"))


def _failed(method: str, why: str, error: TuningError | None) -> dict[str, Any]:
    """The row of a search that returned no design: why, the tuner's message, nothing proven."""
    return {"design": method, "method": _METHODS[method], "status": why, "error": None if error is None else str(error),
            "candidates": None, "certificates": None, "rejected": None, "search_goals": None, **_NO_PROOF,
            "law": None, "diverged": None, "evaluation": None}


def _proof(law: str, cert: Any, sampled: Any) -> dict[str, Any]:
    return {"condition": f"eq. ({'12' if law == 'fsmc' else '14'})", "proven_margin": cert.certified_lower_bound,
            "eq_holds": bool(cert.holds), "eq_certificate": cert.to_dict(), "sampled_verdict": sampled.verdict.value,
            "sampled_holds": bool(sampled.holds), "sampled_band_rad_per_s": sampled.band,
            "sampled_certificate": sampled.to_dict()}


def _searches(setting: _Setting, law: str) -> tuple[dict[str, TuningResult], dict[str, dict[str, Any]]]:
    """The DE run, then the random run at its certificate count (module notes, steps 1–2)."""
    results: dict[str, TuningResult] = {}
    rows: dict[str, dict[str, Any]] = {}
    try:
        results["de"] = setting.search(law, "de", budget=setting.budget)
    except TuningError as exc:
        rows["de"] = _failed("de", f"differential evolution: no certified design within {setting.budget} "
                                   "candidates", exc)
        rows["random"] = _failed("random", "random search: not run (nothing to match: the DE run certified "
                                           "nothing)", None)
        return results, rows
    cap = results["de"].certificates
    try:
        results["random"] = setting.search(law, "random", budget=RANDOM_FACTOR * setting.budget, max_certificates=cap)
    except TuningError as exc:
        rows["random"] = _failed("random", f"random search: no certified design within {cap} certificates", exc)
    rows.update({m: _searched(law, r) for m, r in results.items()})
    return results, rows


def _candidates(results: Mapping[str, TuningResult]) -> list[dict[str, Any]]:
    """Every simulated candidate of the searches, in order (the rejected ones and those without goals left out)."""
    out = []
    for method, res in results.items():
        for k, e in enumerate(res.history):
            goals = [e.goals.get(g, math.nan) for g in SOFT_GOALS]
            if e.status.startswith("rejected") or not all(math.isfinite(v) for v in goals):
                continue
            certified = e.status in ("incumbent", "front") or e.status.startswith("certified")
            out.append({"method": method, "index": k, "status": e.status, "certified": certified, "cost": e.cost,
                        **dict(zip(SOFT_GOALS, goals, strict=True))})
    return out


# ------------------------------------------------------------------------------------------ one law
def _default(setting: _Setting, law: str) -> tuple[Any, dict[str, Any]]:
    """The default design's controller and its row: its certificates, computed here (module notes, step 4)."""
    config = setting.config
    unc, fx = config.uncertainty(), config.effects.build()
    suite = design_controllers(unc, config.design_spec(), effects=fx, only=(law,))
    sampled = sampled_certificates(suite, uncertainty=unc, effects=fx)[law]
    row = {"design": "default", "method": "hand design (the configuration's synthesis)", "status": "designed",
           "candidates": None, "certificates": None, "rejected": None, "search_goals": None,
           **_proof(law, suite.certificates[law], sampled), "law": law_section(suite.syntheses[law].law,
                                                                                with_inputs=True)}
    return suite.controllers[law], row


def _evaluate(setting: _Setting, controllers: Mapping[str, Any],
              plants: PlantBatch) -> dict[str, dict[str, NDArray[np.float64]]]:
    """Each design's per-plant goals on the evaluation population."""
    config = setting.config
    return {d: member_goals(c, plants, config.scenario.reference(), control_period=config.design_spec().control_period,
                            voltage_limit=config.uncertainty().nominal.steer_motor.command_limit)
            for d, c in controllers.items()}


def _law_block(setting: _Setting, law: str, eval_plants: PlantBatch) -> dict[str, Any]:
    """One law: the searches, the three designs on the evaluation population, the comparisons, the candidates."""
    results, rows = _searches(setting, law)
    base, rows["default"] = _default(setting, law)
    controllers = {"default": base, **{m: dataclasses.replace(base, law=r.law) for m, r in results.items()}}
    members = _evaluate(setting, controllers, eval_plants)
    for d, per in members.items():
        rows[d]["diverged"] = not all(np.all(np.isfinite(v)) for v in per.values())
        rows[d]["evaluation"] = {g: _mean_ci(per[g], setting.seed) for g in SOFT_GOALS}
    for res in results.values():  # the same population and design in both searches
        rows["default"]["search_goals"] = dict(res.default_goals)
    candidates = _candidates(results)
    xy = np.array([[c["rms_error_deg"], c["voltage_tv_per_s"]] for c in candidates]).reshape(-1, 2)
    laws = {d: rows[d]["law"] for d in DESIGNS}
    pairs = (("de", "default"), ("random", "default"), ("de", "random"))
    return {"law": law, "designs": [rows[d] for d in DESIGNS],
            "comparisons": [_compare(a, b, members, laws, setting.seed) for a, b in pairs],
            "candidates": candidates, "front": pareto_front(xy)}


# ------------------------------------------------------------------------------------------ the study
def tuning_study(
    config: Config,
    *,
    laws: Sequence[str] = ("fpd", "fpid"),
    budget: int = 60,
    plants: int = 16,
    eval_plants: int = 200,
    seed: int = 0,
    weights: Mapping[str, float] | None = None,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
    render: Render | None = None,
) -> dict[str, Any]:
    """Per law: the default design, DE and random search at equal certificates, on fresh plants (module notes).

    Parameters
    ----------
    config : Config
        The experiment configuration: the uncertainty box, the design (Φ, λ, margin, Ts, envelope), the effects
        and the scenario whose trapezoid the goals are measured on.
    laws : sequence of str
        Of :data:`~stablefuzzy.tuning.TUNABLE_LAWS`.
    budget : int
        Candidates of the DE run (the random run: up to :data:`RANDOM_FACTOR` × as many, at the DE run's
        certificate count).
    plants : int
        The search population: the nominal plant and ``plants`` − 1 draws (seed ``seed``).
    eval_plants : int
        The evaluation population: the nominal plant and ``eval_plants`` − 1 draws (seed ``seed + 1``).
    seed : int
        The seed of the searches, the search population and the bootstrap.
    weights : mapping, optional
        The tuner's objective (:data:`~stablefuzzy.tuning.SOFT_GOALS` → weight); default
        :data:`~stablefuzzy.tuning.DEFAULT_WEIGHTS`.
    out_dir : path
        Writes ``manifest.json``, ``stores/`` and the result set ``results/``: ``tuning.json`` = ``{"study":
        "tuning", …, "laws": [{"law", "designs": [{"design", "method", "status", "candidates", "certificates",
        "search_goals", "condition", "proven_margin", "sampled_verdict", "sampled_band_rad_per_s",
        "eq_certificate", "sampled_certificate", "law", "diverged", "evaluation": {goal: {"mean", "ci"}}}, …],
        "comparisons": [{"design", "against", goal: {"mean", "ci"}, "verdict", "note"}, …], "candidates":
        [{"method", "index", "status", "certified", "cost", goal: value}, …], "front": [index, …]}, …]}``, and
        ``tuning.csv`` (one row per design).
    resume : bool
        Replay the stores on disk (the manifest must match, :class:`~stablefuzzy.errors.StudyResumeError`).
    progress : callable, optional
        ``progress(done, total, label)`` after each candidate of a search (``total``: its budget).
    render : callable, optional
        ``render(directory, doc)`` adds the figures and the page to the result set before it is swapped in.

    Returns
    -------
    dict
        The ``tuning.json`` document.
    """
    names, w = check_options(config, laws=laws, budget=budget, plants=plants, eval_plants=eval_plants, seed=seed,
                             weights=weights)
    out = Path(out_dir)
    digest = config_hash(config)
    manifest = {"study": "tuning", "format": _FORMAT, "config_hash": digest, "seed": seed, "plants": plants,
                "objective": w}
    stores = open_store(out, manifest, parts="stores", resume=resume, units=TUNABLE_LAWS)
    setting = _Setting(config=config, budget=budget, plants=plants, seed=seed, weights=w, stores=stores,
                       progress=progress)
    evaluation = population(config.uncertainty(), eval_plants, seed=seed + 1)
    doc = {"study": "tuning", "config_hash": digest, "seed": seed, "budget": budget,
           "random_budget": RANDOM_FACTOR * budget, "plants": plants, "eval_plants": eval_plants,
           "eval_seed": seed + 1, "objective": w, "margin": config.design_spec().margin,
           "bootstrap": {"resamples": BOOTSTRAP_RESAMPLES, "level": 0.95, "seed": seed},
           "laws": [_law_block(setting, law, evaluation) for law in names]}
    return _write_results(out, doc, render)


def _csv(doc: Mapping[str, Any]) -> str:
    """One row per (law, design): what it spent, its proof, its evaluation and its comparison with the default."""
    head = ["law", "design", "status", "candidates", "certificates", "proven_margin", "sampled_verdict",
            "sampled_band_rad_per_s", "diverged"]
    head += [f"{g}_{p}" for g in SOFT_GOALS for p in ("mean", "ci_low", "ci_high")]
    head += [f"delta_{g}_{p}" for g in COMPARED for p in ("mean", "ci_low", "ci_high")] + ["verdict"]
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(head)
    blank = lambda x: "" if x is None else repr(x) if isinstance(x, float) else str(x)  # noqa: E731
    for block in doc["laws"]:
        versus = {c["design"]: c for c in block["comparisons"] if c["against"] == "default"}
        for d in block["designs"]:
            row = [block["law"], d["design"], d["status"], d["candidates"], d["certificates"], d["proven_margin"],
                   d["sampled_verdict"], d["sampled_band_rad_per_s"], d.get("diverged")]
            ev = d.get("evaluation") or {}
            row += [x for g in SOFT_GOALS for x in _triple(ev.get(g))]
            c = versus.get(d["design"])
            row += [x for g in COMPARED for x in _triple(None if c is None else c[g])]
            writer.writerow([blank(x) for x in [*row, None if c is None else c["verdict"]]])
    return text.getvalue()


def _triple(stat: Mapping[str, Any] | None) -> list[Any]:
    return [None, None, None] if stat is None else [stat["mean"], *stat["ci"]]


def _write_results(out: Path, doc: dict[str, Any], render: Render | None) -> dict[str, Any]:
    """The result set, built in a sibling of ``out/results`` and swapped in whole (module notes)."""
    with atomic_directory(out / "results") as staging:
        written = _write_document(staging / "tuning.json", doc)
        with atomic_write(staging / "tuning.csv") as fh:
            fh.write(_csv(written))
        if render is not None:
            render(staging, written)
    return written
