"""python-control blocks: the AGV as a continuous ``nlsys``, any controller as a discrete-time ``nlsys``.

:func:`plant_system`
    The plant of eq. (1)–(2) with its actuators and effects — states :data:`~stablefuzzy.plant.agv.STATE_NAMES`,
    inputs the command voltages ``u_drive``, ``u_steer`` [V], outputs the measurements ``x`` [m], ``gamma``
    [rad], ``v`` [m/s], ``omega`` [rad/s] (quantised if the effects say so), parameters the
    :data:`~stablefuzzy.plant.params.PARAMETER_NAMES` of a :class:`~stablefuzzy.plant.params.PlantParams`.
    Its right-hand side is :func:`stablefuzzy.plant.kernel.state_derivative`, the one the simulator integrates.
:func:`controller_system`
    Any object of the controller protocol (``reset``, ``step``, ``control_period``; see
    :mod:`stablefuzzy.controllers.base`) as a discrete-time system with ``dt = control_period``: inputs the
    measurements then the reference sample (``x_d``, ``gamma_d``, ``v_d``, ``omega_d``, ``a_d``, ``alpha_d``),
    outputs the voltages, states the controller's state flattened (its NamedTuples of (1, …) arrays).
:func:`sampled_plant`
    python-control interconnects only systems of one timebase, so a sampled-data loop connects the discrete
    controller to the plant *sampled with a zero-order hold*: a discrete system whose update integrates the
    continuous block over one control period, input held, with :func:`control.input_output_response`
    (``solve_ivp``, tolerances explicit).
:func:`closed_loop` / :func:`closed_loop_response`
    :func:`control.interconnect` of the two, and its :func:`control.input_output_response` at the control
    samples — which reproduces :func:`stablefuzzy.simulate.simulate` (same loop: measure, step, hold).

python-control is an optional dependency (``pip install 'stablefuzzy[control]'``); it is imported when this
module is.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

try:
    import control
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "stablefuzzy.interop.control needs python-control: pip install 'stablefuzzy[control]'") from exc

from stablefuzzy.controllers.base import Controller, Measurement
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.agv import N_STATE, POSITION, STATE_NAMES, VELOCITY
from stablefuzzy.plant.effects import DEFAULT_EFFECTS, Effects, MeasurementModel
from stablefuzzy.plant.kernel import state_derivative
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantBatch, PlantParams
from stablefuzzy.references import Reference, ReferenceTrajectory

__all__ = [
    "MEASUREMENT_NAMES",
    "REFERENCE_NAMES",
    "VOLTAGE_NAMES",
    "closed_loop",
    "closed_loop_response",
    "controller_system",
    "plant_system",
    "sampled_plant",
]

VOLTAGE_NAMES = ("u_drive", "u_steer")
MEASUREMENT_NAMES = ("x", "gamma", "v", "omega")
REFERENCE_NAMES = ("x_d", "gamma_d", "v_d", "omega_d", "a_d", "alpha_d")


class _PlantCache:
    """The PlantBatch of a parameter dict, rebuilt only when the parameters change (validation is costly)."""

    def __init__(self) -> None:
        self.key: tuple[float, ...] | None = None
        self.batch: PlantBatch | None = None

    def __call__(self, params: dict[str, Any]) -> PlantBatch:
        key = tuple(float(params[n]) for n in PARAMETER_NAMES)
        if key != self.key:
            self.batch = PlantBatch(np.array(key)[None, :])
            self.key = key
        assert self.batch is not None
        return self.batch


def plant_system(plant: PlantParams, *, effects: Effects = DEFAULT_EFFECTS, seed: int | None = None,
                 name: str = "agv") -> control.NonlinearIOSystem:
    """The AGV as a continuous-time ``nlsys`` (module docstring); ``params`` default to ``plant``'s values.

    Effects that draw random numbers in the loop (measurement noise) or change the loop (``delay``) are not
    blocks of this system and raise :class:`~stablefuzzy.errors.ParameterError`; disturbances and road grade
    enter the right-hand side through :func:`~stablefuzzy.plant.kernel.state_derivative` (``seed`` as there).
    """
    if effects.noise is not None or effects.delay:
        raise ParameterError("plant_system: measurement noise and the computation delay are not supported "
                             "(they are not deterministic blocks of the plant)")
    batch_of = _PlantCache()
    measure = MeasurementModel(effects, 1, None)

    def updfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        return state_derivative(x[None, :], np.asarray(u, dtype=float)[None, :], batch_of(params), t=float(t),
                                effects=effects, seed=seed)[0]

    def outfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        s = np.asarray(x, dtype=float)[None, :]
        position, velocity = measure(s[:, POSITION], s[:, VELOCITY])
        return np.concatenate([position[0], velocity[0]])

    values = dict(zip(PARAMETER_NAMES, plant.to_array().tolist(), strict=True))
    return control.nlsys(updfcn, outfcn, name=name, states=list(STATE_NAMES), inputs=list(VOLTAGE_NAMES),
                         outputs=list(MEASUREMENT_NAMES), params=values, dt=0)


def _leaves(state: Any) -> list[NDArray[np.float64]]:
    if isinstance(state, tuple):
        return [leaf for item in state for leaf in _leaves(item)]
    arr = np.asarray(state, dtype=float)
    if arr.dtype.kind != "f":  # pragma: no cover - asarray(float) either works or raises
        raise ParameterError(f"controller state leaf {state!r} is not numeric")
    return [arr]


def _rebuild(template: Any, flat: NDArray[np.float64], pos: int) -> tuple[Any, int]:
    """A state shaped as ``template`` (tuples / NamedTuples of arrays) from ``flat[pos:]``; the next position."""
    if isinstance(template, tuple):
        items = []
        for item in template:
            value, pos = _rebuild(item, flat, pos)
            items.append(value)
        return (type(template)(*items) if hasattr(template, "_fields") else tuple(items)), pos
    arr = np.asarray(template, dtype=float)
    return flat[pos:pos + arr.size].reshape(arr.shape).copy(), pos + arr.size


def _flatten(state: Any) -> NDArray[np.float64]:
    leaves = _leaves(state)
    return np.concatenate([a.ravel() for a in leaves]) if leaves else np.zeros(0)


def _signals(u: NDArray) -> tuple[Measurement, Reference]:
    u = np.asarray(u, dtype=float)
    y = Measurement(u[None, 0:2], u[None, 2:4])
    r = Reference(u[None, 4:6], u[None, 6:8], u[None, 8:10])
    return y, r


def controller_system(controller: Controller, *, name: str = "controller") -> control.NonlinearIOSystem:
    """A controller of the protocol as a discrete-time ``nlsys`` with ``dt = controller.control_period``.

    Inputs: :data:`MEASUREMENT_NAMES` then :data:`REFERENCE_NAMES`; outputs :data:`VOLTAGE_NAMES` (the step's
    voltage, which depends on the current input); states ``name.s0 …`` the flattened ``reset(1)`` state.
    The controller object is used as it is: ``reset`` gives the initial state, ``step`` both the output and the
    update, so any controller following the protocol (and any refactoring of one) keeps working.
    """
    template = controller.reset(1)
    n_states = _flatten(template).size
    period = float(controller.control_period)

    def outfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        y, r = _signals(u)
        voltage, _ = controller.step(_rebuild(template, np.asarray(x, dtype=float), 0)[0], float(t), y, r)
        return np.asarray(voltage, dtype=float).reshape(2)

    def updfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        y, r = _signals(u)
        _, state = controller.step(_rebuild(template, np.asarray(x, dtype=float), 0)[0], float(t), y, r)
        return _flatten(state)

    return control.nlsys(updfcn, outfcn, name=name, states=[f"s{k}" for k in range(n_states)],
                         inputs=list(MEASUREMENT_NAMES + REFERENCE_NAMES), outputs=list(VOLTAGE_NAMES), dt=period)


def sampled_plant(plant: control.NonlinearIOSystem, period: float, *, rtol: float = 1e-10, atol: float = 1e-12,
                  method: str = "DOP853") -> control.NonlinearIOSystem:
    """``plant`` (continuous) sampled with a zero-order hold at ``period`` [s]: a discrete ``nlsys``.

    The update integrates the continuous block from t to t + period with the input held, by
    :func:`control.input_output_response` (``solve_ivp`` with ``method``, ``rtol``, ``atol``); the output is
    the continuous block's output at the sample.
    """
    def updfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        held = np.repeat(np.asarray(u, dtype=float)[:, None], 2, axis=1)
        resp = control.input_output_response(
            plant, [t, t + period], held, x, params=params, solve_ivp_method=method,
            solve_ivp_kwargs={"rtol": rtol, "atol": atol})
        return resp.states[:, -1]

    def outfcn(t: float, x: NDArray, u: NDArray, params: dict[str, Any]) -> NDArray:
        return plant.output(t, x, u, params)

    return control.nlsys(updfcn, outfcn, name=f"{plant.name}_zoh", states=plant.state_labels,
                         inputs=plant.input_labels, outputs=plant.output_labels, params=plant.params, dt=period)


def closed_loop(plant: PlantParams, controller: Controller, *, effects: Effects = DEFAULT_EFFECTS,
                seed: int | None = None, rtol: float = 1e-10, atol: float = 1e-12) -> control.InterconnectedSystem:
    """:func:`control.interconnect` of the sampled plant and the controller (discrete, dt = control period).

    Inputs: :data:`REFERENCE_NAMES`; outputs: the measurements and the voltages; states: the plant's
    (:data:`~stablefuzzy.plant.agv.STATE_NAMES`), then the controller's.
    """
    ctrl = controller_system(controller)
    zoh = sampled_plant(plant_system(plant, effects=effects, seed=seed), ctrl.dt, rtol=rtol, atol=atol)
    connections = [[f"controller.{m}", f"{zoh.name}.{m}"] for m in MEASUREMENT_NAMES]
    connections += [[f"{zoh.name}.{v}", f"controller.{v}"] for v in VOLTAGE_NAMES]
    return control.interconnect(
        [zoh, ctrl], connections=connections, inplist=[f"controller.{r}" for r in REFERENCE_NAMES],
        inputs=list(REFERENCE_NAMES), outlist=[f"{zoh.name}.{m}" for m in MEASUREMENT_NAMES]
        + [f"controller.{v}" for v in VOLTAGE_NAMES], outputs=list(MEASUREMENT_NAMES + VOLTAGE_NAMES),
        name="closed_loop")


def closed_loop_response(plant: PlantParams, controller: Controller, reference: ReferenceTrajectory, *,
                         t_final: float, initial_state: ArrayLike, effects: Effects = DEFAULT_EFFECTS,
                         seed: int | None = None, rtol: float = 1e-10,
                         atol: float = 1e-12) -> control.TimeResponseData:
    """:func:`control.input_output_response` of :func:`closed_loop` at the control samples 0, Ts, … t_final.

    Parameters
    ----------
    initial_state : array_like
        (N_STATE,) plant state at t = 0 (the layout of :mod:`stablefuzzy.plant.agv`); the controller starts
        from ``reset(1)``.
    reference : ReferenceTrajectory
        Sampled at the control samples (as :func:`~stablefuzzy.simulate.simulate` does) and fed as the input.

    Returns
    -------
    control.TimeResponseData
        ``time`` (n + 1,), ``states`` (N_STATE + n_controller, n + 1), ``outputs`` (6, n + 1).
    """
    loop = closed_loop(plant, controller, effects=effects, seed=seed, rtol=rtol, atol=atol)
    n = round(t_final / loop.dt)
    if n < 1 or abs(n * loop.dt - t_final) > 1e-9 * t_final:
        raise ParameterError(f"t_final = {t_final!r} must be a positive multiple of the control period {loop.dt!r}")
    t = np.arange(n + 1) * loop.dt
    ref = reference.evaluate(t)
    u = np.concatenate([ref.position, ref.velocity, ref.acceleration], axis=1).T
    x0 = np.asarray(initial_state, dtype=float).reshape(N_STATE)
    x0 = np.concatenate([x0, _flatten(controller.reset(1))])
    return control.input_output_response(loop, t, u, x0)
