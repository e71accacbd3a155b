"""Regenerate the result tables of docs/controllers.md from a ``stablefuzzy run`` (re-run before a release).

    python docs/generate_results.py                   # runs the default experiment (docs/timings.md), rewrites
    python docs/generate_results.py results/metrics.json   # from an existing run's metrics.json (and README's
                                                           # figure from results/fig5_fpd_vs_fpid.png)
    python docs/generate_results.py --check [metrics.json]  # exit 1 if the docs differ from the run

The tables live between ``<!-- results:NAME -->`` and ``<!-- /results:NAME -->`` markers; everything else in
the file is hand-written and must not quote numbers these tables do not show. ``tests/app/experiments/
test_paper.py`` checks that the committed tables are those of the current code's default run.
"""

from __future__ import annotations

import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

DOC = Path(__file__).resolve().parent / "controllers.md"
#: README's figure: copied from the run's directory when the tables come from its ``metrics.json``.
FIGURE = Path(__file__).resolve().parent / "fig5_fpd_vs_fpid.png"
NAMES = ("pi", "pd", "pid", "smc", "smc_ct", "fsmc", "fpd", "fpid")
LABELS = {"pi": "PI", "pd": "PD", "pid": "PID", "smc": "SMC", "smc_ct": "SMC_CT", "fsmc": "FSMC", "fpd": "FPD",
          "fpid": "FP(I+D)"}


def _num(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.{digits}f}"


def _sig(x: Any) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "∞" if isinstance(x, float) and math.isinf(x) else "—"
    return f"{x:.3g}"


def runs_table(doc: dict[str, Any]) -> str:
    """The nominal/perturbed metrics of every controller (RMS, max, raw and settled hold, TV/s)."""
    nom, per = doc["runs"]["nominal"], doc["runs"]["perturbed"]
    head = ("| controller | RMS [°] nom | RMS [°] pert | max [°] nom | max [°] pert | hold, raw [°] nom | "
            "hold, raw [°] pert | settled nom / pert | TV/s [V/s] nom | TV/s [V/s] pert |")
    rows = [head, "|" + "---|" * 10]
    for n in NAMES:
        a, b = nom[n], per[n]
        settled = f"{'yes' if a['hold_settled'] else 'no'} / {'yes' if b['hold_settled'] else 'no'}"
        rows.append(f"| {LABELS[n]} | {_num(a['rms_error_deg'])} | {_num(b['rms_error_deg'])} | "
                    f"{_num(a['max_error_deg'])} | {_num(b['max_error_deg'])} | {_num(a['hold_error_deg'])} | "
                    f"{_num(b['hold_error_deg'])} | {settled} | {_num(a['voltage_tv_per_s'])} | "
                    f"{_num(b['voltage_tv_per_s'])} |")
    return "\n".join(rows)


def claims_table(doc: dict[str, Any]) -> str:
    """The claims with verdict, statistic, interval, band and plants; a trend's effect size (the ratio of its
    metric between the sweep's ends) with its interval and threshold beside ρ."""
    rows = ["| claim | verdict | statistic [95 % interval] | band | effect [95 % interval] | effect band | plants |",
            "|---|---|---|---|---|---|---|"]

    def stat(c: dict[str, Any]) -> str:
        lo, hi = c["ci"]
        ci = "no interval" if lo is None or hi is None else f"[{_sig(lo)}, {_sig(hi)}]"
        return f"{_sig(c['statistic'])} {ci}"

    def band(b: list[Any]) -> str:
        return f"[{_sig(b[0])}, {'∞' if b[1] is None else _sig(b[1])}]"

    for c in doc["claims"]:
        e = c.get("effect")
        effect = (stat(e), band(e["band"])) if e else ("—", "—")
        at = c.get("verdict_at_design")
        verdict = f"**{c['verdict']}**" + (f" (at the run's design: {at})" if at and at != c["verdict"] else "")
        rows.append(f"| {c['claim']} | {verdict} | {stat(c)} | {band(c['band'])} | {effect[0]} | "
                    f"{effect[1]} | {c['n_plants']} |")
    return "\n".join(rows)


