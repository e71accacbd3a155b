"""The design space of a tuner: a box of numbers in which every point is a valid fuzzy law (issue 26, item 1).

A point x of the box :meth:`DesignSpace.bounds` decodes (:meth:`DesignSpace.decode`) into

- the positive input peaks 0 < p₁ < … < p_h = 1 on [−1, 1] (mirrored: the partition is odd), from h
  log-increments θᵢ ∈ [−w, w]: pₖ = Σ_{j≤k} e^{θⱼ} / Σⱼ e^{θⱼ};
- the positive output centres 0 < c₁ < … < c_h = 1 likewise (odd output, centre 0 at 0);
- for the fuzzy PD / P(I+D), the input scale as a log-ratio to the reference N₀ = Φ/p₁ (eq. (13)'s N_s, so that
  the Z → PS transition of ŝ spans the SMC's boundary layer): N_s = N₀ e^ν, ν ∈ [−log r, log r] [rad/s]; the
  fuzzy SMC keeps N = the envelope's |s̄| range (its eq. (12) certificate covers exactly that);
- the output scale as a log-headroom over the least one that meets the margin on a dense grid:
  G = G_req e^κ, κ ∈ [0, log k] [N·m] (:mod:`.objective` computes G_req; the certificate then proves or lifts).

Increasing peaks and centres, oddness and positive scales hold by construction: a candidate can fail a
certificate, never be malformed. The map is many-to-one only through the common shift of the log-increments
(normalised away); :meth:`DesignSpace.encode` returns the representative with zero mean.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError

__all__ = ["TUNABLE_LAWS", "Candidate", "DesignSpace"]

#: The laws a tuner can tune (the fuzzy SMC of eq. (12), the Table-1 fuzzy PD and P(I+D) of eq. (14)).
TUNABLE_LAWS = ("fsmc", "fpd", "fpid")


@dataclass(frozen=True, slots=True)
class Candidate:
    """A decoded point of a :class:`DesignSpace` (module docstring).

    Attributes
    ----------
    input_peaks, output_centres : numpy.ndarray
        (h,) positive, strictly increasing, the last 1.0 [-].
    input_scale_ratio : float
        N_s / N₀ (1.0 for the fuzzy SMC) [-].
    headroom : float
        G / G_req ≥ 1 [-].
    """

    input_peaks: NDArray[np.float64]
    output_centres: NDArray[np.float64]
    input_scale_ratio: float
    headroom: float


def _cumulative(theta: NDArray[np.float64]) -> NDArray[np.float64]:
    c = np.cumsum(np.exp(theta - theta.max()))
    out = c / c[-1]
    out[-1] = 1.0
    return out


def _increments(values: ArrayLike, what: str) -> NDArray[np.float64]:
    v = np.asarray(values, dtype=np.float64).ravel()
    inc = np.diff(np.concatenate(([0.0], v)))
    if v.size < 1 or not np.all(np.isfinite(v)) or np.any(inc <= 0.0) or v[-1] != 1.0:
        raise ParameterError(f"DesignSpace.encode: {what} must increase strictly from > 0 to 1.0, got {v.tolist()}")
    theta = np.log(inc)
    return theta - theta.mean()


@dataclass(frozen=True, slots=True, kw_only=True)
class DesignSpace:
    """The box a tuner searches for one law (module docstring).

    Attributes
    ----------
    law : str
        One of :data:`TUNABLE_LAWS`.
    n_terms : int
        Odd number of terms per variable (9: NVL … PVL).
    increment_width : float
        w: each log-increment in [−w, w] [-] (w = 2: neighbouring gaps differ by up to e⁴ ≈ 55×; the default
        designs lie inside).
    input_scale_range : float
        r > 1: N_s / N₀ in [1/r, r] (fuzzy PD / P(I+D) only) [-].
    headroom_max : float
        k > 1: G / G_req in [1, k] [-].
    """

    law: str
    n_terms: int = 9
    increment_width: float = 2.0
    input_scale_range: float = 2.0
    headroom_max: float = 1.5

    def __post_init__(self) -> None:
        if self.law not in TUNABLE_LAWS:
            raise ParameterError(f"DesignSpace.law = {self.law!r}: not one of {', '.join(TUNABLE_LAWS)}")
        if self.n_terms < 3 or self.n_terms % 2 == 0:
            raise ParameterError(f"DesignSpace.n_terms = {self.n_terms!r}: must be odd and ≥ 3")
        for name in ("increment_width", "input_scale_range", "headroom_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > (0.0 if name == "increment_width" else 1.0)):
                raise ParameterError(f"DesignSpace.{name} = {v!r}: must be finite and > "
                                     f"{0 if name == 'increment_width' else 1}")

    @property
    def half(self) -> int:
        """h = (n − 1)/2: positive terms per variable."""
        return self.n_terms // 2

    @property
    def scaled_input(self) -> bool:
        """Whether the input scale is tuned (the two-input laws)."""
        return self.law != "fsmc"

    @property
    def names(self) -> tuple[str, ...]:
        """What each coordinate of x is."""
        h = self.half
        scale = ("log N_s/N0",) if self.scaled_input else ()
        return (*(f"input increment {k + 1}" for k in range(h)), *(f"output increment {k + 1}" for k in range(h)),
                *scale, "log G/G_req")

    @property
    def dimension(self) -> int:
        """Number of coordinates."""
        return len(self.names)

    def bounds(self) -> list[tuple[float, float]]:
        """The box, one (low, high) per coordinate of :attr:`names`."""
        w = self.increment_width
        scale = [(-math.log(self.input_scale_range), math.log(self.input_scale_range))] if self.scaled_input else []
        return [(-w, w)] * (2 * self.half) + scale + [(0.0, math.log(self.headroom_max))]

    def decode(self, x: ArrayLike) -> Candidate:
        """The law's numbers at x (raises ParameterError outside the box)."""
        v = np.asarray(x, dtype=np.float64).ravel()
        box = np.asarray(self.bounds())
        if v.shape != (self.dimension,) or not np.all(np.isfinite(v)):
            raise ParameterError(f"DesignSpace.decode: x must be {self.dimension} finite numbers, got {v.tolist()}")
        if np.any(v < box[:, 0] - 1e-12) or np.any(v > box[:, 1] + 1e-12):
            k = int(np.argmax((v < box[:, 0] - 1e-12) | (v > box[:, 1] + 1e-12)))
            raise ParameterError(f"DesignSpace.decode: {self.names[k]} = {v[k]!r} outside {tuple(box[k])}")
        v = np.clip(v, box[:, 0], box[:, 1])
        h = self.half
        ratio = math.exp(v[2 * h]) if self.scaled_input else 1.0
        return Candidate(_cumulative(v[:h]), _cumulative(v[h:2 * h]), ratio, math.exp(v[-1]))

    def encode(self, candidate: Candidate) -> NDArray[np.float64]:
        """The x of a candidate (zero-mean log-increments); ParameterError if it lies outside the box."""
        scale = [math.log(candidate.input_scale_ratio)] if self.scaled_input else []
        x = np.concatenate((_increments(candidate.input_peaks, "input_peaks"),
                            _increments(candidate.output_centres, "output_centres"),
                            scale, [math.log(candidate.headroom)]))
        self.decode(x)  # inside the box, or the coordinate is named
        return x
