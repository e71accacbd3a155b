"""Command line of stablefuzzy: a thin layer over the library.

Every error caused by bad input is printed as one line on stderr and exits with code 2 (never a traceback).
"""

from __future__ import annotations

import contextlib
import importlib
import math
import re
import sys
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import click
import tomli_w
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from stablefuzzy._constants import CHATTER_HF_FRACTION, CONTROLLER_NAMES, SAMPLED_LAWS
from stablefuzzy._pool import SharedPool
from stablefuzzy._version import __version__
from stablefuzzy.app.cli_study import study
from stablefuzzy.app.cli_support import (
    NO_CACHE,
    check_writable,
    phase_progress,
    previous_timings,
    result_cache,
    run_pool,
    witness_text,
)
from stablefuzzy.app.cli_tune import tune
from stablefuzzy.app.cli_vehicle import datasheet, excite, identify, log
from stablefuzzy.errors import DuplicateNameWarning, InputRowError, NoRuleFiredError, StableFuzzyError

if TYPE_CHECKING:
    import numpy as np
    from matplotlib.figure import Figure
    from numpy.typing import NDArray

    from stablefuzzy._atomic import atomic_directory, atomic_write, write_json_atomic
    from stablefuzzy.app.config import DEFAULT_CONFIG_TOML, law_section, load_config
    from stablefuzzy.app.experiments.paper import PaperResult, run_paper
    from stablefuzzy.app.report.fuzzy_figures import plot_curve, plot_surface, plot_terms
    from stablefuzzy.app.report.paper_report import metric_rows, write_outputs
    from stablefuzzy.app.report.paper_sections import METRIC_DEFINITIONS
    from stablefuzzy.fuzzy import FuzzySystem, LinguisticVariable
    from stablefuzzy.io import load_fis
    from stablefuzzy.suite import design_controllers, sampled_certificates
    from stablefuzzy.tightest import tightest_design

#: What the commands use, imported by :func:`_load` when a command runs — not at import: ``stablefuzzy
#: --version`` and ``--help`` load none of the numerical modules (≤ 1 s, issue 19).
_DEFERRED = {
    "np": ("numpy", None), "Figure": ("matplotlib.figure", "Figure"),
    "DEFAULT_CONFIG_TOML": ("stablefuzzy.app.config", "DEFAULT_CONFIG_TOML"),
    "load_config": ("stablefuzzy.app.config", "load_config"), "law_section": ("stablefuzzy.app.config", "law_section"),
    "ResultCache": ("stablefuzzy.cache", "ResultCache"),
    "run_paper": ("stablefuzzy.app.experiments.paper", "run_paper"),
    "write_json_atomic": ("stablefuzzy._atomic", "write_json_atomic"),
    "plot_curve": ("stablefuzzy.app.report.fuzzy_figures", "plot_curve"),
    "plot_surface": ("stablefuzzy.app.report.fuzzy_figures", "plot_surface"),
    "plot_terms": ("stablefuzzy.app.report.fuzzy_figures", "plot_terms"),
    "metric_rows": ("stablefuzzy.app.report.paper_report", "metric_rows"),
    "write_outputs": ("stablefuzzy.app.report.paper_report", "write_outputs"),
    "METRIC_DEFINITIONS": ("stablefuzzy.app.report.paper_sections", "METRIC_DEFINITIONS"),
    "load_fis": ("stablefuzzy.io", "load_fis"), "atomic_write": ("stablefuzzy._atomic", "atomic_write"),
    "atomic_directory": ("stablefuzzy._atomic", "atomic_directory"),
    "design_controllers": ("stablefuzzy.suite", "design_controllers"),
    "sampled_certificates": ("stablefuzzy.suite", "sampled_certificates"),
    "tightest_design": ("stablefuzzy.tightest", "tightest_design"),
}


def _load(*only: str) -> None:
    """Bind the names of :data:`_DEFERRED` (or ``only`` these) here; a name already bound (by a test) is kept."""
    names = globals()
    for name, (module, attribute) in _DEFERRED.items():
        if name not in names and (not only or name in only):
            loaded = importlib.import_module(module)
            names[name] = loaded if attribute is None else getattr(loaded, attribute)


