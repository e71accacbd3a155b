"""The whole parameter box, not only its vertices: the multilinear hull of the loop and a sound remainder.

Theorem S (:mod:`.sampled`) is checked at plant points. Its matrices — the exact ZOH of the steer axis, the
rows between samples, the disturbance's columns — are not multilinear in the plant's parameters, so a proof at
the vertices of the box says nothing between them. This module gives what carries a proof at the vertices of a
(sub-)box to every point of it.

**Coordinates.** q = (u = 1/Mω, η, Kt, R, c) [1/(kg·m²), -, N·m/A, Ω, N·m·s/rad]. The continuous matrix of
y = (e, ė, i, τ_h, ė_h) (:attr:`~stablefuzzy.stability.axis.SampledLoop.augmented`) and the disturbance's column
E are then *multilinear* in q (affine in each coordinate): F[ė, ė] = −c u, F[ė, i] = −η n Kt u,
F[i, ė] = (Kb n/Kt) Kt / L (Kb moves with Kt), F[i, i] = −R/L, E[ė] = u; the rest is the nominal inverse's.

**Lemma H (the hull).** Let f be C² on the box Q = Π[lᵢ, lᵢ + hᵢ] and I f its multilinear interpolant from the
2ᵈ vertices. Then I f(q) = Σ_v λ_v(q) f(v) with λ_v ≥ 0, Σ λ_v = 1, and, entrywise,

    |f(q) − I f(q)| ≤ Σᵢ hᵢ²/8 · sup_Q |∂ᵢ² f|.

*Proof.* I = I₁ ∘ … ∘ I_d (linear interpolation along each axis), so f − I f = Σᵢ I₁⋯I_{i−1}(f − Iᵢ f); each
I_j is positive with sup-norm 1, and the 1-D error is f''(ξ)(x − a)(b − x)/2 ≤ h²/8 sup |f''|. ∎

So every matrix M(q) of the loop is a convex combination of its vertex values plus a remainder bounded
entrywise by :class:`Remainder`; what is convex in M (the S-procedure LMI, a norm of a row) holds on the box
once it holds at the vertices with room for the remainder (:mod:`.lmi_box`).

**The second derivatives, soundly.** Along axis i, F(q + s eᵢ) = F + s Fᵢ exactly (F affine in qᵢ), and the
exponential of the block-Toeplitz matrix [[X, X₁, 0], [0, X, X₁], [0, 0, X]] (X = F t, X₁ = Fᵢ t) holds in its
first block row the Taylor coefficients of e^{(F + s Fᵢ)t} in s: e^{Ft}, ∂ᵢ e^{Ft} and ½ ∂ᵢ² e^{Ft} (the algebra of
truncated power series in s, where exp acts by its series). X and X₁ are python-flint ``arb`` balls over the whole
(sub-)box and, for the flow between samples, over t ∈ [0, Ts]: the exponential of the ball matrix encloses the
coefficients at every point of them. Products with the rows r(q) and E(q), affine in qᵢ too, follow by the
product rule of the series. The state is balanced by powers of 2 first (an exact similarity), which keeps the
ball exponential tight (‖F‖Ts ≈ 27 unbalanced: Kb n/L ≈ 2.7·10³ 1/s).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import matrix_balance

from stablefuzzy.stability.axis import CUR, EDOT, AxisParams

__all__ = ["COORDINATES", "AxisFamily", "ParamBox", "Remainder", "remainder"]

#: The box's coordinates, in which the axis's matrices are multilinear (module docstring).
COORDINATES = ("inverse_inertia", "efficiency", "torque_constant", "resistance", "damping")
_U = 0  # the coordinate 1/Mω
_T_PIECES = 8  # [0, Ts] as 8 balls for the flow between samples: a tighter enclosure than one ball


@dataclass(frozen=True, slots=True)
class ParamBox:
    """A (sub-)box of q = (1/Mω, η, Kt, R, c) (module docstring): ``lo`` and ``hi`` (5,), SI units."""

    lo: tuple[float, ...]
    hi: tuple[float, ...]

    @property
    def widths(self) -> NDArray[np.float64]:
        return np.asarray(self.hi) - np.asarray(self.lo)

    def vertices(self) -> list[tuple[float, ...]]:
        """The 2⁵ corners (each coordinate at its low or high end)."""
        return [tuple(c) for c in itertools.product(*zip(self.lo, self.hi, strict=True))]

    def split(self, axis: int) -> tuple[ParamBox, ParamBox]:
        """The two halves along ``axis``."""
        mid = 0.5 * (self.lo[axis] + self.hi[axis])
        hi_a = list(self.hi)
        lo_b = list(self.lo)
        hi_a[axis] = lo_b[axis] = mid
        return ParamBox(self.lo, tuple(hi_a)), ParamBox(tuple(lo_b), self.hi)

    def describe(self) -> dict[str, list[float]]:
        """The box in physical units (Mω [kg·m²] instead of its inverse)."""
        out = {name: [float(lo), float(hi)] for name, lo, hi in zip(COORDINATES, self.lo, self.hi, strict=True)}
        del out["inverse_inertia"]
        return {"steer_inertia": [1.0 / float(self.hi[_U]), 1.0 / float(self.lo[_U])], **out}


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisFamily:
    """The axes of the box: what is fixed (the nominal inverse, L, the gear, Kb's ratio to Kt) and q."""

    nominal: AxisParams
    gear_ratio: float  # n
    back_emf_per_torque_constant: float  # Kb n / Kt [V·s/rad per N·m/A]

    def axis(self, q: tuple[float, ...]) -> AxisParams:
        """The plant point q (module docstring)."""
        u, eta, kt, r, c = q
        return dataclasses.replace(self.nominal, inertia=1.0 / u, torque_per_amp=eta * self.gear_ratio * kt,
                                   resistance=r, damping=c, back_emf=self.back_emf_per_torque_constant * kt)

    def box(self, labels: list[dict[str, Any]]) -> ParamBox:
        """The box spanned by plant-point labels (:func:`~stablefuzzy.stability.sampled.axis_vertices`)."""
        cols = {"inverse_inertia": [1.0 / lab["steer_inertia"] for lab in labels],
                "efficiency": [lab["efficiency"] for lab in labels],
                "torque_constant": [lab["torque_constant"] for lab in labels],
                "resistance": [lab["resistance"] for lab in labels], "damping": [lab["damping"] for lab in labels]}
        return ParamBox(tuple(float(min(cols[n])) for n in COORDINATES),
                        tuple(float(max(cols[n])) for n in COORDINATES))


@dataclass(frozen=True, slots=True)
class Remainder:
    """Entrywise bounds over a box of what its vertices' hull misses (Lemma H), and sup |·| of the inputs.

    Attributes
    ----------
    sample : ndarray (5, 5)
        Of e^{F(q) Ts} (the ZOH: the loop's A and B are sums of its entries).
    flow : ndarray (3, 5)
        Of r_f(q) e^{F(q) t} for every t in [0, Ts], the rows between samples (ė, i, the limiter's).
    column : ndarray (5,)
        Of e^{F(q) t} E(q), every t in [0, Ts] (the disturbance's sub-interval columns).
    kernel : ndarray (3,)
        Of r_f(q) e^{F(q) t} E(q), every t (the rows' disturbance kernels).
    f_abs : ndarray (5, 5)
        sup |F(q)| over the box.
    r_abs : ndarray (3, 5)
        sup |r_f(q)|.
    column_slope : ndarray (5,)
        sup |F(q) e^{F(q) t} E(q)| over the box and t (what the sub-interval means of w can miss).
    sample_axes : ndarray (5, 5, 5)
        ``sample`` by axis (their sum is ``sample``): where to split a box that fails.
    """

    sample: NDArray[np.float64]
    flow: NDArray[np.float64]
    column: NDArray[np.float64]
    kernel: NDArray[np.float64]
    f_abs: NDArray[np.float64]
    r_abs: NDArray[np.float64]
    column_slope: NDArray[np.float64]
    sample_axes: NDArray[np.float64]


def _arb() -> tuple[Any, Any]:
    from flint import arb, arb_mat  # deferred: only the whole-box certificate needs ball arithmetic

    return arb, arb_mat


def _upper(x: Any) -> float:
    """A float ≥ |x| for an arb ball x."""
    return float(np.nextafter(float(x.abs_upper()), np.inf))


def _matrices(fam: AxisFamily, q: list[Any], current_loop_bandwidth: float) -> tuple[Any, ...]:
    """F(q), E(q), the family rows r(q) and their derivatives along each axis, as object arrays of arb."""
    arb, _ = _arb()
    ax = fam.nominal
    u, eta, kt, r, c = q
    n, kbk, ell = fam.gear_ratio, fam.back_emf_per_torque_constant, ax.inductance
    zero = arb(0)

    def mat(entries: dict[tuple[int, int], Any]) -> NDArray[Any]:
        m = np.full((5, 5), zero, dtype=object)
        for (i, j), v in entries.items():
            m[i, j] = v
        return m

    f = mat({(0, 1): arb(1), (EDOT, EDOT): -c * u, (EDOT, CUR): -eta * n * kt * u, (CUR, EDOT): kbk * kt / ell,
             (CUR, CUR): -r / ell, (CUR, 3): arb(ax.inverse_gain) / ell, (CUR, 4): -arb(ax.compensated_back_emf) / ell})
    df = [mat({(EDOT, EDOT): -c, (EDOT, CUR): -eta * n * kt}), mat({(EDOT, CUR): -n * kt * u}),
          mat({(EDOT, CUR): -eta * n * u, (CUR, EDOT): kbk / ell}), mat({(CUR, CUR): -1 / arb(ell)}),
          mat({(EDOT, EDOT): -u})]
    e = np.full(5, zero, dtype=object)
    e[EDOT] = u
    de = [np.full(5, zero, dtype=object) for _ in range(5)]
    de[_U][EDOT] = arb(1)
    rows = np.full((3, 5), zero, dtype=object)
    rows[0, EDOT] = rows[1, CUR] = arb(1)
    rows[2] = f[CUR] / current_loop_bandwidth
    rows[2, CUR] += 1
    drows = [np.full((3, 5), zero, dtype=object) for _ in range(5)]
    for i in range(5):
        drows[i][2] = df[i][CUR] / current_loop_bandwidth
    return f, df, e, de, rows, drows


def _series(x: NDArray[Any], x1: NDArray[Any], scale: NDArray[np.float64]) -> list[NDArray[Any]]:
    """e^X, ∂e^X, ½∂²e^X (object arrays of arb) from exp of the block-Toeplitz matrix, in the balanced state."""
    _, arb_mat = _arb()
    big = [[0] * 15 for _ in range(15)]
    for blk in range(3):
        for i in range(5):
            for j in range(5):
                big[5 * blk + i][5 * blk + j] = x[i, j] * (1 / scale[i]) * scale[j]
                if blk < 2:
                    big[5 * blk + i][5 * blk + 5 + j] = x1[i, j] * (1 / scale[i]) * scale[j]
    ex = arb_mat(big).exp()
    out = []
    for blk in range(3):
        m = np.empty((5, 5), dtype=object)
        for i in range(5):
            for j in range(5):
                m[i, j] = ex[i, 5 * blk + j] * scale[i] * (1 / scale[j])
        out.append(m)
    return out


def remainder(fam: AxisFamily, box: ParamBox, *, period: float, current_loop_bandwidth: float) -> Remainder:
    """The bounds of :class:`Remainder` over ``box`` (Lemma H; ball arithmetic, module docstring)."""
    arb, _ = _arb()
    q = [arb(lo).union(arb(hi)) for lo, hi in zip(box.lo, box.hi, strict=True)]
    f, df, e, de, rows, drows = _matrices(fam, q, current_loop_bandwidth)
    mid = np.array([[float(v.mid()) for v in row] for row in f])
    _, (scale, _) = matrix_balance(mid, permute=False, separate=True)  # powers of 2: an exact similarity
    pieces = [arb((j + 0.5) * period / _T_PIECES, 0.5 * period / _T_PIECES) for j in range(_T_PIECES)]  # [0, Ts]
    h2 = box.widths**2 / 4.0  # hᵢ²/8 · 2: the coefficient is ½∂ᵢ²
    sample = np.zeros((5, 5, 5))
    flow = np.zeros((3, 5))
    column = np.zeros(5)
    kernel = np.zeros(3)
    slope = np.zeros(5)
    ups = np.vectorize(_upper, otypes=[float])
    for i in range(5):
        sample[i] = h2[i] * ups(_series(f * arb(period), df[i] * arb(period), scale)[2])
        top = [np.zeros((3, 5)), np.zeros(5), np.zeros(3)]
        for t in pieces:
            g0, g1, g2 = _series(f * t, df[i] * t, scale)
            top[0] = np.maximum(top[0], ups(rows @ g2 + drows[i] @ g1))
            top[1] = np.maximum(top[1], ups(g2 @ e + g1 @ de[i]))
            top[2] = np.maximum(top[2], ups(rows @ (g2 @ e + g1 @ de[i]) + drows[i] @ (g1 @ e + g0 @ de[i])))
            if i == 0:
                slope = np.maximum(slope, ups(f @ (g0 @ e)))
        flow += h2[i] * top[0]
        column += h2[i] * top[1]
        kernel += h2[i] * top[2]
    return Remainder(sample=sample.sum(axis=0), sample_axes=sample, flow=flow, column=column, kernel=kernel,
                     f_abs=ups(f), r_abs=ups(rows), column_slope=slope)
