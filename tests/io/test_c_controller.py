"""C99 export of the suite's controllers: the compiled NAME_step reproduces the Python controller's voltages.

The reference is independent of the C: the voltages ``stablefuzzy.simulate`` recorded in a closed-loop run on
the default scenario (the Python ``SteerController.step`` / ``SteerPID.step``), whose recorded measurements and
reference samples are replayed through the compiled CLI in one process; and ``controller.step`` on random runs
that drive the steer and drive commands into their limits (anti-windup, clamps), where the closed loop does not.
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_c_export import assert_pure_library  # same directory

import stablefuzzy as sf
from stablefuzzy.app.cli import main
from stablefuzzy.controllers.base import SteerPD
from stablefuzzy.controllers.wiring import PI_D
from stablefuzzy.errors import ExportError
from stablefuzzy.io.c_controller import command_range, export_controller_c, python_voltages, random_runs
from stablefuzzy.io.c_export import CExport, compile_program, find_compiler, format_rows, parse_rows, run_program
from stablefuzzy.provenance import header_texts
from stablefuzzy.synthesis import fpd_law, fsmc_law

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc or $CC) on this machine")

# Double precision: NAME_step runs the operations of the Python step in the same order and type; what may remain
# is libm against NumPy and the order of the engine's few sums — ulps, far below issue 13's 1e-12 of the range.
DOUBLE_TOL = 1e-12

UNC = sf.ParameterUncertainty.load()
SUITE = sf.design_controllers(UNC, only=("smc", "smc_ct", "pid"))  # no synthesis: ≈ 0.5 s
SMC = SUITE.controllers["smc"]
# The laws the default synthesis produces (its output centres, rounded; synthesising takes a minute): any laws
# would do, the check is the C against Python for the same object.
FSMC_LAW = fsmc_law([0.5236, 0.9048, 0.9524, 1.0], spacing=1.0, input_scale=1.0, output_scale=173.49)
FPD_LAW = fpd_law([0.5132, 0.9067, 0.9533, 1.0], spacing=1.0, input_scale=1.6, output_scale=354.45)
CONTROLLERS = {
    "smc": SMC,
    "smc_ct": SUITE.controllers["smc_ct"],
    "pid": SUITE.controllers["pid"],
    "fsmc": dataclasses.replace(SMC, law=FSMC_LAW),
    "fpd": dataclasses.replace(SMC, law=FPD_LAW),
    "fpid": dataclasses.replace(SMC, law=FPD_LAW.rewired(PI_D, "e", "edot_plus_integral"), integral_gain=1.0),
}


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], tuple[Path, CExport]]:
    """(name, precision) → (executable, CExport), exported and compiled with the strict flags on first use."""
    where = tmp_path_factory.mktemp("cctrl")

    class Lazy(dict):
        def __missing__(self, key: tuple[str, str]) -> tuple[Path, CExport]:
            name, precision = key
            done = export_controller_c(CONTROLLERS[name], where / f"{name}-{precision}", name=name,
                                       precision=precision)
            self[key] = compile_program([done.source, done.cli], done.source.parent / name), done
            return self[key]

    return Lazy()


def closed_loop() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name → (rows (n, 10) of meas ref, recorded voltages (n, 2)) of the default 12 s scenario."""
    out = {}
    for name, controller in CONTROLLERS.items():
        res = sf.simulate(UNC.nominal, controller, sf.default_reference(), t_final=12.0, record="full")
        y, r = res.measurements, res.reference
        rows = np.concatenate([y.position[0], y.velocity[0], *(a[0] for a in r)], axis=1)
        out[name] = rows, res.voltage[0]
    return out


@pytest.fixture(scope="module")
def runs() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return closed_loop()


def replay(exe: Path, rows: np.ndarray) -> np.ndarray:
    """The C's voltages for runs (runs, steps, 10) in one process, ``reset`` between runs."""
    text = "reset\n".join(format_rows(run) for run in np.atleast_3d(rows))
    return parse_rows(run_program(exe, text), 2).reshape(*rows.shape[:-1], 2)


def error(name: str, got: np.ndarray, want: np.ndarray) -> float:
    """max |C − Python| as a fraction of the command range 2 u_max, over samples and both channels."""
    return float(np.max(np.abs(got - want) / command_range(CONTROLLERS[name])))


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_closed_loop_voltages_match_python_in_double(name: str, built: dict, runs: dict) -> None:
    exe, exported = built[name, "double"]
    rows, volts = runs[name]
    assert error(name, replay(exe, rows[None])[0], volts) <= DOUBLE_TOL
    assert np.ptp(volts[:, 1]) > 1.0  # the scenario really steers (V over the trapezoid)
    assert_pure_library(exported)


# Whether the steer command reaches its limit on the random runs: the SMC's torque is at most K₁ = 92 N·m, below
# the actuator's capacity (the suite's actuator region), and the fuzzy SMC's barely above it; the PID and the
# fuzzy PD family saturate (and the P(I+D)'s anti-windup acts). The drive loop saturates under every law.
@pytest.mark.parametrize(("name", "steer_saturates"), [("smc", False), ("smc_ct", False), ("pid", True),
                                                       ("fsmc", False), ("fpd", True), ("fpid", True)])
