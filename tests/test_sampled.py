"""Sampled-data certificate (issue 11): the discretisation against an independent integration, the sector
bounds against dense evaluation, and the verdict against short simulations (chatter = HF fraction ≥ 0.3)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stablefuzzy as sf
from stablefuzzy.metrics.signals import hf_fraction
from stablefuzzy.stability import certify_sampled
from stablefuzzy.stability.axis import axis_params, discretise
from stablefuzzy.stability.slope import law_sector
from stablefuzzy.suite import DesignSpec, design_controllers

UNC = sf.ParameterUncertainty.load()
NOM = UNC.nominal


def _fast_vertex() -> sf.PlantParams:
    """Mω low, motor strongest (R low, Kt and η high), friction and Cs2 lowest."""
    i = UNC.interval
    return NOM.with_values({"vehicle.steer_inertia": i("vehicle.steer_inertia")[0],
                            "steer_motor.resistance": i("steer_motor.resistance")[0],
                            "steer_motor.torque_constant": i("steer_motor.torque_constant")[1],
                            "steer_motor.back_emf_constant": i("steer_motor.back_emf_constant")[1],  # Kb moves with Kt
                            "steer_motor.efficiency": i("steer_motor.efficiency")[1],
                            "vehicle.steer_friction_rolling": i("vehicle.steer_friction_rolling")[0],
                            "vehicle.cs2": i("vehicle.cs2")[0]})


@pytest.mark.parametrize("kt_factor", [1.0, 0.9])
def test_discretisation_matches_an_independent_integration(kt_factor: float) -> None:
    """One period of (e, ė, i) with τ_k = κ s̄_k and ė_k held, integrated by solve_ivp (not expm).

    With Kt (and so the plant's Kb = K̂b Kt/K̂t) 10 % low, the voltage V = g τ + K̂b n ω_k meets the back-EMF
    Kb n ω(t), ω = ω_d − ė with the reference rate ω_d = 0.3 rad/s: the period must equal the loop's matrix plus the
    held-torque column times τ_b = (K̂b − Kb) n ω_d / g."""
    m = NOM.steer_motor
    plant = _fast_vertex().with_values({"steer_motor.torque_constant": kt_factor * m.torque_constant,
                                        "steer_motor.back_emf_constant": kt_factor * m.back_emf_constant})
    ax = axis_params(plant, m, speed=0.5)
    lam, ts, kappa, w_d = 5.0, 0.01, 300.0, 0.3
    loop = discretise(ax, period=ts, lambda_=lam)
    kb_hat_n, kb_n = m.back_emf_constant * m.gear_ratio, kt_factor * m.back_emf_constant * m.gear_ratio

    def one_period(x0: np.ndarray) -> np.ndarray:
        tau, edot_h = kappa * (x0[1] + lam * x0[0]), x0[1]

        def f(_t: float, x: np.ndarray) -> list[float]:
            _e, de, i = x
            volts = ax.inverse_gain * tau + kb_hat_n * (w_d - edot_h)
            return [de, (-ax.torque_per_amp * i - ax.damping * de) / ax.inertia,
                    (volts - kb_n * (w_d - de) - ax.resistance * i) / ax.inductance]

        # rtol 1e-11: the stiff current (R/L ≈ 185 1/s) integrated by the implicit Radau method.
        return solve_ivp(f, (0.0, ts), x0, method="Radau", rtol=1e-11, atol=1e-13).y[:, -1]

    offset = one_period(np.zeros(3))
    tau_b = (kb_hat_n - kb_n) * w_d / ax.inverse_gain
    np.testing.assert_allclose(offset, loop.b * tau_b, rtol=1e-7, atol=1e-12)
    assert (kt_factor == 1.0) == (tau_b == 0.0)
    hand = np.column_stack([one_period(col) - offset for col in np.eye(3)])
    np.testing.assert_allclose(loop.closed(kappa), hand, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(loop.closed(kappa)))),
                               np.sort(np.abs(np.linalg.eigvals(hand))), rtol=1e-7)


def test_fuzzy_sector_contains_every_evaluated_ratio(suite) -> None:
    law = suite.controllers["fsmc"].law  # type: ignore[attr-defined]
    sec = law_sector(law, s_max=0.25)
    s = np.concatenate((np.geomspace(sec.band, 0.25, 20_001), -np.geomspace(sec.band, 0.25, 20_001)))
    r = law.torque(s) / s
    assert sec.alpha <= r.min() and r.max() <= sec.beta
    assert sec.beta <= 1.02 * r.max() and sec.alpha >= 0.98 * r.min()  # and it is tight (rtol 1 %)
    assert np.abs(law.torque(np.linspace(-sec.band, sec.band, 1001))).max() <= sec.band_torque


@pytest.mark.slow  # a 1201² grid of the fuzzy PD against its clipped sector's branch and bound
def test_clipped_sector_bounds_the_ripple_of_the_fuzzy_pd(suite) -> None:
    """Every dense point's distance from the cone [α s̄, β s̄] is within the sound ν̄ (and ν̄ is not loose)."""
    from stablefuzzy.stability.slope import clipped_sector

    law = suite.controllers["fpd"].law
    k0 = law_sector(law, s_max=0.4).slope_at_origin
    sec = clipped_sector(law, alpha=0.67 * k0, beta=1.5 * k0, s_max=0.4)
    g = np.linspace(-1.0, 1.0, 1201)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    s = x.sum(axis=1) * law.input_scale
    keep = (np.abs(s) <= 0.4) & (s != 0)
    t, s = law.torque(x[keep]) * np.sign(s[keep]), np.abs(s[keep])
    dist = np.maximum(0.0, np.maximum(t - sec.beta * s, sec.alpha * s - t))
    assert dist.max() <= sec.band_torque
    # The bound's looseness: enclosures on boxes down to 1e-5 wide against a 1/600 grid: within 50 %.
    assert sec.band_torque <= 1.5 * dist.max()


def _hf(controller, plant, ts: float) -> float:
    res = sf.simulate(plant, controller, sf.default_reference(), t_final=12.0, control_period=ts)
    keep = res.t >= 1.0  # after the transient of the first ramp's start
    return float(hf_fraction(res.voltage[0, keep, 1], res.t[keep]))


@pytest.mark.parametrize("ts", [0.01, pytest.param(0.002, marks=pytest.mark.slow)])  # 2 ms: 5× the steps
def test_verdict_moves_with_the_sample_rate(ts: float) -> None:
    """SMC with Φ = 0.1: chatters at 10 ms on the fastest vertex (violated, witness |z| > 1), not at 2 ms (holds)."""
    ctrl = design_controllers(UNC, DesignSpec(boundary_layer=0.1, control_period=ts), only=("smc",)).controllers["smc"]
    cert = certify_sampled(ctrl, uncertainty=UNC)
    hf = _hf(ctrl, _fast_vertex(), ts)
    if ts == 0.01:
        assert cert.verdict == "small_signal_unstable" and cert.witness is not None and cert.witness["modulus"] > 1.0
        assert hf > 0.3
    else:
        assert cert.verdict == "holds" and 0 < cert.band < 0.1
        assert hf < 0.3


@pytest.mark.parametrize("name", ["smc", "fsmc", "fpd", "fpid"])
def test_default_design_holds_and_does_not_chatter(name: str, suite, sampled) -> None:
    ctrl, cert = suite.controllers[name], sampled[name]
    assert cert.holds and cert.region["e_max_rad"] > 0 and cert.to_dict()["verdict"] == "holds"
    # What "holds" covers is stated with it (issue 21): not the friction; every instant; the whole box where S1
    # holds on it (its sub-boxes counted), else the vertices.
    coverage = cert.to_dict()["coverage"]
    assert coverage["friction"].startswith("not included") and coverage["time"].startswith("continuous")
    box = cert.region["plant_box"]
    if box["coverage"] == "whole box":
        assert cert.region["condition"] == "S1" and coverage["plant_box"].startswith("every point of the box")
        assert cert.box_coverage == f"every point ({box['sub_boxes']} sub-boxes)" and 1 <= box["sub_boxes"] <= 64
    else:
        assert box == {"coverage": "vertices"} and cert.box_coverage == "vertices"
        assert coverage["plant_box"].startswith("the nominal point and the 32 vertices")
    for plant in (NOM, _fast_vertex()):
        assert _hf(ctrl, plant, 0.01) < 0.3


def test_region_fraction_counts_the_samples_in_the_certified_ellipsoid(suite, sampled) -> None:
    """Planted samples on known sides of V = xᵀPx ≤ c_max, then the default SMC's own trajectory."""
    from types import SimpleNamespace

    from stablefuzzy.stability import region_fraction

    ctrl, cert = suite.controllers["smc"], sampled["smc"]
    assert cert.holds and cert.region["state_names"] == ["e", "edot", "i"]
    p, c = np.asarray(cert.region["lyapunov_matrix"]), cert.region["lyapunov_level"]
    lam = cert.region["lambda_per_s"]
    # The point of the ellipsoid with the largest e: x* = √(c / (P⁻¹)₁₁)·P⁻¹e₁ (on its boundary, e = e_max).
    col = np.linalg.inv(p)[:, 0]
    x_star = np.sqrt(c / col[0]) * col
    assert x_star[0] == pytest.approx(cert.region["e_max_rad"], rel=1e-12)  # the certificate's own extent
    xs = np.array([[0.0, 0.0, 0.0], 0.99 * x_star, 1.01 * x_star, [1.01 * x_star[0], 0.0, 0.0]])
    rec = np.zeros((1, xs.shape[0], 2))

    def with_steer(values: np.ndarray) -> np.ndarray:
        out = rec.copy()
        out[0, :, 1] = values
        return out

    # The simulator records e, s = −(ė + λe) (eq. (5), θ − θ_d signs) and i.
    fake = SimpleNamespace(error=with_steer(xs[:, 0]), sliding=with_steer(-(xs[:, 1] + lam * xs[:, 0])),
                           current=with_steer(xs[:, 2]))
    np.testing.assert_array_equal(region_fraction(fake, cert), [0.5])  # the origin and 0.99 x* only
    res = sf.simulate(NOM, ctrl, sf.default_reference(), t_final=12.0, control_period=0.01)
    # Started at rest on the reference (x = 0, inside) and the region is invariant (Theorem S): every sample.
    np.testing.assert_array_equal(region_fraction(res, cert), [1.0])


@pytest.mark.slow  # a bisection of certificates
def test_tightest_boundary_layer_of_the_smc_lies_between_violated_and_holding() -> None:
    """Bisection with the certificate as oracle: Φ = 0.1 is violated and 0.2 holds at 10 ms (tests above)."""
    from stablefuzzy.tightest import tightest_design

    rtol = 0.1  # a coarse bracket: each evaluation is an SDP over the 17 plant points
    found = tightest_design(UNC, DesignSpec(boundary_layer=0.2), names=("smc",), low=0.1, rtol=rtol)
    phi = found.spec.boundary_layer
    assert 0.1 <= found.not_below < phi <= 0.2 and phi / found.not_below <= 1 + rtol
    # Re-derived with the certificate directly: holds at Φ*, not at the bracket's lower end.
    def smc_at(b: float):
        return design_controllers(UNC, DesignSpec(boundary_layer=b), only=("smc",)).controllers["smc"]

    assert certify_sampled(smc_at(phi), uncertainty=UNC).holds
    assert not certify_sampled(smc_at(found.not_below), uncertainty=UNC).holds
    assert _hf(smc_at(phi), _fast_vertex(), 0.01) < 0.3  # the narrowest proven layer does not chatter either


def _largest_mismatch_vertex() -> sf.PlantParams:
    """Where smc_ct's K₁ is tight (tests/controllers/test_gains_vertices.py): Mω, N, Cs2, τsf at their maxima,
    ρ = (η Kt / R)/(η̂ K̂t / R̂) at its minimum."""
    i = UNC.interval
    return NOM.with_values({"vehicle.steer_inertia": i("vehicle.steer_inertia")[1],
                            "vehicle.coupling_inertia": i("vehicle.coupling_inertia")[1],
                            "vehicle.cs2": i("vehicle.cs2")[1],
                            "vehicle.steer_friction_rolling": i("vehicle.steer_friction_rolling")[1],
                            "vehicle.steer_friction_standstill": i("vehicle.steer_friction_standstill")[1],
                            "steer_motor.efficiency": i("steer_motor.efficiency")[0],
                            "steer_motor.torque_constant": i("steer_motor.torque_constant")[0],
                            "steer_motor.resistance": i("steer_motor.resistance")[1]})


@pytest.mark.parametrize("gamma0", [-0.2, 0.2])
def test_smc_ct_reaches_and_stays_in_its_boundary_layer_on_the_mismatch_vertex(gamma0: float) -> None:
    """Eq. (3)-(8): outside the layer Mω d|s̄|/dt ≤ −δ, so |s̄| ≤ Φ from t_r = (|s̄(0)| − Φ)·Mω/δ on, and stays."""
    from stablefuzzy.plant.agv import GAMMA, GAMMA_MOTOR, STEER, cruise_state

    spec = DesignSpec()
    ctrl = design_controllers(UNC, spec, only=("smc_ct",)).controllers["smc_ct"]
    plant = _largest_mismatch_vertex()
    x0 = cruise_state(plant, 1.0)
    x0[:, GAMMA] = x0[:, GAMMA_MOTOR] = gamma0  # the reference starts at γ_d = 0, ω_d = 0: s̄(0) = λ·(−γ₀)
    res = sf.simulate(plant, ctrl, sf.default_reference(), t_final=20.0, control_period=spec.control_period,
                      initial_state=x0)
    s_bar = np.abs(res.sliding[0, :, STEER])
    assert res.success[0] and s_bar[0] == pytest.approx(spec.lambda_ * abs(gamma0), rel=1e-12)
    phi, m_max = spec.boundary_layer, UNC.interval("vehicle.steer_inertia")[1]
    t_reach = (s_bar[0] - phi) * m_max / spec.delta
    # Allowance on the time: the law acts through the held sample (≤ Ts) and the current lag (5 L/R to settle).
    motor = plant.steer_motor
    after = res.t >= t_reach + spec.control_period + 5 * motor.inductance / motor.resistance
    assert after.sum() > 0.8 * res.t.size  # most of the run is checked
    # No allowance on |s̄|: at Φ = 0.4 the layer is not widened by the sampling (the SMC's sampled certificate
    # at the same Ts and Φ holds with a band of 0.15 rad/s, and smc_ct's slope K₁/Φ is lower than the SMC's).
    assert s_bar[after].max() <= phi


def _peak_setup(spread: float):
    from stablefuzzy.stability.lmi import disturbance_columns, with_columns

    ax = axis_params(_fast_vertex(), NOM.steer_motor, speed=0.5)
    loop = with_columns(discretise(ax, period=0.01, lambda_=5.0, integral_gain=1.0, input_scale=1.6))
    kappas = (300.0 * (1 - spread), 300.0 * (1 + spread))
    rows = [(loop.c, 10.0), (loop.row("i"), 1e3)]
    return loop, kappas, rows, disturbance_columns(loop, 6.0, 2.0)


def test_peak_bound_is_the_exact_peak_gain_of_the_fixed_gain_loop() -> None:
    """δ̄ = 0: Δ is the ℓ1 norm of the surface's response to the bounded inputs, attained by the input
    d_k = sign(C A^(N−1−k) D̃) (worst case written out, simulated step by step)."""
    from stablefuzzy.stability.peak import peak_bound

    loop, kappas, rows, d = _peak_setup(0.0)
    got = peak_bound([loop], kappas=kappas, rows=rows, w_bar=6.0, nu_bar=2.0, half_widths=np.ones(4))
    assert got.proven and got.loop_gain == 0.0
    a = loop.closed(kappas[0])
    n_steps = 3000
    resp = [loop.c.copy()]
    for _ in range(n_steps - 1):
        resp.append(resp[-1] @ a)  # C Aᵏ
    x = np.zeros(4)
    for k in range(n_steps):
        x = a @ x + d @ np.sign(resp[n_steps - 1 - k] @ d)
    assert loop.c @ x == pytest.approx(got.band, rel=1e-8)


@pytest.mark.parametrize("spread", [0.0, 0.2])
def test_the_sums_stop_early_only_where_the_rest_is_bounded(spread: float, monkeypatch) -> None:
    """The horizon stops at the first K with ‖A₀ᴷ‖₂ ≤ 10⁻¹⁶: γ, η, φ with their tail bound are ≥ the sums taken
    to 3,000 samples (the old horizon) and within 10⁻¹⁰ of them."""
    from stablefuzzy.stability import peak

    loop, kappas, rows, d = _peak_setup(spread)
    out = np.vstack([loop.c, *(r for r, _ in rows), np.eye(4)])
    a0 = loop.closed(0.5 * sum(kappas))
    short = peak._sums(loop, a0, out, d)
    monkeypatch.setattr(peak, "_TAIL_NORM", 0.0)
    full = peak._sums(loop, a0, out, d)
    assert short is not None and full is not None
    assert short.powers.shape[0] < full.powers.shape[0] == 3000
    half = np.array([0.1, 1.0, 10.0, 0.01])
    for got, ref in ((short.g, full.g), (short.eta, full.eta), (short.phi(out, half), full.phi(out, half))):
        assert np.all(got >= ref * (1 - 1e-14))
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=0)


