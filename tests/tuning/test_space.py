"""The tuner's design space (issue 26, item 1): every point of the box is a valid, odd, ordered law."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.errors import ParameterError
from stablefuzzy.synthesis import input_peaks, output_centres
from stablefuzzy.tuning import Candidate, DesignSpace, candidate_law

SMC = SwitchingLaw(k1=91.15, k2=0.0, boundary_layer=0.4)


def _points(space: DesignSpace):
    """Points of the box, aimed at its hard cases: faces and corners (an increment at ±w, the scales at their ends)
    as often as the interior."""
    box = space.bounds()
    coord = [st.one_of(st.sampled_from([lo, hi]), st.floats(lo, hi)) for lo, hi in box]
    return st.tuples(*coord).map(np.array)


@pytest.mark.parametrize("law", ["fsmc", "fpd", "fpid"])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_every_point_decodes_to_a_valid_odd_law(law: str, data) -> None:
    space = DesignSpace(law=law)
    x = data.draw(_points(space))
    cand = space.decode(x)
    for v in (cand.input_peaks, cand.output_centres):
        assert v.shape == (space.half,) and v[-1] == 1.0 and v[0] > 0.0 and np.all(np.diff(v) > 0.0)
    got = candidate_law(space, cand, smc=SMC, margin=0.05, domain=1.5)
    np.testing.assert_array_equal(output_centres(got), cand.output_centres)
    np.testing.assert_array_equal(input_peaks(got), cand.input_peaks)
    pts = np.linspace(-1.0, 1.0, 9)
    if law == "fsmc":
        s = pts * got.input_scale
        np.testing.assert_allclose(got.torque(-s), -got.torque(s), atol=1e-9 * got.output_scale)
        assert np.all(np.sign(got.torque(s[s != 0])) == np.sign(s[s != 0]))
    else:
        xy = np.stack(np.meshgrid(pts, pts), axis=-1).reshape(-1, 2)
        np.testing.assert_allclose(got.torque(-xy), -got.torque(xy), atol=1e-9 * got.output_scale)


@pytest.mark.parametrize("law", ["fsmc", "fpd"])
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_encode_inverts_decode_on_the_zero_mean_representatives(law: str, data) -> None:
    space = DesignSpace(law=law)
    x = data.draw(_points(space))
    h = space.half
    x[:h] -= x[:h].mean()  # the common shift of the log-increments is the map's only freedom
    x[h:2 * h] -= x[h:2 * h].mean()
    x = np.clip(x, *np.asarray(space.bounds()).T)
    if np.any(np.abs(x[:2 * h] - np.r_[x[:h] - x[:h].mean(), x[h:2 * h] - x[h:2 * h].mean()]) > 1e-12):
        return  # clipping moved the mean: not a representative
    np.testing.assert_allclose(space.encode(space.decode(x)), x, atol=1e-12)


def test_the_increments_give_the_closed_form_peaks() -> None:
    """log-increments (0, log 2, log 3, log 4) → gaps 1:2:3:4 of 10 → peaks 0.1, 0.3, 0.6, 1.0 (no reference)."""
    space = DesignSpace(law="fsmc", input_width=2.0, output_width=2.0)
    x = np.r_[np.log([1.0, 2.0, 3.0, 4.0]), np.zeros(4), 0.0]
    centred = DesignSpace.around("fsmc", candidate_law(space, space.decode(x), smc=SMC, margin=0.05, domain=1.5),
                                 input_width=2.0, output_width=2.0)
    np.testing.assert_allclose(centred.decode(np.zeros(9)).input_peaks, [0.1, 0.3, 0.6, 1.0], rtol=1e-14)
    np.testing.assert_allclose(centred.decode(np.zeros(9)).output_centres, [0.25, 0.5, 0.75, 1.0], rtol=1e-14)
    np.testing.assert_allclose(space.decode(x).input_peaks, [0.1, 0.3, 0.6, 1.0], rtol=1e-15)
    np.testing.assert_allclose(space.decode(x).output_centres, [0.25, 0.5, 0.75, 1.0], rtol=1e-15)


def test_the_output_scale_is_the_grid_requirement_times_the_headroom() -> None:
    """G = (1 + m)/min ρ · headroom: linear in the headroom; and at headroom 1 the grid's least ratio is 1 + m."""
    space = DesignSpace(law="fsmc")
    peaks = np.array([0.25, 0.5, 0.75, 1.0])
    one = candidate_law(space, Candidate(peaks, peaks, 1.0, 1.0), smc=SMC, margin=0.05, domain=1.5)
    more = candidate_law(space, Candidate(peaks, peaks, 1.0, 1.3), smc=SMC, margin=0.05, domain=1.5)
    assert more.output_scale == pytest.approx(1.3 * one.output_scale, rel=1e-14)
    s = np.linspace(1e-3, 1.5, 20001)
    assert np.min(one.torque(s) / SMC.torque(s)) >= 1.05 * (1 - 1e-3)  # a denser grid than the law's own


def test_bad_spaces_and_points_are_named() -> None:
    with pytest.raises(ParameterError, match="law"):
        DesignSpace(law="pid")
    with pytest.raises(ParameterError, match="n_terms"):
        DesignSpace(law="fpd", n_terms=8)
    space = DesignSpace(law="fpd")
    x = np.zeros(space.dimension)
    x[space.dimension - 2] = math.log(2.0)  # N_s/N0 = 2 > 1.5
    with pytest.raises(ParameterError, match="log N_s/N0"):
        space.decode(x)
    assert space.dimension == 10 and DesignSpace(law="fsmc").dimension == 9
