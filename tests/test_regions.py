"""The eq. (12)/(14) certificates' regions in physical units (issue 11): bounds from the design's closed forms,
the fraction of planted samples inside them counted by hand."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.stability import region_fraction
from stablefuzzy.suite import DesignSpec

UNC = sf.ParameterUncertainty.load()
SPEC = DesignSpec()


def _rows(cert) -> list[tuple[dict[str, float], float]]:
    return [(dict(r["coefficients"]), r["bound"]) for r in cert.region["constraints"]]


def test_fpd_region_is_the_normalised_box_in_radians(suite) -> None:
    """N_s = Φ / (first positive input peak) (synthesis default): |λe| ≤ N_s and |ė| ≤ N_s."""
    law = suite.syntheses["fpd"].law
    peak = min(t.mf.peak for t in law.system.inputs[0].terms if t.mf.peak > 0)
    ns = SPEC.boundary_layer / peak
    cert = suite.certificates["fpd"]
    rows = _rows(cert)
    assert rows[0] == ({"e": SPEC.lambda_}, pytest.approx(ns, rel=1e-12))
    assert rows[1] == ({"edot": 1.0}, pytest.approx(ns, rel=1e-12))
    # K₁ below the 104 N·m capacity (current limit): no actuator row (the whole plane is deliverable).
    assert len(rows) == 2 and cert.actuator_region["s_bar_limit_rad_per_s"] == np.inf
    assert "lag" in " ".join(cert.region["assumptions"]) and "rate governor" in " ".join(cert.region["assumptions"])
    assert cert.region["assumed"]["electrical_time_constant_s"] == pytest.approx(
        UNC.nominal.steer_motor.inductance / UNC.nominal.steer_motor.resistance, rel=1e-12)


def test_fpid_region_names_its_integral_input(suite) -> None:
    cert = suite.certificates["fpid"]
    rows = _rows(cert)
    assert rows[1][0] == {"edot": 1.0, "integral_e": SPEC.integral_gain * SPEC.lambda_}
    assert "∫e" in cert.region["text"]


def test_fsmc_region_is_its_input_domain(suite) -> None:
    cert = suite.certificates["fsmc"]
    law = suite.syntheses["fsmc"].law
    assert _rows(cert)[0] == ({"e": SPEC.lambda_, "edot": 1.0}, pytest.approx(law.input_scale, rel=1e-12))


def test_region_fraction_counts_planted_samples(suite) -> None:
    """Samples on known sides of |λe| ≤ N_s, |ė| ≤ N_s (the fuzzy PD's region): 3 of 6 inside."""
    cert = suite.certificates["fpd"]
    ns, lam = cert.region["constraints"][0]["bound"], SPEC.lambda_
    e = np.array([0.0, 0.99 * ns / lam, 1.01 * ns / lam, 0.0, 0.0, np.nan])
    edot = np.array([0.0, 0.0, 0.0, 0.99 * ns, -1.01 * ns, 0.0])
    rec = np.zeros((1, e.size, 2))

    def steer(values: np.ndarray) -> np.ndarray:
        out = rec.copy()
        out[0, :, 1] = values
        return out

    fake = SimpleNamespace(error=steer(e), sliding=steer(-(edot + lam * e)), current=steer(np.zeros_like(e)))
    # 5 finite samples: the origin, 0.99 N_s/λ and 0.99 N_s are inside, the two beyond are not.
    np.testing.assert_allclose(region_fraction(fake, cert), [3 / 5])


def test_region_fraction_refuses_what_has_no_region(suite) -> None:
    bare = dataclasses.replace(suite.certificates["fpd"], region=None)
    fake = SimpleNamespace(error=np.zeros((1, 2, 2)), sliding=np.zeros((1, 2, 2)), current=np.zeros((1, 2, 2)))
    with pytest.raises(ValueError, match="no region"):
        region_fraction(fake, bare)


def test_typed_regions_are_the_certificates_own_and_judge_like_their_dicts(suite, sampled) -> None:
    """Each certificate builds its own kind of region (eq. (12)/(14): a polytope; Theorem S: S1's ellipsoid or
    S2's box, as its method says), whose dict is the certificate's unchanged; and on random states the
    polytope's membership is recomputed here from the constraints, the ellipsoid's from P and c_max."""
    import numpy as np

    from stablefuzzy.stability.region import BoxRegion, EllipsoidRegion, PolytopeRegion

    rng = np.random.default_rng(3)
    e, edot, cur = (rng.uniform(-a, a, (2, 400)) for a in (0.2, 1.0, 30.0))
    for name, cert in suite.certificates.items():
        region = cert.typed_region()
        assert isinstance(region, PolytopeRegion) and region.to_dict() == dict(cert.region), name
        expected = np.ones(e.shape, dtype=bool)
        for row in cert.region["constraints"]:
            c = row["coefficients"]
            if not c.get("integral_e"):
                expected &= np.abs(c.get("e", 0.0) * e + c.get("edot", 0.0) * edot) <= row["bound"]
        np.testing.assert_array_equal(region.contains(e, edot, cur), expected)
    for name, cert in sampled.items():
        region = cert.typed_region()
        kind = EllipsoidRegion if cert.region["condition"] == "S1" else BoxRegion
        assert isinstance(region, kind) and region.to_dict() == dict(cert.region), name
        if kind is EllipsoidRegion:
            p_inv = np.linalg.inv(np.asarray(cert.region["lyapunov_matrix"]))
            idx = [list(cert.region["state_names"]).index(n) for n in ("e", "edot", "i")]
            q = np.linalg.inv(p_inv[np.ix_(idx, idx)])
            x = np.stack((e, edot, cur), axis=-1)
            v = np.einsum("bti,ij,btj->bt", x, q, x)
            np.testing.assert_array_equal(region.contains(e, edot, cur), v <= cert.region["lyapunov_level"])
        assert region.contains(np.full((1, 1), np.nan), np.zeros((1, 1)), np.zeros((1, 1))).sum() == 0
