"""The sections of the paper run's report: what a reviewer needs to judge each number.

Summary (verdicts, failures in words, where the perturbed plant lies), scenario and design as tables, the
proven margins and certified regions of every certificate (generic over the certificate dictionary), the
nominal/perturbed results with the paper's figure numbers, the Monte Carlo populations, the hold error and
hunting, the claims with their intervals and the definition of every metric. Each function returns blocks of
:mod:`.html`; images come in as PNG bytes (rendered once, also written as files).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from stablefuzzy.app.experiments.paper import PLANTS, RUN_CONTROLLERS, PaperResult
from stablefuzzy.app.experiments.paper_claims import stuck_fraction
from stablefuzzy.app.experiments.population import POPULATION_LABELS, box_position
from stablefuzzy.app.report.html import ClaimsTable, Image, Paragraph, Section, Table
from stablefuzzy.metrics import CHATTER_HF_FRACTION
from stablefuzzy.metrics.hold import COMMAND_DRIFT_TOL, ERROR_DRIFT_TOL
from stablefuzzy.stability import Certificate
from stablefuzzy.suite import RECIPES

__all__ = ["METRIC_COLUMNS", "METRIC_DEFINITIONS", "sections"]

#: Metric key → (column header with unit, definition; what 0 and ∞ / null mean).
METRIC_DEFINITIONS: dict[str, tuple[str, str]] = {
    "rms_error_deg": ("RMS error [°]", "root mean square of e = γ_d − γ over the whole run (trapezoid rule); "
                      "0 = exact tracking"),
    "max_error_deg": ("max error [°]", "largest |e| over the run"),
    "iae_deg_s": ("IAE [°·s]", "∫|e| dt over the run"),
    "hold_error_deg": ("hold error, raw [°]", "mean |e| over the last 1 s of each hold, averaged over the holds — "
                       "read whether or not the loop is at rest there"),
    "settled_hold_error_deg": ("settled hold error [°]", "the same mean over the settled window end − 1 s ≤ t < "
                               "end of each hold, only if every hold settled; null = not settled"),
    "hold_settled": ("settled", f"every hold: fitted change over its settled window |Δe| ≤ "
                     f"{math.degrees(ERROR_DRIFT_TOL):.2g}° and |Δu| ≤ {COMMAND_DRIFT_TOL:g} V, and no hunting"),
    "hold_error_drift_deg": ("error drift [°]", "largest |Δe| over the holds' settled windows (least-squares line)"),
    "hold_command_drift_v": ("command drift [V]", "largest |Δu| over the holds' settled windows; an integral "
                             "winding through the stiction shows here while e is stuck"),
    "hunting": ("hunting", "a stick–slip cycle: ≥ 4 sign reversals of e beyond "
                f"±{math.degrees(ERROR_DRIFT_TOL):.2g}° in a hold, not decaying"),
    "hunting_period_s": ("hunting period [s]", "twice the mean time between reversals; null = no hunting"),
    "hunting_amplitude_deg": ("hunting amplitude [°]", "half the peak-to-peak e from the first reversal; "
                              "null = no hunting"),
    "overshoot_deg": ("overshoot [°]", "largest excursion beyond the plateau after a ramp end (worst ramp); "
                      "0 = none"),
    "settling_time_s": ("settling time [s]", "from a ramp end until |e| stays within max(0.5°, 2 % of the "
                        "amplitude) to the hold's end (worst ramp); 0 = inside at the ramp end, ∞ (null in "
                        "metrics.json) = never settles in the hold"),
    "voltage_tv_per_s": ("voltage TV [V/s]", "Σ|u_{k+1} − u_k| per second of the steer command (chatter); "
                         "0 = constant command"),
    "voltage_hf_fraction": ("HF fraction [1]", "share of the command's fluctuation energy above the 5 Hz cut-off "
                            "(periodogram, mean removed); 0 = none; from "
                            f"{CHATTER_HF_FRACTION:g} on flagged \"chatter\" (the criterion of docs/stability.md)"),
    "energy_v2s": ("∫u² dt [V²·s]", "control effort"),
    "saturated_fraction": ("saturated [1]", "share of samples at the ±10 V command limit; 0 = never"),
    "vdot_positive_fraction": ("V̇ > 0 [1]", "share of samples outside the boundary layer where V = ½sᵀMs "
                               "increases (eq. 6); 0 = never"),
    "max_steer_angle_deg": ("max |γ| [°]", "largest steer angle; near 0 = the steer never broke away"),
}
#: Columns of the metrics table (console and report).
METRIC_COLUMNS = ("rms_error_deg", "max_error_deg", "hold_error_deg", "settled_hold_error_deg",
                  "hold_command_drift_v", "hunting", "overshoot_deg", "settling_time_s", "voltage_tv_per_s",
                  "voltage_hf_fraction", "saturated_fraction", "vdot_positive_fraction")
_TITLES = {name: recipe.title for name, recipe in RECIPES.items()}
_STUCK = 0.05  # the share of the amplitude below which a steer "never broke away" (paper_claims)


def _fmt(value: Any) -> str:
    """A value of a certificate or configuration, as text (no Python reprs)."""
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {_fmt(v)}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, float):
        return "∞" if math.isinf(value) else f"{value:.4g}"
    return "—" if value is None else str(value)


def _cell(key: str, value: Any) -> Any:
    """A metric as a table cell: NaN is "not settled" for the settled hold error, "—" for the rest; a chattering
    command's HF fraction is flagged (:data:`~stablefuzzy.metrics.CHATTER_HF_FRACTION`)."""
    if isinstance(value, float) and math.isnan(value):
        return "not settled" if key == "settled_hold_error_deg" else "—"
    if key == "voltage_hf_fraction" and isinstance(value, float) and value >= CHATTER_HF_FRACTION:
        return f"{value:.3g} chatter"
    return value


