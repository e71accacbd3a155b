"""The studies beyond the paper's comparison: boundary layer, membership density, robustness, rule-base complexity.

Each study designs what it needs (:func:`~stablefuzzy.suite.design_controllers` with ``only=``),
simulates on the nominal plant or on a Monte Carlo sample of the uncertainty box, measures every run with
:func:`~stablefuzzy.app.experiments.paper.evaluate_run` and writes ``DIR/study.json`` plus its figures:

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
dot-prefixed ``*.tmp`` file, which the next run removes; never a truncated result.

Progress goes through an optional callable ``progress(done, total, label)``; the library never prints.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from stablefuzzy._version import __version__
from stablefuzzy.app.config import BOUNDARY_LAYER_WIDTHS, MF_SPACINGS, Config
from stablefuzzy.app.experiments.paper import evaluate_run, write_json_atomic
from stablefuzzy.app.report.figures import plot_study
from stablefuzzy.controllers.laws import three_input_law
from stablefuzzy.errors import ParameterError, StableFuzzyError
from stablefuzzy.io._atomic import atomic_write
from stablefuzzy.metrics import STEERING_KEYS
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.simulate import SimulationResult, simulate
from stablefuzzy.suite import CONTROLLER_NAMES, design_controllers

__all__ = ["BOUNDARY_LAYER_WIDTHS", "METRIC_KEYS", "MF_SPACINGS", "ROBUSTNESS_CONTROLLERS", "StudyResumeError",
           "boundary_layer_study", "complexity_study", "config_hash", "mf_density_study", "plot_robustness",
           "robustness_study"]

# Default boundary layers Φ [rad/s] and partition exponents [-] of the sweeps: BOUNDARY_LAYER_WIDTHS and
# MF_SPACINGS of app.config, the same points as the run's trend claims (≥ 6 each).
#: Default controllers of :func:`robustness_study`.
ROBUSTNESS_CONTROLLERS = ("pid", "smc", "fsmc", "fpd", "fpid")
#: Metrics of every run, in report order (:func:`~stablefuzzy.app.experiments.paper.evaluate_run`).
METRIC_KEYS = (*STEERING_KEYS, "vdot_positive_fraction")
_KNOWN_CONTROLLERS = CONTROLLER_NAMES
_FORMAT = 1  # layout version of the files a study keeps on disk

Progress = Callable[[int, int, str], None]


class StudyResumeError(StableFuzzyError, ValueError):
    """A study directory cannot be resumed (another study, configuration, seed or size); names the culprit."""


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


def _open_store(out_dir: Path, manifest: dict[str, Any], *, parts: str, resume: bool) -> Path:
    """Prepare ``out_dir``/``parts`` for the units of a study; check the manifest when resuming (module notes)."""
    manifest = {**manifest, "version": __version__}  # source edits within a version are not detected
    out_dir.mkdir(parents=True, exist_ok=True)
    where = out_dir / parts
    path = out_dir / "manifest.json"
    if resume and path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise StudyResumeError(f"{path}: cannot resume: unreadable manifest ({exc})") from None
        for key, want in manifest.items():
            have = old.get(key) if isinstance(old, dict) else None
            if have != want:
                what = "another configuration" if key == "config_hash" else f"{key} = {have!r}, not {want!r}"
                raise StudyResumeError(f"{out_dir}: cannot resume: the study on disk was made with {what}; "
                                       "choose another output directory or run without resume")
    else:
        for old_unit in where.iterdir() if where.is_dir() else ():  # only the units a study writes
            if old_unit.name.startswith(tuple(f"{c}_" for c in _KNOWN_CONTROLLERS)) or old_unit.suffix == ".tmp":
                old_unit.unlink()
        write_json_atomic(path, manifest)
    where.mkdir(exist_ok=True)
    for stale in where.glob(".*.tmp"):  # left by a process killed while writing (never a finished unit)
        stale.unlink()
    return where


def _write_document(path: Path, doc: dict[str, Any]) -> dict[str, Any]:
    """Write ``doc`` as JSON atomically and return it as written (non-finite numbers become ``None``)."""
    write_json_atomic(path, doc)
    return json.loads(path.read_text(encoding="utf-8"))


def _report(progress: Progress | None, done: int, total: int, label: str) -> None:
    if progress is not None:
        progress(done, total, label)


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
def _run(config: Config, plants: PlantBatch, controller: Any, *, seed: int | None = None) -> SimulationResult:
    sc = config.scenario
    return simulate(plants, controller, sc.reference(), t_final=sc.t_final, control_period=sc.control_period,
                    plant_dt=sc.plant_dt, effects=config.effects.build(),
                    seed=config.effects.seed if seed is None else seed, record="full", on_divergence="stop")


def _measure(config: Config, result: SimulationResult, boundary_layer: float) -> NDArray[np.float64]:
    """(batch, len(METRIC_KEYS)) metrics; NaN rows for members that diverged."""
    with np.errstate(all="ignore"):  # a diverged member's NaN samples; its row is discarded below
        rows = evaluate_run(config, result, boundary_layer=boundary_layer)
    m = np.array([[row[k] for k in METRIC_KEYS] for row in rows], dtype=np.float64).reshape(len(rows), -1)
    m[~result.success] = np.nan
    return m


# ------------------------------------------------------------------------------------------ sweeps
def _load_point(path: Path, value: float, controller: str) -> dict[str, Any] | None:
    """A stored sweep row, or None when missing or not intact (then it is recomputed)."""
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ok = (isinstance(row, dict) and row.get("value") == value and row.get("controller") == controller
          and all(k in row for k in METRIC_KEYS))
    return row if ok else None


def _sweep(
    config: Config,
    *,
    parameter: str,
    values: tuple[float, ...],
    controllers: tuple[str, ...],
    design: Callable[[float, tuple[str, ...]], dict[str, tuple[Any, float, Any]]],
    out_dir: str | Path,
    resume: bool,
    progress: Progress | None,
    figure: dict[str, Any],
) -> dict[str, Any]:
    """Run ``design(value, names) -> {name: (controller, Φ, certificate or None)}`` for each value (module notes)."""
    out = Path(out_dir)
    digest = config_hash(config)
    where = _open_store(out, {"study": parameter, "format": _FORMAT, "config_hash": digest}, parts="points",
                        resume=resume)
    total, done = len(values) * len(controllers), 0
    nominal = PlantBatch.from_params([config.nominal_plant()])
    rows: list[dict[str, Any]] = []
    for value in values:
        paths = {c: where / f"{c}_{value!r}.json" for c in controllers}
        stored = {c: _load_point(p, value, c) for c, p in paths.items()} if resume else dict.fromkeys(controllers)
        missing = tuple(c for c in controllers if stored[c] is None)
        built = design(value, missing) if missing else {}
        for c in controllers:
            row = stored[c]
            if row is None:
                controller, phi, cert = built[c]
                m = _measure(config, _run(config, nominal, controller), phi)[0]
                row = {"value": value, "controller": c, **dict(zip(METRIC_KEYS, m.tolist(), strict=True)),
                       "certificate_verdict": None if cert is None else cert.verdict,
                       "certificate_min_margin": None if cert is None else float(cert.min_margin)}
                row = _write_document(paths[c], row)
            rows.append(row)
            done += 1
            _report(progress, done, total, f"{parameter} = {value:g}: {c}" + ("" if c in missing else " (on disk)"))
    doc = _write_document(out / "study.json", {"parameter": parameter, "config_hash": digest, "rows": rows})
    fig = plot_study(rows, parameter=parameter, **figure)
    fig.axes[1].set_yscale("log")  # the chatter (voltage TV) panel: it spans orders of magnitude
    _save_figure(fig, out / "study.png")
    return doc


def boundary_layer_study(
    config: Config,
    *,
    widths: Sequence[float] = BOUNDARY_LAYER_WIDTHS,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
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
        certificate of the fuzzy law, eq. (12), ``None`` for the SMC) and ``study.png``.
    resume : bool
        Keep the points already on disk (module notes).
    progress : callable, optional
        ``progress(done, total, label)`` after each point.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    values = _check_values("widths", widths)
    unc, spec, effects = config.uncertainty(), config.design_spec(), config.effects.build()

    def design(phi: float, names: tuple[str, ...]) -> dict[str, tuple[Any, float, Any]]:
        suite = design_controllers(unc, dataclasses.replace(spec, boundary_layer=phi), effects=effects, only=names)
        return {n: (suite.controllers[n], phi, suite.syntheses[n].certificate if n == "fsmc" else None)
                for n in names}

    return _sweep(config, parameter="boundary_layer", values=values, controllers=("smc", "fsmc"), design=design,
                  out_dir=out_dir, resume=resume, progress=progress,
                  figure={"xlabel": "boundary layer Φ [rad/s]", "title": "Boundary layer: accuracy vs chatter",
                          "log_x": True})


def mf_density_study(
    config: Config,
    *,
    spacings: Sequence[float] = MF_SPACINGS,
    with_fpd: bool = True,
    out_dir: str | Path,
    resume: bool = False,
    progress: Progress | None = None,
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
        Include the fuzzy PD (its synthesis costs ≈ 11 s per spacing with 9 terms; the fuzzy SMC ≈ 1 s).
    out_dir : path
        Writes ``study.json`` (``"parameter": "mf_spacing"``, rows as :func:`boundary_layer_study`) and
        ``study.png``.
    resume : bool
        Keep the points already on disk.
    progress : callable, optional
        ``progress(done, total, label)`` after each point.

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

    return _sweep(config, parameter="mf_spacing", values=values,
                  controllers=("fsmc", "fpd") if with_fpd else ("fsmc",), design=design, out_dir=out_dir,
                  resume=resume, progress=progress,
                  figure={"xlabel": "membership density exponent (larger = denser near zero)",
                          "title": "Membership density: accuracy vs chatter"})


# ------------------------------------------------------------------------------------------ robustness
def _load_chunk(path: Path, span: tuple[int, int]) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """A stored chunk (metrics, success) of members ``span``, or None when missing or not intact (recomputed)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            m, ok, keys, where = z["metrics"], z["success"], tuple(str(k) for k in z["keys"]), tuple(z["span"])
    except (OSError, ValueError, KeyError, EOFError):
        return None
    rows = span[1] - span[0]
    if (m.shape != (rows, len(METRIC_KEYS)) or m.dtype != np.float64 or ok.shape != (rows,) or keys != METRIC_KEYS
            or where != span):
        return None
    return m, ok.astype(bool)


