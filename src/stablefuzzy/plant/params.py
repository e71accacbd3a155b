"""Physical parameters of the AGV model (eq. (1)) and of its two DC motors.

The values live in one place, the packaged TOML file ``stablefuzzy/data/agv_default.toml``, where every value
carries its unit, source or reasoning and a confidence; they are **estimates**, not an identification of the
Carryall golf car of the paper (see ``docs/plant.md``). This module holds the frozen, validated dataclasses,
the loader and the flat array layout used by the compiled dynamics.

A batch of plants (:class:`PlantBatch`) is a ``(batch, N_PARAMS)`` array whose columns follow
:data:`PARAMETER_NAMES` (``"vehicle.drive_mass"``, ``"steer_motor.resistance"``, …); the integer constants
``P_*`` (vehicle) and ``STEER_MOTOR + M_*`` / ``DRIVE_MOTOR + M_*`` (motors) index its columns.
"""

from __future__ import annotations

import dataclasses
import functools
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.linkage import SteerLinkage

__all__ = [
    "CONFIDENCE_LEVELS",
    "N_PARAMS",
    "PARAMETER_NAMES",
    "UNITS",
    "DcMotorParams",
    "ParameterRecord",
    "PlantBatch",
    "PlantParams",
    "VehicleParams",
    "as_batch",
    "load_params",
    "load_provenance",
    "plant_of",
    "provenance_of",
    "read_parameter_file",
]

_FINITE, _NONNEGATIVE, _POSITIVE, _FRACTION, _SHARE = "finite", "nonnegative", "positive", "fraction", "share"
_REQUIREMENT = {
    _FINITE: "finite",
    _NONNEGATIVE: "finite and >= 0",
    _POSITIVE: "finite and > 0",
    _FRACTION: "in (0, 1]",
    _SHARE: "in [0, 1)",
}
#: Confidence labels allowed in the parameter file (``derived`` = computed from other entries).
CONFIDENCE_LEVELS = ("low", "low-med", "med", "med-high", "high", "derived")


def _p(unit: str, kind: str) -> Any:
    return field(metadata={"unit": unit, "kind": kind})


def _check_columns(owner: str, names: Sequence[str], kinds: Sequence[str], values: NDArray) -> None:
    """Validate the columns of ``values`` (batch, k); raise ParameterError naming field, value and member."""
    for j, (name, kind) in enumerate(zip(names, kinds, strict=True)):
        col = values[:, j]
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(col)
            if kind == _NONNEGATIVE:
                bad |= ~(col >= 0.0)
            elif kind == _POSITIVE:
                bad |= ~(col > 0.0)
            elif kind == _FRACTION:
                bad |= ~((col > 0.0) & (col <= 1.0))
            elif kind == _SHARE:
                bad |= ~((col >= 0.0) & (col < 1.0))
        if bad.any():
            i = int(np.argmax(bad))
            where = f" (batch member {i})" if values.shape[0] > 1 else ""
            raise ParameterError(f"{owner}{name} = {float(col[i])!r}{where}: must be {_REQUIREMENT[kind]}")


def check_inertia(owner: str, mv: NDArray, n: NDArray, mw: NDArray, r: NDArray) -> None:
    """Symmetric part of M = [[Mv r, N r], [N, Mω]] (eq. (1)) positive definite, vectorised over a batch."""
    m11 = mv * r
    det = m11 * mw - (0.5 * (1.0 + r) * n) ** 2
    bad = ~((m11 > 0.0) & (det > 0.0))
    if bad.any():
        i = int(np.argmax(bad))
        where = f" (batch member {i})" if mv.shape[0] > 1 else ""
        raise ParameterError(
            f"{owner}drive_mass = {float(mv[i])!r}, {owner}coupling_inertia = {float(n[i])!r}, {owner}steer_inertia"
            f" = {float(mw[i])!r}, {owner}wheel_radius = {float(r[i])!r}{where}: the symmetric part of "
            f"M = [[Mv r, N r], [N, Mω]] is not positive definite (needs Mv·r·Mω > ((1 + r)·N/2)², eq. (1))"
        )


