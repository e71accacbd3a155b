"""Figures of fuzzy systems: what is drawn, and that it renders to a PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure

from stablefuzzy.app.report.fuzzy_figures import plot_curve, plot_surface, plot_terms
from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition
from stablefuzzy.io import load_fis

DATA = Path(__file__).resolve().parents[2] / "data"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def table1_fpd() -> FuzzySystem:
    edot, e, u = (uniform_partition(name, 9) for name in ("edot", "e", "u"))
    return FuzzySystem(inputs=(edot, e), outputs=(u,), rules=rules_from_table(diagonal_rule_table(9)), name="fpd")


def test_plot_terms_draws_one_exact_line_per_term(tmp_path: Path) -> None:
    var = table1_fpd().inputs[0]
    fig = plot_terms(var)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert [line.get_label() for line in lines] == list(var.term_names)
    for line, term in zip(lines, var.terms, strict=True):
        x, y = line.get_xdata(), line.get_ydata()
        assert x.min() == -1.0 and x.max() == 1.0  # the variable's range
        np.testing.assert_array_equal(y, term.mf(x))  # the plotted values are the memberships
        assert y[x == term.mf.peak][0] == 1.0  # the vertex itself is drawn, not cut off by sampling
    assert ax.get_legend() is not None
    fig.savefig(tmp_path / "terms.png")
    assert (tmp_path / "terms.png").read_bytes().startswith(PNG_SIGNATURE)


def test_plot_terms_into_given_axes_and_curved_terms() -> None:
    tipper = load_fis(DATA / "tipper.fis")
    fig = Figure()
    axes = fig.subplots(1, 2)
    assert plot_terms(tipper.inputs[0], ax=axes[0]) is fig
    assert plot_terms(tipper.inputs[1], ax=axes[1]) is fig
    assert len(axes[0].get_lines()) == 3 and len(axes[1].get_lines()) == 2
    with pytest.raises(ValueError, match="Sugeno"):
        plot_terms(load_fis(DATA / "tippersg.fis").outputs[0])


def test_plot_surface_shows_the_evaluated_grid(tmp_path: Path) -> None:
    system = table1_fpd()
    fig = plot_surface(system, resolution=21)
    main, colorbar = fig.axes
    (mesh,) = [c for c in main.collections if isinstance(c, QuadMesh)]
    g = np.linspace(-1.0, 1.0, 21)
    ge, gd = np.meshgrid(g, g)  # rows: second input (e), columns: first input (edot)
    expected = system.evaluate(np.column_stack((ge.ravel(), gd.ravel())))[:, 0].reshape(21, 21)
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(21, 21), expected)
    assert len(main.collections) > 1  # contour lines on top of the heat map
    assert main.get_xlabel() == "edot" and main.get_ylabel() == "e"
    assert colorbar.get_ylabel() == "u"
    path = tmp_path / "surface.png"
    fig.savefig(path)
    assert path.stat().st_size > 1000 and path.read_bytes().startswith(PNG_SIGNATURE)


def test_plot_surface_second_output_and_errors() -> None:
    shower = load_fis(DATA / "shower.fis")
    fig = plot_surface(shower, output=1, resolution=5)
    assert fig.axes[1].get_ylabel() == "hot"
    with pytest.raises(ValueError, match="2 inputs"):
        plot_surface(load_fis(DATA / "sugeno1.fis"))
    with pytest.raises(ValueError, match="output 2"):
        plot_surface(shower, output=2)
    with pytest.raises(ValueError, match="resolution"):
        plot_surface(shower, resolution=1)


def test_plot_curve_of_a_one_input_system() -> None:
    system = load_fis(DATA / "sugeno1.fis")
    fig = plot_curve(system, resolution=11)
    (ax,) = fig.axes
    (line,) = ax.get_lines()
    x, y = line.get_xdata(), line.get_ydata()
    np.testing.assert_array_equal(y, system.evaluate(x[:, None])[:, 0])  # the plotted values are the outputs
    assert x[0] == -5.0 and x[-1] == 5.0 and ax.get_xlabel() == "input" and ax.get_ylabel() == "output"
    with pytest.raises(ValueError, match="1 input"):
        plot_curve(table1_fpd())
