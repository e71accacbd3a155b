"""One compiled signature per kernel (issue 23: the first compile ≤ 30 s, and none after it).

numba compiles a kernel anew for every new combination of argument types, and an array's type includes whether it
is read-only: a pickled (spawned-worker) system, a read-only user array or a broadcast view each cost a whole
compilation (5–25 s) at run time if a wrapper passes them on as they are. After the installation compile
(``python -m stablefuzzy._compile``), the paths the library runs must find every signature compiled.
"""

from __future__ import annotations

import pickle
import sys

import numpy as np

from stablefuzzy import plant as plant_mod
from stablefuzzy._compile import compile_kernels
from stablefuzzy.controllers.base import SteerPD
from stablefuzzy.fuzzy import (
    FuzzySystem,
    GaussMF,
    LinguisticVariable,
    Rule,
    Term,
    TriMF,
    diagonal_rule_table,
    rules_from_table,
    uniform_partition,
)
from stablefuzzy.fuzzy._chunks import PARALLEL_THRESHOLD
from stablefuzzy.plant import agv, kernel, load_params
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import default_reference
from stablefuzzy.simulate import simulate
from stablefuzzy.stability import enclose
from stablefuzzy.stability.monotone import slopes, supports_slopes


def _signatures() -> dict[str, int]:
    """Compiled signatures of every numba dispatcher the package has loaded."""
    out = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("stablefuzzy"):
            for obj in vars(module).values():
                if hasattr(obj, "py_func") and hasattr(obj, "signatures"):
                    out[f"{obj.py_func.__module__}.{obj.py_func.__name__}"] = len(obj.signatures)
    return out


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


def _fuzzy_paths(rng: np.random.Generator) -> None:
    table1 = FuzzySystem((uniform_partition("a", 9), uniform_partition("b", 9)), (uniform_partition("u", 9),),
                         rules_from_table(diagonal_rule_table(9)))
    centres = np.linspace(-1.0, 1.0, 9)
    wide = tuple(LinguisticVariable(n, (-1.0, 1.0), tuple(Term(f"t{i}", TriMF((c - 0.4, c, c + 0.4)))
                                                         for i, c in enumerate(centres))) for n in "ab")
    general = FuzzySystem(wide, (uniform_partition("u", 9),), rules_from_table(diagonal_rule_table(9)))
    curved = FuzzySystem((LinguisticVariable("x", (0.0, 1.0), (Term("g", GaussMF((0.3, 0.5))),)),),
                         (uniform_partition("y", 3),), (Rule((0,), (1,)),))
    big = rng.uniform(-1.0, 1.0, (PARALLEL_THRESHOLD + 7, 2))
    for system in (table1, general, pickle.loads(pickle.dumps(table1)), pickle.loads(pickle.dumps(general))):
        system.evaluate(_read_only(big[0]))
        system.evaluate(_read_only(big[:3]))
        system.evaluate(np.asfortranarray(big[:5]))
        system.evaluate(big[::2])  # strided, above the threshold: the threads
        lo = _read_only(big[:10] - 0.01)
        enclose(system, lo, _read_only(big[:10] + 0.01))
        if supports_slopes(system):
            slopes(system, lo, _read_only(big[:10] + 0.01))
        system.split_moments(_read_only(system.firing_strengths(big[:4])))
    for system in (curved, pickle.loads(pickle.dumps(curved))):
        system.evaluate(_read_only(np.array([[0.4], [0.6]])))


def _plant_paths() -> None:
    nominal = load_params()
    batch = ParameterUncertainty.load().sample(5, seed=3)
    for p in (nominal, batch, pickle.loads(pickle.dumps(batch))):
        n = 1 if p is nominal else 5
        state = _read_only(np.repeat(agv.cruise_state(nominal, 1.0), n, axis=0))
        agv.inertia_matrix(state, p)
        agv.coriolis_friction(state, p)
        agv.regressor(state, _read_only(np.zeros((n, 2))), p)
        agv.kinetic_energy(state, p)
        agv.accelerations(state, np.zeros(2), p)
        kernel.state_derivative(state, _read_only(np.zeros((n, 2))), p)
        simulate(p, SteerPD(0.01, kp=10.0, kd=1.0), default_reference(), t_final=0.03)
    plant_mod.actuator.terminal_voltage(_read_only(np.zeros(3)), np.zeros(3), nominal.steer_motor)


def test_what_runs_after_the_installation_compile_needs_no_new_signature() -> None:
    compile_kernels()  # from numba's cache after `make install`; compiles otherwise
    before = _signatures()
    _fuzzy_paths(np.random.default_rng(5))
    _plant_paths()
    grown = {k: (before.get(k, 0), n) for k, n in _signatures().items() if n > max(1, before.get(k, 0))}
    assert not grown, f"kernels compiled again for new argument types (before, after): {grown}"
