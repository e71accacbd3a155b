"""Issue 19: what a new user meets. Every bad input below is planted and must give exit code 2 and ONE line on
stderr naming the culprit (file, key, value), with no traceback and before any long work; a design whose margin
cannot be proven is a flagged row of a sweep, not a crash.

"Before any long work" is measured: every refused command here would spend ≥ 60 s designing, certifying or
simulating (issue 19 timed them at 65–120 s); a refusal within :data:`EARLY` s (imports and loading the
configuration take ≈ 2–5 s on a loaded 2-core machine) cannot have done that work.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from stablefuzzy.app.cli import main

EARLY = 30.0  # [s] see the module docstring
DATA = Path(__file__).resolve().parents[1] / "data"


def cli(*args: object) -> tuple[int, str, str, float]:
    """``main`` in-process: (exit code, stdout, stderr, seconds)."""
    t0 = time.perf_counter()
    with CliRunner().isolation() as (out, err, _):
        code = main([str(a) for a in args])
        sys.stdout.flush()
        sys.stderr.flush()
        return code, out.getvalue().decode(), err.getvalue().decode(), time.perf_counter() - t0


def assert_refused(code: int, err: str, seconds: float, *fragments: str) -> None:
    assert code == 2, err
    assert err.startswith("stablefuzzy: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert seconds < EARLY, f"refused after {seconds:.1f} s"
    for fragment in fragments:
        assert fragment in err, err


# ------------------------------------------------------------------------------------------ configuration values
@pytest.mark.parametrize(("text", "fragments"), [
    ("[scenario.profile]\namplitude = 0.0\n", ["scenario.profile.amplitude = 0.0", "non-zero"]),
    ("[scenario.profile]\namplitude = 1e6\n", ["scenario.profile.amplitude = 1000000.0", "0.5 rad"]),
    ("[effects]\nseed = -1\n", ["effects.seed = -1"]),
    ("[claims]\nseed = -1\n", ["claims.seed = -1"]),
    ("[design]\nlambda = 1e-300\n", ["design.lambda = 1e-300"]),
    ("[design]\nlambda = 1e6\n", ["design.lambda = 1e+06"]),
    ("[scenario]\nspeed = true\n", ["scenario.speed = True"]),
    ("[effects]\ndelay = \"yes\"\n", ["effects.delay = 'yes'"]),
    ("[effects]\nnoise = 1\n", ["effects.noise = 1"]),
    ("[claims]\nplants = 20.5\n", ["claims.plants = 20.5"]),
    ("[scenario]\nt_final = 3000\n", ["scenario.t_final = 3000", "302 plants × 300001 samples", "GiB"]),
    ("[claims]\nsweep_plants = 1000\nsettle_hold = 600\n", ["claims.settle_hold = 600 s", "1000 plants × 120501",
                                                             "claims.sweep_plants"]),
    ("[scenario.profile]\nramp_time = 0.5\n", ["scenario.profile ramps at 0.7 rad/s",
                                                "design.envelope.steer_rate_ref_max = 0.3"]),
    ("[plant]\nparameters = \"no-such-params.toml\"\n", ["plant.parameters", "no-such-params.toml",
                                                          "no such parameter file"]),
])
def test_bad_value_is_refused_at_load(tmp_path: Path, text: str, fragments: list[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    for command in ("verify", "run"):
        code, out, err, seconds = cli(command, "--config", bad, "--out", tmp_path / "o")
        assert_refused(code, err, seconds, str(bad), *fragments)
        assert out == ""
    assert not (tmp_path / "o").exists()


def test_the_memory_budget_counts_each_batch_as_run(tmp_path: Path) -> None:
    """5102 plants × 1201 samples and 20 × 120501 (the long holds run on claims.sweep_plants only): ≈ 1.6 and
    0.6 GB at 256 bytes per member-sample, within the 4 GiB budget — accepted."""
    from stablefuzzy.app.config import load_config

    ok = tmp_path / "ok.toml"
    ok.write_text("[claims]\nplants = 5000\nsettle_hold = 600\n")
    assert load_config(ok).claims.plants == 5000


def test_an_integer_is_still_a_number(tmp_path: Path) -> None:
    """Strictness refuses booleans and strings, not TOML's ``speed = 1`` for 1.0."""
    from stablefuzzy.app.config import load_config

    good = tmp_path / "good.toml"
    good.write_text("[scenario]\nspeed = 1\n[effects]\nsteer_disturbance = 0\n")
    assert load_config(good).scenario.speed == 1.0


