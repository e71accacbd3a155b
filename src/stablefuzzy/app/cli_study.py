"""``stablefuzzy study …``: the studies of :mod:`stablefuzzy.app.experiments.studies` on the command line.

A thin layer: parse and validate the options (a bad value is a :class:`click.BadParameter` naming the option,
which the application's ``main()`` prints as one line with exit code 2), run the study with a rich progress
bar on stderr, and print a short table of its results on stdout. The application registers the group with
``app.add_command(study)``. ``--scheduler`` / ``--workers`` run the units on a Dask cluster (the ``[dask]``
extra); a cluster that cannot be used is reported as a bad value of that option, before any long work.
"""

from __future__ import annotations

import contextlib
import importlib
import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from stablefuzzy._constants import CHATTER_HF_FRACTION, CONTROLLER_NAMES
from stablefuzzy.app import _defaults
from stablefuzzy.app.cli_support import NO_CACHE, check_writable, result_cache
from stablefuzzy.app.cli_tune import _LAWS, _objective
from stablefuzzy.interop.distributed import ClusterError

if TYPE_CHECKING:
    from stablefuzzy.app.config import load_config
    from stablefuzzy.app.experiments import path_tracking, studies, tuning_study
    from stablefuzzy.app.report.path_figures import write_path_tracking_report
    from stablefuzzy.app.report.study_figures import write_study_figure
    from stablefuzzy.app.report.tuning_figures import write_tuning_report

#: Imported by :func:`_load` when a study runs, not at import (``stablefuzzy --help`` stays fast).
_DEFERRED = {"load_config": ("stablefuzzy.app.config", "load_config"),
             "studies": ("stablefuzzy.app.experiments.studies", None),
             "path_tracking": ("stablefuzzy.app.experiments.path_tracking", None),
             "write_path_tracking_report": ("stablefuzzy.app.report.path_figures", "write_path_tracking_report"),
             "write_study_figure": ("stablefuzzy.app.report.study_figures", "write_study_figure"),
             "tuning_study": ("stablefuzzy.app.experiments.tuning_study", None),
             "write_tuning_report": ("stablefuzzy.app.report.tuning_figures", "write_tuning_report")}


def _load() -> None:
    """Bind the names of :data:`_DEFERRED` in this module (a name already bound is kept)."""
    names = globals()
    for name, (module, attribute) in _DEFERRED.items():
        if name not in names:
            loaded = importlib.import_module(module)
            names[name] = loaded if attribute is None else getattr(loaded, attribute)


def __getattr__(name: str) -> Any:
    if name in _DEFERRED:
        _load()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["study"]

_KNOWN = CONTROLLER_NAMES


class _NumberList(click.ParamType):
    """A comma-separated list of distinct finite numbers > 0, e.g. ``0.1,0.2,0.4``."""

    name = "LIST"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple[float, ...]:
        if isinstance(value, tuple):
            return value
        text = str(value)
        items = [p.strip() for p in text.split(",")]
        try:
            numbers = tuple(float(p) for p in items)
        except ValueError:
            self.fail(f"{text!r} is not a comma-separated list of numbers (e.g. 0.1,0.2,0.4)", param, ctx)
        bad = [p for p, v in zip(items, numbers, strict=True) if not (math.isfinite(v) and v > 0)]
        if bad:
            self.fail(f"{bad[0]!r} in {text!r}: every value must be a finite number > 0", param, ctx)
        if len(set(numbers)) != len(numbers):
            self.fail(f"{text!r} repeats a value", param, ctx)
        return numbers


class _NameList(click.ParamType):
    """A comma-separated list of distinct names among ``choices`` (default: the controllers), each a ``what``."""

    name = "NAMES"

    def __init__(self, choices: Sequence[str] = _KNOWN, what: str = "controller") -> None:
        self.choices, self.what = tuple(choices), what

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> tuple[str, ...]:
        if isinstance(value, tuple):
            return value
        text = str(value)
        names = tuple(p.strip() for p in text.split(","))
        unknown = [n for n in names if n not in self.choices]
        if unknown:
            self.fail(f"{unknown[0]!r} in {text!r} is not a {self.what}; choose from {', '.join(self.choices)}",
                      param, ctx)
        if len(set(names)) != len(names):
            self.fail(f"{text!r} repeats a {self.what}", param, ctx)
        return names


