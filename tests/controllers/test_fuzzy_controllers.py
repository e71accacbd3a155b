"""Fuzzy SMC, fuzzy PD, fuzzy P(I+D), the three-input fuzzy PID, and the PID tuning: properties with numbers.

The fuzzy laws are the default design's (session fixture ``suite``); the three-input comparison uses a 7 × 7
Table-1 law built here (a 7-term synthesis would cost ≈ 7 s and the comparison holds for any Table-1 law).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, three_input_law
from stablefuzzy.controllers.pid import tune_pid
from stablefuzzy.controllers.steer import SteerController, SteerState
from stablefuzzy.controllers.wiring import PI_D
from stablefuzzy.fuzzy.partitions import STANDARD_TERM_NAMES, dense_partition, partition_from_centres
from stablefuzzy.fuzzy.rules import diagonal_rule_table, rules_from_table
from stablefuzzy.fuzzy.system import FuzzySystem
from stablefuzzy.plant import ParameterUncertainty
from stablefuzzy.plant.agv import STEER
from stablefuzzy.references import Reference
from stablefuzzy.suite import ControllerSuite

# The exact centroid is a ratio of closed-form integrals; rounding ≈ 1e-15 of the output scale. 1e-12 of the
# scale separates rounding from any modelling difference by three orders of magnitude.
ROUND = 1e-12


# ------------------------------------------------------------------------------------------------ fuzzy SMC
def _fsmc(suite: ControllerSuite) -> FuzzySMCLaw:
    return suite.controllers["fsmc"].law


def test_fsmc_is_odd_on_a_dense_grid(suite: ControllerSuite) -> None:
    law = _fsmc(suite)
    s = np.linspace(-1.5, 1.5, 30001) * law.input_scale  # beyond ±N the input saturates
    tau = law.torque(s)
    np.testing.assert_allclose(law.torque(-s), -tau, rtol=0, atol=ROUND * law.output_scale)
    # It has the sign of s̄ (eq. (12) demands the sign of τ_smc) and saturates at ±G beyond ±N.
    assert np.all(np.sign(tau[np.abs(s) > 1e-9]) == np.sign(s[np.abs(s) > 1e-9]))
    beyond = np.abs(s) >= law.input_scale
    np.testing.assert_allclose(np.abs(tau[beyond]), law.torque(law.input_scale), rtol=ROUND)


@given(s=st.floats(-2.0, 2.0))
def test_fsmc_is_odd_property(suite: ControllerSuite, s: float) -> None:
    law = _fsmc(suite)
    assert float(law.torque(-s)) == pytest.approx(-float(law.torque(s)), abs=ROUND * law.output_scale)


def _uniform_output_fsmc(suite: ControllerSuite) -> FuzzySMCLaw:
    """The synthesised FSMC's input partition and rules, with 9 uniform (symmetric) output triangles."""
    law = _fsmc(suite)
    uniform = dense_partition("tau", 9, (-1.0, 1.0))
    return FuzzySMCLaw(system=dataclasses.replace(law.system, outputs=(uniform,)), input_scale=law.input_scale,
        output_scale=law.output_scale)


def test_fsmc_inference_monotone_with_symmetric_output_terms(suite: ControllerSuite) -> None:
    """Control case: min–max–centroid on one input is monotone when the output triangles are symmetric."""
    law = _uniform_output_fsmc(suite)
    tau = law.torque(np.linspace(-1.2, 1.2, 24001))
    assert np.diff(tau).min() >= -ROUND * law.output_scale


@given(s=st.floats(-1.2, 1.2), h=st.floats(1e-6, 0.5))
def test_fsmc_inference_monotone_property(suite: ControllerSuite, s: float, h: float) -> None:
    law = _uniform_output_fsmc(suite)
    assert float(law.torque(s + h)) >= float(law.torque(s)) - ROUND * law.output_scale


@pytest.mark.xfail(strict=False, reason="known limit of the synthesis: it constrains eq. (12) and the output-centre "
                   "gaps (≥ 10 % of the largest), not monotonicity; on the issue-21 design (domain 0.9 rad/s) the "
                   "centres crowd at the floor near ±1 and the centroid dips by ≈ 1e-3 N·m (6e-6 of G) near "
                   "s̄ = 0.53 rad/s")
