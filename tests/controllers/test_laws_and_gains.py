"""The SMC switching law (eq. (9)) and its gains K₁, K₂ from the uncertainty bounds (eq. (8)), by hand.

The hand computations follow the formula of the :mod:`stablefuzzy.controllers.gains` docstring,

    K₁ = (Σⱼ W̄ⱼ ψ̄ⱼ + d̄ + δ + ē_emf) / ρ_min,   K₂ = Σⱼ (bound of |Ṁ_sj|)/2,

on boxes that perturb a single parameter, so that every ψ̄ⱼ, ρ_min and ē_emf can be written down from the
nominal values of ``agv_default.toml``. Relative tolerance 1e-12: the code and the hand computation add the
same ≈ 8 terms of size ≤ 100 N·m in a different order, rounding ≈ 1e-15.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse
from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.controllers.steer import SteerController, computed_torque
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import ParameterBound, ParameterUncertainty
from stablefuzzy.plant.agv import N_STATE, OMEGA, STEER, V, inertia_matrix
from stablefuzzy.plant.effects import Disturbance, Effects
from stablefuzzy.references import Reference

REL = 1e-12  # hand sum vs code sum of the same terms, see the module docstring
LAMBDA = 5.0
DELTA = 2.0
#: The envelope of the hand values: issue 11's default (|ω_d − ω| ≤ 0.5 rad/s; the default is now 0.4, issue 21).
ENV = OperatingEnvelope(steer_rate_error_max=0.5)


# ---------------------------------------------------------------------------------------------- switching law
def test_switching_law_torque_numbers() -> None:
    law = SwitchingLaw(k1=40.0, k2=3.0, boundary_layer=0.4)
    # Outside the layer |τ| = K₁ + K₂|s̄| with the sign of s̄ (= opposite to s): 40 + 3·1 = 43, −(40 + 3·2) = −46.
    s_bar = np.array([1.0, -2.0, 0.4, -0.4])
    np.testing.assert_allclose(law.torque(s_bar), [43.0, -46.0, 41.2, -41.2], rtol=1e-15)
    # Inside: (s̄/Φ)(K₁ + K₂|s̄|): 0.5·40.6 = 20.3 and −0.25·40.3 = −10.075.
    np.testing.assert_allclose(law.torque([0.2, -0.1]), [20.3, -10.075], rtol=1e-15)
    assert law.torque(0.0) == 0.0
    # K₂ = 0 (the default model): exactly linear inside, K₁ s̄/Φ, and K₁ outside.
    flat = SwitchingLaw(k1=40.0, k2=0.0, boundary_layer=0.4)
    inside = np.linspace(-0.4, 0.4, 81)
    np.testing.assert_allclose(flat.torque(inside), 100.0 * inside, rtol=1e-15, atol=1e-13)
    np.testing.assert_array_equal(flat.torque([0.41, 3.0, -0.5]), [40.0, 40.0, -40.0])


@given(
    k1=st.floats(1.0, 200.0),
    k2=st.floats(0.0, 50.0),
    phi=st.floats(0.01, 2.0),
    s_bar=st.floats(-5.0, 5.0),
)
def test_switching_law_torque_property(k1: float, k2: float, phi: float, s_bar: float) -> None:
    law = SwitchingLaw(k1=k1, k2=k2, boundary_layer=phi)
    tau = float(law.torque(s_bar))
    assert np.sign(tau) == np.sign(s_bar)  # the sign of s̄ = −s (eq. (9): opposite to s)
    magnitude = k1 + k2 * abs(s_bar)
    expected = magnitude if abs(s_bar) >= phi else magnitude * abs(s_bar) / phi
    assert abs(tau) == pytest.approx(expected, rel=1e-14)  # one product and one sum
    assert float(law.torque(-s_bar)) == -tau  # odd, exactly (clip and abs are symmetric)


def _smc(law: SwitchingLaw, uncertainty: ParameterUncertainty) -> SteerController:
    plant = uncertainty.nominal
    drive = SpeedLoop.from_plant(plant, 1.0, control_period=0.01)
    return SteerController(law=law, lambda_=LAMBDA, actuator=SteerMotorInverse(plant.steer_motor), drive=drive)


def test_smc_controller_torque_opposes_s(uncertainty: ParameterUncertainty) -> None:
    """Through the controller: τ has the sign of −s, s = (ω − ω_d) + λ(γ − γ_d) of eq. (5)."""
    law = SwitchingLaw(k1=40.0, k2=3.0, boundary_layer=0.4)
    smc = _smc(law, uncertainty)
    rng = np.random.default_rng(11)
    n = 400
    gamma, omega = rng.uniform(-0.3, 0.3, n), rng.uniform(-0.8, 0.8, n)
    y = Measurement(np.column_stack([np.zeros(n), gamma]), np.column_stack([np.ones(n), omega]))
    r = Reference(np.array([[0.0, 0.1]]), np.array([[1.0, 0.175]]), np.zeros((1, 2)))
    s = (omega - 0.175) + LAMBDA * (gamma - 0.1)
    tau = smc.steer_torque(y, r)
    np.testing.assert_array_equal(np.sign(tau), -np.sign(s))
    out = np.abs(s) > law.boundary_layer
    assert out.sum() > n // 2  # the sample is mostly outside the layer, where the magnitude is checked
    np.testing.assert_allclose(np.abs(tau[out]), 40.0 + 3.0 * np.abs(s[out]), rtol=1e-14)
    # At rest (ω = 0) the inverse motor's voltage has the torque's sign (no back-EMF term).
    y0 = Measurement(y.position, np.column_stack([np.ones(n), np.zeros(n)]))
    u, _ = smc.step(smc.reset(n), 0.0, y0, r)
    np.testing.assert_array_equal(np.sign(u[:, STEER]), np.sign(smc.steer_torque(y0, r)))


def test_inverse_inverts_switching_law_torque() -> None:
    for law in (SwitchingLaw(k1=40.0, k2=3.0, boundary_layer=0.4), SwitchingLaw(k1=91.8, k2=0.0, boundary_layer=0.4)):
        top = law.k1 + law.k2 * 2.0
        torque = np.linspace(0.0, top, 1001)
        s = law.inverse(torque)
        # τ(τ⁻¹(t)) = t: a square root and a division, rounding ≈ 1e-15 of the torque scale.
        np.testing.assert_allclose(law.torque(s), torque, rtol=1e-12, atol=1e-12 * top)
        # τ⁻¹(τ(s̄)) = |s̄| where τ is strictly increasing: everywhere for K₂ > 0, inside the layer for K₂ = 0.
        s_grid = np.linspace(0.0, 2.0 if law.k2 > 0 else law.boundary_layer, 1001)
        np.testing.assert_allclose(law.inverse(law.torque(s_grid)), s_grid, rtol=1e-10, atol=1e-12)
    flat = SwitchingLaw(k1=40.0, k2=0.0, boundary_layer=0.4)
    # K₂ = 0: torque K₁ is first reached at s̄ = Φ, anything above it never.
    np.testing.assert_array_equal(flat.inverse([0.0, 20.0, 40.0, 40.5]), [0.0, 0.2, 0.4, math.inf])


@given(k1=st.floats(1.0, 200.0), k2=st.floats(0.01, 50.0), phi=st.floats(0.01, 2.0), frac=st.floats(0.0, 3.0))
def test_inverse_property(k1: float, k2: float, phi: float, frac: float) -> None:
    law = SwitchingLaw(k1=k1, k2=k2, boundary_layer=phi)
    t = frac * (k1 + k2 * phi)  # below, at and beyond the layer's edge torque
    s = float(law.inverse(t))
    assert s >= 0
    assert float(law.torque(s)) == pytest.approx(t, rel=1e-9, abs=1e-9 * k1)  # quadratic root


# ------------------------------------------------------------------------------------------------------ gains
def _constant_inertia(uncertainty: ParameterUncertainty) -> ParameterUncertainty:
    """The box on the nominal plant without the linkage's inertia shape (steer_wheel_share 0: Mω constant)."""
    return ParameterUncertainty(uncertainty.nominal.with_values({"vehicle.steer_wheel_share": 0.0}),
                                dict(uncertainty.bounds))


