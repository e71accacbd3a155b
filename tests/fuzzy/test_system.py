"""FuzzySystem: exact centroid against independent integration, closed forms, properties, policies."""

import unittest.mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stablefuzzy.errors import NoRuleFiredError, ParameterError
from stablefuzzy.fuzzy import (
    FuzzySystem,
    GaussMF,
    LinguisticVariable,
    Rule,
    Term,
    TrapMF,
    TriMF,
    dense_partition,
    diagonal_rule_table,
    inference,
    rules_from_table,
    uniform_partition,
)
from stablefuzzy.fuzzy._chunks import PARALLEL_THRESHOLD, run_rows


def table1_fpd(n: int = 9, **kw) -> FuzzySystem:
    return FuzzySystem(
        (uniform_partition("edot", n), uniform_partition("e", n)),
        (uniform_partition("u", n),),
        rules_from_table(diagonal_rule_table(n)),
        name="fpd",
        **kw,
    )


def trapezoid_reference(system: FuzzySystem, x: np.ndarray, n: int) -> np.ndarray:
    """Independent centroid: NumPy aggregate on n points, composite trapezoid rule, chunked."""
    xc = system.clip_inputs(np.atleast_2d(x))
    out = np.empty((xc.shape[0], system.n_outputs))
    agg = "sum" if system.defuzzification == "area_weighted" else None
    for o, var in enumerate(system.outputs):
        y = np.linspace(*var.range, n)
        for s in range(0, xc.shape[0], 4):
            w = inference.firing_strengths(system, xc[s : s + 4])
            mu = inference.aggregate(system, w, o, y, aggregation=agg)
            with np.errstate(invalid="ignore"):  # nothing fired: NaN, excluded by the callers
                out[s : s + 4, o] = np.trapezoid(mu * y, y, axis=1) / np.trapezoid(mu, y, axis=1)
    return out


def test_table1_closed_forms():
    fpd = table1_fpd()
    assert fpd.is_exact and fpd.uses_rule_grid
    # Only Z fires at the origin: a symmetric triangle, centroid exactly 0.
    assert abs(fpd.evaluate([0.0, 0.0])[0]) <= 1e-15
    # Only PVL fires at (1, 1): the half triangle [0.75, 1] inside the range, centroid 1 - 0.25/3.
    assert abs(fpd.evaluate([1.0, 1.0])[0] - (1 - 0.25 / 3)) <= 1e-15
    assert abs(fpd.evaluate([-1.0, -1.0])[0] + (1 - 0.25 / 3)) <= 1e-15
    # Clipping: inputs beyond the range give the saturated value.
    assert fpd.evaluate([5.0, 7.0])[0] == fpd.evaluate([1.0, 1.0])[0]


@pytest.mark.slow  # a million-point reference integration
def test_table1_against_million_point_integration():
    fpd = table1_fpd()
    rng = np.random.default_rng(1)
    x = np.vstack([rng.uniform(-1.1, 1.1, (10, 2)), [[0.1, 0.05], [0.125, -0.3], [-0.9, 0.4]]])
    ref = trapezoid_reference(fpd, x, 1_000_001)
    # Trapezoid error on a piecewise-linear aggregate: O(h² · slope jumps) ≈ 1e-12 · 16 kinks ≪ 1e-9.
    np.testing.assert_allclose(fpd.evaluate(x), ref, atol=1e-9, rtol=0)


def test_odd_symmetry_on_grid():
    fpd = table1_fpd()
    g = np.linspace(-1.2, 1.2, 97)
    x = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    # Mirrored breakpoints, summed in mirrored order: rounding differences only (≈ 1e-16).
    assert np.abs(fpd.evaluate(x) + fpd.evaluate(-x)).max() <= 1e-15


@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=1, max_size=30), st.sampled_from([1.0, 1.7]))
def test_properties_range_odd_batch_equals_loop(points, spacing):
    n = 9
    parts = [dense_partition(name, n, spacing=spacing) for name in ("edot", "e", "u")]
    fpd = FuzzySystem(tuple(parts[:2]), (parts[2],), rules_from_table(diagonal_rule_table(n)))
    x = np.array(points)
    y = fpd.evaluate(x)
    assert np.all((y >= -1.0) & (y <= 1.0))
    assert np.abs(y + fpd.evaluate(-x)).max() <= 1e-15
    loop = np.array([fpd.evaluate(row) for row in x])
    np.testing.assert_array_equal(y, loop)  # the same kernel per row: bit-identical