def _validate(obj: Any, owner: str) -> None:
    fields = dataclasses.fields(obj)
    values = np.array([[float(getattr(obj, f.name)) for f in fields]], dtype=float)
    _check_columns(owner, [f.name for f in fields], [f.metadata["kind"] for f in fields], values)


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """Vehicle coefficients of the AGV dynamics eq. (1): τ = M θ̈ + Q + d, θ = (x, γ), θ̇ = (v, ω).

    M = [[Mv r, N r], [N, Mω]];
    Q = [(Cd1 ω² + Cd2 v ω + kv v + Fdf fric(v)) r, Cs1 ω² + Cs2 v ω + τsf(v) fric(ω)].
    τd is the drive torque at the wheel axle, τs the steer torque about the road-wheel steer axis.

    Attributes
    ----------
    mass : float
        Physical vehicle mass m [kg]; only the road-grade disturbance uses it (m g sin α).
    drive_mass : float
        Equivalent drive mass Mv [kg] (mass plus reflected wheel and drive-motor inertia).
    coupling_inertia : float
        Drive–steer inertial coupling N [kg·m] (any sign; 0 decouples the channels).
    steer_inertia : float
        Steer inertia Mω at the road wheels [kg·m²], including the reflected steer-motor rotor n² Jm.
    wheel_radius : float
        Loaded wheel radius r [m].
    wheelbase : float
        Wheelbase [m]; kinematics only, not used by eq. (1).
    cd1 : float
        Steer-rate² drive coefficient Cd1 [kg·m/rad²].
    cd2 : float
        Speed × steer-rate drive coefficient Cd2 [kg/rad].
    drive_viscous : float
        Drive viscous friction kv [N·s/m].
    drive_friction : float
        Drive dry friction / rolling resistance Fdf [N].
    cs1 : float
        Steer-rate² steer coefficient Cs1 [kg·m²/rad²].
    cs2 : float
        Speed × steer-rate steer coefficient Cs2 [kg·m/rad].
    steer_friction_rolling : float
        Steer dry friction τsf while rolling [N·m].
    steer_friction_standstill : float
        Steer dry friction τsf at vehicle standstill [N·m]; τsf(v) blends the two values (see below).
    friction_blend_speed : float
        Speed v_b of the blend τsf(v) = τsf_roll + (τsf_stand − τsf_roll) (1 − (v/v_b)²)² for |v| < v_b,
        τsf_roll beyond [m/s].
    steer_stick_rate : float
        Half-width of the steer stick band |ω| < ω_w of the stick/slip friction [rad/s].
    drive_stick_speed : float
        Half-width of the drive stick band |v| < v_w [m/s].
    stick_time_constant : float
        Time constant T_c with which a sticking coordinate is brought to rest inside its band [s].
    kingpin_track : float
        Distance T between the two kingpin axes of the Ackermann steering linkage [m].
    steer_arm_length : float
        Steering arm length a, kingpin to tie-rod joint [m].
    steer_arm_angle : float
        Base angle β of the steering trapezoid at straight ahead, in (0, π/2) [rad].
    steer_wheel_share : float
        Share of Mω(0) that is the two road wheels turning about their kingpins, 2 J_w / Mω(0), in [0, 1) [1]:
        Mω(γ) = Mω (1 + share (g(γ) − 2)/2) with g the linkage's δ_L'² + δ_R'² (g(0) = 2;
        :mod:`stablefuzzy.plant.steer_shape`). 0 makes Mω constant.
    steer_angle_limit : float
        Steer envelope |γ| ≤ γ_lim of the linkage [rad], in (0, π/2): the four-bar is checked to assemble with
        transmission angles ≥ 20° up to it; the steer stops of the effects sit at the same angle by default.
    """

    mass: float = _p("kg", _POSITIVE)
    drive_mass: float = _p("kg", _POSITIVE)
    coupling_inertia: float = _p("kg·m", _FINITE)
    steer_inertia: float = _p("kg·m²", _POSITIVE)
    wheel_radius: float = _p("m", _POSITIVE)
    wheelbase: float = _p("m", _POSITIVE)
    cd1: float = _p("kg·m/rad²", _FINITE)
    cd2: float = _p("kg/rad", _FINITE)
    drive_viscous: float = _p("N·s/m", _NONNEGATIVE)
    drive_friction: float = _p("N", _NONNEGATIVE)
    cs1: float = _p("kg·m²/rad²", _FINITE)
    cs2: float = _p("kg·m/rad", _FINITE)
    steer_friction_rolling: float = _p("N·m", _NONNEGATIVE)
    steer_friction_standstill: float = _p("N·m", _NONNEGATIVE)
    friction_blend_speed: float = _p("m/s", _POSITIVE)
    steer_stick_rate: float = _p("rad/s", _POSITIVE)
    drive_stick_speed: float = _p("m/s", _POSITIVE)
    stick_time_constant: float = _p("s", _POSITIVE)
    kingpin_track: float = _p("m", _POSITIVE)
    steer_arm_length: float = _p("m", _POSITIVE)
    steer_arm_angle: float = _p("rad", _POSITIVE)
    steer_wheel_share: float = _p("1", _SHARE)
    steer_angle_limit: float = _p("rad", _POSITIVE)

    def __post_init__(self) -> None:
        _validate(self, "vehicle.")
        one = lambda x: np.array([float(x)])  # noqa: E731
        check_inertia(
            "vehicle.",
            one(self.drive_mass),
            one(self.coupling_inertia),
            one(self.steer_inertia),
            one(self.wheel_radius),
        )
        linkage_geometry(self.wheelbase, self.kingpin_track, self.steer_arm_length, self.steer_arm_angle,
                         self.steer_angle_limit)

    @property
    def inertia_matrix(self) -> NDArray[np.float64]:
        """M of eq. (1), (2, 2) [[kg·m, kg·m], [kg·m, kg·m²]] (constant for this vehicle)."""
        r = self.wheel_radius
        return np.array([[self.drive_mass * r, self.coupling_inertia * r], [self.coupling_inertia, self.steer_inertia]])


