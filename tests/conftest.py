"""Shared test configuration: the hypothesis profiles, the two tiers, and one session fixture per expensive fact.

Tiers (issue 18): ``make test`` runs ``-m "not slow"`` (the developer's loop, ≤ 5 min on the 2-core machine);
``make test-all`` adds the ``@pytest.mark.slow`` cases (the full paper run — once per session, :func:`paper_run` —,
the browser test, the Dask cluster, the long soundness sweeps) and the ``all`` hypothesis profile.

Expensive results are computed once per session: the default design (:func:`suite`) and the full paper run are
session fixtures, and every synthesis and sampled-data certificate — also those of the CLI commands the tests
invoke, in this process or a spawned one — goes through one :class:`~stablefuzzy.cache.ResultCache` in a
temporary directory of this session (``STABLEFUZZY_CACHE_DIR``), so a design certified once is not certified
again by the next test that builds it. The cache is content-addressed (inputs and code), so it cannot hand a
test a result of other inputs; ``tests/test_cache.py`` tests that.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from stablefuzzy.cache import ResultCache
from stablefuzzy.plant import ParameterUncertainty
from stablefuzzy.suite import ControllerSuite, design_controllers

settings.register_profile(
    "ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
# make test-all: the same derandomised draws, more of them
settings.register_profile(
    "all", max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.load_profile(os.environ.get("STABLEFUZZY_HYPOTHESIS_PROFILE", "ci"))

# One directory for the whole session: the pytest-xdist workers (``make test`` runs two) inherit it from the
# controller's environment, so what one worker certified the other reads (an entry being computed by one is
# locked: the other waits for it instead of computing it too, stablefuzzy.cache.ResultCache.locked).
_OWNER = "STABLEFUZZY_TEST_CACHE" not in os.environ
if _OWNER:
    os.environ["STABLEFUZZY_TEST_CACHE"] = tempfile.mkdtemp(prefix="stablefuzzy-test-cache-")
_CACHE_DIR = Path(os.environ["STABLEFUZZY_TEST_CACHE"])
os.environ["STABLEFUZZY_CACHE_DIR"] = str(_CACHE_DIR)  # the CLI's ResultCache.default(), here and in children


def _default_design(cache: ResultCache) -> tuple[ControllerSuite, dict]:
    """The default design and its sampled-data certificates (effects as the default configuration builds them)."""
    from stablefuzzy.plant.effects import Effects
    from stablefuzzy.suite import sampled_certificates

    unc = ParameterUncertainty.load()
    suite = design_controllers(unc, cache=cache)
    return suite, sampled_certificates(suite, uncertainty=unc, effects=Effects(), workers=2, cache=cache)


def pytest_unconfigure(config: pytest.Config) -> None:
    if _OWNER and not hasattr(config, "workerinput"):
        shutil.rmtree(_CACHE_DIR, ignore_errors=True)


@pytest.fixture(scope="session")
def result_cache() -> ResultCache:
    """The session's cache of syntheses and certificates."""
    return ResultCache(_CACHE_DIR)


@pytest.fixture(scope="session")
def uncertainty() -> ParameterUncertainty:
    """The packaged default plant and parameter box."""
    return ParameterUncertainty.load()


@pytest.fixture(scope="session")
def suite(uncertainty: ParameterUncertainty, result_cache: ResultCache) -> ControllerSuite:
    """The default design (DesignSpec()) of all eight controllers."""
    return design_controllers(uncertainty, cache=result_cache)


@pytest.fixture(scope="session")
def sampled(result_cache: ResultCache) -> dict:
    """The sampled-data certificates (Theorem S) of the default design's smc, fsmc, fpd and fpid, once a session."""
    return _default_design(result_cache)[1]


@pytest.fixture(scope="session")
def paper_run(result_cache: ResultCache):
    """The full default ``stablefuzzy run`` (``run_paper(Config())``): once per session, for the slow tier only."""
    from stablefuzzy.app.config import Config
    from stablefuzzy.app.experiments.paper import run_paper

    return run_paper(Config(), cache=result_cache)


#: A shortened scenario and small populations with the default design: the whole ``run`` pipeline in seconds,
#: since its syntheses and certificates are those of :func:`suite` and :func:`sampled`, in the session cache (the
#: fast tier's sibling of the full paper run). (Five-term laws would be cheaper to synthesise, but the fuzzy SMC's
#: sampled loop is small-signal unstable at five terms, and ``synth`` refuses to write such a design.) The ramps
#: are 0.1 rad in 0.5 s: within the reference rate the certificates assume (design.envelope.steer_rate_ref_max).
#: The design grid is the design and margin 0.1 (two more syntheses).
TINY = {
    "scenario": {"t_final": 3.2, "profile": {"start": 0.2, "ramp_time": 0.5, "amplitude": 0.1, "hold": 1.0,
                                             "return_time": 0.5,
                                             "final_hold": 1.0}},
    "claims": {"plants": 10, "outside_plants": 10, "sweep_plants": 5, "bootstrap": 200,
               "design_grid": {"margins": [0.05, 0.1], "first_targets": [0.1], "boundary_layers": [], "spacings": []}},
}


@pytest.fixture(scope="session")
def tiny_config_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """:data:`TINY` as a configuration file."""
    import tomli_w

    path = tmp_path_factory.mktemp("tiny") / "tiny.toml"
    path.write_text(tomli_w.dumps(TINY))
    return path


@pytest.fixture(scope="session")
def tiny_run(result_cache: ResultCache):
    """``run_paper`` on :data:`TINY`, once per session."""
    from stablefuzzy.app.config import Config
    from stablefuzzy.app.experiments.paper import run_paper

    return run_paper(Config.model_validate(TINY), cache=result_cache)

