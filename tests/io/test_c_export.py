"""C99 export: the generated C, compiled with the system cc, reproduces the Python engine and MATLAB's tables.

Every qualifying MATLAB example (tests/data/, origin tests/data/ORIGIN.md) and random systems covering every
operator combination are exported, compiled with the strict flags and run on 10⁴ random rows in one process.
The references are independent of the C: stablefuzzy's engine (numba / NumPy) and MATLAB's printed tables.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_matlab_reference import case  # the MATLAB tables snapped to their grid (same directory)

from stablefuzzy.app.cli import main
from stablefuzzy.errors import ExportError, NoRuleFiredError
from stablefuzzy.fuzzy import (
    FuzzySystem,
    LinguisticVariable,
    Rule,
    Term,
    diagonal_rule_table,
    membership_from_matlab,
    rules_from_table,
    uniform_partition,
)
from stablefuzzy.io import load_fis
from stablefuzzy.io.c_export import (
    CExport,
    compile_program,
    export_c,
    find_compiler,
    random_rows,
    relative_error,
    run_rows,
)

DATA = Path(__file__).resolve().parents[1] / "data"
QUALIFYING = ("tipper", "shower", "sugeno1", "tippersg", "membrn2")
ROWS = 10_000
# Double precision: the C runs the same operations as the engine in the same type; what remains is the order of a
# few sums (NumPy's pairwise sums and BLAS dot products in the Sugeno path, 1 − Π(1 − a) against the running
# probor) and libm against NumPy's exp/tanh/pow: a few ulp of the output range, far below the 1e-12 of issue 13.
DOUBLE_TOL = 1e-12

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc or $CC) on this machine")


@functools.cache
def build(system: FuzzySystem, precision: str, where: Path) -> tuple[Path, object]:
    """Export and compile (cached per system and precision): (executable, CExport)."""
    d = where / f"{system.name}-{precision}"
    exported = export_c(system, d, precision=precision)
    return compile_program([exported.source, exported.cli], d / exported.name), exported


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cexport")


def fpd() -> FuzzySystem:
    """The paper's Table-1 fuzzy PD (9 × 9 rules), as ``stablefuzzy._compile`` builds it."""
    return FuzzySystem((uniform_partition("edot", 9), uniform_partition("e", 9)), (uniform_partition("u", 9),),
                       rules_from_table(diagonal_rule_table(9)), name="fpd")


def _input(rng: np.random.Generator, name: str, k: int) -> LinguisticVariable:
    """Three terms on [−1, 1]: a shoulder trapezoid, a curved family (cycled by k), a triangle."""
    curved = [("gaussmf", [0.3, 0.1]), ("gbellmf", [0.4, 1.5, 0.0]), ("sigmf", [-6.0, 0.2]),
              ("dsigmf", [8.0, -0.5, 8.0, 0.5]), ("psigmf", [8.0, -0.5, -8.0, 0.5]), ("smf", [-0.6, 0.4]),
              ("zmf", [-0.4, 0.6]), ("pimf", [-0.9, -0.2, 0.1, 0.8]), ("gauss2mf", [0.2, -0.1, 0.3, 0.2]),
              ("trapmf", [-0.5, -0.2, 0.2, 0.5])][k % 10]
    c = rng.uniform(-0.3, 0.3)
    terms = (Term("lo", membership_from_matlab("trapmf", [-2.0, -2.0, -0.8 + c, 0.1 + c])),
             Term("mid", membership_from_matlab(*curved)),
             Term("hi", membership_from_matlab("trimf", [-0.2 + c, 0.7, 1.0])))
    return LinguisticVariable(name, (-1.0, 1.0), terms)


def _rules(rng: np.random.Generator, n_out_terms: int) -> tuple[Rule, ...]:
    """Random rules with NOT, don't care, OR and weights; two outputs, each left alone by some rules."""
    rules = []
    for r in range(10):
        ant = [None if rng.random() < 0.25 else int(rng.integers(3)) for _ in range(2)]
        if all(a is None for a in ant):
            ant[r % 2] = int(rng.integers(3))
        con = [int(rng.integers(n_out_terms)), None if r % 4 == 3 else int(rng.integers(n_out_terms))]
        rules.append(Rule(tuple(ant), tuple(con), negated=tuple(bool(rng.random() < 0.2) for _ in ant),
                          connective="or" if r % 3 == 2 else "and", weight=float(rng.choice([1.0, 0.6]))))
    return tuple(rules)


