"""python-control blocks: the interconnection of plant and controller reproduces stablefuzzy.simulate.

The two integrate the same right-hand side (plant.kernel.state_derivative) differently: simulate with fixed-step RK4
at plant_dt, python-control with solve_ivp (DOP853, rtol 1e-10, atol 1e-12) over each control period. Their
difference is therefore RK4's global error, estimated independently by step halving, plus solve_ivp's.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

control = pytest.importorskip("control", reason="python-control is the optional extra [control]")

from stablefuzzy.controllers.actuation import SpeedLoop, SteerMotorInverse  # noqa: E402
from stablefuzzy.controllers.base import OpenLoop, SteerPD  # noqa: E402
from stablefuzzy.controllers.laws import FuzzyPDLaw  # noqa: E402
from stablefuzzy.controllers.steer import SteerController  # noqa: E402
from stablefuzzy.controllers.wiring import PI_D  # noqa: E402
from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition  # noqa: E402
from stablefuzzy.interop.control import closed_loop_response, plant_system  # noqa: E402
from stablefuzzy.plant import load_params  # noqa: E402
from stablefuzzy.plant.agv import N_STATE, cruise_command, cruise_state  # noqa: E402
from stablefuzzy.references import default_reference  # noqa: E402
from stablefuzzy.simulate import simulate  # noqa: E402

PLANT = load_params()
RTOL, ATOL = 1e-10, 1e-12
PLANT_DT = 1e-3


def _fuzzy_law() -> FuzzyPDLaw:
    """The Table-1 law with N_s = 2 rad/s and the SMC's K₁ ≈ 92 N·m of the default design as output scale
    (built directly: the suite's synthesis and certificate take ≈ 30 s and are not what is tested here)."""
    table1 = FuzzySystem((uniform_partition("edot", 9), uniform_partition("e", 9)), (uniform_partition("u", 9),),
                         rules_from_table(diagonal_rule_table(9)), name="fpd")
    return FuzzyPDLaw(system=table1, input_scale=2.0, output_scale=92.0)


def _controllers() -> dict[str, object]:
    act = SteerMotorInverse(PLANT.steer_motor)
    drive = SpeedLoop.from_plant(PLANT, 1.0, control_period=0.01, voltage_limit=PLANT.drive_motor.command_limit)
    return {
        "steer_pd": SteerPD(0.01, kp=20.0, kd=2.0, drive_voltage=float(cruise_command(PLANT, 1.0)[0])),
        "fpd": SteerController(law=_fuzzy_law(), lambda_=5.0, actuator=act, drive=drive),  # state: drive integral
        "fpid": SteerController(law=_fuzzy_law().rewired(PI_D), lambda_=5.0, integral_gain=1.0, actuator=act,
                                drive=drive),  # + the steer integral with anti-windup
    }


def integration_tolerance(sim_h: np.ndarray, sim_half: np.ndarray, pc: np.ndarray) -> np.ndarray:
    """Per-state bound on |simulate − python-control| over a run of n control periods (arrays (n + 1, N_STATE))."""
    # Tolerance per state: (1) simulate's RK4 error at plant_dt, estimated by step halving (Richardson: for a
    # 4th-order method err(h) ≈ 16/15 |x_h − x_{h/2}|), with a margin of 2 because the right-hand side has kinks
    # (current limiter, stick/slip, rate governor) where the order drops; (2) solve_ivp's error: its local
    # tolerance atol + rtol·|x| per control period, accumulated over the n periods without amplification (the
    # loop is stable) — a bound, not an estimate.
    richardson = np.abs(sim_h - sim_half).max(axis=0)
    n = pc.shape[0] - 1
    return 2.0 * richardson + n * (ATOL + RTOL * np.abs(pc).max(axis=0))


# 4 s of the default scenario for each; the full 12 s for the controller with the most state in the slow tier.
CASES = [("steer_pd", 4.0), ("fpd", 4.0), ("fpid", 4.0),
         pytest.param("fpid", 12.0, marks=pytest.mark.slow)]


@pytest.mark.parametrize(("name", "t_final"), CASES)
def test_interconnection_reproduces_simulate(name: str, t_final: float) -> None:
    controller = _controllers()[name]
    ref = default_reference()
    x0 = cruise_state(PLANT, 1.0)[0]
    resp = closed_loop_response(PLANT, controller, ref, t_final=t_final, initial_state=x0, rtol=RTOL, atol=ATOL)
    pc = resp.states[:N_STATE].T  # (n + 1, N_STATE) at the control samples
    sim = {h: simulate(PLANT, controller, ref, t_final=t_final, initial_state=x0, plant_dt=h).states[0]
           for h in (PLANT_DT, PLANT_DT / 2)}
    assert np.array_equal(resp.time, np.arange(pc.shape[0]) * 0.01)
    diff = np.abs(sim[PLANT_DT] - pc).max(axis=0)
    tol = integration_tolerance(sim[PLANT_DT], sim[PLANT_DT / 2], pc)
    assert np.all(diff <= tol), (diff, tol)
    # simulate approaches the python-control solution as its step shrinks: no systematic difference hides in tol.
    assert np.all(np.abs(sim[PLANT_DT / 2] - pc).max(axis=0) < diff)
    # The voltages python-control computed are the controller's, to the same state agreement.
    u_sim = simulate(PLANT, controller, ref, t_final=t_final, initial_state=x0, plant_dt=PLANT_DT / 2).voltage[0]
    assert np.abs(resp.outputs[4:].T - u_sim).max() <= 1e-5  # ≈ state error (≤ 1e-6) × the laws' gains (≤ 10 V/unit)


def test_plant_parameters_come_from_plant_params() -> None:
    """Overriding a parameter in python-control equals simulating the plant built with that value."""
    heavier = PLANT.with_values({"vehicle.steer_inertia": 2.0 * PLANT.vehicle.steer_inertia})
    sys_ = plant_system(PLANT)
    assert sys_.params["vehicle.steer_inertia"] == PLANT.vehicle.steer_inertia
    assert sys_.isctime() and sys_.state_labels[1] == "gamma" and sys_.input_labels == ["u_drive", "u_steer"]
    x0 = cruise_state(PLANT, 1.0)[0]
    t = np.arange(21) * 0.01
    volts = (float(cruise_command(PLANT, 1.0)[0]), 3.0)
    u = np.tile(np.array(volts)[:, None], (1, t.size))  # constant: python-control's interpolation is the ZOH
    resp = {k: control.input_output_response(sys_, t, u, x0, params=p, solve_ivp_method="DOP853",
                                             solve_ivp_kwargs={"rtol": RTOL, "atol": ATOL}).states.T
            for k, p in (("nominal", None), ("heavier", {"vehicle.steer_inertia": heavier.vehicle.steer_inertia}))}
    sim = {h: simulate(heavier, OpenLoop(0.01, volts), default_reference(), t_final=0.2, initial_state=x0,
                       plant_dt=h).states[0] for h in (PLANT_DT, PLANT_DT / 2)}
    tol = integration_tolerance(sim[PLANT_DT], sim[PLANT_DT / 2], resp["heavier"])
    assert np.all(np.abs(sim[PLANT_DT] - resp["heavier"]).max(axis=0) <= tol)
    # ... and the override mattered: the steer angle moved by far more than the tolerance.
    assert np.abs(resp["heavier"][:, 1] - resp["nominal"][:, 1]).max() > 100 * tol[1]


def test_import_stablefuzzy_does_not_import_control() -> None:
    code = "import sys, stablefuzzy; assert 'control' not in sys.modules, 'control imported'"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, check=False).returncode == 0


def test_missing_control_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "control", None)  # makes `import control` raise ImportError
    monkeypatch.delitem(sys.modules, "stablefuzzy.interop.control", raising=False)
    with pytest.raises(ImportError, match=r"stablefuzzy\[control\]"):
        import stablefuzzy.interop.control  # noqa: F401
