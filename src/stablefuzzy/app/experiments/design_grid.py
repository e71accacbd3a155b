"""Verdicts across a design grid (issue 22): the similarity claims judged at every design a designer might choose.

A claim such as "FSMC ≈ SMC" is about the method, not about one setting of its knobs: at synthesis margin 0.10 the
default comparison's 0.735 became 0.693 (outside the band). So the run also designs the suite at each point of
``[claims.design_grid]`` — every (synthesis margin, first target) pair at the design's Φ and spacing, then each
boundary layer Φ and each membership spacing alone at the design's other knobs — simulates the SMC, the fuzzy SMC
and the fuzzy PD of each on the grid's plants (the first ``claims.grid_plants()`` of the ``box``
population, so the run's own design is read off the ``box`` simulations) and judges each similarity claim at each
point with its own bootstrap interval (:func:`~.claims.mean_ratio`).

A claim then **holds** only where it holds at every point that could be designed, **does not hold** where it holds
at none, and otherwise **depends on the design** (:data:`DEPENDS`), with the grid shown. A point whose synthesis
cannot prove its margin (or that the actuator cannot deliver) is named as not designed; it does not count.

Only the similarity claims are judged on the grid: the trends are sweeps of Φ and of the spacing themselves, and
the hold and robustness claims would need the long holds and every controller at every point (several minutes);
their entries say they are judged at the run's design only.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.claims import DOES_NOT_HOLD, HOLDS, INCONCLUSIVE
from stablefuzzy.app.experiments.jobs import Jobs, Pending
from stablefuzzy.app.experiments.population import Population, measure, run_scenario
from stablefuzzy.app.experiments.sweeps import stacked_runs
from stablefuzzy.cache import ResultCache, content_hash
from stablefuzzy.controllers.steer import SteerController
from stablefuzzy.errors import ParameterError, SynthesisError
from stablefuzzy.plant.effects import Effects
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.plant.uncertainty import ParameterUncertainty
from stablefuzzy.simulate import SimulationResult
from stablefuzzy.suite import ControllerSuite, DesignSpec, design_controllers

__all__ = ["DEPENDS", "GRID_CONTROLLERS", "KNOBS", "GridPoint", "grid_rows", "grid_specs", "grid_verdict",
           "run_design_grid", "start_design_grid"]

#: The knobs of the grid, in the order the report shows them (DesignSpec fields).
KNOBS = ("margin", "first_target", "boundary_layer", "spacing")
#: The controllers the similarity claims compare.
GRID_CONTROLLERS = ("smc", "fsmc", "fpd")
#: The verdict of a claim that holds at some designs of the grid and not at others.
DEPENDS = "depends on the design"


@dataclass(frozen=True, slots=True)
class GridPoint:
    """One design of the grid and its controllers' RMS errors.

    Attributes
    ----------
    knobs : Mapping
        :data:`KNOBS` → the value at this point.
    default : bool
        The run's own design.
    rms : Mapping
        controller of :data:`GRID_CONTROLLERS` → (n_plants,) RMS error [deg] (NaN where a run diverged); a
        controller that could not be designed is absent.
    failure : str or None
        Why some controller has no design (the synthesis's or the actuator check's message, per controller).
    """

    knobs: Mapping[str, float]
    default: bool
    rms: Mapping[str, NDArray[np.float64]]
    failure: str | None = None

    def label(self) -> str:
        """The knobs that differ from the run's design, e.g. ``margin 0.1, first target 0.5`` (``design``)."""
        return ", ".join(f"{k.replace('_', ' ')} {v:g}" for k, v in self.knobs.items()) or "design"


def grid_specs(config: Config) -> list[tuple[dict[str, float], DesignSpec]]:
    """Every design of ``[claims.design_grid]`` (module notes) as (knobs that differ, spec); the run's own first."""
    base = config.design_spec()
    g = config.claims.design_grid
    changes: list[dict[str, float]] = [{"margin": m, "first_target": f}
                                       for m, f in itertools.product(g.margins, g.first_targets)]
    changes += [{"boundary_layer": phi} for phi in g.boundary_layers]
    changes += [{"spacing": sp} for sp in g.spacings]
    out: list[tuple[dict[str, float], DesignSpec]] = [({}, base)]
    for change in changes:
        spec = dataclasses.replace(base, **change)  # type: ignore[arg-type]  # DesignSpec's float fields
        if all(spec != s for _, s in out):
            out.append(({k: v for k, v in change.items() if getattr(base, k) != v}, spec))
    return out


#: What each controller's design depends on among :data:`KNOBS` (the others are set to the run's design, so that
#: points differing only there share one design and one simulation).
_DEPENDS_ON = {"smc": ("boundary_layer",), "fsmc": KNOBS, "fpd": ("margin", "boundary_layer", "spacing")}
Job = tuple[str, ParameterUncertainty, DesignSpec, Effects | None, ResultCache | None, Config, PlantBatch]
#: The controllers whose law takes s̄ alone (:data:`~stablefuzzy.controllers.wiring.SURFACE`): their designs are
#: simulated side by side, one batch per controller (:func:`_stacked_rms`: a 50-plant run is mostly the
#: simulator's per-sample overhead); the fuzzy PD's, each with its own N_s, are simulated one design at a time.
_STACKED = ("smc", "fsmc")


