"""The times a user meets, measured: writes ``docs/timings.md`` (README and docs quote no time of their own).

Measured, each as a fresh process (wall time, and CPU time of the process and its children, from
:func:`resource.getrusage`):

- the numba kernels' first compile (``python -m stablefuzzy._compile`` into an empty ``NUMBA_CACHE_DIR``);
- ``stablefuzzy verify`` (the eq. (12)/(14) and sampled-data certificates of the default design) with an empty
  result cache (:mod:`stablefuzzy.cache`), so everything computed, and again from that cache;
- ``stablefuzzy run`` with an empty result cache (a user's first run: a job the run repeats, such as the sweep's
  point at the design's own Φ, is read back from the cache the run fills);
- ``stablefuzzy run --no-cache`` with the default configuration and the kernels cached (and its own per-phase
  times, ``timings_s`` of ``metrics.json``); then ``stablefuzzy run`` on the result cache that ``verify`` filled
  (its design and certificates read, its simulations computed and stored), and again (everything read: the
  simulations, the design grid, the sweeps, the long holds and the figures' PNGs);
- ``stablefuzzy --version`` (the command line's start-up);
- 1,000 perturbed plants simulated for 20 s (``benchmarks/simulate.py``'s case, kernels warm).

With the machine (CPU, cores), the load average before and after, the date and the package version. The run's
``metrics.json`` is kept in ``--keep DIR`` (default a temporary directory), for ``docs/generate_results.py``.

Run: ``.venv/bin/python benchmarks/timings.py [--keep DIR] [--skip-compile]`` (≈ 13 min on 2 cores).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "timings.md"
SIMULATE_1000 = """\
import time
import numpy as np
from stablefuzzy.controllers import SteerPD
from stablefuzzy.plant import cruise_command, load_params
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import default_reference
from stablefuzzy.simulate import simulate
plant = load_params()
pd = SteerPD(0.01, kp=40.0, kd=2.0, drive_voltage=float(cruise_command(plant, 1.0)[0]), speed_gain=5.0)
batch = ParameterUncertainty.load().sample(1000, seed=1)
simulate(batch, pd, default_reference(), t_final=0.1, record="summary")  # warm: kernels loaded from the cache
t0 = time.perf_counter()
simulate(batch, pd, default_reference(), t_final=20.0, record="summary")
print(time.perf_counter() - t0)
"""


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _timed(args: list[str], env: dict[str, str] | None = None) -> tuple[float, float, str]:
    """(wall [s], CPU of the child processes [s], stdout) of ``args``; fails loudly if it fails."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True, env={**os.environ, **(env or {})}, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):  # verify exits 1 when a certificate is violated: still a measurement
        raise SystemExit(f"{' '.join(args)} exited {done.returncode}:\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def measure(keep: Path, skip_compile: bool) -> dict[str, object]:
    """Every timing of the module docstring, with the machine and its load."""
    py = sys.executable
    cli = [py, "-m", "stablefuzzy.app.cli"]
    rows: dict[str, tuple[float, float]] = {}
    load_before = os.getloadavg()
    if not skip_compile:
        with tempfile.TemporaryDirectory() as cache:
            wall, cpu, _ = _timed([py, "-m", "stablefuzzy._compile"], env={"NUMBA_CACHE_DIR": cache})
            rows["numba kernels, first compile (python -m stablefuzzy._compile, 2 processes)"] = (wall, cpu)
    _timed([py, "-m", "stablefuzzy._compile"])  # the normal cache is warm for what follows
    wall, cpu, _ = _timed([*cli, "--version"])
    rows["stablefuzzy --version"] = (wall, cpu)
    with tempfile.TemporaryDirectory() as results, tempfile.TemporaryDirectory() as run_out:
        wall, cpu, _ = _timed([*cli, "run", "--out", run_out], env={"STABLEFUZZY_CACHE_DIR": results})
        rows["stablefuzzy run (a user's first run: kernels cached, empty result cache)"] = (wall, cpu)
    with tempfile.TemporaryDirectory() as results:  # an empty result cache: every design and certificate computed
        cold = {"STABLEFUZZY_CACHE_DIR": results}
        wall, cpu, _ = _timed([*cli, "verify"], env=cold)
        rows["stablefuzzy verify (default configuration, empty result cache)"] = (wall, cpu)
        wall, cpu, _ = _timed([*cli, "run", "--no-cache", "--out", str(keep)], env=cold)
        rows["stablefuzzy run (default configuration, kernels cached, --no-cache)"] = (wall, cpu)
        phases = json.loads((keep / "metrics.json").read_text(encoding="utf-8"))["timings_s"]
        with tempfile.TemporaryDirectory() as run_out:
            wall, cpu, _ = _timed([*cli, "run", "--out", run_out], env=cold)
            rows["stablefuzzy run (the result cache holding verify's design and certificates)"] = (wall, cpu)
            wall, cpu, _ = _timed([*cli, "run", "--out", run_out], env=cold)
            rows["stablefuzzy run (again: everything from the result cache)"] = (wall, cpu)
        wall, cpu, _ = _timed([*cli, "verify"], env=cold)
        rows["stablefuzzy verify (again: from the result cache)"] = (wall, cpu)
    wall, cpu, out = _timed([py, "-c", SIMULATE_1000])
    rows["1,000 perturbed plants × 20 s, steer PD (simulate, kernels warm)"] = (float(out.strip()), float("nan"))
    from stablefuzzy import __version__

    return {"rows": rows, "phases": phases, "load_before": load_before, "load_after": os.getloadavg(),
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"), "version": __version__,
            "machine": f"{_cpu_model()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"}


def render(m: dict[str, object]) -> str:
    """``docs/timings.md``."""
    rows: dict[str, tuple[float, float]] = m["rows"]  # type: ignore[assignment]
    phases: dict[str, float] = m["phases"]  # type: ignore[assignment]
    lb, la = m["load_before"], m["load_after"]
    lines = [
        "# Timings (generated by `benchmarks/timings.py`; do not edit)",
        "",
        f"Last run: {m['date']}, stablefuzzy {m['version']}, on {m['machine']}; load average (1/5/15 min) "
        f"{' / '.join(f'{x:.2f}' for x in lb)} before, {' / '.join(f'{x:.2f}' for x in la)} after "  # type: ignore[attr-defined]
        "(a shared machine's load slows every wall time below).",
        "",
        "| what | wall [s] | CPU [s] |",
        "|---|---|---|",
        *(f"| {k} | {w:.1f} | {'—' if c != c else f'{c:.1f}'} |" for k, (w, c) in rows.items()),
        "",
        "`stablefuzzy run`'s phases (its own clock, `timings_s` in `metrics.json`; wall time until the run had each "
        "phase's results: every job is queued once the design is in, so the workers run later phases' jobs while an "
        "earlier one is awaited):",
        "",
        "| phase | wall [s] |",
        "|---|---|",
        *(f"| {k} | {v:.1f} |" for k, v in phases.items()),
        "",
        "Re-run `python benchmarks/timings.py` on the machine you care about; README and the docs point here "
        "instead of quoting times.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--keep", type=Path, default=None, help="directory for the run's results (default: temp)")
    parser.add_argument("--skip-compile", action="store_true", help="do not time the first compile")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        keep = args.keep or Path(tmp) / "results"
        DOC.write_text(render(measure(keep, args.skip_compile)), encoding="utf-8")
    print(DOC.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
