"""Statistics of the claims: paired bootstrap intervals, rank-correlation trends, three-valued verdicts.

Core-free (numpy and scipy only), so that it can be tested against closed forms. A claim is judged on a
*statistic* of per-plant measurements (paired: every controller is measured on the same plants), with a
percentile bootstrap interval over the plants (resampled with replacement, the same indices for every array
of a pair, from ``np.random.default_rng(seed)``), against the claim's *band* [lo, hi] (``±inf`` allowed):

* **holds** — the whole interval lies inside the band;
* **does not hold** — the whole interval lies outside it;
* **inconclusive** — the interval straddles an edge of the band (or is undefined: too few plants).

:func:`claim_record` makes the ``metrics.json`` entry ``{"claim", "verdict", "holds", "statistic", "ci",
"band", "n_plants", "evidence"}`` (``holds``: True, False, or None when inconclusive).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["DOES_NOT_HOLD", "HOLDS", "INCONCLUSIVE", "MIN_PLANTS", "average_ranks", "bootstrap", "claim_record",
           "combined", "mean_ratio", "rank_correlation", "trend", "verdict"]

HOLDS = "holds"
DOES_NOT_HOLD = "does not hold"
INCONCLUSIVE = "inconclusive"
#: Fewest plants on which a bootstrap interval is computed (below it the verdict is inconclusive).
MIN_PLANTS = 5

Statistic = Callable[..., NDArray[np.float64]]


def verdict(ci: Sequence[float], band: Sequence[float]) -> str:
    """Three-valued verdict of an interval ``ci`` = [lo, hi] against ``band`` = [lo, hi] (module notes)."""
    lo, hi = float(ci[0]), float(ci[1])
    b_lo, b_hi = float(band[0]), float(band[1])
    if math.isnan(lo) or math.isnan(hi) or math.isnan(b_lo) or math.isnan(b_hi):
        return INCONCLUSIVE
    if lo > hi or b_lo > b_hi:
        raise ValueError(f"intervals must be ordered: ci = [{lo}, {hi}], band = [{b_lo}, {b_hi}]")
    if b_lo <= lo and hi <= b_hi:
        return HOLDS
    if hi < b_lo or lo > b_hi:
        return DOES_NOT_HOLD
    return INCONCLUSIVE


def bootstrap(
    arrays: Sequence[ArrayLike],
    statistic: Statistic,
    *,
    seed: int,
    n_boot: int = 2000,
    level: float = 0.95,
) -> tuple[float, tuple[float, float]]:
    """Point estimate and paired percentile bootstrap interval of ``statistic``.

    Parameters
    ----------
    arrays : sequence of array_like
        Per-plant data, each with the plants on axis 0 (same length n); resampled with the same indices.
    statistic : callable
        ``statistic(*arrays)`` reducing axis 0 of each array to a scalar; it is called on the data and once on
        arrays with a leading bootstrap axis (n_boot, n, …), reducing axis 1 — so write it with ``axis=-…``
        for the plant axis, e.g. ``lambda a, b: (a / b).mean(axis=-1)`` for 1-D data.
    seed : int
        Seed of ``np.random.default_rng``.
    n_boot : int
        Bootstrap resamples, ≥ 100.
    level : float
        Coverage of the interval, in (0, 1).

    Returns
    -------
    (float, (float, float))
        The statistic on the data and the (level) percentile interval; NaNs if n < :data:`MIN_PLANTS`.
    """
    data = [np.asarray(a, dtype=np.float64) for a in arrays]
    n = data[0].shape[0] if data and data[0].ndim else 0
    if any(d.ndim == 0 or d.shape[0] != n for d in data):
        raise ValueError("bootstrap: every array needs the same number of plants on axis 0")
    if not 0 < level < 1 or n_boot < 100:
        raise ValueError(f"bootstrap: level = {level} must be in (0, 1) and n_boot = {n_boot} ≥ 100")
    if n < MIN_PLANTS:
        return (float(statistic(*data)) if n else math.nan), (math.nan, math.nan)
    point = float(statistic(*data))
    idx = np.random.default_rng(seed).integers(0, n, size=(n_boot, n))
    boot = np.asarray(statistic(*(d[idx] for d in data)), dtype=np.float64)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(boot, [alpha, 1.0 - alpha])
    return point, (float(lo), float(hi))


def mean_ratio(numerator: ArrayLike, denominator: ArrayLike, *, seed: int, n_boot: int = 2000,
               level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Mean over the plants of the per-plant ratio numerator/denominator, with its paired bootstrap interval."""
    return bootstrap([numerator, denominator], lambda a, b: np.mean(a / b, axis=-1), seed=seed, n_boot=n_boot,
                     level=level)


