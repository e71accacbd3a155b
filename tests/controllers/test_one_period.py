"""One controller, one Ts (issue 24): a steer controller whose drive loop samples at another period is refused."""

from __future__ import annotations

import dataclasses

import pytest

from stablefuzzy.controllers.actuation import SpeedLoop
from stablefuzzy.errors import ParameterError


@pytest.mark.parametrize("name", ["smc", "pid"])
def test_a_controller_with_two_control_periods_is_refused(suite, name) -> None:
    ctrl = suite.controllers[name]
    assert ctrl.drive.control_period == ctrl.control_period  # the suite builds one Ts
    other = dataclasses.replace(ctrl.drive, control_period=0.02)
    assert isinstance(other, SpeedLoop)
    with pytest.raises(ParameterError, match=r"control_period = 0.01 s, but its drive loop runs at 0.02 s"):
        dataclasses.replace(ctrl, drive=other)
    with pytest.raises(ParameterError, match="one controller has one Ts"):
        dataclasses.replace(ctrl, control_period=0.005)
