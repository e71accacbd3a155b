"""The steer inertia's shape h(γ) = Mω(γ)/Mω as the simulated plant evaluates it (issue 25, eq. (1)).

The steering linkage (:mod:`stablefuzzy.plant.linkage`) gives the steer inertia reflected to the mean road-wheel
angle γ as Mω(γ) = J_c + J_w g(γ), g = δ_L'² + δ_R'² (g(0) = 2). With the vehicle's ``steer_inertia`` Mω = Mω(0)
and ``steer_wheel_share`` σ = 2 J_w / Mω(0) this is

    Mω(γ) = Mω h(γ),      h(γ) = 1 + σ (g(γ) − 2)/2,      dMω/dγ = Mω h'(γ),

so Ω of eq. (2) keeps its entry Mω and its column becomes h(γ) ω̇ + ½ h'(γ) ω² (the Christoffel term
Γ_γγγ ω² = ½ dMω/dγ ω²). σ and the geometry are structural (never perturbed by the uncertainty box).

**What runs.** The four-bar's Newton solve at every right-hand side would cost several times the rest of the
dynamics, so the compiled plant evaluates the piecewise cubic Hermite interpolant H of the linkage's exact h and
h' at :data:`SHAPE_INTERVALS` + 1 equally spaced nodes on [0, γ_lim] (γ_lim = ``steer_angle_limit``), even in γ,
continued beyond γ_lim by its tangent line (C¹; a real linkage meets its stops there). The plant uses H and its
exact derivative H' together, so the energy balance and the regressor identity of eq. (2) hold exactly for the
plant that runs; H differs from the linkage's h by < 1e-9 on [0, γ_lim] (a test measures it against the
four-bar). :func:`shape_bounds` bounds H itself — exactly per piece (H is a cubic and H' a quadratic on each),
padded for the float evaluation — and a test checks them against the linkage's ball-arithmetic bounds.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numba as nb
import numpy as np
from numpy.typing import NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.linkage import SteerLinkage
from stablefuzzy.plant.params import (
    LINKAGE_COLUMNS,
    P_STEER_LIMIT,
    P_WHEEL_SHARE,
    VehicleParams,
    linkage_geometry,
)

__all__ = ["N_SHAPE", "SHAPE_INTERVALS", "ShapeBounds", "shape", "shape_bounds", "shape_row", "shape_tables",
           "vehicle_linkage"]

#: Pieces of the interpolant on [0, γ_lim]. The kernel's table of one plant is (N_SHAPE, 4): per piece k the
#: cubic's coefficients in t = γ/step − k (h = c₀ + c₁t + c₂t² + c₃t³), then a last row (h, h' at γ_lim, 1/step, 0).
SHAPE_INTERVALS = 128
N_SHAPE = SHAPE_INTERVALS + 1
_PAD = 1e-12  # relative pad of the float evaluation of a bound (a few hundred ulp of h ≈ 1)


class ShapeBounds(NamedTuple):
    """Sound bounds of the plant's shape over |γ| ≤ γ_max: low ≤ h ≤ high, |h'| ≤ slope [1/rad]."""

    low: float
    high: float
    slope: float


def vehicle_linkage(vehicle: VehicleParams) -> SteerLinkage:
    """The vehicle's steering linkage with its inertias: J_w = σ Mω / 2 per wheel, J_c = (1 − σ) Mω.

    Raises :class:`ParameterError` for σ = 0 (no wheel inertia: Mω is constant, there is no linkage to model).
    """
    share, mw = vehicle.steer_wheel_share, vehicle.steer_inertia
    if share <= 0.0:
        raise ParameterError("vehicle.steer_wheel_share = 0: the steer inertia does not depend on the linkage")
    return SteerLinkage(wheelbase=vehicle.wheelbase, kingpin_track=vehicle.kingpin_track,
                        arm_length=vehicle.steer_arm_length, arm_angle=vehicle.steer_arm_angle,
                        wheel_inertia=0.5 * share * mw, column_inertia=(1.0 - share) * mw,
                        steer_limit=vehicle.steer_angle_limit)


@functools.lru_cache(maxsize=64)
def _nodes(geometry: tuple[float, ...], share: float) -> NDArray[np.float64]:
    """(N_SHAPE, 2) table of the linkage's exact h and h' at the nodes k γ_lim / SHAPE_INTERVALS."""
    linkage = linkage_geometry(*geometry)
    gamma = np.linspace(0.0, linkage.steer_limit, N_SHAPE)
    table = np.empty((N_SHAPE, 2))
    table[:, 0] = 1.0 + 0.5 * share * (linkage.inertia_factor(gamma) - 2.0)
    table[:, 1] = 0.5 * share * linkage.inertia_factor_derivative(gamma)
    table[0] = (1.0, 0.0)  # g(0) = 2 and g'(0) = 0 exactly (g is even); removes Newton's last-ulp noise
    table.flags.writeable = False
    return table


@functools.lru_cache(maxsize=64)
def _kernel_table(geometry: tuple[float, ...], share: float) -> NDArray[np.float64]:
    """(N_SHAPE, 4): the Hermite cubics of :func:`_nodes` as coefficients in t, and the end row (module notes)."""
    nodes = _nodes(geometry, share)
    step = geometry[-1] / SHAPE_INTERVALS  # geometry ends with γ_lim
    y0, y1 = nodes[:-1, 0], nodes[1:, 0]
    m0, m1 = nodes[:-1, 1] * step, nodes[1:, 1] * step
    table = np.zeros((N_SHAPE, 4))
    table[:-1] = np.column_stack([y0, m0, 3.0 * (y1 - y0) - 2.0 * m0 - m1, 2.0 * (y0 - y1) + m0 + m1])
    table[-1, :3] = nodes[-1, 0], nodes[-1, 1], 1.0 / step
    table.flags.writeable = False
    return table


def shape_tables(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """The kernel's tables of a parameter batch (batch, N_PARAMS): (batch, N_SHAPE, 4), C-contiguous, read-only
    (whatever the batch: one compiled signature of each kernel)."""
    keys = values[:, [*LINKAGE_COLUMNS, P_WHEEL_SHARE]]
    if np.all(keys == keys[0]):  # one vehicle (the usual case: the box never perturbs the linkage) — no np.unique
        table = _kernel_table(tuple(map(float, keys[0, :-1])), float(keys[0, -1]))
        out = np.array(np.broadcast_to(table, (values.shape[0], *table.shape)), order="C")
    else:
        out = np.empty((values.shape[0], N_SHAPE, 4))
        for key in np.unique(keys, axis=0):
            rows = np.all(keys == key, axis=1)
            out[rows] = _kernel_table(tuple(map(float, key[:-1])), float(key[-1]))
    out.flags.writeable = False
    return out


@nb.njit(cache=True, error_model="numpy", inline="always")
def shape_row(gamma, table, limit):  # pragma: no cover - compiled
    """(H(γ), H'(γ)) of one plant: its kernel table (N_SHAPE, 4) on [0, ``limit``] (module notes).

    One multiplication locates the piece (no division: this runs at every right-hand side).
    """
    a = abs(gamma)
    n = table.shape[0] - 1  # the pieces (SHAPE_INTERVALS; read off the table, not a global the cache would freeze)
    end = table[n]
    if a >= limit:
        h = end[0] + end[1] * (a - limit)
        dh = end[1]
    else:
        x = a * end[2]
        k = min(int(x), n - 1)
        t = x - k
        c = table[k]
        h = c[0] + t * (c[1] + t * (c[2] + t * c[3]))
        dh = (c[1] + t * (2.0 * c[2] + 3.0 * t * c[3])) * end[2]
    return h, (dh if gamma >= 0.0 else -dh)


@nb.njit(cache=True, error_model="numpy")
def _shape_batch(gamma, tables, values, out):  # pragma: no cover - compiled
    for b in range(gamma.shape[0]):
        out[b, 0], out[b, 1] = shape_row(gamma[b], tables[b], values[b, P_STEER_LIMIT])


def shape(gamma: NDArray[np.float64], values: NDArray[np.float64]) -> NDArray[np.float64]:
    """(H(γ), H'(γ)) of the plant that runs, (batch, 2) [1, 1/rad], at γ (batch,) [rad] of plants (batch, N_PARAMS)."""
    g = np.ascontiguousarray(gamma, dtype=float)
    out = np.empty((g.shape[0], 2))
    _shape_batch(g, shape_tables(values), np.ascontiguousarray(values), out)
    return out


def _piece_extrema(y0, y1, m0, m1, t_end):
    """Per piece: min and max of the cubic and max |derivative| (per unit t) over t ∈ [0, t_end] (arrays)."""
    a3, a2 = 2.0 * (y0 - y1) + m0 + m1, 3.0 * (y1 - y0) - 2.0 * m0 - m1  # H = y0 + m0 t + a2 t² + a3 t³
    value = lambda t: y0 + t * (m0 + t * (a2 + t * a3))  # noqa: E731
    slope = lambda t: m0 + t * (2.0 * a2 + 3.0 * t * a3)  # noqa: E731
    candidates_h = [value(np.zeros_like(y0)), value(t_end)]
    disc = np.maximum(a2 * a2 - 3.0 * a3 * m0, 0.0)  # roots of H' = 3 a3 t² + 2 a2 t + m0
    with np.errstate(divide="ignore", invalid="ignore"):
        for sign in (-1.0, 1.0):
            t = np.where(np.abs(a3) > 0, (-a2 + sign * np.sqrt(disc)) / (3.0 * a3), -m0 / (2.0 * a2))
            inside = np.isfinite(t) & (t > 0) & (t < t_end)
            candidates_h.append(np.where(inside, value(np.where(inside, t, 0.0)), candidates_h[0]))
        vertex = np.where(np.abs(a3) > 0, -a2 / (3.0 * a3), 0.0)  # extremum of H'
    inside = (vertex > 0) & (vertex < t_end)
    slopes = [np.abs(slope(np.zeros_like(y0))), np.abs(slope(t_end)),
              np.where(inside, np.abs(slope(np.where(inside, vertex, 0.0))), 0.0)]
    return np.minimum.reduce(candidates_h), np.maximum.reduce(candidates_h), np.maximum.reduce(slopes)


@functools.lru_cache(maxsize=256)  # the gains ask for it at every design and certificate: computed once per vehicle
def shape_bounds(vehicle: VehicleParams, gamma_max: float) -> ShapeBounds:
    """Sound bounds of H and |H'| of the plant that runs over |γ| ≤ ``gamma_max`` [rad] (module notes).

    Exact per piece — the extrema of each cubic and of its quadratic derivative, in closed form — and on the
    tangent line beyond γ_lim; each is padded by a relative 1e-12 outwards for the float evaluation.
    """
    if not (np.isfinite(gamma_max) and gamma_max > 0):
        raise ParameterError(f"shape_bounds: gamma_max = {gamma_max!r}: must be finite and > 0")
    if vehicle.steer_wheel_share == 0.0:  # Mω constant: h ≡ 1 exactly
        return ShapeBounds(1.0, 1.0, 0.0)
    limit = vehicle.steer_angle_limit
    table = _nodes((vehicle.wheelbase, vehicle.kingpin_track, vehicle.steer_arm_length, vehicle.steer_arm_angle,
                    limit), vehicle.steer_wheel_share)
    step = limit / SHAPE_INTERVALS
    t_end = np.clip(gamma_max / step - np.arange(SHAPE_INTERVALS), 0.0, 1.0)
    used = t_end > 0
    y, m = table[:, 0], table[:, 1] * step
    lo, hi, sl = _piece_extrema(y[:-1][used], y[1:][used], m[:-1][used], m[1:][used], t_end[used])
    low, high, slope = float(lo.min()), float(hi.max()), float(sl.max() / step)
    if gamma_max > limit:  # the tangent line beyond γ_lim
        end = table[SHAPE_INTERVALS]
        h_far = end[0] + end[1] * (gamma_max - limit)
        low, high, slope = min(low, h_far), max(high, h_far), max(slope, abs(end[1]))
    return ShapeBounds(low * (1.0 - _PAD) if low > 0 else low * (1.0 + _PAD), high * (1.0 + _PAD),
                       slope * (1.0 + _PAD))
