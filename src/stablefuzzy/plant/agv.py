"""AGV dynamics, eq. (1) τ = M θ̈ + Q + d and its regressor form eq. (2) τ = W Ω + d.

Generalised coordinates θ = (x, γ): distance travelled [m] and steer angle at the road wheels [rad] (the mean
of the two road-wheel angles of the steering linkage); θ̇ = (v, ω). τ = (τd, τs): drive torque at the wheel
axle [N·m] and steer torque about the steer axis [N·m]. Channel order everywhere (θ, τ, voltages, references)
is ``DRIVE, STEER``.

    M(γ) = [[Mv r, N r], [N, Mω h(γ)]]
    Q = [(Cd1 ω² + Cd2 v ω + kv v + Fdf fric(v)) r,  ½ Mω h'(γ) ω² + Cs1 ω² + Cs2 v ω + τsf(v) fric(ω)]
    τsf(v) = τsf_roll + (τsf_stand − τsf_roll) b(v),  b = (1 − (v/v_b)²)² for |v| < v_b, else 0

h(γ) is the steering linkage's inertia shape (:mod:`stablefuzzy.plant.steer_shape`, h(0) = 1): the steer
inertia reflected through the Ackermann four-bar grows with |γ|, and ½ Mω h' ω² is its Christoffel term
(the kinetic energy is ½ Mω h(γ) ω² + N v ω + ½ Mv v², N constant). Ω keeps Mω: its column of W is
h(γ) ω̇ + ½ h'(γ) ω².

**Dry friction** (stick/slip, after Karnopp 1985). Outside the stick band (|ω| ≥ ω_w, resp. |v| ≥ v_w) the
friction is the Coulomb level times sgn — this is the ``fric`` of Q, :func:`coriolis_friction` and the
regressor. Inside the band the coordinate counts as at rest: the friction is the torque that brings it to rest
(θ̈ = −θ̇ / T_c) given all the other torques (motor, Q's other terms, d, and the inertial coupling through M),
limited to ±the Coulomb level. A steer with |applied torque| < τsf therefore holds (ω → 0 exponentially, γ
constant) and the kinetic energy of a stuck coordinate only decreases; above τsf it breaks away with the
Coulomb torque opposing. The friction model itself cannot chatter: a coordinate decelerating through zero
lands in the band (ω_w exceeds the rate change of one plant step) and stays there.

**State layout** (batch, N_STATE), named by the constants below:
``X`` [m], ``GAMMA`` [rad], ``V`` [m/s], ``OMEGA`` [rad/s], ``I_DRIVE`` [A], ``I_STEER`` [A],
``GAMMA_MOTOR`` [rad], ``OMEGA_MOTOR`` [rad/s] (steer motor side referred to the road wheels; equal to γ, ω
unless the backlash effect is on). ``state[:, POSITION]`` is θ and ``state[:, VELOCITY]`` is θ̇.

The ``@njit`` row functions are the single source of the dynamics: the compiled RK4 kernel
(:func:`~stablefuzzy.plant.kernel.rk4_interval`) and every NumPy-facing function here call them. They take
the plant's shape table ``sh`` (:func:`~stablefuzzy.plant.steer_shape.shape_tables`) next to its parameters.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.params import (
    DRIVE_MOTOR,
    M_ETA,
    M_GAIN,
    M_GEAR,
    M_KB,
    M_KT,
    M_R,
    P_BLEND,
    P_CD1,
    P_CD2,
    P_CS1,
    P_CS2,
    P_FDF,
    P_KV,
    P_MV,
    P_MW,
    P_N,
    P_R,
    P_STEER_LIMIT,
    P_STICK_T,
    P_STICK_V,
    P_STICK_W,
    P_TSF_ROLL,
    P_TSF_STAND,
    PlantBatch,
    PlantParams,
    as_batch,
)
from stablefuzzy.plant.steer_shape import shape, shape_row, shape_tables

__all__ = [
    "DRIVE",
    "GAMMA",
    "GAMMA_MOTOR",
    "I_DRIVE",
    "I_STEER",
    "N_OMEGA",
    "N_STATE",
    "OMEGA",
    "OMEGA_DEPENDENCIES",
    "OMEGA_MOTOR",
    "OMEGA_NAMES",
    "POSITION",
    "STATE_NAMES",
    "STEER",
    "VELOCITY",
    "V",
    "X",
    "accelerations",
    "coriolis_friction",
    "cruise_command",
    "cruise_state",
    "inertia_matrix",
    "kinetic_energy",
    "parameter_vector",
    "regressor",
    "standstill_weight",
]

DRIVE, STEER = 0, 1
X, GAMMA, V, OMEGA, I_DRIVE, I_STEER, GAMMA_MOTOR, OMEGA_MOTOR = range(8)
N_STATE = 8
POSITION = slice(X, GAMMA + 1)
VELOCITY = slice(V, OMEGA + 1)
CURRENT = slice(I_DRIVE, I_STEER + 1)
STATE_NAMES = ("x", "gamma", "v", "omega", "i_drive", "i_steer", "gamma_motor", "omega_motor")

#: Entries of Ω in eq. (2) (r is absorbed into Ω so that W depends on the state only).
OMEGA_NAMES = ("Mv*r", "N*r", "Cd1*r", "Cd2*r", "kv*r", "Fdf*r", "N", "Mw", "Cs1", "Cs2", "tsf_roll", "tsf_stand")
N_OMEGA = len(OMEGA_NAMES)
#: Parameters each Ω entry is the product of (used for the bounds ψ̄ of :mod:`stablefuzzy.plant.uncertainty`).
OMEGA_DEPENDENCIES: tuple[tuple[str, ...], ...] = (
    ("vehicle.drive_mass", "vehicle.wheel_radius"),
    ("vehicle.coupling_inertia", "vehicle.wheel_radius"),
    ("vehicle.cd1", "vehicle.wheel_radius"),
    ("vehicle.cd2", "vehicle.wheel_radius"),
    ("vehicle.drive_viscous", "vehicle.wheel_radius"),
    ("vehicle.drive_friction", "vehicle.wheel_radius"),
    ("vehicle.coupling_inertia",),
    ("vehicle.steer_inertia",),
    ("vehicle.cs1",),
    ("vehicle.cs2",),
    ("vehicle.steer_friction_rolling",),
    ("vehicle.steer_friction_standstill",),
)



@nb.njit(cache=True, error_model="numpy", inline="always")
def _sgn(x):  # pragma: no cover - compiled
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def standstill_weight(v: ArrayLike, blend_speed: float) -> NDArray[np.float64]:
    """b(v) = (1 − (v / v_b)²)² for |v| < v_b, else 0: weight of the standstill steer friction (C¹, b(0) = 1).

    Compact support: once rolling faster than v_b the parking-torque excess has gone (and no work is spent).
    The compiled kernels use :func:`_standstill_weight`, the same formula on the packed parameters (a test
    compares the two).
    """
    z2 = (np.asarray(v, dtype=np.float64) / blend_speed) ** 2
    return np.where(z2 < 1.0, (1.0 - np.minimum(z2, 1.0)) ** 2, 0.0)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _standstill_weight(v, p):  # pragma: no cover - compiled
    """Compiled :func:`standstill_weight` with v_b = p[P_BLEND]."""
    z = v / p[P_BLEND]
    z2 = z * z
    if z2 >= 1.0:
        return 0.0
    c = 1.0 - z2
    return c * c


@nb.njit(cache=True, error_model="numpy", inline="always")
def _q_smooth(v, w, p, dm22):  # pragma: no cover - compiled
    """The velocity terms of Q without dry friction: (r(Cd1 ω² + Cd2 v ω + kv v), (½ dMω/dγ + Cs1) ω² + Cs2 v ω)."""
    qd = p[P_R] * (p[P_CD1] * w * w + p[P_CD2] * v * w + p[P_KV] * v)
    qs = (0.5 * dm22 + p[P_CS1]) * w * w + p[P_CS2] * v * w
    return qd, qs


@nb.njit(cache=True, error_model="numpy", inline="always")
def _friction_levels(v, p):  # pragma: no cover - compiled
    """Coulomb levels (Fdf r [N·m], τsf(v) [N·m])."""
    b = _standstill_weight(v, p)
    return p[P_FDF] * p[P_R], p[P_TSF_ROLL] * (1.0 - b) + p[P_TSF_STAND] * b


@nb.njit(cache=True, error_model="numpy", inline="always")
def _clip(f, level):  # pragma: no cover - compiled
    """Limit a stick friction to the Coulomb level ±level."""
    return min(max(f, -level), level)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _inertia(s, p, sh):  # pragma: no cover - compiled
    """M(γ) of eq. (1) as (M11, M12, M21, M22) and dM22/dγ = Mω h'(γ) [kg·m²/rad] (the only γ-dependent entry)."""
    r = p[P_R]
    h, dh = shape_row(s[GAMMA], sh, p[P_STEER_LIMIT])
    return p[P_MV] * r, p[P_N] * r, p[P_N], p[P_MW] * h, p[P_MW] * dh


