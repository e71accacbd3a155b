"""Partitions (uniform, dense near zero, explicit centres) and the Table-1 rule table."""

import numpy as np
import pytest

from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy import (
    STANDARD_TERM_NAMES,
    Rule,
    dense_partition,
    diagonal_rule_table,
    partition_from_centres,
    rules_from_table,
    uniform_partition,
)

# Table 1 of the paper, typed in cell by cell: rows ê̇ = NVL … PVL, columns ê = NVL … PVL.
TABLE_1 = """
NVL NVL NVL NVL NVL NL  NM  NS  Z
NVL NVL NVL NVL NL  NM  NS  Z   PS
NVL NVL NVL NL  NM  NS  Z   PS  PM
NVL NVL NL  NM  NS  Z   PS  PM  PL
NVL NL  NM  NS  Z   PS  PM  PL  PVL
NL  NM  NS  Z   PS  PM  PL  PVL PVL
NM  NS  Z   PS  PM  PL  PVL PVL PVL
NS  Z   PS  PM  PL  PVL PVL PVL PVL
Z   PS  PM  PL  PVL PVL PVL PVL PVL
"""


def test_diagonal_table_is_table_1_cell_by_cell():
    names = STANDARD_TERM_NAMES[9]
    typed = np.array([[names.index(w) for w in row.split()] for row in TABLE_1.strip().splitlines()])
    np.testing.assert_array_equal(diagonal_rule_table(9), typed)


def test_diagonal_table_7():
    t = diagonal_rule_table(7)
    assert t.shape == (7, 7) and t[3, 3] == 3 and t[0, 0] == 0 and t[6, 6] == 6 and t[0, 6] == 3


def test_rules_from_table():
    rules = rules_from_table(diagonal_rule_table(3))
    assert len(rules) == 9
    assert rules[0] == Rule(antecedent=(0, 0), consequent=(0,))
    assert rules[5].antecedent == (1, 2) and rules[5].consequent == (2,)


def test_uniform_partition_is_the_papers():
    v = uniform_partition("e", 9)
    assert v.term_names == STANDARD_TERM_NAMES[9]
    for k, term in enumerate(v.terms):
        c = -1.0 + 0.25 * k
        # linspace(-1, 1, 9) gives exact multiples of 0.25 in binary.
        assert term.mf.params == (c - 0.25, c, c + 0.25)
    x = np.linspace(-1, 1, 401)
    mu = v.membership(x)
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-15)  # strong partition
    assert (np.count_nonzero(mu, axis=1) <= 2).all()


def test_dense_partition_packs_terms_near_zero():
    uni = uniform_partition("s", 9)
    dense = dense_partition("s", 9, spacing=2.0)
    gap = lambda v: v.terms[5].mf.peak - v.terms[4].mf.peak  # noqa: E731
    # Closed form: inner gap = h * (2/(n-1))**spacing = 0.25**2.
    assert gap(dense) == pytest.approx(0.0625, abs=1e-15)
    assert gap(uni) == pytest.approx(0.25, abs=1e-15)
    assert dense.terms[0].mf.peak == -1.0 and dense.terms[-1].mf.peak == 1.0
    mu = dense.membership(np.linspace(-1, 1, 1001))
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-14)
    assert dense_partition("s", 9, spacing=1.0) == uni


def test_partition_errors():
    with pytest.raises(ParameterError, match="strictly increasing"):
        partition_from_centres("x", [0.0, 0.0, 1.0])
    with pytest.raises(ParameterError, match="spacing"):
        dense_partition("x", 5, spacing=0.0)
    with pytest.raises(ParameterError, match="centres"):
        uniform_partition("x", 5, (1.0, -1.0))
    with pytest.raises(ParameterError, match="odd"):
        diagonal_rule_table(4)
    with pytest.raises(ParameterError, match="weight"):
        Rule(antecedent=(0,), consequent=(0,), weight=1.5)
    with pytest.raises(ParameterError, match="connective"):
        Rule(antecedent=(0,), consequent=(0,), connective="xor")
