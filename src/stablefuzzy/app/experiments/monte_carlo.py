"""The chunks of a Monte Carlo study as tasks of a :class:`~stablefuzzy.interop.distributed.ChunkExecutor`.

:func:`compute_chunks` designs the controllers once per study directory
(:func:`~stablefuzzy.app.experiments.store.stored_design`), ships them with the measurement to the executor
(scattered once on a cluster) and saves each chunk's per-plant metrics in this process as it arrives; a task
returns the ``(chunk, n_metrics)`` summary of its plants, never their trajectories, so the memory of a task
is bounded by its chunk's size whatever the number of plants.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.app.experiments.store import save_chunk, stored_design
from stablefuzzy.interop.distributed import ChunkExecutor
from stablefuzzy.plant.params import PlantBatch

__all__ = ["Chunk", "Measure", "chunk_task", "compute_chunks"]

#: A chunk's result: (metrics (n, n_metrics), success (n,)) of its plants, in plant order.
Chunk = tuple[NDArray[np.float64], NDArray[np.bool_]]
#: ``measure(controller, plants, first) -> Chunk``: simulate and measure ``plants``, whose first member is plant
#: number ``first`` of the study (the index of its random-effect streams).
Measure = Callable[[Any, PlantBatch, int], Chunk]


def chunk_task(measure: Measure, controllers: dict[str, Any], job: tuple[str, NDArray[np.float64], int]) -> Chunk:
    """One chunk (in any process): controller ``job[0]`` on the plant values ``job[1]``, members from ``job[2]``.

    A single plant runs as a pair of copies: numpy reduces a one-row batch along another path whose last bits
    differ, and a member's metrics must not depend on the chunk it falls in.
    """
    name, values, first = job
    if values.shape[0] == 1:
        m, ok = measure(controllers[name], PlantBatch(np.repeat(values, 2, axis=0)), first)
        return m[:1], ok[:1]
    return measure(controllers[name], PlantBatch(values), first)


def compute_chunks(
    chunks: dict[tuple[str, int], Chunk | None],
    *,
    measure: Measure,
    design: Callable[[tuple[str, ...]], dict[str, Any]],
    plants: PlantBatch,
    spans: Sequence[tuple[int, int]],
    where: Path,
    keys: Sequence[str],
    config_hash: str,
    resume: bool,
    executor: ChunkExecutor,
    progress: Callable[[int, int, str], None] | None,
) -> None:
    """Fill the missing ``chunks[controller, k]`` (plants ``spans[k]``), each saved in ``where`` as it arrives.

    ``design(names) -> {name: controller}`` is called at most once, and not at all when resuming a directory
    that holds the design (``where.parent``); ``progress(done, total, label)`` is called before the design and
    after each chunk.
    """
    missing = [key for key, chunk in chunks.items() if chunk is None]
    total = len(chunks)
    done = total - len(missing)
    if not missing:
        return
    todo = tuple(dict.fromkeys(c for c, _ in missing))
    if progress is not None:
        progress(done, total, f"designing {', '.join(todo)}; simulating in {executor.description}")
    controllers = stored_design(where.parent, config_hash=config_hash, names=todo, design=design, reuse=resume)

    def arrived(key: tuple[str, int], chunk: Chunk) -> None:
        nonlocal done
        c, k = key
        save_chunk(where / f"{c}_{k:05d}.npz", *chunk, keys=keys, span=spans[k])
        chunks[key] = chunk
        done += 1
        if progress is not None:
            progress(done, total, f"{c}: chunk {k + 1}/{len(spans)}")

    task = functools.partial(chunk_task, measure, {c: controllers[c] for c in todo})
    jobs = (((c, k), (c, plants.values[spans[k][0]:spans[k][1]], spans[k][0])) for c, k in missing)
    executor.run(task, jobs, arrived, name="robustness")
