"""The tuner's cheap filters are necessary conditions of the sampled-data certificate: what they reject, Theorem S
cannot prove, and what it proves, they pass (issue 26, item 3)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.stability.sampled import certify_sampled, edot_allowance, small_signal_radius, smallest_region
from stablefuzzy.suite import DesignSpec, design_controllers
from stablefuzzy.tuning.objective import region_torque

UNC = sf.ParameterUncertainty.load()
ENV = DesignSpec().envelope


@pytest.fixture(scope="module")
def fsmc():
    return design_controllers(UNC, DesignSpec(), only=("fsmc",)).controllers["fsmc"]


def _torque_goal(ctl) -> float:
    def a(t: float) -> float:
        return edot_allowance(ctl, t, rate_max=ENV.steer_rate_max, reference_rate=ENV.reference_rate_max)

    return 1.0 - a(region_torque(ctl.law, smallest_region(ctl))) / a(0.0)


def test_the_radius_is_the_certificates_own(fsmc) -> None:
    cert = certify_sampled(fsmc, uncertainty=UNC)
    assert small_signal_radius(fsmc, uncertainty=UNC) == pytest.approx(cert.spectral_radius, rel=1e-12)
    assert cert.holds and _torque_goal(fsmc) < 1.0  # the certified default passes both filters


@pytest.mark.parametrize("factor", [4.0, 10.0])
def test_what_the_voltage_filter_rejects_theorem_s_does_not_prove(fsmc, factor: float) -> None:
    law = dataclasses.replace(fsmc.law, output_scale=fsmc.law.output_scale * factor)
    big = dataclasses.replace(fsmc, law=law)
    assert _torque_goal(big) >= 1.0
    assert not certify_sampled(big, uncertainty=UNC).holds


def test_the_region_torque_is_a_lower_bound_of_the_true_maximum(fsmc) -> None:
    """The grid's maximum never exceeds that of a 10× refinement of its grid (a lower bound, as the filter
    needs), and is within 1 % of it."""
    y = smallest_region(fsmc)
    dense = float(np.max(np.abs(fsmc.law.torque(np.linspace(0.0, y, 20481)))))
    got = region_torque(fsmc.law, y)
    assert got <= dense * (1 + 1e-12) and got >= 0.99 * dense