def _summary(result: PaperResult) -> Section:
    counts = {v: sum(c["verdict"] == v for c in result.claims)
              for v in ("holds", "does not hold", "inconclusive", "depends on the design")}
    blocks: list[Any] = [
        Paragraph(f"{len(result.claims)} claims of the paper, each judged on a statistic of paired per-plant "
                  f"measurements with a {result.config.claims.level:.0%} bootstrap interval: {counts['holds']} hold, "
                  f"{counts['does not hold']} do not hold, {counts['inconclusive']} inconclusive (the interval "
                  f"straddles the claim's band), {counts['depends on the design']} depend on the design (they hold "
                  "at some designs of the design grid and not at others). Run time "
                  + ", ".join(f"{k} {v:.1f} s" for k, v in result.timings.items()) + "."),
        ClaimsTable(result.claims, caption="The paper's claims (details in section Claims)"),
        Paragraph(" ".join(_failures(result)) or "Every controller moved the steer on every plant."),
        Paragraph(_perturbed_text(result)),
    ]
    return Section("Summary", blocks)


def _failures(result: PaperResult) -> list[str]:
    amp = math.degrees(abs(result.config.scenario.profile.amplitude))
    out = []
    for plant in PLANTS:
        for name in RUN_CONTROLLERS:
            row = result.runs[plant][name]
            if row["max_steer_angle_deg"] < _STUCK * amp:
                out.append(f"{_TITLES[name]} ({name}) never breaks the steer away on the {plant} plant (largest "
                           f"|γ| {row['max_steer_angle_deg']:.3f}° for a {amp:.0f}° profile).")
    for pop_name, pop in result.populations.items():
        for name in pop.metrics:
            f = stuck_fraction(pop, name, amp)
            if f > 0:
                out.append(f"{name} never breaks the steer away on {f:.0%} of the {pop.size} plants "
                           f"{POPULATION_LABELS[pop_name].split(' (')[0]}.")
    if any("smc_ct" in s for s in out):
        k1 = result.suite.gains["smc_ct"].k1
        out.append(f"Why smc_ct: its K₁ = {k1:.1f} N·m covers only the model mismatch inside the box; its "
                   "computed-torque friction estimate is 0 at rest, so at standstill it commands less than the "
                   "raised stiction of these plants — a property of the design outside its box, not a defect.")
    return out


