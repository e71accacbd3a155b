"""The paper's experiment end to end (the default configuration): outputs, report, metrics, claims."""

import base64
import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.design_grid import grid_specs
from stablefuzzy.app.experiments.paper import RUN_CONTROLLERS
from stablefuzzy.app.report.paper_report import write_outputs

FIGURES = (
    "fig2_smc.png",
    "fig3_fsmc.png",
    "fig4_fpd.png",
    "fig5_fpd_vs_fpid.png",
    "overlay.png",
    "fpd_surface.png",
    "cert_fsmc.png",
    "cert_fpd.png",
)
RUN_KEYS = (
    "rms_error_deg",
    "max_error_deg",
    "iae_deg_s",
    "hold_error_deg",
    "overshoot_deg",
    "settling_time_s",
    "voltage_tv_per_s",
    "voltage_hf_fraction",
    "energy_v2s",
    "saturated_fraction",
    "vdot_positive_fraction",
    "settled_hold_error_deg",
    "hold_settled",
    "hold_command_drift_v",
    "hunting",
    "hunting_period_s",
    "max_steer_angle_deg",
)


pytestmark = pytest.mark.slow  # the full paper run (once per session: the paper_run fixture); make test-all


@pytest.fixture(scope="module")
def outputs(tmp_path_factory, paper_run):
    out = tmp_path_factory.mktemp("results")
    report = write_outputs(paper_run, out)
    return paper_run, out, report


def test_files_exist_and_are_not_empty(outputs):
    _, out, report = outputs
    for name in (*FIGURES, "metrics.json", "report.html"):
        assert (out / name).stat().st_size > 1000, name
    for name in RUN_CONTROLLERS:
        assert (out / "trajectories" / f"{name}.csv").stat().st_size > 1000
    assert not list(out.glob(".*.tmp"))  # no temporary file left behind
    assert report == out / "report.html"


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        for k in ("href", "src"):
            if a.get(k, "").startswith(("http://", "https://")):
                self.links.append(a[k])


def test_report_is_self_contained(outputs):
    _, out, _ = outputs
    parser = _Collect()
    parser.feed((out / "report.html").read_text(encoding="utf-8"))
    assert len(parser.imgs) >= len(FIGURES)
    for src in parser.imgs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert parser.links == []


def _verdict(ci, band):
    """The three-valued verdict, written out again here (not imported): inside, outside or straddling."""
    lo, hi = ci
    b_lo, b_hi = band[0], math.inf if band[1] is None else band[1]
    if lo is None or hi is None:
        return "inconclusive"
    if b_lo <= lo and hi <= b_hi:
        return "holds"
    if hi < b_lo or lo > b_hi:
        return "does not hold"
    return "inconclusive"


def test_metrics_json_shape_and_values(outputs):
    _result, out, _ = outputs
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc) >= {"scenario", "runs", "certificates", "claims", "sweeps", "populations",
                        "perturbed_vs_design_box"}
    for plant in ("nominal", "perturbed"):
        for name in RUN_CONTROLLERS:
            row = doc["runs"][plant][name]
            assert set(row) >= set(RUN_KEYS)
            assert isinstance(row["hold_settled"], bool) and isinstance(row["hunting"], bool)
            # No controller reaches the ±10 V limit on either plant: the clip does none of the work (the command
            # is clipped, so a bound on the voltage itself could not fail).
            assert row["saturated_fraction"] == 0.0, (plant, name)
    for name in ("fsmc", "fpd", "fpid"):
        assert doc["certificates"][name]["holds"] is True
        assert doc["certificates"][name]["min_margin"] >= 0.05 - 1e-6  # the synthesis margin
    for name in RUN_CONTROLLERS:  # every controller tracks the 20° trapezoid on the nominal plant within 3.5°
        assert doc["runs"]["nominal"][name]["rms_error_deg"] < 3.5, name
    # K₂ of eq. (8) from the steering linkage's Ṁω (issue 25): > 0, and the closed form ½ bound|Ṁω| / ρ_min
    from stablefuzzy.controllers.gains import OperatingEnvelope, inertia_rate_bound
    from stablefuzzy.plant import ParameterUncertainty

    gains = doc["design"]["smc_gains"]
    k2 = 0.5 * inertia_rate_bound(ParameterUncertainty.load(), OperatingEnvelope()) / gains["smc"]["terms"]["rho_min"]
    for name in ("smc", "smc_ct"):
        assert gains[name]["k2"] == pytest.approx(k2, rel=1e-12) and k2 > 0.1


