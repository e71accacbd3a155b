"""Defuzzification: exact centroid, adaptive-quadrature centroid, sampled methods (paper eq. (11)).

Methods (``FuzzySystem.defuzzification``):

``centroid``
    Centre of gravity ∫yμ(y)dy / ∫μ(y)dy over the output range. **Exact** (closed form, compiled) when every
    output term is piecewise linear and the implication is ``min`` or ``prod``: see
    :mod:`stablefuzzy.fuzzy._pl_kernel`. Otherwise (curved terms) adaptive Gauss–Kronrod (7–15) quadrature,
    vectorised over the batch, with absolute tolerance ``quad_tol`` relative to the range.
    ``evaluate(x, resolution=N)`` instead samples N equally spaced points, as MATLAB's ``evalfis``
    (101 there by default) — for comparisons only.
``area_weighted``
    Eq. (11): Σ_j b_j·area_j / Σ_j area_j over the implied (clipped) set of every rule j, b_j the centre
    (centroid) of that implied set. Since b_j·area_j = ∫yμ_j, this equals the centroid of the *sum* of the
    implied sets ("centre of sums"), and is computed exactly the same way.
``bisector``, ``mom``, ``som``, ``lom``
    On ``resolution`` samples (default :data:`DEFAULT_RESOLUTION`), with MATLAB's definitions: bisector the
    first sample where the cumulative area reaches half; mom the mean of the maximising samples; som / lom
    the maximiser smallest / largest *in magnitude*.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DEFAULT_RESOLUTION",
    "MAMDANI_METHODS",
    "SUGENO_METHODS",
    "centroid_quadrature",
    "defuzzify_sampled",
]

MAMDANI_METHODS = ("centroid", "area_weighted", "bisector", "mom", "som", "lom")
SUGENO_METHODS = ("wtaver", "wtsum")

#: Samples used by the sampled methods (bisector, mom, som, lom) unless ``resolution`` is given.
DEFAULT_RESOLUTION = 10_001


def defuzzify_sampled(method: str, y: NDArray[np.float64], mu: NDArray[np.float64]) -> NDArray[np.float64]:
    """Defuzzify aggregated sets sampled at ``y`` (n_y,): ``mu`` is (batch, n_y) → (batch,), NaN if empty."""
    total = mu.sum(axis=1)
    empty = total <= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        if method in ("centroid", "area_weighted"):
            out = (mu @ y) / total
        elif method == "bisector":
            k = np.argmax(np.cumsum(mu, axis=1) >= 0.5 * total[:, None], axis=1)
            out = y[k]
        else:
            top = mu.max(axis=1, keepdims=True)
            is_max = mu == top
            if method == "mom":
                out = (is_max @ y) / is_max.sum(axis=1)
            else:
                if method == "som":
                    k = np.argmin(np.where(is_max, np.abs(y)[None, :], np.inf), axis=1)
                else:
                    k = np.argmax(np.where(is_max, np.abs(y)[None, :], -np.inf), axis=1)
                out = y[k]
    return np.where(empty, np.nan, out)


# Gauss–Kronrod 7–15 on [−1, 1] (QUADPACK's qk15): Kronrod nodes, Kronrod weights, Gauss weights on the odd
# Kronrod nodes (the 7 Gauss nodes are Kronrod nodes 1, 3, …, 13).
_XK = np.array([-0.991455371120812639, -0.949107912342758525, -0.864864423359769073, -0.741531185599394440,
                -0.586087235467691130, -0.405845151377397167, -0.207784955007898468, 0.0,
                0.207784955007898468, 0.405845151377397167, 0.586087235467691130, 0.741531185599394440,
                0.864864423359769073, 0.949107912342758525, 0.991455371120812639])
_WK = np.array([0.022935322010529225, 0.063092092629978553, 0.104790010322250184, 0.140653259715525919,
                0.169004726639267903, 0.190350578064785410, 0.204432940075298892, 0.209482141084727828,
                0.204432940075298892, 0.190350578064785410, 0.169004726639267903, 0.140653259715525919,
                0.104790010322250184, 0.063092092629978553, 0.022935322010529225])
_WG = np.zeros(15)
_WG[1::2] = [0.129484966168869693, 0.279705391489276668, 0.381830050505118945, 0.417959183673469388,
             0.381830050505118945, 0.279705391489276668, 0.129484966168869693]


def centroid_quadrature(aggregate_at, lo: float, hi: float, batch: int, *, quad_tol: float) -> NDArray[np.float64]:
    """Centroid of aggregated sets by adaptive Gauss–Kronrod quadrature (curved terms), vectorised.

    Every round evaluates the aggregated sets of the whole batch at the 15 Kronrod nodes of every open interval
    in one call; an interval is accepted when |K15 − G7| of both integrals, for every batch member, is below its
    share of the tolerance (its width over the range), and bisected otherwise.

    Parameters
    ----------
    aggregate_at : callable
        ``aggregate_at(y) -> (batch, y.size)``: the aggregated set of every batch member at the points y.
    lo, hi : float
        Output range.
    batch : int
        Batch size.
    quad_tol : float
        Absolute tolerance of both integrals as a fraction of the range (times the range for ∫μ and times the
        range squared for ∫yμ) [-].
    """
    width = hi - lo
    mid = 0.5 * (lo + hi)
    eps_area = quad_tol * width
    eps_moment = quad_tol * width * width
    edges = np.linspace(lo, hi, 17)
    a, b = edges[:-1], edges[1:]
    area = np.zeros(batch)
    moment = np.zeros(batch)
    for _ in range(60):
        half, centre = 0.5 * (b - a), 0.5 * (a + b)
        y = centre[:, None] + half[:, None] * _XK[None, :]  # (n_int, 15)
        mu = aggregate_at(y.ravel()).reshape(batch, *y.shape)  # (batch, n_int, 15)
        ym = (y - mid)[None]  # the moment about the middle keeps its scale at the range's
        ka = (mu @ _WK) * half
        ga = (mu @ _WG) * half
        km = ((mu * ym) @ _WK) * half
        gm = ((mu * ym) @ _WG) * half
        share = (b - a) / width
        ok = (np.abs(ka - ga).max(axis=0) <= eps_area * share) & (np.abs(km - gm).max(axis=0) <= eps_moment * share)
        area += ka[:, ok].sum(axis=1)
        moment += km[:, ok].sum(axis=1)
        if ok.all():
            break
        a, b, c = a[~ok], b[~ok], centre[~ok]
        a, b = np.concatenate((a, c)), np.concatenate((c, b))
    else:  # not converged: keep the Kronrod estimate of what is left (documented tolerance not met)
        area += ka[:, ~ok].sum(axis=1)
        moment += km[:, ~ok].sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(area > 0.0, mid + moment / area, np.nan)
