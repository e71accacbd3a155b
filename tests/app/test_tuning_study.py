"""The tuning study (issue 26, item 4): the front and the verdict rule on closed-form cases, the refusals before
any work, a random search that certifies nothing recorded as a result, and the whole study on a tiny budget
(its outputs, its certificate accounting, its evaluation population, and a resumed rerun's bytes)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from test_studies import assert_one_line_error, cli  # the study commands' helpers (tests/app on sys.path)

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments import tuning_study
from stablefuzzy.errors import ParameterError
from stablefuzzy.suite import design_controllers
from stablefuzzy.tuning import TuningError, member_goals, population

VERDICTS = {"dominates", "does not dominate", "inconclusive", "same design"}


# ------------------------------------------------------------------------------------------ closed-form cases
def test_front_of_a_known_set() -> None:
    points = np.array([[1.0, 5.0], [2.0, 3.0], [3.0, 4.0], [2.0, 3.0], [4.0, 1.0], [0.5, 6.0], [4.0, 2.0]])
    # (3, 4) is dominated by (2, 3), the second (2, 3) repeats the first, (4, 2) is dominated by (4, 1)
    assert tuning_study.pareto_front(points) == [5, 0, 1, 4]


def test_front_against_brute_force_on_a_random_cloud() -> None:
    rng = np.random.default_rng(7)
    points = np.round(rng.uniform(0.0, 1.0, size=(300, 2)), 2)  # rounded: ties in either coordinate occur
    front = tuning_study.pareto_front(points)

    def dominated(p: np.ndarray) -> bool:
        return bool(np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1)))

    want = {i for i, p in enumerate(points) if not dominated(p)}
    distinct = {tuple(points[i]) for i in want}
    assert {tuple(points[i]) for i in front} == distinct and len(front) == len(distinct)
    assert np.all(np.diff(points[front, 0]) > 0) and np.all(np.diff(points[front, 1]) < 0)


def _diffs(rms: tuple[float | None, float | None], tv: tuple[float | None, float | None]) -> dict:
    return {"rms_error_deg": {"mean": 0.0, "ci": list(rms)}, "voltage_tv_per_s": {"mean": 0.0, "ci": list(tv)}}


@pytest.mark.parametrize(
    ("rms", "tv", "want"),
    [
        ((-0.2, -0.1), (-3.0, -0.01), "dominates"),
        ((-0.2, -0.1), (-3.0, 0.01), "inconclusive"),  # TV's interval straddles 0
        ((-0.2, -0.1), (0.01, 0.5), "does not dominate"),  # better RMS, surely worse TV
        ((0.1, 0.2), (-1.0, -0.5), "does not dominate"),
        ((-0.2, 0.0), (-1.0, -0.5), "inconclusive"),  # an upper end of 0 is not < 0
        ((None, None), (None, None), "inconclusive"),  # too few plants for intervals
    ],
)
def test_verdict_rule(rms: tuple, tv: tuple, want: str) -> None:
    assert tuning_study.verdict(_diffs(rms, tv)) == want


def test_a_search_that_returns_the_default_law_gets_no_verdict_from_rounding() -> None:
    """Both searches start at the default's point, rebuilt to a few ulps: differences of 1e-16 on every plant
    have intervals below 0, yet say nothing; a law that really moved (by 1e-6) is judged."""
    rng = np.random.default_rng(3)
    rms, tv = rng.uniform(0.3, 0.6, 20), rng.uniform(1.0, 1.3, 20)
    members = {"default": {"rms_error_deg": rms, "voltage_tv_per_s": tv},
               "de": {"rms_error_deg": rms - 1e-16 * (1 + rng.uniform(size=20)), "voltage_tv_per_s": tv - 4e-16}}
    law = {"output_centres": [0.2, 0.6, 1.0], "input_scale": 3.0, "output_scale": 155.89118350755595}
    rebuilt = {**law, "output_scale": 155.89118350755592}
    same = tuning_study._compare("de", "default", members, {"de": rebuilt, "default": law}, seed=0)
    assert same["rms_error_deg"]["ci"][1] < 0 and same["voltage_tv_per_s"]["ci"][1] < 0
    assert same["verdict"] == "same design"
    moved = {**law, "output_scale": law["output_scale"] * (1 + 1e-6)}
    judged = tuning_study._compare("de", "default", members, {"de": moved, "default": law}, seed=0)
    assert judged["verdict"] == "dominates"


# ------------------------------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--laws", "fsmc,foo"], "'--laws'"),
        (["--laws", "smc"], "'--laws'"),  # a controller, but not a tunable law
        (["--laws", "fpd,fpd"], "'--laws'"),
        (["--budget", "0"], "'--budget'"),
        (["--plants", "0"], "'--plants'"),
        (["--eval-plants", "0"], "'--eval-plants'"),
        (["--seed", "-1"], "'--seed'"),
        (["--objective", "speed=1"], "--objective"),
        (["--objective", "rms=0,tv=0"], "--objective"),
        (["--objective", "rms=-1"], "--objective"),
    ],
)
def test_bad_options_are_one_line_before_any_work(args: list[str], option: str, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    def no_work(*a: object, **k: object) -> None:
        raise AssertionError("worked before refusing an option")

    for name in ("tune", "design_controllers", "member_goals"):
        monkeypatch.setattr(tuning_study, name, no_work)
    out = tmp_path / "out"
    assert_one_line_error(*cli("study", "tuning", *args, "--out", out), option)
    assert not out.exists()


@pytest.mark.parametrize(
    ("options", "name"),
    [({"laws": ()}, "laws"), ({"laws": ("fsmc", "pid")}, "laws"), ({"budget": 0}, "budget"),
     ({"eval_plants": 2.5}, "eval_plants"), ({"seed": -1}, "seed"), ({"weights": {"speed": 1.0}}, "objective"),
     ({"weights": {"rms_error_deg": float("nan")}}, "objective")],
)
def test_the_library_names_a_bad_option_before_any_work(options: dict, name: str, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tuning_study, "tune", lambda *a, **k: pytest.fail("tuned before refusing"))
    with pytest.raises(ParameterError, match=name):
        tuning_study.tuning_study(Config(), **{"laws": ("fsmc",), **options}, out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------ the study
@pytest.mark.slow  # a real DE run (2 candidates), the default's certificates and 3 evaluations: ≈ 15 s
def test_a_random_search_that_certifies_nothing_is_recorded_not_fatal(tmp_path: Path,
                                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    real = tuning_study.tune

    def random_fails(law: str, **kwargs: object):
        if kwargs["method"] == "random":
            raise TuningError("tune fsmc: none of the 20 candidates was fully certified")
        return real(law, **kwargs)

    monkeypatch.setattr(tuning_study, "tune", random_fails)
    doc = tuning_study.tuning_study(Config(), laws=("fsmc",), budget=2, plants=1, eval_plants=2, out_dir=tmp_path)
    [block] = doc["laws"]
    designs = {d["design"]: d for d in block["designs"]}
    de = designs["de"]
    assert designs["random"]["status"] == f"random search: no certified design within {de['certificates']} certificates"
    assert designs["random"]["proven_margin"] is None and designs["random"]["evaluation"] is None
    verdicts = {(c["design"], c["against"]): c["verdict"] for c in block["comparisons"]}
    assert verdicts[("random", "default")] == verdicts[("de", "random")] == "not compared"
    assert verdicts[("de", "default")] in VERDICTS
    assert all(c["method"] == "de" for c in block["candidates"])
    assert "random search: no certified design" in (tmp_path / "results" / "tuning.csv").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, tuple[int, str, str]]:
    out = tmp_path_factory.mktemp("tuning") / "study"
    got = cli("study", "tuning", "--laws", "fsmc", "--budget", "4", "--plants", "2", "--eval-plants", "4",
              "--seed", "0", "--out", out)
    doc = json.loads((out / "results" / "tuning.json").read_text(encoding="utf-8"))
    return out, doc, got


@pytest.mark.slow  # DE (4 candidates) and random search (up to 40) on 2 plants, 3 evaluations: ≈ 45 s
def test_the_study_writes_its_results_and_spends_no_more_certificates_on_random_search(tiny_study) -> None:
    out, doc, (code, stdout, _) = tiny_study
    assert code == 0 and "tuning.json" in stdout
    results = out / "results"
    assert {p.name for p in results.iterdir()} == {"tuning.json", "tuning.csv", "tuning.html",
                                                  "tuning_front_fsmc.png"}
    [block] = doc["laws"]
    designs = {d["design"]: d for d in block["designs"]}
    de, rnd = designs["de"], designs["random"]
    assert de["candidates"] == 4 and 1 <= de["certificates"] <= 4
    assert rnd["status"] == "certified" or rnd["status"].startswith("random search: no certified design")
    if rnd["status"] == "certified":
        assert 1 <= rnd["certificates"] <= de["certificates"] and rnd["candidates"] <= 10 * 4
    for d in designs.values():  # every design returned is proven (eq. (12) to the margin, Theorem S)
        if d["status"] in ("designed", "certified"):
            assert d["eq_holds"] and d["sampled_holds"] and d["proven_margin"] >= doc["margin"]
    assert {c["verdict"] for c in block["comparisons"]} <= VERDICTS | {"not compared"}
    # the stores hold what the searches evaluated: each run's candidates are a subset of its store's points
    for method in ("de", "random"):
        lines = (out / "stores" / f"fsmc_{method}.jsonl").read_text(encoding="utf-8").splitlines()
        assert len(lines) >= max([c["index"] + 1 for c in block["candidates"] if c["method"] == method], default=0)
    with (results / "tuning.csv").open(encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert [r["design"] for r in table] == ["default", "de", "random"]
    page = (results / "tuning.html").read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") == 1 and "What is proven" in page and "not certified" in page


@pytest.mark.slow
def test_the_front_is_the_non_dominated_simulated_candidates(tiny_study) -> None:
    _, doc, _ = tiny_study
    [block] = doc["laws"]
    cands = block["candidates"]
    assert cands and not any(c["status"].startswith("rejected") for c in cands)
    xy = np.array([[c["rms_error_deg"], c["voltage_tv_per_s"]] for c in cands])
    front = xy[block["front"]]
    for p in xy:  # every candidate is on the front or weakly dominated by a point of it
        assert np.any(np.all(front <= p, axis=1))
    for p in front:  # and no candidate strictly dominates a front point
        assert not np.any(np.all(xy <= p, axis=1) & np.any(xy < p, axis=1))


@pytest.mark.slow
def test_the_designs_are_evaluated_on_a_population_other_than_the_search_one(tiny_study) -> None:
    _, doc, _ = tiny_study
    config = Config()
    unc, spec = config.uncertainty(), config.design_spec()
    default = design_controllers(unc, spec, effects=config.effects.build(), only=("fsmc",)).controllers["fsmc"]
    kwargs = {"control_period": spec.control_period, "voltage_limit": unc.nominal.steer_motor.command_limit}
    on_eval = member_goals(default, population(unc, 4, seed=1), config.scenario.reference(), **kwargs)
    [block] = doc["laws"]
    [row] = [d for d in block["designs"] if d["design"] == "default"]
    for goal in ("rms_error_deg", "voltage_tv_per_s", "hold_error_deg"):
        # the same simulation of the same plants: equal to rounding of the mean
        assert row["evaluation"][goal]["mean"] == pytest.approx(float(np.mean(on_eval[goal])), rel=1e-12)
        assert row["evaluation"][goal]["ci"] == [None, None]  # 4 plants: below claims.MIN_PLANTS
    search = member_goals(default, population(unc, 2, seed=0), config.scenario.reference(), **kwargs)
    assert row["search_goals"]["rms_error_deg"] == pytest.approx(float(np.mean(search["rms_error_deg"])), rel=1e-9)
    assert row["search_goals"]["rms_error_deg"] != pytest.approx(row["evaluation"]["rms_error_deg"]["mean"])


@pytest.mark.slow  # the rerun replays the stores: the final designs and the default are certified again, ≈ 15 s
def test_a_resumed_rerun_replays_the_stores_and_writes_the_same_bytes(tiny_study) -> None:
    out, _, _ = tiny_study
    name = out / "results" / "tuning.json"
    before = name.read_bytes()
    stores = {p.name: p.read_bytes() for p in (out / "stores").iterdir()}
    code, _, err = cli("study", "tuning", "--laws", "fsmc", "--budget", "4", "--plants", "2", "--eval-plants", "4",
                       "--seed", "0", "--out", out, "--resume")
    assert code == 0, err
    assert name.read_bytes() == before
    assert {p.name: p.read_bytes() for p in (out / "stores").iterdir()} == stores  # nothing evaluated anew
    code, stdout, err = cli("study", "tuning", "--laws", "fsmc", "--budget", "4", "--plants", "3", "--eval-plants",
                            "4", "--seed", "0", "--out", out, "--resume")
    assert code == 2 and stdout == "" and "cannot resume" in err and "plants" in err