@nb.njit(cache=True, error_model="numpy", inline="always")
def _accelerations(s, tau_d, tau_s, detached, d_d, d_s, p, sh):  # pragma: no cover - compiled
    """θ̈ = (v̇, ω̇) from eq. (1) with stick/slip friction; ``detached`` [kg·m²] is steer inertia not moved by τs
    (the motor side when the backlash effect is on)."""
    v, w = s[V], s[OMEGA]
    m11, m12, m21, m22, dm22 = _inertia(s, p, sh)
    m22 -= detached
    qd, qs = _q_smooth(v, w, p, dm22)
    lev_d, lev_s = _friction_levels(v, p)
    a_d = tau_d - qd - d_d  # every torque but dry friction
    a_s = tau_s - qs - d_s
    stick_d = abs(v) < p[P_STICK_V]
    stick_s = abs(w) < p[P_STICK_W]
    f_d = lev_d * _sgn(v)
    f_s = lev_s * _sgn(w)
    tc = p[P_STICK_T]
    if stick_d and stick_s:
        t_d = -v / tc
        t_s = -w / tc
        req_d = a_d - (m11 * t_d + m12 * t_s)
        req_s = a_s - (m21 * t_d + m22 * t_s)
        c_d = _clip(req_d, lev_d)
        c_s = _clip(req_s, lev_s)
        if c_d != req_d and c_s == req_s:  # drive breaks away, steer may still stick
            f_d = c_d
            stick_d = False
        elif c_s != req_s and c_d == req_d:  # steer breaks away, drive may still stick
            f_s = c_s
            stick_s = False
        else:
            f_d = c_d
            f_s = c_s
            stick_d = False
            stick_s = False
    if stick_s:
        t_s = -w / tc
        vdot = (a_d - f_d - m12 * t_s) / m11
        f_s = _clip(a_s - m21 * vdot - m22 * t_s, lev_s)
    elif stick_d:
        t_d = -v / tc
        wdot = (a_s - f_s - m21 * t_d) / m22
        f_d = _clip(a_d - m11 * t_d - m12 * wdot, lev_d)
    b_d = a_d - f_d
    b_s = a_s - f_s
    det = m11 * m22 - m12 * m21
    return (m22 * b_d - m12 * b_s) / det, (m11 * b_s - m21 * b_d) / det


