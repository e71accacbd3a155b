"""The Ackermann steering linkage (issue 25): four-bar, Mω(γ), its Coriolis term and the sound bound on |Ṁ|.

References are independent of the module's formulas: the four-bar solved by root finding on the tie rod's length
(scipy ``brentq``), central differences, the offline sympy derivation (``derivations/steer_linkage.py`` and the
JSON it writes), a tight-tolerance ``solve_ivp`` run for energy, and dense sampling against the interval bound.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import SteerStops, load_params
from stablefuzzy.plant.linkage import DEFAULT_LINKAGE, LEFT, RIGHT, InertiaRange, SteerLinkage

ROOT = Path(__file__).resolve().parents[2]
DERIVATION = ROOT / "derivations" / "steer_linkage.py"
OUTPUT = ROOT / "derivations" / "steer_linkage_output.json"
K = DEFAULT_LINKAGE
GAMMA_MAX = K.steer_limit
ENVELOPE = np.linspace(-GAMMA_MAX, GAMMA_MAX, 41)
#: The sound bounds use python-flint's ball arithmetic (the rest of the module is NumPy only).
needs_flint = pytest.mark.skipif(importlib.util.find_spec("flint") is None, reason="needs python-flint")


# ---- an independent four-bar: rotation matrices and the tie rod's length, solved by brentq -------------------
def _rot(angle: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _rod_excess(lk: SteerLinkage, dl: float, dr: float) -> float:
    """|A(δ_L) − B(δ_R)| − l: arms a(−sin β, ∓cos β) at straight ahead, rotated with their knuckles."""
    b, a, half = lk.arm_angle, lk.arm_length, lk.kingpin_track / 2
    tip_l = np.array([0.0, half]) + a * _rot(dl, np.array([-math.sin(b), -math.cos(b)]))
    tip_r = np.array([0.0, -half]) + a * _rot(dr, np.array([-math.sin(b), math.cos(b)]))
    return float(np.linalg.norm(tip_l - tip_r)) - (lk.kingpin_track - 2 * a * math.cos(b))


def _right_by_root(lk: SteerLinkage, dl: float) -> float:
    # the crossed assembly lies beyond δ_R < −1.6 rad for these geometries: ±0.5 rad around δ_L holds one root
    return brentq(lambda dr: _rod_excess(lk, dl, dr), dl - 0.5, dl + 0.5, xtol=1e-15, rtol=8.9e-16)


def _left_by_root(lk: SteerLinkage, gamma: float) -> float:
    # |δ_L − γ| < 0.06 rad on the envelope; a wider bracket would leave the four-bar's assembly range
    return brentq(lambda dl: dl + _right_by_root(lk, dl) - 2 * gamma, gamma - 0.12, gamma + 0.12,
                  xtol=1e-15, rtol=8.9e-16)


# ---- (a) the reflected wheel angles are the four-bar's ------------------------------------------------------
def test_four_bar_closed_form_matches_root_finding() -> None:
    dl = np.linspace(-0.45, 0.56, 23)
    ref = np.array([_right_by_root(K, x) for x in dl])
    # brentq to 1e-15 on a residual with unit slope; the closed form is exact to rounding
    np.testing.assert_allclose(K.four_bar_output(dl), ref, rtol=0, atol=1e-13)


def test_wheel_angles_match_root_finding_over_the_envelope() -> None:
    ref = np.array([[_left_by_root(K, g), 0.0] for g in ENVELOPE])
    ref[:, RIGHT] = 2 * ENVELOPE - ref[:, LEFT]
    np.testing.assert_allclose(K.wheel_angles(ENVELOPE), ref, rtol=0, atol=1e-13)  # nested brentq to 1e-15
    for (dl, dr) in K.wheel_angles(ENVELOPE[::5]):
        assert abs(_rod_excess(K, dl, dr)) < 1e-15  # the tie rod keeps its length (to rounding of 0.7 m)


# ---- (g) Ackermann geometry ---------------------------------------------------------------------------------
def test_straight_ahead_inner_wheel_and_mirror_symmetry() -> None:
    np.testing.assert_allclose(K.wheel_angles(0.0), [[0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(K.wheel_angle_derivatives(0.0), [[1.0, 1.0]], atol=1e-15)
    g = np.linspace(0.01, GAMMA_MAX, 50)
    left_turn, right_turn = K.wheel_angles(g), K.wheel_angles(-g)
    assert np.all(left_turn[:, LEFT] > left_turn[:, RIGHT]) and np.all(left_turn[:, RIGHT] > 0)  # inner = left
    assert np.all(-right_turn[:, RIGHT] > -right_turn[:, LEFT]) and np.all(right_turn[:, LEFT] < 0)
    np.testing.assert_allclose(right_turn[:, LEFT], -left_turn[:, RIGHT], atol=1e-15)  # δ_L(−γ) = −δ_R(γ)
    np.testing.assert_allclose(left_turn.mean(axis=1), g, atol=1e-15)  # γ is the mean angle
    np.testing.assert_allclose(K.steer_inertia(-g), K.steer_inertia(g), rtol=1e-15)  # Mω even
    np.testing.assert_allclose(K.steer_inertia_derivative(-g), -K.steer_inertia_derivative(g), rtol=1e-13)


def test_ackermann_error_against_the_cotangent_rule() -> None:
    g = np.concatenate([-ENVELOPE[:20], ENVELOPE[21:]])  # γ ≠ 0: cot is finite
    angles = np.abs(K.wheel_angles(g))
    inner, outer = angles.max(axis=1), angles.min(axis=1)
    excess = 1 / np.tan(outer) - 1 / np.tan(inner) - K.kingpin_track / K.wheelbase
    err = K.ackermann_error(g)
    # positive error = outer wheel turned too far = cot δ_o − cot δ_i short of T/L; and |error| small
    assert np.all(np.sign(err) * np.sign(g) == -np.sign(excess))
    assert K.ackermann_error(0.0)[0] == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(K.ackermann_error(-ENVELOPE), -K.ackermann_error(ENVELOPE), atol=1e-15)
    assert np.abs(K.ackermann_error(np.linspace(-GAMMA_MAX, GAMMA_MAX, 1001))).max() < math.radians(0.4)
    # the chosen β beats the trapezoid rule of thumb (arm lines meeting at the rear axle: tan β = 2L/T)
    thumb = dataclasses.replace(K, arm_angle=math.atan(2 * K.wheelbase / K.kingpin_track))
    assert np.abs(thumb.ackermann_error(ENVELOPE)).max() > 3 * np.abs(K.ackermann_error(ENVELOPE)).max()


# ---- (b) derivatives ------------------------------------------------------------------------------------------
def test_derivatives_match_central_differences() -> None:
    h = 1e-5  # truncation h² f'''/6 ≈ 1e-10, rounding 1e-16/h ≈ 1e-11: 1e-8 leaves a factor of 100
    g = np.linspace(-GAMMA_MAX + h, GAMMA_MAX - h, 37)
    fd = lambda fn: (fn(g + h) - fn(g - h)) / (2 * h)  # noqa: E731
    np.testing.assert_allclose(K.wheel_angle_derivatives(g), fd(K.wheel_angles), atol=1e-8)
    np.testing.assert_allclose(K.wheel_angle_second_derivatives(g), fd(K.wheel_angle_derivatives), atol=1e-8)
    np.testing.assert_allclose(K.steer_inertia_derivative(g), fd(K.steer_inertia), atol=1e-8)
    np.testing.assert_allclose(K.inertia_factor_derivative(g), fd(K.inertia_factor), atol=1e-8)
    np.testing.assert_allclose(K.wheel_angle_derivatives(g).sum(axis=1), 2.0, atol=1e-15)  # N(γ) = N exactly


def test_steer_inertia_is_linear_in_the_two_inertias() -> None:
    # Mω = J_c + J_w g(γ) with g from the geometry alone: the regressor of eq. (2) stays linear in (J_c, J_w)
    other = dataclasses.replace(K, wheel_inertia=0.7, column_inertia=1.3)
    np.testing.assert_allclose(other.inertia_factor(ENVELOPE), K.inertia_factor(ENVELOPE), rtol=0, atol=0)
    np.testing.assert_allclose(other.steer_inertia(ENVELOPE), 1.3 + 0.7 * K.inertia_factor(ENVELOPE), rtol=1e-15)


# ---- (c) the sympy derivation ---------------------------------------------------------------------------------
def _derivation_output() -> dict:
    return json.loads(OUTPUT.read_text(encoding="utf-8"))


def test_module_matches_the_sympy_derivation() -> None:
    out = _derivation_output()
    lk = SteerLinkage(**out["linkage"])
    assert lk == DEFAULT_LINKAGE  # the derivation covers the shipped linkage
    pts = out["points"]
    g = np.array([p["gamma"] for p in pts])
    w = np.array([p["omega"] for p in pts])
    column = lambda key: np.array([p[key] for p in pts])  # noqa: E731
    got = {
        "delta_left": lk.wheel_angles(g)[:, LEFT], "delta_right": lk.wheel_angles(g)[:, RIGHT],
        "ddelta_left": lk.wheel_angle_derivatives(g)[:, LEFT],
        "ddelta_right": lk.wheel_angle_derivatives(g)[:, RIGHT],
        "d2delta_left": lk.wheel_angle_second_derivatives(g)[:, LEFT],
        "d2delta_right": lk.wheel_angle_second_derivatives(g)[:, RIGHT],
        "steer_inertia": lk.steer_inertia(g), "steer_inertia_derivative": lk.steer_inertia_derivative(g),
        "coriolis_torque": lk.coriolis_torque(g, w), "ackermann_error": lk.ackermann_error(g),
    }
    for key, value in got.items():
        # 50-digit reference rounded to double; the module is exact to a few ulp (|values| ≤ 5)
        np.testing.assert_allclose(value, column(key), rtol=1e-12, atol=1e-12, err_msg=key)
    eqs = out["expressions"]
    assert eqs["velocity_terms"][1] == "Derivative(M_omega(gamma(t)), gamma(t))*Derivative(gamma(t), t)**2/2"


def _load_derivation() -> ModuleType:
    spec = importlib.util.spec_from_file_location("steer_linkage_derivation", DERIVATION)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_derivation_script_still_writes_the_checked_output() -> None:
    pytest.importorskip("sympy", reason="the offline derivation needs sympy")
    fresh = json.loads(json.dumps(_load_derivation().derive(), ensure_ascii=False))
    stored = _derivation_output()
    assert fresh["linkage"] == stored["linkage"] and fresh["expressions"] == stored["expressions"]
    for a, b in zip(fresh["points"], stored["points"], strict=True):
        assert a == pytest.approx(b, rel=1e-15, abs=1e-16)  # the same 50-digit numbers, rounded once


# ---- (d) energy of the free steer axis (and with the drive coupling) ---------------------------------------
def _free_motion(lk: SteerLinkage, *, mv: float, n: float, coriolis_factor: float = 0.5) -> tuple[float, float]:
    """Integrate T = ½ Mv v² + N v ω + ½ Mω(γ) ω² with no force from γ = −γ_max to +γ_max; max |ΔE|/E, E."""

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        gamma, v, w = y[1], y[2], y[3]
        m = np.array([[mv, n], [n, lk.steer_inertia(gamma)[0]]])
        rhs_ = -np.array([0.0, coriolis_factor * lk.steer_inertia_derivative(gamma)[0] * w * w])
        acc = np.linalg.solve(m, rhs_)
        return np.array([v, w, acc[0], acc[1]])

    def energy(y: np.ndarray) -> np.ndarray:
        return 0.5 * mv * y[2] ** 2 + n * y[2] * y[3] + 0.5 * lk.steer_inertia(y[1]) * y[3] ** 2

    def arrived(_t: float, y: np.ndarray) -> float:
        return y[1] - GAMMA_MAX

    arrived.terminal = True  # type: ignore[attr-defined]
    y0 = np.array([0.0, -GAMMA_MAX, 0.3, 1.2])
    sol = solve_ivp(rhs, (0.0, 10.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, events=arrived,
                    dense_output=True)
    assert sol.status == 1  # crossed the whole envelope
    t = np.linspace(0.0, sol.t[-1], 400)
    e = energy(sol.sol(t))
    return float(np.max(np.abs(e - e[0])) / e[0]), float(e[0])


@pytest.mark.parametrize("coupled", [False, True])
def test_energy_is_conserved_without_friction_and_inputs(coupled: bool) -> None:
    vehicle = load_params().vehicle
    n = vehicle.coupling_inertia if coupled else 0.0
    drift, _ = _free_motion(K, mv=vehicle.drive_mass, n=n)
    assert drift < 1e-10  # DOP853 at rtol = atol = 1e-12 over ~1 s: accumulated error of order 1e-11
    # planted fault: dMω/dγ ω² instead of ½ dMω/dγ ω² changes E by ≈ ½ ΔMω/Mω ≈ 0.07 % over the envelope
    wrong, _ = _free_motion(K, mv=vehicle.drive_mass, n=n, coriolis_factor=1.0)
    assert wrong > 1e-4


# ---- (e) skew symmetry from the Christoffel symbols --------------------------------------------------------
def test_mdot_minus_2c_is_skew_symmetric_at_random_states() -> None:
    rng = np.random.default_rng(25)
    gamma = rng.uniform(-GAMMA_MAX, GAMMA_MAX, 200)
    qd = rng.normal(0.0, 1.0, (200, 2))  # (v, ω)
    s = rng.normal(0.0, 1.0, (200, 2))
    dm = K.steer_inertia_derivative(gamma)
    # M(q) = [[Mv, N], [N, Mω(γ)]], q = (x, γ): Mv, N constant, only ∂M₂₂/∂γ ≠ 0;
    # C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k
    dmdq = np.zeros((200, 2, 2, 2))  # [b, i, j, k] = ∂M_ij/∂q_k
    dmdq[:, 1, 1, 1] = dm
    c = 0.5 * (np.einsum("bijk,bk->bij", dmdq, qd) + np.einsum("bikj,bk->bij", dmdq, qd)
               - np.einsum("bjki,bk->bij", dmdq, qd))
    mdot = np.einsum("bijk,bk->bij", dmdq, qd)
    quad = np.einsum("bi,bij,bj->b", s, mdot - 2 * c, s)
    np.testing.assert_allclose(quad, 0.0, atol=1e-15)
    cq = np.einsum("bij,bj->bi", c, qd)
    np.testing.assert_allclose(cq[:, 0], 0.0, atol=0)  # the drive row gets no linkage term (dN/dγ = 0)
    np.testing.assert_allclose(cq[:, 1], K.coriolis_torque(gamma, qd[:, 1]), rtol=1e-14)


# ---- (f) the sound bound on |Ṁ| and the range of Mω ---------------------------------------------------------
def _sampled_rate_max(lk: SteerLinkage, gamma_max: float, n: int, seed: int) -> float:
    g = np.concatenate([np.random.default_rng(seed).uniform(-gamma_max, gamma_max, n),
                        np.linspace(-gamma_max, gamma_max, 257)])  # the ends (the worst case here) included
    return float(np.abs(lk.steer_inertia_derivative(g)).max())


@needs_flint
def test_inertia_rate_bound_is_sound_and_tight() -> None:
    omega_max = 1.0
    bound = K.inertia_rate_bound(GAMMA_MAX, omega_max)
    rng = np.random.default_rng(7)
    g = rng.uniform(-GAMMA_MAX, GAMMA_MAX, 20000)
    w = rng.uniform(-omega_max, omega_max, 20000)
    assert np.all(np.abs(K.steer_inertia_derivative(g) * w) <= bound)
    found = _sampled_rate_max(K, GAMMA_MAX, 20000, seed=8) * omega_max
    assert found <= bound <= 1.05 * found  # not uselessly loose: within 5 % at the default 2048 cuts
    # linear in ω_max up to arb's radius, which is kept to 30 bits (rounded up)
    assert K.inertia_rate_bound(GAMMA_MAX, 2.5) == pytest.approx(2.5 * bound, rel=1e-8)
    assert K.inertia_rate_bound(GAMMA_MAX, 0.0) == pytest.approx(0.0, abs=1e-300)


@needs_flint
def test_inertia_range_is_sound_and_tight() -> None:
    rng_ = K.inertia_range(GAMMA_MAX)
    assert isinstance(rng_, InertiaRange)
    m = K.steer_inertia(np.linspace(-GAMMA_MAX, GAMMA_MAX, 4001))
    assert rng_.low <= m.min() and m.max() <= rng_.high
    assert rng_.low == pytest.approx(m.min(), rel=1e-12)  # Mω(0) = J_c + 2 J_w, the floor of g
    assert rng_.high == pytest.approx(m.max(), rel=1e-4)


@needs_flint
@given(
    gamma_max=st.floats(1e-3, GAMMA_MAX),
    omega_max=st.floats(0.0, 5.0),
    cuts=st.integers(1, 48),
    seed=st.integers(0, 2**16),
)
def test_bounds_hold_for_any_envelope_and_subdivision(gamma_max: float, omega_max: float, cuts: int,
                                                      seed: int) -> None:
    bound = K.inertia_rate_bound(gamma_max, omega_max, subintervals=cuts)
    assert _sampled_rate_max(K, gamma_max, 300, seed) * omega_max <= bound
    lo, hi = K.inertia_range(gamma_max, subintervals=cuts)
    m = K.steer_inertia(np.linspace(-gamma_max, gamma_max, 257))
    assert lo <= m.min() and m.max() <= hi


@needs_flint
@given(arm_angle=st.floats(math.radians(63), math.radians(84)), arm_length=st.floats(0.08, 0.16),
       wheel_inertia=st.floats(0.05, 1.0))
def test_bound_holds_for_other_linkages(arm_angle: float, arm_length: float, wheel_inertia: float) -> None:
    # short arms at small β reach the 20° transmission limit inside the envelope: those are refused, the
    # ones just valid (near dead centre at γ = ±γ_max, large f'') are the hard cases kept
    try:
        lk = dataclasses.replace(K, arm_angle=arm_angle, arm_length=arm_length, wheel_inertia=wheel_inertia)
    except ParameterError:
        assume(False)
    assert _sampled_rate_max(lk, GAMMA_MAX, 300, seed=1) <= lk.inertia_rate_bound(GAMMA_MAX, 1.0, subintervals=32)


# ---- parameters -----------------------------------------------------------------------------------------------
def test_default_linkage_agrees_with_the_plant_parameters() -> None:
    from stablefuzzy.plant.steer_shape import vehicle_linkage

    plant = load_params()
    assert vehicle_linkage(plant.vehicle) == K  # the plant's linkage fields are the linkage documented here
    assert K.wheelbase == plant.vehicle.wheelbase
    assert K.steer_inertia(0.0)[0] == pytest.approx(plant.vehicle.steer_inertia, rel=1e-15)  # defaults barely move
    assert K.steer_limit == SteerStops().angle
    motor = plant.steer_motor
    assert K.column_inertia >= motor.rotor_inertia * motor.gear_ratio**2  # J_c contains the reflected rotor


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"arm_length": 0.0}, "arm_length"),
        ({"wheel_inertia": float("nan")}, "wheel_inertia"),
        ({"arm_angle": 1.6}, "arm_angle"),
        ({"steer_limit": 2.0}, "steer_limit"),
        ({"arm_length": 0.5, "arm_angle": 0.2}, "tie rod"),
        ({"steer_limit": 0.9}, "not a valid four-bar"),  # transmission angle below 20° from γ ≈ 0.7 rad on
    ],
)
def test_invalid_linkages_are_refused(change: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        dataclasses.replace(K, **change)


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(ParameterError, match="shape"):
        K.wheel_angles(np.zeros((2, 2)))
    with pytest.raises(ParameterError, match="finite"):
        K.steer_inertia([0.1, float("inf")])
    with pytest.raises(ParameterError, match="does not assemble"):
        K.wheel_angles(1.2)


@needs_flint
def test_bound_refuses_what_it_cannot_prove() -> None:
    with pytest.raises(ParameterError, match="assemble"):
        K.inertia_rate_bound(1.2, 1.0)
    with pytest.raises(ParameterError, match="subintervals"):
        K.inertia_rate_bound(0.5, 1.0, subintervals=0)
    with pytest.raises(ParameterError, match="omega_max"):
        K.inertia_rate_bound(0.5, -1.0)
    with pytest.raises(TypeError):
        K.inertia_rate_bound(0.5, 1.0, 64)  # type: ignore[misc]  # options are keyword-only