def _common(name: str, *, resume: bool = True) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """The options every study shares: --config, --out (default results/study-NAME) and, optionally, --resume."""

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        if resume:
            fn = click.option("--resume", is_flag=True,
                              help="Keep the finished parts in --out and compute only the rest (same configuration "
                                   "and sizes required).")(fn)
        fn = click.option("--out", type=click.Path(file_okay=False, path_type=Path),
                          default=Path("results") / f"study-{name}", show_default=True,
                          help="Directory for study.json, the figures and the saved parts.")(fn)
        return click.option("--config", "config_file", type=click.Path(dir_okay=False, path_type=Path),
                            default=None, help="Configuration TOML (default: the packaged defaults).")(fn)

    return decorate


def _cluster(fn: Callable[..., Any]) -> Callable[..., Any]:
    """The options of distributed execution: --scheduler ADDRESS or --workers N (neither: this process)."""
    fn = click.option("--workers", type=click.IntRange(min=1), default=None, metavar="N",
                      help="Run on a local Dask cluster of N worker processes (needs the [dask] extra).")(fn)
    return click.option("--scheduler", metavar="ADDRESS", default=None,
                        help="Run the parts as tasks on the Dask scheduler at ADDRESS (tcp://HOST:PORT); its workers "
                             "need this version of stablefuzzy (and the [dask] extra here).")(fn)


@contextlib.contextmanager
def _cluster_errors() -> Iterator[None]:
    """Report a cluster that cannot be used as a bad value of its option (one line, exit code 2)."""
    try:
        yield
    except ClusterError as exc:
        raise click.BadParameter(str(exc), param_hint=f"'--{exc.option}'") from None


@contextlib.contextmanager
def _progress(title: str) -> Iterator[Callable[[int, int, str], None]]:
    """A rich progress bar on stderr (a terminal only), fed by the library's ``progress(done, total, label)``."""
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
               TextColumn("{task.fields[label]}"))
    console = Console(stderr=True)
    if not console.is_terminal:  # a pipe or a file: no bar (and nothing written, whatever rich's version)
        yield lambda done, total, label: None
        return
    with Progress(*columns, console=console, transient=True) as bar:
        task = bar.add_task(title, total=None, label="")

        def update(done: int, total: int, label: str) -> None:
            bar.update(task, completed=done, total=total, label=label)

        yield update


def _fmt(x: Any, digits: int = 3) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.{digits}g}" if math.isfinite(x) else str(x)
    return str(x)


def _print_table(title: str, header: Sequence[str], rows: Sequence[Sequence[Any]], written: Sequence[Path]) -> None:
    # Everything is escaped: rich would take "[deg]" or "[V/s]" for markup and drop the unit (issue 19).
    table = Table(title=escape(title))
    for h in header:
        table.add_column(escape(h), justify="left" if h == "controller" else "right", min_width=len(h))
    for row in rows:
        table.add_row(*(escape(_fmt(v)) for v in row))
    console = Console()
    if not console.is_terminal:  # a pipe or a file: do not squeeze the table into 80 columns
        console = Console(width=120)
    console.print(table)
    console.print(escape("wrote " + ", ".join(str(p) for p in written)), soft_wrap=True)


def _print_sweep(doc: dict[str, Any], out: Path, label: str) -> None:
    def hf(x: float | None) -> Any:  # flagged where it is shown (CHATTER_HF_FRACTION)
        return f"{x:.3g} chatter" if x is not None and x >= CHATTER_HF_FRACTION else x

    rows = [(r["value"], r["controller"], r["rms_error_deg"], r["hold_error_deg"], r["voltage_tv_per_s"],
             hf(r["voltage_hf_fraction"]), r.get("certificate_verdict")) for r in doc["rows"]]
    _print_table(f"{label}: accuracy vs chatter (nominal plant)",
                 (label, "controller", "RMS [deg]", "hold [deg]", "TV [V/s]", "HF fraction", "eq. 12/14"), rows,
                 (out / "study.json", out / "study.png"))
    unproven = [r for r in doc["rows"] if r.get("unproven")]
    if unproven:
        Console(stderr=True, highlight=False).print(escape(
            f"{len(unproven)} of {len(doc['rows'])} designs could not be proven (flagged in study.json, no metrics): "
            + "; ".join(f"{r['controller']} at {doc['parameter']} = {r['value']:g}" for r in unproven)),
            soft_wrap=True)


@click.group()
def study() -> None:
    """Studies beyond the paper's comparison: boundary layer, membership density, robustness, complexity, path
    tracking, tuning."""


@study.command("boundary-layer")
@click.option("--widths", type=_NumberList(), default=",".join(map(str, _defaults.BOUNDARY_LAYER_WIDTHS)),
              show_default=True, help="Boundary layers Φ [rad/s], comma-separated.")