@dataclass(frozen=True, slots=True)
class DcMotorParams:
    """A DC motor with its amplifier and gear: L di/dt = Vm − R i − Kb n ω_out, τ_out = η n Kt i.

    The controller's command u [V] is clipped to ±``command_limit``, amplified to Vm = G u and clipped to the
    supply ±``supply_voltage``; the amplifier's current limiter keeps |i| ≤ ``current_limit`` (see
    :mod:`stablefuzzy.plant.actuator`).

    Attributes
    ----------
    resistance : float
        Armature resistance R [Ω].
    inductance : float
        Armature inductance L [H].
    torque_constant : float
        Torque constant Kt [N·m/A].
    back_emf_constant : float
        Back-EMF constant Kb [V·s/rad].
    rotor_inertia : float
        Rotor inertia Jm [kg·m²] (already reflected into Mω or Mv; used alone by the backlash effect).
    gear_ratio : float
        Motor-to-output ratio n [1].
    efficiency : float
        Gear efficiency η in (0, 1] [1], applied to the output torque in both directions.
    supply_voltage : float
        Supply (bus) voltage limit [V].
    current_limit : float
        Amplifier current limit [A].
    command_limit : float
        Command range ±u_max of the controller's voltage output (DAC) [V].
    amplifier_gain : float
        Voltage gain G from command to motor terminal voltage [V/V].
    current_loop_bandwidth : float
        Rate k_c of the amplifier's current limiter [1/s].
    """

    resistance: float = _p("Ω", _POSITIVE)
    inductance: float = _p("H", _POSITIVE)
    torque_constant: float = _p("N·m/A", _POSITIVE)
    back_emf_constant: float = _p("V·s/rad", _POSITIVE)
    rotor_inertia: float = _p("kg·m²", _POSITIVE)
    gear_ratio: float = _p("1", _POSITIVE)
    efficiency: float = _p("1", _FRACTION)
    supply_voltage: float = _p("V", _POSITIVE)
    current_limit: float = _p("A", _POSITIVE)
    command_limit: float = _p("V", _POSITIVE)
    amplifier_gain: float = _p("V/V", _POSITIVE)
    current_loop_bandwidth: float = _p("1/s", _POSITIVE)

    def __post_init__(self) -> None:
        _validate(self, "motor.")

    @property
    def electrical_time_constant(self) -> float:
        """L / R [s]."""
        return self.inductance / self.resistance

    @property
    def torque_per_volt(self) -> float:
        """Output torque per command volt at zero speed, η n Kt G / R [N·m/V] (before the current limit)."""
        return self.efficiency * self.gear_ratio * self.torque_constant * self.amplifier_gain / self.resistance

    @property
    def back_emf_damping(self) -> float:
        """Output torque per output speed from the back-EMF, η n² Kt Kb / R [N·m·s/rad] (quasi-static)."""
        n = self.gear_ratio
        return self.efficiency * n * n * self.torque_constant * self.back_emf_constant / self.resistance

    @property
    def max_terminal_voltage(self) -> float:
        """min(G u_max, supply) [V]."""
        return min(self.amplifier_gain * self.command_limit, self.supply_voltage)

    @property
    def max_torque(self) -> float:
        """Output torque at the current limit, η n Kt I_max [N·m]."""
        return self.efficiency * self.gear_ratio * self.torque_constant * self.current_limit

    @property
    def free_speed(self) -> float:
        """Unloaded output speed at full command, min(G u_max, supply) / (Kb n) [rad/s]."""
        return self.max_terminal_voltage / (self.back_emf_constant * self.gear_ratio)


