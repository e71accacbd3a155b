"""The path-tracking study (issue 27, item 3): its numbers against direct runs, interruption and resume, the
command line's refusals, and the ranking against the table.

Tiny cases: the nominal plant and 2 plants from the box, the suite's SMC and PID (no synthesis: designed in
well under a second), the lane change at 2 m/s for 10 s (its straight lead-in, metrics from 5 s = 10 m on: the
first half of the 3-m change).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from test_studies import assert_one_line_error, cli  # the study commands' helpers (tests/app on sys.path)

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments import path_tracking
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.suite import design_controllers
from stablefuzzy.tracking import LaneChange, PlantSteer, Stanley, SteerLimits, track

SPEED, T_FINAL = 2.0, 10.0
TINY = {"controllers": ("smc", "pid"), "outer_loops": ("stanley",), "paths": ("lane-change",), "speeds": (SPEED,),
        "plants": 2, "seed": 4, "t_final": T_FINAL}
#: Stanley with γ = γ_d leaves only the sampling residual, of order Ts (docs/tracking.md, closed form 1: 1.36 mm
#: max on the figure-eight at 2 m/s and Ts = 20 ms, halving with Ts); the lane change is gentler: measured
#: 0.14 mm RMS at Ts = 10 ms. A steer loop that holds with a bias b leaves (k_s + v) tan b / k ≈ 1 cm (b ≈ 0.5°).
IDEAL_BOUND = 0.5e-3


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("path_a")
    return out, path_tracking.path_tracking_study(Config(), out_dir=out, **TINY)


def members(out: Path) -> dict[str, np.ndarray]:
    with np.load(out / "results" / "members.npz") as z:
        return {str(c): m for c, m in zip(z["cells"], z["metrics"], strict=True)}


def cell(doc: dict, controller: str) -> dict:
    [row] = [c for c in doc["cells"] if c["controller"] == controller]
    return row


def test_ideal_steer_leaves_stanley_almost_nothing_and_every_controller_more(uninterrupted) -> None:
    out, doc = uninterrupted
    rows = members(out)
    ideal = rows["ideal_stanley_lane-change_2.0"][:, 0]  # the nominal plant and both plants: the same wheelbase
    assert cell(doc, "ideal")["tracked_axle"] == "front"
    assert np.all(ideal < IDEAL_BOUND) and np.ptp(ideal) == 0.0
    for controller in TINY["controllers"]:
        real = rows[f"{controller}_stanley_lane-change_2.0"][:, 0]
        assert np.all(real > 2 * IDEAL_BOUND), (controller, real)
        assert cell(doc, controller)["lateral_rms_m"]["mean"] > cell(doc, "ideal")["lateral_rms_m"]["mean"]


def _direct(values: np.ndarray, controller, config: Config) -> np.ndarray:
    """One plant alone: its run, and the metrics computed here from their definitions (t ≥ 5 s, front axle)."""
    fx = config.effects.build()
    r = track(PlantBatch(values[None, :]), LaneChange(), Stanley(), speed=SPEED, t_final=T_FINAL,
              steer=PlantSteer(controller=controller, effects=fx, plant_dt=config.scenario.plant_dt,
                               seed=config.effects.seed),
              limits=SteerLimits.from_effects(fx), initial_progress=0.0, initial_steer=0.0)  # κ = 0 on the lead-in
    keep = r.t >= path_tracking.SETTLE - 1e-9
    t, e, h = r.t[keep], r.front.lateral[0, keep], r.front.heading[0, keep]
    span = t[-1] - t[0]
    trapezoid = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))  # noqa: E731
    u = r.voltage[0, keep, 1][:-1]  # the steer voltage held over each interval (none after the last sample)
    return np.array([math.sqrt(trapezoid(e * e) / span), np.max(np.abs(e)),
                     math.degrees(math.sqrt(trapezoid(h * h) / span)), np.sum(np.abs(np.diff(u))) / (t[-2] - t[0])])


def test_batch_equals_a_loop_of_single_plant_runs(uninterrupted) -> None:
    out, doc = uninterrupted
    config = Config()
    unc = config.uncertainty()
    values = np.vstack([unc.nominal.to_array()[None, :], unc.sample(TINY["plants"], seed=TINY["seed"]).values])
    smc = design_controllers(unc, config.design_spec(), effects=config.effects.build(), only=("smc",))
    alone = np.array([_direct(v, smc.controllers["smc"], config) for v in values])
    study = members(out)["smc_stanley_lane-change_2.0"]
    # A batch's nearest-point searches stop when every member's Newton step is < 1e-11 m: poses agree to 1e-9 m
    # and the voltages to 1e-7 V (tests/tracking/test_track_plant.py), so the errors' RMS and max to ~1e-9 m
    # and the TV (a sum of ~500 voltage steps over 5 s) to ~2e-5 V/s.
    np.testing.assert_allclose(study[:, :3], alone[:, :3], rtol=0, atol=1e-8)
    np.testing.assert_allclose(study[:, 3], alone[:, 3], rtol=0, atol=1e-4)
    row = cell(doc, "smc")
    assert row["nominal"]["lateral_rms_m"] == pytest.approx(alone[0, 0], abs=1e-8)
    assert row["lateral_rms_m"]["mean"] == pytest.approx(alone[1:, 0].mean(), abs=1e-8)
    assert row["lateral_rms_m"]["ci"] == [None, None]  # 2 plants: below claims.MIN_PLANTS, no interval


def test_interrupted_and_resumed_gives_the_same_bytes(uninterrupted, tmp_path: Path) -> None:
    out_a, _ = uninterrupted
    out = tmp_path / "path_b"

    def stop_after_one(done: int, total: int, label: str) -> None:
        if done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        path_tracking.path_tracking_study(Config(), out_dir=out, progress=stop_after_one, **TINY)
    kept = sorted(p.name for p in (out / "cells").iterdir())
    assert kept == ["ideal_stanley_lane-change_2.0.npz", "ideal_stanley_lane-change_2.0_trace.npz"]
    assert not (out / "results").exists()
    labels: list[str] = []
    path_tracking.path_tracking_study(Config(), out_dir=out, resume=True,
                                      progress=lambda d, t, lab: labels.append(lab), **TINY)
    name = Path("results") / "path_tracking.json"
    assert (out / name).read_bytes() == (out_a / name).read_bytes()
    assert "ideal_stanley_lane-change_2.0" not in labels and len(labels) == 1 + 2  # the design, two cells


def _bad_waypoints(tmp_path: Path) -> Path:
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n0,0\n1,oops\n", encoding="utf-8")
    return bad


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--controllers", "smc,foo"], "'--controllers'"),
        (["--outer", "stanley,stanley"], "'--outer'"),
        (["--paths", "moon"], "'--paths'"),
        (["--speeds", "1,-2"], "'--speeds'"),
        (["--plants", "0"], "'--plants'"),
        (["--seed", "-1"], "'--seed'"),
        (["--t-final", "10.005"], "'--t-final'"),  # not a multiple of Ts = 10 ms
        (["--t-final", "0"], "'--t-final'"),
        (["--waypoints", "BAD"], "'--waypoints'"),
        (["--scheduler", "nowhere"], "'--scheduler'"),
    ],
)
def test_bad_options_are_one_line_before_any_work(args: list[str], option: str, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    def no_design(*a: object, **k: object) -> None:
        raise AssertionError("designed before refusing an option")

    monkeypatch.setattr(path_tracking, "design_controllers", no_design)
    args = [str(_bad_waypoints(tmp_path)) if a == "BAD" else a for a in args]
    out = tmp_path / "out"
    assert_one_line_error(*cli("study", "path-tracking", *args, "--out", out), option)
    assert not out.exists()


@pytest.mark.slow  # a CLI study run (≈ 9 s)
def test_cli_ranking_follows_the_table(tmp_path: Path) -> None:
    out = tmp_path / "cli"
    code, stdout, _ = cli("study", "path-tracking", "--controllers", "smc,pid", "--outer", "pure-pursuit",
                          "--paths", "lane-change,turn", "--speeds", "2", "--plants", "2", "--seed", "4",
                          "--t-final", "8", "--out", out)
    assert code == 0 and "path_tracking.json" in stdout
    results = out / "results"
    doc = json.loads((results / "path_tracking.json").read_text(encoding="utf-8"))
    with (results / "path_tracking.csv").open(encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 3 * 2  # ideal, smc, pid × paths (Stanley: the other tests)
    for block in doc["ranking"]:
        # each plant's mean over the cells, averaged over plants = the mean over the cells of the cells' means
        means = {c: np.mean([float(r["lateral_rms_m_mean"]) for r in table
                             if r["controller"] == c and r["outer_loop"] == block["outer_loop"]])
                 for c in ("smc", "pid")}
        assert block["order"] == sorted(means, key=means.__getitem__)
        got = [r["lateral_rms_m"]["mean"] for r in block["controllers"]]
        np.testing.assert_allclose(got, [means[c] for c in block["order"]], rtol=1e-12)
        assert {r["tracked_axle"] for r in table if r["outer_loop"] == block["outer_loop"]} == {block["tracked_axle"]}
    assert {p.name for p in results.glob("*.png")} == {"ranking.png", "path_lane-change_2.0.png",
                                                        "path_turn_2.0.png"}
    page = (results / "path_tracking.html").read_text(encoding="utf-8")
    assert "Ranking" in page and page.count("data:image/png;base64,") == 3


@pytest.mark.slow  # all eight controllers (their syntheses), 6 plants, the figure-eight at 1 m/s for 30 s: ≈ 45 s
def test_every_controller_ranked_with_intervals_on_the_figure_eight(tmp_path: Path) -> None:
    doc = path_tracking.path_tracking_study(Config(), outer_loops=("stanley",), paths=("figure-eight",),
                                            speeds=(1.0,), plants=6, seed=1, t_final=30.0, out_dir=tmp_path)
    [block] = doc["ranking"]
    assert sorted(block["order"]) == sorted(doc["controllers"]) and len(block["order"]) == 8
    ideal = block["reference"]["lateral_rms_m"]["mean"]
    assert ideal < IDEAL_BOUND
    for r in block["controllers"]:
        lo, hi = r["lateral_rms_m"]["ci"]
        assert ideal < lo <= r["lateral_rms_m"]["mean"] <= hi, r


@pytest.mark.slow  # end to end (make test measured 6:08 on a slow day, over its 5-min goal)
def test_the_line_draws_the_proven_tube_and_the_runs_end_inside_it(tmp_path: Path) -> None:
    """The straight line, started 0.5 m off it: the certified fuzzy SMC gets Lemma T's tube at 1 m/s (the PID, which
    has no certificate, none; the SMC's command-rate bound, 0.305 rad/s since issue 25's K₂, leaves it none either),
    every plant's error after the settling window lies inside it, and the report shows it (docs/tracking.md)."""
    from stablefuzzy.app.report.path_figures import write_path_tracking_report

    doc = path_tracking.path_tracking_study(Config(), out_dir=tmp_path, controllers=("fsmc", "pid"),
                                           outer_loops=("stanley",), paths=("line",), speeds=(1.0,), plants=2,
                                           seed=4, t_final=12.0, render=write_path_tracking_report)
    [tube] = doc["tubes"]
    assert tube["path"] == "line"
    assert tube["controller"] == "fsmc" and tube["width_m"] is not None and tube["reason"] == ""
    # the tube is the steady-bias formula at the deviation δ̄ ≥ ε: at least (k_s + v) tan ε / k
    assert tube["width_m"] >= (1.0 + 1.0) * math.tan(tube["epsilon_rad"]) / 2.5
    row = cell(doc, "fsmc")
    assert row["lateral_max_m"]["plants"] == 2 and row["nominal"]["lateral_max_m"] <= tube["width_m"]
    assert members(tmp_path)["fsmc_stanley_line_1.0"][:, 1].max() <= tube["width_m"]
    html = (tmp_path / "results" / "path_tracking.html").read_text(encoding="utf-8")
    assert "Proven tubes" in html and (tmp_path / "results" / "path_line_1.0.png").exists()
