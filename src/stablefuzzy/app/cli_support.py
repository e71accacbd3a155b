"""What the experiment commands share: the ``--no-cache`` option, the result cache it selects, the ``--out``
check before any work, and the per-phase progress of ``run`` (kept out of :mod:`stablefuzzy.app.cli`, which
holds the commands). Light at import: stdlib, click and rich only.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
from rich.console import Console
from rich.markup import escape

from stablefuzzy._pool import SharedPool

if TYPE_CHECKING:
    from stablefuzzy.cache import ResultCache
    from stablefuzzy.stability import SampledCertificate

__all__ = ["NO_CACHE", "check_writable", "phase_progress", "previous_timings", "result_cache", "run_pool",
           "witness_text"]


NO_CACHE = click.option(
    "--no-cache", is_flag=True,
    help="Compute every synthesis and certificate afresh (default: reuse those the same code computed from the "
         "same inputs, kept by content hash in $STABLEFUZZY_CACHE_DIR or ~/.cache/stablefuzzy/results).",
)


def result_cache(no_cache: bool) -> ResultCache | None:
    """The user's result cache (:meth:`~stablefuzzy.cache.ResultCache.default`), or None with ``--no-cache``."""
    from stablefuzzy.cache import ResultCache

    return None if no_cache else ResultCache.default()


#: The result cache's entry saying that ``run`` completed a configuration with this code (a hint, :func:`run_pool`).
RUN_COMPLETED = "run-completed"


def _run_key(config_path: Path | None) -> bytes | None:
    """What names a configuration for :data:`RUN_COMPLETED`: its file's bytes (None: the default configuration,
    which the code fingerprint of every key covers); a file that cannot be read has no key."""
    if config_path is None:
        return b"default"
    try:
        return config_path.read_bytes()
    except OSError:
        return None


@contextlib.contextmanager
def run_pool(cache: ResultCache | None, config_path: Path | None) -> Iterator[SharedPool]:
    """``with run_pool(…) as pool``: the worker pool of ``run``, stopped at the end; a run that ends normally is
    noted in ``cache`` (:data:`RUN_COMPLETED`).

    The workers start at once, importing the package while this process does, unless ``cache`` notes that this
    configuration ran to completion with this code: a repeated run reads its results and starts no worker. Only
    a hint — the files a configuration names are not in its key, entries may be gone — and a wrong one moves the
    workers' start to the first job not in the cache.
    """
    key = _run_key(config_path)
    with SharedPool() as pool:
        if cache is None or key is None or cache.lookup(RUN_COMPLETED, key) is None:
            pool.start("stablefuzzy.suite")
        yield pool
        if cache is not None and key is not None:
            cache.store(RUN_COMPLETED, key, True)


def check_writable(path: Path, *, directory: bool) -> None:
    """Refuse an ``--out`` that cannot be written, before any work: a probe file is created and removed there.

    ``directory``: ``path`` is a directory, made later with its parents (the probe goes in its nearest existing
    ancestor; nothing is created); else a file, whose directory must exist.
    """
    if path.is_dir() != directory and path.exists():
        raise click.BadParameter(f"{path} is {'not ' if directory else ''}a directory", param_hint="'--out'")
    where = path if directory else path.parent
    if not directory and not where.is_dir():
        raise click.BadParameter(f"{path}: no such directory {where}", param_hint="'--out'")
    while not where.exists():
        where = where.parent
    try:
        if not where.is_dir():
            raise NotADirectoryError(20, f"{where} is not a directory")
        fd, probe = tempfile.mkstemp(dir=where, prefix=".stablefuzzy-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise click.BadParameter(f"{path}: cannot write there ({exc.strerror or exc})", param_hint="'--out'") from None


def previous_timings(out: Path) -> dict[str, float]:
    """The phase times of the run that wrote ``out`` before (its ``metrics.json``): this machine's estimate."""
    try:
        import json

        timings = json.loads((out / "metrics.json").read_text(encoding="utf-8")).get("timings_s", {})
        return {str(k): float(v) for k, v in timings.items()}
    except (OSError, ValueError, AttributeError, TypeError):
        return {}


@contextlib.contextmanager
def phase_progress(previous: dict[str, float]) -> Any:
    """``steps(phase, done, total)`` shown on stderr (a terminal only): one line per phase, with its count,
    elapsed time and the time it took in the previous run into the same --out (the estimate), if any."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True, highlight=False)
    if not console.is_terminal:
        yield lambda phase, done, total: None
        return
    columns = (TextColumn("{task.description}"), BarColumn(bar_width=20), MofNCompleteColumn(), TimeElapsedColumn(),
               TextColumn("{task.fields[estimate]}"))
    tasks: dict[str, Any] = {}
    with Progress(*columns, console=console) as bar:

        def steps(phase: str, done: int, total: int) -> None:
            for other, task in tasks.items():  # a new phase: the previous ones are complete
                if other != phase:
                    bar.update(task, completed=bar.tasks[task].total)
            if phase not in tasks:
                est = previous.get(phase)
                tasks[phase] = bar.add_task(escape(f"phase {len(tasks) + 1}: {phase}"), total=total,
                                            estimate="" if est is None else f"(last run here: {est:.0f} s)")
            bar.update(tasks[phase], completed=done, total=total)

        yield steps


def witness_text(samp: SampledCertificate) -> str:
    """What a sampled-data certificate that does not hold found: the search, or its witness, in one line."""
    if samp.witness is None:
        return samp.method if samp.search is None else (
            f"{samp.method}; simulated: no chatter (HF fraction ≤ {samp.search['hf_fraction']:.2f}, TV ≤ "
            f"{samp.search['tv_v_per_s']:.3g} V/s on {samp.search['plants']} plants)")
    plant = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                      for k, v in samp.witness["plant"].items())
    if "modulus" in samp.witness:
        return f"small-signal witness |z| = {samp.witness['modulus']:.4g} at {plant}"
    return (f"chatter in simulation of the full plant: HF fraction {samp.witness['hf_fraction']:.2f}, TV "
            f"{samp.witness['tv_v_per_s']:.3g} V/s at {plant}")