def _designed(job: tuple[str, ParameterUncertainty, DesignSpec, Effects | None, ResultCache | None],
              ) -> SteerController | str:
    """One controller of the grid designed at one spec, or the reason it cannot be (run in a worker process)."""
    name, uncertainty, spec, effects, cache = job
    try:
        return cast(SteerController, design_controllers(uncertainty, spec, effects=effects, only=(name,),
                                                        cache=cache).controllers[name])
    except (SynthesisError, ParameterError) as err:
        return str(err)


def _rms(config: Config, res: SimulationResult, boundary_layer: float) -> NDArray[np.float64]:
    """The RMS errors [deg] of a grid run (NaN where a member diverged)."""
    with np.errstate(all="ignore"):
        m = measure(config, res, boundary_layer=boundary_layer)
    return np.asarray(np.where(res.success, m["rms_error_deg"], np.nan), dtype=np.float64)


def _design_and_rms(job: Job) -> NDArray[np.float64] | str:
    """One controller of the grid designed at one spec and simulated on the grid's plants: their RMS errors
    [deg], or the reason it cannot be designed (run in a worker process)."""
    name, uncertainty, spec, effects, cache, config, plants = job
    controller = _designed((name, uncertainty, spec, effects, cache))
    if isinstance(controller, str):
        return controller
    res = run_scenario(config, plants, controller, record="metrics", on_divergence="stop")
    return _rms(config, res, spec.boundary_layer)


def _stacked_rms(job: tuple[Config, PlantBatch, tuple[SteerController, ...], tuple[float, ...]],
                 ) -> NDArray[np.float64]:
    """Controllers that differ in their one-input law only, on the same plants in one batch (run in a worker
    process): (controllers, plants) RMS errors [deg], each block measured with its design's Φ. Each block's
    members go through the operations they go through alone and draw the effects of a run of their own
    (``member_period``): the errors of :func:`_design_and_rms`, bit for bit (a test compares)."""
    config, plants, controllers, layers = job
    runs = stacked_runs(config, plants, controllers[0], [c.law for c in controllers], on_divergence="stop",
                        member_period=plants.size)
    return np.stack([_rms(config, res, phi) for res, phi in zip(runs, layers, strict=True)])


def run_design_grid(config: Config, suite: ControllerSuite, box: Population, *, jobs: Jobs | None = None,
                    progress: Callable[[str], None] | None = None) -> list[GridPoint]:
    """The grid of the module notes: each design's SMC, fuzzy SMC and fuzzy PD on the grid's plants.

    The run's own design (``suite``, already simulated on ``box``) is read off ``box``'s metrics. Every other
    controller is designed once per distinct value of the knobs it depends on (:data:`_DEPENDS_ON`: the SMC on Φ
    only, the fuzzy PD not on the fuzzy SMC's first target) and simulated once on the grid's plants, as the
    run's ``jobs`` (:class:`~.jobs.Jobs`: read from its cache where computed before — syntheses too — the rest
    in its worker processes).
    """
    grid = start_design_grid(config, suite, PlantBatch(np.asarray(box.values)), jobs=jobs, progress=progress)
    grid.simulate()
    return grid.points(box)


def start_design_grid(config: Config, suite: ControllerSuite, box: PlantBatch, *, jobs: Jobs | None = None,
                      progress: Callable[[str], None] | None = None) -> PendingGrid:
    """:func:`run_design_grid` queued to ``jobs``'s workers now, on the box population's plants ``box`` (before
    they are simulated): the designs, and each fuzzy PD's simulation. :meth:`PendingGrid.simulate` queues the
    side-by-side simulations once the designs are in; :meth:`PendingGrid.points` the grid."""
    jobs = jobs or Jobs()
    n = config.claims.grid_plants()
    plants = PlantBatch(np.asarray(box.values[:n]))
    base = suite.spec

    def key(name: str, spec: DesignSpec) -> DesignSpec:
        return dataclasses.replace(spec, **{k: getattr(base, k) for k in KNOBS if k not in _DEPENDS_ON[name]})

    specs = grid_specs(config)
    own = {(c, base) for c in GRID_CONTROLLERS}  # read off the box population's metrics
    todo = [job for job in dict.fromkeys((c, key(c, spec)) for _, spec in specs for c in GRID_CONTROLLERS)
            if job not in own]
    todo.sort(key=lambda job: job[0] != "fpd")  # the fuzzy PDs first: their proofs are the longest jobs
    if progress is not None and todo:
        progress(f"designing {len(todo)} controllers for the {len(specs) - 1} more designs of the design grid")
    design = [(c, config.uncertainty(), spec, config.effects.build(), jobs.cache) for c, spec in todo]
    alone = [(*d, config, plants) for d in design if d[0] not in _STACKED]
    stacked = [d for d in design if d[0] in _STACKED]
    return PendingGrid(config, plants, specs, key, [t for t in todo if t[0] not in _STACKED],
                       [t for t in todo if t[0] in _STACKED], jobs,
                       jobs.start("design-grid-rms", _design_and_rms, alone, keys=[(*w[:4], *w[5:]) for w in alone]),
                       jobs.start("design-grid-controller", _designed, stacked, keys=[d[:4] for d in stacked]))


