"""The run's simulations as jobs: read from the result cache, the rest in one pool of worker processes.

``stablefuzzy run`` simulates every controller on its populations, the design grid's controllers, the two sweeps
and the long holds: dozens of independent simulations, each a few seconds. :class:`Jobs` runs a list of them

* from the :class:`~stablefuzzy.cache.ResultCache` where the same code computed the same job before (the key is
  the job's whole content: configuration, controller, plants — :func:`~stablefuzzy.cache.content_hash`), so a
  repeated run simulates nothing;
* the others in ``workers`` spawned processes (:class:`~stablefuzzy._pool.SharedPool`), started on the first
  job that needs them and shared by every later list until :meth:`Jobs.close` — one start-up per run, not one
  per phase (``Jobs.pool`` is handed to the syntheses and certificates too).

A job's result is the same in a worker as in this process (the same code on the same inputs: the simulator
draws every random effect from the seed and each member's index, never from the process), and the cache keeps
exactly what the job returned, so a run's outputs are the same bytes with any number of workers, cached or not
(``tests/app/experiments/test_jobs.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import TracebackType
from typing import Any, TypeVar

from stablefuzzy._pool import SharedPool
from stablefuzzy.cache import ResultCache

__all__ = ["Jobs"]

J = TypeVar("J")
R = TypeVar("R")


class Jobs:
    """Runs lists of independent jobs: cached results first, the rest in a shared pool (module notes).

    Parameters
    ----------
    workers : int
        Processes for the jobs not in the cache (≤ 1: this process).
    cache : ResultCache or None
        Where results are read and kept (None: every job computed).
    """

    def __init__(self, workers: int = 1, cache: ResultCache | None = None) -> None:
        self.pool = SharedPool(workers)
        self.cache = cache

    def map(self, kind: str, fn: Callable[[J], R], jobs: Sequence[J], *, keys: Sequence[Any] | None = None,
            done: Callable[[int], None] | None = None) -> list[R]:
        """``[fn(job) for job in jobs]``, each read from the cache under (``kind``, its key) where present.

        ``fn`` must be a module-level function (a worker imports it by name) whose result depends on the job
        only. ``keys``: what identifies each job's result (default the job itself; pass the job without what
        does not change the result, such as a cache handle). ``done(i)`` is called as job i's result is ready,
        in the order of ``jobs``.
        """
        keys = list(jobs) if keys is None else list(keys)
        if len(keys) != len(jobs):
            raise ValueError(f"Jobs.map: {len(keys)} keys for {len(jobs)} jobs")
        cache = self.cache
        out: list[Any] = [None] * len(jobs)
        todo = []
        for i, key in enumerate(keys):
            found = None if cache is None else cache.lookup(kind, key)
            if found is None:
                todo.append(i)
            else:
                out[i] = found
        computed = self.pool.imap(fn, [jobs[i] for i in todo])
        for i in range(len(jobs)):
            if out[i] is None:
                out[i] = next(computed)
                if cache is not None:
                    cache.store(kind, keys[i], out[i])
            if done is not None:
                done(i)
        return out

    def close(self) -> None:
        """Stop the pool's processes (if one was started)."""
        self.pool.close()

    def __enter__(self) -> Jobs:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
