"""The run's trend sweeps: boundary layer Φ (SMC) and membership density (fuzzy SMC), over a set of plants.

Each sweep point is simulated on the same ``claims.sweep_plants`` plants (the first ones of the ``box``
population), so a trend's rank correlation gets a bootstrap interval over plants. All points of a sweep run in
one batched simulation: a :class:`StackedLaw` gives block k of the batch the law of point k.

- ``boundary_layer``: the SMC law of the suite (gains from the bounds, eq. (8)) with each Φ of
  ``claims.boundary_layers`` (the ``study boundary-layer`` values);
- ``input_spacing``: the fuzzy SMC with its input partition packed denser near zero (exponent
  ``claims.spacings``, the ``study mf-density`` values) and its synthesised output terms *kept* — the paper's
  variable is the spacing of the terms around the origin; each variant is certified again (eq. (12)). The
  ``mf-density`` study differs: it re-synthesises the whole law at each spacing.

Every point of both sweeps carries its sampled-data verdict (Theorem S of the controller that is simulated, with
the adversarial search where it proves nothing, :func:`~stablefuzzy.suite.certify_controllers`): the chatter
trends are judged on the points that hold, and the evidence names the others (issue 22).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.jobs import Jobs
from stablefuzzy.app.experiments.population import measure, run_scenario, select_members
from stablefuzzy.cache import ResultCache
from stablefuzzy.controllers.laws import FuzzySMCLaw, SwitchingLaw
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.controllers.wiring import SURFACE, Wiring
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.simulate import SimulationResult
from stablefuzzy.stability import certify_fsmc
from stablefuzzy.suite import ControllerSuite, start_certify_controllers
from stablefuzzy.synthesis import fsmc_law, output_centres

__all__ = ["SWEEP_KEYS", "StackedLaw", "Sweep", "run_sweeps", "stacked_runs", "start_sweeps"]

#: Metrics kept per plant and point.
SWEEP_KEYS = ("rms_error_deg", "hold_error_deg", "settled_hold_error_deg", "voltage_tv_per_s",
              "vdot_positive_fraction")


@dataclass(frozen=True, slots=True)
class StackedLaw:
    """Several one-input laws side by side: members [k·block, (k+1)·block) of the batch use ``laws[k]``."""

    laws: tuple[SwitchingLaw | FuzzySMCLaw, ...]
    block: int
    n_inputs: int = 1
    #: Fed s̄ (each block's law normalises it itself); simulated only, never certified (no layer, no system).
    wiring: Wiring = SURFACE
    input_scale: float = math.inf

    def torque(self, s_bar: ArrayLike) -> NDArray[np.float64]:
        """τ [N·m] of each member from its block's law (s̄ [rad/s], (len(laws)·block,))."""
        s = np.asarray(s_bar, dtype=np.float64)
        b = self.block
        return np.concatenate([law.torque(s[k * b:(k + 1) * b]) for k, law in enumerate(self.laws)])


@dataclass(frozen=True, slots=True)
class Sweep:
    """One trend sweep.

    Attributes
    ----------
    parameter : str
        ``boundary_layer`` [rad/s] or ``input_spacing`` [-].
    controller : str
        The swept controller of the suite.
    values : tuple of float
        The points, increasing.
    metrics : dict
        key of :data:`SWEEP_KEYS` → (n_plants, n_points).
    certified : tuple
        Per point: the eq. (12) verdict of the swept law (``None`` where there is nothing to certify).
    sampled : tuple of str
        Per point: the sampled-data verdict of the swept controller (``holds``, ``violated``,
        ``small_signal_unstable`` or ``undecided``).
    """

    parameter: str
    controller: str
    values: tuple[float, ...]
    metrics: dict[str, NDArray[np.float64]]
    certified: tuple[bool | None, ...]
    sampled: tuple[str, ...]

    def holding(self) -> NDArray[np.bool_]:
        """Per point: does its sampled-data certificate hold?"""
        return np.array([v == "holds" for v in self.sampled], dtype=bool)

    def rows(self) -> list[dict[str, Any]]:
        """Per point: the mean over the plants of each metric (settled hold: over the settled plants)."""
        rows = []
        for j, value in enumerate(self.values):
            row: dict[str, Any] = {"value": value, "controller": self.controller}
            for key in SWEEP_KEYS:
                col = self.metrics[key][:, j]
                fin = col[np.isfinite(col)]
                row[key] = float(fin.mean()) if fin.size else None
            row["settled_plants"] = int(np.isfinite(self.metrics["settled_hold_error_deg"][:, j]).sum())
            row["plants"] = int(self.metrics["rms_error_deg"].shape[0])
            if self.certified[j] is not None:
                row["certified"] = self.certified[j]
            row["sampled"] = self.sampled[j]
            rows.append(row)
        return rows


def _stacked_job(job: tuple[Config, PlantBatch, SteerController, Sequence[Any], float],
                 ) -> dict[str, NDArray[np.float64]]:
    """Every law on ``plants`` in one batch (run in a worker process); each block measured with its own law's Φ
    (an SMC point's swept layer; a fuzzy SMC has none of its own: ``boundary_layer``, the design's)."""
    config, plants, base, laws, boundary_layer = job
    blocks = [measure(config, res, boundary_layer=getattr(law, "boundary_layer", boundary_layer))
              for res, law in zip(stacked_runs(config, plants, base, laws), laws, strict=True)]
    return {key: np.stack([m[key] for m in blocks], axis=1) for key in SWEEP_KEYS}


