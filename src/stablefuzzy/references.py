"""Reference profiles θ_d(t) with consistent first and second derivatives.

A *profile* is one channel: ``evaluate(t) -> ProfileSample(position, velocity, acceleration)`` with the shape
of ``t``. A :class:`ReferenceTrajectory` pairs a drive profile (distance x_d [m]) with a steer profile (angle
γ_d [rad]); its ``evaluate(t)`` gives a :class:`Reference` — the desired θ_d, θ̇_d, θ̈_d with a last axis
(drive, steer) — which is what a controller receives each control period.

Derivatives at kinks. A profile with corners (:class:`Trapezoid`, :class:`Table` with ``kind="linear"``) has a
piecewise-constant velocity, right-continuous at the corners, and an acceleration that is zero almost
everywhere: the true second derivative carries Dirac impulses (Δvelocity) at the corners, which are not
represented. :class:`Step` has impulses in both derivatives (reported as zero). For finite acceleration use
``Trapezoid(blend_time=τ)`` — the moving average of the sharp profile over a window τ, whose velocity is
piecewise linear and acceleration piecewise constant, exactly — or ``Table(kind="cubic")``.

Every profile holds its final value after its last breakpoint, so ``t_final`` may exceed its duration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._checks import check_finite, check_nonnegative
from stablefuzzy.errors import ParameterError

__all__ = [
    "ConstantVelocity",
    "Profile",
    "ProfileSample",
    "Reference",
    "ReferenceTrajectory",
    "Sine",
    "Step",
    "Table",
    "Trapezoid",
    "default_reference",
]


class ProfileSample(NamedTuple):
    """One channel's desired position, velocity and acceleration, each with the shape of ``t``."""

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]


class Reference(NamedTuple):
    """Desired θ_d [m, rad], θ̇_d [m/s, rad/s], θ̈_d [m/s², rad/s²]; last axis (drive, steer), batch-broadcastable.

    In a control step each array is (1, 2) (or (batch, 2)); in a :class:`SimulationResult` it is (1, n_time, 2).
    """

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]


@runtime_checkable
class Profile(Protocol):
    """One reference channel."""

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        """Position, velocity and acceleration at times ``t`` [s]."""
        ...


class _PiecewiseLinear:
    """Piecewise-linear interpolation through knots, held constant outside, with its exact antiderivative."""

    def __init__(self, times: NDArray, values: NDArray) -> None:
        self.t = times
        self.y = values
        self.slope = np.diff(values) / np.diff(times)
        seg = np.diff(times) * 0.5 * (values[:-1] + values[1:])
        self.area = np.concatenate([[0.0], np.cumsum(seg)])  # ∫ from t_0 to t_i

    def position(self, t: NDArray) -> NDArray:
        return np.interp(t, self.t, self.y)

    def velocity(self, t: NDArray) -> NDArray:
        """Slope of the segment containing t, right-continuous; 0 outside."""
        i = np.searchsorted(self.t, t, side="right") - 1
        inside = (i >= 0) & (i < self.slope.size)
        return np.where(inside, self.slope[np.clip(i, 0, self.slope.size - 1)], 0.0)

    def antiderivative(self, t: NDArray) -> NDArray:
        i = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.slope.size - 1)
        dt = np.clip(t, self.t[0], self.t[-1]) - self.t[i]
        inner = self.area[i] + self.y[i] * dt + 0.5 * self.slope[i] * dt * dt
        before = np.minimum(t - self.t[0], 0.0) * self.y[0]
        after = np.maximum(t - self.t[-1], 0.0) * self.y[-1]
        return inner + before + after

    def evaluate(self, t: NDArray, blend: float) -> ProfileSample:
        if blend == 0.0:
            return ProfileSample(self.position(t), self.velocity(t), np.zeros_like(t))
        lo, hi = t - 0.5 * blend, t + 0.5 * blend
        return ProfileSample(
            (self.antiderivative(hi) - self.antiderivative(lo)) / blend,
            (self.position(hi) - self.position(lo)) / blend,
            (self.velocity(hi) - self.velocity(lo)) / blend,
        )


@dataclass(frozen=True, slots=True)
class Trapezoid:
    """Trapezoidal profile: hold ``initial`` for ``start``, ramp by ``amplitude`` over ``ramp_time``, hold,
    ramp back over ``return_time``, hold ``final_hold`` (and beyond).

    Defaults: the notes' protocol (sec. 3) for the steer angle — 0 for 1 s, ramp to 0.35 rad (20°) in 2 s
    (0.175 rad/s), hold 4 s, back in 2 s, hold 3 s: 12 s.

    Attributes
    ----------
    start, ramp_time, hold, return_time, final_hold : float
        Durations [s] (ramps > 0).
    amplitude : float
        Height of the plateau above ``initial`` [rad or m].
    initial : float
        Start and end value [rad or m].
    blend_time : float
        Width τ of the moving average that rounds the corners [s]; 0 (default) keeps them sharp.
    """

    start: float = 1.0
    ramp_time: float = 2.0
    amplitude: float = 0.35
    hold: float = 4.0
    return_time: float = 2.0
    final_hold: float = 3.0
    initial: float = 0.0
    blend_time: float = 0.0

    def __post_init__(self) -> None:
        check_nonnegative("Trapezoid", start=self.start, hold=self.hold, final_hold=self.final_hold,
                     blend_time=self.blend_time)
        check_finite("Trapezoid", amplitude=self.amplitude, initial=self.initial)
        for name in ("ramp_time", "return_time"):
            x = getattr(self, name)
            check_finite("Trapezoid", **{name: x})
            if not x > 0:
                raise ParameterError(f"Trapezoid.{name} = {x!r}: must be > 0 (use Step for a jump)")

    @property
    def duration(self) -> float:
        """start + ramp + hold + return + final hold [s]."""
        return self.start + self.ramp_time + self.hold + self.return_time + self.final_hold

    def _knots(self) -> _PiecewiseLinear:
        t1 = self.start
        t2 = t1 + self.ramp_time
        t3 = t2 + self.hold
        t4 = t3 + self.return_time
        y0, y1 = self.initial, self.initial + self.amplitude
        if self.hold == 0.0:
            return _PiecewiseLinear(np.array([t1, t2, t4]), np.array([y0, y1, y0]))
        return _PiecewiseLinear(np.array([t1, t2, t3, t4]), np.array([y0, y1, y1, y0]))

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        """Position [rad or m], velocity, acceleration at ``t`` [s] (see the module notes on corners)."""
        return self._knots().evaluate(np.asarray(t, dtype=float), self.blend_time)


