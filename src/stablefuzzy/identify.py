"""Identification of the steer axis from vehicle logs: eq. (2) by least squares, with joint intervals (issue 25).

**Status** (``benchmarks/identification.py`` measures it and docs/vehicle.md quotes it): on 200 simulated logs
with noise, quantisation and the computation delay the joint intervals hold the truth on ≥ 94 % of the logs for
every quantity it identifies, with median errors within 0.15 σ, and K₁ and K₂ of the identified box cover what
the plant needs on 200 of 200 logs. :func:`identified_uncertainty` turns the estimates into the box the rest of the
tool reads (``stablefuzzy identify``), refusing to invent a bound for what the logs do not identify.

**Errors in variables.** The angle and the speed are measured (noise, quantisation); a regressor measured with
error biases plain least squares towards zero. Two remedies: (a) every window's
row is the mean of the rows of the windows whose ends are shifted by −``END_AVERAGE`` … +``END_AVERAGE``
samples — each column is linear in the data, so the mean row obeys the same equation exactly, while the errors
at the ends enter averaged; (b) the steer row's Δω, the rate's change from the differentiated filtered angle, keeps an
error whose variance is the raw angle's white-noise variance (from third differences) times the operator's
energy, and the corrected least squares of :func:`_fit` removes its attenuation (Fuller 1987). Δv is not
corrected: the speed loop acts on the measured speed, so its error is not independent of the true speed.

**Electrical** (the servo, :mod:`stablefuzzy.plant.actuator`): with the command u held over a sample and the
current limiter inactive, L i' = G u − R i − Kb n ω. (i) Per sample, its exact zero-order-hold form

    i_k = a i_{k−1} + b₁ G u_{k−1} + b₂ ω_{k−1} + b₃ ω_k,   a = e^{−R Ts/L},  b₁ = (1 − a)/R

(the back-EMF's convolution with ω linear over the sample; ω from the zero-phase filtered angle) gives the decay
a, and L = −R Ts/ln a with the R of (ii); L's interval is the hull of that and of (ii)'s own Δi coefficient
(each estimator's approximation biases it by a few per cent, more than its noise-only interval allows).
(ii) Over windows of ``window`` seconds, its integral G Ts Σu = R ∫i dt + Kb n Δγ + L Δi (+ c Δω, a nuisance
column: the per-sample mean current's leading error is proportional to the rate's change) gives R and Kb:
the back-EMF's integral is the angle's change, so the steer's fast motion, which the encoder cannot resolve,
and its quantisation enter only at the window's ends; ∫i over each sample follows from the current's
exponential relaxation with the decay a of (i). Samples where the supply clips G u, the current is
within 10 % of I_max (the limiter may act) or |ω| is near the rate governor's threshold are left out. Kt = Kb (one
constant in SI units, :data:`~stablefuzzy.plant.uncertainty.TIED_PARAMETERS`).

**Mechanical** (the steer row of eq. (1)–(2)): η n Kt i = N v̇ + Mω (h ω̇ + ½ h' ω²) + Cs1 ω² + Cs2 v ω +
τsf(v) sgn ω, with τsf(v) = τsf_roll (1 − b(v)) + τsf_stand b(v) and h(γ) the steering linkage's inertia shape
(structural, from the prior plant: :mod:`stablefuzzy.plant.steer_shape`), integrated over windows of
``row_window`` seconds, so that no second derivative of the angle is taken (its noise enters Δω at the
window's ends only): Σ n ī Ts against (Δv, Δ(h ω) − Σ ½ h' ω² Ts, Σ ω² Ts, Σ v ω Ts, Σ (1 − b) sgn ω Ts,
Σ b sgn ω Ts) — h is within 0.6 % of 1 by default, and the errors-in-variables correction of Δω is applied to
Δ(h ω) unchanged — with ī the mean current of each sample (the electrical equation integrated over it), ω and
v from the zero-phase filtered angle and speed (a 4th-order Butterworth run forwards and backwards, ``cutoff``
Hz). Windows lie inside runs where the steer slips one way (|ω| ≥ ω_w + ``stick_margin``, ``guard`` seconds
clear of the stick band): there the friction is τsf sgn ω. The regression gives β = Ω/(η Kt); the efficiency
η cannot be told apart from the scale of Ω — no log identifies it — so it must be supplied.

**Intervals.** Ordinary least squares over every log; per parameter the larger of two variances that allow for
the coloured residuals (the filter and the loop colour them): Newey–West (HAC, Bartlett weights, ``lag``
samples) and a moving-block bootstrap (:data:`BOOTSTRAP` resamples of ``block``-second blocks, seeded, whose
correlations are kept); then simultaneous intervals: z = Φ⁻¹(1 − α/2p)
over the p parameters of each regression (Bonferroni), propagated to (R, L, Kb) by the delta method and to Ω by
interval products with Kt's and η's intervals. A parameter whose column does not move (its RMS below 10⁻⁶ of
the largest) or whose interval's half-width exceeds half its estimate is **not identified**; cond of the
column-scaled regressor is reported.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import norm

from stablefuzzy.errors import ParameterError, UnidentifiedError
from stablefuzzy.io.vehicle_log import VehicleLog
from stablefuzzy.log_windows import (
    change,
    error_energy,
    lowpass,
    shifted_windows,
    summed,
    white_variance,
    window_starts,
)
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantParams
from stablefuzzy.plant.steer_shape import shape
from stablefuzzy.plant.uncertainty import TIED_PARAMETERS, ParameterBound, ParameterUncertainty

__all__ = ["MECHANICAL", "Estimate", "Identification", "MotorFacts", "identified_uncertainty", "identify"]

#: The mechanical parameters in the order of the regressor's columns (names of the parameter file).
MECHANICAL = ("vehicle.coupling_inertia", "vehicle.steer_inertia", "vehicle.cs1", "vehicle.cs2",
              "vehicle.steer_friction_rolling", "vehicle.steer_friction_standstill")
ELECTRICAL = ("steer_motor.resistance", "steer_motor.inductance", "steer_motor.back_emf_constant")
TIED = "steer_motor.torque_constant"
EFFICIENCY = "steer_motor.efficiency"
_SILENT = 1e-6
_ROWS_PER_PARAMETER = 10
#: Resamples of the moving-block bootstrap.
BOOTSTRAP = 200
_LOOSE = 0.5
#: Samples each side over which the windows' ends are averaged (:func:`_window_rows`).
END_AVERAGE = 10
#: The servo's window lengths [s] tried, longest first: 1 s leaves less errors-in-variables bias than 0.5 s (R, Kb
#: ≈ ±0.25 σ at 0.5 s on 40 benchmark logs, within ±0.13 σ at 1 s on 200), but a log shorter than ≈ 45 s has too
#: few 1-s windows.
WINDOWS = (1.0, 0.5)
#: The steer row's window lengths [s] tried, longest first: Δv, the coupling N's column, is measured with an error
#: the correction cannot remove (the speed loop acts on the measured speed), and its attenuation falls as the
#: window's change grows against the error at its ends — N's median error on 200 benchmark logs −0.27 σ at 0.2 s,
#: −0.15 σ at 0.3 s — at the price of fewer windows (τsf,stand's interval ×4); a short log falls back to 0.2 s.
ROW_WINDOWS = (0.3, 0.2)


@dataclass(frozen=True, slots=True, kw_only=True)
class MotorFacts:
    """What identification takes as known (structure, not estimated): gear ratio n, amplifier gain G [-],
    supply [V], current limit I_max [A], the rate governor's threshold [rad/s] (inf: none), the friction
    blend speed v_b [m/s], the stick band ω_w [rad/s] and the prior plant whose steering linkage gives the
    inertia's shape h(γ) (``plant``; None: Mω constant, h ≡ 1)."""

    gear_ratio: float
    amplifier_gain: float
    supply_voltage: float
    current_limit: float
    rate_threshold: float
    blend_speed: float
    stick_rate: float
    plant: PlantParams | None = None


