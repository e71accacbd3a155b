"""Switchable, parametrised non-ideal effects of the plant and its sensors.

Each effect is a frozen dataclass; an :class:`Effects` collects them, ``None`` (or ``delay=False``) switching
one off. ``Effects()`` is the default of the simulator: only the steer **rate limit** is on, because the notes
(``shared/notes/agv-model.md`` sec. 2) argue it must be enforced — the servo's free rate at 24 V is ≈ 4 rad/s
against ω_max = 1 rad/s. (The current limit is part of the actuator itself and always on.) ``Effects.none()``
switches everything off.

Plant-side effects act inside the continuous-time dynamics (compiled, :mod:`stablefuzzy.plant.agv`):

- :class:`Backlash` between steer motor and road wheels (dead zone with contact stiffness and damping),
- :class:`SteerStops` at ±γ_stop (stiff, damped one-sided contact),
- :class:`RateLimit`, a speed governor in the steer amplifier,
- :class:`Disturbance` torques d(t) of eq. (1) (constant, step, sinusoid) and a seeded random
  :class:`RoadGrade` on the drive channel (d = r m g sin α(x)).

Sensor-side effects act on what the controller sees (:class:`MeasurementModel`): seeded Gaussian
:class:`MeasurementNoise`, then encoder :class:`Quantisation`. ``delay=True`` is a one-sample computation
delay: the command computed at t_k is applied from t_{k+1}.

Randomness is reproducible and per member: member i of a batch draws from
``SeedSequence(seed, spawn_key=(stream, i))``, so its noise and road do not depend on the batch size.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.params import M_GEAR, M_JM, P_MV, P_MW, P_N, P_R, STEER_MOTOR, check_inertia

__all__ = [
    "DEFAULT_EFFECTS",
    "Backlash",
    "Disturbance",
    "Effects",
    "MeasurementModel",
    "MeasurementNoise",
    "Quantisation",
    "RateLimit",
    "RoadGrade",
    "SteerStops",
]

GRAVITY = 9.80665  # [m/s²]
_NOISE_STREAM, _GRADE_STREAM = 0, 1


def _check(obj: object, positive: tuple[str, ...] = (), nonnegative: tuple[str, ...] = (),
           flags: tuple[str, ...] = ()) -> None:
    name = type(obj).__name__
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if f.name in flags:
            if not isinstance(value, bool):
                raise ParameterError(f"{name}.{f.name} = {value!r}: must be a bool")
            continue
        values = value if isinstance(value, tuple) else (value,)
        for x in values:
            if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                raise ParameterError(f"{name}.{f.name} = {value!r}: must be finite numbers")
            if f.name in positive and not x > 0:
                raise ParameterError(f"{name}.{f.name} = {value!r}: must be > 0")
            if f.name in nonnegative and not x >= 0:
                raise ParameterError(f"{name}.{f.name} = {value!r}: must be >= 0")


@dataclass(frozen=True, slots=True)
class Backlash:
    """Gear backlash between the steer motor and the road wheels.

    The motor side (inertia n² Jm, states ``GAMMA_MOTOR``, ``OMEGA_MOTOR``) drives the road wheels (inertia
    Mω − n² Jm) through τ_c = k dz(γ_m − γ) + c (ω_m − ω) when in contact, 0 in the gap, never pulling.

    Attributes
    ----------
    width : float
        Total free play at the road wheels [rad] (default 0.01 rad ≈ 0.6°, est. for rack + gearhead).
    stiffness : float
        Contact stiffness k [N·m/rad] (default 2e4: a 160 rad/s contact mode, resolved by 1 ms RK4).
    damping : float
        Contact damping c [N·m·s/rad] (default 50: ζ ≈ 0.2).
    """

    width: float = 0.01
    stiffness: float = 2.0e4
    damping: float = 50.0

    def __post_init__(self) -> None:
        _check(self, positive=("width", "stiffness"), nonnegative=("damping",))


@dataclass(frozen=True, slots=True)
class SteerStops:
    """Mechanical steer-angle stops: τ = −k (|γ| − γ_stop) sgn γ − c ω beyond the stop, never pulling.

    Attributes
    ----------
    angle : float
        Stop angle γ_stop [rad] (default 0.5, golf-cart ``max_steering_angle``, notes sec. 1).
    stiffness : float
        Stop stiffness k [N·m/rad] (default 1e5: a 140 rad/s contact mode with Mω = 5 kg·m²).
    damping : float
        Stop damping c [N·m·s/rad] (default 700: ζ ≈ 0.5).
    """

    angle: float = 0.5
    stiffness: float = 1.0e5
    damping: float = 700.0

    def __post_init__(self) -> None:
        _check(self, positive=("angle", "stiffness"), nonnegative=("damping",))


@dataclass(frozen=True, slots=True)
class RateLimit:
    """Steer-rate governor in the servo amplifier: Vm −= gain · (|ω_m| − ω_max) sgn ω_m beyond ω_max.

    Attributes
    ----------
    max_rate : float
        ω_max [rad/s] (default 1.0, golf-cart ``steering_speed``, notes sec. 1).
    gain : float
        Governor gain [V·s/rad] (default 100: at full 24 V the rate settles ≈ 16 % above ω_max; the
        electro-mechanical mode stays at ≈ 210 rad/s with ζ ≈ 0.5, resolved by 1 ms RK4).
    """

    max_rate: float = 1.0
    gain: float = 100.0

    def __post_init__(self) -> None:
        _check(self, positive=("max_rate", "gain"))


@dataclass(frozen=True, slots=True)
class Quantisation:
    """Encoder quantisation of the measurement: y_q = round(y / q) q per channel, q = 0 for none.

    Attributes
    ----------
    position : tuple of float
        Resolutions of (x [m], γ [rad]) (default: 4000 counts per wheel turn → 3.6e-4 m; a 12-bit
        absolute encoder on the kingpin → 2π/4096 = 1.53e-3 rad).
    velocity : tuple of float
        Resolutions of (v [m/s], ω [rad/s]) (default none).
    """

    position: tuple[float, float] = (2.0 * math.pi * 0.23 / 4000.0, 2.0 * math.pi / 4096.0)
    velocity: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        _check(self, nonnegative=("position", "velocity"))


@dataclass(frozen=True, slots=True)
class MeasurementNoise:
    """Additive Gaussian measurement noise (seeded), standard deviation per channel.

    Attributes
    ----------
    position : tuple of float
        Std of (x [m], γ [rad]) (default 1 mm, 0.5 mrad).
    velocity : tuple of float
        Std of (v [m/s], ω [rad/s]) (default 0.01 m/s, 0.01 rad/s).
    """

    position: tuple[float, float] = (1.0e-3, 5.0e-4)
    velocity: tuple[float, float] = (1.0e-2, 1.0e-2)

    def __post_init__(self) -> None:
        _check(self, nonnegative=("position", "velocity"))


@dataclass(frozen=True, slots=True)
class Disturbance:
    """Disturbance torques d(t) of eq. (1), per channel (drive [N·m] at the axle, steer [N·m]).

    d(t) = constant + step · [t ≥ step_time] + amplitude · w(2π frequency t + phase), w = sin, or with
    ``square`` its sign (a bang-bang input of the same amplitude: the adversary of the sampled-data certificate).

    Attributes
    ----------
    constant : tuple of float
        Constant part (drive, steer) [N·m].
    step : tuple of float
        Step height (drive, steer) [N·m], applied from ``step_time``.
    step_time : float
        Step time [s].
    amplitude : tuple of float
        Sinusoid amplitude (drive, steer) [N·m].
    frequency : float
        Sinusoid frequency [Hz].
    phase : float
        Sinusoid phase [rad].
    square : bool
        The square wave sgn sin(·) instead of the sinusoid.
    """

    constant: tuple[float, float] = (0.0, 0.0)
    step: tuple[float, float] = (0.0, 0.0)
    step_time: float = 1.0
    amplitude: tuple[float, float] = (0.0, 0.0)
    frequency: float = 1.0
    phase: float = 0.0
    square: bool = False

    def __post_init__(self) -> None:
        _check(self, nonnegative=("step_time", "frequency"), flags=("square",))

    def bound(self) -> NDArray[np.float64]:
        """max_t |d(t)| per channel (drive, steer) [N·m]: max(|c|, |c + s|) + |A|."""
        c, s, a = (np.asarray(x, dtype=float) for x in (self.constant, self.step, self.amplitude))
        return np.maximum(np.abs(c), np.abs(c + s)) + np.abs(a)


@dataclass(frozen=True, slots=True)
class RoadGrade:
    """Seeded random road grade α(x) = Σ_k a sin(κ_k x + φ_k) along the distance x; d_drive = r m g sin α.

    Equal amplitudes a = rms · sqrt(2 / components); wavelengths 2π/κ_k log-uniform in
    [min_wavelength, max_wavelength]; phases uniform. Each member draws its own road from the run's seed.

    Attributes
    ----------
    rms : float
        RMS grade [rad] (default 0.02 ≈ 2 %).
    min_wavelength, max_wavelength : float
        Wavelength range [m] (default 5–50 m).
    components : int
        Number of sinusoids (default 8).
    """

    rms: float = 0.02
    min_wavelength: float = 5.0
    max_wavelength: float = 50.0
    components: int = 8

    def __post_init__(self) -> None:
        _check(self, positive=("min_wavelength", "max_wavelength", "components"), nonnegative=("rms",))
        if self.max_wavelength < self.min_wavelength:
            raise ParameterError(f"RoadGrade.max_wavelength = {self.max_wavelength!r} < min_wavelength")
        if int(self.components) != self.components:
            raise ParameterError(f"RoadGrade.components = {self.components!r}: must be an integer")

    @property
    def max_grade(self) -> float:
        """Upper bound of |α(x)|, components · a [rad]."""
        return self.rms * math.sqrt(2.0 * self.components)


@dataclass(frozen=True, slots=True)
class Effects:
    """The set of effects of a simulation; ``None`` switches one off.

    Attributes
    ----------
    backlash : Backlash or None
    stops : SteerStops or None
    rate_limit : RateLimit or None
        On by default (notes sec. 2).
    quantisation : Quantisation or None
    noise : MeasurementNoise or None
    delay : bool
        One-sample computation delay.
    disturbance : Disturbance or None
    road_grade : RoadGrade or None
    """

    backlash: Backlash | None = None
    stops: SteerStops | None = None
    rate_limit: RateLimit | None = RateLimit()
    quantisation: Quantisation | None = None
    noise: MeasurementNoise | None = None
    delay: bool = False
    disturbance: Disturbance | None = None
    road_grade: RoadGrade | None = None

    def __post_init__(self) -> None:
        kinds = {
            "backlash": Backlash, "stops": SteerStops, "rate_limit": RateLimit, "quantisation": Quantisation,
            "noise": MeasurementNoise, "disturbance": Disturbance, "road_grade": RoadGrade,
        }
        for name, cls in kinds.items():
            value = getattr(self, name)
            if value is not None and not isinstance(value, cls):
                raise ParameterError(f"Effects.{name} must be a {cls.__name__} or None, got {value!r}")
        if not isinstance(self.delay, bool):
            raise ParameterError(f"Effects.delay must be a bool, got {self.delay!r}")

    @classmethod
    def none(cls) -> Effects:
        """Every effect off (the ideal plant of eq. (1) with its actuators)."""
        return cls(rate_limit=None)

    @property
    def random(self) -> bool:
        """True if some effect draws random numbers (then the simulation needs a seed)."""
        return self.noise is not None or (self.road_grade is not None and self.road_grade.rms > 0)


#: The simulator's default: only the steer rate limit (notes sec. 2).
DEFAULT_EFFECTS = Effects()

# ---- array form for the compiled dynamics --------------------------------------------------------------
FX_BACKLASH = 0  # 1.0 = on
FX_BACKLASH_HALF = 1  # half width [rad]
FX_BACKLASH_K = 2
FX_BACKLASH_C = 3
FX_STOPS = 4
FX_STOP_ANGLE = 5
FX_STOP_K = 6
FX_STOP_C = 7
FX_RATE_MAX = 8
FX_RATE_GAIN = 9  # 0 = governor off
N_FX = 10

D_CONST_D, D_CONST_S, D_STEP_T, D_STEP_D, D_STEP_S = 0, 1, 2, 3, 4
D_SINE_D, D_SINE_S, D_SINE_W, D_SINE_PHASE, D_GRADE_GAIN, D_SQUARE = 5, 6, 7, 8, 9, 10
N_DIST = 11
G_AMP, G_WAVENUMBER, G_PHASE = 0, 1, 2


def _member_rng(seed: int, stream: int, member: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(stream, member))))


def _number(member_offset: int | NDArray[np.int64], i: int) -> int:
    """The number of member i (its random streams): ``member_offset + i``, or entry i of an array of numbers."""
    return member_offset + i if isinstance(member_offset, int | np.integer) else int(member_offset[i])


def plant_arrays(
    effects: Effects, mass: NDArray, radius: NDArray, seed: int | None, member_offset: int | NDArray[np.int64] = 0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Array form of the plant-side effects: ``fx`` (N_FX,), ``dist`` (batch, N_DIST), ``grade`` (batch, K, 3).

    ``mass`` [kg] and ``radius`` [m] are per member (batch,); members are numbered from ``member_offset`` (or
    by its entries: an array of each member's number).
    """
    batch = mass.shape[0]
    fx = np.zeros(N_FX)
    if effects.backlash is not None:
        fx[[FX_BACKLASH, FX_BACKLASH_HALF, FX_BACKLASH_K, FX_BACKLASH_C]] = (
            1.0, 0.5 * effects.backlash.width, effects.backlash.stiffness, effects.backlash.damping)
    if effects.stops is not None:
        fx[[FX_STOPS, FX_STOP_ANGLE, FX_STOP_K, FX_STOP_C]] = (
            1.0, effects.stops.angle, effects.stops.stiffness, effects.stops.damping)
    if effects.rate_limit is not None:
        fx[[FX_RATE_MAX, FX_RATE_GAIN]] = (effects.rate_limit.max_rate, effects.rate_limit.gain)
    dist = np.zeros((batch, N_DIST))
    d = effects.disturbance
    if d is not None:
        dist[:, [D_CONST_D, D_CONST_S]] = d.constant
        dist[:, D_STEP_T] = d.step_time
        dist[:, [D_STEP_D, D_STEP_S]] = d.step
        dist[:, [D_SINE_D, D_SINE_S]] = d.amplitude
        dist[:, D_SINE_W] = 2.0 * math.pi * d.frequency
        dist[:, D_SINE_PHASE] = d.phase
        dist[:, D_SQUARE] = float(d.square)
    g = effects.road_grade
    if g is None or g.rms == 0.0:
        grade = np.zeros((batch, 1, 3))
    else:
        if seed is None:
            raise ParameterError("RoadGrade needs an explicit seed")
        k = int(g.components)
        grade = np.empty((batch, k, 3))
        grade[:, :, G_AMP] = g.rms * math.sqrt(2.0 / k)
        lo, hi = math.log(g.min_wavelength), math.log(g.max_wavelength)
        for i in range(batch):
            rng = _member_rng(seed, _GRADE_STREAM, _number(member_offset, i))
            grade[i, :, G_WAVENUMBER] = 2.0 * math.pi / np.exp(rng.uniform(lo, hi, k))
            grade[i, :, G_PHASE] = rng.uniform(0.0, 2.0 * math.pi, k)
        dist[:, D_GRADE_GAIN] = radius * mass * GRAVITY
    return fx, dist, grade


