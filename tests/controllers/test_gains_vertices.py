"""K₁ by enumeration of every vertex of the uncertainty box × every corner of the operating envelope (issue 11).

Written independently of ``smc_gains``: the needed steer torque of eq. (1) on the sliding surface
(θ̈_steer = u_s), the command of eq. (3) on the nominal model and the torque the inverse motor delivers,
ρ·command (ρ = (η Kt/R)/(η̂ K̂t/R̂); Kb is exact in the box so the back-EMF is compensated exactly). The
reaching condition with margin δ outside the boundary layer is ρ(τ̂ ± K₁) − τ_need ≷ ±δ, i.e.

    ρ K₁ − |τ_need − ρ τ̂| ≥ δ    at every vertex and corner

(τ̂ = 0 without computed torque).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.plant.uncertainty import ParameterUncertainty

ENV = OperatingEnvelope()
LAMBDA, DELTA = 5.0, 2.0


def _reaching_slack(unc: ParameterUncertainty, k1: float, *, computed_torque: bool, ki: float = 0.0) -> float:
    """min over vertices × corners of ρ K₁ − |τ_need − ρ τ̂| − δ [N·m]."""
    verts = unc.vertices()
    col = verts.column
    nom = unc.nominal
    m_hat = nom.steer_motor
    rho = (col("steer_motor.efficiency") * col("steer_motor.torque_constant") / col("steer_motor.resistance")) / (
        m_hat.efficiency * m_hat.torque_constant / m_hat.resistance)
    u_max = ENV.steer_accel_ref_max + LAMBDA * ENV.steer_rate_error_max + ki * LAMBDA * ENV.steer_angle_error_max
    worst = np.inf
    # speed (≥ the blend speed: rolling friction only), v̇, ω (sign of the friction), u_s
    for v, vdot, w, u in itertools.product((ENV.speed_min, ENV.speed_max), (-1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0)):
        vdot, w, u = vdot * ENV.drive_accel_max, w * ENV.steer_rate_max, u * u_max
        need = (col("vehicle.coupling_inertia") * vdot + col("vehicle.steer_inertia") * u + col("vehicle.cs1") * w * w
                + col("vehicle.cs2") * v * w + col("vehicle.steer_friction_rolling") * np.sign(w))
        veh = nom.vehicle
        hat = (veh.coupling_inertia * vdot + veh.steer_inertia * u + veh.cs1 * w * w + veh.cs2 * v * w
               + veh.steer_friction_rolling * np.sign(w)) if computed_torque else 0.0
        worst = min(worst, float(np.min(rho * k1 - np.abs(need - rho * hat) - DELTA)))
    return worst


@pytest.fixture(scope="module")
def unc() -> ParameterUncertainty:
    return ParameterUncertainty.load()


def test_smc_ct_k1_meets_the_reaching_condition_on_every_vertex(unc: ParameterUncertainty) -> None:
    assert len(unc.names) == 12  # 4096 vertices × 16 corners
    k1 = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=True, delta=DELTA).k1
    # The bound is tight at the vertex (Mω, N, Cs2, τsf at their maxima; ρ at its minimum): slack ≥ 0 to rounding.
    assert _reaching_slack(unc, k1, computed_torque=True) >= -1e-9
    # The K₁ before issue 11 (33.84 N·m: the bound divided by ρ_min, without (ρ − 1)(M̂u + Q̂)) fails there.
    assert _reaching_slack(unc, 33.841269841269835, computed_torque=True) < -10.0
    assert k1 == pytest.approx(56.684, abs=1e-3)  # (20.5 + (1 − 0.6058)·35.1)/0.6058


def test_smc_k1_meets_the_reaching_condition_on_every_vertex(unc: ParameterUncertainty) -> None:
    k1 = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA).k1
    assert _reaching_slack(unc, k1, computed_torque=False) >= -1e-9
    assert _reaching_slack(unc, 0.99 * k1, computed_torque=False) < 0  # and it is the least such K₁


def test_integral_surface_k1_exceeds_the_fpd_one(unc: ParameterUncertainty) -> None:
    """ṡ_I = ë + λė + kᵢλe: u_s ≤ 0.5 + 5·0.5 + 1·5·0.1 = 3.5 rad/s², so K₁ grows by 0.5·Mω_max/ρ_min."""
    k1_pd = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA).k1
    k1_i = smc_gains(unc, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA, integral_gain=1.0).k1
    rho_min = (0.7 / 0.8) * 0.9 / 1.3
    assert k1_i - k1_pd == pytest.approx(0.5 * 7.5 / rho_min, rel=1e-12)
    assert _reaching_slack(unc, k1_i, computed_torque=False, ki=1.0) >= -1e-9
    assert _reaching_slack(unc, k1_pd, computed_torque=False, ki=1.0) < 0  # the FPD's K₁ does not cover it
