"""K₁ by enumeration of every vertex of the uncertainty box × every corner of the operating envelope × a grid of
steer rates through the stick band (issues 11 and 21).

Written independently of ``smc_gains``: the needed steer torque of eq. (1) on the sliding surface
(θ̈_steer = u_s), the command of eq. (3) on the nominal model (``computed_torque``, the function that runs) and
the torque the inverse motor delivers quasi-statically, η n Kt / R · (R̂ τ / (η̂ n K̂t) + K̂b n ω − Kb n ω), with Kb
moving with Kt (one constant in SI units). The plant's friction (``plant.agv``): τsf(v)·sgn ω when slipping
(|ω| ≥ ω_w = 0.05 rad/s); in the stick band the torque that brings the steer to rest, limited to ±τsf(v) — when
the law pushes hard it opposes the push at the full level, whatever the sign of ω. The steer inertia is the
linkage's Mω(γ) = Mω h(γ) with its Christoffel torque ½ Mω h'(γ) ω², h from the four-bar
(:func:`~stablefuzzy.plant.steer_shape.vehicle_linkage`, not the plant's interpolant), on a grid of γ. Outside the
boundary layer the law is σK₁ (σ = ±1, the push) and the reaching condition with margin δ is

    σ (delivered − needed) ≥ δ    at every vertex, corner, rate and push.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from stablefuzzy.controllers.base import Measurement
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.controllers.steer import computed_torque
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import Reference

#: The envelope of the hand values: issue 11's default (|ω_d − ω| ≤ 0.5 rad/s; the default is now 0.4, issue 21).
ENV = OperatingEnvelope(steer_rate_error_max=0.5)
LAMBDA, DELTA = 5.0, 2.0
#: Steer rates [rad/s]: a grid over [−1, 1] and, densely, through the stick band (0, 0.05) and its edge.
RATES = np.unique(np.concatenate((np.linspace(-1.0, 1.0, 41), np.linspace(-0.0499, 0.0499, 21),
                                  [-0.05, 0.05, -1e-6, 1e-6])))
#: Steer angles [rad]: the envelope's ends (where h and |h'| are largest), the middle and between.
ANGLES = np.linspace(-ENV.steer_angle_max, ENV.steer_angle_max, 5)


def _shape(unc: ParameterUncertainty) -> list[tuple[float, float]]:
    """(h, h') of the four-bar at ANGLES."""
    from stablefuzzy.plant.steer_shape import vehicle_linkage

    link = vehicle_linkage(unc.nominal.vehicle)
    mw = unc.nominal.vehicle.steer_inertia
    return list(zip(link.steer_inertia(ANGLES) / mw, link.steer_inertia_derivative(ANGLES) / mw, strict=True))


def _blend(v: float, blend_speed: float) -> float:
    return (1.0 - (v / blend_speed) ** 2) ** 2 if abs(v) < blend_speed else 0.0


def _reaching_slack(unc: ParameterUncertainty, k1: float, *, computed_torque_on: bool, ki: float = 0.0,
                    rates: np.ndarray = RATES) -> float:
    """min over vertices × corners × rates × pushes of σ(delivered − needed) − δ [N·m]."""
    return _slack_and_least(unc, k1, computed_torque_on=computed_torque_on, ki=ki, rates=rates)[0]


def _least_k1(unc: ParameterUncertainty, *, computed_torque_on: bool, ki: float = 0.0) -> float:
    """The least K₁ with slack ≥ 0 at every point: the slack is ρK₁ + c at each point (ρ > 0, the torque ratio)."""
    return _slack_and_least(unc, 0.0, computed_torque_on=computed_torque_on, ki=ki, rates=RATES)[1]


def _slack_and_least(unc: ParameterUncertainty, k1: float, *, computed_torque_on: bool, ki: float,
                     rates: np.ndarray) -> tuple[float, float]:
    verts = unc.vertices(tuple(n for n in unc.names if n.startswith(("vehicle.coupling", "vehicle.steer",
                                                                      "vehicle.cs", "steer_motor."))))
    col = verts.column
    nom = unc.nominal
    m_hat, veh = nom.steer_motor, nom.vehicle
    n = m_hat.gear_ratio
    k_plant = col("steer_motor.efficiency") * n * col("steer_motor.torque_constant") / col("steer_motor.resistance")
    g_hat = m_hat.resistance / (m_hat.efficiency * n * m_hat.torque_constant)
    kb = col("steer_motor.back_emf_constant")
    assert np.allclose(kb / col("steer_motor.torque_constant"), m_hat.back_emf_constant / m_hat.torque_constant)
    u_max = ENV.steer_accel_ref_max + LAMBDA * ENV.steer_rate_error_max + ki * LAMBDA * ENV.steer_angle_error_max
    worst, least = np.inf, -np.inf
    for v, vdot, u, w, push, (h, dh) in itertools.product((ENV.speed_min, ENV.speed_max), (-1.0, 1.0), (-1.0, 1.0),
                                                          rates, (-1.0, 1.0), _shape(unc)):
        vdot, u = vdot * ENV.drive_accel_max, u * u_max
        b = _blend(v, veh.friction_blend_speed)
        level = col("vehicle.steer_friction_rolling") * (1 - b) + col("vehicle.steer_friction_standstill") * b
        friction = level * (np.sign(w) if abs(w) >= veh.steer_stick_rate else push)
        need = (col("vehicle.coupling_inertia") * vdot + col("vehicle.steer_inertia") * (h * u + 0.5 * dh * w * w)
                + col("vehicle.cs1") * w * w
                + col("vehicle.cs2") * v * w + friction)
        hat = 0.0
        if computed_torque_on:  # the controller's own function: u = θ̈_d + Λ(θ̇_d − θ̇) chosen to give (v̇, u)
            y = Measurement(position=np.zeros((1, 2)), velocity=np.array([[v, w]]))
            r = Reference(position=np.zeros((1, 2)), velocity=np.array([[v, w]]),
                          acceleration=np.array([[vdot, u]]))
            hat = float(computed_torque(veh, y, r, np.array([LAMBDA, LAMBDA]))[0])
        delivered = k_plant * (g_hat * (hat + push * k1) + m_hat.back_emf_constant * n * w - kb * n * w)
        slack = push * (delivered - need) - DELTA
        worst = min(worst, float(np.min(slack)))
        least = max(least, float(np.max(k1 - slack / (k_plant * g_hat))))
    return worst, least


@pytest.fixture(scope="module")
def unc() -> ParameterUncertainty:
    return ParameterUncertainty.load()


def test_smc_ct_k1_meets_the_reaching_condition_at_every_rate(unc: ParameterUncertainty) -> None:
    assert len(unc.names) == 12
    k1 = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA).k1
    assert _reaching_slack(unc, k1, computed_torque_on=True) >= -1e-9
    # The K₁ of issue 11 (56.68 N·m) meets the ω = ±1 corners but not the rates near rest, where the friction
    # estimate τ̂sf·sat(ω/0.05) is small while the plant's friction is at its full level (issue 21).
    corners = np.array([-1.0, 1.0])
    assert _reaching_slack(unc, 56.684, computed_torque_on=True, rates=corners) >= 0
    assert _reaching_slack(unc, 56.684, computed_torque_on=True) < -10.0
    band = RATES[(RATES > 0) & (RATES < 0.05)]
    assert band.size >= 10 and _reaching_slack(unc, k1, computed_torque_on=True, rates=band) >= -1e-9


