"""The paper's experiment end to end (the default configuration): outputs, report, metrics, claims."""

import base64
import json
from html.parser import HTMLParser

import numpy as np
import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.paper import RUN_CONTROLLERS, run_paper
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
)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    result = run_paper(Config())
    report = write_outputs(result, out)
    return result, out, report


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


def test_metrics_json_shape_and_values(outputs):
    result, out, _ = outputs
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc) >= {"scenario", "runs", "certificates", "claims"}
    for plant in ("nominal", "perturbed"):
        for name in ("pid", "smc", "fsmc", "fpd", "fpid", "smc_ct"):
            row = doc["runs"][plant][name]
            assert set(row) >= set(RUN_KEYS)
            assert 0.0 <= row["saturated_fraction"] <= 1.0
    for name in ("fsmc", "fpd", "fpid"):
        assert doc["certificates"][name]["holds"] is True
        assert doc["certificates"][name]["min_margin"] >= 0.05 - 1e-6  # the synthesis margin
    assert {c["claim"] for c in doc["claims"]} >= {"P(I+D) lowers the hold error of FPD"}
    assert all(isinstance(c["holds"], bool) and c["evidence"] for c in doc["claims"])
    # Every controller keeps within the ±10 V command range and tracks the 20° trapezoid on the nominal plant.
    for name, res in result.results.items():
        assert np.abs(res.voltage).max() <= 10.0 + 1e-12, name
        assert doc["runs"]["nominal"][name]["rms_error_deg"] < 3.5, name