def _overlapping_fpd() -> FuzzySystem:
    """Table 1 on wider triangles (not a strong partition): the general piecewise-linear kernel."""
    centres = np.linspace(-1.0, 1.0, 9)
    wide = tuple(LinguisticVariable(n, (-1.0, 1.0), tuple(Term(f"t{i}", TriMF((c - 0.4, c, c + 0.4)))
                                                         for i, c in enumerate(centres))) for n in "ab")
    return FuzzySystem(wide, (uniform_partition("u", 9),), rules_from_table(diagonal_rule_table(9)))


@pytest.mark.parametrize("make", [table1_fpd, _overlapping_fpd], ids=["strong", "general"])
@pytest.mark.parametrize("threads", [2, 3])
def test_threaded_batch_equals_row_by_row(make, threads):
    """Above the threshold the rows run on threads (:mod:`stablefuzzy.fuzzy._chunks`): the same bytes."""
    system = make()
    assert system.uses_strong_partitions == (make is table1_fpd)
    x = np.random.default_rng(2).uniform(-1, 1, (PARALLEL_THRESHOLD + 1001, 2))
    with unittest.mock.patch("numba.get_num_threads", return_value=threads):
        big = system.evaluate(x)
    small = np.vstack([system.evaluate(x[k : k + 1000]) for k in range(0, x.shape[0], 1000)])
    np.testing.assert_array_equal(big, small)


@settings(max_examples=60, deadline=None)
@given(batch=st.integers(0, 3 * PARALLEL_THRESHOLD), threads=st.integers(1, 9))
def test_run_rows_visits_every_row_once(batch, threads):
    seen = np.zeros(batch, dtype=np.int64)

    def rows(start, stop):
        seen[start:stop] += 1
        return 1 if start <= 7 < stop else 0  # the status of the chunk holding row 7

    with unittest.mock.patch("numba.get_num_threads", return_value=threads):
        status = run_rows(rows, batch)
    assert np.all(seen == 1)
    assert status == (1 if batch > 7 else 0)


def _random_pl_variable(rng, name, n_terms, lo=-1.0, hi=1.0):
    terms = []
    for k in range(n_terms):
        c = rng.uniform(lo, hi)
        w1, w2, flat = rng.uniform(0.05, 0.8, 3)
        if rng.random() < 0.5:
            mf = TriMF((c - w1, c, c + w2))
        else:
            mf = TrapMF((c - w1, c, c + 0.3 * flat, c + 0.3 * flat + w2))
        terms.append(Term(f"t{k}", mf))
    return LinguisticVariable(name, (lo, hi), tuple(terms))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(
    ("and_m", "or_m", "imp", "agg", "defuzz"),
    [
        ("min", "max", "min", "max", "centroid"),
        ("prod", "probor", "prod", "max", "centroid"),
        ("min", "max", "min", "sum", "centroid"),
        ("prod", "max", "prod", "sum", "centroid"),
        ("min", "probor", "min", "probor", "centroid"),
        ("min", "max", "min", "max", "area_weighted"),
    ],
)
def test_random_systems_exact_against_integration(seed, and_m, or_m, imp, agg, defuzz):
    rng = np.random.default_rng(seed)
    inputs = (_random_pl_variable(rng, "a", 4), _random_pl_variable(rng, "b", 3))
    outputs = (_random_pl_variable(rng, "y", 5, -2.0, 3.0), _random_pl_variable(rng, "z", 3))
    rules = []
    for _ in range(10):
        ant = tuple(None if rng.random() < 0.15 else int(rng.integers(n)) for n in (4, 3))
        if all(a is None for a in ant):
            ant = (0, None)
        rules.append(
            Rule(
                antecedent=ant,
                consequent=(int(rng.integers(5)), None if rng.random() < 0.2 else int(rng.integers(3))),
                negated=tuple(bool(rng.random() < 0.2) for _ in ant),
                connective="or" if rng.random() < 0.3 else "and",
                weight=float(rng.uniform(0.3, 1.0)),
            )
        )
    system = FuzzySystem(
        inputs,
        outputs,
        tuple(rules),
        and_method=and_m,
        or_method=or_m,
        implication=imp,
        aggregation=agg,
        defuzzification=defuzz,
        no_fire="midpoint",
    )
    assert system.is_exact
    x = rng.uniform(-1.2, 1.2, (12, 2))
    ours = system.evaluate(x)
    ref = trapezoid_reference(system, x, 400_001)
    fired = np.isfinite(ref)
    # Slopes ≤ 1/0.05 = 20: trapezoid error ≲ h²·Σ|slope jumps|/12 ≈ 2e-10; 1e-8 leaves margin.
    np.testing.assert_allclose(ours[fired], ref[fired], atol=1e-8, rtol=0)


