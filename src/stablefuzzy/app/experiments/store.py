"""The directory of a study: its manifest, its finished units (sweep points, Monte Carlo chunks), its design.

Every file is written atomically (:func:`~stablefuzzy._atomic.atomic_write`: a temporary file in the same
directory, then :func:`os.replace`), by the process that runs the study — also when the units are computed on
a cluster — as soon as the unit is finished. ``manifest.json`` records what the directory holds (study,
layout version, configuration hash, seed, sizes, package version); resuming checks it. A unit that is missing
or not intact is recomputed, never trusted. The design a study simulates (the controllers synthesised from
the configuration) is kept as ``design.pickle`` with its SHA-256, configuration hash and package version in
``design.json``, so that resuming does not synthesise again. The pickle is one this program wrote into the
study directory; like any pickle, do not load one from a source you do not trust.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy._version import __version__
from stablefuzzy.app.experiments.paper import write_json_atomic
from stablefuzzy.errors import StudyResumeError

__all__ = ["StudyResumeError", "load_chunk", "load_point", "open_store", "save_chunk", "stored_design"]

T = TypeVar("T")


def open_store(out_dir: Path, manifest: dict[str, Any], *, parts: str, resume: bool, units: Sequence[str]) -> Path:
    """Prepare ``out_dir``/``parts`` for the units of a study and return it.

    With ``resume`` and a manifest on disk, every entry of ``manifest`` must equal the stored one
    (:class:`StudyResumeError` names the first that differs); otherwise the manifest is written afresh and the
    units found in ``parts`` (files named ``UNIT_…`` for a name in ``units``) are deleted. Temporary files left
    by a killed process are removed in both cases.
    """
    manifest = {**manifest, "version": __version__}  # source edits within a version are not detected
    out_dir.mkdir(parents=True, exist_ok=True)
    where = out_dir / parts
    path = out_dir / "manifest.json"
    if resume and path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise StudyResumeError(f"{path}: cannot resume: unreadable manifest ({exc})") from None
        for key, want in manifest.items():
            have = old.get(key) if isinstance(old, dict) else None
            if have != want:
                what = "another configuration" if key == "config_hash" else f"{key} = {have!r}, not {want!r}"
                raise StudyResumeError(f"{out_dir}: cannot resume: the study on disk was made with {what}; "
                                       "choose another output directory or run without resume")
    else:
        for old_unit in where.iterdir() if where.is_dir() else ():  # only the units a study writes
            if old_unit.name.startswith(tuple(f"{c}_" for c in units)) or old_unit.suffix == ".tmp":
                old_unit.unlink()
        write_json_atomic(path, manifest)
    where.mkdir(exist_ok=True)
    for stale in where.glob(".*.tmp"):  # left by a process killed while writing (never a finished unit)
        stale.unlink()
    return where


def load_point(path: Path, value: float, controller: str, keys: Sequence[str]) -> dict[str, Any] | None:
    """A stored sweep row, or None when missing or not intact (then it is recomputed)."""
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    ok = (isinstance(row, dict) and row.get("value") == value and row.get("controller") == controller
          and all(k in row for k in keys))
    return row if ok else None


def save_chunk(path: Path, metrics: NDArray[np.float64], success: NDArray[np.bool_], *, keys: Sequence[str],
               span: tuple[int, int]) -> None:
    """Write a Monte Carlo chunk (members ``span`` = [a, b)) atomically; the bytes depend on the values only."""
    with atomic_write(path, binary=True) as fh:
        np.savez(fh, metrics=metrics, success=success, keys=np.array(keys), span=np.array(span))


def load_chunk(path: Path, span: tuple[int, int],
               keys: Sequence[str]) -> tuple[NDArray[np.float64], NDArray[np.bool_]] | None:
    """A stored chunk (metrics, success) of members ``span``, or None when missing or not intact (recomputed)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            m, ok, stored_keys, where = z["metrics"], z["success"], tuple(str(k) for k in z["keys"]), tuple(z["span"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # damaged: recomputed
        return None
    rows = span[1] - span[0]
    if (m.shape != (rows, len(keys)) or m.dtype != np.float64 or ok.shape != (rows,) or stored_keys != tuple(keys)
            or where != span):
        return None
    return m, ok.astype(bool)


def stored_design(out_dir: Path, *, config_hash: str, names: Sequence[str], design: Callable[[tuple[str, ...]], T],
                  reuse: bool) -> T:
    """The design of the controllers ``names``, synthesised once per study directory.

    With ``reuse``, the design in ``out_dir`` is returned when it is intact (its SHA-256 matches), made by this
    package version for this configuration and covers ``names``; otherwise ``design(names)`` is called and
    its result stored (``design.pickle``, then ``design.json``: a process killed in between leaves a mismatch,
    hence a new design, never a wrong one).
    """
    names = tuple(names)
    blob_path, meta_path = out_dir / "design.pickle", out_dir / "design.json"
    if reuse:
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            blob = blob_path.read_bytes()
            if (meta["config_hash"] == config_hash and meta["version"] == __version__
                    and set(names) <= set(meta["controllers"]) and meta["sha256"] == hashlib.sha256(blob).hexdigest()):
                return pickle.loads(blob)  # written by stored_design into this directory (module notes)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, pickle.UnpicklingError):
            pass  # missing, damaged or from another version of the code: design again
    obj = design(names)
    blob = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    with atomic_write(blob_path, binary=True) as fh:
        fh.write(blob)
    write_json_atomic(meta_path, {"config_hash": config_hash, "version": __version__, "controllers": list(names),
                                  "sha256": hashlib.sha256(blob).hexdigest()})
    return obj
