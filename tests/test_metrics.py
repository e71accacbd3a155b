"""Metrics on signals with known answers (issue 6 acceptance), batch = loop, and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from stablefuzzy.metrics import (
    STEERING_KEYS,
    energy,
    hf_fraction,
    hold_error,
    hold_error_per_hold,
    iae,
    ise,
    itae,
    max_abs,
    overshoot,
    phase_masks,
    rms,
    saturated_fraction,
    settling_time,
    sign_changes,
    steering_metrics,
    total_variation,
    total_variation_per_second,
)

# Rounding level of sums of ~1e4 terms of order one: np.sum is pairwise, so the relative error is a few ulp · log n.
ROUND = 1e-12


# ---------------------------------------------------------------------------------------------------------- tracking
def test_rms_of_a_sine_over_whole_periods_is_amplitude_over_sqrt2() -> None:
    amplitude, freq = 2.0, 3.0
    t = np.linspace(0.0, 4.0, 4001)  # 12 whole periods, 1000 samples per second
    value = rms(amplitude * np.sin(2 * np.pi * freq * t + 0.3), t)
    # the trapezoid rule on a uniform grid over whole periods is exact for sin² (a trigonometric polynomial of
    # degree 2 ≪ samples per period), so only rounding remains
    assert value == pytest.approx(amplitude / math.sqrt(2), rel=ROUND)


def test_rms_over_a_partial_period_meets_the_trapezoid_error_bound() -> None:
    amplitude, omega, span, dt = 2.0, 2 * np.pi, 3.3, 1e-3
    t = np.arange(round(span / dt) + 1) * dt
    # exact time average of A² sin²(ωt) over [0, T]
    mean_square = amplitude**2 / 2 * (1 - math.sin(2 * omega * span) / (2 * omega * span))
    # trapezoid bound on the mean square: |err| ≤ dt² max|f''| / 12 with f'' = 2A²ω² cos 2ωt; δrms = δms / (2 rms).
    # A sample mean instead of the time average would miss by ~ A²/n ≈ 1e-3 ≫ this bound (≈ 1e-5 on the rms).
    tol = dt**2 * 2 * amplitude**2 * omega**2 / 12 / (2 * math.sqrt(mean_square))
    assert abs(rms(amplitude * np.sin(omega * t), t) - math.sqrt(mean_square)) <= tol


def test_integral_errors_of_piecewise_linear_signals_are_exact() -> None:
    t = np.linspace(0.0, 2.0, 201)
    constant = np.full_like(t, -0.5)
    triangle = 1.0 - np.abs(t - 1.0)  # kink at t = 1, a grid point: |x| is linear between samples
    # trapezoid rule is exact for integrands linear between samples: only rounding (ROUND) remains
    assert iae(constant, t) == pytest.approx(1.0, rel=ROUND)  # 0.5 · 2 s
    assert iae(triangle, t) == pytest.approx(1.0, rel=ROUND)  # area of the unit triangle on a base of 2
    assert itae(constant, t) == pytest.approx(0.5 * 2.0**2 / 2, rel=ROUND)  # ∫ 0.5 t dt over [0, 2]
    assert ise(constant, t) == pytest.approx(0.25 * 2.0, rel=ROUND)
    assert max_abs(triangle) == 1.0  # the sample at t = 1 exactly


def test_itae_counts_time_from_the_first_sample() -> None:
    t = np.linspace(5.0, 7.0, 201)
    # ∫_5^7 (t − 5) · 1 dt = 2, linear integrand → exact up to rounding
    assert itae(np.ones_like(t), t) == pytest.approx(2.0, rel=ROUND)


# -------------------------------------------------------------------------------------------------------------- hold
def test_hold_error_averages_the_last_second_of_each_hold() -> None:
    t = np.linspace(0.0, 8.0, 801)
    e = np.full_like(t, 5.0)  # large everywhere outside the windows, so a wrong window is visible
    w1 = (t > 2.0 - 1e-9) & (t < 3.0 + 1e-9)
    e[w1] = t[w1] - 2.0  # ramps 0 → 1 over the window [2, 3]: mean 0.5 iff both edges are included
    w2 = (t > 5.0 - 1e-9) & (t < 6.0 + 1e-9)
    e[w2] = -0.4
    holds = [(1.0, 3.0), (4.0, 6.0)]
    per = hold_error_per_hold(e, t, holds=holds)
    # 101 samples 0, 0.01, …, 1 have mean 0.5 exactly in exact arithmetic; only rounding remains
    np.testing.assert_allclose(per, [0.5, 0.4], rtol=ROUND)
    assert hold_error(e, t, holds=holds) == pytest.approx(0.45, rel=ROUND)
    # a hold shorter than the window is averaged over all of it: [7, 7.5] holds only samples of e = 5
    assert hold_error(e, t, holds=[(7.0, 7.5)]) == pytest.approx(5.0, rel=ROUND)
    # a half-second window sees only the ramp's upper half 0.5 … 1: mean 0.75
    assert hold_error_per_hold(e, t, holds=holds, window=0.5)[0] == pytest.approx(0.75, rel=ROUND)


def test_hold_error_rejects_holds_outside_the_record() -> None:
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match=r"holds\[0\]"):
        hold_error(np.zeros_like(t), t, holds=[(0.5, 2.0)])
    with pytest.raises(TypeError):
        hold_error(np.zeros_like(t), t, holds=[(0.0, 1.0)], windw=0.5)  # type: ignore[call-arg]


# --------------------------------------------------------------------------------------------------------- transient
ZETA = 0.5
OMEGA_D = math.pi  # damped frequency [rad/s]: the first peak comes 1 s after the step, lobe peaks at whole seconds
OMEGA_N = OMEGA_D / math.sqrt(1 - ZETA**2)
SIGMA = ZETA * OMEGA_N
STEP_AT, HEIGHT = 0.5, 0.35


def second_order_step(t: np.ndarray, step_at: float = STEP_AT) -> np.ndarray:
    """Unit-gain second-order response to a step of HEIGHT at ``step_at``: y = H(1 − e^{−στ} sin(ω_d τ + φ)/√(1−ζ²))."""
    tau = np.maximum(t - step_at, 0.0)
    phi = math.acos(ZETA)
    return HEIGHT * (1 - np.exp(-SIGMA * tau) * np.sin(OMEGA_D * tau + phi) / math.sqrt(1 - ZETA**2))


def analytic_settling_time(band: float) -> float:
    """Last exit of |y − H| = H e^{−στ} |sin(ω_d τ + φ)| / √(1−ζ²) from the band, from the envelope.

    The lobes of |y − H| peak where tan(ω_d τ + φ) = ω_d / σ, i.e. at ω_d τ = kπ, with height H e^{−σ k π/ω_d}; the
    last lobe above the band is k = ⌊ln(H/band) ω_d / (σπ)⌋, and on its falling side (to the zero at
    ω_d τ = (k+1)π − φ) |y − H| decreases strictly, so bisection finds the unique crossing.
    """
    k = math.floor(math.log(HEIGHT / band) * OMEGA_D / (SIGMA * math.pi))
    phi = math.acos(ZETA)
    lo, hi = k * math.pi / OMEGA_D, ((k + 1) * math.pi - phi) / OMEGA_D

    def excess(tau: float) -> float:
        return HEIGHT * math.exp(-SIGMA * tau) * abs(math.sin(OMEGA_D * tau + phi)) / math.sqrt(1 - ZETA**2) - band

    assert excess(lo) > 0 > excess(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def test_overshoot_of_a_second_order_step_is_the_analytic_peak() -> None:
    t = np.linspace(0.0, 5.0, 5001)  # the peak, at t = 1.5 s, is a grid point
    y = second_order_step(t)
    expected = HEIGHT * math.exp(-math.pi * ZETA / math.sqrt(1 - ZETA**2))
    # the sample sits on the peak up to rounding of t (≈ 2e-16 s), where dy/dt = 0: only rounding remains
    assert overshoot(y, t, target=HEIGHT, start=STEP_AT, direction=1) == pytest.approx(expected, rel=ROUND)
    # approached from above (the mirrored, falling step) the same peak is the overshoot
    mirrored = 2 * HEIGHT - y
    assert overshoot(mirrored, t, target=HEIGHT, start=STEP_AT, direction=-1) == pytest.approx(expected, rel=ROUND)
    # direction −1 on the rising response, after its first peak: the undershoot lobe peaking at τ = 2 s (a grid
    # point) with depth H e^{−2σ}
    assert overshoot(y, t, target=HEIGHT, start=STEP_AT + 1.5, direction=-1) == pytest.approx(
        HEIGHT * math.exp(-2 * SIGMA), rel=ROUND
    )


def test_overshoot_between_samples_is_underestimated_within_the_curvature_bound() -> None:
    dt = 1e-2
    t = np.arange(501) * dt
    y = second_order_step(t, step_at=STEP_AT + dt / 2)  # the peak falls midway between two samples
    expected = HEIGHT * math.exp(-SIGMA)
    # |ÿ| ≤ H ω_n² e^{−στ} / √(1−ζ²) near the peak (τ ≥ 1 − dt); the sample is ≤ dt/2 from it: err ≤ ½|ÿ|(dt/2)²
    bound = 0.5 * HEIGHT * OMEGA_N**2 * math.exp(-SIGMA * (1 - dt)) / math.sqrt(1 - ZETA**2) * (dt / 2) ** 2
    got = overshoot(y, t, target=HEIGHT, start=STEP_AT, direction=1)
    assert expected - bound <= got <= expected + 1e-15  # 1e-15: rounding of the sample itself


@pytest.mark.parametrize("band_fraction", [0.02, 0.05, 0.1])
def test_settling_time_of_a_second_order_step_is_within_one_sample_of_the_analytic_value(band_fraction: float) -> None:
    dt = 1e-3
    t = np.arange(6001) * dt
    band = band_fraction * HEIGHT
    expected = analytic_settling_time(band)
    got = settling_time(second_order_step(t), t, target=HEIGHT, start=STEP_AT, band=band)
    # the metric returns the first sample from which the signal stays inside: the true exit lies in the sample
    # period before it, so expected ≤ got ≤ expected + dt (1e-9: rounding of t, ≈ 1e-15 s, with margin)
    assert expected - 1e-9 <= got <= expected + dt + 1e-9


def test_settling_time_is_inf_when_never_settled_and_zero_when_always_inside() -> None:
    t = np.linspace(0.0, 2.0, 201)
    y = second_order_step(t, step_at=0.0)
    # at the last sample (τ = 2 s, a lobe peak) |y − H| = H e^{−2σ} ≈ 0.027 H > 0.02 H: not settled in the record
    assert settling_time(y, t, target=HEIGHT, start=0.0, band=0.02 * HEIGHT) == math.inf
    # from τ = 1 s (the first peak, H e^{−σ} ≈ 0.16 H) on, every lobe is inside a band of 0.5 H
    assert settling_time(y, t, target=HEIGHT, start=1.0, band=0.5 * HEIGHT) == 0.0


def test_transient_options_are_checked() -> None:
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="direction"):
        overshoot(t, t, target=1.0, start=0.0, direction=2)
    with pytest.raises(ValueError, match="band"):
        settling_time(t, t, target=1.0, start=0.0, band=0.0)
    with pytest.raises(TypeError):
        settling_time(t, t, 1.0, 0.0, 0.1)  # type: ignore[misc]  # options are keyword-only


# ----------------------------------------------------------------------------------------------------------- chatter
def test_total_variation_of_a_sawtooth_is_exact() -> None:
    teeth, rise = 7, 4
    u = np.tile(np.arange(rise + 1, dtype=float), teeth)  # 0 1 2 3 4 0 1 2 3 4 …: each tooth rises 4, falls 4
    expected = teeth * rise + (teeth - 1) * rise  # 7 rises, 6 drops between teeth
    assert total_variation(u) == expected  # integers in binary floating point: exact
    t = np.arange(u.size) * 0.25  # dt a power of two: t[-1] exact
    assert total_variation_per_second(u, t) == expected / t[-1]


def test_hf_fraction_of_a_two_tone_signal() -> None:
    fs, span = 200.0, 2.0
    t = np.arange(int(fs * span)) / fs  # whole periods of both tones, endpoint excluded: each tone is one bin
    u = 3.0 + np.sin(2 * np.pi * 1.0 * t) + 0.5 * np.sin(2 * np.pi * 20.0 * t)
    # energy ∝ amplitude²: 0.25 / (1 + 0.25) = 0.2; the DC offset 3 is removed. No leakage → rounding only
    assert hf_fraction(u, t) == pytest.approx(0.2, abs=ROUND)
    assert hf_fraction(u, t, cutoff=0.5) == pytest.approx(1.0, abs=ROUND)
    assert hf_fraction(u, t, cutoff=25.0) == pytest.approx(0.0, abs=ROUND)


def test_hf_fraction_weights_the_nyquist_bin_once() -> None:
    fs = 100.0
    t = np.arange(200) / fs
    a = 0.5
    u = np.sin(2 * np.pi * t) + a * np.cos(np.pi * fs * t)  # second tone: (−1)^k at Nyquist, mean square a²
    # Parseval: mean squares a² and ½ → a² / (a² + ½) = 1/3; a doubled Nyquist bin would give 1/2
    assert hf_fraction(u, t) == pytest.approx(a**2 / (a**2 + 0.5), abs=ROUND)


def test_hf_fraction_of_a_constant_is_zero_and_needs_a_uniform_grid() -> None:
    t = np.linspace(0.0, 1.0, 101)
    assert hf_fraction(np.full_like(t, 0.1), t) == 0.0  # rounding-level fluctuation of 0.1 − mean is no energy
    bent = t.copy()
    bent[50] += 1e-4  # 1 % of a sample period
    with pytest.raises(ValueError, match="uniform"):
        hf_fraction(np.sin(t), bent)


def test_sign_changes_skip_zeros_and_tiny_steps() -> None:
    du = np.array([1.0, 0.0, -1.0, -2.0, 0.0, 0.0, 3.0, -1e-12])
    assert sign_changes(du) == 3.0  # 1→−1, −2→3, 3→−1e-12 (zeros skipped)
    assert sign_changes(du, tol=1e-9) == 2.0  # the −1e-12 step is noise
    alternating = np.diff((-1.0) ** np.arange(10))  # bang-bang chatter: every step reverses
    assert sign_changes(alternating) == alternating.size - 1


# ------------------------------------------------------------------------------------------------------------ effort
def test_energy_of_a_constant() -> None:
    t = np.linspace(0.0, 3.0, 301)
    assert energy(np.full_like(t, 2.0), t) == pytest.approx(12.0, rel=ROUND)  # 2² V² · 3 s, trapezoid exact


def test_saturated_fraction_of_a_clipped_sine() -> None:
    amplitude, limit, periods, n_per = 2.0, 1.5, 10, 1000
    n = periods * n_per
    u = np.clip(amplitude * np.sin(2 * np.pi * np.arange(n) / n_per), -limit, limit)
    expected = 1 - 2 / math.pi * math.asin(limit / amplitude)  # share of the period with |A sin| ≥ L
    # the saturated set is 2 intervals per period; each interval's sample count differs from its length / dt by
    # less than one sample, so |error| ≤ 2 · periods / n
    assert abs(saturated_fraction(u, limit=limit) - expected) <= 2 * periods / n
    assert saturated_fraction(u, limit=10.0) == 0.0


# ------------------------------------------------------------------------------------------------------------ phases
def test_phase_masks_partition_the_record() -> None:
    t = np.arange(1200) * 0.01  # 0 … 11.99 s; several boundaries are inexact in binary (e.g. 3.0000000000000004)
    segments = [("hold0", 0.0, 1.0), ("ramp", 1.0, 3.0), ("hold1", 3.0, 7.0), ("back", 7.0, 9.0),
                ("hold2", 9.0, math.inf)]
    masks = phase_masks(t, segments=segments)
    assert list(masks) == [name for name, _, _ in segments]
    counts = {name: int(m.sum()) for name, m in masks.items()}
    assert counts == {"hold0": 100, "ramp": 200, "hold1": 400, "back": 200, "hold2": 300}  # 1/dt samples per s
    assert np.all(np.sum(list(masks.values()), axis=0) == 1)  # every sample in exactly one phase
    with pytest.raises(ValueError, match="duplicate"):
        phase_masks(t, segments=[("a", 0.0, 1.0), ("a", 1.0, 2.0)])


# ----------------------------------------------------------------------------------------------------- batch = loop
def test_batch_equals_loop() -> None:
    rng = np.random.default_rng(6)
    t = np.arange(500) * 0.01
    x = np.cumsum(rng.normal(size=(4, t.size)), axis=1) * 0.01
    holds = [(1.0, 2.5), (3.0, 4.99)]
    cases = {
        "rms": lambda v: rms(v, t),
        "max_abs": max_abs,
        "iae": lambda v: iae(v, t),
        "ise": lambda v: ise(v, t),
        "itae": lambda v: itae(v, t),
        "hold_error": lambda v: hold_error(v, t, holds=holds),
        "overshoot": lambda v: overshoot(v, t, target=0.0, start=1.0, direction=1, end=4.0),
        "settling_time": lambda v: settling_time(v, t, target=0.0, start=1.0, band=0.05),
        "tv": total_variation,
        "tv_per_s": lambda v: total_variation_per_second(v, t),
        "hf": lambda v: hf_fraction(v, t),
        "energy": lambda v: energy(v, t),
        "saturated": lambda v: saturated_fraction(v, limit=0.1),
        "sign_changes": lambda v: sign_changes(np.diff(v)),
    }
    for name, fn in cases.items():
        batch = fn(x)
        loop = [fn(row) for row in x]
        assert batch.shape == (4,), name
        assert all(isinstance(v, float) for v in loop), name
        # the same row-wise operations; only the summation order inside NumPy may differ: a few ulp
        np.testing.assert_allclose(batch, loop, rtol=1e-13, atol=1e-300, err_msg=name)
    per = hold_error_per_hold(x, t, holds=holds)
    assert per.shape == (4, 2)
    np.testing.assert_allclose(per, [hold_error_per_hold(r, t, holds=holds) for r in x], rtol=1e-13)


# --------------------------------------------------------------------------------------------------------- summary
def test_steering_metrics_known_run() -> None:
    dt = 0.01
    t = np.arange(1200) * dt  # 12 s, whole periods of 1 Hz and 20 Hz (endpoint excluded)
    ref = np.interp(t, [0, 1, 3, 7, 9, 12], [0, 0, 0.35, 0.35, 0, 0])  # the default trapezoid [rad]
    bump_height, bump_at, bump_width = 0.02, 3.5, 0.1
    bump = bump_height * np.exp(-(((t - bump_at) / bump_width) ** 2))  # overshoot after the ramp, peak on grid
    angle = np.stack([ref + bump, ref - 0.01])
    voltage = np.stack([np.sin(2 * np.pi * t) + 0.5 * np.sin(2 * np.pi * 20 * t),
                        np.clip(2 * np.sin(2 * np.pi * t), -1.5, 1.5)])
    out = steering_metrics(t, ref, angle, voltage, holds=[(3.0, 7.0), (9.0, 11.99)], ramps_end=[3.0, 9.0],
                           amplitude=0.35, voltage_limit=1.5)
    assert tuple(out) == STEERING_KEYS
    deg = 180 / math.pi
    band = math.radians(0.5)  # max(0.5°, 2 % of 20° = 0.4°)
    # member 0: the bump is the only error; overshoot = its peak (a grid point), rounding only
    assert out["overshoot_deg"][0] == pytest.approx(bump_height * deg, rel=ROUND)
    assert out["max_error_deg"][0] == pytest.approx(bump_height * deg, rel=ROUND)
    # it leaves the band until bump = band, t = 3.5 + w √ln(h / band); the metric is within one sample after that
    t_exit = bump_at + bump_width * math.sqrt(math.log(bump_height / band)) - 3.0
    assert t_exit <= out["settling_time_s"][0] <= t_exit + dt + 1e-9  # 1e-9: rounding of t
    # over the last second of each hold the bump is ≤ 0.02 e^{−625} rad: the hold error is zero up to rounding
    assert out["hold_error_deg"][0] < 1e-12
    # member 1: a constant lag of 0.01 rad = 0.573° > band: never settles; error metrics closed form
    assert out["rms_error_deg"][1] == pytest.approx(0.01 * deg, rel=ROUND)
    assert out["iae_deg_s"][1] == pytest.approx(0.01 * deg * t[-1], rel=ROUND)
    assert out["hold_error_deg"][1] == pytest.approx(0.01 * deg, rel=ROUND)
    assert out["settling_time_s"][1] == math.inf
    # below the target is beyond it on the return ramp (direction −1): overshoot = the lag
    assert out["overshoot_deg"][1] == pytest.approx(0.01 * deg, rel=ROUND)
    # voltages: two-tone → 0.2 (no leakage, rounding); clipped sine → closed form within 2 intervals/period
    assert out["voltage_hf_fraction"][0] == pytest.approx(0.2, abs=ROUND)
    assert out["saturated_fraction"][0] == 0.0  # the two-tone samples peak at ≈ 1.47 V < 1.5 V
    assert abs(out["saturated_fraction"][1] - (1 - 2 / math.pi * math.asin(0.75))) <= 2 * 12 / t.size
    np.testing.assert_allclose(out["voltage_tv_per_s"], total_variation_per_second(voltage, t), rtol=0)
    np.testing.assert_allclose(out["energy_v2s"], energy(voltage, t), rtol=0)
    single = steering_metrics(t, ref, angle[1], voltage[1], holds=[(3.0, 7.0), (9.0, 11.99)], ramps_end=[3.0, 9.0],
                              amplitude=0.35, voltage_limit=1.5)
    assert all(isinstance(v, float) for v in single.values())
    assert single["rms_error_deg"] == out["rms_error_deg"][1]


def test_steering_metrics_rejects_a_ramp_end_outside_the_holds() -> None:
    t = np.arange(100) * 0.1
    with pytest.raises(ValueError, match=r"ramps_end\[0\]"):
        steering_metrics(t, t, t, t, holds=[(5.0, 9.0)], ramps_end=[2.0], amplitude=1.0, voltage_limit=1.0)


# -------------------------------------------------------------------------------------------------------- properties
signals = arrays(np.float64, st.integers(2, 64), elements=st.floats(-1e3, 1e3, allow_nan=False))


@given(signals)
def test_total_variation_bounds_the_net_change(u: np.ndarray) -> None:
    # triangle inequality; 1e-9 absolute covers rounding of up to 64 differences of magnitude ≤ 2e3
    assert total_variation(u) >= abs(u[-1] - u[0]) - 1e-9


@given(signals)
def test_hf_fraction_is_a_fraction(u: np.ndarray) -> None:
    t = np.arange(u.size) * 0.01
    assert 0.0 <= hf_fraction(u, t, cutoff=10.0) <= 1.0


@given(signals)
def test_rms_never_exceeds_max_abs(u: np.ndarray) -> None:
    t = np.arange(u.size) * 0.01
    # mean square of the trapezoid is a weighted mean of x_k² ≤ max x_k²; 1e-12 relative: rounding of the sum
    assert rms(u, t) <= max_abs(u) * (1 + 1e-12)
