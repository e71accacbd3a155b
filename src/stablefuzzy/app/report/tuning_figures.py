"""Figures and page of the tuning study (``stablefuzzy study tuning``), drawn from what the study wrote: its
``tuning.json`` document (:mod:`stablefuzzy.app.experiments.tuning_study`).

- :func:`plot_front` — one law: every simulated candidate of both searches in (mean RMS, mean voltage TV) on the
  search population, by status (certified incumbent, certified after the lift, not certified, simulated only)
  and search, the default design as a star, each search's design ringed, and the non-dominated front of the
  simulated candidates as a step line (not all of its points are certified);
- :func:`write_tuning_report` — ``tuning_front_LAW.png`` per law and the self-contained ``tuning.html``: the
  table, the verdicts, what is proven and what is not.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stablefuzzy._atomic import atomic_write
from stablefuzzy.app.experiments.tuning_study import COMPARED
from stablefuzzy.app.report.html import Image, Paragraph, Section, Table, write_report

__all__ = ["plot_front", "write_tuning_report"]

_LABELS = {"rms_error_deg": "RMS [deg]", "voltage_tv_per_s": "TV [V/s]", "hold_error_deg": "hold [deg]"}
_COLOUR = {"de": "C0", "random": "C1"}
#: Marker, size and legend text of each kind of status.
_KINDS = {"incumbent": ("o", 42, "certified incumbent"),
          "certified": ("s", 30, "certified, not the incumbent"),
          "not certified": ("x", 30, "not certified"),
          "simulated": (".", 16, "simulated (never certified)")}


def _kind(candidate: Mapping[str, Any]) -> str:
    """Which marker: the incumbents, the other certified candidates, the failed certificates, the rest."""
    if candidate["status"] == "incumbent":
        return "incumbent"
    if candidate["certified"]:
        return "certified"
    return "not certified" if candidate["status"].startswith("not certified") else "simulated"


def _design(block: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    [row] = [d for d in block["designs"] if d["design"] == name]
    return row


def plot_front(block: Mapping[str, Any]) -> Figure:
    """One law's candidates and front in (mean RMS [deg], mean TV [V/s]) on the search population."""
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.subplots()
    cands = block["candidates"]
    for method, colour in _COLOUR.items():
        for kind, (marker, size, text) in _KINDS.items():
            pts = [(c["rms_error_deg"], c["voltage_tv_per_s"]) for c in cands
                   if c["method"] == method and _kind(c) == kind]
            if pts:
                x, y = np.array(pts).T
                ax.scatter(x, y, marker=marker, s=size, color=colour, alpha=0.8, label=f"{method}: {text}")
    front = np.array([(cands[i]["rms_error_deg"], cands[i]["voltage_tv_per_s"]) for i in block["front"]])
    if front.size:
        ax.plot(front[:, 0], front[:, 1], drawstyle="steps-post", color="0.3", lw=1.0,
                label="front of simulated candidates (not all certified)")
    for method, colour in _COLOUR.items():
        goals = _design(block, method)["search_goals"]
        if goals is not None:
            ax.scatter([goals["rms_error_deg"]], [goals["voltage_tv_per_s"]], s=160, facecolors="none",
                       edgecolors=colour, linewidths=1.6, label=f"{method}: its design")
    default = _design(block, "default")["search_goals"]
    if default is not None:
        ax.scatter([default["rms_error_deg"]], [default["voltage_tv_per_s"]], marker="*", s=220, color="black",
                   zorder=5, label="default design")
    ax.set_xlabel("mean tracking RMS error [deg]")
    ax.set_ylabel("mean steer-voltage total variation [V/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{block['law']}: candidates on the search population")
    return fig


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def _interval(stat: Mapping[str, Any] | None) -> str:
    if stat is None or stat["ci"][0] is None:
        return "—"
    lo, hi = stat["ci"]
    return f"[{lo:.3g}, {hi:.3g}]"


def _mean(stat: Mapping[str, Any] | None) -> object:
    return None if stat is None else stat["mean"]


def _design_table(doc: Mapping[str, Any]) -> Table:
    header = ["law", "design", "status", "candidates", "certificates"]
    for g in _LABELS:
        header += [f"{_LABELS[g]} mean", "95 % interval"]
    header += ["proven margin", "sampled-data", "band [rad/s]"]
    rows: list[list[object]] = []
    for block in doc["laws"]:
        for d in block["designs"]:
            ev = d.get("evaluation") or {}
            row: list[object] = [block["law"], d["design"], d["status"], d["candidates"], d["certificates"]]
            for g in _LABELS:
                row += [_mean(ev.get(g)), _interval(ev.get(g))]
            rows.append([*row, d["proven_margin"], d["sampled_verdict"], d["sampled_band_rad_per_s"]])
    return Table(rows=rows, header=header, digits=3,
                 caption=f"Every design on the evaluation population ({doc['eval_plants']} plants, seed "
                         f"{doc['eval_seed']}): means with 95 % bootstrap intervals; what each search spent")


