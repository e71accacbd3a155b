"""Issue 19, item 4: Ctrl-C in the first seconds of the certificate phase of ``verify`` (two spawned workers).

A terminal's Ctrl-C sends SIGINT to the whole foreground process group: the command and its workers. The workers
ignore it; the command cancels them and exits 130 with one line (after click's blank line closing the ``^C``)
and no traceback from anyone. The child runs in its own session so that the signal reaches its group only.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = """\
import sys
from stablefuzzy.app import cli
from stablefuzzy.app.config import Config
from stablefuzzy.suite import certify_controllers

config = Config.model_validate({})
real_design, real_sampled = cli.design_controllers, cli.sampled_certificates
cli.load_config = lambda path: config
# the two-input laws: their certificates are the longest (seconds each, after the workers' imports)
cli.design_controllers = lambda *a, **k: real_design(*a, **{**k, "only": ("smc", "fpd", "fpid")})

def announced(suite, **kwargs):
    print("certifying", flush=True)
    # six more certificates of the fuzzy P(I+D) first, computed (no cache) in the command's pool: the phase lasts
    # seconds on a fast machine too (its own five certificates take ≈ 2 s there)
    certify_controllers({f"fpid{i}": suite.controllers["fpid"] for i in range(6)}, spec=suite.spec,
                        uncertainty=kwargs["uncertainty"], effects=kwargs.get("effects"), pool=kwargs.get("pool"))
    return real_sampled(suite, **kwargs)

cli.sampled_certificates = announced
sys.exit(cli.main(["verify", "--no-cache"]))  # computed, not read: the phase lasts
"""


@pytest.mark.slow
@pytest.mark.parametrize("after", [0.5, 3.0])  # [s] as the phase starts, and well into it
def test_ctrl_c_in_the_certificate_phase_is_one_line_and_130(after: float) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    child = subprocess.Popen([sys.executable, "-c", SCRIPT], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True, cwd=Path(__file__).resolve().parents[2])
    try:
        assert child.stdout is not None
        assert child.stdout.readline() == "certifying\n"
        time.sleep(after)
        os.killpg(child.pid, signal.SIGINT)
        _, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip() == "stablefuzzy: interrupted", err
