"""Defuzzification: exact centroid, adaptive-quadrature centroid, sampled methods (paper eq. (11)).

Methods (``FuzzySystem.defuzzification``):

``centroid``
    Centre of gravity ∫yμ(y)dy / ∫μ(y)dy over the output range. **Exact** (closed form, compiled) when every
    output term is piecewise linear and the implication is ``min`` or ``prod``: see
    :mod:`stablefuzzy.fuzzy._pl_kernel`. Otherwise (curved terms) adaptive Gauss–Kronrod quadrature
    (:func:`scipy.integrate.quad_vec`) with absolute tolerance ``quad_tol`` relative to the range.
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
from scipy.integrate import quad_vec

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


def centroid_quadrature(aggregate_at, lo: float, hi: float, batch: int, *, quad_tol: float) -> NDArray[np.float64]:
    """Centroid of aggregated sets by adaptive quadrature (curved terms).

    Parameters
    ----------
    aggregate_at : callable
        ``aggregate_at(y) -> (batch,)``: the aggregated set of every batch member at the scalar y.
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

    def f(y: float) -> NDArray[np.float64]:
        mu = aggregate_at(np.array([y]))[:, 0]
        return np.concatenate((mu, (y - mid) * mu))

    # Integrating (y − mid)·μ keeps the moment's scale at the range's, whatever the offset of the range.
    res, _ = quad_vec(f, lo, hi, epsabs=quad_tol * width * width, epsrel=0.0, norm="max", limit=20_000)
    area, moment = res[:batch], res[batch:]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(area > 0.0, mid + moment / area, np.nan)
