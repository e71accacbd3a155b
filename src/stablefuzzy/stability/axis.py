"""The sampled steer axis in the boundary layer: ZOH discretisation of the servo + axis, as a Lur'e system.

Between two control samples the command is held (zero-order hold, :mod:`stablefuzzy.simulate`). In the
linear region of the servo (current below I_max, rate governor inactive, |ω| ≤ ω_max) the steer axis obeys,
in the error coordinates e = γ_d − γ [rad], ė = ω_d − ω [rad/s] with γ̈_d = 0 (holds and ramps of the
trapezoid) and the motor current i [A]::

    ė' = −(k/Mω) i − (c/Mω) ė + w/Mω                     Mω ω̇ = k i − c ω − d  (eq. (1), steer row)
    e' = ė
    L i' = g (τ_h + τ_b) + Kb n ė − K̂b n ė_h − R i      the nominal inverse motor, held (actuation.py)

k = η n Kt [N·m/A] (actual), c = Cs2·v [N·m·s/rad] the speed-dependent viscous term of Q, g = R̂/(η̂ n K̂t)
[V/(N·m)] the nominal inverse's volts per newton-metre, Kb n the plant's back-EMF and K̂b n the inverse's
[V·s/rad] (compensated at the sample: V = g τ_h + K̂b n ω_k with ω_k = ω_d − ė_k; Kb moves with Kt over the box,
one constant in SI units), τ_b = (K̂b − Kb) n ω_d / g [N·m] what the compensation misses of the reference rate —
constant while γ̈_d = 0, it enters exactly as the held torque does (a bounded torque of the law's sector model,
:func:`~stablefuzzy.stability.sampled.certify_sampled`) — and w [N·m] everything else — dry friction τsf(v)
sgn ω, Cs1 ω², the drive coupling N v̇, c ω_d, the disturbance d — as a bounded input, |w| ≤ w̄.

The held pair h = (τ_h, ė_h) is the law's torque and the rate error at t_k (or at t_{k−1} with the
one-sample computation delay of ``Effects(delay=True)``). Exactly integrating over one period Ts
(:func:`discretise`, a matrix exponential of the augmented system) gives the discrete loop

    x_{k+1} = A x_k + B τ_k + (disturbance),   y_k = C x_k = s̄_k,

with x = (e, ė, i) [+ (τ_{k−1}, ė_{k−1}) with the delay] [+ z = ∫ê dt, the P(I+D)'s integral, which the
controller accumulates as z_{k+1} = z_k + ê_k Ts]. The surface is y = ė + λe (+ kᵢ N_s z), in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from stablefuzzy._checks import check_nonnegative, check_positive
from stablefuzzy.plant.params import DcMotorParams, PlantParams

__all__ = ["AxisParams", "SampledLoop", "axis_params", "discretise", "hull_remainder"]

#: Indices of the continuous state (e, ė, i).
E, EDOT, CUR = 0, 1, 2


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisParams:
    """The steer axis and servo in the linear region (module docstring).

    Attributes
    ----------
    inertia : float
        Mω [kg·m²].
    damping : float
        c = Cs2·v [N·m·s/rad] (≥ 0).
    torque_per_amp : float
        k = η n Kt [N·m/A].
    resistance, inductance : float
        R [Ω], L [H].
    back_emf : float
        Kb n of the plant [V·s/rad].
    inverse_gain : float
        g = R̂/(η̂ n K̂t) [V/(N·m)] of the nominal inverse motor.
    inverse_back_emf : float or None
        K̂b n of the nominal inverse [V·s/rad] (None: equal to ``back_emf``).
    """

    inertia: float
    damping: float
    torque_per_amp: float
    resistance: float
    inductance: float
    back_emf: float
    inverse_gain: float
    inverse_back_emf: float | None = None

    def __post_init__(self) -> None:
        check_positive("AxisParams", inertia=self.inertia, torque_per_amp=self.torque_per_amp,
                       resistance=self.resistance, inductance=self.inductance, inverse_gain=self.inverse_gain)
        check_nonnegative("AxisParams", damping=self.damping, back_emf=self.back_emf)
        check_nonnegative("AxisParams", inverse_back_emf=self.compensated_back_emf)

    @property
    def compensated_back_emf(self) -> float:
        """K̂b n [V·s/rad]: what the inverse compensates (``inverse_back_emf``, else the plant's)."""
        return self.back_emf if self.inverse_back_emf is None else self.inverse_back_emf

    @property
    def torque_ratio(self) -> float:
        """ρ = k g / R: delivered over commanded torque at steady current [-]."""
        return self.torque_per_amp * self.inverse_gain / self.resistance


def axis_params(plant: PlantParams, nominal_motor: DcMotorParams, *, speed: float) -> AxisParams:
    """The axis of ``plant`` driven through the inverse of ``nominal_motor`` at drive speed ``speed`` [m/s]."""
    m, v = plant.steer_motor, plant.vehicle
    k_hat = nominal_motor.efficiency * nominal_motor.gear_ratio * nominal_motor.torque_constant
    return AxisParams(inertia=v.steer_inertia, damping=v.cs2 * speed,
                      torque_per_amp=m.efficiency * m.gear_ratio * m.torque_constant, resistance=m.resistance,
                      inductance=m.inductance, back_emf=m.back_emf_constant * m.gear_ratio,
                      inverse_gain=nominal_motor.resistance / k_hat,
                      inverse_back_emf=nominal_motor.back_emf_constant * nominal_motor.gear_ratio)


@dataclass(frozen=True, slots=True)
class SampledLoop:
    """The discrete Lur'e loop x⁺ = (A + κ B C) x + …, y = C x (module docstring).

    Attributes
    ----------
    a : ndarray (n, n)
        Open loop with the held rate error (the back-EMF compensation) closed, τ = 0.
    b : ndarray (n,)
        Column of the law's torque τ_k [per N·m].
    c : ndarray (n,)
        Row of the surface y = s̄ [rad/s per state unit].
    continuous : ndarray (3, 3)
        Continuous matrix of (e, ė, i) (for the disturbance integral).
    disturbance : ndarray (3,)
        Continuous column of w [per N·m].
    embed : ndarray (n, 3)
        Maps the continuous (e, ė, i) into the discrete state (the disturbance acts there).
    period : float
        Ts [s].
    names : tuple of str
        State names.
    columns : tuple or None
        The disturbance's sub-interval columns and error bounds (:func:`stablefuzzy.stability.lmi.with_columns`).
    augmented : ndarray (5, 5) or None
        Continuous matrix of y = (e, ė, i, τ_h, ė_h) between two samples (the held pair constant).
    lift, lift_b : ndarray (5, n), (5,) or None
        y at the start of a period from the sample: y = lift x_k + lift_b τ_k.
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    continuous: NDArray[np.float64]
    disturbance: NDArray[np.float64]
    embed: NDArray[np.float64]
    period: float
    names: tuple[str, ...]
    columns: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    augmented: NDArray[np.float64] | None = None
    lift: NDArray[np.float64] | None = None
    lift_b: NDArray[np.float64] | None = None

    def closed(self, kappa: float) -> NDArray[np.float64]:
        """A + κ B C: the loop with the law replaced by the gain κ [N·m·s/rad]."""
        return self.a + kappa * np.outer(self.b, self.c)

    def row(self, name: str) -> NDArray[np.float64]:
        """Unit row selecting one state."""
        out = np.zeros(len(self.names))
        out[self.names.index(name)] = 1.0
        return out


def discretise(
    axis: AxisParams,
    *,
    period: float,
    lambda_: float,
    delay: bool = False,
    integral_gain: float = 0.0,
    input_scale: float = 1.0,
) -> SampledLoop:
    """Exact ZOH discretisation of the axis over one period with the law's torque held (module docstring).

    Parameters
    ----------
    axis : AxisParams
        The plant point.
    period : float
        Ts [s].
    lambda_ : float
        λ of s̄ = ė + λe [1/s].
    delay : bool
        One-sample computation delay (the held pair is that of the previous sample).
    integral_gain : float
        kᵢ [1/s] of the P(I+D) (0: none); its surface is s̄ = ė + λe + kᵢ N_s z, z = ∫ λe/N_s dt.
    input_scale : float
        N_s [rad/s] (only with the integral).
    """
    check_positive("discretise", period=period, lambda_=lambda_, input_scale=input_scale)
    check_nonnegative("discretise", integral_gain=integral_gain)
    ax = axis
    f = np.zeros((5, 5))  # (e, ė, i | τ_h, ė_h)
    f[E, EDOT] = 1.0
    f[EDOT, EDOT] = -ax.damping / ax.inertia
    f[EDOT, CUR] = -ax.torque_per_amp / ax.inertia
    f[CUR, EDOT] = ax.back_emf / ax.inductance
    f[CUR, CUR] = -ax.resistance / ax.inductance
    f[CUR, 3] = ax.inverse_gain / ax.inductance
    f[CUR, 4] = -ax.compensated_back_emf / ax.inductance
    phi = expm(f * period)
    ad, bh = phi[:3, :3], phi[:3, 3:]
    names = ["e", "edot", "i"]
    if integral_gain > 0:
        names.append("z")
    if delay:
        names += ["tau_prev", "edot_prev"]
    n = len(names)
    a = np.zeros((n, n))
    b = np.zeros(n)
    c = np.zeros(n)
    a[:3, :3] = ad
    c[E], c[EDOT] = lambda_, 1.0
    if integral_gain > 0:
        iz = names.index("z")
        a[iz, iz] = 1.0
        a[iz, E] = period * lambda_ / input_scale
        c[iz] = integral_gain * input_scale
    if delay:
        it, ie = names.index("tau_prev"), names.index("edot_prev")
        a[:3, it] = bh[:, 0]
        a[:3, ie] = bh[:, 1]
        a[ie, EDOT] = 1.0
        b[it] = 1.0
    else:
        a[:3, EDOT] += bh[:, 1]
        b[:3] = bh[:, 0]
    embed = np.zeros((n, 3))
    embed[:3, :3] = np.eye(3)
    w = np.zeros(3)
    w[EDOT] = 1.0 / ax.inertia
    lift, lift_b = np.zeros((5, n)), np.zeros(5)
    lift[:3, :3] = np.eye(3)
    if delay:
        lift[3, names.index("tau_prev")] = lift[4, names.index("edot_prev")] = 1.0
    else:
        lift[4, EDOT], lift_b[3] = 1.0, 1.0
    return SampledLoop(a=a, b=b, c=c, continuous=f[:3, :3].copy(), disturbance=w, embed=embed, period=float(period),
                       names=tuple(names), augmented=f, lift=lift, lift_b=lift_b)


def hull_remainder(loop: SampledLoop, r_phi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entrywise bounds of what A and B of ``loop``'s layout miss when e^{F Ts} misses at most ``r_phi`` (5, 5).

    A and B take e^{F Ts}'s blocks as :func:`discretise` assembles them — copies and sums, coefficients + 1 —
    so the same assembly of the bounds bounds theirs (:mod:`.box`); the constant entries (the integral's row,
    the delay's shift) miss nothing.
    """
    n = len(loop.names)
    r_a, r_b = np.zeros((n, n)), np.zeros(n)
    r_a[:3, :3] = r_phi[:3, :3]
    if "tau_prev" in loop.names:
        r_a[:3, loop.names.index("tau_prev")] = r_phi[:3, 3]
        r_a[:3, loop.names.index("edot_prev")] = r_phi[:3, 4]
    else:
        r_a[:3, EDOT] += r_phi[:3, 4]
        r_b[:3] = r_phi[:3, 3]
    return r_a, r_b