@dataclass(frozen=True, slots=True)
class Estimate:
    """One parameter: value and simultaneous interval [low, high] (SI units); ``identified`` False with why."""

    name: str
    value: float
    low: float
    high: float
    identified: bool
    reason: str = ""


@dataclass(frozen=True, slots=True)
class Identification:
    """The estimates by parameter name, cond of each scaled regressor, the samples used, the level, and what the
    logs identify of the mechanical parameters by themselves: Ω/(η Kt) by name (``ratios``)."""

    estimates: dict[str, Estimate]
    condition: dict[str, float]
    samples: dict[str, int]
    level: float
    ratios: dict[str, Estimate]

    @property
    def unidentified(self) -> tuple[str, ...]:
        """Names the logs do not identify (module docstring)."""
        return tuple(n for n, e in self.estimates.items() if not e.identified)


def identify(logs: Sequence[VehicleLog], facts: MotorFacts, *, efficiency: tuple[float, float] | None = None,
             level: float = 0.95, cutoff: float = 4.0, rate_cutoff: float = 8.0, stick_margin: float = 0.05,
             guard: float = 0.3, lag: int | None = None, block: float = 2.0, window: float | None = None,
             row_window: float | None = None, seed: int = 0) -> Identification:
    """Estimate the steer axis's parameters from ``logs`` (module docstring).

    Parameters
    ----------
    logs : sequence of VehicleLog
        One or more logs (same or different runs); their samples are pooled.
    facts : MotorFacts
        The known structure.
    efficiency : (float, float), optional
        η's interval, supplied (no log identifies it); None leaves Ω unidentified but for its ratios.
    level : float
        Joint confidence level of each regression's intervals (Bonferroni).
    cutoff, rate_cutoff : float
        The zero-phase filter's cut-off [Hz] for the mechanical regression, and for the steer rate of the
        electrical one (whose back-EMF needs the rate's faster content).
    stick_margin, guard : float
        Left out: |ω| < ω_w + stick_margin [rad/s], and within ``guard`` [s] of it.
    window, row_window : float
        Window lengths [s] of the electrical integral (R, Kb) and of the steer row's; None: the longest of
        :data:`WINDOWS`, :data:`ROW_WINDOWS` the logs give enough rows of.
    lag : int, optional
        Newey–West lag [samples]; default 3 × the filter's time constant in samples.
    block : float
        Block length of the moving-block bootstrap [s].
    seed : int
        Seed of the bootstrap's draws.
    """
    if not logs:
        raise ParameterError("identify: no logs")
    if not 0.5 < level < 1.0:
        raise ParameterError(f"identify: level = {level!r}; need 0.5 < level < 1")
    ts = logs[0].period
    lag_n = int(lag) if lag is not None else max(3, round(3.0 / (2.0 * math.pi * cutoff * ts)))
    block_n = max(lag_n, round(block / ts))
    out: dict[str, Estimate] = {}
    cond: dict[str, float] = {}
    samples: dict[str, int] = {}
    y_e, x_e = _stack([_electrical_rows(log, facts, rate_cutoff) for log in logs])
    elec = _fit(y_e, x_e, lag_n, level, block=block_n, seed=seed)
    cond["electrical"], samples["electrical"] = elec.cond, y_e.size
    a = float(elec.beta[0])
    for length in (WINDOWS if window is None else (window,)):  # the longest the logs give enough rows of
        y_w, x_w = _stack([_window_rows(log, facts, a, length, rate_cutoff) for log in logs])
        if y_w.size >= _ROWS_PER_PARAMETER * x_w.shape[1]:
            break
    window = length
    samples["electrical windows"] = y_w.size
    if y_w.size < _ROWS_PER_PARAMETER * x_w.shape[1]:  # too short to integrate the servo over: nothing is known
        why = (f"only {y_w.size} usable windows of {window:g} s for the servo's R and Kb (need "
               f"{_ROWS_PER_PARAMETER * x_w.shape[1]}): a longer log")
        none = {n: Estimate(n, math.nan, math.nan, math.nan, False, why) for n in (*ELECTRICAL, TIED, *MECHANICAL)}
        return Identification(none | {EFFICIENCY: _efficiency(efficiency)}, cond, samples, level,
                              {n: none[n] for n in MECHANICAL})
    win = _fit(y_w, x_w, 1, level, block=max(1, round(block / window)), seed=seed + 2)
    kb = _servo_from_windows(win, facts, out)
    _inductance(elec, win, ts, out[ELECTRICAL[0]], out)
    servo = (out[ELECTRICAL[0]].value, out[ELECTRICAL[1]].value, out[ELECTRICAL[2]].value * facts.gear_ratio)
    for row_length in (ROW_WINDOWS if row_window is None else (row_window,)):  # the longest with enough rows
        parts = [_mechanical_rows(log, facts, cutoff, stick_margin, guard, servo, row_length) for log in logs]
        y_m, x_m = _stack([(p[0], p[1]) for p in parts])
        if y_m.size >= _ROWS_PER_PARAMETER * x_m.shape[1]:
            break
    row_window = row_length
    noise = (np.concatenate([p[2] for p in parts]), np.concatenate([p[3] for p in parts]))
    samples["mechanical"] = y_m.size
    if y_m.size < _ROWS_PER_PARAMETER * x_m.shape[1]:  # too little slipping one way: nothing of the row is known
        why = (f"only {y_m.size} windows of {row_window:g} s where the steer slips one way (need "
               f"{_ROWS_PER_PARAMETER * x_m.shape[1]}): excite it (stablefuzzy excite)")
        ratios = {n: Estimate(n, math.nan, math.nan, math.nan, False, why) for n in MECHANICAL}
        out |= ratios
        out[EFFICIENCY] = _efficiency(efficiency)
        cond["mechanical"] = math.nan
        return Identification(out, cond, samples, level, ratios)
    mech = _fit(y_m, x_m, 1, level, block=max(1, round(block / row_window)), seed=seed + 1, noise=noise)
    cond["mechanical"] = mech.cond
    ratios = _mechanical(mech, kb, efficiency, out)
    return Identification(out, cond, samples, level, ratios)