def test_smc_k1_meets_the_reaching_condition_on_every_vertex(unc: ParameterUncertainty) -> None:
    gains = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    assert _reaching_slack(unc, gains.k1, computed_torque_on=False) >= -1e-9
    # Not far above the least: the bound takes the back-EMF term's worst ω (against the push) together with the
    # worst of the friction and Cs2·vω (ω with the push), which cannot happen at once; where the others are worst
    # the back-EMF term helps by as much as it could hurt, so the bound exceeds the least by at most twice it.
    least = _least_k1(unc, computed_torque_on=False)
    assert least <= gains.k1 <= least + 2 * gains.terms["back-EMF mismatch / ρ"] + 1e-9


def test_integral_surface_k1_exceeds_the_fpd_one(unc: ParameterUncertainty) -> None:
    """ṡ_I = ë + λė + kᵢλe: u_s ≤ 0.5 + 5·0.5 + 1·5·0.1 = 3.5 rad/s², so K₁ grows by 0.5·Mω_max h_max/ρ_min."""
    k1_pd = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA).k1
    k1_i = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA, integral_gain=1.0).k1
    rho_min = (0.7 / 0.8) * 0.9 / 1.3
    h_max = max(h for h, _ in _shape(unc))  # at the stops
    assert k1_i - k1_pd == pytest.approx(0.5 * 7.5 * h_max / rho_min, rel=1e-8)
    assert _reaching_slack(unc, k1_i, computed_torque_on=False, ki=1.0) >= -1e-9
    # The least K₁ of the integral surface exceeds the FPD's least one by the same inertia term.
    gap = _least_k1(unc, computed_torque_on=False, ki=1.0) - _least_k1(unc, computed_torque_on=False)
    assert gap == pytest.approx(0.5 * 7.5 * h_max / rho_min, rel=1e-8)
