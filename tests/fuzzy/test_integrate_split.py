"""The one-pass split integral of the enclosure kernel: against one integral per side, and against a dense
trapezoid-rule integral of the aggregate written out here."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stablefuzzy.fuzzy._pl_integrate import AGG_MAX, AGG_PROBOR, AGG_SUM, AGG_SUM_PER_RULE, integrate, integrate_split


def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row k − 1: the k Gauss–Legendre nodes and weights on [0, 1] (the kernel's layout)."""
    x, w = np.zeros((n, n)), np.zeros((n, n))
    for k in range(1, n + 1):
        nodes, weights = np.polynomial.legendre.leggauss(k)
        x[k - 1, :k], w[k - 1, :k] = 0.5 * (nodes + 1.0), 0.5 * weights
    return x, w


GL_X, GL_W = _gauss_legendre(8)


@st.composite
def implied_sets(draw):
    """m trapezoids on [−1, 1] with levels in (0, 1], and a split that may sit on a vertex or at an end."""
    m = draw(st.integers(1, 5))
    p = np.zeros((m, 4))
    for k in range(m):
        a = draw(st.floats(-1.5, 1.0))
        # each edge vertical (0) or at least 1e-9 wide (a subnormal width overflows the slope, in both paths)
        rise, top, fall = (draw(st.one_of(st.just(0.0), st.floats(1e-9, 1.0))) for _ in range(3))
        p[k] = (a, a + rise, a + rise + top, a + rise + top + fall)
    levels = np.array([draw(st.floats(0.01, 1.0)) for _ in range(m)])
    split = draw(st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 1.0, 0.0]),
                           st.sampled_from(sorted(set(p.ravel().tolist())))))
    return p, levels, float(min(max(split, -1.0), 1.0))


@settings(max_examples=100)
@given(implied_sets(), st.sampled_from([AGG_MAX, AGG_SUM, AGG_PROBOR, AGG_SUM_PER_RULE]), st.booleans())
def test_one_pass_equals_one_integral_per_side(sets, agg: int, imp_prod: bool) -> None:
    p, levels, split = sets
    m = len(levels)
    terms = np.arange(m)

    def scratch():
        return (np.empty(3 + 4 * m), np.empty(m), np.empty(m), np.empty(m * (m - 1) // 2 + 2), np.empty((m, 4)))

    got = integrate_split(terms, levels, m, p, -1.0, split, 1.0, imp_prod, agg, GL_X, GL_W, *scratch())
    def side(lo: float, hi: float) -> tuple[float, float]:
        return integrate(terms, levels, m, p, lo, hi, imp_prod, agg, GL_X, GL_W, *scratch()) if hi > lo else (0, 0)

    left, right = side(-1.0, split), side(split, 1.0)
    assert got == (*left, *right)  # the same pieces summed in the same order: the same numbers
    whole = integrate(terms, levels, m, p, -1.0, 1.0, imp_prod, agg, GL_X, GL_W, *scratch())
    np.testing.assert_allclose([got[0] + got[2], got[1] + got[3]], whole, rtol=1e-12, atol=1e-15)
    # Independent: the aggregate on a dense grid of each side (vertical edges make the rule O(h): tolerance 1e-4).
    for lo, hi, (area, moment) in ((-1.0, split, got[:2]), (split, 1.0, got[2:])):
        y = np.linspace(lo, hi, 200_001)
        mu = _aggregate(p, levels, y, agg, imp_prod)
        assert area == pytest.approx(np.trapezoid(mu, y), abs=1e-4)
        assert moment == pytest.approx(np.trapezoid(y * mu, y), abs=1e-4)


def _aggregate(p: np.ndarray, levels: np.ndarray, y: np.ndarray, agg: int, imp_prod: bool) -> np.ndarray:
    a, b, c, d = (p[:, j, None] for j in range(4))
    with np.errstate(divide="ignore", invalid="ignore"):
        rise = np.where(b > a, (y - a) / (b - a), 1.0)
        fall = np.where(d > c, (d - y) / (d - c), 1.0)
    mu = np.where((y < a) | (y > d), 0.0, np.where(y < b, rise, np.where(y <= c, 1.0, fall)))
    h = levels[:, None]
    implied = h * mu if imp_prod else np.minimum(mu, h)
    if agg == AGG_MAX:
        return implied.max(axis=0)
    if agg == AGG_PROBOR:
        return 1.0 - np.prod(1.0 - implied, axis=0)
    return implied.sum(axis=0)