@dataclass(frozen=True, slots=True)
class Step:
    """``initial`` before ``time``, ``initial + amplitude`` from ``time`` on; derivatives 0 (impulses dropped)."""

    time: float = 1.0
    amplitude: float = 0.1
    initial: float = 0.0

    def __post_init__(self) -> None:
        check_finite("Step", time=self.time, amplitude=self.amplitude, initial=self.initial)

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        t = np.asarray(t, dtype=float)
        return ProfileSample(np.where(t >= self.time, self.initial + self.amplitude, self.initial),
                             np.zeros_like(t), np.zeros_like(t))


@dataclass(frozen=True, slots=True)
class Sine:
    """offset + amplitude · sin(2π frequency t + phase), with exact derivatives.

    Attributes
    ----------
    amplitude : float
        [rad or m].
    frequency : float
        [Hz].
    phase : float
        [rad].
    offset : float
        [rad or m].
    """

    amplitude: float = 0.1
    frequency: float = 0.2
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        check_finite("Sine", amplitude=self.amplitude, phase=self.phase, offset=self.offset)
        check_nonnegative("Sine", frequency=self.frequency)

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        t = np.asarray(t, dtype=float)
        w = 2.0 * math.pi * self.frequency
        arg = w * t + self.phase
        return ProfileSample(self.offset + self.amplitude * np.sin(arg), self.amplitude * w * np.cos(arg),
                             -self.amplitude * w * w * np.sin(arg))


@dataclass(frozen=True, slots=True)
class ConstantVelocity:
    """initial + velocity · t (a ramp): the drive reference at constant speed [m/s]."""

    velocity: float = 1.0
    initial: float = 0.0

    def __post_init__(self) -> None:
        check_finite("ConstantVelocity", velocity=self.velocity, initial=self.initial)

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        t = np.asarray(t, dtype=float)
        return ProfileSample(self.initial + self.velocity * t, np.full_like(t, self.velocity), np.zeros_like(t))


@dataclass(frozen=True, slots=True, eq=False)
class Table:
    """Tabulated samples (times [s] strictly increasing, values), held constant outside their range.

    ``kind="linear"``: piecewise-linear (velocity piecewise constant, acceleration 0 a.e.);
    ``kind="cubic"``: C² cubic spline with zero end slopes (scipy ``CubicSpline(bc_type="clamped")``).
    """

    times: tuple[float, ...]
    values: tuple[float, ...]
    kind: str = "linear"

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        y = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.shape != y.shape or t.size < 2:
            raise ParameterError(f"Table: times and values must be 1-D of equal length >= 2, got {t.shape}, {y.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
            raise ParameterError("Table: times and values must be finite")
        if not np.all(np.diff(t) > 0):
            raise ParameterError("Table.times must be strictly increasing")
        if self.kind not in ("linear", "cubic"):
            raise ParameterError(f"Table.kind = {self.kind!r}; allowed: linear, cubic")
        object.__setattr__(self, "times", tuple(float(x) for x in t))
        object.__setattr__(self, "values", tuple(float(x) for x in y))

    def evaluate(self, t: ArrayLike) -> ProfileSample:
        t = np.asarray(t, dtype=float)
        times, values = np.asarray(self.times), np.asarray(self.values)
        if self.kind == "linear":
            return _PiecewiseLinear(times, values).evaluate(t, 0.0)
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(times, values, bc_type="clamped")
        tc = np.clip(t, times[0], times[-1])
        inside = (t >= times[0]) & (t <= times[-1])
        return ProfileSample(spline(tc), np.where(inside, spline(tc, 1), 0.0), np.where(inside, spline(tc, 2), 0.0))


@dataclass(frozen=True, slots=True, eq=False)
class ReferenceTrajectory:
    """The two reference channels of the AGV: drive distance x_d(t) [m] and steer angle γ_d(t) [rad]."""

    drive: Profile
    steer: Profile

    def __post_init__(self) -> None:
        for name in ("drive", "steer"):
            if not isinstance(getattr(self, name), Profile):
                raise ParameterError(f"ReferenceTrajectory.{name} must have evaluate(t), got {getattr(self, name)!r}")

    def evaluate(self, t: ArrayLike) -> Reference:
        """θ_d, θ̇_d, θ̈_d at times ``t`` (n,) → arrays (n, 2), last axis (drive, steer)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d, s = self.drive.evaluate(t), self.steer.evaluate(t)
        return Reference(*(np.stack([np.broadcast_to(a, t.shape), np.broadcast_to(b, t.shape)], axis=-1)
                           for a, b in zip(d, s, strict=True)))


def default_reference(speed: float = 1.0) -> ReferenceTrajectory:
    """Notes sec. 3: constant speed ``speed`` [m/s] (1.0) and the default steer :class:`Trapezoid`."""
    return ReferenceTrajectory(drive=ConstantVelocity(speed), steer=Trapezoid())