# ---- eq. (1) / (2) pieces, compiled once and called from NumPy ----------------------------------------
@nb.njit(cache=True, error_model="numpy")
def _model_batch(states, acc, params, shapes, m_out, q_out, w_out, o_out):  # pragma: no cover - compiled
    for b in range(states.shape[0]):
        p = params[b]
        v = states[b, V]
        w = states[b, OMEGA]
        r = p[P_R]
        m_out[b, 0, 0], m_out[b, 0, 1], m_out[b, 1, 0], m_out[b, 1, 1], dm22 = _inertia(states[b], p, shapes[b])
        h, dh = shape_row(states[b, GAMMA], shapes[b], p[P_STEER_LIMIT])
        qd, qs = _q_smooth(v, w, p, dm22)
        lev_d, lev_s = _friction_levels(v, p)
        q_out[b, DRIVE] = qd + lev_d * _sgn(v)
        q_out[b, STEER] = qs + lev_s * _sgn(w)
        bw = _standstill_weight(v, p)
        vd = acc[b, DRIVE]
        wd = acc[b, STEER]
        row = w_out[b]
        row[:, :] = 0.0
        row[DRIVE, 0] = vd
        row[DRIVE, 1] = wd
        row[DRIVE, 2] = w * w
        row[DRIVE, 3] = v * w
        row[DRIVE, 4] = v
        row[DRIVE, 5] = _sgn(v)
        row[STEER, 6] = vd
        row[STEER, 7] = h * wd + 0.5 * dh * w * w
        row[STEER, 8] = w * w
        row[STEER, 9] = v * w
        row[STEER, 10] = _sgn(w) * (1.0 - bw)
        row[STEER, 11] = _sgn(w) * bw
        o = o_out[b]
        o[0] = p[P_MV] * r
        o[1] = p[P_N] * r
        o[2] = p[P_CD1] * r
        o[3] = p[P_CD2] * r
        o[4] = p[P_KV] * r
        o[5] = p[P_FDF] * r
        o[6] = p[P_N]
        o[7] = p[P_MW]
        o[8] = p[P_CS1]
        o[9] = p[P_CS2]
        o[10] = p[P_TSF_ROLL]
        o[11] = p[P_TSF_STAND]


