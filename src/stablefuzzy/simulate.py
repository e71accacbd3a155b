"""Batched sampled-data simulation: controller every control period, zero-order hold, fixed-step RK4.

Each control sample t_k = k·Ts (k = 0 … n, n = t_final/Ts):

1. the sensors read the true state (:class:`~stablefuzzy.plant.effects.MeasurementModel`: noise, quantisation);
2. the controller maps the measurement and the reference sample to command voltages (batch, 2) [V];
3. the voltages are held (ZOH) — the previous sample's ones with the one-sample computation delay (the first
   interval then holds the first command, as if the loop had been running before t = 0) — while the
   compiled kernel :func:`~stablefuzzy.plant.kernel.rk4_interval` advances the whole batch by Ts/plant_dt
   classical RK4 steps of plant_dt.

Each member has its own parameters (a :class:`~stablefuzzy.plant.params.PlantBatch`). A non-finite state or
one beyond :class:`StateBounds` raises :class:`~stablefuzzy.errors.SimulationDiverged` naming the time and the
batch index (or, with ``on_divergence="stop"``, freezes that member, NaNs its later samples and reports it in
``success``).

Memory: ``record="full"`` keeps every field at every ``record_every``-th control sample (never at plant steps);
``"metrics"`` keeps only reference, error, voltage, current, s and V; ``"summary"`` keeps no trajectory, only
the :class:`SimulationSummary` reductions accumulated over every control sample, so memory is O(batch).
``chunk_size`` runs the members in chunks (the controller's parameters must then broadcast over any batch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy._atomic import atomic_write
from stablefuzzy._jit import notice_first_compilation
from stablefuzzy.controllers.base import DEFAULT_SLIDING_LAMBDA, Controller, Measurement
from stablefuzzy.errors import ParameterError, SimulationDiverged
from stablefuzzy.metrics.running import RunningSummary, SimulationSummary
from stablefuzzy.metrics.steering import tracking_metrics
from stablefuzzy.plant.agv import (
    CURRENT,
    DRIVE,
    GAMMA,
    GAMMA_MOTOR,
    N_STATE,
    OMEGA,
    OMEGA_MOTOR,
    POSITION,
    STATE_NAMES,
    STEER,
    VELOCITY,
    X,
    cruise_state,
    inertia_batch,
)
from stablefuzzy.plant.effects import DEFAULT_EFFECTS, Effects, MeasurementModel, check_plant, plant_arrays
from stablefuzzy.plant.kernel import BEYOND_CURRENT, BEYOND_GAMMA, BEYOND_OMEGA, BEYOND_SPEED, NONFINITE, rk4_interval
from stablefuzzy.plant.params import (
    DRIVE_MOTOR,
    M_ETA,
    M_GEAR,
    M_KT,
    M_UMAX,
    P_MASS,
    P_R,
    STEER_MOTOR,
    PlantBatch,
    PlantParams,
    as_batch,
)
from stablefuzzy.plant.steer_shape import shape_tables
from stablefuzzy.references import Reference, ReferenceTrajectory

__all__ = ["SimulationResult", "SimulationSummary", "StateBounds", "simulate"]

_RK4_LIMIT = 2.5  # |λ| dt below RK4's real stability limit 2.785 with a margin


@dataclass(frozen=True, slots=True)
class StateBounds:
    """Physical bounds; leaving them means the simulation diverged.

    Attributes
    ----------
    steer_angle : float
        |γ| [rad] (default π/2: road wheels across the car).
    steer_rate : float
        |ω|, |ω_motor| [rad/s] (default 50, ≈ 10× the servo's free rate).
    speed : float
        |v| [m/s] (default 30, ≈ 5× the drive's free speed).
    current : float
        |i| of either motor [A] (default 2000, far above both current limits).
    """

    steer_angle: float = math.pi / 2
    steer_rate: float = 50.0
    speed: float = 30.0
    current: float = 2000.0

    def __post_init__(self) -> None:
        for f in fields(self):
            x = getattr(self, f.name)
            if not (isinstance(x, int | float) and math.isfinite(x) and x > 0):
                raise ParameterError(f"StateBounds.{f.name} = {x!r}: must be a finite number > 0")

    def array(self) -> NDArray[np.float64]:
        return np.array([self.steer_angle, self.steer_rate, self.speed, self.current])


_CAUSE = {
    NONFINITE: "non-finite state (NaN/Inf)",
    BEYOND_GAMMA: "steer angle |γ| beyond StateBounds.steer_angle",
    BEYOND_OMEGA: "steer rate |ω| beyond StateBounds.steer_rate",
    BEYOND_SPEED: "speed |v| beyond StateBounds.speed",
    BEYOND_CURRENT: "motor current |i| beyond StateBounds.current",
}


@dataclass(frozen=True, slots=True, eq=False)
class SimulationResult:
    """The outcome of :func:`simulate`. Trajectories are sampled at the recorded control samples ``t``.

    Attributes
    ----------
    t : numpy.ndarray
        (n_rec,) recorded sample times [s] (empty with ``record="summary"``).
    states : numpy.ndarray or None
        (batch, n_rec, N_STATE) true states (layout of :mod:`stablefuzzy.plant.agv`); ``"full"`` only.
    measurements : Measurement or None
        (batch, n_rec, 2) what the controller saw; ``"full"`` only.
    reference : Reference or None
        (1, n_rec, 2) θ_d, θ̇_d, θ̈_d.
    error : numpy.ndarray or None
        (batch, n_rec, 2) e = θ_d − θ of the true state [m, rad].
    voltage : numpy.ndarray or None
        (batch, n_rec, 2) controller command [V] (as computed at t_k, before the delay effect).
    current : numpy.ndarray or None
        (batch, n_rec, 2) motor currents [A].
    torque : numpy.ndarray or None
        (batch, n_rec, 2) motor output torques η n Kt i [N·m]; ``"full"`` only.
    sliding : numpy.ndarray or None
        (batch, n_rec, 2) s = (θ̇ − θ̇_d) + λ (θ − θ_d), eq. (5) [m/s, rad/s].
    lyapunov : numpy.ndarray or None
        (batch, n_rec) V = ½ sᵀ M s, eq. (6) (mixed units as the paper's M; steer part in J).
    summary : SimulationSummary
        Reductions over every control sample.
    success : numpy.ndarray
        (batch,) False for members that diverged (``on_divergence="stop"``).
    message : str
        "ok" or the divergence report.
    control_period, plant_dt : float
        [s].
    sliding_lambda : numpy.ndarray
        (2,) λ used for s [1/s].
    voltage_limit : numpy.ndarray
        (batch, 2) command limit of each member's motors [V].
    """

    t: NDArray[np.float64]
    states: NDArray[np.float64] | None
    measurements: Measurement | None
    reference: Reference | None
    error: NDArray[np.float64] | None
    voltage: NDArray[np.float64] | None
    current: NDArray[np.float64] | None
    torque: NDArray[np.float64] | None
    sliding: NDArray[np.float64] | None
    lyapunov: NDArray[np.float64] | None
    summary: SimulationSummary
    success: NDArray[np.bool_]
    message: str
    control_period: float
    plant_dt: float
    sliding_lambda: NDArray[np.float64]
    voltage_limit: NDArray[np.float64]

    def metrics(self, *, cutoff: float = 5.0) -> dict[str, Any]:
        """The steer channel's tracking and effort metrics (:func:`stablefuzzy.metrics.tracking_metrics`).

        Floats for a single member, (batch,) arrays otherwise. Needs recorded error and voltage
        (``record="full"`` or ``"metrics"``); with ``record="summary"`` use :attr:`summary`.
        """
        if self.error is None or self.voltage is None:
            raise ParameterError("SimulationResult.metrics: nothing recorded (record='summary'); read .summary")
        e, u = self.error[..., STEER], self.voltage[..., STEER]
        limits = np.unique(self.voltage_limit[:, STEER])
        if limits.size != 1:  # members with different command limits
            return self._per_member(cutoff)
        one = e.shape[0] == 1
        return tracking_metrics(self.t, e[0] if one else e, u[0] if one else u, voltage_limit=float(limits[0]),
                                cutoff=cutoff)

    def _per_member(self, cutoff: float) -> dict[str, Any]:
        assert self.error is not None and self.voltage is not None
        rows = [tracking_metrics(self.t, self.error[b, :, STEER], self.voltage[b, :, STEER],
                                 voltage_limit=float(self.voltage_limit[b, STEER]), cutoff=cutoff)
                for b in range(self.error.shape[0])]
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}

    def _arrays(self) -> dict[str, NDArray]:
        out: dict[str, NDArray] = {"t": self.t}
        for name in ("states", "error", "voltage", "current", "torque", "sliding", "lyapunov"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        if self.measurements is not None:
            out["measured_position"], out["measured_velocity"] = self.measurements
        if self.reference is not None:
            for key, arr in zip(("position", "velocity", "acceleration"), self.reference, strict=True):
                out[f"reference_{key}"] = arr
        for f in fields(self.summary):
            out[f"summary_{f.name}"] = getattr(self.summary, f.name)
        out["success"] = self.success
        out["control_period"] = np.array(self.control_period)
        out["plant_dt"] = np.array(self.plant_dt)
        out["sliding_lambda"] = self.sliding_lambda
        out["message"] = np.array(self.message)
        return out

    def save_npz(self, path: str | Path) -> None:
        """Write every recorded array to ``path`` (.npz), atomically (temporary file, then rename)."""
        with atomic_write(path, binary=True) as fh:
            np.savez(fh, **self._arrays())  # type: ignore[arg-type]  # numpy's stub: savez(file, *arrays, allow_pickle)

    def save_csv(self, path: str | Path) -> None:
        """Write a long table (one row per member and recorded sample), atomically.

        Columns: member, t, then every recorded array per component (``states_gamma``, ``voltage_steer``, …).
        With ``record="summary"`` the table has one row per member with the summary fields instead.
        """
        batch, n = self.success.shape[0], self.t.size
        if n:
            cols = [("member", np.repeat(np.arange(batch)[:, None], n, axis=1)),
                    ("t", np.broadcast_to(self.t, (batch, n)))]
            items = [(k, np.broadcast_to(a, (batch, n, *a.shape[2:]))) for k, a in self._arrays().items()
                     if a.ndim >= 2 and not k.startswith("summary_")]
        else:
            cols = [("member", np.arange(batch)), ("success", self.success.astype(float))]
            items = [(f.name, getattr(self.summary, f.name)) for f in fields(self.summary)]
        for name, arr in items:
            if arr.ndim == (2 if n else 1):
                cols.append((name, arr))
            else:
                labels = STATE_NAMES if arr.shape[-1] == N_STATE else ("drive", "steer")
                cols += [(f"{name}_{c}", arr[..., j]) for j, c in enumerate(labels)]
        table = np.column_stack([a.reshape(-1) for _, a in cols])
        with atomic_write(path) as fh:
            np.savetxt(fh, table, delimiter=",", header=",".join(c for c, _ in cols), comments="", fmt="%.17g")


def _initial_state(initial_state: ArrayLike | None, plant: PlantBatch, ref0: Reference) -> NDArray:
    batch = plant.size
    if initial_state is None:
        x0 = cruise_state(plant, float(ref0.velocity[0, DRIVE]))
        x0[:, X] = ref0.position[0, DRIVE]
        x0[:, GAMMA] = x0[:, GAMMA_MOTOR] = ref0.position[0, STEER]
        x0[:, OMEGA] = x0[:, OMEGA_MOTOR] = ref0.velocity[0, STEER]
        return x0
    a = np.asarray(initial_state, dtype=float)
    try:
        x0 = np.array(np.broadcast_to(a, (batch, N_STATE)), order="C")
    except ValueError:
        raise ParameterError(f"initial_state must broadcast to ({batch}, {N_STATE}), got {a.shape}") from None
    if not np.all(np.isfinite(x0)):
        raise ParameterError("initial_state must be finite")
    return x0


def _intervals(t_final: float, control_period: float, plant_dt: float) -> tuple[int, int]:
    for name, x in (("t_final", t_final), ("control_period", control_period), ("plant_dt", plant_dt)):
        if not (isinstance(x, int | float) and math.isfinite(x) and x > 0):
            raise ParameterError(f"{name} = {x!r}: must be a finite number > 0")
    n_sub = round(control_period / plant_dt)
    if n_sub < 1 or abs(n_sub * plant_dt - control_period) > 1e-9 * control_period:
        raise ParameterError(f"plant_dt = {plant_dt!r} must divide control_period = {control_period!r}")
    n = round(t_final / control_period)
    if abs(n * control_period - t_final) > 1e-9 * max(t_final, control_period):
        raise ParameterError(f"t_final = {t_final!r} must be a multiple of control_period = {control_period!r}")
    return n, n_sub


def _control_period(controller: Controller, control_period: float | None) -> float:
    """Ts [s]: the one given, which must agree with the controller's, or the controller's."""
    if not (callable(getattr(controller, "reset", None)) and callable(getattr(controller, "step", None))):
        hint = ("; a steer law is not a controller: wrap it in SteerController(law=…, lambda_=…, actuator=…, "
                "drive=…, control_period=…) or take one from design_controllers()"
                if callable(getattr(controller, "torque", None)) else "")
        raise TypeError(f"simulate: controller must be a Controller (reset and step), got a "
                        f"{type(controller).__name__}{hint}")
    period = getattr(controller, "control_period", None)
    if control_period is None:
        if period is None:
            raise ParameterError("control_period is required: the controller has no control_period")
        return float(period)
    if period is not None and abs(float(period) - control_period) > 1e-12 * control_period:
        raise ParameterError(f"control_period = {control_period!r} differs from the controller's {period!r}")
    return float(control_period)


def _check_options(
    *, record: str, on_divergence: str, record_every: int, effects: Effects, seed: int | None, chunk_size: int | None
) -> None:
    """Raise ParameterError naming the first option of :func:`simulate` that is not allowed."""
    if record not in ("full", "metrics", "summary"):
        raise ParameterError(f"record = {record!r}; allowed: full, metrics, summary")
    if on_divergence not in ("raise", "stop"):
        raise ParameterError(f"on_divergence = {on_divergence!r}; allowed: raise, stop")
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise ParameterError(f"record_every = {record_every!r}: must be an integer >= 1")
    if effects.random and seed is None:
        raise ParameterError("the effects draw random numbers (noise or road grade): pass an explicit seed")
    if chunk_size is not None and int(chunk_size) < 1:
        raise ParameterError(f"chunk_size = {chunk_size!r}: must be >= 1")


def _check_step(plant: PlantBatch, plant_dt: float) -> None:
    """The RK4 step must resolve the plant's fastest (stiff) rates."""
    for name, rate in plant.stiff_rates.items():
        if float(np.max(rate)) * plant_dt > _RK4_LIMIT:
            raise ParameterError(f"plant_dt = {plant_dt!r} s is too long for the {name} = {float(np.max(rate)):.4g} "
                                 f"1/s (RK4 needs rate·dt ≤ {_RK4_LIMIT}); use ≤ {_RK4_LIMIT / np.max(rate):.3g} s")


def simulate(
    plant: PlantParams | PlantBatch,
    controller: Controller,
    reference: ReferenceTrajectory,
    *,
    t_final: float,
    control_period: float | None = None,
    plant_dt: float = 1e-3,
    effects: Effects = DEFAULT_EFFECTS,
    seed: int | None = None,
    initial_state: ArrayLike | None = None,
    record: Literal["full", "metrics", "summary"] = "full",
    record_every: int = 1,
    sliding_lambda: ArrayLike | None = None,
    bounds: StateBounds = StateBounds(),
    on_divergence: Literal["raise", "stop"] = "raise",
    chunk_size: int | None = None,
    member_offset: int = 0,
    member_period: int | None = None,
) -> SimulationResult:
    """Simulate a batch of plants under a sampled-data controller.

    Parameters
    ----------
    plant : PlantParams or PlantBatch
        One plant or a batch (each member its own parameters).
    controller : Controller
        Called every control period with the measurement and the reference sample.
    reference : ReferenceTrajectory
        θ_d(t) for both channels (held beyond its last breakpoint).
    t_final : float
        End time [s], a multiple of the control period.
    control_period : float, optional
        Ts [s]; defaults to ``controller.control_period`` and must agree with it.
    plant_dt : float
        RK4 step [s]; must divide Ts (default 1 ms).
    effects : Effects
        Plant and sensor effects (default: only the steer rate limit, see :mod:`stablefuzzy.plant.effects`).
    seed : int, optional
        Seed of the random effects (noise, road grade); required when one is on.
    initial_state : array_like, optional
        (N_STATE,) or (batch, N_STATE) (a single plant is then repeated over the batch); default: on the
        reference at t = 0 (x, γ, ω) in drive equilibrium (:func:`~stablefuzzy.plant.agv.cruise_state`).
    record : {"full", "metrics", "summary"}
        What to keep (see module notes).
    record_every : int
        Keep every k-th control sample (k = 0, record_every, …).
    sliding_lambda : array_like, optional
        λ (2,) or scalar [1/s] for s of eq. (5); default ``controller.sliding_lambda`` if it has one, else
        :data:`~stablefuzzy.controllers.base.DEFAULT_SLIDING_LAMBDA` (5 1/s).
    bounds : StateBounds
        Divergence bounds.
    on_divergence : {"raise", "stop"}
        Raise :class:`SimulationDiverged`, or freeze the member and continue.
    chunk_size : int, optional
        Simulate the members in chunks of this size.
    member_offset : int
        Number of the first member in the random effects' streams (≥ 0): member i draws the noise and road of
        member ``member_offset + i``, so a batch cut from a larger one at ``member_offset`` sees the same effects.
    member_period : int, optional
        Member i draws those of member ``member_offset + i mod member_period`` instead: a batch of the same
        ``member_period`` plants repeated under several laws (blocks) gives every block the effects of one run.

    Returns
    -------
    SimulationResult
    """
    batch_plant = as_batch(plant)
    control_period = _control_period(controller, control_period)
    n, n_sub = _intervals(t_final, control_period, plant_dt)
    _check_options(record=record, on_divergence=on_divergence, record_every=record_every, effects=effects,
                   seed=seed, chunk_size=chunk_size)
    if isinstance(member_offset, bool) or not isinstance(member_offset, int | np.integer) or member_offset < 0:
        raise ParameterError(f"member_offset = {member_offset!r}: must be an integer >= 0")
    if member_period is not None and (isinstance(member_period, bool) or not isinstance(member_period, int | np.integer)
                                      or member_period < 1):
        raise ParameterError(f"member_period = {member_period!r}: must be an integer >= 1 (or None)")
    if initial_state is not None and batch_plant.size == 1:
        rows = np.atleast_2d(np.asarray(initial_state, dtype=float)).shape[0]
        if rows > 1:  # one plant, several initial states: broadcast the plant
            batch_plant = PlantBatch(np.repeat(batch_plant.values, rows, axis=0))
    values = batch_plant.values
    check_plant(effects, values)
    _check_step(batch_plant, plant_dt)
    if sliding_lambda is None:
        sliding_lambda = getattr(controller, "sliding_lambda", DEFAULT_SLIDING_LAMBDA)
    lam = np.array(np.broadcast_to(np.asarray(sliding_lambda, dtype=float), (2,)))
    t_samples = np.arange(n + 1) * control_period
    ref = reference.evaluate(t_samples)
    x0 = _initial_state(initial_state, batch_plant, Reference(*(a[:1] for a in ref)))
    batch = values.shape[0]
    rec_idx = np.arange(0, n + 1, record_every) if record != "summary" else np.arange(0)
    rec = _Record(record, batch, rec_idx.size)
    summary = RunningSummary(batch)
    success = np.ones(batch, dtype=bool)
    messages: list[str] = []
    size = batch if chunk_size is None else int(chunk_size)
    setup = _Setup(controller, ref, effects, seed, n, n_sub, control_period, plant_dt, lam, bounds.array(),
                   record_every, on_divergence, int(member_offset), member_period)
    notice_first_compilation()
    for start in range(0, batch, size):
        part = slice(start, min(start + size, batch))
        _run(setup, values[part], x0[part], part, rec, summary, success, messages)
    ref_rec = Reference(*(a[rec_idx][None] for a in ref)) if record != "summary" else None
    return SimulationResult(
        t=np.asarray(t_samples[rec_idx], dtype=np.float64), states=rec.get("states"),
        measurements=Measurement(rec.arrays["y_pos"], rec.arrays["y_vel"]) if record == "full" else None,
        reference=ref_rec, error=rec.get("error"), voltage=rec.get("voltage"), current=rec.get("current"),
        torque=rec.get("torque"), sliding=rec.get("sliding"), lyapunov=rec.get("lyapunov"),
        summary=summary.result(), success=success, message="; ".join(messages) or "ok",
        control_period=float(control_period), plant_dt=float(plant_dt), sliding_lambda=lam,
        voltage_limit=np.stack([values[:, DRIVE_MOTOR + M_UMAX], values[:, STEER_MOTOR + M_UMAX]], axis=1),
    )


@dataclass(frozen=True, slots=True)
class _Setup:
    """What every chunk of a run shares."""

    controller: Controller
    ref: Reference
    effects: Effects
    seed: int | None
    n: int
    n_sub: int
    period: float
    dt: float
    lam: NDArray[np.float64]
    bounds: NDArray[np.float64]
    every: int
    on_divergence: str
    member_offset: int
    member_period: int | None


class _Record:
    _FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {
        "full": ("states", "y_pos", "y_vel", "error", "voltage", "current", "torque", "sliding", "lyapunov"),
        "metrics": ("error", "voltage", "current", "sliding", "lyapunov"),
        "summary": (),
    }
    _WIDTH: ClassVar[dict[str, int]] = {"states": N_STATE, "lyapunov": 0}

    def __init__(self, mode: str, batch: int, n_rec: int) -> None:
        self.arrays = {}
        for name in self._FIELDS[mode]:
            width = self._WIDTH.get(name, 2)
            self.arrays[name] = np.full((batch, n_rec, width) if width else (batch, n_rec), np.nan)

    def get(self, name: str) -> NDArray | None:
        return self.arrays.get(name)

    def put(self, part: slice, j: int, alive: NDArray | None, **values: NDArray) -> None:
        """Store sample ``j``; members not ``alive`` (None: all alive) get NaN."""
        for name, arr in self.arrays.items():
            if alive is None:
                arr[part, j] = values[name]
            else:
                arr[part, j] = np.where(alive if arr.ndim == 2 else alive[:, None], values[name], np.nan)


def _run(setup: _Setup, values: NDArray, x0: NDArray, part: slice, rec: _Record, summary: RunningSummary,
         success: NDArray, messages: list[str]) -> None:
    """One chunk of members ``part`` (global indices); writes into ``rec``, ``summary``, ``success``."""
    controller, ref, effects, seed, n, n_sub, period, dt, lam, bounds, every, on_divergence, first, cycle = (
        getattr(setup, f.name) for f in fields(setup))
    offset = part.start
    batch = values.shape[0]
    numbers = first + offset if cycle is None else first + np.arange(offset, offset + batch) % cycle
    fx, dist, grade = plant_arrays(effects, values[:, P_MASS], values[:, P_R], seed, numbers)
    measure = MeasurementModel(effects, batch, seed, numbers)
    shapes = shape_tables(values)
    state = np.array(x0, dtype=float, order="C")
    m = np.empty((batch, 2, 2))
    gain = np.stack([values[:, b + M_ETA] * values[:, b + M_GEAR] * values[:, b + M_KT]
                     for b in (DRIVE_MOTOR, STEER_MOTOR)], axis=1)
    limit = np.stack([values[:, DRIVE_MOTOR + M_UMAX], values[:, STEER_MOTOR + M_UMAX]], axis=1)
    status = np.zeros(batch, dtype=np.int64)
    fail_time = np.full(batch, np.nan)
    alive = np.ones(batch, dtype=bool)
    all_alive = True
    work = np.empty((5, batch, N_STATE))  # RK4 stages k1..k4 and the stage states
    cstate = controller.reset(batch)
    u_prev = np.zeros((batch, 2))
    for k in range(n + 1):
        t = k * period
        y = Measurement(*measure(state[:, POSITION].copy(), state[:, VELOCITY].copy()))  # state changes in place
        r = Reference(ref.position[k:k + 1], ref.velocity[k:k + 1], ref.acceleration[k:k + 1])
        u, cstate = controller.step(cstate, t, y, r)
        u = np.ascontiguousarray(u, dtype=float)
        if u.shape != (batch, 2):
            raise ParameterError(f"controller returned voltages of shape {u.shape}, expected ({batch}, 2)")
        bad_u = None if np.isfinite(u).all() else alive & ~np.all(np.isfinite(u), axis=1)  # (the usual case first)
        if bad_u is not None and bad_u.any():
            all_alive = False
            status[bad_u] = NONFINITE
            _diverged(np.flatnonzero(bad_u), t, "controller output is not finite", offset=offset,
                      on_divergence=on_divergence, alive=alive, success=success, messages=messages)
            u = np.where(np.isfinite(u), u, 0.0)
        e = r.position - state[:, POSITION]
        s = (state[:, VELOCITY] - r.velocity) - lam * e
        inertia_batch(state, values, shapes, m)  # M(θ) of eq. (1) at this sample
        lyap = 0.5 * np.einsum("bi,bij,bj->b", s, m, s)  # V = ½ sᵀ M s, eq. (6)
        current = state[:, CURRENT]
        mask = None if all_alive else alive
        summary.add(part, alive=mask, e=e, u=u, u_prev=u_prev, first=k == 0, limit=limit, current=current,
                    lyap=lyap, state=state, dt=period)
        if rec.arrays and k % every == 0:
            rec.put(part, k // every, mask, states=state, y_pos=y.position, y_vel=y.velocity, error=e, voltage=u,
                    current=current, torque=gain * current, sliding=s, lyapunov=lyap)
        if k == n:
            break
        if k == 0:
            u_prev = u  # with the delay, the first interval holds the first command (no earlier one exists)
        rk4_interval(state, u_prev if effects.delay else u, values, fx, dist, grade, shapes, t, dt, n_sub, bounds,
                     status, fail_time, work)
        new = alive & (status != 0) if status.any() else None  # (no member failed: the usual case first)
        if new is not None and new.any():
            all_alive = False
            idx = np.flatnonzero(new)
            first = idx[np.argmin(fail_time[idx])]  # the earliest failure (lowest index among equal times)
            _diverged(idx, float(fail_time[first]), _CAUSE[int(status[first])], offset=offset,
                      on_divergence=on_divergence, alive=alive, success=success, messages=messages, first=int(first))
        u_prev = u


def _diverged(idx: NDArray, t: float, cause: str, *, offset: int, on_divergence: str, alive: NDArray,
              success: NDArray, messages: list[str], first: int | None = None) -> None:
    """Report the members ``idx`` (chunk indices) diverged at ``t``: raise, or freeze them and note it."""
    first = (int(idx[0]) if first is None else first) + offset
    text = f"simulation diverged at t = {t:.6g} s in batch member {first}: {cause}"
    if idx.size > 1:
        text += f" (and {idx.size - 1} more members)"
    if on_divergence == "raise":
        raise SimulationDiverged(text, time=t, batch_index=first)
    alive[idx] = False
    success[idx + offset] = False
    messages.append(text)