@dataclass(frozen=True, slots=True)
class _Fit:
    beta: NDArray[np.float64]
    cov: NDArray[np.float64]
    z: float
    cond: float
    silent: NDArray[np.bool_]


def _stack(parts: list[tuple[NDArray[np.float64], NDArray[np.float64]]]) -> tuple[NDArray, NDArray]:
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _fit(y: NDArray[np.float64], x: NDArray[np.float64], lag: int, level: float, *, block: int,
         seed: int, noise: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> _Fit:
    """Least squares on the columns that move, HAC covariance (Newey–West), the Bonferroni z of ``level``.

    ``noise`` = (per-row variances of each column's measurement error (N, p), per-row covariances of each column's
    error with y's (N, p)): the corrected least squares of errors in variables (Fuller 1987, sec. 2.2),
    β = (XᵀX − Σ S_xx)⁻¹ (Xᵀy − Σ s_xy), whose estimating equation is unbiased where plain least squares is
    attenuated; its HAC sandwich and the bootstrap use the same correction."""
    if y.size < _ROWS_PER_PARAMETER * x.shape[1]:
        raise ParameterError(f"identify: {y.size} usable samples for {x.shape[1]} parameters; the logs do not "
                             "move the axis enough (longer logs, or an exciting profile: stablefuzzy excite)")
    rms = np.sqrt(np.mean(x * x, axis=0))
    silent = rms < _SILENT * rms.max()
    cols = ~silent
    xs = x[:, cols] / rms[cols]
    s_xx, s_xy = ((np.zeros_like(xs), np.zeros_like(xs)) if noise is None
                  else (noise[0][:, cols] / rms[cols] ** 2, noise[1][:, cols] / rms[cols]))
    q, r = np.linalg.qr(xs)
    bread = np.linalg.inv(xs.T @ xs - np.diag(s_xx.sum(axis=0)))
    b_s = bread @ (xs.T @ y - s_xy.sum(axis=0)) if noise is not None else np.linalg.solve(r, q.T @ y)
    resid = y - xs @ b_s
    score = xs * resid[:, None] + s_xx * b_s[None, :] - s_xy  # the corrected estimating equation, per row
    hac = bread @ _newey_west(score, lag) @ bread.T
    boot = _block_bootstrap(y, xs, block, seed, s_xx, s_xy)
    # the wider of the two per parameter (correlations from the bootstrap): neither is allowed to be optimistic
    scale = np.sqrt(np.maximum(np.diag(hac), np.diag(boot)) / np.maximum(np.diag(boot), 1e-300))
    cov_s = boot * np.outer(scale, scale)
    beta = np.full(x.shape[1], np.nan)
    cov = np.full((x.shape[1], x.shape[1]), np.nan)
    beta[cols] = b_s / rms[cols]
    cov[np.ix_(cols, cols)] = cov_s / np.outer(rms[cols], rms[cols])
    p = int(cols.sum())
    z = float(norm.ppf(1.0 - (1.0 - level) / (2.0 * p)))
    return _Fit(beta, cov, z, float(np.linalg.cond(r)), silent)


def _block_bootstrap(y: NDArray[np.float64], x: NDArray[np.float64], block: int, seed: int,
                     s_xx: NDArray[np.float64], s_xy: NDArray[np.float64]) -> NDArray[np.float64]:
    """Covariance of the (corrected) least-squares coefficients over moving-block bootstrap resamples of the
    rows (seeded)."""
    rng = np.random.default_rng(seed)
    n = y.size
    blocks = max(1, n // block)
    starts = rng.integers(0, max(1, n - block + 1), size=(BOOTSTRAP, blocks))
    est = np.empty((BOOTSTRAP, x.shape[1]))
    corrected = bool(np.any(s_xx) or np.any(s_xy))
    for b in range(BOOTSTRAP):
        idx = (starts[b][:, None] + np.arange(min(block, n))[None, :]).ravel()
        if corrected:
            xb = x[idx]
            est[b] = np.linalg.lstsq(xb.T @ xb - np.diag(s_xx[idx].sum(axis=0)), xb.T @ y[idx]
                                     - s_xy[idx].sum(axis=0), rcond=None)[0]  # a resample may miss a column
        else:
            est[b] = np.linalg.lstsq(x[idx], y[idx], rcond=None)[0]
    return np.cov(est, rowvar=False)


def _newey_west(u: NDArray[np.float64], lag: int) -> NDArray[np.float64]:
    s = u.T @ u
    for j in range(1, lag + 1):
        g = u[j:].T @ u[:-j]
        s += (1.0 - j / (lag + 1.0)) * (g + g.T)
    return s




def _linear_servo(volt: NDArray[np.float64], i: NDArray[np.float64], f: MotorFacts) -> NDArray[np.bool_]:
    """Per sample interval: the supply does not clip G u and the current stays 10 % clear of the limiter's I_max."""
    return (np.abs(volt[:-1]) < 0.98 * f.supply_voltage) & (np.maximum(np.abs(i[:-1]), np.abs(i[1:]))
                                                            < 0.9 * f.current_limit)


def _electrical_rows(log: VehicleLog, f: MotorFacts, cutoff: float) -> tuple[NDArray, NDArray]:
    ts = log.period
    rate = np.gradient(lowpass(log.steer_angle, cutoff, ts), ts)  # ω at the samples
    i, volt = log.steer_current, f.amplifier_gain * log.steer_voltage
    keep = _linear_servo(volt, i, f) & (np.maximum(np.abs(rate[:-1]), np.abs(rate[1:])) < 0.95 * f.rate_threshold)
    x = np.column_stack([i[:-1], volt[:-1], rate[:-1], rate[1:]])
    return i[1:][keep], x[keep]


def _mechanical_rows(log: VehicleLog, f: MotorFacts, cutoff: float, margin: float, guard: float,
                     servo: tuple[float, float, float], window: float,
                     ends: int = END_AVERAGE) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The steer row integrated over windows of ``window`` seconds (module docstring): per sample interval the
    mean current from the electrical equation integrated over it (R T ī = G u_k T − Kb n Δγ − L Δi, exact while
    the command is held and the limiter inactive; R, L, Kb n of the electrical fits), the columns at the
    interval's middle; per window Σ n ī Ts against (Δv, Δ(h ω) − Σ ½ h' ω² Ts, Σ ω² Ts, Σ v ω Ts, Σ (1 − b) sgn ω Ts,
    Σ b sgn ω Ts), h(γ) the linkage's inertia shape (∫ (h ω̇ + ½ h' ω²) dt = Δ(h ω) − ∫ ½ h' ω² dt)."""
    ts = log.period
    r, ind, kbn = servo
    gamma = lowpass(log.steer_angle, cutoff, ts)
    v_s = lowpass(log.drive_speed, cutoff, ts)
    i, volt = log.steer_current, f.amplifier_gain * log.steer_voltage
    cur = (volt[:-1] - kbn * np.diff(gamma) / ts - ind * np.diff(i) / ts) / r
    usable = _linear_servo(volt, i, f)
    w_s = np.gradient(gamma, ts)
    w, v = 0.5 * (w_s[1:] + w_s[:-1]), 0.5 * (v_s[1:] + v_s[:-1])
    h = np.ones((gamma.size, 2)) * (1.0, 0.0) if f.plant is None else shape(
        gamma, np.repeat(f.plant.to_array()[None], gamma.size, axis=0))
    z = np.clip(v / f.blend_speed, -1.0, 1.0)
    b = np.where(np.abs(v) < f.blend_speed, (1.0 - z * z) ** 2, 0.0)
    sgn = np.sign(w)
    n_guard = math.ceil(guard / ts)
    moving = np.where(np.abs(w) >= f.stick_rate + margin, sgn, 0.0)  # slipping one way, clear of the stick band
    span = np.convolve(moving, np.ones(2 * n_guard + 1), "same")
    linear = (np.abs(w) < 0.95 * f.rate_threshold) & usable
    keep = (np.abs(span) == 2 * n_guard + 1) & linear  # all ±guard
    short = max(0, n_guard - ends)  # what the shifted windows' ends need: within `ends` of a kept interval
    near = (np.abs(np.convolve(moving, np.ones(2 * short + 1), "same")) == 2 * short + 1) & linear
    keep[:n_guard] = keep[-n_guard:] = near[:n_guard] = near[-n_guard:] = False  # the filter's ends
    # integrated over windows of `window` s inside runs of kept intervals: Mω Δ(hω) + N Δv + Σ(...) Ts = η n Kt Σ ī Ts
    # (no second derivative: the angle's noise enters Δω at the window's ends only)
    cols = np.column_stack([-0.25 * (h[1:, 1] + h[:-1, 1]) * w * w, w * w, v * w, (1.0 - b) * sgn, b * sgn]) * ts
    n_w = max(2, round(window / ts))
    starts = window_starts(keep, n_w)
    if starts.size == 0:
        return np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6)), np.zeros((0, 6))
    # each row the mean of the windows shifted by −ends … +ends samples (exact: every column is linear in the
    # data; the ends' errors enter averaged), so every interval those windows use must be linear and slipping
    # the same way (within `ends` of a kept window, the guard less `ends` suffices for that)
    lo, hi = shifted_windows(near, starts, starts + n_w, ends)
    sums = [summed(col, lo, hi, ends) for col in cols.T]
    x = np.column_stack([change(v_s, lo, hi, ends), change(h[:, 0] * w_s, lo, hi, ends) + sums[0], *sums[1:]])
    # the measurement error of Δω (errors in variables; its covariance with y's, through the angle in the mean
    # current, vanishes for a zero-phase filter and is computed anyway): the raw angle's white-noise variance ×
    # the operator's energy. Δv is left uncorrected: the speed loop acts on the measured speed, so its error is
    # not independent of the true speed and the same correction overshoots (docs/vehicle.md)
    e_ww, e_wg, _ = error_energy(cutoff, ts, n_w, ends)
    var_g = white_variance(log.steer_angle)
    s_xx, s_xy = np.zeros_like(x), np.zeros_like(x)
    s_xx[:, 1] = var_g * e_ww
    s_xy[:, 1] = -f.gear_ratio * kbn / r * var_g * e_wg
    return f.gear_ratio * ts * summed(cur, lo, hi, ends), x, s_xx, s_xy








