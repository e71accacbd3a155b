"""The trend sweeps run every point in one batch through a StackedLaw: equal to running each law alone."""

from __future__ import annotations

import dataclasses

import numpy as np

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.population import measure, run_scenario
from stablefuzzy.app.experiments.sweeps import SWEEP_KEYS, StackedLaw, _stacked_job
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.suite import design_controllers

TINY = {"scenario": {"t_final": 3.2, "profile": {"start": 0.2, "ramp_time": 0.5, "amplitude": 0.1, "hold": 1.0,
                                                 "return_time": 0.5,
                                                 "final_hold": 1.0}}}


def test_stacked_law_gives_each_block_its_own_law() -> None:
    config = Config.model_validate(TINY)
    smc = design_controllers(config.uncertainty(), config.design_spec(), only=("smc",)).controllers["smc"]
    laws = [dataclasses.replace(smc.law, boundary_layer=phi) for phi in (0.2, 0.8)]
    s = np.array([0.1, -0.3, 0.5, 0.05])
    np.testing.assert_array_equal(StackedLaw(tuple(laws), 2).torque(s),
                                  np.concatenate([laws[0].torque(s[:2]), laws[1].torque(s[2:])]))
    plants = config.uncertainty().sample(3, seed=4)
    stacked = _stacked_job((config, plants, smc, laws, 0.4))
    for j, law in enumerate(laws):  # each point measured with its own Φ (the V̇ > 0 share is outside *its* layer)
        alone = measure(config, run_scenario(config, PlantBatch(plants.values), dataclasses.replace(smc, law=law),
                                             record="metrics"), boundary_layer=law.boundary_layer)
        for key in SWEEP_KEYS:
            # The same arithmetic per member in a larger batch; the metrics' reductions may differ in order.
            np.testing.assert_allclose(stacked[key][:, j], alone[key], rtol=1e-12, atol=0, err_msg=key)
    assert stacked["rms_error_deg"][0, 0] < stacked["rms_error_deg"][0, 1]  # the points really differ
    wrong = measure(config, run_scenario(config, PlantBatch(plants.values), dataclasses.replace(smc, law=laws[0]),
                                         record="metrics"), boundary_layer=0.4)  # the design's Φ, not the point's
    assert not np.array_equal(wrong["vdot_positive_fraction"], stacked["vdot_positive_fraction"][:, 0], equal_nan=True)


def test_the_density_sweep_at_the_designs_spacing_is_the_designs_law(suite) -> None:
    """The point of the density sweep at the design's spacing rebuilds the design's fuzzy SMC from its output
    centres: the same function (only its design_margin label differs), so the sweep uses the design's law and
    its certificate; at another spacing the law differs."""
    from stablefuzzy.app.experiments.sweeps import _same_as
    from stablefuzzy.synthesis import fsmc_law, output_centres

    base = suite.controllers["fsmc"].law
    x = np.linspace(-1.5, 1.5, 301)

    def rebuilt(spacing: float):
        return fsmc_law(output_centres(base), spacing=spacing, input_scale=base.input_scale,
                        output_scale=base.output_scale)

    same = rebuilt(suite.spec.spacing)
    assert same != base and np.array_equal(same.torque(x), base.torque(x))  # differs in its label only
    assert _same_as(base, same) is base
    other = rebuilt(1.4 * suite.spec.spacing)
    assert _same_as(base, other) is other and not np.array_equal(other.torque(x), base.torque(x))
