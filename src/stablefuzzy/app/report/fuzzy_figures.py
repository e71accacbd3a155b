"""Figures of fuzzy systems: a variable's terms and a two-input system's control surface.

Every function returns a :class:`matplotlib.figure.Figure` built directly (no pyplot, no global state, never
shown); save it with ``fig.savefig(path)``, which uses the Agg renderer for PNG.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from stablefuzzy.app.report._axes import figure_and_axes
from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.partitions import LinguisticVariable
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["plot_curve", "plot_surface", "plot_terms"]

_SAMPLES = 1001


def plot_terms(variable: LinguisticVariable, *, ax: Axes | None = None) -> Figure:
    """Plot the membership function of every term of ``variable`` over its range, one line per term.

    Piecewise-linear terms are drawn through their exact vertices (no sampling corners off); curved terms on
    1001 points.

    Parameters
    ----------
    variable : LinguisticVariable
        An input or Mamdani output variable (Sugeno output functions are not membership functions).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes; default a new figure.

    Returns
    -------
    Figure
        The figure holding the axes (lines labelled with the term names, in order).

    Raises
    ------
    ValueError
        ``variable`` has Sugeno output terms (constant / linear).
    """
    kinds = {t.mf.matlab_name for t in variable.terms}
    if kinds & {"constant", "linear"}:
        raise ParameterError(f"variable {variable.name!r}: Sugeno output functions have no membership to plot")
    fig, ax = figure_and_axes(ax, figsize=(6.4, 4.0))
    lo, hi = variable.range
    base = np.linspace(lo, hi, _SAMPLES)
    for term in variable.terms:
        x = base
        if term.mf.piecewise_linear:
            xs, _ = term.mf.vertices()
            x = np.union1d(base, xs[(xs >= lo) & (xs <= hi)])
        ax.plot(x, term.mf(x), label=term.name)
    ax.set_xlim(lo, hi)
    ax.set_ylim(-0.02, 1.05)
    ax.set_xlabel(variable.name)
    ax.set_ylabel("membership")
    ax.set_title(f"terms of {variable.name}")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=min(variable.n_terms, 9), fontsize="small")
    return fig


def _check_output(system: FuzzySystem, output: int, resolution: int, n_inputs: int, what: str) -> None:
    if system.n_inputs != n_inputs:
        raise ParameterError(
            f"system {system.name!r}: {what} needs {n_inputs} input{'s' * (n_inputs > 1)}, it has {system.n_inputs}"
        )
    if not 0 <= output < system.n_outputs:
        raise ParameterError(f"system {system.name!r}: output {output} out of range (it has {system.n_outputs})")
    if isinstance(resolution, bool) or not isinstance(resolution, int | np.integer) or resolution < 2:
        raise ParameterError(f"{what}: resolution must be an integer ≥ 2, got {resolution!r}")


def _colour_limits(system: FuzzySystem, output: int, z: np.ndarray) -> tuple[float, float]:
    """The output's range, or the values' span where the range is empty (a Sugeno output, e.g. Range=[0 0])."""
    var = system.outputs[output]
    if not var.is_empty_range:
        return var.range
    lo, hi = float(np.min(z)), float(np.max(z))
    return (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)


def plot_curve(system: FuzzySystem, *, output: int = 0, resolution: int = 401, ax: Axes | None = None) -> Figure:
    """Input → output curve of a one-input system (the 1-D control surface), evaluated exactly.

    The ``resolution`` points over the input range are joined by the vertices of piecewise-linear input terms,
    where the curve may turn sharply.

    Raises
    ------
    ValueError
        The system does not have one input, ``output`` is out of range or ``resolution`` < 2.
    NoRuleFiredError
        Some point fires no rule and the system's ``no_fire`` policy is ``"raise"``.
    """
    _check_output(system, output, resolution, 1, "an input-output curve")
    (x_var,), out_var = system.inputs, system.outputs[output]
    lo, hi = x_var.range
    x = np.linspace(lo, hi, resolution)
    for term in x_var.terms:
        if term.mf.piecewise_linear:
            xs, _ = term.mf.vertices()
            x = np.union1d(x, xs[(xs >= lo) & (xs <= hi)])
    y = system.evaluate(x[:, None])[:, output]
    fig, ax = figure_and_axes(ax, figsize=(6.4, 4.0))
    ax.plot(x, y, color="C0")
    ax.set_xlim(lo, hi)
    lo_y, hi_y = _colour_limits(system, output, y)
    if np.min(y) < lo_y or np.max(y) > hi_y:  # a Sugeno output can leave its declared range: show all of it
        lo_y, hi_y = min(lo_y, float(np.min(y))), max(hi_y, float(np.max(y)))
        pad = 0.05 * (hi_y - lo_y)  # 5 %: the extreme points stay off the frame
        lo_y, hi_y = lo_y - pad, hi_y + pad
    ax.set_ylim(lo_y, hi_y)
    ax.set_xlabel(x_var.name)
    ax.set_ylabel(out_var.name)
    ax.set_title(f"{system.name}: {out_var.name}({x_var.name})")
    ax.grid(True, alpha=0.3)
    return fig


def plot_surface(system: FuzzySystem, *, output: int = 0, resolution: int = 61, ax: Axes | None = None) -> Figure:
    """Control surface of a two-input system: heat map of one output with contour lines and a colour bar.

    The ``resolution × resolution`` grid over the input ranges is evaluated as one batch with the system's own
    (exact) defuzzification.

    Parameters
    ----------
    system : FuzzySystem
        A system with exactly two inputs.
    output : int
        Index of the output to draw.
    resolution : int
        Grid points per input, ≥ 2.
    ax : matplotlib.axes.Axes, optional
        Draw into these axes; default a new figure.

    Returns
    -------
    Figure
        The figure: a ``QuadMesh`` (the heat map), the contour set and a colour bar.

    Raises
    ------
    ValueError
        The system does not have two inputs, ``output`` is out of range or ``resolution`` < 2.
    NoRuleFiredError
        Some grid point fires no rule and the system's ``no_fire`` policy is ``"raise"``.
    """
    _check_output(system, output, resolution, 2, "a control surface")
    (x_var, y_var), out_var = system.inputs, system.outputs[output]
    xs = np.linspace(*x_var.range, resolution)
    ys = np.linspace(*y_var.range, resolution)
    gx, gy = np.meshgrid(xs, ys)  # rows follow the second input (the vertical axis)
    z = system.evaluate(np.column_stack((gx.ravel(), gy.ravel())))[:, output].reshape(gx.shape)
    fig, ax = figure_and_axes(ax, figsize=(6.4, 4.0))
    vmin, vmax = _colour_limits(system, output, z)
    mesh = ax.pcolormesh(gx, gy, z, shading="gouraud", cmap="RdBu_r", vmin=vmin, vmax=vmax)
    if np.ptp(z) > 0:
        contours = ax.contour(gx, gy, z, levels=9, colors="k", linewidths=0.6)
        ax.clabel(contours, fontsize="x-small")
    fig.colorbar(mesh, ax=ax, label=out_var.name)
    ax.set_xlabel(x_var.name)
    ax.set_ylabel(y_var.name)
    ax.set_title(f"{system.name}: {out_var.name}({x_var.name}, {y_var.name})")
    return fig
