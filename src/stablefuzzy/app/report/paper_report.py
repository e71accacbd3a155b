"""Write the outputs of the paper's experiment: metrics.json, figures, trajectories, Monte Carlo, report.html.

Files in the output directory (each written atomically: temporary file, then rename; the CLI builds the whole
set in a sibling directory and swaps it into place, :func:`stablefuzzy._atomic.atomic_directory`):

``metrics.json``                 scenario, design, runs (nominal/perturbed × controller), certificates, claims,
                                 sweeps, populations (summaries), the perturbed plant against the design box
``fig2_smc.png`` … ``fig4_fpd.png``  steer angle / tracking error / control voltage (paper Figs 2–4)
``fig5_fpd_vs_fpid.png``         fuzzy PD (dotted) and fuzzy P(I+D) (solid), as Fig. 5
``overlay.png``, ``overlay_perturbed.png``  all controllers' error and voltage; ``fpd_surface.png`` the FPD surface
``cert_fsmc.png``, ``cert_fpd.png``  the eq. (12) and eq. (14) margins
``sweep_boundary_layer.png``, ``sweep_input_spacing.png``  the trend sweeps
``trajectories/NAME.csv``        every controller's run (members 0 = nominal, 1 = perturbed)
``monte_carlo.npz``              every population's plant parameters and per-plant metrics
``report.html``                  self-contained (images as data URIs)
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from stablefuzzy._atomic import atomic_write
from stablefuzzy._pool import SharedPool
from stablefuzzy.app.experiments.jobs import Jobs
from stablefuzzy.app.experiments.paper import PLANTS, RUN_CONTROLLERS, PaperResult, write_json_atomic
from stablefuzzy.app.report.figures import plot_overlay, plot_response, plot_study, plot_two_responses
from stablefuzzy.app.report.fuzzy_figures import plot_surface
from stablefuzzy.app.report.html import write_report
from stablefuzzy.app.report.paper_sections import METRIC_COLUMNS, sections
from stablefuzzy.app.report.stability_figures import plot_fpd_margin, plot_fsmc_margin
from stablefuzzy.cache import ResultCache
from stablefuzzy.plant.params import PARAMETER_NAMES

__all__ = ["METRIC_COLUMNS", "figure_recipes", "figures", "metric_rows", "render_pngs", "write_outputs"]

_DPI = 110


#: How a figure is drawn: (plot function, positional args, keyword args).
Recipe = tuple[Callable[..., Figure], tuple[Any, ...], dict[str, Any]]


def figure_recipes(result: PaperResult) -> dict[str, Recipe]:
    """file name → how to draw it (:data:`Recipe`), for the figures of the module docstring."""
    res = result.results
    suite = result.suite
    smc_law = suite.smc_law
    bl, mf = result.sweeps["boundary_layer"].rows(), result.sweeps["input_spacing"].rows()
    return {
        "fig2_smc.png": (plot_response, (res["smc"],),
                         {"title": "Fig. 2 — sliding mode controller with boundary layer"}),
        "fig3_fsmc.png": (plot_response, (res["fsmc"],), {"title": "Fig. 3 — fuzzy sliding mode controller"}),
        "fig4_fpd.png": (plot_response, (res["fpd"],), {"title": "Fig. 4 — fuzzy PD controller"}),
        "fig5_fpd_vs_fpid.png": (plot_two_responses, (res["fpd"], res["fpid"]),
                                 {"labels": ("fuzzy PD", "fuzzy P(I+D)"),
                                  "title": "Fig. 5 — fuzzy PD (dotted) and fuzzy P(I+D) (solid)"}),
        "overlay.png": (plot_overlay, (res,), {"title": "All controllers, nominal plant"}),
        "overlay_perturbed.png": (plot_overlay, (res,), {"title": "All controllers, perturbed plant", "member": 1}),
        "fpd_surface.png": (plot_surface, (suite.syntheses["fpd"].law.system,), {}),
        "cert_fsmc.png": (plot_fsmc_margin, (smc_law, suite.syntheses["fsmc"].law, suite.certificates["fsmc"]), {}),
        "cert_fpd.png": (plot_fpd_margin, (smc_law, suite.syntheses["fpd"].law, suite.certificates["fpd"]), {}),
        "sweep_boundary_layer.png": (plot_study, (bl,), {"parameter": "boundary_layer", "log_x": True,
                                                         "xlabel": "boundary layer Φ [rad/s]",
                                                         "title": "SMC: boundary-layer width"}),
        "sweep_input_spacing.png": (plot_study, (mf,), {"parameter": "input_spacing",
                                                        "xlabel": "membership density exponent [1]",
                                                        "title": "Fuzzy SMC: membership density near zero"}),
    }


def figures(result: PaperResult) -> dict[str, Figure]:
    """file name → Figure, for the files of the module docstring."""
    return {name: fn(*args, **kwargs) for name, (fn, args, kwargs) in figure_recipes(result).items()}


def render_pngs(result: PaperResult, *, cache: ResultCache | None = None,
                pool: SharedPool | None = None) -> dict[str, bytes]:
    """file name → the PNG of each figure; with a ``cache``, a figure drawn before from the same data by the same
    code, matplotlib release and rcParams is read from it (drawing the figures is most of a repeated run). The
    others are drawn in ``pool``'s processes where given (the run's, still running: the same bytes as drawn
    here, rcParams included, which the workers do not change), else here."""
    import matplotlib

    style = (matplotlib.__version__, repr(sorted(matplotlib.rcParams.items())), _DPI)
    recipes = figure_recipes(result)
    todo = list(recipes.values())
    drawn = Jobs(cache=cache, pool=pool).map("figure-png", _draw, todo, keys=[(*r, style) for r in todo])
    return dict(zip(recipes, drawn, strict=True))


def _draw(recipe: Recipe) -> bytes:
    """The PNG of one figure recipe (fn, args, kwargs) of :func:`figure_recipes` (run in a worker process)."""
    fn, args, kwargs = recipe
    return _png(fn(*args, **kwargs))


def metric_rows(result: PaperResult) -> list[dict[str, object]]:
    """One row per plant and controller with the metric columns."""
    return [
        {"plant": plant, "controller": name, **{c: result.runs[plant][name][c] for c in METRIC_COLUMNS}}
        for plant in PLANTS
        for name in RUN_CONTROLLERS
    ]


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=_DPI)
    return buffer.getvalue()


def _write_bytes(path: Path, data: bytes) -> None:
    with atomic_write(path, binary=True) as fh:
        fh.write(data)


def _write_monte_carlo(result: PaperResult, path: Path) -> None:
    arrays: dict[str, np.ndarray] = {"parameter_names": np.array(PARAMETER_NAMES)}
    for name, pop in result.populations.items():
        arrays[f"{name}/plant_values"] = pop.values
        for controller, rows in pop.metrics.items():
            for key, values in rows.items():
                arrays[f"{name}/{controller}/{key}"] = values
    with atomic_write(path, binary=True) as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub: savez(file, *arrays, ...)


def write_outputs(result: PaperResult, out_dir: str | os.PathLike[str], *, cache: ResultCache | None = None,
                  pool: SharedPool | None = None) -> Path:
    """Write every output file into ``out_dir`` (created); returns the report's path. ``cache``: where the
    figures are read from where drawn before; ``pool``: the processes that draw the others (:func:`render_pngs`)."""
    out = Path(out_dir)
    (out / "trajectories").mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "metrics.json", result.metrics_document())
    for name, res in result.results.items():
        res.save_csv(out / "trajectories" / f"{name}.csv")
    _write_monte_carlo(result, out / "monte_carlo.npz")
    pngs = render_pngs(result, cache=cache, pool=pool)
    for fname, data in pngs.items():
        _write_bytes(out / fname, data)
    return write_report(
        out / "report.html",
        title="stablefuzzy — stable fuzzy controllers for an AGV",
        subtitle="Wijesoma & Kodagoda (IROS 2000), reproduced on an estimated Carryall model",
        sections=sections(result, pngs),
    )
