"""Cost of a robustness study per chunk, per Dask task and per worker; the numbers of ``docs/scale.md``.

Prints tables, asserts nothing. Measures, on this machine, with the default configuration (12 s scenario,
9-term fuzzy laws):

1. one chunk (the function a worker runs: simulate + measure, metrics returned) per controller — wall and
   CPU time, for several chunk sizes; the peak of the arrays a chunk allocates (:mod:`tracemalloc`: numpy's
   allocations, the trajectories of ``record="full"`` among them); the client's cost of saving a chunk file;
2. the overhead per task: no-op tasks through the same executor on a local cluster of 2 workers (submit,
   schedule, run, fetch the result, hand it over) — the rate at which one client can take results in;
3. a robustness study of ``--plants`` plants × every controller in one process, on 1 and on 2 local workers
   (each run checked byte for byte against the single-process one), with the CPU time the workers used;
4. the peak memory of one worker for growing numbers of plants (fixed chunk size).

Then projects the wall time of a 10⁶-plant, 8-controller study on 1, 8 and 64 workers from (1) and (2):
``design + max(plants × per-plant cost / workers, tasks × (overhead + save))``, with the per-plant CPU time
(a worker per dedicated core) and with the per-plant wall time measured here (this machine's contention).
Run: ``.venv/bin/python benchmarks/scale.py [--plants N] [--quick]`` (needs the ``[dask]`` extra).
"""

from __future__ import annotations

import argparse
import filecmp
import functools
import os
import platform
import resource
import shutil
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from distributed import Client, LocalCluster

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments import studies
from stablefuzzy.app.experiments.monte_carlo import chunk_task
from stablefuzzy.app.experiments.store import save_chunk
from stablefuzzy.interop.distributed import DaskExecutor
from stablefuzzy.suite import design_controllers

CONTROLLERS = ("pi", "pd", "pid", "smc", "smc_ct", "fsmc", "fpd", "fpid")
RESULTS = ("study.json", "members.npz", "robustness.png")
TARGET_PLANTS = 1_000_000


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cluster(workers: int) -> tuple[LocalCluster, Client]:
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=40)
    return cluster, Client(cluster)


def chunk_costs(config: Config,
                sizes: tuple[int, ...]) -> tuple[dict[str, dict[int, tuple[float, float, float]]], float, float]:
    """(wall s, CPU s, traced peak [MB]) of one chunk per controller and size, the design's seconds and the
    process's peak RSS [MB] before the first chunk."""
    t0 = time.perf_counter()
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build())
    design_s = time.perf_counter() - t0
    measure = functools.partial(studies._measure_chunk, config, config.design_spec().boundary_layer)
    task = functools.partial(chunk_task, measure, suite.controllers)
    plants = config.uncertainty().sample(max(sizes), seed=0).values
    for c in CONTROLLERS:  # warm-up: compiled kernels, caches
        task((c, plants[:2], 0))
    base = _peak_rss_mb()
    out: dict[str, dict[int, tuple[float, float, float]]] = {c: {} for c in CONTROLLERS}
    for n in sorted(sizes):
        for c in CONTROLLERS:
            t0, c0 = time.perf_counter(), time.process_time()
            task((c, plants[:n], 0))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            tracemalloc.start()  # a second run, traced (tracing slows the allocations down)
            task((c, plants[:n], 0))
            peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
            out[c][n] = (wall, cpu, peak)
    return out, design_s, base


def save_cost(chunk: int, repeats: int = 20) -> float:
    """Seconds to save one chunk file of ``chunk`` plants (atomic write), median of ``repeats``."""
    m, ok = np.random.default_rng(0).random((chunk, len(studies.METRIC_KEYS))), np.ones(chunk, dtype=bool)
    with tempfile.TemporaryDirectory() as tmp:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            save_chunk(Path(tmp) / "c.npz", m, ok, keys=studies.METRIC_KEYS, span=(0, chunk))
            times.append(time.perf_counter() - t0)
    return float(np.median(times))


def task_overhead(n_tasks: int) -> float:
    """Seconds per no-op task through :class:`DaskExecutor` on a local cluster of 2 workers (round trip included)."""
    cluster, client = _cluster(2)
    with cluster, client:
        executor = DaskExecutor(client, description="local")
        executor.run(int, ((k, k) for k in range(50)), lambda k, r: None, name="warmup")
        t0 = time.perf_counter()
        executor.run(int, ((k, k) for k in range(n_tasks)), lambda k, r: None, name="noop")
        return (time.perf_counter() - t0) / n_tasks


