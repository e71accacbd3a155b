"""The hold error where it is defined: a settled window, a stationarity check, and stick–slip hunting.

The hold error of the notes (mean |e| over the last second of each hold, :func:`~.signals.hold_error`) is the
dead band of a controller at rest. It is only a property of the controller if the loop *is* at rest when it is
read. Two things can make it an accident of the hold's length instead:

* **drift** — an integral still winds the command through the steer stiction (the error is stuck, the voltage
  ramps; the steer slips later), or the error itself still creeps. :func:`hold_analysis` fits a straight line
  (least squares) to the error and to the command over the settled window — the last ``window`` seconds of the
  hold, ``end − window ≤ t < end`` (half-open: the sample at ``end`` belongs to the next ramp) — and calls the
  hold *settled* only if the fitted change over the window is below both bounds: |Δe| ≤ ``error_drift_tol``
  [rad] and |Δu| ≤ ``command_drift_tol`` [V];
* **hunting** — a stick–slip limit cycle around the reference: the error changes sign again and again, sticking
  on either side. Detected on the whole hold with a Schmitt trigger at ±``hysteresis`` [rad] around e = 0 (the
  integral drives the mean error to zero, so a cycle crosses it): *hunting* if there are at least
  :data:`MIN_HUNTING_REVERSALS` sign reversals and the last half-cycle's peak |e| is at least half the first's
  (a decaying ring after the ramp is not hunting). Its *period* is twice the mean time between reversals, its
  *amplitude* half the peak-to-peak error from the first reversal to the end of the hold. A hunting hold is
  never settled.

Default bounds: ``error_drift_tol`` = 0.05° (one tenth of the 0.5° settling band of
:func:`~.steering.steering_metrics`), ``command_drift_tol`` = 0.1 V (1 % of the ±10 V command range),
``hysteresis`` = ``error_drift_tol`` (an oscillation below the drift bound is "settled", not hunting).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.metrics.signals import _edge_eps, _finite_number, _signal, _time

__all__ = ["COMMAND_DRIFT_TOL", "ERROR_DRIFT_TOL", "HOLD_KEYS", "MIN_HUNTING_REVERSALS", "HoldAnalysis",
           "hold_analysis", "hold_summary", "hunting", "window_drift"]

#: Largest fitted change of the error over the settled window of a settled hold [rad] (0.05°).
ERROR_DRIFT_TOL = math.radians(0.05)
#: Largest fitted change of the command over the settled window of a settled hold [V].
COMMAND_DRIFT_TOL = 0.1
#: Sign reversals of the error (beyond the hysteresis) that make a stick–slip cycle: two full periods.
MIN_HUNTING_REVERSALS = 4

#: Keys of :func:`hold_summary`, in report order (``_deg`` in degrees, ``_v`` in volts, ``_s`` in seconds).
HOLD_KEYS = ("settled_hold_error_deg", "hold_settled", "hold_error_drift_deg", "hold_command_drift_v", "hunting",
             "hunting_period_s", "hunting_amplitude_deg")

_DEG = 180.0 / math.pi


@dataclass(frozen=True, slots=True)
class HoldAnalysis:
    """Per batch member and hold (arrays (batch, n_holds)): what :func:`hold_analysis` measured.

    Attributes
    ----------
    error : numpy.ndarray
        Mean |e| over the settled window [rad] (whether or not the hold settled).
    error_drift : numpy.ndarray
        Fitted change of e over the settled window, signed [rad].
    command_drift : numpy.ndarray
        Fitted change of the command over the settled window, signed [V].
    settled : numpy.ndarray
        bool: |error_drift| ≤ error_drift_tol, |command_drift| ≤ command_drift_tol and not hunting.
    hunting : numpy.ndarray
        bool: a stick–slip cycle (module notes).
    period : numpy.ndarray
        Hunting period [s]; NaN where not hunting.
    amplitude : numpy.ndarray
        Hunting amplitude [rad] (half the peak-to-peak error); NaN where not hunting.
    """

    error: NDArray[np.float64]
    error_drift: NDArray[np.float64]
    command_drift: NDArray[np.float64]
    settled: NDArray[np.bool_]
    hunting: NDArray[np.bool_]
    period: NDArray[np.float64]
    amplitude: NDArray[np.float64]


def window_drift(x: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Fitted change of each row of ``x`` over ``t``: least-squares slope × (t[-1] − t[0]) [unit of x].

    ``x`` is (batch, n) or (n,), ``t`` (n,) with n ≥ 2. A straight line gives its exact rise; a constant, 0.
    """
    t = _time(t, min_len=2)
    x2, _ = _signal(x, "x", t.size)
    tc = t - t.mean()
    # a row-wise sum, not a matrix product: BLAS blocks rows by the batch size, and a member's drift must not
    # depend on the batch it is computed in (the studies' results are independent of the chunk size)
    slope = np.sum((x2 - x2.mean(axis=-1, keepdims=True)) * tc, axis=-1) / float(np.sum(tc * tc))
    return np.asarray(slope * (t[-1] - t[0]), dtype=np.float64)


