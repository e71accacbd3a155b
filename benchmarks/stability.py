"""Cost and outcome of the stability certificates and the synthesis.

Table 1, per stage: the sampled-data certificate (Theorem S, :func:`stablefuzzy.stability.certify_sampled`) of
every default law (the default design, its synthesis read from the result cache when there), one process,
timed by wrapping the stage functions of :mod:`stablefuzzy.stability.sampled`: the exact ZOH discretisation and
the disturbance columns, the law's sector branch and bound, the clipped sectors' branch and bound, S1 on the
whole box (its SDP rounds, vertex loops and rows between samples; of which the ball-arithmetic remainders of
Lemma H), the S1 SDP at the vertices (Clarabel) and its NumPy verification, the S2 ℓ1 sums; and the eq. (12)/(14)
certificate of each fuzzy law.
Goals (issue 23, quiet 2-core machine): each sampled certificate ≤ 2 s, each eq. (12)/(14) certificate ≤ 1 s.

Table 2, for a representative SMC law:

SMC switching law K₁ = 50 N·m, K₂ = 2 N·m·s/rad, Φ = 0.3 rad/s; fuzzy SMC on |s̄| ≤ 1.5 rad/s; requested
margin 0.05. Prints one row per design: the synthesis time (which includes its certificates), the time of one
certificate of the synthesised law (median of 3 runs for the fuzzy SMC, one run for the fuzzy PD), the boxes
examined, the verdict, the least margin found, the proven lower bound, and the tightness (largest ratio
|τ_fuzzy|/|τ_smc| beyond the first input peak, and its slack over 1 + margin).

Run: ``.venv/bin/python benchmarks/stability.py`` (≈2 min on the project's 2-core machine; ``--stages`` for
table 1 only).
"""

from __future__ import annotations

import collections
import functools
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from stablefuzzy.controllers.laws import SwitchingLaw
from stablefuzzy.stability import Certificate, certify_fpd, certify_fsmc
from stablefuzzy.synthesis import SynthesisResult, synthesize_fpd, synthesize_fsmc

SMC = SwitchingLaw(k1=50.0, k2=2.0, boundary_layer=0.3)
DOMAIN = 1.5  # [rad/s]


def timed(fn: Callable[[], object], repeat: int = 1) -> tuple[float, object]:
    """Median wall time [s] over ``repeat`` runs, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def row(table: Table, name: str, t_synth: float, t_cert: float, result: SynthesisResult, cert: Certificate) -> None:
    table.add_row(
        name,
        f"{t_synth:.2f}",
        f"{t_cert:.3f}",
        f"{cert.n_boxes:,}",
        cert.verdict,
        f"{cert.min_margin:.6f}",
        f"{cert.certified_lower_bound:.2e}",
        f"{result.max_ratio:.3f} / {result.slack:.3f}",
    )


STAGES = {"discretise": "discretise", "with_columns": "columns", "law_sector": "sector B&B",
          "clipped_sector": "clipped B&B", "box_invariance": "S1 whole box", "remainder": "of which ball remainders",
          "_invariance": "S1 vertices (SDP + check)", "_peak": "S2"}


@contextmanager
def stage_timer() -> Iterator[collections.Counter]:
    """Wall time per stage of certify_sampled (the functions of STAGES, wrapped for the duration)."""
    from stablefuzzy.stability import sampled

    spent: collections.Counter = collections.Counter()
    saved = {name: getattr(sampled, name) for name in STAGES}

    def wrap(name: str, fn: Callable) -> Callable:
        @functools.wraps(fn)
        def timed_fn(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[STAGES[name]] += time.perf_counter() - t0
        return timed_fn

    for name, fn in saved.items():
        setattr(sampled, name, wrap(name, fn))
    try:
        yield spent
    finally:
        for name, fn in saved.items():
            setattr(sampled, name, fn)


def stages() -> None:
    """Table 1 (module docstring)."""
    from stablefuzzy.cache import ResultCache
    from stablefuzzy.plant import ParameterUncertainty
    from stablefuzzy.plant.effects import Effects
    from stablefuzzy.stability import certify, certify_sampled, sampled
    from stablefuzzy.suite import design_controllers

    unc = ParameterUncertainty.load()
    suite = design_controllers(unc, cache=ResultCache.default())
    certify_sampled(suite.controllers["fsmc"], uncertainty=unc, effects=Effects())  # imports, first calls
    table = Table(title="Sampled-data certificate (Theorem S) per stage [s], and eq. (12)/(14) [s]")
    for col in ("law", *dict.fromkeys(STAGES.values()), "total", "verdict", "band [rad/s]", "eq. 12/14"):
        table.add_column(escape(col), justify="left" if col in ("law", "verdict") else "right")
    for name in ("smc", "smc_ct", "fsmc", "fpd", "fpid"):
        sampled._loop_with_columns.cache_clear()  # each law alone, as a fresh process certifies it (the loops and
        sampled._box_memo.cache_clear()  # the box's remainders are kept per process: a run's later laws reuse them)
        with stage_timer() as spent:
            t0 = time.perf_counter()
            cert = certify_sampled(suite.controllers[name], uncertainty=unc, effects=Effects())
            total = time.perf_counter() - t0
        eq = "—"
        if name in suite.syntheses:
            law, smc = suite.syntheses[name].law, suite.smc_for(name)
            t_eq, got = timed(lambda law=law, smc=smc: certify(law, against=smc))
            eq = f"{t_eq:.2f} ({got.verdict})"
        table.add_row(name, *(f"{spent[k]:.2f}" for k in dict.fromkeys(STAGES.values())), f"{total:.2f}",
                      cert.verdict.value, f"{cert.band:.4f}", eq)
    Console(width=160).print(table)


def main() -> None:
    stages()
    if "--stages" in sys.argv:
        return
    certify_fsmc(SMC, synthesize_fsmc(SMC, domain=DOMAIN, n_terms=5).law, domain=DOMAIN)  # load the kernels
    table = Table(title="Stability certificates (eq. 12 / 14) and synthesis, margin 0.05")
    for col in ("design", "synthesis [s]", "certify [s]", "boxes", "verdict", "min margin", "lower bound"):
        table.add_column(escape(col), justify="left" if col in ("design", "verdict") else "right")
    table.add_column("max ratio / slack", justify="right")
    for spacing in (1.0, 2.0):
        t_s, res = timed(lambda spacing=spacing: synthesize_fsmc(SMC, domain=DOMAIN, spacing=spacing))
        t_c, cert = timed(lambda res=res: certify_fsmc(SMC, res.law, domain=DOMAIN, margin=res.margin), repeat=3)
        row(table, f"FSMC 9 terms, spacing {spacing:g}", t_s, t_c, res, cert)
    for n in (9, 7):
        t_s, res = timed(lambda n=n: synthesize_fpd(SMC, n_terms=n))
        t_c, cert = timed(lambda res=res: certify_fpd(SMC, res.law, margin=res.margin))
        row(table, f"FPD {n}×{n} (Table 1)", t_s, t_c, res, cert)
    Console(width=140).print(table)


if __name__ == "__main__":
    main()
