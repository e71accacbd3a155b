"""A law from outside the package (tests/controllers/_saturated_law.py) is simulated, certified and exported
through the public protocol alone (issue 24): two files, nothing in src/ changed.

The law clip(k s̄, ±τ_max) with k = K₁/Φ and τ_max = K₁ *is* the SMC law sat(s̄/Φ) K₁ of eq. (9) with K₂ = 0,
written differently — so the independent reference for every result is the package's own SMC path: the same
trajectory (to rounding), the same sampled-data verdict and band, the same C voltages as its own Python step.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from _saturated_law import SaturatedLinearLaw
from hypothesis import given, settings
from hypothesis import strategies as st

import stablefuzzy as sf
from stablefuzzy.controllers import ClosedFormLaw, SteerController, SteerLaw, SwitchingLaw
from stablefuzzy.controllers.contract import check_controller
from stablefuzzy.io.c_controller import command_range, export_controller_c, python_voltages, random_runs
from stablefuzzy.io.c_export import compile_program, find_compiler, format_rows, parse_rows, run_program
from stablefuzzy.stability import certify_sampled

UNC = sf.ParameterUncertainty.load()
K1, PHI = 60.0, 0.4
SMC = SteerController.for_plant(UNC.nominal, law=SwitchingLaw(k1=K1, boundary_layer=PHI), lambda_=5.0, speed=1.0)
NEW = dataclasses.replace(SMC, law=SaturatedLinearLaw(gain=K1 / PHI, torque_max=K1))


def test_the_law_meets_the_protocol() -> None:
    assert isinstance(NEW.law, SteerLaw) and isinstance(NEW.law, ClosedFormLaw)
    check_controller(NEW)


@settings(max_examples=60, deadline=None)
@given(s_max=st.floats(0.01, 5.0), k=st.floats(1.0, 1e3), cap=st.floats(1.0, 200.0))
def test_its_secant_bounds_hold_on_a_dense_grid(s_max: float, k: float, cap: float) -> None:
    law = SaturatedLinearLaw(gain=k, torque_max=cap)
    s = np.concatenate((np.geomspace(1e-9, s_max, 2001), [cap / k] if cap / k <= s_max else []))
    ratio = law.torque(s) / s
    lo, hi = law.secant(s_max)
    assert lo <= ratio.min() * (1 + 1e-12) and ratio.max() <= hi * (1 + 1e-12)


def test_simulated_like_the_smc_it_equals() -> None:
    a = sf.simulate(UNC.nominal, SMC, sf.default_reference(), t_final=6.0)
    b = sf.simulate(UNC.nominal, NEW, sf.default_reference(), t_final=6.0)
    assert np.ptp(a.voltage[0, :, 1]) > 1.0
    np.testing.assert_allclose(b.voltage, a.voltage, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-9)


def test_certified_like_the_smc_it_equals() -> None:
    a, b = (certify_sampled(c, uncertainty=UNC) for c in (SMC, NEW))
    assert b.verdict is a.verdict and a.holds
    assert b.band == pytest.approx(a.band, rel=1e-9)
    assert b.method == a.method


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc or $CC) on this machine")
def test_exported_to_c_that_runs_its_python_step(tmp_path: Path) -> None:
    done = export_controller_c(NEW, tmp_path, name="satlin")
    exe = compile_program([done.source, done.cli], tmp_path / "satlin")
    rows = random_runs(3, 400, seed=11)
    text = "reset\n".join(format_rows(run) for run in rows)
    got = parse_rows(run_program(exe, text), 2).reshape(*rows.shape[:-1], 2)
    want = python_voltages(NEW, rows)
    assert float(np.max(np.abs(got - want) / command_range(NEW))) <= 1e-12
    assert "saturated linear law" in done.header.read_text()
