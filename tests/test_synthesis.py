"""Synthesis SMC → stable fuzzy SMC → fuzzy PD: certified, with the requested margin, tight, odd, validated."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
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
from stablefuzzy.errors import ParameterError
from stablefuzzy.synthesis import synthesize_fpd, synthesize_fsmc

MARGIN = 0.05  # the synthesis' default requested margin
# The synthesis *proves* r ≥ margin on every certified box (issue 11), so a dense exact evaluation may fall
# below it only by the rounding of the closed-form centroid (≈1e-15), within the certificates' allowance ROUND.
MARGIN_TOL = ROUND


@pytest.mark.parametrize("spacing", [1.0, 1.5, 2.0])
def test_synthesised_fsmc_is_certified_with_the_requested_margin(spacing: float) -> None:
    result = synthesised_fsmc(spacing)
    cert = result.certificate
    assert cert.condition == "eq12"
    assert cert.verdict == "holds"
    assert cert.certified_lower_bound >= MARGIN and cert.domain["margin"] == MARGIN  # proven, not sampled
    assert cert.min_margin >= MARGIN - MARGIN_TOL
    s = dense_s_bar(cert.domain["s_bar_min"], FSMC_DOMAIN, extra=(SMC.boundary_layer,))
    r = fsmc_margins(SMC, result.law, s)
    assert r.min() >= MARGIN - MARGIN_TOL
    # Tightness is reported: the largest ratio beyond the first input peak, and its excess over 1 + margin.
    assert result.margin == MARGIN
    assert np.isfinite(result.max_ratio) and np.isfinite(result.slack)
    assert result.slack == pytest.approx(result.max_ratio - (1.0 + MARGIN), rel=1e-15, abs=1e-15)  # definition
    outer = np.abs(s) >= result.tight_from
    dense_max = float((r[outer] + 1.0).max())
    # max_ratio is measured on the synthesis grid (≈2.5k points), the dense grid is 400× finer: they agree to
    # 1e-3, the ratio's variation between neighbouring synthesis points.
    assert result.max_ratio == pytest.approx(dense_max, rel=1e-3)


@pytest.mark.parametrize("n_terms", [9, pytest.param(7, marks=pytest.mark.slow)])  # 7 × 7: one more synthesis
def test_synthesised_fpd_is_certified_with_the_requested_margin(n_terms: int) -> None:
    result = synthesised_fpd(n_terms)
    cert = result.certificate
    law = result.law
    assert cert.condition == "eq14"
    assert law.system.n_inputs == 2 and len(law.system.rules) == n_terms * n_terms  # a full Table-1 grid
    assert cert.verdict == "holds"
    assert cert.certified_lower_bound >= MARGIN and cert.domain["margin"] == MARGIN
    assert cert.min_margin >= MARGIN - MARGIN_TOL
    x = dense_fpd_grid(default_fpd_band(SMC, law))
    r = fpd_margins(SMC, law, x)
    assert r.min() >= MARGIN - MARGIN_TOL
    assert np.isfinite(result.max_ratio) and np.isfinite(result.slack)
    assert result.slack == pytest.approx(result.max_ratio - (1.0 + MARGIN), rel=1e-15, abs=1e-15)
    outer = np.abs(x.sum(axis=1)) >= result.tight_from
    dense_max = float((r[outer] + 1.0).max())
    # As for the fuzzy SMC, but the synthesis grid is 121² against the dense 1000²: agreement to 1 %.
    assert result.max_ratio == pytest.approx(dense_max, rel=1e-2)


@pytest.mark.parametrize("spacing", [1.0, 2.0])
def test_synthesised_fsmc_is_odd(spacing: float) -> None:
    law = synthesised_fsmc(spacing).law
    s = np.concatenate((np.geomspace(1e-3, FSMC_DOMAIN, 5000), np.linspace(1e-3, FSMC_DOMAIN, 5000)))
    tau = law.torque(s)
    # The design is symmetric by construction (centres −c, 0, c; mirrored inputs), so the exact centroid is odd
    # up to its rounding, ≈1e-16 of the output scale; 1e-12 relative (with |τ| ≥ 0.1 N·m here) is far above it.
    assert np.abs(tau).min() > 0.1
    np.testing.assert_allclose(-law.torque(-s), tau, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("n_terms", [9, pytest.param(7, marks=pytest.mark.slow)])  # 7 × 7: one more synthesis
def test_synthesised_fpd_is_odd(n_terms: int) -> None:
    law = synthesised_fpd(n_terms).law
    rng = np.random.default_rng(5)
    x = rng.uniform(-1.0, 1.0, (20_000, 2))
    x = x[np.abs(x.sum(axis=1)) >= 1e-3]
    tau = law.torque(x)
    # Odd to rounding as above; the 7-term partitions' centres (linspace thirds) are symmetric only to 1 ulp,
    # which moves the centroid by ~1e-16 relative. 1e-12 relative, with |τ| ≥ 0.1 N·m at |ŝ| ≥ 1e-3.
    assert np.abs(tau).min() > 0.1
    np.testing.assert_allclose(-law.torque(-x), tau, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_terms": 8}, "odd"),
        ({"n_terms": 1}, "odd"),
        ({"margin": -0.01}, "margin"),
        ({"margin": float("nan")}, "margin"),
    ],
)
def test_bad_arguments_raise_parameter_error(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        synthesize_fsmc(SMC, domain=FSMC_DOMAIN, **kwargs)
    with pytest.raises(ParameterError, match=match):
        synthesize_fpd(SMC, **kwargs)


def test_a_margin_the_law_does_not_have_is_refuted() -> None:
    """Planted fault: asking the certificate for more margin than the law has gives a witness below it."""
    from stablefuzzy.stability import certify_fsmc

    result = synthesised_fsmc(1.0)
    s = dense_s_bar(1e-6 * SMC.boundary_layer, FSMC_DOMAIN, extra=(SMC.boundary_layer,))
    dense_least = float(fsmc_margins(SMC, result.law, s).min())
    cert = certify_fsmc(SMC, result.law, domain=FSMC_DOMAIN, margin=2 * dense_least)
    assert cert.verdict == "violated" and cert.witness is not None
    assert fsmc_margins(SMC, result.law, np.array(cert.witness))[0] < 2 * dense_least


def test_the_margin_is_bounded_by_the_actuator() -> None:
    """(1 + margin)·K₁ above the torque capacity is refused; below it the margin's region is stated."""
    import dataclasses

    import stablefuzzy as sf
    from stablefuzzy.suite import DesignSpec, design_controllers

    unc = sf.ParameterUncertainty.load()
    m = unc.nominal.steer_motor
    k = m.efficiency * m.gear_ratio * m.torque_constant
    omega = DesignSpec().envelope.steer_rate_max
    # τ_cap by hand from the motor's data: current limit, or voltage minus back-EMF over R (actuation.py).
    cap = min(k * m.current_limit, k * (m.max_terminal_voltage - m.back_emf_constant * m.gear_ratio * omega)
              / m.resistance)
    suite = design_controllers(unc, DesignSpec(), only=("smc",))
    k1 = suite.gains["smc"].k1  # K₂ = 0 in the default envelope: τ_smc(Φ) = K₁
    with pytest.raises(ParameterError, match=r"design\.margin"):
        design_controllers(unc, dataclasses.replace(DesignSpec(), margin=cap / k1 - 1 + 1e-6), only=("fsmc",))
    region = design_controllers(unc, DesignSpec(), only=("fsmc",)).certificates["fsmc"].actuator_region
    assert region is not None and region["torque_capacity_nm"] == pytest.approx(cap, rel=1e-12)
    # Where the margin survives: (1 + margin)·τ_smc(s̄) ≤ τ_cap; with K₂ = 0 the whole plane once (1+m)K₁ ≤ τ_cap.
    assert region["margin_s_bar_limit_rad_per_s"] == float("inf") and 1.05 * k1 <= cap