@pytest.mark.parametrize("spread", [0.0, 0.2])
def test_the_sums_are_those_of_a_plain_loop_over_the_powers(spread: float, monkeypatch) -> None:
    """γ, η, φ of S2 (taken in blocks of powers, with the tail and the rounding allowance) are ≥ the same sums
    taken one power at a time in plain Python floats (A₀ᵏ⁺¹ = A₀ᵏ A₀), and equal to them with the 10⁻⁹ allowance
    and the tail to 10⁻¹⁰."""
    from stablefuzzy.stability import peak

    loop, kappas, rows, d = _peak_setup(spread)
    out = np.vstack([loop.c, *(r for r, _ in rows), np.eye(4)])
    a0 = loop.closed(0.5 * sum(kappas))
    monkeypatch.setattr(peak, "_CHUNK", 300)  # several blocks, the last one shorter
    got = peak._sums(loop, a0, out, d)
    assert got is not None and got.powers.shape[0] % peak._CHUNK != 0
    half = np.array([0.1, 1.0, 10.0, 0.01])
    g, eta, phi = np.zeros(len(out)), np.zeros(len(out)), np.zeros(len(out))
    power = np.eye(4)
    for _ in range(got.powers.shape[0]):
        for r, row in enumerate(out):
            ra = [sum(row[i] * power[i, j] for i in range(4)) for j in range(4)]
            g[r] += abs(sum(ra[j] * loop.b[j] for j in range(4)))
            eta[r] += sum(abs(sum(ra[j] * d[j, c] for j in range(4))) for c in range(d.shape[1]))
            phi[r] = max(phi[r], sum(abs(ra[j]) * half[j] for j in range(4)))
        power = power @ a0
    for blocked, plain in ((got.g, g), (got.eta, eta), (got.phi(out, half), phi)):
        assert np.all(blocked >= plain)
        np.testing.assert_allclose(blocked, plain * (1 + peak._ROUNDING), rtol=1e-10, atol=0)  # + allowance, tail


