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


def test_the_drift_bounds_come_from_the_encoder_and_the_law(suite) -> None:
    """Closed forms: the SMC's command bound is the inverse motor at rest of (K₁ + K₂λq)·sat(λq/Φ), i.e.
    R·τ/(η n Kt)/A; the FPD has no integral part; the FP(I+D)'s integral part equals its error part (kᵢ·1 s = 1
    makes ∫ê over the window equal ê, and Table 1 is symmetric in its two inputs); every error bound is q."""
    from stablefuzzy.app.experiments.population import STEER_ENCODER_RESOLUTION, drift_tolerances

    q = STEER_ENCODER_RESOLUTION
    assert q == pytest.approx(2 * np.pi / 4096, rel=1e-15)
    smc = suite.controllers["smc"]
    m, law = smc.actuator.motor, smc.law
    tau = (law.k1 + law.k2 * smc.lambda_ * q) * min(1.0, smc.lambda_ * q / law.boundary_layer)  # eq. (9) at s̄ = λq
    e_tol, u_tol = drift_tolerances(smc)
    assert e_tol == q
    assert u_tol == pytest.approx(m.resistance * tau / (m.efficiency * m.gear_ratio * m.torque_constant)
                                  / m.amplifier_gain, rel=1e-12)
    fpd, fpid = drift_tolerances(suite.controllers["fpd"]), drift_tolerances(suite.controllers["fpid"])
    one_count = drift_tolerances(suite.controllers["fpid"], window=0.0)[1]  # no wind: the error part alone
    assert suite.controllers["fpid"].integral_gain == 1.0
    assert fpid[1] == pytest.approx(2.0 * one_count, rel=1e-12)
    assert fpd[1] > 0 and fpd[0] == fpid[0] == q


def test_looser_drift_bounds_settle_at_least_the_same_holds(suite) -> None:
    """hold_readouts with the controller's own bounds: a hold settled under the fixed bounds is settled under
    looser ones (settling is monotone in the bounds), and under zero bounds none is."""
    cfg = Config.model_validate({"claims": {"settle_hold": 10.0, "hold_readouts": []}}).settle_scenario()
    plants = PlantBatch(cfg.uncertainty().sample(4, seed=3).values)
    run = run_scenario(cfg, plants, suite.controllers["fpid"])
    fixed = hold_readouts(cfg, {"fpid": run}, lengths=[10.0], boundary_layer=0.4)[10.0]["fpid"]["hold_settled"]
    loose = hold_readouts(cfg, {"fpid": run}, lengths=[10.0], boundary_layer=0.4,
                          drift={"fpid": (1.0, 100.0)})[10.0]["fpid"]["hold_settled"]
    assert np.all(loose >= fixed)
    none = hold_readouts(cfg, {"fpid": run}, lengths=[10.0], boundary_layer=0.4,
                         drift={"fpid": (0.0, 0.0)})[10.0]["fpid"]["hold_settled"]
    assert not none.any()  # the bounds reach the analysis: a fitted drift is never exactly zero
