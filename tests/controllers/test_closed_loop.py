"""Closed loop of every controller of the default suite on the default trapezoid (0 → 20° → 0, 12 s, Ts = 10 ms).

Measured values (nominal plant; perturbed plant: Mω × 1.5, rolling steer friction 15 → 40 N·m, mass and
drive mass + 30 %), [deg]; "raw hold" is the mean |e| over the last second of each hold whether or not the
loop is at rest (metrics.hold: PI, PID and FP(I+D) end both holds with the command still ramping):

    controller  RMS nom / pert   raw hold nom / pert   settled?      final error nom
    PI          2.23 / 4.16      2.17 / 2.23           no / no       2.33
    PD          3.10 / 6.72      2.69 / 7.14           yes / yes     2.69   (its friction dead band)
    PID         0.34 / 0.61      0.01 / 0.37           no / no       0.00
    SMC         0.61 / 1.72      0.59 / 1.76           yes / yes     0.59
    SMC_CT      0.19 / 1.69      0.24 / 1.68           yes / yes     0.24   (K₁ of issue 11; before: 13.4, stuck)
    FSMC        0.43 / 1.38      0.41 / 1.41           yes / yes     0.41
    FPD         0.30 / 0.99      0.27 / 0.98           yes / yes     0.27
    FP(I+D)     0.18 / 0.49      0.16 / 0.27           no / no       0.16   (its own SMC since issue 11)

The simulation is deterministic (no noise), so the margins below guard against changes of the design, not
against randomness; each is stated where it is used. docs/controllers.md discusses the numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.metrics import steering_metrics
from stablefuzzy.plant import ParameterUncertainty, PlantParams
from stablefuzzy.plant.agv import DRIVE, GAMMA, STEER
from stablefuzzy.references import default_reference
from stablefuzzy.simulate import SimulationResult, simulate
from stablefuzzy.suite import ControllerSuite

NAMES = ("pi", "pd", "pid", "smc", "smc_ct", "fsmc", "fpd", "fpid")
T_FINAL = 12.0
LIMIT = 10.0  # [V], the ±10 V command range


def perturbed_plant(nominal: PlantParams) -> PlantParams:
    """Issue 4's robustness plant: Mω × 1.5, rolling steer friction raised toward standstill, mass + 30 %.

    "Mass" is both the physical mass (road grade only) and the equivalent drive mass Mv that enters M.
    """
    v = nominal.vehicle
    return nominal.with_values(
        {
            "vehicle.steer_inertia": 1.5 * v.steer_inertia,
            "vehicle.steer_friction_rolling": 40.0,
            "vehicle.mass": 1.3 * v.mass,
            "vehicle.drive_mass": 1.3 * v.drive_mass,
        }
    )


def _metrics(r: SimulationResult) -> dict[str, float]:
    m = steering_metrics(
        r.t,
        r.reference.position[..., STEER],
        r.states[..., GAMMA],
        r.voltage[..., STEER],
        holds=[(3.0, 7.0), (9.0, 12.0)],
        ramps_end=[3.0, 9.0],
        amplitude=0.35,
        voltage_limit=LIMIT,
    )
    out = {k: float(np.asarray(v)[0]) for k, v in m.items()}
    out["final_error_deg"] = float(np.degrees(r.reference.position[0, -1, STEER] - r.states[0, -1, GAMMA]))
    out["max_abs_steer_v"] = float(np.abs(r.voltage[0, :, STEER]).max())
    out["max_abs_drive_v"] = float(np.abs(r.voltage[0, :, DRIVE]).max())
    out["max_abs_angle_deg"] = float(np.degrees(np.abs(r.states[0, :, GAMMA]).max()))
    return out


@pytest.fixture(scope="module")
def runs(suite: ControllerSuite, uncertainty: ParameterUncertainty) -> dict[str, dict[str, dict[str, float]]]:
    ref = default_reference()
    plants = {"nominal": uncertainty.nominal, "perturbed": perturbed_plant(uncertainty.nominal)}
    return {
        where: {k: _metrics(simulate(p, suite.controllers[k], ref, t_final=T_FINAL)) for k in NAMES}
        for where, p in plants.items()
    }


def test_suite_has_every_controller(suite: ControllerSuite) -> None:
    assert set(suite.controllers) == set(NAMES)


@pytest.mark.parametrize("where", ["nominal", "perturbed"])
def test_voltage_within_limit(runs, where: str) -> None:
    for name, m in runs[where].items():
        # The command is clipped at ±10 V, so "≤ 10 V" could not fail; what can is that no controller ever reaches
        # the limit on this profile (measured max 3.2 V, FP(I+D)): strictly below it, the clip does none of the work.
        assert m["max_abs_steer_v"] < LIMIT and m["max_abs_drive_v"] < LIMIT, name
        assert m["saturated_fraction"] == 0.0, name


def test_every_controller_tracks_the_nominal_trapezoid(runs) -> None:
    nominal = runs["nominal"]
    for name, m in nominal.items():
        # 3.5°: the bound; the worst is the PD at 3.10° (13 % below), held off by its dead band.
        assert m["rms_error_deg"] < 3.5, name
    for name in ("pid", "smc", "smc_ct", "fsmc", "fpd", "fpid"):
        # Within 1° of the reference at t = 12 s: the worst of these is the SMC at 0.59° (40 % margin).
        assert abs(nominal[name]["final_error_deg"]) < 1.0, name
    # Does not hold for PI and PD (measured 2.33° and 2.69°): the PD stops at the edge of its friction dead band
    # (test_friction_dead_band); the PI (pole 3.7 rad/s fixed by the motor's damping) overshoots the ramp end,
    # sticks, and its integral has not unwound the 15 N·m of friction 3 s later.
    assert abs(nominal["pi"]["final_error_deg"]) > 1.0 and abs(nominal["pd"]["final_error_deg"]) > 1.0


def _first_reach(torque_of, target: float, top: float) -> float:
    """Smallest x ≥ 0 with torque_of(x) = target, on a grid where torque_of is increasing (checked)."""
    x = np.linspace(0.0, top, 20001)
    tau = torque_of(x)
    assert np.all(np.diff(tau) > 0) and tau[-1] > target
    return float(np.interp(target, tau, x))


@pytest.mark.parametrize("where", ["nominal", "perturbed"])
def test_friction_dead_band(suite: ControllerSuite, uncertainty: ParameterUncertainty, runs, where: str) -> None:
    """Without integral action the steer sticks once the commanded torque at rest is below the dry friction.

    At rest (ω = ė = 0, on the hold) the command is a function of e alone, so the steer stays wherever
    |τ(e)| ≤ τsf: |e| ≤ e*, τ(e*) = τsf (notes sec. 4: Φ τsf/(K₁λ) for the SMC).
    """
    plant = uncertainty.nominal if where == "nominal" else perturbed_plant(uncertainty.nominal)
    tsf = plant.vehicle.steer_friction_rolling  # v = 1 m/s is above the blend speed
    c = suite.controllers
    m = plant.steer_motor
    k_u = m.efficiency * m.gear_ratio * m.torque_constant * m.amplifier_gain / m.resistance
    lam = c["smc"].lambda_
    band = {
        "pd": tsf / (k_u * c["pd"].kp),
        "smc": float(c["smc"].law.inverse(tsf)) / lam,
        "fsmc": _first_reach(c["fsmc"].law.torque, tsf, 0.3) / lam,
        "fpd": _first_reach(
            lambda x: c["fpd"].law.torque(np.column_stack([np.zeros_like(x), x])), tsf, 0.3
        ) * c["fpd"].law.input_scale / lam,
    }
    for name, e_star in band.items():
        final = abs(np.radians(runs[where][name]["final_error_deg"]))
        # 1e-3 relative: the stick model of the plant holds ω inside a 0.05 rad/s band, not at exactly 0.
        assert final <= e_star * (1 + 1e-3), name
    # The PD approaches slowly (overdamped) and stops at the edge: measured 0.99999 (nominal) and 0.9976
    # (perturbed, heavier steer) of the band; 1 % covers both.
    assert abs(np.radians(runs[where]["pd"]["final_error_deg"])) == pytest.approx(band["pd"], rel=1e-2)
    if where == "nominal":  # the numbers of docs/controllers.md [deg]
        np.testing.assert_allclose(np.degrees([band[k] for k in ("pd", "smc", "fsmc", "fpd")]),
                                   [2.686, 0.751, 0.434, 0.371], atol=1e-3)


@pytest.mark.parametrize("where", ["nominal", "perturbed"])
def test_fsmc_close_to_smc(runs, where: str) -> None:
    """Paper, section 6: the FSMC performs like the SMC it fuzzifies. Whether "like" (±30 %) holds is judged over
    200 plants of the box by ``stablefuzzy run`` (tests/app/experiments/test_paper.py; on the default design of
    issue 21 the FSMC is markedly more accurate on these two plants). Asserted here what eq. (12) implies: the
    FSMC, whose law dominates the SMC's by ≥ 5 %, is the more accurate of the two."""
    ratio = runs[where]["fsmc"]["rms_error_deg"] / runs[where]["smc"]["rms_error_deg"]
    assert 0.0 < ratio < 1.0


