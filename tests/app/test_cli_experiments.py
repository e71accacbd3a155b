"""CLI of the experiment: init-config, synth → verify (exit 0 / 1), run with a synthesised configuration, bad input."""

from __future__ import annotations

import itertools
import json
import re
import sys
import tomllib
from pathlib import Path

import pytest
import tomli_w
from click.testing import CliRunner

from stablefuzzy.app.cli import main
from stablefuzzy.app.config import Config


def cli(*args: object) -> tuple[int, str, str]:
    with CliRunner().isolation() as (out, err, _):
        code = main([str(a) for a in args])
        sys.stdout.flush()
        sys.stderr.flush()
        return code, out.getvalue().decode(), err.getvalue().decode()


@pytest.fixture(scope="module")
def synthesised(tmp_path_factory) -> Path:
    """``synth`` of the default design (its syntheses and certificates land in the session cache)."""
    path = tmp_path_factory.mktemp("synth") / "cfg.toml"
    code, out, err = cli("synth", "--out", path)
    assert code == 0, err
    assert "fsmc: eq12 holds" in out and "fpd: eq14 holds" in out and "fpid: eq14 holds" in out
    return path


@pytest.fixture(scope="module")
def synthesised_tiny(tmp_path_factory, tiny_config_file: Path) -> Path:
    """``synth`` of the tiny configuration (tests/conftest.py: TINY): what ``run --config`` is tested on."""
    path = tmp_path_factory.mktemp("synth") / "tiny-synth.toml"
    code, _out, err = cli("synth", "--config", tiny_config_file, "--out", path)
    assert code == 0, err
    return path


def test_init_config_prints_the_defaults():
    code, out, err = cli("init-config")
    assert code == 0 and err == ""
    assert Config.model_validate(tomllib.loads(out)) == Config()


def test_synth_writes_a_loadable_config(synthesised):
    doc = tomllib.loads(synthesised.read_text())
    for name in ("fsmc", "fpd", "fpid"):  # all three fuzzy laws: run --config pins each of them
        centres = doc["controllers"][name]["output_centres"]
        assert centres[-1] == 1.0 and all(b > a for a, b in itertools.pairwise(centres))
        assert doc["controllers"][name]["output_scale"] > 0
    fixed = Config.model_validate(doc).fixed_laws()
    assert fixed["fpid"].system.inputs[1].name == "edot_plus_integral"  # what the P(I+D) is fed
    # Each law carries the margin it was designed for, and is certified to it when given back (issue 21).
    assert all(doc["controllers"][n]["design_margin"] == Config().design.margin for n in ("fsmc", "fpd", "fpid"))
    assert all(fixed[n].design_margin == Config().design.margin for n in ("fsmc", "fpd", "fpid"))


@pytest.mark.slow  # end to end (make test measured 6:08 on a slow day, over its 5-min goal)
def test_verify_holds_then_planted_violation(synthesised, tmp_path):
    out_dir = tmp_path / "v"
    code, _out, err = cli("verify", "--config", synthesised, "--out", out_dir)
    assert code == 0, err
    certs = json.loads((out_dir / "certificates.json").read_text())
    assert set(certs) == {"smc", "fsmc", "fpd", "fpid"}
    assert all(c["holds"] for n, c in certs.items() if n != "smc")  # eq. 12 / 14 (none for the SMC itself)
    # The sampled-data certificate of each law, next to eq. 12 / 14 (issue 11): the SMC and the fuzzy SMC hold.
    assert certs["smc"]["sampled"]["holds"] and certs["fsmc"]["sampled"]["verdict"] == "holds"
    assert all(c["sampled"]["verdict"] != "small_signal_unstable" for c in certs.values())
    assert certs["fsmc"]["condition"] == "eq12" and certs["fpd"]["condition"] == "eq14"
    # The round trip proves the design margin, not r ≥ 0 (issue 21): the target and a proven bound above it.
    margin = Config().design.margin
    for name in ("fsmc", "fpd", "fpid"):
        assert certs[name]["domain"]["margin"] == margin, name
        assert certs[name]["certified_lower_bound"] >= margin, name
    doc = tomllib.loads(synthesised.read_text())
    doc["controllers"]["fsmc"]["output_scale"] *= 0.9  # planted: 10 % too weak everywhere
    weak = tmp_path / "weak.toml"
    weak.write_text(tomli_w.dumps(doc))
    code, _out, err = cli("verify", "--config", weak, "--out", tmp_path / "w")
    assert code == 1
    certs = json.loads((tmp_path / "w" / "certificates.json").read_text())
    assert certs["fsmc"]["holds"] is False and certs["fsmc"]["verdict"] == "violated"
    assert certs["fpd"]["holds"] is True


@pytest.mark.slow  # a whole synth -> run round trip (20 s): the slow tier
def test_run_with_the_synthesised_config(synthesised_tiny, tmp_path):
    out_dir = tmp_path / "results"
    code, out, err = cli("run", "--config", synthesised_tiny, "--out", out_dir)
    assert code == 0, err
    doc = json.loads((out_dir / "metrics.json").read_text())
    assert doc["certificates"]["fsmc"]["holds"] is True
    report = re.sub(r'src="data:[^"]*"', "", (out_dir / "report.html").read_text(encoding="utf-8"))  # text only
    assert "given in config" in report and "NaN" not in report  # fixed laws: no synthesis ratios to show
    printed = " ".join(out.split())  # the console wraps long lines
    for claim in doc["claims"]:  # each verdict of metrics.json is the one printed, with its claim
        assert f"{claim['verdict']} {claim['claim']}" in printed, claim["claim"]


@pytest.mark.parametrize(
    ("text", "fragment"),
    [("[scenario]\nspeed = -1\n", "scenario.speed = -1"), ("[oops]\nx = 1\n", "unknown key 'oops'")],
)
def test_bad_config_is_one_line_exit_2(tmp_path, text, fragment):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    for command in ("run", "verify"):
        code, _out, err = cli(command, "--config", bad, "--out", tmp_path / "o")
        assert code == 2 and err.count("\n") == 1 and fragment in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()  # nothing written


def test_a_margin_the_actuator_cannot_deliver_is_one_line_exit_2(tmp_path):
    """design.margin = 1e9 would synthesise ~1e11 N·m against a ~10² N·m actuator: refused before synthesis."""
    bad = tmp_path / "huge.toml"
    bad.write_text("[design]\nmargin = 1e9\n")
    for args in (("synth", "--out", tmp_path / "s.toml"), ("verify", "--out", tmp_path / "o")):
        code, _out, err = cli(args[0], "--config", bad, *args[1:])
        assert code == 2 and err.count("\n") == 1 and "design.margin = 1e+09" in err and "Traceback" not in err
    assert not (tmp_path / "s.toml").exists() and not (tmp_path / "o").exists()


@pytest.mark.slow  # a bisection of sampled-data certificates
def test_synth_tightest_writes_the_narrowest_holding_design(tmp_path):
    out = tmp_path / "tight.toml"
    code, text, _err = cli("synth", "--tightest", "--rtol", "0.5", "--out", out)
    assert code == 0
    design = tomllib.loads(out.read_text())["design"]
    # The printed design is the written one; a coarse bracket (rtol 0.5) around the default Φ = 0.4.
    assert f"design.boundary_layer = {design['boundary_layer']:.4g} rad/s" in text
    assert 0.4 / 1.5 <= design["boundary_layer"] <= 0.4 and design["spacing"] >= 1.0
    cfg = Config.model_validate(tomllib.loads(out.read_text()))
    assert cfg.design_spec().boundary_layer == design["boundary_layer"]