@pytest.mark.parametrize("seed", [0, 1])
def test_peak_bound_holds_under_a_switching_gain_and_bang_bang_inputs(seed: int) -> None:
    """δ̄ > 0: a gain switching in [α, β] every sample and ±1 inputs, from the corners of the initial box,
    never leave the proven bounds of s̄ and of each state."""
    from stablefuzzy.stability.peak import peak_bound

    loop, kappas, rows, d = _peak_setup(0.2)
    got = peak_bound([loop], kappas=kappas, rows=rows, w_bar=6.0, nu_bar=2.0, half_widths=np.ones(4))
    assert got.proven and 0 < got.loop_gain < 1
    rng = np.random.default_rng(seed)
    box = np.array([got.initial_box[n] for n in loop.names])
    worst = np.zeros(5)
    for _ in range(20):
        x = box * rng.choice([-1.0, 1.0], size=4)
        hold = rng.integers(1, 40)
        for k in range(1500):
            if k % hold == 0:
                kappa = rng.choice(kappas)
                dk = rng.choice([-1.0, 1.0], size=d.shape[1])
            x = loop.closed(kappa) @ x + d @ dk
            worst = np.maximum(worst, np.abs(np.append(x, loop.c @ x)))
    bound = np.array([got.peaks[n] for n in (*loop.names, "s_bar")])
    assert np.all(worst <= bound)
    assert worst[-1] > 0.3 * bound[-1]  # the inputs do reach a fair share of the bound (not a vacuous check)


