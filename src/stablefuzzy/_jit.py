"""The one-line notice before the compiled kernels' first compilation, and where they are cached.

The numba kernels use ``cache=True``: the first call in a fresh installation compiles them (≈ 40 s in all on
the project's 2-core machine) and numba keeps the machine code next to the sources, or — where the installed
package is not writable, as for a pip install into a system or shared site-packages — in the user's cache
directory (numba's own fallback; ``NUMBA_CACHE_DIR`` overrides both). Later processes load it in milliseconds.

:func:`notice_first_compilation` is called by the entry points that run kernels (``FuzzySystem.evaluate``,
``simulate``, the certificates' enclosures). When this installation (stablefuzzy and numba versions, Python)
has never finished compiling, it prints one line to stderr before the wait, once per process, and marks the
installation as compiled when the process ends normally. ``python -m stablefuzzy._compile`` (run by the
Makefile after installing) compiles everything up front and writes the same mark.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import sys
from pathlib import Path

from stablefuzzy._version import __version__

__all__ = ["compiled_marker", "mark_compiled", "notice_first_compilation"]

_STATE = {"checked": False}


def _installation_key() -> str:
    import numba

    text = f"{__version__}|{numba.__version__}|{sys.version_info[:2]}|{Path(__file__).resolve().parent}"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def compiled_marker() -> Path:
    """The file whose existence says this installation's kernels were compiled and cached."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"  # the key tells installations apart
    return Path(base) / "stablefuzzy" / f"compiled-{_installation_key()}"


def mark_compiled() -> None:
    """Record that the kernels of this installation are compiled (best effort: an unwritable cache is fine)."""
    marker = compiled_marker()
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    except OSError:  # pragma: no cover - read-only home: the notice is shown again next time, nothing breaks
        pass


def notice_first_compilation() -> None:
    """Print one line to stderr before the first compilation of this installation's kernels (once per process)."""
    if _STATE["checked"]:
        return
    _STATE["checked"] = True
    if compiled_marker().exists():
        return
    print("stablefuzzy: compiling the numerical kernels on first use (about a minute once; cached afterwards) …",
          file=sys.stderr, flush=True)
    atexit.register(mark_compiled)
