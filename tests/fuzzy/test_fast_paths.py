"""The closed form for strong triangular partitions, and the immutability of a system's arrays."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stablefuzzy.errors import NoRuleFiredError
from stablefuzzy.fuzzy import (
    FuzzySystem,
    LinguisticVariable,
    Rule,
    Term,
    TriMF,
    dense_partition,
    diagonal_rule_table,
    inference,
    rules_from_table,
    uniform_partition,
)


def _reference(system: FuzzySystem, x: np.ndarray, n: int = 100_001) -> np.ndarray:
    """Independent centroid: the NumPy aggregate on n points, trapezoid rule (as test_system.py)."""
    xc = system.clip_inputs(x)
    y = np.linspace(*system.outputs[0].range, n)
    agg = "sum" if system.defuzzification == "area_weighted" else None
    mu = inference.aggregate(system, inference.firing_strengths(system, xc), 0, y, aggregation=agg)
    return np.trapezoid(mu * y, y, axis=1) / np.trapezoid(mu, y, axis=1)


def _shuffled(var: LinguisticVariable, rng: np.random.Generator) -> tuple[LinguisticVariable, np.ndarray]:
    order = rng.permutation(var.n_terms)
    return LinguisticVariable(var.name, var.range, tuple(var.terms[k] for k in order)), order


@pytest.mark.parametrize(
    ("kw", "spacing"),
    [({}, 1.0), ({}, 1.7), ({"implication": "prod"}, 1.3), ({"aggregation": "sum"}, 0.8),
     ({"defuzzification": "area_weighted"}, 1.0), ({"and_method": "prod", "implication": "prod"}, 1.5)],
)
def test_strong_partitions_against_integration(kw, spacing):
    rng = np.random.default_rng(int(spacing * 10))
    a, b, u = (dense_partition(n, 7, spacing=spacing) for n in ("a", "b", "u"))
    a, pa = _shuffled(a, rng)  # terms in any order: the kernel sorts them by peak
    u = LinguisticVariable("u", (-0.8, 0.9), _shuffled(u, rng)[0].terms)  # a range cutting the outer terms
    inv = np.argsort(pa)
    table = diagonal_rule_table(7)
    names_u = [t.name for t in u.terms]
    rules = tuple(
        Rule((int(inv[i]), j), (names_u.index(dense_partition("u", 7).terms[table[i, j]].name),),
             weight=float(rng.uniform(0.5, 1.0)))
        for i in range(7) for j in range(7)
    )
    system = FuzzySystem((a, b), (u,), rules, **kw)
    assert system.uses_strong_partitions
    x = rng.uniform(-1.2, 1.2, (12, 2))
    # Term spacing ≥ 0.15, slopes ≤ 7: trapezoid error on 100,001 points ≲ h²·Σ|slope jumps|/8 ≈ 1e-10; 1e-9.
    np.testing.assert_allclose(system.evaluate(x)[:, 0], _reference(system, x), atol=1e-9, rtol=0)
    np.testing.assert_array_equal(np.vstack([system.evaluate(r) for r in x]), system.evaluate(x))  # one kernel


def test_strong_path_policies_and_errors():
    inp = LinguisticVariable("x", (0.0, 10.0), (Term("a", TriMF((1.0, 2.0, 3.0))), Term("b", TriMF((2.0, 3.0, 4.0)))))
    out = uniform_partition("y", 3, (0.0, 4.0))
    rules = (Rule((0,), (0,)), Rule((1,), (2,)))
    system = FuzzySystem((inp,), (out,), rules)
    assert system.uses_strong_partitions
    with pytest.raises(NoRuleFiredError, match="batch index 1"):  # the checked path names the culprit
        system.evaluate([[2.5], [7.0]])
    assert FuzzySystem((inp,), (out,), rules, no_fire="midpoint").evaluate([7.0])[0] == 2.0
    assert FuzzySystem((inp,), (out,), rules, no_fire=-1.5).evaluate([[7.0]])[0, 0] == -1.5
    with pytest.raises(ValueError, match="input 'x' is not finite"):
        system.evaluate([np.inf])
    with pytest.raises(ValueError, match="shape"):
        system.evaluate([1.0, 2.0])
    # x = 2.5: a and b at 1/2 (min: clipped at 1/2): N on [0, 2] clipped and P on [2, 4] clipped, mirror images
    # about 2: centroid 2 (closed form).
    assert system.evaluate([2.5])[0] == pytest.approx(2.0, abs=1e-15)


def test_every_array_is_read_only():
    system = FuzzySystem((uniform_partition("a", 5), uniform_partition("b", 5)), (uniform_partition("u", 5),),
                         rules_from_table(diagonal_rule_table(5)))
    arrays = [v for v in system.compiled if isinstance(v, np.ndarray)]
    assert len(arrays) == 19
    for arr in arrays:
        with pytest.raises(ValueError, match="read-only"):
            arr.flat[0] = 1.0


@pytest.mark.parametrize("spacing", [1.0, 2.5])
def test_strong_piece_search_at_breakpoints(spacing):
    # The kernel finds an input's piece by a lookup table and a step or two; inputs on every breakpoint, one ulp
    # either side, and on the table's cell edges must land in the piece a plain search finds. The reference is
    # the independent trapezoid centroid (as above), so a wrong piece (wrong degrees) shows as a wrong output.
    a, b = dense_partition("a", 9, spacing=spacing), dense_partition("b", 5, spacing=spacing)
    system = FuzzySystem((a, b), (uniform_partition("u", 9),), rules_from_table(
        np.clip(np.add.outer(np.arange(9), 2 * np.arange(5)) - 4, 0, 8)))
    assert system.uses_strong_partitions
    peaks = np.array([t.mf.params[1] for t in a.terms])
    e0, e1 = a.terms[0].mf.params[0], a.terms[-1].mf.params[2]  # the outer feet: E spans [e0, e1] in 10 pieces
    edges = np.linspace(e0, e1, 8 * 10 + 1)  # the table's cell edges (8 cells per piece)
    edges = edges[(edges >= -1.0) & (edges <= 1.0)]  # (inputs are clipped to the range)
    xa = np.concatenate((peaks, np.nextafter(peaks, -2.0), np.nextafter(peaks, 2.0), edges))
    x = np.stack((xa, np.resize(np.linspace(-1.0, 1.0, 7), xa.size)), axis=1)
    # Slopes ≤ 1/min spacing (≈ 30 for spacing 2.5): the trapezoid on 100,001 points errs by ≲ 1e-8; 1e-7.
    np.testing.assert_allclose(system.evaluate(x)[:, 0], _reference(system, x), atol=1e-7, rtol=0)


def _gaps(draw_gaps: list[float]) -> np.ndarray:
    """Increasing positive centres ending at 1 from relative gaps (some vanishingly small: near-coincident terms)."""
    c = np.cumsum(draw_gaps)
    return c / c[-1]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([(1, 9), (2, 7), (2, 9)]),
       st.lists(st.one_of(st.floats(1e-9, 1e-6), st.floats(0.01, 1.0)), min_size=4, max_size=4),
       st.sampled_from([{}, {"aggregation": "sum"}, {"implication": "prod"}, {"defuzzification": "area_weighted"},
                        {"and_method": "prod", "no_fire": 0.25}, {"aggregation": "probor"}]),
       st.integers(0, 2**32 - 1))
def test_moving_outputs_is_the_built_system(shape, gaps, kw, seed):
    """MovingOutputs (a synthesis's objective) gives, bit for bit, what the template with the new output
    partition evaluates — at random inputs, at every input breakpoint and output centre, beyond the range — and
    None exactly where the closed form does not apply (probor) or the centres are no partition."""
    from stablefuzzy.fuzzy import partition_from_centres
    from stablefuzzy.fuzzy._moving import MovingOutputs

    n_in, n = shape
    h = n // 2
    ins = tuple(dense_partition(f"x{i}", n, (-1.0, 1.0), spacing=1.4) for i in range(n_in))
    rules = (rules_from_table(diagonal_rule_table(n)) if n_in == 2
             else tuple(Rule(antecedent=(k,), consequent=(k,)) for k in range(n)))
    template = FuzzySystem(ins, (uniform_partition("u", n),), rules, name="t", **kw)
    rng = np.random.default_rng(seed)
    peaks = np.array([t.mf.peak for t in ins[0].terms])
    edges = np.concatenate((peaks, [-1.3, 1.3, 0.0]))  # every breakpoint, and inputs that saturate
    x = np.concatenate((rng.uniform(-1.2, 1.2, (200, n_in)), rng.choice(edges, (60, n_in))))
    pos = _gaps(gaps[:h] if len(gaps) >= h else [*gaps, *([0.3] * (h - len(gaps)))])
    centres = np.concatenate((-pos[::-1], [0.0], pos))
    got = MovingOutputs(template, x)((centres,))
    built = template.with_outputs((partition_from_centres("u", centres, range=(-1.0, 1.0)),))
    if kw.get("aggregation") == "probor":
        assert got is None
    else:
        assert got is not None and got.dtype == np.float64
        assert np.array_equal(got, built.evaluate(x))
    moving = MovingOutputs(template, x)
    for bad in (centres[::-1], np.r_[centres[:-1], np.nan], centres[:1], np.r_[centres[:2], centres[1:]]):
        assert moving((bad,)) is None
    assert moving((centres, centres)) is None  # one array per output
