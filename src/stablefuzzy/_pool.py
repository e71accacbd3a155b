"""Spawned worker pools that a Ctrl-C does not reach (it stops the run in the main process, not the workers)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import AbstractContextManager, nullcontext
from types import TracebackType
from typing import Any, TypeVar

__all__ = ["CERTIFY_WORKERS", "SharedPool", "own_or_shared", "quiet_pool"]

J = TypeVar("J")
R = TypeVar("R")

#: Processes that synthesise the laws and certify the sampled loops (:func:`~stablefuzzy.suite.sampled_certificates`).
CERTIFY_WORKERS = min(2, os.cpu_count() or 1)


def quiet_pool(workers: int, modules: tuple[str, ...] = ()) -> Any:
    """A pool of ``workers`` spawned processes that ignore SIGINT from their very start (and import ``modules``).

    The processes are started with SIGINT ignored in this (main) thread: an ignored signal stays ignored across
    exec, and Python then installs no KeyboardInterrupt handler, so even a Ctrl-C while a worker still imports
    prints nothing there. (A Ctrl-C in the few milliseconds of the start is lost; the next one counts.)
    """
    import multiprocessing
    import signal
    import threading

    context = multiprocessing.get_context("spawn")
    if threading.current_thread() is not threading.main_thread():  # signal.signal works in the main thread only
        return context.Pool(workers, initializer=_start, initargs=(modules,))
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return context.Pool(workers, initializer=_start, initargs=(modules,))
    finally:
        signal.signal(signal.SIGINT, previous)


def _start(modules: tuple[str, ...]) -> None:
    import importlib
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in modules:
        importlib.import_module(name)


class SharedPool:
    """``workers`` processes of :func:`quiet_pool`, started on the first call that needs them and shared by every
    later one until :meth:`close`: a command that synthesises, certifies and simulates pays one start-up (≈ 1 s
    wall, ≈ 1.7 s CPU on 2 cores: each process imports the package and loads the compiled kernels it uses), not
    one per phase.

    Parameters
    ----------
    workers : int
        Processes (≤ 1: every job runs in this process, no pool); default :data:`CERTIFY_WORKERS`.
    """

    def __init__(self, workers: int = CERTIFY_WORKERS) -> None:
        self.workers = int(workers)
        self._pool: Any = None

    def start(self, *modules: str) -> SharedPool:
        """Start the processes now (when ``workers`` > 1), each importing ``modules`` while this process goes on
        (≈ 1 s each for :mod:`stablefuzzy.suite`): the first jobs find them ready. Returns ``self``."""
        if self.workers > 1 and self._pool is None:
            self._pool = quiet_pool(self.workers, modules)
        return self

    def imap(self, fn: Callable[[J], R], jobs: Iterable[J]) -> Iterator[R]:
        """``fn`` of each job, in order, as each is ready; in this process when ``workers`` ≤ 1 or there is
        at most one job. ``fn`` must be a module-level function (a process imports it by name)."""
        jobs = list(jobs)
        if self.workers <= 1 or len(jobs) <= 1:
            return map(fn, jobs)
        if self._pool is None:
            self._pool = quiet_pool(self.workers)
        return self._pool.imap(fn, jobs, chunksize=1)

    def map(self, fn: Callable[[J], R], jobs: Iterable[J]) -> list[R]:
        """``[fn(job) for job in jobs]`` (:meth:`imap`)."""
        return list(self.imap(fn, jobs))

    def close(self) -> None:
        """Stop the processes (if started); a later call starts new ones."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __enter__(self) -> SharedPool:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def own_or_shared(pool: SharedPool | None, workers: int) -> AbstractContextManager[SharedPool]:
    """``with own_or_shared(pool, workers) as p``: ``pool`` as it is (its owner closes it), else a pool of
    ``workers`` of this ``with`` alone."""
    return nullcontext(pool) if pool is not None else SharedPool(workers)
