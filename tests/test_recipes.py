"""The registry says what each controller is (issue 24): what its law is certified against and whether it is fed
the integral, read by the suite instead of name comparisons."""

from __future__ import annotations

from stablefuzzy.suite import RECIPES


def test_the_recipes_state_against_what_and_with_what_inputs(suite) -> None:
    for name, recipe in RECIPES.items():
        ctrl = suite.controllers[name]
        integral = getattr(ctrl, "integral_gain", 0.0) > 0 and recipe.condition is not None
        assert integral == recipe.integral, name
        if recipe.condition is None:
            continue
        g = suite.gains[recipe.against]
        assert (suite.smc_for(name).k1, suite.smc_for(name).k2) == (g.k1, g.k2), name
        assert suite.certificates[name].condition is recipe.condition
        assert ctrl.law.n_inputs == (1 if recipe.condition.value == "eq12" else 2), name
    assert RECIPES["fpid"].against == "fpid" and RECIPES["fpd"].against == "smc"
    assert suite.gains["fpid"].k1 > suite.gains["smc"].k1  # the integral surface's SMC: the extra kᵢλe of ṡ_I