def _mamdani_output(rng: np.random.Generator, name: str) -> LinguisticVariable:
    """Triangles and trapezoids, one with a vertical shoulder and one reaching beyond the range."""
    a = rng.uniform(-0.2, 0.2)
    terms = (Term("n", membership_from_matlab("trapmf", [-1.5, -1.0, -1.0, -0.2 + a])),
             Term("z", membership_from_matlab("trimf", [-0.6, a, 0.5])),
             Term("p", membership_from_matlab("trapmf", [0.1 + a, 0.5, 0.9, 1.4])),
             Term("pp", membership_from_matlab("trimf", [0.6, 1.0, 1.0])))
    return LinguisticVariable(name, (-1.0, 1.0), terms)


def _sugeno_output(rng: np.random.Generator, name: str) -> LinguisticVariable:
    terms = (Term("c", membership_from_matlab("constant", [rng.uniform(-1, 1)])),
             Term("l1", membership_from_matlab("linear", list(rng.uniform(-2, 2, 3)))),
             Term("l2", membership_from_matlab("linear", [0.5, -1.0, 0.25])))
    return LinguisticVariable(name, (-3.0, 3.0), terms)


# Mamdani: every (implication, aggregation, defuzzification) combination, AND/OR operators cycled so that each
# pairs with every implication; no_fire policies cycled. Sugeno: every (AND, OR, method) combination.
MAMDANI = [(imp, agg, dfz, ("min", "prod")[k % 2], ("max", "probor")[(k // 2) % 2], ("raise", "midpoint", 0.25)[k % 3])
           for k, (imp, agg, dfz) in enumerate(itertools.product(("min", "prod"), ("max", "sum", "probor"),
                                                                 ("centroid", "area_weighted")))]
SUGENO = list(itertools.product(("min", "prod"), ("max", "probor"), ("wtaver", "wtsum")))


def random_system(kind: str, k: int, ops: tuple) -> FuzzySystem:
    rng = np.random.default_rng(1000 + k)
    inputs = (_input(rng, "x1", k), _input(rng, "x2", k + 5))
    if kind == "mamdani":
        imp, agg, dfz, and_, or_, no_fire = ops
        outputs = (_mamdani_output(rng, "y1"), _mamdani_output(rng, "y2"))
        return FuzzySystem(inputs, outputs, _rules(rng, 4), kind="mamdani", and_method=and_, or_method=or_,
                           implication=imp, aggregation=agg, defuzzification=dfz, no_fire=no_fire,
                           name=f"mam_{k}")
    and_, or_, dfz = ops
    return FuzzySystem(inputs, (_sugeno_output(rng, "y1"), _sugeno_output(rng, "y2")), _rules(rng, 3),
                       kind="sugeno", and_method=and_, or_method=or_, defuzzification=dfz, no_fire="midpoint",
                       name=f"sug_{k}")


def python_reference(system: FuzzySystem, x: np.ndarray) -> np.ndarray:
    """The engine's outputs; under the "raise" policy NaN where no rule acting on the output fired."""
    if system.no_fire != "raise":
        return system.evaluate(x)
    out = dataclasses.replace(system, no_fire="midpoint").evaluate(x)
    w = system.firing_strengths(x)
    for o in range(system.n_outputs):
        on = [r for r, rule in enumerate(system.rules) if rule.consequent[o] is not None]
        out[~np.any(w[:, on] > 0, axis=1), o] = np.nan
    return out


def check_double(system: FuzzySystem, workdir: Path, seed: int) -> np.ndarray:
    exe, _ = build(system, "double", workdir)
    x = random_rows(system, ROWS, seed)
    got, want = run_rows(exe, x, system.n_outputs), python_reference(system, x)
    assert np.array_equal(np.isnan(got), np.isnan(want))
    assert relative_error(system, got, want) <= DOUBLE_TOL
    return got


@pytest.mark.parametrize("name", QUALIFYING)
def test_matlab_systems_match_python_in_double(name: str, workdir: Path) -> None:
    check_double(load_fis(DATA / f"{name}.fis"), workdir, seed=1)


@pytest.mark.parametrize("name", QUALIFYING)
def test_matlab_systems_reproduce_the_matlab_tables(name: str, workdir: Path) -> None:
    c = case(name)
    exe, _ = build(c.system, "double", workdir)
    # The tables' own tolerance (printed to 3 decimals, MATLAB's sampled centroid): see test_matlab_reference.
    assert np.all(np.abs(run_rows(exe, c.inputs, c.system.n_outputs) - c.expected) <= c.tolerance)


def test_table1_fpd_matches_python_in_double(workdir: Path) -> None:
    got = check_double(fpd(), workdir, seed=2)
    assert np.nanmax(np.abs(got)) <= 1.0  # a centroid lies in the output range


@pytest.mark.parametrize("k", range(len(MAMDANI)))
def test_random_mamdani_operator_combinations(k: int, workdir: Path) -> None:
    system = random_system("mamdani", k, MAMDANI[k])
    assert system.is_exact
    check_double(system, workdir, seed=3 + k)


def test_no_rule_fired_is_nan_where_python_raises(workdir: Path) -> None:
    """A triangle partition with a gap (0, 0.2): nothing fires there; "raise" gives NaN in C, an error in Python."""
    var = LinguisticVariable("x", (-1.0, 1.0), (Term("n", membership_from_matlab("trimf", [-1.0, -0.5, 0.0])),
                                                Term("p", membership_from_matlab("trimf", [0.2, 0.6, 1.0]))))
    system = FuzzySystem((var,), (uniform_partition("y", 3),), (Rule((0,), (0,)), Rule((1,), (2,))), name="gap")
    exe, _ = build(system, "double", workdir)
    x = np.array([[-0.5], [0.1], [0.0], [0.2], [0.6]])
    got = run_rows(exe, x, 1)[:, 0]
    assert np.isnan(got[1:4]).all()  # inside the gap and on its edges (degree exactly 0)
    with pytest.raises(NoRuleFiredError):
        system.evaluate(x[1])
    assert np.allclose(got[[0, 4]], system.evaluate(x[[0, 4]])[:, 0], rtol=0, atol=DOUBLE_TOL)


@pytest.mark.parametrize("k", range(len(SUGENO)))
def test_random_sugeno_operator_combinations(k: int, workdir: Path) -> None:
    check_double(random_system("sugeno", k, SUGENO[k]), workdir, seed=30 + k)


@pytest.mark.parametrize("system", [load_fis(DATA / "tipper.fis"), load_fis(DATA / "membrn2.fis"), fpd(),
                                    random_system("mamdani", 4, MAMDANI[4])], ids=lambda s: s.name)
def test_single_precision_bound_holds_on_fresh_rows(system: FuzzySystem, workdir: Path) -> None:
    exe, exported = build(system, "single", workdir)
    header = exported.header.read_text()
    stated = float(re.search(rf"#define {exported.name.upper()}_ERROR_BOUND (\S+)", header).group(1))
    assert stated == exported.error_bound >= exported.measured_error > 0
    # Rows the export's measurement did not draw (another seed); the bound is twice the largest error it saw.
    x = random_rows(system, ROWS, seed=77)
    err = relative_error(system, run_rows(exe, x, system.n_outputs), python_reference(system, x))
    assert err <= stated
    assert err >= 1e-9  # it really is float: double would agree to ~1e-16


def assert_pure_library(exported: CExport) -> None:
    """Only <math.h> (and its own header, which includes nothing), no allocation, every file-scope object const."""
    src, guard = exported.source.read_text(), f"#define {exported.name.upper()}_H"
    assert re.findall(r"#include\s*(\S+)", src) == ["<math.h>", f'"{exported.name}.h"']
    assert "#include" not in exported.header.read_text().split(guard, 1)[1]
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", src)
    # File-scope objects: every one is static const (functions are "static TYPE name(").
    for line in src.splitlines():
        if re.match(r"static\s", line) and "(" not in line.split("=")[0]:
            assert line.startswith("static const "), line


def test_library_uses_only_math_h_and_no_mutable_globals(workdir: Path) -> None:
    _, exported = build(fpd(), "double", workdir)
    assert_pure_library(exported)


def test_cli_rejects_malformed_rows_and_non_finite_inputs(workdir: Path) -> None:
    exe, _ = build(fpd(), "double", workdir)
    run = functools.partial(subprocess.run, [str(exe)], capture_output=True, text=True, check=False)
    ok = run(input="# comment\n\n0.25, -0.5\n5 5\n")
    assert ok.returncode == 0
    # (0.25, −0.5) as the engine; (5, 5) clipped to (1, 1), where only PVL fires: 1 − 0.25/3. 1e-15: rounding.
    got = [float(v) for v in ok.stdout.split()]
    assert np.allclose(got, [fpd().evaluate([0.25, -0.5])[0], 1 - 0.25 / 3], rtol=0, atol=1e-15)
    for bad, what in (("0.1\n", "expected 2 values"), ("0.1 x\n", "not a number"), ("nan 0\n", "not finite")):
        done = run(input=bad)
        assert done.returncode == 2 and what in done.stderr


def test_refuses_curved_mamdani_outputs_and_sampled_defuzzifiers(tmp_path: Path) -> None:
    with pytest.raises(ExportError, match="gbellmf"):
        export_c(load_fis(DATA / "mam21.fis"), tmp_path)
    with pytest.raises(ExportError, match="bisector"):
        export_c(dataclasses.replace(fpd(), defuzzification="bisector"), tmp_path)
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_cli_export_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "c", str(DATA / "tippersg.fis"), "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tippersg.c", "tippersg.h", "tippersg_cli.c"]
    assert main(["export", "c", str(DATA / "mam21.fis"), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gbellmf" in err
