"""Stability certificates (eq. 12, eq. 14): planted faults, soundness against dense checks, the enclosure, the
excluded neighbourhood of the origin, the JSON form, and V̇ along trajectories."""

from __future__ import annotations

import dataclasses
import itertools
import json

import numpy as np
import pytest
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from _stability_designs import (
    FSMC_DOMAIN,
    ROUND,
    SMC,
    default_fpd_band,
    dense_fpd_grid,
    dense_s_bar,
    fpd_margins,
    fsmc_margins,
    synthesised_fpd,
    synthesised_fsmc,
)
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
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
    partition_from_centres,
    rules_from_table,
)
from stablefuzzy.stability import (
    Certificate,
    certify_fpd,
    certify_fsmc,
    enclose,
    lyapunov_rate_positive_fraction,
    samples_outside_layer,
)

PHI = SMC.boundary_layer


# ---------------------------------------------------------------------------------------------- helpers
def _centres(system: FuzzySystem) -> np.ndarray:
    return np.array([t.mf.peak for t in system.outputs[0].terms])


def _with_centres(system: FuzzySystem, centres: np.ndarray) -> tuple[FuzzySystem, set[int]]:
    """The system with its output rebuilt at ``centres`` (everything else kept) and the terms that changed."""
    out = system.outputs[0]
    new = partition_from_centres(out.name, centres, range=out.range, names=out.term_names)
    changed = {k for k in range(out.n_terms) if new.terms[k].mf.params != out.terms[k].mf.params}
    return dataclasses.replace(system, outputs=(new,)), changed


def _lowered(system: FuzzySystem, k: int) -> tuple[FuzzySystem, set[int]]:
    """Output centre k moved towards its inner neighbour (towards Z) by 10 % of the gap between them.

    Each triangle's feet sit at its neighbours' centres, so the terms k − 1, k, k + 1 change shape."""
    c = _centres(system)
    inner = k - 1 if k > c.size // 2 else k + 1
    c[k] -= 0.1 * (c[k] - c[inner])
    return _with_centres(system, c)


def _fires_changed(system: FuzzySystem, x: np.ndarray, changed: set[int]) -> bool:
    """True when some rule whose consequent is a changed term fires at the (normalised) input x."""
    w = system.firing_strengths(np.asarray(x, dtype=np.float64))
    return any(w[r] > 0 for r, rule in enumerate(system.rules) if rule.consequent[0] in changed)


def _scaled_fsmc(law: FuzzySMCLaw, factor: float) -> FuzzySMCLaw:
    return FuzzySMCLaw(system=law.system, input_scale=law.input_scale, output_scale=law.output_scale * factor)


def _scaled_fpd(law: FuzzyPDLaw, factor: float) -> FuzzyPDLaw:
    return FuzzyPDLaw(system=law.system, input_scale=law.input_scale, output_scale=law.output_scale * factor)


def _fsmc_dense_min(law: FuzzySMCLaw, cert: Certificate) -> float:
    """Least margin on 10⁶ points of the certified domain (plus the law's kink ±Φ and the input vertices)."""
    verts = law.system.compiled.in_p[0, : law.system.inputs[0].n_terms].ravel() * law.input_scale
    s = dense_s_bar(cert.domain["s_bar_min"], cert.domain["s_bar_max"], extra=(PHI, *np.abs(verts)))
    return float(fsmc_margins(SMC, law, s).min())


# ---------------------------------------------------------------------------------------------- planted faults
@pytest.fixture(scope="module")
def fsmc() -> FuzzySMCLaw:
    result = synthesised_fsmc(1.0)
    assert result.certificate.holds
    return result.law


@pytest.fixture(scope="module")
def fpd() -> FuzzyPDLaw:
    result = synthesised_fpd(9)
    assert result.certificate.holds
    return result.law


def test_rebuilding_the_output_keeps_the_design(fsmc: FuzzySMCLaw) -> None:
    system, changed = _with_centres(fsmc.system, _centres(fsmc.system))
    assert changed == set()  # the planted faults below change only what they say
    s = np.linspace(-FSMC_DOMAIN, FSMC_DOMAIN, 1001)
    np.testing.assert_array_equal(FuzzySMCLaw(system=system, input_scale=fsmc.input_scale,
        output_scale=fsmc.output_scale).torque(s), fsmc.torque(s))


