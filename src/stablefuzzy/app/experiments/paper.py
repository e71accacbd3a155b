"""The paper's experiment (section 6, Figs 2–5): every controller on the nominal and the perturbed AGV.

:func:`run_paper` designs the suite (:mod:`.design`: SMC gains from the uncertainty bounds, fuzzy SMC and
fuzzy PD synthesised and certified), simulates each controller on a batch of two plants (nominal, perturbed)
tracking the trapezoidal steer profile, computes the metrics, evaluates the paper's claims from these
numbers (with two small sweeps, boundary layer and membership density, for the chatter claims) and returns
everything as a :class:`PaperResult`; :func:`write_outputs` writes ``metrics.json``, the figures, the
trajectories as CSV and the self-contained ``report.html``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stablefuzzy import metrics
from stablefuzzy.app.config import Config
from stablefuzzy.controllers.laws import FuzzySMCLaw, SwitchingLaw
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.errors import ParameterError
from stablefuzzy.io._atomic import atomic_write
from stablefuzzy.plant.agv import STEER
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.simulate import SimulationResult, simulate
from stablefuzzy.stability import certify_fsmc, lyapunov_rate_positive_fraction, samples_outside_layer
from stablefuzzy.suite import CONTROLLER_NAMES, ControllerSuite, design_controllers
from stablefuzzy.synthesis import fsmc_law, output_centres

__all__ = ["RUN_CONTROLLERS", "PaperResult", "evaluate_run", "run_paper", "write_json_atomic"]

#: Controllers of the comparison, in report order (the whole suite).
RUN_CONTROLLERS = CONTROLLER_NAMES
PLANTS = ("nominal", "perturbed")


@dataclass(frozen=True, slots=True)
class PaperResult:
    """Everything the run produced.

    Attributes
    ----------
    config : Config
        The configuration.
    suite : ControllerSuite
        Designed controllers, gains, syntheses, certificates.
    results : dict
        controller → SimulationResult on the batch (nominal, perturbed).
    runs : dict
        plant → controller → metrics dict.
    claims : list of dict
        ``{"claim", "holds", "evidence"}``.
    sweeps : dict
        ``boundary_layer`` / ``input_spacing`` → rows of the small sweeps behind the chatter claims
        (``input_spacing`` packs the input partition denser and keeps the synthesised output terms — not the
        ``mf-density`` study, which re-synthesises the whole law at each spacing).
    """

    config: Config
    suite: ControllerSuite
    results: dict[str, SimulationResult]
    runs: dict[str, dict[str, dict[str, float]]]
    claims: list[dict[str, Any]]
    sweeps: dict[str, list[dict[str, Any]]]

    def metrics_document(self) -> dict[str, Any]:
        """The ``metrics.json`` document."""
        sc = self.config.scenario
        return {
            "scenario": {
                "speed_m_per_s": sc.speed,
                "t_final_s": sc.t_final,
                "control_period_s": sc.control_period,
                "plant_dt_s": sc.plant_dt,
                "profile": sc.profile.model_dump(),
                "holds_s": sc.holds,
                "perturbed": {"factors": self.config.perturbed.factors, "values": self.config.perturbed.values},
            },
            "design": {
                "spec": _jsonable(dataclasses.asdict(self.suite.spec)),
                "smc_gains": {k: {"k1": g.k1, "k2": g.k2, "terms": g.terms} for k, g in self.suite.gains.items()},
                "synthesis": {
                    k: {
                        "margin": s.margin,
                        "max_ratio": s.max_ratio,
                        "slack": s.slack,
                        "output_scale": s.law.output_scale,
                    }
                    for k, s in self.suite.syntheses.items()
                },
            },
            "runs": self.runs,
            "certificates": {k: c.to_dict() for k, c in self.suite.certificates.items()},
            "claims": self.claims,
            "sweeps": self.sweeps,
        }


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None  # JSON has no inf/NaN: null (e.g. a settling time that never settles)
    return x


def write_json_atomic(path: Path, document: Any) -> None:
    """Write JSON through a temporary file in the same directory and rename it (never a partial file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as fh:
        json.dump(_jsonable(document), fh, indent=2, allow_nan=False)


def evaluate_run(config: Config, result: SimulationResult, *, boundary_layer: float) -> list[dict[str, float]]:
    """The metrics of every batch member of a run (steering metrics + the V̇ > 0 fraction).

    Accepts a result recorded with ``record="full"`` or ``"metrics"`` (the angle is γ_d − e); a summary-only
    result has no trajectory to measure and raises ParameterError.
    """
    sc = config.scenario
    if (result.error is None or result.reference is None or result.voltage is None or result.sliding is None
            or result.lyapunov is None):
        raise ParameterError("evaluate_run needs recorded trajectories (record='full' or 'metrics')")
    ref = np.broadcast_to(result.reference.position[..., STEER], result.error.shape[:2])
    angle = ref - result.error[:, :, STEER]
    m = metrics.steering_metrics(
        result.t,
        ref,
        angle,
        result.voltage[:, :, STEER],
        holds=sc.holds,
        ramps_end=sc.ramps_end,
        amplitude=abs(sc.profile.amplitude),
        voltage_limit=config.nominal_plant().steer_motor.command_limit,
    )
    vdot = lyapunov_rate_positive_fraction(
        result.t, result.sliding[:, :, STEER], result.lyapunov, boundary_layer=boundary_layer
    )
    outside = samples_outside_layer(
        result.t, result.sliding[:, :, STEER], result.lyapunov, boundary_layer=boundary_layer
    )
    rows = []
    for b in range(angle.shape[0]):
        row = {k: float(np.atleast_1d(v)[b]) for k, v in m.items()}
        row["vdot_positive_fraction"] = float(vdot[b])  # NaN when no sample was outside the layer
        row["vdot_samples_outside_layer"] = float(outside[b])
        rows.append(row)
    return rows


def _simulate(config: Config, plants: PlantBatch, controller: Any) -> SimulationResult:
    sc = config.scenario
    return simulate(
        plants,
        controller,
        sc.reference(),
        t_final=sc.t_final,
        control_period=sc.control_period,
        plant_dt=sc.plant_dt,
        effects=config.effects.build(),
        seed=config.effects.seed,
        record="full",
    )


def _claims(runs: dict[str, dict[str, dict[str, float]]], sweeps: dict[str, list[dict[str, Any]]]) -> list[dict]:
    nom, per = runs["nominal"], runs["perturbed"]
    out = []

    def close(a: str, b: str, tol: float = 0.3) -> dict[str, Any]:
        ra, rb = nom[a]["rms_error_deg"], nom[b]["rms_error_deg"]
        ratio = ra / rb
        return {
            "holds": abs(ratio - 1) <= tol,
            "ratio": ratio,
            "evidence": f"RMS {a} {ra:.3f}° vs {b} {rb:.3f}° (ratio {ratio:.2f}; ±{tol:.0%} asked)",
        }

    c = close("fsmc", "smc")
    out.append({"claim": "FSMC ≈ SMC (tracking accuracy within ±30 %)", "holds": c["holds"], "evidence": c["evidence"]})
    c1, c2 = close("fpd", "fsmc"), close("fpd", "smc")
    ev = c1["evidence"] + "; " + c2["evidence"]
    if not c1["holds"]:
        ev += (
            f"; the certified FPD needs a higher output scale (voltage TV {nom['fpd']['voltage_tv_per_s']:.2f} vs "
            f"{nom['fsmc']['voltage_tv_per_s']:.2f} V/s): Table 1 with min–max–centroid ripples along the "
            "anti-diagonals, and eq. (14) must hold at its weakest point, so it is stiffer elsewhere"
        )
    out.append({"claim": "FPD ≈ FSMC ≈ SMC", "holds": c1["holds"] and c2["holds"], "evidence": ev})
    for key, label in (
        ("boundary_layer", "a narrower boundary layer (SMC)"),
        ("input_spacing", "denser input membership functions near zero, synthesised outputs kept (FSMC)"),
    ):
        rows = sorted(sweeps[key], key=lambda r: r["value"])
        if key == "boundary_layer":
            rows = rows[::-1]  # from wide to narrow
        rms = [r["rms_error_deg"] for r in rows]
        tv = [r["voltage_tv_per_s"] for r in rows]
        holds = bool(np.all(np.diff(rms) < 0) and np.all(np.diff(tv) > 0))
        ev = ", ".join(
            f"{r['value']:g}: RMS {r['rms_error_deg']:.3f}°, TV {r['voltage_tv_per_s']:.2f} V/s" for r in rows
        )
        out.append({"claim": f"{label} gives a smaller error and more chatter", "holds": holds, "evidence": ev})
    hf, hp = nom["fpd"]["hold_error_deg"], nom["fpid"]["hold_error_deg"]
    out.append(
        {
            "claim": "P(I+D) lowers the hold error of FPD",
            "holds": hp < hf,
            "evidence": f"hold error FPD {hf:.3f}° → FP(I+D) {hp:.3f}° (nominal); perturbed "
            f"{per['fpd']['hold_error_deg']:.3f}° → {per['fpid']['hold_error_deg']:.3f}°",
        }
    )
    names = ("pid", "smc", "fsmc", "fpd", "fpid")
    growth = {n: per[n]["rms_error_deg"] / nom[n]["rms_error_deg"] for n in names}
    worst = max(growth, key=lambda n: growth[n])
    ev = ", ".join(f"{n} ×{g:.2f}" for n, g in growth.items()) + " (perturbed / nominal RMS)"
    if worst != "pid":
        ev += (
            "; the PID's integral removes the friction dead band that the boundary-layer laws keep, so raising "
            "the steer friction hurts the SMC-derived controllers more than the PID"
        )
    out.append({"claim": "PID suffers most under parametric uncertainty", "holds": worst == "pid", "evidence": ev})
    return out


def _sweeps(config: Config, suite: ControllerSuite, nominal: PlantBatch) -> dict[str, list[dict[str, Any]]]:
    spec = suite.spec
    smc = suite.controllers["smc"]
    assert isinstance(smc, SteerController) and isinstance(smc.law, SwitchingLaw)
    rows_bl = []
    for phi in (0.8 * spec.boundary_layer, spec.boundary_layer, 2.0 * spec.boundary_layer):
        ctrl = dataclasses.replace(smc, law=dataclasses.replace(smc.law, boundary_layer=phi))
        m = evaluate_run(config, _simulate(config, nominal, ctrl), boundary_layer=phi)[0]
        rows_bl.append(
            {
                "value": phi,
                "controller": "smc",
                **{k: m[k] for k in ("rms_error_deg", "hold_error_deg", "voltage_tv_per_s")},
            }
        )
    # Membership density: the paper's variable is the spacing of the (input) terms around the origin, so the
    # synthesised output terms are kept and only the input partition is packed denser near zero; each variant
    # is certified again (denser inputs move firing outwards, which only raises |τ_fsmc|).
    rows_mf: list[dict[str, Any]] = []
    fsmc = suite.controllers["fsmc"]
    assert isinstance(fsmc, SteerController) and isinstance(fsmc.law, FuzzySMCLaw)
    base = fsmc.law
    for spacing in (spec.spacing, 1.5 * spec.spacing, 2.0 * spec.spacing):
        law = fsmc_law(output_centres(base), spacing=spacing, input_scale=base.input_scale,
                       output_scale=base.output_scale)
        cert = certify_fsmc(smc.law, law, domain=law.input_scale)
        ctrl = dataclasses.replace(fsmc, law=law)
        m = evaluate_run(config, _simulate(config, nominal, ctrl), boundary_layer=spec.boundary_layer)[0]
        rows_mf.append({"value": spacing, "controller": "fsmc", "certified": cert.holds, **{k: m[k] for k in
                        ("rms_error_deg", "hold_error_deg", "voltage_tv_per_s")}})
    return {"boundary_layer": rows_bl, "input_spacing": rows_mf}


def run_paper(config: Config, *, progress: Callable[[str], None] | None = None) -> PaperResult:
    """Design, simulate, measure and judge (module docstring). ``progress`` receives one-line stage notes."""
    note = progress or (lambda _msg: None)
    note("designing the controllers (SMC gains from the bounds; fuzzy syntheses and certificates)")
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                               laws=config.fixed_laws())
    plants = PlantBatch.from_params([config.nominal_plant(), config.perturbed_plant()])
    results: dict[str, SimulationResult] = {}
    runs: dict[str, dict[str, dict[str, float]]] = {p: {} for p in PLANTS}
    for name in RUN_CONTROLLERS:
        note(f"simulating {name} on the nominal and the perturbed plant")
        res = _simulate(config, plants, suite.controllers[name])
        results[name] = res
        for plant, row in zip(PLANTS, evaluate_run(config, res, boundary_layer=suite.spec.boundary_layer), strict=True):
            runs[plant][name] = row
    note("sweeping boundary layer and membership density for the chatter claims")
    sweeps = _sweeps(config, suite, PlantBatch.from_params([config.nominal_plant()]))
    return PaperResult(config, suite, results, runs, _claims(runs, sweeps), sweeps)