def _efficiency(efficiency: tuple[float, float] | None) -> Estimate:
    if efficiency is None:
        return Estimate(EFFICIENCY, math.nan, math.nan, math.nan, False,
                        "no log identifies it (only Ω/η is): supply its interval")
    lo, hi = efficiency
    return Estimate(EFFICIENCY, 0.5 * (lo + hi), lo, hi, True, "supplied")


def _interval(fit: _Fit, j: int) -> tuple[float, float, float]:
    value = float(fit.beta[j])
    half = fit.z * math.sqrt(max(float(fit.cov[j, j]), 0.0))
    return value, value - half, value + half


def _inductance(fit: _Fit, win: _Fit, ts: float, r: Estimate, out: dict[str, Estimate]) -> None:
    """L from two estimators with different approximations, their intervals' hull (module docstring): the
    sample-level decay a with the windows' R (L = −R Ts/ln a rises with both: the corners of their intervals bound
    it), and the windows' own Δi coefficient. The decay's approximation (the back-EMF linear over a sample, the
    rate from the filtered angle) and the windows' (the current's mean over a sample from its relaxation) each
    bias their estimate by a few per cent, more than their noise-only intervals allow: the hull of the two holds
    what either misses (benchmarks/identification.py measures the coverage)."""
    if fit.silent.any():
        raise ParameterError("identify: the logs do not move the current, the voltage and the steer together")
    a, lo, hi = _interval(fit, 0)
    if not 0.0 < lo <= hi < 1.0:
        out[ELECTRICAL[1]] = Estimate(ELECTRICAL[1], math.nan, math.nan, math.nan, False,
                                      f"the current's decay over a sample, {a:.3g} ∈ [{lo:.3g}, {hi:.3g}], is not "
                                      "inside (0, 1): the sampling is too slow for the servo's pole")
        return

    def ind(res: float, dec: float) -> float:
        return -res * ts / math.log(dec)

    _, w_lo, w_hi = _interval(win, 2)
    ends = [ind(x, y) for x in (r.low, r.high) for y in (lo, hi)]
    out[ELECTRICAL[1]] = _estimate(ELECTRICAL[1], ind(r.value, a), min(*ends, w_lo), max(*ends, w_hi))










