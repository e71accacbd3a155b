"""A law that is not in the package, written against the public protocol only (issue 24: a new law in ≤ 3 files).

τ(s̄) = clip(k·s̄, −τ_max, τ_max): a saturated linear law of the surface. It states what every consumer reads
(:class:`stablefuzzy.controllers.SteerLaw`, :class:`stablefuzzy.controllers.ClosedFormLaw`): its inputs
(``wiring``), its layer, its sector, its C form. Nothing in ``src/`` knows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.controllers import SURFACE, Wiring


@dataclass(frozen=True, slots=True, kw_only=True)
class SaturatedLinearLaw:
    """τ = clip(gain·s̄, ±torque_max) [N·m]; gain [N·m·s/rad], torque_max [N·m]."""

    gain: float
    torque_max: float

    @property
    def n_inputs(self) -> int:
        return 1

    @property
    def input_scale(self) -> float:
        return math.inf

    @property
    def layer(self) -> float:
        return self.torque_max / self.gain

    @property
    def wiring(self) -> Wiring:
        return SURFACE

    @property
    def system(self) -> None:
        return None

    @property
    def origin_slope(self) -> float:
        return self.gain

    def torque(self, x: ArrayLike) -> NDArray[np.float64]:
        return np.clip(self.gain * np.asarray(x, dtype=np.float64), -self.torque_max, self.torque_max)

    def secant(self, s_max: float) -> tuple[float, float]:
        return min(self.gain, self.torque_max / s_max), self.gain

    def c_code(self) -> tuple[str, dict[str, float], str]:
        return ("sf_clip(P->gain * s_bar, -P->torque_max, P->torque_max)",
                {"gain": self.gain, "torque_max": self.torque_max},
                f"saturated linear law: tau = clip(k s_bar, +-{self.torque_max!r}) [N m], k = {self.gain!r} N m s/rad")
