"""K₂ is needed (issue 25 item 2): on a stress linkage, K₂ = 0 lets V = ½ Mω(γ) s̄² grow outside the layer in
simulation, and the reaching certificate refuses it; the designed K₂ restores both.

The simulation integrates the plant's own eq. (1) (``plant.agv.accelerations``, the linkage's Mω(γ) and its
Christoffel torque) under the law's torque with scipy, independently of the certificate's algebra; the stress
state is the corner the gains bound: γ at the envelope's edge moving outwards at ω_max, |ė| and |e| at their
bounds, γ̈_d at its bound, the plant at the box's largest Mω, every other term of the steer row zero.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stablefuzzy.controllers.gains import OperatingEnvelope, inertia_rate_bound, smc_gains
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.plant import GAMMA, N_STATE, OMEGA, ParameterBound, ParameterUncertainty, V, load_params
from stablefuzzy.plant.agv import accelerations, inertia_matrix
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.stability.reaching import certify_reaching

LAMBDA, DELTA, PHI = 5.0, 2.0, 0.4
QUIET = {k: 0.0 for k in ("vehicle.coupling_inertia", "vehicle.cs1", "vehicle.cs2", "vehicle.cd1", "vehicle.cd2",
                          "vehicle.drive_viscous", "vehicle.drive_friction", "vehicle.steer_friction_rolling",
                          "vehicle.steer_friction_standstill")}
#: The stress linkage: the road wheels 90 % of Mω(0), a steep trapezoid (max |h'| ≈ 0.75 /rad at 0.5 rad).
STRESS = load_params().with_values({**QUIET, "vehicle.steer_wheel_share": 0.9,
                                    "vehicle.steer_arm_angle": math.radians(66.0)})
BOX = ParameterUncertainty(STRESS, {"vehicle.steer_inertia": ParameterBound(4.0, 7.5, "test")})
#: Reference rates up to ω_max + |ė|max: the corner of the bound (ω = ω_max, ė = its max) is a reference at 1.4.
ENV = OperatingEnvelope(steer_rate_ref_max=1.4)


def _lyapunov_along(law: SwitchingLaw, t_end: float = 0.004) -> tuple[np.ndarray, np.ndarray]:
    """V(t) and s̄(t) on the plant at Mω = 7.5 from the stress corner, under τ = law(s̄) (no computed torque),
    over the first ``t_end`` seconds: the corner is where the gains' bound is attained; as the state leaves it the
    need falls below the bound (after ≈ 7 ms here V decreases even without K₂)."""
    plant = PlantBatch.from_params(STRESS.with_values({"vehicle.steer_inertia": 7.5}))
    e0, edot0, accel = ENV.steer_angle_error_max, ENV.steer_rate_error_max, ENV.steer_accel_ref_max
    g0, w0 = ENV.steer_angle_max - 0.005, ENV.steer_rate_max
    gd0, wd0 = g0 + e0, w0 + edot0  # the reference ahead by the bounds: s̄ = ė + λe at its largest

    def state(y: np.ndarray) -> np.ndarray:
        s = np.zeros((1, N_STATE))
        s[0, GAMMA], s[0, OMEGA], s[0, V] = y[0], y[1], 1.0
        return s

    def s_bar(t: float, y: np.ndarray) -> float:
        e = gd0 + wd0 * t + 0.5 * accel * t * t - y[0]
        return (wd0 + accel * t - y[1]) + LAMBDA * e

    def rhs(t: float, y: np.ndarray) -> list[float]:
        tau = float(law.torque(s_bar(t, y)))
        return [y[1], float(accelerations(state(y), [0.0, tau], plant)[0, 1])]

    sol = solve_ivp(rhs, (0.0, t_end), [g0, w0], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    t = np.linspace(0.0, t_end, 21)
    y = sol.sol(t)
    sb = np.array([s_bar(ti, yi) for ti, yi in zip(t, y.T, strict=True)])
    mw = np.array([inertia_matrix(state(yi), plant)[0, 1, 1] for yi in y.T])
    return 0.5 * mw * sb * sb, sb


def test_without_k2_the_stress_corner_is_not_reaching_and_the_certificate_says_so() -> None:
    gains = smc_gains(BOX, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    assert gains.terms["rho_min"] == 1.0  # exact motor: ρ = 1, K₂ = ½ bound|Ṁω|
    mdot = inertia_rate_bound(BOX, ENV)
    assert gains.k2 == pytest.approx(0.5 * mdot, rel=1e-15) and mdot > 5.0
    # with K₂ forced to 0: V̇ > 0 outside the layer in simulation ...
    flat = SwitchingLaw(k1=gains.k1, k2=0.0, boundary_layer=PHI)
    v, sb = _lyapunov_along(flat)
    assert np.all(sb > PHI)  # the whole interval outside the layer
    assert np.all(np.diff(v) > 0)  # V grows at every step: the reaching condition is violated
    # ... and the certificate refuses it, at the envelope's largest |s̄| (0.9 rad/s)
    cert = certify_reaching(flat, BOX, ENV, lambda_=LAMBDA, computed_torque=False)
    assert not cert.holds and cert.verdict == "does not hold"
    assert cert.worst_s_bar == pytest.approx(ENV.s_bar_max(LAMBDA)) and cert.margin < 0
    # by hand: m = K₁ − need − ½ Ṁ̄ s = δ − ½ Ṁ̄ s at s = 0.9 (need = K₁ − δ here)
    assert cert.margin == pytest.approx(DELTA - 0.5 * mdot * 0.9, rel=1e-12)


def test_with_the_designed_k2_the_stress_corner_is_reaching_and_proven() -> None:
    gains = smc_gains(BOX, ENV, lambda_=LAMBDA, computed_torque=False, delta=DELTA)
    law = SwitchingLaw(k1=gains.k1, k2=gains.k2, boundary_layer=PHI)
    v, sb = _lyapunov_along(law)
    assert np.all(sb > PHI) and np.all(np.diff(v) < 0)
    cert = certify_reaching(law, BOX, ENV, lambda_=LAMBDA, computed_torque=False)
    assert cert.holds and cert.margin == pytest.approx(DELTA, rel=1e-12)  # exactly δ: K₂ cancels ½ Ṁ̄ s


@pytest.mark.parametrize("computed_torque", [False, True])
def test_the_default_designs_reach_with_the_margin_delta(uncertainty, computed_torque: bool) -> None:
    """The default vehicle: the designed K₁, K₂ prove reaching with margin ≥ δ (ρ ≠ 1 here); the default
    linkage's Ṁω is small (bound 1.4 kg·m²/s at Mω 7.5), so K₂ = 0 would lose only ½ Ṁ̄ s̄_max ≈ 0.6 N·m of δ."""
    env = OperatingEnvelope()
    g = smc_gains(uncertainty, env, lambda_=LAMBDA, computed_torque=computed_torque, delta=DELTA)
    cert = certify_reaching(SwitchingLaw(k1=g.k1, k2=g.k2, boundary_layer=PHI), uncertainty, env, lambda_=LAMBDA,
                            computed_torque=computed_torque)
    assert cert.holds and cert.margin >= DELTA * (1 - 1e-12)
    flat = certify_reaching(SwitchingLaw(k1=g.k1, k2=0.0, boundary_layer=PHI), uncertainty, env, lambda_=LAMBDA,
                            computed_torque=computed_torque)
    mdot = inertia_rate_bound(uncertainty, env)
    assert 0 < mdot < 0.5 and flat.margin < cert.margin