def _slow_vertex() -> sf.PlantParams:
    """Mω high, motor weakest (R high, Kt and η low)."""
    i = UNC.interval
    return NOM.with_values({"vehicle.steer_inertia": i("vehicle.steer_inertia")[1],
                            "steer_motor.resistance": i("steer_motor.resistance")[1],
                            "steer_motor.torque_constant": i("steer_motor.torque_constant")[0],
                            "steer_motor.back_emf_constant": i("steer_motor.back_emf_constant")[0],
                            "steer_motor.efficiency": i("steer_motor.efficiency")[0]})


@pytest.mark.parametrize(("name", "options"), [
    ("smc", {"boundary_layer": 0.1}), ("smc", {"boundary_layer": 0.2}), ("fsmc", {"boundary_layer": 0.135}),
    ("fsmc", {"spacing": 1.5}), ("fsmc", {"spacing": 2.0}), ("fpd", {"spacing": 1.5}),
])
@pytest.mark.slow  # six designs, each synthesised, certified and simulated on three plants
def test_a_sampled_holds_is_never_contradicted_by_simulation(name: str, options: dict[str, float]) -> None:
    """Issue 11's soundness sweep over Φ and the spacing, on the nominal plant and two box vertices: every
    "holds" shows no limit cycle (HF fraction < 0.3 after the first ramp starts); a design that chatters
    somewhere is "violated" or "undecided"."""
    ctrl = design_controllers(UNC, DesignSpec(**options), only=(name,)).controllers[name]
    cert = certify_sampled(ctrl, uncertainty=UNC)
    hf = [_hf(ctrl, plant, 0.01) for plant in (NOM, _fast_vertex(), _slow_vertex())]
    if cert.holds:
        assert max(hf) < 0.3, (cert.method, hf)
    if max(hf) >= 0.3:
        assert cert.verdict in ("small_signal_unstable", "undecided")


