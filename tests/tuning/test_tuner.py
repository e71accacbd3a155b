"""Certified tuning (issue 26): the design returned is fully certified, the search is seeded and resumable, and a
budget that certifies nothing ends with a clear refusal."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.errors import ParameterError
from stablefuzzy.suite import DesignSpec
from stablefuzzy.tuning import Evaluation, TuningError, tune

UNC = sf.ParameterUncertainty.load()


def _table(result) -> tuple:
    law = result.law
    return (law.output_scale, law.input_scale, tuple(t.mf.params for t in law.system.inputs[0].terms),
            tuple(t.mf.params for t in law.system.outputs[0].terms))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    store = tmp_path_factory.mktemp("tune") / "fsmc.jsonl"
    return tune("fsmc", uncertainty=UNC, budget=6, plants=2, seed=3, store=store), store


@pytest.mark.slow  # a tuning run (≈ 8 s) and its resume
def test_the_design_returned_is_fully_certified(small_run) -> None:
    res, _ = small_run
    assert res.certificate.holds and res.certificate.certified_lower_bound >= DesignSpec().margin
    assert res.sampled.holds and res.sampled.band > 0
    assert res.evaluations == 6 and 1 <= res.certificates <= 6
    assert res.cost <= res.default_cost + 1e-12  # the default's point is the first candidate
    assert [e.status for e in res.history].count("incumbent") >= 1
    first = res.history[0]
    assert first.status == "incumbent" and first.cost == res.default_cost  # the hand design itself, exactly


@pytest.mark.slow  # a tuning run (≈ 8 s) and its resume
def test_the_store_holds_every_candidate_and_resumes_to_the_same_design(small_run, tmp_path: Path) -> None:
    res, store = small_run
    header, *lines = store.read_text().splitlines()
    assert "tuning_store" in header
    assert len(lines) == 6 and all(Evaluation.from_json(line) is not None for line in lines)
    assert [Evaluation.from_json(line) for line in lines] == list(res.history)
    partial = tmp_path / "partial.jsonl"
    partial.write_text("\n".join([header, *lines[:3]]) + "\nnot json")  # interrupted mid-line after 3
    again = tune("fsmc", uncertainty=UNC, budget=6, plants=2, seed=3, store=partial)
    assert again.history == res.history and _table(again) == _table(res)
    assert [Evaluation.from_json(line) for line in partial.read_text().splitlines()[1:]].count(None) == 1
    with pytest.raises(ParameterError, match="written by another search"):  # another seed: refused, by name
        tune("fsmc", uncertainty=UNC, budget=6, plants=2, seed=4, store=partial)


@pytest.mark.slow
def test_the_same_seed_gives_the_same_design_and_another_seed_another_search(small_run) -> None:
    res, _ = small_run
    again = tune("fsmc", uncertainty=UNC, budget=6, plants=2, seed=3)
    assert again.history == res.history and _table(again) == _table(res)
    other = tune("fsmc", uncertainty=UNC, budget=6, plants=2, seed=4)
    assert [e.x for e in other.history][1:] != [e.x for e in res.history][1:]


def test_a_budget_that_certifies_nothing_is_refused() -> None:
    """At Ts = 50 ms every fuzzy SMC of the space, the default's point included, is small-signal unstable."""
    spec = DesignSpec(control_period=0.05)
    with pytest.raises(TuningError, match="none of the 2 candidates was fully certified"):
        tune("fsmc", uncertainty=UNC, spec=spec, budget=2, plants=1, seed=0, method="random")


def test_bad_options_are_refused_before_any_work() -> None:
    for kwargs, match in (({"budget": 0}, "budget"), ({"method": "cma"}, "method"),
                          ({"weights": {"rms_error_deg": -1.0}}, "weights"), ({"weights": {"speed": 1.0}}, "speed")):
        with pytest.raises(ParameterError, match=match):
            tune("fsmc", uncertainty=UNC, **kwargs)


@pytest.mark.slow
def test_random_search_draws_inside_the_box_with_the_default_first() -> None:
    res = tune("fsmc", uncertainty=UNC, budget=3, plants=1, seed=0, method="random")
    from stablefuzzy.tuning import DesignSpace

    box = np.asarray(DesignSpace(law="fsmc").bounds())
    xs = np.asarray([e.x for e in res.history])
    assert np.all(xs >= box[:, 0]) and np.all(xs <= box[:, 1])
    assert res.history[0].status == "incumbent"
    json.dumps([e.to_json() for e in res.history])


@pytest.mark.slow
def test_the_front_is_certified_and_mutually_non_dominated() -> None:
    """With front=True every member is a certified candidate of the history, and no member beats another in both
    weighted goals (checked pairwise here, not by the tuner's own filter)."""
    res = tune("fsmc", uncertainty=UNC, budget=8, plants=2, seed=5, front=True)
    assert res.front and all(e in res.history and e.status in ("incumbent", "front") for e in res.front)
    keys = ("rms_error_deg", "voltage_tv_per_s")
    for a in res.front:
        for b in res.front:
            assert not (all(b.goals[k] <= a.goals[k] for k in keys) and any(b.goals[k] < a.goals[k] for k in keys))
    best = min(res.front, key=lambda e: e.cost)
    assert best.cost == pytest.approx(res.cost, rel=1e-12)
