"""Dynamics eq. (1)–(2): regressor identity, energy, stick/slip friction, equilibria."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.controllers import OpenLoop
from stablefuzzy.plant import (
    GAMMA,
    I_DRIVE,
    I_STEER,
    N_STATE,
    OMEGA,
    OMEGA_MOTOR,
    STEER,
    Effects,
    PlantBatch,
    PlantParams,
    V,
    accelerations,
    coriolis_friction,
    cruise_command,
    cruise_state,
    inertia_matrix,
    kinetic_energy,
    load_params,
    parameter_vector,
    regressor,
    state_derivative,
)
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Step
from stablefuzzy.simulate import simulate

PLANT = load_params()
STILL = ReferenceTrajectory(drive=ConstantVelocity(0.0), steer=Step(amplitude=0.0))


def _random_states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.zeros((n, N_STATE))
    s[:, V] = rng.uniform(-3.0, 3.0, n)
    s[:, OMEGA] = rng.uniform(-2.0, 2.0, n)
    s[:, GAMMA] = rng.uniform(-0.5, 0.5, n)
    s[:, I_DRIVE] = rng.uniform(-100, 100, n)
    s[:, I_STEER] = rng.uniform(-20, 20, n)
    return s


def test_regressor_reproduces_inertia_and_q() -> None:
    # eq. (2): W(θ, θ̇, θ̈) Ω = M θ̈ + Q on random states of a batch of perturbed plants (speeds around the
    # friction blend speed so that both standstill-weight columns matter).
    plants = ParameterUncertainty.load().sample(500, seed=3)
    s = _random_states(500, seed=4)
    s[:250, V] *= 0.2
    acc = np.random.default_rng(5).normal(0.0, 5.0, (500, 2))
    lhs = np.einsum("bij,bj->bi", regressor(s, acc, plants), parameter_vector(plants))
    rhs = np.einsum("bij,bj->bi", inertia_matrix(s, plants), acc) + coriolis_friction(s, plants)
    # 1e-12 relative to the largest term: the two sides add the same ~6 products in different order, so they
    # agree to a few ulps of the magnitudes involved (|terms| up to ~1e3 N·m).
    scale = np.abs(regressor(s, acc, plants) * parameter_vector(plants)[:, None, :]).sum(axis=2)
    assert np.all(np.abs(lhs - rhs) <= 1e-12 * scale)


def test_inertia_matrix_is_the_paper_form() -> None:
    m = inertia_matrix(np.zeros(N_STATE), PLANT)[0]
    v = PLANT.vehicle
    r = v.wheel_radius
    expected = [[v.drive_mass * r, v.coupling_inertia * r], [v.coupling_inertia, v.steer_inertia]]
    np.testing.assert_array_equal(m, expected)
    np.testing.assert_array_equal(m, v.inertia_matrix)


def _energy_run(plant: PlantParams, x0: np.ndarray) -> np.ndarray:
    res = simulate(plant, OpenLoop(1e-3), STILL, t_final=2.0, plant_dt=1e-3, effects=Effects.none(), initial_state=x0)
    batch = PlantBatch(np.repeat(PlantBatch.from_params(plant).values, x0.shape[0], axis=0))
    return np.stack([kinetic_energy(res.states[:, k], batch) for k in range(res.t.size)], axis=1)


def test_zero_input_kinetic_energy_never_increases() -> None:
    # Zero command: the amplifiers short the motors (dynamic braking), friction dissipates. Region: the notes'
    # operating range v ∈ [0, 1.5] m/s, |ω| ≤ 1 rad/s. (The paper's Cd2·v·ω and Cs1·ω² terms are not passive in
    # general; in this region the dry friction outweighs them — see the passive test below for all states.)
    rng = np.random.default_rng(11)
    x0 = np.zeros((64, N_STATE))
    x0[:, V] = rng.uniform(0.0, 1.5, 64)
    x0[:, OMEGA] = x0[:, OMEGA_MOTOR] = rng.uniform(-1.0, 1.0, 64)
    x0[:, GAMMA] = rng.uniform(-0.3, 0.3, 64)
    energy = _energy_run(PLANT, x0)
    # Tolerance: rounding only (a few ulps of the energy, 1e-12 relative); physically dT/dt < 0 strictly.
    assert np.all(np.diff(energy, axis=1) <= 1e-12 * energy[:, :1])
    assert np.all(energy[:, -1] <= 1e-6 * energy[:, 0])  # and it comes to rest within 2 s


def test_zero_input_energy_passive_terms_all_states() -> None:
    # Without the velocity-product terms (Cd1 = Cd2 = Cs1 = Cs2 = 0) Q is dissipative for every state, so the
    # kinetic energy may not increase from any initial state, including reversing and fast steering.
    passive = PLANT.with_values({"vehicle.cd1": 0, "vehicle.cd2": 0, "vehicle.cs1": 0, "vehicle.cs2": 0})
    rng = np.random.default_rng(12)
    x0 = np.zeros((64, N_STATE))
    x0[:, V] = rng.uniform(-4.0, 4.0, 64)
    x0[:, OMEGA] = x0[:, OMEGA_MOTOR] = rng.uniform(-3.0, 3.0, 64)
    energy = _energy_run(passive, x0)
    assert np.all(np.diff(energy, axis=1) <= 1e-12 * energy[:, :1])  # rounding only, as above


@pytest.mark.parametrize(("speed", "level"), [(0.0, 50.0), (1.0, 15.0)])
def test_steer_holds_below_breakaway_and_slips_above(speed: float, level: float) -> None:
    # τsf(v): the standstill value 50 N·m at v = 0, the rolling value 15 N·m at 1 m/s (blend (1 − (v/0.5)²)²,
    # zero from 0.5 m/s).
    s = cruise_state(PLANT, speed)
    v = PLANT.vehicle
    cruise_torque = v.wheel_radius * (v.drive_viscous * speed + v.drive_friction * np.sign(speed))
    below = accelerations(s, [[cruise_torque, 0.98 * level]], PLANT)
    # at rest: the friction takes the whole torque (exactly 0 up to the rounding of the coupled 2×2 solve)
    assert abs(below[0, STEER]) <= 1e-12
    above = accelerations(s, [[cruise_torque, 1.02 * level]], PLANT)
    assert above[0, STEER] == pytest.approx(0.02 * level / v.steer_inertia, rel=0.05)  # 5 %: the coupling N
    # the same in time: a constant steer command whose stall torque is below/above the level
    drive = float(cruise_command(PLANT, speed)[0]) if speed else 0.0
    ref = ReferenceTrajectory(drive=ConstantVelocity(speed), steer=Step(amplitude=0.0))
    for factor, moves in ((0.9, False), (1.1, True)):
        u = factor * level / PLANT.steer_motor.torque_per_volt
        res = simulate(PLANT, OpenLoop(0.01, (drive, u)), ref, t_final=1.0, effects=Effects.none())
        gamma = res.states[0, :, GAMMA]
        assert bool(np.ptp(gamma) > 1e-3) is moves
        if not moves:
            assert np.max(np.abs(gamma)) <= 1e-12  # holds: no creep (rounding of the coupled solve only)


def test_drive_torque_below_friction_holds_car() -> None:
    fdf_r = PLANT.vehicle.drive_friction * PLANT.vehicle.wheel_radius
    s = np.zeros((1, N_STATE))
    assert accelerations(s, [[0.95 * fdf_r, 0.0]], PLANT)[0, 0] == 0.0
    assert accelerations(s, [[1.05 * fdf_r, 0.0]], PLANT)[0, 0] > 0.0


@given(
    v=st.floats(-0.009, 0.009), w=st.floats(-0.049, 0.049),
    td=st.floats(-200.0, 200.0), ts=st.floats(-150.0, 150.0),
)
def test_stick_friction_is_bounded_and_brings_to_rest(v: float, w: float, td: float, ts: float) -> None:
    # Inside both stick bands the friction is a constraint torque: recover it from eq. (1). It never exceeds
    # the Coulomb level, and a coordinate whose required holding torque is within the level decays as
    # θ̈ = −θ̇ / T_c. Tolerances: rounding of the 2×2 solve (|terms| ≤ ~300 N·m → 1e-9 absolute is ample).
    s = np.zeros((1, N_STATE))
    s[0, V], s[0, OMEGA] = v, w
    acc = accelerations(s, [[td, ts]], PLANT)[0]
    m = inertia_matrix(s, PLANT)[0]
    q = coriolis_friction(s, PLANT)[0]
    vp = PLANT.vehicle
    b = max(0.0, 1.0 - (v / vp.friction_blend_speed) ** 2) ** 2
    levels = np.array([vp.drive_friction * vp.wheel_radius,
                       vp.steer_friction_rolling * (1 - b) + vp.steer_friction_standstill * b])
    smooth = q - levels * np.sign([v, w])
    friction = np.array([td, ts]) - m @ acc - smooth
    assert np.all(np.abs(friction) <= levels * (1 + 1e-12) + 1e-9)
    target = -np.array([v, w]) / vp.stick_time_constant
    required = np.array([td, ts]) - smooth - m @ target
    if np.all(np.abs(required) < levels * (1 - 1e-9)):
        np.testing.assert_allclose(acc, target, rtol=1e-9, atol=1e-9)


def test_cruise_state_is_an_equilibrium() -> None:
    s = cruise_state(PLANT, 1.0)
    u = [[float(cruise_command(PLANT, 1.0)[0]), 0.0]]
    ds = state_derivative(s, u, PLANT, effects=Effects.none())
    # d/dt x = v = 1 m/s; everything else in balance (rounding of the current balance: 1e-9 A/s).
    assert ds[0, 0] == 1.0
    np.testing.assert_allclose(ds[0, 1:], 0.0, atol=1e-9)


def test_simulation_kernel_takes_the_fast_path() -> None:
    """numba 0.60–0.69 has the runtime switch: the kernel must be compiled without the runtime (≈ 3× faster)."""
    import numba

    from stablefuzzy.plant import kernel

    major, minor = (int(x) for x in numba.__version__.split(".")[:2])
    assert kernel.RK4_WITHOUT_RUNTIME == ((major, minor) >= (0, 60))
    assert kernel.rk4_interval.targetoptions.get("_nrt", True) is (not kernel.RK4_WITHOUT_RUNTIME)


def test_standstill_weight_numpy_and_compiled_twins_agree() -> None:
    """b(v) of the controllers/gains (numpy) equals the compiled kernel's, which the regressor uses."""
    from stablefuzzy.plant import agv, load_params

    plant = load_params()
    blend = plant.vehicle.friction_blend_speed
    v = np.linspace(-2.0 * blend, 2.0 * blend, 201)
    b = agv.standstill_weight(v, blend)
    z2 = (v / blend) ** 2
    np.testing.assert_array_equal(b, np.where(z2 < 1, (1 - z2) ** 2, 0.0))  # the formula, by hand
    assert b[100] == 1.0 and b[0] == 0.0
    # The compiled twin: the regressor's tsf_stand column is sgn(ω)·b(v); at ω > 0 it is b(v).
    state = np.zeros((v.size, agv.N_STATE))
    state[:, agv.V], state[:, agv.OMEGA] = v, 0.3
    w = agv.regressor(state, np.zeros((v.size, 2)), plant)
    np.testing.assert_allclose(w[:, agv.STEER, agv.OMEGA_NAMES.index("tsf_stand")], b, rtol=0, atol=1e-15)
