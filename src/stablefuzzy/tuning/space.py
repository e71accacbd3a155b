"""The design space of a tuner: a box of numbers in which every point is a valid fuzzy law (issue 26, item 1).

A point x of the box :meth:`DesignSpace.bounds` decodes (:meth:`DesignSpace.decode`) into

- the positive input peaks 0 < p₁ < … < p_h = 1 on [−1, 1] (mirrored: the partition is odd), from h
  log-increments: pₖ = Σ_{j≤k} e^{θⱼ} / Σⱼ e^{θⱼ}, θ = ρ_in + x_in with x_in ∈ [−w_in, w_in]^h;
- the positive output centres 0 < c₁ < … < c_h = 1 likewise (odd output, centre 0 at 0), θ = ρ_out + x_out,
  x_out ∈ [−w_out, w_out]^h;
- for the fuzzy PD / P(I+D), eq. (13)'s input scale as a log-ratio to a reference N₀ (the reference design's):
  N_s = N₀ e^ν, ν ∈ [log r₀, log r₁] [rad/s], by default r ∈ [0.8, 1.5]. Theorem S needs the law's inputs
  unclipped on its region (rows |xᵢ| ≤ 1): in a first fuzzy PD search over [1/2, 2] (300 candidates,
  docs/tuning.md) every candidate better than the default was ``undecided``, 11 of the 12 with N_s between 0.51
  and 0.96 N₀. The fuzzy SMC keeps N = the envelope's |s̄| range (its eq. (12) certificate covers exactly that);
- the output scale as a log-headroom over the least one that meets the margin on a dense grid:
  G = G_req e^κ, κ ∈ [0, log k] [N·m], by default k = 1.5 (:mod:`.objective` computes G_req; the certificate
  then proves or lifts).

ρ_in, ρ_out are the log-increments of a reference design (:meth:`DesignSpace.around` — the hand design, so that
x = 0 *is* it); without one, 0 (uniform peaks and centres). Centring matters: the certifiable laws are a thin set
(the fuzzy torque must dominate the SMC everywhere while, near the layer, leaving the servo voltage to spare), and
in a first fuzzy P(I+D) search with free centres 38 of 40 candidates already failed the voltage filter; with
shape offsets of ±0.3 around the fuzzy PD's hand design, 55 of 80 were still ``undecided`` under Theorem S and
none but the hand design certified, while with the shape held (scales only) 16 of 30 certified. Hence the default
offsets of ±0.1: the shapes move a little, the scales carry the trade-off.

Increasing peaks and centres, oddness and positive scales hold by construction: a candidate can fail a
certificate, never be malformed. The map is many-to-one only through the common shift of each group of
log-increments (normalised away); :meth:`DesignSpace.encode` returns the representative with zero-mean offsets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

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


def log_increments(values: ArrayLike, what: str) -> NDArray[np.float64]:
    """Zero-mean log-increments of positive values increasing to 1.0 (the inverse of the decoding's cumsum)."""
    v = np.asarray(values, dtype=np.float64).ravel()
    inc = np.diff(np.concatenate(([0.0], v)))
    if v.size < 1 or not np.all(np.isfinite(v)) or np.any(inc <= 0.0) or v[-1] != 1.0:
        raise ParameterError(f"DesignSpace: {what} must increase strictly from > 0 to 1.0, got {v.tolist()}")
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
    input_width, output_width : float
        w_in, w_out: each log-increment offset in [−w, w] [-] (w = 0.1: a gap up to e^0.2 ≈ 1.22× larger or
        smaller than the reference's, relative to the others).
    input_scale_range : (float, float)
        (r₀, r₁), 0 < r₀ < r₁: N_s / N₀ in [r₀, r₁] (fuzzy PD / P(I+D) only) [-].
    headroom_max : float
        k > 1: G / G_req in [1, k] [-].
    input_reference, output_reference : tuple of float
        ρ_in, ρ_out: the reference design's log-increments (h each; empty: zeros).
    """

    law: str
    n_terms: int = 9
    input_width: float = 0.1
    output_width: float = 0.1
    input_scale_range: tuple[float, float] = (0.8, 1.5)
    headroom_max: float = 1.5
    input_reference: tuple[float, ...] = ()
    output_reference: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.law not in TUNABLE_LAWS:
            raise ParameterError(f"DesignSpace.law = {self.law!r}: not one of {', '.join(TUNABLE_LAWS)}")
        if self.n_terms < 3 or self.n_terms % 2 == 0:
            raise ParameterError(f"DesignSpace.n_terms = {self.n_terms!r}: must be odd and ≥ 3")
        for name, floor in (("input_width", 0.0), ("output_width", 0.0), ("headroom_max", 1.0)):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > floor):
                raise ParameterError(f"DesignSpace.{name} = {v!r}: must be finite and > {floor:g}")
        lo, hi = self.input_scale_range
        if not (math.isfinite(hi) and 0.0 < lo < hi):
            raise ParameterError(f"DesignSpace.input_scale_range = {self.input_scale_range!r}: need 0 < low < high")
        for name in ("input_reference", "output_reference"):
            ref = getattr(self, name)
            if ref and (len(ref) != self.half or not all(math.isfinite(v) for v in ref)):
                raise ParameterError(f"DesignSpace.{name}: need {self.half} finite log-increments, got {ref!r}")

    @classmethod
    def around(cls, law_name: str, law: Any, **options: Any) -> DesignSpace:
        """The space centred on a law (its peaks and centres at x's shape offsets 0), e.g. the hand design."""
        from stablefuzzy.synthesis import input_peaks, output_centres

        return cls(law=law_name, n_terms=law.system.inputs[0].n_terms,
                   input_reference=tuple(log_increments(input_peaks(law), "input_peaks").tolist()),
                   output_reference=tuple(log_increments(output_centres(law), "output_centres").tolist()), **options)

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
        lo, hi = self.input_scale_range
        scale = [(math.log(lo), math.log(hi))] if self.scaled_input else []
        return ([(-self.input_width, self.input_width)] * self.half + [(-self.output_width, self.output_width)]
                * self.half + scale + [(0.0, math.log(self.headroom_max))])

    def _reference(self, name: str) -> NDArray[np.float64]:
        ref = getattr(self, name)
        return np.asarray(ref, dtype=np.float64) if ref else np.zeros(self.half)

    def decode(self, x: ArrayLike) -> Candidate:
        """The law's numbers at x (raises ParameterError outside the box)."""
        v = np.asarray(x, dtype=np.float64).ravel()
        box = np.asarray(self.bounds())
        if v.shape != (self.dimension,) or not np.all(np.isfinite(v)):
            raise ParameterError(f"DesignSpace.decode: x must be {self.dimension} finite numbers, got {v.tolist()}")
        outside = (v < box[:, 0] - 1e-12) | (v > box[:, 1] + 1e-12)
        if np.any(outside):
            k = int(np.argmax(outside))
            raise ParameterError(f"DesignSpace.decode: {self.names[k]} = {v[k]!r} outside {tuple(box[k])}")
        v = np.clip(v, box[:, 0], box[:, 1])
        h = self.half
        ratio = math.exp(v[2 * h]) if self.scaled_input else 1.0
        return Candidate(_cumulative(self._reference("input_reference") + v[:h]),
                         _cumulative(self._reference("output_reference") + v[h:2 * h]), ratio, math.exp(v[-1]))

    def encode(self, candidate: Candidate) -> NDArray[np.float64]:
        """The x of a candidate (zero-mean offsets from the references); ParameterError if it lies outside the box."""
        offsets = []
        for values, name in ((candidate.input_peaks, "input"), (candidate.output_centres, "output")):
            d = log_increments(values, f"{name} values") - self._reference(f"{name}_reference")
            offsets.append(d - d.mean())
        scale = [math.log(candidate.input_scale_ratio)] if self.scaled_input else []
        x = np.concatenate((*offsets, scale, [math.log(candidate.headroom)]))
        self.decode(x)  # inside the box, or the coordinate is named
        return x
