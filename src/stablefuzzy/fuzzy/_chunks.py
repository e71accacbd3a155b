"""Large batches split over threads: one compiled row kernel (``nogil``) serves one row and a million.

The kernels used to come twice, serial and ``parallel=True`` (``prange`` over chunks), and numba compiled each
in full: the parallel twins were a third of the first compile (issue 23). A row kernel ``rows(start, stop)`` that
releases the GIL, run on a few Python threads over disjoint row ranges, gives the same speed-up with one
compilation. Rows are independent, so the bytes do not depend on the number of threads.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["PARALLEL_THRESHOLD", "c_writeable", "run_rows"]

#: Batch size from which the rows are split over threads.
PARALLEL_THRESHOLD = 4096
#: Chunks per thread: a thread slowed by other work on the machine leaves its later chunks to the others.
CHUNKS_PER_THREAD = 4


def run_rows(rows: Callable[[int, int], int], batch: int) -> int:
    """Run ``rows(start, stop)`` over ``0 … batch − 1``; returns the largest status the calls returned.

    Below :data:`PARALLEL_THRESHOLD` rows, or with one thread (``numba.get_num_threads()``: ``NUMBA_NUM_THREADS``
    or ``numba.set_num_threads``), one call on this thread; otherwise :data:`CHUNKS_PER_THREAD` contiguous chunks
    per thread, taken in turn by the threads.
    """
    threads = numba.get_num_threads()
    if batch < PARALLEL_THRESHOLD or threads <= 1:
        return int(rows(0, batch))
    size = -(-batch // (CHUNKS_PER_THREAD * threads))
    spans = [(start, min(batch, start + size)) for start in range(0, batch, size)]
    return max(int(s) for s in _pool(os.getpid(), threads).map(lambda span: rows(*span), spans))


@functools.cache
def _pool(pid: int, threads: int) -> ThreadPoolExecutor:
    """The threads of this process (keyed by its id: a forked child gets its own; starting threads per call cost
    ≈ 0.5 ms, a sixth of a 20,000-row batch). They hold no state between calls."""
    return ThreadPoolExecutor(threads, thread_name_prefix=f"stablefuzzy-rows-{pid}")


def c_writeable(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a C-contiguous, writeable float64 array (a copy only where it is not): the one layout the row
    kernels are compiled for (numba compiles a new signature for a read-only or strided array)."""
    if a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, dtype=np.float64, order="C")
