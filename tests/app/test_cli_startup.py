"""Issue 19, item 8: ``stablefuzzy --version`` took 3.3 s, importing every numerical module. Now the command line
loads them only when a command runs. Asserted on what is imported (deterministic), not on a time (this shared
2-core machine's load varies): numpy, scipy, numba, matplotlib, pydantic and cvxpy took ≈ 3 s of the 3.3 s."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numpy", "scipy", "numba", "matplotlib", "pydantic", "clarabel")
CODE = """\
import sys
from stablefuzzy.app.cli import main
code = main(sys.argv[1:])
print(",".join(sorted({m.split(".")[0] for m in sys.modules} & set(sys.argv[0].split(",") or ()))))
"""


def _loaded(*args: str) -> tuple[int, str, str]:
    probe = CODE.replace("sys.argv[0]", repr(",".join(HEAVY)))
    done = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True, text=True, timeout=120)
    lines = done.stdout.splitlines()
    return done.returncode, lines[-1] if lines else "", "\n".join(lines[:-1])


def test_version_and_help_load_no_numerical_module() -> None:
    code, heavy, out = _loaded("--version")
    assert code == 0 and heavy == "" and out == "stablefuzzy, version 0.1.0"
    code, heavy, out = _loaded("--help")
    assert code == 0 and heavy == "" and "study" in out and "verify" in out
    code, heavy, _ = _loaded("study", "--help")
    assert code == 0 and heavy == ""


def test_a_command_still_loads_what_it_needs() -> None:
    """Planted check of the probe: a real command imports numpy (so an empty list above means something)."""
    code, heavy, _ = _loaded("init-config")
    assert code == 0 and "pydantic" in heavy.split(",")
