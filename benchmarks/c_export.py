"""Time of one evaluation of the Table-1 fuzzy PD: the exported C (double, single) beside the Python engine.

The C is exported with ``stablefuzzy.io.c_export``, compiled with ``cc -O2`` together with a small generated
timing harness (4,096 distinct random inputs held in a constant table, evaluated in a loop for ≥ 0.5 s of CPU
time, the outputs summed into a volatile sink so that nothing is optimised away). Python: the median over five
runs of the mean time of ``FuzzySystem.evaluate(x)`` over 4,096 distinct single inputs, and the per-row cost of
one batch call on 100,000 rows. Then the fuzzy PD *controller* step: ``fpd_step`` of
``stablefuzzy.io.c_controller.export_controller_c`` (surface, law, motor inverse, limits, drive loop; 4,096
distinct random measurement/reference rows in a loop, the state carried) beside ``SteerController.step`` for a
batch of one (the median over five runs of the mean over 2,000 steps). The law has the default synthesis'
output centres (rounded; synthesising takes a minute and does not change the cost).

Run: ``.venv/bin/python benchmarks/c_export.py`` (needs a C compiler: ``cc`` or ``$CC``).
"""

from __future__ import annotations

import dataclasses
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

import stablefuzzy as sf
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition
from stablefuzzy.io.c_controller import export_controller_c, random_runs
from stablefuzzy.io.c_export import compile_program, export_c, find_compiler
from stablefuzzy.references import Reference
from stablefuzzy.synthesis import fpd_law

N_ROWS = 4096
N_BATCH = 100_000

HARNESS = r"""
#include <stdio.h>
#include <time.h>
#include "NAME.h"

static const REAL rows[N_ROWS][NAME_N_IN] = { ROWS };

int main(void)
{
    volatile double sink = 0.0;
    REAL out[NAME_N_OUT];
    long evals = 0, k;
    clock_t t0 = clock(), t1;
    double seconds;
    do {
        for (k = 0; k < N_ROWS; ++k) {
            NAME_eval(rows[k], out);
            sink += out[0];
        }
        evals += N_ROWS;
        t1 = clock();
        seconds = (double)(t1 - t0) / CLOCKS_PER_SEC;
    } while (seconds < 0.5);
    printf("%.6g\n", seconds / (double)evals * 1e9);
    return sink != sink; /* NaN never expected */
}
"""


STEP_HARNESS = r"""
#include <stdio.h>
#include <time.h>
#include "NAME.h"

static const REAL rows[N_ROWS][NAME_N_MEAS + NAME_N_REF] = { ROWS };

int main(void)
{
    volatile double sink = 0.0;
    REAL volt[NAME_N_VOLT];
    NAME_state s;
    long steps = 0, k;
    clock_t t0 = clock(), t1;
    double seconds;
    NAME_reset(&s);
    do {
        for (k = 0; k < N_ROWS; ++k) {
            NAME_step(&s, rows[k], rows[k] + NAME_N_MEAS, volt);
            sink += volt[1];
        }
        steps += N_ROWS;
        t1 = clock();
        seconds = (double)(t1 - t0) / CLOCKS_PER_SEC;
    } while (seconds < 0.5);
    printf("%.6g\n", seconds / (double)steps * 1e9);
    return sink != sink; /* NaN never expected */
}
"""
N_PY_STEPS = 2000


def fpd_controller() -> sf.SteerController:
    """The suite's fuzzy PD controller with the default synthesis' law (output centres rounded)."""
    smc = sf.design_controllers(sf.ParameterUncertainty.load(), only=("smc",)).controllers["smc"]
    law = fpd_law([0.5132, 0.9067, 0.9533, 1.0], spacing=1.0, input_scale=1.6, output_scale=354.45)
    assert isinstance(smc, sf.SteerController)
    return dataclasses.replace(smc, law=law)


def _harness(template: str, name: str, real: str, rows: np.ndarray) -> str:
    table = ", ".join("{" + ", ".join(repr(float(v)) for v in row) + "}" for row in rows)
    text = template.replace("NAME_N_", f"{name.upper()}_N_").replace("NAME", name).replace("REAL", real)
    return text.replace("N_ROWS", str(len(rows))).replace("{ ROWS }", "{" + table + "}")


def c_ns_per_step(controller: sf.SteerController, precision: str, rows: np.ndarray, where: Path) -> float:
    """Compile the controller's export and the step harness (-O2) and run it: ns per NAME_step."""
    d = where / f"step-{precision}"
    exported = export_controller_c(controller, d, name="fpd", precision=precision)
    (d / "bench.c").write_text(_harness(STEP_HARNESS, "fpd", "double" if precision == "double" else "float", rows),
                               encoding="utf-8")
    exe = compile_program([exported.source, d / "bench.c"], d / "bench", flags=("-O2",))
    return float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)


