"""Membership functions: closed-form values at vertices, MATLAB conventions, properties (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy import (
    MEMBERSHIP_TYPES,
    SMF,
    ZMF,
    DSigMF,
    Gauss2MF,
    GaussMF,
    GbellMF,
    Linear,
    PiMF,
    PSigMF,
    SigMF,
    TrapMF,
    TriMF,
    membership_from_matlab,
)


def test_trimf_vertices_and_slopes():
    mf = TriMF((-1.0, 0.0, 2.0))
    x = np.array([-2.0, -1.0, -0.5, 0.0, 1.0, 2.0, 3.0])
    # Exact binary fractions: equality is exact.
    np.testing.assert_array_equal(mf(x), [0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0])


def test_trapmf_shoulders_follow_matlab():
    # MATLAB trapmf [a a c d]: 1 for a <= x <= c (left shoulder), 0 below a.
    left = TrapMF((-30.0, -30.0, -15.0, 0.0))
    np.testing.assert_array_equal(left([-31.0, -30.0, -20.0, -15.0, -7.5, 0.0]), [0, 1, 1, 1, 0.5, 0])
    right = TrapMF((0.0, 15.0, 30.0, 30.0))
    np.testing.assert_array_equal(right([0.0, 7.5, 15.0, 30.0, 31.0]), [0, 0.5, 1, 1, 0])


def test_curved_functions_closed_forms():
    x = np.array([-1.0, 0.0, 0.5, 2.0])
    # Each reference is the textbook formula; 1e-15 allows for one rounding of exp/tanh.
    np.testing.assert_allclose(GaussMF((0.5, 0.0))(x), np.exp(-(x**2) / 0.5), rtol=1e-15)
    np.testing.assert_allclose(GbellMF((2.0, 3.0, 0.5))(x), 1 / (1 + np.abs((x - 0.5) / 2) ** 6), rtol=1e-15)
    np.testing.assert_allclose(SigMF((4.0, 0.5))(x), 1 / (1 + np.exp(-4 * (x - 0.5))), rtol=1e-14)
    sig = lambda a, c: 1 / (1 + np.exp(-a * (x - c)))  # noqa: E731
    np.testing.assert_allclose(DSigMF((5.0, -1.0, 5.0, 1.0))(x), np.abs(sig(5, -1) - sig(5, 1)), rtol=1e-13)
    np.testing.assert_allclose(PSigMF((5.0, -1.0, -5.0, 1.0))(x), sig(5, -1) * sig(-5, 1), rtol=1e-13)
    g2 = Gauss2MF((0.5, -0.5, 1.0, 0.5))
    assert g2(0.0) == 1.0 and g2(-0.5) == 1.0
    np.testing.assert_allclose(g2(2.0), np.exp(-(1.5**2) / 2), rtol=1e-15)


def test_spline_functions():
    s = SMF((0.0, 2.0))
    np.testing.assert_allclose(s([-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0]), [0, 0, 0.125, 0.5, 0.875, 1, 1], atol=1e-15)
    z = ZMF((0.0, 2.0))
    np.testing.assert_allclose(z([-1.0, 0.5, 1.0, 3.0]), [1, 0.875, 0.5, 0], atol=1e-15)
    p = PiMF((0.0, 1.0, 2.0, 3.0))
    np.testing.assert_allclose(p([0.5, 1.0, 1.5, 2.5, 3.5]), [0.5, 1, 1, 0.5, 0], atol=1e-15)


@given(
    st.sampled_from(sorted(set(MEMBERSHIP_TYPES) - {"constant", "linear"})),
    st.lists(st.floats(-5, 5), min_size=4, max_size=4),
    st.lists(st.floats(-10, 10), min_size=1, max_size=50),
)
def test_membership_in_unit_interval(kind, raw, xs):
    n = MEMBERSHIP_TYPES[kind].n_params
    params = sorted(raw[:n]) if kind in ("trimf", "trapmf", "smf", "zmf", "pimf") else raw[:n]
    if kind in ("gaussmf", "gbellmf", "gauss2mf") and any(
        params[k] == 0 for k in ((0,) if kind != "gauss2mf" else (0, 2))
    ):
        return
    mf = membership_from_matlab(kind, params)
    y = mf(np.asarray(xs))
    assert y.shape == (len(xs),)
    assert np.all((y >= 0.0) & (y <= 1.0))


def test_vertices_reproduce_piecewise_linear_functions():
    for mf in (TriMF((-1.0, 0.2, 0.7)), TrapMF((-1.0, -0.5, 0.5, 2.0)), TrapMF((0.0, 0.0, 1.0, 1.0))):
        xs, ys = mf.vertices()
        grid = np.linspace(-2, 3, 1001)
        grid = grid[~np.isin(grid, xs)]  # jumps: np.interp takes one side
        np.testing.assert_allclose(mf(grid), np.interp(grid, xs, ys, left=0, right=0), atol=1e-15)


def test_sugeno_linear_output():
    lin = Linear((2.0, -1.0, 0.5))
    np.testing.assert_array_equal(lin.sugeno_output(np.array([[1.0, 1.0], [0.0, 2.0]])), [1.5, -1.5])
    with pytest.raises(ParameterError, match="coefficients"):
        lin.sugeno_output(np.ones((1, 3)))


@pytest.mark.parametrize(
    ("kind", "params", "match"),
    [
        ("trimf", [0, 1], "expected 3"),
        ("trimf", [1, 0, 2], "non-decreasing"),
        ("gaussmf", [0, 1], "non-zero"),
        ("trapmf", [0, 1, float("nan"), 3], "not finite"),
        ("wobblemf", [1], "unknown membership"),
    ],
)
def test_bad_parameters_name_the_problem(kind, params, match):
    with pytest.raises(ParameterError, match=match):
        membership_from_matlab(kind, params)


def test_immutable():
    mf = TriMF((0.0, 1.0, 2.0))
    with pytest.raises(AttributeError):
        mf.params = (1.0, 2.0, 3.0)  # type: ignore[misc]