def test_random_runs_into_the_limits_match_python_in_double(name: str, steer_saturates: bool, built: dict) -> None:
    exe, _ = built[name, "double"]
    rows = random_runs(4, 500, seed=5)
    want = python_voltages(CONTROLLERS[name], rows)
    assert error(name, replay(exe, rows), want) <= DOUBLE_TOL
    at_limit = np.mean(np.abs(want) == command_range(CONTROLLERS[name]) / 2, axis=(0, 1))
    assert at_limit[0] > 0.05 and (at_limit[1] > 0.05) == steer_saturates


def test_a_planted_fault_in_the_anti_windup_is_caught(built: dict, tmp_path: Path) -> None:
    """The P(I+D) with its conditional integration removed from the C: the random runs see it (at 1e-3)."""
    _, exported = built["fpid", "double"]
    src = exported.source.read_text()
    assert src.count("saturated ? s->steer_integral :") == 1
    (tmp_path / "fpid.c").write_text(src.replace("saturated ? s->steer_integral :", "0 ? s->steer_integral :"))
    exe = compile_program([tmp_path / "fpid.c", exported.cli], tmp_path / "fpid", flags=("-std=c99", "-I",
                                                                                            str(exported.header.parent)))
    rows = random_runs(4, 500, seed=5)
    assert error("fpid", replay(exe, rows), python_voltages(CONTROLLERS["fpid"], rows)) > 1e-3


@pytest.mark.parametrize("name", ["pid", "fpd", "fpid"])
def test_single_precision_bound_holds_in_closed_loop(name: str, built: dict, runs: dict) -> None:
    exe, exported = built[name, "single"]
    stated = float(re.search(rf"#define {name.upper()}_ERROR_BOUND (\S+)", exported.header.read_text()).group(1))
    assert stated == exported.error_bound >= exported.measured_error > 0
    # The closed loop is not what the export measured (random runs): the bound is 2 × the largest error seen.
    rows, volts = runs[name]
    err = error(name, replay(exe, rows[None])[0], volts)
    assert 1e-9 <= err <= stated  # ≥ 1e-9: it really is float (double agrees to ~1e-16)


def test_cli_resets_between_runs_and_rejects_bad_rows(built: dict, runs: dict) -> None:
    exe, _ = built["fpid", "double"]
    rows = runs["fpid"][0][:50]
    twice = replay(exe, np.stack([rows, rows]))
    assert np.array_equal(twice[0], twice[1])  # "reset" restores reset(1): the same voltages again
    run = lambda text: subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=False)  # noqa: E731
    for bad, what in (("0 1 2\n", "expected 10 values"), ("0 0 0 x 0 0 0 0 0 0\n", "not a number"),
                      ("0 0 nan 0 0 0 0 0 0 0\n", "not finite")):
        done = run(bad)
        assert done.returncode == 2 and what in done.stderr


def test_header_documents_the_certificate_and_the_columns(tmp_path: Path) -> None:
    cert = sf.certify(FSMC_LAW, against=SUITE.smc_law)
    done = export_controller_c(CONTROLLERS["fsmc"], tmp_path, name="fsmc",
                               **header_texts(certificate=cert, spec=SUITE.spec))
    header = done.header.read_text()
    assert f"verdict {cert.verdict.value.upper()}" in header
    assert f"proven margin (certified lower bound over every box) {cert.certified_lower_bound!r}" in header
    assert f"stablefuzzy {sf.__version__}" in header and "lambda_=5.0" in header
    columns = re.findall(r"(meas|ref)\[(\d)\] +(\w+)", header)
    assert [c[2] for c in columns] == ["x", "gamma", "v", "omega", "x_d", "gamma_d", "v_d", "omega_d", "a_d",
                                       "alpha_d"]  # stablefuzzy.interop.control's MEASUREMENT_ / REFERENCE_NAMES


def test_refuses_what_it_cannot_export(tmp_path: Path) -> None:
    with pytest.raises(ExportError, match="SteerPD"):
        export_controller_c(SteerPD(control_period=0.01, kp=1.0, kd=0.1), tmp_path, name="pd")
    with pytest.raises(ExportError, match="bisector"):
        law = dataclasses.replace(FPD_LAW, system=dataclasses.replace(FPD_LAW.system, defuzzification="bisector"))
        export_controller_c(dataclasses.replace(SMC, law=law), tmp_path, name="fpd")
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_cli_export_controller(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "cfg.toml"
    cfg.write_text("[controllers.fsmc]\noutput_centres = [0.5236, 0.9048, 0.9524, 1.0]\ninput_scale = 1.0\n"
                   "output_scale = 173.49\n")
    assert main(["export", "c", "--controller", "fsmc", "--config", str(cfg), "--out", str(tmp_path / "c")]) == 0
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["fsmc.c", "fsmc.h", "fsmc_cli.c"]
    assert "certificate eq12: holds" in capsys.readouterr().out
    assert main(["export", "c", "--controller", "nope", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nope" in err
