"""Execution of independent chunks of work: in this process, or as tasks of a Dask cluster.

A study cuts its work into *jobs* ``(key, item)`` and calls one function ``fn(item) -> result`` on each, a
picklable callable that carries what the jobs share (e.g. a :func:`functools.partial` of a module-level
function with the configuration and the designed controllers). An executor runs the jobs and hands every
result to ``on_result(key, result)`` **in this process**, as it arrives, so that the caller writes it to disk
before the next one (nothing finished is lost when the caller is killed):

- :class:`SerialExecutor` — one after the other, in order (the default: no extra dependency);
- :class:`DaskExecutor` — `dask.distributed <https://distributed.dask.org>`_ tasks on a scheduler or on an
  in-process ``LocalCluster``. ``fn`` is one task of its own (each worker fetches its result once, not with
  every job; being a task, not scattered data, it is recomputed if the workers holding it die);
  at most a window of tasks is submitted at a time (a few per worker thread), so the memory of the client,
  the scheduler and every worker stays bounded however many jobs there are; a result is released on the
  cluster as soon as it has been fetched. A worker that dies takes its running and unfetched tasks with it and
  the scheduler reruns them elsewhere: ``fn`` must therefore be a pure function of its item.

:func:`open_executor` picks one from the options of a study (``scheduler=`` address, or ``workers=`` count).
This module imports ``dask.distributed`` only when a Dask executor is asked for (the ``[dask]`` extra);
``import stablefuzzy`` never imports it.
"""

from __future__ import annotations

import contextlib
import logging
import re
import socket
import uuid
from collections.abc import Callable, Hashable, Iterable, Iterator
from typing import Any, Protocol, TypeVar

from stablefuzzy.errors import ClusterError

__all__ = ["ChunkExecutor", "ClusterError", "DaskExecutor", "SerialExecutor", "open_executor"]

J = TypeVar("J")
R = TypeVar("R")
K = TypeVar("K", bound=Hashable)

_ADDRESS_RE = re.compile(r"(?P<scheme>tcp|tls)://(?P<host>\[[0-9a-fA-F:]+\]|[^:/\s]+):(?P<port>[0-9]{1,5})")
_EXTRA = "pip install 'stablefuzzy[dask]'"
#: Tasks kept submitted per worker thread: enough to keep every thread busy while results travel back.
TASKS_PER_THREAD = 2


class ChunkExecutor(Protocol):
    """Runs ``fn(item)`` for every job and hands each result to ``on_result`` in the calling process."""

    #: Where the tasks run, for progress labels (e.g. ``"this process"``, ``"tcp://10.0.0.2:8786 (4 threads)"``).
    description: str

    def run(self, fn: Callable[[J], R], jobs: Iterable[tuple[K, J]], on_result: Callable[[K, R], None], *,
            name: str) -> None:
        """Run every job; ``on_result(key, result)`` once per job, in completion order; ``name`` labels the tasks."""
        ...


class SerialExecutor:
    """The jobs one after the other, in order, in this process (``fn`` is not copied)."""

    description = "this process"

    def run(self, fn: Callable[[J], R], jobs: Iterable[tuple[K, J]], on_result: Callable[[K, R], None], *,
            name: str) -> None:
        """See :class:`ChunkExecutor`."""
        for key, item in jobs:
            on_result(key, fn(item))


class DaskExecutor:
    """The jobs as ``dask.distributed`` tasks of ``client`` (see module notes).

    Parameters
    ----------
    client : distributed.Client
        A connected client; the executor does not close it.
    description : str
        Where the tasks run, for progress labels.
    option : str
        The study option that asked for the cluster (named by a :class:`ClusterError`).
    """

    def __init__(self, client: Any, *, description: str, option: str = "scheduler") -> None:
        self.client = client
        self.description = description
        self.option = option

    def _window(self) -> int:
        return max(2, TASKS_PER_THREAD * sum(self.client.nthreads().values()))

    def run(self, fn: Callable[[J], R], jobs: Iterable[tuple[K, J]], on_result: Callable[[K, R], None], *,
            name: str) -> None:
        """See :class:`ChunkExecutor`. A task's exception is raised here; the other tasks are then cancelled."""
        from distributed import as_completed

        pending = iter(jobs)
        first = next(pending, None)
        if first is None:
            return
        prefix = f"stablefuzzy-{name}-{uuid.uuid4().hex[:12]}"
        fn_future = self.client.submit(_ship, fn, key=f"{prefix}-fn", pure=False)
        inflight: dict[Any, K] = {}
        done = as_completed()
        count = 0

        def submit(entry: tuple[K, J]) -> None:
            nonlocal count
            future = self.client.submit(_call, fn_future, entry[1], key=f"{prefix}-{count}", pure=False)
            count += 1
            inflight[future] = entry[0]
            done.add(future)

        job: tuple[K, J] | None = first
        try:
            window, fetched = self._window(), 0
            while job is not None and len(inflight) < window:
                submit(job)
                job = next(pending, None)
            for future in done:
                key = inflight.pop(future)
                try:
                    result = future.result()  # refetched (recomputed) if the worker holding it has died
                except ImportError as exc:  # a worker without (this version of) stablefuzzy
                    raise ClusterError(f"{self.option}: a Dask worker cannot run the task ({exc}); the workers "
                                       "need this version of stablefuzzy", option=self.option) from None
                future.release()
                on_result(key, result)
                fetched += 1
                if fetched % window == 0:  # workers may have joined or left
                    window = self._window()
                while job is not None and len(inflight) < window:
                    submit(job)
                    job = next(pending, None)
        finally:
            if inflight:
                self.client.cancel(list(inflight))
            fn_future.release()


