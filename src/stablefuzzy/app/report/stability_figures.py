"""Figures of the stability certificates: the eq. (12) margin of a fuzzy SMC and the eq. (14) margin of a fuzzy PD.

Every function returns a :class:`matplotlib.figure.Figure` built directly (no pyplot, no global state, never
shown); save it with ``fig.savefig(path)``. The figures only draw: the numbers come from the laws and the
:class:`~stablefuzzy.stability.Certificate` passed in.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from stablefuzzy.app.report._axes import figure_and_axes
from stablefuzzy.stability import Certificate, margin_2d

__all__ = ["plot_fpd_margin", "plot_fsmc_margin"]

_SAMPLES = 2001


def _mark_points(ax: Axes, certificate: Certificate, worst: tuple[float, float],
                 witness: tuple[float, float] | None, *, color: str) -> None:
    """The least margin seen (with the proven bound in its label) and, if any, the witness of a violation."""
    ax.plot([worst[0]], [worst[1]], linestyle="none", marker="v", color=color, markersize=8,
            label=f"worst point, least margin seen {certificate.min_margin:.3g} "
                  f"(proven ≥ {certificate.certified_lower_bound:.3g})")
    if witness is not None:
        ax.plot([witness[0]], [witness[1]], linestyle="none", marker="x", color=color, markersize=10,
                markeredgewidth=2, label="witness of violation")


def plot_fsmc_margin(smc: Any, fsmc: Any, certificate: Certificate, *, ax: Axes | None = None) -> Figure:
    """The SMC law and the fuzzy SMC over s̄ ∈ [−domain, domain], with the eq. (12) margin shaded.

    Drawn: |τ_smc(s̄)| and sign(s̄)·τ_fsmc(s̄) [N·m] — the latter equals |τ_fsmc| wherever the fuzzy torque has
    the right sign, and drops below zero where it has not, so eq. (12) holds exactly where the second curve
    lies on or above the first. The band between them is shaded green where it holds and red where it fails;
    the boundary layer ±Φ is marked by dashed lines, the certificate's worst point (and its witness, when
    violated) by markers. The curves are sampled on 2001 points plus the law's kinks ±Φ and the fuzzy input's
    vertices, so no corner is cut off.

    Parameters
    ----------
    smc : SwitchingLaw
        ``torque(s_bar)`` [N·m] and ``boundary_layer`` Φ [rad/s].
    fsmc : FuzzySMCLaw
        ``torque(s_bar)`` [N·m], ``system`` and ``input_scale`` N [rad/s].
    certificate : Certificate
        Its eq. (12) certificate (from :func:`~stablefuzzy.stability.certify_fsmc`): gives the domain
        ``s_bar_max`` [rad/s], the verdict, the worst point and the witness.
    ax : matplotlib.axes.Axes, optional
        Draw into these axes; default a new figure.

    Returns
    -------
    Figure
        Two lines (``|τ_smc|``, ``sign(s̄)·τ_fsmc``), the shaded margin (one or two ``PolyCollection``), the ±Φ
        lines, the worst-point marker (and the witness marker), a legend.

    Raises
    ------
    ValueError
        ``certificate`` is not an eq. (12) certificate.
    """
    if certificate.condition != "eq12" or "s_bar_max" not in certificate.domain:
        raise ValueError(f"plot_fsmc_margin needs an eq12 certificate, got condition {certificate.condition!r}")
    domain = float(certificate.domain["s_bar_max"])
    phi = float(smc.boundary_layer)
    verts = np.asarray(fsmc.system.compiled.in_p[0, : fsmc.system.inputs[0].n_terms], dtype=np.float64)
    kinks = np.concatenate(([-phi, phi], verts.ravel() * float(fsmc.input_scale)))
    s = np.union1d(np.linspace(-domain, domain, _SAMPLES), kinks[np.abs(kinks) <= domain])
    tau_smc = np.abs(smc.torque(s))
    tau_fz = np.sign(s) * fsmc.torque(s)
    fig, ax = figure_and_axes(ax, figsize=(6.4, 4.2))
    ax.plot(s, tau_smc, color="k", label="|τ_smc|")
    ax.plot(s, tau_fz, color="C0", label="sign(s̄)·τ_fsmc")
    ok = tau_fz >= tau_smc
    ax.fill_between(s, tau_smc, tau_fz, where=ok, interpolate=True, color="C2", alpha=0.3, label="margin (eq. 12)")
    if not ok.all():
        ax.fill_between(s, tau_smc, tau_fz, where=~ok, interpolate=True, color="C3", alpha=0.5, label="violation")
    ax.axvline(-phi, color="0.4", linestyle="--", linewidth=0.8, label="boundary layer ±Φ")
    ax.axvline(phi, color="0.4", linestyle="--", linewidth=0.8)
    def on_curve(x: float) -> tuple[float, float]:
        return x, float(np.sign(x) * fsmc.torque(np.array([x]))[0])

    _mark_points(ax, certificate, on_curve(float(certificate.worst_point[0])),
                 None if certificate.witness is None else on_curve(float(certificate.witness[0])), color="C3")
    ax.set_xlim(-domain, domain)
    ax.set_xlabel("s̄ [rad/s]")
    ax.set_ylabel("torque [N·m]")
    ax.set_title(f"eq. (12): {certificate.verdict}, min margin {certificate.min_margin:.3g}")
    ax.legend(fontsize="small", loc="upper center")
    return fig


def plot_fpd_margin(
    smc: Any, fpd: Any, certificate: Certificate, *, resolution: int = 201, origin_tol: float | None = None
) -> Figure:
    """Heat map of the eq. (14) relative margin r = sign(ŝ)·τ_fpd/|τ_smc(N_s ŝ)| − 1 over the (x₁, x₂) box.

    The map is red where r < 0 (eq. (14) fails), white at r = 0 and blue where it holds (each side of 0
    scaled on its own, so a small violation stays visible beside large margins); a contour marks r = 0 when
    the sign changes. The band |x₁ + x₂| < ``origin_tol`` that the certificate excludes is left blank and
    hatched; the certificate's worst point and its witness (when violated) are marked. A colour bar gives r.

    Parameters
    ----------
    smc : SwitchingLaw
        ``torque(s_bar)`` [N·m] and ``boundary_layer`` Φ [rad/s].
    fpd : FuzzyPDLaw
        ``torque(x)`` [N·m] at normalised states x (batch, 2), ``input_scale`` N_s [rad/s], ``system``.
    certificate : Certificate
        Its certificate (from :func:`~stablefuzzy.stability.certify_fpd`): the box ``x1``, ``x2``, the verdict,
        the worst point and the witness.
    resolution : int
        Grid points per axis, ≥ 2 (evaluated as one batch).
    origin_tol : float, optional
        Half-width of the excluded band in ŝ [-]; default ``certify_fpd``'s, 0.01·Φ/N_s. Pass the value given
        to ``certify_fpd`` when it was not the default.

    Returns
    -------
    Figure
        The heat map (a ``QuadMesh``), the band, the markers, a legend and the colour bar.

    Raises
    ------
    ValueError
        ``certificate`` is not a two-input certificate or ``resolution`` < 2.
    """
    if "x1" not in certificate.domain or len(certificate.worst_point) != 2:
        raise ValueError(f"plot_fpd_margin needs a two-input certificate, got condition {certificate.condition!r}")
    if isinstance(resolution, bool) or not isinstance(resolution, int | np.integer) or resolution < 2:
        raise ValueError(f"plot_fpd_margin: resolution must be an integer ≥ 2, got {resolution!r}")
    ns = float(fpd.input_scale)
    tol = 0.01 * float(smc.boundary_layer) / ns if origin_tol is None else float(origin_tol)
    (l1, h1), (l2, h2) = certificate.domain["x1"], certificate.domain["x2"]
    x1 = np.linspace(l1, h1, resolution)
    x2 = np.linspace(l2, h2, resolution)
    g1, g2 = np.meshgrid(x1, x2)  # rows follow x2 (the vertical axis)
    pts = np.column_stack((g1.ravel(), g2.ravel()))
    band = np.abs(pts.sum(axis=1)) < tol
    r = np.full(pts.shape[0], np.nan)
    r[~band] = margin_2d(fpd.torque, lambda s_hat: smc.torque(ns * s_hat), pts[~band])
    r = np.ma.masked_invalid(r.reshape(g1.shape))
    r_min, r_max = float(r.min()), float(r.max())
    tiny = 1e-6 * max(abs(r_min), abs(r_max), 1.0)
    norm = TwoSlopeNorm(vcenter=0.0, vmin=min(r_min, -tiny), vmax=max(r_max, tiny))
    fig, ax = figure_and_axes(None, figsize=(6.4, 4.2))
    mesh = ax.pcolormesh(g1, g2, r, shading="nearest", cmap="RdBu", norm=norm)
    if r_min < 0.0 < r_max:
        ax.contour(g1, g2, r, levels=[0.0], colors="C3", linewidths=1.0)
    ax.fill_between(
        x1,
        -x1 - tol,
        -x1 + tol,
        facecolor="none",
        edgecolor="0.3",
        hatch="////",
        linewidth=0.0,
        label=f"excluded |ŝ| < {tol:.3g}",
    )
    wp, wit = certificate.worst_point, certificate.witness
    _mark_points(ax, certificate, (wp[0], wp[1]), None if wit is None else (wit[0], wit[1]), color="k")
    fig.colorbar(mesh, ax=ax, label="relative margin r [-]")
    names = [v.name for v in fpd.system.inputs]
    ax.set_xlim(l1, h1)
    ax.set_ylim(l2, h2)
    ax.set_xlabel(f"x₁ = {names[0]} (normalised)")
    ax.set_ylabel(f"x₂ = {names[1]} (normalised)")
    ax.set_title(f"{certificate.condition}: {certificate.verdict}, min margin {certificate.min_margin:.3g}")
    ax.legend(fontsize="small", loc="upper right")
    return fig
