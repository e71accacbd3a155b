"""Parameters: the default TOML set, validation errors naming field and value, the batch layout."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.params import (
    CONFIDENCE_LEVELS,
    N_PARAMS,
    PARAMETER_NAMES,
    UNITS,
    PlantBatch,
    PlantParams,
    load_params,
    load_provenance,
)


@pytest.fixture(scope="module")
def plant() -> PlantParams:
    return load_params()


def test_default_set_has_provenance_for_every_field() -> None:
    records = load_provenance()
    assert set(records) == set(PARAMETER_NAMES)
    for rec in records.values():
        assert rec.unit == UNITS[rec.name]
        assert rec.source.strip(), rec.name
        assert rec.confidence in CONFIDENCE_LEVELS


def test_default_values_follow_the_notes(plant: PlantParams) -> None:
    # shared/notes/agv-model.md sec. 1 table.
    v, s = plant.vehicle, plant.steer_motor
    assert (v.drive_mass, v.steer_inertia, v.wheel_radius, v.coupling_inertia) == (550.0, 5.0, 0.23, 2.0)
    assert (v.steer_friction_rolling, v.steer_friction_standstill, v.drive_friction) == (15.0, 50.0, 110.0)
    assert (s.resistance, s.inductance, s.gear_ratio, s.efficiency, s.current_limit) == (0.39, 1.9e-3, 100.0, 0.8, 25.0)
    # derived values quoted in the notes (sec. 2) to 3 digits (hence rel=1e-3): 10.7 N·m per motor volt
    # (×2.4 V/V) and 55.6 N·m·s/rad; the others are products of exact inputs (default approx: rounding)
    assert s.torque_per_volt == pytest.approx(10.67 * 2.4, rel=1e-3)
    assert s.back_emf_damping == pytest.approx(55.6, rel=1e-3)
    assert s.max_torque == pytest.approx(104.0)
    # notes: "Mv·r·Mw ≈ 632 ≫ N²(1+r)²/4"
    assert v.drive_mass * v.wheel_radius * v.steer_inertia == pytest.approx(632.5)


def test_array_round_trip(plant: PlantParams) -> None:
    arr = plant.to_array()
    assert arr.shape == (N_PARAMS,)
    assert PlantParams.from_array(arr) == plant
    changed = plant.with_values({"vehicle.steer_inertia": 7.5, "steer_motor.resistance": 0.5})
    assert changed.vehicle.steer_inertia == 7.5 and changed.steer_motor.resistance == 0.5
    assert changed.vehicle.drive_mass == plant.vehicle.drive_mass


@pytest.mark.parametrize(
    ("group", "field", "value"),
    [
        ("vehicle", "steer_inertia", -1.0),  # negative inertia
        ("vehicle", "drive_mass", math.nan),  # NaN
        ("vehicle", "wheel_radius", 0.0),  # zero where positive is required
        ("vehicle", "drive_friction", -5.0),  # negative friction
        ("steer_motor", "efficiency", 1.2),  # efficiency above 1
        ("drive_motor", "inductance", math.inf),
    ],
)
def test_invalid_field_is_named(plant: PlantParams, group: str, field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"{field} = {value!r}"):
        dataclasses.replace(getattr(plant, group), **{field: value})


def test_indefinite_inertia_is_rejected(plant: PlantParams) -> None:
    # Mv r Mω = 632.5 > ((1 + r) N / 2)² needs |N| < 40.9 kg·m: N = 50 makes the symmetric part indefinite.
    with pytest.raises(ParameterError, match=r"coupling_inertia = 50.0.*not positive definite"):
        dataclasses.replace(plant.vehicle, coupling_inertia=50.0)
    dataclasses.replace(plant.vehicle, coupling_inertia=40.0)  # just inside


def test_batch_validation_names_member(plant: PlantParams) -> None:
    values = np.repeat(plant.to_array()[None], 3, axis=0)
    values[2, PARAMETER_NAMES.index("vehicle.steer_inertia")] = -2.0
    with pytest.raises(ParameterError, match=r"vehicle.steer_inertia = -2.0 \(batch member 2\)"):
        PlantBatch(values)
    batch = PlantBatch(np.repeat(plant.to_array()[None], 3, axis=0))
    assert batch.size == 3 and batch.member(1) == plant
    with pytest.raises(ValueError):
        batch.values[0, 0] = 1.0  # read-only


def _write(tmp_path, text: str):
    path = tmp_path / "p.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_unknown_toml_key_is_named(tmp_path) -> None:
    base = _default_text()
    with pytest.raises(ParameterError, match=r"unknown key vehicle.'drive_massive'"):
        load_params(_write(tmp_path, base + '\n[vehicle.drive_massive]\nvalue = 1.0\nunit = "kg"\nsource = "x"\n'
                           'confidence = "low"\n'))
    with pytest.raises(ParameterError, match=r"unknown key 'extra'"):
        load_params(_write(tmp_path, base + "\n[extra]\na = 1\n"))
    with pytest.raises(ParameterError, match=r"unknown key vehicle.mass.'comment'"):
        load_params(_write(tmp_path, base.replace('[vehicle.mass]\n', '[vehicle.mass]\ncomment = "x"\n')))


def test_unit_mismatch_and_missing_entry(tmp_path) -> None:
    base = _default_text()
    with pytest.raises(ParameterError, match=r"vehicle.wheel_radius.unit = 'mm', expected 'm'"):
        load_params(_write(tmp_path, base.replace('value = 0.23\nunit = "m"', 'value = 0.23\nunit = "mm"')))
    start = base.index("[vehicle.cd1]")
    end = base.index("[vehicle.cd2]")
    with pytest.raises(ParameterError, match=r"missing table \[vehicle.cd1\]"):
        load_params(_write(tmp_path, base[:start] + base[end:]))


def _default_text() -> str:
    from importlib import resources

    return resources.files("stablefuzzy").joinpath("data/agv_default.toml").read_text(encoding="utf-8")


def test_docs_table_matches_the_parameter_file() -> None:
    # docs/plant.md carries the provenance table generated from the TOML: it must not drift from it.
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "plant.md").read_text(encoding="utf-8")
    assert "estimate, not the identified" in doc.replace("**", "").replace("\n> ", " ")
    records = load_provenance()
    for name, rec in records.items():
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{name}` |"))
        cells = [c.strip() for c in row.split("|")[1:-1]]
        assert float(cells[1]) == rec.value and cells[2] == rec.unit and cells[3] == rec.confidence, name