def _chunk_seed(seed: int, chunk: int) -> int:
    """Seed of the random effects in chunk ``chunk``: distinct streams per chunk, fixed by (seed, chunk)."""
    return int(np.random.SeedSequence([seed, chunk]).generate_state(1)[0])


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
) -> dict[str, Any]:
    """Monte Carlo over the uncertainty box: every controller on the same ``samples`` plants.

    The plants are drawn once, ``config.uncertainty().sample(samples, seed=seed)`` (uniform, independent per
    parameter); the controllers are designed once for the nominal plant. Each controller is simulated on
    chunks of ``chunk_size`` plants at a time (one vectorised batch per chunk); each chunk's metrics are
    saved as ``DIR/chunks/CONTROLLER_00003.npz``. Random effects (noise, road grade), if enabled, draw from
    streams fixed by (``config.effects.seed``, chunk index), so a result depends on ``chunk_size`` only then.

    Parameters
    ----------
    config : Config
        The experiment configuration (the uncertainty box comes from its parameter file).
    samples : int
        Number of plants N ≥ 1.
    seed : int
        Seed of the plant sample.
    chunk_size : int
        Plants per vectorised batch and per file ≥ 1.
    controllers : sequence of str
        Names as in :func:`design_controllers`.
    out_dir : path
        Writes ``manifest.json``, ``chunks/``, ``members.npz`` (plant values and every member's metrics),
        ``study.json`` = ``{"parameter": "robustness", "samples", "seed", "chunk_size", "controllers",
        "diverged": {c: n}, "percentiles": {c: {metric: {"p5", "p50", "p95", "mean", "finite"}}}}`` and
        ``robustness.png``. Percentiles are over the members that did not diverge; a settling time that never
        settles is +inf, so a percentile or mean can be infinite (``null`` in JSON; ``finite`` counts the
        finite values).
    resume : bool
        Keep the intact chunks on disk, compute only the others; refuses a directory made with another
        configuration, seed, sample size or chunk size (:class:`StudyResumeError`).
    progress : callable, optional
        ``progress(done, total, label)``: once before the design (done = 0), then after each chunk.

    Returns
    -------
    dict
        The ``study.json`` document.
    """
    samples, chunk_size = _check_count("samples", samples), _check_count("chunk_size", chunk_size)
    seed = _check_count("seed", seed, minimum=0)
    names = _check_controllers(controllers)
    out = Path(out_dir)
    manifest = {"study": "robustness", "format": _FORMAT, "config_hash": config_hash(config), "seed": seed,
                "samples": samples, "chunk_size": chunk_size}
    where = _open_store(out, manifest, parts="chunks", resume=resume)
    unc = config.uncertainty()
    plants = unc.sample(samples, seed=seed)
    spans = [(a, min(a + chunk_size, samples)) for a in range(0, samples, chunk_size)]
    total = len(names) * len(spans)
    stored = {(c, k): _load_chunk(where / f"{c}_{k:05d}.npz", span) if resume else None
              for c in names for k, span in enumerate(spans)}
    todo = tuple(c for c in names if any(stored[c, k] is None for k in range(len(spans))))
    done = total - sum(v is None for v in stored.values())
    suite = None
    if todo:
        _report(progress, done, total, f"designing {', '.join(todo)}")
        suite = design_controllers(unc, config.design_spec(), effects=config.effects.build(), only=todo)
    phi = config.design_spec().boundary_layer
    metrics: dict[str, NDArray[np.float64]] = {}
    success: dict[str, NDArray[np.bool_]] = {}
    for c in names:
        chunks = []
        for k, (a, b) in enumerate(spans):
            chunk = stored[c, k]
            if chunk is None:
                assert suite is not None
                res = _run(config, PlantBatch(plants.values[a:b]), suite.controllers[c],
                           seed=_chunk_seed(config.effects.seed, k))
                chunk = (_measure(config, res, phi), np.asarray(res.success, dtype=bool))
                with atomic_write(where / f"{c}_{k:05d}.npz", binary=True) as fh:
                    np.savez(fh, metrics=chunk[0], success=chunk[1], keys=np.array(METRIC_KEYS),
                             span=np.array([a, b]))
                done += 1
                _report(progress, done, total, f"{c}: chunk {k + 1}/{len(spans)}")
            chunks.append(chunk)
        metrics[c], success[c] = (np.concatenate(part) for part in zip(*chunks, strict=True))
    with atomic_write(out / "members.npz", binary=True) as fh:
        np.savez(fh, plant_values=plants.values, keys=np.array(METRIC_KEYS),
                 **{f"{c}_metrics": metrics[c] for c in names}, **{f"{c}_success": success[c] for c in names})
    doc = {
        "parameter": "robustness", "samples": samples, "seed": seed, "chunk_size": chunk_size,
        "controllers": list(names), "config_hash": manifest["config_hash"],
        "uncertain_parameters": {n: list(unc.interval(n)) for n in unc.names},
        "diverged": {c: int(np.count_nonzero(~success[c])) for c in names},
        "percentiles": {c: {k: _percentiles(metrics[c][:, j]) for j, k in enumerate(METRIC_KEYS)} for c in names},
    }
    doc = _write_document(out / "study.json", doc)
    _save_figure(plot_robustness(metrics, title=f"Robustness: {samples} plants from the uncertainty box (boxes: "
                                                   "quartiles, whiskers: p5–p95)"), out / "robustness.png")
    return doc


