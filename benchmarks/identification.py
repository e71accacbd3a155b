"""How well :func:`stablefuzzy.identify.identify` recovers the plants of simulated logs (issue 25; docs/vehicle.md).

``N`` plants drawn from the design box (seed 5) each run the default SMC on the default exciting reference
(:func:`stablefuzzy.excitation.excitation_reference`, ``D`` seconds) and are logged
(:func:`stablefuzzy.app.experiments.vehicle_logs.simulated_logs`), with no sensor effects ("clean") and with
noise, quantisation and the computation delay ("sensors"). Per identified quantity (the servo's R, L, Kb; the
steer row's Ω/(η Kt), what the logs identify by themselves) it prints the share of logs whose joint interval
holds the truth, the median error in units of σ (half-width / z) and in per cent, and the median half-width;
then on how many logs K₁ and K₂ of the identified box (:func:`~stablefuzzy.identify.identified_uncertainty`) is at least
what the log's plant needs. Acceptance of issue 25: share ≥ 0.93 and |median error| < 0.2 σ on 200 logs, and K₁
covering on every log.

Run: ``.venv/bin/python benchmarks/identification.py [N] [D]`` (default 20 plants, 60 s: about a minute).
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.stats import norm

import stablefuzzy as sf
from stablefuzzy.app.experiments.vehicle_logs import motor_facts, simulated_logs
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.excitation import excitation_reference
from stablefuzzy.identify import identified_uncertainty, identify
from stablefuzzy.plant.effects import Effects, MeasurementNoise, Quantisation
from stablefuzzy.plant.uncertainty import TIED_PARAMETERS, ParameterBound, ParameterUncertainty

SERVO = ("steer_motor.resistance", "steer_motor.inductance", "steer_motor.back_emf_constant")
ROW = ("vehicle.coupling_inertia", "vehicle.steer_inertia", "vehicle.cs2", "vehicle.steer_friction_rolling",
       "vehicle.steer_friction_standstill")


def _truth(plant: sf.PlantParams, name: str) -> float:
    m, v = plant.steer_motor, plant.vehicle
    group, key = name.split(".")
    value = float(getattr(m if group == "steer_motor" else v, key))
    return value if group == "steer_motor" else value / (m.efficiency * m.torque_constant)


def _gains_cover(out, unc: ParameterUncertainty, truth: sf.PlantParams) -> bool:
    """K₁ and K₂ of the identified box (η supplied as the prior's interval; what a log leaves unidentified, the
    prior's interval, Cs1 [0, 0.5]) ≥ the K₁, K₂ its plant needs (the box between the estimate and the truth), SMC
    with and without computed torque."""
    given = {n: unc.interval(n) for n in out.unidentified if n not in TIED_PARAMETERS} | {"vehicle.cs1": (0.0, 0.5)}
    box = identified_uncertainty(out, unc, supplied=given)
    bounds = dict(box.bounds)
    for name, e in out.estimates.items():
        if e.identified and name not in TIED_PARAMETERS and name not in given:
            x, t = (float(getattr(getattr(p, name.split(".")[0]), name.split(".")[1])) for p in (box.nominal, truth))
            bounds[name] = ParameterBound(min(x, t), max(x, t), "estimate to truth")
    need = ParameterUncertainty(box.nominal, bounds)
    env = OperatingEnvelope()
    pairs = [tuple(smc_gains(b, env, lambda_=5.0, computed_torque=ct) for b in (box, need)) for ct in (False, True)]
    return all(have.k1 >= need.k1 and have.k2 >= need.k2 for have, need in pairs)


def main(n: int, duration: float) -> None:
    unc = sf.ParameterUncertainty.load()
    plants = unc.sample(n, seed=5)
    ctrl = sf.design_controllers(unc, only=("smc",)).controllers["smc"]
    for label, fx in (("clean", Effects()),
                      ("sensors", Effects(quantisation=Quantisation(), noise=MeasurementNoise(), delay=True))):
        logs = simulated_logs(plants, ctrl, excitation_reference(duration=duration), t_final=duration, effects=fx,
                              seed=3)
        rows: dict[str, list[tuple[bool, float, float, float]]] = {k: [] for k in (*SERVO, *ROW)}
        covered = 0
        for b, log in enumerate(logs):
            out = identify([log], motor_facts(unc.nominal, fx), efficiency=(0.8, 0.8))
            covered += _gains_cover(identify([log], motor_facts(unc.nominal, fx),
                                             efficiency=unc.interval("steer_motor.efficiency")), unc, plants.member(b))
            z = float(norm.ppf(1 - 0.05 / (2 * 4)))  # the servo regression's Bonferroni z (the row's is close)
            for name in rows:
                e = out.estimates[name] if name in SERVO else out.ratios[name]
                t = _truth(plants.member(b), name)
                half = 0.5 * (e.high - e.low)
                rows[name].append((e.low <= t <= e.high, (e.value - t) / (half / z), e.value / t - 1, half / abs(t)))
        print(f"\n{label}: {n} plants of the box, {duration:g}-s logs")
        print(f"{'quantity':42s} {'covered':>8s} {'median err [σ]':>15s} {'median err':>11s} {'half-width':>11s}"
              f" {'acceptance':>11s}")
        met = covered == n
        for name, r in rows.items():
            a = np.array(r, dtype=float)
            what = name if name in SERVO else f"{name} / (η Kt)"
            share, bias = float(a[:, 0].mean()), float(np.median(a[:, 1]))
            ok = share >= 0.93 and abs(bias) < 0.2  # issue 25: ≥ 93 % covered, |median error| < 0.2 σ
            met &= ok
            print(f"{what:42s} {share:8.2f} {bias:+15.2f} {100 * np.median(a[:, 2]):+10.2f}% "
                  f"{100 * np.median(a[:, 3]):10.2f}% {'met' if ok else 'NOT MET':>11s}")
        print(f"K₁ and K₂ of the identified box ≥ what the plant needs (SMC, SMC-CT): {covered} of {n} logs")
        print(f"issue 25's identification acceptance on these logs: {'met' if met else 'NOT MET'}"
              + (" (clean logs are not its case)" if label == "clean" else ""))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20, float(sys.argv[2]) if len(sys.argv) > 2 else 60.0)