def __getattr__(name: str) -> Any:
    """``cli.run_paper`` and the rest of :data:`_DEFERRED` before any command ran (loads them)."""
    if name in _DEFERRED:
        _load()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_FIELD_SEP_RE = re.compile(r"\s*,\s*|\s+")


@click.group(context_settings={"help_option_names": ["-h", "--help"]}, no_args_is_help=False)
@click.version_option(__version__, "--version", prog_name="stablefuzzy")
def app() -> None:
    """Design, certify, simulate and compare stable fuzzy controllers for AGV steering."""


# ------------------------------------------------------------------------------------------ fis
@app.group(no_args_is_help=False)
def fis() -> None:
    """Evaluate, inspect and plot MATLAB .fis fuzzy systems."""


_FIS_FILE = click.Path(dir_okay=False, path_type=Path)
_OUTPUT = click.option("--output", "output_name", default=None, metavar="NAME",
                       help="Only this output (default: every output; plot: the first).")


def _output_index(system: FuzzySystem, name: str | None) -> int | None:
    """Index of the output labelled ``name`` (None: all), or a usage error naming the outputs."""
    if name is None:
        return None
    names = list(system.variable_labels[system.n_inputs :])  # unique labels: out, out_2, … when names repeat
    if name not in names:
        raise click.BadParameter(f"{name!r} is not an output of {system.name!r} (outputs: {', '.join(names)})",
                                 param_hint="'--output'")
    return names.index(name)


