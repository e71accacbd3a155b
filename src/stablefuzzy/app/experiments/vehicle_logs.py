"""Simulated vehicle logs (issue 25) and the structure an identification takes from a parameter file.

:func:`simulated_logs` runs a controller on plants as a vehicle would log it (:mod:`stablefuzzy.io.vehicle_log`):
the *measured* steer angle and drive speed (with the enabled sensor effects: noise, quantisation), the steer
voltage *applied* over each sample (the command, one sample late with the computation delay on), and the steer
current at the sample (the amplifier's current sense, taken exact). :func:`motor_facts` is what
:func:`stablefuzzy.identify.identify` takes as known.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from stablefuzzy.identify import Identification, MotorFacts
from stablefuzzy.io.vehicle_log import VehicleLog
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.params import PlantBatch, PlantParams
from stablefuzzy.references import ReferenceTrajectory
from stablefuzzy.simulate import simulate

__all__ = ["identification_table", "motor_facts", "simulated_logs"]


def simulated_logs(plants: PlantBatch, controller: Any, reference: ReferenceTrajectory, *, t_final: float,
                   effects: Effects, seed: int) -> list[VehicleLog]:
    """One log per plant of ``plants``: ``controller`` tracking ``reference`` for ``t_final`` [s] (module notes)."""
    res = simulate(plants, controller, reference, t_final=t_final, effects=effects, seed=seed, record="full")
    if res.measurements is None or res.voltage is None or res.current is None:
        raise RuntimeError("simulate did not record the trajectories")
    y, u = res.measurements, res.voltage[:, :, 1]
    applied = np.concatenate([u[:, :1], u[:, :-1]], axis=1) if effects.delay else u
    return [VehicleLog(res.t.copy(), y.position[b, :, 1].copy(), y.velocity[b, :, 0].copy(), applied[b].copy(),
                       res.current[b, :, 1].copy(), source=f"simulated member {b} (seed {seed})")
            for b in range(plants.size)]


def motor_facts(plant: PlantParams, effects: Effects) -> MotorFacts:
    """The structure identification takes as known, from a parameter file's plant and the rate governor."""
    m, v = plant.steer_motor, plant.vehicle
    rate = effects.rate_limit.max_rate if effects.rate_limit is not None else math.inf
    return MotorFacts(gear_ratio=m.gear_ratio, amplifier_gain=m.amplifier_gain, supply_voltage=m.supply_voltage,
                      current_limit=m.current_limit, rate_threshold=rate, blend_speed=v.friction_blend_speed,
                      stick_rate=v.steer_stick_rate, plant=plant)


def identification_table(result: Identification) -> str:
    """The estimates as plain text: per parameter the value, the joint interval and, if not identified, why;
    then cond of each scaled regressor and the samples used."""
    lines = [f"{'parameter':40s} {'estimate':>12s}   interval ({result.level:.0%} joint)"]
    for name, e in result.estimates.items():
        if e.identified:
            lines.append(f"{name:40s} {e.value:12.5g}   [{e.low:.5g}, {e.high:.5g}]"
                         + (f"  ({e.reason})" if e.reason else ""))
        else:
            lines.append(f"{name:40s} {'—':>12s}   not identified: {e.reason}")
    lines.append("cond(W): " + ", ".join(f"{k} {v:.3g}" for k, v in result.condition.items())
                 + "; samples: " + ", ".join(f"{k} {v}" for k, v in result.samples.items()))
    return "\n".join(lines)