def _perturbed_text(result: PaperResult) -> str:
    rows = box_position(result.config)
    outside = [r for r in rows if not r["position"].startswith(("inside", "exact"))]
    if not outside:
        return "The perturbed plant lies inside the design box."
    parts = [f"{r['parameter']} = {r['perturbed']:.4g} ({r['position']}; box [{r['box_low']:.4g}, "
             f"{r['box_high']:.4g}])" for r in outside]
    return ("The perturbed plant lies OUTSIDE the uncertainty box the SMC gains were designed for: "
            + "; ".join(parts) + ". Eq. (8) guarantees nothing there; the robustness claim is judged on plants "
            "around it, labelled as outside the box.")


def _scenario(result: PaperResult) -> Section:
    sc, c = result.config.scenario, result.config.claims
    p = sc.profile
    rows = [
        ("drive speed", sc.speed, "m/s"), ("duration", sc.t_final, "s"), ("control period Ts", sc.control_period, "s"),
        ("plant step (RK4)", sc.plant_dt, "s"), ("profile start", p.start, "s"), ("ramp time", p.ramp_time, "s"),
        ("amplitude", math.degrees(p.amplitude), "°"), ("hold", p.hold, "s"), ("return time", p.return_time, "s"),
        ("final hold", p.final_hold, "s"),
        ("holds measured", ", ".join(f"{a:g}–{b:g}" for a, b in sc.holds), "s"),
        ("Monte Carlo plants in the box (seed)", f"{c.plants} ({c.seed})", ""),
        ("plants outside the box (spread)", f"{c.outside_plants} (±{c.outside_spread:.0%})", ""),
        ("plants per sweep point", c.sweep_plants, ""), ("bootstrap resamples", c.bootstrap, ""),
    ]
    factors = [(f"perturbed: {k} ×", v, "") for k, v in result.config.perturbed.factors.items()]
    values = [(f"perturbed: {k} =", v, "SI") for k, v in result.config.perturbed.values.items()]
    table = Table([{"quantity": q, "value": v, "unit": u} for q, v, u in (*rows, *factors, *values)],
                  caption="Scenario (plant parameters are engineering estimates, docs/plant.md)")
    pos = Table(box_position(result.config), caption="Perturbed plant against the design (uncertainty) box [SI units]")
    return Section("Scenario", [table, pos])


def _design(result: PaperResult) -> Section:
    suite = result.suite
    gains = [{"law": k, "K₁ [N·m]": g.k1, "K₂ [N·m·s/rad]": g.k2, **{f"{n} [N·m]": v for n, v in g.terms.items()}}
             for k, g in suite.gains.items()]

    def given(x: float) -> object:
        return "given in config" if isinstance(x, float) and math.isnan(x) else x

    synth = [{"law": k, "design margin [1]": s.margin, "proven margin ≥ [1]": s.certificate.certified_lower_bound,
              "max ratio [1]": given(s.max_ratio), "slack [1]": given(s.slack),
              "output scale [N·m]": s.law.output_scale} for k, s in suite.syntheses.items()]
    return Section("Design", [
        Paragraph("SMC gains from the uncertainty bounds (eq. 8): K₁ = max over ρ's ends of (Σ W̄ψ̄ + d̄ + δ + "
                  "|ρ − 1| T̄_ct)/ρ + the back-EMF mismatch over ρ; the terms are listed before the division by ρ "
                  "(the back-EMF one after it). The friction is bounded over every steer rate, the stick band "
                  "included, and Kb moves with Kt over the box."),
        Table(gains, caption="SMC gains and their terms"),
        Table(synth, caption="Synthesised fuzzy laws (ratio |τ_fuzzy|/|τ_smc| outside the first input term)"),
    ])


def _point(cert: Certificate, point: Sequence[float] | None) -> str:
    """A point of a certificate's domain in words: s̄ [rad/s] of eq. (12), the inputs (x₁, x₂) of eq. (14)."""
    if point is None:
        return "—"
    if len(point) == 1:
        return f"s̄ = {point[0]:.4g} rad/s"
    return "(x₁, x₂) = (" + ", ".join(f"{v:.3g}" for v in point) + ")"


