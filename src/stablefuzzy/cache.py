"""A content-addressed store of expensive, deterministic results (certificates, syntheses) that cannot lie.

A result is stored under the SHA-256 of *everything it depends on*: a kind label, the pickled inputs (laws,
plant box, envelope, Ts, effects, method options), and the fingerprint of the code and the numerical libraries
that computed it (:func:`code_fingerprint`: every source file of this package byte for byte, and the versions of
numpy, scipy, numba and clarabel). Changing any input, any line of the package or any of those releases
misses the cache. Each entry carries the SHA-256 of its payload; an entry that is truncated, altered or cannot be
unpickled is recomputed and rewritten, never trusted. Entries are written atomically (a reader never sees half
of one).

The application uses :meth:`ResultCache.default` (``$STABLEFUZZY_CACHE_DIR``, else
``$XDG_CACHE_HOME/stablefuzzy/results``, else ``~/.cache/stablefuzzy/results``) unless ``--no-cache`` is
given; the core computes afresh unless it is handed a cache (``cache=None``: no state kept anywhere).
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import functools
import hashlib
import os
import pickle
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from stablefuzzy._atomic import atomic_write
from stablefuzzy._version import __version__

__all__ = ["ResultCache", "Unhashable", "code_fingerprint", "content_hash"]

T = TypeVar("T")

_PACKAGE = Path(__file__).resolve().parent
#: Libraries whose releases can move a computed bound or an optimiser's end point.
_LIBRARIES = ("numpy", "scipy", "numba", "clarabel", "python-flint")  # python-flint: the box remainders
_DIGEST = hashlib.sha256().digest_size * 2  # hex characters of the payload's checksum line


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of this package's source and data files and of the numerical libraries' versions.

    Computed once per process (the files of an installed package do not change under a running process).
    """
    h = hashlib.sha256(f"stablefuzzy {__version__}\n".encode())
    for name in _LIBRARIES:
        try:
            version = metadata.version(name)
        except metadata.PackageNotFoundError:
            version = "absent"
        h.update(f"{name} {version}\n".encode())
    for path in sorted(p for p in _PACKAGE.rglob("*") if p.suffix in (".py", ".toml", ".c", ".h") and p.is_file()):
        h.update(str(path.relative_to(_PACKAGE)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


@dataclass(frozen=True, slots=True)
class ResultCache:
    """Results stored by content hash in ``directory`` (module docstring).

    Attributes
    ----------
    directory : Path
        Where the entries live (created on first write).
    """

    directory: Path

    @classmethod
    def default(cls) -> ResultCache:
        """The user's cache: ``$STABLEFUZZY_CACHE_DIR``, else ``$XDG_CACHE_HOME/stablefuzzy/results``."""
        explicit = os.environ.get("STABLEFUZZY_CACHE_DIR")
        if explicit:
            return cls(Path(explicit))
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        return cls(Path(base) / "stablefuzzy" / "results")

    def key(self, kind: str, inputs: Any) -> str:
        """The entry name of ``kind`` computed from ``inputs`` by this code (:func:`content_hash`)."""
        return content_hash((code_fingerprint(), kind, inputs))

    def path(self, kind: str, inputs: Any) -> Path:
        """The file of that entry (it may not exist)."""
        return self.directory / f"{kind}-{self.key(kind, inputs)}.pkl"

    def lookup(self, kind: str, inputs: Any) -> Any | None:
        """The stored result of ``kind`` for ``inputs``, or None if no sound entry exists (never a damaged one)
        or the inputs have no content key (:class:`Unhashable`)."""
        try:
            path = self.path(kind, inputs)
        except Unhashable:
            return None
        found = _read(path)
        return None if found is None else found[0]

    def store(self, kind: str, inputs: Any, value: Any) -> None:
        """Keep ``value`` as the result of ``kind`` for ``inputs``; an unwritable directory only keeps nothing."""
        try:
            path = self.path(kind, inputs)
        except Unhashable:
            return
        payload = pickle.dumps(value, protocol=4)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_write(path, binary=True) as fh:
                fh.write(hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload)
        except OSError:
            pass  # a read-only or full cache: the result stands, it is only not kept

    def get_or_compute(self, kind: str, inputs: Any, compute: Callable[[], T]) -> T:
        """The stored result of ``kind`` for ``inputs`` if a sound entry exists; else ``compute()``, stored.

        Under :meth:`locked`: a second process asking for the same entry meanwhile waits and reads it.
        """
        with self.locked([(kind, inputs)]):
            found = self.lookup(kind, inputs)
            if found is not None:
                return found
            value = compute()
            self.store(kind, inputs, value)
            return value

    @contextlib.contextmanager
    def locked(self, entries: Sequence[tuple[str, Any]]) -> Iterator[None]:
        """Hold an exclusive lock on each of ``entries`` (kind, inputs): processes sharing the directory compute
        each entry once. Locks are taken in one global order (no deadlock) and only where the directory is
        writable and the platform has ``fcntl`` (elsewhere: no lock, at worst a result computed twice)."""
        with contextlib.ExitStack() as stack:
            names = {self._lock_name(kind, inputs) for kind, inputs in entries}
            for name in sorted(n for n in names if n is not None):
                stack.enter_context(_flock(self.directory / name))
            yield

    def _lock_name(self, kind: str, inputs: Any) -> str | None:
        try:
            return f".{kind}-{self.key(kind, inputs)}.lock"
        except Unhashable:
            return None


def content_hash(value: Any) -> str:
    """SHA-256 of ``value``'s content, independent of object identity and of the process.

    Pickle's bytes are not a content key: they record which parts are the *same object* (two equal arrays
    pickle differently from one array referenced twice). This walks the value instead — dataclasses field by
    field (with their class), containers element by element (mappings in key order), numpy arrays as dtype,
    shape and bytes, floats as their exact hex, and any other object through ``__reduce_ex__`` — so equal
    content gives equal keys.
    """
    h = hashlib.sha256()
    _feed(h, value, 0)
    return h.hexdigest()


class Unhashable(TypeError):
    """A value whose content cannot be keyed (a lambda or a local function: its name does not say what it does)."""


def _feed(h: Any, x: Any, depth: int) -> None:
    if depth > 200:
        raise RecursionError("content_hash: value nested deeper than 200 levels (a cycle?)")
    d = depth + 1
    if x is None or isinstance(x, bool | int | str | bytes):
        h.update(f"{type(x).__name__}:{x!r};".encode())
    elif isinstance(x, float):
        h.update(f"float:{x.hex()};".encode())
    elif isinstance(x, np.ndarray):
        h.update(f"ndarray:{x.dtype.str}:{x.shape};".encode())
        h.update(np.ascontiguousarray(x).tobytes() if x.dtype != object else b"")
        if x.dtype == object:
            for item in x.ravel():
                _feed(h, item, d)
    elif isinstance(x, np.generic):
        _feed(h, x.item(), d)
    elif isinstance(x, enum.Enum):
        h.update(f"enum:{type(x).__qualname__}.{x.name};".encode())
    elif isinstance(x, Mapping):
        h.update(f"map:{type(x).__qualname__}:{len(x)}(".encode())
        for k in sorted(x, key=repr):
            _feed(h, k, d)
            _feed(h, x[k], d)
        h.update(b")")
    elif isinstance(x, list | tuple | frozenset | set):
        items = sorted(x, key=repr) if isinstance(x, frozenset | set) else x
        h.update(f"seq:{type(x).__qualname__}:{len(x)}(".encode())
        for item in items:
            _feed(h, item, d)
        h.update(b")")
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        h.update(f"dc:{type(x).__module__}.{type(x).__qualname__}(".encode())
        for f in dataclasses.fields(x):
            h.update(f.name.encode() + b"=")
            _feed(h, getattr(x, f.name), d)
        h.update(b")")
    elif isinstance(x, type) or (callable(x) and hasattr(x, "__qualname__")):
        if "<" in x.__qualname__:  # <lambda>, <locals>: two such functions may share a name, not a meaning
            raise Unhashable(f"content_hash: {x.__qualname__} has no content key")
        h.update(f"ref:{getattr(x, '__module__', '')}.{x.__qualname__};".encode())
    else:
        reduced = x.__reduce_ex__(4)
        if isinstance(reduced, str):  # a module-level singleton pickled by name
            h.update(f"global:{reduced};".encode())
        else:
            h.update(f"obj:{type(x).__module__}.{type(x).__qualname__}(".encode())
            for part in reduced[1:]:
                _feed(h, list(part) if isinstance(part, Iterator) else part, d)
            h.update(b")")


@contextlib.contextmanager
def _flock(path: Path) -> Iterator[None]:
    try:
        import fcntl

        path.parent.mkdir(parents=True, exist_ok=True)
        handle = path.open("a")
    except (ImportError, OSError):  # no fcntl, or an unwritable cache: go on unlocked
        yield
        return
    with handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _read(path: Path) -> tuple[Any] | None:
    """``(value,)`` of a sound entry; None when it is missing, truncated, altered or unreadable."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    digest, payload = data[:_DIGEST], data[_DIGEST + 1 :]
    if len(data) <= _DIGEST or data[_DIGEST : _DIGEST + 1] != b"\n":
        return None
    if hashlib.sha256(payload).hexdigest().encode() != digest:
        return None
    try:
        return (pickle.loads(payload),)
    except Exception:  # a payload pickled by other code (a class since renamed): recompute, never trust
        return None
