"""The region of the (e, ė) plane where the certificates survive the actuator limits."""

import dataclasses

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.controllers.actuation import SteerMotorInverse
from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.regions import actuator_region as _actuator_region


def actuator_region(law, inverse, spec):
    return _actuator_region(law, inverse, envelope=spec.envelope, lambda_=spec.lambda_, margin=spec.margin)


def test_whole_plane_when_k1_is_within_the_capacity():
    cfg = Config()
    motor = cfg.nominal_plant().steer_motor
    law = SwitchingLaw(k1=91.78, k2=0.0, boundary_layer=0.4)
    region = actuator_region(law, SteerMotorInverse(motor), cfg.design_spec())
    # Current limit 25 A: τ_cap = η n Kt I_max = 0.8 · 100 · 0.052 · 25 = 104 N·m (the voltage allows more at 1 rad/s).
    assert region["torque_capacity_nm"] == pytest.approx(104.0, rel=1e-12)
    assert region["s_bar_limit_rad_per_s"] == np.inf


def test_finite_band_with_a_weak_actuator():
    cfg = Config()
    motor = dataclasses.replace(cfg.nominal_plant().steer_motor, current_limit=15.0)  # τ_cap = 62.4 N·m
    law = SwitchingLaw(k1=91.78, k2=0.0, boundary_layer=0.4)
    region = actuator_region(law, SteerMotorInverse(motor), cfg.design_spec())
    s_lim = region["s_bar_limit_rad_per_s"]
    # Inside the layer τ_smc = K1 s/Φ: s_lim = Φ τ_cap / K1 (closed form for K2 = 0).
    assert s_lim == pytest.approx(0.4 * 62.4 / 91.78, rel=1e-12)
    assert float(law.torque(s_lim)) == pytest.approx(region["torque_capacity_nm"], rel=1e-12)
