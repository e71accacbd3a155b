"""Reference profiles: values at breakpoints, derivatives consistent with positions, holding beyond the end."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.errors import ParameterError
from stablefuzzy.references import (
    ConstantVelocity,
    ReferenceTrajectory,
    Sine,
    Step,
    Table,
    Trapezoid,
    default_reference,
)


def test_default_trapezoid_is_the_notes_protocol() -> None:
    tr = Trapezoid()
    assert tr.duration == 12.0
    t = np.array([0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 8.0, 9.0, 12.0, 20.0])
    p, v, a = tr.evaluate(t)
    # exact linear interpolation: rounding only
    np.testing.assert_allclose(p, [0, 0, 0.175, 0.35, 0.35, 0.35, 0.175, 0, 0, 0], atol=1e-15)
    # right-continuous piecewise-constant velocity: 0.35 rad / 2 s = 0.175 rad/s on the ramps
    np.testing.assert_allclose(v, [0, 0.175, 0.175, 0, 0, -0.175, -0.175, 0, 0, 0], atol=1e-15)
    assert np.all(a == 0.0)  # zero a.e. (the corner impulses are not represented)


def _check_consistency(profile, t0: float, t1: float, order: int) -> None:
    """``order`` = number of continuous derivatives: 0 (corners), 1 (blended: a jumps), 2 (C²)."""
    t = np.linspace(t0, t1, 200001)
    h = t[1] - t[0]
    sample = profile.evaluate(t)
    d = 1e-6
    plus, minus = profile.evaluate(t + d), profile.evaluate(t - d)
    pairs = [(0, 1), (1, 2)]
    for k, (f, df) in enumerate(pairs):
        if k < order:
            # integral of the derivative (trapezoid rule, h = 7.5e-5 s): error ≤ h²/12 · max|f''| · duration, and
            # ≤ h² · jump at a kink of df — below 1e-6 for these profiles
            integral = np.concatenate([[0.0], np.cumsum(0.5 * h * (sample[df][1:] + sample[df][:-1]))])
            np.testing.assert_allclose(sample[f] - sample[f][0], integral, atol=1e-6)
        else:
            # central differences (δ = 1e-6 s) equal the derivative away from its jumps (a jump of df shows as a
            # change > 1e-4 across ±δ; a continuous df changes by ≤ 2δ·max|df'| ≈ 1e-5), up to rounding (1e-16 / δ)
            # and O(δ²) terms
            away = np.abs(plus[df] - minus[df]) < 1e-4
            assert away.mean() > 0.99
            fd = (plus[f] - minus[f]) / (2 * d)
            np.testing.assert_allclose(fd[away], sample[df][away], atol=1e-8)
            break


def test_derivatives_are_consistent() -> None:
    _check_consistency(Trapezoid(), 0.0, 14.0, order=0)
    _check_consistency(Trapezoid(blend_time=0.4), -1.0, 14.0, order=1)
    _check_consistency(Sine(amplitude=0.2, frequency=0.5, phase=0.3, offset=0.1), 0.0, 5.0, order=2)
    cubic = Table((0.0, 1.0, 2.5, 4.0), (0.0, 0.3, -0.1, 0.2), kind="cubic")
    _check_consistency(cubic, 0.0, 4.0, order=2)  # C² inside the table
    _check_consistency(cubic, -1.0, 5.0, order=1)  # held outside: the acceleration jumps at the two ends
    _check_consistency(Table((0.0, 1.0, 2.5, 4.0), (0.0, 0.3, -0.1, 0.2)), -1.0, 5.0, order=0)
    _check_consistency(ConstantVelocity(1.5, initial=2.0), 0.0, 3.0, order=2)
    assert np.all(Trapezoid().evaluate(np.linspace(0, 14, 101)).acceleration == 0.0)


def test_blended_trapezoid_has_finite_acceleration() -> None:
    tr = Trapezoid(blend_time=0.5)
    a = tr.evaluate(np.linspace(0, 14, 14001)).acceleration
    assert np.max(np.abs(a)) == pytest.approx(0.175 / 0.5)  # Δv / τ during each blend
    # farther than τ/2 from every corner the moving average of a linear piece is that piece: rounding only
    sharp = Trapezoid().evaluate(np.array([2.0, 5.0, 12.5]))
    np.testing.assert_allclose(tr.evaluate(np.array([2.0, 5.0, 12.5])).position, sharp.position, atol=1e-12)


@given(t=st.floats(12.0, 1e4))
def test_profiles_hold_after_their_end(t: float) -> None:
    for prof in (Trapezoid(), Trapezoid(initial=0.1, blend_time=0.2), Table((0.0, 1.0), (0.0, 0.5), kind="cubic")):
        p, v, a = prof.evaluate(np.array([t]))
        end = prof.evaluate(np.array([12.5]))
        assert p[0] == pytest.approx(end.position[0], abs=1e-12) and v[0] == 0.0 and a[0] == 0.0


def test_step_and_reference_trajectory() -> None:
    p, v, a = Step(time=1.0, amplitude=0.2, initial=0.1).evaluate(np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(p, [0.1, 0.3, 0.3])
    assert np.all(v == 0) and np.all(a == 0)
    ref = default_reference(speed=1.2).evaluate(np.array([0.0, 2.0]))
    assert ref.position.shape == (2, 2)
    np.testing.assert_allclose(ref.position[:, 0], [0.0, 2.4])
    np.testing.assert_allclose(ref.velocity, [[1.2, 0.0], [1.2, 0.175]])
    with pytest.raises(ParameterError, match=r"ReferenceTrajectory.steer"):
        ReferenceTrajectory(drive=ConstantVelocity(), steer=0.3)  # type: ignore[arg-type]


def test_invalid_profiles_are_named() -> None:
    with pytest.raises(ParameterError, match=r"Trapezoid.ramp_time = 0.0"):
        Trapezoid(ramp_time=0.0)
    with pytest.raises(ParameterError, match=r"Trapezoid.hold = -1.0"):
        Trapezoid(hold=-1.0)
    with pytest.raises(ParameterError, match=r"strictly increasing"):
        Table((0.0, 0.0, 1.0), (0.0, 1.0, 2.0))
    with pytest.raises(ParameterError, match=r"Sine.amplitude = nan"):
        Sine(amplitude=float("nan"))