def _read_rows(stream: TextIO, source: str, n_inputs: int) -> tuple[NDArray[np.float64], list[int]]:
    """Rows of inputs (whitespace or comma separated; blank lines and ``#`` comments skipped) and their lines."""
    rows: list[list[float]] = []
    lines: list[int] = []
    for no, raw in enumerate(stream, start=1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        fields = _FIELD_SEP_RE.split(text)
        for value in fields:
            if not _NUMBER_RE.fullmatch(value) or not math.isfinite(float(value)):  # 1e400 overflows to inf
                raise InputRowError(f"{source}:{no}: {value!r} is not a finite number")
        if len(fields) != n_inputs:
            raise InputRowError(f"{source}:{no}: expected {n_inputs} values, got {len(fields)}: {text!r}")
        rows.append([float(v) for v in fields])
        lines.append(no)
    return np.array(rows, dtype=np.float64).reshape(len(rows), n_inputs), lines


def _no_fire_line(system: FuzzySystem, x: NDArray[np.float64], lines: list[int]) -> int | None:
    """Input line of the first row where no rule acting on some output fires."""
    w = system.firing_strengths(x)
    for k in range(x.shape[0]):
        for o in range(system.n_outputs):
            on = [r for r, rule in enumerate(system.rules) if rule.consequent[o] is not None]
            if not np.any(w[k, on] > 0):
                return lines[k]
    return None


@fis.command("eval")
@click.argument("file", type=_FIS_FILE)
@click.option(
    "--input",
    "input_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Read input rows from this file instead of stdin.",
)
@click.option(
    "--resolution",
    type=click.IntRange(min=2),
    default=None,
    help="Sample the output range on N points (MATLAB's evalfis uses 101); default exact.",
)
@click.option(
    "--no-fire",
    type=click.Choice(["raise", "midpoint"]),
    default="raise",
    show_default=True,
    help="Where no rule fires: fail, or return the middle of the output range (as MATLAB).",
)
@_OUTPUT
def fis_eval(
    file: Path, input_file: Path | None, resolution: int | None, no_fire: str, output_name: str | None
) -> None:
    """Evaluate FILE.fis on rows of inputs; print one row of outputs per input row."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    system = load_fis(file, no_fire=no_fire)
    only = _output_index(system, output_name)
    if input_file is None:
        x, lines = _read_rows(sys.stdin, "<stdin>", system.n_inputs)
    else:
        try:
            with input_file.open(encoding="utf-8") as fh:
                x, lines = _read_rows(fh, str(input_file), system.n_inputs)
        except UnicodeDecodeError as exc:
            raise InputRowError(f"--input {input_file}: not a text file (byte {exc.start} is not UTF-8)") from None
    if x.shape[0] == 0:
        return
    try:
        y = system.evaluate(x, resolution=resolution)
    except NoRuleFiredError as exc:
        line = _no_fire_line(system, x, lines)
        raise NoRuleFiredError(f"input line {line}: {exc}" if line is not None else str(exc)) from None
    if only is not None:
        y = y[:, only : only + 1]
    click.echo("\n".join(" ".join(f"{v:.17g}" for v in row) for row in y))


def _term_text(var: LinguisticVariable) -> str:
    return ", ".join(f"{t.name} {t.mf.matlab_name}[{' '.join(f'{p:g}' for p in t.mf.params)}]" for t in var.terms)


def _summary(system: FuzzySystem, only: int | None = None) -> list[str]:
    lines = [
        f"{system.name}: {system.kind}, {system.n_inputs} inputs, {system.n_outputs} outputs, "
        f"{len(system.rules)} rules",
        f"  operators: and={system.and_method} or={system.or_method} implication={system.implication} "
        f"aggregation={system.aggregation} defuzzification={system.defuzzification} no_fire={system.no_fire}",
    ]
    for role, variables in (("input", system.inputs), ("output", system.outputs)):
        for k, var in enumerate(variables, start=1):
            if role == "output" and only is not None and k - 1 != only:
                continue
            lines.append(
                f"  {role} {k} {var.name} [{var.range[0]:g}, {var.range[1]:g}] ({var.n_terms} terms): {_term_text(var)}"
            )
    lines.append(f"  exact fast path: {'yes' if system.is_exact else 'no'}")
    lines.append(f"  rule grid (only active rules visited): {'yes' if system.uses_rule_grid else 'no'}")
    lines.append(f"  strong-partition closed form: {'yes' if system.uses_strong_partitions else 'no'}")
    if only is not None:
        acting = sum(r.consequent[only] is not None for r in system.rules)
        lines.append(f"  rules acting on {system.outputs[only].name}: {acting}")
    return lines


@fis.command("show")
@click.argument("file", type=_FIS_FILE)
@_OUTPUT
def fis_show(file: Path, output_name: str | None) -> None:
    """Print a summary of FILE.fis: kind, operators, variables, rules, fast paths."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    system = load_fis(file)
    click.echo("\n".join(_summary(system, _output_index(system, output_name))))


def _save_figure(fig: Figure, out: Path) -> None:
    fmt = out.suffix[1:].lower() or "png"
    with atomic_write(out, binary=True) as fh:
        fig.savefig(fh, format=fmt, dpi=120)


def _figure(system: FuzzySystem, output: int) -> Figure:
    if system.n_inputs == 2:
        return plot_surface(system, output=output)
    if system.n_inputs == 1:
        return plot_curve(system, output=output)
    fig = Figure(figsize=(6.4, 3.2 * system.n_inputs), layout="constrained")
    for var, ax in zip(system.inputs, fig.subplots(system.n_inputs, 1, squeeze=False)[:, 0], strict=True):
        plot_terms(var, ax=ax)
    return fig


@fis.command("plot")
@click.argument("file", type=_FIS_FILE)
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="Image file to write (PNG; format from the suffix).",
)
@_OUTPUT
def fis_plot(file: Path, out: Path, output_name: str | None) -> None:
    """Plot FILE.fis: the control surface of a two-input system, the input→output curve of a one-input system,
    otherwise the terms of every input."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    fmt = out.suffix[1:].lower() or "png"
    known = Figure().canvas.get_supported_filetypes()
    if fmt not in known:
        raise click.BadParameter(f"{out}: format {fmt!r} is not one matplotlib writes ({', '.join(sorted(known))})",
                                 param_hint="'--out'")
    system = load_fis(file, no_fire="midpoint")  # a plot shows MATLAB's value where no rule fires
    _save_figure(_figure(system, _output_index(system, output_name) or 0), out)


# ------------------------------------------------------------------------------------------ export
@app.group("export", no_args_is_help=False)
def export_group() -> None:
    """Export fuzzy systems and designed controllers as code."""


@export_group.command("c")
@click.argument("file", type=_FIS_FILE, required=False)
@click.option("--controller", type=click.Choice(CONTROLLER_NAMES), default=None,
              help="A designed controller of the suite (laws from --config or synthesised): NAME_step in C.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Configuration TOML the --controller is designed from (default: the built-in defaults).")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Directory for NAME.h, NAME.c and NAME_cli.c (NAME: the file's stem or the controller's name).")
@click.option("--precision", type=click.Choice(["double", "single"]), default="double", show_default=True,
              help="C type; single measures and prints its error bound (needs a C compiler).")
@click.option("--no-fire", type=click.Choice(["raise", "midpoint"]), default="raise", show_default=True,
              help="FILE.fis: where no rule fires, NaN and an error code, or the middle of the output range.")
def export_c_command(file: Path | None, controller: str | None, config_path: Path | None, out: Path,
                     precision: str, no_fire: str) -> None:
    """Write FILE.fis (Sugeno, or Mamdani with triangular/trapezoidal outputs) or a designed controller as C99:
    see docs/deploy.md."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    from stablefuzzy.io.c_export import export_c

    if controller is not None:
        if file is not None:
            raise click.UsageError("give FILE.fis or --controller NAME, not both")
        _export_controller(controller, config_path, out, precision)
        return
    if file is None:
        raise click.UsageError("give FILE.fis (or --controller NAME)")
    # The file's name, not its path: the header says how to regenerate it, not where this machine keeps it.
    done = export_c(load_fis(file, no_fire=no_fire), out, name=file.stem, precision=precision, source=file.name)
    click.echo(f"wrote {done.header}, {done.source}, {done.cli}")
    if done.error_bound is not None:
        click.echo(f"single precision: max error {done.measured_error:.3g} of the output range measured on random "
                   f"rows; stated bound {done.name.upper()}_ERROR_BOUND = {done.error_bound:.2g}")