@_common("boundary-layer")
@_cluster
def boundary_layer(widths: tuple[float, ...], config_file: Path | None, out: Path, resume: bool,
                   scheduler: str | None, workers: int | None) -> None:
    """SMC and its fuzzy SMC for each boundary layer Φ: tracking error versus chatter."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    with _cluster_errors(), _progress("boundary layer") as progress:
        doc = studies.boundary_layer_study(config, widths=widths, out_dir=out, resume=resume, progress=progress,
                                           scheduler=scheduler, workers=workers)
    write_study_figure(out, doc)
    _print_sweep(doc, out, "Φ [rad/s]")


@study.command("mf-density")
@click.option("--spacings", type=_NumberList(), default=",".join(map(str, _defaults.MF_SPACINGS)),
              show_default=True, help="Partition exponents (1 = uniform, larger = denser near zero), comma-separated.")
@click.option("--with-fpd/--without-fpd", default=True, show_default=True,
              help="Include the fuzzy PD (its synthesis costs about ten times the fuzzy SMC's per spacing).")
@_common("mf-density")
@_cluster
def mf_density(spacings: tuple[float, ...], with_fpd: bool, config_file: Path | None, out: Path, resume: bool,
               scheduler: str | None, workers: int | None) -> None:
    """Fuzzy SMC (and fuzzy PD) for each membership density: tracking error versus chatter."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    with _cluster_errors(), _progress("membership density") as progress:
        doc = studies.mf_density_study(config, spacings=spacings, with_fpd=with_fpd, out_dir=out, resume=resume,
                                       progress=progress, scheduler=scheduler, workers=workers)
    write_study_figure(out, doc)
    _print_sweep(doc, out, "spacing")