@pytest.mark.parametrize("k", [0, 1, 2, 3, 5, 6, 7, 8])
def test_fsmc_lowered_centre_is_caught_inside_the_changed_region(fsmc: FuzzySMCLaw, k: int) -> None:
    system, changed = _lowered(fsmc.system, k)
    assert changed == {j for j in (k - 1, k, k + 1) if 0 <= j < 9}
    law = FuzzySMCLaw(system=system, input_scale=fsmc.input_scale, output_scale=fsmc.output_scale)
    cert = certify_fsmc(SMC, law, domain=FSMC_DOMAIN)
    dense = _fsmc_dense_min(law, cert)
    if dense < -ROUND:  # a real violation: the certificate must find it, at a point the change affects
        assert cert.verdict == "violated"
        (w,) = cert.witness
        assert fsmc_margins(SMC, law, np.array([w]))[0] < -ROUND  # the witness is a violation, re-evaluated
        assert cert.domain["s_bar_min"] <= abs(w) <= FSMC_DOMAIN
        assert _fires_changed(system, np.array([w / law.input_scale]), changed)
    else:  # no violation: the certificate proves it, with a lower bound the dense check does not contradict
        assert cert.verdict == "holds"
        assert cert.certified_lower_bound <= dense + ROUND


@pytest.mark.parametrize("k", [3, 5])
def test_fsmc_lowering_a_binding_centre_is_violated(fsmc: FuzzySMCLaw, k: int) -> None:
    # NS and PS border Z, the cell of the least margin (±Φ): their change must be caught (the acceptance case);
    # moving them shifts Z's foot, so Z's centroid leaves 0 and the torque takes the wrong sign next to s̄ = 0.
    system, changed = _lowered(fsmc.system, k)
    cert = certify_fsmc(SMC, FuzzySMCLaw(system=system, input_scale=fsmc.input_scale,
        output_scale=fsmc.output_scale), domain=FSMC_DOMAIN)
    assert cert.verdict == "violated"
    assert cert.min_margin < -1.0  # a sign error: τ_fuzzy/|τ_smc| < 0
    assert _fires_changed(system, np.array(cert.witness) / fsmc.input_scale, changed)


def test_fsmc_weaker_output_is_violated_and_stronger_holds(fsmc: FuzzySMCLaw) -> None:
    weak = _scaled_fsmc(fsmc, 0.9)
    cert = certify_fsmc(SMC, weak, domain=FSMC_DOMAIN)
    assert cert.verdict == "violated"
    (w,) = cert.witness
    # The design's margin is ≥ 0.05 everywhere (test_synthesis), so the weak one's is ≥ 0.9 × 1.05 − 1 = −0.055
    # (1e-9 for rounding): the witness lies between that least possible margin and 0.
    assert -0.055 - 1e-9 <= fsmc_margins(SMC, weak, np.array([w]))[0] < -ROUND
    strong = certify_fsmc(SMC, _scaled_fsmc(fsmc, 1.2), domain=FSMC_DOMAIN)
    assert strong.verdict == "holds"
    assert strong.certified_lower_bound >= 0.0
    assert strong.min_margin >= 1.2 * 1.05 - 1 - 1e-6  # r + 1 scales with the output (1e-6: synthesis tolerance)


def test_fpd_weaker_output_is_violated_and_stronger_holds(fpd: FuzzyPDLaw) -> None:
    weak = _scaled_fpd(fpd, 0.9)
    cert = certify_fpd(SMC, weak)
    assert cert.verdict == "violated" and cert.condition == "eq14"
    w = np.array(cert.witness)
    assert fpd_margins(SMC, weak, w[None, :])[0] < -ROUND
    assert abs(w.sum()) >= default_fpd_band(SMC, fpd) and np.all(np.abs(w) <= 1.0)
    strong = certify_fpd(SMC, _scaled_fpd(fpd, 1.2))
    assert strong.verdict == "holds"
    assert strong.certified_lower_bound >= 0.0


