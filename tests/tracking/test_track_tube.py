"""The lateral-error tube (issue 27 item 4, Lemma T of stablefuzzy.tracking.tube) against the full plant.

Stanley commands the suite's fuzzy SMC (its sampled-data certificate → the datasheet's ε) on a straight path and
on a turn (the SMC's tube, 21 mm since S1 on the whole box tightened its band, sits at the friction's hold error);
plants from the certified box, dry friction on (the certificate leaves it out: the test holds the tube to the
plant that runs), started at the tube's edge with the steer at rest. Independent of the code: the tube's invariance is a
statement about every instant of the simulated trajectories.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.datasheet import steer_datasheet
from stablefuzzy.errors import ParameterError
from stablefuzzy.tracking import Circle, Line, PlantSteer, Stanley, SteerLimits, stanley_tube, track

UNC = sf.ParameterUncertainty.load()
STANLEY = Stanley(gain=2.5, softening=1.0)


@pytest.fixture(scope="module")
def sheet(suite, sampled):
    return steer_datasheet("fsmc", suite.controllers["fsmc"], sampled["fsmc"], envelope=suite.spec.envelope,
                           plant=UNC.nominal)


def test_the_tube_of_a_closed_form_case(sheet) -> None:
    """With ε alone (no sampling: lag_samples = 0) the tube is the steady-bias formula at b = ε."""
    tube = stanley_tube(sheet, STANLEY, speed=1.0, wheelbase=1.65, lag_samples=0)
    assert tube.steer_deviation == sheet.epsilon
    assert tube.width == pytest.approx((1.0 + 1.0) * math.tan(sheet.epsilon) / 2.5, rel=1e-15)
    sampled = stanley_tube(sheet, STANLEY, speed=1.0, wheelbase=1.65)
    assert sampled.width > tube.width and sampled.command_rate <= sheet.reference_rate_max
    with pytest.raises(ParameterError, match="outside the datasheet"):
        stanley_tube(sheet, STANLEY, speed=2.0, wheelbase=1.65)  # beyond the certified speed range


def test_every_box_plant_stays_in_the_tube(suite, sheet) -> None:
    """12 plants of the box (seed 8) and the nominal, from the tube's edge (e_f = ±0.95 E, alternating), 12 s at
    1 m/s: max |e_f| ≤ E at every recorded instant; the worst is reported against the tube (how conservative)."""
    tube = stanley_tube(sheet, STANLEY, speed=1.0, wheelbase=UNC.nominal.vehicle.wheelbase)
    plants = sf.PlantBatch(np.vstack([UNC.nominal.to_array(), UNC.sample(12, seed=8).values]))
    start = np.zeros((plants.size, 3))
    start[:, 1] = 0.95 * tube.width * np.where(np.arange(plants.size) % 2 == 0, 1.0, -1.0)  # front axle on y
    res = track(plants, Line(length=40.0), STANLEY, speed=1.0, t_final=12.0, initial_pose=start,
                steer=PlantSteer(controller=suite.controllers["fsmc"]),
                limits=SteerLimits(rate=sheet.reference_rate_max))
    worst = float(np.max(np.abs(res.front.lateral)))
    assert res.tracked_axle == "front"
    assert worst <= tube.width, (worst, tube.width)
    assert np.max(np.abs(np.diff(res.command, axis=1))) <= sheet.reference_rate_max * 0.01 + 1e-12


def test_every_box_plant_stays_in_the_tube_on_a_turn(suite, sampled) -> None:
    """The fuzzy SMC on the circle R = 10 m (curvature exactly 1/R): 12 box plants and the nominal start at
    Stanley's steady state of the turn (front axle on the path, rear axle on √(R² − L²), steer atan(L/r))
    shifted radially so that e_f = ±0.95 E; 12 s at 1 m/s, friction on: max |e_f| ≤ E at every recorded
    instant, and the steer stays in the tube's steer range."""
    radius, lw = 10.0, UNC.nominal.vehicle.wheelbase
    sheet = steer_datasheet("fsmc", suite.controllers["fsmc"], sampled["fsmc"], envelope=suite.spec.envelope,
                            plant=UNC.nominal)
    tube = stanley_tube(sheet, STANLEY, speed=1.0, wheelbase=lw, curvature=(1.0 / radius, 1.0 / radius))
    straight = stanley_tube(sheet, STANLEY, speed=1.0, wheelbase=lw)
    assert tube.width >= straight.width and tube.steer_range[0] < math.atan(lw / radius) < tube.steer_range[1]
    plants = sf.PlantBatch(np.vstack([UNC.nominal.to_array(), UNC.sample(12, seed=8).values]))
    r = math.sqrt(radius**2 - lw**2)
    sign = np.where(np.arange(plants.size) % 2 == 0, 1.0, -1.0)
    shift = 0.95 * tube.width * sign * radius / r  # radial shift of the rear axle: e_f ≈ shift · r / R
    start = np.column_stack([np.zeros(plants.size), radius - r + shift, np.zeros(plants.size)])
    res = track(plants, Circle(radius=radius), STANLEY, speed=1.0, t_final=12.0, initial_pose=start,
                initial_steer=math.atan(lw / r), steer=PlantSteer(controller=suite.controllers["fsmc"]),
                limits=SteerLimits(rate=sheet.reference_rate_max))
    assert np.max(np.abs(res.front.lateral[:, 0])) <= tube.width  # the start is inside
    assert float(np.max(np.abs(res.front.lateral))) <= tube.width
    assert tube.steer_range[0] <= res.steer.min() and res.steer.max() <= tube.steer_range[1]