_BOX_METRICS = (("rms_error_deg", "RMS error [deg]"), ("hold_error_deg", "hold error [deg]"),
                ("max_error_deg", "max error [deg]"), ("voltage_tv_per_s", "voltage TV [V/s]"))


def plot_robustness(metrics: dict[str, NDArray[np.float64]], *, title: str) -> Figure:
    """Box plots (whiskers at p5 and p95) of four metrics per controller; ``metrics[c]`` is (N, METRIC_KEYS)."""
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
    names = list(metrics)
    for ax, (key, label) in zip(fig.subplots(2, 2).ravel(), _BOX_METRICS, strict=True):
        j = METRIC_KEYS.index(key)
        data = [x[np.isfinite(x)] for x in (metrics[c][:, j] for c in names)]
        ax.boxplot(data, whis=(5, 95), showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(names) + 1), names)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(title)
    return fig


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
        "eval_sampled_s", "simulation_s", <METRIC_KEYS>}, …]}`` and ``complexity.png``.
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
    fpid = suite.controllers["fpid"]
    law = fpid.law  # type: ignore[attr-defined]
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
            "certificate_min_margin": float(suite.syntheses["fpd"].certificate.min_margin) if name == "fpid" else None,
            "eval_one_s": _median_time(lambda s=system, x=x_one: s.evaluate(x), repeats),
            "eval_batch_s": _median_time(lambda s=system, x=x_batch: s.evaluate(x), repeats),
            "eval_sampled_s": _median_time(lambda s=system, x=x_sampled: s.evaluate(x, resolution=101), repeats),
            "simulation_s": sim_s, **dict(zip(METRIC_KEYS, m.tolist(), strict=True)),
        })
    _report(progress, 3, 3, "done")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"parameter": "complexity", "n_terms": n_terms, "batch": batch, "sampled_batch": sampled_batch,
           "repeats": repeats, "rows": rows}
    doc = _write_document(out / "study.json", doc)
    _save_figure(_plot_complexity(rows, batch=batch, sampled_batch=sampled_batch), out / "complexity.png")
    return doc


