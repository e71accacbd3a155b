"""Command line of stablefuzzy: a thin layer over the library.

Every error caused by bad input is printed as one line on stderr and exits with code 2 (never a traceback).
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TextIO

import click
import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from stablefuzzy import __version__
from stablefuzzy.errors import NoRuleFiredError, StableFuzzyError
from stablefuzzy.fuzzy import FuzzySystem, LinguisticVariable, diagonal_rule_table, rules_from_table, uniform_partition
from stablefuzzy.io import load_fis, save_fis
from stablefuzzy.io._atomic import atomic_write
from stablefuzzy.report.fuzzy_figures import plot_surface, plot_terms

_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_FIELD_SEP_RE = re.compile(r"\s*,\s*|\s+")


class InputRowError(StableFuzzyError):
    """A row of ``fis eval`` input is malformed (the message names the source, line and value)."""


@click.group(context_settings={"help_option_names": ["-h", "--help"]}, no_args_is_help=False)
@click.version_option(__version__, "--version", prog_name="stablefuzzy")
def app() -> None:
    """Design, certify, simulate and compare stable fuzzy controllers for AGV steering."""


# ------------------------------------------------------------------------------------------ fis
@app.group(no_args_is_help=False)
def fis() -> None:
    """Evaluate, inspect and plot MATLAB .fis fuzzy systems."""


_FIS_FILE = click.Path(dir_okay=False, path_type=Path)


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
            if not _NUMBER_RE.fullmatch(value):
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
def fis_eval(file: Path, input_file: Path | None, resolution: int | None, no_fire: str) -> None:
    """Evaluate FILE.fis on rows of inputs; print one row of outputs per input row."""
    system = load_fis(file, no_fire=no_fire)
    if input_file is None:
        x, lines = _read_rows(sys.stdin, "<stdin>", system.n_inputs)
    else:
        with input_file.open(encoding="utf-8") as fh:
            x, lines = _read_rows(fh, str(input_file), system.n_inputs)
    if x.shape[0] == 0:
        return
    try:
        y = system.evaluate(x, resolution=resolution)
    except NoRuleFiredError as exc:
        line = _no_fire_line(system, x, lines)
        raise NoRuleFiredError(f"input line {line}: {exc}" if line is not None else str(exc)) from None
    click.echo("\n".join(" ".join(f"{v:.17g}" for v in row) for row in y))


def _term_text(var: LinguisticVariable) -> str:
    return ", ".join(f"{t.name} {t.mf.matlab_name}[{' '.join(f'{p:g}' for p in t.mf.params)}]" for t in var.terms)


def _summary(system: FuzzySystem) -> list[str]:
    lines = [
        f"{system.name}: {system.kind}, {system.n_inputs} inputs, {system.n_outputs} outputs, "
        f"{len(system.rules)} rules",
        f"  operators: and={system.and_method} or={system.or_method} implication={system.implication} "
        f"aggregation={system.aggregation} defuzzification={system.defuzzification} no_fire={system.no_fire}",
    ]
    for role, variables in (("input", system.inputs), ("output", system.outputs)):
        for k, var in enumerate(variables, start=1):
            lines.append(
                f"  {role} {k} {var.name} [{var.range[0]:g}, {var.range[1]:g}] ({var.n_terms} terms): {_term_text(var)}"
            )
    lines.append(f"  exact fast path: {'yes' if system.is_exact else 'no'}")
    lines.append(f"  rule grid (only active rules visited): {'yes' if system.uses_rule_grid else 'no'}")
    return lines


@fis.command("show")
@click.argument("file", type=_FIS_FILE)
def fis_show(file: Path) -> None:
    """Print a summary of FILE.fis: kind, operators, variables, rules, fast paths."""
    click.echo("\n".join(_summary(load_fis(file))))


def _save_figure(fig: Figure, out: Path) -> None:
    fmt = out.suffix[1:].lower() or "png"
    with atomic_write(out, binary=True) as fh:
        fig.savefig(fh, format=fmt, dpi=120)


def _figure(system: FuzzySystem) -> Figure:
    if system.n_inputs == 2:
        return plot_surface(system)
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
def fis_plot(file: Path, out: Path) -> None:
    """Plot FILE.fis: the control surface of a two-input system, otherwise the terms of every input."""
    _save_figure(_figure(load_fis(file)), out)


# ------------------------------------------------------------------------------------------ run
def _table1_fuzzy_pd() -> FuzzySystem:
    """The paper's Table-1 fuzzy PD: inputs ê̇ and ê, nine uniform triangles on [−1, 1] each, 81 rules."""
    edot, e, u = (uniform_partition(name, 9, (-1.0, 1.0)) for name in ("edot", "e", "u"))
    return FuzzySystem(inputs=(edot, e), outputs=(u,), rules=rules_from_table(diagonal_rule_table(9)), name="fpd")