def _verdict_table(doc: Mapping[str, Any]) -> Table:
    header = ["law", "design", "against"]
    for g in COMPARED:
        header += [f"Δ {_LABELS[g]}", "95 % interval"]
    header += ["verdict", "note"]
    rows: list[list[object]] = []
    for block in doc["laws"]:
        for c in block["comparisons"]:
            row: list[object] = [block["law"], c["design"], c["against"]]
            for g in COMPARED:
                row += [_mean(c[g]), _interval(c[g])]
            rows.append([*row, c["verdict"], c.get("note", "")])
    return Table(rows=rows, header=header, digits=3,
                 caption="Paired per-plant differences (design − against) on the evaluation population: "
                         "'dominates' when both intervals lie below 0, 'does not dominate' when either lies above "
                         "0, else 'inconclusive'; 'same design' when the search returned the law it is compared "
                         "with")


def _proof_table(doc: Mapping[str, Any]) -> Table:
    rows: list[list[object]] = []
    for block in doc["laws"]:
        for d in block["designs"]:
            if d["condition"] is None:
                rows.append([block["law"], d["design"], "—", "nothing to prove: no design", "—", "—"])
                continue
            eq = f"{'holds' if d['eq_holds'] else 'does not hold'}, proven lower bound {d['proven_margin']:.4g}"
            rows.append([block["law"], d["design"], d["condition"], eq, d["sampled_verdict"],
                         d["sampled_band_rad_per_s"]])
    return Table(rows=rows, header=["law", "design", "condition", f"certificate (design margin {doc['margin']:g})",
                                    "sampled-data (Theorem S)", "band [rad/s]"], digits=4,
                 caption="What is proven: each design's eq. (12)/(14) certificate and sampled-data certificate")


def _unproven(doc: Mapping[str, Any]) -> str:
    parts = []
    for block in doc["laws"]:
        front = [block["candidates"][i] for i in block["front"]]
        bare = sum(not c["certified"] for c in front)
        parts.append(f"{block['law']}: {bare} of the {len(front)} points of the front and "
                     f"{sum(not c['certified'] for c in block['candidates'])} of the {len(block['candidates'])} "
                     "simulated candidates are not certified")
    return ("What is not proven: the fronts are of simulated candidates. A candidate is fully certified only when "
            "it would have led the search (the certificates are spent on those); the others carry no proof, and "
            "a front point without one is a simulated outcome, not a certified design. " + "; ".join(parts) + ".")


def _setting(doc: Mapping[str, Any]) -> str:
    objective = ", ".join(f"{k} × {v:g}" for k, v in doc["objective"].items())
    return (f"Per law: the default (hand) design; the certified tuner with differential evolution ({doc['budget']} "
            f"candidates); seeded random search with up to {doc['random_budget']} candidates but no more full "
            f"certificates than the DE run spent. Searches on {doc['plants']} plants (the nominal and draws from "
            f"the box, seed {doc['seed']}), objective {objective} (each relative to the default design). The "
            f"designs are then compared on {doc['eval_plants']} other plants (seed {doc['eval_seed']}), the "
            f"intervals from {doc['bootstrap']['resamples']} bootstrap resamples (none below 5 plants).")


def write_tuning_report(directory: str | Path, doc: Mapping[str, Any]) -> list[Path]:
    """Write ``tuning_front_LAW.png`` for every law and ``tuning.html`` into ``directory``."""
    out = Path(directory)
    figures: list[tuple[Path, bytes, str]] = []
    for block in doc["laws"]:
        png = _png(plot_front(block))
        figures.append((out / f"tuning_front_{block['law']}.png", png,
                        f"{block['law']}: every simulated candidate of both searches on the search population, the "
                        "default design (star) and the front of the simulated candidates (not all certified)"))
    for path, png, _ in figures:
        with atomic_write(path, binary=True) as fh:
            fh.write(png)
    failed = [f"{b['law']}: {d['status']}" for b in doc["laws"] for d in b["designs"] if d["status"] not in
              ("designed", "certified")]
    sections: Sequence[Section] = [
        Section("Designs", [Paragraph(_setting(doc)), _design_table(doc),
                            *([Paragraph("; ".join(failed) + ".")] if failed else [])]),
        Section("Verdicts", [_verdict_table(doc)]),
        Section("What is proven", [_proof_table(doc), Paragraph(_unproven(doc))]),
        Section("Fronts", [Image(png, caption=caption) for _, png, caption in figures]),
    ]
    page = write_report(out / "tuning.html", title="Tuning study", sections=sections)
    return [*(p for p, _, _ in figures), page]
