"""DC motor actuators: command voltage → terminal voltage → current → output torque.

Model of both the steer servo and the drive motor (voltage-mode PWM amplifier, ``shared/notes`` sec. 2)::

    u_c = clip(u, ±u_max)                          the controller's command (DAC range) [V]
    Vm  = clip(G u_c − g_rl · dz(ω_out, ω_rl), ±V_supply)   terminal voltage [V] (g_rl: rate governor, off = 0)
    L di/dt = Vm − R i − Kb n ω_out,  clipped to [k_c (−I_max − i), k_c (I_max − i)]   (current limiter)
    τ_out = η n Kt i                               output torque [N·m]

The current limiter is the amplifier's current loop: when the voltage would drive |i| past I_max, the
amplifier lowers its output so that i approaches ±I_max with rate k_c; far from the limit it does nothing. The
right-hand side stays continuous (Lipschitz), so fixed-step RK4 keeps its order away from the limit.

The rate governor (the ``RateLimit`` effect, :mod:`stablefuzzy.plant.effects`) subtracts ``g_rl`` volts per
rad/s of output speed beyond ``ω_rl`` — a speed-limiting loop inside the servo amplifier; with all limits
inactive the steady output speed under a load torque τ_L is the closed form of :func:`steady_state`.

The ``@njit`` functions below are the single source of the actuator equations: the compiled dynamics of
:mod:`stablefuzzy.plant.agv` call them, and so do the NumPy helpers here.
"""

from __future__ import annotations

import dataclasses

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.plant.params import (
    M_ETA,
    M_GAIN,
    M_GEAR,
    M_IMAX,
    M_KB,
    M_KC,
    M_KT,
    M_L,
    M_R,
    M_SUPPLY,
    M_UMAX,
    DcMotorParams,
)

__all__ = ["output_torque", "steady_state", "terminal_voltage"]


@nb.njit(cache=True, error_model="numpy", inline="always")
def terminal_voltage_row(p, base, command, speed, rate_max, rate_gain):  # pragma: no cover - compiled
    """Terminal voltage Vm [V] of the motor whose parameters start at column ``base`` of row ``p``."""
    umax = p[base + M_UMAX]
    u = min(max(command, -umax), umax)
    vm = p[base + M_GAIN] * u
    if rate_gain > 0.0:
        if speed > rate_max:
            vm -= rate_gain * (speed - rate_max)
        elif speed < -rate_max:
            vm -= rate_gain * (speed + rate_max)
    vs = p[base + M_SUPPLY]
    return min(max(vm, -vs), vs)


@nb.njit(cache=True, error_model="numpy", inline="always")
def current_rate_row(p, base, vm, current, speed):  # pragma: no cover - compiled
    """di/dt [A/s]: L di/dt = Vm − R i − Kb n ω_out, limited by the amplifier's current limiter."""
    back_emf = p[base + M_KB] * p[base + M_GEAR] * speed
    rate = (vm - p[base + M_R] * current - back_emf) / p[base + M_L]
    kc = p[base + M_KC]
    imax = p[base + M_IMAX]
    hi = kc * (imax - current)
    lo = kc * (-imax - current)
    return min(max(rate, lo), hi)


@nb.njit(cache=True, error_model="numpy", inline="always")
def output_torque_row(p, base, current):  # pragma: no cover - compiled
    """Output torque τ = η n Kt i [N·m]."""
    return p[base + M_ETA] * p[base + M_GEAR] * p[base + M_KT] * current


def _row(motor: DcMotorParams) -> NDArray[np.float64]:
    return np.array([float(getattr(motor, f.name)) for f in dataclasses.fields(motor)])


@nb.njit(cache=True, error_model="numpy")
def _terminal_voltage_batch(p, command, speed, rate_max, rate_gain, out):  # pragma: no cover - compiled
    for k in range(command.shape[0]):
        out[k] = terminal_voltage_row(p, 0, command[k], speed[k], rate_max, rate_gain)


def terminal_voltage(
    command: ArrayLike, speed: ArrayLike, motor: DcMotorParams, *, rate_max: float = 0.0, rate_gain: float = 0.0
) -> NDArray[np.float64]:
    """Terminal voltage Vm [V] for commands u [V] at output speeds ω_out [rad/s] (any equal shapes).

    ``rate_gain`` [V·s/rad] > 0 enables the rate governor beyond ``rate_max`` [rad/s].
    """
    u, w = np.broadcast_arrays(np.asarray(command, dtype=float), np.asarray(speed, dtype=float))
    out = np.empty(u.size)
    _terminal_voltage_batch(_row(motor), np.array(u, order="C").ravel(), np.array(w, order="C").ravel(),  # copies:
                            float(rate_max), float(rate_gain), out)  # writeable whatever the input, one signature
    return out.reshape(u.shape)


def output_torque(current: ArrayLike, motor: DcMotorParams) -> NDArray[np.float64]:
    """Output torque η n Kt i [N·m] for currents i [A]."""
    return motor.efficiency * motor.gear_ratio * motor.torque_constant * np.asarray(current, dtype=float)


def steady_state(
    command: ArrayLike, load_torque: ArrayLike, motor: DcMotorParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Closed-form steady output speed [rad/s] and current [A] under a constant command and load.

    From di/dt = 0 and τ_out = τ_L: i = τ_L / (η n Kt), ω = (Vm − R i) / (Kb n) with Vm = clip(G clip(u),
    ±V_supply). Valid while |i| < I_max and the rate governor is inactive (the caller checks).

    Parameters
    ----------
    command : array_like
        Command voltage u [V].
    load_torque : array_like
        Constant load torque at the output τ_L [N·m] (friction, etc.).
    motor : DcMotorParams
        The motor.
    """
    u = np.clip(np.asarray(command, dtype=float), -motor.command_limit, motor.command_limit)
    vm = np.clip(motor.amplifier_gain * u, -motor.supply_voltage, motor.supply_voltage)
    current = np.asarray(load_torque, dtype=float) / (motor.efficiency * motor.gear_ratio * motor.torque_constant)
    speed = (vm - motor.resistance * current) / (motor.back_emf_constant * motor.gear_ratio)
    return speed, current
