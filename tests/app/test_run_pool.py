"""``run`` starts its worker processes before it imports the experiment, unless the result cache notes that the
same configuration ran to completion with the same code (then a repeated run reads its results and needs none)."""

from __future__ import annotations

import pytest

from stablefuzzy._pool import SharedPool
from stablefuzzy.app.cli_support import RUN_COMPLETED, run_pool
from stablefuzzy.cache import ResultCache


@pytest.fixture
def starts(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, ...]]:
    """The modules of each SharedPool.start (recorded; no process is started)."""
    seen: list[tuple[str, ...]] = []

    def start(self: SharedPool, *modules: str) -> SharedPool:
        seen.append(modules)
        return self

    monkeypatch.setattr(SharedPool, "start", start)
    return seen


def test_the_workers_start_at_once_unless_this_configuration_ran_to_completion(tmp_path, starts) -> None:
    cache = ResultCache(tmp_path / "cache")
    config = tmp_path / "config.toml"
    config.write_text("[claims]\nplants = 20\n")

    def started(path, *, with_cache: ResultCache | None = cache) -> bool:
        before = len(starts)
        with run_pool(with_cache, path) as pool:
            assert isinstance(pool, SharedPool)
        return len(starts) > before

    assert started(config) and starts[-1] == ("stablefuzzy.suite",)  # the first run: nothing noted yet
    assert cache.lookup(RUN_COMPLETED, config.read_bytes()) is True
    assert not started(config)  # a repeated run
    config.write_text("[claims]\nplants = 30\n")
    assert started(config) and not started(config)  # another configuration, then that one again
    assert started(None) and not started(None)  # the default configuration
    assert started(config, with_cache=None)  # --no-cache: nothing to read, nothing noted
    missing = tmp_path / "missing.toml"  # load_config names it (exit 2); no key, nothing noted
    assert started(missing) and started(missing)


def test_a_run_that_fails_is_not_noted(tmp_path, starts) -> None:
    cache = ResultCache(tmp_path / "cache")
    config = tmp_path / "config.toml"
    config.write_text("[claims]\nplants = 20\n")
    with pytest.raises(RuntimeError, match="interrupted"), run_pool(cache, config):
        raise RuntimeError("interrupted")
    assert cache.lookup(RUN_COMPLETED, config.read_bytes()) is None and len(starts) == 1
    with run_pool(cache, config):
        pass
    assert len(starts) == 2  # it starts its workers again