@pytest.mark.slow  # end to end (make test measured 6:08 on a slow day, over its 5-min goal)
def test_certificates_in_two_processes_are_those_of_one() -> None:
    from stablefuzzy._pool import SharedPool
    from stablefuzzy.suite import sampled_certificates

    # Five terms: a quick synthesis, and a fuzzy SMC whose certificate ends violated (with its witness) —
    # a verdict as deterministic as "holds".
    suite = design_controllers(UNC, DesignSpec(n_terms=5), only=("smc", "fsmc"))
    one = sampled_certificates(suite, uncertainty=UNC)
    two = sampled_certificates(suite, uncertainty=UNC, workers=2)
    with SharedPool(2) as pool:  # a command's one pool: the design's, then the certificates'
        shared = sampled_certificates(design_controllers(UNC, DesignSpec(n_terms=5), only=("smc", "fsmc"),
                                                         pool=pool), uncertainty=UNC, pool=pool)
    assert list(two) == list(shared) == ["smc", "fsmc"]
    assert {k: json.dumps(v.to_dict(), sort_keys=True) for k, v in shared.items()} == {
        k: json.dumps(v.to_dict(), sort_keys=True) for k, v in one.items()}
    # As JSON text: a violated certificate's band is NaN, and two NaN objects never compare equal in a dict.
    assert {k: json.dumps(v.to_dict(), sort_keys=True) for k, v in two.items()} == {
        k: json.dumps(v.to_dict(), sort_keys=True) for k, v in one.items()}


