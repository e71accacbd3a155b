"""Uncertainty: seeded sampling inside the box, exact ψ̄, d̄, refused structural constants."""

from __future__ import annotations

import numpy as np
import pytest

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant import Disturbance, Effects, RoadGrade, load_params, parameter_vector
from stablefuzzy.plant.params import PARAMETER_NAMES
from stablefuzzy.plant.uncertainty import ParameterBound, ParameterUncertainty

PLANT = load_params()


@pytest.fixture(scope="module")
def unc() -> ParameterUncertainty:
    return ParameterUncertainty.load()


def test_default_bounds_follow_the_notes(unc: ParameterUncertainty) -> None:
    # notes sec. 3 robustness variants: Mω × 1.5, m + 30 % (approx: the bounds are products nominal·(1 + f))
    assert unc.interval("vehicle.steer_inertia") == pytest.approx((4.0, 7.5))
    assert unc.interval("vehicle.drive_mass") == pytest.approx((495.0, 715.0))
    assert unc.interval("vehicle.wheel_radius") == (0.23, 0.23)  # exact
    assert all(b.reason for b in unc.bounds.values())


def test_sample_is_seeded_and_inside_the_box(unc: ParameterUncertainty) -> None:
    a, b = unc.sample(400, seed=1), unc.sample(400, seed=1)
    np.testing.assert_array_equal(a.values, b.values)
    assert not np.array_equal(a.values, unc.sample(400, seed=2).values)
    for j, name in enumerate(PARAMETER_NAMES):
        lo, hi = unc.interval(name)
        assert np.all((a.values[:, j] >= lo) & (a.values[:, j] <= hi)), name
        if hi > lo:  # uniform: 400 draws cover most of the interval
            assert np.ptp(a.values[:, j]) > 0.9 * (hi - lo)


def test_psi_bar_is_exact(unc: ParameterUncertainty) -> None:
    psi = unc.psi_bar()
    estimate = parameter_vector(PLANT)[0]
    sampled = parameter_vector(unc.sample(5000, seed=3))
    dev = np.abs(sampled - estimate).max(axis=0)
    # never exceeded (up to rounding of the products, 1e-12 relative) ...
    assert np.all(dev <= psi * (1 + 1e-12))
    # ... and attained at a vertex: the maximum over all vertices equals ψ̄
    vertex = np.abs(parameter_vector(unc.vertices()) - estimate).max(axis=0)
    np.testing.assert_allclose(vertex, psi, rtol=1e-12)
    # hand check: Mω ∈ [4, 7.5] around 5 → ψ̄ = 2.5 kg·m²; Mv·r: max(|495 − 550|, |715 − 550|)·0.23
    assert psi[7] == pytest.approx(2.5)
    assert psi[0] == pytest.approx(165.0 * 0.23)
    assert psi[2] == 0.0  # Cd1 exact


def test_disturbance_bound(unc: ParameterUncertainty) -> None:
    assert np.all(unc.disturbance_bound(Effects()) == 0.0)
    d = Disturbance(constant=(1.0, -2.0), step=(3.0, 1.0), amplitude=(0.5, 0.5))
    np.testing.assert_allclose(unc.disturbance_bound(Effects(disturbance=d)), [4.5, 2.5])
    g = RoadGrade(rms=0.02, components=8)
    bound = unc.disturbance_bound(Effects(road_grade=g))
    assert bound[1] == 0.0
    assert bound[0] == pytest.approx(0.23 * 500.0 * 9.80665 * np.sin(0.02 * 4.0))


def test_invalid_uncertainty_is_named() -> None:
    with pytest.raises(ParameterError, match=r"structural"):
        ParameterUncertainty.from_fractions(PLANT, {"vehicle.friction_blend_speed": 0.1})
    with pytest.raises(ParameterError, match=r"unknown parameter 'vehicle.inertia'"):
        ParameterUncertainty.from_fractions(PLANT, {"vehicle.inertia": 0.1})
    with pytest.raises(ParameterError, match=r"excludes the nominal"):
        ParameterUncertainty(PLANT, {"vehicle.steer_inertia": ParameterBound(6.0, 7.0)})
    # a box reaching a non-physical plant: negative inertia, and an indefinite M (N up to 45 kg·m)
    with pytest.raises(ParameterError, match=r"steer_inertia = -2.5"):
        ParameterUncertainty.from_fractions(PLANT, {"vehicle.steer_inertia": 1.5})
    with pytest.raises(ParameterError, match=r"not positive definite"):
        ParameterUncertainty(PLANT, {"vehicle.coupling_inertia": ParameterBound(0.0, 45.0)})


def test_from_fractions(unc: ParameterUncertainty) -> None:
    u = ParameterUncertainty.from_fractions(PLANT, {"vehicle.drive_mass": (-0.1, 0.3), "steer_motor.resistance": 0.2})
    assert u.interval("vehicle.drive_mass") == pytest.approx(unc.interval("vehicle.drive_mass"))
    assert u.interval("steer_motor.resistance") == pytest.approx((0.312, 0.468))
