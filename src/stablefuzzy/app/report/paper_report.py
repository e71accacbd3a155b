"""Write the outputs of the paper's experiment: metrics.json, figures, trajectories, report.html.

Files in the output directory (each written atomically: temporary file, then rename):

``metrics.json``                 scenario, design, runs (nominal/perturbed × controller), certificates, claims
``fig2_smc.png`` … ``fig4_fpd.png``  steer angle / tracking error / control voltage (paper Figs 2–4)
``fig5_fpd_vs_fpid.png``         fuzzy PD (dotted) and fuzzy P(I+D) (solid), as Fig. 5
``overlay.png``                  all controllers' error and voltage; ``fpd_surface.png`` the FPD control surface
``cert_fsmc.png``, ``cert_fpd.png``  the eq. (12) and eq. (14) margins
``sweep_boundary_layer.png``, ``sweep_input_spacing.png``  the small sweeps behind the chatter claims
``trajectories/NAME.csv``        every controller's run (members 0 = nominal, 1 = perturbed)
``report.html``                  self-contained (images as data URIs)
"""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

from stablefuzzy.app.experiments.paper import PLANTS, RUN_CONTROLLERS, PaperResult, write_json_atomic
from stablefuzzy.app.report.figures import plot_overlay, plot_response, plot_study, plot_two_responses
from stablefuzzy.app.report.fuzzy_figures import plot_surface
from stablefuzzy.app.report.html import ClaimsTable, Image, Paragraph, Preformatted, Section, Table, write_report
from stablefuzzy.app.report.stability_figures import plot_fpd_margin, plot_fsmc_margin
from stablefuzzy.io._atomic import atomic_write
from stablefuzzy.suite import RECIPES

__all__ = ["METRIC_COLUMNS", "figures", "write_outputs"]

#: Columns of the metrics table (console and report).
METRIC_COLUMNS = (
    "rms_error_deg",
    "max_error_deg",
    "hold_error_deg",
    "overshoot_deg",
    "settling_time_s",
    "voltage_tv_per_s",
    "voltage_hf_fraction",
    "energy_v2s",
    "saturated_fraction",
    "vdot_positive_fraction",
)

_TITLES = {name: recipe.title for name, recipe in RECIPES.items()}


def _save_png(fig: Figure, path: Path) -> None:
    with atomic_write(path, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=110)


def figures(result: PaperResult) -> dict[str, Figure]:
    """file name → Figure, for the files of the module docstring."""
    res = result.results
    suite = result.suite
    smc_law = suite.smc_law
    figs = {
        "fig2_smc.png": plot_response(res["smc"], title="Fig. 2 — sliding mode controller with boundary layer"),
        "fig3_fsmc.png": plot_response(res["fsmc"], title="Fig. 3 — fuzzy sliding mode controller"),
        "fig4_fpd.png": plot_response(res["fpd"], title="Fig. 4 — fuzzy PD controller"),
        "fig5_fpd_vs_fpid.png": plot_two_responses(
            res["fpd"],
            res["fpid"],
            labels=("fuzzy PD", "fuzzy P(I+D)"),
            title="Fig. 5 — fuzzy PD (dotted) and fuzzy P(I+D) (solid)",
        ),
        "overlay.png": plot_overlay(res, title="All controllers, nominal plant"),
        "overlay_perturbed.png": plot_overlay(res, title="All controllers, perturbed plant", member=1),
        "fpd_surface.png": plot_surface(suite.syntheses["fpd"].law.system),
        "cert_fsmc.png": plot_fsmc_margin(smc_law, suite.syntheses["fsmc"].law, suite.certificates["fsmc"]),
        "cert_fpd.png": plot_fpd_margin(smc_law, suite.syntheses["fpd"].law, suite.certificates["fpd"]),
        "sweep_boundary_layer.png": plot_study(
            result.sweeps["boundary_layer"],
            parameter="boundary_layer",
            xlabel="boundary layer Φ [rad/s]",
            title="SMC: boundary-layer width",
        ),
        "sweep_input_spacing.png": plot_study(
            result.sweeps["input_spacing"],
            parameter="input_spacing",
            xlabel="membership density exponent",
            title="Fuzzy SMC: membership density near zero",
        ),
    }
    return figs


def metric_rows(result: PaperResult) -> list[dict[str, object]]:
    """One row per plant and controller with the metric columns."""
    return [
        {"plant": plant, "controller": name, **{c: result.runs[plant][name][c] for c in METRIC_COLUMNS}}
        for plant in PLANTS
        for name in RUN_CONTROLLERS
    ]