def hunting(e: ArrayLike, t: ArrayLike, *, hysteresis: float) -> tuple[bool, float, float]:
    """Stick–slip hunting of one error signal (module notes): (hunting, period [s], amplitude [unit of e]).

    ``e`` (n,) and ``t`` (n,); ``hysteresis`` > 0 [unit of e]. Period and amplitude are NaN if not hunting.
    """
    t = _time(t)
    x = np.asarray(e, dtype=np.float64)
    if x.shape != t.shape:
        raise ParameterError(f"e has shape {x.shape}, t has {t.shape}")
    hysteresis = _finite_number("hysteresis", hysteresis)
    if hysteresis <= 0:
        raise ParameterError(f"hysteresis must be > 0, got {hysteresis}")
    side = np.where(x > hysteresis, 1, np.where(x < -hysteresis, -1, 0))
    idx = np.flatnonzero(side)
    if idx.size == 0:
        return False, math.nan, math.nan
    s = side[idx]
    reversal = idx[1:][s[1:] != s[:-1]]  # first sample beyond the threshold on the other side
    if reversal.size < MIN_HUNTING_REVERSALS:
        return False, math.nan, math.nan
    bounds = np.concatenate([reversal, [x.size]])
    peaks = np.array([np.max(np.abs(x[a:b])) for a, b in itertools.pairwise(bounds)])
    if peaks[-1] < 0.5 * peaks[0]:
        return False, math.nan, math.nan  # a decaying ring, not a sustained cycle
    period = 2.0 * float(np.mean(np.diff(t[reversal])))
    tail = x[reversal[0]:]
    return True, period, 0.5 * float(tail.max() - tail.min())


