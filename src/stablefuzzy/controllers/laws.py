"""Static control laws of the paper, as functions of the sliding variable (no plant, no state).

- :class:`SwitchingLaw` — the SMC switching term with a boundary layer, eq. (9):
  τ_smc(s̄) = sat(s̄/Φ)·(K₁ + K₂|s̄|), written in s̄ = −s = ė + λe (eq. (10)), so that τ has the sign of s̄.
- :class:`FuzzySMCLaw` — its fuzzification, eq. (10)-(11): τ_fsmc(s̄) = G·u(s̄/N) with u a one-input
  Mamdani system on the normalised s̄.
- :class:`FuzzyPDLaw` — the state-space form, eq. (13) and Table 1: τ_fpd = G·u(x₁, x₂) with
  x₁ + x₂ = ŝ = s̄/N_s.

These are what the stability certificates (:mod:`stablefuzzy.stability`) compare and what the synthesis
(:mod:`stablefuzzy.synthesis`) builds; :class:`~stablefuzzy.controllers.steer.SteerController` wires one of
them to the plant. Every law is frozen, keyword-only, and knows its number of inputs (``n_inputs``): one for
the laws of s̄ [rad/s], two (eq. (13)) or three (the 3-input fuzzy PID of "Integral action") for the laws of
normalised state variables. ``torque`` is the one name of the law's map to the steer torque [N·m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._arrays import clip
from stablefuzzy._checks import check_nonnegative, check_positive
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.controllers.wiring import PD, PID3, SURFACE, Wiring
from stablefuzzy.errors import ParameterError
from stablefuzzy.fuzzy.rules import Rule
from stablefuzzy.fuzzy.system import FuzzySystem

if TYPE_CHECKING:
    from stablefuzzy.plant.effects import Effects
    from stablefuzzy.plant.uncertainty import ParameterUncertainty

__all__ = ["ClosedFormLaw", "FuzzyLaw", "FuzzyPDLaw", "FuzzySMCLaw", "SteerLaw", "SwitchingLaw", "three_input_law"]


@runtime_checkable
class SteerLaw(Protocol):
    """What every steer law states about itself; the simulation, the certificates and the export read only this.

    ``wiring`` says which inputs the law sees (:mod:`.wiring`), ``input_scale`` N [rad/s] how they are normalised
    (∞ for a law of the raw s̄ without an input range), ``layer`` the boundary layer Φ in s̄ [rad/s] (where the
    law stops rising steeply), ``system`` its fuzzy system (None for a closed-form law, which then also is a
    :class:`ClosedFormLaw`), ``torque`` its map to the steer torque [N·m] (s̄ of any shape for one input,
    (batch, n_inputs) otherwise).
    """

    @property
    def n_inputs(self) -> int: ...

    @property
    def input_scale(self) -> float: ...

    @property
    def layer(self) -> float: ...

    @property
    def wiring(self) -> Wiring: ...

    @property
    def system(self) -> FuzzySystem | None: ...

    def torque(self, x: ArrayLike) -> NDArray[np.float64]: ...


@runtime_checkable
class FuzzyLaw(SteerLaw, Protocol):
    """A law τ = G·u(x) of a fuzzy system u (``system``) at its wiring's inputs, G = ``output_scale`` [N·m]."""

    @property
    def output_scale(self) -> float: ...


@runtime_checkable
class ClosedFormLaw(SteerLaw, Protocol):
    """A one-input law of s̄ in closed form (``system`` None), odd and non-decreasing: what its sector and its C
    export need.

    ``secant(s_max)`` bounds τ/s̄ over 0 < |s̄| ≤ s_max [N·m·s/rad] (soundly: the sampled-data certificate uses
    them as its sector); ``origin_slope`` is dτ/ds̄ at 0; ``c_code()`` returns (a C expression of ``s_bar`` and of
    ``P->NAME`` constants, the constants by NAME, a line for the export's header).
    """

    def secant(self, s_max: float) -> tuple[float, float]: ...

    @property
    def origin_slope(self) -> float: ...

    def c_code(self) -> tuple[str, dict[str, float], str]: ...