def test_fpd_compared_with_fsmc(runs) -> None:
    """Paper: FPD ≈ FSMC. Whether "≈" holds is decided over the box's plants by ``stablefuzzy run`` (its verdict
    and interval: the report). Asserted: on both plants the FPD is more accurate and stiffer (more voltage total
    variation) than the FSMC — its certified output scale is larger (the anti-diagonal ripple of Table 1 makes
    eq. (14) bind at the ripple's minima)."""
    for where in ("nominal", "perturbed"):
        measured = runs[where]["fpd"]["rms_error_deg"] / runs[where]["fsmc"]["rms_error_deg"]
        assert 0.0 < measured < 1.0, where
        assert runs[where]["fpd"]["voltage_tv_per_s"] > runs[where]["fsmc"]["voltage_tv_per_s"], where


@pytest.mark.parametrize("where", ["nominal", "perturbed"])
def test_fpid_hold_is_not_settled_when_the_hold_ends(runs, where: str) -> None:
    """Paper, Fig. 5: integral action improves the hold. Its read-out at the end of a 3–4 s hold is not a settled
    value: the steer is stuck (e constant) while the integral still ramps the command through the stiction, so a
    longer hold gives another number. The FPD, without integral, is at rest in its dead band. Asserted: the
    FP(I+D)'s command drifts by more than the bound over the last second (measured 0.20 V nominal, 0.43 V
    perturbed; bound 0.1 V) while its error does not move; the FPD's settled."""
    fpid, fpd = runs[where]["fpid"], runs[where]["fpd"]
    assert fpid["hold_settled"] == 0.0 and fpid["hold_command_drift_v"] > 0.1
    assert fpid["hold_error_drift_deg"] < 0.01  # stuck: the error alone would look settled
    assert fpd["hold_settled"] == 1.0 and fpd["hold_command_drift_v"] < 1e-6