def test_synthesised_fsmc_is_monotone(suite: ControllerSuite) -> None:
    law = _fsmc(suite)
    tau = law.torque(np.linspace(-1.2, 1.2, 24001) * law.input_scale)
    assert np.diff(tau).min() >= -ROUND * law.output_scale


# ------------------------------------------------------------------------------------------------- fuzzy PD
def _antidiagonal_spread(law: FuzzyPDLaw, n: int = 401) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ŝ of each anti-diagonal x₁ + x₂ = ŝ of an n × n grid on [−1, 1]², and max, min of τ/G along it."""
    g = np.linspace(-1.0, 1.0, n)
    x1, x2 = np.meshgrid(g, g, indexing="ij")
    tau = law.torque(np.column_stack([x1.ravel(), x2.ravel()])).reshape(n, n) / law.output_scale
    k = np.add.outer(np.arange(n), np.arange(n)).ravel()  # i + j indexes the anti-diagonal: ŝ = −2 + 2k/(n−1)
    hi, lo = np.full(2 * n - 1, -np.inf), np.full(2 * n - 1, np.inf)
    np.maximum.at(hi, k, tau.ravel())
    np.minimum.at(lo, k, tau.ravel())
    return np.linspace(-2.0, 2.0, 2 * n - 1), hi, lo


def test_fpd_is_close_to_a_function_of_s_hat(suite: ControllerSuite) -> None:
    """Spread of τ along the anti-diagonals ê̇ + ê = ŝ, relative to the output scale G (report numbers).

    Measured on a 401² grid (an 801² grid changes the maximum by 4e-5): max spread 0.240 G
    (0.316 before the synthesis kept a 10 % floor on the output-centre gaps)
    (between the PS and PM peaks), mean 0.075 G. For comparison a function of ê̇ alone would spread over the
    whole output range along these lines, and the same Table-1 system with 9 uniform (symmetric) output
    triangles spreads 0.137 G: min–max–centroid inference on a diagonal table is only near-linear (notes
    sec. 4), and the synthesised output centres raise that ripple by about 75 %.
    """
    law = suite.controllers["fpd"].law
    s_hat, hi, lo = _antidiagonal_spread(law)
    spread = hi - lo
    # 0.240 measured; the bound leaves 4 % for grid placement and round-off, not for a different design.
    assert spread.max() == pytest.approx(0.240, abs=0.01)
    assert 0.25 < abs(s_hat[spread.argmax()]) < 0.9  # between the PS (0.25) and PL (0.75) peaks of ŝ
    assert spread.mean() == pytest.approx(0.0747, abs=0.005)
    # Much closer to a function of ŝ than to a function of one input: along lines of constant ê̇ it spans ≈ 2 G.
    g = np.linspace(-1.0, 1.0, 201)
    line = law.torque(np.column_stack([np.zeros_like(g), g])) / law.output_scale
    assert line.max() - line.min() > 1.9
    # Ripple of the engine itself: uniform output triangles.
    uniform = dense_partition("tau", 9, (-1.0, 1.0))
    plain = FuzzyPDLaw(system=dataclasses.replace(law.system, outputs=(uniform,)), input_scale=law.input_scale,
        output_scale=1.0)
    _, hi_u, lo_u = _antidiagonal_spread(plain)
    assert (hi_u - lo_u).max() == pytest.approx(0.137, abs=0.005)
    # Where eq. (14) binds: on an anti-diagonal beyond the first peak the output varies by up to 1.72× — the
    # certificate needs G·min ≥ (1 + margin)|τ_smc|, so elsewhere on that line the FPD gives up to 1.72× more.
    outer = s_hat >= 0.25
    assert (hi[outer] / lo[outer]).max() == pytest.approx(1.715, abs=0.02)


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason=(
        "known limit of the synthesis: it constrains eq. (14) and the output-centre gaps (≥ 10 % of the largest), "
        "not monotonicity; with the synthesised output centres the FPD output still dips along some lines of "
        "constant ê̇ while ê increases (the FSMC is monotone since the gap floor)"
    ),
)
def test_synthesised_fpd_is_monotone_in_each_input(suite: ControllerSuite) -> None:
    law = suite.controllers["fpd"].law
    g = np.linspace(-1.0, 1.0, 201)
    x1, x2 = np.meshgrid(g, g, indexing="ij")
    tau = law.torque(np.column_stack([x1.ravel(), x2.ravel()])).reshape(201, 201)
    assert np.diff(tau, axis=0).min() >= -ROUND * law.output_scale
    assert np.diff(tau, axis=1).min() >= -ROUND * law.output_scale


# ---------------------------------------------------------------------------------------- fuzzy P(I+D)
def _measure(omega: float = 0.0) -> Measurement:
    return Measurement(np.array([[0.0, 0.0]]), np.array([[1.0, omega]]))


def _hold(angle: float) -> Reference:
    return Reference(np.array([[0.0, angle]]), np.array([[1.0, 0.0]]), np.zeros((1, 2)))


def test_fpid_integral_frozen_under_sustained_saturation(suite: ControllerSuite) -> None:
    """A steer held 20° off for 10 s (1000 steps): the command sits at +10 V and the integral does not move."""
    ctrl = suite.controllers["fpid"]
    limit = ctrl.actuator.motor.command_limit
    state = ctrl.reset(1)
    y, r = _measure(), _hold(0.35)  # ê = λe/N_s = 5·0.35/1.6 = 1.09: beyond the input range
    for k in range(1000):
        u, state = ctrl.step(state, 0.01 * k, y, r)
        assert u[0, STEER] == limit
        assert state.integral[0] == 0.0  # conditional integration: frozen, not merely bounded
        assert abs(ctrl.integral_gain * state.integral[0]) <= 1.0
    # Recovery: the error reverses (−0.02 rad) and the very next command reverses too (no wind-up delay).
    u, state = ctrl.step(state, 10.0, y, _hold(-0.02))
    assert u[0, STEER] < -1.0  # measured −1.73 V
    # Contrast (the test can fail): an integral wound up to its clamp kᵢ∫ê = 1 would still command forward torque.
    e_hat = ctrl.lambda_ * -0.02 / ctrl.law.input_scale
    assert ctrl.law.torque(np.array([[e_hat, 1.0]]))[0] > 0


def test_fpid_integral_clamped_without_saturation(suite: ControllerSuite) -> None:
    """Output below the limit while the integral keeps growing: the clamp |kᵢ∫ê| ≤ 1 (the input range) stops it."""
    ctrl = suite.controllers["fpid"]
    # e = 0.02 rad (ê = 0.0625) while the steer moves away at 1.3 rad/s (ê̇ = −0.8125): the command stays below
    # the limit (measured ≤ 9.53 V). (1.3, not 1 rad/s: since issue 11 the P(I+D) is synthesised against its own,
    # larger K₁ with its margin proven, and from 1 to 1.2 rad/s its command reaches the limit.)
    y, r = _measure(omega=1.3), _hold(0.02)
    state = ctrl.reset(1)
    integral = []
    for k in range(2500):
        u, state = ctrl.step(state, 0.01 * k, y, r)
        assert abs(u[0, STEER]) < ctrl.actuator.motor.command_limit
        integral.append(state.integral[0])
    ki_int = ctrl.integral_gain * np.array(integral)
    assert np.all(np.abs(ki_int) <= 1.0)
    # ∫ê grows by ê·Ts = 6.25e-4 per step and reaches the clamp after 1600 steps, then stays there exactly.
    assert ki_int[1598] < 1.0
    np.testing.assert_array_equal(ki_int[1600:], 1.0)
    # A state beyond the clamp (e.g. handed over from elsewhere) is brought back to it in one step.
    over = SteerState(np.array([5.0]), ctrl.drive.reset(1))
    _, after = ctrl.step(over, 0.0, y, r)
    assert ctrl.integral_gain * after.integral[0] == 1.0


# ------------------------------------------------------------------------------------- three-input system
def _table1_law(n: int = 7) -> FuzzyPDLaw:
    names = STANDARD_TERM_NAMES[n]
    in1 = dense_partition("e", n, (-1.0, 1.0), names=names)
    in2 = dense_partition("edot_plus_integral", n, (-1.0, 1.0), names=names)
    out = partition_from_centres("tau", [-1.0, -0.9, -0.6, 0.0, 0.6, 0.9, 1.0], range=(-1.0, 1.0), names=names)
    system = FuzzySystem((in1, in2), (out,), rules_from_table(diagonal_rule_table(n)), name="fpid7")
    return FuzzyPDLaw(system=system, input_scale=1.2, output_scale=330.0)


def test_three_input_system_structure_and_slices() -> None:
    """τ₃(ê, ê̇, kᵢ∫ê) against the 7 × 7 P(I+D) law τ₂(x₁ = ê, x₂) it is compared with.

    With strong triangular partitions the Z term is the only one firing at 0, with membership 1. So on the
    slice kᵢ∫ê = 0 only rules (i, j, Z) fire, with strength min(μᵢ, μⱼ, 1) and consequent
    clamp(i + j + c − 2c) = clamp(i + j − c): exactly the rules of τ₂(ê, ê̇). Likewise on ê̇ = 0 against
    τ₂(ê, kᵢ∫ê). The line ê̇ = ∫ = 0 is on both. Off those slices they differ (measured: up to 0.88 G).
    """
    law = _table1_law()
    s3 = three_input_law(law).system
    assert len(s3.rules) == 7**3 == 343
    assert s3.uses_rule_grid and s3.is_exact  # only the ≤ 2³ active combinations are visited
    g = np.linspace(-1.0, 1.0, 121)
    a, b = (m.ravel() for m in np.meshgrid(g, g, indexing="ij"))
    zero = np.zeros_like(a)
    two = law.system.evaluate(np.column_stack([a, b]))[:, 0]
    # Same fired rules, strengths and consequents → the same closed-form centroid, to rounding.
    np.testing.assert_allclose(s3.evaluate(np.column_stack([a, b, zero]))[:, 0], two, atol=ROUND)
    np.testing.assert_allclose(s3.evaluate(np.column_stack([a, zero, b]))[:, 0], two, atol=ROUND)
    line = s3.evaluate(np.column_stack([g, np.zeros_like(g), np.zeros_like(g)]))[:, 0]
    np.testing.assert_allclose(line, law.system.evaluate(np.column_stack([g, np.zeros_like(g)]))[:, 0], atol=ROUND)
    # Not vacuous: at generic points τ₃(x₁, x₂, x₃) ≠ τ₂(x₁, x₂ + x₃) (the clamp and min act per input).
    x = np.random.default_rng(5).uniform(-1.0, 1.0, (4000, 3))
    sum_law = law.system.evaluate(np.column_stack([x[:, 0], np.clip(x[:, 1] + x[:, 2], -1.0, 1.0)]))[:, 0]
    assert np.abs(s3.evaluate(x)[:, 0] - sum_law).max() > 0.3  # 0.88 measured; 0.3 is far above rounding


def test_three_input_controller_matches_fpid_at_zero_integral(uncertainty: ParameterUncertainty) -> None:
    plant = uncertainty.nominal
    law = _table1_law()
    act, drive = SteerMotorInverse(plant.steer_motor), SpeedLoop.from_plant(plant, 1.0, control_period=0.01)
    pid3 = SteerController(law=three_input_law(law), lambda_=5.0, integral_gain=1.0, actuator=act, drive=drive)
    fpid = SteerController(law=law.rewired(PI_D), lambda_=5.0, integral_gain=1.0, actuator=act, drive=drive)
    assert len(pid3.law.system.rules) == 343 and len(law.system.rules) == 49
    rng = np.random.default_rng(8)
    n = 300
    y = Measurement(
        np.column_stack([np.zeros(n), rng.uniform(-0.2, 0.2, n)]),
        np.column_stack([np.ones(n), rng.uniform(-0.5, 0.5, n)]),
    )
    r = Reference(np.array([[0.0, 0.1]]), np.array([[1.0, 0.175]]), np.zeros((1, 2)))
    u3, _ = pid3.step(pid3.reset(n), 0.0, y, r)
    u2, _ = fpid.step(fpid.reset(n), 0.0, y, r)
    np.testing.assert_allclose(u3, u2, rtol=0, atol=1e-12)  # same torque through the same inverse motor [V]


# ------------------------------------------------------------------------------------------------ PID tuning
def _servo(uncertainty: ParameterUncertainty) -> tuple[float, float, float]:
    """(k_u [N·m/V], k_ω [N·m·s/rad], Mω [kg·m²]) of the linearised steer channel, from the motor by hand."""
    p = uncertainty.nominal
    m = p.steer_motor
    k_u = m.efficiency * m.gear_ratio * m.torque_constant * m.amplifier_gain / m.resistance
    k_w = m.efficiency * m.gear_ratio**2 * m.torque_constant * m.back_emf_constant / m.resistance
    return k_u, k_w, p.vehicle.steer_inertia


def _multiple_root(coeffs: np.ndarray, root: float, multiplicity: int) -> None:
    """p and its first multiplicity−1 derivatives vanish at the root (relative to the size of p's terms).

    A triple root computed by np.roots is only ≈ eps^(1/3) ≈ 6e-6 accurate, so the roots are checked this way.
    """
    scale = np.polyval(np.abs(coeffs), abs(root))
    for k in range(multiplicity):
        assert abs(np.polyval(np.polyder(coeffs, k), root)) <= 1e-9 * scale


@pytest.mark.parametrize("bandwidth", [4.0, 8.0, 12.0])
def test_pid_closed_loop_poles(uncertainty: ParameterUncertainty, bandwidth: float) -> None:
    """Mω γ̈ = k_u u − k_ω ω, u = kp e + ki∫e − kd ω: Mω s³ + (k_ω + k_u kd) s² + k_u kp s + k_u ki = Mω (s + ω_c)³."""
    k_u, k_w, mw = _servo(uncertainty)
    assert (k_u, k_w) == (pytest.approx(25.6, rel=1e-12), pytest.approx(55.5733, rel=1e-5))
    drive = SpeedLoop.from_plant(uncertainty.nominal, 1.0, control_period=0.01)
    c = tune_pid(uncertainty.nominal, "PID", drive=drive, bandwidth=bandwidth)
    char = np.array([mw, k_w + k_u * c.kd, k_u * c.kp, k_u * c.ki])
    np.testing.assert_allclose(char, mw * np.poly([-bandwidth] * 3), rtol=1e-12)  # three products, rounding
    _multiple_root(char, -bandwidth, 3)


@pytest.mark.parametrize("damping", [1.0, 0.7])
def test_pd_and_pi_closed_loop_poles(uncertainty: ParameterUncertainty, damping: float) -> None:
    k_u, k_w, mw = _servo(uncertainty)
    drive = SpeedLoop.from_plant(uncertainty.nominal, 1.0, control_period=0.01)
    wc = 8.0
    pd = tune_pid(uncertainty.nominal, "PD", drive=drive, bandwidth=wc, damping=damping)
    char = np.array([mw, k_w + k_u * pd.kd, k_u * pd.kp])
    np.testing.assert_allclose(char, mw * np.array([1.0, 2 * damping * wc, wc * wc]), rtol=1e-12)
    if damping == 1.0:
        _multiple_root(char, -wc, 2)
    else:  # simple complex pair: np.roots is accurate to rounding
        designed = -damping * wc + 1j * wc * np.sqrt(1 - damping**2) * np.array([1, -1])
        np.testing.assert_allclose(np.sort_complex(np.roots(char)), np.sort_complex(designed), rtol=1e-9)
    # PI: no derivative to move the s² coefficient, so the triple pole sits at p = k_ω/(3Mω) = 3.70 rad/s.
    pi = tune_pid(uncertainty.nominal, "PI", drive=drive)
    p = k_w / (3 * mw)
    _multiple_root(np.array([mw, k_w, k_u * pi.kp, k_u * pi.ki]), -p, 3)
    # Too low a bandwidth for the motor's own damping: kd would be negative and is set to 0 (docstring).
    assert tune_pid(uncertainty.nominal, "PD", drive=drive, bandwidth=4.0).kd == 0.0
