"""Speed of the fuzzy engine on the paper's Table-1 fuzzy PD, side by side with the peer libraries, in one run.

Prints a table: one evaluation (median µs over many distinct inputs), a batch of 100,000 random inputs
(evaluations per second, all cores) and the serial kernel (one thread), the largest deviation from our exact
centroid, and our speed-up over each peer. pyfuzzylite 8 (numpy < 2, GPL) runs in its own environment,
``benchmarks/.venv-peers``, created on demand by ``peers_env.py``; scikit-fuzzy and simpful come from the
``bench`` extra. Goals on the project's 2-core machine (issue 10): batch ≥ 1,000× pyfuzzylite, single evaluation
≥ 2,000× pyfuzzylite, serial kernel ≥ 5,000,000 evaluations/s.

Run: ``make bench`` or ``.venv/bin/python benchmarks/fuzzy_engine.py`` (peers need ``pip install -e '.[bench]'``).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from stablefuzzy.fuzzy import FuzzySystem, diagonal_rule_table, rules_from_table, uniform_partition
from stablefuzzy.fuzzy._strong import _rows
from stablefuzzy.io.fll import save_fll

try:  # run as a script (benchmarks/ on sys.path) or as a module
    from peers_env import HERE, peer_python
except ImportError:  # pragma: no cover
    from benchmarks.peers_env import HERE, peer_python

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


def _best_rate(fn, n: int, repeat: int = 7) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return n / min(times)  # best of: the shared machine's other load only ever slows a run down


def bench_ours(xs_single, x_batch):
    system = table1_fpd()
    system.evaluate(x_batch[:10])  # compile / load the cached kernels
    system.evaluate(x_batch)
    system.evaluate(x_batch[0])
    single = min(median_single_us(system.evaluate, xs_single) for _ in range(3))
    rate = _best_rate(lambda: system.evaluate(x_batch), N_BATCH)
    c = system.compiled
    out = np.empty((x_batch.shape[0], 1))
    serial = _best_rate(lambda: _rows(x_batch, out, 0, x_batch.shape[0], c.strong_f, c.strong_i), N_BATCH)  # 1 thread
    return single, rate, serial, system


def bench_fuzzylite(system, x_batch, exact):
    python = peer_python()
    if python is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        fll, xs = Path(tmp) / "fpd.fll", Path(tmp) / "x.npy"
        save_fll(system, fll)  # resolution 1000: pyfuzzylite's default centroid
        np.save(xs, x_batch[:20_000])
        run = subprocess.run([str(python), str(HERE / "_fuzzylite_peer.py"), str(fll), str(xs)],
                             capture_output=True, text=True, timeout=900)
    if run.returncode != 0:
        print(f"pyfuzzylite run failed: {run.stderr.strip()[-300:]}")
        return None
    res = json.loads(run.stdout)
    err = float(np.max(np.abs(np.asarray(res["outputs"]) - exact[:20_000, 0])))
    return res["single_us"], res["batch_per_s"], err, f"pyfuzzylite {res['version']} (centroid 1000)"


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
    single, rate, serial, system = bench_ours(xs_single, x_batch)
    exact = system.evaluate(x_batch)
    exact_single = system.evaluate(xs_single)
    fz = bench_fuzzylite(system, x_batch, exact)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk = bench_skfuzzy(xs_single, x_batch, exact)
        sp = bench_simpful(xs_single, exact_single)
    table = Table(title="Table-1 fuzzy PD (81 rules, Mamdani min/max, centroid) — this machine, one run")
    for col in ("implementation", "one evaluation [µs]", "batch [evals/s]", "max |error| vs exact",
                "ours faster: single", "ours faster: batch"):
        table.add_column(col, justify="right")
    table.add_row("stablefuzzy (exact, compiled)", f"{single:.2f}", f"{rate:,.0f}", "0 (reference)", "1×", "1×")
    table.add_row("stablefuzzy serial kernel", "", f"{serial:,.0f}", "0", "", "")
    for res, name in ((fz, "pyfuzzylite"), (sk, "scikit-fuzzy"), (sp, "simpful")):
        if res is None:
            table.add_row(name, "not available", "", "", "", "")
            continue
        s_us, r, err, label = res
        table.add_row(label, f"{s_us:,.0f}", f"{r:,.0f}", f"{err:.1e}", f"{s_us / single:,.0f}×", f"{rate / r:,.0f}×")
    Console(width=150).print(table)
    goals = [f"serial kernel ≥ 5,000,000 evals/s: {serial:,.0f} ({'met' if serial >= 5e6 else 'MISSED'})"]
    if fz is not None:
        ratio_single, ratio_batch = fz[0] / single, rate / fz[1]
        goals += [
            f"single ≥ 2,000× pyfuzzylite: {ratio_single:,.0f}× ({'met' if ratio_single >= 2000 else 'MISSED'})",
            f"batch ≥ 1,000× pyfuzzylite: {ratio_batch:,.0f}× ({'met' if ratio_batch >= 1000 else 'MISSED'})",
        ]
    Console(width=150).print("goals (issue 10): " + "; ".join(goals))


if __name__ == "__main__":
    main()
