"""Export a fuzzy system as C99: ``NAME.h``, ``NAME.c`` (the library) and ``NAME_cli.c`` (a host test program).

:func:`export_c` writes the three files for any system that :func:`~stablefuzzy.io._c_fuzzy.check_exportable`
accepts (Sugeno; Mamdani with triangular / trapezoidal output terms and the exact centroid), in double or
single precision. The library is C99 with only ``<math.h>``: no dynamic allocation, no mutable global state,
constant tables; it compiles with ``cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic`` (:data:`STRICT_FLAGS`).

Single precision: the error against the double-precision engine is **measured** at export — the C is compiled
with the system compiler and run on random rows (each input uniform over its range widened by 10 % at both
ends, so clipping is exercised), and the stated bound ``NAME_ERROR_BOUND`` (as a fraction of each output's
range) is twice the largest error seen, written in the header. Without a C compiler the single-precision
export refuses (:class:`~stablefuzzy.errors.ExportError`): an unmeasured bound would be a guess.

The helpers :func:`find_compiler`, :func:`compile_program` and :func:`run_rows` build and drive the generated
program; the tests and ``benchmarks/c_export.py`` use them too. See ``docs/deploy.md``.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from string import Template

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy.errors import ExportError
from stablefuzzy.fuzzy.system import FuzzySystem
from stablefuzzy.io._c_fuzzy import PRECISIONS, Precision, c_identifier, engine_source, system_tables, template

__all__ = ["STRICT_FLAGS", "CExport", "cli_source", "compile_program", "export_c", "find_compiler", "format_rows",
           "generator_version", "parse_rows", "random_rows", "run_program", "run_rows", "scratch_program",
           "stated_bound", "write_files"]

#: Flags the generated library is written for (and tested with).
STRICT_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: Rows on which the single-precision error is measured at export, and their seed.
BOUND_ROWS = 100_000
BOUND_SEED = 20_000_013
#: Stated bound = this factor × the largest error measured (margin for rows the measurement did not draw).
BOUND_FACTOR = 2.0


@dataclass(frozen=True, slots=True)
class CExport:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    name : str
        The C prefix and file stem.
    header, source, cli : Path
        ``NAME.h``, ``NAME.c``, ``NAME_cli.c``.
    precision : str
        ``"double"`` or ``"single"``.
    measured_error : float or None
        Single precision: the largest |C − Python| seen, as a fraction of the output's range [-].
    error_bound : float or None
        Single precision: the stated bound ``NAME_ERROR_BOUND`` [-] (:data:`BOUND_FACTOR` × measured).
    """

    name: str
    header: Path
    source: Path
    cli: Path
    precision: str
    measured_error: float | None = None
    error_bound: float | None = None


def find_compiler(cc: str | None = None) -> str | None:
    """The C compiler to use: ``cc`` if given, else ``$CC``, else ``cc`` on the PATH (None if there is none)."""
    name = cc or os.environ.get("CC") or "cc"
    return shutil.which(name)


