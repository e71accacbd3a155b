"""Large batches split over threads: one compiled row kernel (``nogil``) serves one row and a million.

The kernels used to come twice, serial and ``parallel=True`` (``prange`` over chunks), and numba compiled each
in full: the parallel twins were a third of the first compile (issue 23). A row kernel ``rows(start, stop)`` that
releases the GIL, run on a few Python threads over disjoint row ranges, gives the same speed-up with one
compilation. Rows are independent, so the bytes do not depend on the number of threads.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["PARALLEL_THRESHOLD", "c_writeable", "run_rows"]

#: Batch size from which the rows are split over threads.
PARALLEL_THRESHOLD = 4096


def run_rows(rows: Callable[[int, int], int], batch: int) -> int:
    """Run ``rows(start, stop)`` over ``0 … batch − 1``; returns the largest status the calls returned.

    Below :data:`PARALLEL_THRESHOLD` rows, or with one thread (``numba.get_num_threads()``: ``NUMBA_NUM_THREADS``
    or ``numba.set_num_threads``), one call on this thread; otherwise one contiguous chunk per thread.
    """
    threads = numba.get_num_threads()
    if batch < PARALLEL_THRESHOLD or threads <= 1:
        return int(rows(0, batch))
    size = -(-batch // threads)
    spans = [(start, min(batch, start + size)) for start in range(0, batch, size)]
    with ThreadPoolExecutor(len(spans)) as pool:
        return max(int(s) for s in pool.map(lambda span: rows(*span), spans))


def c_writeable(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a C-contiguous, writeable float64 array (a copy only where it is not): the one layout the row
    kernels are compiled for (numba compiles a new signature for a read-only or strided array)."""
    if a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, dtype=np.float64, order="C")
