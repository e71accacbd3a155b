"""Issue 25, logs in: the exciting reference, the vehicle-log format, and identification on simulated logs.

The references are the simulated plant's own parameters (the truth of the log) and closed forms (the profiles'
derivatives, their limits on a grid finer than the one that scaled them).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stablefuzzy as sf
from stablefuzzy.app.cli import main
from stablefuzzy.app.experiments.vehicle_logs import motor_facts, simulated_logs
from stablefuzzy.errors import LogFormatError, ParameterError
from stablefuzzy.excitation import CosineSpeed, Multisine, excitation_reference
from stablefuzzy.identify import MECHANICAL, identify
from stablefuzzy.io.vehicle_log import MAGIC, MIN_ROWS, VehicleLog, read_log, write_log
from stablefuzzy.plant import PlantBatch
from stablefuzzy.plant.effects import Effects
from stablefuzzy.references import ConstantVelocity

UNC = sf.ParameterUncertainty.load()
PLANT = UNC.nominal


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000), rate=st.floats(0.1, 1.0), acc=st.floats(0.5, 10.0), angle=st.floats(0.1, 0.5),
       carrier=st.floats(0.0, 0.9))
def test_the_multisine_keeps_its_limits_and_its_derivatives(seed: int, rate: float, acc: float, angle: float,
                                                            carrier: float) -> None:
    try:
        m = Multisine(duration=30.0, seed=seed, rate_max=rate, acceleration_max=acc, angle_max=angle,
                      carrier_rate=carrier * rate)
    except ParameterError as exc:  # refused, saying why: the only other outcome
        assert "no room for the tones" in str(exc)
        return
    t = np.arange(0.0, 30.0, 2.5e-4)  # four times finer than the grid that scaled it
    s = m.evaluate(t)
    assert np.abs(s.position).max() <= angle * 1.001 and np.abs(s.velocity).max() <= rate * 1.001
    assert np.abs(s.acceleration).max() <= acc * 1.001
    inner = slice(10, -10)
    np.testing.assert_allclose(np.gradient(s.position, t)[inner], s.velocity[inner], atol=1e-5 * rate + 1e-9)
    np.testing.assert_allclose(np.gradient(s.velocity, t)[inner], s.acceleration[inner], atol=2e-3 * acc)
    assert s.position[0] == s.velocity[0] == s.acceleration[0] == 0.0 and abs(s.position[-1]) < 1e-9  # faded


def test_on_the_carrier_the_steer_keeps_one_sign_for_most_of_each_half_period() -> None:
    """Default profile: the tones' rate is at most half the carrier's 0.3 rad/s, so |ω_d| ≥ 0.1 rad/s on ≥ 70 %
    of the samples (a carrier alone: 1 − (2/π) asin(1/3) = 78 %, less what the tones take near its reversals)."""
    s = Multisine(duration=60.0).evaluate(np.arange(0.0, 60.0, 0.01))
    assert np.mean(np.abs(s.velocity) >= 0.1) >= 0.7


def test_the_speed_sweep_is_a_cosine() -> None:
    c = CosineSpeed(v_lo=0.2, v_hi=1.5, period=20.0)
    t = np.linspace(0.0, 40.0, 40001)
    s = c.evaluate(t)
    np.testing.assert_allclose(s.velocity, 0.85 - 0.65 * np.cos(2 * math.pi * t / 20.0), atol=1e-12)
    np.testing.assert_allclose(np.gradient(s.position, t)[1:-1], s.velocity[1:-1], atol=1e-6)
    assert s.velocity.min() == pytest.approx(0.2) and s.velocity.max() == pytest.approx(1.5)


def _log(n: int = MIN_ROWS + 10, dt: float = 0.01) -> VehicleLog:
    t = np.arange(n) * dt
    return VehicleLog(t, np.sin(t), 1.0 + 0.1 * t, np.cos(t), 0.5 * np.sin(3 * t))


def test_a_log_survives_its_csv_bit_for_bit(tmp_path: Path) -> None:
    log = _log()
    back = read_log(write_log(log, tmp_path / "a.csv", comments=("a test",)))
    for name in ("time", "steer_angle", "drive_speed", "steer_voltage", "steer_current"):
        assert np.array_equal(getattr(back, name), getattr(log, name))
    assert back.drive_torque is None and back.period == pytest.approx(0.01)


@pytest.mark.parametrize(("edit", "culprit"), [
    (lambda lines: ["# something else", *lines[1:]], ":1: not a stablefuzzy vehicle log"),
    (lambda lines: [lines[0], "time_s,angle", *lines[2:]], ":2: columns must be"),
    (lambda lines: [*lines[:5], "0.03,nan,1,2,3", *lines[6:]], ":6: column steer_angle_rad = 'nan'"),
    (lambda lines: [*lines[:5], "0.03,0,1,2", *lines[6:]], ":6: 4 values"),
    (lambda lines: [*lines[:5], "0.5,0,1,2,3", *lines[6:]], "time must increase in equal steps"),
    (lambda lines: lines[:50], "rows; a log needs at least"),
])
def test_a_bad_log_is_refused_naming_the_culprit(tmp_path: Path, edit, culprit: str) -> None:
    path = write_log(_log(), tmp_path / "a.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == MAGIC
    path.write_text("\n".join(edit(lines)) + "\n")
    with pytest.raises(LogFormatError, match=culprit.replace("(", r"\(")):
        read_log(path)


@pytest.fixture(scope="module")
def clean_log() -> VehicleLog:
    ctrl = sf.design_controllers(UNC, only=("smc",)).controllers["smc"]
    [log] = simulated_logs(PlantBatch.from_params([PLANT]), ctrl, excitation_reference(duration=60.0),
                           t_final=60.0, effects=Effects(), seed=0)
    return log


def test_a_clean_log_gives_back_the_plant(clean_log: VehicleLog) -> None:
    """Noise-free log of the nominal plant: the servo within 1 % (L within 5 %: its pole is at 33 Hz, a third of
    the sampling rate), the steer row's ratios Ω/(η Kt) within 3 % (friction 1 %), cond(W) reported."""
    out = identify([clean_log], motor_facts(PLANT, Effects()), efficiency=(0.8, 0.8))
    m, v = PLANT.steer_motor, PLANT.vehicle
    est = out.estimates
    assert est["steer_motor.resistance"].value == pytest.approx(m.resistance, rel=0.01)
    assert est["steer_motor.back_emf_constant"].value == pytest.approx(m.back_emf_constant, rel=0.01)
    assert est["steer_motor.inductance"].value == pytest.approx(m.inductance, rel=0.05)
    k = m.efficiency * m.torque_constant
    assert out.ratios["vehicle.steer_inertia"].value == pytest.approx(v.steer_inertia / k, rel=0.03)
    assert out.ratios["vehicle.steer_friction_rolling"].value == pytest.approx(v.steer_friction_rolling / k, rel=0.01)
    assert out.ratios["vehicle.steer_friction_standstill"].value == pytest.approx(
        v.steer_friction_standstill / k, rel=0.03)
    assert 1.0 <= out.condition["mechanical"] < 1e3 and out.samples["mechanical"] > 60  # 0.3-s windows (≥ 10 a column)
    assert "steer_motor.efficiency" not in out.unidentified  # supplied