def _one(uncertainty: ParameterUncertainty, name: str, low: float, high: float) -> ParameterUncertainty:
    """One uncertain parameter, on the constant-inertia nominal (the linkage terms: test_k1_k2_of_the_linkage)."""
    nominal = uncertainty.nominal.with_values({"vehicle.steer_wheel_share": 0.0})
    return ParameterUncertainty(nominal, {name: ParameterBound(low, high, "test")})


def test_k1_steer_inertia_only(uncertainty: ParameterUncertainty) -> None:
    veh = uncertainty.nominal.vehicle
    assert (veh.steer_inertia, veh.coupling_inertia, veh.cs1, veh.cs2) == (5.0, 2.0, 0.1, 2.0)
    box = _one(uncertainty, "vehicle.steer_inertia", 4.0, 7.5)  # Mω −20 % … +50 %
    # |u_s| = |γ̈_d + λ(ω_d − ω)| ≤ 0.5 + 5·0.5 = 3 rad/s²
    u_s = ENV.steer_accel_ref_max + LAMBDA * ENV.steer_rate_error_max
    assert u_s == 3.0
    # With computed torque only ψ̄_Mω = max|Mω − 5| = 2.5 is non-zero; motor exact, ρ_min = 1, ē_emf = 0. The
    # friction is exact too, yet it enters: in the stick band (|ω| < 0.05) the plant's friction opposes the push at
    # its full 15 N·m whatever the sign of ω, while the estimate 15·sat(ω/0.05) may push the other way (issue 21).
    ct = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA)
    assert ct.k1 == pytest.approx(u_s * 2.5 + 2 * veh.steer_friction_rolling + DELTA, rel=REL)
    assert ct.k1 == pytest.approx(39.5, rel=REL)
    assert ct.terms["inertia Mω·u"] == pytest.approx(7.5, rel=REL)
    assert ct.terms["rho_min"] == 1.0 and ct.terms["back-EMF mismatch / ρ"] == 0.0
    # Without computed torque ψ̄ⱼ = |Ωⱼ|, max over the box for Mω: W̄ψ̄ = |v̇|N + |u_s|Mω_max + ω²Cs1 + vωCs2 + τsf.
    # The standstill friction does not enter: b(v) = 0 for v ≥ speed_min = 0.5 m/s = the blend speed.
    hand = (
        ENV.drive_accel_max * veh.coupling_inertia  # 1·2
        + u_s * 7.5  # 3·7.5
        + ENV.steer_rate_max**2 * veh.cs1  # 1·0.1
        + ENV.speed_max * ENV.steer_rate_max * veh.cs2  # 1.5·1·2
        + veh.steer_friction_rolling  # 15
        + DELTA
    )
    no_ct = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    assert no_ct.k1 == pytest.approx(hand, rel=REL)
    assert no_ct.k1 == pytest.approx(44.6, rel=REL)
    assert no_ct.k2 == ct.k2 == 0.0


