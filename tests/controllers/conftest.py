"""Fixtures of the controller tests: the default uncertainty and the controller suite, built once per session.

A design runs the fuzzy syntheses (≈ 18 s on two cores), so every test that needs the default suite shares this
one; tests of cheap parts call :func:`design_controllers` with ``only=(…)`` or build their law directly.
"""

from __future__ import annotations

import pytest

from stablefuzzy.plant import ParameterUncertainty
from stablefuzzy.suite import ControllerSuite, design_controllers


@pytest.fixture(scope="session")
def uncertainty() -> ParameterUncertainty:
    """The packaged default plant and parameter box."""
    return ParameterUncertainty.load()


@pytest.fixture(scope="session")
def suite(uncertainty: ParameterUncertainty) -> ControllerSuite:
    """The default design (DesignSpec()) of all eight controllers."""
    return design_controllers(uncertainty)
