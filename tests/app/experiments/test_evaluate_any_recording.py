"""Every consumer accepts what a simulation recorded: the run's metrics from record="full" and "metrics" agree."""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.paper import evaluate_run
from stablefuzzy.app.report.figures import plot_response
from stablefuzzy.controllers.base import SteerPD
from stablefuzzy.errors import ParameterError
from stablefuzzy.simulate import simulate


@pytest.mark.parametrize("record", ["full", "metrics"])
def test_evaluate_run_and_figures_accept_full_and_metrics(record: str) -> None:
    cfg = Config()
    pd = SteerPD(0.01, kp=40.0, kd=4.0, drive_voltage=2.0)
    kw = {"t_final": cfg.scenario.t_final, "control_period": 0.01}
    full = simulate(cfg.nominal_plant(), pd, cfg.scenario.reference(), record="full", **kw)
    other = simulate(cfg.nominal_plant(), pd, cfg.scenario.reference(), record=record, **kw)
    a, b = evaluate_run(cfg, full, boundary_layer=0.4), evaluate_run(cfg, other, boundary_layer=0.4)
    np.testing.assert_equal(a, b)  # the same samples, the same definitions: identical floats (NaN == NaN here)
    # the angle the metrics see is γ_d − e, which with record="full" is the true state's γ
    np.testing.assert_allclose(full.reference.position[0, :, 1] - full.error[0, :, 1], full.states[0, :, 1],
                               rtol=0, atol=1e-15)
    assert len(plot_response(other, title="t").axes) == 3


def test_summary_only_result_is_refused_with_a_reason() -> None:
    cfg = Config()
    res = simulate(cfg.nominal_plant(), SteerPD(0.01, kp=40.0, kd=4.0), cfg.scenario.reference(), t_final=1.0,
                   record="summary")
    with pytest.raises(ParameterError, match="record='full' or 'metrics'"):
        evaluate_run(cfg, res, boundary_layer=0.4)
    with pytest.raises(ParameterError, match="summary"):
        res.metrics()
