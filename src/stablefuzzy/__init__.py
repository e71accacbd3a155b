"""stablefuzzy: design, certify, simulate and compare stable fuzzy controllers for AGV steering.

Implements Wijesoma & Kodagoda, "Design of stable fuzzy controllers for an AGV" (IROS 2000): the AGV plant
(eq. 1-2), sliding-mode control (eq. 3-9), the fuzzy SMC (eq. 10-12), the fuzzy PD of Table 1 (eq. 13-14) and
the fuzzy P(I+D).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("stablefuzzy")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without installation
    __version__ = "0.0.0"

__all__ = ["__version__"]
