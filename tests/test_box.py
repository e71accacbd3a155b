"""The whole parameter box (issue 21 item 4): Lemma H's remainder against the exact matrices at interior points,
the ball-arithmetic series against a closed form, the box's sub-interval error against quadrature, and the default
whole-box certificates re-checked, independently of the proof's code path, at points between the vertices."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

import stablefuzzy as sf
from stablefuzzy.controllers.gains import OperatingEnvelope
from stablefuzzy.stability.axis import axis_params, discretise
from stablefuzzy.stability.between import between_rows, sample_bounds
from stablefuzzy.stability.box import AxisFamily, ParamBox, _series, remainder
from stablefuzzy.stability.lmi import _m_matrix, disturbance_columns
from stablefuzzy.stability.lmi_box import BoxLoops, box_columns, check_box
from stablefuzzy.stability.sampled import axis_vertices

UNC = sf.ParameterUncertainty.load()
MOTOR = UNC.nominal.steer_motor
KC = MOTOR.current_loop_bandwidth
TS = 0.01


def _family() -> tuple[AxisFamily, ParamBox]:
    nominal = axis_params(UNC.nominal, MOTOR, speed=1.0)
    points = axis_vertices(UNC, OperatingEnvelope(), nominal, 1.0)
    fam = AxisFamily(nominal=nominal, gear_ratio=MOTOR.gear_ratio,
                     back_emf_per_torque_constant=MOTOR.back_emf_constant * MOTOR.gear_ratio / MOTOR.torque_constant)
    return fam, fam.box([lab for lab, _ in points[1:]])


FAM, FULL = _family()


def _sub_boxes() -> list[ParamBox]:
    """The full box, a half, and small boxes at its stiffest and slowest corners (light/heavy steer, low/high R)."""
    lo, hi, w = np.array(FULL.lo), np.array(FULL.hi), FULL.widths
    return [FULL, FULL.split(0)[1], ParamBox(tuple(hi - w / 8), tuple(hi)), ParamBox(tuple(lo), tuple(lo + w / 8)),
            ParamBox(tuple(lo + w * [0.9, 0, 0.9, 0, 0]), tuple(lo + w * [1.0, 0.1, 1.0, 0.1, 0.2]))]


def _points(box: ParamBox, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Fractions of the box: random, on faces and edges (coordinates snapped to 0, ½, 1), and near the corners."""
    out = [rng.random(5) for _ in range(n)]
    out += [np.where(rng.random(5) < 0.6, rng.integers(0, 3, 5) / 2.0, rng.random(5)) for _ in range(n)]
    out += [np.clip(rng.integers(0, 2, 5) + rng.normal(0, 0.03, 5), 0, 1) for _ in range(n // 2)]
    return out


def _hull(values: dict[tuple[int, ...], np.ndarray], frac: np.ndarray) -> np.ndarray:
    total = 0.0
    for bits, v in values.items():
        total = total + np.prod([f if b else 1 - f for f, b in zip(frac, bits, strict=True)]) * v
    return total


def _corner_values(box: ParamBox, fn) -> dict[tuple[int, ...], np.ndarray]:
    lo, w = np.array(box.lo), box.widths
    return {bits: fn(tuple(lo + w * np.array(bits))) for bits in np.ndindex(*(2,) * 5)}


def _augmented(q: tuple[float, ...]) -> np.ndarray:
    return discretise(FAM.axis(q), period=TS, lambda_=5.0).augmented


def _rows(q: tuple[float, ...]) -> np.ndarray:
    """The family rows ė, i and the limiter's (i + i'/k_c), written from the axis parameters."""
    ax = FAM.axis(q)
    limiter = np.zeros(5)
    limiter[1] = ax.back_emf / ax.inductance / KC
    limiter[2] = 1.0 - ax.resistance / ax.inductance / KC
    limiter[3] = ax.inverse_gain / ax.inductance / KC
    limiter[4] = -ax.compensated_back_emf / ax.inductance / KC
    return np.array([[0, 1, 0, 0, 0], [0, 0, 1, 0, 0], limiter], dtype=float)


def _column(q: tuple[float, ...]) -> np.ndarray:
    e = np.zeros(5)
    e[1] = 1.0 / FAM.axis(q).inertia
    return e


def test_the_series_is_the_taylor_expansion_of_a_diagonal_exponential() -> None:
    """exp of the block-Toeplitz ball matrix against e^{x + s y} = e^x (1 + s y + s² y²/2 + …), exactly."""
    from flint import arb

    x = np.array([0.3, -1.2, 2.0, -0.5, 0.0])
    y = np.array([0.7, -0.4, 1.5, 0.0, -2.0])
    big_x = np.full((5, 5), arb(0), dtype=object)
    big_y = np.full((5, 5), arb(0), dtype=object)
    for i in range(5):
        big_x[i, i], big_y[i, i] = arb(x[i]), arb(y[i])
    c0, c1, c2 = _series(big_x, big_y, np.array([1.0, 2.0, 0.5, 4.0, 1.0]))
    for k, want in enumerate((np.exp(x), y * np.exp(x), 0.5 * y**2 * np.exp(x))):
        got = (c0, c1, c2)[k]
        assert np.allclose([float(got[i, i].mid()) for i in range(5)], want, rtol=1e-13, atol=1e-15)
        assert all(got[i, i].contains(arb(float(want[i]))) or abs(float(got[i, i].mid()) - want[i]) < 1e-14
                   for i in range(5))


@pytest.mark.parametrize("index", range(5))
def test_lemma_h_bounds_what_the_hull_misses_at_interior_points(index: int) -> None:
    """|f(q) − Σ λ_v f(v)| ≤ the remainder, for e^{F Ts}, r e^{F t}, e^{F t} E and r e^{F t} E, at random interior,
    face, edge and near-corner points; and the bound is not vacuous (within 6× of the largest miss found)."""
    box = _sub_boxes()[index]
    rem = remainder(FAM, box, period=TS, current_loop_bandwidth=KC)
    rng = np.random.default_rng(21 + index)
    times = np.r_[0.0, TS, rng.random(6) * TS]
    fns = {"sample": lambda q: expm(_augmented(q) * TS)}
    for t in times:
        fns[f"flow|{t}"] = lambda q, t=t: _rows(q) @ expm(_augmented(q) * t)
        fns[f"column|{t}"] = lambda q, t=t: expm(_augmented(q) * t) @ _column(q)
        fns[f"kernel|{t}"] = lambda q, t=t: _rows(q) @ expm(_augmented(q) * t) @ _column(q)
    bound = {"sample": rem.sample, "flow": rem.flow, "column": rem.column, "kernel": rem.kernel}
    corners = {name: _corner_values(box, fn) for name, fn in fns.items()}
    worst = {k: np.zeros_like(v) for k, v in bound.items()}
    lo, w = np.array(box.lo), box.widths
    for frac in _points(box, rng, 12):
        q = tuple(lo + w * frac)
        for name, fn in fns.items():
            kind = name.split("|")[0]
            miss = np.abs(fn(q) - _hull(corners[name], frac))
            scale = 1e-12 * (1.0 + np.abs(fn(q)))  # the float evaluation's own error
            assert np.all(miss <= bound[kind] + scale), (name, frac, (miss - bound[kind]).max())
            worst[kind] = np.maximum(worst[kind], miss)
    assert rem.sample.max() <= 6.0 * worst["sample"].max()
    assert rem.flow.max() <= 6.0 * worst["flow"].max()


def test_the_box_sub_interval_error_bounds_quadrature() -> None:
    """ε of the box ≥ Σ_j ∫_sub j |g(t) − g(t_cj)| dt (g = e^{F(Ts−t)} E, fine trapezoid) at its corners and inside."""
    rem = remainder(FAM, FULL, period=TS, current_loop_bandwidth=KC)
    lo, w = np.array(FULL.lo), FULL.widths
    h = TS / 4
    for frac in [np.zeros(5), np.ones(5), np.full(5, 0.5), np.array([1, 0, 1, 0, 0.0]), np.array([0, 1, 0, 1, 1.0])]:
        loop = discretise(FAM.axis(tuple(lo + w * frac)), period=TS, lambda_=5.0)
        eps = box_columns(loop, rem).columns[1]
        f3, e3 = loop.continuous, loop.disturbance
        exact = np.zeros(3)
        for j in range(4):
            t = np.linspace(j * h, (j + 1) * h, 2001)
            g = expm(f3[None] * (TS - t)[:, None, None]) @ e3
            gc = expm(f3 * (TS - (j + 0.5) * h)) @ e3
            exact += np.trapezoid(np.abs(g - gc), t, axis=0)
        assert np.all(exact <= eps * (1 + 1e-6))


def test_a_vertex_only_ellipsoid_is_refused_on_the_box() -> None:
    """The vertices alone leave no room: an SDP solved to optimality on them (margin θ = 0) fails Lemma S1-box,
    so the check is not vacuous."""
    from stablefuzzy.stability.lmi import invariance, with_columns

    loops = [with_columns(discretise(FAM.axis(q), period=TS, lambda_=5.0)) for q in FULL.vertices()]
    rem = remainder(FAM, FULL, period=TS, current_loop_bandwidth=KC)
    loops = [box_columns(lp, rem) for lp in loops]
    rows = [(loops[0].c, 0.6), (loops[0].row("i"), 25.0), (loops[0].row("edot"), 0.5)]
    kappas = (220.0, 230.0)
    inv = invariance(loops, kappas=kappas, rows=rows, w_bar=5.0, nu_bar=2.0)
    assert inv is not None and inv.proven
    parts = [BoxLoops(FULL, rem, loops, [between_rows(lp, current_loop_bandwidth=KC) for lp in loops])]
    verdict = check_box(parts, p=inv.p, contraction=inv.contraction, mu=inv.mu, kappas=kappas, w_bar=5.0,
                        nu_bar=2.0, limits={"edot": 0.5, "i": 25.0, "limiter": 25.0}, torque_max=150.0)
    assert verdict.failing == [0]


@pytest.mark.parametrize("name", ["smc", "fpd"])
def test_the_whole_box_certificate_holds_between_the_vertices(name: str, suite, sampled) -> None:
    """At 150 interior, face and near-corner points of the box: the LMI of the certificate's own P, a, μ (numpy
    eigenvalues of the plain S-procedure matrix at that point) and every row between samples at that point within
    the certified level c_max."""
    cert = sampled[name]
    region = cert.region
    assert cert.holds and region["plant_box"]["coverage"] == "whole box", cert.method
    ctl = suite.controllers[name]
    p, a = np.array(region["lyapunov_matrix"]), region["contraction_per_sample"]
    mu = np.array(region["s_procedure_multipliers"])
    sec = cert.sector
    kappas = (sec["alpha_n_m_s_per_rad"], sec["beta_n_m_s_per_rad"])
    nu_bar = sec["band_torque_n_m"] + sec["back_emf_offset_n_m"]
    assumed = region["assumed"]
    w_bar = assumed["disturbance_n_m"]
    limits = {"edot": assumed["steer_rate_max_rad_per_s"] - assumed["reference_rate_max_rad_per_s"],
              "i": assumed["current_limit_a"], "limiter": assumed["current_limit_a"]}
    box = region["plant_box"]["box"]
    assert box["steer_inertia"] == pytest.approx([1 / FULL.hi[0], 1 / FULL.lo[0]])
    rem = remainder(FAM, FULL, period=TS, current_loop_bandwidth=KC)
    p_inv = np.linalg.inv(p)
    rng = np.random.default_rng(2112)
    lo, w = np.array(FULL.lo), FULL.widths
    worst, level = -np.inf, np.inf
    for frac in _points(FULL, rng, 60):
        loop = discretise(FAM.axis(tuple(lo + w * frac)), period=ctl.control_period, lambda_=ctl.lambda_,
                          integral_gain=ctl.integral_gain)
        loop = box_columns(loop, rem)
        dt = disturbance_columns(loop, w_bar, nu_bar)
        for k in kappas:
            worst = max(worst, float(np.linalg.eigvalsh(_m_matrix(p, loop.closed(k), dt, a, mu)).max()))
        more = sample_bounds([between_rows(loop, current_loop_bandwidth=KC)], limits, kappas=kappas, c=loop.c,
                             nu_bar=nu_bar, torque_max=region["plant_box"]["held_torque_max_n_m"], w_bar=w_bar)
        level = min(level, min(max(b, 0.0) ** 2 / float(c @ p_inv @ c) for c, b in more))
    assert worst < 0
    assert level >= region["lyapunov_level"]
