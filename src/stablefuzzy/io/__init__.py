"""File formats: MATLAB ``.fis`` (read and write) and fuzzylite's FLL (read and write)."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from stablefuzzy.io.fis import load_fis, save_fis
    from stablefuzzy.io.fll import save_fll
    from stablefuzzy.io.fll_load import load_fll

__all__ = ["load_fis", "load_fll", "save_fis", "save_fll"]
_LAZY = {"load_fis": "stablefuzzy.io.fis", "save_fis": "stablefuzzy.io.fis", "save_fll": "stablefuzzy.io.fll",
         "load_fll": "stablefuzzy.io.fll_load"}


def __getattr__(name: str) -> Any:
    """Load a format's module on first use (``stablefuzzy._atomic`` alone stays light for the command line)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
