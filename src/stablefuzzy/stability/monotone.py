"""Bounds of second order over boxes: the centroid's slope enclosure and the mean-value forms built on it.

The first-order enclosure (:func:`~stablefuzzy.stability.continuous.enclose`) bounds the fuzzy output and the
SMC law over a box *separately*: eq. (14)'s relative condition τ_fuzzy ≥ (1 + m)·τ_smc(ŝ) next to the excluded
band |ŝ| < origin_tol then needs boxes whose ŝ-range is a small fraction of origin_tol (the law's range over a
box alone is (s_hi − s_lo)/s_lo of its value), ≈ 10⁶ boxes of 3·10⁻⁵ along the anti-diagonal. Here the
difference φ(x) = σ·(τ_fuzzy(x) − (1 + m)·τ_smc(N·ŝ(x))) (σ the side of the band) is bounded as one function:

- its gradient over the box lies in an interval vector G (:func:`slopes`, the exact centroid's Clarke gradient
  enclosed by :mod:`stablefuzzy.fuzzy._pl_slopes`, minus the law's slope range);
- by Lebourg's mean-value theorem φ(x) = φ(v) + ⟨ξ, x − v⟩ with ξ ∈ G, for any v in the box;
- :func:`corner_lower`: v the corner that makes every term ⟨ξᵢ, xᵢ − vᵢ⟩ ≥ 0 where the sign of Gᵢ is known (so
  φ is bounded below by its exact value at one point when φ is monotone on the box), the least term otherwise;
- :func:`edge_lower`: for a box that reaches into the band, v on the band's edge σŝ = e and ξ = κσ(1, …, 1) + η
  with κ ≥ 0: ⟨ξ, x − v⟩ = κ(σŝ(x) − e) + ⟨η, x − v⟩, the first term ≥ 0 on the part of the box outside the band.

φ(v) is one exact point evaluation, so what decides a box is the variation of the gradient over it (second
order), not the variation of the law's value (first order): near the band the boxes can be ≈ 10³ times wider.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.fuzzy._chunks import c_writeable
from stablefuzzy.fuzzy._pl_bounds import mamdani_enclose
from stablefuzzy.fuzzy._pl_integrate import AGG_MAX
from stablefuzzy.fuzzy._pl_slopes import mamdani_slopes
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["corner_lower", "edge_lower", "slopes", "supports_slopes"]

Array = NDArray[np.float64]


def supports_slopes(system: FuzzySystem) -> bool:
    """Whether :func:`slopes` applies: exact piecewise-linear Mamdani, min implication, max aggregation."""
    if not (system.is_exact and system.compiled.inputs_pl):
        return False
    ops = system.compiled.packed_i[7:11]
    return bool(ops[2] == 0 and ops[3] == AGG_MAX)


def slopes(system: FuzzySystem, lo: Array, hi: Array, *, centroid: tuple[Array, Array] | None = None
           ) -> tuple[Array, Array]:
    """Sound bounds of the gradient of the crisp output over boxes of inputs (module docstring).

    Parameters
    ----------
    system : FuzzySystem
        :func:`supports_slopes` must hold.
    lo, hi : ndarray, shape (batch, n_in)
        The boxes, in the units of the inputs.
    centroid : (ndarray, ndarray), each (batch, n_out), optional
        Bounds of the output over the boxes, when the caller has them (:func:`enclose`'s); computed otherwise.

    Returns
    -------
    (ndarray, ndarray), each (batch, n_out, n_in)
        ∂u/∂xᵢ lies between them everywhere on the box (±inf where nothing may fire on it).
    """
    lo, hi = c_writeable(np.asarray(lo, dtype=np.float64)), c_writeable(np.asarray(hi, dtype=np.float64))
    c = system.compiled
    if centroid is None:
        box = mamdani_enclose(lo, hi, c.packed_f, c.packed_i)
        centroid = (box[..., 0], box[..., 1])
    out, status = mamdani_slopes(lo, hi, np.ascontiguousarray(np.stack(centroid, axis=-1)), c.packed_f, c.packed_i)
    if status:
        raise ValueError(f"system {system.name!r}: slopes need min implication and max aggregation")
    return out[..., 0], out[..., 1]


def _times(g: Array, d: Array) -> Array:
    """g·d with 0 where d = 0 (an unbounded slope along a box side of no width costs nothing)."""
    with np.errstate(invalid="ignore"):
        return np.where(d == 0.0, 0.0, g * d)


def corner_lower(g_lo: Array, g_hi: Array, lo: Array, hi: Array) -> tuple[Array, Array]:
    """A corner v of each box and a loss ≤ 0 with f(x) ≥ f(v) + loss on the whole box, given ∇f ∈ [g_lo, g_hi].

    All arrays (batch, n); returns v (batch, n) and loss (batch,). Per coordinate the end that loses less:
    from the low end f can fall by at most min(g_lo, 0)·w, from the high end by max(g_hi, 0)·w.
    """
    w = hi - lo
    from_lo = _times(np.minimum(g_lo, 0.0), w)
    from_hi = -_times(np.maximum(g_hi, 0.0), w)
    use_lo = from_lo >= from_hi
    return np.where(use_lo, lo, hi), np.where(use_lo, from_lo, from_hi).sum(axis=1)


def edge_lower(g_lo: Array, g_hi: Array, lo: Array, hi: Array, *, side: Array, edge: float
               ) -> tuple[Array, Array]:
    """A point v of each box on σ·Σxᵢ = ``edge`` and a loss with f(x) ≥ f(v) + loss wherever σ·Σxᵢ ≥ edge.

    For boxes that straddle the edge (the sum's range over the box contains σ·edge); ``side`` σ = ±1 (batch,).
    With κ = max(0, minᵢ σGᵢ) ≥ 0 and η = ξ − κσ(1, …, 1): ⟨ξ, x − v⟩ = κ(σΣxᵢ − σΣvᵢ) + ⟨η, x − v⟩, and
    σΣxᵢ ≥ edge there; the rounding of v onto the edge is accounted for (κ(edge − σΣvᵢ)).
    """
    s_lo, s_hi = lo.sum(axis=1), hi.sum(axis=1)
    target = side * edge
    span = s_hi - s_lo
    theta = np.clip(np.where(span > 0, (target - s_lo) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
    v = lo + theta[:, None] * (hi - lo)
    sg = side[:, None]
    sg_lo = np.where(sg > 0, g_lo, -g_hi)
    kappa = np.maximum(np.min(sg_lo, axis=1), 0.0)
    eta_lo = g_lo - (side * kappa)[:, None]
    eta_hi = g_hi - (side * kappa)[:, None]
    dl, du = lo - v, hi - v
    terms = np.minimum(np.minimum(_times(eta_lo, dl), _times(eta_lo, du)),
                       np.minimum(_times(eta_hi, dl), _times(eta_hi, du)))
    loss = terms.sum(axis=1) + kappa * np.minimum(edge - side * v.sum(axis=1), 0.0)
    return v, loss