def _window_rows(log: VehicleLog, f: MotorFacts, a: float, window: float, cutoff: float,
                 ends: int = END_AVERAGE) -> tuple[NDArray, NDArray]:
    """The electrical equation integrated over windows of ``window`` seconds (module docstring): G Ts Σu =
    R ∫i dt + Kb n Δγ + L Δi — the back-EMF's integral is the angle's change, exact whatever the rate did in
    between (the encoder's error enters only at the window's ends); ∫i over each sample from its exponential
    relaxation (decay a of the sample-level fit).

    Each row is the mean of the rows of the 2·``ends`` + 1 windows whose ends are shifted by −ends … +ends samples:
    every column is linear in the data, so the mean row obeys the same equation exactly, while the angle's noise
    and quantisation at the ends — the regressor's own error, which biases Kb towards zero and R up
    (errors in variables) — enter averaged over 2·ends + 1 samples."""
    ts = log.period
    if not 0.0 < a < 1.0:
        raise ParameterError(f"identify: the current's decay over a sample a = {a:.3g} is not in (0, 1)")
    i, volt = log.steer_current, f.amplifier_gain * log.steer_voltage
    i_inf = (i[1:] - a * i[:-1]) / (1.0 - a)
    mean = i_inf + (i[:-1] - i_inf) * (1.0 - a) / -math.log(a)
    rate = np.diff(log.steer_angle) / ts
    ok = _linear_servo(volt, i, f) & (np.abs(rate) < 0.9 * f.rate_threshold)
    n = max(2, round(window / ts))
    m = (i.size - 1) // n
    lo, hi = shifted_windows(ok, np.arange(m) * n, np.arange(1, m + 1) * n, ends)
    rate_f = np.gradient(lowpass(log.steer_angle, cutoff, ts), ts)
    x = np.column_stack([ts * summed(mean, lo, hi, ends), f.gear_ratio * change(log.steer_angle, lo, hi, ends),
                         change(i, lo, hi, ends), change(rate_f, lo, hi, ends)])
    return ts * summed(volt[:-1], lo, hi, ends), x