def test_k1_standstill_friction_blend(uncertainty: ParameterUncertainty) -> None:
    """An envelope reaching below the blend speed weights in the standstill friction (50 N·m)."""
    veh = uncertainty.nominal.vehicle
    env = OperatingEnvelope(speed_min=0.2, steer_rate_error_max=0.5)
    box = _one(uncertainty, "vehicle.steer_inertia", 4.0, 7.5)
    b = (1 - (0.2 / veh.friction_blend_speed) ** 2) ** 2  # (1 − 0.16)² = 0.7056
    friction = max(veh.steer_friction_rolling, veh.steer_friction_rolling * (1 - b) + veh.steer_friction_standstill * b)
    assert friction == pytest.approx(39.696, rel=REL)
    no_ct = smc_gains(box, env, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    assert no_ct.terms["steer friction"] == pytest.approx(friction, rel=REL)
    assert no_ct.k1 == pytest.approx(2.0 + 22.5 + 0.1 + 3.0 + friction + DELTA, rel=REL)
    # The friction is exact in this box; with computed torque the stick band still costs level + estimate.
    ct = smc_gains(box, env, lambda_=LAMBDA, computed_torque=True, delta=DELTA)
    assert ct.k1 == pytest.approx(7.5 + 2 * friction + DELTA, rel=REL)


def test_k1_resistance_only_rho_min(uncertainty: ParameterUncertainty) -> None:
    """Only R uncertain: the delivered torque scales by ρ = R̂/R, smallest at R_max; K₁ is divided by it."""
    r_hat = uncertainty.nominal.steer_motor.resistance
    assert r_hat == 0.39
    box = _one(uncertainty, "steer_motor.resistance", 0.351, 0.507)  # −10 % … +30 %
    rho_min = r_hat / 0.507  # = 1/1.3; at R_min = 0.351 ρ would be 1.11 (a wrong end gives a smaller K₁)
    ct = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA)
    assert ct.terms["rho_min"] == pytest.approx(rho_min, rel=REL)
    # Vehicle exact, but the inverse motor scales the computed torque too: (ρ − 1)(M̂u + Q̂) with
    # |M̂u + Q̂| ≤ 2·1 + 5·3 + 0.1·1 + 2·1.5·1 + 15 = 35.1 N·m must be covered at both ends of ρ (issue 11).
    # The stick band costs the friction level plus its estimate, 15 + 15 N·m (test_k1_steer_inertia_only).
    bracket, band = 35.1, 30.0
    rho_max = r_hat / 0.351
    hand_ct = max((DELTA + band + (1 - rho_min) * bracket) / rho_min,
                  (DELTA + band + (rho_max - 1) * bracket) / rho_max)
    assert ct.k1 == pytest.approx(hand_ct, rel=REL)
    assert ct.k1 == pytest.approx(52.13, abs=0.005)
    no_ct = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    hand = (2.0 + 3.0 * 5.0 + 0.1 + 3.0 + 15.0 + DELTA) / rho_min  # nominal Mω = 5 now
    assert no_ct.k1 == pytest.approx(hand, rel=REL)
    assert no_ct.k1 == pytest.approx(48.23, rel=REL)


