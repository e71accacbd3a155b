"""Simulator: RK4 order, agreement with solve_ivp, batch = singles, seeds, divergence, recording, files."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stablefuzzy import metrics as metrics_module
from stablefuzzy.controllers import OpenLoop, SteerPD
from stablefuzzy.errors import ParameterError, SimulationDiverged
from stablefuzzy.plant import (
    GAMMA,
    N_STATE,
    OMEGA,
    OMEGA_MOTOR,
    POSITION,
    VELOCITY,
    Backlash,
    Disturbance,
    Effects,
    MeasurementNoise,
    Quantisation,
    RoadGrade,
    V,
    cruise_command,
    inertia_matrix,
    load_params,
    state_derivative,
)
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Step, Trapezoid, default_reference
from stablefuzzy.simulate import StateBounds, simulate

PLANT = load_params()
DRIVE_U = float(cruise_command(PLANT, 1.0)[0])
PD = SteerPD(0.01, kp=40.0, kd=2.0, drive_voltage=DRIVE_U, speed_gain=5.0)
STILL = ReferenceTrajectory(drive=ConstantVelocity(1.0), steer=Step(amplitude=0.0))

# A smooth open-loop case: constant commands, every limit inactive, both coordinates sliding throughout
# (v: 1 → 1.42 m/s, ω: 0.3 → 0.6 rad/s), so the right-hand side is analytic along the solution.
SMOOTH_U = (3.0, 2.0)
SMOOTH_T = 0.5
SMOOTH_X0 = np.zeros(N_STATE)
SMOOTH_X0[V] = 1.0
SMOOTH_X0[OMEGA] = SMOOTH_X0[OMEGA_MOTOR] = 0.3
SAMPLES = np.arange(26) * 0.02


def _smooth_rk4(dt: float) -> np.ndarray:
    res = simulate(PLANT, OpenLoop(0.02, SMOOTH_U), STILL, t_final=SMOOTH_T, plant_dt=dt, effects=Effects.none(),
                   initial_state=SMOOTH_X0)
    return res.states[0]


def _smooth_ivp(method: str, rtol: float, atol: float) -> np.ndarray:
    def rhs(t: float, x: np.ndarray) -> np.ndarray:  # adapter: scipy is state-first
        return state_derivative(x[None], [SMOOTH_U], PLANT, t=t, effects=Effects.none())[0]

    sol = solve_ivp(rhs, (0.0, SMOOTH_T), SMOOTH_X0, method=method, rtol=rtol, atol=atol, t_eval=SAMPLES)
    assert sol.success
    return sol.y.T


@pytest.fixture(scope="module")
def reference_solution() -> np.ndarray:
    # DOP853 at 1e-13: differs from Radau at 1e-12 by < 5e-11 A on currents of up to 66 A, far below the RK4
    # errors measured against it (≥ 2e-10 relative at the finest step).
    return _smooth_ivp("DOP853", 1e-13, 1e-13)


def test_rk4_convergence_order(reference_solution: np.ndarray) -> None:
    dts = np.array([1e-3, 5e-4, 2.5e-4, 1.25e-4])
    scale = 1.0 + np.abs(reference_solution)
    errors = [np.max(np.abs(_smooth_rk4(dt) - reference_solution) / scale) for dt in dts]
    order = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert 3.8 <= order <= 4.2, (order, errors)


def test_matches_solve_ivp() -> None:
    # Radau (implicit: the current poles R/L ≈ 100–205 1/s make the problem mildly stiff; DOP853 at rtol 1e-10
    # is itself only ~1e-7 accurate on the steer current here). RK4 at 0.1 ms is within 1e-10 of the exact
    # solution, Radau at rtol 1e-10 within ~2e-11: 1e-8 relative (to 1 + |x|) leaves a factor 100.
    ivp = _smooth_ivp("Radau", 1e-10, 1e-12)
    rk4 = _smooth_rk4(1e-4)
    assert np.all(np.abs(rk4 - ivp) <= 1e-8 * (1.0 + np.abs(ivp)))


def test_batch_equals_single_runs() -> None:
    plants = ParameterUncertainty.load().sample(5, seed=21)
    effects = Effects(backlash=Backlash(), disturbance=Disturbance(step=(5.0, 3.0), amplitude=(2.0, 1.0)))
    batch = simulate(plants, PD, default_reference(), t_final=4.0, effects=effects)
    for i in range(plants.size):
        single = simulate(plants.member(i), PD, default_reference(), t_final=4.0, effects=effects)
        # Members never interact and go through the same floating-point operations: 1e-12 (in fact bitwise).
        for name in ("states", "voltage", "current", "torque", "sliding", "lyapunov", "error"):
            np.testing.assert_allclose(getattr(batch, name)[i], getattr(single, name)[0], rtol=0, atol=1e-12)
    chunked = simulate(plants, PD, default_reference(), t_final=4.0, effects=effects, chunk_size=2)
    np.testing.assert_array_equal(chunked.states, batch.states)


def test_same_seed_gives_identical_arrays() -> None:
    plants = ParameterUncertainty.load().sample(3, seed=2)
    effects = Effects(noise=MeasurementNoise(), quantisation=Quantisation(), road_grade=RoadGrade())
    run = lambda plant, seed: simulate(plant, PD, default_reference(), t_final=3.0, effects=effects,  # noqa: E731
                                       seed=seed)
    a, b, c = run(plants, 42), run(plants, 42), run(plants, 43)
    for name in ("states", "voltage", "sliding"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.measurements.position, b.measurements.position)
    assert not np.array_equal(a.states, c.states)
    # member 0's noise and road do not depend on the batch it runs in
    np.testing.assert_array_equal(run(plants.member(0), 42).states[0], a.states[0])

    # a batch cut from the larger one at member_offset sees the same noise and roads, member for member
    tail = simulate(PlantBatch(plants.values[1:]), PD, default_reference(), t_final=3.0, effects=effects, seed=42,
                    member_offset=1)
    np.testing.assert_array_equal(tail.states, a.states[1:])
    np.testing.assert_array_equal(tail.measurements.position, a.measurements.position[1:])
    with pytest.raises(ParameterError, match="member_offset"):
        simulate(plants, PD, default_reference(), t_final=0.1, effects=effects, seed=42, member_offset=-1)

    # the plants repeated in blocks with member_period: every block sees the run's own noise and roads
    stacked = simulate(PlantBatch(np.tile(plants.values, (3, 1))), PD, default_reference(), t_final=3.0,
                       effects=effects, seed=42, member_period=plants.size, chunk_size=4)
    for k in range(3):
        block = slice(k * plants.size, (k + 1) * plants.size)
        np.testing.assert_array_equal(stacked.states[block], a.states)
        np.testing.assert_array_equal(stacked.measurements.position[block], a.measurements.position)
    shifted = simulate(PlantBatch(np.tile(plants.values, (2, 1))), PD, default_reference(), t_final=3.0,
                       effects=effects, seed=42, member_period=plants.size, member_offset=1)
    moved = simulate(plants, PD, default_reference(), t_final=3.0, effects=effects, seed=42, member_offset=1)
    assert not np.array_equal(moved.states, a.states)
    for k in range(2):  # each block: the plants numbered from member_offset
        np.testing.assert_array_equal(shifted.states[k * plants.size:(k + 1) * plants.size], moved.states)
    for bad in (0, 2.5, True):
        with pytest.raises(ParameterError, match="member_period"):
            simulate(plants, PD, default_reference(), t_final=0.1, effects=effects, seed=42, member_period=bad)


def test_divergence_names_time_and_member() -> None:
    volts = np.zeros((4, 2))
    volts[:, 0] = DRIVE_U
    volts[2, 1] = 10.0  # member 2 turns at the rate limit (≈ 1.16 rad/s) until |γ| passes π/2
    with pytest.raises(SimulationDiverged, match=r"t = 1\.\d+ s in batch member 2: steer angle") as info:
        simulate(PLANT, OpenLoop(0.01, volts), STILL, t_final=3.0, initial_state=np.zeros((4, N_STATE)))
    assert info.value.batch_index == 2 and 1.2 < info.value.time < 1.6
    res = simulate(PLANT, OpenLoop(0.01, volts), STILL, t_final=3.0, initial_state=np.zeros((4, N_STATE)),
                   on_divergence="stop")
    np.testing.assert_array_equal(res.success, [True, True, False, True])
    assert "batch member 2" in res.message
    k = int(np.ceil(info.value.time / 0.01))
    assert np.all(np.isnan(res.states[2, k:])) and not np.any(np.isnan(res.states[2, :k]))
    assert np.all(np.abs(res.states[2, :k, GAMMA]) <= np.pi / 2)
    assert not np.any(np.isnan(res.states[[0, 1, 3]]))


def test_non_finite_controller_output_diverges() -> None:
    bad = OpenLoop(0.01, lambda t: (0.0, np.nan if t >= 0.5 else 0.0))
    with pytest.raises(SimulationDiverged, match=r"t = 0.5 s in batch member 0: controller output") as info:
        simulate(PLANT, bad, STILL, t_final=1.0)
    assert info.value.time == 0.5


def test_sliding_variable_and_lyapunov() -> None:
    res = simulate(PLANT, PD, default_reference(), t_final=3.0)
    lam = np.array([5.0, 20.0])  # SteerPD: (default, kp/kd)
    np.testing.assert_array_equal(res.sliding_lambda, lam)
    x = res.states[0]
    ref = default_reference().evaluate(res.t)
    s = (x[:, VELOCITY] - ref.velocity) + lam * (x[:, POSITION] - ref.position)  # eq. (5)
    np.testing.assert_allclose(res.sliding[0], s, rtol=1e-12, atol=1e-12)  # same arithmetic, rounding only
    m = inertia_matrix(x, PLANT)
    v = 0.5 * np.einsum("ti,tij,tj->t", s, m, s)  # eq. (6)
    np.testing.assert_allclose(res.lyapunov[0], v, rtol=1e-12)
    np.testing.assert_allclose(res.error[0], ref.position - x[:, POSITION], rtol=0, atol=0)
    other = simulate(PLANT, PD, default_reference(), t_final=0.5, sliding_lambda=8.0)
    np.testing.assert_array_equal(other.sliding_lambda, [8.0, 8.0])


def test_record_modes_and_summary() -> None:
    full = simulate(PLANT, PD, default_reference(), t_final=5.0)
    metrics = simulate(PLANT, PD, default_reference(), t_final=5.0, record="metrics")
    summary = simulate(PLANT, PD, default_reference(), t_final=5.0, record="summary")
    every = simulate(PLANT, PD, default_reference(), t_final=5.0, record_every=10)
    assert metrics.states is None and metrics.measurements is None and metrics.torque is None
    np.testing.assert_array_equal(metrics.error, full.error)
    assert summary.t.size == 0 and summary.error is None and summary.reference is None
    np.testing.assert_array_equal(every.t, full.t[::10])
    np.testing.assert_array_equal(every.states, full.states[:, ::10])
    # the streaming summary equals the metrics module's definitions on the full trajectories (trapezoid rule,
    # written out here by hand; same sums in another order: rounding only, hence rtol 1e-12)
    e, u, dt = full.error[0], full.voltage[0], 0.01
    sm = summary.summary
    trap = lambda x: (x.sum(axis=0) - 0.5 * (x[0] + x[-1])) * dt  # noqa: E731
    np.testing.assert_allclose(sm.rms_error[0], np.sqrt(trap(e * e) / 5.0), rtol=1e-12)
    np.testing.assert_allclose(sm.max_abs_error[0], np.abs(e).max(axis=0), rtol=0)
    np.testing.assert_allclose(sm.integral_abs_error[0], trap(np.abs(e)), rtol=1e-12)
    np.testing.assert_allclose(sm.voltage_square_integral[0], trap(u * u), rtol=1e-12)
    np.testing.assert_allclose(sm.voltage_total_variation[0], np.abs(np.diff(u, axis=0)).sum(axis=0), rtol=1e-12)
    for j in range(2):
        np.testing.assert_allclose(sm.rms_error[0, j], metrics_module.rms(e[:, j], full.t), rtol=1e-12)
    # the result's own metrics are the metrics module's, on the recorded signals, whatever was recorded
    m_full, m_rec = full.metrics(), metrics.metrics()
    assert m_full == m_rec
    assert m_full["rms_error_deg"] == pytest.approx(np.degrees(sm.rms_error[0, 1]), rel=1e-12)
    np.testing.assert_allclose(sm.max_lyapunov[0], full.lyapunov[0].max(), rtol=0)
    np.testing.assert_array_equal(sm.final_state[0], full.states[0, -1])
    assert sm.samples[0] == 501


def test_save_npz_and_csv(tmp_path) -> None:
    res = simulate(PLANT, PD, default_reference(), t_final=1.0)
    res.save_npz(tmp_path / "run.npz")
    with np.load(tmp_path / "run.npz") as data:
        np.testing.assert_array_equal(data["states"], res.states)
        np.testing.assert_array_equal(data["reference_velocity"], res.reference.velocity)
        assert str(data["message"]) == "ok"
    res.save_csv(tmp_path / "run.csv")
    table = np.genfromtxt(tmp_path / "run.csv", delimiter=",", names=True)
    assert table.size == res.t.size
    np.testing.assert_array_equal(table["states_gamma"], res.states[0, :, GAMMA])
    np.testing.assert_array_equal(table["voltage_steer"], res.voltage[0, :, 1])
    summary = simulate(PLANT, PD, default_reference(), t_final=1.0, record="summary")
    summary.save_csv(tmp_path / "summary.csv")
    rows = np.genfromtxt(tmp_path / "summary.csv", delimiter=",", names=True)
    # written with %.17g, which round-trips a double exactly
    assert rows["rms_error_steer"] == pytest.approx(summary.summary.rms_error[0, 1], rel=1e-15)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.npz", "summary.csv"]  # no temp files


def test_argument_errors() -> None:
    ref = default_reference()
    with pytest.raises(TypeError):
        simulate(PLANT, PD, ref, t_final=1.0, dt=1e-3)  # type: ignore[call-arg]
    with pytest.raises(ParameterError, match=r"plant_dt = 0.003 must divide"):
        simulate(PLANT, PD, ref, t_final=1.0, plant_dt=3e-3)
    with pytest.raises(ParameterError, match=r"t_final = 1.005 must be a multiple"):
        simulate(PLANT, PD, ref, t_final=1.005)
    with pytest.raises(ParameterError, match=r"differs from the controller"):
        simulate(PLANT, PD, ref, t_final=1.0, control_period=0.02)
    with pytest.raises(ParameterError, match=r"plant_dt = 0.005 s is too long"):
        simulate(PLANT, PD, ref, t_final=1.0, plant_dt=5e-3)
    with pytest.raises(ParameterError, match=r"record = 'all'"):
        simulate(PLANT, PD, ref, t_final=1.0, record="all")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"StateBounds.speed"):
        StateBounds(speed=-1.0)
    with pytest.raises(ParameterError, match=r"initial_state must broadcast"):
        simulate(PLANT, PD, ref, t_final=1.0, initial_state=np.zeros(3))


def test_trapezoid_beyond_its_duration() -> None:
    # 20 s on the 12 s profile: the reference holds its final value and the PD holds the steer near 0
    res = simulate(PLANT, PD, ReferenceTrajectory(ConstantVelocity(1.0), Trapezoid()), t_final=20.0,
                   record="metrics")
    assert np.all(res.reference.position[0, res.t >= 12.0, 1] == 0.0)
    # dead band of the PD against the rolling friction: |e| ≤ τsf / (kp · torque per volt) = 15 / 1024 rad
    assert np.all(np.abs(res.error[0, res.t >= 14.0, 1]) <= 15.0 / (40.0 * PLANT.steer_motor.torque_per_volt) + 1e-3)


def test_the_summary_of_a_batch_with_a_diverged_member_is_each_member_run_alone() -> None:
    """batch == loop for the streaming summary: a member that diverges is left out from its divergence on (its
    sums frozen, its last valid sample kept) while the others go on; each member's summary equals its own run's,
    bit for bit, and the diverged member's equals the hand-written reductions over its samples before it."""
    volts = np.zeros((4, 2))
    volts[:, 0] = DRIVE_U
    volts[2, 1] = 10.0  # member 2 passes |γ| = π/2 at t ≈ 1.4 s (test_divergence_names_time_and_member)
    x0 = np.zeros((4, N_STATE))
    batch = simulate(PLANT, OpenLoop(0.01, volts), STILL, t_final=3.0, initial_state=x0, on_divergence="stop",
                     record="summary")
    full = simulate(PLANT, OpenLoop(0.01, volts), STILL, t_final=3.0, initial_state=x0, on_divergence="stop")
    assert batch.success.tolist() == [True, True, False, True]
    for b in range(4):
        alone = simulate(PLANT, OpenLoop(0.01, volts[b:b + 1]), STILL, t_final=3.0, initial_state=x0[b:b + 1],
                         on_divergence="stop", record="summary")
        for f in dataclasses.fields(alone.summary):
            np.testing.assert_array_equal(getattr(batch.summary, f.name)[b], getattr(alone.summary, f.name)[0],
                                          err_msg=f"member {b}: {f.name}")
    e, u = full.error[2], full.voltage[2]
    valid = np.all(np.isfinite(full.states[2]), axis=1)
    k = int(valid.sum())
    assert 100 < k < 300 and valid[:k].all()  # the samples before the divergence
    sm = batch.summary
    assert sm.samples[2] == k
    np.testing.assert_array_equal(sm.final_state[2], full.states[2, k - 1])
    np.testing.assert_array_equal(sm.max_abs_error[2], np.abs(e[:k]).max(axis=0))
    np.testing.assert_array_equal(sm.max_abs_voltage[2], np.abs(u[:k]).max(axis=0))
    np.testing.assert_allclose(sm.voltage_total_variation[2], np.abs(np.diff(u[:k], axis=0)).sum(axis=0),
                               rtol=1e-12)
    trap = (e[:k] ** 2).sum(axis=0) - 0.5 * (e[0] ** 2 + e[k - 1] ** 2)
    np.testing.assert_allclose(sm.rms_error[2], np.sqrt(trap / (k - 1)), rtol=1e-12)
