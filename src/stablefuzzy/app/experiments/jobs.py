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

from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any, Generic, TypeVar

from stablefuzzy._pool import SharedPool
from stablefuzzy.cache import ResultCache

__all__ = ["Jobs", "Pending"]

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
    pool : SharedPool, optional
        The processes to use (perhaps started already; ``workers`` is then unused): its owner stops it, not
        :meth:`close`.
    """

    def __init__(self, workers: int = 1, cache: ResultCache | None = None, *, pool: SharedPool | None = None) -> None:
        self.pool = SharedPool(workers) if pool is None else pool
        self.cache = cache
        self._own_pool = pool is None

    def map(self, kind: str, fn: Callable[[J], R], jobs: Sequence[J], *, keys: Sequence[Any] | None = None,
            done: Callable[[int], None] | None = None) -> list[R]:
        """``[fn(job) for job in jobs]``, each read from the cache under (``kind``, its key) where present.

        ``fn`` must be a module-level function (a worker imports it by name) whose result depends on the job
        only. ``keys``: what identifies each job's result (default the job itself; pass the job without what
        does not change the result, such as a cache handle). ``done(i)`` is called as job i's result is ready,
        in the order of ``jobs``.
        """
        return self.start(kind, fn, jobs, keys=keys).results(done=done)

    def start(self, kind: str, fn: Callable[[J], R], jobs: Sequence[J], *,
              keys: Sequence[Any] | None = None) -> Pending[R]:
        """:meth:`map` begun now, collected later: the jobs not in the cache are queued to the workers at once
        (ahead of any list given later: start the longest first), and :meth:`Pending.results` waits for them.
        A single job missing from the cache runs in this process, when its result is asked for."""
        keys = list(jobs) if keys is None else list(keys)
        if len(keys) != len(jobs):
            raise ValueError(f"Jobs.map: {len(keys)} keys for {len(jobs)} jobs")
        cache = self.cache
        found = [None if cache is None else cache.lookup(kind, key) for key in keys]
        computed = self.pool.imap(fn, [job for job, hit in zip(jobs, found, strict=True) if hit is None])
        return Pending(kind, keys, found, computed, cache)

    def close(self) -> None:
        """Stop the pool's processes (if one was started here; a pool given is its owner's to stop)."""
        if self._own_pool:
            self.pool.close()

    def __enter__(self) -> Jobs:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


class Pending(Generic[R]):
    """The results of :meth:`Jobs.start`: those read from the cache, and the others as the workers end them."""

    def __init__(self, kind: str, keys: list[Any], found: list[Any], computed: Iterator[R],
                 cache: ResultCache | None) -> None:
        self._kind, self._keys, self._found, self._computed, self._cache = kind, keys, found, computed, cache

    def results(self, *, done: Callable[[int], None] | None = None) -> list[R]:
        """Every job's result in order (computed ones kept in the cache); ``done(i)`` as job i's is ready."""
        out: list[Any] = list(self._found)
        for i, key in enumerate(self._keys):
            if out[i] is None:
                out[i] = next(self._computed)
                if self._cache is not None:
                    self._cache.store(self._kind, key, out[i])
            if done is not None:
                done(i)
        return out
