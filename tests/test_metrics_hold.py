"""The settled-window hold error: stationarity check, 'not settled' with its drift, stick–slip hunting.

Synthetic signals with known answers: a constant error (settled, drift 0), a ramp (its rise is the drift), a
stuck error under a ramping command (the integral winding through the stiction), a square-wave hunting cycle
(period and amplitude known), a decaying ring (not hunting).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stablefuzzy.metrics import HOLD_KEYS, hold_analysis, hold_summary, hunting, steering_metrics
from stablefuzzy.metrics.hold import COMMAND_DRIFT_TOL, ERROR_DRIFT_TOL, window_drift

DT = 0.01
T = np.round(np.arange(0.0, 12.0 + DT / 2, DT), 10)
HOLDS = [(3.0, 7.0), (9.0, 12.0)]


def test_window_drift_of_a_line_is_its_rise_and_of_a_constant_zero() -> None:
    t = np.linspace(2.0, 3.0, 101)
    # Least squares on an exact line returns it: rise 0.3 over the window, to rounding (1e-12).
    assert window_drift(0.3 * (t - 2.0) + 5.0, t) == pytest.approx(0.3, abs=1e-12)
    assert window_drift(np.full_like(t, 7.0), t) == pytest.approx(0.0, abs=1e-12)


def test_constant_dead_band_is_settled_with_its_value() -> None:
    e = np.full(T.size, math.radians(0.27))
    a = hold_analysis(e, np.full(T.size, 1.5), T, holds=HOLDS)
    assert a.settled.all() and not a.hunting.any()
    np.testing.assert_allclose(a.error, math.radians(0.27), rtol=1e-12)
    s = hold_summary(a)
    assert s["settled_hold_error_deg"][0] == pytest.approx(0.27, rel=1e-12)
    assert s["hold_settled"][0] == 1.0 and math.isnan(s["hunting_period_s"][0])


def test_a_drifting_error_is_not_settled_and_reports_its_drift() -> None:
    # The error still creeps at 0.2°/s on the first hold: over the 1-s window it changes by 0.2° (> 0.05°).
    e = np.where(T < 7.0, math.radians(0.5) - math.radians(0.2) * (T - 3.0), math.radians(0.1))
    a = hold_analysis(e, np.zeros(T.size), T, holds=HOLDS)
    assert a.settled.tolist() == [[False, True]]
    # The window is 6.00 … 6.99 (half-open at the hold's end): the fitted rise of a line over it is exact.
    assert math.degrees(a.error_drift[0, 0]) == pytest.approx(-0.2 * 0.99, rel=1e-9)
    s = hold_summary(a)
    assert math.isnan(s["settled_hold_error_deg"][0]) and s["hold_settled"][0] == 0.0
    assert s["hold_error_drift_deg"][0] == pytest.approx(0.2 * 0.99, rel=1e-9)


def test_stuck_error_under_a_winding_integral_is_not_settled() -> None:
    """The FP(I+D) case: the steer is stuck (e constant), the integral ramps the command at 0.25 V/s."""
    e = np.full(T.size, math.radians(0.18))
    u = 0.25 * T
    a = hold_analysis(e, u, T, holds=HOLDS)
    assert not a.settled.any()
    assert np.abs(a.error_drift).max() < 1e-12  # the error alone looks settled …
    assert a.command_drift[0, 0] == pytest.approx(0.25 * 0.99, rel=1e-9)  # … the command does not
    assert a.command_drift[0, 0] > COMMAND_DRIFT_TOL


def test_just_inside_and_just_outside_the_error_bound() -> None:
    t = np.linspace(0.0, 2.0, 201)
    for factor, settled in ((0.9, True), (1.1, False)):
        e = factor * ERROR_DRIFT_TOL * t  # rise over the 1-s window [1, 2] = factor · bound
        a = hold_analysis(e, np.zeros_like(t), t, holds=[(0.0, 2.0)])
        assert bool(a.settled[0, 0]) is settled, factor


@pytest.mark.parametrize(("period", "amplitude"), [(0.8, math.radians(0.3)), (1.234, math.radians(0.07))])
def test_square_wave_hunting_gives_its_period_and_amplitude(period: float, amplitude: float) -> None:
    """A stick–slip cycle idealised as a square wave ±A of period P, sampled every 10 ms.

    Reversals are detected at the first sample beyond the threshold, so each is late by less than one sample
    and the mean half-period is within DT of P/2: the period within 2·DT. The levels are sampled exactly, so the
    amplitude is exact (rounding only).
    """
    e = amplitude * np.sign(np.sin(2 * np.pi * (T - 3.0) / period) + 1e-12)
    found, p, a = hunting(e[T >= 3.0], T[T >= 3.0], hysteresis=ERROR_DRIFT_TOL)
    assert found
    assert p == pytest.approx(period, abs=2 * DT)
    assert a == pytest.approx(amplitude, rel=1e-12)
    analysis = hold_analysis(e, np.zeros(T.size), T, holds=HOLDS)
    assert analysis.hunting.all() and not analysis.settled.any()  # hunting is never settled
    s = hold_summary(analysis)
    assert s["hunting"][0] == 1.0 and s["hunting_period_s"][0] == pytest.approx(period, abs=2 * DT)
    assert s["hunting_amplitude_deg"][0] == pytest.approx(math.degrees(amplitude), rel=1e-12)


def test_a_decaying_ring_and_an_oscillation_inside_the_hysteresis_are_not_hunting() -> None:
    t = T[T >= 3.0]
    ring = math.radians(1.0) * np.exp(-(t - 3.0) / 0.3) * np.cos(2 * np.pi * (t - 3.0) / 0.5)
    assert hunting(ring, t, hysteresis=ERROR_DRIFT_TOL)[0] is False
    small = 0.5 * ERROR_DRIFT_TOL * np.sign(np.sin(2 * np.pi * t))
    assert hunting(small, t, hysteresis=ERROR_DRIFT_TOL)[0] is False
    one_overshoot = np.where(t < 4.0, -math.radians(0.2), math.radians(0.05) + 1e-9)
    assert hunting(one_overshoot, t, hysteresis=math.radians(0.04))[0] is False


def test_steering_metrics_carry_the_hold_keys() -> None:
    ref = np.interp(T, [0, 1, 3, 7, 9, 12], [0, 0, 0.35, 0.35, 0, 0])
    angle = ref - math.radians(0.2)  # a constant 0.2° lag: settled everywhere
    m = steering_metrics(T, ref, angle, np.ones(T.size), holds=HOLDS, ramps_end=[3.0, 9.0], amplitude=0.35,
                         voltage_limit=10.0)
    assert set(HOLD_KEYS) <= set(m)
    assert m["settled_hold_error_deg"] == pytest.approx(0.2, rel=1e-9) and m["hold_settled"] == 1.0
    assert m["hunting"] == 0.0


def test_hold_analysis_checks_its_arguments() -> None:
    e = np.zeros(T.size)
    with pytest.raises(ValueError, match="command"):
        hold_analysis(e, np.zeros(T.size - 1), T, holds=HOLDS)
    with pytest.raises(ValueError, match="window"):
        hold_analysis(e, e, T, holds=HOLDS, window=0.0)
    with pytest.raises(ValueError, match=r"holds\[0\]"):
        hold_analysis(e, e, T, holds=[(3.0, 13.0)])
    with pytest.raises(ValueError, match="hysteresis"):
        hunting(e, T, hysteresis=0.0)