@pytest.mark.slow  # two syntheses in each of two designs
def test_syntheses_in_two_processes_are_those_of_one() -> None:
    """design_controllers(workers=2) synthesises and certifies the fuzzy laws in spawned processes at once: the
    laws and their certificates are those of one process, byte for byte (as JSON)."""
    spec = DesignSpec(n_terms=5)
    one = design_controllers(UNC, spec, only=("fsmc", "fpd"))
    two = design_controllers(UNC, spec, only=("fsmc", "fpd"), workers=2)
    assert list(two.syntheses) == list(one.syntheses) == ["fsmc", "fpd"]  # in the order the recipes ask
    for name, got in two.syntheses.items():
        assert got.law == one.syntheses[name].law, name
        assert json.dumps(got.certificate.to_dict(), sort_keys=True) == json.dumps(
            one.syntheses[name].certificate.to_dict(), sort_keys=True), name


def _friction_vertex() -> sf.PlantParams:
    """The weak motor (R high, Kt — and Kb with it — and η low) with the highest steer friction of the box."""
    i = UNC.interval
    return NOM.with_values({name: i(name)[end] for name, end in (
        ("steer_motor.resistance", 1), ("steer_motor.torque_constant", 0), ("steer_motor.back_emf_constant", 0),
        ("steer_motor.efficiency", 0), ("vehicle.steer_friction_rolling", 1),
        ("vehicle.steer_friction_standstill", 1))})