def test_k1_back_emf_and_disturbance(uncertainty: ParameterUncertainty) -> None:
    m = uncertainty.nominal.steer_motor
    # Kb is one constant with Kt (SI units): it is tied, and a bound of its own is refused.
    with pytest.raises(ParameterError, match=r"tied to steer_motor\.torque_constant"):
        _one(uncertainty, "steer_motor.back_emf_constant", 0.9 * m.back_emf_constant, 1.1 * m.back_emf_constant)
    box = _one(uncertainty, "steer_motor.torque_constant", 0.9 * m.torque_constant, 1.1 * m.torque_constant)
    assert box.interval("steer_motor.back_emf_constant") == pytest.approx(
        (0.9 * m.back_emf_constant, 1.1 * m.back_emf_constant), rel=1e-15)
    # ē_emf/ρ = (η̂ n K̂t / R̂) n |K̂b − Kb| ω_max = (0.8·100·0.052/0.39)·100·0.00521·1 = 5.557 N·m at Kt ± 10 %.
    emf = m.efficiency * m.gear_ratio * m.torque_constant / m.resistance * m.gear_ratio * (0.1 * m.back_emf_constant)
    emf *= ENV.steer_rate_max
    assert emf == pytest.approx(5.557333, rel=1e-6)
    ct = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA)
    assert ct.terms["back-EMF mismatch / ρ"] == pytest.approx(emf, rel=REL)
    # ρ = Kt/K̂t ∈ [0.9, 1.1]; the friction costs 15 + 15 N·m in the stick band, the bracket is 35.1 N·m.
    rest = max((DELTA + 30.0 + abs(rho - 1) * 35.1) / rho for rho in (0.9, 1.1))
    assert ct.k1 == pytest.approx(rest + emf, rel=REL)
    # d̄ of a steer disturbance 3 + 1.5 sin(…) N·m is 4.5 N·m and adds to K₁.
    effects = Effects(disturbance=Disturbance(constant=(0.0, 3.0), amplitude=(0.0, 1.5)))
    disturbed = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA, effects=effects)
    assert disturbed.terms["disturbance d̄"] == 4.5
    rest = max((DELTA + 4.5 + 30.0 + abs(rho - 1) * 35.1) / rho for rho in (0.9, 1.1))
    assert disturbed.k1 == pytest.approx(rest + emf, rel=REL)


