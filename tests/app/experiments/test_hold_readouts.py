"""The hold-error claim read at several hold lengths from one long-hold simulation (issue 22 item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.population import hold_readouts, run_scenario
from stablefuzzy.metrics.hold import hold_analysis
from stablefuzzy.plant.params import PlantBatch


def test_a_long_hold_read_early_is_the_short_hold(suite) -> None:
    """Up to the end of a 10-s first hold, a run with 30-s holds is the run with 10-s holds (the reference is the
    same until then): the first hold read 10 s in has the settled error, drifts and settled flags of the short
    run's own first hold, sample for sample; and the read-out at the simulated length is the run's own metrics."""
    long = Config.model_validate({"claims": {"settle_hold": 30.0, "hold_readouts": [10.0]}}).settle_scenario()
    short = Config.model_validate({"claims": {"settle_hold": 10.0, "hold_readouts": []}}).settle_scenario()
    plants = PlantBatch(long.uncertainty().sample(3, seed=9).values)
    ctl = suite.controllers["fpid"]
    run_long, run_short = run_scenario(long, plants, ctl), run_scenario(short, plants, ctl)
    readouts = hold_readouts(long, {"fpid": run_long}, lengths=[10.0, 30.0], boundary_layer=0.4)
    (t1, end_short), _ = short.scenario.holds
    assert end_short == pytest.approx(t1 + 10.0)

    def first_hold(cfg: Config, res, end: float):
        e = res.error[:, :, 1]
        return hold_analysis(e, res.voltage[:, :, 1], res.t, holds=[(t1, end)])

    a, b = first_hold(long, run_long, t1 + 10.0), first_hold(short, run_short, end_short)
    np.testing.assert_array_equal(a.error, b.error)
    np.testing.assert_array_equal(a.command_drift, b.command_drift)
    np.testing.assert_array_equal(a.settled, b.settled)
    # the 10-s read-out: the short run's first hold with the long run's second hold read 10 s in
    _, (t3, _end) = long.scenario.holds
    second = hold_analysis(run_long.error[:, :, 1], run_long.voltage[:, :, 1], run_long.t, holds=[(t3, t3 + 10.0)])
    both = b.settled[:, 0] & second.settled[:, 0]
    expected = np.where(both, np.degrees((b.error[:, 0] + second.error[:, 0]) / 2.0), np.nan)
    np.testing.assert_allclose(readouts[10.0]["fpid"]["settled_hold_error_deg"], expected, rtol=1e-12)
    # at the simulated length the read-out is the unshortened measurement
    from stablefuzzy.app.experiments.population import measure

    whole = measure(long, run_long, boundary_layer=0.4)
    for key in ("settled_hold_error_deg", "hold_settled", "hunting"):
        np.testing.assert_array_equal(readouts[30.0]["fpid"][key], whole[key])


@pytest.mark.parametrize("readouts", [[30.0, 10.0], [10.0, 60.0], [60.0]])
def test_read_outs_must_increase_below_the_simulated_hold(readouts) -> None:
    with pytest.raises(ValueError, match=r"claims\.hold_readouts"):
        Config.model_validate({"claims": {"settle_hold": 60.0, "hold_readouts": readouts}})
