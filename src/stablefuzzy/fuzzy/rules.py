"""Fuzzy rules as data, and the diagonal rule table of the paper's Table 1.

A :class:`Rule` holds, per input, a 0-based term index (``None`` for "don't care") and a NOT flag, the
connective (``"and"`` / ``"or"``), a weight in [0, 1] and, per output, a term index (``None`` when the rule
does not act on that output). This mirrors the MATLAB rule line ``1 -2 0, 3 (1) : 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import ParameterError

__all__ = ["Rule", "diagonal_rule_table", "rules_from_table"]


@dataclass(frozen=True, slots=True)
class Rule:
    """``IF x1 is (NOT) A_i AND/OR x2 is … THEN y1 is B_k …`` with a weight (eq. (10)).

    Attributes
    ----------
    antecedent : tuple of (int or None)
        Per input, the 0-based term index, or None for "don't care".
    consequent : tuple of (int or None)
        Per output, the 0-based term index, or None when the rule leaves that output alone.
    negated : tuple of bool
        Per input, True for ``NOT``; default all False.
    connective : {"and", "or"}
        How the antecedent clauses combine.
    weight : float
        Rule weight in [0, 1] [-].
    """

    antecedent: tuple[int | None, ...]
    consequent: tuple[int | None, ...]
    negated: tuple[bool, ...] = ()
    connective: str = "and"
    weight: float = 1.0

    def __post_init__(self) -> None:
        ant = tuple(None if a is None else int(a) for a in self.antecedent)
        con = tuple(None if c is None else int(c) for c in self.consequent)
        neg = tuple(bool(n) for n in self.negated) if self.negated else (False,) * len(ant)
        object.__setattr__(self, "antecedent", ant)
        object.__setattr__(self, "consequent", con)
        object.__setattr__(self, "negated", neg)
        object.__setattr__(self, "weight", float(self.weight))
        if len(neg) != len(ant):
            raise ParameterError(f"rule {self}: {len(neg)} NOT flags for {len(ant)} antecedent clauses")
        if any(a is not None and a < 0 for a in ant) or any(c is not None and c < 0 for c in con):
            raise ParameterError(f"rule {self}: term indices must be ≥ 0 (None for don't care)")
        if all(a is None for a in ant):
            raise ParameterError(f"rule {self}: every antecedent clause is 'don't care'")
        if all(c is None for c in con):
            raise ParameterError(f"rule {self}: the rule acts on no output")
        if self.connective not in ("and", "or"):
            raise ParameterError(f"rule {self}: connective must be 'and' or 'or', got {self.connective!r}")
        if not (0.0 <= self.weight <= 1.0):
            raise ParameterError(f"rule {self}: weight must lie in [0, 1], got {self.weight}")


def diagonal_rule_table(n: int) -> NDArray[np.int64]:
    """The diagonal (anti-diagonal-constant) rule table of the paper's Table 1, for ``n`` terms per variable.

    Entry ``[i, j]`` is the 0-based output term for input-1 term i and input-2 term j:
    ``clamp(i + j − (n − 1)/2, 0, n − 1)``. For n = 9 this is Table 1 (NVL … PVL), obtained by replacing
    ŝ = ê̇ + ê (eq. (13)) in the fuzzy SMC rules (eq. (10)) by pairs of state terms.

    Parameters
    ----------
    n : int
        Odd number of terms ≥ 3.
    """
    if n < 3 or n % 2 == 0:
        raise ParameterError(f"diagonal_rule_table needs an odd n ≥ 3, got {n}")
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.clip(i + j - (n - 1) // 2, 0, n - 1).astype(np.int64)


def rules_from_table(table: Sequence[Sequence[int]] | NDArray[np.int64]) -> tuple[Rule, ...]:
    """One AND rule per cell of a two-input table: ``IF x1 is A_i AND x2 is A_j THEN y is B_table[i, j]``."""
    t = np.asarray(table)
    if t.ndim != 2 or not np.issubdtype(t.dtype, np.integer):
        raise ParameterError(f"rule table must be a 2-D integer array, got shape {t.shape} dtype {t.dtype}")
    return tuple(
        Rule(antecedent=(i, j), consequent=(int(t[i, j]),)) for i in range(t.shape[0]) for j in range(t.shape[1])
    )
