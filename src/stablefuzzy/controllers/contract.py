"""The controller contract, checked: what the simulator, the certificates and the C export assume of a controller.

:func:`check_controller` drives a controller with seeded random measurements and references and refuses it
(:class:`~stablefuzzy.errors.ParameterError` naming the broken rule) unless

* **one Ts** — ``control_period`` > 0, and a drive loop (``drive``) samples at the same period;
* **reset shapes** — every array of ``reset(batch)`` has the batch on axis 0;
* **step purity** — ``step`` leaves its input state untouched and, from the same state and inputs, returns the
  same command and state again (no hidden state);
* **batch = loop** — a batch of members steps exactly as each member alone (no coupling across the batch);
* **outputs** — (batch, 2) finite voltages.

The suite's recipes are checked by the tests (``tests/controllers/test_contract.py``); a new controller can be
checked the same way before it is simulated or certified (issue 24).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.controllers.base import Controller, Measurement
from stablefuzzy.errors import ParameterError
from stablefuzzy.references import Reference

__all__ = ["check_controller"]


def _leaves(state: Any) -> list[NDArray[Any]]:
    """The arrays of a state (nested tuples / NamedTuples / dataclass-like objects with arrays)."""
    if isinstance(state, np.ndarray):
        return [state]
    if isinstance(state, tuple | list):
        return [a for s in state for a in _leaves(s)]
    if hasattr(state, "__dataclass_fields__"):
        return [a for name in state.__dataclass_fields__ for a in _leaves(getattr(state, name))]
    return []


def _member(state: Any, b: int, batch: int) -> Any:
    """Member ``b`` of a batched state (arrays with the batch on axis 0 sliced to length 1)."""
    if isinstance(state, np.ndarray):
        return state[b:b + 1] if state.ndim and state.shape[0] == batch else state
    if isinstance(state, tuple) and hasattr(state, "_fields"):
        return type(state)(*(_member(s, b, batch) for s in state))
    if isinstance(state, tuple | list):
        return type(state)(_member(s, b, batch) for s in state)
    if hasattr(state, "__dataclass_fields__"):
        import dataclasses

        return dataclasses.replace(state, **{n: _member(getattr(state, n), b, batch)
                                             for n in state.__dataclass_fields__})
    return state


def _same(a: Any, b: Any) -> bool:
    la, lb = _leaves(a), _leaves(b)
    return len(la) == len(lb) and all(x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
                                      for x, y in zip(la, lb, strict=True))


def _inputs(rng: np.random.Generator, batch: int, t: float) -> tuple[Measurement, Reference]:
    """A measurement and a reference near a moving steer (γ, ω small; the drive near 1 m/s)."""
    pos = np.column_stack((rng.uniform(0.0, 5.0, batch), rng.uniform(-0.3, 0.3, batch)))
    vel = np.column_stack((rng.uniform(0.5, 1.5, batch), rng.uniform(-0.5, 0.5, batch)))
    ref = Reference(np.column_stack((pos[:, 0] + rng.uniform(-0.1, 0.1, batch), rng.uniform(-0.3, 0.3, batch))),
                    np.column_stack((np.ones(batch), rng.uniform(-0.3, 0.3, batch))),
                    np.column_stack((np.zeros(batch), rng.uniform(-0.5, 0.5, batch))))
    return Measurement(pos, vel), ref


def check_controller(controller: Controller, *, batch: int = 4, steps: int = 6, seed: int = 0) -> None:
    """Refuse ``controller`` unless it keeps the contract of the module notes (ParameterError naming the rule).

    Parameters
    ----------
    controller : Controller
        Any object with ``control_period``, ``reset(batch)`` and ``step(state, t, y, r)``.
    batch, steps : int
        Members and control periods driven.
    seed : int
        Seed of the random measurements and references.
    """
    who = f"check_controller: {type(controller).__name__}"
    ts = controller.control_period
    if not (isinstance(ts, float | int) and np.isfinite(ts) and ts > 0):
        raise ParameterError(f"{who}: control_period = {ts!r} must be a finite number > 0 [s]")
    drive = getattr(controller, "drive", None)
    if drive is not None and getattr(drive, "control_period", ts) != ts:
        raise ParameterError(f"{who}: two control periods (the controller's {ts!r} s, its drive loop's "
                             f"{drive.control_period!r} s)")
    state = controller.reset(batch)
    if any(not a.ndim or a.shape[0] != batch for a in _leaves(state)):
        raise ParameterError(f"{who}: reset({batch}) returned arrays without the batch on axis 0: "
                             f"{[a.shape for a in _leaves(state)]}")
    rng = np.random.default_rng(seed)
    alone = [controller.reset(1) for _ in range(batch)]
    for k in range(steps):
        t = k * ts
        y, r = _inputs(rng, batch, t)
        before = [a.copy() for a in _leaves(state)]
        u, nxt = controller.step(state, t, y, r)
        u = np.asarray(u)
        if u.shape != (batch, 2) or not np.all(np.isfinite(u)):
            raise ParameterError(f"{who}: step returned {u.shape} voltages (finite: {bool(np.isfinite(u).all())}); "
                                 f"(batch, 2) finite expected")
        if not all(np.array_equal(a, b, equal_nan=True) for a, b in zip(before, _leaves(state), strict=True)):
            raise ParameterError(f"{who}: step changed its input state in place at step {k} (it must be pure)")
        u2, nxt2 = controller.step(state, t, y, r)
        if not (np.array_equal(u, np.asarray(u2)) and _same(nxt, nxt2)):
            raise ParameterError(f"{who}: step is not a function of (state, t, y, r): a second call from the same "
                                 f"state gave another result at step {k} (hidden state)")
        for b in range(batch):
            yb = Measurement(y.position[b:b + 1], y.velocity[b:b + 1])
            rb = Reference(r.position[b:b + 1], r.velocity[b:b + 1], r.acceleration[b:b + 1])
            ub, alone[b] = controller.step(alone[b], t, yb, rb)
            if not np.allclose(np.asarray(ub)[0], u[b], rtol=1e-12, atol=1e-12):
                raise ParameterError(f"{who}: member {b} alone commands {np.asarray(ub)[0]} V, in the batch "
                                     f"{u[b]} V at step {k} (batch ≠ loop: the members are coupled)")
            if not _same(alone[b], _member(nxt, b, batch)):
                raise ParameterError(f"{who}: member {b}'s state alone differs from its slice of the batch's at "
                                     f"step {k} (batch ≠ loop)")
        state = nxt