@nb.njit(cache=True, error_model="numpy")
def inertia_batch(states, params, shapes, out):  # pragma: no cover - compiled
    """M(state) for a batch into ``out`` (batch, 2, 2) — the simulator's per-sample path."""
    for b in range(states.shape[0]):
        out[b, 0, 0], out[b, 0, 1], out[b, 1, 0], out[b, 1, 1], _ = _inertia(states[b], params[b], shapes[b])


def _prepare(state: ArrayLike, plant: PlantParams | PlantBatch) -> tuple[NDArray, NDArray]:
    s = np.array(state, dtype=float, ndmin=2, order="C")  # a writeable copy: one compiled signature
    if s.ndim != 2 or s.shape[1] != N_STATE:
        raise ParameterError(f"state must have shape (batch, {N_STATE}), got {np.shape(state)}")
    values = as_batch(plant).values
    if values.shape[0] == 1 and s.shape[0] > 1:
        values = np.repeat(values, s.shape[0], axis=0)
    elif values.shape[0] != s.shape[0]:
        raise ParameterError(f"state batch {s.shape[0]} does not match plant batch {values.shape[0]}")
    if values.flags.writeable:  # read-only, as a batch's own values: one compiled signature
        values = values.view()
        values.flags.writeable = False
    return s, values


def _pair(x: ArrayLike, batch: int, what: str) -> NDArray:
    a = np.asarray(x, dtype=float)
    try:
        return np.array(np.broadcast_to(a, (batch, 2)), order="C")  # a writeable copy: one compiled signature
    except ValueError:
        raise ParameterError(f"{what} must broadcast to (batch, 2), got shape {a.shape}") from None


def _model(state: ArrayLike, plant: PlantParams | PlantBatch, acceleration: ArrayLike = 0.0):
    s, values = _prepare(state, plant)
    n = s.shape[0]
    m, q = np.empty((n, 2, 2)), np.empty((n, 2))
    w, o = np.empty((n, 2, N_OMEGA)), np.empty((n, N_OMEGA))
    _model_batch(s, _pair(acceleration, n, "acceleration"), values, shape_tables(values), m, q, w, o)
    return m, q, w, o


def inertia_matrix(state: ArrayLike, plant: PlantParams | PlantBatch) -> NDArray[np.float64]:
    """M(γ) of eq. (1), (batch, 2, 2) [[kg·m, kg·m], [kg·m, kg·m²]]; only M22 = Mω h(γ) depends on the state."""
    s, values = _prepare(state, plant)
    out = np.empty((s.shape[0], 2, 2))
    inertia_batch(s, values, shape_tables(values), out)
    return out


def coriolis_friction(state: ArrayLike, plant: PlantParams | PlantBatch) -> NDArray[np.float64]:
    """Q(state) of eq. (1), (batch, 2) [N·m], with the sliding friction fric = sgn (see module notes)."""
    return _model(state, plant)[1]


def regressor(state: ArrayLike, acceleration: ArrayLike, plant: PlantParams | PlantBatch) -> NDArray[np.float64]:
    """W(state, θ̈) of eq. (2), (batch, 2, N_OMEGA), with W Ω = M θ̈ + Q.

    Columns follow :data:`OMEGA_NAMES`. W depends on the state and θ̈ [(m/s², rad/s²)] only, except through
    structural constants of ``plant`` (never perturbed by the uncertainty model): the standstill weight
    b(v) = (1 − (v/v_b)²)² (|v| < v_b) of the two steer-friction columns (``friction_blend_speed``) and the
    linkage's inertia shape h(γ) of the Mω column, h(γ) ω̇ + ½ h'(γ) ω² (geometry and ``steer_wheel_share``).
    """
    return _model(state, plant, acceleration)[2]