_GROUPS: dict[str, type] = {"vehicle": VehicleParams, "steer_motor": DcMotorParams, "drive_motor": DcMotorParams}


@dataclass(frozen=True, slots=True)
class PlantParams:
    """One plant: the vehicle of eq. (1) with its steer servo and drive motor.

    Attributes
    ----------
    vehicle : VehicleParams
        Coefficients of eq. (1).
    steer_motor : DcMotorParams
        The steer DC servo; output = steer angle at the road wheels [rad].
    drive_motor : DcMotorParams
        The drive motor; output = wheel axle (speed v / r) [rad].
    """

    vehicle: VehicleParams
    steer_motor: DcMotorParams
    drive_motor: DcMotorParams

    def __post_init__(self) -> None:
        for name, cls in _GROUPS.items():
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}")

    def to_array(self) -> NDArray[np.float64]:
        """The flat parameter vector, (N_PARAMS,), ordered as :data:`PARAMETER_NAMES`."""
        return np.array([float(getattr(getattr(self, g), f)) for g, f in _SPLIT], dtype=float)

    @classmethod
    def from_array(cls, values: ArrayLike) -> PlantParams:
        """Inverse of :meth:`to_array` (validated)."""
        arr = np.asarray(values, dtype=float)
        if arr.shape != (N_PARAMS,):
            raise ParameterError(f"parameter vector must have shape ({N_PARAMS},), got {arr.shape}")
        groups: dict[str, dict[str, float]] = {g: {} for g in _GROUPS}
        for (g, f), x in zip(_SPLIT, arr, strict=True):
            groups[g][f] = float(x)
        return cls(**{g: _GROUPS[g](**kw) for g, kw in groups.items()})

    def with_values(self, values: Mapping[str, float]) -> PlantParams:
        """A copy with some fields replaced, named as in :data:`PARAMETER_NAMES` (``"vehicle.mass"``)."""
        groups: dict[str, dict[str, float]] = {g: {} for g in _GROUPS}
        for name, x in values.items():
            if name not in _INDEX:
                raise ParameterError(f"unknown parameter {name!r}; known: {', '.join(PARAMETER_NAMES)}")
            g, f = name.split(".")
            groups[g][f] = float(x)
        return PlantParams(**{g: dataclasses.replace(getattr(self, g), **kw) for g, kw in groups.items()})


_SPLIT: tuple[tuple[str, str], ...] = tuple(
    (g, f.name) for g, cls in _GROUPS.items() for f in dataclasses.fields(cls)
)
#: Column names of a parameter batch, ``"group.field"``.
PARAMETER_NAMES: tuple[str, ...] = tuple(f"{g}.{f}" for g, f in _SPLIT)
N_PARAMS = len(PARAMETER_NAMES)
_INDEX = {name: i for i, name in enumerate(PARAMETER_NAMES)}
_FIELDS = {g: {f.name: f for f in dataclasses.fields(cls)} for g, cls in _GROUPS.items()}
_KINDS = tuple(_FIELDS[g][f].metadata["kind"] for g, f in _SPLIT)
UNITS: dict[str, str] = {f"{g}.{f}": _FIELDS[g][f].metadata["unit"] for g, f in _SPLIT}

