"""Controller protocol, OpenLoop and SteerPD: closed-form outputs, batch shapes, validation."""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.controllers import DEFAULT_SLIDING_LAMBDA, Controller, Measurement, OpenLoop, SteerPD
from stablefuzzy.controllers.base import DRIVE, STEER
from stablefuzzy.errors import ParameterError
from stablefuzzy.references import Reference


def _y(batch: int) -> Measurement:
    pos = np.column_stack([np.arange(batch) * 1.0, np.linspace(-0.1, 0.1, batch)])
    vel = np.column_stack([np.full(batch, 0.9), np.linspace(0.2, -0.2, batch)])
    return Measurement(pos, vel)


R = Reference(np.array([[0.5, 0.3]]), np.array([[1.0, 0.1]]), np.zeros((1, 2)))


def test_protocol() -> None:
    assert isinstance(OpenLoop(0.01), Controller)
    assert isinstance(SteerPD(0.01, kp=1.0, kd=0.1), Controller)
    assert (DRIVE, STEER) == (0, 1)


def test_open_loop_constant_and_callable() -> None:
    c = OpenLoop(0.01, (1.0, -2.0))
    u, state = c.step(c.reset(4), 0.0, _y(4), R)
    np.testing.assert_array_equal(u, [[1.0, -2.0]] * 4)
    u[0, 0] = 99.0  # the output is a fresh array
    assert c.step(state, 0.0, _y(4), R)[0][0, 0] == 1.0
    per_member = OpenLoop(0.01, [[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(per_member.step((), 0.0, _y(2), R)[0], [[1.0, 2.0], [3.0, 4.0]])
    timed = OpenLoop(0.01, lambda t: (t, 2 * t))
    np.testing.assert_array_equal(timed.step((), 0.5, _y(3), R)[0], [[0.5, 1.0]] * 3)
    with pytest.raises(ParameterError, match=r"OpenLoop.control_period = 0"):
        OpenLoop(0)
    with pytest.raises(ParameterError, match=r"OpenLoop.voltage"):
        OpenLoop(0.01, (1.0, 2.0, 3.0))


def test_steer_pd_closed_form() -> None:
    c = SteerPD(0.01, kp=40.0, kd=2.0, drive_voltage=1.8, speed_gain=5.0, voltage_limit=10.0)
    y = _y(5)
    u, _ = c.step(c.reset(5), 0.0, y, R)
    e = 0.3 - y.position[:, STEER]
    de = 0.1 - y.velocity[:, STEER]
    # the same arithmetic as the controller: rounding only
    np.testing.assert_allclose(u[:, STEER], np.clip(40.0 * e + 2.0 * de, -10, 10), rtol=1e-15)
    np.testing.assert_allclose(u[:, DRIVE], 1.8 + 5.0 * (1.0 - 0.9), rtol=1e-15)
    big = Reference(np.array([[0.0, 3.0]]), np.zeros((1, 2)), np.zeros((1, 2)))
    assert c.step((), 0.0, y, big)[0][:, STEER].max() == 10.0  # clipped to the command range
    np.testing.assert_allclose(c.sliding_lambda, [DEFAULT_SLIDING_LAMBDA, 20.0])
    assert SteerPD(0.01, kp=3.0, kd=0.0).sliding_lambda[STEER] == DEFAULT_SLIDING_LAMBDA
    with pytest.raises(ParameterError, match=r"SteerPD.kp = nan"):
        SteerPD(0.01, kp=float("nan"), kd=1.0)


def test_per_member_reference_broadcasts() -> None:
    # a (batch, 2) reference sample is accepted as well as the usual (1, 2)
    c = SteerPD(0.01, kp=1.0, kd=0.0)
    ref = Reference(np.array([[0.0, 0.1], [0.0, 0.2]]), np.zeros((2, 2)), np.zeros((2, 2)))
    y = Measurement(np.zeros((2, 2)), np.zeros((2, 2)))
    np.testing.assert_allclose(c.step((), 0.0, y, ref)[0][:, STEER], [0.1, 0.2])
