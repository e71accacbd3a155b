"""Figures of the stability certificates: what is drawn, where the markers are, and that they render to PNG."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import PolyCollection, QuadMesh
from matplotlib.figure import Figure

from _stability_designs import FSMC_DOMAIN, SMC, synthesised_fsmc
from stablefuzzy.app.report.stability_figures import plot_fpd_margin, plot_fsmc_margin
from stablefuzzy.controllers.laws import FuzzyPDLaw
from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition
from stablefuzzy.stability import certify_fpd, certify_fsmc, margin_2d

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _lines(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines()}


def test_fsmc_margin_figure_of_a_certified_design(tmp_path: Path) -> None:
    result = synthesised_fsmc(1.0)
    law, cert = result.law, result.certificate
    fig = plot_fsmc_margin(SMC, law, cert)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    lines = _lines(ax)
    smc_line, fz_line = lines["|τ_smc|"], lines["sign(s̄)·τ_fsmc"]
    s = smc_line.get_xdata()
    assert s.min() == -FSMC_DOMAIN and s.max() == FSMC_DOMAIN
    assert SMC.boundary_layer in s and -SMC.boundary_layer in s  # the kink itself is drawn
    np.testing.assert_array_equal(smc_line.get_ydata(), np.abs(SMC.torque(s)))
    np.testing.assert_array_equal(fz_line.get_ydata(), np.sign(s) * law.torque(s))
    (shade,) = [c for c in ax.collections if isinstance(c, PolyCollection)]  # holds: only the margin is shaded
    assert shade.get_label() == "margin (eq. 12)"
    phi_lines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert sorted(float(ln.get_xdata()[0]) for ln in phi_lines) == [-SMC.boundary_layer, SMC.boundary_layer]
    (worst,) = [ln for label, ln in lines.items() if label.startswith("worst point")]
    assert worst.get_xdata()[0] == cert.worst_point[0]
    assert not any(label.startswith("witness") for label in lines)
    assert ax.get_legend() is not None
    fig.savefig(tmp_path / "fsmc.png")
    data = (tmp_path / "fsmc.png").read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000  # a drawn figure, not an empty canvas


def test_fsmc_margin_figure_shows_a_violation() -> None:
    result = synthesised_fsmc(1.0)
    weak = dataclasses.replace(result.law, output_scale=0.9 * result.law.output_scale)
    cert = certify_fsmc(SMC, weak, domain=FSMC_DOMAIN)
    assert cert.verdict == "violated"
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_fsmc_margin(SMC, weak, cert, ax=ax) is fig
    labels = [c.get_label() for c in ax.collections if isinstance(c, PolyCollection)]
    assert labels == ["margin (eq. 12)", "violation"]
    (witness,) = [ln for ln in ax.get_lines() if ln.get_label() == "witness of violation"]
    assert witness.get_xdata()[0] == cert.witness[0]


def _small_fpd(scale: float) -> FuzzyPDLaw:
    """A 5×5 Table-1 fuzzy PD on uniform partitions (cheap to certify), N_s = Φ / 0.5."""
    system = FuzzySystem(
        (uniform_partition("edot", 5), uniform_partition("e", 5)),
        (uniform_partition("tau", 5),),
        rules_from_table(diagonal_rule_table(5)),
        name="fpd5",
    )
    return FuzzyPDLaw(system=system, input_scale=SMC.boundary_layer / 0.5, output_scale=scale)


def test_fpd_margin_figure(tmp_path: Path) -> None:
    law = _small_fpd(40.0)  # too weak where the SMC law saturates: violated, with a witness
    cert = certify_fpd(SMC, law)
    assert cert.verdict == "violated"
    fig = plot_fpd_margin(SMC, law, cert, resolution=51)
    main, colorbar = fig.axes
    assert colorbar.get_ylabel() == "relative margin r [-]"
    (mesh,) = [c for c in main.collections if isinstance(c, QuadMesh)]
    g = np.linspace(-1.0, 1.0, 51)
    g1, g2 = np.meshgrid(g, g)  # rows follow x2
    pts = np.column_stack((g1.ravel(), g2.ravel()))
    band = 0.01 * SMC.boundary_layer / law.input_scale
    r = mesh.get_array().reshape(51, 51)
    inside = (np.abs(pts.sum(axis=1)) < band).reshape(51, 51)
    assert inside.any() and np.all(np.ma.getmaskarray(r) == inside)  # the band is left blank, nothing else
    expected = margin_2d(law.torque, lambda s: SMC.torque(law.input_scale * s), pts[~inside.ravel()])
    np.testing.assert_array_equal(np.ma.compressed(r), expected)  # the plotted values are the margins
    assert mesh.norm.vmin < 0.0 < mesh.norm.vmax  # violations and margins on either side of white
    labels = {ln.get_label(): ln for ln in main.get_lines()}
    (worst,) = [ln for label, ln in labels.items() if label.startswith("worst point")]
    assert (worst.get_xdata()[0], worst.get_ydata()[0]) == cert.worst_point
    assert (labels["witness of violation"].get_xdata()[0], labels["witness of violation"].get_ydata()[0]) == (
        cert.witness
    )
    (band_patch,) = [c for c in main.collections if c.get_label().startswith("excluded")]
    assert f"{band:.3g}" in band_patch.get_label()
    fig.savefig(tmp_path / "fpd.png")
    data = (tmp_path / "fpd.png").read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000


def test_fpd_margin_figure_rejects_bad_arguments() -> None:
    law = _small_fpd(40.0)
    cert = certify_fpd(SMC, law)
    with pytest.raises(ValueError, match="resolution"):
        plot_fpd_margin(SMC, law, cert, resolution=1)
    fsmc_cert = synthesised_fsmc(1.0).certificate
    with pytest.raises(ValueError, match="two-input"):
        plot_fpd_margin(SMC, law, fsmc_cert)
    with pytest.raises(ValueError, match="eq12"):
        plot_fsmc_margin(SMC, synthesised_fsmc(1.0).law, cert)
