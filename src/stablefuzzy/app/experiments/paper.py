"""The paper's experiment (section 6, Figs 2–5): every controller on the nominal and the perturbed AGV, and
the paper's claims judged on populations of plants.

:func:`run_paper` designs the suite (SMC gains from the uncertainty bounds, fuzzy SMC and fuzzy PD
synthesised and certified), simulates each controller on the nominal and the perturbed plant (the figures and
trajectories), on a Monte Carlo of plants inside the design box and on one outside it (:mod:`.population`),
sweeps the boundary layer and the membership density (:mod:`.sweeps`), judges the claims with bootstrap
intervals (:mod:`.paper_claims`) and returns everything as a :class:`PaperResult`;
:func:`~stablefuzzy.app.report.paper_report.write_outputs` writes ``metrics.json``, the figures, the
trajectories as CSV and the self-contained ``report.html``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import _jsonable, write_json_atomic
from stablefuzzy._pool import CERTIFY_WORKERS, SharedPool
from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.design_grid import start_design_grid
from stablefuzzy.app.experiments.jobs import Jobs
from stablefuzzy.app.experiments.paper_claims import paper_claims
from stablefuzzy.app.experiments.population import (
    POPULATION_LABELS,
    Population,
    box_plants,
    box_position,
    drift_tolerances,
    measure,
    outside_fraction,
    outside_plants,
    start_settle_readouts,
    start_simulate_sets,
)
from stablefuzzy.app.experiments.sweeps import Sweep, start_sweeps
from stablefuzzy.app.history import design_history
from stablefuzzy.cache import ResultCache
from stablefuzzy.metrics.hold import HOLD_KEYS
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.simulate import SimulationResult
from stablefuzzy.stability import Certificate, SampledCertificate, region_fraction
from stablefuzzy.suite import (
    CONTROLLER_NAMES,
    ControllerSuite,
    design_controllers,
    sampled_controllers,
    start_certify_controllers,
)

__all__ = ["RUN_CONTROLLERS", "PaperResult", "comparison_plants", "evaluate_run", "run_paper", "run_rows",
           "write_json_atomic"]

#: Controllers of the comparison, in report order (the whole suite).
RUN_CONTROLLERS = CONTROLLER_NAMES
PLANTS = ("nominal", "perturbed")
#: The phases of :func:`run_paper`, in order (the keys of ``PaperResult.timings`` and of its ``steps`` callback).
PHASES = ("design", "sampled certificates", "simulations", "design grid", "sweeps", "long holds", "claims")


#: Metrics kept in ``metrics.json`` as booleans (``steering_metrics`` gives them as 1.0 / 0.0).
BOOLEAN_KEYS = ("hold_settled", "hunting")


@dataclass(frozen=True, slots=True)
class PaperResult:
    """Everything the run produced.

    Attributes
    ----------
    config : Config
        The configuration.
    suite : ControllerSuite
        Designed controllers, gains, syntheses, certificates.
    results : dict
        controller → SimulationResult on the batch (nominal, perturbed).
    runs : dict
        plant → controller → metrics dict.
    populations : dict
        ``box`` / ``outside`` → :class:`~.population.Population` (every controller on every plant).
    sweeps : dict
        ``boundary_layer`` / ``input_spacing`` → :class:`~.sweeps.Sweep`.
    claims : list of dict
        ``{"claim", "verdict", "holds", "statistic", "ci", "band", "n_plants", "evidence"}``
        (:func:`~.claims.claim_record`).
    timings : dict
        stage → wall time [s] (design, runs, Monte Carlo, sweeps).
    sampled : dict
        controller → its sampled-data certificate (Theorem S) at the scenario's Ts.
    inside : dict
        controller → ``{"continuous" | "sampled": {plant: fraction}}``: the share of the run's samples inside
        each certificate's region (:func:`~stablefuzzy.stability.region_fraction`; None where it does not hold).
    """

    config: Config
    suite: ControllerSuite
    results: dict[str, SimulationResult]
    runs: dict[str, dict[str, dict[str, Any]]]
    populations: dict[str, Population]
    sweeps: dict[str, Sweep]
    claims: list[dict[str, Any]]
    timings: dict[str, float]
    sampled: dict[str, SampledCertificate]
    inside: dict[str, dict[str, dict[str, float | None]]]

    def metrics_document(self) -> dict[str, Any]:
        """The ``metrics.json`` document."""
        sc = self.config.scenario
        return {
            "scenario": {
                "speed_m_per_s": sc.speed,
                "t_final_s": sc.t_final,
                "control_period_s": sc.control_period,
                "plant_dt_s": sc.plant_dt,
                "profile": sc.profile.model_dump(),
                "holds_s": sc.holds,
                "perturbed": {"factors": self.config.perturbed.factors, "values": self.config.perturbed.values},
            },
            "design": {
                "spec": _jsonable(dataclasses.asdict(self.suite.spec)),
                "smc_gains": {k: {"k1": g.k1, "k2": g.k2, "terms": g.terms} for k, g in self.suite.gains.items()},
                "synthesis": {
                    k: {
                        "margin": s.margin,
                        "max_ratio": s.max_ratio,
                        "slack": s.slack,
                        "output_scale": s.law.output_scale,
                    }
                    for k, s in self.suite.syntheses.items()
                },
            },
            "runs": self.runs,
            "certificates": self.certificate_document(),
            "claims": self.claims,
            "sweeps": {k: sw.rows() for k, sw in self.sweeps.items()},
            "populations": self.population_document(),
            "perturbed_vs_design_box": box_position(self.config),
            "timings_s": self.timings,
            "design_history": design_history(),
        }

    def certificate_document(self) -> dict[str, Any]:
        """Per certified controller: eq. (12)/(14) (where the paper states one), ``sampled`` (Theorem S) and
        ``trajectory_inside`` (the share of the run's samples in each certified region, per plant)."""
        certs = self.suite.certificates
        names = [n for n in CONTROLLER_NAMES if n in certs or n in self.sampled]
        return {n: {**(certs[n].to_dict() if n in certs else {}),
                    **({"sampled": self.sampled[n].to_dict()} if n in self.sampled else {}),
                    "trajectory_inside": self.inside.get(n, {})} for n in names}

    def population_document(self) -> dict[str, Any]:
        """Per population: its label, size, seed, share outside the box and every controller's summary."""
        keys = (*RUN_KEYS, "max_steer_angle_deg")
        return {
            name: {
                "label": POPULATION_LABELS[name],
                "plants": pop.size,
                "outside_design_box_fraction": outside_fraction(self.config, pop.values),
                "metrics": pop.summary(keys),
            }
            for name, pop in self.populations.items()
        }


#: The per-run keys of ``metrics.json`` (:func:`~.population.measure`).
RUN_KEYS = ("rms_error_deg", "max_error_deg", "iae_deg_s", "hold_error_deg", "overshoot_deg", "settling_time_s",
            "voltage_tv_per_s", "voltage_hf_fraction", "energy_v2s", "saturated_fraction", *HOLD_KEYS,
            "vdot_positive_fraction")


def evaluate_run(config: Config, result: SimulationResult, *, boundary_layer: float) -> list[dict[str, Any]]:
    """The metrics of every batch member of a run, one dict per member (:func:`~.population.measure`).

    ``hold_settled`` and ``hunting`` are booleans, every other value a float (NaN where undefined). Accepts a
    result recorded with ``record="full"`` or ``"metrics"``; a summary-only result raises ParameterError.
    """
    m = measure(config, result, boundary_layer=boundary_layer)
    return [_row(m, b) for b in range(result.success.shape[0])]


def comparison_plants(config: Config) -> PlantBatch:
    """The plants of the comparison runs, in :data:`PLANTS` order: the nominal and the perturbed AGV."""
    return PlantBatch.from_params([config.nominal_plant(), config.perturbed_plant()])


def run_rows(measured: dict[str, dict[str, NDArray[np.float64]]]) -> dict[str, dict[str, dict[str, Any]]]:
    """``metrics.json``'s ``runs``: plant → controller → metrics, from each controller's metrics of the
    :func:`comparison_plants` batch (controller → metric → per-member values)."""
    return {plant: {name: _row(measured[name], i) for name in measured} for i, plant in enumerate(PLANTS)}


def _row(m: dict[str, NDArray[np.float64]], b: int) -> dict[str, Any]:
    return {k: (bool(v[b]) if k in BOOLEAN_KEYS else float(v[b])) for k, v in m.items()}


def run_paper(config: Config, *, progress: Callable[[str], None] | None = None,
              steps: Callable[[str, int, int], None] | None = None,
              cache: ResultCache | None = None, pool: SharedPool | None = None) -> PaperResult:
    """Design, simulate, measure and judge (module docstring). ``progress`` receives one-line stage notes;
    ``steps(phase, done, total)`` the counts: each phase of :data:`PHASES` starts at done = 0, the simulations
    count their controllers. With a ``cache``, syntheses and certificates already computed from the same inputs
    by the same code are reused. ``pool``: the worker processes (perhaps started already; the caller stops them,
    and may hand them the report's figures); default :data:`~stablefuzzy._pool.CERTIFY_WORKERS` of its own, stopped
    at the end."""
    step = steps or (lambda _phase, _done, _total: None)
    timings: dict[str, float] = {}
    clock = time.perf_counter()
    simulated = [0]

    def note(msg: str) -> None:
        if progress is not None:
            progress(msg)
        if msg.startswith("simulating "):  # simulate_sets: one note per controller
            step("simulations", simulated[0], len(RUN_CONTROLLERS))
            simulated[0] += 1

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now
        following = PHASES.index(stage) + 1
        if following < len(PHASES) and PHASES[following] != "simulations":
            step(PHASES[following], 0, 1)

    step("design", 0, 1)

    with Jobs(CERTIFY_WORKERS, cache, pool=pool) as jobs:  # one pool for the whole run (design, certificates, …)
        note("designing the controllers (SMC gains from the bounds; fuzzy syntheses and certificates)")
        suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                                   laws=config.fixed_laws(), cache=cache, pool=jobs.pool)
        lap("design")
        box = box_plants(config)
        few = PlantBatch(box.values[: config.claims.sweep_plants])
        settle_config = config.settle_scenario()
        drift = {c: drift_tolerances(suite.controllers[c]) for c in ("fpd", "fpid")}
        # the long holds are the run's longest jobs: queued first, every later phase's jobs fill in around them
        readouts_of = start_settle_readouts(settle_config, suite, few, controllers=("fpd", "fpid"),
                                            lengths=config.claims.hold_lengths(), drift=drift, jobs=jobs)
        # Every later job is queued now, before the first wait (the workers never wait for this process to queue
        # the next phase): the certificates, the simulations, the sweeps' stacked simulations, the design grid;
        # the sweeps' certificates once the run's own are in the cache (the design's own points read theirs).
        note("certifying the sampled loops (Theorem S) at the configured Ts")
        certificates = start_certify_controllers(sampled_controllers(suite), spec=suite.spec,
                                                 uncertainty=config.uncertainty(), effects=config.effects.build(),
                                                 cache=cache, pool=jobs.pool)
        sets = {"runs": comparison_plants(config), "box": box, "outside": outside_plants(config)}
        sims_of = start_simulate_sets(config, suite, sets, controllers=_longest_first(RUN_CONTROLLERS),
                                      keep="runs", progress=note, jobs=jobs)
        certify_sweeps = start_sweeps(config, suite, few, uncertainty=config.uncertainty(),
                                      effects=config.effects.build(), cache=cache, jobs=jobs)
        grid_of = start_design_grid(config, suite, box, jobs=jobs, progress=note)
        sampled = certificates()
        grid_of.simulate()  # the grid's designs in: their side-by-side simulations queued before the sweeps' proofs
        sweeps_of = certify_sweeps()
        lap("sampled certificates")
        measured, results = sims_of()
        results = {c: results[c] for c in RUN_CONTROLLERS}
        runs = run_rows({n: measured["runs"][n] for n in RUN_CONTROLLERS})
        populations = {n: Population(n, np.asarray(sets[n].values, dtype=np.float64),
                                     {c: measured[n][c] for c in RUN_CONTROLLERS}) for n in ("box", "outside")}
        lap("simulations")
        grid = grid_of.points(populations["box"])
        lap("design grid")
        note("sweeping boundary layer and membership density for the trend claims")
        sweeps = sweeps_of()
        lap("sweeps")
        note(f"fpd and fp(i+d) on {few.size} plants with {config.claims.settle_hold:g}-s holds (the hold-error claim)")
        readouts = readouts_of()
    # the settle population's metrics: the whole long holds, judged with the controllers' own drift bounds
    populations["settle"] = Population("settle", np.asarray(few.values, dtype=np.float64),
                                       readouts[config.claims.settle_hold])
    lap("long holds")
    claims = paper_claims(config, box=populations["box"], outside=populations["outside"], nominal=runs["nominal"],
                          sweeps=sweeps, settle=populations["settle"], readouts=readouts, grid=grid,
                          drift=drift)
    lap("claims")
    certs = suite.certificates
    inside = {n: _inside(results[n], certs.get(n), sampled.get(n)) for n in CONTROLLER_NAMES
              if n in certs or n in sampled}
    return PaperResult(config, suite, results, runs, populations, sweeps, claims, timings, sampled, inside)


#: The comparison's controllers that simulate longest (the computed-torque SMC's regressor, the fuzzy laws):
#: given to the workers first, so that the last job to finish is a short one.
_SLOW = ("smc_ct", "smc", "fpid", "fpd", "fsmc")


def _longest_first(names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(sorted(names, key=lambda n: _SLOW.index(n) if n in _SLOW else len(_SLOW)))


def _inside(result: SimulationResult, continuous: Certificate | None,
            sampled: SampledCertificate | None) -> dict[str, dict[str, float | None]]:
    """The share of the run's samples (nominal, perturbed) inside each certificate's region; None: no region."""
    out: dict[str, dict[str, float | None]] = {}
    for kind, cert in (("continuous", continuous), ("sampled", sampled)):
        if cert is None:
            continue
        if not cert.holds or not cert.region:
            out[kind] = dict.fromkeys(PLANTS)
            continue
        frac = region_fraction(result, cert)
        out[kind] = {p: float(frac[i]) for i, p in enumerate(PLANTS)}
    return out
