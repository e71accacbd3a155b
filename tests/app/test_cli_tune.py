"""``stablefuzzy tune`` (issue 26): options checked before any work, a clear exit 1 when nothing certifies, and a
written design that ``verify`` proves, the same bytes for the same seed."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from test_cli import assert_one_line_error, cli  # the CLI helpers (tests/app on sys.path)


def test_bad_options_are_one_line_before_any_work(tmp_path: Path) -> None:
    out = tmp_path / "t.toml"
    assert_one_line_error(*cli("tune", "--law", "fpd", "--objective", "rms=1,speed=2", "--out", out), "--objective",
                          "speed")
    assert_one_line_error(*cli("tune", "--law", "pid", "--out", out), "--law", "pid")
    assert_one_line_error(*cli("tune", "--law", "fpd", "--budget", "0", "--out", out), "--budget")
    assert not out.exists()


def test_a_budget_that_certifies_nothing_exits_1_and_writes_nothing(tmp_path: Path) -> None:
    """At Ts = 50 ms the default's point and the one random candidate are small-signal unstable: refused."""
    config = tmp_path / "slow_ts.toml"
    config.write_text("[scenario]\ncontrol_period = 0.05\n")
    out = tmp_path / "t.toml"
    code, _out, err = cli("tune", "--law", "fsmc", "--config", config, "--budget", "2", "--plants", "1",
                          "--method", "random", "--out", out)
    assert code == 1 and "refused" in err and "none of the 2 candidates" in err, err
    assert not out.exists() and not (tmp_path / "t.toml.certificates.json").exists()


@pytest.mark.slow
def test_the_written_design_verifies_and_the_same_seed_writes_the_same_bytes(tmp_path: Path) -> None:
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    for out in (a, b):
        code, stdout, err = cli("tune", "--law", "fsmc", "--budget", "5", "--plants", "2", "--seed", "1", "--out", out)
        assert code == 0, err
        assert "wrote" in stdout
    assert a.read_bytes()[a.read_bytes().index(b"\n"):] == b.read_bytes()[b.read_bytes().index(b"\n"):]
    assert (tmp_path / "a.toml.certificates.json").read_bytes() == (tmp_path / "b.toml.certificates.json").read_bytes()
    section = tomllib.loads(a.read_text())["controllers"]["fsmc"]
    assert len(section["input_peaks"]) == len(section["output_centres"]) == 4
    code, stdout, err = cli("verify", "--config", a, "--no-cache")
    assert code == 0, (stdout, err)
