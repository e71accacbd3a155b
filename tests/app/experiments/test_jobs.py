"""The run's simulation jobs: the same bytes in worker processes as here, and a cache that cannot lie."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.jobs import Jobs
from stablefuzzy.app.experiments.population import settle_readouts, simulate_sets
from stablefuzzy.cache import ResultCache, content_hash
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.suite import ControllerSuite

# A short scenario with the seeded random effects on: a worker must draw each member's noise and road as here.
SHORT = {"scenario": {"t_final": 1.6, "profile": {"start": 0.1, "ramp_time": 0.3, "amplitude": 0.05, "hold": 0.5,
                                                  "return_time": 0.3, "final_hold": 0.4}},
         "effects": {"noise": True, "road_grade": True, "quantisation": True, "seed": 7},
         "claims": {"settle_hold": 1.0, "hold_readouts": [0.5]}}


def _square(x: int) -> int:
    return x * x


def _refuse(x: int) -> int:
    raise AssertionError(f"job {x} was computed, not read from the cache")


def _equal(a: object, b: object) -> bool:
    """The same content, byte for byte: every array's bytes, every float's exact value (NaN equal to NaN), whatever
    the objects' identities (:func:`~stablefuzzy.cache.content_hash`)."""
    return content_hash(a) == content_hash(b)


@pytest.fixture(scope="module")
def sets(suite: ControllerSuite) -> tuple[Config, dict[str, PlantBatch]]:
    config = Config.model_validate(SHORT)
    plants = config.uncertainty().sample(5, seed=3)
    return config, {"a": PlantBatch(plants.values[:2]), "b": PlantBatch(plants.values[2:])}


def test_workers_give_the_bytes_of_this_process(suite: ControllerSuite, sets) -> None:
    config, plant_sets = sets
    controllers = ("fpd", "smc", "pid")
    here = simulate_sets(config, suite, plant_sets, controllers=controllers, keep="a")
    with Jobs(2) as jobs:
        there = simulate_sets(config, suite, plant_sets, controllers=controllers, keep="a", jobs=jobs)
        few = PlantBatch(plant_sets["b"].values)
        drift = {"fpd": (1e-3, 0.01), "fpid": (1e-3, 0.01)}
        settle = config.settle_scenario()
        readouts = settle_readouts(settle, suite, few, controllers=("fpd", "fpid"), lengths=[0.5, 1.0], drift=drift,
                                   jobs=jobs)
    assert _equal(here, there)
    assert list(there[1]) == list(controllers) and there[1]["fpd"].success.shape == (2,)
    assert _equal(readouts, settle_readouts(settle, suite, few, controllers=("fpd", "fpid"), lengths=[0.5, 1.0],
                                            drift=drift))
    # the noise is really on: the members' measured errors differ from a noiseless run
    quiet = Config.model_validate({**SHORT, "effects": {}})
    calm = simulate_sets(quiet, suite, plant_sets, controllers=("pid",), keep="a")
    assert not np.array_equal(calm[0]["b"]["pid"]["rms_error_deg"], here[0]["b"]["pid"]["rms_error_deg"])


def test_a_cached_run_is_the_fresh_run_and_any_change_misses(suite: ControllerSuite, sets, tmp_path: Path) -> None:
    config, plant_sets = sets
    cache = ResultCache(tmp_path / "cache")
    fresh = simulate_sets(config, suite, plant_sets, controllers=("fsmc",), keep="b")
    with Jobs(1, cache) as jobs:
        stored = simulate_sets(config, suite, plant_sets, controllers=("fsmc",), keep="b", jobs=jobs)
        again = simulate_sets(config, suite, plant_sets, controllers=("fsmc",), keep="b", jobs=jobs)
    assert _equal(fresh, stored) and _equal(fresh, again)
    (entry,) = (tmp_path / "cache").glob("simulate-sets-*.pkl")
    # any input changed: another entry (the seed of the effects, one plant parameter, the controller)
    with Jobs(1, cache) as jobs:
        simulate_sets(Config.model_validate({**SHORT, "effects": {**SHORT["effects"], "seed": 8}}), suite, plant_sets,
                      controllers=("fsmc",), keep="b", jobs=jobs)
        moved = {"a": plant_sets["a"], "b": PlantBatch(plant_sets["b"].values * (1 + 1e-12))}
        simulate_sets(config, suite, moved, controllers=("fsmc",), keep="b", jobs=jobs)
        simulate_sets(config, suite, plant_sets, controllers=("fpd",), keep="b", jobs=jobs)
    assert len(list((tmp_path / "cache").glob("simulate-sets-*.pkl"))) == 4
    # a damaged entry is recomputed (the same result), never read
    entry.write_bytes(entry.read_bytes()[:-10] + b"0123456789")
    with Jobs(1, cache) as jobs:
        assert _equal(fresh, simulate_sets(config, suite, plant_sets, controllers=("fsmc",), keep="b", jobs=jobs))


def test_map_reads_what_it_stored_and_reports_each_job(tmp_path: Path) -> None:
    cache = ResultCache(tmp_path)
    seen: list[int] = []
    with Jobs(2, cache) as jobs:
        assert jobs.map("square", _square, [3, 1, 4, 1, 5], done=seen.append) == [9, 1, 16, 1, 25]
        assert seen == [0, 1, 2, 3, 4]
        assert jobs.map("square", _refuse, [4, 5, 3]) == [16, 25, 9]  # all read, none computed
        assert jobs.map("square", _square, [6], keys=[4]) == [16]  # the key, not the job, names the entry
        with pytest.raises(AssertionError, match="job 7 was computed"):
            jobs.map("square", _refuse, [3, 7])
        with pytest.raises(ValueError, match="2 keys for 1 jobs"):
            jobs.map("square", _square, [1], keys=[1, 2])
    with Jobs(2) as jobs:
        assert jobs.map("square", _square, [2, 3]) == [4, 9]  # no cache: computed



def _logged_square(job: tuple[str, int]) -> int:
    """x² of job (log file, x), noting "start x" in the file first (appends are atomic between processes)."""
    import time

    path, x = job
    with open(path, "a") as fh:
        fh.write(f"start {x}\n")
    time.sleep(0.2)
    return x * x


def test_started_jobs_run_before_later_lists_and_are_collected_in_order(tmp_path: Path) -> None:
    """Jobs.start queues its jobs at once: a list mapped afterwards runs behind them (not only after the started
    one is collected), and the started results come back in order, kept in the cache."""
    cache = ResultCache(tmp_path)
    log = str(tmp_path / "log")
    with Jobs(2, cache) as jobs:
        pending = jobs.start("square", _logged_square, [(log, x) for x in (2, 3, 4, 5)], keys=[2, 3, 4, 5])
        assert jobs.map("square", _logged_square, [(log, 6), (log, 7)], keys=[6, 7]) == [36, 49]
        starts = Path(log).read_text().split("\n")[:-1]
        assert sorted(starts[:4]) == ["start 2", "start 3", "start 4", "start 5"]  # the started ones first
        assert sorted(starts[4:]) == ["start 6", "start 7"]
        assert pending.results() == [4, 9, 16, 25]
        assert jobs.start("square", _refuse, [5, 2]).results() == [25, 4]  # stored as they were collected
