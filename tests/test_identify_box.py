"""Issue 25, box out: the parameter-file writer, ``stablefuzzy identify`` and the gains of an identified box.

References: the package's own parameter file read back (the writer must reproduce it bit for bit), and the
simulated plants' own parameters (the truth of each log).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.app.cli import main
from stablefuzzy.app.experiments.vehicle_logs import motor_facts, simulated_logs
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.errors import ParameterError, UnidentifiedError
from stablefuzzy.excitation import excitation_reference
from stablefuzzy.identify import identified_uncertainty, identify
from stablefuzzy.io.vehicle_log import write_log
from stablefuzzy.plant.effects import Effects, MeasurementNoise, Quantisation
from stablefuzzy.plant.parameter_file import parameter_document, write_parameter_file
from stablefuzzy.plant.params import PARAMETER_NAMES, load_provenance
from stablefuzzy.plant.uncertainty import TIED_PARAMETERS, ParameterBound, ParameterUncertainty

UNC = sf.ParameterUncertainty.load()
SENSORS = Effects(quantisation=Quantisation(), noise=MeasurementNoise(), delay=True)
ETA = "steer_motor.efficiency"
CS1 = "vehicle.cs1"


def test_the_writer_gives_back_the_package_file_bit_for_bit(tmp_path: Path) -> None:
    """Every value, unit, source, confidence and interval (fractions written as the intervals they meant)."""
    records = load_provenance()
    path = write_parameter_file(tmp_path / "p.toml", parameter_document(UNC, records, meta={"status": "estimate"}))
    back = ParameterUncertainty.load(path)
    assert np.array_equal(back.nominal.to_array(), UNC.nominal.to_array())
    assert back.names == UNC.names
    assert all(back.interval(n) == UNC.interval(n) for n in PARAMETER_NAMES)
    assert load_provenance(path) == records
    with pytest.raises(ParameterError, match=r"no source for vehicle\.mass"):
        parameter_document(UNC, {k: v for k, v in records.items() if k != "vehicle.mass"}, meta={})


@pytest.fixture(scope="module")
def box_logs() -> tuple[sf.PlantBatch, list]:
    """Six plants of the box (seed 11), the default SMC on the exciting reference, noise, quantisation, delay."""
    plants = UNC.sample(6, seed=11)
    ctrl = sf.design_controllers(UNC, only=("smc",)).controllers["smc"]
    logs = simulated_logs(plants, ctrl, excitation_reference(duration=60.0), t_final=60.0, effects=SENSORS, seed=4)
    return plants, logs


def _truth(plant: sf.PlantParams, name: str) -> float:
    group, field = name.split(".")
    return float(getattr(getattr(plant, group), field))


def _need(box: ParameterUncertainty, truth: sf.PlantParams, addressed: tuple[str, ...]) -> ParameterUncertainty:
    """The smallest box the design could have used: the identified nominal and, per addressed parameter, the
    interval between it and the truth (its ψ̄ is |Ω_true − Ω̂| exactly; the rest as identified)."""
    bounds = dict(box.bounds)
    for name in addressed:
        x, t = _truth(box.nominal, name), _truth(truth, name)
        bounds[name] = ParameterBound(min(x, t), max(x, t), "hull of the estimate and the truth")
    return ParameterUncertainty(box.nominal, bounds)


def test_an_identified_box_holds_the_truth_and_its_gains_cover_what_the_truth_needs(box_logs) -> None:
    """Issue 25's acceptance on six logs (the 200-log statistics: benchmarks/identification.py): the box holds
    every identified parameter's true value on all but at most one log (each log's intervals are jointly 95 %:
    P(two or more of six logs miss) ≈ 3 %; of these six, log 0 misses L by 0.9 %), and K₁ and K₂ of the box
    (SMC with and without computed torque) are at least the K₁, K₂ its plant needs, for each log. η is supplied as the
    prior's interval; Cs1 (ω² too small on the profile to identify it) and any other parameter a log leaves
    unidentified get supplied intervals."""
    plants, logs = box_logs
    env = OperatingEnvelope()
    missed = []
    for b, log in enumerate(logs):
        truth = plants.member(b)
        result = identify([log], motor_facts(UNC.nominal, SENSORS), efficiency=UNC.interval(ETA), seed=b)
        assert CS1 in result.unidentified
        # what the logs leave (Cs1; on some logs N, whose v̇ column is weak) supplied as the prior's interval
        given = {n: UNC.interval(n) for n in result.unidentified if n not in TIED_PARAMETERS} | {CS1: (0.0, 0.5)}
        box = identified_uncertainty(result, UNC, supplied=given)
        addressed = tuple(n for n, e in result.estimates.items() if e.identified and n not in TIED_PARAMETERS)
        assert {"steer_motor.resistance", "steer_motor.inductance", "steer_motor.torque_constant",
                "vehicle.steer_inertia", "vehicle.steer_friction_rolling"} <= set(addressed)
        missed += [(b, n) for n in addressed if not box.interval(n)[0] <= _truth(truth, n) <= box.interval(n)[1]]
        m, m0 = box.nominal.steer_motor, UNC.nominal.steer_motor
        assert m.back_emf_constant == pytest.approx(result.estimates["steer_motor.back_emf_constant"].value,
                                                    rel=1e-15)  # identified as Kb; Kt keeps the prior's ratio
        assert m.torque_constant / m.back_emf_constant == pytest.approx(
            m0.torque_constant / m0.back_emf_constant, rel=1e-15)
        for ct in (False, True):
            have = smc_gains(box, env, lambda_=5.0, computed_torque=ct)
            need = smc_gains(_need(box, truth, addressed), env, lambda_=5.0, computed_torque=ct)
            assert have.k1 >= need.k1 and have.k2 >= need.k2 > 0, (b, ct, have, need)
    assert len({b for b, _ in missed}) <= 1, missed


def test_no_bound_is_invented(box_logs) -> None:
    """Without η and Cs1 supplied the box is refused, naming both; a bound on a tied parameter is refused."""
    _, logs = box_logs
    result = identify([logs[0]], motor_facts(UNC.nominal, SENSORS))
    with pytest.raises(UnidentifiedError) as err:
        identified_uncertainty(result, UNC)
    assert {ETA, CS1} <= set(err.value.names) and "vehicle.steer_inertia" in err.value.names  # known as Ω/η only
    with pytest.raises(ParameterError, match=r"follows steer_motor\.torque_constant"):
        identified_uncertainty(result, UNC, supplied={"steer_motor.back_emf_constant": (0.04, 0.06)})


def test_the_command_writes_a_box_the_tool_reads_and_refuses_without_bounds(box_logs, tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture) -> None:
    """Exit 1 naming what is missing (nothing written), exit 0 with --efficiency and --bound, exit 2 on a bad
    --bound; the written file is a parameter file whose box holds the log's plant."""
    plants, logs = box_logs
    log = write_log(logs[1], tmp_path / "run.csv")
    out = tmp_path / "plant.toml"
    capsys.readouterr()
    assert main(["identify", str(log), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ETA in err[0] and CS1 in err[0] and not out.exists()
    lo, hi = UNC.interval(ETA)
    assert main(["identify", str(log), "--efficiency", f"{lo},{hi}", "--bound", f"{CS1}=0,0.5",
                 "--bound", "vehicle.coupling_inertia=0,4", "--out", str(out)]) == 0  # N: v̇ weak on this log
    box = ParameterUncertainty.load(out)
    assert box.interval(ETA) == (lo, hi) and box.interval(CS1) == (0.0, 0.5)
    for name in ("steer_motor.resistance", "steer_motor.torque_constant", "vehicle.steer_inertia"):
        a, b = box.interval(name)
        assert a <= _truth(plants.member(1), name) <= b
    assert "identified from run.csv" in load_provenance(out)["vehicle.steer_inertia"].source
    capsys.readouterr()
    assert main(["identify", str(log), "--bound", "vehicle.nonsense=1,2", "--out", str(out)]) == 2
    assert "--bound" in capsys.readouterr().err
