"""Parameter uncertainty: per-parameter intervals, seeded sampling of a batch of plants, and the bounds ψ̄, d̄.

A :class:`ParameterUncertainty` is a nominal plant (the controller's model, p̂) and a box of absolute
intervals [low_k, high_k] ∋ p̂_k for some parameters (the others are exact). It

- samples a batch of plants uniformly and independently in the box (:meth:`~ParameterUncertainty.sample`);
- bounds the parameter mismatch of eq. (2)/(4): :meth:`~ParameterUncertainty.psi_bar` returns, for every
  entry j of Ω (:data:`~stablefuzzy.plant.agv.OMEGA_NAMES`), ψ̄_j = max over the box of |Ω_j(p) − Ω_j(p̂)|.
  Each Ω_j is a product of distinct parameters (:data:`~stablefuzzy.plant.agv.OMEGA_DEPENDENCIES`), hence
  multilinear, so the maximum is attained at a vertex of the box of its own parameters; it is computed
  exactly there. These are the ψ̄_j of eq. (8);
- bounds the disturbance of eq. (1): :meth:`~ParameterUncertainty.disturbance_bound` returns d̄_i ≥ |d_i(t)|
  for the disturbance effects enabled (constant/step/sinusoid and the road grade with the largest r·m of
  the box), per channel (drive, steer) [N·m].

Not covered by ψ̄ or d̄ (the SMC's margin δ must absorb them): the stick band of the friction, backlash,
steer stops, the actuator dynamics and quantisation/noise. The bound on |Ṁ| of eq. (8) (K₂) comes from the
steering linkage's shape, :func:`~stablefuzzy.plant.steer_shape.inertia_rate_bound`.

Structural constants (the friction blend speed, stick band and time constant, the steering linkage's geometry
and wheel share) cannot be perturbed: the regressor W uses them, and ψ̄ assumes W is exactly known.

**Tied parameters** (:data:`TIED_PARAMETERS`). A DC motor's back-EMF constant Kb [V·s/rad] and its torque
constant Kt [N·m/A] are one constant in SI units (the power balance Kt i ω = Kb ω i). A box that varies Kt (magnet
temperature, tolerance) therefore varies Kb with it: Kb(p) = K̂b · Kt(p) / K̂t (the data sheet's two nominal values
may differ by its rounding; their ratio is kept). A tied parameter cannot be given bounds of its own (bound the
one it follows); :meth:`~ParameterUncertainty.interval`, :meth:`~ParameterUncertainty.vertices` and
:meth:`~ParameterUncertainty.sample` move it with its leader.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import N_OMEGA, OMEGA_DEPENDENCIES, parameter_vector
from stablefuzzy.plant.effects import GRAVITY, Effects
from stablefuzzy.plant.params import (
    PARAMETER_NAMES,
    PlantBatch,
    PlantParams,
    plant_of,
    read_parameter_file,
)

__all__ = ["STRUCTURAL_PARAMETERS", "TIED_PARAMETERS", "ParameterBound", "ParameterUncertainty"]

#: Model constants that the uncertainty model refuses to perturb (W depends on them).
STRUCTURAL_PARAMETERS = (
    "vehicle.friction_blend_speed",
    "vehicle.steer_stick_rate",
    "vehicle.drive_stick_speed",
    "vehicle.stick_time_constant",
    "vehicle.kingpin_track",
    "vehicle.steer_arm_length",
    "vehicle.steer_arm_angle",
    "vehicle.steer_wheel_share",
    "vehicle.steer_angle_limit",
)
#: Follower → leader: the follower is nominal_follower · leader / nominal_leader (module notes: Kb = Kt in SI).
TIED_PARAMETERS = MappingProxyType({
    "steer_motor.back_emf_constant": "steer_motor.torque_constant",
    "drive_motor.back_emf_constant": "drive_motor.torque_constant",
})
_INDEX = {name: i for i, name in enumerate(PARAMETER_NAMES)}
_INERTIA = ("vehicle.drive_mass", "vehicle.coupling_inertia", "vehicle.steer_inertia", "vehicle.wheel_radius")


@dataclass(frozen=True, slots=True)
class ParameterBound:
    """An absolute interval [low, high] for one parameter [its SI unit], with the reason for it."""

    low: float
    high: float
    reason: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low <= self.high):
            raise ParameterError(f"ParameterBound low = {self.low!r}, high = {self.high!r}: need finite low <= high")


@dataclass(frozen=True, slots=True, eq=False)
class ParameterUncertainty:
    """A nominal plant and intervals for some of its parameters.

    Attributes
    ----------
    nominal : PlantParams
        p̂, the estimate the controller is designed on.
    bounds : Mapping[str, ParameterBound]
        Absolute intervals keyed by :data:`~stablefuzzy.plant.params.PARAMETER_NAMES` entries; each must
        contain the nominal value, and every vertex of the box must be a valid plant (checked here).
    """

    nominal: PlantParams
    bounds: Mapping[str, ParameterBound]

    def __post_init__(self) -> None:
        nominal = self.nominal.to_array()
        for name, bound in self.bounds.items():
            if name not in _INDEX:
                raise ParameterError(f"unknown parameter {name!r} in uncertainty bounds")
            if name in STRUCTURAL_PARAMETERS:
                raise ParameterError(f"{name} is a structural model constant and cannot be uncertain")
            if name in TIED_PARAMETERS:
                raise ParameterError(f"{name} is tied to {TIED_PARAMETERS[name]} (Kb = Kt in SI units) and follows "
                                     f"it: bound {TIED_PARAMETERS[name]} instead")
            if not isinstance(bound, ParameterBound):
                raise ParameterError(f"bound of {name} must be a ParameterBound, got {bound!r}")
            x = nominal[_INDEX[name]]
            if not bound.low <= x <= bound.high:
                raise ParameterError(f"{name}: interval [{bound.low!r}, {bound.high!r}] excludes the nominal {x!r}")
        object.__setattr__(self, "bounds", MappingProxyType(dict(self.bounds)))
        # Every point of the box must be a valid plant: each field is checked at both ends of its interval,
        # the inertia condition (concave in r, monotone in Mv, Mω, |N|) at the vertices of its four parameters.
        for name in self.names:
            self.vertices((name,))
        self.vertices(tuple(n for n in _INERTIA if n in self.bounds))


    def __reduce__(self) -> tuple[type, tuple[PlantParams, dict[str, ParameterBound]]]:
        """Picklable (a read-only mapping proxy is not): rebuilt, and so re-validated, from a plain dict."""
        return (type(self), (self.nominal, dict(self.bounds)))
    @classmethod
    def from_fractions(
        cls, nominal: PlantParams, fractions: Mapping[str, float | tuple[float, float]]
    ) -> ParameterUncertainty:
        """Relative bounds: ``f`` means nominal·(1 ± f), ``(lo, hi)`` means nominal·(1 + lo) .. nominal·(1 + hi)."""
        base = nominal.to_array()
        bounds = {}
        for name, frac in fractions.items():
            if name not in _INDEX:
                raise ParameterError(f"unknown parameter {name!r} in uncertainty fractions")
            lo, hi = (float(frac[0]), float(frac[1])) if isinstance(frac, tuple | list) else (-float(frac), float(frac))
            x = base[_INDEX[name]]
            a, b = sorted((x * (1.0 + lo), x * (1.0 + hi)))
            bounds[name] = ParameterBound(a, b, f"{lo:+g} .. {hi:+g} relative")
        return cls(nominal, bounds)

    @classmethod
    def load(cls, path: str | Path | None = None) -> ParameterUncertainty:
        """The ``[uncertainty]`` table of a parameter file (the packaged default when ``path`` is None).

        Each entry ``[uncertainty.group.field]`` has ``kind`` (``"fraction"`` or ``"interval"``), ``low``,
        ``high`` and ``reason``; unknown keys are errors naming the key.
        """
        where, doc = read_parameter_file(path)  # read once: the plant and its box from the same text
        nominal = plant_of(where, doc)
        base = nominal.to_array()
        bounds: dict[str, ParameterBound] = {}
        for group, table in doc.get("uncertainty", {}).items():
            if not isinstance(table, dict):
                raise ParameterError(f"{where}: uncertainty.{group} must be a table")
            for fname, entry in table.items():
                name = f"{group}.{fname}"
                if name not in _INDEX:
                    raise ParameterError(f"{where}: unknown key uncertainty.{name!r}")
                extra = set(entry) - {"kind", "low", "high", "reason"}
                if extra:
                    raise ParameterError(f"{where}: unknown key uncertainty.{name}.{sorted(extra)[0]!r}")
                missing = {"kind", "low", "high", "reason"} - set(entry)
                if missing:
                    raise ParameterError(f"{where}: missing key uncertainty.{name}.{sorted(missing)[0]}")
                lo, hi = float(entry["low"]), float(entry["high"])
                if entry["kind"] == "fraction":
                    x = base[_INDEX[name]]
                    lo, hi = sorted((x * (1.0 + lo), x * (1.0 + hi)))
                elif entry["kind"] != "interval":
                    raise ParameterError(
                        f"{where}: uncertainty.{name}.kind = {entry['kind']!r}; allowed: fraction, interval"
                    )
                bounds[name] = ParameterBound(lo, hi, str(entry["reason"]))
        return cls(nominal, bounds)

    @property
    def names(self) -> tuple[str, ...]:
        """The uncertain parameters, in :data:`PARAMETER_NAMES` order."""
        return tuple(n for n in PARAMETER_NAMES if n in self.bounds)

    def interval(self, name: str) -> tuple[float, float]:
        """[low, high] of a parameter (a point interval if it is exact)."""
        if name not in _INDEX:
            raise ParameterError(f"unknown parameter {name!r}")
        if name in self.bounds:
            return self.bounds[name].low, self.bounds[name].high
        base = self.nominal.to_array()
        x = float(base[_INDEX[name]])
        leader = TIED_PARAMETERS.get(name)
        if leader is not None and leader in self.bounds:
            ratio = x / float(base[_INDEX[leader]])
            lo, hi = self.interval(leader)
            return lo * ratio, hi * ratio
        return x, x

    def vertices(self, names: tuple[str, ...] | None = None) -> PlantBatch:
        """The 2^k vertices of the box over ``names`` (default: all uncertain ones), others nominal."""
        names = self.names if names is None else names
        base = self.nominal.to_array()
        corners = list(itertools.product(*(self.interval(n) for n in names))) or [()]
        values = np.repeat(base[None, :], len(corners), axis=0)
        for row, corner in zip(values, corners, strict=True):
            for name, x in zip(names, corner, strict=True):
                row[_INDEX[name]] = x
        return PlantBatch(self._tie(values))

    def sample(self, n: int, *, seed: int) -> PlantBatch:
        """``n`` plants drawn uniformly and independently in the box, from ``np.random.default_rng(seed)``."""
        if int(n) != n or n < 1:
            raise ParameterError(f"sample size n = {n!r}: must be a positive integer")
        rng = np.random.default_rng(seed)
        values = np.repeat(self.nominal.to_array()[None, :], int(n), axis=0)
        for name in self.names:
            lo, hi = self.interval(name)
            values[:, _INDEX[name]] = rng.uniform(lo, hi, int(n)) if hi > lo else lo
        return PlantBatch(self._tie(values))

    def _tie(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """``values`` (n, N_PARAMS) with every tied parameter moved with its leader (module notes), in place."""
        base = self.nominal.to_array()
        for follower, leader in TIED_PARAMETERS.items():
            i, j = _INDEX[follower], _INDEX[leader]
            values[:, i] = base[i] * (values[:, j] / base[j])
        return values

    def parameter_estimate(self) -> NDArray[np.float64]:
        """Ω̂ = Ω(p̂), (N_OMEGA,)."""
        return parameter_vector(self.nominal)[0]

    def psi_bar(self) -> NDArray[np.float64]:
        """ψ̄ (N_OMEGA,): ψ̄_j = max over the box |Ω_j(p) − Ω_j(p̂)| [unit of Ω_j], exact (vertex maximum)."""
        estimate = self.parameter_estimate()
        out = np.zeros(N_OMEGA)
        for j, deps in enumerate(OMEGA_DEPENDENCIES):
            uncertain = tuple(d for d in deps if d in self.bounds)
            if uncertain:
                omega = parameter_vector(self.vertices(uncertain))[:, j]
                out[j] = float(np.max(np.abs(omega - estimate[j])))
        return out

    def disturbance_bound(self, effects: Effects) -> NDArray[np.float64]:
        """d̄ (2,) [N·m]: an upper bound of |d(t)| per channel (drive, steer) for the enabled disturbances.

        Sum of :meth:`Disturbance.bound` and, on the drive channel, max(r·m) g sin(min(ᾱ, π/2)) with ᾱ the
        road grade's amplitude bound.
        """
        out = np.zeros(2)
        if effects.disturbance is not None:
            out += effects.disturbance.bound()
        g = effects.road_grade
        if g is not None and g.rms > 0:
            rm = max(a * b for a in self.interval("vehicle.wheel_radius") for b in self.interval("vehicle.mass"))
            out[0] += rm * GRAVITY * np.sin(min(g.max_grade, np.pi / 2))
        return out
