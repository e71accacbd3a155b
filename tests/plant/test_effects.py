"""Effects: backlash, stops, rate limit, quantisation, noise, delay, disturbances, road grade."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from stablefuzzy.controllers import OpenLoop
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import (
    GAMMA,
    GAMMA_MOTOR,
    I_STEER,
    N_STATE,
    OMEGA,
    OMEGA_MOTOR,
    Backlash,
    Disturbance,
    Effects,
    MeasurementNoise,
    Quantisation,
    RateLimit,
    RoadGrade,
    SteerStops,
    V,
    cruise_command,
    cruise_state,
    inertia_matrix,
    load_params,
    state_derivative,
)
from stablefuzzy.plant.effects import G_AMP, G_PHASE, G_WAVENUMBER, GRAVITY, plant_arrays
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Step
from stablefuzzy.simulate import simulate

PLANT = load_params()
CRUISE = ReferenceTrajectory(drive=ConstantVelocity(1.0), steer=Step(amplitude=0.0))
DRIVE_U = float(cruise_command(PLANT, 1.0)[0])


def test_default_effects_only_rate_limit() -> None:
    e = Effects()
    assert e.rate_limit == RateLimit() and e.rate_limit.max_rate == 1.0
    assert all(getattr(e, n) is None for n in ("backlash", "stops", "quantisation", "noise", "disturbance",
                                               "road_grade"))
    assert not e.delay and not e.random
    assert Effects.none().rate_limit is None
    with pytest.raises(ParameterError, match=r"Backlash.width = -0.1"):
        Backlash(width=-0.1)
    with pytest.raises(ParameterError, match=r"Effects.noise"):
        Effects(noise=0.1)  # type: ignore[arg-type]


def test_backlash_gap_decouples_motor_and_wheels() -> None:
    fx = Effects.none()
    b = Backlash(width=0.02)
    s = cruise_state(PLANT, 1.0)
    s[0, I_STEER] = 10.0
    s[0, GAMMA_MOTOR] = 0.005  # inside the ±0.01 rad gap
    u = [[DRIVE_U, 0.0]]
    ds = state_derivative(s, u, PLANT, effects=Effects(rate_limit=None, backlash=b))
    rotor = PLANT.steer_motor.rotor_inertia * PLANT.steer_motor.gear_ratio ** 2
    torque = PLANT.steer_motor.efficiency * PLANT.steer_motor.gear_ratio * PLANT.steer_motor.torque_constant * 10.0
    assert ds[0, OMEGA_MOTOR] == pytest.approx(torque / rotor, rel=1e-12)  # the rotor alone takes the torque
    assert abs(ds[0, OMEGA]) <= 1e-12  # the wheels get nothing and stay stuck
    # in contact (0.002 rad beyond the gap) the wheels get k · 0.002 = 40 N·m > τsf: they move
    s[0, GAMMA_MOTOR] = 0.012
    ds = state_derivative(s, u, PLANT, effects=Effects(rate_limit=None, backlash=b))
    assert ds[0, OMEGA] > 0.0
    # and without backlash the motor side simply follows the wheels
    ds = state_derivative(s, u, PLANT, effects=fx)
    assert ds[0, GAMMA_MOTOR] == ds[0, GAMMA] and ds[0, OMEGA_MOTOR] == ds[0, OMEGA]


def test_backlash_needs_load_inertia() -> None:
    light = PLANT.with_values({"vehicle.steer_inertia": 3.9})  # below n² Jm = 4.0
    with pytest.raises(ParameterError, match=r"steer_inertia = 3.9 .*Backlash"):
        simulate(light, OpenLoop(0.01), CRUISE, t_final=0.1, effects=Effects(backlash=Backlash()))


def test_stops_hold_the_steer_at_the_stop_angle() -> None:
    res = simulate(PLANT, OpenLoop(0.01, (DRIVE_U, 10.0)), CRUISE, t_final=1.5,
                   effects=Effects(stops=SteerStops(angle=0.5)))
    g = res.states[0, :, GAMMA]
    # Full torque 104 N·m on a 1e5 N·m/rad stop penetrates ≈ 1e-3 rad; the approach at ≤ 1.2 rad/s overshoots a
    # little more transiently: 5 mrad bounds both.
    assert g.max() <= 0.5 + 5e-3
    assert g[-1] == pytest.approx(0.5 + PLANT.steer_motor.max_torque / 1e5, abs=2e-4)


def test_rate_limit_governor_closed_form() -> None:
    # Full command while rolling: the governor balances G u − R i − Kb n ω − g (ω − ω_max) = 0 with the
    # friction current i = (Cs1 ω² + Cs2 v ω + τsf) / (η n Kt) at v = 1 m/s.
    m, v = PLANT.steer_motor, PLANT.vehicle
    k = m.efficiency * m.gear_ratio * m.torque_constant
    g = 100.0

    def balance(w: float) -> float:
        i = (v.cs1 * w * w + v.cs2 * 1.0 * w + v.steer_friction_rolling) / k
        return m.supply_voltage - m.resistance * i - m.back_emf_constant * m.gear_ratio * w - g * (w - 1.0)

    w_ss = brentq(balance, 1.0, 2.0)
    x0 = cruise_state(PLANT, 1.0)
    x0[0, GAMMA] = x0[0, GAMMA_MOTOR] = -1.2  # room to turn for 1 s without leaving the ±π/2 bound
    res = simulate(PLANT, OpenLoop(0.01, (DRIVE_U, 10.0)), CRUISE, t_final=1.0,
                   effects=Effects(rate_limit=RateLimit(max_rate=1.0, gain=g)), initial_state=x0)
    w = res.states[0, :, OMEGA]
    assert 1.0 < w_ss < 1.2
    # Settled after 1 s (slowest pole ≈ 10 1/s, residual ≈ e^-10 of 1 rad/s ≈ 5e-5); the speed v drifts by
    # ~1e-3 m/s through Cd2 v ω, moving the friction term by 2 mN·m: 1e-3 relative covers both.
    assert w[-1] == pytest.approx(w_ss, rel=1e-3)
    assert w.max() < 1.2


def test_quantisation_and_noise_of_measurements() -> None:
    q = Quantisation(position=(1e-3, 2e-3), velocity=(0.0, 0.01))
    res = simulate(PLANT, OpenLoop(0.01, (DRIVE_U, 1.0)), CRUISE, t_final=1.0, effects=Effects(quantisation=q))
    pos, vel = res.measurements
    # quotients of exact multiples of the resolution: integers up to rounding (1e-9 is ample)
    np.testing.assert_allclose(pos[..., 1] / 2e-3, np.round(pos[..., 1] / 2e-3), atol=1e-9)
    np.testing.assert_allclose(vel[..., 1] / 0.01, np.round(vel[..., 1] / 0.01), atol=1e-9)
    np.testing.assert_array_equal(vel[..., 0], res.states[..., V])  # resolution 0: untouched
    assert np.all(np.abs(pos[..., 1] - res.states[..., GAMMA]) <= 1e-3 + 1e-12)  # half a count

    noise = MeasurementNoise(position=(0.0, 1e-3), velocity=(0.0, 0.0))
    with pytest.raises(ParameterError, match=r"seed"):
        simulate(PLANT, OpenLoop(0.01, (DRIVE_U, 0.0)), CRUISE, t_final=1.0, effects=Effects(noise=noise))
    res = simulate(PLANT, OpenLoop(0.01, (DRIVE_U, 0.0)), CRUISE, t_final=20.0, effects=Effects(noise=noise), seed=5)
    err = res.measurements.position[0, :, 1] - res.states[0, :, GAMMA]
    # 2001 samples: the std estimate has a relative standard error 1/sqrt(2·2000) ≈ 1.6 %; 6 % is ~4 sigma.
    assert np.std(err) == pytest.approx(1e-3, rel=0.06)
    assert abs(np.mean(err)) < 4 * 1e-3 / math.sqrt(2001)


def test_one_sample_delay() -> None:
    def step(t: float) -> tuple[float, float]:
        return (DRIVE_U, 2.0 if t >= 0.1 - 1e-12 else 0.0)

    plain = simulate(PLANT, OpenLoop(0.01, step), CRUISE, t_final=0.2, effects=Effects.none())
    delayed = simulate(PLANT, OpenLoop(0.01, step), CRUISE, t_final=0.2, effects=Effects(rate_limit=None, delay=True))
    k = 11  # t = 0.11 s
    assert plain.states[0, k, I_STEER] > 1.0
    assert abs(delayed.states[0, k, I_STEER]) < 1e-20  # still unpowered (rounding of the stuck coupling)
    # the delayed run is the plain one shifted by one sample (the cruise equilibrium is exact to ~1e-12, so the
    # shifted start states differ only in x, which no force depends on here): 1e-9 A is rounding
    np.testing.assert_allclose(delayed.states[0, 11:, I_STEER], plain.states[0, 10:-1, I_STEER], rtol=0, atol=1e-9)


def test_disturbance_torques_enter_eq1() -> None:
    # In slip (v = 1, ω = 0.3) the accelerations are linear in d: Δθ̈ = −M⁻¹ Δd.
    s = cruise_state(PLANT, 1.0)
    s[0, OMEGA] = s[0, OMEGA_MOTOR] = 0.3
    u = [[DRIVE_U, 1.0]]
    m_inv = np.linalg.inv(inertia_matrix(s, PLANT)[0])
    base = state_derivative(s, u, PLANT, effects=Effects.none())[0, [V, OMEGA]]
    d = Disturbance(constant=(5.0, -3.0), step=(0.0, 4.0), step_time=1.0, amplitude=(2.0, 0.0), frequency=0.5)
    for t, total in ((0.0, [5.0, -3.0]), (1.5, [5.0 + 2.0 * math.sin(2 * math.pi * 0.5 * 1.5), 1.0])):
        got = state_derivative(s, u, PLANT, t=t, effects=Effects(rate_limit=None, disturbance=d))[0, [V, OMEGA]]
        np.testing.assert_allclose(got - base, -m_inv @ total, rtol=1e-10, atol=1e-12)  # rounding only
    np.testing.assert_allclose(d.bound(), [7.0, 3.0])


@pytest.mark.parametrize("t", [0.1, 0.4, 0.6, 0.9, 1.05])
def test_a_square_disturbance_is_the_sign_of_its_sinusoid(t: float) -> None:
    """square=True: amplitude · sgn sin(2π f t + φ), the bang-bang input of the same bound."""
    s = cruise_state(PLANT, 1.0)
    s[0, OMEGA] = s[0, OMEGA_MOTOR] = 0.3
    u = [[DRIVE_U, 1.0]]
    m_inv = np.linalg.inv(inertia_matrix(s, PLANT)[0])
    base = state_derivative(s, u, PLANT, effects=Effects.none())[0, [V, OMEGA]]
    d = Disturbance(amplitude=(0.0, 6.0), frequency=1.25, phase=0.3, square=True)
    got = state_derivative(s, u, PLANT, t=t, effects=Effects(rate_limit=None, disturbance=d))[0, [V, OMEGA]]
    total = [0.0, 6.0 * math.copysign(1.0, math.sin(2 * math.pi * 1.25 * t + 0.3))]
    np.testing.assert_allclose(got - base, -m_inv @ total, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(d.bound(), [0.0, 6.0])


def test_road_grade_is_seeded_per_member_and_enters_drive() -> None:
    g = RoadGrade(rms=0.03)
    mass, radius = np.array([500.0, 600.0]), np.array([0.23, 0.23])
    _, _, grade = plant_arrays(Effects(road_grade=g), mass, radius, seed=9)
    _, _, grade2 = plant_arrays(Effects(road_grade=g), mass[1:], radius[1:], seed=9, member_offset=1)
    np.testing.assert_array_equal(grade[1], grade2[0])  # member 1 draws the same road whatever the batch
    assert not np.array_equal(grade[0], grade[1])
    alpha = lambda x, gr: np.sum(gr[:, G_AMP] * np.sin(gr[:, G_WAVENUMBER] * x + gr[:, G_PHASE]))  # noqa: E731
    xs = np.linspace(0, 500, 20001)
    a = np.array([alpha(x, grade[0]) for x in xs])
    assert np.max(np.abs(a)) <= g.max_grade
    assert np.sqrt(np.mean(a * a)) == pytest.approx(0.03, rel=0.5)  # 8 random sinusoids over 500 m
    s = cruise_state(PLANT, 1.0)
    s[0, 0] = 37.0
    s[0, OMEGA] = s[0, OMEGA_MOTOR] = 0.3  # steer slipping, so d acts through the full M⁻¹
    u = [[DRIVE_U, 0.0]]
    m_inv = np.linalg.inv(inertia_matrix(s, PLANT)[0])
    _, _, grade = plant_arrays(Effects(road_grade=g), np.array([500.0]), np.array([0.23]), seed=9)
    got = state_derivative(s, u, PLANT, effects=Effects(rate_limit=None, road_grade=g), seed=9)
    base = state_derivative(s, u, PLANT, effects=Effects.none())
    d = 0.23 * 500.0 * GRAVITY * math.sin(alpha(37.0, grade[0]))
    np.testing.assert_allclose((got - base)[0, [V, OMEGA]], -m_inv @ [d, 0.0], rtol=1e-9, atol=1e-12)


def test_effects_reject_bad_values() -> None:
    with pytest.raises(ParameterError, match=r"RoadGrade.max_wavelength"):
        RoadGrade(min_wavelength=10.0, max_wavelength=5.0)
    with pytest.raises(ParameterError, match=r"MeasurementNoise.position"):
        MeasurementNoise(position=(0.0, -1.0))
    assert N_STATE == 8
