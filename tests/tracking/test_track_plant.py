"""Path tracking on the full coupled plant (issue 27): Stanley commanding the steer reference of the suite's SMC
(the boundary-layer law of eq. (9), K₁ from the uncertainty box), batched over plants.

The steer loop settles with a hold error (dry friction: the SMC holds where |τ| < τsf): a steady bias
b = γ − γ_d. At rest on a circle ψ_e = γ = atan(L/r), so Stanley's law gives e_f = (k_s + v) tan b / k — the
issue's formula, here with the bias the plant and its controller produce rather than one injected.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import ParameterUncertainty, PlantBatch
from stablefuzzy.tracking import Circle, LaneChange, PlantSteer, Stanley, track

SPEED, RADIUS, GAIN, SOFTENING = 1.0, 10.0, 2.5, 1.0


@pytest.fixture(scope="module")
def setup() -> tuple[SteerController, PlantBatch]:
    unc = ParameterUncertainty.load()
    g = smc_gains(unc, OperatingEnvelope(), lambda_=5.0, computed_torque=False)
    law = SwitchingLaw(k1=g.k1, k2=g.k2, boundary_layer=0.4)  # the suite's "smc" (DesignSpec defaults)
    controller = SteerController.for_plant(unc.nominal, law=law, lambda_=5.0, speed=SPEED)
    plants = PlantBatch(np.vstack([unc.nominal.to_array(), unc.sample(1, seed=3).values]))
    return controller, plants


def test_the_steer_bias_formula_holds_on_the_full_plant(setup) -> None:
    controller, plants = setup
    # from 0.1 m outside the circle; the steer slides into its hold and the loop comes to rest exponentially
    r = track(plants, Circle(radius=RADIUS), Stanley(gain=GAIN, softening=SOFTENING), speed=SPEED, t_final=15.0,
              steer=PlantSteer(controller=controller), initial_pose=[0.0, -0.1, 0.0], record_every=10)
    bias = r.steer[:, -1] - r.command[:, -1]
    predicted = (SOFTENING + r.speed[:, -1]) * np.tan(bias) / GAIN
    # measured: b = −0.751°, −0.610°; e_f = −10.5 mm, −8.5 mm (≈ 1 cm at 1 m/s, as issue 27 says). The residual
    # of the formula decays with the loop's last motion: 7e-8 m at 15 s (γ still moves 2e-5 rad in the last
    # second), 3e-9 m at 20 s
    np.testing.assert_allclose(r.front.lateral[:, -1], predicted, atol=1e-6)
    assert np.all((np.abs(bias) > math.radians(0.2)) & (np.abs(bias) < math.radians(1.5)))
    assert np.all(np.ptp(r.steer[:, -10:], axis=1) < 1e-4)
    np.testing.assert_allclose(r.speed[:, -1], SPEED, atol=1e-3)
    assert r.voltage is not None and np.all(np.isnan(r.voltage[:, -1])) and np.all(np.isfinite(r.voltage[:, :-1]))


def test_batch_equals_loop_on_the_full_plant(setup) -> None:
    controller, plants = setup
    run = dict(speed=SPEED, t_final=3.0, steer=PlantSteer(controller=controller), initial_pose=[0.0, 0.4, 0.05])
    batch = track(plants, LaneChange(), Stanley(), **run)
    for i in range(plants.size):
        one = track(PlantBatch(plants.values[i:i + 1]), LaneChange(), Stanley(), **run)
        # the Newton searches of a batch stop when every member's step is < 1e-11 m (one more tiny step at most)
        for name in ("pose", "steer", "command", "speed"):
            np.testing.assert_allclose(getattr(batch, name)[i], getattr(one, name)[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.voltage[i, :-1], one.voltage[0, :-1], rtol=0, atol=1e-7)


def test_plant_steer_refuses_what_it_cannot_run(setup) -> None:
    controller, plants = setup
    with pytest.raises(ParameterError, match="control_period"):
        track(plants, LaneChange(), Stanley(), speed=SPEED, t_final=1.0, control_period=0.02,
              steer=PlantSteer(controller=controller))
    with pytest.raises(ParameterError, match="one speed"):
        track(plants, LaneChange(), Stanley(), speed=[1.0, 1.5], t_final=1.0, steer=PlantSteer(controller=controller))
    with pytest.raises(TypeError, match="Controller"):
        PlantSteer(controller=controller.law)  # type: ignore[arg-type]
