"""The per-run metrics of the report: tracking and effort (:func:`tracking_metrics`), and with the reference
profile's phases, hold error, overshoot and settling (:func:`steering_metrics`). Built from :mod:`.signals`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.metrics.hold import COMMAND_DRIFT_TOL, ERROR_DRIFT_TOL, HOLD_KEYS, hold_analysis, hold_summary
from stablefuzzy.metrics.signals import (
    Scalars,
    _edge_eps,
    _finite_number,
    _out,
    _signal,
    _target,
    _time,
    energy,
    hf_fraction,
    hold_error,
    iae,
    max_abs,
    overshoot,
    rms,
    saturated_fraction,
    settling_time,
    total_variation_per_second,
)

__all__ = ["STEERING_KEYS", "TRACKING_KEYS", "phase_masks", "steering_metrics", "tracking_metrics"]

_DEG = 180.0 / math.pi

STEERING_KEYS = ("rms_error_deg", "max_error_deg", "iae_deg_s", "hold_error_deg", "overshoot_deg", "settling_time_s",
                 "voltage_tv_per_s", "voltage_hf_fraction", "energy_v2s", "saturated_fraction", *HOLD_KEYS)
"""Keys of :func:`steering_metrics`, in report order."""


# ---------------------------------------------------------------------------------------------------------- phases
def phase_masks(t: ArrayLike, *, segments: Sequence[tuple[str, float, float]]) -> dict[str, NDArray[np.bool_]]:
    """Boolean masks selecting the samples of named phases (ramps, holds, …).

    Parameters
    ----------
    t : array_like
        (n_time,) sample times [s].
    segments : sequence of (name, start, end)
        Unique names; each phase is the half-open interval start ≤ t < end [s] (edges snapped to the grid within
        1e-6 of a sample period), so adjacent phases partition the samples; use ``end=math.inf`` to include the
        last sample.

    Returns
    -------
    dict of str to numpy.ndarray
        (n_time,) boolean mask per name, in the order given. Apply it as ``rms(e[:, m], t[m])``.
    """
    t = _time(t)
    eps = _edge_eps(t)
    masks: dict[str, NDArray[np.bool_]] = {}
    for i, segment in enumerate(segments):
        if len(segment) != 3 or not isinstance(segment[0], str):
            raise ParameterError(f"segments[{i}] = {segment!r} must be (name, start, end)")
        name, start, end = segment
        if name in masks:
            raise ParameterError(f"segments[{i}]: duplicate phase name {name!r}")
        if isinstance(start, bool) or isinstance(end, bool) or math.isnan(start) or math.isnan(end) or start >= end:
            raise ParameterError(f"segments[{i}] = {segment!r} must have start < end")
        masks[name] = (t >= start - eps) & (t < end - eps)
    return masks


# --------------------------------------------------------------------------------------------------------- summary
#: Keys of :func:`tracking_metrics` (the profile-free part of :data:`STEERING_KEYS`).
TRACKING_KEYS = ("rms_error_deg", "max_error_deg", "iae_deg_s", "voltage_tv_per_s", "voltage_hf_fraction",
                 "energy_v2s", "saturated_fraction")


def tracking_metrics(
    t: ArrayLike, error: ArrayLike, voltage: ArrayLike, *, voltage_limit: float, cutoff: float = 5.0
) -> dict[str, Scalars]:
    """The metrics of a run that need no knowledge of the reference profile (keys :data:`TRACKING_KEYS`).

    ``error`` is e = γ_d − γ [rad] and ``voltage`` the steer command [V], (batch, n_time) or (n_time,);
    ``voltage_limit`` [V] > 0 the command limit; ``cutoff`` [Hz] that of :func:`hf_fraction`.
    """
    t = _time(t, min_len=2)
    e, one_d = _signal(error, "error", t.size)
    v, _ = _signal(voltage, "voltage", t.size)
    values = {
        "rms_error_deg": _DEG * rms(e, t),
        "max_error_deg": _DEG * max_abs(e),
        "iae_deg_s": _DEG * iae(e, t),
        "voltage_tv_per_s": total_variation_per_second(v, t),
        "voltage_hf_fraction": hf_fraction(v, t, cutoff=cutoff),
        "energy_v2s": energy(v, t),
        "saturated_fraction": saturated_fraction(v, limit=voltage_limit),
    }
    return {key: _out(np.asarray(values[key]), one_d) for key in TRACKING_KEYS}


def steering_metrics(
    t: ArrayLike,
    reference: ArrayLike,
    angle: ArrayLike,
    voltage: ArrayLike,
    *,
    holds: Sequence[tuple[float, float]],
    ramps_end: Sequence[float],
    amplitude: float,
    voltage_limit: float,
    band: float | None = None,
    cutoff: float = 5.0,
    window: float = 1.0,
    error_drift_tol: float = ERROR_DRIFT_TOL,
    command_drift_tol: float = COMMAND_DRIFT_TOL,
) -> Mapping[str, Scalars]:
    """The report's per-run metrics of the steer channel (keys :data:`STEERING_KEYS`).

    Parameters
    ----------
    t : array_like
        (n_time,) sample times [s].
    reference : array_like
        Desired steer angle γ_d [rad]: (n_time,), (1, n_time) or (batch, n_time).
    angle : array_like
        Steer angle γ [rad]: (batch, n_time) or (n_time,).
    voltage : array_like
        Steer motor voltage [V], the same shape as ``angle``.
    holds : sequence of (start, end)
        Hold intervals [s] for ``hold_error_deg`` (mean |e| over the last ``window`` s of each, averaged).
    ramps_end : sequence of float
        Times [s] at which ramps end; each must lie in one of ``holds``, and the transient after it is measured
        from it to the end of that hold. Its direction is the sign of the reference's change since the previous
        ramp end (or ``t[0]``), taken from the first row of ``reference`` (a batch shares one profile).
    amplitude : float
        Amplitude of the steer profile [rad], > 0; sets the default band.
    voltage_limit : float
        Actuator saturation [V], > 0.
    band : float, optional
        Settling band [rad]; default max(0.5°, 2 % of ``amplitude``) (the notes' rule).
    cutoff : float
        Cut-off for ``voltage_hf_fraction`` [Hz].
    window : float
        Averaging window of ``hold_error_deg`` [s].
    error_drift_tol, command_drift_tol : float
        The drift bounds of a settled hold [rad], [V] (:func:`~.hold.hold_analysis`).

    Returns
    -------
    dict of str to (float or numpy.ndarray)
        ``rms_error_deg`` [deg], ``max_error_deg`` [deg], ``iae_deg_s`` [deg·s], ``hold_error_deg`` [deg],
        ``overshoot_deg`` (worst over ``ramps_end``, [deg]), ``settling_time_s`` (worst over ``ramps_end``, [s],
        ``inf`` if never settled), ``voltage_tv_per_s`` [V/s], ``voltage_hf_fraction`` [1], ``energy_v2s`` [V²·s],
        ``saturated_fraction`` [1], and the settled-window keys :data:`~.hold.HOLD_KEYS` of
        :func:`~.hold.hold_summary` (``hold_settled`` and ``hunting`` as 1.0/0.0; NaN where undefined); each
        (batch,) for 2-D ``angle`` or float for 1-D. Errors use e = γ_d − γ. ``hold_error_deg`` is read at the end
        of each hold whether or not the loop is at rest there; ``settled_hold_error_deg`` only where it is.
    """
    t = _time(t, min_len=2)
    y2, one_d = _signal(angle, "angle", t.size)
    v2, _ = _signal(voltage, "voltage", t.size)
    if v2.shape != y2.shape:
        raise ParameterError(f"voltage {np.shape(voltage)} and angle {np.shape(angle)} must have the same shape")
    ref = _target(reference, y2.shape)
    amplitude = _finite_number("amplitude", amplitude)
    if amplitude <= 0:
        raise ParameterError(f"amplitude must be > 0 [rad], got {amplitude}")
    band = max(math.radians(0.5), 0.02 * amplitude) if band is None else band
    if len(ramps_end) == 0:
        raise ParameterError("ramps_end must contain at least one time")
    e = ref - y2
    eps = _edge_eps(t)
    over = np.zeros(y2.shape[0])
    settle = np.zeros(y2.shape[0])
    previous = float(t[0])
    for i, tau in enumerate(ramps_end):
        tau = _finite_number(f"ramps_end[{i}]", tau)
        ends = [h[1] for h in holds if h[0] - eps <= tau < h[1] - eps]
        if not ends:
            raise ParameterError(f"ramps_end[{i}] = {tau} lies in none of the holds {list(holds)!r}")
        change = np.interp(tau, t, ref[0]) - np.interp(previous, t, ref[0])
        if change == 0:
            raise ParameterError(f"ramps_end[{i}] = {tau}: the reference does not change before it")
        direction = 1 if change > 0 else -1
        over = np.maximum(over, np.atleast_1d(overshoot(y2, t, direction=direction, target=ref, start=tau,
                                                        end=ends[0])))
        settle = np.maximum(settle, np.atleast_1d(settling_time(y2, t, band=band, target=ref, start=tau,
                                                                end=ends[0])))
        previous = tau
    values: dict[str, Scalars] = {
        **tracking_metrics(t, e, v2, voltage_limit=voltage_limit, cutoff=cutoff),
        "hold_error_deg": _DEG * hold_error(e, t, holds=holds, window=window),
        "overshoot_deg": _DEG * over,
        "settling_time_s": settle,
        **hold_summary(hold_analysis(e, v2, t, holds=holds, window=window, error_drift_tol=error_drift_tol,
                                     command_drift_tol=command_drift_tol)),
    }
    return {key: _out(np.asarray(values[key], dtype=np.float64), one_d) for key in STEERING_KEYS}
