"""Rewrite the golden numbers of ``golden_run_e39a022.json`` after a deliberate change (tests/app/test_golden.py).

    .venv/bin/python tests/data/regenerate_golden.py "issue NN: what changed and why"

Designs the default suite, stores its synthesised fuzzy laws (``laws``), simulates exactly those laws with every
controller on the comparison plants (``runs``, as ``metrics.json`` writes them), records the SMC gains and the
eq. (12)/(14) certificates, and appends the reason to ``changes``. Run it only for a change that is meant to move
the numbers, and say in the reason which numbers moved; the test then checks the simulator and the synthesis
against them at the tolerances ``test_golden.py`` derives.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from stablefuzzy.app.config import Config, law_section
from stablefuzzy.app.experiments.paper import _jsonable, comparison_plants, run_rows
from stablefuzzy.app.experiments.population import simulate_sets
from stablefuzzy.suite import CONTROLLER_NAMES, design_controllers

PATH = Path(__file__).resolve().parent / "golden_run_e39a022.json"
FUZZY = ("fsmc", "fpd", "fpid")


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not argv[0].strip():
        print("usage: regenerate_golden.py 'the reason (which numbers moved and why)'", file=sys.stderr)
        return 2
    golden = json.loads(PATH.read_text())
    config = Config()
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build())
    laws = {n: law_section(suite.syntheses[n].law) for n in FUZZY}
    pinned = Config.model_validate({"controllers": {n: {k: laws[n][k] for k in ("output_centres", "input_scale",
                                                                                  "output_scale")} for n in FUZZY}})
    again = design_controllers(pinned.uncertainty(), pinned.design_spec(), effects=pinned.effects.build(),
                               laws=pinned.fixed_laws())
    measured, _ = simulate_sets(pinned, again, {"runs": comparison_plants(pinned)}, controllers=CONTROLLER_NAMES,
                                keep="runs")
    golden["laws"] = {n: {k: laws[n][k] for k in ("input_scale", "output_centres", "output_scale")} for n in FUZZY}
    golden["runs"] = _jsonable(run_rows(measured["runs"]))  # as metrics.json writes them (non-finite: null)
    golden["smc_gains"] = _jsonable({n: {"k1": suite.gains[n].k1, "k2": suite.gains[n].k2} for n in ("smc", "smc_ct")})
    golden["certificates"] = _jsonable({n: {"certified_lower_bound": c.certified_lower_bound,
                                            "condition": str(c.condition), "min_margin": c.min_margin,
                                            "verdict": str(c.verdict)} for n, c in sorted(suite.certificates.items())})
    golden["changes"].append(argv[0].strip())
    PATH.write_text(json.dumps(golden, indent=2, sort_keys=True, ensure_ascii=False) + "\n")
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
