"""Invariant ellipsoids of the sampled Lur'e loop with a sector gain and bounded disturbances (a small SDP).

For each plant point p, the loop over one period (:mod:`.axis`) is

    x⁺ = (A_p + κ B_p C) x + B_p ν + Σ_j D_pj w_j + ξ,   |w_j| ≤ w̄, |ν| ≤ ν̄, ‖ξ‖₂ ≤ ε_p,

κ ∈ [α, β] chosen anew every sample (the law's sector, :mod:`.slope`), w_j the mean of the continuous
disturbance w(t) over the j-th of m sub-intervals (D_pj = ∫_{sub j} e^{F(Ts−t)} E dt at its centre), ξ what the
variation of e^{F(Ts−t)} E inside the sub-intervals can add (ε_p, a sound bound, :func:`_column_error`).

**Lemma** (S-procedure; Boyd et al. 1994, sec. 6.1; Nazin, Polyak & Topunov 2007). If P ≻ 0, 0 < a < 1,
μ_i ≥ 0 with Σ μ_i ≤ 1 − a and, for κ = α and κ = β and every p,

    M_p(κ) = [A_κ  D̃]ᵀ P [A_κ  D̃] − diag(a P, μ) ⪯ 0        (D̃ = [B ν̄, D w̄, ε I])

then V(x) = xᵀPx satisfies V⁺ ≤ a V + (1 − a) for every admissible κ, ν, w, ξ: every level set V ≤ c, c ≥ 1,
is invariant, and every trajectory in it enters V ≤ 1 (V − 1 shrinks by a each sample). M_p is convex in κ
(a PSD quadratic form of an affine function), so the two ends suffice, also for a κ that changes every sample.

A candidate P (common to all plant points) is searched by an SDP (the open Clarabel solver, called directly) that
minimises the extent of V ≤ 1 along the surface, C P⁻¹ Cᵀ, subject to the LMIs with a margin and to
P ⪰ cⱼᵀcⱼ/bⱼ² (V ≤ 1 inside the constraints |cⱼ x| ≤ bⱼ); a is tried on a grid. **Every claim is then checked
with NumPy** on the returned P: P ≻ 0 and the largest eigenvalue of each M_p(κ) < 0 (``eigvalsh``), and
c_max = minⱼ bⱼ² / (cⱼ P⁻¹ cⱼᵀ) > 1 is computed from P: the region V ≤ c_max satisfies every constraint and
the band V ≤ 1 gives |s̄| ≤ √(C P⁻¹ Cᵀ).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from stablefuzzy.stability.axis import SampledLoop

__all__ = ["SUB_INTERVALS", "Invariance", "centre_columns", "check", "disturbance_columns", "invariance",
           "with_columns", "with_level"]

#: Contraction factors a of V per sample tried, as rates σ [1/s]: a = exp(−2σ Ts).
RATES = (0.5, 1.5, 3.0)
SUB_INTERVALS = _SUB = 4  # sub-intervals of the disturbance
#: A rate is skipped where the loops' spectral radius ρ has ρ² > a·(1 + _RHO_SLACK) (:func:`invariance`): far
#: beyond the rounding of the verification's eigenvalues, so no verified P can exist there.
_RHO_SLACK = 1e-6
_GRID = 100  # grid points per sub-interval for the error bound ε


@dataclass(frozen=True, slots=True)
class Invariance:
    """What the verified P proves (module docstring).

    Attributes
    ----------
    proven : bool
        P ≻ 0, every M_p(κ) ≺ 0 and c_max > 1, checked with NumPy.
    contraction : float
        a [-].
    band : float
        Ultimate bound of |s̄| on V ≤ 1 [rad/s].
    c_max : float
        Largest level of V inside the constraints [-].
    extents : dict
        Largest |state| on V ≤ c_max (the certified region), by state name, and ``s_bar``; ``band_extents`` the same
        on V ≤ 1.
    worst_eigenvalue : float
        Largest eigenvalue of the M_p(κ) [-] (< 0 when proven).
    p, mu : ndarray
        The P and the multipliers μ verified.
    """

    proven: bool
    contraction: float
    band: float
    c_max: float
    extents: dict[str, float]
    band_extents: dict[str, float]
    worst_eigenvalue: float
    p: NDArray[np.float64]
    mu: NDArray[np.float64]


def _columns(loop: SampledLoop) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """D (n, m): the sub-interval columns of the disturbance, and sound per-component bounds ε (3,) of the rest.

    For t' in a grid cell [t, t + δ] of a sub-interval with centre t_c, g(t') = e^{F(Ts−t')} E equals
    e^{F(Ts−t−δ)} e^{F(δ − (t'−t))} E, so |gᵢ(t') − gᵢ(t_c)| ≤ |gᵢ(t + δ) − gᵢ(t_c)| + ‖Φᵢ‖ (e^{‖F‖δ} − 1) ‖E‖
    with Φ = e^{F(Ts−t−δ)} (row i); integrated over the cells this bounds |∫ (gᵢ(t) − gᵢ(t_c)) w(t) dt| / w̄.
    """
    f, e, ts = loop.continuous, loop.disturbance, loop.period
    h = ts / _SUB
    nf = float(np.linalg.norm(f, 2))
    cell = h / _GRID
    grow = np.expm1(nf * cell) * np.linalg.norm(e)
    centres, d = _centres(loop)
    # Φ = e^{F(Ts − t)} at the end t = (j + 1) h − i·cell of each grid cell i of each sub-interval j (one batch)
    ends = ts - (np.arange(_SUB)[:, None] + 1) * h + np.arange(_GRID)[None, :] * cell
    phi = expm(f[None] * ends.reshape(-1)[:, None, None]).reshape(_SUB, _GRID, 3, 3)
    eps = cell * (np.abs(phi @ e - centres[:, None, :]) + np.linalg.norm(phi, axis=3) * grow).sum(axis=(0, 1))
    return d, eps


def _centres(loop: SampledLoop) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """e^{F(Ts − t_c)} E at the sub-intervals' centres (m, 3), and D = the sub-interval columns (n, m)."""
    h = loop.period / _SUB
    times = loop.period - (np.arange(_SUB) + 0.5) * h
    centres = expm(loop.continuous[None] * times[:, None, None]) @ loop.disturbance
    return centres, loop.embed @ (h * centres).T


def centre_columns(loop: SampledLoop) -> NDArray[np.float64]:
    """D (n, m): the disturbance's sub-interval columns at their centres (module docstring)."""
    return _centres(loop)[1]


def _m_matrix(p, a_k, dt, contraction, mu):
    g = np.hstack((a_k, dt))
    n = a_k.shape[0]
    blk = np.zeros_like(g.T @ g)
    blk[:n, :n] = contraction * p
    blk[n:, n:] = np.diag(mu)
    return g.T @ p @ g - blk


def disturbance_columns(loop: SampledLoop, w_bar: float, nu_bar: float) -> NDArray[np.float64]:
    """D̃ = [B ν̄, D w̄, diag(ε) w̄]: the bounded inputs of one period, each scaled to |·| ≤ 1 (module docstring)."""
    d, eps = loop.columns if loop.columns is not None else _columns(loop)
    return np.hstack((nu_bar * loop.b[:, None], w_bar * d, w_bar * loop.embed * eps[None, :]))


def _disturbance(loop: SampledLoop, w_bar: float, nu_bar: float) -> tuple[NDArray[np.float64], int]:
    return disturbance_columns(loop, w_bar, nu_bar), 4 + _SUB


def _svec(mats: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clarabel's PSD-triangle vector of symmetric matrices (..., N, N): the upper triangle by columns, the
    off-diagonal entries × √2."""
    n = mats.shape[-1]
    rows, cols = np.triu_indices(n)  # row ≤ col, by rows: reorder by column, then row
    order = np.lexsort((rows, cols))
    r, c = rows[order], cols[order]
    scale = np.where(r == c, 1.0, np.sqrt(2.0))
    return mats[..., r, c] * scale


def _basis(n: int) -> NDArray[np.float64]:
    """The symmetric basis E_k (k over i ≤ j) with P = Σ p_k E_k, (n(n+1)/2, n, n)."""
    i, j = np.triu_indices(n)
    e = np.zeros((i.size, n, n))
    e[np.arange(i.size), i, j] = 1.0
    e[np.arange(i.size), j, i] = 1.0
    return e


def _lmi_block(a_k, dt, contraction, basis, n_mu, margin=0.0):
    """The S-procedure LMI [[(1 − θ) diag(aP, μ), Gᵀ P], [P G, P]] ⪰ 0 (G = [A_κ D̃], θ = ``margin``) as its
    matrices per variable (P's basis, then μ; t absent), (variables, N, N)."""
    n, m = a_k.shape[0], dt.shape[1]
    g = np.hstack((a_k, dt))
    size = n + m + n
    nb = basis.shape[0]
    mats = np.zeros((nb + n_mu, size, size))
    pg = basis @ g  # E_k G, (nb, n, n + m)
    mats[:nb, :n, :n] = (1.0 - margin) * contraction * basis
    mats[:nb, n + m:, :n + m] = pg
    mats[:nb, :n + m, n + m:] = pg.transpose(0, 2, 1)
    mats[:nb, n + m:, n + m:] = basis
    idx = np.arange(n_mu)
    mats[nb + idx, n + idx, n + idx] = 1.0 - margin
    return mats


def _solve(loops, kappas, rows, dts, contraction, margin=0.0):
    """The SDP of the module docstring, handed to Clarabel as its conic form (variables p, μ, t).

    Every constraint is a PSD cone M(x) = M₀ + Σ x_v M_v ⪰ 0 (Clarabel: s = b − A x with b = svec M₀,
    A = −svec M_v) or a sign; minimise t with [[t, C], [Cᵀ, P]] ⪰ 0.
    """
    import clarabel  # type: ignore[import-untyped]  # deferred: only the sampled-data certificate needs it
    from scipy import sparse

    n = loops[0].a.shape[0]
    n_mu = dts[0].shape[1]
    basis = _basis(n)
    nb = basis.shape[0]
    nv = nb + n_mu + 1
    blocks_a: list[NDArray[np.float64]] = []
    blocks_b: list[NDArray[np.float64]] = []
    cones: list[Any] = []

    def psd(m0: NDArray[np.float64], mats: NDArray[np.float64], first: int) -> None:
        cols = np.zeros((m0.shape[0] * (m0.shape[0] + 1) // 2, nv))
        cols[:, first:first + mats.shape[0]] = -_svec(mats).T
        blocks_a.append(cols)
        blocks_b.append(_svec(m0))
        cones.append(clarabel.PSDTriangleConeT(m0.shape[0]))

    sign = np.zeros((1 + n_mu, nv))  # Σμ ≤ 1 − a, μ ≥ 0
    sign[0, nb:nb + n_mu] = 1.0
    sign[1:, nb:nb + n_mu] = -np.eye(n_mu)
    blocks_a.append(sign)
    blocks_b.append(np.r_[1.0 - contraction, np.zeros(n_mu)])
    cones.append(clarabel.NonnegativeConeT(1 + n_mu))
    psd(-1e-9 * np.eye(n), basis, 0)
    for loop, dt in zip(loops, dts, strict=True):
        for k in kappas:
            mats = _lmi_block(loop.closed(k), dt, contraction, basis, n_mu, margin)
            psd(-1e-9 * np.eye(mats.shape[1]), mats, 0)
    for c, b in rows:
        psd(-1.0001 * np.outer(c, c) / b**2, basis, 0)
    c_s = loops[0].c
    m0 = np.zeros((n + 1, n + 1))
    m0[0, 1:], m0[1:, 0] = c_s, c_s
    mats = np.zeros((nb + n_mu + 1, n + 1, n + 1))
    mats[:nb, 1:, 1:] = basis
    mats[-1, 0, 0] = 1.0
    psd(m0, mats, 0)
    a_mat = sparse.csc_matrix(np.vstack(blocks_a))
    q = np.zeros(nv)
    q[-1] = 1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(sparse.csc_matrix((nv, nv)), q, a_mat, np.concatenate(blocks_b), cones, settings)
    sol = solver.solve()
    done = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved,
            clarabel.SolverStatus.InsufficientProgress, clarabel.SolverStatus.MaxIterations)
    if sol.status not in done:  # an iterate short of the tolerances is still worth verifying (_verify)
        return None, None
    x = np.asarray(sol.x)
    p = np.tensordot(x[:nb], basis, axes=1)
    return p, np.maximum(x[nb:nb + n_mu], 0.0)


def _verify(loops, kappas, rows, dts, contraction, p, mu, more_rows=()) -> Invariance:
    p = 0.5 * (p + p.T)
    worst = -np.inf
    if np.linalg.eigvalsh(p).min() > 0 and mu.sum() <= 1 - contraction:
        for loop, dt in zip(loops, dts, strict=True):
            for k in kappas:
                worst = max(worst, float(np.linalg.eigvalsh(_m_matrix(p, loop.closed(k), dt, contraction, mu)).max()))
    else:
        worst = np.inf
    p_inv = np.linalg.inv(p)
    c_max = min(b**2 / float(c @ p_inv @ c) for c, b in rows)
    if len(more_rows):
        cs = np.array([c for c, _ in more_rows])
        bs = np.array([b for _, b in more_rows])
        c_max = min(c_max, float(np.min(np.where(bs > 0, bs, 0.0) ** 2 / np.einsum("ri,ij,rj->r", cs, p_inv, cs))))
    loop = loops[0]
    return Invariance(proven=bool(worst < 0 and c_max > 1), contraction=contraction,
                      band=float(np.sqrt(float(loop.c @ p_inv @ loop.c))), c_max=float(c_max),
                      extents=_extents(p_inv, loop, c_max), band_extents=_extents(p_inv, loop, 1.0),
                      worst_eigenvalue=worst, p=p, mu=mu)


def _extents(p_inv: NDArray[np.float64], loop: SampledLoop, level: float) -> dict[str, float]:
    """Largest |state| and |s̄| on V ≤ level."""
    out = {name: float(np.sqrt(level * p_inv[j, j])) for j, name in enumerate(loop.names)}
    out["s_bar"] = float(np.sqrt(level * float(loop.c @ p_inv @ loop.c)))
    return out


def with_level(inv: Invariance, c_max: float, loop: SampledLoop) -> Invariance:
    """``inv`` with its region's level c_max replaced (a smaller one proven elsewhere, :mod:`.lmi_box`)."""
    return dataclasses.replace(inv, c_max=float(c_max), proven=bool(inv.worst_eigenvalue < 0 and c_max > 1),
                               extents=_extents(np.asarray(np.linalg.inv(inv.p), dtype=np.float64), loop, c_max))


def check(
    loops: list[SampledLoop], inv: Invariance, *, kappas: tuple[float, float],
    rows: list[tuple[NDArray[np.float64], float]], w_bar: float, nu_bar: float,
    more_rows: Sequence[tuple[NDArray[np.float64], float]] = (),
) -> Invariance:
    """Verify with NumPy the P and μ of ``inv`` on (other) plant points ``loops`` (module docstring); ``more_rows``
    enter c_max only (the rows between samples, :mod:`.between`)."""
    dts = [_disturbance(loop, w_bar, nu_bar)[0] for loop in loops]
    return _verify(loops, kappas, rows, dts, inv.contraction, inv.p, inv.mu, more_rows)


def invariance(
    loops: list[SampledLoop], *, kappas: tuple[float, float], rows: list[tuple[NDArray[np.float64], float]],
    w_bar: float, nu_bar: float, rates: tuple[float, ...] = RATES,
    more_rows: Sequence[tuple[NDArray[np.float64], float]] = (), margin: float = 0.0,
) -> Invariance | None:
    """The verified invariant ellipsoid common to the plant points ``loops`` with the smallest band, or None.

    Parameters
    ----------
    loops : list of SampledLoop
        The discrete loops of the plant points (same state layout).
    kappas : (float, float)
        The sector [α, β] of the law's gain [N·m·s/rad].
    rows : list of (row, bound)
        Constraints |row·x| ≤ bound where the sector and the linear model hold.
    w_bar, nu_bar : float
        Bounds of the continuous disturbance w [N·m] and of the band torque ν [N·m].
    rates : tuple of float
        σ [1/s] tried, a = exp(−2σ Ts).
    more_rows : list of (row, bound)
        Constraints that enter c_max only, not the SDP (the rows between samples, :mod:`.between`).
    margin : float
        θ: the search asks for Gᵀ P G ⪯ (1 − θ) diag(aP, μ), room for what lies between the plant points
        (:mod:`.lmi_box`); the verification is the plain LMI.
    """
    dts = [_disturbance(loop, w_bar, nu_bar)[0] for loop in loops]
    # The LMI's leading block is a·P ⪰ A_κᵀ P A_κ at every point and sector end, which needs ρ(A_κ)² ≤ a: a rate
    # the loops' spectral radius exceeds has no solution — and no iterate of it passes the verification (the
    # plain LMI, P ≻ 0, strict): skipping its SDP changes no result (the integral laws' slow mode, issue 23).
    rho2 = max(float(np.max(np.abs(np.linalg.eigvals(loop.closed(k))))) ** 2 for loop in loops for k in kappas)
    best: Invariance | None = None
    for sigma in rates:
        a = float(np.exp(-2.0 * sigma * loops[0].period))
        if rho2 > a * (1.0 + _RHO_SLACK):
            continue
        p, mu = _solve(loops, kappas, rows, dts, a, margin)
        if p is None:
            continue
        got = _verify(loops, kappas, rows, dts, a, p, mu, more_rows)
        if got.proven and (best is None or got.band < best.band):
            best = got
    return best


def with_columns(loop: SampledLoop) -> SampledLoop:
    """The loop with its disturbance columns computed once (they do not depend on P)."""
    return dataclasses.replace(loop, columns=_columns(loop))