def compile_program(sources: list[Path], exe: Path, *, cc: str | None = None,
                    flags: tuple[str, ...] = STRICT_FLAGS) -> Path:
    """Compile ``sources`` into ``exe`` with ``flags`` and ``-lm``; raise ExportError with the compiler's message."""
    compiler = find_compiler(cc)
    if compiler is None:
        raise ExportError(f"no C compiler found ({cc or os.environ.get('CC') or 'cc'}); set CC")
    cmd = [compiler, *flags, *map(str, sources), "-o", str(exe), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise ExportError(f"{' '.join(cmd)} failed: {done.stderr.strip()}")
    return exe


def run_program(exe: Path, text: str) -> str:
    """Run a generated CLI with ``text`` on stdin (one process); its stdout. ExportError on a non-zero exit."""
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise ExportError(f"{exe} exited with {done.returncode}: {done.stderr.strip()}")
    return done.stdout


def format_rows(rows: NDArray[np.float64]) -> str:
    """Rows (batch, n) as CLI input: one line per row, each value as its shortest round-trip repr."""
    return "\n".join(" ".join(repr(float(v)) for v in row) for row in np.atleast_2d(rows)) + "\n"


def parse_rows(text: str, n_out: int) -> NDArray[np.float64]:
    """A CLI's output rows (batch, n_out) ("nan" reads as NaN)."""
    out = np.array([[float(v) for v in line.split()] for line in text.splitlines()], dtype=np.float64)
    return out.reshape(-1, n_out)


def run_rows(exe: Path, rows: NDArray[np.float64], n_out: int) -> NDArray[np.float64]:
    """Run a generated CLI on ``rows`` (batch, n_in) in one process; its outputs (batch, n_out) (NaN for "nan")."""
    return parse_rows(run_program(exe, format_rows(rows)), n_out)


def random_rows(system: FuzzySystem, n: int, seed: int, *, widen: float = 0.1) -> NDArray[np.float64]:
    """``n`` rows, each input uniform over its range widened by ``widen`` × its width at both ends [-]."""
    rng = np.random.default_rng(seed)
    lo = np.array([v.range[0] for v in system.inputs])
    hi = np.array([v.range[1] for v in system.inputs])
    pad = widen * (hi - lo)
    return rng.uniform(lo - pad, hi + pad, size=(n, system.n_inputs))


def relative_error(system: FuzzySystem, got: NDArray[np.float64], want: NDArray[np.float64]) -> float:
    """max |got − want| / (output range width), over rows and outputs [-]; NaN in both places counts as equal."""
    width = np.array([v.range[1] - v.range[0] for v in system.outputs])
    both_nan = np.isnan(got) & np.isnan(want)
    err = np.where(both_nan, 0.0, np.abs(got - want)) / width
    return float(np.max(err)) if err.size else 0.0


def _doc_lines(variables: tuple, role: str) -> str:
    lines = []
    for k, var in enumerate(variables):
        terms = ", ".join(f"{t.name} {t.mf.matlab_name}" for t in var.terms)
        lines.append(f" *   {role}[{k}]  {var.name}  range [{var.range[0]:.17g}, {var.range[1]:.17g}]; terms: {terms}")
    return "\n".join(lines)


def _header(system: FuzzySystem, name: str, precision: Precision, source: str, version: str,
            bound: tuple[float, float, int] | None) -> str:
    upper = name.upper()
    flag = "" if precision.name == "double" else " --precision single"
    if system.kind == "mamdani":
        algorithm = (f"{system.implication} implication of the output trapezoids, {system.aggregation} aggregation\n"
                     " * (max: upper envelope with its pairwise crossings), centroid in closed form.")
    else:
        algorithm = f"{system.defuzzification} of the rule outputs (constant / linear in the clipped inputs)."
    if isinstance(system.no_fire, str) and system.no_fire == "raise":
        no_fire = f"policy \"raise\": the output is NaN and {name}_eval returns {upper}_NO_RULE_FIRED"
    elif isinstance(system.no_fire, str):
        no_fire = "policy \"midpoint\": the middle of the output range"
    else:
        no_fire = f"policy: the value {float(system.no_fire)!r}"
    if bound is None:
        precision_doc = "double (IEEE binary64); agrees with stablefuzzy's FuzzySystem.evaluate up to rounding."
        bound_macro = ""
    else:
        measured, stated, rows = bound
        precision_doc = (f"float (IEEE binary32). Measured against the double-precision engine on {rows} random\n"
                         f" * rows: max |error| = {measured:.3g} of the output range; stated bound "
                         f"{upper}_ERROR_BOUND = {BOUND_FACTOR:g} x that.")
        bound_macro = (f"/* Single-precision error bound, as a fraction of each output's range (measured, x"
                       f"{BOUND_FACTOR:g}). */\n#define {upper}_ERROR_BOUND {stated!r}\n")
    return Template(template("fuzzy.h")).substitute(
        name=name, upper=upper, guard=f"{upper}_H", system_name=system.name, version=version,
        regenerate=f"`stablefuzzy export c {source} --out DIR{flag}`" if source.endswith(".fis")
        else f"stablefuzzy.io.c_export.export_c (from {source}, precision {precision.name!r})",
        kind_line=f"{system.kind.capitalize()}, {system.n_inputs} inputs, {system.n_outputs} outputs, "
                  f"{len(system.rules)} rules.",
        inputs_doc=_doc_lines(system.inputs, "in"), outputs_doc=_doc_lines(system.outputs, "out"),
        operators=f"and={system.and_method} or={system.or_method} implication={system.implication} "
                  f"aggregation={system.aggregation} defuzzification={system.defuzzification}",
        no_fire_doc=no_fire, precision_doc=precision_doc, algorithm_doc=algorithm, bound_macro=bound_macro,
        n_in=system.n_inputs, n_out=system.n_outputs, real=precision.ctype)


def _source(system: FuzzySystem, name: str, precision: Precision, version: str) -> str:
    head = (f"/* {name}.c - fuzzy system '{system.name}' as C99, generated by stablefuzzy {version}. Do not edit.\n"
            f" * Interface and documentation: {name}.h. Only <math.h>; no allocation, no mutable global state. */\n"
            f'#include <math.h>\n\n#include "{name}.h"\n\n')
    ident = f"{name}_fis"
    entry = (f"\nint {name}_eval(const {precision.ctype} in[{name.upper()}_N_IN], "
             f"{precision.ctype} out[{name.upper()}_N_OUT])\n{{\n    return sf_eval(&{ident}, in, out);\n}}\n")
    return head + engine_source(precision, [system]) + "\n" + system_tables(system, ident, precision) + entry


def write_files(out_dir: str | os.PathLike[str], texts: Mapping[str, str]) -> dict[str, Path]:
    """Write every ``file name → text`` into ``out_dir`` (created if missing), each atomically; name → path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for fname, text in texts.items():
        with atomic_write(out / fname) as fh:
            fh.write(text)
        paths[fname] = out / fname
    return paths


def cli_source(template_name: str, **fields: object) -> str:
    """A host CLI from ``templates/TEMPLATE_NAME`` with the shared row reader (``templates/cli_rows.c``)."""
    reader = Template(template("cli_rows.c")).substitute(name=fields["name"])
    return Template(template(template_name)).substitute(row_reader=reader, **fields)


@contextmanager
def scratch_program(texts: Mapping[str, str], name: str, cc: str | None, *, why: str) -> Iterator[Path]:
    """``NAME.c`` + ``NAME_cli.c`` of ``texts`` compiled in a temporary directory (removed afterwards).

    ``why`` says what needs the compiler, for the ExportError raised when there is none.
    """
    if find_compiler(cc) is None:
        raise ExportError(f"{why} measures its error bound by compiling the C: no C compiler found (set CC)")
    with tempfile.TemporaryDirectory(prefix="stablefuzzy-cexport-") as tmp:
        d = Path(tmp)
        for fname, text in texts.items():
            (d / fname).write_text(text, encoding="utf-8")
        yield compile_program([d / f"{name}.c", d / f"{name}_cli.c"], d / name, cc=cc)


def _measure_single(system: FuzzySystem, name: str, texts: dict[str, str], cc: str | None) -> tuple[float, float]:
    """Compile the single-precision files in a scratch directory; (measured, stated) error of the outputs."""
    with scratch_program(texts, name, cc, why="--precision single") as exe:
        x = random_rows(system, BOUND_ROWS, BOUND_SEED)
        measured = relative_error(system, run_rows(exe, x, system.n_outputs), system.evaluate(x))
    return measured, stated_bound(measured)


def stated_bound(measured: float) -> float:
    """The bound a header states for a measured single-precision error: :data:`BOUND_FACTOR` × measured (at
    least × float32's epsilon), rounded up to two significant digits."""
    return _round_up(BOUND_FACTOR * max(measured, float(np.finfo(np.float32).eps)))


def _round_up(x: float) -> float:
    """``x`` rounded up to two significant digits (a bound must not shrink when printed)."""
    unit = 10.0 ** (math.floor(math.log10(x)) - 1)
    y = math.ceil(x / unit) * unit
    while y < x:
        y = math.nextafter(y, math.inf)
    return float(f"{y:.2g}") if float(f"{y:.2g}") >= x else y


def generator_version() -> str:
    """The stablefuzzy version written into generated files."""
    from stablefuzzy._version import __version__

    return __version__


def export_c(system: FuzzySystem, out_dir: str | os.PathLike[str], *, name: str | None = None,
             precision: str = "double", source: str | None = None, cc: str | None = None) -> CExport:
    """Write ``NAME.h``, ``NAME.c`` and ``NAME_cli.c`` for ``system`` into ``out_dir``.

    Parameters
    ----------
    system : FuzzySystem
        Sugeno, or Mamdani with piecewise-linear output terms (see ``check_exportable``).
    out_dir : path
        Directory (created if missing).
    name : str, optional
        C prefix and file stem (default: the system's name), made a C identifier.
    precision : {"double", "single"}
        The C type. ``"single"`` compiles and measures its error bound (needs a C compiler).
    source : str, optional
        What the system came from (the .fis file), for the header.
    cc : str, optional
        C compiler for the single-precision measurement (default ``$CC`` or ``cc``).

    Raises
    ------
    ExportError
        The system does not qualify, or no compiler for ``"single"``.
    """
    __version__ = generator_version()
    if precision not in PRECISIONS:
        raise ExportError(f"precision must be one of {tuple(PRECISIONS)}, got {precision!r}")
    prec = PRECISIONS[precision]
    ident = c_identifier(name or system.name)
    origin = source or f"<FuzzySystem {system.name!r}>"
    cli = cli_source("fuzzy_cli.c", name=ident, upper=ident.upper(), version=__version__, real=prec.ctype)
    texts = {f"{ident}.c": _source(system, ident, prec, __version__), f"{ident}_cli.c": cli,
             f"{ident}.h": _header(system, ident, prec, origin, __version__, None)}
    measured = stated = None
    if prec.name == "single":
        measured, stated = _measure_single(system, ident, texts, cc)
        texts[f"{ident}.h"] = _header(system, ident, prec, origin, __version__, (measured, stated, BOUND_ROWS))
    paths = write_files(out_dir, texts)
    return CExport(ident, paths[f"{ident}.h"], paths[f"{ident}.c"], paths[f"{ident}_cli.c"], prec.name,
                   measured, stated)
