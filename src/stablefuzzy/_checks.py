"""Validation of parameter values, shared by every frozen parameter dataclass of the core.

Each check raises :class:`~stablefuzzy.errors.ParameterError` naming the owner, the field and the value.
"""

from __future__ import annotations

import math

from stablefuzzy.errors import ParameterError

__all__ = ["check_finite", "check_nonnegative", "check_positive"]


def _is_number(x: object) -> bool:
    return not isinstance(x, bool) and isinstance(x, int | float) and math.isfinite(x)


def check_positive(owner: str, **values: float) -> None:
    """Raise ParameterError naming the first value that is not a finite number > 0."""
    for name, x in values.items():
        if not _is_number(x) or not x > 0:
            raise ParameterError(f"{owner}.{name} = {x!r}: must be a finite number > 0")


def check_nonnegative(owner: str, **values: float) -> None:
    """Raise ParameterError naming the first value that is not a finite number ≥ 0."""
    for name, x in values.items():
        if not _is_number(x) or x < 0:
            raise ParameterError(f"{owner}.{name} = {x!r}: must be a finite number ≥ 0")


def check_finite(owner: str, **values: float) -> None:
    """Raise ParameterError naming the first value that is not a finite number."""
    for name, x in values.items():
        if not _is_number(x):
            raise ParameterError(f"{owner}.{name} = {x!r}: must be a finite number")
