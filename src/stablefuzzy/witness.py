"""An adversarial simulation search for a witness of the loop that runs, where Theorem S proves nothing.

A sampled-data certificate (:func:`~stablefuzzy.stability.certify_sampled`) that does not hold is either
``small_signal_unstable`` — the *friction-free* loop linearised at s̄ = 0 is unstable at a plant point — or
``undecided``. Neither is a statement about the plant that runs, which has dry friction, limits and the servo's
dynamics: friction may quench a small-signal cycle, and an undecided design may still chatter. This module
simulates the full plant (:func:`~stablefuzzy.simulate.simulate`: stick/slip friction, current limiter, rate
governor and the other enabled effects) under the very controller, on the default trapezoid, at the nominal
plant and at every vertex of (Mω, η, Kt, R, Cs2, τsf,roll) of the box — Kb moving with Kt, the friction at both
ends since a low friction quenches less — and looks for chatter: a steer-voltage HF fraction (power above 5 Hz,
:func:`~stablefuzzy.metrics.signals.hf_fraction`) of at least :data:`~stablefuzzy._constants.CHATTER_HF_FRACTION`
after the first ramp starts (t ≥ 1 s).

:func:`with_search` turns a found chatter into the verdict ``violated`` with its witness (the plant point, HF
fraction and voltage total variation): a limit cycle of the loop that runs, found in simulation. Otherwise the
verdict stays, carrying the search (``search``: what was simulated, the largest HF fraction and TV, where). A
certificate that holds is returned unchanged (the search is for what the proof leaves open).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from stablefuzzy._constants import CHATTER_HF_FRACTION
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.metrics.signals import hf_fraction, total_variation_per_second
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantBatch
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import default_reference
from stablefuzzy.simulate import simulate
from stablefuzzy.stability import SampledCertificate, Verdict

__all__ = ["SEARCH_PARAMETERS", "chatter_search", "with_search"]

#: The box directions the search takes to both ends (the effective axis box of Theorem S and the friction).
SEARCH_PARAMETERS = ("vehicle.steer_inertia", "steer_motor.efficiency", "steer_motor.torque_constant",
                     "steer_motor.resistance", "vehicle.cs2", "vehicle.steer_friction_rolling")
#: The scenario: the default trapezoid, its first ramp starting at 1 s.
SEARCH_DURATION, SEARCH_FROM = 12.0, 1.0


def _plants(uncertainty: ParameterUncertainty) -> tuple[PlantBatch, list[dict[str, Any]]]:
    names = tuple(n for n in SEARCH_PARAMETERS if n in uncertainty.bounds)
    corners = uncertainty.vertices(names)
    values = np.vstack((uncertainty.nominal.to_array()[None, :], corners.values))
    index = {n: PARAMETER_NAMES.index(n) for n in names}
    labels = [{"point": "nominal"}] + [{n: float(row[j]) for n, j in index.items()} for row in corners.values]
    return PlantBatch(values), labels


def chatter_search(controller: SteerController, *, uncertainty: ParameterUncertainty,
                   effects: Effects | None = None) -> dict[str, Any]:
    """Simulate the full plant at the nominal point and the box's vertices; report the worst chatter (module notes).

    Returns
    -------
    dict
        ``chatter_found`` (bool), ``hf_fraction`` and ``tv_v_per_s`` (the largest over the plants), ``plant`` (the
        label of the plant with the largest HF fraction), ``plants`` (how many), ``criterion`` and ``scenario``.
    """
    plants, labels = _plants(uncertainty)
    res = simulate(plants, controller, default_reference(), t_final=SEARCH_DURATION,
                   control_period=controller.control_period, effects=Effects() if effects is None else effects,
                   on_divergence="stop")
    keep = res.t >= SEARCH_FROM
    volts = np.asarray(res.voltage, dtype=np.float64)[:, keep, 1]
    hf = np.nan_to_num(np.asarray(hf_fraction(volts, res.t[keep]), dtype=np.float64), nan=1.0)
    tv = np.asarray(total_variation_per_second(volts, res.t[keep]), dtype=np.float64)
    worst = int(np.argmax(hf))
    return {"chatter_found": bool(hf[worst] >= CHATTER_HF_FRACTION), "hf_fraction": float(hf[worst]),
            "tv_v_per_s": float(np.nanmax(tv)), "plant": labels[worst], "plants": len(labels),
            "criterion": f"steer-voltage HF fraction (above 5 Hz) ≥ {CHATTER_HF_FRACTION:g} after t = "
                         f"{SEARCH_FROM:g} s",
            "scenario": f"full plant (dry friction, limits, effects), default trapezoid, {SEARCH_DURATION:g} s, "
                        "the nominal point and the box vertices of " + ", ".join(SEARCH_PARAMETERS)}


def with_search(certificate: SampledCertificate, controller: SteerController, *, uncertainty: ParameterUncertainty,
                effects: Effects | None = None) -> SampledCertificate:
    """The certificate with the search's result: ``violated`` (a limit cycle of the loop that runs, found in
    simulation) when it finds chatter, else the verdict unchanged with ``search`` attached; ``holds``: as is."""
    if certificate.holds:
        return certificate
    found = chatter_search(controller, uncertainty=uncertainty, effects=effects)
    if not found["chatter_found"]:
        return dataclasses.replace(certificate, search=found)
    witness = {"kind": "limit cycle of the full plant in simulation (chatter)", "plant": found["plant"],
               "hf_fraction": found["hf_fraction"], "tv_v_per_s": found["tv_v_per_s"],
               "small_signal": None if certificate.witness is None else dict(certificate.witness)}
    return dataclasses.replace(certificate, verdict=Verdict.VIOLATED, witness=witness, search=found,
                               method=f"{certificate.method}; simulation of the full plant found chatter "
                                      f"(HF fraction {found['hf_fraction']:.2f})")
