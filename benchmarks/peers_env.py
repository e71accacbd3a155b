"""The separate environment of the GPL / numpy<2 peer (pyfuzzylite 8), created on demand: ``benchmarks/.venv-peers``.

pyfuzzylite 8 requires numpy < 2 and is GPL-3 (peers.md): it is never installed into the project's environment and
never imported by it. :func:`peer_python` creates the virtual environment once (``python -m venv`` with this
interpreter's base Python, then ``pip install "numpy<2" pyfuzzylite==8.0.6`` from PyPI) and returns its Python;
the benchmark runs ``_fuzzylite_peer.py`` there as a subprocess and reads its timings as JSON.

Run alone to create (or check) it: ``python benchmarks/peers_env.py``.
"""

from __future__ import annotations

import subprocess
import sys
import venv
from pathlib import Path

HERE = Path(__file__).resolve().parent
ENV = HERE / ".venv-peers"
REQUIREMENTS = ("numpy<2", "pyfuzzylite==8.0.6")


def peer_python(*, create: bool = True) -> Path | None:
    """The peer environment's interpreter (created if missing and ``create``), or None if it cannot be had."""
    python = ENV / "bin" / "python"
    probe = [str(python), "-c", "import fuzzylite, numpy; assert numpy.__version__ < '2'"]
    if python.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return python
    if not create:
        return None
    print(f"creating {ENV} (numpy<2 + pyfuzzylite, once) …", file=sys.stderr)
    venv.EnvBuilder(with_pip=True, clear=True).create(ENV)
    pip = subprocess.run([str(python), "-m", "pip", "install", "-q", *REQUIREMENTS], capture_output=True, text=True)
    if pip.returncode != 0:
        print(f"pyfuzzylite environment failed: {pip.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
        return None
    return python


if __name__ == "__main__":
    print(peer_python() or "unavailable")