def _servo_from_windows(fit: _Fit, f: MotorFacts, out: dict[str, Estimate]) -> tuple[float, float, float]:
    """R and Kb (and Kt) from the window regression (its coefficients directly)."""
    for name, j in ((ELECTRICAL[0], 0), (ELECTRICAL[2], 1)):
        value, lo, hi = _interval(fit, j)
        out[name] = _estimate(name, value, lo, hi)
    kb = out[ELECTRICAL[2]]
    out[TIED] = Estimate(TIED, kb.value, kb.low, kb.high, kb.identified,
                         kb.reason or "tied: Kt = Kb in SI units (identified as the back-EMF constant; a box keeps its "
                         "file's ratio Kt/Kb)")
    return kb.value, kb.low, kb.high


def _estimate(name: str, value: float, low: float, high: float, silent: bool = False) -> Estimate:
    if silent or not math.isfinite(value):
        return Estimate(name, math.nan, math.nan, math.nan, False, "its column does not move in the logs")
    half = 0.5 * (high - low)
    if half > _LOOSE * abs(value):
        return Estimate(name, value, low, high, False,
                        f"±{half:.3g} at the joint level against an estimate of {value:.3g}: too loose")
    return Estimate(name, value, low, high, True)


def _mechanical(fit: _Fit, kb: tuple[float, float, float], efficiency: tuple[float, float] | None,
                out: dict[str, Estimate]) -> dict[str, Estimate]:
    """Ω = β η Kt: interval products with Kt's interval and the supplied η (module docstring)."""
    out[EFFICIENCY] = _efficiency(efficiency)
    ratios = {}
    for j, name in enumerate(MECHANICAL):
        if fit.silent[j]:
            out[name] = ratios[name] = _estimate(name, math.nan, math.nan, math.nan, silent=True)
            continue
        value, lo, hi = _interval(fit, j)
        ratio = ratios[name] = _estimate(name, value, lo, hi)
        if not ratio.identified or efficiency is None:
            out[name] = Estimate(name, math.nan, math.nan, math.nan, False,
                                 ratio.reason or "known only as Ω/η: supply the efficiency")
            continue
        eta = out[EFFICIENCY]
        ends = [b * e * k for b in (lo, hi) for e in (eta.low, eta.high) for k in (kb[1], kb[2])]
        out[name] = Estimate(name, value * eta.value * kb[0], min(ends), max(ends), True)
    return ratios