def _ship(fn: Callable[[J], R]) -> Callable[[J], R]:
    """The task that puts ``fn`` on the cluster: recomputable from its own spec (a scattered object is not)."""
    return fn


def _call(fn: Callable[[J], R], item: J) -> R:
    """The task of one job: ``fn`` fetched once per worker (the result of :func:`_ship`), the item its own."""
    return fn(item)


def _import_distributed(option: str, value: Any) -> Any:
    try:
        import distributed
    except ImportError:
        raise ClusterError(f"{option} = {value!r} needs dask.distributed, which is not installed: {_EXTRA}",
                           option=option) from None
    return distributed


def _check_reachable(address: str, timeout: float) -> None:
    """Fail fast, naming ``address``, when it is malformed or nothing listens there (before any long work)."""
    match = _ADDRESS_RE.fullmatch(address)
    if match is None:
        raise ClusterError(f"scheduler = {address!r}: expected tcp://HOST:PORT (or tls://HOST:PORT)",
                           option="scheduler")
    host, port = match["host"].strip("[]"), int(match["port"])
    try:
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as exc:
        raise ClusterError(f"scheduler = {address!r}: cannot reach a Dask scheduler there ({exc})",
                           option="scheduler") from None


@contextlib.contextmanager
def open_executor(*, scheduler: str | None = None, workers: int | None = None,
                  timeout: float = 10.0) -> Iterator[ChunkExecutor]:
    """The executor of a study's options: Dask on ``scheduler`` or on ``workers`` local processes, else serial.

    Parameters
    ----------
    scheduler : str, optional
        Address ``tcp://HOST:PORT`` of a running Dask scheduler (``dask scheduler``); its workers must import
        the same version of stablefuzzy.
    workers : int, optional
        Start an in-process ``LocalCluster`` of this many single-threaded worker processes (≥ 1) instead.
    timeout : float
        Seconds to wait for the scheduler to answer and for a first worker [s].

    Yields
    ------
    ChunkExecutor
        Connected (the cluster is started, or reached, before the caller's long work begins); closed on exit.

    Raises
    ------
    ClusterError
        Both options given, a bad worker count, dask missing (the ``[dask]`` extra), the scheduler unreachable
        or without a worker within ``timeout``; the message names the option and its value.
    """
    if scheduler is not None and workers is not None:
        raise ClusterError(f"scheduler = {scheduler!r} and workers = {workers!r}: give one, not both (workers "
                           "starts a local cluster, scheduler uses a running one)", option="workers")
    if scheduler is None and workers is None:
        yield SerialExecutor()
        return
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ClusterError(f"workers = {workers!r}: must be an integer ≥ 1", option="workers")
    option, value = ("scheduler", scheduler) if scheduler is not None else ("workers", workers)
    distributed = _import_distributed(option, value)
    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            _check_reachable(scheduler, timeout)
            try:
                client = stack.enter_context(distributed.Client(scheduler, timeout=timeout))
            except (OSError, TimeoutError) as exc:
                raise ClusterError(f"scheduler = {scheduler!r}: no Dask scheduler answered ({exc})",
                                   option="scheduler") from None
            where = scheduler
        else:
            cluster = stack.enter_context(distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR))  # loopback only, any free port
            client = stack.enter_context(distributed.Client(cluster))
            where = f"a local cluster of {workers} processes"
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise ClusterError(f"{option} = {value!r}: no Dask worker joined within {timeout:g} s",
                               option=option) from None
        yield DaskExecutor(client, description=where, option=option)