def test_binary_files_name_the_file(tmp_path: Path) -> None:
    binary = tmp_path / "image.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    code, _, err, seconds = cli("verify", "--config", binary)
    assert_refused(code, err, seconds, str(binary), "byte 0", "not UTF-8")
    params = tmp_path / "params.toml"
    params.write_bytes(b"\xff\xfe\x00binary")
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(f'[plant]\nparameters = "{params}"\n')
    code, _, err, seconds = cli("verify", "--config", cfg)
    assert_refused(code, err, seconds, str(cfg), "plant.parameters", str(params), "UTF-8")
    rows = tmp_path / "rows.bin"
    rows.write_bytes(b"1 2\n\xff\xfe\x00\x01\n")
    code, _, err, seconds = cli("fis", "eval", DATA / "tipper.fis", "--input", rows)
    assert_refused(code, err, seconds, "--input", str(rows), "not a text file")


def test_an_overflowing_row_names_line_and_value() -> None:
    with CliRunner().isolation(input="1 2\n1e400 3\n") as (_, err, _):
        code = main(["fis", "eval", str(DATA / "tipper.fis")])
        sys.stderr.flush()
        text = err.getvalue().decode()
    assert code == 2 and text.count("\n") == 1 and "<stdin>:2: '1e400' is not a finite number" in text, text
    assert "np.float64" not in text


# ------------------------------------------------------------------------------------------ --out
def test_unwritable_out_is_refused_before_the_work(tmp_path: Path) -> None:
    a_file = tmp_path / "plain.txt"
    a_file.write_text("not a directory")
    code, _, err, seconds = cli("verify", "--out", a_file / "certs")
    assert_refused(code, err, seconds, "--out", str(a_file / "certs"), "cannot write there")
    code, _, err, seconds = cli("verify", "--out", a_file)
    assert_refused(code, err, seconds, "--out", str(a_file), "is a file")
    code, _, err, seconds = cli("synth", "--out", tmp_path / "missing" / "t.toml")
    assert_refused(code, err, seconds, "--out", "no such directory")
    code, _, err, seconds = cli("synth", "--out", tmp_path)
    assert_refused(code, err, seconds, "--out", "is a directory")
    assert ".tmp" not in err  # never the name of a temporary file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain.txt"]  # no probe left, nothing created


# ------------------------------------------------------------------------------------------ unprovable points
THREE_TERMS = """\
[scenario]
t_final = 3.2
[scenario.profile]
start = 0.2
ramp_time = 0.5
amplitude = 0.1
hold = 1.0
return_time = 0.5
final_hold = 1.0
[design]
n_terms = 3
"""


def test_unprovable_designs_are_flagged_rows_and_the_sweep_finishes(tmp_path: Path) -> None:
    """3 terms: the law's ratio to the SMC vanishes at s̄ → 0, so no output scale proves a margin > 0 (the
    synthesis raises SynthesisError, tests/app/test_studies.py) — at every spacing. The study records each
    point and exits 0."""
    cfg = tmp_path / "three.toml"
    cfg.write_text(THREE_TERMS)
    out = tmp_path / "d"
    code, stdout, err, _ = cli("study", "mf-density", "--spacings", "1.0,2.0", "--without-fpd", "--config", cfg,
                               "--out", out)
    assert code == 0, err
    rows = json.loads((out / "study.json").read_text())["rows"]
    assert [(r["value"], r["controller"]) for r in rows] == [(1.0, "fsmc"), (2.0, "fsmc")]
    for r in rows:
        assert r["certificate_verdict"] == "unproven" and "could not prove the margin 0.05" in r["unproven"]
        assert r["rms_error_deg"] is None and r["sampled_verdict"] is None  # no metrics of a design not made
    assert "unproven" in stdout  # flagged in the printed table, and said once on stderr
    assert err.count("\n") == 1 and "2 of 2 designs could not be proven" in err
    assert (out / "study.png").stat().st_size > 0


def test_study_table_keeps_its_units(tmp_path: Path) -> None:
    """rich markup once ate "[deg]" and "[V/s]" from every study table header."""
    cfg = tmp_path / "three.toml"
    cfg.write_text(THREE_TERMS)
    code, stdout, err, _ = cli("study", "mf-density", "--spacings", "1.0", "--without-fpd", "--config", cfg,
                               "--out", tmp_path / "d")
    assert code == 0, err
    assert "RMS [deg]" in stdout and "TV [V/s]" in stdout


# ------------------------------------------------------------------------------------------ tightest
@pytest.mark.slow
def test_tightest_of_the_smc_alone_keeps_the_spacing(tmp_path: Path) -> None:
    """The SMC has no membership functions: ``--laws smc`` bisects Φ only and leaves design.spacing as given."""
    import tomllib

    out = tmp_path / "t.toml"
    code, stdout, err, _ = cli("synth", "--tightest", "--laws", "smc", "--rtol", "0.5", "--out", out)
    assert code == 0, err
    design = tomllib.loads(out.read_text())["design"]
    assert design["spacing"] == 1.0  # the default, unchanged
    assert "not at spacing" not in stdout
    # The fuzzy laws synthesised at the narrower Φ are not what was tightened: at most a note says how they fare.
    assert err == "" or (err.count("\n") == 1 and err.startswith("stablefuzzy: note: ")), err
