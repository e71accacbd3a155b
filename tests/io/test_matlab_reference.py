"""The MATLAB example systems reproduce their reference tables (tests/data/, origin in tests/data/ORIGIN.md).

The .dat inputs are printed to three decimals but were taken on the grid lo + k·(hi − lo)/m of each input's range
(m = 32 per input for two inputs, 1024 for one): they are snapped back to that grid before evaluating. The
outputs are printed to three decimals too.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from numpy.typing import NDArray

from stablefuzzy.fuzzy import FuzzySystem
from stablefuzzy.io import load_fis

DATA = Path(__file__).resolve().parents[1] / "data"
MAMDANI = ("mam21", "tipper", "shower")
SUGENO = ("sugeno1", "tippersg", "membrn2")


class Case(NamedTuple):
    system: FuzzySystem
    header: list[str]
    printed_inputs: NDArray[np.float64]
    inputs: NDArray[np.float64]  # snapped to the grid
    expected: NDArray[np.float64]
    tolerance: NDArray[np.float64]  # per output


def _snap(system: FuzzySystem, x: NDArray[np.float64]) -> NDArray[np.float64]:
    m = 32 if system.n_inputs == 2 else 1024
    out = np.empty_like(x)
    for i, var in enumerate(system.inputs):
        lo, hi = var.range
        k = np.round((x[:, i] - lo) * m / (hi - lo))
        out[:, i] = lo + k * (hi - lo) / m
    return out


@functools.cache
def case(name: str) -> Case:
    system = load_fis(DATA / f"{name}.fis")
    with (DATA / f"{name}.dat").open(encoding="utf-8") as fh:
        header = fh.readline().split()
        table = np.loadtxt(fh, ndmin=2)
    n = system.n_inputs
    # Acceptance tolerance of issue 2: 5e-4 is the rounding of the printed outputs, 1e-4 more for the rounding
    # of the reference tool itself, plus 1e-4 of the output range for its own (non-exact) defuzzification.
    width = np.array([v.range[1] - v.range[0] for v in system.outputs])
    return Case(system, header, table[:, :n], _snap(system, table[:, :n]), table[:, n:], 6e-4 + 1e-4 * width)


@functools.cache
def exact_outputs(name: str) -> NDArray[np.float64]:
    c = case(name)
    return c.system.evaluate(c.inputs)  # the whole table as one batch, exact centroid (the default)


@pytest.mark.parametrize("name", MAMDANI + SUGENO)
def test_table_layout_matches_the_system(name: str) -> None:
    c = case(name)
    names = [v.name for v in c.system.inputs + c.system.outputs]
    assert c.header == names
    assert c.expected.shape == (1024, c.system.n_outputs)
    assert c.system.kind == ("mamdani" if name in MAMDANI else "sugeno")


@pytest.mark.parametrize("name", MAMDANI + SUGENO)
def test_snapped_inputs_are_the_printed_ones(name: str) -> None:
    c = case(name)
    # Printed to three decimals: the grid point lies within half a unit of the last digit (5e-4), plus 1e-12 for
    # the binary representation of the printed decimals.
    assert np.max(np.abs(c.inputs - c.printed_inputs)) <= 5e-4 + 1e-12
    # The grid has 32 (two inputs) or 1024 (one input) distinct values per input.
    m = 32 if c.system.n_inputs == 2 else 1024
    assert all(np.unique(c.inputs[:, i]).size == m for i in range(c.system.n_inputs))


@pytest.mark.parametrize("name", MAMDANI + SUGENO)
def test_exact_evaluation_reproduces_the_table(name: str) -> None:
    c = case(name)
    err = np.max(np.abs(exact_outputs(name) - c.expected), axis=0)
    assert np.all(err <= c.tolerance), f"{name}: max error {err} > tolerance {c.tolerance}"


@pytest.mark.parametrize("name", ["tipper", "mam21"])
def test_matlab_sampled_centroid_misses_the_tolerance(name: str) -> None:
    """Documented demonstration: MATLAB's evalfis centroid on 101 samples is not accurate enough, exact is.

    (On shower the 101-sample error, 7.2e-4, happens to stay inside its 8e-4 tolerance; tipper and mam21 show
    the sampling error clearly: ≈ 9e-3 against 3.6e-3, and ≈ 4.5e-2 against 1.6e-3.)
    """
    c = case(name)
    sampled = c.system.evaluate(c.inputs, resolution=101)
    sampled_err = np.max(np.abs(sampled - c.expected), axis=0)
    exact_err = np.max(np.abs(exact_outputs(name) - c.expected), axis=0)
    assert np.any(sampled_err > c.tolerance), f"{name}: sampled error {sampled_err} within {c.tolerance}"
    assert np.all(exact_err <= c.tolerance)