def _domain(domain: Mapping[str, Any]) -> str:
    """The domain a certificate covers, in words (not its dictionary)."""
    if "s_bar_max" in domain:
        return f"{domain['s_bar_min']:.3g} ≤ |s̄| ≤ {domain['s_bar_max']:.4g} rad/s"
    if "x1" in domain:
        (a1, b1), (a2, b2) = domain["x1"], domain["x2"]
        return (f"x₁ ∈ [{a1:g}, {b1:g}], x₂ ∈ [{a2:g}, {b2:g}] (N_s = {domain['surface_scale_rad_per_s']:.3g} "
                f"rad/s), |x₁ + x₂| ≥ {domain['origin_tol']:g}")
    return _fmt({k.replace("_", " "): v for k, v in domain.items() if k != "origin"})


def _certificate_rows(result: PaperResult) -> list[dict[str, Any]]:
    """One readable row per eq. (12)/(14) certificate: words and numbers, no dictionary keys (issue 19)."""
    rows = []
    for name, cert in result.suite.certificates.items():
        bad = cert.witness if cert.witness is not None else (
            None if cert.undecided_box is None else [0.5 * (lo + hi) for lo, hi in cert.undecided_box])
        rows.append({
            "controller": name, "condition": f"eq. ({cert.condition.value.removeprefix('eq')})",
            "verdict": cert.verdict.value, "proven margin ≥": cert.certified_lower_bound,
            "least margin seen": f"{cert.min_margin:.4g} at {_point(cert, cert.worst_point)}",
            "domain covered": _domain(cert.domain), "boxes": cert.n_boxes,
            "counterexample / undecided": _point(cert, bad),
        })
    return rows


def _region_paragraphs(result: PaperResult) -> list[Paragraph]:
    """The regions in sentences (long text: in a table column they made cells dozens of lines tall)."""
    out = []
    for name, cert in result.suite.certificates.items():
        act = "—" if cert.actuator_region is None else cert.actuator_region["region"]
        region = "—" if cert.region is None else cert.region["text"]
        out.append(Paragraph(f"{_TITLES[name]} ({name}): the actuator delivers the law in {act}; certified region: "
                             f"{region}."))
    return out


def _certificates(result: PaperResult, pngs: Mapping[str, bytes]) -> Section:
    rows = _certificate_rows(result)
    return Section("Stability certificates: proven margins and certified regions", [
        Paragraph("Every certificate as computed (sound branch and bound over exact-centroid enclosures): the "
                  "condition, its verdict, the smallest margin |τ_fuzzy|/|τ_smc| − 1 found and the certified lower "
                  "bound, the domain it covers (what is excluded at the origin) and the region of the state space "
                  "where the actuator can deliver the law."),
        Table(rows, caption="Certificates of eq. (12)/(14): proven margin and where it is proven"),
        *_region_paragraphs(result),
        Paragraph("What runs is the law sampled every Ts through the inverse motor, holding a voltage on the R–L "
                  "servo. The sampled-data certificate (Theorem S, docs/stability.md) proves that loop over the "
                  "declared box — at every point of it where its ellipsoid condition S1 holds (on sub-boxes, with a "
                  "sound bound of what the vertices' hull misses), at the vertices where only S2 does (the column "
                  "'plant box'): holds (with the ultimate band of |s̄| and the certified "
                  "region), small-signal unstable (a vertex where the friction-free loop linearised at s̄ = 0 has an "
                  "eigenvalue outside the unit circle: a small cycle, which dry friction may quench) or undecided "
                  "(nothing proven either way). It covers every instant, between the samples too (the servo's rate "
                  "governor and current limiter inactive); dry friction is not in the theorem: it proves the "
                  "friction-free loop. The last columns give the "
                  "share of this run's samples inside each certified region "
                  "(nominal / perturbed plant; for the P(I+D) the continuous region's integral input is not "
                  "recorded, so its share is an upper bound)."),
        Table(_sampled_rows(result), caption=f"Sampled-data certificates at Ts = "
                                             f"{result.suite.spec.control_period:g} s and the runs inside the regions"),
        Image(pngs["cert_fsmc.png"], caption="eq. (12): fuzzy SMC against the SMC law", number="S3"),
        Image(pngs["cert_fpd.png"], caption="eq. (14): fuzzy PD margin over its normalised inputs", number="S4"),
        Image(pngs["fpd_surface.png"], caption="fuzzy PD control surface over its normalised inputs: the normalised "
              "output u ∈ [−1, 1] (not N·m); the torque is G·u with the output scale G = "
              f"{result.suite.syntheses['fpd'].law.output_scale:.4g} N·m", number="S5"),
    ])


