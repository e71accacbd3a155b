"""Metrics for comparing steering controllers: tracking, hold, transient, chatter and effort.

The metrics are those of the notes (``agv-model.md`` sec. 5). Every function reduces sampled signals on a time
grid ``t`` (n_time,) [s] along their last axis:

* a signal is (batch, n_time) — one row per batch member — or (n_time,) for a single run;
* the result is a (batch,) array for 2-D input and a ``float`` for 1-D input (a Python float, so it goes straight
  into JSON); functions with a per-item result add one axis (documented with each).

Integrals use the trapezoid rule on the samples (``t`` need only be strictly increasing);
:func:`hf_fraction` needs a uniform grid (relative spacing error ≤ 1e-6). Non-finite samples are not rejected —
a diverged run gives NaN metrics, not an exception — but ``t`` and the options must be finite. Options are
keyword-only, so an unknown option is a ``TypeError``; invalid values raise ``ValueError`` naming the argument.

Conventions of :func:`steering_metrics` (the names the report and ``metrics.json`` use): the tracking error is
e = γ_d − γ (reference minus angle), angles come in [rad] and go out in [deg].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError

__all__ = [
    "SATURATION_TOL",
    "energy",
    "hf_fraction",
    "hold_error",
    "hold_error_per_hold",
    "iae",
    "ise",
    "itae",
    "max_abs",
    "overshoot",
    "rms",
    "saturated_fraction",
    "settling_time",
    "sign_changes",
    "total_variation",
    "total_variation_per_second",
]

#: Per-batch-member result: (batch,) for 2-D input, ``float`` for 1-D input.
Scalars = NDArray[np.float64] | float


_DEG = 180.0 / math.pi
#: Absolute tolerance [V] of "at the limit" in :func:`saturated_fraction` (a clipped sample equals the limit
#: up to rounding).
SATURATION_TOL = 1e-9
_EDGE_RTOL = 1e-6  # time comparisons snap to the grid within this fraction of a sample period
_UNIFORM_RTOL = 1e-6  # largest relative deviation of a sample period accepted as "uniform"


# --------------------------------------------------------------------------------------------------- input checks
def _time(t: ArrayLike, *, min_len: int = 1) -> NDArray[np.float64]:
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size < min_len:
        raise ParameterError(f"t must be 1-D with at least {min_len} samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ParameterError("t must be finite")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ParameterError("t must be strictly increasing")
    return t


def _signal(x: ArrayLike, name: str, n_time: int | None = None) -> tuple[NDArray[np.float64], bool]:
    """(batch, n_time) view of ``x`` and whether it was 1-D."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim not in (1, 2) or x.shape[-1] == 0:
        raise ParameterError(f"{name} must be (n_time,) or (batch, n_time) with n_time ≥ 1, got shape {x.shape}")
    if n_time is not None and x.shape[-1] != n_time:
        raise ParameterError(f"{name} has {x.shape[-1]} samples, t has {n_time}")
    return np.atleast_2d(x), x.ndim == 1


def _out(values: NDArray[np.float64], one_d: bool) -> Scalars:
    """Per-member result: the (batch,) array, or a float for 1-D input."""
    values = np.asarray(values, dtype=np.float64)
    return float(values[0]) if one_d else values


