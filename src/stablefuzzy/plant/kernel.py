"""The simulated plant's right-hand side and its compiled RK4 kernel: actuators, effects and eq. (1).

:func:`_derivative` is ds/dt of one member — the DC motors (:mod:`stablefuzzy.plant.actuator`), the effects
(:mod:`stablefuzzy.plant.effects`: backlash, stops, rate governor, disturbance, road grade) and the dynamics
rows of :mod:`stablefuzzy.plant.agv`. :func:`rk4_interval` integrates a batch under held voltages (the
simulator's inner loop) and :func:`state_derivative` is the same right-hand side called from NumPy.

Developers: numba's on-disk cache keys a compiled function on its own source file only. The rows of
:mod:`~stablefuzzy.plant.agv` and :func:`~stablefuzzy.plant.steer_shape.shape_row` are compiled into the
functions here (and into agv's), so after editing those modules clear ``src/stablefuzzy/plant/__pycache__``
(or touch this file and agv.py) — and do not run an older checkout's processes on the same tree meanwhile.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.plant.actuator import current_rate_row, output_torque_row, terminal_voltage_row
from stablefuzzy.plant.agv import (
    DRIVE,
    GAMMA,
    GAMMA_MOTOR,
    I_DRIVE,
    I_STEER,
    N_STATE,
    OMEGA,
    OMEGA_MOTOR,
    STEER,
    V,
    X,
    _accelerations,
    _pair,
    _prepare,
)
from stablefuzzy.plant.effects import (
    D_CONST_D,
    D_CONST_S,
    D_GRADE_GAIN,
    D_SINE_D,
    D_SINE_PHASE,
    D_SINE_S,
    D_SINE_W,
    D_SQUARE,
    D_STEP_D,
    D_STEP_S,
    D_STEP_T,
    DEFAULT_EFFECTS,
    FX_BACKLASH,
    FX_BACKLASH_C,
    FX_BACKLASH_HALF,
    FX_BACKLASH_K,
    FX_RATE_GAIN,
    FX_RATE_MAX,
    FX_STOP_ANGLE,
    FX_STOP_C,
    FX_STOP_K,
    FX_STOPS,
    G_AMP,
    G_PHASE,
    G_WAVENUMBER,
    Effects,
    check_plant,
    plant_arrays,
)
from stablefuzzy.plant.params import DRIVE_MOTOR, M_GEAR, M_JM, P_MASS, P_R, STEER_MOTOR, PlantBatch, PlantParams
from stablefuzzy.plant.steer_shape import shape_tables

__all__ = [
    "BEYOND_CURRENT",
    "BEYOND_GAMMA",
    "BEYOND_OMEGA",
    "BEYOND_SPEED",
    "NONFINITE",
    "OK",
    "RK4_WITHOUT_RUNTIME",
    "rk4_interval",
    "state_derivative",
]

# Divergence codes of rk4_interval and the layout of its ``bounds`` argument.
OK, NONFINITE, BEYOND_GAMMA, BEYOND_OMEGA, BEYOND_SPEED, BEYOND_CURRENT = range(6)
B_GAMMA, B_OMEGA, B_SPEED, B_CURRENT = range(4)

@nb.njit(cache=True, error_model="numpy", inline="always")
def _disturbance(t, x, dist, grade):  # pragma: no cover - compiled
    """d(t) of eq. (1): (drive [N·m], steer [N·m]) including the road grade r m g sin α(x)."""
    d_d = dist[D_CONST_D]
    d_s = dist[D_CONST_S]
    if t >= dist[D_STEP_T]:
        d_d += dist[D_STEP_D]
        d_s += dist[D_STEP_S]
    if dist[D_SINE_D] != 0.0 or dist[D_SINE_S] != 0.0:
        sn = math.sin(dist[D_SINE_W] * t + dist[D_SINE_PHASE])
        sn = (1.0 if sn >= 0.0 else -1.0) if dist[D_SQUARE] != 0.0 else sn  # the square wave: its sign
        d_d += dist[D_SINE_D] * sn
        d_s += dist[D_SINE_S] * sn
    if dist[D_GRADE_GAIN] != 0.0:
        alpha = 0.0
        for k in range(grade.shape[0]):
            alpha += grade[k, G_AMP] * math.sin(grade[k, G_WAVENUMBER] * x + grade[k, G_PHASE])
        d_d += dist[D_GRADE_GAIN] * math.sin(alpha)
    return d_d, d_s


@nb.njit(cache=True, error_model="numpy")
def _derivative(s, u, p, fx, dist, grade, sh, t, out):  # pragma: no cover - compiled
    """ds/dt of one member: actuators, effects and eq. (1). ``u`` = command voltages (drive, steer) [V]."""
    v = s[V]
    w = s[OMEGA]
    backlash = fx[FX_BACKLASH] > 0.0
    w_motor = s[OMEGA_MOTOR] if backlash else w
    # actuators (voltage -> current -> torque)
    speed_d = v / p[P_R]
    vm_d = terminal_voltage_row(p, DRIVE_MOTOR, u[DRIVE], speed_d, 0.0, 0.0)
    out[I_DRIVE] = current_rate_row(p, DRIVE_MOTOR, vm_d, s[I_DRIVE], speed_d)
    vm_s = terminal_voltage_row(p, STEER_MOTOR, u[STEER], w_motor, fx[FX_RATE_MAX], fx[FX_RATE_GAIN])
    out[I_STEER] = current_rate_row(p, STEER_MOTOR, vm_s, s[I_STEER], w_motor)
    tau_d = output_torque_row(p, DRIVE_MOTOR, s[I_DRIVE])
    tau_m = output_torque_row(p, STEER_MOTOR, s[I_STEER])
    # torque reaching the road wheels
    rotor = 1.0
    tau_c = 0.0
    if backlash:
        rotor = p[STEER_MOTOR + M_JM] * p[STEER_MOTOR + M_GEAR] ** 2
        delta = s[GAMMA_MOTOR] - s[GAMMA]
        half = fx[FX_BACKLASH_HALF]
        if delta > half:
            tau_c = max(fx[FX_BACKLASH_K] * (delta - half) + fx[FX_BACKLASH_C] * (s[OMEGA_MOTOR] - w), 0.0)
        elif delta < -half:
            tau_c = min(fx[FX_BACKLASH_K] * (delta + half) + fx[FX_BACKLASH_C] * (s[OMEGA_MOTOR] - w), 0.0)
        tau_s = tau_c
    else:
        tau_s = tau_m
    if fx[FX_STOPS] > 0.0:
        g = s[GAMMA]
        stop = fx[FX_STOP_ANGLE]
        if g > stop:
            tau_s += min(-(fx[FX_STOP_K] * (g - stop) + fx[FX_STOP_C] * w), 0.0)
        elif g < -stop:
            tau_s += max(-(fx[FX_STOP_K] * (g + stop) + fx[FX_STOP_C] * w), 0.0)
    d_d, d_s = _disturbance(t, s[X], dist, grade)
    vdot, wdot = _accelerations(s, tau_d, tau_s, rotor if backlash else 0.0, d_d, d_s, p, sh)
    out[X] = v
    out[GAMMA] = w
    out[V] = vdot
    out[OMEGA] = wdot
    if backlash:
        out[GAMMA_MOTOR] = s[OMEGA_MOTOR]
        out[OMEGA_MOTOR] = (tau_m - tau_c) / rotor
    else:
        out[GAMMA_MOTOR] = w
        out[OMEGA_MOTOR] = wdot


# One source, two compilations: a function of its own for :func:`state_derivative` (one compile), and inlined at
# the one call site of :func:`rk4_interval` (the simulator's inner loop: ≈ 20 % faster per evaluation).
_derivative_inlined = nb.njit(error_model="numpy", inline="always")(_derivative.py_func)  # cached in rk4_interval


@nb.njit(cache=True, error_model="numpy", inline="always")
def _status(s, bounds):  # pragma: no cover - compiled
    for j in range(N_STATE):
        if not math.isfinite(s[j]):
            return NONFINITE
    if abs(s[GAMMA]) > bounds[B_GAMMA]:
        return BEYOND_GAMMA
    if abs(s[OMEGA]) > bounds[B_OMEGA] or abs(s[OMEGA_MOTOR]) > bounds[B_OMEGA]:
        return BEYOND_OMEGA
    if abs(s[V]) > bounds[B_SPEED]:
        return BEYOND_SPEED
    if abs(s[I_DRIVE]) > bounds[B_CURRENT] or abs(s[I_STEER]) > bounds[B_CURRENT]:
        return BEYOND_CURRENT
    return OK


def _rk4_options() -> dict[str, Any]:
    """Options of :func:`rk4_interval`: without numba's reference-counted runtime where numba has the switch."""
    from numba.core.cpu import CPUTargetOptions  # feature detection: the switch has no public name

    return {"cache": True, "error_model": "numpy", **({"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {})}


#: Whether the simulation kernel runs without numba's reference-counted runtime (the fast path; a test checks).
RK4_WITHOUT_RUNTIME = _rk4_options().get("_nrt") is False


# Without the runtime the kernel allocates nothing (the RK4 stages come in ``work``) and the array views handed to
# every right-hand-side call are not reference counted: that bookkeeping costs about three times the arithmetic
# (4.8 → 1.4 ms per 10-step interval of 1,000 members). ``error_model="numpy"``: IEEE division, no zero checks.
# Each RK4 stage is one loop over the members (not one member's four stages after another): the members'
# right-hand sides are independent, so the processor overlaps consecutive ones (on this machine 41.6 → 33 ns per
# evaluation). One call site of the inlined right-hand side serves the four stages: inlined at four sites the
# kernel took 18 s to compile instead of 3.5 s. Every member's arithmetic — its operations and their order — is
# the same as alone: the same bits.
@nb.njit(**_rk4_options())
def rk4_interval(states, voltage, params, fx, dist, grade, shapes, t0, dt, n_steps, bounds, status, fail_time,
                 work):
    """Advance every active member by ``n_steps`` classical RK4 steps of ``dt`` [s] under held voltages.

    In place on ``states`` (batch, N_STATE); ``voltage`` (batch, 2) [V] is held (ZOH); ``shapes`` the plants'
    inertia-shape tables (:func:`~stablefuzzy.plant.steer_shape.shape_tables`); ``work`` is (5, batch, N_STATE)
    scratch (the stages k1..k4, the stage states). A member whose new state is non-finite or beyond ``bounds``
    (|γ| [rad], |ω| [rad/s], |v| [m/s], |i| [A]) keeps its last valid state and gets ``status`` (a divergence
    code) and ``fail_time`` [s].
    """  # pragma: no cover - compiled
    tmp = work[4]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    batch = states.shape[0]
    for step in range(n_steps):
        t = t0 + step * dt
        for stage in range(4):  # k = f(stage state), then the next stage state (or the step)
            k = work[stage]
            at = t if stage == 0 else (t + h2 if stage < 3 else t + dt)
            for b in range(batch):
                if status[b] != OK:
                    continue
                s = states[b]
                kb = k[b]
                tb = tmp[b]
                _derivative_inlined(s if stage == 0 else tb, voltage[b], params[b], fx, dist[b], grade[b], shapes[b],
                                    at, kb)
                if stage < 2:
                    for j in range(N_STATE):
                        tb[j] = s[j] + h2 * kb[j]
                elif stage == 2:
                    for j in range(N_STATE):
                        tb[j] = s[j] + dt * kb[j]
                else:
                    k1 = work[0, b]
                    k2 = work[1, b]
                    k3 = work[2, b]
                    for j in range(N_STATE):
                        tb[j] = s[j] + h6 * (k1[j] + 2.0 * (k2[j] + k3[j]) + kb[j])
                    code = _status(tb, bounds)
                    if code != OK:
                        status[b] = code
                        fail_time[b] = t + dt
                    else:
                        for j in range(N_STATE):
                            s[j] = tb[j]


@nb.njit(cache=True, error_model="numpy")
def _derivative_batch(states, voltage, params, fx, dist, grade, shapes, t, out):  # pragma: no cover - compiled
    for b in range(states.shape[0]):
        _derivative(states[b], voltage[b], params[b], fx, dist[b], grade[b], shapes[b], t, out[b])


def state_derivative(
    state: ArrayLike,
    voltage: ArrayLike,
    plant: PlantParams | PlantBatch,
    *,
    t: float = 0.0,
    effects: Effects = DEFAULT_EFFECTS,
    seed: int | None = None,
) -> NDArray[np.float64]:
    """ds/dt (batch, N_STATE) for command voltages (batch, 2) [V] at time ``t`` [s] — the simulator's RHS."""
    s, values = _prepare(state, plant)
    n = s.shape[0]
    check_plant(effects, values)
    fx, dist, grade = plant_arrays(effects, values[:, P_MASS], values[:, P_R], seed)
    out = np.empty_like(s)
    _derivative_batch(s, _pair(voltage, n, "voltage"), values, fx, dist, grade, shape_tables(values), float(t), out)
    return out


