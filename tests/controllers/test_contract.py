"""The controller contract checker against every recipe of the suite, and against controllers that break it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stablefuzzy.controllers.base import OpenLoop
from stablefuzzy.controllers.contract import check_controller
from stablefuzzy.errors import ParameterError
from stablefuzzy.suite import RECIPES


@pytest.mark.parametrize("name", list(RECIPES))
def test_every_recipe_keeps_the_contract(suite, name) -> None:
    check_controller(suite.controllers[name], batch=3, steps=5, seed=7)


def test_the_open_loop_keeps_it() -> None:
    check_controller(OpenLoop(0.01, (1.0, 0.5)))


@dataclasses.dataclass(frozen=True)
class _Broken:
    """A PD on the steer with one defect switched on."""

    defect: str
    control_period: float = 0.01

    def reset(self, batch: int):
        return (np.zeros(batch if self.defect != "shape" else batch + 1),)

    def step(self, state, t, y, r):
        e = r.position[:, 1] - y.position[:, 1]
        if self.defect == "coupled":
            e = e - e.mean()  # a batch statistic: the members see each other
        if self.defect == "impure":
            state[0][:] += e  # writes into the caller's state
            acc = state[0]
        else:
            acc = state[0] + e
        u = np.column_stack((np.zeros_like(e), 10.0 * e + 0.1 * acc))
        return u, (acc,)


@pytest.mark.parametrize(("defect", "match"), [("shape", "without the batch on axis 0"),
                                               ("impure", "changed its input state in place"),
                                               ("coupled", "batch ≠ loop")])
def test_a_broken_controller_is_refused_naming_the_rule(defect, match) -> None:
    with pytest.raises(ParameterError, match=match):
        check_controller(_Broken(defect))
    check_controller(_Broken("none"))  # the same controller without the defect passes