def test_does_pid_suffer_most_on_the_perturbed_plant(suite: ControllerSuite, runs) -> None:
    """Paper, section 1: conventional controllers "perform poorly in the presence of significant parametric
    uncertainty". For the PID it does NOT hold here. Degradation = perturbed RMS / nominal RMS, measured:
    PID 1.78, PI 1.87, PD 2.17, FP(I+D) 2.7, SMC 2.82, FSMC 3.17, FPD 3.26, SMC_CT 8.9.

    The perturbation is dominated by the friction raise 15 → 40 N·m: every controller without integral action
    keeps a dead band proportional to τsf (test_friction_dead_band), whereas the PID's integral removes it.
    The PI and PD do suffer most in absolute terms among the controllers that move (4.2° and 6.7°), and the
    computed-torque SMC degrades most relative to its small nominal error (below)."""
    rms = {k: (runs["nominal"][k]["rms_error_deg"], runs["perturbed"][k]["rms_error_deg"]) for k in NAMES}
    degradation = {k: pert / nom for k, (nom, pert) in rms.items()}
    assert degradation["pid"] < 2.0  # 1.78
    for name in ("smc", "fsmc", "fpd", "fpid"):
        assert degradation[name] > 2.4, name  # smallest of these ≈ 2.7 (FP(I+D))
    assert rms["pid"][1] < 1.0  # 0.61°: second best on the perturbed plant, after the FP(I+D) (0.49°)
    assert min(rms["pi"][1], rms["pd"][1]) > 4 * rms["pid"][1]
    # SMC_CT: the perturbed plant lies outside the design box (rolling friction box 10.5 … 22.5 N·m). Since
    # issue 11 K₁ also covers (ρ − 1)(M̂u + Q̂) (56.7 N·m, was 33.8), which exceeds the 40 N·m of stiction: the
    # steer breaks away and tracks (before, K₁ + M̂ω u ≈ 38 N·m never moved it from 0).
    assert suite.gains["smc_ct"].k1 > 40.0
    assert runs["perturbed"]["smc_ct"]["max_abs_angle_deg"] > 15.0
    assert rms["smc_ct"][1] < 3.0  # 1.69°


@pytest.mark.parametrize("name", NAMES)
def test_batch_equals_single_runs(suite: ControllerSuite, uncertainty: ParameterUncertainty, name: str) -> None:
    """Four plants of the uncertainty box at once equal four single runs (every controller is batch-first)."""
    plants = uncertainty.sample(4, seed=2024)
    ref = default_reference()
    controller = suite.controllers[name]
    batch = simulate(plants, controller, ref, t_final=T_FINAL)
    for i in range(4):
        single = simulate(plants.member(i), controller, ref, t_final=T_FINAL)
        # The same arithmetic per member: equal to rounding (measured: bit for bit). x reaches 12 m, so 1e-12
        # relative plus 1e-12 absolute.
        np.testing.assert_allclose(batch.states[i], single.states[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.voltage[i], single.voltage[0], rtol=1e-12, atol=1e-12)
    assert np.ptp(batch.states[:, -1, GAMMA]) > 0  # the members really differ