def python_ns_per_step(controller: sf.SteerController, rows: np.ndarray) -> float:
    """Median over five runs of the mean time of ``controller.step`` for a batch of one [ns]."""
    samples = [(Measurement(r[None, 0:2], r[None, 2:4]), Reference(r[None, 4:6], r[None, 6:8], r[None, 8:10]))
               for r in rows[:N_PY_STEPS]]
    state = controller.reset(1)
    controller.step(state, 0.0, *samples[0])  # load the cached kernels
    runs = []
    for _ in range(5):
        state = controller.reset(1)
        t0 = time.perf_counter()
        for k, (y, r) in enumerate(samples):
            _, state = controller.step(state, k * 0.01, y, r)
        runs.append((time.perf_counter() - t0) / len(samples) * 1e9)
    return statistics.median(runs)


def table1_fpd() -> FuzzySystem:
    """The paper's Table-1 fuzzy PD, 9 × 9 rules (as ``stablefuzzy._compile`` builds it)."""
    return FuzzySystem((uniform_partition("edot", 9), uniform_partition("e", 9)), (uniform_partition("u", 9),),
                       rules_from_table(diagonal_rule_table(9)), name="fpd")


def c_ns_per_eval(system: FuzzySystem, precision: str, rows: np.ndarray, where: Path) -> float:
    """Compile the export and the harness (-O2, no other flags) and run it: ns per evaluation."""
    d = where / precision
    exported = export_c(system, d, name="fpd", precision=precision)
    real = "double" if precision == "double" else "float"
    (d / "bench.c").write_text(_harness(HARNESS, "fpd", real, rows), encoding="utf-8")
    exe = compile_program([exported.source, d / "bench.c"], d / "bench", flags=("-O2",))
    return float(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout)


def python_ns(system: FuzzySystem, rows: np.ndarray) -> tuple[float, float]:
    """(single-call ns, per-row ns of one batch call) of FuzzySystem.evaluate."""
    system.evaluate(rows[:10])  # load the cached kernels
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for x in rows:
            system.evaluate(x)
        runs.append((time.perf_counter() - t0) / len(rows) * 1e9)
    batch = np.random.default_rng(2).uniform(-1.0, 1.0, (N_BATCH, 2))
    system.evaluate(batch)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        system.evaluate(batch)
        times.append(time.perf_counter() - t0)
    return statistics.median(runs), statistics.median(times) / N_BATCH * 1e9


def main() -> int:
    if find_compiler() is None:
        print("benchmarks/c_export.py: no C compiler (cc or $CC)", file=sys.stderr)
        return 2
    system = table1_fpd()
    rows = np.random.default_rng(1).uniform(-1.0, 1.0, (N_ROWS, 2))
    controller = fpd_controller()
    steps = random_runs(1, N_ROWS, seed=1)[0]
    with tempfile.TemporaryDirectory(prefix="stablefuzzy-bench-") as tmp:
        c_double = c_ns_per_eval(system, "double", rows, Path(tmp))
        c_single = c_ns_per_eval(system, "single", rows, Path(tmp))
        step_double = c_ns_per_step(controller, "double", steps, Path(tmp))
        step_single = c_ns_per_step(controller, "single", steps, Path(tmp))
    py_single, py_batch = python_ns(system, rows)
    py_step = python_ns_per_step(controller, steps)
    console = Console(width=120)
    table = Table(title="Table-1 fuzzy PD (81 rules): one evaluation [ns]")
    for col in ("implementation", "ns / evaluation", "Python single call / this"):
        table.add_column(col, justify="right")
    for label, ns in (("C double, cc -O2", c_double), ("C single, cc -O2", c_single),
                      ("Python FuzzySystem.evaluate, single call", py_single),
                      (f"Python FuzzySystem.evaluate, batch of {N_BATCH:,} (per row)", py_batch)):
        table.add_row(label, f"{ns:,.1f}", f"{py_single / ns:,.1f}×")
    console.print(table)
    table = Table(title="Fuzzy PD controller: one NAME_step / step [ns]")
    for col in ("implementation", "ns / step", "Python step / this"):
        table.add_column(col, justify="right")
    for label, ns in (("C fpd_step double, cc -O2", step_double), ("C fpd_step single, cc -O2", step_single),
                      ("Python SteerController.step, batch of 1", py_step)):
        table.add_row(label, f"{ns:,.1f}", f"{py_step / ns:,.1f}×")
    console.print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