def test_the_proof_loop_lifts_by_the_missing_factor_and_gives_up_with_a_named_error() -> None:
    """prove_margin on stand-in certificates: r scales as f·(1 + r) − 1 with the output scale, so one lift suffices."""
    from stablefuzzy.errors import SynthesisError
    from stablefuzzy.stability import Certificate
    from stablefuzzy.synthesis import prove_margin

    def cert(verdict: str, lower: float) -> Certificate:
        return Certificate(condition="eq12", verdict=verdict, min_margin=lower, worst_point=(0.0,),
                           certified_lower_bound=lower, witness=None, undecided_box=None, domain={}, method="",
                           n_boxes=0)

    seen: list[tuple[float, float]] = []

    def certify_at(scale: float, target: float) -> Certificate:  # a law whose least margin is 1.01·scale − 1
        seen.append((scale, target))
        return cert("holds", 1.01 * scale - 1.0)

    _law, c = prove_margin(lambda scale: scale, certify_at, 1.0, 0.05, "test")
    assert c.certified_lower_bound >= 0.05 and len(seen) == 2 and seen[1][1] == 0.05
    assert seen[1][0] == pytest.approx(1.05 / 1.01, rel=1e-8)  # (1 + m)/(1 + L), L = 0.01, and the 1e-9 overshoot
    with pytest.raises(SynthesisError, match=r"test: could not prove the margin 0\.05"):
        prove_margin(lambda scale: scale, lambda law, m: cert("undecided", 0.0), 1.0, 0.05, "test")