def grid_table(doc: dict[str, Any]) -> str:
    """The similarity claims at every design of the design grid (``claims.design_grid``): the ratio, its
    interval and the verdict there."""
    judged = [c for c in doc["claims"] if c.get("design_grid")]
    if not judged:
        return "(no design grid in this run)"
    names = [c["claim"].split(" (")[0] for c in judged]
    rows = ["| design | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for j, point in enumerate(judged[0]["design_grid"]):
        cells = []
        for c in judged:
            p = c["design_grid"][j]
            cells.append("not designed" if p["verdict"] is None else
                         f"{_sig(p['statistic'])} [{_sig(p['ci'][0])}, {_sig(p['ci'][1])}] {p['verdict']}")
        label = point["design"] + (" (the run's)" if point["default"] else "")
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    rows.append("| **over the grid** | " + " | ".join(f"**{c['verdict']}**" for c in judged) + " |")
    return "\n".join(rows)


def certificates_table(doc: dict[str, Any]) -> str:
    """Per certified law: eq. (12)/(14) (verdict, proven margin), Theorem S (verdict, condition, band) and the
    share of the nominal / perturbed run inside each certified region."""
    rows = ["| law | eq. (12)/(14) | proven margin | inside, nom / pert | Theorem S (Ts) | condition, plant box "
            "| band of s̄ [rad/s] | inside, nom / pert |", "|---|---|---|---|---|---|---|---|"]

    def share(d: dict[str, Any] | None) -> str:
        if not d:
            return "—"
        return " / ".join("—" if d[p] is None else f"{d[p]:.0%}" for p in ("nominal", "perturbed"))

    for n, c in doc["certificates"].items():
        samp, inside = c["sampled"], c["trajectory_inside"]
        cond = c.get("condition", "—")
        eq = f"{cond} **{c['verdict']}**" if "verdict" in c else "—"
        margin = _sig(c["certified_lower_bound"]) if "certified_lower_bound" in c else "—"
        which = samp["region"].get("condition", "—") if samp["region"] else "—"
        if samp["region"]:
            from stablefuzzy.stability.sampled_text import box_words

            which += f", {box_words(samp['region'])}"
        rows.append(f"| {LABELS[n]} | {eq} | {margin} | {share(inside.get('continuous'))} | "
                    f"**{samp['verdict']}** ({_sig(samp['period'] * 1e3)} ms) | {which} | {_sig(samp['band'])} | "
                    f"{share(inside.get('sampled'))} |")
    return "\n".join(rows)


def syntheses_table(doc: dict[str, Any]) -> str:
    """Per synthesised fuzzy law: the output scale G, the margin requested and the largest ratio |τ_fuzzy|/|τ_smc|
    (outside the first input term) — the numbers the prose of the document refers to."""
    rows = ["| law | G [N·m] | margin | largest ratio |", "|---|---|---|---|"]
    for n, s in doc["design"]["synthesis"].items():
        rows.append(f"| {LABELS[n]} | {_num(s['output_scale'], 1)} | {_sig(s['margin'])} | {_num(s['max_ratio'])} |")
    return "\n".join(rows)


def history_table(doc: dict[str, Any]) -> str:
    """The design history the run carries (``data/design_history.toml``, :mod:`stablefuzzy.app.history`)."""
    from stablefuzzy.app.history import history_table as render_history

    return render_history(doc["design_history"])


TABLES: dict[str, Callable[[dict[str, Any]], str]] = {"runs": runs_table, "claims": claims_table, "grid": grid_table,
                                                      "certificates": certificates_table,
                                                      "syntheses": syntheses_table, "history": history_table}


def render(text: str, doc: dict[str, Any]) -> str:
    """``text`` with every marked table replaced by its rendering of ``doc``."""
    for name, fn in TABLES.items():
        pattern = re.compile(rf"(<!-- results:{name} -->\n)(?:.*?\n)?(<!-- /results:{name} -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"{DOC}: no <!-- results:{name} --> … <!-- /results:{name} --> block")
        text = pattern.sub(lambda m, fn=fn: m.group(1) + fn(doc) + "\n" + m.group(2), text)
    return text


def _document(path: str | None) -> dict[str, Any]:
    if path is not None:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    from stablefuzzy.app.config import Config
    from stablefuzzy.app.experiments.paper import _jsonable, run_paper

    return json.loads(json.dumps(_jsonable(run_paper(Config()).metrics_document())))


def main(argv: list[str]) -> int:
    check = "--check" in argv
    args = [a for a in argv if a != "--check"]
    doc = _document(args[0] if args else None)
    old = DOC.read_text(encoding="utf-8")
    new = render(old, doc)
    if check:
        if new != old:
            print(f"{DOC} is out of date: run python docs/generate_results.py", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new, encoding="utf-8")
    figure = Path(args[0]).parent / FIGURE.name if args else None
    if figure is not None and figure.exists():  # README's figure, from the same run
        FIGURE.write_bytes(figure.read_bytes())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