def _plot_complexity(rows: list[dict[str, Any]], *, batch: int, sampled_batch: int) -> Figure:
    fig = Figure(figsize=(11.0, 3.6), layout="constrained")
    ax_rules, ax_time, ax_err = fig.subplots(1, 3)
    names = [f"{r['controller']}\n({r['inputs']} inputs)" for r in rows]
    x = np.arange(len(rows))
    ax_rules.bar(x, [r["rules"] for r in rows], color=["tab:blue", "tab:orange"])
    ax_rules.set_ylabel("rules")
    width = 0.38
    ax_time.bar(x - width / 2, [1e6 * r["eval_batch_s"] / batch for r in rows], width,
                label=f"exact, batch {batch}")
    ax_time.bar(x + width / 2, [1e6 * r["eval_sampled_s"] / sampled_batch for r in rows], width,
                label=f"sampled (101 pts), batch {sampled_batch}")
    ax_time.set_yscale("log")
    ax_time.set_ylabel("evaluation time per input [µs]")
    ax_time.legend(fontsize=8)
    ax_err.bar(x - width / 2, [r["rms_error_deg"] for r in rows], width, label="RMS")
    ax_err.bar(x + width / 2, [r["hold_error_deg"] for r in rows], width, label="hold")
    ax_err.set_ylabel("tracking error [deg]")
    ax_err.legend(fontsize=8)
    for ax in (ax_rules, ax_time, ax_err):
        ax.set_xticks(x, names)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Rule-base complexity: P(I+D) versus three-input fuzzy PID")
    return fig


def _save_figure(fig: Figure, path: Path) -> None:
    with atomic_write(path, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=120)