def write_outputs(result: PaperResult, out_dir: str | os.PathLike[str]) -> Path:
    """Write every output file into ``out_dir`` (created); returns the report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "trajectories").mkdir(exist_ok=True)
    write_json_atomic(out / "metrics.json", result.metrics_document())
    for name, res in result.results.items():
        res.save_csv(out / "trajectories" / f"{name}.csv")
    figs = figures(result)
    for fname, fig in figs.items():
        _save_png(fig, out / fname)
    suite = result.suite
    cert_rows = [
        {
            "controller": k,
            "condition": c.condition,
            "verdict": c.verdict,
            "min margin": c.min_margin,
            "certified lower bound": c.certified_lower_bound,
            "worst point": ", ".join(f"{v:.4g}" for v in c.worst_point),
            "boxes": c.n_boxes,
        }
        for k, c in suite.certificates.items()
    ]
    gains = [
        {"law": k, "K1 [N·m]": g.k1, "K2 [N·m·s/rad]": g.k2, **{name: v for name, v in g.terms.items()}}
        for k, g in suite.gains.items()
    ]
    sc = result.config.scenario
    sections = [
        Section(
            "Scenario",
            [
                Paragraph(
                    f"Steer-angle trapezoid of {sc.profile.amplitude:g} rad ({sc.profile.amplitude * 57.2958:.1f}°) at "
                    f"{sc.speed:g} m/s, {sc.t_final:g} s, control period {sc.control_period * 1e3:g} ms, plant step "
                    f"{sc.plant_dt * 1e3:g} ms (RK4). Plant parameters are engineering estimates (docs/plant.md), "
                    "not the "
                    "identified Carryall. The perturbed plant: factors "
                    f"{result.config.perturbed.factors}, values {result.config.perturbed.values}."
                ),
                Preformatted("\n".join(f"{k} = {v}" for k, v in result.metrics_document()["scenario"].items())),
            ],
        ),
        Section(
            "Design",
            [
                Paragraph(
                    "SMC gains from the uncertainty bounds (eq. 8): K1 = (Σ W̄ψ̄ + d̄ + δ + EMF error)/ρ_min; "
                    "the terms are listed before the division by ρ_min."
                ),
                Table(gains, caption="SMC gains and their terms [N·m]"),
                Table(
                    [
                        {
                            "law": k,
                            "margin": s.margin,
                            "max ratio": s.max_ratio,
                            "slack": s.slack,
                            "output scale [N·m]": s.law.output_scale,
                        }
                        for k, s in suite.syntheses.items()
                    ],
                    caption="Synthesised fuzzy laws (ratio |τ_fuzzy|/|τ_smc| outside the first input term)",
                ),
            ],
        ),
        Section(
            "Results",
            [
                Table(metric_rows(result), caption="Metrics per plant and controller (e = γ_d − γ)"),
                *[
                    Image(figs[f], caption=f)
                    for f in (
                        "fig2_smc.png",
                        "fig3_fsmc.png",
                        "fig4_fpd.png",
                        "fig5_fpd_vs_fpid.png",
                        "overlay.png",
                        "overlay_perturbed.png",
                    )
                ],
            ],
        ),
        Section(
            "Stability certificates",
            [
                Table(cert_rows, caption="Certificates (sound branch and bound; margin = |τ_fuzzy|/|τ_smc| − 1)"),
                Image(figs["cert_fsmc.png"], caption="eq. (12): fuzzy SMC against the SMC law"),
                Image(figs["cert_fpd.png"], caption="eq. (14): fuzzy PD margin over its normalised inputs"),
                Image(figs["fpd_surface.png"], caption="fuzzy PD control surface"),
            ],
        ),
        Section(
            "Claims of the paper",
            [
                ClaimsTable(result.claims, caption="Each claim evaluated from this run's numbers"),
                Image(figs["sweep_boundary_layer.png"], caption="boundary-layer sweep"),
                Image(figs["sweep_input_spacing.png"], caption="input-density sweep (synthesised output terms kept)"),
            ],
        ),
    ]
    return write_report(
        out / "report.html",
        title="stablefuzzy — stable fuzzy controllers for an AGV",
        subtitle="Wijesoma & Kodagoda (IROS 2000), reproduced on an estimated Carryall model",
        sections=sections,
    )