def identified_uncertainty(result: Identification, prior: ParameterUncertainty, *,
                           supplied: Mapping[str, tuple[float, float]] | None = None,
                           source: str = "logs") -> ParameterUncertainty:
    """The plant and box ``result`` identifies, on ``prior`` for what identification does not address.

    Every parameter of ``result.estimates`` that is identified gets its estimate as the nominal and its joint
    interval as the bound; the back-EMF constant follows the torque constant (one constant,
    :data:`~stablefuzzy.plant.uncertainty.TIED_PARAMETERS`: its nominal is the same estimate). A parameter the
    logs do not identify must have an interval in ``supplied`` (then its nominal is the estimate if that lies
    inside, else the interval's middle); a supplied interval also overrides an identified one. No bound is
    invented: :class:`~stablefuzzy.errors.UnidentifiedError` names every parameter left without one. The
    parameters identification does not address (the drive, the geometry, the structural constants) keep
    ``prior``'s values and bounds.

    Parameters
    ----------
    result : Identification
        What :func:`identify` returned.
    prior : ParameterUncertainty
        The plant file's plant and box the identification replaces parts of.
    supplied : mapping of str to (float, float), optional
        User intervals [SI units] by parameter name (``"steer_motor.efficiency"``: η, which no log identifies).
    source : str
        What the logs were, for the bounds' reasons.
    """
    given = dict(supplied or {})
    for name, (lo, hi) in given.items():
        if name not in PARAMETER_NAMES or name in TIED_PARAMETERS:
            raise ParameterError(f"supplied bound of {name!r}: not a parameter that can be bounded"
                                 + (f" (it follows {TIED_PARAMETERS[name]})" if name in TIED_PARAMETERS else ""))
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ParameterError(f"supplied bound of {name}: [{lo!r}, {hi!r}] is not a finite interval")
    values: dict[str, float] = {}
    bounds = dict(prior.bounds)
    missing = [(n, e.reason) for n, e in result.estimates.items()
               if n not in TIED_PARAMETERS and not e.identified and n not in given]
    if missing:
        raise UnidentifiedError(tuple(n for n, _ in missing), tuple(r for _, r in missing))
    why = f"identified from {source}: {result.level:.0%} joint interval (Bonferroni, HAC/block bootstrap)"
    for name, e in result.estimates.items():
        if name in TIED_PARAMETERS:
            continue
        if name in given:
            lo, hi = given[name]
            values[name] = e.value if e.identified and lo <= e.value <= hi else 0.5 * (lo + hi)
            bounds[name] = ParameterBound(lo, hi, "supplied by the user")
        else:
            values[name] = e.value
            bounds[name] = ParameterBound(e.low, e.high, "supplied by the user" if e.reason == "supplied" else why)
    base = dict(zip(PARAMETER_NAMES, prior.nominal.to_array(), strict=True))
    for follower, leader in TIED_PARAMETERS.items():  # identified as the follower (Kb); the prior's ratio kept
        ratio = float(base[leader] / base[follower])
        kb = result.estimates.get(follower)
        if kb is not None and kb.identified and leader not in given:
            values[leader] = kb.value * ratio
            bounds[leader] = ParameterBound(kb.low * ratio, kb.high * ratio,
                                            f"{why}, of {follower} (tied: the prior's ratio {ratio:.6g} kept)")
        if leader in values:
            values[follower] = values[leader] / ratio
    return ParameterUncertainty(prior.nominal.with_values(values), bounds)