def test_fpd_lowered_centre_is_caught_inside_the_changed_region(fpd: FuzzyPDLaw) -> None:
    system, changed = _lowered(fpd.system, 5)  # PS, next to Z
    law = FuzzyPDLaw(system=system, input_scale=fpd.input_scale, output_scale=fpd.output_scale)
    cert = certify_fpd(SMC, law)
    assert cert.verdict == "violated"
    w = np.array(cert.witness)
    assert fpd_margins(SMC, law, w[None, :])[0] < -ROUND
    assert _fires_changed(system, w, changed)  # a rule with consequent Z, PS or PM fires there


# ---------------------------------------------------------------------------------------------- soundness
def _random_fsmc(n_terms: int, spacing: float, domain: float, inc_pos, inc_neg, factor: float) -> FuzzySMCLaw:
    """A fuzzy SMC with the given output increments (Z at 0) and output scale ``factor`` × the scale that makes
    the least ratio on a coarse grid exactly 1 (so factor < 1 violates, factor ≫ 1 holds, and near 1 it is
    up to the certificate)."""
    c = np.concatenate((-np.cumsum(inc_neg)[::-1], [0.0], np.cumsum(inc_pos)))
    c = c / np.abs(c).max()
    out = partition_from_centres("tau", c)
    inp = dense_partition("s_bar", n_terms, (-1.0, 1.0), spacing=spacing)
    rules = tuple(Rule(antecedent=(k,), consequent=(k,)) for k in range(n_terms))
    law = FuzzySMCLaw(system=FuzzySystem((inp,), (out,), rules, name="fsmc"), input_scale=domain, output_scale=1.0)
    verts = np.abs([p for term in inp.terms for p in term.mf.params]) * domain  # with the kink Φ: where dips are
    side = np.concatenate((np.geomspace(1e-6 * PHI, domain, 400), np.linspace(1e-6 * PHI, domain, 400), [PHI], verts))
    side = side[(side > 0) & (side <= domain)]
    r = fsmc_margins(SMC, law, np.concatenate((-side, side))) + 1.0
    unit = 1.0 / r.min() if r.min() > 0 else 1.0 / np.median(np.abs(r))
    return _scaled_fsmc(law, factor * unit)


@st.composite
def fsmc_designs(draw) -> FuzzySMCLaw:
    n_terms = draw(st.sampled_from([5, 7, 9]))
    half = n_terms // 2
    increments = st.lists(st.floats(0.05, 1.0), min_size=half, max_size=half)
    inc_pos = draw(increments)
    # Odd, or not: Z keeps its symmetric feet (else its centroid leaves 0 and every scale fails next to s̄ = 0,
    # a case of the deterministic set below), the other terms differ between the sides.
    inc_neg = inc_pos if draw(st.booleans()) else [inc_pos[0], *draw(increments)[1:]]
    return _random_fsmc(
        n_terms, draw(st.floats(1.0, 2.5)), draw(st.floats(1.2, 1.5)), inc_pos, inc_neg, draw(st.floats(0.7, 1.6))
    )


def _check_fsmc_certificate(law: FuzzySMCLaw) -> Certificate:
    domain = law.input_scale
    cert = certify_fsmc(SMC, law, domain=domain)
    if cert.verdict == "holds":
        assert cert.certified_lower_bound >= 0.0
        assert _fsmc_dense_min(law, cert) >= -ROUND  # never contradicted by a dense check
    elif cert.verdict == "violated":
        (w,) = cert.witness
        assert cert.domain["s_bar_min"] <= abs(w) <= domain
        assert fsmc_margins(SMC, law, np.array([w]))[0] < -ROUND  # a real counterexample
    return cert


@settings(max_examples=20)
@given(fsmc_designs())
@example(_random_fsmc(9, 1.0, 1.5, [0.4, 0.3, 0.2, 0.1], [0.4, 0.3, 0.2, 0.1], 1.3))  # always one odd, strong design
def test_fsmc_certificate_is_never_contradicted_by_a_dense_check(law: FuzzySMCLaw) -> None:
    event(_check_fsmc_certificate(law).verdict)  # --hypothesis-show-statistics shows the mix of verdicts