def study_runs(config: Config, plants: int, chunk: int, root: Path) -> dict[str, float]:
    """Wall time of the chunks of one study in this process and on 1 and 2 local workers, and the CPU time the
    workers used. The design is made once (a first full run) and loaded by the timed runs (``resume`` on a
    copy of the directory without its chunks): what is timed is the simulation, not the synthesis."""
    args = {"samples": plants, "seed": 0, "chunk_size": chunk, "controllers": CONTROLLERS}
    studies.robustness_study(config, out_dir=root / "first", **args)
    keep = shutil.ignore_patterns("chunks", *RESULTS)
    times = {}
    for workers in (0, 1, 2):
        out = root / f"w{workers}"
        shutil.copytree(root / "first", out, ignore=keep)
        if workers == 0:
            t0 = time.perf_counter()
            studies.robustness_study(config, out_dir=out, resume=True, **args)
            times["serial"] = time.perf_counter() - t0
        else:
            cluster, client = _cluster(workers)
            with cluster, client:
                client.run(lambda: __import__("stablefuzzy.app.experiments.studies"))  # imports, as a long study
                cpu0 = sum(client.run(time.process_time).values())
                t0 = time.perf_counter()
                studies.robustness_study(config, out_dir=out, resume=True, scheduler=cluster.scheduler_address,
                                         **args)
                times[f"{workers} workers"] = time.perf_counter() - t0
                times[f"{workers} w. CPU"] = sum(client.run(time.process_time).values()) - cpu0
        for name in RESULTS[:2]:
            assert filecmp.cmp(root / "first" / name, out / name, shallow=False), name
    return times


def worker_memory(config: Config, counts: tuple[int, ...], chunk: int, root: Path) -> dict[int, float]:
    """Peak RSS [MB] of a single worker after a study of n plants (chunks of ``chunk``), a fresh worker each."""
    peaks = {}
    cluster, client = _cluster(1)
    with cluster, client:
        for n in counts:
            client.restart()
            studies.robustness_study(config, samples=n, seed=0, chunk_size=chunk, controllers=("fpd",),
                                     out_dir=root / f"mem{n}", scheduler=cluster.scheduler_address)
            peaks[n] = max(client.run(_peak_rss_mb).values())
    return peaks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--plants", type=int, default=1000, help="plants of the 1-vs-2-workers study")
    parser.add_argument("--quick", action="store_true", help="smaller cases (a smoke run)")
    args = parser.parse_args()
    config = Config()
    chunk = 250
    sizes = (50, 250) if args.quick else (50, 250, 1000)
    print(f"stablefuzzy scale benchmark — {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}; scenario {config.scenario.t_final:g} s, Ts {config.scenario.control_period:g} s")

    costs, design_s, base = chunk_costs(config, sizes)
    print(f"design of the 8 controllers (once per study, on the client): {design_s:.1f} s")
    print("\n1. one chunk (simulate + measure): wall s / CPU s / traced peak MB (the process held "
          f"{base:.0f} MB RSS before: imports, design, compiled kernels)")
    print("controller " + "".join(f"{f'{n} plants':>26}" for n in sizes))
    for c in CONTROLLERS:
        print(f"{c:<11}" + "".join(f"{w:>8.3f} {u:>7.3f} {mb:>7.1f} MB" for w, u, mb in (costs[c][n] for n in sizes)))
    wall_plant, cpu_plant = (sum(costs[c][chunk][i] for c in CONTROLLERS) / chunk for i in (0, 1))
    save = save_cost(chunk)
    print(f"→ one plant × 8 controllers (chunks of {chunk}): {1e3 * wall_plant:.1f} ms wall, {1e3 * cpu_plant:.1f} ms "
          f"CPU; saving a chunk file: {1e3 * save:.2f} ms (load average {os.getloadavg()[0]:.2f})")

    overhead = task_overhead(200 if args.quick else 1000)
    print(f"\n2. overhead per task (no-op tasks, 2 local workers): {1e3 * overhead:.2f} ms "
          f"(load average {os.getloadavg()[0]:.2f})")

    with tempfile.TemporaryDirectory() as tmp:
        plants = 250 if args.quick else args.plants
        times = study_runs(config, plants, chunk, Path(tmp))
        print(f"\n3. robustness study, {plants} plants × 8 controllers, chunks of {chunk}: the chunks' wall time "
              "(design loaded; bytes identical to the first run: checked)")
        for name, seconds in times.items():
            print(f"   {name:<12} {seconds:8.1f} s")
        print(f"   speed-up 2 workers / 1 worker: {times['1 workers'] / times['2 workers']:.2f}×; cores the workers "
              f"got: {times['1 w. CPU'] / times['1 workers']:.2f} and {times['2 w. CPU'] / times['2 workers']:.2f} "
              f"(load average {os.getloadavg()[0]:.2f})")
        counts = (250, 1000) if args.quick else (250, 1000, 4000)
        peaks = worker_memory(config, counts, chunk, Path(tmp))
        print(f"\n4. peak RSS of one worker (fpd, chunks of {chunk}): "
              + ", ".join(f"{n} plants {mb:.0f} MB" for n, mb in peaks.items()))

    tasks = TARGET_PLANTS // chunk * len(CONTROLLERS)
    print(f"\nprojection: {TARGET_PLANTS:,} plants × 8 controllers = {tasks:,} tasks of {chunk} plants")
    client = tasks * (overhead + save)  # the client takes the results in one at a time
    for label, per_plant in (("CPU time (dedicated cores)", cpu_plant), ("wall time here", wall_plant)):
        print(f"   from the per-plant {label}:")
        for workers in (1, 8, 64):
            compute = TARGET_PLANTS * per_plant / workers
            wall = design_s + max(compute, client)
            print(f"   {workers:>5} workers: {wall / 3600:7.2f} h = {wall / 60:7.1f} min  (compute {compute:.0f} s "
                  f"per worker; client {client:.0f} s in all)")


if __name__ == "__main__":
    main()