#: Issue 21, item 1 (open): dry friction is not in Theorem S. On the friction vertex the ramps' friction bias
#: (22.5 N·m, 3.3× w̄) holds |s̄| above the proven band: measured max |s̄| 0.19 / 0.18 / 0.20 rad/s against the
#: bands 0.147 / 0.134 / 0.177 (smc / fsmc / fpid; before the linkage). The fuzzy PD's S2 band (0.223) used to
#: cover its 0.175 by chance; S1 on the whole box (issue 21 item 4) proves it with a tighter band (0.173), which
#: the friction bias exceeds too. Every current band: docs/controllers.md.
FRICTION_NOT_PROVEN = ("smc", "fsmc", "fpd", "fpid")


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="issue 21 item 1: friction not in Theorem S"))
    if n in FRICTION_NOT_PROVEN else n for n in ("smc", "fsmc", "fpd", "fpid")])
def test_the_friction_vertex_stays_within_the_proven_band(name: str, suite, sampled) -> None:
    """The adversary of issue 21: the default scenario on the weak-motor / highest-friction vertex, no
    disturbance; after the first second |s̄(t)| must stay within the certificate's band (at every sample)."""
    cert = sampled[name]
    assert cert.holds
    res = sf.simulate(_friction_vertex(), suite.controllers[name], sf.default_reference(), t_final=12.0,
                      control_period=0.01)
    s = np.abs(res.sliding[0, res.t >= 1.0, 1])
    assert s.max() <= cert.band, (name, float(s.max()), cert.band)