def test_claims_follow_the_schema_and_each_verdict_agrees_with_its_interval(outputs):
    _, out, _ = outputs
    claims = json.loads((out / "metrics.json").read_text())["claims"]
    assert len(claims) == 11  # 3 similarities, 4 trends, the hold claim at 3 read-outs, robustness
    base = {"claim", "verdict", "holds", "statistic", "ci", "band", "n_plants", "evidence"}
    grid_size = len(grid_specs(Config()))
    for c in claims:
        trend = " give" in c["claim"]
        similar = " ≈ " in c["claim"]
        assert set(c) == (base | {"effect"} if trend else base | {"design_grid", "verdict_at_design"} if similar
                          else base), c["claim"]
        expected = _verdict(c["ci"], c["band"])
        if trend:  # the trend needs its effect size too: both must hold, either failing fails it
            eff = _verdict(c["effect"]["ci"], c["effect"]["band"])
            assert c["effect"]["verdict"] == eff
            expected = ("does not hold" if "does not hold" in (expected, eff) else
                        "holds" if expected == eff == "holds" else "inconclusive")
        if similar:  # judged at every design of the grid too: holds at all, at none, or depends on the design
            assert c["verdict_at_design"] == expected and len(c["design_grid"]) == grid_size
            seen = {expected}
            for row in c["design_grid"]:
                if row["verdict"] is not None:
                    assert row["verdict"] == _verdict(row["ci"], c["band"]), row["design"]
                    seen.add(row["verdict"])
            expected = (seen.pop() if len(seen) == 1 else "depends on the design"
                        if {"holds", "does not hold"} <= seen else "inconclusive")
        assert c["verdict"] == expected, c["claim"]
        assert c["holds"] is {"holds": True, "does not hold": False}.get(c["verdict"])
        assert c["evidence"] and isinstance(c["n_plants"], int)
    robust = next(c for c in claims if "PID suffers most" in c["claim"])
    for name in RUN_CONTROLLERS:  # every controller of the suite is compared
        assert f"{name} ×" in robust["evidence"], name
    assert "OUTSIDE the design box" in robust["evidence"] and robust["n_plants"] == 100


def test_trend_sweeps_have_six_points_or_more(outputs):
    _, out, _ = outputs
    doc = json.loads((out / "metrics.json").read_text())
    for key in ("boundary_layer", "input_spacing"):
        assert len(doc["sweeps"][key]) >= 6
    trends = [c for c in doc["claims"] if " give" in c["claim"]]
    assert len(trends) == 4 and all(c["n_plants"] == Config().claims.sweep_plants for c in trends)
    for key in ("boundary_layer", "input_spacing"):  # every point says what Theorem S proves of it
        assert all(row["sampled"] in ("holds", "violated", "small_signal_unstable", "undecided")
                   for row in doc["sweeps"][key])
    chatter = [c for c in trends if "chatter" in c["claim"]]
    for c, key in zip(chatter, ("boundary_layer", "input_spacing"), strict=True):
        for row in doc["sweeps"][key]:
            if row["sampled"] != "holds":  # the points left out of the chatter trend are named
                assert f"{row['value']:g} ({row['sampled']})" in c["evidence"]


def test_hold_claim_compares_settled_plants_only(outputs):
    """n_plants of the P(I+D) claim = the plants of the long-hold scenario where both controllers settled,
    counted from monte_carlo.npz; in the default scenario's short holds the FP(I+D) does not settle."""
    _, out, _ = outputs
    claims = json.loads((out / "metrics.json").read_text())["claims"]
    holds = [c for c in claims if c["claim"].startswith("P(I+D)")]
    lengths = Config().claims.hold_lengths()
    assert len(holds) == len(lengths)
    assert all(f"read {h:g} s" in c["claim"] for h, c in zip(lengths, holds, strict=True))
    first, hold = holds[0], holds[-1]  # the last read-out is the simulated hold, the one monte_carlo.npz holds
    with np.load(out / "monte_carlo.npz") as z:
        both = (z["settle/fpd/hold_settled"] == 1) & (z["settle/fpid/hold_settled"] == 1)
        fpid_settled = z["settle/fpid/hold_settled"] == 1
        settled_fpid = z["settle/fpid/settled_hold_error_deg"]
        raw_fpid = z["settle/fpid/hold_error_deg"]
        short_settled = z["box/fpid/hold_settled"]
    assert hold["n_plants"] == int(both.sum())
    # a settled figure exists exactly where the hold settled; the raw read-out exists everywhere
    assert np.array_equal(np.isfinite(settled_fpid), fpid_settled) and np.isfinite(raw_fpid).all()
    if hold["n_plants"] < 5:
        assert hold["verdict"] == "inconclusive"
    assert f"FP(I+D) on {int(short_settled.sum())}/200" in first["evidence"]


