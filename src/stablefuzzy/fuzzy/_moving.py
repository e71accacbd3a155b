"""A system evaluated at fixed inputs while its output centres move: a synthesis's objective (issue 23).

A shape optimisation (:func:`~stablefuzzy.synthesis.synthesize_fsmc`, :func:`~stablefuzzy.synthesis.synthesize_fpd`)
evaluates ≈ 400 candidate laws, each the template system with other output centres, on the same few thousand
inputs. Building each candidate as a system (its output terms, checks and compiled arrays) cost ≈ 0.4 ms, more
than evaluating it. :class:`MovingOutputs` builds only what the closed-form kernel reads
(:func:`~stablefuzzy.fuzzy._strong.outputs_layout`, the function the system's own compilation calls) from the
centres, so each candidate's outputs are bit for bit those of
``system.with_outputs((partition_from_centres(name, centres, range=...),)).evaluate(x)`` (a test compares).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.fuzzy._chunks import c_writeable
from stablefuzzy.fuzzy._strong import KernelRefused, outputs_layout, strong_evaluate
from stablefuzzy.fuzzy.partitions import MAX_MAGNITUDE, centre_feet, valid_centres
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["MovingOutputs"]


class MovingOutputs:
    """``system``'s outputs at the inputs ``x`` with each output replaced by the triangles of given centres.

    Parameters
    ----------
    system : FuzzySystem
        The template: its inputs, rules, methods and each output's range are kept.
    x : array_like, shape (batch, n_in)
        The inputs, fixed for every call.

    Calling it with one centre array per output (each what
    :func:`~stablefuzzy.fuzzy.partitions.partition_from_centres` takes, the range being the template output's)
    returns (batch, n_out): what the system with those outputs evaluates at ``x``. It returns None where that
    system's evaluation takes another path (not a closed-form system, centres a partition refuses, or a row the
    kernel leaves to the checked path): the caller then builds the system.
    """

    def __init__(self, system: FuzzySystem, x: ArrayLike) -> None:
        compiled = system.compiled
        self._inputs = compiled.strong_in if compiled.strong else None
        self._x = c_writeable(np.asarray(x, dtype=np.float64))
        self._ranges = [v.range for v in system.outputs]
        self._no_fire = system.no_fire

    def __call__(self, centres: Sequence[NDArray[np.float64]]) -> NDArray[np.float64] | None:
        if self._inputs is None or len(centres) != len(self._ranges):
            return None
        outs = []
        for c in centres:
            c = np.asarray(c, dtype=np.float64).ravel()
            if not valid_centres(c):
                return None
            e = centre_feet(c)  # the extended breakpoints of the partition's terms, in order
            if np.max(np.abs(e)) > MAX_MAGNITUDE:  # the system's own check refuses such a term
                return None
            outs.append((e, np.arange(c.size, dtype=np.int64)))
        fl, it = outputs_layout(self._inputs, outs, self._ranges, self._no_fire)
        try:
            return strong_evaluate(self._x, fl, it)
        except KernelRefused:
            return None