def check_plant(effects: Effects, values: NDArray) -> None:
    """Raise ParameterError if a plant batch (batch, N_PARAMS) cannot carry these effects.

    With backlash the road wheels keep Mω − n² Jm of the steer inertia; it must be positive and the
    symmetric part of the load-side M still positive definite.
    """
    if effects.backlash is None:
        return
    mw = values[:, P_MW]
    rotor = values[:, STEER_MOTOR + M_JM] * values[:, STEER_MOTOR + M_GEAR] ** 2
    load = mw - rotor
    bad = ~(load > 0.0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ParameterError(
            f"vehicle.steer_inertia = {float(mw[i])!r} (batch member {i}) must exceed the reflected steer-motor "
            f"rotor n² Jm = {float(rotor[i])!r} kg·m² when Backlash is on"
        )
    check_inertia("backlash load side: vehicle.", values[:, P_MV], values[:, P_N], load, values[:, P_R])


class MeasurementModel:
    """What the controller sees: true (x, γ) and (v, ω) plus seeded noise, then quantised.

    Parameters
    ----------
    effects : Effects
        Uses ``noise`` and ``quantisation``.
    batch : int
        Number of members.
    seed : int or None
        Required when noise is on.
    member_offset : int or array of int
        Global index of member 0 (for chunked runs), or each member's (batch,).
    """

    def __init__(self, effects: Effects, batch: int, seed: int | None,
                 member_offset: int | NDArray[np.int64] = 0) -> None:
        self._noise = effects.noise
        self._quant = effects.quantisation
        self._batch = batch
        if self._noise is not None:
            if seed is None:
                raise ParameterError("MeasurementNoise needs an explicit seed")
            self._std = np.array([*self._noise.position, *self._noise.velocity])
            self._rngs = [_member_rng(seed, _NOISE_STREAM, _number(member_offset, i)) for i in range(batch)]
            self._block = int(np.clip(2**18 // max(batch, 1), 8, 512))
            self._buffer = np.empty((batch, self._block, 4))
            self._next = self._block
        if self._quant is not None:
            self._res_p = np.array(self._quant.position)
            self._res_v = np.array(self._quant.velocity)

    def __call__(self, position: NDArray, velocity: NDArray) -> tuple[NDArray, NDArray]:
        """One sample: ``position`` and ``velocity`` are (batch, 2); returns new arrays."""
        if self._noise is not None:
            if self._next == self._block:
                for i, rng in enumerate(self._rngs):
                    self._buffer[i] = rng.standard_normal((self._block, 4))
                self._buffer *= self._std
                self._next = 0
            e = self._buffer[:, self._next]
            self._next += 1
            position = position + e[:, :2]
            velocity = velocity + e[:, 2:]
        if self._quant is not None:
            position = _quantise(position, self._res_p)
            velocity = _quantise(velocity, self._res_v)
        return position, velocity


def _quantise(y: NDArray, res: NDArray) -> NDArray:
    safe = np.where(res > 0, res, 1.0)
    return np.where(res > 0, np.round(y / safe) * safe, y)
