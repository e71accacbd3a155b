"""Between samples (issue 21 item 3): the current limiter's condition against the plant's own actuator code,
Lemma B against an independent integration with adversarial inputs, and the default certificate's region
between its samples."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stablefuzzy as sf
from stablefuzzy.plant.actuator import _row, current_rate_row
from stablefuzzy.stability.axis import axis_params, discretise
from stablefuzzy.stability.between import GRID, between_rows

UNC = sf.ParameterUncertainty.load()
NOM = UNC.nominal
MOTOR = NOM.steer_motor
KC, IMAX = MOTOR.current_loop_bandwidth, MOTOR.current_limit


def _fast_vertex_axis(speed: float = 0.5):
    i = UNC.interval
    plant = NOM.with_values({"vehicle.steer_inertia": i("vehicle.steer_inertia")[0],
                             "steer_motor.resistance": i("steer_motor.resistance")[0],
                             "steer_motor.torque_constant": i("steer_motor.torque_constant")[1],
                             "steer_motor.back_emf_constant": i("steer_motor.back_emf_constant")[1],
                             "steer_motor.efficiency": i("steer_motor.efficiency")[1],
                             "vehicle.cs2": i("vehicle.cs2")[0]})
    return plant, axis_params(plant, MOTOR, speed=speed)


def _rhs(ax):
    """(e, ė, i)' with the held (τ, ė_h) and w, written from the axis parameters (not from axis.py's matrix)."""
    def f(_t, x, tau, edot_h, w):
        _e, de, cur = x
        volts = ax.inverse_gain * tau - ax.compensated_back_emf * edot_h  # V = g τ + K̂b n ω_h, ω_h = −ė_h
        return [de, (-ax.torque_per_amp * cur - ax.damping * de + w) / ax.inertia,
                (volts + ax.back_emf * de - ax.resistance * cur) / ax.inductance]  # back-EMF Kb n ω, ω = −ė
    return f


def test_the_limiter_acts_exactly_where_its_row_leaves_the_bound() -> None:
    """The plant's current_rate_row clips the rate iff |i + i'/k_c| > I_max, i' the unclipped rate; drawn near
    the boundary (|row| = I_max (1 ± 1e-6)) where a wrong coefficient would show."""
    plant, ax = _fast_vertex_axis()
    p = _row(plant.steer_motor)
    rng = np.random.default_rng(21)
    for _ in range(400):
        edot, tau, edot_h = rng.uniform(-0.8, 0.8), rng.uniform(-110, 110), rng.uniform(-0.8, 0.8)
        vm = ax.inverse_gain * tau - ax.compensated_back_emf * edot_h

        def free(cur: float, vm: float = vm, edot: float = edot) -> float:
            return (vm + ax.back_emf * edot - ax.resistance * cur) / ax.inductance
        # the row i + free(i)/k_c is affine in i: put it at ±I_max (1 ± 1e-6)
        slope = 1.0 - ax.resistance / (ax.inductance * KC)
        target = rng.choice([-1.0, 1.0]) * IMAX * (1.0 + rng.choice([-1e-6, 1e-6]))
        cur = (target - free(0.0) / KC) / slope
        rate = current_rate_row(p, 0, vm, cur, -edot)  # the plant's own Kb n ω, ω = ω_d − ė with ω_d = 0
        row = cur + free(cur) / KC
        assert abs(row - target) < 1e-9 * IMAX
        clipped = not np.isclose(rate, free(cur), rtol=1e-12, atol=1e-9)
        assert clipped == (abs(row) > IMAX), (row, rate, free(cur))


@pytest.mark.parametrize("seed", range(6))
def test_lemma_b_bounds_every_instant_against_an_independent_integration(seed: int) -> None:
    """sup over the period of |ė|, |i| and the limiter row, from y(0) aimed at each row's value mid-cell and a
    bang-bang w with random switching times, integrated by solve_ivp (Radau) and read on 4,000 points: never
    above Lemma B's bound (grid value + allowance + w̄ × kernel)."""
    _plant, ax = _fast_vertex_axis()
    loop = discretise(ax, period=0.01, lambda_=5.0)
    rows = between_rows(loop, current_loop_bandwidth=KC)
    rng = np.random.default_rng(seed)
    w_bar, f = 6.0, _rhs(ax)
    fam_rows = [np.array([0, 1, 0, 0, 0.0]), np.array([0, 0, 1, 0, 0.0]),
                np.r_[0.0, ax.back_emf, -ax.resistance, ax.inverse_gain, -ax.compensated_back_emf]
                / (ax.inductance * KC) + np.array([0, 0, 1, 0, 0.0])]
    for trial in range(8):
        # the initial (e, ė, i, τ) aimed at the largest value of one family's row at a random mid-cell time
        fam = trial % 3
        q = rng.integers(0, GRID)
        sel = np.flatnonzero(rows.family == fam)
        lo, hi = rows.x[sel[q]], rows.x[sel[q + 1]]
        direction = np.r_[0.5 * (lo + hi), 0.5 * (rows.b[sel[q]] + rows.b[sel[q + 1]])]
        scale = np.array([0.1, 0.7, 25.0, 100.0])
        z = np.sign(direction) * scale * rng.uniform(0.6, 1.0, 4)
        x0, tau = z[:3], z[3]
        switches = np.sort(rng.uniform(0, 0.01, rng.integers(1, 6)))
        edges = np.r_[0.0, switches, 0.01]
        sign = rng.choice([-1.0, 1.0])
        state, values = x0, []
        for j in range(len(edges) - 1):
            w = sign * w_bar * (-1) ** j
            sol = solve_ivp(f, (edges[j], edges[j + 1]), state, method="Radau", rtol=1e-11, atol=1e-12,
                            dense_output=True, args=(tau, x0[1], w))
            t = np.linspace(edges[j], edges[j + 1], 800)
            y = sol.sol(t)
            full = np.vstack([y, np.full_like(t, tau), np.full_like(t, x0[1])])
            values.append(np.array([r @ full for r in fam_rows]))
            state = sol.y[:, -1]
        sup = np.abs(np.hstack(values)).max(axis=1)
        # Lemma B with B = the deterministic part's largest |ė|, |i| at the grid, |τ|, |ė_h|
        at_grid = np.abs(rows.x @ x0 + rows.b * tau)
        big = {"edot": at_grid[rows.family == 0].max(), "i": at_grid[rows.family == 1].max()}
        for k in range(3):
            s = rows.family == k
            bound = (at_grid[s].max() + rows.curvature[s][0] @ np.array([0, big["edot"], big["i"], abs(tau),
                                                                          abs(x0[1])])
                     + w_bar * rows.kernel[s][0])
            assert sup[k] <= bound * (1 + 1e-9), (k, sup[k], bound)


