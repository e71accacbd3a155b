"""Two NumPy idioms at the cost a per-sample loop can afford (the simulator calls them at every control sample).

:func:`clip` is ``np.clip`` for float arrays between finite bounds, as ``np.minimum(np.maximum(x, lo), hi)``: the
same value for every x (NaN stays NaN; the two differ only in the sign of a zero equal to a bound of zero, and
the bounds here are never zero), at about a third of ``np.clip``'s call overhead. :func:`fitted` is
``np.broadcast_to`` that returns ``x`` itself when it has the shape already (``np.broadcast_to`` costs ≈ 10 µs
per call, more than the arithmetic of a batch of a few hundred members).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["clip", "fitted"]


def clip(x: Any, lo: Any, hi: Any) -> NDArray[np.float64]:
    """``np.clip(x, lo, hi)`` for bounds lo ≤ hi that are not zero (module notes)."""
    return np.minimum(np.maximum(x, lo), hi)


def fitted(x: NDArray[Any], shape: tuple[int, ...]) -> NDArray[Any]:
    """``x`` when its shape is ``shape``, else ``np.broadcast_to(x, shape)`` (a read-only view)."""
    return x if x.shape == shape else np.broadcast_to(x, shape)