def _share(inside: Mapping[str, Any], kind: str) -> str:
    got = inside.get(kind)
    if got is None:
        return "—"
    return " / ".join("—" if v is None else f"{v:.1%}" for v in (got.get(p) for p in PLANTS))


def _sampled_rows(result: PaperResult) -> list[dict[str, Any]]:
    rows = []
    for name, samp in result.sampled.items():
        cert, inside = result.suite.certificates.get(name), result.inside.get(name, {})
        witness = "" if samp.witness is None else f"; witness |z| = {samp.witness['modulus']:.4g}"
        rows.append({"controller": name, "sampled verdict": samp.verdict.value,
                     "band |s̄| ≤ [rad/s]": samp.band if samp.holds else "—",
                     "spectral radius at s̄ = 0": samp.spectral_radius,
                     "plant box": samp.box_coverage,
                     "certified region (Theorem S)": samp.region.get("text", samp.method + witness),
                     "inside it, nominal / perturbed": _share(inside, "sampled"),
                     "eq. (12)/(14) region": "—" if cert is None or cert.region is None else cert.region["text"],
                     "inside the eq. (12)/(14) region, nominal / perturbed": _share(inside, "continuous")})
    return rows


def _metric_table(result: PaperResult) -> Table:
    rows = [{"plant": plant, "controller": name,
             **{METRIC_DEFINITIONS[c][0]: _cell(c, result.runs[plant][name][c]) for c in METRIC_COLUMNS}}
            for plant in PLANTS for name in RUN_CONTROLLERS]
    return Table(rows, caption="Metrics per plant and controller (e = γ_d − γ; definitions in section Definitions)")


def _results(result: PaperResult, pngs: Mapping[str, bytes]) -> Section:
    return Section("Results on the nominal and the perturbed plant", [
        _metric_table(result),
        Image(pngs["fig2_smc.png"], caption="Sliding mode controller with boundary layer: (a) steer angle, "
              "(b) tracking error, (c) control voltage (nominal plant)", number="2"),
        Image(pngs["fig3_fsmc.png"], caption="Fuzzy sliding mode controller (as Fig. 2)", number="3"),
        Image(pngs["fig4_fpd.png"], caption="Fuzzy PD controller (as Fig. 2)", number="4"),
        Image(pngs["fig5_fpd_vs_fpid.png"], caption="Fuzzy PD (dotted) and fuzzy P(I+D) (solid)", number="5"),
        Image(pngs["overlay.png"], caption="All controllers, nominal plant", number="S1"),
        Image(pngs["overlay_perturbed.png"], caption="All controllers, perturbed plant", number="S2"),
    ])


def _populations(result: PaperResult) -> Section:
    blocks: list[Any] = []
    doc = result.population_document()
    for pop in doc.values():
        rows = []
        for c, m in pop["metrics"].items():

            def q(key: str, m: Mapping[str, Any] = m) -> str:
                s = m[key]
                return "—" if s["p50"] is None else f"{s['p50']:.3g} [{s['p5']:.3g}, {s['p95']:.3g}]"

            rows.append({"controller": c, "RMS error [°]": q("rms_error_deg"),
                         "settled hold error [°]": q("settled_hold_error_deg"),
                         "settled [share]": m["hold_settled"]["mean"], "hunting [share]": m["hunting"]["mean"],
                         "voltage TV [V/s]": q("voltage_tv_per_s"), "max |γ| [°]": q("max_steer_angle_deg")})
        blocks.append(Table(rows, caption=f"{pop['plants']} plants {pop['label']} — median [5 %, 95 %]; "
                            f"{pop['outside_design_box_fraction']:.0%} of them outside the box"))
    return Section("Monte Carlo populations", blocks)


