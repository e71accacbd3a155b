"""``stablefuzzy run``'s output is consistent as a set: built in a sibling, swapped into place whole.

A kill during the writing phase leaves the previous results intact and no mixed folder; an exception leaves no
trace; an unwritable --out fails before any work; every file is readable (0644) like the rest. The runs use the
session's tiny configuration (tests/conftest.py: TINY), whose syntheses and certificates the session cache holds.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stablefuzzy.app import cli as cli_module
from stablefuzzy.app.report import paper_report

KILLER = """\
import os, signal, sys
from stablefuzzy.app import cli
from stablefuzzy.app.report import paper_report
calls = []
original = paper_report._write_bytes
def write_then_die(path, data):
    original(path, data)
    calls.append(path)
    if len(calls) == 3:  # some figures of the new set are written: the writing phase is under way
        os.kill(os.getpid(), signal.SIGKILL)
paper_report._write_bytes = write_then_die
sys.exit(cli.main(["run", "--config", sys.argv[1], "--out", sys.argv[2]]))
"""


def cli(*args: object) -> tuple[int, str, str]:
    with CliRunner().isolation() as (out, err, _):
        code = cli_module.main([str(a) for a in args])
        sys.stdout.flush()
        sys.stderr.flush()
        return code, out.getvalue().decode(), err.getvalue().decode()


@pytest.fixture(scope="module")
def config_file(tiny_config_file: Path) -> Path:
    return tiny_config_file


def snapshot(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def siblings(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name and p.name.startswith(out.name))


@pytest.mark.slow  # three runs, one of them a fresh process killed mid-write
def test_kill_while_writing_leaves_the_previous_set(config_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "results"
    code, _, err = cli("run", "--config", config_file, "--out", out)
    assert code == 0, err
    (out / "stale-marker.txt").write_text("from an older set")
    before = snapshot(out)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    killed = subprocess.run([sys.executable, "-c", KILLER, str(config_file), str(out)], env=env, capture_output=True,
                            text=True, timeout=600, cwd=Path(__file__).resolve().parents[2])
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    assert snapshot(out) == before  # the previous set, byte for byte: nothing of the new one mixed in
    left = siblings(out)
    assert len(left) == 1 and left[0].startswith("results.tmp-")  # the killed run's staging, beside OUT
    assert (out.parent / left[0] / "metrics.json").exists()  # … which was in its writing phase
    code, _, err = cli("run", "--config", config_file, "--out", out)
    assert code == 0, err
    assert siblings(out) == []  # the stale staging of the dead process is removed
    assert not (out / "stale-marker.txt").exists()  # the new set replaced the old one whole
    assert json.loads((out / "metrics.json").read_text())["claims"]


@pytest.mark.slow  # the session's tiny run (≈ 70 s of CPU): make test-all
def test_an_exception_while_writing_leaves_no_trace(config_file: Path, tmp_path: Path, monkeypatch, tiny_run) -> None:
    """The writing phase of ``run`` on the session's tiny result (its computation is tested elsewhere)."""
    monkeypatch.setattr(cli_module, "run_paper", lambda config, **options: tiny_run)
    out = tmp_path / "results"
    out.mkdir()
    (out / "old.txt").write_text("previous")

    def fail(path: Path, data: bytes) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(paper_report, "_write_bytes", fail)
    code, _, err = cli("run", "--config", config_file, "--out", out)
    assert code == 2 and err.count("\n") == 1 and "No space left on device" in err
    assert snapshot(out) == {"old.txt": b"previous"} and siblings(out) == []


def test_unwritable_out_fails_before_any_work(tmp_path: Path, monkeypatch) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")

    def must_not_run(*args, **kwargs):
        raise AssertionError("the experiment ran before --out was checked")

    monkeypatch.setattr(cli_module, "run_paper", must_not_run)
    code, _out, err = cli("run", "--out", blocker / "results")
    assert code == 2 and err.count("\n") == 1 and "--out" in err and "cannot write there" in err
    assert "Traceback" not in err
    code, _out, err = cli("run", "--out", blocker)  # an existing file, not a directory
    assert code == 2 and err.count("\n") == 1 and "is a file" in err  # click checks this one itself


@pytest.mark.slow  # the session's tiny run (≈ 70 s of CPU): make test-all
def test_every_output_is_readable_like_the_rest(config_file: Path, tmp_path: Path, monkeypatch, tiny_run) -> None:
    monkeypatch.setattr(cli_module, "run_paper", lambda config, **options: tiny_run)  # what run writes, not computes
    out = tmp_path / "results"
    code, _, err = cli("run", "--config", config_file, "--out", out)
    assert code == 0, err
    modes = {str(p.relative_to(out)): p.stat().st_mode & 0o777 for p in out.rglob("*")}
    assert modes.pop("trajectories") == 0o755 and (out.stat().st_mode & 0o777) == 0o755
    assert set(modes.values()) == {0o644}, modes
    assert any(name.endswith(".csv") for name in modes)


@pytest.mark.slow  # the session's tiny run (≈ 70 s of CPU): make test-all
def test_a_run_judges_its_similarity_claims_on_its_grid_and_reports_it(tiny_run, tmp_path) -> None:
    """The tiny run's grid (tests/conftest.py: the design and margin 0.1): each similarity claim carries both
    rows, the first the run's own design on the grid's plants (the first of the box: its statistic is the mean
    ratio of the box's first plants, recomputed here), and the report shows the grid's table."""
    similar = [c for c in tiny_run.claims if " ≈ " in c["claim"]]
    assert len(similar) == 3
    n = tiny_run.config.claims.grid_plants()
    box = tiny_run.populations["box"].metrics
    for c, (a, b) in zip(similar, (("fsmc", "smc"), ("fpd", "fsmc"), ("fpd", "smc")), strict=True):
        rows = c["design_grid"]
        assert [r["design"] for r in rows] == ["design", "margin 0.1"] and rows[0]["default"]
        ratio = box[a]["rms_error_deg"][:n] / box[b]["rms_error_deg"][:n]
        assert rows[0]["statistic"] == pytest.approx(float(np.mean(ratio)), rel=1e-12)
        assert rows[1]["verdict"] is not None and rows[1]["n_plants"] == n
    others = [c for c in tiny_run.claims if " ≈ " not in c["claim"]]
    assert others and all("judged at the run's design only" in c["evidence"] for c in others)
    html = paper_report.write_outputs(tiny_run, tmp_path / "out").read_text(encoding="utf-8")
    assert "across the design grid" in html and "margin 0.1" in html


def test_the_figures_drawn_in_worker_processes_are_the_bytes_drawn_here(tiny_run, tmp_path, monkeypatch):
    """render_pngs hands the figures to the run's pool (a user's first run draws them there): the same PNG bytes
    as drawn in this process, kept in the result cache under the keys it reads them back from."""
    from stablefuzzy._pool import SharedPool
    from stablefuzzy.cache import ResultCache

    here = paper_report.render_pngs(tiny_run)
    cache = ResultCache(tmp_path / "cache")
    with SharedPool(2) as pool:
        there = paper_report.render_pngs(tiny_run, cache=cache, pool=pool)
    assert list(there) == list(here) and all(there[k] == here[k] for k in here)
    def drawn(_recipe):
        raise AssertionError("drawn again")

    monkeypatch.setattr(paper_report, "_draw", drawn)
    assert paper_report.render_pngs(tiny_run, cache=cache) == here  # read back: nothing is drawn