def hold_analysis(
    e: ArrayLike,
    command: ArrayLike,
    t: ArrayLike,
    *,
    holds: Sequence[tuple[float, float]],
    window: float = 1.0,
    error_drift_tol: float = ERROR_DRIFT_TOL,
    command_drift_tol: float = COMMAND_DRIFT_TOL,
    hysteresis: float | None = None,
) -> HoldAnalysis:
    """Settled-window hold error, drift and hunting of every hold (module notes).

    Parameters
    ----------
    e : array_like
        Error e = γ_d − γ [rad], (batch, n_time) or (n_time,).
    command : array_like
        Steer command [V], the same shape.
    t : array_like
        (n_time,) sample times [s].
    holds : sequence of (start, end)
        Hold intervals [s] inside [t[0], t[-1]]; the settled window of each is end − window ≤ t < end (the
        whole hold if it is shorter than ``window``; the final sample included when end = t[-1]).
    window : float
        Length of the settled window [s], > 0.
    error_drift_tol, command_drift_tol : float
        Stationarity bounds [rad], [V], ≥ 0.
    hysteresis : float, optional
        Schmitt-trigger level of the hunting detection [rad]; default ``error_drift_tol`` (or 0.05° if that is 0).

    Returns
    -------
    HoldAnalysis
        Arrays (batch, n_holds) (batch = 1 for 1-D input).
    """
    t = _time(t, min_len=2)
    e2, _ = _signal(e, "e", t.size)
    u2, _ = _signal(command, "command", t.size)
    if u2.shape != e2.shape:
        raise ParameterError(f"command {u2.shape} and e {e2.shape} must have the same shape")
    window = _finite_number("window", window)
    if window <= 0:
        raise ParameterError(f"window must be > 0, got {window}")
    for name, tol in (("error_drift_tol", error_drift_tol), ("command_drift_tol", command_drift_tol)):
        if not (math.isfinite(tol) and tol >= 0):
            raise ParameterError(f"{name} must be finite and ≥ 0, got {tol}")
    level = hysteresis if hysteresis is not None else (error_drift_tol or ERROR_DRIFT_TOL)
    if len(holds) == 0:
        raise ParameterError("holds must contain at least one (start, end) interval")
    eps = _edge_eps(t)
    shape = (e2.shape[0], len(holds))
    err, de, du = np.empty(shape), np.empty(shape), np.empty(shape)
    hunt = np.zeros(shape, dtype=bool)
    period, amplitude = np.full(shape, math.nan), np.full(shape, math.nan)
    for i, hold in enumerate(holds):
        start, end = (_finite_number(f"holds[{i}]", v) for v in hold)
        if not start < end or start < t[0] - eps or end > t[-1] + eps:
            raise ParameterError(f"holds[{i}] = {tuple(hold)} must satisfy t[0] ≤ start < end ≤ t[-1] = {t[-1]}")
        last = end >= t[-1] - eps
        upper = (t <= end + eps) if last else (t < end - eps)
        mask = (t >= max(start, end - window) - eps) & upper
        if mask.sum() < 2:
            raise ParameterError(f"holds[{i}] = {tuple(hold)}: fewer than 2 samples in its settled window")
        err[:, i] = np.mean(np.abs(e2[:, mask]), axis=-1)
        de[:, i] = window_drift(e2[:, mask], t[mask])
        du[:, i] = window_drift(u2[:, mask], t[mask])
        whole = (t >= start - eps) & upper
        for b in range(e2.shape[0]):
            hunt[b, i], period[b, i], amplitude[b, i] = hunting(e2[b, whole], t[whole], hysteresis=level)
    settled = (np.abs(de) <= error_drift_tol) & (np.abs(du) <= command_drift_tol) & ~hunt
    return HoldAnalysis(err, de, du, settled, hunt, period, amplitude)


def hold_summary(analysis: HoldAnalysis) -> dict[str, NDArray[np.float64]]:
    """One value per batch member (keys :data:`HOLD_KEYS`, (batch,) float arrays) from a :class:`HoldAnalysis`.

    ``settled_hold_error_deg``: mean over the holds of the settled-window |e| [deg] if every hold settled, else
    NaN ("not settled"); ``hold_settled``: 1.0 if every hold settled, else 0.0; ``hold_error_drift_deg`` [deg]
    and ``hold_command_drift_v`` [V]: the largest |drift| over the holds; ``hunting``: 1.0 if any hold hunts;
    ``hunting_period_s`` [s] and ``hunting_amplitude_deg`` [deg]: those of the hold with the largest hunting
    amplitude (NaN if none hunts).
    """
    a = analysis
    settled = np.all(a.settled, axis=-1)
    any_hunt = np.any(a.hunting, axis=-1)
    amp = np.where(a.hunting, a.amplitude, -np.inf)
    pick = np.argmax(amp, axis=-1)
    rows = np.arange(a.error.shape[0])
    return {
        "settled_hold_error_deg": np.where(settled, _DEG * a.error.mean(axis=-1), math.nan),
        "hold_settled": settled.astype(np.float64),
        "hold_error_drift_deg": _DEG * np.max(np.abs(a.error_drift), axis=-1),
        "hold_command_drift_v": np.max(np.abs(a.command_drift), axis=-1),
        "hunting": any_hunt.astype(np.float64),
        "hunting_period_s": np.where(any_hunt, a.period[rows, pick], math.nan),
        "hunting_amplitude_deg": np.where(any_hunt, _DEG * a.amplitude[rows, pick], math.nan),
    }