def test_report_states_what_a_reviewer_needs(outputs):
    result, out, _ = outputs
    text = (out / "report.html").read_text(encoding="utf-8")
    for fragment in ("Figure 2. Sliding mode controller", "Figure 3. Fuzzy sliding mode", "Figure 4. Fuzzy PD",
                     "Figure 5. Fuzzy PD (dotted)", "OUTSIDE the uncertainty box",
                     "settling time [s]", "5 Hz cut-off", "null = not settled", "proven margins and certified regions",
                     "steer_friction_rolling", "RMS error [°]", "friction-free loop"):
        assert fragment in text, fragment
    # Whether a controller failed to break the steer away (largest |γ| below 5 % of the profile) is said
    # either way: by name, or that every controller moved it on every plant.
    amp = np.degrees(abs(result.config.scenario.profile.amplitude))
    stuck = any(row["max_steer_angle_deg"] < 0.05 * amp for rows in result.runs.values() for row in rows.values())
    assert ("never breaks the steer away" in text) or (not stuck and "Every controller moved the steer" in text)
    words = re.sub(r'src="data:[^"]*"', "", text)  # the text without the embedded images
    for bad in ("np.float64", "{&#x27;", " nan", "NaN"):
        assert bad not in words, bad


def test_the_docs_result_tables_are_those_of_this_run(outputs):
    """docs/controllers.md's tables are generated (docs/generate_results.py); stale numbers fail here."""
    import importlib.util

    _, out, _ = outputs
    root = Path(__file__).resolve().parents[3]
    spec = importlib.util.spec_from_file_location("generate_results", root / "docs" / "generate_results.py")
    assert spec is not None and spec.loader is not None
    generator = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generator)
    text = (root / "docs" / "controllers.md").read_text(encoding="utf-8")
    doc = json.loads((out / "metrics.json").read_text())
    assert generator.render(text, doc) == text, "re-run: python docs/generate_results.py"


def test_certificates_of_what_runs_and_the_share_of_the_run_inside_their_regions(outputs):
    """Every sampled law has its Theorem-S entry; the share inside the fuzzy PD's eq. (14) region, recounted
    from the written trajectories (e = γ_d − γ, ė = ω_d − ω, the box |λe| ≤ N_s, |ė| ≤ N_s), is the stored one."""
    import csv

    _result, out, _ = outputs
    certs = json.loads((out / "metrics.json").read_text())["certificates"]
    for name in ("smc", "fsmc", "fpd", "fpid"):
        assert certs[name]["sampled"]["verdict"] in ("holds", "small_signal_unstable", "undecided"), name
        assert certs[name]["sampled"]["period"] == pytest.approx(0.01)
    fpd = certs["fpd"]
    rows = [(r["coefficients"], r["bound"]) for r in fpd["region"]["constraints"]]
    lam = fpd["region"]["lambda_per_s"]
    with (out / "trajectories" / "fpd.csv").open() as fh:
        recs = list(csv.DictReader(fh))
    for member, plant in enumerate(("nominal", "perturbed")):
        inside = n = 0
        for r in (r for r in recs if int(r["member"]) == member):
            e = float(r["reference_position_steer"]) - float(r["states_gamma"])
            edot = float(r["reference_velocity_steer"]) - float(r["states_omega"])
            n += 1
            inside += all(abs(c.get("e", 0.0) * e + c.get("edot", 0.0) * edot) <= b for c, b in rows)
        assert fpd["trajectory_inside"]["continuous"][plant] == pytest.approx(inside / n, abs=1e-12), plant
        assert lam == 5.0
    assert "Sampled-data certificates at Ts" in (out / "report.html").read_text()


def test_the_full_run_matches_the_golden_numbers(outputs) -> None:
    """The whole default ``run`` (tests/app/test_golden.py): the controllers no optimiser touches at the
    simulator's tolerance, the synthesised laws within the synthesis's stopping rule of the golden ones."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "test_golden.py"
    spec = importlib.util.spec_from_file_location("golden_checks", path)
    assert spec is not None and spec.loader is not None
    golden = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(golden)
    result, _, _ = outputs
    doc = result.metrics_document()
    assert golden.golden_diffs(doc["runs"], names=tuple(n for n in RUN_CONTROLLERS if n not in golden.FUZZY)) == []
    golden.assert_laws_near_golden(result.suite.syntheses)