@study.command("robustness")
@click.option("--samples", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Plants drawn from the uncertainty box.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the plant sample.")
@click.option("--chunk-size", type=click.IntRange(min=1), default=250, show_default=True,
              help="Plants per vectorised batch and per saved chunk.")
@click.option("--controllers", type=_NameList(), default=",".join(_defaults.ROBUSTNESS_CONTROLLERS),
              show_default=True, help="Controllers to compare, comma-separated.")
@_common("robustness")
@_cluster
def robustness(*, samples: int, seed: int, chunk_size: int, controllers: tuple[str, ...], config_file: Path | None,
               out: Path, resume: bool, scheduler: str | None, workers: int | None) -> None:
    """Monte Carlo over the uncertainty box: percentiles of every metric per controller, box plots."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    try:
        with _cluster_errors(), _progress("robustness") as progress:
            doc = studies.robustness_study(config, samples=samples, seed=seed, chunk_size=chunk_size,
                                           controllers=controllers, out_dir=out, resume=resume, progress=progress,
                                           scheduler=scheduler, workers=workers)
    except KeyboardInterrupt:  # main() prints the one line and exits with 130
        raise click.Abort(f"interrupted; the finished chunks are kept in {out} (rerun with --resume)") from None
    write_study_figure(out, doc)
    rows = []
    for c in doc["controllers"]:
        p = doc["percentiles"][c]
        rows.append((c, doc["diverged"][c], p["rms_error_deg"]["p50"], p["rms_error_deg"]["p95"],
                     p["hold_error_deg"]["p50"], p["hold_error_deg"]["p95"], p["voltage_tv_per_s"]["p50"]))
    _print_table(f"Robustness: {samples} plants (seed {seed}); errors [deg], TV [V/s]",
                 ("controller", "diverged", "RMS p50", "RMS p95", "hold p50", "hold p95", "TV p50"),
                 rows, (out / "study.json", out / "robustness.png", out / "members.npz"))


def _odd(ctx: click.Context, param: click.Parameter, value: int) -> int:
    if value % 2 == 0:
        raise click.BadParameter(f"{value} must be odd", ctx=ctx, param=param)
    return value


@study.command("complexity")
@click.option("--n-terms", type=click.IntRange(min=3, max=15), default=7, show_default=True, callback=_odd,
              help="Terms per input (odd): n × n P(I+D) against the n × n × n three-input fuzzy PID.")
@click.option("--repeats", type=click.IntRange(min=1), default=7, show_default=True,
              help="Timing repeats (the median is reported).")
@click.option("--batch", type=click.IntRange(min=1), default=10_000, show_default=True,
              help="Batch size of the exact-path timing.")
@_common("complexity", resume=False)
def complexity(n_terms: int, repeats: int, batch: int, config_file: Path | None, out: Path) -> None:
    """Rule count, evaluation time and tracking of the P(I+D) against the three-input fuzzy PID."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    with _progress("complexity") as progress:
        doc = studies.complexity_study(config, out_dir=out, n_terms=n_terms, repeats=repeats, batch=batch,
                                       progress=progress)
    write_study_figure(out, doc)
    rows = [(r["controller"], r["rules"], 1e6 * r["eval_one_s"], 1e6 * r["eval_batch_s"] / doc["batch"],
             1e6 * r["eval_sampled_s"] / doc["sampled_batch"], r["rms_error_deg"], r["hold_error_deg"])
            for r in doc["rows"]]
    _print_table("Complexity: evaluation [µs] (median on this machine), errors [deg]",
                 ("controller", "rules", "1 input", "exact/input", "sampled/input", "RMS", "hold"), rows,
                 (out / "study.json", out / "complexity.png"))


def _waypoints(ctx: click.Context, param: click.Parameter, value: Path | None) -> Any:
    """The path through the waypoints of the file, read once, now (a malformed file: a bad value of the option)."""
    if value is None:
        return None
    from stablefuzzy.errors import PathFormatError
    from stablefuzzy.tracking import read_waypoints

    try:
        return read_waypoints(value)
    except PathFormatError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None


@study.command("path-tracking")
@click.option("--controllers", type=_NameList(), default=",".join(_KNOWN), show_default=True,
              help="Steer controllers, comma-separated (the ideal steer γ = γ_d always runs as the reference).")
@click.option("--outer", type=_NameList(_defaults.TRACKING_OUTER_LOOPS, "outer loop"),
              default=",".join(_defaults.TRACKING_OUTER_LOOPS), show_default=True,
              help="Outer loops (Stanley: front axle; pure pursuit: rear axle), comma-separated.")
@click.option("--paths", type=_NameList(_defaults.TRACKING_PATH_CHOICES, "path"),
              default=",".join(_defaults.TRACKING_PATHS), show_default=True,
              help="Paths, comma-separated; \"line\": a straight line started 0.5 m off it, with the proven "
                   "lateral-error tube of Stanley drawn (docs/tracking.md).")
@click.option("--waypoints", type=click.Path(dir_okay=False, exists=True, path_type=Path), default=None,
              callback=_waypoints, help="A CSV of waypoints x,y [m]: one more path (\"waypoints\").")
@click.option("--speeds", type=_NumberList(), default=",".join(map(str, _defaults.TRACKING_SPEEDS)),
              show_default=True, help="Drive speeds [m/s], comma-separated.")
@click.option("--plants", type=click.IntRange(min=1), default=_defaults.TRACKING_PLANTS, show_default=True,
              help="Plants drawn from the uncertainty box (the nominal plant runs besides; a cell costs about as "
                   "much for 1 as for 20: the default study, 162 cells of 40 s, takes ≈ 12 min in one process).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the plant sample.")
@click.option("--t-final", type=click.FloatRange(min=0.0, min_open=True), default=_defaults.TRACKING_T_FINAL,
              show_default=True, help="Length of each run [s] (a multiple of the control period; metrics after "
                                      "the first 5 s).")
@_common("path-tracking")
@_cluster
@NO_CACHE
def path_tracking_command(*, controllers: tuple[str, ...], outer: tuple[str, ...], paths: tuple[str, ...],
                          waypoints: Any, speeds: tuple[float, ...], plants: int, seed: int, t_final: float,
                          config_file: Path | None, out: Path, resume: bool, scheduler: str | None,
                          workers: int | None, no_cache: bool) -> None:
    """Every steer controller under Stanley and pure pursuit, on paths and speeds, over a population of plants:
    lateral error of the tracked axle with intervals, the ranking, figures and path_tracking.html."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    check_writable(out, directory=True)
    options: dict[str, Any] = {"controllers": controllers, "outer_loops": outer, "paths": paths, "waypoints": waypoints,
               "speeds": speeds, "t_final": t_final}
    try:
        path_tracking.check_options(config, **options, settle=path_tracking.SETTLE)
    except ValueError as exc:  # only t_final can still be refused here: the others are checked by their types
        raise click.BadParameter(str(exc), param_hint="'--t-final'") from None
    try:
        with _cluster_errors(), _progress("path tracking") as progress:
            doc = path_tracking.path_tracking_study(config, **options, plants=plants, seed=seed, out_dir=out,
                                                    resume=resume, progress=progress, scheduler=scheduler,
                                                    workers=workers, cache=result_cache(no_cache),
                                                    render=write_path_tracking_report)
    except KeyboardInterrupt:  # main() prints the one line and exits with 130
        raise click.Abort(f"interrupted; the finished cells are kept in {out} (rerun with --resume)") from None
    rows = [(block["outer_loop"], block["tracked_axle"], r["rank"], r["controller"],
             *_mm(r["lateral_rms_m"])) for block in doc["ranking"] for r in block["controllers"]]
    _print_table(f"Path tracking: {plants} plants (seed {seed}), mean lateral RMS over paths and speeds [mm]",
                 ("outer loop", "axle", "rank", "controller", "mean", "95 % low", "95 % high"), rows,
                 (out / "results" / "path_tracking.json", out / "results" / "path_tracking.csv",
                  out / "results" / "path_tracking.html"))


def _mm(stat: dict[str, Any]) -> tuple[float | None, float | None, float | None]:
    scaled = [None if x is None else 1e3 * x for x in (stat["mean"], *stat["ci"])]
    return scaled[0], scaled[1], scaled[2]


@study.command("tuning")
@click.option("--laws", type=_NameList(_LAWS, "tunable law"), default="fpd,fpid",
              show_default=True, help="Fuzzy laws to tune, comma-separated.")
@click.option("--budget", type=click.IntRange(min=1), default=60, show_default=True,
              help="Candidates of the differential evolution; random search gets up to 10 × as many, but no more "
                   "full certificates than DE spent.")
@click.option("--plants", type=click.IntRange(min=1, max=1000), default=16, show_default=True,
              help="Search population: the nominal plant and PLANTS − 1 draws from the box (seed --seed).")
@click.option("--eval-plants", type=click.IntRange(min=1), default=200, show_default=True,
              help="Evaluation population, distinct from the search one (seed --seed + 1); intervals from 5 plants.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the searches, the search population and the bootstrap.")
@click.option("--objective", default="rms=1,tv=1", show_default=True, callback=_objective,
              help="The tuner's weighted soft goals, each relative to the default design: rms, tv, hold.")
@_common("tuning")
def tuning_command(*, laws: tuple[str, ...], budget: int, plants: int, eval_plants: int, seed: int,
                   objective: dict[str, float], config_file: Path | None, out: Path, resume: bool) -> None:
    """Per fuzzy law: the default design, the certified tuner (differential evolution) and random search at equal
    full certificates, compared on fresh plants; Pareto fronts, tuning.csv and tuning.html."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_file)
    check_writable(out, directory=True)
    options: dict[str, Any] = {"laws": laws, "budget": budget, "plants": plants, "eval_plants": eval_plants,
                               "seed": seed, "weights": objective}
    tuning_study.check_options(config, **options)
    try:
        with _progress("tuning") as progress:
            doc = tuning_study.tuning_study(config, **options, out_dir=out, resume=resume, progress=progress,
                                            render=write_tuning_report)
    except KeyboardInterrupt:  # main() prints the one line and exits with 130
        raise click.Abort(f"interrupted; the evaluated candidates are kept in {out / 'stores'} (rerun with "
                          "--resume)") from None
    rows = [(block["law"], *_tuning_row(block, d)) for block in doc["laws"] for d in block["designs"]]
    results = out / "results"
    _print_table(f"Tuning: {eval_plants} evaluation plants (seed {seed + 1}); means [95 % interval]",
                 ("law", "design", "RMS [deg]", "TV [V/s]", "cands", "certs", "margin", "sampled", "vs default"),
                 rows, (results / "tuning.json", results / "tuning.csv", results / "tuning.html"))


def _tuning_row(block: dict[str, Any], design: dict[str, Any]) -> tuple[Any, ...]:
    """One design's row of the printed table (a search that found nothing: its status instead of numbers)."""
    if design["status"] not in ("designed", "certified"):
        return design["design"], design["status"], "", "", "", "", "", ""
    ev = design["evaluation"]
    versus = {c["design"]: c["verdict"] for c in block["comparisons"] if c["against"] == "default"}

    def stat(key: str) -> str:
        s = ev[key]
        lo, hi = s["ci"]
        return _fmt(s["mean"]) + ("" if lo is None else f" [{_fmt(lo)}, {_fmt(hi)}]")

    return (design["design"], stat("rms_error_deg"), stat("voltage_tv_per_s"), design["candidates"],
            design["certificates"], design["proven_margin"], design["sampled_verdict"],
            versus.get(design["design"], "—"))
