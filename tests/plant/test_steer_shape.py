"""The linkage's inertia shape in the plant that runs (issue 25 items 1-2): M(γ), its Christoffel term, K₂.

Independent references: the four-bar of :mod:`stablefuzzy.plant.linkage` (itself checked against the sympy
derivation), central differences, energy along trajectories integrated by scipy, dense samples and hypothesis
draws aimed at the pieces' ends and the limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import GAMMA, N_STATE, OMEGA, V, load_params
from stablefuzzy.plant.agv import (
    accelerations,
    coriolis_friction,
    inertia_matrix,
    kinetic_energy,
    parameter_vector,
    regressor,
)
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantBatch
from stablefuzzy.plant.steer_shape import SHAPE_INTERVALS, shape, shape_bounds, vehicle_linkage

PLANT = load_params()
LIMIT = PLANT.vehicle.steer_angle_limit
#: A stress linkage: wheels 60 % of Mω, a short arm at a steep angle (h' ≈ 8× the default's).
STRESS = PLANT.with_values({"vehicle.steer_wheel_share": 0.6, "vehicle.steer_arm_angle": math.radians(66.0)})


def _values(plant, n):  # type: ignore[no-untyped-def]
    return np.repeat(plant.to_array()[None], n, axis=0)


@pytest.mark.parametrize("plant", [PLANT, STRESS], ids=["default", "stress"])
def test_the_interpolant_is_the_four_bar_to_1e9(plant) -> None:  # type: ignore[no-untyped-def]
    gamma = np.linspace(-LIMIT, LIMIT, 20001)
    link = vehicle_linkage(plant.vehicle)
    mw = plant.vehicle.steer_inertia
    got = shape(gamma, _values(plant, gamma.size))
    np.testing.assert_allclose(mw * got[:, 0], link.steer_inertia(gamma), rtol=0, atol=1e-9 * mw)
    np.testing.assert_allclose(mw * got[:, 1], link.steer_inertia_derivative(gamma), rtol=0, atol=1e-6 * mw)


def test_the_derivative_is_exact_for_the_interpolant_with_second_order_differences() -> None:
    # H' must be the derivative of H itself (energy, regressor): central differences converge to it at O(ε²).
    rng = np.random.default_rng(3)
    gamma = np.concatenate([rng.uniform(-0.7, 0.7, 50), [0.3, -0.45, 0.6]])
    gamma = gamma[np.abs(np.abs(gamma) - LIMIT) > 1e-3]  # away from the C¹ joint at the limit
    v = _values(STRESS, gamma.size)
    exact = shape(gamma, v)[:, 1]
    errors = []
    for eps in (1e-3, 5e-4):
        fd = (shape(gamma + eps, v)[:, 0] - shape(gamma - eps, v)[:, 0]) / (2 * eps)
        errors.append(np.abs(fd - exact))
    mask = errors[0] > 1e-10  # where the difference is not at rounding level
    ratio = errors[0][mask] / errors[1][mask]
    # inside one piece the cubic's central difference error is exactly ε² H'''/6: ratio 4 (crossing a node: ≤ 4)
    assert np.median(ratio) == pytest.approx(4.0, rel=0.05)
    assert np.all(errors[1] < 1e-5)


def test_even_shape_odd_slope_and_tangent_continuation() -> None:
    gamma = np.linspace(0.0, 1.2, 301)
    v = _values(STRESS, gamma.size)
    plus, minus = shape(gamma, v), shape(-gamma, v)
    np.testing.assert_array_equal(plus[:, 0], minus[:, 0])
    np.testing.assert_array_equal(plus[:, 1], -minus[:, 1])
    end = shape(np.array([LIMIT]), v[:1])[0]
    far = gamma > LIMIT
    np.testing.assert_allclose(plus[far, 0], end[0] + end[1] * (gamma[far] - LIMIT), rtol=1e-14)
    np.testing.assert_allclose(plus[far, 1], end[1], rtol=1e-14)
    just = shape(np.array([LIMIT * (1 - 1e-12)]), v[:1])[0]  # C¹ at the joint
    assert just == pytest.approx(end, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    gamma_max=st.one_of(
        st.floats(0.005, 0.9),
        st.integers(1, SHAPE_INTERVALS).map(lambda k: k * LIMIT / SHAPE_INTERVALS),  # at a node
        st.just(LIMIT),
    ),
    share=st.sampled_from([0.1, 0.6, 0.95]),
)
def test_shape_bounds_enclose_dense_samples_and_are_tight(gamma_max: float, share: float) -> None:
    plant = STRESS.with_values({"vehicle.steer_wheel_share": share})
    b = shape_bounds(plant.vehicle, gamma_max)
    gamma = np.linspace(-gamma_max, gamma_max, 8001)
    got = shape(gamma, _values(plant, gamma.size))
    assert b.low <= got[:, 0].min() and got[:, 0].max() <= b.high
    assert np.abs(got[:, 1]).max() <= b.slope
    # tight: the sampled extremes reach the bounds to the grid's resolution
    assert b.high - got[:, 0].max() <= 1e-6 and b.slope - np.abs(got[:, 1]).max() <= 1e-4 * max(b.slope, 1e-3)


def test_shape_bounds_agree_with_the_linkages_ball_arithmetic() -> None:
    for plant in (PLANT, STRESS):
        link = vehicle_linkage(plant.vehicle)
        mw = plant.vehicle.steer_inertia
        b = shape_bounds(plant.vehicle, LIMIT)
        rng = link.inertia_range(LIMIT)
        rate = link.inertia_rate_bound(LIMIT, 1.0)  # a sound upper bound of |dMω/dγ| (ω = 1)
        assert mw * b.high == pytest.approx(float(link.steer_inertia(LIMIT)[0]), rel=1e-9)  # g grows with |γ|
        assert mw * b.high <= rng.high
        assert mw * b.slope <= rate * (1 + 1e-6)  # the interpolant's slope is within 1e-6 of the linkage's
        assert mw * b.slope >= 0.98 * rate  # and the ball bound is within 2 % of it (2048 cuts)


def test_no_wheel_share_means_constant_inertia() -> None:
    plant = PLANT.with_values({"vehicle.steer_wheel_share": 0.0})
    b = shape_bounds(plant.vehicle, 0.5)
    assert b.slope == 0.0 and b.low <= 1.0 <= b.high and b.high - b.low < 1e-11
    with pytest.raises(ParameterError, match="steer_wheel_share"):
        vehicle_linkage(plant.vehicle)


# ---- the plant's eq. (1)-(2) with M(γ) --------------------------------------------------------------------------
def _random_states(n: int, seed: int, gamma_max: float = 0.6) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.zeros((n, N_STATE))
    s[:, GAMMA] = rng.uniform(-gamma_max, gamma_max, n)
    s[:, V] = rng.uniform(-2, 2, n)
    s[:, OMEGA] = rng.choice([-1, 1], n) * rng.uniform(0.06, 1.5, n)  # outside the stick band
    return s


def test_regressor_identity_with_the_linkage_to_1e12() -> None:
    s = _random_states(300, 11)
    acc = np.random.default_rng(12).uniform(-3, 3, (300, 2))
    for plant in (PLANT, STRESS):
        w = regressor(s, acc, plant)
        omega = parameter_vector(plant)[0]
        m, q = inertia_matrix(s, plant), coriolis_friction(s, plant)
        np.testing.assert_allclose(w @ omega, np.einsum("bij,bj->bi", m, acc) + q, rtol=0, atol=1e-12 * 1e3)


def test_steer_row_carries_the_four_bars_christoffel_term() -> None:
    # Q_steer − (Cs1 ω² + Cs2 v ω + τsf sgn ω) = ½ dMω/dγ ω², with dMω/dγ from the four-bar (independent).
    s = _random_states(200, 5, LIMIT)  # the stress four-bar does not assemble much beyond its limit
    plant = STRESS
    vh = plant.vehicle
    link = vehicle_linkage(vh)
    q = coriolis_friction(s, plant)[:, 1]
    w, v = s[:, OMEGA], s[:, V]
    b = np.where(np.abs(v) < vh.friction_blend_speed, (1 - (v / vh.friction_blend_speed) ** 2) ** 2, 0.0)
    tsf = vh.steer_friction_rolling * (1 - b) + vh.steer_friction_standstill * b
    rest = vh.cs1 * w * w + vh.cs2 * v * w + tsf * np.sign(w)
    expected = 0.5 * link.steer_inertia_derivative(s[:, GAMMA]) * w * w
    np.testing.assert_allclose(q - rest, expected, rtol=0, atol=1e-5)
    m = inertia_matrix(s, plant)
    np.testing.assert_allclose(m[:, 1, 1], link.steer_inertia(s[:, GAMMA]), rtol=0, atol=1e-8)


def test_mdot_minus_two_c_is_skew_along_the_plant() -> None:
    # Ṁ = dM/dγ ω by central differences of the plant's own M(γ); C s with Cs1 = Cs2 = 0, no friction.
    plant = STRESS.with_values({"vehicle.cs1": 0.0, "vehicle.cs2": 0.0, "vehicle.cd1": 0.0, "vehicle.cd2": 0.0,
                                "vehicle.steer_friction_rolling": 0.0, "vehicle.steer_friction_standstill": 0.0})
    s = _random_states(100, 8)
    eps = 1e-6
    up, dn = s.copy(), s.copy()
    up[:, GAMMA] += eps * s[:, OMEGA]
    dn[:, GAMMA] -= eps * s[:, OMEGA]
    mdot = (inertia_matrix(up, plant) - inertia_matrix(dn, plant)) / (2 * eps)
    c22 = coriolis_friction(s, plant)[:, 1] / s[:, OMEGA]  # the steer row's ω² term is C22 ω
    skew = mdot[:, 1, 1] - 2 * c22
    rng = np.random.default_rng(9)
    x = rng.normal(size=100)
    assert np.max(np.abs(x * skew * x)) < 1e-7
    assert np.max(np.abs(mdot[:, 1, 1])) > 0.1  # the term is exercised (stress linkage)


@pytest.mark.parametrize("coupled", [False, True])
def test_energy_is_conserved_with_friction_and_inputs_off(coupled: bool) -> None:
    """T = ½ Mv v² + N v ω + ½ Mω h(γ) ω² is constant along eq. (1) with τ = 0 and no dissipation, γ sweeping
    through pieces and beyond the limit; a planted error (the Christoffel term doubled) is detected."""
    zero = {k: 0.0 for k in ("vehicle.cs1", "vehicle.cs2", "vehicle.cd1", "vehicle.cd2", "vehicle.drive_viscous",
                             "vehicle.drive_friction", "vehicle.steer_friction_rolling",
                             "vehicle.steer_friction_standstill")}
    plant = PlantBatch.from_params(STRESS.with_values({**zero, "vehicle.coupling_inertia": 2.0 if coupled else 0.0}))
    steer_inertia = float(plant.column("vehicle.steer_inertia")[0])
    s0 = np.zeros(N_STATE)
    s0[GAMMA], s0[V], s0[OMEGA] = -0.55, 1.0, 1.2

    def rhs(_t, y, factor=1.0):  # type: ignore[no-untyped-def]
        s = s0.copy()
        s[GAMMA], s[V], s[OMEGA] = y[0], y[1], y[2]
        acc = accelerations(s[None], 0.0, plant)[0]
        if factor != 1.0:  # the planted fault: add (factor − 1) × the Christoffel torque
            extra = (factor - 1) * 0.5 * steer_inertia * shape(s[None, GAMMA], plant.values)[0, 1]
            acc = acc - np.linalg.solve(inertia_matrix(s[None], plant)[0], [0.0, extra * y[2] ** 2])
        return [y[2], acc[0], acc[1]]

    def drift(factor: float) -> float:
        sol = solve_ivp(rhs, (0.0, 0.9), [s0[GAMMA], s0[V], s0[OMEGA]], method="DOP853", rtol=1e-11, atol=1e-11,
                        dense_output=True, args=(factor,))
        t = np.linspace(0, 0.9, 200)
        y = sol.sol(t)
        s = np.repeat(s0[None], t.size, axis=0)
        s[:, GAMMA], s[:, V], s[:, OMEGA] = y
        e = kinetic_energy(s, plant)
        assert np.ptp(s[:, GAMMA]) > 1.0  # the sweep crossed most of the envelope and the limit
        return float(np.max(np.abs(e - e[0])) / e[0])

    assert drift(1.0) < 1e-9
    assert drift(2.0) > 1e-4


def test_batch_of_mixed_linkages_equals_one_by_one() -> None:
    s = _random_states(6, 21)
    batch = PlantBatch(np.stack([PLANT.to_array(), STRESS.to_array()] * 3))
    together = coriolis_friction(s, batch)
    alone = np.stack([coriolis_friction(s[i:i + 1], batch.member(i))[0] for i in range(6)])
    np.testing.assert_array_equal(together, alone)


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [("vehicle.steer_wheel_share", 1.0, "steer_wheel_share"), ("vehicle.steer_arm_angle", 1.6, "steer_arm_angle"),
     ("vehicle.steer_arm_length", 0.4, "not a valid steering linkage")],
)
def test_bad_linkage_fields_are_named(name: str, value: float, match: str) -> None:
    assert name in PARAMETER_NAMES
    with pytest.raises(ParameterError, match=match):
        PLANT.with_values({name: value})