@dataclass
class PendingGrid:
    """The design grid begun (:func:`start_design_grid`)."""

    config: Config
    plants: PlantBatch
    specs: list[tuple[dict[str, float], DesignSpec]]
    key: Callable[[str, DesignSpec], DesignSpec]
    todo_alone: list[tuple[str, DesignSpec]]  # (controller, spec) of the designs simulated one at a time
    todo_stacked: list[tuple[str, DesignSpec]]  # of those simulated side by side (:data:`_STACKED`)
    jobs: Jobs
    alone: Pending[NDArray[np.float64] | str]
    designs: Pending[SteerController | str]
    _found: list[SteerController | str] | None = None  # the designs of _STACKED, once in
    _groups: list[list[int]] = dataclasses.field(default_factory=list)  # indices into them, one batch each
    _runs: Pending[NDArray[np.float64]] | None = None

    def simulate(self) -> None:
        """Wait for the designs of :data:`_STACKED` and queue their simulations: one batch per controller (the
        designs of one controller differ in their law only; any that differ otherwise get a batch of their own)."""
        if self._runs is not None:
            return
        stacked = self.todo_stacked
        self._found = found = self.designs.results()
        groups: dict[tuple[str, str], list[int]] = {}
        for i, ((name, _), got) in enumerate(zip(stacked, found, strict=True)):
            if not isinstance(got, str):
                rest = content_hash(tuple(getattr(got, f.name) for f in dataclasses.fields(got) if f.name != "law"))
                groups.setdefault((name, rest), []).append(i)
        self._groups = list(groups.values())
        work = [(self.config, self.plants, tuple(cast(SteerController, found[i]) for i in g),
                 tuple(stacked[i][1].boundary_layer for i in g)) for g in self._groups]
        self._runs = self.jobs.start("design-grid-stacked", _stacked_rms, work)

    def points(self, population: Population) -> list[GridPoint]:
        """The grid, the run's own design read off ``population`` (the box population, simulated)."""
        self.simulate()
        base = self.specs[0][1]
        rms: dict[tuple[str, DesignSpec], NDArray[np.float64] | str] = {
            (c, base): np.asarray(population.metrics[c]["rms_error_deg"][: self.plants.size]) for c in GRID_CONTROLLERS}
        stacked = self.todo_stacked
        rms.update(zip(self.todo_alone, self.alone.results(), strict=True))
        rms.update({job: got for job, got in zip(stacked, self._found or (), strict=True) if isinstance(got, str)})
        for group, errors in zip(self._groups, cast(Pending, self._runs).results(), strict=True):
            rms.update({stacked[i]: errors[k] for k, i in enumerate(group)})
        out = []
        for knobs, spec in self.specs:
            got = {c: rms[(c, self.key(c, spec))] for c in GRID_CONTROLLERS}
            failed = "; ".join(f"{c}: {v}" for c, v in got.items() if isinstance(v, str))
            out.append(GridPoint(knobs, not knobs, {c: v for c, v in got.items() if not isinstance(v, str)},
                                 failed or None))
        return out


def grid_verdict(verdicts: Sequence[str | None]) -> str:
    """A claim's verdict over the grid from its verdict at each point (None: not designed, left out): holds at
    every point → holds; does not hold at every point → does not hold; inconclusive at every point (or no point)
    → inconclusive; otherwise :data:`DEPENDS`."""
    seen = {v for v in verdicts if v is not None}
    if not seen:
        return INCONCLUSIVE
    if len(seen) == 1:
        return seen.pop()
    if seen <= {HOLDS, INCONCLUSIVE} or seen <= {DOES_NOT_HOLD, INCONCLUSIVE}:
        return INCONCLUSIVE  # holds (or fails) where it is decided, undecided elsewhere: not known to flip
    return DEPENDS


def grid_rows(points: Sequence[GridPoint], judge: Callable[[GridPoint], dict[str, Any]],
              needs: Sequence[str]) -> list[dict[str, Any]]:
    """Per point: its knobs, whether it is the run's design, and ``judge(point)`` — or, where a controller of
    ``needs`` could not be designed, ``verdict`` None and why."""
    rows = []
    for p in points:
        row: dict[str, Any] = {"design": p.label(), "knobs": dict(p.knobs), "default": p.default}
        judged = judge(p) if all(c in p.rms for c in needs) else None
        row.update(judged if judged is not None else {"verdict": None, "not_designed": p.failure})
        rows.append(row)
    return rows