def test_a_log_without_excitation_names_what_it_cannot_identify() -> None:
    """The paper's 12-s trapezoid: too short and too slow for the servo's windows and the steer row — each
    parameter named, with why; the multisine at a constant 1 m/s: v̇ ≡ 0 (N) and b(v) ≡ 0 (τsf at standstill)
    never move. The efficiency is never identified unless supplied."""
    ctrl = sf.design_controllers(UNC, only=("smc",)).controllers["smc"]
    one = PlantBatch.from_params([PLANT])
    [paper] = simulated_logs(one, ctrl, sf.default_reference(), t_final=12.0, effects=Effects(), seed=0)
    out = identify([paper], motor_facts(PLANT, Effects()))
    assert set(MECHANICAL) | {"steer_motor.efficiency"} <= set(out.unidentified)
    assert all("windows" in out.estimates[n].reason for n in MECHANICAL)
    assert "supply" in out.estimates["steer_motor.efficiency"].reason
    flat_ref = sf.ReferenceTrajectory(drive=ConstantVelocity(1.0), steer=Multisine(duration=60.0))
    [flat] = simulated_logs(one, ctrl, flat_ref, t_final=60.0, effects=Effects(), seed=0)
    flat = VehicleLog(flat.time, flat.steer_angle, np.full_like(flat.drive_speed, 1.0), flat.steer_voltage,
                      flat.steer_current)  # the speed loop holds 1 m/s; its small ripple set to exactly 0
    out = identify([flat], motor_facts(PLANT, Effects()), efficiency=(0.8, 0.8))
    assert {"vehicle.coupling_inertia", "vehicle.steer_friction_standstill"} <= set(out.unidentified)
    assert all("does not move" in out.estimates[n].reason
               for n in ("vehicle.coupling_inertia", "vehicle.steer_friction_standstill"))
    assert out.estimates["vehicle.steer_inertia"].identified


def test_the_commands_write_a_profile_and_a_log_and_refuse_bad_options(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture) -> None:
    assert main(["excite", "--duration", "20", "--out", str(tmp_path / "x.csv")]) == 0
    rows = np.loadtxt(tmp_path / "x.csv", delimiter=",", comments="#", skiprows=3)
    assert rows.shape == (2001, 5) and np.abs(rows[:, 2]).max() <= 0.5 + 1e-12
    assert main(["log", "--duration", "10", "--effects", "noise,quantisation", "--out", str(tmp_path / "l.csv")]) == 0
    log = read_log(tmp_path / "l.csv")
    assert log.time.size == 1001 and np.ptp(log.steer_angle) > 0.05
    capsys.readouterr()
    assert main(["log", "--effects", "bogus", "--out", str(tmp_path / "m.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'bogus' is not an effect" in err[0] and not (tmp_path / "m.csv").exists()
