"""The (figure, axes) pair every figure function draws on: new ones, or the caller's axes and their figure."""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["figure_and_axes"]


def figure_and_axes(ax: Axes | None, *, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    """A new constrained-layout figure of ``figsize`` [in] with one axes, or ``ax`` and the Figure owning it."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    owner: object = ax.figure  # a Figure, or a SubFigure whose .figure is the Figure that owns it
    while not isinstance(owner, Figure):
        if owner is None:
            raise TypeError("the axes belong to no Figure")
        owner = getattr(owner, "figure", None)
    return owner, ax