def test_a_three_term_law_cannot_be_proven_and_says_so() -> None:
    """With 3 terms the fuzzy SMC's ratio to the SMC collapses towards s̄ = 0 (the default suite's first design
    needs G = 4.7e6 N·m and still has r = −0.99 at s̄ = 5.9e-7 rad/s): the synthesis raises instead of
    returning a law."""
    from stablefuzzy.errors import SynthesisError

    with pytest.raises(SynthesisError, match="synthesize_fsmc: could not prove"):
        synthesize_fsmc(SMC, domain=FSMC_DOMAIN, n_terms=3)


def test_certify_proves_the_margin_the_law_was_designed_for() -> None:
    """A synthesised law carries its design margin; ``certify`` proves that target unless told otherwise (issue 21)."""
    import dataclasses

    from stablefuzzy.stability import certify

    result = synthesised_fsmc(1.0)
    assert result.law.design_margin == 0.05
    cert = certify(result.law, against=SMC)
    assert cert.domain["margin"] == 0.05 and cert.holds and cert.certified_lower_bound >= 0.05
    # A law without one (0) is proven to eq. (12) itself; an explicit margin overrides the law's.
    bare = certify(dataclasses.replace(result.law, design_margin=0.0), against=SMC)
    assert bare.domain["margin"] == 0.0 and bare.holds
    assert certify(result.law, against=SMC, margin=0.0).domain["margin"] == 0.0


@pytest.mark.parametrize("spacing", [1.0, 2.0])
def test_the_lifted_law_is_proven_by_the_boxes_of_its_first_certificate(spacing: float) -> None:
    """prove_margin maps the r ≥ 0 certificate to the lifted law (Certificate.scaled) instead of a second branch
    and bound. Certified afresh, the lifted law gives the same verdict, proven bound and boxes, and a dense
    evaluation never falls below the mapped bound; a factor that would not reach the margin is refused."""
    from stablefuzzy.stability import certify_fsmc

    result = synthesised_fsmc(spacing)
    mapped = result.certificate
    fresh = certify_fsmc(SMC, result.law, domain=FSMC_DOMAIN, margin=MARGIN)
    assert "output scale ×" in mapped.method and fresh.holds
    assert (mapped.verdict, mapped.n_boxes, mapped.domain["margin"]) == (fresh.verdict, fresh.n_boxes, MARGIN)
    assert mapped.certified_lower_bound == pytest.approx(fresh.certified_lower_bound, rel=1e-12)
    assert mapped.min_margin == pytest.approx(fresh.min_margin, rel=1e-12)
    s = dense_s_bar(mapped.domain["s_bar_min"], FSMC_DOMAIN, extra=(SMC.boundary_layer,))
    assert fsmc_margins(SMC, result.law, s).min() >= mapped.certified_lower_bound - MARGIN_TOL
    with pytest.raises(ValueError, match="does not prove"):
        mapped.scaled(1.0, margin=2 * mapped.certified_lower_bound + 1.0)


