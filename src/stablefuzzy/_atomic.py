"""Atomic writing: a file through a temporary file renamed over the target (:func:`atomic_write`), and a whole
directory built in a sibling and swapped into place (:func:`atomic_directory`).

A reader never sees a half-written file or a mixed directory, and a failed write leaves the previous one (if
any) untouched.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = ["atomic_directory", "atomic_write"]


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], *, binary: bool = False) -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path``; on success rename it to ``path``, on error delete it.

    Parameters
    ----------
    path : path-like
        The file to (re)place.
    binary : bool
        Open in binary mode (default text, UTF-8, ``\\n`` line endings).
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        # mkstemp creates the file private (0600); give it the target's mode, or the usual 0644 for a new file.
        os.chmod(tmp, target.stat().st_mode & 0o777 if target.exists() else 0o644)
        if binary:
            handle: IO[Any] = os.fdopen(fd, "wb")
        else:
            handle = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        with handle:
            yield handle
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


_RENAME_EXCHANGE = 2  # renameat2 flag (Linux ≥ 3.15): swap two paths atomically
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths in one step (Linux renameat2); False where the system cannot."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale(target: Path) -> None:
    """Remove siblings ``NAME.tmp-PID-*`` / ``NAME.old-PID-*`` left by a killed process (PID no longer alive)."""
    for kind in ("tmp", "old"):
        for stale in target.parent.glob(f"{target.name}.{kind}-*-*"):
            pid = stale.name[len(target.name) + len(kind) + 2:].split("-", 1)[0]
            if stale.is_dir() and pid.isdigit() and not _alive(int(pid)):
                shutil.rmtree(stale, ignore_errors=True)


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Build a directory's new contents in a sibling and swap it into place whole.

    Yields an empty sibling ``NAME.tmp-PID-XXXX`` (mode 0755) — created at once, so an unwritable target fails
    before any work. On success the sibling replaces ``path``: one atomic exchange where the system has it
    (Linux renameat2), else ``path`` → ``NAME.old-PID-XXXX`` then the sibling → ``path``; the previous contents
    are then removed. On an exception the sibling is removed and ``path`` is untouched. A process killed
    before the swap leaves ``path`` as it was and the sibling, which the next call removes.
    """
    target = Path(path).absolute()
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{target} exists and is not a directory")
    target.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(target)
    staging = Path(tempfile.mkdtemp(dir=target.parent, prefix=f"{target.name}.tmp-{os.getpid()}-"))
    try:
        os.chmod(staging, 0o755)
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    if not target.exists():
        os.replace(staging, target)
        return
    if _exchange(staging, target):
        shutil.rmtree(staging, ignore_errors=True)  # now holds the previous contents
        return
    old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f"{target.name}.old-{os.getpid()}-"))
    os.rmdir(old)
    os.replace(target, old)
    os.replace(staging, target)
    shutil.rmtree(old, ignore_errors=True)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None  # JSON has no inf/NaN: null (e.g. a settling time that never settles)
    return x


def write_json_atomic(path: Path, document: Any) -> None:
    """Write JSON through a temporary file in the same directory and rename it (never a partial file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as fh:
        json.dump(_jsonable(document), fh, indent=2, allow_nan=False)
