"""Exciting references for identification (issue 25): a steer multisine within the actuator's limits and a drive
speed that sweeps through standstill friction and changes often enough to show the coupling N.

To identify Ω of eq. (2) from a log, every column of the regressor W must move on its own:

- the steer angle a **multisine** on a slow carrier, γ_d(t) = w(t) (c sin(2π f_c t) + A Σⱼ aⱼ sin(2π fⱼ t + φⱼ))
  (:class:`Multisine`): the carrier's rate amplitude ``carrier_rate`` keeps the steer slipping one way for most
  of each half-period; tones log-spaced in [f_lo, f_hi], aⱼ ∝ fⱼ^(−½), random phases from ``seed``, A the
  largest scale for which the limits on |γ_d|, |ω_d| and |ω̇_d| hold (checked on a 1-ms grid: a reference, not
  a proof) with the tones' rate at most half the carrier's; w(t) a C² fade in and out (a quintic smoothstep);
- the drive speed a **cosine sweep** v_d(t) = v̄ − Δ cos(2π t/P) (:class:`CosineSpeed`) between v_lo and v_hi:
  v̇_d ≠ 0 for N, v_d below the friction blend speed for τsf at standstill, and v ω varied for Cs2.

:func:`excitation_reference` combines them; ``stablefuzzy excite`` writes it as a CSV for a real vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._checks import check_positive
from stablefuzzy.errors import ParameterError
from stablefuzzy.references import ProfileSample, ReferenceTrajectory

__all__ = ["CosineSpeed", "Multisine", "excitation_reference"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Multisine:
    """A faded multisine steer angle within limits (module docstring).

    Attributes
    ----------
    duration : float
        Length [s]; the fade takes ``fade`` [s] at each end.
    f_lo, f_hi : float
        Frequency band [Hz].
    n_tones : int
        Number of sines.
    angle_max, rate_max, acceleration_max : float
        Limits of |γ_d| [rad], |ω_d| [rad/s], |ω̇_d| [rad/s²].
    seed : int
        Seed of the phases.
    carrier_rate : float
        Rate amplitude of a slow carrier sine [rad/s] (0: none) on which the tones ride with at most half its rate,
        so that the steer slips one way for most of each half-period (the friction's sign known, the stick band
        crossed only at the carrier's reversals).
    """

    duration: float = 60.0
    fade: float = 2.0
    f_lo: float = 0.05
    f_hi: float = 1.5
    n_tones: int = 12
    angle_max: float = 0.35
    rate_max: float = 0.5
    acceleration_max: float = 3.0
    seed: int = 0
    carrier_rate: float = 0.3
    _tones: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] = field(init=False, repr=False,
                                                                                          compare=False)

    def __post_init__(self) -> None:
        check_positive("Multisine", duration=self.duration, fade=self.fade, f_lo=self.f_lo, f_hi=self.f_hi,
                       angle_max=self.angle_max, rate_max=self.rate_max, acceleration_max=self.acceleration_max)
        if self.f_hi <= self.f_lo or self.n_tones < 1 or 2 * self.fade >= self.duration:
            raise ParameterError(f"Multisine: need f_lo < f_hi, n_tones ≥ 1 and 2·fade < duration, got "
                                 f"{self.f_lo}, {self.f_hi}, {self.n_tones}, {self.fade}, {self.duration}")
        if not 0.0 <= self.carrier_rate < self.rate_max:
            raise ParameterError(f"Multisine: carrier_rate = {self.carrier_rate!r}; need 0 ≤ it < rate_max")
        f = np.geomspace(self.f_lo, self.f_hi, self.n_tones)
        phase = np.random.default_rng(self.seed).uniform(0.0, 2.0 * math.pi, self.n_tones)
        t = np.arange(0.0, self.duration + 1e-3, 1e-3)
        # the carrier: the slowest sine that reaches carrier_rate within 90 % of the angle limit
        if self.carrier_rate > 0:
            fc = self.carrier_rate / (2.0 * math.pi * 0.9 * self.angle_max)
            carrier = (np.array([fc]), np.array([0.0]), np.array([self.carrier_rate / (2.0 * math.pi * fc)]))
        else:
            carrier = (np.zeros(0), np.zeros(0), np.zeros(0))
        object.__setattr__(self, "_tones", carrier)
        pc, vc, ac = self._unit(t)
        if self.carrier_rate > 0:  # the fade adds rate and acceleration: the carrier itself within 90 % of each
            k = min(1.0, 0.9 * self.angle_max / np.abs(pc).max(), 0.9 * self.rate_max / np.abs(vc).max(),
                    0.9 * self.acceleration_max / np.abs(ac).max())
            carrier = (carrier[0], carrier[1], carrier[2] * k)
            pc, vc, ac = pc * k, vc * k, ac * k
        # the tones in what is left, their rate at most half the carrier's (it keeps one sign on each half-period)
        room = (self.angle_max - np.abs(pc).max(), min(self.rate_max - np.abs(vc).max(), 0.5 * self.carrier_rate)
                if self.carrier_rate > 0 else self.rate_max, self.acceleration_max - np.abs(ac).max())
        if min(room) <= 0:
            raise ParameterError(f"Multisine: the carrier (rate {self.carrier_rate:g} rad/s within angle "
                                 f"{self.angle_max:g} rad) leaves no room for the tones under acceleration_max = "
                                 f"{self.acceleration_max:g} rad/s²; lower carrier_rate or raise the limits")
        object.__setattr__(self, "_tones", (f, phase, f ** -0.5))
        p, v, a = self._unit(t)
        scale = min(room[0] / np.abs(p).max(), room[1] / np.abs(v).max(), room[2] / np.abs(a).max())
        object.__setattr__(self, "_tones", (np.append(f, carrier[0]), np.append(phase, carrier[1]),
                                            np.append(f ** -0.5 * scale, carrier[2])))

    def _unit(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        f, phase, amp = self._tones
        w = 2.0 * math.pi * f
        arg = np.outer(t, w) + phase
        s, c = (np.sin(arg) * amp).sum(axis=1), (np.cos(arg) * amp * w).sum(axis=1)
        s2 = -(np.sin(arg) * amp * w * w).sum(axis=1)
        g, g1, g2 = _fade(t, self.fade, self.duration)
        return g * s, g1 * s + g * c, g2 * s + 2.0 * g1 * c + g * s2

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        """γ_d, ω_d, ω̇_d at times ``t`` [s] (zero outside [0, duration])."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        inside = (tt >= 0.0) & (tt <= self.duration)
        p, v, a = self._unit(np.clip(tt, 0.0, self.duration))
        return ProfileSample(np.where(inside, p, 0.0), np.where(inside, v, 0.0), np.where(inside, a, 0.0))


def _fade(t: NDArray[np.float64], fade: float, duration: float) -> tuple[NDArray[np.float64], ...]:
    """w(t) = 10x³ − 15x⁴ + 6x⁵, x = t/fade, rising (w, w', w'' vanish at both ends of the fade: the reference's
    acceleration is continuous), 1 in between, mirrored falling; with w' and w''."""
    rise, fall = t < fade, t > duration - fade
    x = np.clip(np.where(fall, duration - t, t) / fade, 0.0, 1.0)
    sign = np.where(fall, -1.0, 1.0)
    edge = rise | fall
    g = np.where(edge, x**3 * (10.0 - 15.0 * x + 6.0 * x * x), 1.0)
    g1 = np.where(edge, 30.0 * x * x * (1.0 - x) ** 2 / fade * sign, 0.0)
    g2 = np.where(edge, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / fade**2, 0.0)
    return g, g1, g2


@dataclass(frozen=True, slots=True, kw_only=True)
class CosineSpeed:
    """Drive distance x_d with v_d(t) = v̄ − Δ cos(2π t/P), v̄ = (v_lo + v_hi)/2, Δ = (v_hi − v_lo)/2 [m/s]."""

    v_lo: float = 0.2
    v_hi: float = 1.5
    period: float = 20.0

    def __post_init__(self) -> None:
        check_positive("CosineSpeed", v_lo=self.v_lo, period=self.period)
        if self.v_hi < self.v_lo:
            raise ParameterError(f"CosineSpeed: v_hi = {self.v_hi} < v_lo = {self.v_lo}")

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        mean, half, w = 0.5 * (self.v_lo + self.v_hi), 0.5 * (self.v_hi - self.v_lo), 2.0 * math.pi / self.period
        return ProfileSample(mean * tt - half / w * np.sin(w * tt), mean - half * np.cos(w * tt),
                             half * w * np.sin(w * tt))


def excitation_reference(*, duration: float = 60.0, seed: int = 0, angle_max: float = 0.35,
                         rate_max: float = 0.5, acceleration_max: float = 3.0, v_lo: float = 0.2,
                         v_hi: float = 1.5, speed_period: float = 20.0) -> ReferenceTrajectory:
    """The exciting reference of the module docstring: a :class:`CosineSpeed` drive and a :class:`Multisine`
    steer (limits in rad, rad/s, rad/s²; speeds in m/s)."""
    steer = Multisine(duration=duration, angle_max=angle_max, rate_max=rate_max,
                      acceleration_max=acceleration_max, seed=seed)
    return ReferenceTrajectory(drive=CosineSpeed(v_lo=v_lo, v_hi=v_hi, period=speed_period), steer=steer)