@given(gaps=st.lists(st.floats(0.05, 1.0), min_size=2, max_size=5), spacing=st.floats(0.6, 2.5),
       scale=st.floats(1.0, 300.0))
@settings(max_examples=25, deadline=None)
def test_the_laws_built_from_their_parts_are_the_laws_built_from_scratch(gaps: list[float], spacing: float,
                                                                         scale: float) -> None:
    """fsmc_law and fpd_law reuse one template's inputs and rules (FuzzySystem.with_outputs); each equals the
    system assembled here directly from the partitions and the rule lists, and evaluates to the same bits."""
    from stablefuzzy.fuzzy import FuzzySystem, Rule, dense_partition, diagonal_rule_table, partition_from_centres
    from stablefuzzy.fuzzy.rules import rules_from_table
    from stablefuzzy.synthesis import fpd_law, fsmc_law

    c_pos = np.cumsum(gaps) / np.sum(gaps)
    n = 2 * c_pos.size + 1
    law1, law2 = (fsmc_law(c_pos, spacing=spacing, input_scale=1.5, output_scale=scale),
                  fpd_law(c_pos, spacing=spacing, input_scale=0.3, output_scale=scale))
    names = law1.system.inputs[0].term_labels
    out = partition_from_centres("tau", np.concatenate((-c_pos[::-1], [0.0], c_pos)), range=(-1.0, 1.0), names=names)
    fsmc = FuzzySystem((dense_partition("s_bar", n, (-1.0, 1.0), spacing=spacing, names=names),), (out,),
                       tuple(Rule(antecedent=(k,), consequent=(k,)) for k in range(n)), name="fsmc")
    fpd = FuzzySystem(tuple(dense_partition(v, n, (-1.0, 1.0), spacing=spacing, names=names) for v in ("edot", "e")),
                      (out,), rules_from_table(diagonal_rule_table(n)), name="fpd")
    assert law1.system == fsmc and law2.system == fpd
    x = np.linspace(-1.0, 1.0, 41)
    np.testing.assert_array_equal(law1.system.evaluate(x[:, None]), fsmc.evaluate(x[:, None]))
    xy = np.stack(np.meshgrid(x, x), axis=-1).reshape(-1, 2)
    np.testing.assert_array_equal(law2.system.evaluate(xy), fpd.evaluate(xy))


@pytest.mark.parametrize("kind", ["fsmc", "fpd"])
def test_a_shape_optimisation_shared_across_margins_is_the_one_a_fresh_process_runs(kind: str) -> None:
    """The design grid's laws that differ only in margin (or first target) share one shape optimisation per
    process (its objective reads neither): each synthesis is the one computed with that memo empty."""
    from stablefuzzy import synthesis

    memo = synthesis._fsmc_shape if kind == "fsmc" else synthesis._fpd_shape

    def design(margin: float, first: float):
        if kind == "fsmc":
            return synthesize_fsmc(SMC, domain=FSMC_DOMAIN, margin=margin, first_target=first, max_evaluations=120)
        return synthesize_fpd(SMC, margin=margin, max_evaluations=150)

    memo.cache_clear()
    design(0.05, 0.1)
    shared = design(0.02, 1.0)
    assert memo.cache_info().hits == 1
    memo.cache_clear()
    fresh = design(0.02, 1.0)
    assert repr(shared) == repr(fresh)
    assert shared.law.design_margin == 0.02 and shared.certificate.certified_lower_bound >= 0.02
