"""The studies beyond the paper's comparison: boundary layer, membership density, robustness, rule-base complexity.

Each study designs what it needs (:func:`~stablefuzzy.suite.design_controllers` with ``only=``),
simulates on the nominal plant or on a Monte Carlo sample of the uncertainty box, measures every run with
:func:`~stablefuzzy.app.experiments.paper.evaluate_run` and writes ``DIR/study.json`` (the figures are the
report's: :func:`stablefuzzy.app.report.study_figures.write_study_figure`, called by the CLI):

- :func:`boundary_layer_study` — SMC and the fuzzy SMC re-synthesised from it, for each boundary layer Φ
  (the accuracy-versus-chatter trade of section 2: a narrower layer tracks closer and chatters more);
- :func:`mf_density_study` — fuzzy SMC and fuzzy PD for each ``spacing`` exponent of the partitions (larger
  packs the membership functions closer to zero; the "Integral action" section's remark on density);
- :func:`robustness_study` — every controller on the same ``samples`` plants drawn uniformly in the
  uncertainty box, simulated vectorised chunk by chunk; percentiles of each metric and box plots;
- :func:`complexity_study` — the 7 × 7 P(I+D) against the 7 × 7 × 7 three-input fuzzy PID built from the same
  law ("Integral action"): rule counts, evaluation time, tracking.

Interrupted work is not lost: each finished unit (a sweep point, a Monte Carlo chunk) is written atomically
(temporary file in the same directory, then :func:`os.replace`) next to a ``manifest.json`` that records what
the directory holds (configuration hash, seed, sizes). ``resume=True`` keeps every intact unit on disk and
computes only the others; it refuses a directory made for another study, configuration, seed or size.
Without ``resume`` a study starts afresh and discards the units it finds. A killed study leaves at most a
dot-prefixed ``*.tmp`` file, which the next run removes; never a truncated result (:mod:`.store`).

The units run in this process, or as tasks of a Dask cluster with ``scheduler=`` (an address) or ``workers=``
(a local cluster) (:mod:`stablefuzzy.interop.distributed`); this process writes each unit as it arrives, and
the result is the same to the byte wherever, in whatever order and in whatever chunks the units ran.

Progress goes through an optional callable ``progress(done, total, label)``; the library never prints.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy.app._defaults import BOUNDARY_LAYER_WIDTHS, MF_SPACINGS, ROBUSTNESS_CONTROLLERS
from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.monte_carlo import Chunk, compute_chunks
from stablefuzzy.app.experiments.paper import evaluate_run, write_json_atomic
from stablefuzzy.app.experiments.population import run_scenario
from stablefuzzy.app.experiments.store import StudyResumeError, load_chunk, load_point, open_store
from stablefuzzy.controllers.laws import FuzzyPDLaw, three_input_law
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.errors import ParameterError, SynthesisError
from stablefuzzy.interop.distributed import ChunkExecutor, open_executor
from stablefuzzy.metrics import STEERING_KEYS
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.simulate import SimulationResult
from stablefuzzy.stability import Condition, certify_sampled
from stablefuzzy.suite import CONTROLLER_NAMES, RECIPES, design_controllers

__all__ = ["BOUNDARY_LAYER_WIDTHS", "METRIC_KEYS", "MF_SPACINGS", "ROBUSTNESS_CONTROLLERS", "StudyResumeError",
           "boundary_layer_study", "complexity_study", "config_hash", "mf_density_study",
           "robustness_study"]

# Default boundary layers Φ [rad/s] and partition exponents [-] of the sweeps: BOUNDARY_LAYER_WIDTHS and
# MF_SPACINGS of app.config, the same points as the run's trend claims (≥ 6 each).
# ROBUSTNESS_CONTROLLERS, the default controllers of robustness_study: stablefuzzy.app._defaults.
#: Metrics of every run, in report order (:func:`~stablefuzzy.app.experiments.paper.evaluate_run`).
METRIC_KEYS = (*STEERING_KEYS, "vdot_positive_fraction")
_KNOWN_CONTROLLERS = CONTROLLER_NAMES
_FORMAT = 2  # layout version of the files a study keeps on disk (2: random effects drawn per member)

Progress = Callable[[int, int, str], None]


# ------------------------------------------------------------------------------------------ storage
def config_hash(config: Config) -> str:
    """SHA-256 of the configuration and of the plant it resolves to (nominal values and uncertainty box)."""
    unc = config.uncertainty()
    doc = {
        "config": config.model_dump(mode="json"),
        "nominal": unc.nominal.to_array().tolist(),
        "bounds": {name: [b.low, b.high] for name, b in sorted(unc.bounds.items())},
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _write_document(path: Path, doc: dict[str, Any]) -> dict[str, Any]:
    """Write ``doc`` as JSON atomically and return it as written (non-finite numbers become ``None``)."""
    write_json_atomic(path, doc)
    return json.loads(path.read_text(encoding="utf-8"))


def _report(progress: Progress | None, done: int, total: int, label: str) -> None:
    _ = progress is not None and progress(done, total, label)


def _check_values(name: str, values: Iterable[float]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not out:
        raise ParameterError(f"{name}: needs at least one value")
    for v in out:
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{name}: {v!r} must be a finite number > 0")
    if len(set(out)) != len(out):
        raise ParameterError(f"{name}: duplicate values in {list(out)}")
    return out


def _check_count(name: str, value: int, *, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(f"{name} = {value!r}: must be an integer ≥ {minimum}")
    return int(value)


def _check_controllers(controllers: Sequence[str]) -> tuple[str, ...]:
    names = tuple(controllers)
    unknown = [c for c in names if c not in _KNOWN_CONTROLLERS]
    if unknown or not names or len(set(names)) != len(names):
        raise ParameterError(f"controllers = {list(names)}: need distinct names among {', '.join(_KNOWN_CONTROLLERS)}")
    return names


# ------------------------------------------------------------------------------------------ running
def _run(config: Config, plants: PlantBatch, controller: Any, *, member_offset: int = 0) -> SimulationResult:
    return run_scenario(config, plants, controller, record="full", on_divergence="stop", member_offset=member_offset)


def _measure(config: Config, result: SimulationResult, boundary_layer: float) -> NDArray[np.float64]:
    """(batch, len(METRIC_KEYS)) metrics; NaN rows for members that diverged."""
    with np.errstate(all="ignore"):  # a diverged member's NaN samples; its row is discarded below
        rows = evaluate_run(config, result, boundary_layer=boundary_layer)
    m = np.array([[row[k] for k in METRIC_KEYS] for row in rows], dtype=np.float64).reshape(len(rows), -1)
    m[~result.success] = np.nan
    return m


# ------------------------------------------------------------------------------------------ sweeps
Design = Callable[[float, tuple[str, ...]], dict[str, tuple[Any, float, Any]]]


def _sweep_point(config: Config, design: Design, job: tuple[float, tuple[str, ...]]) -> dict[str, dict[str, Any]]:
    """One sweep value (in any process): design the controllers ``job[1]`` for ``job[0]``, run them, measure.

    A design whose margin cannot be proven (:class:`~stablefuzzy.errors.SynthesisError`) is a result of the
    sweep, not a failure of it: its row has no metrics and ``unproven`` says why (issue 19).
    """
    value, names = job
    nominal = PlantBatch.from_params([config.nominal_plant()])
    rows = {}
    for c in names:  # one by one: a law that cannot be proven leaves the others' rows intact
        try:
            controller, phi, cert = design(value, (c,))[c]
        except SynthesisError as exc:
            rows[c] = {"value": value, "controller": c, **dict.fromkeys(METRIC_KEYS),
                       "certificate_verdict": "unproven", "certificate_min_margin": None,
                       "sampled_verdict": None, "sampled_band": None, "unproven": str(exc)}
            continue
        m = _measure(config, _run(config, nominal, controller), phi)[0]
        samp = certify_sampled(controller, uncertainty=config.uncertainty(), effects=config.effects.build())
        rows[c] = {"value": value, "controller": c, **dict(zip(METRIC_KEYS, m.tolist(), strict=True)),
                   "certificate_verdict": None if cert is None else cert.verdict,
                   "certificate_min_margin": None if cert is None else float(cert.certified_lower_bound),
                   "sampled_verdict": samp.verdict.value, "sampled_band": samp.band,  # proven margin; Theorem S
                   "unproven": None}
    return rows


def _sweep(
    config: Config,
    *,
    parameter: str,
    values: tuple[float, ...],
    controllers: tuple[str, ...],
    design: Design,
    out_dir: str | Path,
    resume: bool,
    progress: Progress | None,
    executor: ChunkExecutor,
) -> dict[str, Any]:
    """Run ``design(value, names) -> {name: (controller, Φ, certificate or None)}`` for each value (module notes)."""
    out = Path(out_dir)
    digest = config_hash(config)
    where = open_store(out, {"study": parameter, "format": _FORMAT, "config_hash": digest}, parts="points",
                       resume=resume, units=_KNOWN_CONTROLLERS)
    paths = {(v, c): where / f"{c}_{v!r}.json" for v in values for c in controllers}
    rows = {key: load_point(path, *key, METRIC_KEYS) if resume else None for key, path in paths.items()}
    total, done = len(rows), 0
    for (value, c), row in rows.items():
        if row is not None:
            done += 1
            _report(progress, done, total, f"{parameter} = {value:g}: {c} (on disk)")

    def arrived(value: float, computed: dict[str, dict[str, Any]]) -> None:
        nonlocal done
        for c, row in computed.items():
            rows[value, c] = _write_document(paths[value, c], row)
            done += 1
            _report(progress, done, total, f"{parameter} = {value:g}: {c}")

    missing = {v: tuple(c for c in controllers if rows[v, c] is None) for v in values}
    executor.run(functools.partial(_sweep_point, config, design),
                 ((v, (v, names)) for v, names in missing.items() if names), arrived, name=parameter)
    ordered = [row for key in paths if (row := rows[key]) is not None]  # every point is on disk by now
    return _write_document(out / "study.json", {"parameter": parameter, "config_hash": digest, "rows": ordered})


def boundary_layer_study(
    config: Config,
    *,
    widths: Sequence[float] = BOUNDARY_LAYER_WIDTHS,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """SMC and fuzzy SMC on the nominal plant for each boundary layer Φ.

    For each Φ the SMC law is that of :func:`design_controllers` (gains from the uncertainty bounds, eq. (8))
    with this Φ, and the fuzzy SMC is re-synthesised and certified (eq. (12)) from that law.

    Parameters
    ----------
    config : Config
        The experiment configuration (plant, scenario, design).
    widths : sequence of float
        Boundary layers Φ [rad/s], each > 0.
    out_dir : path
        Writes ``study.json`` = ``{"parameter": "boundary_layer", "rows": [{"value": Φ, "controller":
        "smc" | "fsmc", <METRIC_KEYS>, "certificate_verdict", "certificate_min_margin"}, …]}`` (the
        certificate of the fuzzy law, eq. (12), ``None`` for the SMC; ``"unproven"``, metrics ``None`` and the
        reason in ``"unproven"`` for a law whose margin could not be proven — the sweep goes on).
    resume : bool
        Keep the points already on disk (module notes).
    progress : callable, optional
        ``progress(done, total, label)`` after each point.
    scheduler : str, optional
        Run each point (design and simulation) as a task on the Dask scheduler at this address
        (``tcp://HOST:PORT``); or, with ``workers``, on a local cluster of that many processes
        (:func:`~stablefuzzy.interop.distributed.open_executor`). Neither: in this process.
    workers : int, optional
        See ``scheduler``.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    values = _check_values("widths", widths)
    unc, spec, effects = config.uncertainty(), config.design_spec(), config.effects.build()

    def design(phi: float, names: tuple[str, ...]) -> dict[str, tuple[Any, float, Any]]:
        suite = design_controllers(unc, dataclasses.replace(spec, boundary_layer=phi), effects=effects, only=names)
        return {n: (suite.controllers[n], phi, suite.syntheses[n].certificate
                    if RECIPES[n].condition is Condition.EQ12 else None)
                for n in names}

    with open_executor(scheduler=scheduler, workers=workers) as executor:
        return _sweep(config, parameter="boundary_layer", values=values, controllers=("smc", "fsmc"), design=design,
                      out_dir=out_dir, resume=resume, progress=progress, executor=executor)


def mf_density_study(
    config: Config,
    *,
    spacings: Sequence[float] = MF_SPACINGS,
    with_fpd: bool = True,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Fuzzy SMC (and fuzzy PD) on the nominal plant for each membership-density exponent.

    The ``spacing`` exponent of :func:`~stablefuzzy.fuzzy.partitions.dense_partition` (DesignSpec.spacing):
    1 is uniform, a larger value packs the membership functions more densely near zero. Each law is
    synthesised and certified anew (eq. (12), eq. (14)).

    Parameters
    ----------
    config : Config
        The experiment configuration.
    spacings : sequence of float
        Exponents [-], each > 0.
    with_fpd : bool
        Include the fuzzy PD (its synthesis costs about ten times the fuzzy SMC's per spacing).
    out_dir : path
        Writes ``study.json`` (``"parameter": "mf_spacing"``, rows as :func:`boundary_layer_study`) and
        nothing else.
    resume : bool
        Keep the points already on disk.
    progress : callable, optional
        ``progress(done, total, label)`` after each point.
    scheduler : str, optional
        Run each point (design and simulation) as a task on the Dask scheduler at this address
        (``tcp://HOST:PORT``); or, with ``workers``, on a local cluster of that many processes
        (:func:`~stablefuzzy.interop.distributed.open_executor`). Neither: in this process.
    workers : int, optional
        See ``scheduler``.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    values = _check_values("spacings", spacings)
    unc, spec, effects = config.uncertainty(), config.design_spec(), config.effects.build()

    def design(spacing: float, names: tuple[str, ...]) -> dict[str, tuple[Any, float, Any]]:
        suite = design_controllers(unc, dataclasses.replace(spec, spacing=spacing), effects=effects, only=names)
        return {n: (suite.controllers[n], spec.boundary_layer, suite.syntheses[n].certificate) for n in names}

    with open_executor(scheduler=scheduler, workers=workers) as executor:
        return _sweep(config, parameter="mf_spacing", values=values,
                      controllers=("fsmc", "fpd") if with_fpd else ("fsmc",), design=design, out_dir=out_dir,
                      resume=resume, progress=progress, executor=executor)


# ------------------------------------------------------------------------------------------ robustness
def _percentiles(x: NDArray[np.float64]) -> dict[str, float | None]:
    """p5, p50, p95 (linear interpolation), mean and count of finite values, over the non-NaN values (+inf kept)."""
    x = x[~np.isnan(x)]
    if x.size == 0:
        return {"p5": None, "p50": None, "p95": None, "mean": None, "finite": 0}
    with np.errstate(invalid="ignore"):  # inf − inf between two infinite neighbours: the percentile is inf
        q = np.percentile(x, [5.0, 50.0, 95.0])
    q = np.where(np.isnan(q), np.inf, q)
    return {"p5": float(q[0]), "p50": float(q[1]), "p95": float(q[2]), "mean": float(np.mean(x)),
            "finite": int(np.count_nonzero(np.isfinite(x)))}


def _measure_chunk(config: Config, boundary_layer: float, controller: Any, plants: PlantBatch,
                   first: int) -> Chunk:
    """Metrics and success of ``plants``, plant number ``first`` onwards (:data:`.monte_carlo.Measure`)."""
    res = _run(config, plants, controller, member_offset=first)
    return _measure(config, res, boundary_layer), np.asarray(res.success, dtype=bool)


def robustness_study(
    config: Config,
    *,
    samples: int = 1000,
    seed: int = 0,
    chunk_size: int = 250,
    controllers: Sequence[str] = ROBUSTNESS_CONTROLLERS,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Monte Carlo over the uncertainty box: every controller on the same ``samples`` plants.

    The plants are drawn once, ``config.uncertainty().sample(samples, seed=seed)`` (uniform, independent per
    parameter); the controllers are designed once for the nominal plant (kept in ``DIR/design.pickle``, reused
    on resume). Each controller is simulated on chunks of ``chunk_size`` plants at a time (one vectorised
    batch per chunk, a task of its own); each chunk's metrics are saved as ``DIR/chunks/CONTROLLER_00003.npz``.
    Random effects (noise, road grade), if enabled, draw from the streams of (``config.effects.seed``, plant
    index). A member's metrics thus depend neither on ``chunk_size`` nor on where its chunk ran: the files
    are the same to the byte.

    Parameters
    ----------
    config : Config
        The experiment configuration (the uncertainty box comes from its parameter file).
    samples : int
        Number of plants N ≥ 1.
    seed : int
        Seed of the plant sample.
    chunk_size : int
        Plants per vectorised batch, per task and per file ≥ 1 (memory per chunk ∝ chunk_size × t_final).
    controllers : sequence of str
        Names as in :func:`design_controllers`.
    out_dir : path
        Writes ``manifest.json``, ``design.pickle``/``design.json``, ``chunks/``, ``members.npz`` (plant
        values and every member's metrics), ``study.json`` = ``{"parameter": "robustness", "samples", "seed",
        "controllers", "diverged": {c: n}, "percentiles": {c: {metric: {"p5", "p50", "p95", "mean",
        "finite"}}}}`` and ``members.npz`` (per plant). Percentiles are over the members that did not diverge; a
        settling time that never settles is +inf, so a percentile or mean can be infinite (``null`` in JSON;
        ``finite`` counts the finite values).
    resume : bool
        Keep the intact chunks on disk, compute only the others; refuses a directory made with another
        configuration, seed, sample size or chunk size (:class:`StudyResumeError`).
    progress : callable, optional
        ``progress(done, total, label)``: once before the design (done = 0), then after each chunk arrives.
    scheduler : str, optional
        Run the chunks as tasks on the Dask scheduler at this address (``tcp://HOST:PORT``); or, with
        ``workers``, on a local cluster of that many processes
        (:func:`~stablefuzzy.interop.distributed.open_executor`). Neither: in this process.
    workers : int, optional
        See ``scheduler``.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    samples, chunk_size = _check_count("samples", samples), _check_count("chunk_size", chunk_size)
    seed = _check_count("seed", seed, minimum=0)
    names = _check_controllers(controllers)
    out = Path(out_dir)
    digest = config_hash(config)
    manifest = {"study": "robustness", "format": _FORMAT, "config_hash": digest, "seed": seed,
                "samples": samples, "chunk_size": chunk_size}
    with open_executor(scheduler=scheduler, workers=workers) as executor:  # a bad address fails before any work
        where = open_store(out, manifest, parts="chunks", resume=resume, units=_KNOWN_CONTROLLERS)
        unc = config.uncertainty()
        plants = unc.sample(samples, seed=seed)
        spans = [(a, min(a + chunk_size, samples)) for a in range(0, samples, chunk_size)]
        chunks = {(c, k): load_chunk(where / f"{c}_{k:05d}.npz", span, METRIC_KEYS) if resume else None
                  for c in names for k, span in enumerate(spans)}
        compute_chunks(
            chunks, measure=functools.partial(_measure_chunk, config, config.design_spec().boundary_layer),
            design=lambda only: dict(design_controllers(unc, config.design_spec(), effects=config.effects.build(),
                                                        only=only).controllers),
            plants=plants, spans=spans, where=where, keys=METRIC_KEYS, config_hash=digest,
            resume=resume, executor=executor, progress=progress)
    metrics: dict[str, NDArray[np.float64]] = {}
    success: dict[str, NDArray[np.bool_]] = {}
    for c in names:  # in plant order, whatever the order the chunks arrived in
        parts = [chunks[c, k] for k in range(len(spans))]
        metrics[c], success[c] = (np.concatenate(part) for part in zip(*parts, strict=True))
    with atomic_write(out / "members.npz", binary=True) as fh:
        arrays: dict[str, Any] = {f"{c}_metrics": metrics[c] for c in names}
        arrays |= {f"{c}_success": success[c] for c in names}
        np.savez(fh, plant_values=plants.values, keys=np.array(METRIC_KEYS), **arrays)
    doc = {
        "parameter": "robustness", "samples": samples, "seed": seed,
        "controllers": list(names), "config_hash": manifest["config_hash"],
        "uncertain_parameters": {n: list(unc.interval(n)) for n in unc.names},
        "diverged": {c: int(np.count_nonzero(~success[c])) for c in names},
        "percentiles": {c: {k: _percentiles(metrics[c][:, j]) for j, k in enumerate(METRIC_KEYS)} for c in names},
    }
    return _write_document(out / "study.json", doc)


# ------------------------------------------------------------------------------------------ complexity
def _median_time(fn: Callable[[], Any], repeats: int) -> float:
    fn()  # warm-up: compiled kernels, caches
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def complexity_study(
    config: Config,
    *,
    out_dir: str | Path,
    n_terms: int = 7,
    repeats: int = 7,
    batch: int = 10_000,
    sampled_batch: int = 1000,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """The n × n fuzzy P(I+D) against the n × n × n three-input fuzzy PID built from the same law.

    The P(I+D) is designed and certified (eq. (14)) with ``n_terms`` terms per input; the three-input system
    (:func:`~stablefuzzy.controllers.laws.three_input_law`) uses its partition on (ê, ê̇, kᵢ∫ê) and
    its output terms, with the same scales. Evaluation times are medians of ``repeats`` calls, measured with
    :func:`time.perf_counter` on this machine (a measurement, not a guarantee): of the exact path (closed-form
    centroid, only the active rule combinations visited) on one input and on ``batch`` inputs, and of the
    generic sampled path (every rule fired, centroid on 101 output points, as MATLAB's ``evalfis``) on
    ``sampled_batch`` inputs.

    Parameters
    ----------
    config : Config
        The experiment configuration.
    out_dir : path
        Writes ``study.json`` = ``{"parameter": "complexity", "n_terms", "batch", "sampled_batch", "repeats",
        "rows": [{"controller": "fpid" | "fuzzy_pid3", "inputs", "rules", "eval_one_s", "eval_batch_s",
        "eval_sampled_s", "simulation_s", <METRIC_KEYS>}, …]}``.
    n_terms : int
        Odd number of terms per input (the paper's 7).
    repeats, batch, sampled_batch : int
        Timing repeats and batch sizes.
    progress : callable, optional
        ``progress(done, total, label)`` per stage.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    repeats, batch = _check_count("repeats", repeats), _check_count("batch", batch)
    sampled_batch = _check_count("sampled_batch", sampled_batch)
    _report(progress, 0, 3, f"designing the {n_terms} × {n_terms} fuzzy P(I+D)")
    spec = dataclasses.replace(config.design_spec(), n_terms=n_terms)
    suite = design_controllers(config.uncertainty(), spec, effects=config.effects.build(), only=("fpid",))
    fpid = cast(SteerController, suite.controllers["fpid"])
    law = cast(FuzzyPDLaw, fpid.law)
    law3 = three_input_law(law)
    system3 = law3.system
    pid3 = dataclasses.replace(fpid, law=law3)
    rows = []
    nominal = PlantBatch.from_params([config.nominal_plant()])
    for done, (name, system, controller) in enumerate((("fpid", law.system, fpid), ("fuzzy_pid3", system3, pid3)),
                                                      start=1):
        _report(progress, done, 3, f"timing and simulating {name} ({len(system.rules)} rules)")
        rng = np.random.default_rng(0)
        x_one = rng.uniform(-1.0, 1.0, (1, system.n_inputs))
        x_batch = rng.uniform(-1.0, 1.0, (batch, system.n_inputs))
        x_sampled = rng.uniform(-1.0, 1.0, (sampled_batch, system.n_inputs))
        res = _run(config, nominal, controller)  # also the warm-up of the timed run below
        t0 = time.perf_counter()
        _run(config, nominal, controller)
        sim_s = time.perf_counter() - t0
        m = _measure(config, res, spec.boundary_layer)[0]
        rows.append({
            "controller": name, "inputs": system.n_inputs, "terms_per_input": system.inputs[0].n_terms,
            "rules": len(system.rules),
            "certificate_min_margin": suite.certificates["fpid"].certified_lower_bound if name == "fpid" else None,
            "eval_one_s": _median_time(functools.partial(system.evaluate, x_one), repeats),
            "eval_batch_s": _median_time(functools.partial(system.evaluate, x_batch), repeats),
            "eval_sampled_s": _median_time(functools.partial(system.evaluate, x_sampled, resolution=101), repeats),
            "simulation_s": sim_s, **dict(zip(METRIC_KEYS, m.tolist(), strict=True)),
        })
    _report(progress, 3, 3, "done")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"parameter": "complexity", "n_terms": n_terms, "batch": batch, "sampled_batch": sampled_batch,
           "repeats": repeats, "rows": rows}
    return _write_document(out / "study.json", doc)
