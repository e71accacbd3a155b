"""What a sampled-data certificate states: its region in physical units, its coverage and its assumptions.

The words of :class:`~stablefuzzy.stability.sampled.SampledCertificate` (``certificates.json``), kept apart from
the proof (:mod:`.sampled`): S1's ellipsoid and S2's initial box as dicts, the sector's description, and what
the verdict covers — the plant box (its vertices, or every point of it with the sub-boxes that took,
:mod:`.lmi_box`), time, friction, inputs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from stablefuzzy.stability.lmi import Invariance
from stablefuzzy.stability.peak import PeakBound
from stablefuzzy.stability.slope import LawSector

__all__ = ["ASSUMPTIONS", "COVERAGE", "box_words", "peak_region", "region_of", "sector_dict"]


def sector_dict(s: LawSector) -> dict[str, float]:
    return {"alpha_n_m_s_per_rad": s.alpha, "beta_n_m_s_per_rad": s.beta, "s_max_rad_per_s": s.s_max,
            "origin_band_rad_per_s": s.band, "band_torque_n_m": s.band_torque,
            "slope_at_origin_n_m_s_per_rad": s.slope_at_origin}


def region_of(inv: Invariance, assumed: dict[str, float], ref_rate: float, *, lam: float,
            names: tuple[str, ...]) -> dict[str, Any]:
    ext, band = inv.extents, inv.band_extents
    return {
        "condition": "S1", "state_names": list(names), "lyapunov_matrix": inv.p.tolist(),
        "e_max_rad": ext["e"], "edot_max_rad_per_s": ext["edot"], "s_bar_max_rad_per_s": ext["s_bar"],
        "current_max_a": ext["i"], "band_e_rad": band["e"], "band_edot_rad_per_s": band["edot"],
        "lyapunov_level": inv.c_max, "contraction_per_sample": inv.contraction,
        "s_procedure_multipliers": inv.mu.tolist(),
        "assumed": assumed, "lambda_per_s": lam,
        "text": f"ellipsoid with |e| ≤ {ext['e']:.3g} rad, |ė| ≤ {ext['edot']:.3g} rad/s, |s̄| ≤ {ext['s_bar']:.3g} "
                f"rad/s, |i| ≤ {ext['i']:.3g} A (|ω_d| ≤ {ref_rate:g} rad/s, no dry friction in w)",
    }


def peak_region(peak: PeakBound, assumed: dict[str, float], ref_rate: float, *, lam: float,
                 names: tuple[str, ...]) -> dict[str, Any]:
    box, top, band = peak.initial_box, peak.peaks, peak.band_peaks
    return {
        "condition": "S2", "state_names": list(names), "initial_box": box,
        "e_max_rad": top["e"], "edot_max_rad_per_s": top["edot"], "s_bar_max_rad_per_s": top["s_bar"],
        "current_max_a": top["i"], "band_e_rad": band["e"], "band_edot_rad_per_s": band["edot"],
        "loop_gain": peak.loop_gain, "sector_centre_n_m_s_per_rad": peak.centre, "assumed": assumed,
        "lambda_per_s": lam,
        "text": f"from |e| ≤ {box['e']:.2g} rad, |ė| ≤ {box['edot']:.2g} rad/s, |i| ≤ {box['i']:.2g} A"
                + (f", |z| ≤ {box['z']:.2g}" if "z" in box else "")
                + f" the state stays in |e| ≤ {top['e']:.3g} rad, |ė| ≤ {top['edot']:.3g} rad/s, |s̄| ≤ "
                  f"{top['s_bar']:.3g} rad/s, |i| ≤ {top['i']:.3g} A (|ω_d| ≤ {ref_rate:g} rad/s, no dry friction "
                  "in w)",
    }


#: What a sampled-data verdict covers (issue 21: stated, so that "holds" is read for what it proves).
COVERAGE = {
    "plant_box": "the nominal point and the 32 vertices of (Mω, η, Kt, R, Cs2·v), Kb moving with Kt; not the "
                 "points between the vertices (S1 proves every point of the box where it holds there: "
                 "region.plant_box)",
    "time": "continuous: at and between the sampling instants the rate governor and the current limiter stay "
            "inactive (|ė| ≤ ω_max − |ω_d|, |i| ≤ I_max and the limiter's own condition |i + i'/k_c| ≤ I_max, on a "
            "grid of 40 per period with a sound allowance between its points, stability.between)",
    "friction": "not included: the friction-free loop (on the ramps the plant's dry friction is a bias of up to "
                "the box's largest level)",
    "inputs": "any disturbance waveform with |w| ≤ w̄ (region.assumed.disturbance_n_m) and the reference with "
              "γ̈_d = 0, |ω_d| ≤ region.assumed.reference_rate_max_rad_per_s",
}

ASSUMPTIONS = (
    "linear region of the servo: |i| ≤ I_max, |ω| ≤ ω_max (rate governor off), command unsaturated — checked on "
    "the region",
    "dry friction left out of w: the proof is of the friction-free loop (on the ramps the plant's friction is a "
    "bias of up to the box's largest level, not covered)",
    "reference with γ̈_d = 0 (holds and ramps of the trapezoid), |ω_d| ≤ envelope ω_max − |ė| bound",
    "plant box (Mω, η, Kt, R, Cs2·v) — the plant's Kb moving with Kt, the reference rate's back-EMF the inverse "
    "misses carried as a bounded held torque — proven at every point of it by S1 on sub-boxes (region.plant_box "
    "coverage 'whole box'), else checked at its vertices and the nominal point ('vertices')",
    "the P(I+D)'s integral clamp and its input clipping inactive on the region — checked",
    "the rate, the current and the current limiter's condition |i + i'/k_c| ≤ I_max checked at every instant "
    "(Lemma B, stability.between); the fuzzy inputs and the sector only at the samples, where the law is evaluated",
)


def box_words(region: Mapping[str, Any]) -> str:
    """The plant box a verdict covers, in a few words (tables): "every point (k sub-boxes)", "vertices" or "—"."""
    box = region.get("plant_box")
    if box is None:
        return "—"
    return f"every point ({box['sub_boxes']} sub-boxes)" if box["coverage"] == "whole box" else "vertices"
