"""Goals as numbers (issue 26, item 2): a candidate's law, its cheap filters and its soft goals on a population.

**Law.** :func:`candidate_law` turns a :class:`~.space.Candidate` into the law with its output scale
G = G_req·headroom, G_req = (1 + m) / min ρ the least scale that meets the margin m on a dense grid, ρ = |τ_fuzzy|
/ |τ_smc| at unit scale (the fuzzy SMC: s̄ on (0, N], geometric towards 0, the SMC's kink Φ included; the fuzzy
PD / P(I+D): half of a 121 × 121 grid of the input box, Table 1 being symmetric). The grid is a filter, not a
proof: the incumbent's eq. (12)/(14) certificate proves the margin or lifts G (:func:`~stablefuzzy.synthesis.
prove_margin`).

**Hard goals**, normalised so that < 1 means met (:class:`HardGoals`); the first two are *necessary* conditions of
the sampled-data certificate (so they never reject a certifiable law), the third a choice — it rejects what the
loop that runs, friction on, shows chattering, where Theorem S (about the friction-free loop) might still hold:

- ``torque``: the voltage the law's torque takes on the smallest region Theorem S tries (|s̄| ≤ Y_min,
  :func:`~stablefuzzy.stability.sampled.smallest_region`; the largest |τ| on a grid there, a lower bound of every
  law model's torque bound), as 1 − a(τ)/a(0) with a the |ė| allowance it leaves
  (:func:`~stablefuzzy.stability.sampled.edot_allowance`): ≥ 1 when no region exists — the actuator's limit;
- ``small_signal``: the spectral radius of the friction-free ZOH loop at s̄ = 0 at every plant point
  (:func:`~stablefuzzy.stability.sampled.small_signal_radius`);
- ``chatter``: the simulated HF fraction of the steer voltage over the chatter threshold 0.3 (the adversarial
  search's).

Then, for the incumbent only, eq. (12)/(14) to the margin and the sampled-data certificate (holds or not). The torque
the margin itself needs, (1 + m)·τ_smc(Φ), is checked against the capacity once for the design
(:func:`~stablefuzzy.synthesis.check_margin`).

**Soft goals** (:func:`soft_goals`) over a seeded population (the nominal plant and plants drawn from the box):
the means of the tracking RMS [deg], the steer-voltage total variation [V/s] (chatter) and the settled hold error
[deg] on the paper's trapezoid; the cost is Σ wₖ meanₖ / defaultₖ (so the default design costs Σ wₖ).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy._constants import CHATTER_HF_FRACTION
from stablefuzzy.controllers.laws import FuzzyPDLaw, FuzzySMCLaw, SwitchingLaw
from stablefuzzy.controllers.wiring import PD, PI_D
from stablefuzzy.errors import ParameterError
from stablefuzzy.metrics.signals import hold_error
from stablefuzzy.metrics.steering import tracking_metrics
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.references import ReferenceTrajectory, Trapezoid
from stablefuzzy.simulate import simulate
from stablefuzzy.synthesis import fpd_law, fsmc_law
from stablefuzzy.tuning.space import Candidate, DesignSpace

__all__ = ["CHATTER_HF", "SOFT_GOALS", "HardGoals", "candidate_law", "member_goals", "population", "region_torque",
           "soft_goals", "weighted_cost"]

#: The soft goals (keys of :func:`soft_goals`), each a population mean.
SOFT_GOALS = ("rms_error_deg", "voltage_tv_per_s", "hold_error_deg")
#: HF fraction of the steer voltage at or above which a run chatters (that of :mod:`stablefuzzy.witness`).
CHATTER_HF = CHATTER_HF_FRACTION
#: The P(I+D)'s input names (as the suite's).
_INPUT_NAMES = {"fpd": ("edot", "e"), "fpid": ("e", "edot_plus_integral")}
_GRID = 121


@dataclass(frozen=True, slots=True)
class HardGoals:
    """The cheap hard goals of a candidate, each ≤ 1 when met (module docstring)."""

    torque: float  # 1 − a(τ on the smallest region)/a(0), a the |ė| allowance
    small_signal: float  # largest spectral radius over the plant points
    chatter: float = 0.0  # largest simulated HF fraction / CHATTER_HF

    @property
    def met(self) -> bool:
        """Every goal < 1."""
        return self.failed() is None

    def failed(self) -> str | None:
        """The first goal not met, by name, or None."""
        for name in ("torque", "small_signal", "chatter"):
            if not getattr(self, name) < 1.0:
                return name
        return None


def _law(space: DesignSpace, cand: Candidate, *, input_scale: float, output_scale: float,
         margin: float) -> FuzzySMCLaw | FuzzyPDLaw:
    if space.law == "fsmc":
        return fsmc_law(cand.output_centres, input_peaks=cand.input_peaks, input_scale=input_scale,
                        output_scale=output_scale, design_margin=margin)
    return fpd_law(cand.output_centres, input_peaks=cand.input_peaks, input_scale=input_scale,
                   output_scale=output_scale, names=_INPUT_NAMES[space.law], design_margin=margin,
                   wiring=PI_D if space.law == "fpid" else PD)


def _least_ratio(space: DesignSpace, law: FuzzySMCLaw | FuzzyPDLaw, smc: SwitchingLaw, first_peak: float) -> float:
    """min ρ = |τ_fuzzy| / |τ_smc| of the unit-scale law on the grid (module docstring)."""
    if space.law == "fsmc":
        n = law.input_scale
        tight = first_peak * n
        s = np.unique(np.concatenate((np.geomspace(1e-4 * tight, tight, 512), np.linspace(tight, n, 2049),
                                      [smc.boundary_layer] if smc.boundary_layer < n else [])))
        return float(np.min(law.torque(s) / smc.torque(s)))
    g = np.linspace(-1.0, 1.0, _GRID)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    x = x[(x.sum(axis=1) > 1e-9) & (x[:, 0] >= x[:, 1])]
    return float(np.min(law.torque(x) / smc.torque(law.input_scale * x.sum(axis=1))))


def candidate_law(space: DesignSpace, cand: Candidate, *, smc: SwitchingLaw, margin: float,
                  domain: float) -> FuzzySMCLaw | FuzzyPDLaw:
    """The candidate's law with G = G_req·headroom (module docstring): ``domain`` [rad/s] is the fuzzy SMC's N and
    the two-input laws' reference N₀ (N_s = N₀ × the candidate's ratio)."""
    first = float(cand.input_peaks[0])
    scale = domain if space.law == "fsmc" else domain * cand.input_scale_ratio
    least = _least_ratio(space, _law(space, cand, input_scale=scale, output_scale=1.0, margin=margin), smc, first)
    if not least > 0.0:
        raise ParameterError(f"candidate law: its least torque ratio on the grid is {least!r} (not > 0)")
    return _law(space, cand, input_scale=scale, output_scale=(1.0 + margin) / least * cand.headroom, margin=margin)


def region_torque(law: FuzzySMCLaw | FuzzyPDLaw, s_max: float) -> float:
    """The largest |τ| [N·m] on a grid of the law's inputs with |s̄| ≤ ``s_max`` (a lower bound of the maximum):
    s̄ itself for the fuzzy SMC; for a two-input law the points of a 121 × 121 grid of the input box with
    |x₁ + x₂| ≤ s_max / N_s, and the two points of the slice's edge on the diagonal."""
    if law.n_inputs == 1:
        return float(np.max(np.abs(law.torque(np.linspace(0.0, min(s_max, law.input_scale), 2049)))))
    edge = min(s_max / law.input_scale, 2.0)
    g = np.linspace(-1.0, 1.0, _GRID)
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    x = np.vstack((x[np.abs(x.sum(axis=1)) <= edge], [[edge / 2, edge / 2], [-edge / 2, -edge / 2]]))
    return float(np.max(np.abs(law.torque(x))))