def test_the_default_regions_hold_between_samples(sampled) -> None:
    """The smc's invariant ellipsoid (S1): from the state on V = c_max that maximises each limiter or rate row,
    with τ at the sector's ends ± ν̄ and a bang-bang w of w̄, one period at the fast vertex integrated
    independently: |ė| ≤ ω_max − |ω_d|, |i| ≤ I_max and the limiter's row ≤ I_max at every one of 4,000 instants."""
    cert = sampled["smc"]
    assert cert.region["condition"] == "S1"
    p, level = np.array(cert.region["lyapunov_matrix"]), cert.region["lyapunov_level"]
    assumed = cert.region["assumed"]
    edot_limit = assumed["steer_rate_max_rad_per_s"] - assumed["reference_rate_max_rad_per_s"]
    w_bar, sec = assumed["disturbance_n_m"], cert.sector
    plant, ax = _fast_vertex_axis()
    lam = cert.region["lambda_per_s"]
    c = np.array([lam, 1.0, 0.0])
    f = _rhs(ax)
    p_inv = np.linalg.inv(p)
    limiter = np.r_[ax.back_emf, -ax.resistance] / (ax.inductance * KC)
    worst = {"edot": 0.0, "i": 0.0, "limiter": 0.0}
    rng = np.random.default_rng(3)
    for m in (np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), np.array([0, limiter[0], 1 + limiter[1]]),
              *rng.normal(size=(6, 3))):
        for sgn in (1.0, -1.0):
            x0 = sgn * np.sqrt(level) * p_inv @ m / np.sqrt(m @ p_inv @ m)
            for kappa in (sec["alpha_n_m_s_per_rad"], sec["beta_n_m_s_per_rad"]):
                for nu in (-sec["band_torque_n_m"], sec["band_torque_n_m"]):
                    tau = kappa * (c @ x0) + nu
                    for w in (-w_bar, w_bar):
                        sol = solve_ivp(f, (0.0, 0.01), x0, method="Radau", rtol=1e-10, atol=1e-12,
                                        dense_output=True, args=(tau, x0[1], w))
                        _e, de, cur = sol.sol(np.linspace(0, 0.01, 4000))
                        volts = ax.inverse_gain * tau - ax.compensated_back_emf * x0[1]
                        rate = (volts + ax.back_emf * de - ax.resistance * cur) / ax.inductance
                        worst["edot"] = max(worst["edot"], np.abs(de).max() / edot_limit)
                        worst["i"] = max(worst["i"], np.abs(cur).max() / IMAX)
                        worst["limiter"] = max(worst["limiter"], np.abs(cur + rate / KC).max() / IMAX)
    assert max(worst.values()) <= 1.0, worst
    assert plant is not None


@pytest.mark.parametrize("count", [1, 41, 400])
def test_the_grid_exponentials_are_those_of_each_instant(count: int) -> None:
    """e^{F k h}, k < count, built from two exponentials and their powers, equal scipy's expm at each instant
    (the stiff augmented F of the fast vertex, whose current pole is ≈ R/L = 185 1/s)."""
    from scipy.linalg import expm

    from stablefuzzy.stability.between import _uniform_exponentials

    f = discretise(_fast_vertex_axis()[1], period=0.01, lambda_=5.0).augmented
    h = 0.01 / 400
    got = _uniform_exponentials(f, h, count)
    want = np.array([expm(f * (k * h)) for k in range(count)])
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
