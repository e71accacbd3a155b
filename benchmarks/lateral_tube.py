"""How conservative the proven lateral-error tube is (issue 27 item 4; :mod:`stablefuzzy.tracking.tube`).

For each certified steer controller of the default design with a bang-bang steer disturbance of ``A`` N·m at 0.5 Hz
among its effects (designed and certified with it: the certificate's w̄ holds it; its datasheet,
:mod:`stablefuzzy.datasheet`) and each speed, ``N`` plants from the box (seed 8) plus the nominal run Stanley (k =
2.5, k_s = 1) on a straight path and on the R = 10 m turn for 12 s on the full plant — dry friction on, which the
certificate leaves out — with the steer at rest and the command's rate limited to the datasheet's ω̄_d, twice:
started at the tube's edge (e_f = ±0.95 E: does every trajectory stay inside?) and 0.3 m off the path (the worst
|e_f| of any plant at any instant after 8 s, once the loop has come to rest, against E: the acceptance of issue 27
asks E ≤ 3 × the worst; with friction, the steer's hold error is what remains). Where Lemma T gives no tube (the
command would move faster than the datasheet covers) it says so.

Run: ``.venv/bin/python benchmarks/lateral_tube.py [N] [CONTROLLERS] [A]`` (default 1000 plants, smc,fsmc,fpd,fpid,
A = 1 N·m; a law that cannot be designed with the disturbance is reported and skipped — since the linkage's K₁
terms (issue 25) the P(I+D)'s K₁ with the margin exceeds the actuator already at 1 N·m; the design and
certificates with the disturbance take a few minutes once, then the result cache holds them).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numpy.typing import NDArray

import stablefuzzy as sf
from stablefuzzy.cache import ResultCache
from stablefuzzy.datasheet import steer_datasheet
from stablefuzzy.errors import ParameterError
from stablefuzzy.plant.effects import Disturbance, Effects
from stablefuzzy.suite import design_controllers, sampled_certificates
from stablefuzzy.tracking import Circle, Line, PlantSteer, Stanley, SteerLimits, stanley_tube, track

OFFSET, SETTLED = 0.3, 8.0  # [m], [s]: the second start, and when its error is measured
RADIUS = 10.0  # [m]: the turn


def _start(path: str, offset: NDArray[np.float64], wheelbase: float) -> tuple[NDArray[np.float64], float]:
    """Rear-axle poses with the front axle ``offset`` [m] left of the path (the turn: from Stanley's steady state,
    the rear axle on √(R² − L²), shifted radially), and the initial steer."""
    start = np.zeros((offset.size, 3))
    if path == "line":
        start[:, 1] = offset
        return start, 0.0
    r = math.sqrt(RADIUS**2 - wheelbase**2)
    start[:, 1] = RADIUS - r + offset * RADIUS / r
    return start, math.atan(wheelbase / r)


def main(n: int, names: tuple[str, ...], amplitude: float) -> None:
    unc = sf.ParameterUncertainty.load()
    cache = ResultCache.default()
    fx = Effects(disturbance=Disturbance(amplitude=(0.0, amplitude), frequency=0.5, square=True))
    designable = []
    for name in names:  # the laws this disturbance leaves a design for
        try:
            design_controllers(unc, effects=fx, cache=cache, only=(name,))
            designable.append(name)
        except ParameterError as exc:
            print(f"{name:6s} no design with a {amplitude:g} N·m disturbance: {exc}")
    names = tuple(designable)
    suite = design_controllers(unc, effects=fx, cache=cache, only=names)
    certs = sampled_certificates(suite, uncertainty=unc, effects=fx, workers=2, cache=cache)
    plants = sf.PlantBatch(np.vstack([unc.nominal.to_array(), unc.sample(n, seed=8).values]))
    stanley, lw = Stanley(gain=2.5, softening=1.0), unc.nominal.vehicle.wheelbase
    sign = np.where(np.arange(plants.size) % 2 == 0, 1.0, -1.0)
    paths = {"line": (Line(length=40.0), (0.0, 0.0)), "turn": (Circle(radius=RADIUS), (1 / RADIUS, 1 / RADIUS))}
    print(f"{'law':6s} {'path':5s} {'v [m/s]':>8s} {'ε [°]':>7s} {'tube E [mm]':>12s} {'edge start: inside':>19s} "
          f"{'from 0.3 m: worst after 8 s [mm]':>33s} {'E/worst':>8s}")
    for name in names:
        sheet = steer_datasheet(name, suite.controllers[name], certs[name], envelope=suite.spec.envelope,
                                plant=unc.nominal, effects=fx)
        for label, (path, kappa) in paths.items():
            for v in (1.0, 1.5):
                head = f"{name:6s} {label:5s} {v:8.1f} {np.degrees(sheet.epsilon):7.2f}"
                try:
                    tube = stanley_tube(sheet, stanley, speed=v, wheelbase=lw, curvature=kappa)
                except ParameterError as exc:
                    print(f"{head}  no tube: {exc}")
                    continue
                worst = []
                for offset, after in ((0.95 * tube.width, 0.0), (OFFSET, SETTLED)):
                    start, steer0 = _start(label, offset * sign, lw)
                    res = track(plants, path, stanley, speed=v, t_final=12.0, initial_pose=start,
                                initial_steer=steer0, steer=PlantSteer(controller=suite.controllers[name], effects=fx),
                                limits=SteerLimits(rate=sheet.reference_rate_max), record_every=5)
                    worst.append(float(np.max(np.abs(res.front.lateral[:, res.t >= after]))))
                print(f"{head} {1e3 * tube.width:12.2f} {worst[0] <= tube.width!s:>19s} {1e3 * worst[1]:33.2f} "
                      f"{tube.width / worst[1]:8.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000,
         tuple(sys.argv[2].split(",")) if len(sys.argv) > 2 else ("smc", "fsmc", "fpd", "fpid"),
         float(sys.argv[3]) if len(sys.argv) > 3 else 1.0)