def population(uncertainty: ParameterUncertainty, size: int, *, seed: int) -> PlantBatch:
    """The nominal plant and ``size`` − 1 plants drawn from the box with ``seed``."""
    if int(size) != size or size < 1:
        raise ParameterError(f"population size = {size!r}: must be a positive integer")
    rows = [uncertainty.nominal.to_array()[None, :]]
    if size > 1:
        rows.append(np.asarray(uncertainty.sample(int(size) - 1, seed=seed).values))
    return PlantBatch(np.vstack(rows))


def _holds(profile: Trapezoid) -> list[tuple[float, float]]:
    t2 = profile.start + profile.ramp_time
    t4 = t2 + profile.hold + profile.return_time
    return [(t2, t2 + profile.hold), (t4, profile.duration)]


def soft_goals(controller: Any, plants: PlantBatch, reference: ReferenceTrajectory, *, control_period: float,
               voltage_limit: float) -> dict[str, float]:
    """Population means of :data:`SOFT_GOALS` and the largest HF fraction (``hf_max``) of one controller.

    The reference's steer profile must be a :class:`~stablefuzzy.references.Trapezoid` (its two holds are read).
    A member that diverges makes every goal infinite.
    """
    per = member_goals(controller, plants, reference, control_period=control_period, voltage_limit=voltage_limit)
    out = {k: float(np.mean(per[k])) for k in SOFT_GOALS}
    return {**out, "hf_max": float(np.max(per["hf"]))}


def member_goals(controller: Any, plants: PlantBatch, reference: ReferenceTrajectory, *, control_period: float,
                 voltage_limit: float) -> dict[str, NDArray[np.float64]]:
    """:data:`SOFT_GOALS` and the HF fraction (``hf``) of each member, (batch,) each (inf where one diverged):
    what :func:`soft_goals` averages, and what a paired comparison of two designs on one population needs."""
    profile = reference.steer
    if not isinstance(profile, Trapezoid):
        raise ParameterError(f"soft_goals: the steer reference must be a Trapezoid, got {type(profile).__name__}")
    res = simulate(plants, controller, reference, t_final=profile.duration, control_period=control_period,
                   record="metrics", on_divergence="stop")
    if not np.all(res.success) or res.error is None or res.voltage is None:
        inf = np.full(plants.size, np.inf)
        return {**{k: inf for k in SOFT_GOALS}, "hf": inf}
    e, v = res.error[:, :, 1], res.voltage[:, :, 1]
    m = tracking_metrics(res.t, e, v, voltage_limit=voltage_limit)
    hold = np.asarray(hold_error(e, res.t, holds=_holds(profile)), dtype=np.float64) * 180.0 / np.pi
    return {"rms_error_deg": np.asarray(m["rms_error_deg"], dtype=np.float64),
            "voltage_tv_per_s": np.asarray(m["voltage_tv_per_s"], dtype=np.float64),
            "hold_error_deg": hold, "hf": np.asarray(m["voltage_hf_fraction"], dtype=np.float64)}


def weighted_cost(goals: Mapping[str, float], default: Mapping[str, float], weights: Mapping[str, float]) -> float:
    """Σ wₖ goalₖ / defaultₖ over the weighted soft goals (module docstring)."""
    total = 0.0
    for key, w in weights.items():
        if key not in SOFT_GOALS:
            raise ParameterError(f"objective weight {key!r}: not one of {', '.join(SOFT_GOALS)}")
        total += float(w) * goals[key] / max(default[key], 1e-12)
    return total