def test_curved_terms_use_quadrature_to_tolerance():
    var_in = LinguisticVariable("x", (0.0, 10.0), (Term("lo", GaussMF((2.0, 0.0))), Term("hi", GaussMF((2.0, 10.0)))))
    var_out = LinguisticVariable("y", (0.0, 1.0), (Term("a", GaussMF((0.1, 0.2))), Term("b", GaussMF((0.15, 0.8)))))
    system = FuzzySystem((var_in,), (var_out,), (Rule((0,), (0,)), Rule((1,), (1,))))
    assert not system.is_exact
    x = np.linspace(0, 10, 7)[:, None]
    ref = trapezoid_reference(system, x, 1_000_001)
    # quad_tol 1e-12 of the range; the trapezoid reference is good to ≈1e-12 here (smooth but kinked at clips).
    np.testing.assert_allclose(system.evaluate(x), ref, atol=1e-10, rtol=0)


def test_gaussian_inputs_with_linear_outputs_stay_exact():
    var_in = LinguisticVariable("x", (0.0, 10.0), (Term("lo", GaussMF((2.0, 0.0))), Term("hi", GaussMF((2.0, 10.0)))))
    system = FuzzySystem((var_in,), (uniform_partition("y", 3),), (Rule((0,), (0,)), Rule((1,), (2,))))
    assert system.is_exact and not system.uses_rule_grid
    x = np.linspace(0, 10, 9)[:, None]
    np.testing.assert_allclose(system.evaluate(x), trapezoid_reference(system, x, 1_000_001), atol=1e-9)


def test_sampled_centroid_matches_matlab_formula():
    fpd = table1_fpd()
    x = np.array([[0.3, -0.1], [0.9, 0.2]])
    y = np.linspace(-1, 1, 101)
    w = inference.firing_strengths(fpd, x)
    mu = inference.aggregate(fpd, w, 0, y)
    np.testing.assert_allclose(fpd.evaluate(x, resolution=101)[:, 0], mu @ y / mu.sum(axis=1), rtol=1e-14)


def test_sampled_defuzzifiers_closed_forms():
    # One rule firing a symmetric triangle fully: bisector = mom = peak; som / lom by magnitude.
    out = LinguisticVariable(
        "y", (-1.0, 1.0), (Term("t", TriMF((-0.2, 0.4, 1.0))), Term("p", TrapMF((-0.9, -0.5, 0.3, 0.6))))
    )
    inp = uniform_partition("x", 3)

    def make(method):
        return FuzzySystem((inp,), (out,), (Rule((1,), (0,)), Rule((2,), (1,))), defuzzification=method)

    assert make("bisector").evaluate([0.0], resolution=60001)[0] == pytest.approx(0.4, abs=1e-4)
    assert make("mom").evaluate([0.0], resolution=60001)[0] == pytest.approx(0.4, abs=1e-4)
    # Only the plateau rule: maximisers [-0.5, 0.3]; som is the smallest in magnitude (0), lom -0.5, mom -0.1.
    assert make("som").evaluate([1.0], resolution=20001)[0] == pytest.approx(0.0, abs=1e-4)
    assert make("lom").evaluate([1.0], resolution=20001)[0] == pytest.approx(-0.5, abs=1e-4)
    assert make("mom").evaluate([1.0], resolution=20001)[0] == pytest.approx(-0.1, abs=1e-4)


