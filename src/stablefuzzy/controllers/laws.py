"""Static control laws of the paper, as functions of the sliding variable (no plant, no state).

- :class:`SwitchingLaw` — the SMC switching term with a boundary layer, eq. (9):
  τ_smc(s̄) = sat(s̄/Φ)·(K₁ + K₂|s̄|), written in s̄ = −s = ė + λe (eq. (10)), so that τ has the sign of s̄.
- :class:`FuzzySMCLaw` — its fuzzification, eq. (10)-(11): τ_fsmc(s̄) = G·u(s̄/N) with u a one-input
  Mamdani system on the normalised s̄.
- :class:`FuzzyPDLaw` — the state-space form, eq. (13) and Table 1: τ_fpd = G·u(x₁, x₂) with
  x₁ + x₂ = ŝ = s̄/N_s.

These are what the stability certificates (:mod:`stablefuzzy.stability`) compare and what the synthesis
(:mod:`stablefuzzy.synthesis`) builds; the controllers wrap them with the plant interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.system import FuzzySystem

__all__ = ["FuzzyPDLaw", "FuzzySMCLaw", "SwitchingLaw"]


def _require(owner: str, name: str, value: float, *, positive: bool = True) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"{owner}.{name} = {value!r}: must be a finite number")
    if positive and not value > 0:
        raise ParameterError(f"{owner}.{name} = {value!r}: must be > 0")
    if not positive and value < 0:
        raise ParameterError(f"{owner}.{name} = {value!r}: must be ≥ 0")


@dataclass(frozen=True, slots=True)
class SwitchingLaw:
    """Boundary-layer switching term of the SMC, eq. (8)-(9).

    Attributes
    ----------
    k1 : float
        K₁ = Σⱼ W̄ᵢⱼ ψ̄ⱼ + d̄ᵢ + δᵢ [N·m].
    k2 : float
        K₂ = Σⱼ (bound of |Ṁᵢⱼ|)/2 [N·m·s/rad].
    boundary_layer : float
        Φ, the width of the layer in s̄ [rad/s].
    """

    k1: float
    k2: float
    boundary_layer: float

    def __post_init__(self) -> None:
        _require("SwitchingLaw", "k1", self.k1)
        _require("SwitchingLaw", "k2", self.k2, positive=False)
        _require("SwitchingLaw", "boundary_layer", self.boundary_layer)

    def switching_torque(self, s_bar: ArrayLike) -> NDArray[np.float64]:
        """τ_smc(s̄) = sat(s̄/Φ)(K₁ + K₂|s̄|) [N·m], for s̄ = ė + λe [rad/s] (odd, non-decreasing)."""
        s = np.asarray(s_bar, dtype=np.float64)
        return np.clip(s / self.boundary_layer, -1.0, 1.0) * (self.k1 + self.k2 * np.abs(s))

    def inverse(self, torque: ArrayLike) -> NDArray[np.float64]:
        """The s̄ at which the law reaches a torque of the given magnitude (≥ 0) [rad/s].

        Used for the region where the law stays within the actuator's torque: |τ_smc(s̄)| ≤ τ_max ⇔ |s̄| ≤
        inverse(τ_max).
        """
        t = np.asarray(torque, dtype=np.float64)
        phi, k1, k2 = self.boundary_layer, self.k1, self.k2
        # Inside the layer: (s/Φ)(K1 + K2 s) = t  →  K2 s² + K1 s − Φ t = 0.
        inside = (np.sqrt(k1 * k1 + 4 * k2 * phi * t) - k1) / (2 * k2) if k2 > 0 else phi * t / k1
        outside = (t - k1) / k2 if k2 > 0 else np.where(t > k1, np.inf, phi)
        return np.where(t <= k1 + k2 * phi, inside, outside)


@dataclass(frozen=True, slots=True)
class FuzzySMCLaw:
    """Fuzzy SMC, eq. (10)-(11): IF s̄ is Aᵏ THEN τ is Bᵏ; τ_fsmc(s̄) = output_scale·u(s̄ / input_scale).

    Attributes
    ----------
    system : FuzzySystem
        One input (normalised s̄, range typically [−1, 1]) and one output (normalised torque).
    input_scale : float
        N: s̄ = N·(normalised input) [rad/s]; inputs beyond ±N saturate.
    output_scale : float
        G: torque per unit of the output [N·m].
    """

    system: FuzzySystem
    input_scale: float
    output_scale: float

    def __post_init__(self) -> None:
        if self.system.n_inputs != 1 or self.system.n_outputs != 1:
            raise ParameterError(f"FuzzySMCLaw.system must have one input and one output, got {self.system.name!r}")
        _require("FuzzySMCLaw", "input_scale", self.input_scale)
        _require("FuzzySMCLaw", "output_scale", self.output_scale)

    def torque(self, s_bar: ArrayLike) -> NDArray[np.float64]:
        """τ_fsmc(s̄) [N·m] for s̄ [rad/s] of any shape."""
        s = np.asarray(s_bar, dtype=np.float64)
        return self.output_scale * self.system.evaluate(s.reshape(-1, 1) / self.input_scale)[:, 0].reshape(s.shape)


@dataclass(frozen=True, slots=True)
class FuzzyPDLaw:
    """Fuzzy PD / P(I+D), eq. (13) and Table 1: τ = output_scale·u(x₁, x₂), x₁ + x₂ = ŝ = s̄ / surface_scale.

    For the fuzzy PD x₁ = ê̇ = ė/N_s and x₂ = ê = λe/N_s; for the P(I+D) x₁ = ê and x₂ = ê̇ + kᵢ∫ê dt.

    Attributes
    ----------
    system : FuzzySystem
        Two inputs (normalised, typically [−1, 1] each), one output (normalised torque).
    surface_scale : float
        N_s of eq. (13) [rad/s].
    output_scale : float
        Torque per unit of the output [N·m].
    """

    system: FuzzySystem
    surface_scale: float
    output_scale: float

    def __post_init__(self) -> None:
        if self.system.n_inputs != 2 or self.system.n_outputs != 1:
            raise ParameterError(f"FuzzyPDLaw.system must have two inputs and one output, got {self.system.name!r}")
        _require("FuzzyPDLaw", "surface_scale", self.surface_scale)
        _require("FuzzyPDLaw", "output_scale", self.output_scale)

    def torque(self, x: ArrayLike) -> NDArray[np.float64]:
        """τ [N·m] at normalised inputs x (batch, 2) → (batch,)."""
        return self.output_scale * self.system.evaluate(np.atleast_2d(x))[:, 0]