def _finite_number(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ParameterError(f"{name} must be a real number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return float(value)


def _edge_eps(t: NDArray[np.float64]) -> float:
    return _EDGE_RTOL * (float(np.median(np.diff(t))) if t.size > 1 else 1.0)


def _trapezoid(y: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    if t.size == 1:
        return np.zeros(y.shape[0])
    return np.asarray(np.trapezoid(y, t, axis=-1), dtype=np.float64)


# -------------------------------------------------------------------------------------------------------- tracking
def rms(x: ArrayLike, t: ArrayLike) -> Scalars:
    """Root mean square over time, √( (1/T) ∫ x² dt ) with T = t[-1] − t[0] (trapezoid rule).

    Parameters
    ----------
    x : array_like
        (batch, n_time) or (n_time,) signal [unit].
    t : array_like
        (n_time,) sample times [s], strictly increasing, n_time ≥ 2.

    Returns
    -------
    float or numpy.ndarray
        RMS [unit]: float for 1-D ``x``, (batch,) otherwise. On a uniform grid spanning whole periods of a
        sinusoid this is exact (the trapezoid rule is exact for periodic trigonometric polynomials).
    """
    t = _time(t, min_len=2)
    x2, one_d = _signal(x, "x", t.size)
    return _out(np.sqrt(_trapezoid(x2**2, t) / (t[-1] - t[0])), one_d)


def max_abs(x: ArrayLike) -> Scalars:
    """Largest absolute sample, max_k |x_k| [unit]; float for 1-D ``x``, (batch,) for (batch, n_time)."""
    x2, one_d = _signal(x, "x")
    return _out(np.max(np.abs(x2), axis=-1), one_d)


def iae(x: ArrayLike, t: ArrayLike) -> Scalars:
    """Integral of the absolute value, ∫ |x| dt [unit·s] (trapezoid rule on |x_k|).

    Parameters
    ----------
    x : array_like
        (batch, n_time) or (n_time,) signal [unit], typically the tracking error.
    t : array_like
        (n_time,) sample times [s].

    Returns
    -------
    float or numpy.ndarray
        IAE [unit·s]; float for 1-D ``x``, (batch,) otherwise. Between samples of opposite sign the trapezoid of
        |x_k| slightly over-estimates the integral (by at most half a sample period times the jump).
    """
    t = _time(t)
    x2, one_d = _signal(x, "x", t.size)
    return _out(_trapezoid(np.abs(x2), t), one_d)


def ise(x: ArrayLike, t: ArrayLike) -> Scalars:
    """Integral of the square, ∫ x² dt [unit²·s] (trapezoid rule); float for 1-D ``x``, (batch,) otherwise."""
    t = _time(t)
    x2, one_d = _signal(x, "x", t.size)
    return _out(_trapezoid(x2**2, t), one_d)


def itae(x: ArrayLike, t: ArrayLike) -> Scalars:
    """Time-weighted IAE, ∫ (t − t[0]) |x| dt [unit·s²] (trapezoid rule).

    Time is counted from the first sample, so passing a phase's slice weights by the time since the phase began.
    Float for 1-D ``x``, (batch,) otherwise.
    """
    t = _time(t)
    x2, one_d = _signal(x, "x", t.size)
    return _out(_trapezoid((t - t[0]) * np.abs(x2), t), one_d)


# ------------------------------------------------------------------------------------------------------------ hold
def hold_error_per_hold(
    e: ArrayLike, t: ArrayLike, *, holds: Sequence[tuple[float, float]], window: float = 1.0
) -> NDArray[np.float64]:
    """Steady-state error of each hold: mean |e| over the last ``window`` seconds of the hold.

    Parameters
    ----------
    e : array_like
        (batch, n_time) or (n_time,) error [unit].
    t : array_like
        (n_time,) sample times [s].
    holds : sequence of (start, end)
        Hold intervals [s], each inside ``[t[0], t[-1]]`` (within 1e-6 of a sample period), start < end.
    window : float
        Length of the averaging window ending at each hold's end [s], > 0; a hold shorter than ``window`` is
        averaged over its whole length.

    Returns
    -------
    numpy.ndarray
        (batch, n_holds), or (n_holds,) for 1-D ``e``: the arithmetic mean of |e_k| over the samples with
        end − window ≤ t_k ≤ end (both edges inclusive, snapped to the grid within 1e-6 of a sample period) [unit].
    """
    t = _time(t)
    e2, one_d = _signal(e, "e", t.size)
    window = _finite_number("window", window)
    if window <= 0:
        raise ParameterError(f"window must be > 0, got {window}")
    if len(holds) == 0:
        raise ParameterError("holds must contain at least one (start, end) interval")
    eps = _edge_eps(t)
    out = np.empty((e2.shape[0], len(holds)))
    for i, hold in enumerate(holds):
        start, end = (_finite_number(f"holds[{i}]", v) for v in hold)
        if not start < end or start < t[0] - eps or end > t[-1] + eps:
            raise ParameterError(f"holds[{i}] = {hold!r} must satisfy t[0] ≤ start < end ≤ t[-1] = {t[-1]}")
        lo = max(start, end - window)
        mask = (t >= lo - eps) & (t <= end + eps)
        if not mask.any():
            raise ParameterError(f"holds[{i}] = {hold!r}: no sample in its last {window} s")
        out[:, i] = np.mean(np.abs(e2[:, mask]), axis=-1)
    return out[0] if one_d else out


def hold_error(e: ArrayLike, t: ArrayLike, *, holds: Sequence[tuple[float, float]], window: float = 1.0) -> Scalars:
    """Mean over the holds of :func:`hold_error_per_hold` [unit]; float for 1-D ``e``, (batch,) otherwise.

    The notes' dead-band measure: mean |e| over the last second of each hold, averaged over the holds (each hold
    weighs the same, whatever its sample count).
    """
    per_hold = np.atleast_2d(hold_error_per_hold(e, t, holds=holds, window=window))
    return _out(per_hold.mean(axis=-1), np.ndim(e) == 1)


# ------------------------------------------------------------------------------------------------------- transient
def _window_mask(t: NDArray[np.float64], start: float, end: float | None) -> NDArray[np.bool_]:
    start = _finite_number("start", start)
    stop = float(t[-1]) if end is None else _finite_number("end", end)
    eps = _edge_eps(t)
    mask = (t >= start - eps) & (t <= stop + eps)
    if not stop > start or not mask.any():
        raise ParameterError(f"window [start={start}, end={stop}] holds no sample of t in [{t[0]}, {t[-1]}]")
    return mask


def _target(target: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    target = np.asarray(target, dtype=np.float64)
    try:
        return np.broadcast_to(target, shape)
    except ValueError:
        raise ParameterError(f"target of shape {target.shape} does not broadcast to the signal's {shape}") from None


def overshoot(
    y: ArrayLike, t: ArrayLike, *, target: ArrayLike, start: float, direction: int, end: float | None = None
) -> Scalars:
    """Largest excursion beyond the target after a ramp or step ends.

    overshoot = max(0, max_{start ≤ t_k ≤ end} direction · (y_k − target_k)), absolute, in the signal's unit.

    Parameters
    ----------
    y : array_like
        (batch, n_time) or (n_time,) response [unit].
    t : array_like
        (n_time,) sample times [s].
    target : float or array_like
        The value approached [unit]: a scalar, or an array broadcastable to ``y`` (a time-varying reference).
    start : float
        Time the ramp or step ends [s]; the window begins here (edges snapped within 1e-6 of a sample period).
    direction : {1, -1}
        +1 if ``y`` approaches ``target`` from below (a rising ramp or step), −1 from above.
    end : float, optional
        End of the window [s] (default ``t[-1]``), e.g. the end of the hold that follows the ramp.

    Returns
    -------
    float or numpy.ndarray
        Overshoot ≥ 0 [unit]; float for 1-D ``y``, (batch,) otherwise. It is a sample maximum: a peak between
        samples is under-estimated by at most ½ max|ÿ| (Δt/2)².
    """
    t = _time(t)
    y2, one_d = _signal(y, "y", t.size)
    if isinstance(direction, bool) or direction not in (1, -1):
        raise ParameterError(f"direction must be 1 or -1, got {direction!r}")
    mask = _window_mask(t, start, end)
    beyond = direction * (y2 - _target(target, y2.shape))[:, mask]
    return _out(np.maximum(np.max(beyond, axis=-1), 0.0), one_d)


def settling_time(
    y: ArrayLike, t: ArrayLike, *, target: ArrayLike, start: float, band: float, end: float | None = None
) -> Scalars:
    """Time after ``start`` until |y − target| stays within ``band`` up to the end of the window.

    Parameters
    ----------
    y : array_like
        (batch, n_time) or (n_time,) response [unit].
    t : array_like
        (n_time,) sample times [s].
    target : float or array_like
        The settled value [unit]: a scalar or an array broadcastable to ``y``.
    start : float
        Time the ramp or step ends [s].
    band : float
        Half-width of the settling band [unit], > 0 — the caller's rule, e.g. max(0.5°, 2 % of the amplitude).
    end : float, optional
        End of the window [s] (default ``t[-1]``).

    Returns
    -------
    float or numpy.ndarray
        t_j − start [s], where t_j is the first sample of the window from which every sample up to ``end``
        satisfies |y − target| ≤ band; 0 if the whole window is inside. The true (continuous) settling time lies
        within one sample period before this value. ``inf`` if the last sample of the window is still outside
        (the signal has not settled within the record); NaN samples count as outside. Float for 1-D ``y``,
        (batch,) otherwise. Note: ``inf`` is not valid JSON — serialise it explicitly (e.g. as ``null``).
    """
    t = _time(t)
    y2, one_d = _signal(y, "y", t.size)
    band = _finite_number("band", band)
    if band <= 0:
        raise ParameterError(f"band must be > 0, got {band}")
    mask = _window_mask(t, start, end)
    tw = t[mask]
    outside = ~(np.abs(y2 - _target(target, y2.shape))[:, mask] <= band)  # NaN counts as outside
    n = tw.size
    # index of the last outside sample per row (−1 if none)
    last_out = np.where(outside.any(axis=-1), n - 1 - np.argmax(outside[:, ::-1], axis=-1), -1)
    first_in = last_out + 1
    settled = first_in < n
    result = np.full(y2.shape[0], np.inf)
    t_entry = tw[np.where(settled, first_in, 0)]
    result[settled] = np.maximum(t_entry[settled] - float(start), 0.0)
    return _out(result, one_d)


# --------------------------------------------------------------------------------------------------------- chatter
def total_variation(u: ArrayLike) -> Scalars:
    """Total variation TV = Σ_k |u_{k+1} − u_k| [unit] (Skogestad's input-usage measure).

    Float for 1-D ``u``, (batch,) otherwise; 0 for a single sample.
    """
    u2, one_d = _signal(u, "u")
    return _out(np.sum(np.abs(np.diff(u2, axis=-1)), axis=-1), one_d)


def total_variation_per_second(u: ArrayLike, t: ArrayLike) -> Scalars:
    """Total variation divided by the record length, TV / (t[-1] − t[0]) [unit/s].

    ``t`` (n_time,) [s] with n_time ≥ 2; float for 1-D ``u``, (batch,) otherwise.
    """
    t = _time(t, min_len=2)
    u2, one_d = _signal(u, "u", t.size)
    return _out(np.sum(np.abs(np.diff(u2, axis=-1)), axis=-1) / (t[-1] - t[0]), one_d)


# CHATTER_HF_FRACTION (re-exported by stablefuzzy.metrics): stablefuzzy._constants, with its reason.


def hf_fraction(u: ArrayLike, t: ArrayLike, *, cutoff: float = 5.0) -> Scalars:
    """Share of the signal's fluctuation energy above ``cutoff`` (chatter).

    Definition: with v = u − mean(u) (the DC term removed, so it is neither numerator nor denominator) and
    V = rfft(v), the one-sided periodogram P_j = w_j |V_j|² at f_j = j / (n Δt), w_j = 2 except w = 1 at the
    Nyquist bin (even n), so that Σ_j P_j = n Σ_k v_k² (Parseval)::

        hf = Σ_{f_j > cutoff} P_j / Σ_{f_j > 0} P_j

    No window is applied (rectangular): a record that does not span whole periods leaks energy across bins, and a
    signal whose ends differ leaks ∝ 1/f² into high bins. A record whose fluctuation is at rounding level (a
    constant) has no fluctuation energy and gives 0.

    Parameters
    ----------
    u : array_like
        (batch, n_time) or (n_time,) signal [unit], e.g. the control voltage [V].
    t : array_like
        (n_time,) uniform sample times [s] (relative spacing deviation ≤ 1e-6), n_time ≥ 2.
    cutoff : float
        Cut-off frequency f_c [Hz], ≥ 0 (the notes' f_c ≈ 5 Hz).

    Returns
    -------
    float or numpy.ndarray
        Fraction in [0, 1]; float for 1-D ``u``, (batch,) otherwise.
    """
    t = _time(t, min_len=2)
    u2, one_d = _signal(u, "u", t.size)
    cutoff = _finite_number("cutoff", cutoff)
    if cutoff < 0:
        raise ParameterError(f"cutoff must be ≥ 0 [Hz], got {cutoff}")
    dt = np.diff(t)
    period = float(np.mean(dt))
    if np.max(np.abs(dt - period)) > _UNIFORM_RTOL * period:
        raise ParameterError("hf_fraction needs a uniform time grid")
    n = t.size
    v = u2 - u2.mean(axis=-1, keepdims=True)
    power = np.abs(np.fft.rfft(v, axis=-1)) ** 2
    power[:, 1:] *= 2.0
    if n % 2 == 0:
        power[:, -1] /= 2.0  # the Nyquist bin has no mirror image
    freq = np.fft.rfftfreq(n, d=period)
    total = power[:, freq > 0].sum(axis=-1)
    high = power[:, freq > cutoff].sum(axis=-1)
    # fluctuation at rounding level of the signal's magnitude: treat as constant
    floor = n * n * (1e-12 * np.max(np.abs(u2), axis=-1)) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(total > floor, high / np.where(total > 0, total, 1.0), 0.0)
    frac = np.where(np.isfinite(total), np.clip(frac, 0.0, 1.0), np.nan)
    return _out(frac, one_d)


def sign_changes(du: ArrayLike, *, tol: float = 0.0) -> Scalars:
    """Number of sign changes of a sequence, typically Δu = ``numpy.diff(u)`` (chatter count).

    Entries with |du_k| ≤ ``tol`` count as zero and are skipped: a change is counted between consecutive nonzero
    entries of opposite sign, so (1, 0, −1) has one change and (1, 0, 1) none.

    Parameters
    ----------
    du : array_like
        (batch, n) or (n,) sequence [unit].
    tol : float
        Magnitude at or below which an entry is treated as zero [unit], ≥ 0.

    Returns
    -------
    float or numpy.ndarray
        Count (integer-valued float); float for 1-D ``du``, (batch,) otherwise.
    """
    d2, one_d = _signal(du, "du")
    tol = _finite_number("tol", tol)
    if tol < 0:
        raise ParameterError(f"tol must be ≥ 0, got {tol}")
    s = np.where(np.abs(d2) > tol, np.sign(d2), 0.0)
    idx = np.where(s != 0, np.arange(s.shape[-1]), 0)
    filled = np.take_along_axis(s, np.maximum.accumulate(idx, axis=-1), axis=-1)  # carry the last nonzero sign
    changes = np.sum(filled[:, 1:] * filled[:, :-1] < 0, axis=-1)
    return _out(changes.astype(np.float64), one_d)


# ---------------------------------------------------------------------------------------------------------- effort
def energy(u: ArrayLike, t: ArrayLike) -> Scalars:
    """Control effort ∫ u² dt [unit²·s] (trapezoid rule), e.g. [V²·s] for a voltage.

    The same integral as :func:`ise`, named for an input signal. Float for 1-D ``u``, (batch,) otherwise.
    """
    t = _time(t)
    u2, one_d = _signal(u, "u", t.size)
    return _out(_trapezoid(u2**2, t), one_d)


def saturated_fraction(u: ArrayLike, *, limit: float, tol: float = SATURATION_TOL) -> Scalars:
    """Fraction of samples at the actuator limit, #{k : |u_k| ≥ limit − tol} / n_time.

    Parameters
    ----------
    u : array_like
        (batch, n_time) or (n_time,) command [unit].
    limit : float
        Saturation magnitude [unit], > 0.
    tol : float
        Absolute tolerance [unit], ≥ 0, so that a clipped sample equal to the limit up to rounding counts.

    Returns
    -------
    float or numpy.ndarray
        Fraction in [0, 1] (a time fraction on a uniform grid); float for 1-D ``u``, (batch,) otherwise.
    """
    u2, one_d = _signal(u, "u")
    limit, tol = _finite_number("limit", limit), _finite_number("tol", tol)
    if limit <= 0 or tol < 0:
        raise ParameterError(f"need limit > 0 and tol ≥ 0, got limit={limit}, tol={tol}")
    return _out(np.mean(np.abs(u2) >= limit - tol, axis=-1), one_d)
