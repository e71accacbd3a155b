"""Speed of the batched sampled-data simulator (issue 3 targets); prints a table, asserts nothing.

Case: the default plant and trapezoid (notes sec. 3) run for 20 s (the profile lasts 12 s and then holds),
control period 10 ms, plant step 1 ms, a plain steer PD with a speed P loop. Batches are perturbed plants
drawn from the default uncertainty box. Numba compilation (cached on disk after the first run) is timed
separately. Run: ``.venv/bin/python benchmarks/simulate.py [--quick]``.
"""

from __future__ import annotations

import argparse
import platform
import resource
import time

import numba
import numpy as np

from stablefuzzy.controllers import SteerPD
from stablefuzzy.plant import cruise_command, load_params
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import default_reference
from stablefuzzy.simulate import simulate

T_FINAL, PERIOD, PLANT_DT = 20.0, 0.01, 1e-3


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the 10,000-plant case")
    args = parser.parse_args()
    plant = load_params()
    reference = default_reference()
    controller = SteerPD(PERIOD, kp=40.0, kd=2.0, drive_voltage=float(cruise_command(plant, 1.0)[0]), speed_gain=5.0)
    uncertainty = ParameterUncertainty.load()

    t0 = time.perf_counter()
    simulate(plant, controller, reference, t_final=0.1, plant_dt=PLANT_DT)
    compile_s = time.perf_counter() - t0

    cases = [("1 run, record='full'", 1, "full", None, 0.5)]
    cases += [("1,000 perturbed plants, record='summary'", 1000, "summary", None, 5.0)]
    cases += [("1,000 perturbed plants, record='metrics'", 1000, "metrics", None, 5.0)]
    if not args.quick:
        cases += [("10,000 perturbed plants, 'summary', chunks of 2,500", 10_000, "summary", 2500, 60.0)]
    rows = []
    for name, n, record, chunk, target in cases:
        batch = plant if n == 1 else uncertainty.sample(n, seed=2024)
        t0 = time.perf_counter()
        result = simulate(batch, controller, reference, t_final=T_FINAL, plant_dt=PLANT_DT, record=record,
                          chunk_size=chunk)
        elapsed = time.perf_counter() - t0
        worst = float(np.max(result.summary.rms_error[:, 1]))
        rows.append((name, elapsed, target, _peak_rss_mb(), worst, result.message))

    print(f"stablefuzzy simulate benchmark — {platform.processor() or platform.machine()}, "
          f"numba {numba.__version__}, numpy {np.__version__}")
    print(f"20 s trapezoid, Ts = {PERIOD * 1e3:g} ms, plant step = {PLANT_DT * 1e3:g} ms, SteerPD; "
          f"first call (compile or cache load): {compile_s:.2f} s")
    header = f"{'case':<52} {'time [s]':>9} {'target [s]':>10} {'ok':>4} {'peak RSS [MB]':>14} {'max RMS e [rad]':>16}"
    print(header)
    print("-" * len(header))
    for name, elapsed, target, rss, worst, message in rows:
        ok = "yes" if elapsed <= target else "NO"
        print(f"{name:<52} {elapsed:9.2f} {target:10.1f} {ok:>4} {rss:14.0f} {worst:16.4f}  {message}")


if __name__ == "__main__":
    main()