def _random_fpd(spacing: float, inc_pos, inc_neg, factor: float) -> FuzzyPDLaw:
    """A 7×7 Table-1 fuzzy PD, N_s = Φ / (first input peak) as the synthesis, scale calibrated as above."""
    c = np.concatenate((-np.cumsum(inc_neg)[::-1], [0.0], np.cumsum(inc_pos)))
    out = partition_from_centres("tau", c / np.abs(c).max())
    in1 = dense_partition("edot", 7, (-1.0, 1.0), spacing=spacing)
    in2 = dense_partition("e", 7, (-1.0, 1.0), spacing=spacing)
    system = FuzzySystem((in1, in2), (out,), rules_from_table(diagonal_rule_table(7)), name="fpd")
    law = FuzzyPDLaw(system=system, input_scale=PHI / in1.terms[4].mf.peak, output_scale=1.0)
    x = dense_fpd_grid(default_fpd_band(SMC, law), n=201)
    r = fpd_margins(SMC, law, x) + 1.0
    unit = 1.0 / r.min() if r.min() > 0 else 1.0 / np.median(np.abs(r))
    return _scaled_fpd(law, factor * unit)


@st.composite
def fpd_designs(draw) -> FuzzyPDLaw:
    increments = st.lists(st.floats(0.1, 1.0), min_size=3, max_size=3)
    inc_pos = draw(increments)
    inc_neg = inc_pos if draw(st.booleans()) else [inc_pos[0], *draw(increments)[1:]]
    return _random_fpd(draw(st.floats(1.0, 2.0)), inc_pos, inc_neg, draw(st.floats(0.8, 1.5)))


def _check_fpd_certificate(law: FuzzyPDLaw) -> Certificate:
    band = default_fpd_band(SMC, law)
    cert = certify_fpd(SMC, law, max_boxes=400_000)  # a smaller budget: an undecided verdict claims nothing
    if cert.verdict == "holds":
        assert cert.certified_lower_bound >= 0.0
        assert fpd_margins(SMC, law, dense_fpd_grid(band)).min() >= -ROUND  # 1000 × 1000, outside the band
    elif cert.verdict == "violated":
        w = np.array(cert.witness)
        assert abs(w.sum()) >= band
        assert fpd_margins(SMC, law, w[None, :])[0] < -ROUND
    return cert


@settings(max_examples=3)
@given(fpd_designs())
@example(_random_fpd(1.0, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 1.3))
def test_fpd_certificate_is_never_contradicted_by_a_dense_check(law: FuzzyPDLaw) -> None:
    event(_check_fpd_certificate(law).verdict)


@pytest.mark.parametrize(
    ("design", "verdict"),
    [
        (lambda: _random_fsmc(9, 1.0, 1.5, [0.4, 0.3, 0.2, 0.1], [0.4, 0.3, 0.2, 0.1], 1.3), "holds"),
        (lambda: _random_fsmc(9, 1.0, 1.5, [0.4, 0.3, 0.2, 0.1], [0.4, 0.3, 0.2, 0.1], 0.8), "violated"),
        (lambda: _random_fsmc(7, 2.0, 1.2, [0.2, 0.5, 0.3], [0.2, 0.5, 0.3], 0.95), "violated"),
        (lambda: _random_fsmc(5, 1.5, 1.3, [0.3, 0.7], [0.6, 0.4], 1.5), "violated"),  # Z off centre: wrong sign
        (lambda: _random_fpd(1.0, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 1.3), "holds"),
        (lambda: _random_fpd(1.5, [0.5, 0.3, 0.2], [0.5, 0.3, 0.2], 0.85), "violated"),
    ],
    ids=["fsmc-strong", "fsmc-weak", "fsmc-slightly-weak", "fsmc-asymmetric", "fpd-strong", "fpd-weak"],
)
def test_the_generators_produce_both_verdicts(design, verdict: str) -> None:
    # The property tests above only check "holds" against a dense check: here the same generators, at fixed
    # parameters, give designs of both kinds and the certificate decides each (the dense check agrees).
    law = design()
    cert = _check_fsmc_certificate(law) if isinstance(law, FuzzySMCLaw) else _check_fpd_certificate(law)
    assert cert.verdict == verdict


# ---------------------------------------------------------------------------------------------- enclosure
def _terms(draw, prefix: str, n: int, min_width: float) -> tuple[Term, ...]:
    terms = []
    for k in range(n):
        a = draw(st.floats(-1.5, 1.0))
        rise, top, fall = draw(st.floats(min_width, 1.0)), draw(st.floats(0.0, 0.5)), draw(st.floats(min_width, 1.0))
        if top < 0.1:
            mf = TriMF((a, a + rise, a + rise + fall))
        else:
            mf = TrapMF((a, a + rise, a + rise + top, a + rise + top + fall))
        terms.append(Term(f"{prefix}{k}", mf))
    return tuple(terms)


