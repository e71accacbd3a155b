"""Compile (and cache on disk) every numba kernel once, at installation: ``python -m stablefuzzy._compile``.

The kernels use ``cache=True``; their first call in a fresh environment compiles them (tens of seconds on a small
machine; the last measurement is in docs/timings.md). The Makefile runs this module right after ``pip install`` so that
the first ``stablefuzzy run`` does not pay for it. The kernels fall into independent groups, compiled in parallel
processes (each writes the cache files of its own kernels).

Each kernel is compiled for one signature: the wrappers pass C-contiguous arrays, writeable where the caller's data
may be either (a copy) and read-only where they are the system's or the plant's own (issue 23;
``tests/test_compile_signatures.py`` checks that nothing the library runs needs another). What makes the compile
cheap: numba inlines (``inline="always"``) only small helpers that take arrays inside a hot loop — inlining a large
helper copied its whole IR into each caller and was ¾ of a 139 s compile — and there are no ``parallel=True`` twins
(large batches run one ``nogil`` row kernel on threads, :mod:`stablefuzzy.fuzzy._chunks`).
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

#: The groups of kernels, balanced for two processes (name → function of this module).
GROUPS = ("_inference_and_plant_kernels", "_certificate_kernels")


def compile_kernels(*, workers: int = 1) -> float:
    """Call every compiled kernel on tiny inputs (``workers`` > 1: the groups in that many spawned processes);
    returns the seconds it took."""
    t0 = time.perf_counter()
    from stablefuzzy._jit import mark_compiled

    if workers > 1:
        from stablefuzzy._pool import quiet_pool

        with quiet_pool(min(workers, len(GROUPS))) as pool:
            pool.map(_run_group, GROUPS)
    for name in GROUPS:  # in this process too: loads what the workers compiled (milliseconds)
        _run_group(name)
    mark_compiled()
    return time.perf_counter() - t0


def _run_group(name: str) -> None:
    globals()[name]()


def _table1() -> Any:
    from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition

    return FuzzySystem(
        (uniform_partition("a", 9), uniform_partition("b", 9)), (uniform_partition("u", 9),),
        rules_from_table(diagonal_rule_table(9)),
    )


def _inference_and_plant_kernels() -> None:
    """The strong-partition and the general piecewise-linear inference kernels, the simulator and the plant's
    batch functions."""
    from stablefuzzy.controllers.base import SteerPD
    from stablefuzzy.fuzzy import FuzzySystem, LinguisticVariable, Rule, Term, TrapMF, uniform_partition
    from stablefuzzy.plant import agv, kernel, load_params
    from stablefuzzy.plant.actuator import terminal_voltage
    from stablefuzzy.references import default_reference
    from stablefuzzy.simulate import simulate

    trap = [LinguisticVariable(n, (0.0, 1.0), (Term("t", TrapMF((0.0, 0.2, 0.6, 1.0))),)) for n in "ab"]
    general = FuzzySystem(tuple(trap), (uniform_partition("y", 3),), (Rule((0, 0), (1,)),))  # not strong
    general.evaluate(np.full((1, 2), 0.5))  # the general piecewise-linear kernel (also from firing strengths)
    _table1().evaluate(np.zeros((1, 2)))  # strong-partition kernel (one row kernel serves every batch size)
    plant = load_params()
    simulate(plant, SteerPD(0.01, kp=10.0, kd=1.0), default_reference(), t_final=0.02)
    state = agv.cruise_state(plant, 1.0)  # the batch functions outside the simulator (python-control, gains, tests)
    agv.inertia_matrix(state, plant)
    agv.coriolis_friction(state, plant)
    agv.regressor(state, np.zeros((1, 2)), plant)
    agv.kinetic_energy(state, plant)
    agv.accelerations(state, np.zeros((1, 2)), plant)
    kernel.state_derivative(state, np.zeros((1, 2)), plant)
    terminal_voltage(np.zeros(3), np.zeros(3), plant.steer_motor)


def _certificate_kernels() -> None:
    """The certificates' kernels: split moments, enclosure and slopes (they share the compiled split-moment
    integrals)."""
    from stablefuzzy.stability import enclose
    from stablefuzzy.stability.monotone import slopes

    fpd = _table1()
    fpd.split_moments(fpd.firing_strengths(np.zeros((1, 2))))
    lo, hi = np.zeros((1, 2)), np.full((1, 2), 0.1)
    slopes(fpd, lo, hi, centroid=enclose(fpd, lo, hi))  # the enclosure, then the slope enclosure of eq. (14)


if __name__ == "__main__":  # pragma: no cover - run by the Makefile
    n = min(2, os.cpu_count() or 1)
    print(f"stablefuzzy: compiled kernels in {compile_kernels(workers=n):.1f} s ({n} processes)")
