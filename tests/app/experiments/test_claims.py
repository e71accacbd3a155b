"""The statistics of the claims against closed forms: bootstrap coverage and width, verdicts, rank correlation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.stats import rankdata, spearmanr

from stablefuzzy.app.experiments.claims import (
    DOES_NOT_HOLD,
    HOLDS,
    INCONCLUSIVE,
    average_ranks,
    bootstrap,
    claim_record,
    mean_ratio,
    rank_correlation,
    trend,
    verdict,
)


@pytest.mark.parametrize(
    ("ci", "band", "expected"),
    [((0.8, 0.9), (0.7, 1.3), HOLDS), ((0.7, 1.3), (0.7, 1.3), HOLDS), ((0.5, 0.69), (0.7, 1.3), DOES_NOT_HOLD),
     ((1.31, 2.0), (0.7, 1.3), DOES_NOT_HOLD), ((0.69, 0.72), (0.7, 1.3), INCONCLUSIVE),
     ((1.2, 1.4), (0.7, 1.3), INCONCLUSIVE), ((1.5, 3.0), (1.0, math.inf), HOLDS),
     ((0.2, 0.9), (1.0, math.inf), DOES_NOT_HOLD), ((math.nan, math.nan), (0.0, 1.0), INCONCLUSIVE)],
)
def test_verdict_is_the_position_of_the_interval_in_the_band(ci, band, expected) -> None:
    assert verdict(ci, band) == expected


def test_bootstrap_interval_of_a_normal_mean_covers_at_the_nominal_rate_with_the_closed_form_width() -> None:
    """n = 50 draws of N(3, 2²), 300 seeded replications: the 95 % interval of the mean covers 3 in ≈ 95 % of them.

    The percentile bootstrap under-covers slightly at n = 50 (it uses σ̂√((n−1)/n) and normal quantiles, ≈ 94 %);
    with 300 replications the binomial standard error is 1.3 %, so [0.90, 0.98] fails only for a real defect.
    The width is close to the normal-theory 2·1.96·σ/√n = 1.109 (mean over replications within 10 %).
    """
    rng = np.random.default_rng(12)
    covered, widths = 0, []
    for k in range(300):
        x = rng.normal(3.0, 2.0, size=50)
        point, (lo, hi) = bootstrap([x], lambda a: np.mean(a, axis=-1), seed=k, n_boot=1000)
        assert point == pytest.approx(x.mean(), rel=1e-12)
        covered += lo <= 3.0 <= hi
        widths.append(hi - lo)
    assert 0.90 <= covered / 300 <= 0.98
    assert np.mean(widths) == pytest.approx(2 * 1.96 * 2.0 / math.sqrt(50), rel=0.10)


def test_bootstrap_is_deterministic_and_paired() -> None:
    rng = np.random.default_rng(3)
    a = rng.uniform(1.0, 2.0, 100)
    b = a * 0.5  # every pair has ratio exactly 0.5: a paired resampling keeps it, an unpaired one would not
    point, ci = mean_ratio(b, a, seed=7)
    assert point == pytest.approx(0.5, rel=1e-12) and ci == pytest.approx((0.5, 0.5), rel=1e-12)
    c = rng.uniform(1.0, 2.0, 100)
    assert mean_ratio(a, c, seed=7) == mean_ratio(a, c, seed=7)  # the same seed, the same interval
    assert mean_ratio(a, c, seed=7)[1] != mean_ratio(a, c, seed=8)[1]


def test_planted_differences_give_each_verdict() -> None:
    rng = np.random.default_rng(5)
    base = rng.uniform(0.5, 1.5, 200)
    band = (0.7, 1.3)
    for factor, expected in ((1.0, HOLDS), (0.5, DOES_NOT_HOLD), (0.7, INCONCLUSIVE)):
        noisy = base * factor * rng.lognormal(0.0, 0.1, 200)  # ratio ≈ factor · 1.005, spread 10 %
        stat, ci = mean_ratio(noisy, base, seed=1)
        rec = claim_record("c", statistic=stat, ci=ci, band=band, n_plants=200, evidence="e")
        assert rec["verdict"] == expected, (factor, ci)
        assert rec["holds"] == {HOLDS: True, DOES_NOT_HOLD: False, INCONCLUSIVE: None}[expected]
        assert set(rec) == {"claim", "verdict", "holds", "statistic", "ci", "band", "n_plants", "evidence"}


def test_too_few_plants_is_inconclusive() -> None:
    stat, ci = mean_ratio(np.array([1.0, 2.0]), np.array([1.0, 1.0]), seed=0)
    assert stat == 1.5 and all(math.isnan(c) for c in ci)
    assert verdict(ci, (0.0, 10.0)) == INCONCLUSIVE


def test_rank_correlation_equals_scipy_and_trend_of_a_monotone_sweep() -> None:
    rng = np.random.default_rng(9)
    x, y = rng.normal(size=12), rng.normal(size=12)
    assert rank_correlation(x, y) == pytest.approx(spearmanr(x, y).statistic, abs=1e-12)
    rows = rng.normal(size=(4, 12))
    np.testing.assert_allclose(rank_correlation(x, rows), [spearmanr(x, r).statistic for r in rows], atol=1e-12)
    values = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.8])
    metric = values[None, :] * rng.uniform(0.5, 2.0, size=(30, 1))  # every plant increasing in the value
    rho, ci = trend(values, metric, seed=2)
    assert rho == pytest.approx(1.0, abs=1e-12) and ci == pytest.approx((1.0, 1.0), abs=1e-12)
    rho, ci = trend(values, -metric, seed=2)
    assert rho == pytest.approx(-1.0, abs=1e-12)
    flat = rng.normal(size=(30, 6))  # no trend: the interval straddles 0
    rho, (lo, hi) = trend(values, flat, seed=2)
    assert lo < 0 < hi


@pytest.mark.parametrize(("verdicts", "expected"), [
    ((HOLDS, HOLDS), HOLDS), ((HOLDS, INCONCLUSIVE), INCONCLUSIVE), ((INCONCLUSIVE, DOES_NOT_HOLD), DOES_NOT_HOLD),
    ((DOES_NOT_HOLD, HOLDS), DOES_NOT_HOLD), ((INCONCLUSIVE, INCONCLUSIVE), INCONCLUSIVE)])
def test_a_claim_with_an_effect_size_needs_both(verdicts, expected) -> None:
    """ρ's interval and the effect's interval are placed in their bands; the claim is the conjunction."""
    where = {HOLDS: (0.9, 0.95), INCONCLUSIVE: (0.7, 0.9), DOES_NOT_HOLD: (0.1, 0.5)}
    rho_ci, eff_ci = where[verdicts[0]], tuple(1.25 * x / 0.8 for x in where[verdicts[1]])
    rec = claim_record("c", statistic=sum(rho_ci) / 2, ci=rho_ci, band=(0.8, 1.0), n_plants=20, evidence="",
                       effect={"statistic": sum(eff_ci) / 2, "ci": eff_ci, "band": (1.25, math.inf)})
    assert rec["effect"]["verdict"] == verdicts[1]
    assert rec["verdict"] == expected
    assert rec["holds"] == {HOLDS: True, DOES_NOT_HOLD: False}.get(expected)


def test_the_chatter_trend_is_judged_on_the_points_that_hold_and_names_the_others() -> None:
    """A sweep whose last point chatters (its TV jumps, as the spacing-2.0 fuzzy SMC's did): the chatter trend's ρ
    and end-to-end ratio come from the five holding points alone (recomputed here from the arrays), the error
    trend keeps all six, and both evidence lines name the excluded point with its verdict."""
    from stablefuzzy.app.config import Config
    from stablefuzzy.app.experiments.paper_claims import _trend
    from stablefuzzy.app.experiments.sweeps import Sweep

    rng = np.random.default_rng(5)
    values = (1.0, 1.2, 1.4, 1.6, 1.8, 2.0)
    base = np.linspace(1.0, 1.2, 6)
    tv = base[None, :] * rng.uniform(0.9, 1.1, (20, 1))
    tv[:, -1] *= 10.0  # the chattering point
    rms = (2.0 - 0.3 * base)[None, :] * rng.uniform(0.9, 1.1, (20, 1))
    sweep = Sweep("input_spacing", "fsmc", values, {"voltage_tv_per_s": tv, "rms_error_deg": rms},
                  (True,) * 6, ("holds",) * 5 + ("violated",))
    config = Config()
    chatter = _trend(config, sweep, "voltage_tv_per_s", +1, "more chatter", 7)
    assert chatter["statistic"] == pytest.approx(1.0)  # five strictly increasing means
    assert chatter["effect"]["statistic"] == pytest.approx(float(np.mean(tv[:, 4] / tv[:, 0])), rel=1e-12)
    assert chatter["effect"]["statistic"] < 1.25  # the jump at 2.0 is not counted: the effect is too small
    assert chatter["verdict"] != HOLDS
    assert "2 (violated)" in chatter["evidence"] and "judged on the points where it holds" in chatter["evidence"]
    error = _trend(config, sweep, "rms_error_deg", -1, "smaller error", 6)
    assert error["effect"]["statistic"] == pytest.approx(float(np.mean(rms[:, 5] / rms[:, 0])), rel=1e-12)
    assert "these points are included" in error["evidence"]


def test_a_chatter_trend_with_fewer_than_three_proven_points_is_inconclusive() -> None:
    """Theorem S holds at one point only (the density sweep's case): no ρ, no effect, inconclusive, said so."""
    from stablefuzzy.app.config import Config
    from stablefuzzy.app.experiments.paper_claims import _trend
    from stablefuzzy.app.experiments.sweeps import Sweep

    tv = np.tile(np.linspace(1.0, 3.0, 6), (20, 1))
    sweep = Sweep("input_spacing", "fsmc", (1.0, 1.2, 1.4, 1.6, 1.8, 2.0), {"voltage_tv_per_s": tv}, (True,) * 6,
                  ("holds", "undecided", "undecided", "violated", "violated", "violated"))
    got = _trend(Config(), sweep, "voltage_tv_per_s", +1, "more chatter", 7)
    assert got["verdict"] == INCONCLUSIVE and got["holds"] is None
    assert got["evidence"].startswith("only 1 sweep point(s)")
    assert "1.2 (undecided)" in got["evidence"] and "2 (violated)" in got["evidence"]


@given(arrays(np.float64, st.tuples(st.integers(1, 5), st.integers(1, 9)),
              elements=st.sampled_from([-1.5, 0.0, 0.25, 2.0, 1e300, -0.0])))  # few values: ties everywhere
def test_average_ranks_equal_scipy_rankdata_with_ties(a: np.ndarray) -> None:
    """The ranks behind the trend claims are scipy's average ranks, row by row, ties (±0 too) included."""
    np.testing.assert_array_equal(average_ranks(a), rankdata(a, axis=-1))
    np.testing.assert_array_equal(average_ranks(a[0]), rankdata(a[0]))


def test_average_ranks_of_a_row_with_a_nan_are_nan() -> None:
    got = average_ranks(np.array([[1.0, np.nan, 0.0], [3.0, 1.0, 1.0]]))
    assert np.isnan(got[0]).all()
    np.testing.assert_array_equal(got[1], [3.0, 1.5, 1.5])