@st.composite
def random_systems(draw, min_width: float = 0.0) -> FuzzySystem:
    """Random one- or two-input, one- or two-output Mamdani systems: triangles and trapezoids (vertical edges
    when ``min_width`` is 0), AND/OR rules with NOT, don't-care and weights, every operator combination."""
    n_in, n_out = draw(st.integers(1, 2)), draw(st.integers(1, 2))
    inputs = tuple(
        LinguisticVariable(f"x{i}", (-1.0, 1.0), _terms(draw, f"a{i}_", draw(st.integers(2, 4)), min_width))
        for i in range(n_in)
    )
    outputs = tuple(
        LinguisticVariable(f"y{o}", (-1.0, 1.0), _terms(draw, f"b{o}_", 3, max(min_width, 0.05)))
        for o in range(n_out)
    )
    rules = []
    for _ in range(draw(st.integers(1, 6))):
        ant = [draw(st.one_of(st.none(), st.integers(0, v.n_terms - 1))) for v in inputs]
        if all(a is None for a in ant):
            ant[0] = 0
        con = [draw(st.integers(0, 2)) for _ in outputs]
        rules.append(
            Rule(
                antecedent=tuple(ant),
                consequent=tuple(con),
                negated=tuple(draw(st.booleans()) for _ in inputs),
                connective=draw(st.sampled_from(["and", "or"])),
                weight=draw(st.floats(0.1, 1.0)),
            )
        )
    return FuzzySystem(
        inputs,
        outputs,
        tuple(rules),
        and_method=draw(st.sampled_from(["min", "prod"])),
        or_method=draw(st.sampled_from(["max", "probor"])),
        implication=draw(st.sampled_from(["min", "prod"])),
        aggregation=draw(st.sampled_from(["max", "sum", "probor"])),
        no_fire="midpoint",
    )


@settings(max_examples=60)
@given(random_systems(), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_enclose_contains_every_point_of_the_box(system: FuzzySystem, seed: int, width: float) -> None:
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-1.3, 1.3, system.n_inputs)  # boxes may reach beyond the range (inputs are clipped)
    lo = centre - width / 2 * rng.uniform(0, 1, system.n_inputs)
    hi = centre + width / 2 * rng.uniform(0, 1, system.n_inputs)
    x = rng.uniform(lo, hi, (200, system.n_inputs))
    x = np.vstack((x, lo, hi))  # and two corners
    y = system.evaluate(x)
    b_lo, b_hi = enclose(system, lo[None, :], hi[None, :])
    # No tolerance: enclose already widens its bounds by 1e-12 of the output range for rounding.
    assert np.all(y >= b_lo) and np.all(y <= b_hi)


@settings(max_examples=60)
@given(random_systems(min_width=0.2), st.integers(0, 2**32 - 1))
def test_enclose_shrinks_to_the_value_on_small_boxes(system: FuzzySystem, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, (50, system.n_inputs))
    # Where the aggregated set is large the centroid is Lipschitz with a moderate constant: memberships have
    # slopes ≤ 1/0.2 = 5, so on a 1e-7 box the firing strengths move by ≤ 1e-6 and the bounds of A and M by
    # ~1e-6 × (rules × output width); with A ≥ 0.2 the centroid's enclosure is ≲ 1e-5 wide.
    moments = system.split_moments(system.firing_strengths(x))
    area = moments[:, :, 0] + moments[:, :, 2]
    x = x[(area >= 0.2).all(axis=1)]
    if x.size == 0:
        return
    y = system.evaluate(x)
    b_lo, b_hi = enclose(system, x - 5e-8, x + 5e-8)
    assert np.all(b_lo <= y) and np.all(y <= b_hi)
    assert np.all(y - b_lo <= 1e-5) and np.all(b_hi - y <= 1e-5)


