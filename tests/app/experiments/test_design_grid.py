"""The design grid of the similarity claims (issue 22): its designs and the verdict over it (the tiny run's grid:
``tests/app/test_run_output.py``, in the module that holds the session's tiny run)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.claims import DOES_NOT_HOLD, HOLDS, INCONCLUSIVE
from stablefuzzy.app.experiments.design_grid import DEPENDS, GridPoint, grid_specs, grid_verdict
from stablefuzzy.app.experiments.paper_claims import _similar
from stablefuzzy.app.experiments.population import Population
from stablefuzzy.errors import ParameterError


@pytest.mark.parametrize(("verdicts", "expected"), [
    ((HOLDS, HOLDS, HOLDS), HOLDS),
    ((DOES_NOT_HOLD, DOES_NOT_HOLD), DOES_NOT_HOLD),
    ((HOLDS, DOES_NOT_HOLD), DEPENDS),
    ((DOES_NOT_HOLD, HOLDS, INCONCLUSIVE), DEPENDS),
    ((HOLDS, INCONCLUSIVE), INCONCLUSIVE),       # undecided somewhere: not known to flip, not known to hold
    ((DOES_NOT_HOLD, INCONCLUSIVE), INCONCLUSIVE),
    ((HOLDS, None, HOLDS), HOLDS),               # a design that could not be made does not count
    ((None, None), INCONCLUSIVE),
])
def test_the_grid_verdict_holds_only_where_every_design_holds(verdicts, expected) -> None:
    assert grid_verdict(verdicts) == expected


def test_the_grid_is_every_margin_and_first_target_pair_then_each_knob_alone() -> None:
    """Defaults: 3 × 3 pairs (one of them the run's design) + 2 Φ + 2 spacings = 13 distinct designs, the run's
    first; each point names exactly the knobs that differ from the run's design."""
    config = Config()
    base = config.design_spec()
    specs = grid_specs(config)
    g = config.claims.design_grid
    assert len(specs) == len(g.margins) * len(g.first_targets) + len(g.boundary_layers) + len(g.spacings) == 13
    assert specs[0] == ({}, base)
    assert len({s for _, s in specs}) == len(specs)
    for knobs, spec in specs[1:]:
        assert knobs and all(getattr(spec, k) == v != getattr(base, k) for k, v in knobs.items())
        others = {f.name for f in dataclasses.fields(spec)} - set(knobs)
        assert all(getattr(spec, k) == getattr(base, k) for k in others)


def _point(knobs, ratio_fsmc, *, default=False, n=40, seed=0, missing=()):
    rng = np.random.default_rng(seed)
    smc = rng.uniform(0.5, 1.0, n)
    rms = {"smc": smc, "fsmc": smc * ratio_fsmc * rng.uniform(0.99, 1.01, n), "fpd": smc * 0.8}
    for c in missing:
        del rms[c]
    return GridPoint(knobs, default, rms, "fsmc: could not prove the margin" if missing else None)


def _box(ratio, n=200):
    rng = np.random.default_rng(1)
    smc = rng.uniform(0.5, 1.0, n)
    metrics = {"smc": {"rms_error_deg": smc}, "fsmc": {"rms_error_deg": smc * ratio}, "fpd": {"rms_error_deg": smc}}
    return Population("box", np.zeros((n, 1)), metrics)


def test_a_claim_that_flips_on_the_grid_is_not_reported_as_holding() -> None:
    """Planted ratios: 0.9 at the run's design and one other (inside ±30 %), 0.5 at a third (outside): the
    claim depends on the design; the run's own verdict is kept; the grid rows carry each design's mean ratio
    (recomputed here) and the evidence names the extremes; a design without a fuzzy SMC is named, not judged."""
    config = Config()
    grid = [_point({}, 0.9, default=True), _point({"margin": 0.1}, 0.9, seed=1),
            _point({"spacing": 1.25}, 0.5, seed=2), _point({"margin": 0.02}, 1.0, missing=("fsmc",))]
    rec = _similar(config, _box(0.9), "fsmc", "smc", 1, "section 6", grid)
    assert rec["verdict_at_design"] == HOLDS
    assert rec["verdict"] == DEPENDS and rec["holds"] is None
    rows = rec["design_grid"]
    assert [r["verdict"] for r in rows] == [HOLDS, HOLDS, DOES_NOT_HOLD, None]
    for r, p in zip(rows[:3], grid[:3], strict=True):
        assert r["statistic"] == pytest.approx(float(np.mean(p.rms["fsmc"] / p.rms["smc"])), rel=1e-12)
        assert r["ci"][0] <= r["statistic"] <= r["ci"][1]
    assert "could not prove" in rows[3]["not_designed"]
    assert "spacing 1.25" in rec["evidence"] and "not designed" in rec["evidence"] and "margin 0.02" in rec["evidence"]


def test_a_claim_that_holds_at_every_design_holds_and_one_that_never_does_does_not() -> None:
    config = Config()
    every = [_point({}, 1.0, default=True), _point({"margin": 0.1}, 1.1, seed=3)]
    assert _similar(config, _box(1.0), "fsmc", "smc", 1, "s", every)["verdict"] == HOLDS
    never = [_point({}, 0.5, default=True), _point({"margin": 0.1}, 0.4, seed=3)]
    assert _similar(config, _box(0.5), "fsmc", "smc", 1, "s", never)["verdict"] == DOES_NOT_HOLD
    assert "design_grid" not in _similar(config, _box(1.0), "fsmc", "smc", 1, "s")  # no grid: as before


def test_the_first_target_is_where_the_fuzzy_smc_synthesis_starts() -> None:
    """A higher first target starts from a stiffer law: every synthesis proves its margin, and the output scale
    grows with the first target (the lift only ever raises G from a start below the margin)."""
    from stablefuzzy.controllers.laws import SwitchingLaw
    from stablefuzzy.synthesis import synthesize_fsmc

    smc = SwitchingLaw(k1=91.15, k2=0.0, boundary_layer=0.4)
    scales = []
    for ft in (0.1, 1.0):
        res = synthesize_fsmc(smc, domain=0.9, margin=0.05, first_target=ft)
        assert res.certificate.holds and res.certificate.certified_lower_bound >= 0.05
        scales.append(res.law.output_scale)
    assert scales[1] > scales[0]
    with pytest.raises(ParameterError, match="first_target"):
        synthesize_fsmc(smc, domain=0.9, first_target=0.0)
    assert math.isfinite(scales[0])


# A short scenario with the seeded random effects on (each block must draw the noise and road of a run alone).
_NOISY = {"scenario": {"t_final": 1.6, "profile": {"start": 0.1, "ramp_time": 0.3, "amplitude": 0.05, "hold": 0.5,
                                                   "return_time": 0.3, "final_hold": 0.4}},
          "effects": {"noise": True, "road_grade": True, "quantisation": True, "seed": 7}}


@pytest.mark.parametrize(("name", "changes"), [
    ("smc", [{"boundary_layer": 0.3}, {"boundary_layer": 0.6}, {"boundary_layer": 0.15}]),
    ("fsmc", [{"margin": 0.02}, {"margin": 0.1, "first_target": 0.5}]),
])
def test_the_grid_designs_simulated_side_by_side_are_their_runs_alone(name, changes) -> None:
    """The grid simulates its SMC and fuzzy SMC designs in one batch per controller (_stacked_rms): every design's
    RMS errors are those of its own run (_design_and_rms), bit for bit, with noise, road grade and quantisation
    on."""
    from stablefuzzy.app.experiments.design_grid import _design_and_rms, _designed, _stacked_rms

    config = Config.model_validate(_NOISY)
    unc, fx = config.uncertainty(), config.effects.build()
    plants = unc.sample(4, seed=5)
    bad = plants.values.copy()
    bad[1] = plants.values[0]  # two equal plants: still each its own noise
    plants = type(plants)(bad)
    specs = [dataclasses.replace(config.design_spec(), **c) for c in changes]
    controllers = [_designed((name, unc, spec, fx, None)) for spec in specs]
    together = _stacked_rms((config, plants, tuple(controllers), tuple(s.boundary_layer for s in specs)))
    assert together.shape == (len(specs), plants.size)
    for k, spec in enumerate(specs):
        alone = _design_and_rms((name, unc, spec, fx, None, config, plants))
        assert np.array_equal(together[k], alone, equal_nan=True), spec
    assert not np.array_equal(together[0, 0], together[0, 1])  # the noise is on: equal plants, other draws