def _run_summary(system: FuzzySystem) -> Iterable[str]:
    u00 = float(system.evaluate(np.zeros(2))[0])
    u11 = float(system.evaluate(np.ones(2))[0])
    g = np.linspace(-1.0, 1.0, 201)
    grid = np.column_stack([a.ravel() for a in np.meshgrid(g, g)])
    odd = float(np.max(np.abs(system.evaluate(grid) + system.evaluate(-grid))))
    batch = np.random.default_rng(0).uniform(-1.0, 1.0, (100_000, 2))
    system.evaluate(batch[:1000])  # warm-up (compiled kernels, caches)
    t0 = time.perf_counter()
    system.evaluate(batch)
    rate = batch.shape[0] / (time.perf_counter() - t0)
    yield f"u(0, 0) = {u00:.17g}"
    yield f"u(1, 1) = {u11:.17g}  (1 - 0.25/3 = {1 - 0.25 / 3:.17g}, difference {u11 - (1 - 0.25 / 3):.3g})"
    yield f"max |u(x) + u(-x)| over a 201 x 201 grid = {odd:.3g}"
    yield f"batch of 100,000 random inputs: {rate:,.0f} evaluations/s"


@app.command("run")
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("results"),
    show_default=True,
    help="Directory for the figures and the .fis file.",
)
def run(out: Path) -> None:
    """Evaluate and plot the paper's Table-1 fuzzy PD (the paper experiment replaces this in a later version)."""
    out.mkdir(parents=True, exist_ok=True)
    system = _table1_fuzzy_pd()
    _save_figure(plot_surface(system), out / "fpd_surface.png")
    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    for var, ax in zip(system.inputs, fig.subplots(2, 1), strict=True):
        plot_terms(var, ax=ax)
    _save_figure(fig, out / "fpd_terms.png")
    save_fis(system, out / "fpd.fis")
    click.echo(
        f"Table-1 fuzzy PD ({len(system.rules)} rules, exact: {system.is_exact}, rule grid: {system.uses_rule_grid})"
    )
    for line in _run_summary(system):
        click.echo(f"  {line}")
    click.echo(f"wrote {out / 'fpd_surface.png'}, {out / 'fpd_terms.png'}, {out / 'fpd.fis'}")


# ------------------------------------------------------------------------------------------ entry point
def _one_line(message: str) -> str:
    return " ".join(message.split())


def main(argv: list[str] | None = None) -> int:
    """Run the command line; turn library errors into one line on stderr and exit code 2."""
    try:
        app.main(args=argv, prog_name="stablefuzzy", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code or 0)
    except click.ClickException as exc:
        message = _one_line(exc.format_message())
        ctx = getattr(exc, "ctx", None)
        if isinstance(exc, click.UsageError) and ctx is not None:
            message += f" (see '{ctx.command_path} --help')"
        click.echo(f"stablefuzzy: error: {message}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("stablefuzzy: aborted", err=True)
        return 130
    except (StableFuzzyError, OSError, ValueError) as exc:
        click.echo(f"stablefuzzy: error: {_one_line(str(exc))}", err=True)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