@st.composite
def grid_systems(draw) -> FuzzySystem:
    """Random complete or partial AND grids (Table 1's kind: no NOT, no don't-care), rules in a random order, over
    overlapping terms (up to all of them active at once), every operator combination."""
    n_in, n_out = draw(st.integers(1, 2)), draw(st.integers(1, 2))
    inputs = tuple(LinguisticVariable(f"x{i}", (-1.0, 1.0), _terms(draw, f"a{i}_", draw(st.integers(2, 5)), 0.0))
                   for i in range(n_in))
    outputs = tuple(LinguisticVariable(f"y{o}", (-1.0, 1.0), _terms(draw, f"b{o}_", 3, 0.05)) for o in range(n_out))
    combos = list(itertools.product(*(range(v.n_terms) for v in inputs)))
    chosen = draw(st.lists(st.sampled_from(combos), min_size=1, max_size=len(combos), unique=True))
    rules = []
    for ant in chosen:
        con = [draw(st.one_of(st.none(), st.integers(0, 2))) for _ in outputs]
        con[0] = 0 if all(c is None for c in con) else con[0]
        rules.append(Rule(antecedent=ant, consequent=tuple(con), weight=draw(st.floats(0.1, 1.0))))
    return FuzzySystem(inputs, outputs, tuple(rules), and_method=draw(st.sampled_from(["min", "prod"])),
                       implication=draw(st.sampled_from(["min", "prod"])),
                       aggregation=draw(st.sampled_from(["max", "sum", "probor"])), no_fire="midpoint")


@settings(max_examples=60)
@given(grid_systems(), st.integers(0, 2**32 - 1), st.floats(0.0, 1.0))
def test_enclose_visits_only_the_grid_rules_that_may_fire(system: FuzzySystem, seed: int, width: float) -> None:
    """On a rule grid the enclosure visits only the combinations of terms non-zero on the box; it equals the
    enclosure of the same rules with one more rule (weight 0, NOT) that keeps the grid from being used, and
    contains every point of the box."""
    assert system.uses_rule_grid
    filler = Rule(antecedent=(0,) * system.n_inputs, consequent=(0,) * len(system.outputs),
                  negated=(True,) * system.n_inputs, weight=0.0)
    plain = dataclasses.replace(system, rules=(*system.rules, filler))
    assert not plain.uses_rule_grid
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-1.3, 1.3, (20, system.n_inputs))
    lo = centre - width / 2 * rng.uniform(0, 1, centre.shape)
    hi = centre + width / 2 * rng.uniform(0, 1, centre.shape)
    got, want = enclose(system, lo, hi), enclose(plain, lo, hi)
    for g, w in zip(got, want, strict=True):  # the sets' order may differ: rounding only
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-13)
    x = rng.uniform(lo[0], hi[0], (200, system.n_inputs))
    y = system.evaluate(x)
    assert np.all(y >= got[0][0]) and np.all(y <= got[1][0])


def test_enclose_rejects_curved_terms() -> None:
    inp = LinguisticVariable("x", (-1.0, 1.0), (Term("g", GaussMF((0.3, 0.0))),))
    out = LinguisticVariable("y", (-1.0, 1.0), (Term("t", TriMF((-1.0, 0.0, 1.0))),))
    system = FuzzySystem((inp,), (out,), (Rule(antecedent=(0,), consequent=(0,)),))
    with pytest.raises(ValueError, match="piecewise-linear"):
        enclose(system, np.zeros((1, 1)), np.ones((1, 1)))


# ---------------------------------------------------------------------------------------------- the origin
def test_fsmc_domain_reports_the_excluded_neighbourhood(fsmc: FuzzySMCLaw) -> None:
    cert = certify_fsmc(SMC, fsmc, domain=FSMC_DOMAIN)
    assert cert.domain["s_bar_min"] == 1e-6 * PHI  # the documented default, 1e-6 Φ
    assert cert.domain["s_bar_max"] == FSMC_DOMAIN
    assert "3e-07" in cert.domain["origin"]
    assert abs(cert.worst_point[0]) >= 1e-6 * PHI
    custom = certify_fsmc(SMC, fsmc, domain=FSMC_DOMAIN, origin_tol=0.01)
    assert custom.domain["s_bar_min"] == 0.01
    for bad in (0.0, -1.0, FSMC_DOMAIN):
        with pytest.raises(ValueError, match="origin_tol"):
            certify_fsmc(SMC, fsmc, domain=FSMC_DOMAIN, origin_tol=bad)