def stacked_runs(config: Config, plants: PlantBatch, base: SteerController, laws: Sequence[Any],
                 **options: Any) -> list[SimulationResult]:
    """``base`` with each of the one-input ``laws`` on ``plants``, simulated in one batch (:class:`StackedLaw`):
    one result per law (its block of members). ``options``: :func:`~.population.run_scenario`'s (``record``
    defaults to ``"metrics"``)."""
    n = plants.size
    ctrl = dataclasses.replace(base, law=StackedLaw(tuple(laws), n))  # type: ignore[arg-type]  # duck-typed law
    res = run_scenario(config, PlantBatch(np.tile(plants.values, (len(laws), 1))), ctrl,
                       **{"record": "metrics", **options})
    return [select_members(res, slice(k * n, (k + 1) * n)) for k in range(len(laws))]


def _same_as(base: FuzzySMCLaw, law: FuzzySMCLaw) -> FuzzySMCLaw:
    """``base`` itself where ``law`` is the same function (it differs at most in ``design_margin``, which no
    simulation or certificate of the sweep reads): the sweep's point at the design's own spacing is the design's
    controller, its sampled certificate the one the run already has (read from the result cache)."""
    return base if dataclasses.replace(law, design_margin=base.design_margin) == base else law


def run_sweeps(config: Config, suite: ControllerSuite, plants: PlantBatch, *, uncertainty: ParameterUncertainty,
               effects: Effects | None = None, workers: int = 1, cache: ResultCache | None = None,
               jobs: Jobs | None = None) -> dict[str, Sweep]:
    """The two sweeps of the module notes on ``plants`` (the eq. (12) certificates of the density sweep's laws
    and every point's sampled-data certificate over ``uncertainty``'s box read from ``cache`` where the same code
    certified the same controller before; ``workers`` processes certify the rest, or the processes of ``jobs``).
    The two stacked simulations are the run's ``jobs`` (:class:`~.jobs.Jobs`; default: here, uncached)."""
    return start_sweeps(config, suite, plants, uncertainty=uncertainty, effects=effects, workers=workers,
                        cache=cache, jobs=jobs)()()


def start_sweeps(config: Config, suite: ControllerSuite, plants: PlantBatch, *, uncertainty: ParameterUncertainty,
                 effects: Effects | None = None, workers: int = 1, cache: ResultCache | None = None,
                 jobs: Jobs | None = None) -> Callable[[], Callable[[], dict[str, Sweep]]]:
    """:func:`run_sweeps` begun: its two stacked simulations queued to ``jobs``'s workers now. Call the result to
    queue the points' sampled-data certificates (once the run's own are in ``cache``: the design's own points
    read theirs), and that call's result for the sweeps."""
    smc, fsmc = cast(SteerController, suite.controllers["smc"]), cast(SteerController, suite.controllers["fsmc"])
    widths = tuple(config.claims.boundary_layers)
    smc_law, base = cast(SwitchingLaw, smc.law), cast(FuzzySMCLaw, fsmc.law)
    laws_bl = [dataclasses.replace(smc_law, boundary_layer=phi) for phi in widths]
    spacings = tuple(config.claims.spacings)
    laws_mf = [_same_as(base, fsmc_law(output_centres(base), spacing=sp, input_scale=base.input_scale,
                                       output_scale=base.output_scale)) for sp in spacings]

    def verdict(law: FuzzySMCLaw) -> bool:
        def compute() -> bool:
            return bool(certify_fsmc(smc_law, law, domain=law.input_scale).holds)

        return compute() if cache is None else bool(cache.get_or_compute("eq12-holds", (smc_law, law), compute))

    variants = {**{f"bl{j}": dataclasses.replace(smc, law=law) for j, law in enumerate(laws_bl)},
                **{f"mf{j}": dataclasses.replace(fsmc, law=law) for j, law in enumerate(laws_mf)}}
    phi = suite.spec.boundary_layer
    stacked = (jobs or Jobs()).start("sweep", _stacked_job, [(config, plants, smc, tuple(laws_bl), phi),
                                                            (config, plants, fsmc, tuple(laws_mf), phi)])

    def certify() -> Callable[[], dict[str, Sweep]]:
        # (queued behind the stacked simulations, the run's longest jobs here: the certificates fill in around them)
        pending = start_certify_controllers(variants, spec=suite.spec, uncertainty=uncertainty, effects=effects,
                                            workers=workers, cache=cache, pool=None if jobs is None else jobs.pool)

        def collect() -> dict[str, Sweep]:
            sampled = {k: c.verdict.value for k, c in pending().items()}
            runs = stacked.results()
            bl = Sweep("boundary_layer", "smc", widths, runs[0], (None,) * len(widths),
                       tuple(sampled[f"bl{j}"] for j in range(len(widths))))
            certified = tuple(verdict(law) for law in laws_mf)
            mf = Sweep("input_spacing", "fsmc", spacings, runs[1], certified,
                       tuple(sampled[f"mf{j}"] for j in range(len(spacings))))
            return {"boundary_layer": bl, "input_spacing": mf}

        return collect

    return certify
