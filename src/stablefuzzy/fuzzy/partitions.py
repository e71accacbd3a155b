"""Linguistic variables and partition builders (the paper's nine terms NVL … PVL, eq. (10)).

A :class:`LinguisticVariable` is a name, a range (the universe of discourse) and a tuple of named terms.
The builders make ``n`` triangles forming a strong partition (neighbouring feet at neighbouring peaks, so at
most two terms are non-zero anywhere and the degrees sum to one): evenly spaced (:func:`uniform_partition`),
packed densely near the middle of the range (:func:`dense_partition`, one spacing exponent — the paper's
membership-density experiments vary exactly this), or at explicit centres (:func:`partition_from_centres`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.membership import MembershipFunction, TriMF

__all__ = [
    "MAX_MAGNITUDE",
    "STANDARD_TERM_NAMES",
    "LinguisticVariable",
    "Term",
    "centre_feet",
    "dense_partition",
    "partition_from_centres",
    "uniform_partition",
    "unique_names",
    "valid_centres",
]

#: Standard term names for 3, 5, 7 and 9 terms (negative to positive), after the paper's section 4.
STANDARD_TERM_NAMES: dict[int, tuple[str, ...]] = {
    3: ("N", "Z", "P"),
    5: ("NL", "NS", "Z", "PS", "PL"),
    7: ("NL", "NM", "NS", "Z", "PS", "PM", "PL"),
    9: ("NVL", "NL", "NM", "NS", "Z", "PS", "PM", "PL", "PVL"),
}


#: Largest magnitude of a range end or membership parameter: the centroid's first moment ∫yμ is bounded by
#: max|y|·(hi − lo) ≤ 2·MAX_MAGNITUDE², which must stay finite in double precision (≈ 1.8e308).
MAX_MAGNITUDE = 1e150


def unique_names(names: Iterable[str]) -> tuple[str, ...]:
    """Names made unique, deterministically: the first of equal names keeps it, the k-th becomes ``name_k``.

    A label already used by another name is skipped (the count goes on): ``out1mf`` ×3 → ``out1mf``,
    ``out1mf_2``, ``out1mf_3``; ``a, a, a_2`` → ``a, a_3, a_2``. Unique names are returned unchanged.
    """
    names = list(names)
    taken = set(names)
    count: dict[str, int] = {}
    out = []
    for name in names:
        k = count.get(name, 0) + 1
        if k > 1:
            while f"{name}_{k}" in taken:
                k += 1
            taken.add(f"{name}_{k}")
        count[name] = k
        out.append(name if k == 1 else f"{name}_{k}")
    return tuple(out)


@dataclass(frozen=True, slots=True)
class Term:
    """A linguistic term: a name and its membership function.

    Attributes
    ----------
    name : str
        The label (e.g. ``"PS"``).
    mf : MembershipFunction
        Its membership function, in the unit of the variable.
    """

    name: str
    mf: MembershipFunction

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"term name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.mf, MembershipFunction):
            raise ParameterError(f"term {self.name!r}: mf must be a MembershipFunction, got {self.mf!r}")


@dataclass(frozen=True, slots=True)
class LinguisticVariable:
    """An input or output variable of a fuzzy system.

    Attributes
    ----------
    name : str
        The variable's name.
    range : tuple of float
        Universe of discourse ``(lo, hi)``, lo ≤ hi, |lo|, |hi| ≤ :data:`MAX_MAGNITUDE` [unit of the variable].
        Inputs are clipped to it; Mamdani outputs are defuzzified over it. An empty range (lo = hi) is allowed
        only where it is not used, a Sugeno output (as MATLAB's juggler demo); :class:`FuzzySystem` checks.
    terms : tuple of Term
        The terms, in the order rules refer to them (0-based).
    """

    name: str
    range: tuple[float, float]
    terms: tuple[Term, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"variable name must be a non-empty string, got {self.name!r}")
        lo, hi = (float(v) for v in self.range)
        if not (abs(lo) <= MAX_MAGNITUDE and abs(hi) <= MAX_MAGNITUDE and lo <= hi):  # also rejects NaN
            raise ParameterError(
                f"variable {self.name!r}: range must be finite with lo ≤ hi and magnitudes ≤ {MAX_MAGNITUDE:g}, "
                f"got {self.range}"
            )
        object.__setattr__(self, "range", (lo, hi))
        object.__setattr__(self, "terms", tuple(self.terms))
        # Duplicate term names are allowed, as MATLAB allows them (rules refer to terms by index): exports and
        # messages use term_labels, which are unique (see unique_names).

    @property
    def is_empty_range(self) -> bool:
        """True when lo = hi (allowed for Sugeno outputs only)."""
        return self.range[0] == self.range[1]

    @property
    def n_terms(self) -> int:
        """Number of terms."""
        return len(self.terms)

    @property
    def term_names(self) -> tuple[str, ...]:
        """The terms' names, in order."""
        return tuple(t.name for t in self.terms)

    @property
    def term_labels(self) -> tuple[str, ...]:
        """The terms' names made unique (:func:`unique_names`): what exports and messages call them."""
        return unique_names(self.term_names)

    def term_index(self, name: str) -> int:
        """0-based index of the term called ``name`` (or labelled so, when names repeat; an ambiguous name raises)."""
        hits = [k for k, n in enumerate(self.term_names) if n == name]
        if len(hits) > 1:
            labels = ", ".join(self.term_labels[k] for k in hits)
            raise ParameterError(f"variable {self.name!r}: {len(hits)} terms are called {name!r} (labels {labels})")
        try:
            return hits[0] if hits else self.term_labels.index(name)
        except ValueError:
            raise ParameterError(f"variable {self.name!r} has no term {name!r} (terms: {self.term_names})") from None

    def membership(self, x: ArrayLike) -> NDArray[np.float64]:
        """Degrees of every term at ``x``: shape ``x.shape + (n_terms,)``."""
        x = np.asarray(x, dtype=np.float64)
        if not self.terms:  # an input without terms (MATLAB's NumMFs=0: used only by linear Sugeno outputs)
            return np.zeros((*x.shape, 0))
        return np.stack([t.mf(x) for t in self.terms], axis=-1)

    @property
    def piecewise_linear(self) -> bool:
        """True when every term is piecewise linear (triangles / trapezoids)."""
        return all(t.mf.piecewise_linear for t in self.terms)


def _names(n: int, names: tuple[str, ...] | None) -> tuple[str, ...]:
    if names is None:
        if n not in STANDARD_TERM_NAMES:
            return tuple(f"T{k}" for k in range(n))
        return STANDARD_TERM_NAMES[n]
    names = tuple(names)
    if len(names) != n:
        raise ParameterError(f"{n} terms but {len(names)} names: {names}")
    return names


def valid_centres(c: NDArray[np.float64]) -> bool:
    """Whether the flat float array ``c`` is what :func:`partition_from_centres` takes: ≥ 2 finite, strictly
    increasing values."""
    return bool(c.size >= 2 and np.all(np.isfinite(c)) and not np.any(np.diff(c) <= 0))


def centre_feet(c: NDArray[np.float64]) -> NDArray[np.float64]:
    """(a₀, c₀, …, c_{n−1}, d_{n−1}) of :func:`partition_from_centres` (valid centres ``c``): the mirrored outer
    feet around the centres — the term k is the triangle (E_k, E_{k+1}, E_{k+2}), and E is the partition's extended
    breakpoints (:func:`~stablefuzzy.fuzzy._strong.strong_breakpoints`)."""
    return np.concatenate(([2 * c[0] - c[1]], c, [2 * c[-1] - c[-2]]))


def partition_from_centres(
    name: str,
    centres: ArrayLike,
    *,
    range: tuple[float, float] | None = None,
    names: tuple[str, ...] | None = None,
) -> LinguisticVariable:
    """Triangles peaking at the given increasing centres, each with its feet at the neighbouring centres.

    The outermost triangles are mirrored (the outer foot lies as far beyond the outer centre as the inner
    neighbour lies inside), so a term centred at the edge of the range is a half triangle there, as in the
    paper's Table-1 controller.

    Parameters
    ----------
    name : str
        Variable name.
    centres : array_like, shape (n,)
        Strictly increasing peaks, n ≥ 2 [unit of the variable].
    range : tuple of float, optional
        Universe; default ``(centres[0], centres[-1])``.
    names : tuple of str, optional
        Term names; default the standard names for 3, 5, 7, 9 terms (``T0`` … otherwise).
    """
    c = np.asarray(centres, dtype=np.float64).ravel()
    if not valid_centres(c):
        raise ParameterError(f"variable {name!r}: centres must be ≥ 2 finite, strictly increasing values, got {c}")
    feet = centre_feet(c)
    labels = _names(c.size, names)
    terms = tuple(
        Term(label, TriMF((left, peak, right)))
        for label, left, peak, right in zip(labels, feet[:-2], feet[1:-1], feet[2:], strict=True)
    )
    rng = (float(c[0]), float(c[-1])) if range is None else range
    return LinguisticVariable(name, rng, terms)


def uniform_partition(
    name: str, n: int, range: tuple[float, float] = (-1.0, 1.0), *, names: tuple[str, ...] | None = None
) -> LinguisticVariable:
    """``n`` evenly spaced triangles over ``range`` (peaks at both ends), a strong partition.

    With n = 9 on [−1, 1] this is the paper's NVL … PVL partition: centres −1 + 0.25 k, half-width 0.25.

    Parameters
    ----------
    name : str
        The variable's name.
    n : int
        Number of terms, ≥ 2.
    range : (float, float)
        The universe [lo, hi].
    names : tuple of str, optional
        The terms' names (default: generated).
    """
    if n < 2:
        raise ParameterError(f"variable {name!r}: need at least 2 terms, got n={n}")
    lo, hi = range
    return partition_from_centres(name, np.linspace(lo, hi, n), range=(lo, hi), names=names)


def dense_partition(
    name: str,
    n: int,
    range: tuple[float, float] = (-1.0, 1.0),
    *,
    spacing: float = 1.0,
    names: tuple[str, ...] | None = None,
) -> LinguisticVariable:
    """``n`` triangles packed more densely near the middle of ``range``.

    The centres are ``m + h · sign(u) · |u|**spacing`` for ``u`` evenly spaced in [−1, 1], with m the midpoint
    and h the half-width of the range. ``spacing = 1`` is the uniform partition; ``spacing > 1`` packs the terms
    near zero (the spacing of the two terms next to the middle shrinks by ``(2/(n−1))**(spacing−1)``);
    ``spacing < 1`` spreads them. The paper's observation "tighter spacing of membership functions around the
    origin yields better tracking accuracy, however, with increased control chatter" is swept on this value.

    Parameters
    ----------
    spacing : float
        The exponent, > 0 [-].
    """
    if not (np.isfinite(spacing) and spacing > 0):
        raise ParameterError(f"variable {name!r}: spacing must be finite and > 0, got {spacing}")
    if n < 2:
        raise ParameterError(f"variable {name!r}: need at least 2 terms, got n={n}")
    lo, hi = range
    m, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    u = np.linspace(-1.0, 1.0, n)
    centres = m + h * np.sign(u) * np.abs(u) ** spacing
    return partition_from_centres(name, centres, range=(lo, hi), names=names)