def test_default_gains_computed_torque_and_the_stick_band(uncertainty: ParameterUncertainty) -> None:
    uncertainty = _constant_inertia(uncertainty)
    ct = smc_gains(uncertainty, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA)
    no_ct = smc_gains(uncertainty, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    # The model removes the known part of the smooth terms, so their bounds shrink ...
    for name in ("coupling N·v̇", "inertia Mω·u", "Cs2·vω"):
        assert ct.terms[name] < no_ct.terms[name]
    # ... but not the friction's: near rest the estimate is ≈ 0 (or of the wrong sign) against a full-level
    # friction, 22.5 + 15 N·m against 22.5 without it (issue 21), and the inverse scales the bracket by ρ.
    assert ct.terms["steer friction"] == pytest.approx(22.5 + 15.0, rel=REL)
    assert no_ct.terms["steer friction"] == pytest.approx(22.5, rel=REL)
    assert ct.k1 > no_ct.k1
    # ρ_min of the default box by hand: η 0.7/0.8, Kt −10 %, R +30 % → 0.875·0.9/1.3 (shared by both).
    assert ct.terms["rho_min"] == no_ct.terms["rho_min"] == pytest.approx(0.875 * 0.9 / 1.3, rel=REL)
    extra = ("rho_min", "rho_max", "computed-torque bracket T̄_ct", "back-EMF mismatch / ρ")
    for g in (ct, no_ct):
        total = sum(v for k, v in g.terms.items() if k not in extra)
        bracket = g.terms["computed-torque bracket T̄_ct"]
        rho = g.terms["rho_min"]  # the binding end for this box (ρ_min < 1)
        emf = g.terms["back-EMF mismatch / ρ"]
        assert g.k1 == pytest.approx((total + (1 - rho) * bracket) / rho + emf, rel=REL)  # the breakdown adds up


def test_k2_zero_for_constant_inertia(uncertainty: ParameterUncertainty) -> None:
    """K₂ = Σⱼ bound|Ṁ_sj|/2 = 0 when M does not depend on the state (no wheel share in Mω): checked on random
    states and plants."""
    uncertainty = _constant_inertia(uncertainty)
    rng = np.random.default_rng(3)
    states = rng.uniform(-1.0, 1.0, (64, N_STATE))
    states[:, V] = rng.uniform(0.0, 1.5, 64)
    states[:, OMEGA] = rng.uniform(-1.0, 1.0, 64)
    for plant in (uncertainty.nominal, uncertainty.vertices(("vehicle.steer_inertia",)).member(1)):
        m = inertia_matrix(states, plant)
        np.testing.assert_array_equal(m, np.broadcast_to(m[0], m.shape))  # constant, bit for bit
    for ct in (True, False):
        assert smc_gains(uncertainty, ENV, lambda_=LAMBDA, computed_torque=ct).k2 == 0.0


def test_k1_k2_of_the_linkage(uncertainty: ParameterUncertainty) -> None:
    """The default linkage's terms by hand from the four-bar: h(γ) grows with |γ|, so over |γ| ≤ 0.5 its largest
    value and slope are at the stops; K₂ = ½ Mω_max |h'|max ω_max; K₁ gains h_max u_s Mω and ½ |h'|max ω² Mω."""
    from stablefuzzy.plant.steer_shape import vehicle_linkage

    nominal = uncertainty.nominal
    link = vehicle_linkage(nominal.vehicle)
    mw0 = nominal.vehicle.steer_inertia
    dense = np.linspace(0.0, ENV.steer_angle_max, 5001)
    h = link.steer_inertia(dense) / mw0
    slope = np.abs(link.steer_inertia_derivative(dense)) / mw0
    assert np.argmax(h) == np.argmax(slope) == dense.size - 1  # at the stops
    h_max, slope_max = float(h[-1]), float(slope[-1])
    box = ParameterUncertainty(nominal, {"vehicle.steer_inertia": ParameterBound(4.0, 7.5, "test")})
    u_s = ENV.steer_accel_ref_max + LAMBDA * ENV.steer_rate_error_max
    rel = 1e-6  # the plant's interpolant of the four-bar (steer_shape) is within 1e-6 of its slope
    for ct in (False, True):
        g = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=ct, delta=DELTA)
        psi = 2.5 if ct else 7.5  # max|Mω − M̂ω| or max|Mω|
        assert g.k2 == pytest.approx(0.5 * 7.5 * slope_max * ENV.steer_rate_max, rel=rel)
        assert g.terms["inertia Mω·u"] == pytest.approx(h_max * u_s * psi, rel=rel)
        assert g.terms["linkage ½Mω h'ω²"] == pytest.approx(0.5 * slope_max * ENV.steer_rate_max**2 * psi, rel=rel)
        if ct:  # the bracket's M̂ω u misses the shape of the nominal inertia
            shape_term = mw0 * ((h_max - 1) * u_s + 0.5 * slope_max * ENV.steer_rate_max**2)
            assert g.terms["linkage shape vs M̂ω (S̄_ct)"] == pytest.approx(shape_term, rel=rel)
    flat = smc_gains(_one(uncertainty, "vehicle.steer_inertia", 4.0, 7.5), ENV, lambda_=LAMBDA,
                     computed_torque=False, delta=DELTA)
    linked = smc_gains(box, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    added = (h_max - 1) * u_s * 7.5 + 0.5 * slope_max * 7.5
    assert linked.k1 - flat.k1 == pytest.approx(added, rel=1e-5)
    assert 0.0 < linked.k2 < 0.2  # > 0 by default, and small: the reflected motor dominates Mω


def test_computed_torque_hand_value(uncertainty: ParameterUncertainty) -> None:
    """Steer row of M̂u + Q̂: N̂ u_d + M̂ω u_s + Ĉs1 ω² + Ĉs2 v ω + τ̂sf sat(ω/0.05), at v = 1 m/s (rolling)."""
    veh = uncertainty.nominal.vehicle
    y = Measurement(np.array([[0.0, 0.1], [0.0, 0.1]]), np.array([[1.0, 0.2], [1.0, 0.02]]))
    r = Reference(np.array([[1.0, 0.12]]), np.array([[1.2, 0.175]]), np.array([[0.3, 0.5]]))
    lam = np.array([5.0, LAMBDA])
    u_d = 0.3 + 5.0 * (1.2 - 1.0)
    expected = [
        veh.coupling_inertia * u_d + veh.steer_inertia * (0.5 + LAMBDA * (0.175 - w)) + veh.cs1 * w * w
        + veh.cs2 * 1.0 * w + veh.steer_friction_rolling * min(w / 0.05, 1.0)
        for w in (0.2, 0.02)
    ]
    np.testing.assert_allclose(computed_torque(veh, y, r, lam), expected, rtol=1e-14)
