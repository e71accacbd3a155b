"""The API a newcomer sees (issue 9's acceptance snippet, run as written) and the one controller object."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest


@pytest.mark.slow  # the README's snippet end to end (13 s): the slow tier
def test_newcomer_snippet_runs_as_written() -> None:
    import stablefuzzy as sf

    unc = sf.ParameterUncertainty.load()
    smc = sf.SwitchingLaw.from_bounds(unc, sf.OperatingEnvelope(), lambda_=5.0, boundary_layer=0.4)
    fpd = sf.SteerController.for_plant(unc.nominal, law=sf.synthesize_fpd(smc).law,
                                       lambda_=5.0, speed=1.0, control_period=0.01)
    cert = sf.certify(fpd, against=smc)                  # the object that is simulated
    res = sf.simulate(unc.nominal, fpd, sf.default_reference(), t_final=12.0)
    print(cert.verdict, res.metrics()["rms_error_deg"])  # one line to a number
    assert cert.verdict == sf.Verdict.HOLDS == "holds" and cert.condition is sf.Condition.EQ14
    # K₁ by hand from the default box (docs/controllers.md): Σ W̄ψ̄ + δ = 52.09 N·m over ρ_min = 0.6058 (|u_s| ≤
    # 0.5 + 5·0.4 rad/s², Mω ≤ 7.5 times the linkage's shape, largest with its slope at the stops, plus its
    # Christoffel torque), plus the back-EMF mismatch over ρ, (0.8·100·0.052/0.39)·100·(0.1·0.0521)·1;
    # K₂ = ½·7.5·|h'|max·1/ρ_min. h from the four-bar (the plant runs its interpolant: within 1e-6 of its slope).
    from stablefuzzy.plant.steer_shape import vehicle_linkage

    link, rho = vehicle_linkage(unc.nominal.vehicle), 0.6057692307692308
    h_max, slope = link.steer_inertia(0.5)[0] / 5.0, link.steer_inertia_derivative(0.5)[0] / 5.0
    emf = (0.8 * 100 * 0.052 / 0.39) * 100 * (0.1 * 0.0521) * 1.0
    inertia = 2.5 * 7.5 * h_max + 0.5 * slope * 7.5
    assert smc.k1 == pytest.approx((4.0 + inertia + 0.1 + 4.5 + 22.5 + 2.0) / rho + emf, rel=1e-8)
    assert smc.k2 == pytest.approx(0.5 * 7.5 * slope / rho, rel=1e-6)
    # res.metrics() is the metrics module's RMS of the recorded steer error (trapezoid rule), in degrees.
    e = res.error[0, :, 1]
    trap = (np.sum(e * e) - 0.5 * (e[0] ** 2 + e[-1] ** 2)) * 0.01
    assert res.metrics()["rms_error_deg"] == pytest.approx(math.degrees(math.sqrt(trap / 12.0)), rel=1e-12)


def test_certify_accepts_the_controller_or_its_law_and_refuses_the_rest() -> None:
    import stablefuzzy as sf

    unc = sf.ParameterUncertainty.load()
    smc = sf.SwitchingLaw.from_bounds(unc, sf.OperatingEnvelope(), lambda_=5.0, boundary_layer=0.4)
    fsmc = sf.synthesize_fsmc(smc, domain=1.0)
    ctrl = sf.SteerController.for_plant(unc.nominal, law=fsmc.law, lambda_=5.0, speed=1.0)
    a, b = sf.certify(ctrl, against=smc), sf.certify(fsmc.law, against=smc)
    assert a == b and a.condition is sf.Condition.EQ12 and a.holds
    with pytest.raises(TypeError, match="no fuzzy stability condition"):
        sf.certify(smc, against=smc)
    with pytest.raises(TypeError, match="against"):
        sf.certify(ctrl, against=ctrl)  # type: ignore[arg-type]
    # the condition is the law's: asking another would label one proof with another equation (issue 24)
    with pytest.raises(sf.ParameterError, match="condition = eq14 for a FuzzySMCLaw, whose condition is eq12"):
        sf.certify(fsmc.law, against=smc, condition=sf.Condition.EQ14)
    assert sf.certify(fsmc.law, against=smc, condition="eq12") == a
    # Immutable: no field can be set, the domain is read-only; the certificate survives a pickle round trip.
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.verdict = sf.Verdict.VIOLATED  # type: ignore[misc]
    with pytest.raises(TypeError):
        a.domain["s_bar_max"] = 2.0  # type: ignore[index]
    import pickle

    assert pickle.loads(pickle.dumps(a)) == a


def test_laws_are_keyword_only_and_know_their_inputs() -> None:
    import stablefuzzy as sf

    with pytest.raises(TypeError):
        sf.SwitchingLaw(40.0, 0.0, 0.4)  # type: ignore[misc]
    law = sf.SwitchingLaw(k1=40.0, boundary_layer=0.4)
    assert law.n_inputs == 1 and law.k2 == 0.0
    with pytest.raises(sf.ParameterError, match="integral_gain"):
        unc = sf.ParameterUncertainty.load()
        sf.SteerController.for_plant(unc.nominal, law=law, lambda_=5.0, speed=1.0, integral_gain=1.0)


def test_suite_registry_is_the_one_list() -> None:
    import stablefuzzy as sf

    assert sf.CONTROLLER_NAMES == ("pi", "pd", "pid", "smc", "smc_ct", "fsmc", "fpd", "fpid")
    conditions = {n: r.condition for n, r in sf.RECIPES.items() if r.condition is not None}
    assert conditions == {"fsmc": "eq12", "fpd": "eq14", "fpid": "eq14"}
    with pytest.raises(sf.ParameterError, match="unknown controller 'fuzzy'"):
        sf.design_controllers(sf.ParameterUncertainty.load(), only=("fuzzy",))