# Column indices for the compiled dynamics (numba reads integer globals as constants).
P_MASS = _INDEX["vehicle.mass"]
P_MV = _INDEX["vehicle.drive_mass"]
P_N = _INDEX["vehicle.coupling_inertia"]
P_MW = _INDEX["vehicle.steer_inertia"]
P_R = _INDEX["vehicle.wheel_radius"]
P_CD1 = _INDEX["vehicle.cd1"]
P_CD2 = _INDEX["vehicle.cd2"]
P_KV = _INDEX["vehicle.drive_viscous"]
P_FDF = _INDEX["vehicle.drive_friction"]
P_CS1 = _INDEX["vehicle.cs1"]
P_CS2 = _INDEX["vehicle.cs2"]
P_TSF_ROLL = _INDEX["vehicle.steer_friction_rolling"]
P_TSF_STAND = _INDEX["vehicle.steer_friction_standstill"]
P_BLEND = _INDEX["vehicle.friction_blend_speed"]
P_STICK_W = _INDEX["vehicle.steer_stick_rate"]
P_STICK_V = _INDEX["vehicle.drive_stick_speed"]
P_STICK_T = _INDEX["vehicle.stick_time_constant"]
P_WHEELBASE = _INDEX["vehicle.wheelbase"]
P_TRACK = _INDEX["vehicle.kingpin_track"]
P_ARM = _INDEX["vehicle.steer_arm_length"]
P_ARM_ANGLE = _INDEX["vehicle.steer_arm_angle"]
P_WHEEL_SHARE = _INDEX["vehicle.steer_wheel_share"]
P_STEER_LIMIT = _INDEX["vehicle.steer_angle_limit"]
#: The columns that fix the steering linkage's geometry (:func:`linkage_geometry`).
LINKAGE_COLUMNS = (P_WHEELBASE, P_TRACK, P_ARM, P_ARM_ANGLE, P_STEER_LIMIT)
#: First column of the steer motor's block and of the drive motor's block.
STEER_MOTOR = _INDEX["steer_motor.resistance"]
DRIVE_MOTOR = _INDEX["drive_motor.resistance"]
_MOTOR_FIELDS = [f.name for f in dataclasses.fields(DcMotorParams)]
M_R = _MOTOR_FIELDS.index("resistance")
M_L = _MOTOR_FIELDS.index("inductance")
M_KT = _MOTOR_FIELDS.index("torque_constant")
M_KB = _MOTOR_FIELDS.index("back_emf_constant")
M_JM = _MOTOR_FIELDS.index("rotor_inertia")
M_GEAR = _MOTOR_FIELDS.index("gear_ratio")
M_ETA = _MOTOR_FIELDS.index("efficiency")
M_SUPPLY = _MOTOR_FIELDS.index("supply_voltage")
M_IMAX = _MOTOR_FIELDS.index("current_limit")
M_UMAX = _MOTOR_FIELDS.index("command_limit")
M_GAIN = _MOTOR_FIELDS.index("amplifier_gain")
M_KC = _MOTOR_FIELDS.index("current_loop_bandwidth")


def validate_array(values: NDArray) -> None:
    """Validate a (batch, N_PARAMS) parameter array: every field, the inertia of eq. (1), the linkage."""
    _check_columns("", PARAMETER_NAMES, _KINDS, values)
    check_inertia("vehicle.", values[:, P_MV], values[:, P_N], values[:, P_MW], values[:, P_R])
    for row in np.unique(values[:, LINKAGE_COLUMNS], axis=0):
        linkage_geometry(*map(float, row))


