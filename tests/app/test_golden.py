"""Golden numbers: ``stablefuzzy run``'s metrics and certificates equal those stored before the redesign.

``tests/data/golden_run_e39a022.json`` was written by ``stablefuzzy run`` (default configuration) at commit
e39a022, before issue 9's redesign (one composed SteerController, the suite's registry, the core/app split).
The redesign changes the shape, not the numbers: every metric and certificate must come out the same, to
rounding (rtol 1e-9: the integral of the P(I+D) and the sums are the same operations in the same order).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.paper import run_paper

GOLDEN = json.loads((Path(__file__).resolve().parents[1] / "data" / "golden_run_e39a022.json").read_text())


@pytest.fixture(scope="module")
def document() -> dict:
    return run_paper(Config()).metrics_document()


def _same(golden: float | None, value: float | None) -> bool:
    if golden is None:  # metrics.json writes a non-finite number (never settled: inf) as null
        return value is None or not math.isfinite(value)
    return value is not None and math.isclose(golden, value, rel_tol=1e-9, abs_tol=1e-12)


def test_run_metrics_match_the_golden_numbers(document: dict) -> None:
    diffs = [
        (plant, name, key, value, document["runs"][plant][name][key])
        for plant, rows in GOLDEN["runs"].items()
        for name, row in rows.items()
        for key, value in row.items()
        if not _same(value, document["runs"][plant][name][key])
    ]
    assert diffs == []


def test_certificates_and_gains_match_the_golden_numbers(document: dict) -> None:
    for name, golden in GOLDEN["certificates"].items():
        cert = document["certificates"][name]
        assert cert["verdict"] == golden["verdict"] and cert["condition"] == golden["condition"]
        assert _same(cert["certified_lower_bound"], golden["certified_lower_bound"]), name
    for name, golden in GOLDEN["smc_gains"].items():
        assert _same(document["design"]["smc_gains"][name]["k1"], golden["k1"]), name
