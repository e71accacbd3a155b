"""Errors in variables in the identification (issue 25): the end-averaged windows and the corrected least squares.

Each piece against what it must equal, derived independently: the end-averaged row is the mean of the rows of the
shifted windows (computed one by one); the white-noise variance from third differences (var Δ³ε = 20σ²); the
operator energy against white noise pushed through the same filter; the corrected least squares against the
closed-form attenuation of plain least squares, var(x)/(var(x) + σ_u²).
"""

from __future__ import annotations

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.app.experiments.vehicle_logs import motor_facts
from stablefuzzy.identify import _fit, _window_rows
from stablefuzzy.io.vehicle_log import VehicleLog
from stablefuzzy.log_windows import end_average, error_energy, lowpass, white_variance
from stablefuzzy.plant.effects import Effects

TS = 0.01


def _log(n: int = 1200, seed: int = 0) -> VehicleLog:
    """A smooth, slowly moving steer with a current and a voltage that keep the servo linear (not a plant's:
    the window rows are linear functionals of whatever the columns hold)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * TS
    angle = 0.2 * np.sin(0.7 * t) + 0.05 * np.sin(3.1 * t + 1.0) + 1e-4 * rng.standard_normal(n)
    current = 3.0 * np.sin(1.3 * t) + 0.1 * rng.standard_normal(n)
    volt = 0.5 * np.cos(0.9 * t) + 0.01 * rng.standard_normal(n)
    return VehicleLog(t, angle, np.full(n, 1.0), volt, current)


def test_an_end_averaged_row_is_the_mean_of_the_shifted_windows_rows() -> None:
    log = _log()
    facts = motor_facts(sf.ParameterUncertainty.load().nominal, Effects())
    a, window, m = 0.6, 0.5, 4
    y0, _ = _window_rows(log, facts, a, window, 8.0, ends=0)
    ym, xm = _window_rows(log, facts, a, window, 8.0, ends=m)
    n = round(window / TS)
    # the same windows one by one: the log cut to start at sample n + j (j = −m … m), whose ordinary (ends = 0)
    # window k' is the original's [(k' + 1) n + j, (k' + 2) n + j) — the original's end-averaged row k' + 1, the
    # first one ([0, n) would leave the record with its ends averaged)
    size = log.time.size - n - m - 1
    rows = []
    for j in range(-m, m + 1):
        cut = slice(n + j, n + j + size)
        shifted = VehicleLog(log.time[cut] - log.time[n + j], log.steer_angle[cut], log.drive_speed[cut],
                             log.steer_voltage[cut], log.steer_current[cut])
        rows.append(_window_rows(shifted, facts, a, window, 8.0, ends=0))
    k = min(r[0].size for r in rows)
    mean_y = np.mean([r[0][:k] for r in rows], axis=0)
    mean_x = np.mean([r[1][:k, :3] for r in rows], axis=0)
    assert k >= 20 and ym.size >= k and y0.size > ym.size
    assert np.allclose(ym[:k], mean_y, rtol=0, atol=1e-12 * np.abs(mean_y).max())
    assert np.allclose(xm[:k, :3], mean_x, rtol=0, atol=1e-12 * np.abs(mean_x).max(axis=0))


@pytest.mark.parametrize("sigma", [1e-4, 5e-4, 2e-3])
def test_the_white_variance_is_read_off_third_differences(sigma: float) -> None:
    rng = np.random.default_rng(3)
    t = np.arange(20_000) * TS
    smooth = 0.3 * np.sin(0.5 * t) + 0.1 * np.sin(4.0 * t)
    got = white_variance(smooth + sigma * rng.standard_normal(t.size))
    assert got == pytest.approx(sigma**2, rel=0.05)  # 20 000 samples: the estimate's own spread is ≈ 1.5 %


def test_the_operator_energy_is_the_variance_white_noise_leaves_in_a_window_change() -> None:
    """White noise through gradient(lowpass) and the end average, differenced over windows: its variance is
    σ²·e_ww; through the lowpass alone σ²·e_gg; their covariance σ²·e_wg (0 for the zero-phase filter)."""
    rng = np.random.default_rng(7)
    n_w, ends, cutoff = 20, 10, 4.0
    e_ww, e_wg, e_gg = error_energy(cutoff, TS, n_w, ends)
    eps = rng.standard_normal(200_000)
    low = lowpass(eps, cutoff, TS)
    g = end_average(low, ends)
    w = end_average(np.gradient(low, TS), ends)
    idx = np.arange(1000, eps.size - 1000, 97)  # window starts far apart: nearly independent samples
    dw, dg = w[idx + n_w] - w[idx], g[idx + n_w] - g[idx]
    assert np.var(dw) == pytest.approx(e_ww, rel=0.08)
    assert np.var(dg) == pytest.approx(e_gg, rel=0.08)
    assert abs(e_wg) <= 1e-9 * np.sqrt(e_ww * e_gg)
    assert abs(np.mean(dw * dg)) <= 0.05 * np.sqrt(e_ww * e_gg)


def test_the_corrected_least_squares_removes_the_attenuation_plain_least_squares_has() -> None:
    """y = 2 x + 0.5 z + e, x measured with error of variance σ_u² = var(x)/4: plain least squares converges to
    2·4/5 = 1.6 on x (z uncorrelated), the corrected one to 2."""
    rng = np.random.default_rng(11)
    n = 40_000
    x_true, z = rng.standard_normal(n), rng.standard_normal(n)
    y = 2.0 * x_true + 0.5 * z + 0.1 * rng.standard_normal(n)
    su2 = 0.25
    x = np.column_stack([x_true + np.sqrt(su2) * rng.standard_normal(n), z])
    plain = _fit(y, x, 1, 0.95, block=50, seed=0)
    s_xx = np.zeros_like(x)
    s_xx[:, 0] = su2
    fixed = _fit(y, x, 1, 0.95, block=50, seed=0, noise=(s_xx, np.zeros_like(x)))
    assert plain.beta[0] == pytest.approx(1.6, abs=0.02)
    assert fixed.beta[0] == pytest.approx(2.0, abs=0.03)
    assert fixed.beta[1] == pytest.approx(0.5, abs=0.02)
    lo, hi = fixed.beta[0] - fixed.z * np.sqrt(fixed.cov[0, 0]), fixed.beta[0] + fixed.z * np.sqrt(fixed.cov[0, 0])
    assert lo <= 2.0 <= hi  # its interval holds the truth


def test_a_short_log_falls_back_to_half_second_windows() -> None:
    """30 s of the exciting profile give 28 usable 1-s servo windows, fewer than the 40 four columns need: the
    default takes 0.5-s windows then and identifies the servo; forced to 1 s it names what it cannot identify."""
    from stablefuzzy.app.experiments.vehicle_logs import simulated_logs
    from stablefuzzy.excitation import excitation_reference
    from stablefuzzy.identify import WINDOWS, identify
    from stablefuzzy.plant.effects import MeasurementNoise, Quantisation

    unc = sf.ParameterUncertainty.load()
    ctrl = sf.design_controllers(unc, only=("smc",)).controllers["smc"]
    fx = Effects(quantisation=Quantisation(), noise=MeasurementNoise(), delay=True)
    [log] = simulated_logs(sf.PlantBatch.from_params([unc.nominal]), ctrl, excitation_reference(duration=30.0),
                           t_final=30.0, effects=fx, seed=0)
    facts = motor_facts(unc.nominal, fx)
    assert WINDOWS == (1.0, 0.5)
    forced = identify([log], facts, efficiency=(0.8, 0.8), window=1.0)
    servo = ("steer_motor.resistance", "steer_motor.inductance", "steer_motor.back_emf_constant")
    assert set(servo) <= set(forced.unidentified)
    assert all("windows of 1 s" in forced.estimates[n].reason for n in servo)
    out = identify([log], facts, efficiency=(0.8, 0.8))
    assert not set(servo) & set(out.unidentified) and out.samples["electrical windows"] >= 40
    r = out.estimates["steer_motor.resistance"]
    assert r.low <= unc.nominal.steer_motor.resistance <= r.high


def test_the_steer_row_takes_the_longest_windows_a_log_gives_enough_of() -> None:
    """ROW_WINDOWS: 0.3-s windows where the log gives ≥ 10 per column (60), else 0.2 s. A 30-s log of the exciting
    profile has 46 of 0.3 s (72 of 0.2 s): the default falls back to 0.2 s and identifies the row; forced to 0.3 s
    the same log names the row's parameters as not identified, saying why."""
    from stablefuzzy.app.experiments.vehicle_logs import simulated_logs
    from stablefuzzy.excitation import excitation_reference
    from stablefuzzy.identify import MECHANICAL, ROW_WINDOWS, identify

    unc = sf.ParameterUncertainty.load()
    ctrl = sf.design_controllers(unc, only=("smc",)).controllers["smc"]
    [log] = simulated_logs(sf.PlantBatch.from_params([unc.nominal]), ctrl, excitation_reference(duration=30.0),
                           t_final=30.0, effects=Effects(), seed=0)
    facts = motor_facts(unc.nominal, Effects())
    assert ROW_WINDOWS == (0.3, 0.2)
    forced = identify([log], facts, efficiency=(0.8, 0.8), row_window=0.3)
    assert forced.samples["mechanical"] < 60 and set(MECHANICAL) <= set(forced.unidentified)
    assert all("windows of 0.3 s" in forced.estimates[n].reason for n in MECHANICAL)
    out = identify([log], facts, efficiency=(0.8, 0.8))
    assert out.samples["mechanical"] >= 60
    assert "vehicle.steer_inertia" not in out.unidentified