@dataclass(frozen=True, slots=True, kw_only=True)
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
    k2: float = 0.0
    boundary_layer: float

    def __post_init__(self) -> None:
        check_positive("SwitchingLaw", k1=self.k1, boundary_layer=self.boundary_layer)
        check_nonnegative("SwitchingLaw", k2=self.k2)

    @property
    def n_inputs(self) -> int:
        """One input: s̄ [rad/s]."""
        return 1

    @property
    def input_scale(self) -> float:
        """No input range: s̄ is not normalised [rad/s]."""
        return math.inf

    @property
    def layer(self) -> float:
        """Φ [rad/s]."""
        return self.boundary_layer

    @property
    def wiring(self) -> Wiring:
        """s̄ = ė + λe (:data:`~.wiring.SURFACE`)."""
        return SURFACE

    @property
    def system(self) -> None:
        """None: a closed-form law."""
        return None

    @property
    def origin_slope(self) -> float:
        """dτ/ds̄ at 0: K₁/Φ [N·m·s/rad]."""
        return self.k1 / self.boundary_layer

    def secant(self, s_max: float) -> tuple[float, float]:
        """Bounds of τ/s̄ over 0 < |s̄| ≤ s_max: least at s_max (or K₁/Φ), largest K₁/Φ + K₂ min(Φ, s_max)."""
        phi, k1, k2 = self.boundary_layer, self.k1, self.k2
        y_top = float(self.torque(s_max)) / s_max
        return min(k1 / phi, y_top), k1 / phi + k2 * min(phi, s_max)

    def c_code(self) -> tuple[str, dict[str, float], str]:
        """The C form of :meth:`torque` (:class:`ClosedFormLaw`)."""
        expr = "sf_clip(s_bar / P->boundary_layer, SF_C(-1.0), SF_C(1.0)) * (P->k1 + P->k2 * SF_FABS(s_bar))"
        doc = (f"SMC law, eq. (9)-(10): tau = sat(s_bar/Phi) (K1 + K2 |s_bar|) [N m]; K1 = {self.k1!r} N m, "
               f"K2 = {self.k2!r} N m s/rad, Phi = {self.boundary_layer!r} rad/s")
        return expr, {"boundary_layer": self.boundary_layer, "k1": self.k1, "k2": self.k2}, doc

    @classmethod
    def from_bounds(
        cls,
        uncertainty: ParameterUncertainty,
        envelope: OperatingEnvelope,
        *,
        lambda_: float,
        boundary_layer: float,
        computed_torque: bool = False,
        delta: float = 2.0,
        effects: Effects | None = None,
    ) -> SwitchingLaw:
        """The law whose K₁, K₂ come from the uncertainty bounds (:func:`~stablefuzzy.controllers.gains.smc_gains`).

        ``computed_torque=False`` gives the SMC the fuzzy laws fuzzify (section 4); ``True`` the switching part
        of the full eq. (3), to be paired with the computed-torque feed-forward.
        """
        g = smc_gains(uncertainty, envelope, lambda_=lambda_, computed_torque=computed_torque, delta=delta,
                      effects=effects)
        return cls(k1=g.k1, k2=g.k2, boundary_layer=boundary_layer)

    def torque(self, s_bar: ArrayLike) -> NDArray[np.float64]:
        """τ_smc(s̄) = sat(s̄/Φ)(K₁ + K₂|s̄|) [N·m], for s̄ = ė + λe [rad/s] (odd, non-decreasing)."""
        s = np.asarray(s_bar, dtype=np.float64)
        return clip(s / self.boundary_layer, -1.0, 1.0) * (self.k1 + self.k2 * np.abs(s))

    def slope_range(self, s_lo: ArrayLike, s_hi: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bounds of dτ/ds̄ over each interval [s_lo, s_hi] [N·m·s/rad] (its Clarke hull at the kink s̄ = ±Φ).

        Even in s̄: (K₁ + 2K₂|s̄|)/Φ inside the layer (increasing in |s̄|), K₂ outside; the slope test of the
        eq. (14) certificate (:mod:`stablefuzzy.stability.monotone`) uses it.
        """
        lo, hi = np.asarray(s_lo, dtype=np.float64), np.asarray(s_hi, dtype=np.float64)
        a = np.where(lo >= 0, lo, np.where(hi <= 0, -hi, 0.0))  # the interval of |s̄|
        b = np.maximum(np.abs(lo), np.abs(hi))
        phi, k1, k2 = self.boundary_layer, self.k1, self.k2
        inside_lo = (k1 + 2 * k2 * np.minimum(a, phi)) / phi
        inside_hi = (k1 + 2 * k2 * np.minimum(b, phi)) / phi
        low = np.where(a >= phi, k2, np.where(b > phi, np.minimum(inside_lo, k2), inside_lo))
        high = np.where(a >= phi, k2, np.where(b > phi, np.maximum(inside_hi, k2), inside_hi))
        return low, high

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


@dataclass(frozen=True, slots=True, kw_only=True)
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
    design_margin : float
        The relative margin r ≥ m of eq. (12) the law was designed for [-] (0: eq. (12) itself); what
        :func:`~stablefuzzy.stability.certify` proves unless told otherwise.
    """

    system: FuzzySystem
    input_scale: float
    output_scale: float
    design_margin: float = 0.0

    @property
    def n_inputs(self) -> int:
        """One input: s̄ [rad/s]."""
        return 1

    @property
    def wiring(self) -> Wiring:
        """s̄ = ė + λe (:data:`~.wiring.SURFACE`), normalised by the law."""
        return SURFACE

    @property
    def layer(self) -> float:
        """The first positive input peak × N [rad/s]: where the law's steep part ends."""
        return _first_peak(self.system) * self.input_scale

    def __post_init__(self) -> None:
        if self.system.n_inputs != 1 or self.system.n_outputs != 1:
            raise ParameterError(f"FuzzySMCLaw.system must have one input and one output, got {self.system.name!r}")
        check_positive("FuzzySMCLaw", input_scale=self.input_scale, output_scale=self.output_scale)
        check_nonnegative("FuzzySMCLaw", design_margin=self.design_margin)

    def torque(self, s_bar: ArrayLike) -> NDArray[np.float64]:
        """τ_fsmc(s̄) [N·m] for s̄ [rad/s] of any shape."""
        s = np.asarray(s_bar, dtype=np.float64)
        return self.output_scale * self.system.evaluate(s.reshape(-1, 1) / self.input_scale)[:, 0].reshape(s.shape)


@dataclass(frozen=True, slots=True, kw_only=True)
class FuzzyPDLaw:
    """Fuzzy PD / P(I+D), eq. (13) and Table 1: τ = output_scale·u(x₁, x₂), x₁ + x₂ = ŝ = s̄ / input_scale.

    For the fuzzy PD x₁ = ê̇ = ė/N_s and x₂ = ê = λe/N_s; for the P(I+D) x₁ = ê and x₂ = ê̇ + kᵢ∫ê dt. A
    three-input system (ê, ê̇, kᵢ∫ê) is the 3-input fuzzy PID of "Integral action" (:func:`three_input_law`).

    Attributes
    ----------
    system : FuzzySystem
        Two inputs (normalised, typically [−1, 1] each), one output (normalised torque).
    input_scale : float
        N_s of eq. (13) [rad/s].
    output_scale : float
        Torque per unit of the output [N·m].
    design_margin : float
        The relative margin r ≥ m of eq. (14) the law was designed for [-] (see :class:`FuzzySMCLaw`).
    wiring : Wiring
        Its inputs (:mod:`.wiring`): :data:`~.wiring.PD` (default for two inputs), :data:`~.wiring.PI_D` (the
        P(I+D)) or :data:`~.wiring.PID3` (default for three).
    """

    system: FuzzySystem
    input_scale: float
    output_scale: float
    design_margin: float = 0.0
    wiring: Wiring = None  # type: ignore[assignment]  # None: PD for two inputs, PID3 for three

    def __post_init__(self) -> None:
        if self.system.n_inputs not in (2, 3) or self.system.n_outputs != 1:
            raise ParameterError(
                f"FuzzyPDLaw.system must have two (or three) inputs and one output, got {self.system.name!r}"
            )
        check_positive("FuzzyPDLaw", input_scale=self.input_scale, output_scale=self.output_scale)
        check_nonnegative("FuzzyPDLaw", design_margin=self.design_margin)
        if self.wiring is None:
            object.__setattr__(self, "wiring", PD if self.system.n_inputs == 2 else PID3)
        if self.wiring.n_inputs != self.system.n_inputs or not self.wiring.normalised:
            raise ParameterError(f"FuzzyPDLaw.wiring {self.wiring.name!r} does not fit a system of "
                                 f"{self.system.n_inputs} normalised inputs")

    @property
    def n_inputs(self) -> int:
        """Number of normalised inputs (2: eq. (13); 3: the 3-input fuzzy PID)."""
        return self.system.n_inputs

    @property
    def layer(self) -> float:
        """The first positive input peak × N_s [rad/s] (in s̄ along the diagonal)."""
        return _first_peak(self.system) * self.input_scale

    def torque(self, x: ArrayLike) -> NDArray[np.float64]:
        """τ [N·m] at normalised inputs x (batch, n_inputs) → (batch,)."""
        return self.output_scale * self.system.evaluate(np.atleast_2d(x))[:, 0]

    def with_input_names(self, *names: str) -> FuzzyPDLaw:
        """The same law with its inputs renamed."""
        if len(names) != self.n_inputs:
            raise ParameterError(f"FuzzyPDLaw.with_input_names: need {self.n_inputs} names, got {names!r}")
        inputs = tuple(replace(v, name=n) for v, n in zip(self.system.inputs, names, strict=True))
        return replace(self, system=replace(self.system, inputs=inputs))

    def rewired(self, wiring: Wiring, *names: str) -> FuzzyPDLaw:
        """The same function of other inputs (the P(I+D) feeds (ê, ê̇ + kᵢ∫ê), :data:`~.wiring.PI_D`, to the fuzzy
        PD's function), its inputs renamed to ``names`` if given."""
        law = self.with_input_names(*names) if names else self
        return replace(law, wiring=wiring)


def _first_peak(system: FuzzySystem) -> float:
    return float(sorted(t.mf.peak for t in system.inputs[0].terms if t.mf.peak > 0)[0])


def three_input_law(law: FuzzyPDLaw) -> FuzzyPDLaw:
    """The 3-input fuzzy PID built from a 2-input Table-1 law ("Integral action"): inputs (ê, ê̇, kᵢ∫ê).

    The same input partition three times, the same output, n³ rules: the term of the sum of the three term
    indices (clamped), as Table 1 does for two.
    """
    base = law.system
    inp = base.inputs[0]
    n = inp.n_terms
    if n % 2 == 0 or base.n_inputs != 2:
        raise ParameterError(f"three_input_law: needs a two-input law with an odd number of terms, got {n}")
    c = (n - 1) // 2
    rules = tuple(
        Rule(antecedent=(i, j, k), consequent=(min(max(i + j + k - 2 * c, 0), n - 1),))
        for i in range(n)
        for j in range(n)
        for k in range(n)
    )
    inputs = tuple(replace(inp, name=name) for name in ("e", "edot", "integral"))
    system = FuzzySystem(inputs, base.outputs, rules, name="fuzzy_pid3")
    return FuzzyPDLaw(system=system, input_scale=law.input_scale, output_scale=law.output_scale,
                      design_margin=law.design_margin)
