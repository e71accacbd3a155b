"""One pool of processes for a command's phases: started once, on the first call that needs it."""

from __future__ import annotations

import os
from typing import Any

import pytest

from stablefuzzy import _pool
from stablefuzzy._pool import SharedPool, own_or_shared


def _pid_and_square(x: int) -> tuple[int, int]:
    return os.getpid(), x * x


@pytest.fixture
def starts(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The pools started (their sizes), counted where SharedPool starts them."""
    seen: list[int] = []
    real = _pool.quiet_pool

    def counted(workers: int, modules: tuple[str, ...] = ()) -> Any:
        seen.append(workers)
        return real(workers, modules)

    monkeypatch.setattr(_pool, "quiet_pool", counted)
    return seen


def test_one_start_for_every_call_and_none_for_a_single_job(starts: list[int]) -> None:
    with SharedPool(2) as pool:
        assert pool.map(_pid_and_square, [3]) == [(os.getpid(), 9)]  # one job: here, no pool
        assert starts == []
        first = pool.map(_pid_and_square, [1, 2, 3, 4])
        second = list(pool.imap(_pid_and_square, [5, 6, 7]))
        assert [v for _, v in first + second] == [1, 4, 9, 16, 25, 36, 49]  # in order
        workers = {p for p, _ in first + second}
        assert os.getpid() not in workers and 1 <= len(workers) <= 2
        assert starts == [2]  # the second call used the first call's processes
    assert starts == [2]
    pool.close()  # closing twice is harmless; a later call starts new processes
    assert [v for _, v in pool.map(_pid_and_square, [2, 3])] == [4, 9] and starts == [2, 2]
    pool.close()


def test_one_worker_runs_everything_here(starts: list[int]) -> None:
    with SharedPool(1) as pool:
        assert pool.map(_pid_and_square, [1, 2]) == [(os.getpid(), 1), (os.getpid(), 4)]
    assert starts == []


def test_a_borrowed_pool_stays_open_and_an_own_one_closes(starts: list[int]) -> None:
    with SharedPool(2) as owner:
        with own_or_shared(owner, 1) as borrowed:  # the owner's processes, not one of `workers`
            assert borrowed is owner and len(borrowed.map(_pid_and_square, [1, 2])) == 2
        assert owner.map(_pid_and_square, [3, 4])[1][1] == 16 and starts == [2]  # still open: no new start
        with own_or_shared(None, 2) as own:
            assert own is not owner and own.workers == 2 and len(own.map(_pid_and_square, [1, 2])) == 2
        assert starts == [2, 2] and own._pool is None  # closed at the end of its `with`


def _has_module(name: str) -> bool:
    import sys

    return name in sys.modules


def test_started_processes_have_imported_what_they_were_given(starts: list[int]) -> None:
    with SharedPool(2).start("colorsys") as pool:
        assert starts == [2]  # at once, before any job
        assert pool.map(_has_module, ["colorsys", "colorsys"]) == [True, True]
        assert pool.start("wave") is pool and starts == [2]  # already started: the same processes
    with SharedPool(1).start("colorsys") as here:  # one worker: nothing started, the jobs run here
        assert starts == [2] and here.map(_has_module, ["wave"]) == [_has_module("wave")]