@functools.lru_cache(maxsize=64)
def linkage_geometry(
    wheelbase: float, track: float, arm: float, arm_angle: float, steer_limit: float
) -> SteerLinkage:
    """The validated four-bar of a vehicle's linkage columns (unit inertias: only its shape is used).

    Raises :class:`ParameterError` naming the ``vehicle.*`` values if the linkage does not assemble, or comes
    within 20° of dead centre, over |γ| ≤ ``steer_limit`` (:class:`~stablefuzzy.plant.linkage.SteerLinkage`).
    """
    try:
        return SteerLinkage(wheelbase=wheelbase, kingpin_track=track, arm_length=arm, arm_angle=arm_angle,
                            wheel_inertia=1.0, column_inertia=1.0, steer_limit=steer_limit)
    except ParameterError as exc:
        raise ParameterError(
            f"vehicle.kingpin_track = {track!r}, vehicle.steer_arm_length = {arm!r}, vehicle.steer_arm_angle = "
            f"{arm_angle!r}, vehicle.steer_angle_limit = {steer_limit!r}: not a valid steering linkage ({exc})"
        ) from None


@dataclass(frozen=True, slots=True, eq=False)
class PlantBatch:
    """A batch of plants, each member with its own parameters: a read-only (batch, N_PARAMS) array.

    Build it with :meth:`from_params` or from an array (validated like :class:`PlantParams`, errors name the
    field, value and member); :mod:`stablefuzzy.plant.uncertainty` samples one.

    Attributes
    ----------
    values : numpy.ndarray
        (batch, N_PARAMS) [SI units of :data:`UNITS`], columns ordered as :data:`PARAMETER_NAMES`.
    """

    values: NDArray[np.float64]

    def __post_init__(self) -> None:
        arr = np.array(self.values, dtype=float, order="C", copy=True)
        if arr.ndim != 2 or arr.shape[1] != N_PARAMS or arr.shape[0] < 1:
            raise ParameterError(f"plant batch values must have shape (batch >= 1, {N_PARAMS}), got {arr.shape}")
        validate_array(arr)
        arr.flags.writeable = False
        object.__setattr__(self, "values", arr)

    def __reduce__(self) -> tuple[Any, ...]:
        return (PlantBatch, (np.array(self.values),))  # unpickled read-only (else numba compiles anew per worker)

    @classmethod
    def from_params(cls, members: PlantParams | Sequence[PlantParams]) -> PlantBatch:
        """Stack one or several :class:`PlantParams`."""
        return cls(np.stack([m.to_array() for m in ([members] if isinstance(members, PlantParams) else members)]))

    @property
    def size(self) -> int:
        """Number of members."""
        return int(self.values.shape[0])

    def __len__(self) -> int:
        return self.size

    @property
    def stiff_rates(self) -> dict[str, NDArray[np.float64]]:
        """The fastest rates of the dynamics [1/s], (batch,) each: motor R/L, current limiters k_c, stick 1/T_c."""
        v = self.values
        return {
            "steer motor R/L": v[:, STEER_MOTOR + M_R] / v[:, STEER_MOTOR + M_L],
            "drive motor R/L": v[:, DRIVE_MOTOR + M_R] / v[:, DRIVE_MOTOR + M_L],
            "steer current limiter k_c": v[:, STEER_MOTOR + M_KC],
            "drive current limiter k_c": v[:, DRIVE_MOTOR + M_KC],
            "stick 1/T_c": 1.0 / v[:, P_STICK_T],
        }

    def member(self, index: int) -> PlantParams:
        """Member ``index`` as a :class:`PlantParams`."""
        return PlantParams.from_array(self.values[index])

    def column(self, name: str) -> NDArray[np.float64]:
        """One parameter across the batch, (batch,), by its :data:`PARAMETER_NAMES` entry."""
        if name not in _INDEX:
            raise ParameterError(f"unknown parameter {name!r}; known: {', '.join(PARAMETER_NAMES)}")
        return self.values[:, _INDEX[name]]


def as_batch(plant: PlantParams | PlantBatch) -> PlantBatch:
    """A :class:`PlantBatch` view of one plant or a batch."""
    if isinstance(plant, PlantBatch):
        return plant
    if isinstance(plant, PlantParams):
        return PlantBatch.from_params(plant)
    raise TypeError(f"plant must be PlantParams or PlantBatch, got {type(plant).__name__}")


class ParameterRecord(NamedTuple):
    """One entry of the parameter file: value [unit], where it comes from and how sure we are."""

    name: str
    value: float
    unit: str
    source: str
    confidence: str


