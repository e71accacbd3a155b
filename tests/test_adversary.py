"""The adversary of issue 21 (item 6) against what Theorem S claims, on the full plant (not the theorem's model).

The claim is about the loop without dry friction (the certificate says so); here the full simulated plant — the
coupled drive, the rate governor, the current limiter, RK4 at 1 ms — with friction set to zero, at every vertex
of the box (and, as evidence beyond the claim, at interior points), from initial states on the boundary of the
certified region aimed at its largest |ė|, |i|, |s̄| and limiter row, under a bang-bang steer disturbance
(a square wave) at several frequencies within the w̄ the certificate assumes. The law is held for 10 ms as in the loop
that runs, and the state is read at every 1 ms: the region at the samples, the linear region of the servo at
every instant (|ω| ≤ ω_max, |i| ≤ I_max, the limiter's |i + i'/k_c| ≤ I_max) and the band at the end.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

import stablefuzzy as sf
from stablefuzzy.controllers.gains import OperatingEnvelope, smc_gains
from stablefuzzy.plant.agv import GAMMA, I_STEER, OMEGA, cruise_state
from stablefuzzy.plant.effects import Disturbance, Effects
from stablefuzzy.plant.params import M_KB, M_R, STEER_MOTOR
from stablefuzzy.references import ConstantVelocity, ReferenceTrajectory, Step

UNC = sf.ParameterUncertainty.load()
NOM = UNC.nominal
MOTOR = NOM.steer_motor
ENV = OperatingEnvelope()
NO_FRICTION = {"vehicle.steer_friction_rolling": 0.0, "vehicle.steer_friction_standstill": 0.0}


@dataclass(frozen=True, eq=False)
class _Held:
    """The controller run every ``every`` plant steps with its command held: the sampled loop, read at 1 ms."""

    inner: Any
    every: int

    @property
    def control_period(self) -> float:
        return self.inner.control_period / self.every

    def reset(self, batch: int) -> Any:
        return (self.inner.reset(batch), None, 0)

    def step(self, state: Any, t: float, y: Any, r: Any) -> tuple[np.ndarray, Any]:
        inner, held, count = state
        if count % self.every == 0:
            held, inner = self.inner.step(inner, t, y, r)
        return held, (inner, held, count + 1)


def _vertices(speed_end: int) -> list[sf.PlantParams]:
    i = UNC.interval
    m = MOTOR
    out = []
    for mw, eta, kt, r in itertools.product(i("vehicle.steer_inertia"), i("steer_motor.efficiency"),
                                            i("steer_motor.torque_constant"), i("steer_motor.resistance")):
        out.append(NOM.with_values({**NO_FRICTION, "vehicle.steer_inertia": mw, "steer_motor.efficiency": eta,
                                    "steer_motor.torque_constant": kt, "steer_motor.resistance": r,
                                    "steer_motor.back_emf_constant": m.back_emf_constant * kt / m.torque_constant,
                                    "vehicle.cs2": i("vehicle.cs2")[speed_end]}))
    return out


def _interior(count: int, seed: int) -> list[sf.PlantParams]:
    rng = np.random.default_rng(seed)
    names = ("vehicle.steer_inertia", "steer_motor.efficiency", "steer_motor.torque_constant",
             "steer_motor.resistance", "vehicle.cs2")
    out = []
    for _ in range(count):
        values = {n: rng.uniform(*UNC.interval(n)) for n in names}
        kb = MOTOR.back_emf_constant * values["steer_motor.torque_constant"] / MOTOR.torque_constant
        out.append(NOM.with_values({**NO_FRICTION, **values, "steer_motor.back_emf_constant": kb}))
    return out


def _starts(cert, lam: float, count: int) -> np.ndarray:
    """(e, ė, i) on the certified region's boundary: S1 the ellipsoid V = c_max aimed at the largest |ė|, |i|,
    |s̄| and limiter row (both signs) and random directions; S2 the corners of the initial box."""
    reg = cert.region
    if reg["condition"] == "S1":
        p_inv, level = np.linalg.inv(np.array(reg["lyapunov_matrix"])), reg["lyapunov_level"] * (1 - 1e-9)
        ax_l, ax_r, kb_n = MOTOR.inductance, MOTOR.resistance, MOTOR.back_emf_constant * MOTOR.gear_ratio
        kc = MOTOR.current_loop_bandwidth
        dirs = [np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), np.array([lam, 1.0, 0]),
                np.array([0, kb_n / (ax_l * kc), 1 - ax_r / (ax_l * kc)]),
                *np.random.default_rng(7).normal(size=(count, 3))]
        out = [s * np.sqrt(level) * p_inv @ d / np.sqrt(d @ p_inv @ d) for d in dirs for s in (1.0, -1.0)]
        return np.array(out)
    box = reg["initial_box"]
    half = np.array([box["e"], box["edot"], box["i"]]) * (1 - 1e-9)
    return np.array([half * np.array(signs) for signs in itertools.product((1, -1), repeat=3)])


def _run(controller, plants: list[sf.PlantParams], starts: np.ndarray, speed: float, freq: float,
         amplitude: float, t_final: float):
    """Every plant × start in one batch, steer reference held at 0, cruise at ``speed``."""
    members = [p for p in plants for _ in starts]
    batch = sf.PlantBatch.from_params(members)
    x0 = cruise_state(batch, speed)
    tiled = np.tile(starts, (len(plants), 1))
    x0[:, GAMMA] = -tiled[:, 0]  # e = γ_d − γ with γ_d = 0
    x0[:, OMEGA] = -tiled[:, 1]  # ė = ω_d − ω with ω_d = 0
    x0[:, I_STEER] = tiled[:, 2]
    x0[:, 6], x0[:, 7] = x0[:, GAMMA], x0[:, OMEGA]  # the motor side equals the road wheels (no backlash)
    ref = ReferenceTrajectory(drive=ConstantVelocity(speed), steer=Step(amplitude=0.0))
    fx = Effects(disturbance=Disturbance(amplitude=(0.0, amplitude), frequency=freq, square=True))
    held = _Held(controller, every=10)
    return sf.simulate(batch, held, ref, t_final=t_final, control_period=0.001, effects=fx, initial_state=x0)


def _admissible_amplitude(controller, w_bar: float) -> float:
    """The steer disturbance d(t) the certificate's w̄ admits on a hold at constant speed: w̄ less the Cs1 ω² it
    must also absorb and a tenth of the drive coupling N v̇ (the speed loop keeps v̇ small here); the c ω_d share
    is free on a hold (ω_d = 0)."""
    terms = smc_gains(UNC, ENV, lambda_=controller.lambda_, computed_torque=False, effects=Effects()).terms
    return float(w_bar - terms["Cs1·ω²"] - 0.1 * terms["coupling N·v̇"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smc", "fsmc", "fpd"])
def test_no_trajectory_leaves_the_proven_bounds_on_the_full_plant(name: str, suite, sampled) -> None:
    """At the 32 vertices (c = Cs2·v at both ends of the speed range) and 16 interior points, from the region's
    boundary, under a bang-bang d(t) at 2, 6 and 15 Hz: V ≤ c_max (S1) or the peaks (S2) at every sample; |ω| ≤ ω_max,
    |i| ≤ I_max and the limiter inactive at every millisecond; |s̄| within the band over the last second."""
    cert, controller = sampled[name], suite.controllers[name]
    assert cert.holds
    lam, reg = controller.lambda_, cert.region
    starts = _starts(cert, lam, count=4)
    amp = _admissible_amplitude(controller, reg["assumed"]["disturbance_n_m"])
    g = MOTOR.amplifier_gain
    worst: dict[str, float] = {}
    cases = [(_vertices(0), 0.5), (_vertices(1), 1.5), (_interior(16, seed=21), 1.0)]
    for (plants, speed), freq in itertools.product(cases, (2.0, 6.0, 15.0)):
        res = _run(controller, plants, starts, speed, freq, amp, t_final=3.0)
        st = res.states  # (batch, n, 8) every 1 ms
        e, edot, cur = -st[..., GAMMA], -st[..., OMEGA], st[..., I_STEER]
        samples = slice(0, None, 10)
        x = np.stack([e, edot, cur], axis=-1)[:, samples]
        if reg["condition"] == "S1":
            v = np.einsum("bki,ij,bkj->bk", x, np.array(reg["lyapunov_matrix"]), x)
            worst["V/c_max"] = max(worst.get("V/c_max", 0.0), float(v.max() / reg["lyapunov_level"]))
        else:
            for k, key in enumerate(("e_max_rad", "edot_max_rad_per_s", "current_max_a")):
                worst[key] = max(worst.get(key, 0.0), float(np.abs(x[..., k]).max() / reg[key]))
        rate_max = reg["assumed"]["steer_rate_max_rad_per_s"]
        worst["|ω|/ω_max"] = max(worst.get("|ω|/ω_max", 0.0), float(np.abs(st[..., OMEGA]).max() / rate_max))
        worst["|i|/I_max"] = max(worst.get("|i|/I_max", 0.0), float(np.abs(cur).max() / MOTOR.current_limit))
        batch = sf.PlantBatch.from_params([p for p in plants for _ in starts]).values
        kb_n = batch[:, STEER_MOTOR + M_KB][:, None] * MOTOR.gear_ratio
        r = batch[:, STEER_MOTOR + M_R][:, None]
        vm = g * res.voltage[..., 1]
        free = (vm - r * cur - kb_n * st[..., OMEGA]) / MOTOR.inductance
        limiter = np.abs(cur + free / MOTOR.current_loop_bandwidth) / MOTOR.current_limit
        worst["limiter"] = max(worst.get("limiter", 0.0), float(limiter.max()))
        s_end = np.abs(edot + lam * e)[:, res.t >= 2.0][:, ::10]
        worst["|s̄|/band"] = max(worst.get("|s̄|/band", 0.0), float(s_end.max() / cert.band))
    assert max(worst.values()) <= 1.0, (name, worst)
