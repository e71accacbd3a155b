"""Shared designs and dense checks for the stability, synthesis and stability-figure tests.

Synthesising a fuzzy PD takes ≈10 s (Nelder–Mead on a 121² grid plus its certificate), so every design is
built once per test session (``functools.cache``) and shared by the modules that need it.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.cache import ResultCache
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.stability import margin_1d, margin_2d
from stablefuzzy.synthesis import SynthesisResult, synthesize_fpd, synthesize_fsmc

#: A representative SMC switching law: K₁ = 50 N·m, K₂ = 2 N·m·s/rad, Φ = 0.3 rad/s.
SMC = SwitchingLaw(k1=50.0, k2=2.0, boundary_layer=0.3)
#: The fuzzy SMC's input range N [rad/s].
FSMC_DOMAIN = 1.5
#: The certificates' rounding allowance (``stablefuzzy.stability``): a point is a violation when its relative
#: margin is below −1e-12, far above the ≈1e-15 rounding of the exact centroid.
ROUND = 1e-12


def _cache() -> ResultCache:
    return ResultCache.default()  # the session's cache (tests/conftest.py): shared by the pytest-xdist workers


@functools.cache
def synthesised_fsmc(spacing: float = 1.0) -> SynthesisResult:
    """The default 9-term fuzzy SMC of :data:`SMC` on |s̄| ≤ :data:`FSMC_DOMAIN`, margin 0.05."""
    return _cache().get_or_compute("test-fsmc", (SMC, FSMC_DOMAIN, spacing),
                                   lambda: synthesize_fsmc(SMC, domain=FSMC_DOMAIN, spacing=spacing))


@functools.cache
def synthesised_fpd(n_terms: int = 9) -> SynthesisResult:
    """The default Table-1 fuzzy PD of :data:`SMC` (n_terms × n_terms rules), margin 0.05."""
    return _cache().get_or_compute("test-fpd", (SMC, n_terms), lambda: synthesize_fpd(SMC, n_terms=n_terms))


def dense_s_bar(s_min: float, s_max: float, *, n: int = 1_000_000, extra: tuple[float, ...] = ()) -> NDArray:
    """``n`` points of s̄ on [−s_max, −s_min] ∪ [s_min, s_max]: per side half geometric (resolving the origin),
    half uniform, plus the given breakpoints (e.g. ±Φ, where the SMC law has its kink) on both sides."""
    quarter = n // 4
    side = np.concatenate((np.geomspace(s_min, s_max, quarter), np.linspace(s_min, s_max, quarter)))
    e = np.asarray(extra, dtype=np.float64)
    side = np.concatenate((side, e[(e >= s_min) & (e <= s_max)]))
    return np.concatenate((-side, side))


def fsmc_margins(smc: SwitchingLaw, law: FuzzySMCLaw, s: NDArray) -> NDArray:
    """Relative margin of eq. (12) at the points ``s`` [rad/s]."""
    return margin_1d(law.torque, smc.torque, s)


def dense_fpd_grid(origin_tol: float, *, n: int = 1000) -> NDArray:
    """The ``n × n`` grid of [−1, 1]² without the excluded band |x₁ + x₂| < origin_tol, shape (≤ n², 2)."""
    g = np.linspace(-1.0, 1.0, n)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return x[np.abs(x.sum(axis=1)) >= origin_tol]


def fpd_margins(smc: SwitchingLaw, law: FuzzyPDLaw, x: NDArray) -> NDArray:
    """Relative margin of eq. (14) at normalised states ``x`` (batch, 2), against τ_smc(N_s·ŝ)."""
    return margin_2d(law.torque, lambda s_hat: smc.torque(law.input_scale * s_hat), x)


def default_fpd_band(smc: SwitchingLaw, law: FuzzyPDLaw) -> float:
    """``certify_fpd``'s default excluded band half-width, 1 % of Φ in ŝ: 0.01·Φ/N_s [-]."""
    return 0.01 * smc.boundary_layer / law.input_scale
