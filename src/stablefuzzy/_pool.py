"""Spawned worker pools that a Ctrl-C does not reach (it stops the run in the main process, not the workers)."""

from __future__ import annotations

import os
from typing import Any

__all__ = ["CERTIFY_WORKERS", "quiet_pool"]

#: Processes that synthesise the laws and certify the sampled loops (:func:`~stablefuzzy.suite.sampled_certificates`).
CERTIFY_WORKERS = min(2, os.cpu_count() or 1)


def quiet_pool(workers: int) -> Any:
    """A pool of ``workers`` spawned processes that ignore SIGINT from their very start.

    The processes are started with SIGINT ignored in this (main) thread: an ignored signal stays ignored across
    exec, and Python then installs no KeyboardInterrupt handler, so even a Ctrl-C while a worker still imports
    prints nothing there. (A Ctrl-C in the few milliseconds of the start is lost; the next one counts.)
    """
    import multiprocessing
    import signal
    import threading

    context = multiprocessing.get_context("spawn")
    if threading.current_thread() is not threading.main_thread():  # signal.signal works in the main thread only
        return context.Pool(workers, initializer=_ignore_sigint)
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return context.Pool(workers, initializer=_ignore_sigint)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