def parameter_vector(plant: PlantParams | PlantBatch) -> NDArray[np.float64]:
    """Ω of eq. (2), (batch, N_OMEGA), entries :data:`OMEGA_NAMES` [SI units of the matching W column]."""
    values = as_batch(plant).values
    return _model(np.zeros((values.shape[0], N_STATE)), plant)[3]


def kinetic_energy(state: ArrayLike, plant: PlantParams | PlantBatch) -> NDArray[np.float64]:
    """T = ½ Mv v² + N v ω + ½ Mω h(γ) ω² [J], (batch,).

    With the drive coordinate x/r the inertia matrix of eq. (1) becomes the symmetric [[Mv r², N r], [N r, Mω h]]
    and T = ½ q̇ᵀ M_q q̇; rows of eq. (1) times (v/r, ω) give dT/dt = τd v/r + τs ω − (Q + d)·(v/r, ω) (the
    Christoffel term ½ Mω h' ω² of Q is what makes the γ-dependent inertia conserve energy).
    """
    s, values = _prepare(state, plant)
    v, w = s[:, V], s[:, OMEGA]
    h = shape(s[:, GAMMA], values)[:, 0]
    return 0.5 * values[:, P_MV] * v * v + values[:, P_N] * v * w + 0.5 * values[:, P_MW] * h * w * w


@nb.njit(cache=True, error_model="numpy")
def _accelerations_batch(states, torque, dist, params, shapes, out):  # pragma: no cover - compiled
    for b in range(states.shape[0]):
        p = params[b]
        out[b, DRIVE], out[b, STEER] = _accelerations(
            states[b], torque[b, DRIVE], torque[b, STEER], 0.0, dist[b, DRIVE], dist[b, STEER], p, shapes[b])


def accelerations(
    state: ArrayLike, torque: ArrayLike, plant: PlantParams | PlantBatch, *, disturbance: ArrayLike = 0.0
) -> NDArray[np.float64]:
    """θ̈ = (v̇ [m/s²], ω̇ [rad/s²]) of eq. (1) for applied torques τ [N·m] and d [N·m], (batch, 2).

    Includes the stick/slip friction: a coordinate inside its stick band with |net torque| below its Coulomb
    level is brought to rest (θ̈ = −θ̇ / T_c), so with θ̇ = 0 the acceleration is exactly zero.
    """
    s, values = _prepare(state, plant)
    n = s.shape[0]
    out = np.empty((n, 2))
    _accelerations_batch(s, _pair(torque, n, "torque"), _pair(disturbance, n, "disturbance"), values,
                         shape_tables(values), out)
    return out


def cruise_state(plant: PlantParams | PlantBatch, speed: float) -> NDArray[np.float64]:
    """Steady straight-line cruise at ``speed`` [m/s] on a flat road: γ = ω = 0, drive current in balance."""
    values = as_batch(plant).values
    s = np.zeros((values.shape[0], N_STATE))
    s[:, V] = speed
    r = values[:, P_R]
    force = values[:, P_KV] * speed + values[:, P_FDF] * np.sign(speed)
    k = values[:, DRIVE_MOTOR + M_ETA] * values[:, DRIVE_MOTOR + M_GEAR] * values[:, DRIVE_MOTOR + M_KT]
    s[:, I_DRIVE] = force * r / k
    return s


def cruise_command(plant: PlantParams | PlantBatch, speed: float) -> NDArray[np.float64]:
    """Drive command voltage [V] holding :func:`cruise_state` at ``speed`` [m/s], (batch,)."""
    values = as_batch(plant).values
    current = cruise_state(plant, speed)[:, I_DRIVE]
    back_emf = values[:, DRIVE_MOTOR + M_KB] * values[:, DRIVE_MOTOR + M_GEAR] * speed / values[:, P_R]
    return (values[:, DRIVE_MOTOR + M_R] * current + back_emf) / values[:, DRIVE_MOTOR + M_GAIN]
