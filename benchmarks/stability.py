"""Cost and outcome of the stability certificates and the synthesis, for a representative SMC law.

SMC switching law K₁ = 50 N·m, K₂ = 2 N·m·s/rad, Φ = 0.3 rad/s; fuzzy SMC on |s̄| ≤ 1.5 rad/s; requested
margin 0.05. Prints one row per design: the synthesis time (which includes its certificates), the time of one
certificate of the synthesised law (median of 3 runs for the fuzzy SMC, one run for the fuzzy PD), the boxes
examined, the verdict, the least margin found, the proven lower bound, and the tightness (largest ratio
|τ_fuzzy|/|τ_smc| beyond the first input peak, and its slack over 1 + margin).

Run: ``.venv/bin/python benchmarks/stability.py`` (≈1 min on the project's 2-core machine).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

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


def main() -> None:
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
