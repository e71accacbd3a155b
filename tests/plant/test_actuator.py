"""DC motor actuators: closed-form steady states, voltage saturation, current limit."""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.controllers import OpenLoop
from stablefuzzy.plant import (
    I_DRIVE,
    I_STEER,
    N_STATE,
    OMEGA,
    Effects,
    V,
    load_params,
    output_torque,
    steady_state,
    terminal_voltage,
)
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Step
from stablefuzzy.simulate import simulate

PLANT = load_params()
STILL = ReferenceTrajectory(drive=ConstantVelocity(0.0), steer=Step(amplitude=0.0))


def test_constant_voltage_steer_rate_settles_to_closed_form() -> None:
    # Car at rest (drive unpowered, held by its friction), Cs1 = 0 so the load is the standstill friction
    # τsf = 50 N·m exactly: i = τsf / (η n Kt) and ω = (G u − R i) / (Kb n) (actuator.steady_state).
    # The linkage's inertia shape off (share 0): its Christoffel torque ½ Mω h' ω² would load the ramp.
    plant = PLANT.with_values({"vehicle.cs1": 0.0, "vehicle.steer_wheel_share": 0.0})
    u = 3.0  # [V] → 7.2 V at the motor, 12 A < 25 A: no limit active, rate 0.48 rad/s < ω_max (governor off)
    res = simulate(plant, OpenLoop(0.01, (0.0, u)), STILL, t_final=2.5, effects=Effects.none(),
                   initial_state=np.zeros(N_STATE))
    speed, current = steady_state(u, plant.vehicle.steer_friction_standstill, plant.steer_motor)
    assert abs(res.states[0, -1, V]) <= 1e-12  # the car did not creep (stuck; rounding of the coupling only)
    # The slowest pole is ≈ 12 1/s: after 2.5 s the transient is e^-30 ≈ 1e-13 of 0.5 rad/s; RK4 keeps the
    # equilibrium exactly, so 1e-10 relative is rounding plus that transient.
    assert res.states[0, -1, OMEGA] == pytest.approx(float(speed), rel=1e-10)
    assert res.states[0, -1, I_STEER] == pytest.approx(float(current), rel=1e-10)


def test_constant_voltage_drive_speed_settles_to_closed_form() -> None:
    # Straight line, flat road: τd = r (kv v + Fdf) = η n Kt i and G u = R i + Kb n v / r — linear in (v, i).
    m, v = PLANT.drive_motor, PLANT.vehicle
    u = 2.5
    k = m.efficiency * m.gear_ratio * m.torque_constant
    a = np.array([[v.wheel_radius * v.drive_viscous, -k], [m.back_emf_constant * m.gear_ratio / v.wheel_radius,
                                                          m.resistance]])
    speed, current = np.linalg.solve(a, [-v.wheel_radius * v.drive_friction, m.amplifier_gain * u])
    x0 = np.zeros(N_STATE)
    x0[V] = 1.0
    res = simulate(PLANT, OpenLoop(0.01, (u, 0.0)), STILL, t_final=12.0, effects=Effects.none(), initial_state=x0)
    # Mechanical time constant Mv / (dynamic braking + kv) ≈ 0.47 s: after 12 s e^-25 ≈ 1e-11 of the 0.4 m/s
    # change; 1e-9 relative covers that and rounding.
    assert res.states[0, -1, V] == pytest.approx(speed, rel=1e-9)
    assert res.states[0, -1, I_DRIVE] == pytest.approx(current, rel=1e-9)


def test_current_limit_holds_at_stall() -> None:
    # Full command against a held steer: the stall current 24 V / 0.39 Ω = 61 A would flow; the amplifier
    # limits it to 25 A (rate k_c = 1000 1/s).
    plant = PLANT.with_values({"vehicle.steer_friction_standstill": 500.0})  # > 104 N·m: the steer cannot move
    res = simulate(plant, OpenLoop(0.01, (0.0, 10.0)), STILL, t_final=0.5, effects=Effects.none(),
                   initial_state=np.zeros(N_STATE))
    i = res.states[0, :, I_STEER]
    assert np.all(i <= plant.steer_motor.current_limit)  # never beyond: the limiter's rate vanishes at I_max
    assert i[-1] == pytest.approx(plant.steer_motor.current_limit, rel=1e-9)  # and it sits there
    assert np.all(res.states[0, :, OMEGA] == 0.0)


def test_terminal_voltage_saturation_and_governor() -> None:
    m = PLANT.steer_motor
    np.testing.assert_array_equal(terminal_voltage([-20.0, -5.0, 0.0, 5.0, 20.0], 0.0, m), [-24, -12, 0, 12, 24])
    # governor: 100 V·s/rad beyond 1 rad/s
    vm = terminal_voltage(5.0, [0.5, 1.5, -1.5], m, rate_max=1.0, rate_gain=100.0)
    np.testing.assert_allclose(vm, [12.0, -24.0, 24.0])  # 12 − 50 = −38 → clipped to the supply −24 V
    assert output_torque(10.0, m) == pytest.approx(m.efficiency * m.gear_ratio * m.torque_constant * 10.0)