def average_ranks(a: ArrayLike) -> NDArray[np.float64]:
    """The ranks 1 … n along the last axis, tied values sharing the mean of their ranks (``scipy.stats.rankdata``'s
    ``"average"``, without importing ``scipy.stats``: a second of a cached run); a row with a NaN is all NaN."""
    a = np.asarray(a, dtype=np.float64)
    order = np.argsort(a, axis=-1, kind="stable")
    s = np.take_along_axis(a, order, axis=-1)
    n = a.shape[-1]
    idx = np.broadcast_to(np.arange(n), a.shape)
    starts = np.ones(a.shape, dtype=bool)
    starts[..., 1:] = s[..., 1:] != s[..., :-1]
    ends = np.ones(a.shape, dtype=bool)
    ends[..., :-1] = starts[..., 1:]
    first = np.maximum.accumulate(np.where(starts, idx, 0), axis=-1)  # where each sorted value's tie group begins
    last = np.flip(np.minimum.accumulate(np.flip(np.where(ends, idx, n - 1), -1), axis=-1), -1)  # … and ends
    ranks = np.empty(a.shape)
    np.put_along_axis(ranks, order, 0.5 * (first + last) + 1.0, axis=-1)
    return np.where(np.isnan(a).any(axis=-1, keepdims=True), np.nan, ranks)


def rank_correlation(x: ArrayLike, y: ArrayLike) -> NDArray[np.float64] | float:
    """Spearman's ρ of ``x`` (n,) with each row of ``y`` (…, n): Pearson's correlation of the ranks (ties averaged).

    A constant row gives NaN. Equals ``scipy.stats.spearmanr`` for one row.
    """
    rx = average_ranks(x)
    ry = average_ranks(y)
    rx = rx - rx.mean()
    ry = ry - ry.mean(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (ry @ rx) / np.sqrt((ry * ry).sum(axis=-1) * float(rx @ rx))
    return float(rho) if np.ndim(rho) == 0 else np.asarray(rho, dtype=np.float64)


def trend(values: ArrayLike, metric: ArrayLike, *, seed: int, n_boot: int = 2000,
          level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Rank correlation of a sweep: ρ(values, mean over plants of ``metric``) with its bootstrap interval.

    ``values`` (n_points,) are the swept settings, ``metric`` (n_plants, n_points) the measurement of every
    plant at every point; the plants are resampled (each keeps its whole sweep).
    """
    v = np.asarray(values, dtype=np.float64)
    m = np.asarray(metric, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] != v.size:
        raise ValueError(f"trend: metric must be (n_plants, {v.size}), got {m.shape}")
    def rho(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(rank_correlation(v, np.mean(a, axis=-2)), dtype=np.float64)

    return bootstrap([m], rho, seed=seed, n_boot=n_boot, level=level)


def combined(*verdicts: str) -> str:
    """All of several verdicts: holds if every one holds, does not hold if any does not, else inconclusive."""
    if DOES_NOT_HOLD in verdicts:
        return DOES_NOT_HOLD
    return HOLDS if all(v == HOLDS for v in verdicts) else INCONCLUSIVE


def claim_record(claim: str, *, statistic: float, ci: Sequence[float], band: Sequence[float], n_plants: int,
                 evidence: str, effect: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``metrics.json`` entry of a claim, its verdict computed from ``ci`` and ``band`` (module notes); with an
    ``effect`` ({"statistic", "ci", "band"}: an effect size and its practical threshold as a band) the claim needs
    both (:func:`combined`), and the entry carries the effect with its own verdict."""
    v = verdict(ci, band)
    extra: dict[str, Any] = {}
    if effect is not None:
        ev = verdict(effect["ci"], effect["band"])
        extra["effect"] = {"statistic": float(effect["statistic"]), "ci": [float(x) for x in effect["ci"]],
                           "band": [float(x) for x in effect["band"]], "verdict": ev,
                           "what": str(effect.get("what", ""))}
        v = combined(v, ev)
    return {**extra,
        "claim": claim,
        "verdict": v,
        "holds": {HOLDS: True, DOES_NOT_HOLD: False}.get(v),
        "statistic": float(statistic),
        "ci": [float(ci[0]), float(ci[1])],
        "band": [float(band[0]), float(band[1])],
        "n_plants": int(n_plants),
        "evidence": evidence,
    }