def _export_controller(name: str, config_path: Path | None, out: Path, precision: str) -> None:
    """Design the suite's controller ``name`` from the configuration and write its C (``export c --controller``)."""
    from stablefuzzy.io.c_controller import export_controller_c
    from stablefuzzy.provenance import header_texts
    from stablefuzzy.suite import RECIPES

    config = load_config(config_path)
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                               laws=config.fixed_laws(), only=(name,))
    cert = suite.certificates.get(name)
    sampled = sampled_certificates(suite, uncertainty=config.uncertainty(),
                                   effects=config.effects.build()).get(name)
    again = (f"`stablefuzzy export c --controller {name}{f' --config {config_path}' if config_path else ''} "
             f"--out DIR{' --precision single' if precision == 'single' else ''}`")
    done = export_controller_c(suite.controllers[name], out, name=name, precision=precision,
                               title=RECIPES[name].title, source=again,
                               **header_texts(certificate=cert, sampled=sampled, spec=suite.spec))
    click.echo(f"wrote {done.header}, {done.source}, {done.cli}")
    if cert is not None:
        click.echo(f"certificate {cert.condition.value}: {cert.verdict.value}, proven margin "
                   f"{cert.certified_lower_bound:.3g}")
    if sampled is not None:
        click.echo(f"sampled-data certificate at Ts = {sampled.period:g} s: {sampled.verdict.value}")
    if done.error_bound is not None:
        click.echo(f"single precision: max error {done.measured_error:.3g} of the command range measured on random "
                   f"runs; stated bound {done.name.upper()}_ERROR_BOUND = {done.error_bound:.2g}")


# ------------------------------------------------------------------------------------------ experiments
_CONFIG = click.option(
    "--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
    help="Configuration TOML (default: the built-in defaults; see 'stablefuzzy init-config').",
)


def _console() -> Console:
    return Console(width=140, highlight=False)