def test_fsmc_checks_exactly_outside_the_excluded_neighbourhood(fsmc: FuzzySMCLaw) -> None:
    # Against a law with a 30× thinner boundary layer the fuzzy SMC (made for Φ = 0.3) is too weak for
    # |s̄| < Φ, and identical to the original law (margin ≥ 0.05) for |s̄| ≥ Φ. Excluding |s̄| < 0.31 must
    # therefore certify it, and the default exclusion must find a witness inside |s̄| < Φ.
    sharp = SwitchingLaw(k1=SMC.k1, k2=SMC.k2, boundary_layer=0.01)
    violated = certify_fsmc(sharp, fsmc, domain=FSMC_DOMAIN)
    assert violated.verdict == "violated" and abs(violated.witness[0]) < PHI
    excluded = certify_fsmc(sharp, fsmc, domain=FSMC_DOMAIN, origin_tol=0.31)
    assert excluded.verdict == "holds" and excluded.domain["s_bar_min"] == 0.31


def test_fpd_domain_reports_the_excluded_band(fpd: FuzzyPDLaw) -> None:
    # too strong for the fuzzy PD near the anti-diagonal, as above
    sharp = SwitchingLaw(k1=SMC.k1, k2=SMC.k2, boundary_layer=0.01)
    cert = certify_fpd(sharp, fpd)
    band = 0.01 * 0.01 / fpd.input_scale  # the default, 1 % of this law's Φ, in ŝ
    assert cert.verdict == "violated"
    assert f"{band:.3g}" in cert.domain["origin"]
    assert cert.domain["x1"] == [-1.0, 1.0] and cert.domain["x2"] == [-1.0, 1.0]
    assert cert.domain["surface_scale_rad_per_s"] == fpd.input_scale
    assert band <= abs(sum(cert.witness)) < PHI / fpd.input_scale
    # A band covering |ŝ| < 1.05 Φ/N_s leaves only where both laws are saturated and the design holds. The
    # default box_tol is 1e-3 of the band; next to the design's input vertices (its output centres crowd at
    # ±1, so the centroid is steep there) boxes must shrink to ~1e-5, so keep the default band's box_tol.
    wide = 1.05 * PHI / fpd.input_scale
    excluded = certify_fpd(sharp, fpd, origin_tol=wide, box_tol=2.5e-6)
    assert excluded.verdict == "holds"
    assert f"{wide:.3g}" in excluded.domain["origin"]
    assert abs(sum(excluded.worst_point)) >= wide


# ---------------------------------------------------------------------------------------------- JSON form
def test_certificate_to_dict_is_json_with_the_issue_keys(fsmc: FuzzySMCLaw, fpd: FuzzyPDLaw) -> None:
    holds = certify_fsmc(SMC, fsmc, domain=FSMC_DOMAIN)
    violated = certify_fpd(SMC, _scaled_fpd(fpd, 0.9))
    for cert, condition in ((holds, "eq12"), (violated, "eq14")):
        d = json.loads(json.dumps(cert.to_dict()))
        assert {"condition", "holds", "min_margin", "worst_point", "domain", "method"} <= d.keys()
        assert d["condition"] == condition
        assert d["holds"] is cert.holds
        assert d["min_margin"] == cert.min_margin  # floats round-trip exactly through JSON (repr)
        assert d["worst_point"] == list(cert.worst_point)
        assert d["domain"] == json.loads(json.dumps(cert.domain))
        assert isinstance(d["method"], str) and d["method"]
    assert json.loads(json.dumps(violated.to_dict()))["witness"] == list(violated.witness)


# ---------------------------------------------------------------------------------------------- trajectories
def test_rate_fraction_counts_increases_outside_the_layer() -> None:
    t = np.linspace(0.0, 1.0, 101)  # 100 forward differences
    s = np.full((3, 101), 1.0)  # |s| = 1 > Φ = 0.3: outside
    v = np.empty((3, 101))
    v[0] = np.where(np.arange(101) <= 30, np.arange(101), 30 - 0.5 * (np.arange(101) - 30))  # up on 30 of 100
    v[1] = 2.0  # constant: V̇ = 0 is not > 0
    v[2] = np.exp(-t)  # decreasing
    np.testing.assert_array_equal(lyapunov_rate_positive_fraction(t, s, v, boundary_layer=PHI), [0.3, 0.0, 0.0])


