"""Speed of the fuzzy engine on the paper's Table-1 fuzzy PD, beside the peer libraries when installed.

Prints a table: one evaluation (median µs over many distinct inputs) and a batch of 100,000 random inputs
(evaluations per second), plus the largest deviation from our exact centroid. Targets on the project's
2-core machine: ≤ 10 µs per single evaluation and ≥ 3,000,000 evaluations/s in batch.

Run: ``make bench`` or ``.venv/bin/python benchmarks/fuzzy_engine.py`` (peers need ``pip install -e '.[bench]'``).
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np
from rich.console import Console
from rich.table import Table

from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition

N_BATCH = 100_000


def table1_fpd() -> FuzzySystem:
    return FuzzySystem(
        (uniform_partition("edot", 9), uniform_partition("e", 9)),
        (uniform_partition("u", 9),),
        rules_from_table(diagonal_rule_table(9)),
        name="fpd",
    )


def median_single_us(fn, xs: np.ndarray, repeat: int = 5) -> float:
    """Median over `repeat` runs of the mean time of fn(x) over the distinct rows of xs."""
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for x in xs:
            fn(x)
        runs.append((time.perf_counter() - t0) / len(xs) * 1e6)
    return statistics.median(runs)


def bench_ours(rng, xs_single, x_batch):
    system = table1_fpd()
    system.evaluate(x_batch[:10])  # compile / load the cached kernels
    system.evaluate(x_batch)
    single = median_single_us(system.evaluate, xs_single)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        system.evaluate(x_batch)
        times.append(time.perf_counter() - t0)
    return single, N_BATCH / statistics.median(times), system


def bench_skfuzzy(xs_single, x_batch, exact):
    try:
        import skfuzzy
        from skfuzzy import control as ctrl
    except ImportError:
        return None
    universe = np.linspace(-1, 1, 201)
    names = ("NVL", "NL", "NM", "NS", "Z", "PS", "PM", "PL", "PVL")
    edot, e = ctrl.Antecedent(universe, "edot"), ctrl.Antecedent(universe, "e")
    u = ctrl.Consequent(universe, "u")
    for var in (edot, e, u):
        for k, name in enumerate(names):
            c = -1 + 0.25 * k
            var[name] = skfuzzy.trimf(universe, [c - 0.25, c, c + 0.25])
    table = diagonal_rule_table(9)
    rules = [ctrl.Rule(edot[names[i]] & e[names[j]], u[names[table[i, j]]]) for i in range(9) for j in range(9)]
    system = ctrl.ControlSystem(rules)

    def one(x):
        sim = ctrl.ControlSystemSimulation(system)  # a fresh simulation: no result cache between inputs
        sim.input["edot"], sim.input["e"] = x
        sim.compute()
        return sim.output["u"]

    single = median_single_us(one, xs_single[:30], repeat=3)
    n = 2000
    sim = ctrl.ControlSystemSimulation(system)
    sim.input["edot"], sim.input["e"] = x_batch[:n, 0], x_batch[:n, 1]
    t0 = time.perf_counter()
    sim.compute()
    rate = n / (time.perf_counter() - t0)
    err = float(np.max(np.abs(np.asarray(sim.output["u"]) - exact[:n, 0])))
    return single, rate, err, "scikit-fuzzy 0.5.0 (universe 201)"


def bench_simpful(xs_single, exact_single):
    try:
        import simpful as sf
    except ImportError:
        return None
    names = ("NVL", "NL", "NM", "NS", "Z", "PS", "PM", "PL", "PVL")
    fs = sf.FuzzySystem(show_banner=False, verbose=False)
    for var in ("edot", "e", "u"):
        sets = [
            sf.FuzzySet(function=sf.Triangular_MF(-1.25 + 0.25 * k, -1 + 0.25 * k, -0.75 + 0.25 * k), term=name)
            for k, name in enumerate(names)
        ]
        fs.add_linguistic_variable(var, sf.LinguisticVariable(sets, universe_of_discourse=[-1, 1]))
    table = diagonal_rule_table(9)
    fs.add_rules(
        [
            f"IF (edot IS {names[i]}) AND (e IS {names[j]}) THEN (u IS {names[table[i, j]]})"
            for i in range(9)
            for j in range(9)
        ]
    )

    def one(x):
        fs.set_variable("edot", float(x[0]))
        fs.set_variable("e", float(x[1]))
        return fs.Mamdani_inference(["u"])["u"]

    xs = xs_single[:20]
    single = median_single_us(one, xs, repeat=3)
    err = max(abs(one(x) - y) for x, y in zip(xs, exact_single[:20, 0], strict=True))
    return single, 1e6 / single, err, "simpful (1000-point sum)"


def main() -> None:
    rng = np.random.default_rng(0)
    xs_single = rng.uniform(-1, 1, (2000, 2))
    x_batch = rng.uniform(-1, 1, (N_BATCH, 2))
    single, rate, system = bench_ours(rng, xs_single, x_batch)
    exact = system.evaluate(x_batch)
    exact_single = system.evaluate(xs_single)
    table = Table(title="Table-1 fuzzy PD (81 rules, Mamdani min/max, centroid) — this machine")
    for col in ("implementation", "one evaluation [µs]", "batch [evals/s]", "max |error| vs exact", "vs ours (batch)"):
        table.add_column(col, justify="right")
    table.add_row("stablefuzzy (exact, compiled)", f"{single:.2f}", f"{rate:,.0f}", "0 (reference)", "1×")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk = bench_skfuzzy(xs_single, x_batch, exact)
        sp = bench_simpful(xs_single, exact_single)
    for res in (sk, sp):
        if res is None:
            continue
        s, r, err, label = res
        table.add_row(label, f"{s:,.0f}", f"{r:,.0f}", f"{err:.1e}", f"{rate / r:,.0f}× slower")
    if sk is None:
        table.add_row("scikit-fuzzy", "not installed", "", "", "")
    if sp is None:
        table.add_row("simpful", "not installed", "", "", "")
    Console(width=140).print(table)
    Console().print(
        f"targets: ≤ 10 µs single ({'met' if single <= 10 else 'MISSED'}), "
        f"≥ 3,000,000 evals/s batch ({'met' if rate >= 3e6 else 'MISSED'})"
    )


if __name__ == "__main__":
    main()
