"""Defuzzification: exact centroid, adaptive-quadrature centroid, sampled methods (paper eq. (11)).

Methods (``FuzzySystem.defuzzification``):

``centroid``
    Centre of gravity ∫yμ(y)dy / ∫μ(y)dy over the output range. **Exact** (closed form, compiled) when every
    output term is piecewise linear: see :mod:`stablefuzzy.fuzzy._pl_kernel` and :mod:`stablefuzzy.fuzzy._strong`.
    Otherwise (curved terms) the range is split wherever the aggregate is not analytic and each piece is
    integrated by adaptive Gauss–Kronrod to ``quad_tol`` (:mod:`stablefuzzy.fuzzy._exact`); non-convergence
    raises :class:`QuadratureError`. ``evaluate(x, resolution=N)`` instead samples N equally spaced points, as
    MATLAB's ``evalfis`` (101 there by default) — for comparisons only.
``area_weighted``
    Eq. (11): Σ_j b_j·area_j / Σ_j area_j over the implied (clipped) set of every rule j, b_j the centre
    (centroid) of that implied set. Since b_j·area_j = ∫yμ_j, this equals the centroid of the *sum* of the
    implied sets ("centre of sums"), and is computed exactly the same way.
``bisector``, ``mom``, ``som``, ``lom``
    Exact, on the same analytic pieces (:mod:`stablefuzzy.fuzzy._exact`), with MATLAB's definitions in the
    continuum: bisector the smallest y where the cumulative area reaches half; mom the mean of the maximisers
    (measure-weighted over flat tops); som / lom the maximiser smallest / largest *in magnitude*.
    ``evaluate(x, resolution=N)`` samples them on N points as MATLAB does.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import QuadratureError

__all__ = [
    "MAMDANI_METHODS",
    "SUGENO_METHODS",
    "QuadratureError",
    "defuzzify_sampled",
    "gauss_kronrod_15",
]

MAMDANI_METHODS = ("centroid", "area_weighted", "bisector", "mom", "som", "lom")
SUGENO_METHODS = ("wtaver", "wtsum")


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


def gauss_kronrod_15(f, rows: NDArray[np.int64], a: NDArray[np.float64], b: NDArray[np.float64], mid: float) -> tuple:
    """Kronrod-15 and Gauss-7 estimates of ∫f and ∫(y − mid)f over every interval [a, b] (vectorised).

    ``f(y, rows)`` evaluates the integrand of each interval's row at the points y (both flat arrays).
    Returns (K area, G area, K moment, G moment), each of shape a.shape.
    """
    half, centre = 0.5 * (b - a), 0.5 * (a + b)
    y = centre[:, None] + half[:, None] * _XK[None, :]
    v = f(y.ravel(), np.repeat(rows, _XK.size)).reshape(y.shape)
    vm = v * (y - mid)
    return (v @ _WK) * half, (v @ _WG) * half, (vm @ _WK) * half, (vm @ _WG) * half