def _hold(result: PaperResult) -> Section:
    keys = ("hold_error_deg", "settled_hold_error_deg", "hold_settled", "hold_error_drift_deg",
            "hold_command_drift_v", "hunting", "hunting_period_s", "hunting_amplitude_deg")
    rows = [{"plant": p, "controller": n, **{METRIC_DEFINITIONS[k][0]: _cell(k, result.runs[p][n][k]) for k in keys}}
            for p in PLANTS for n in RUN_CONTROLLERS]
    return Section("Hold error and hunting", [
        Paragraph("The hold error is a property of a controller only where the loop is at rest. A hold is settled "
                  "when the fitted change of the error and of the command over its last second stay below the "
                  "bounds of section Definitions and no stick–slip hunting is detected; elsewhere the value depends "
                  "on the hold's length and is reported as not settled, with its drift. Integral controllers "
                  "(PI, PID, FP(I+D)) typically end a 3–4 s hold with the command still ramping through the steer "
                  "stiction; the hold-error claim is therefore judged on the same plants with holds of "
                  f"{result.config.claims.settle_hold:g} s (population 'settle'), read "
                  + ", ".join(f"{h:g}" for h in result.config.claims.hold_lengths())
                  + " s into each hold, with the plants that settle and then slip again counted."),
        Table(rows, caption="Hold error, drift and hunting (— = not settled / no hunting)"),
    ])


def _claims(result: PaperResult, pngs: Mapping[str, bytes]) -> Section:
    return Section("Claims", [
        Paragraph("Verdicts: holds = the interval lies inside the band; does not hold = outside it; inconclusive = "
                  "it straddles an edge. Similarity claims use the per-plant RMS ratio, trends Spearman's ρ of the "
                  "sweep (bootstrap over the sweep plants), the robustness claim every controller of the suite on "
                  "plants outside the design box."),
        ClaimsTable(result.claims, caption="Claims with their statistics"),
        *_grid_blocks(result),
        Table(result.sweeps["boundary_layer"].rows(), caption="Boundary-layer sweep (SMC), means "
              "over the sweep plants"),
        Table(result.sweeps["input_spacing"].rows(), caption="Membership-density sweep (fuzzy SMC, "
              "synthesised output terms kept, each variant certified), means over the sweep plants"),
        Image(pngs["sweep_boundary_layer.png"], caption="Boundary-layer sweep", number="S6"),
        Image(pngs["sweep_input_spacing.png"], caption="Membership-density sweep", number="S7"),
    ])


def _grid_blocks(result: PaperResult) -> list[Any]:
    """The similarity claims at every design of the design grid: one row per design, one column per claim (the
    ratio, its interval and the verdict there)."""
    judged = [c for c in result.claims if c.get("design_grid")]
    if not judged:
        return []
    rows = []
    for j, point in enumerate(judged[0]["design_grid"]):
        row: dict[str, Any] = {"design": point["design"] + (" (the run's)" if point["default"] else "")}
        for c in judged:
            p = c["design_grid"][j]
            name = c["claim"].split(" (")[0]
            if p["verdict"] is None:
                row[name] = "not designed"
                continue
            lo, hi = p["ci"]
            row[name] = f"{p['statistic']:.3f} [{lo:.3f}, {hi:.3f}] {p['verdict']}"
        rows.append(row)
    n = result.config.claims.grid_plants()
    return [Paragraph(f"The similarity claims are judged at every design of the grid (claims.design_grid: every "
                      f"synthesis margin × first target, then each Φ and each spacing alone), on the first {n} "
                      "plants of the box: a claim holds only where it holds at every design, and depends on the "
                      "design where it holds at some and not at others."),
            Table(rows, caption="The similarity claims across the design grid: mean per-plant RMS ratio [95 % "
                  "interval] and the verdict at each design")]


def _definitions() -> Section:
    rows = [{"metric": k, "column": h, "definition": d} for k, (h, d) in METRIC_DEFINITIONS.items()]
    return Section("Definitions", [Table(rows, caption="Metrics (e = γ_d − γ [°]; u the steer command [V])")])


def sections(result: PaperResult, pngs: Mapping[str, bytes]) -> list[Section]:
    """Every section of the report, in order."""
    return [_summary(result), _scenario(result), _design(result), _certificates(result, pngs),
            _results(result, pngs), _populations(result), _hold(result), _claims(result, pngs), _definitions()]