_TOP_KEYS = ("meta", "vehicle", "steer_motor", "drive_motor", "uncertainty")
_ENTRY_KEYS = ("value", "unit", "source", "confidence")
_META_KEYS = ("description", "status", "notes")


def read_parameter_file(path: str | Path | None = None) -> tuple[str, dict[str, Any]]:
    """Parse a parameter TOML file (the packaged default when ``path`` is None); check its top-level keys."""
    if path is None:
        where = "stablefuzzy/data/agv_default.toml"
        text = resources.files("stablefuzzy").joinpath("data/agv_default.toml").read_text(encoding="utf-8")
    else:
        where = str(path)
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ParameterError(f"{where}: no such parameter file") from None
        except UnicodeDecodeError as exc:
            bad = exc.object[exc.start : exc.start + 1]
            raise ParameterError(f"{where}: not a text (UTF-8) file: byte {exc.start} is {bad!r}") from None
        except OSError as exc:
            raise ParameterError(f"{where}: cannot read: {exc.strerror or exc}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where}: not valid TOML: {exc}") from exc
    for key in doc:
        if key not in _TOP_KEYS:
            raise ParameterError(f"{where}: unknown key {key!r}; allowed: {', '.join(_TOP_KEYS)}")
    for key in doc.get("meta", {}):
        if key not in _META_KEYS:
            raise ParameterError(f"{where}: unknown key meta.{key!r}; allowed: {', '.join(_META_KEYS)}")
    return where, doc


def load_provenance(path: str | Path | None = None) -> dict[str, ParameterRecord]:
    """Every parameter entry of the file with its unit, source and confidence, keyed ``"group.field"``.

    Raises :class:`ParameterError` naming the key for unknown or missing groups, fields and entry keys, a unit
    that differs from the dataclass's SI unit, or an unknown confidence label.
    """
    return provenance_of(*read_parameter_file(path))


def provenance_of(where: str, doc: dict[str, Any]) -> dict[str, ParameterRecord]:
    """:func:`load_provenance` of a parameter file already read (``where``: its name, for the messages)."""
    records: dict[str, ParameterRecord] = {}
    for group, cls in _GROUPS.items():
        table = doc.get(group)
        if not isinstance(table, dict):
            raise ParameterError(f"{where}: missing table [{group}]")
        names = [f.name for f in dataclasses.fields(cls)]
        for key in table:
            if key not in names:
                raise ParameterError(f"{where}: unknown key {group}.{key!r}")
        for name in names:
            full = f"{group}.{name}"
            entry = table.get(name)
            if not isinstance(entry, dict):
                raise ParameterError(f"{where}: missing table [{full}]")
            for key in entry:
                if key not in _ENTRY_KEYS:
                    raise ParameterError(f"{where}: unknown key {full}.{key!r}; allowed: {', '.join(_ENTRY_KEYS)}")
            for key in _ENTRY_KEYS:
                if key not in entry:
                    raise ParameterError(f"{where}: missing key {full}.{key}")
            value = entry["value"]
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"{where}: {full}.value = {value!r} is not a number")
            if entry["unit"] != UNITS[full]:
                raise ParameterError(f"{where}: {full}.unit = {entry['unit']!r}, expected {UNITS[full]!r}")
            if entry["confidence"] not in CONFIDENCE_LEVELS:
                raise ParameterError(
                    f"{where}: {full}.confidence = {entry['confidence']!r}; allowed: {', '.join(CONFIDENCE_LEVELS)}"
                )
            records[full] = ParameterRecord(
                full, float(value), entry["unit"], str(entry["source"]), entry["confidence"]
            )
    return records


def load_params(path: str | Path | None = None) -> PlantParams:
    """The plant of a parameter file; ``path=None`` loads the packaged default set (estimates, see docs)."""
    return plant_of(*read_parameter_file(path))


def plant_of(where: str, doc: dict[str, Any]) -> PlantParams:
    """:func:`load_params` of a parameter file already read (``where``: its name, for the messages)."""
    records = provenance_of(where, doc)
    kwargs = {g: {f.name: records[f"{g}.{f.name}"].value for f in dataclasses.fields(c)} for g, c in _GROUPS.items()}
    return PlantParams(**{g: _GROUPS[g](**kw) for g, kw in kwargs.items()})
