"""Window integration of logged signals for identification (:mod:`stablefuzzy.identify`, issue 25).

A regression row integrated over a window needs no derivative of a measured signal: the signal's change over the
window and sums of sampled columns. Here: the zero-phase filter, the windows inside runs of usable samples, the
end-averaged change and sum (every window's row the mean of the rows of the windows whose ends are shifted by
−ends … +ends samples — exact for columns linear in the data, while the errors at the ends enter averaged), and
the errors-in-variables pieces: a signal's white-noise variance and the energy the filter-and-window operator
gives it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, sosfiltfilt

from stablefuzzy.errors import ParameterError

__all__ = ["change", "end_average", "error_energy", "lowpass", "shifted_windows", "summed", "white_variance",
           "window_starts"]


def lowpass(x: NDArray[np.float64], cutoff: float, ts: float) -> NDArray[np.float64]:
    nyq = 0.5 / ts
    if not 0 < cutoff < nyq:
        raise ParameterError(f"identify: cutoff = {cutoff!r} Hz must lie in (0, {nyq:g}) for Ts = {ts:g} s")
    return sosfiltfilt(butter(4, cutoff / nyq, output="sos"), x)


def white_variance(x: NDArray[np.float64]) -> float:
    """The variance of a signal's white measurement error from its third differences (var Δ³ε = 20 σ²; a smooth
    signal's own third difference, of order Ts³ x‴, is negligible at 100 Hz) [unit²]."""
    d3 = np.diff(x, 3)
    return float(np.mean(d3 * d3)) / 20.0


def error_energy(cutoff: float, ts: float, n_w: int, ends: int) -> tuple[float, float, float]:
    """Σᵤ of products of the window differences of the impulse responses of the rate (gradient of the filtered
    angle) and of the filtered angle, both end-averaged: a white error of variance σ² in the angle puts σ²·e_ww
    into a window's Δω, σ²·e_wg into its covariance with the angle's change, σ²·e_gg into the latter."""
    size = 8 * (n_w + 2 * ends) + 2048
    imp = np.zeros(size)
    imp[size // 2] = 1.0
    low = lowpass(imp, cutoff, ts)
    hg = np.nan_to_num(end_average(low, ends))
    hw = np.nan_to_num(end_average(np.gradient(low, ts), ends))
    dg, dw = hg[n_w:] - hg[:-n_w], hw[n_w:] - hw[:-n_w]
    return float(dw @ dw), float(dw @ dg), float(dg @ dg)


def window_starts(keep: NDArray[np.bool_], n: int) -> NDArray[np.int64]:
    """First indices of consecutive, non-overlapping windows of ``n`` kept intervals."""
    out, k = [], 0
    while k + n <= keep.size:
        run = keep[k:k + n]
        if run.all():
            out.append(k)
            k += n
        else:
            k += int(np.flatnonzero(~run)[-1]) + 1
    return np.asarray(out, dtype=np.int64)


def end_average(x: NDArray[np.float64], m: int) -> NDArray[np.float64]:
    """The centred mean of ``x`` over 2m + 1 samples (NaN where it would leave the record)."""
    out = np.full(x.size, np.nan)
    if x.size > 2 * m:
        out[m: x.size - m] = np.convolve(x, np.full(2 * m + 1, 1.0 / (2 * m + 1)), "valid")
    return out


def shifted_windows(valid: NDArray[np.bool_], lo: NDArray[np.int64], hi: NDArray[np.int64],
                     ends: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The windows [lo, hi) of intervals whose shifts by −ends … +ends stay in the record with every interval they
    use ``valid``."""
    inside = (lo - ends >= 0) & (hi + ends <= valid.size)
    lo, hi = lo[inside], hi[inside]
    bad = np.concatenate([[0], np.cumsum(~valid)])
    good = bad[hi + ends] - bad[lo - ends] == 0
    return lo[good], hi[good]


def change(x: NDArray[np.float64], lo: NDArray[np.int64], hi: NDArray[np.int64], ends: int) -> NDArray[np.float64]:
    """x(hi) − x(lo) per window, each end the centred mean over 2·ends + 1 samples (the mean of the shifted
    windows' changes)."""
    run = end_average(x, ends)
    return run[hi] - run[lo]


def summed(c: NDArray[np.float64], lo: NDArray[np.int64], hi: NDArray[np.int64], ends: int) -> NDArray[np.float64]:
    """Σ c over intervals lo … hi − 1 per window, averaged over the shifted windows (cumulative sums' change)."""
    return change(np.concatenate([[0.0], np.cumsum(c)]), lo, hi, ends)
