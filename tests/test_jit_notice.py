"""The one-line notice before the first compilation (issue 9: no silent 18 s wait for a pip user)."""

from __future__ import annotations

import os
import subprocess
import sys

CODE = ("import stablefuzzy as sf; sf.simulate(sf.load_params(), sf.SteerPID(kind='PD', kp=10.0, ki=0.0, kd=1.0, "
        "drive=sf.controllers.SpeedLoop(feedforward=0.0, reference_speed=1.0)), sf.default_reference(), t_final=0.02)")

def _run(cache: str) -> str:
    env = {**os.environ, "XDG_CACHE_HOME": cache}  # numba's own cache (NUMBA_CACHE_DIR or in-tree) is kept
    return subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True, check=True).stderr

def test_notice_once_per_installation(tmp_path) -> None:
    first = _run(str(tmp_path))
    assert first.count("stablefuzzy: compiling the numerical kernels on first use") == 1
    assert list((tmp_path / "stablefuzzy").glob("compiled-*"))  # marked when the process ended
    assert "compiling" not in _run(str(tmp_path))  # the next process is silent
