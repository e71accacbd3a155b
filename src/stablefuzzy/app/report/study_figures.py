"""Figures of the studies (``stablefuzzy study …``), drawn from what the study wrote (``study.json``, ``members.npz``).

The studies (:mod:`stablefuzzy.app.experiments.studies`) compute and store; this module draws, and
:func:`write_study_figure` writes the figure next to the study's files (called by the CLI).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy.app.experiments.studies import METRIC_KEYS
from stablefuzzy.app.report.figures import plot_study

__all__ = ["plot_complexity", "plot_robustness", "write_study_figure"]

#: Labels of the sweep studies' figures, by the study's parameter.
_SWEEPS: dict[str, dict[str, Any]] = {
    "boundary_layer": {"xlabel": "boundary layer Φ [rad/s]", "title": "Boundary layer: accuracy vs chatter",
                       "log_x": True},
    "mf_spacing": {"xlabel": "membership density exponent (larger = denser near zero)",
                   "title": "Membership density: accuracy vs chatter"},
}


_BOX_METRICS = (("rms_error_deg", "RMS error [deg]"), ("hold_error_deg", "hold error [deg]"),
                ("max_error_deg", "max error [deg]"), ("voltage_tv_per_s", "voltage TV [V/s]"))


def plot_robustness(metrics: dict[str, NDArray[np.float64]], *, title: str) -> Figure:
    """Box plots (whiskers at p5 and p95) of four metrics per controller; ``metrics[c]`` is (N, METRIC_KEYS)."""
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
    names = list(metrics)
    for ax, (key, label) in zip(fig.subplots(2, 2).ravel(), _BOX_METRICS, strict=True):
        j = METRIC_KEYS.index(key)
        data = [x[np.isfinite(x)] for x in (metrics[c][:, j] for c in names)]
        ax.boxplot(data, whis=(5, 95), showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(names) + 1), names)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(title)
    return fig


def plot_complexity(rows: list[dict[str, Any]], *, batch: int, sampled_batch: int) -> Figure:
    """Rule counts, evaluation time per input and tracking error of the complexity study's rows."""
    fig = Figure(figsize=(11.0, 3.6), layout="constrained")
    ax_rules, ax_time, ax_err = fig.subplots(1, 3)
    names = [f"{r['controller']}\n({r['inputs']} inputs)" for r in rows]
    x = np.arange(len(rows))
    ax_rules.bar(x, [r["rules"] for r in rows], color=["tab:blue", "tab:orange"])
    ax_rules.set_ylabel("rules")
    width = 0.38
    ax_time.bar(x - width / 2, [1e6 * r["eval_batch_s"] / batch for r in rows], width,
                label=f"exact, batch {batch}")
    ax_time.bar(x + width / 2, [1e6 * r["eval_sampled_s"] / sampled_batch for r in rows], width,
                label=f"sampled (101 pts), batch {sampled_batch}")
    ax_time.set_yscale("log")
    ax_time.set_ylabel("evaluation time per input [µs]")
    ax_time.legend(fontsize=8)
    ax_err.bar(x - width / 2, [r["rms_error_deg"] for r in rows], width, label="RMS")
    ax_err.bar(x + width / 2, [r["hold_error_deg"] for r in rows], width, label="hold")
    ax_err.set_ylabel("tracking error [deg]")
    ax_err.legend(fontsize=8)
    for ax in (ax_rules, ax_time, ax_err):
        ax.set_xticks(x, names)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Rule-base complexity: P(I+D) versus three-input fuzzy PID")
    return fig


def write_study_figure(out_dir: str | Path, doc: dict[str, Any]) -> Path:
    """Draw the figure of the study ``doc`` (its ``study.json``) and write it atomically into ``out_dir``."""
    out = Path(out_dir)
    kind = doc["parameter"]
    if kind == "robustness":
        with np.load(out / "members.npz") as data:
            metrics = {c: data[f"{c}_metrics"] for c in doc["controllers"]}
        fig = plot_robustness(metrics, title=f"Robustness: {doc['samples']} plants from the uncertainty box "
                                             "(boxes: quartiles, whiskers: p5–p95)")
        path = out / "robustness.png"
    elif kind == "complexity":
        fig = plot_complexity(doc["rows"], batch=doc["batch"], sampled_batch=doc["sampled_batch"])
        path = out / "complexity.png"
    else:
        fig = plot_study(doc["rows"], parameter=kind, **_SWEEPS[kind])
        fig.axes[1].set_yscale("log")  # the chatter (voltage TV) panel: it spans orders of magnitude
        path = out / "study.png"
    with atomic_write(path, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=120)
    return path
