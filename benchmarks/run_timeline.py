"""Where a cold ``stablefuzzy run`` spends its time: every job of the run's worker pool, timed where it runs.

``run_paper`` (the default configuration, or ``--config FILE``; an empty result cache, as a user's first run, or
none with ``--no-cache``: then a job the run repeats is computed again) hands its
syntheses, certificates and simulations to one :class:`~stablefuzzy._pool.SharedPool`. This script wraps each
job so that the worker records when it started and ended, then prints

- per phase of the run (``timings_s``: a phase ends when the main process has its results): its wall time, the
  jobs that started in it, their busy time and the workers' idle time (workers × wall − busy), and the longest
  job. Since issue 23's eighth round the run queues every job before its first wait, so a phase's jobs are those
  the workers ran meanwhile, whatever phase they belong to;
- the whole run: every job's busy time and the workers' idle time;
- per kind of job (the job function): how many, their total and their longest.

A cold run is ``busy / workers`` plus the idle time plus what the main process does alone (imports, the plant
sets, the claims): the table says which of them a faster run has to shrink. Asserts nothing.

Run: ``.venv/bin/python benchmarks/run_timeline.py [--config FILE]`` (one cold run: ≈ 30 s on 2 cores).
"""

from __future__ import annotations

import argparse
import collections
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from stablefuzzy import _pool
from stablefuzzy.app.config import load_config
from stablefuzzy.app.experiments.paper import PHASES, run_paper
from stablefuzzy.cache import ResultCache

#: (job function, pid, start, end) of every job, times from the run's start [s].
Record = tuple[str, int, float, float]


def _timed(item: tuple[Callable[[Any], Any], Any, float]) -> tuple[Any, Record]:
    """Run one job where the pool puts it, with its function name, process and wall-clock interval."""
    fn, job, t0 = item
    start = time.time()
    out = fn(job)
    return out, (fn.__name__, os.getpid(), start - t0, time.time() - t0)


def _instrument(records: list[Record], t0: float) -> None:
    """Every SharedPool.imap of this process timed per job (the results unchanged, in order)."""
    imap = _pool.SharedPool.imap

    def timed_imap(self: _pool.SharedPool, fn: Callable[[Any], Any], jobs: Iterable[Any]) -> Iterator[Any]:
        started = imap(self, _timed, [(fn, job, t0) for job in jobs])  # queued now, as imap does (Jobs.start)

        def results() -> Iterator[Any]:
            for out, record in started:
                records.append(record)
                yield out

        return results()

    _pool.SharedPool.imap = timed_imap  # type: ignore[method-assign]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, default=None, help="configuration TOML (default: the default one)")
    parser.add_argument("--no-cache", action="store_true",
                        help="no result cache at all (as `run --no-cache`: a job repeated in the run is computed "
                             "again); default: an empty one, as a user's first run")
    parser.add_argument("--jobs", action="store_true", help="also list every job (start, end, worker) in order")
    args = parser.parse_args()
    config = load_config(args.config)
    records: list[Record] = []
    with tempfile.TemporaryDirectory() as empty:
        t0 = time.time()
        _instrument(records, t0)
        result = run_paper(config, cache=None if args.no_cache else ResultCache(Path(empty)))
        wall = time.time() - t0
    workers = max(1, _pool.CERTIFY_WORKERS)
    here = os.getpid()
    which = "no" if args.no_cache else "an empty"
    print(f"cold run_paper ({which} result cache): {wall:.1f} s wall on {workers} workers, "
          f"load {os.getloadavg()[0]:.2f}; "
          f"jobs in this process (a single job runs here) are counted as busy too\n")
    print(f"{'phase':<22}{'wall [s]':>9}{'jobs':>6}{'busy [s]':>10}{'idle [s]':>10}{'longest [s]':>13}")
    start = 0.0
    for phase in PHASES:
        length = result.timings[phase]
        inside = [r for r in records if start <= r[2] < start + length]
        busy = sum(r[3] - r[2] for r in inside)
        idle = max(0.0, workers * length - busy)
        longest = max((r[3] - r[2] for r in inside), default=0.0)
        print(f"{phase:<22}{length:>9.2f}{len(inside):>6}{busy:>10.2f}{idle:>10.2f}{longest:>13.2f}")
        start += length
    busy = sum(r[3] - r[2] for r in records)
    print(f"{'the whole run':<22}{wall:>9.2f}{len(records):>6}{busy:>10.2f}{max(0.0, workers * wall - busy):>10.2f}"
          f"{max((r[3] - r[2] for r in records), default=0.0):>13.2f}")
    print(f"\n{'job':<22}{'count':>6}{'total [s]':>11}{'longest [s]':>13}{'in workers':>12}")
    kinds: dict[str, list[Record]] = collections.defaultdict(list)
    for r in records:
        kinds[r[0]].append(r)
    for name, rs in sorted(kinds.items(), key=lambda kv: -sum(r[3] - r[2] for r in kv[1])):
        total = sum(r[3] - r[2] for r in rs)
        print(f"{name:<22}{len(rs):>6}{total:>11.2f}{max(r[3] - r[2] for r in rs):>13.2f}"
              f"{sum(r[1] != here for r in rs):>12}")
    if args.jobs:
        pids = {pid: k for k, pid in enumerate(dict.fromkeys(r[1] for r in sorted(records, key=lambda r: r[2])))}
        print(f"\n{'job':<22}{'worker':>7}{'start [s]':>11}{'end [s]':>9}")
        for name, pid, t_start, t_end in sorted(records, key=lambda r: r[2]):
            print(f"{name:<22}{pids[pid]:>7}{t_start:>11.2f}{t_end:>9.2f}")


if __name__ == "__main__":
    main()
