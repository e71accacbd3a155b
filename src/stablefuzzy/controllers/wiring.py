"""How a law's inputs are built from the steer error: one frozen statement per input arrangement.

A steer law (:mod:`.laws`) maps its inputs to a torque; which inputs it sees is its *wiring*. Each input is
a sum of terms, in this order of evaluation, of

- ``surface``: s̄ = ė + λe [rad/s] (eq. (10)), not normalised (the one-input laws normalise it themselves);
- ``e``: ê = λe/N [-] (eq. (13));
- ``edot``: ê̇ = ė/N [-] (eq. (13));
- ``integral``: kᵢ I [-], I = ∫ê dt the controller's integral state (the P(I+D)'s and the fuzzy PID's),

with e = γ_d − γ [rad], ė = ω_d − ω [rad/s], λ [1/s], N the law's ``input_scale`` [rad/s] and kᵢ [1/s]. The
same statement gives the law's inputs in the simulation (:meth:`Wiring.values`), the output rows of the
sampled-data certificate (:meth:`Wiring.rows`, as rows of the discrete loop's state), the region's constraints
in physical units (:meth:`Wiring.coefficients`) and the C lines of the export (:meth:`Wiring.c_lines`), so
that the four cannot disagree. The arrangements of the paper:

- :data:`SURFACE` — s̄, the SMC and the fuzzy SMC (eq. (9)–(11));
- :data:`PD` — (ê̇, ê), the fuzzy PD of eq. (13) and Table 1;
- :data:`PI_D` — (ê, ê̇ + kᵢI), the fuzzy P(I+D) (the same table on the redefined surface);
- :data:`PID3` — (ê, ê̇, kᵢI), the 3-input fuzzy PID of "Integral action".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["PD", "PID3", "PI_D", "SURFACE", "TERMS", "Input", "Wiring"]

#: The terms an input can be a sum of (module docstring).
TERMS = ("surface", "e", "edot", "integral")

_C_TERMS = {"surface": "(de + P->lambda * e)", "e": "P->lambda * e / P->input_scale",
            "edot": "de / P->input_scale", "integral": "P->integral_gain * s->steer_integral"}


@dataclass(frozen=True, slots=True)
class Input:
    """One input of a law: the sum of ``terms`` (of :data:`TERMS`), named ``name``, described by ``text``."""

    name: str
    terms: tuple[str, ...]
    text: str

    def __post_init__(self) -> None:
        if not self.terms or any(t not in TERMS for t in self.terms) or len(set(self.terms)) != len(self.terms):
            raise ValueError(f"Input {self.name!r}: terms must be distinct names of {TERMS}, got {self.terms!r}")


@dataclass(frozen=True, slots=True)
class Wiring:
    """An input arrangement (module docstring): the law's inputs, in the law's order.

    Attributes
    ----------
    name : str
        Identifier (``surface``, ``pd``, ``pi_d``, ``pid3``).
    inputs : tuple of Input
        The inputs, in the order the law takes them.
    """

    name: str
    inputs: tuple[Input, ...]

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def integral(self) -> bool:
        """Whether an input uses the integral state (the controller then needs kᵢ > 0)."""
        return any("integral" in i.terms for i in self.inputs)

    @property
    def normalised(self) -> bool:
        """Whether the inputs are normalised by N here (else the law normalises s̄ itself)."""
        return not any("surface" in i.terms for i in self.inputs)

    def values(self, e: NDArray[np.float64], de: NDArray[np.float64], integral: NDArray[np.float64], *,
               lambda_: float, scale: float, integral_gain: float) -> NDArray[np.float64]:
        """The inputs at errors e [rad], ė [rad/s] and integral I (batch,): (batch,) for one input, else
        (batch, n_inputs)."""
        term = {"surface": lambda: de + lambda_ * e, "e": lambda: lambda_ * e / scale, "edot": lambda: de / scale,
                "integral": lambda: integral_gain * integral}
        cols = [_sum(term, i.terms) for i in self.inputs]
        return cols[0] if len(cols) == 1 else np.stack(cols, axis=1)

    def rows(self, row: Callable[[str], NDArray[np.float64]], surface: NDArray[np.float64], *, lambda_: float,
             scale: float, integral_gain: float) -> list[NDArray[np.float64]]:
        """Each input as a row of a linear model's state: ``row(name)`` picks the state ``e``, ``edot`` or ``z``
        (the integral), ``surface`` is the model's s̄ row."""
        term = {"surface": lambda: surface, "e": lambda: row("e") * lambda_ / scale,
                "edot": lambda: row("edot") / scale, "integral": lambda: row("z") * integral_gain}
        return [_sum(term, i.terms) for i in self.inputs]

    def coefficients(self, *, lambda_: float, integral_gain: float) -> list[dict[str, float]]:
        """Each input × N as physical coefficients {e [1/s], edot [-], integral_e [1/s²] (of ∫e dt)}: input·N =
        Σ c·x (I = ∫ê dt = λ∫e dt / N)."""
        out = []
        for i in self.inputs:
            c = {"e": 0.0, "edot": 0.0, "integral_e": 0.0}
            for t in i.terms:
                if t in ("surface", "e"):
                    c["e"] += lambda_
                if t in ("surface", "edot"):
                    c["edot"] += 1.0
                if t == "integral":
                    c["integral_e"] += integral_gain * lambda_
            out.append(c)
        return out

    def c_lines(self, array: str = "x", *, normalise_surface: bool = False) -> str:
        """C statements setting ``array[j]`` to input j from ``e``, ``de``, ``P`` and ``s`` (the export's names);
        ``normalise_surface`` divides s̄ by ``P->input_scale`` (what a fuzzy law of s̄ does inside its torque)."""
        terms = dict(_C_TERMS)
        if normalise_surface:
            terms["surface"] += " / P->input_scale"
        return "".join(f"        {array}[{j}] = {' + '.join(terms[t] for t in i.terms)}; /* {i.name} */\n"
                       for j, i in enumerate(self.inputs))


def _sum(term: dict[str, Callable[[], NDArray[np.float64]]], names: tuple[str, ...]) -> NDArray[np.float64]:
    out = term[names[0]]()
    for name in names[1:]:
        out = out + term[name]()
    return out


SURFACE = Wiring("surface", (Input("s_bar", ("surface",), "s̄ = ė + λe"),))
PD = Wiring("pd", (Input("edot_hat", ("edot",), "ê̇ = ė/N_s"), Input("e_hat", ("e",), "ê = λe/N_s")))
PI_D = Wiring("pi_d", (Input("e_hat", ("e",), "ê = λe/N_s"),
                       Input("edot_plus_integral", ("edot", "integral"), "ê̇ + kᵢ∫ê")))
PID3 = Wiring("pid3", (Input("e_hat", ("e",), "ê = λe/N_s"), Input("edot_hat", ("edot",), "ê̇ = ė/N_s"),
                       Input("integral", ("integral",), "kᵢ∫ê")))