def test_no_fire_policies():
    inp = LinguisticVariable("x", (0.0, 10.0), (Term("low", TriMF((0.0, 1.0, 2.0))),))
    out = uniform_partition("y", 3, (0.0, 4.0))
    rules = (Rule((0,), (2,)),)
    with pytest.raises(NoRuleFiredError, match=r"no rule fired.*batch index 1"):
        FuzzySystem((inp,), (out,), rules).evaluate([[1.0], [5.0]])
    assert FuzzySystem((inp,), (out,), rules, no_fire="midpoint").evaluate([5.0])[0] == 2.0
    assert FuzzySystem((inp,), (out,), rules, no_fire=-7.5).evaluate([5.0])[0] == -7.5


def test_bad_inputs_name_the_culprit():
    fpd = table1_fpd()
    with pytest.raises(ValueError, match="input 'e' is not finite"):
        fpd.evaluate([[0.0, 0.0], [0.1, np.nan]])
    with pytest.raises(ValueError, match="shape"):
        fpd.evaluate([0.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="rule 1: input 'edot' has 9 terms, rule names 10"):
        FuzzySystem(fpd.inputs, fpd.outputs, (Rule((9, 0), (0,)),))
    with pytest.raises(ParameterError, match="aggregation"):
        table1_fpd(aggregation="mean")
    with pytest.raises(TypeError):
        table1_fpd(colour="red")


def test_firing_strengths_and_aggregate_introspection():
    fpd = table1_fpd()
    w = fpd.firing_strengths([0.1, 0.05])
    assert w.shape == (81,)
    assert np.count_nonzero(w) == 4  # two active terms per input
    # edot = 0.1: Z 0.6, PS 0.4; e = 0.05: Z 0.8, PS 0.2 (min inference).
    assert sorted(w[w > 0].round(12)) == [0.2, 0.2, 0.4, 0.6]
    y, mu = fpd.aggregated_output([0.1, 0.05], resolution=2001)
    assert y.shape == mu.shape == (2001,) and mu.max() == pytest.approx(0.6, abs=1e-12)



@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.02, 0.98), min_size=2, max_size=2, unique=True),
       st.sampled_from(["centroid", "area_weighted", "mom", "bisector"]), st.sampled_from(["max", "sum", "probor"]),
       st.sampled_from(["min", "prod"]))
def test_with_outputs_is_the_full_construction(inner, defuzz, agg, imp):
    """with_outputs (the synthesis's path: only the outputs checked and compiled) gives the system the constructor
    builds from the same fields: equal, every compiled array and flag the same, on the exact and the sampled
    paths; another term count takes the constructor's path; a bad output is refused as the constructor does."""
    from stablefuzzy.fuzzy import Constant, partition_from_centres

    kw = dict(name="fpd", defuzzification=defuzz, aggregation=agg, implication=imp)
    template = table1_fpd(7, defuzzification=defuzz, aggregation=agg, implication=imp)
    pos = np.r_[np.sort(inner), 1.0]
    out = partition_from_centres("u", np.concatenate((-pos[::-1], [0.0], pos)), range=(-1.0, 1.0))
    fast = template.with_outputs((out,))
    full = FuzzySystem(template.inputs, (out,), template.rules, **kw)
    assert fast == full
    def same(a, b) -> bool:
        if isinstance(a, np.ndarray):
            return np.array_equal(a, b) and a.dtype == b.dtype
        if isinstance(a, tuple) and a and isinstance(a[-1], np.ndarray):  # the closed form's input part
            return type(a) is type(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        return a == b

    for name, a in full.compiled._asdict().items():
        assert same(a, getattr(fast.compiled, name)), name
    x = np.random.default_rng(0).uniform(-1.2, 1.2, (50, 2))
    assert np.array_equal(fast.evaluate(x), full.evaluate(x))
    fewer = uniform_partition("u", 5)  # the rules name 7 output terms
    sugeno = LinguisticVariable("u", (-1.0, 1.0), tuple(Term(f"t{k}", Constant((0.1 * k,))) for k in range(7)))
    for bad, message in ((fewer, "has 5 terms, rule names 6"), (sugeno, "not allowed in a mamdani system")):
        with pytest.raises(ParameterError, match=message):
            template.with_outputs((bad,))
        with pytest.raises(ParameterError, match=message):
            FuzzySystem(template.inputs, (bad,), template.rules, **kw)