def test_rate_fraction_excludes_samples_inside_the_layer() -> None:
    t = np.linspace(0.0, 1.0, 101)
    k = np.arange(101)
    s = np.where(k < 50, 0.1, -1.0)[None, :]  # inside the layer for k < 50, outside (negative side) after
    v = np.where(k < 60, k, 60 - (k - 60.0))[None, :].astype(float)  # increases for k < 60
    # Outside: k = 50 … 99 (50 forward differences), of which k = 50 … 59 increase: 10/50.
    np.testing.assert_array_equal(lyapunov_rate_positive_fraction(t, s, v, boundary_layer=PHI), [0.2])
    # Never outside (the last sample, without a forward difference, does not count either): nothing was
    # measured, so NaN (not a reassuring 0.0), and the count says why.
    s_in = np.where(k < 100, 0.1, 5.0)[None, :]
    np.testing.assert_array_equal(lyapunov_rate_positive_fraction(t, s_in, v, boundary_layer=PHI), [np.nan])
    np.testing.assert_array_equal(samples_outside_layer(t, s_in, v, boundary_layer=PHI), [0])
    np.testing.assert_array_equal(samples_outside_layer(t, s, v, boundary_layer=PHI), [50])


def test_rate_fraction_of_an_oscillating_sliding_variable() -> None:
    # s(t) = 1 + 0.5 sin(2πt) > Φ always, V = ½ m s² rises exactly while s rises: half of every period. Over
    # 4 periods sampled 1000 times per period the forward-difference count can be off by the samples where the
    # sign changes (2 per period, each ±1): |fraction − ½| ≤ 8 / 4000.
    t = np.linspace(0.0, 4.0, 4001)
    s = 1.0 + 0.5 * np.sin(2 * np.pi * t)
    v = 0.5 * 3.7 * s**2
    frac = lyapunov_rate_positive_fraction(t, s[None, :], v[None, :], boundary_layer=PHI)
    assert abs(frac[0] - 0.5) <= 8 / 4000


def test_rate_fraction_vector_sliding_variable_and_nonfinite_tail() -> None:
    t = np.linspace(0.0, 1.0, 11)  # 10 forward differences
    s = np.zeros((1, 11, 2))
    s[0, :5, 1] = 2.0  # k < 5: the second component is outside its layer; after that, both are inside
    v = np.abs(np.arange(11.0) - 5)[None, :]  # decreasing for k < 5, increasing inside the layer
    phi = np.array([PHI, 1.0])
    np.testing.assert_array_equal(lyapunov_rate_positive_fraction(t, s, v, boundary_layer=phi), [0.0])
    s[0, :, 0] = 1.0  # now the first component is outside everywhere
    v = np.where(np.arange(11) < 5, np.arange(11.0), np.nan)[None, :]  # diverged from k = 5: excluded
    # Counted: k = 0 … 3 (V[k+1] finite), all increasing.
    np.testing.assert_array_equal(lyapunov_rate_positive_fraction(t, s, v, boundary_layer=phi), [1.0])


@pytest.mark.parametrize(
    ("t", "s", "v", "phi"),
    [
        (np.array([0.0, 1.0, 1.0]), np.ones((1, 3)), np.ones((1, 3)), PHI),  # t not strictly increasing
        (np.array([0.0]), np.ones((1, 1)), np.ones((1, 1)), PHI),  # a single sample
        (np.linspace(0, 1, 3), np.ones((1, 4)), np.ones((1, 3)), PHI),  # s and V differ
        (np.linspace(0, 1, 3), np.ones((1, 3)), np.ones((1, 4)), PHI),  # V and t differ
        (np.linspace(0, 1, 3), np.ones((1, 3)), np.ones((1, 3)), 0.0),  # Φ = 0
        (np.linspace(0, 1, 3), np.ones((1, 3, 2)), np.ones((1, 3)), np.ones(3)),  # Φ per component, wrong size
    ],
)
def test_rate_fraction_rejects_bad_input(t, s, v, phi) -> None:
    with pytest.raises(ValueError, match="lyapunov_rate_positive_fraction"):
        lyapunov_rate_positive_fraction(t, s, v, boundary_layer=phi)