def test_a_chattering_design_is_violated_with_a_witness_of_the_full_plant() -> None:
    """Φ = 0.1 at 10 ms: small-signal unstable by Theorem S, and the adversarial search finds the loop that runs
    chattering at a named box vertex (HF fraction ≥ 0.3, measured 0.91): "violated", with both witnesses."""
    from stablefuzzy.suite import sampled_certificates

    suite = design_controllers(UNC, DesignSpec(boundary_layer=0.1), only=("smc",))
    cert = sampled_certificates(suite, uncertainty=UNC)["smc"]
    assert cert.verdict == "violated" and cert.witness is not None and cert.search is not None
    assert cert.witness["hf_fraction"] >= 0.3 and cert.search["chatter_found"] is True
    assert cert.witness["small_signal"]["modulus"] > 1.0
    point, m = cert.witness["plant"], NOM.steer_motor
    kb = m.back_emf_constant * point["steer_motor.torque_constant"] / m.torque_constant  # Kb moves with Kt
    plant = NOM.with_values({**point, "steer_motor.back_emf_constant": kb})
    assert _hf(suite.controllers["smc"], plant, 0.01) >= 0.3  # the witness, re-simulated on its own
    json.dumps(cert.to_dict())  # certificates.json can hold it


def test_the_search_attaches_its_result_where_it_finds_no_chatter(suite, sampled) -> None:
    """A planted open verdict on a design that does not chatter keeps its verdict and carries the search."""
    import dataclasses

    from stablefuzzy.stability import Verdict
    from stablefuzzy.witness import with_search

    open_cert = dataclasses.replace(sampled["smc"], verdict=Verdict.UNDECIDED)
    got = with_search(open_cert, suite.controllers["smc"], uncertainty=UNC)
    assert got.verdict == "undecided" and got.search is not None and got.search["chatter_found"] is False
    assert got.search["plants"] == 1 + 2**6 and 0.0 <= got.search["hf_fraction"] < 0.3
    assert with_search(sampled["smc"], suite.controllers["smc"], uncertainty=UNC) is sampled["smc"]  # holds: as is


def test_what_a_process_keeps_between_certificates_changes_no_certificate(suite) -> None:
    """The plant points' loops and the box's remainders are kept per process (they do not depend on the law): a
    law certified after others, its loops and remainders read back, gets the certificate of a fresh process."""
    import dataclasses

    from stablefuzzy.stability import sampled as sampled_module

    smc = suite.controllers["smc"]
    other = dataclasses.replace(smc, law=dataclasses.replace(smc.law, boundary_layer=0.8 * smc.law.boundary_layer))
    keep = (sampled_module._loop_with_columns, sampled_module._box_memo)
    for memo in keep:
        memo.cache_clear()
    fresh = certify_sampled(other, uncertainty=UNC)
    for memo in keep:
        memo.cache_clear()
    certify_sampled(smc, uncertainty=UNC)
    hits = [memo.cache_info().hits for memo in keep]
    again = certify_sampled(other, uncertainty=UNC)
    assert all(memo.cache_info().hits > h for memo, h in zip(keep, hits, strict=True))  # read back, not computed
    assert repr(again) == repr(fresh) and again.verdict == fresh.verdict


def test_the_rates_the_spectral_radius_rules_out_are_skipped_without_changing_the_certificate(suite,
                                                                                           monkeypatch) -> None:
    """A contraction a < ρ(A_κ)² has no P (the LMI's leading block): its SDP is skipped. The fuzzy P(I+D)'s slow
    integral mode rules out most of its S1 rates; its certificate is the one every rate tried gives, in fewer
    solves."""
    import math

    from stablefuzzy.stability import lmi
    from stablefuzzy.stability import sampled as sampled_module

    solves: list[float] = []
    solve = lmi._solve
    monkeypatch.setattr(lmi, "_solve", lambda *a, **k: solves.append(a[4]) or solve(*a, **k))

    def certified(slack: float) -> tuple[str, int]:
        monkeypatch.setattr(lmi, "_RHO_SLACK", slack)
        for memo in (sampled_module._loop_with_columns, sampled_module._box_memo):
            memo.cache_clear()
        solves.clear()
        return repr(certify_sampled(suite.controllers["fpid"], uncertainty=UNC)), len(solves)

    default = lmi._RHO_SLACK
    every, n_every = certified(math.inf)
    skipped, n_skipped = certified(default)
    assert skipped == every and n_skipped < n_every / 2