@app.command("init-config")
def init_config() -> None:
    """Print the complete default configuration, commented."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    click.echo(DEFAULT_CONFIG_TOML, nl=False)


def _verdict_style(verdict: str) -> str:
    return {"holds": "green", "does not hold": "red"}.get(verdict, "yellow")


def _print_run(console: Console, result: PaperResult, report: Path, out: Path, seconds: float) -> None:
    table = Table(title=escape("Steer tracking (e = γ_d − γ)"))
    cols = ("rms_error_deg", "max_error_deg", "hold_error_deg", "settled_hold_error_deg", "voltage_tv_per_s",
            "voltage_hf_fraction", "saturated_fraction")
    for c in ("plant", "controller", *(METRIC_DEFINITIONS[c][0] for c in cols)):
        table.add_column(escape(c), justify="right")

    def cell(key: str, value: object) -> str:
        if isinstance(value, float) and value != value:
            return "not settled" if key == "settled_hold_error_deg" else "—"
        if key == "voltage_hf_fraction" and isinstance(value, float) and value >= CHATTER_HF_FRACTION:
            return f"{value:.4g} chatter"
        return f"{value:.4g}" if isinstance(value, float) else str(value)

    for row in metric_rows(result):
        table.add_row(str(row["plant"]), str(row["controller"]), *(escape(cell(c, row[c])) for c in cols))
    console.print(table)
    for name, cert in result.suite.certificates.items():
        console.print(escape(f"certificate {name} ({cert.condition}): {cert.verdict}, min margin "
                             f"{cert.min_margin:.4g}"))
    for claim in result.claims:
        lo, hi = claim["ci"]
        ci = "no interval" if lo != lo or hi != hi else f"[{lo:.3g}, {hi:.3g}]"
        console.print(f"[{_verdict_style(claim['verdict'])}]{escape(claim['verdict'])}[/] " + escape(
            f"{claim['claim']}: {claim['statistic']:.3g} {ci} in band [{claim['band'][0]:g}, {claim['band'][1]:g}] "
            f"({claim['n_plants']} plants) — {claim['evidence']}"))
    console.print(escape(f"wrote {out}/ (report: {report}) in {seconds:.1f} s"))


@app.command("run")
@_CONFIG
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("results"), show_default=True,
              help="Output directory (metrics.json, figures, trajectories, report.html); replaced whole at the end.")
@NO_CACHE
def run(config_path: Path | None, out: Path, no_cache: bool) -> None:
    """The paper's experiment: every controller on the nominal and the perturbed AGV, the claims over Monte Carlo
    populations of plants, figures and report."""
    t0, cache = time.perf_counter(), result_cache(no_cache)
    with contextlib.ExitStack() as stack:
        pool = stack.enter_context(run_pool(cache, config_path))  # its workers import as this process does
        _load()  # the modules this command needs (not loaded for --help / --version)
        config, console = load_config(config_path), _console()
        try:  # the staging sibling is created now: an unwritable --out fails before any work
            staging = stack.enter_context(atomic_directory(out))
        except OSError as exc:
            raise click.ClickException(f"--out {out}: cannot write there ({exc.strerror or exc})") from None
        with phase_progress(previous_timings(out)) as steps:
            result = run_paper(config, steps=steps, cache=cache, pool=pool)
            steps("writing figures and the report", 0, 1)
            write_outputs(result, staging, cache=cache, pool=pool)
    _print_run(console, result, out / "report.html", out, time.perf_counter() - t0)


#: The laws ``synth --tightest`` keeps certified by default (``--laws``): the fuzzy PD / P(I+D) hold too at the
#: default design, but each design evaluated costs a fuzzy PD synthesis and its clipped sector (tens of seconds).
TIGHTEST_LAWS = ("smc", "fsmc")
TIGHTEST_MAX_SPACING = 3.0


#: Sampled verdicts that fail verify and synth: a chatter witness of the loop that runs, or a small-signal instability.
_FAILED = ("violated", "small_signal_unstable")


@app.command("verify")
@_CONFIG
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Directory for certificates.json (default: print only).")
@NO_CACHE
def verify(config_path: Path | None, out: Path | None, no_cache: bool) -> int:
    """Certify eq. 12 / eq. 14 and the sampled loop (Theorem S). Exit 0: eq. 12 / 14 hold and no sampled loop is
    small-signal unstable; 1 otherwise."""
    # the processes of the design and the certificates import the package while this one does:
    with SharedPool().start("stablefuzzy.suite") as pool, _console().status("designing and certifying"):
        _load("load_config", "design_controllers", "sampled_certificates", "write_json_atomic")
        config = load_config(config_path)
        if out is not None:
            check_writable(out, directory=True)
        console, cache = _console(), result_cache(no_cache)
        suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                                   only=SAMPLED_LAWS, laws=config.fixed_laws(), cache=cache, pool=pool)
        sampled = sampled_certificates(suite, uncertainty=config.uncertainty(), effects=config.effects.build(),
                                       pool=pool, cache=cache)
    table = Table(title="Stability certificates (margin = proven lower bound of the relative margin)")
    for c in ("controller", "condition", "verdict", "proven margin", "least margin seen", "region",
              f"sampled Ts = {suite.spec.control_period:g} s", "band |s̄| ≤ [rad/s]", "plant box", "sampled region"):
        table.add_column(escape(c), justify="right")  # escaped: rich took "[rad/s]" for markup (issue 19)
    certs = suite.certificates
    for name in SAMPLED_LAWS:
        cert, samp = certs.get(name), sampled[name]
        cols = ("-", "-", "-", "-", "-") if cert is None else (
            cert.condition, cert.verdict, f"{cert.certified_lower_bound:.3g}", f"{cert.min_margin:.4g}",
            escape(cert.region["text"]) if cert.region is not None else escape(str(dict(cert.domain))))
        table.add_row(name, *cols, samp.verdict, f"{samp.band:.3g}", samp.box_coverage,
                      escape(samp.region.get("text", witness_text(samp))))
    console.print(table)
    if out is not None:
        doc = {k: {**(certs[k].to_dict() if k in certs else {}), "sampled": sampled[k].to_dict()} for k in sampled}
        write_json_atomic(out / "certificates.json", doc)
        console.print(f"wrote {out / 'certificates.json'}")
    ok = all(c.holds for c in certs.values()) and not any(c.verdict in _FAILED for c in sampled.values())
    return 0 if ok else 1


def _laws(value: str) -> tuple[str, ...]:
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    bad = [n for n in names if n not in SAMPLED_LAWS]
    if bad or not names:
        raise click.BadParameter(f"{bad[0] if bad else value!r}: not one of {', '.join(SAMPLED_LAWS)}",
                                 param_hint="--laws")
    return names


@app.command("synth")
@_CONFIG
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Configuration TOML to write, with the synthesised fuzzy laws under [controllers].")
@click.option("--tightest", is_flag=True,
              help="First bisect design.boundary_layer (then design.spacing, up to 3, when --laws has a fuzzy "
                   "law) down to the narrowest whose sampled-data certificates of --laws hold at the configured "
                   "Ts, and write that design.")
@click.option("--rtol", type=click.FloatRange(min=1e-4, min_open=False), default=0.02, show_default=True,
              help="Relative width of the --tightest bracket.")
@click.option("--laws", default=",".join(TIGHTEST_LAWS), show_default=True, callback=lambda _c, _p, v: _laws(v),
              help=f"Comma-separated laws whose sampled-data certificates --tightest keeps holding "
                   f"(of {', '.join(SAMPLED_LAWS)}).")
@NO_CACHE
def synth(config_path: Path | None, out: Path, tightest: bool, rtol: float, laws: tuple[str, ...],
          no_cache: bool) -> int:
    """Synthesise the stable fuzzy SMC and fuzzy PD and write a configuration that uses them."""
    _load()  # the modules this command needs (not loaded for --help / --version)
    config = load_config(config_path)
    check_writable(out, directory=False)
    spec, fx = config.design_spec(), config.effects.build()
    doc = config.model_dump(by_alias=True, exclude={"controllers"}, exclude_none=True)
    if tightest:
        with _console().status("bisecting the boundary layer with the sampled-data certificate"):
            found = tightest_design(config.uncertainty(), spec, names=laws, effects=fx, rtol=rtol,
                                    max_spacing=TIGHTEST_MAX_SPACING)
        spec = found.spec
        doc["design"] = {**doc["design"], "boundary_layer": spec.boundary_layer, "spacing": spec.spacing}
        spacing_bound = "" if found.spacing_not_above is None else f", not at spacing {found.spacing_not_above:.4g}"
        click.echo(f"tightest design for {', '.join(laws)} at Ts = {spec.control_period:g} s: "
                   f"design.boundary_layer = {spec.boundary_layer:.4g} rad/s (not at {found.not_below:.4g}), "
                   f"design.spacing = {spec.spacing:.4g}{spacing_bound}; {found.evaluations} designs certified")
    with _console().status("synthesising and certifying"), SharedPool() as pool:  # one pool for both
        suite = design_controllers(config.uncertainty(), spec, effects=fx, only=("fsmc", "fpd", "fpid"),
                                   cache=result_cache(no_cache), pool=pool)
        sampled = sampled_certificates(suite, uncertainty=config.uncertainty(), effects=config.effects.build(),
                                       pool=pool, cache=result_cache(no_cache))
    doc["controllers"] = {name: law_section(suite.syntheses[name].law) for name in ("fsmc", "fpd", "fpid")}
    for name, cert in suite.certificates.items():
        click.echo(f"{name}: {cert.condition} {cert.verdict} (proven margin {cert.certified_lower_bound:.3g}); "
                   f"sampled at Ts = {suite.spec.control_period:g} s: {sampled[name].verdict}")
    # With --tightest the design was tightened for --laws only: those must hold; the others are reported.
    must = [n for n in sampled if n in laws] if tightest else list(sampled)
    bad = [n for n in must if sampled[n].verdict in _FAILED]
    others = [n for n in sampled if n not in must and sampled[n].verdict in _FAILED]
    if others and not bad:
        click.echo(f"stablefuzzy: note: the sampled loop of {', '.join(others)} is not stable at this "
                   f"design (not in --laws {','.join(laws)}; add it to keep it holding)", err=True)
    if bad:
        click.echo(f"stablefuzzy: refused: the sampled loop of {', '.join(bad)} is {sampled[bad[0]].verdict} "
                   f"({witness_text(sampled[bad[0]])}); widen design.boundary_layer or lower the spacing",
                   err=True)
        return 1
    with atomic_write(out) as fh:
        fh.write("# stablefuzzy configuration with synthesised, certified fuzzy laws (stablefuzzy synth)\n")
        fh.write(tomli_w.dumps(doc))
    click.echo(f"wrote {out}")
    return 0 if all(c.holds for c in suite.certificates.values()) else 1


for _command in (study, excite, log, identify, datasheet, tune):
    app.add_command(_command)


# ------------------------------------------------------------------------------------------ entry point
def _one_line(message: str) -> str:
    return " ".join(message.split())


def main(argv: list[str] | None = None) -> int:
    """Run the command line; turn library errors into one line on stderr and exit code 2."""
    with warnings.catch_warnings():
        original = warnings.showwarning

        def show(message: Warning | str, category: type[Warning], *args: Any, **kwargs: Any) -> None:
            if issubclass(category, DuplicateNameWarning):  # one line, as the errors
                click.echo(f"stablefuzzy: warning: {_one_line(str(message))}", err=True)
            else:
                original(message, category, *args, **kwargs)

        warnings.showwarning = show
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    try:
        rv = app.main(args=argv, prog_name="stablefuzzy", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        message = _one_line(exc.format_message())
        ctx = getattr(exc, "ctx", None)
        if isinstance(exc, click.UsageError) and ctx is not None:
            message += f" (see '{ctx.command_path} --help')"
        click.echo(f"stablefuzzy: error: {message}", err=True)
        return 2
    except (click.exceptions.Abort, KeyboardInterrupt) as exc:  # click turns a Ctrl-C into Abort
        click.echo(f"stablefuzzy: {_one_line(str(exc)) or 'interrupted'}", err=True)
        return 130
    except (StableFuzzyError, OSError) as exc:  # bad input (every named error names its culprit) or the system's
        click.echo(f"stablefuzzy: error: {_one_line(str(exc))}", err=True)
        return 2
    except Exception:  # anything else is a bug of stablefuzzy, not the user's mistake: say so, with the traceback
        import traceback

        traceback.print_exc()
        click.echo("stablefuzzy: internal error: this is a bug of stablefuzzy, not of your input (exit 1); please "
                   "report it with the traceback above", err=True)
        return 1
    return int(rv) if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
