"""The populations of plants behind the claims: a Monte Carlo inside the design box, and one outside it.

* ``box`` — ``claims.plants`` plants drawn uniformly and independently in the uncertainty box of the parameter
  file (:meth:`~stablefuzzy.plant.uncertainty.ParameterUncertainty.sample`, seed ``claims.seed``): the box the
  SMC gains are computed for (eq. (8)), so every guarantee of the design applies to these plants.
* ``outside`` — ``claims.outside_plants`` plants around the ``[perturbed]`` plant, **outside the design box**:
  every uncertain parameter drawn in its box (seed ``claims.seed + 1``), then every parameter that
  ``[perturbed]`` changes set to its perturbed value × U(1 − s, 1 + s), s = ``claims.outside_spread`` (seed
  ``claims.seed + 2``). The default raises the rolling steer friction to 40 N·m against a box of
  [10.5, 22.5] N·m, so no guarantee of the design applies: this is the robustness population.

:func:`simulate_sets` runs every controller once on the union of the nominal/perturbed pair and both
populations (one batched simulation per controller) and measures each member with :func:`measure`, the one
definition of a run's metrics (:func:`~stablefuzzy.metrics.steering_metrics`, the V̇ > 0 fraction,
the largest steer angle).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.jobs import Jobs
from stablefuzzy.errors import ParameterError
from stablefuzzy.metrics import steering_metrics
from stablefuzzy.plant.agv import STEER
from stablefuzzy.plant.effects import Quantisation
from stablefuzzy.plant.params import PARAMETER_NAMES, PlantBatch
from stablefuzzy.simulate import SimulationResult, simulate
from stablefuzzy.stability import lyapunov_rate_positive_fraction, samples_outside_layer
from stablefuzzy.suite import ControllerSuite

__all__ = ["POPULATION_LABELS", "STEER_ENCODER_RESOLUTION", "Population", "box_plants", "box_position",
           "drift_tolerances", "measure", "outside_plants",
           "run_scenario", "select_members", "settle_readouts", "simulate_sets", "start_settle_readouts",
           "start_simulate_sets"]

#: Name → description of the two populations (module notes).
POPULATION_LABELS = {
    "box": "inside the design box (the uncertainty box the SMC gains are computed for)",
    "outside": "outside the design box, around the perturbed plant (no guarantee of the design applies)",
    "settle": "inside the design box (the first ones drawn), with holds lengthened to claims.settle_hold",
}
_INDEX = {name: i for i, name in enumerate(PARAMETER_NAMES)}
#: The steer angle sensor's resolution [rad]: the kingpin encoder the quantisation effect models (12 bit).
STEER_ENCODER_RESOLUTION = Quantisation().position[1]
_DEG = 180.0 / np.pi


@dataclass(frozen=True, slots=True)
class Population:
    """A set of plants and every controller's metrics on each of them.

    Attributes
    ----------
    name : str
        ``box`` or ``outside`` (:data:`POPULATION_LABELS`).
    values : numpy.ndarray
        (n, N_PARAMS) plant parameters, :data:`~stablefuzzy.plant.params.PARAMETER_NAMES` order [SI].
    metrics : Mapping
        controller → metric key → (n,) array (the keys of :func:`measure`).
    """

    name: str
    values: NDArray[np.float64]
    metrics: Mapping[str, Mapping[str, NDArray[np.float64]]]

    @property
    def size(self) -> int:
        """Number of plants."""
        return int(self.values.shape[0])

    def summary(self, keys: Sequence[str]) -> dict[str, dict[str, dict[str, float | None]]]:
        """controller → key → mean, p5, p50, p95 over the finite values, and their count ``finite``."""
        out: dict[str, dict[str, dict[str, float | None]]] = {}
        for name, rows in self.metrics.items():
            out[name] = {}
            for key in keys:
                x = np.asarray(rows[key], dtype=np.float64)
                x = x[np.isfinite(x)]
                stats: dict[str, float | None] = dict.fromkeys(("mean", "p5", "p50", "p95"))
                if x.size:
                    p5, p50, p95 = np.percentile(x, [5, 50, 95])
                    stats = {"mean": float(x.mean()), "p5": float(p5), "p50": float(p50), "p95": float(p95)}
                out[name][key] = {**stats, "finite": int(x.size)}
        return out


def run_scenario(config: Config, plants: PlantBatch, controller: Any, *, record: str = "full",
                 on_divergence: str = "raise", member_offset: int = 0,
                 member_period: int | None = None) -> SimulationResult:
    """Simulate ``controller`` on ``plants`` in the configured scenario (sampling, effects and their seed) — the
    one way the application runs a scenario (``member_offset``: the members' index in a larger population, for
    their seeded effects; a study's chunk)."""
    sc = config.scenario
    return simulate(plants, controller, sc.reference(), t_final=sc.t_final, control_period=sc.control_period,
                    plant_dt=sc.plant_dt, effects=config.effects.build(), seed=config.effects.seed,
                    record=record, on_divergence=on_divergence,  # type: ignore[arg-type]  # checked by simulate
                    member_offset=member_offset, member_period=member_period)


def measure(config: Config, result: SimulationResult, *, boundary_layer: float,
            holds: Sequence[tuple[float, float]] | None = None,
            drift: tuple[float, float] | None = None) -> dict[str, NDArray[np.float64]]:
    """Every metric of every batch member of a run: key → (batch,) float array (the holds: the scenario's, or
    ``holds`` — the same holds read earlier, say, each ending where the loop would be read after a shorter hold;
    ``drift``: the (error [rad], command [V]) drift bounds of a settled hold, default the metrics' fixed ones —
    :func:`drift_tolerances` derives a controller's own).

    The keys of :func:`~stablefuzzy.metrics.steering_metrics` (with ``hold_settled`` and ``hunting`` as 1.0 /
    0.0), ``vdot_positive_fraction`` (the share of samples outside the boundary layer where V̇ > 0) and
    ``max_steer_angle_deg`` (the largest |γ| [deg]; a steer that never breaks away stays near 0). Needs a result
    recorded with ``record="full"`` or ``"metrics"`` (the angle is γ_d − e); otherwise ParameterError.
    """
    sc = config.scenario
    if (result.error is None or result.reference is None or result.voltage is None or result.sliding is None
            or result.lyapunov is None):
        raise ParameterError("measure needs recorded trajectories (record='full' or 'metrics')")
    ref = np.broadcast_to(result.reference.position[..., STEER], result.error.shape[:2])
    angle = ref - result.error[:, :, STEER]
    m = steering_metrics(result.t, ref, angle, result.voltage[:, :, STEER],
                         holds=sc.holds if holds is None else list(holds), ramps_end=sc.ramps_end,
                         amplitude=abs(sc.profile.amplitude),
                         voltage_limit=config.nominal_plant().steer_motor.command_limit,
                         **({} if drift is None else {"error_drift_tol": drift[0], "command_drift_tol": drift[1]}))
    out = {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in m.items()}
    s_bar, v = result.sliding[:, :, STEER], result.lyapunov
    out["vdot_positive_fraction"] = np.asarray(  # NaN where no sample was outside the layer (then the count is 0)
        lyapunov_rate_positive_fraction(result.t, s_bar, v, boundary_layer=boundary_layer), dtype=np.float64)
    out["vdot_samples_outside_layer"] = np.asarray(
        samples_outside_layer(result.t, s_bar, v, boundary_layer=boundary_layer), dtype=np.float64)
    out["max_steer_angle_deg"] = _DEG * np.max(np.abs(angle), axis=-1)
    return out


def hold_readouts(config: Config, results: Mapping[str, SimulationResult], *, lengths: Sequence[float],
                  boundary_layer: float, drift: Mapping[str, tuple[float, float]] | None = None,
                  ) -> dict[float, dict[str, dict[str, NDArray[np.float64]]]]:
    """Length → controller → :func:`measure`'s metrics with each hold of ``config``'s scenario read ``length``
    seconds after it starts (the loop as it would be read after a hold that long: up to then the run is the same);
    NaN for a member that diverged. ``drift``: controller → its drift bounds (:func:`drift_tolerances`)."""
    out: dict[float, dict[str, dict[str, NDArray[np.float64]]]] = {}
    for length in lengths:
        cut = [(a, min(b, a + length)) for a, b in config.scenario.holds]
        out[length] = {}
        for c, res in results.items():
            with np.errstate(all="ignore"):
                m = measure(config, res, boundary_layer=boundary_layer, holds=cut,
                            drift=None if drift is None else drift.get(c))
            out[length][c] = {k: np.where(res.success, v, np.nan) for k, v in m.items()}
    return out


def drift_tolerances(controller: Any, *, window: float = 1.0,
                     resolution: float = STEER_ENCODER_RESOLUTION) -> tuple[float, float]:
    """The drift bounds (error [rad], command [V]) of a settled hold of ``controller``, from the steer sensor's
    resolution q and the controller's own law (issue 22).

    A loop is at rest when what changes over the settled window is below what the vehicle could resolve:

    * the error by less than one count, |Δe| ≤ q;
    * the command by less than the law makes of one count: |u(e = q) − u(0)| (the law through the inverse motor
      at rest, ω = 0), plus, with an integral, its wind over the window from a one-count error,
      |u(∫ê = λq·window/N_s) − u(0)| (the P(I+D)'s integral rate at the sensor's resolution).

    ``resolution``: q [rad], default the kingpin encoder of :class:`~stablefuzzy.plant.effects.Quantisation`.
    Needs a :class:`~stablefuzzy.controllers.steer.SteerController`.
    """
    z = np.zeros(1)

    def u(e: float, integral: float) -> float:
        tau = controller.law.torque(controller.law_inputs(np.array([e]), z, np.array([integral])))
        return float(controller.actuator.voltage(tau, z)[0])

    at_rest = u(0.0, 0.0)
    du = abs(u(resolution, 0.0) - at_rest)
    if controller.integral_gain > 0:
        ns = float(controller.law.input_scale)
        du += abs(u(0.0, controller.lambda_ * resolution * window / ns) - at_rest)
    return resolution, du


def box_plants(config: Config) -> PlantBatch:
    """The ``box`` population's plants (module notes)."""
    return config.uncertainty().sample(config.claims.plants, seed=config.claims.seed)


def _perturbed_names(config: Config) -> tuple[str, ...]:
    return tuple(dict.fromkeys((*config.perturbed.factors, *config.perturbed.values)))


def outside_plants(config: Config) -> PlantBatch:
    """The ``outside`` population's plants (module notes)."""
    c = config.claims
    base = config.uncertainty().sample(c.outside_plants, seed=c.seed + 1).values.copy()
    perturbed = config.perturbed_plant().to_array()
    rng = np.random.default_rng(c.seed + 2)
    for name in _perturbed_names(config):
        j = _INDEX[name]
        base[:, j] = perturbed[j] * rng.uniform(1.0 - c.outside_spread, 1.0 + c.outside_spread, base.shape[0])
    return PlantBatch(base)


def outside_fraction(config: Config, values: NDArray[np.float64]) -> float:
    """Share of the plants ``values`` (n, N_PARAMS) with at least one parameter outside the design box."""
    unc = config.uncertainty()
    out = np.zeros(values.shape[0], dtype=bool)
    for name in PARAMETER_NAMES:
        lo, hi = unc.interval(name)
        x = values[:, _INDEX[name]]
        out |= (x < lo - 1e-12 * abs(lo)) | (x > hi + 1e-12 * abs(hi))
    return float(out.mean())


def box_position(config: Config) -> list[dict[str, Any]]:
    """Where the perturbed plant lies relative to the design box, per uncertain or perturbed parameter.

    Rows ``{"parameter", "nominal", "box_low", "box_high", "perturbed", "position"}``; ``position`` is
    ``inside``, ``exact in the design (not uncertain)`` or ``above`` / ``below the box by x %`` (of the edge).
    """
    unc = config.uncertainty()
    nominal, perturbed = unc.nominal.to_array(), config.perturbed_plant().to_array()
    names = [n for n in PARAMETER_NAMES if n in unc.bounds or n in _perturbed_names(config)]
    rows = []
    for name in names:
        lo, hi = unc.interval(name)
        x = float(perturbed[_INDEX[name]])
        if lo <= x <= hi:
            where = "inside" if name in unc.bounds else "exact in the design (not uncertain)"
        elif x > hi:
            where = f"above the box by {100 * (x - hi) / abs(hi):.0f} %" if hi else "above the box"
        else:
            where = f"below the box by {100 * (lo - x) / abs(lo):.0f} %" if lo else "below the box"
        if name not in unc.bounds and not lo <= x <= hi:
            where += " (the design treats it as exact)"
        rows.append({"parameter": name, "nominal": float(nominal[_INDEX[name]]), "box_low": lo, "box_high": hi,
                     "perturbed": x, "position": where})
    return rows


def select_members(result: SimulationResult, members: slice) -> SimulationResult:
    """The members ``members`` of a batched result (every per-member array sliced; t and the reference shared)."""
    batch = result.success.shape[0]

    def cut(x: Any) -> Any:
        return x[members] if isinstance(x, np.ndarray) and x.ndim and x.shape[0] == batch else x

    summary = dataclasses.replace(result.summary, **{f.name: cut(getattr(result.summary, f.name))
                                                     for f in dataclasses.fields(result.summary)})
    meas = None if result.measurements is None else type(result.measurements)(*(cut(a) for a in result.measurements))
    return dataclasses.replace(
        result, states=cut(result.states), measurements=meas, error=cut(result.error), voltage=cut(result.voltage),
        current=cut(result.current), torque=cut(result.torque), sliding=cut(result.sliding),
        lyapunov=cut(result.lyapunov), summary=summary, success=cut(result.success),
        voltage_limit=cut(result.voltage_limit))


#: set → controller → :func:`measure`'s metrics (:func:`simulate_sets`).
SetsMetrics = dict[str, dict[str, dict[str, NDArray[np.float64]]]]


def simulate_sets(config: Config, suite: ControllerSuite, sets: Mapping[str, PlantBatch],
                  **options: Any) -> tuple[SetsMetrics, dict[str, SimulationResult]]:
    """Every controller on the union of the plant ``sets`` in one batched simulation per controller
    (``options``: ``controllers``, ``keep`` and optionally ``progress``, ``jobs``, as :func:`start_simulate_sets`).

    Returns set → controller → :func:`measure`'s metrics of that set's members (NaN for a member that
    diverged), and controller → the recorded result of set ``keep`` only (``record="full"``: the figures and
    the trajectories). Each member's arithmetic is the same whether it runs alone or in the batch. ``jobs``: the
    run's :class:`~.jobs.Jobs` (its cache and worker processes; default: here, uncached).
    """
    return start_simulate_sets(config, suite, sets, **options)()


def start_simulate_sets(
    config: Config,
    suite: ControllerSuite,
    sets: Mapping[str, PlantBatch],
    *,
    controllers: Sequence[str],
    keep: str,
    progress: Callable[[str], None] | None = None,
    jobs: Jobs | None = None,
) -> Callable[[], tuple[SetsMetrics, dict[str, SimulationResult]]]:
    """:func:`simulate_sets` queued to ``jobs``'s workers now; call the result for what it returns (``progress``
    notes each controller as the one before is collected)."""
    names = list(sets)
    if keep not in sets:
        raise ParameterError(f"keep = {keep!r} is none of the sets {names}")
    sizes = np.cumsum([0, *(sets[n].size for n in names)])
    cuts = tuple((n, int(sizes[i]), int(sizes[i + 1])) for i, n in enumerate(names))
    union = PlantBatch(np.concatenate([np.asarray(sets[n].values) for n in names]))
    todo = [(config, suite.controllers[c], union, cuts, keep, suite.spec.boundary_layer) for c in controllers]

    def announce(i: int) -> None:  # controller i is next (called as controller i - 1 is done)
        if progress is not None and i < len(controllers):
            progress(f"simulating {controllers[i]} on {union.size} plants "
                     f"({', '.join(f'{sets[n].size} {n}' for n in names)})")

    pending = (jobs or Jobs()).start("simulate-sets", _simulate_sets_job, todo)

    def collect() -> tuple[SetsMetrics, dict[str, SimulationResult]]:
        announce(0)
        results = pending.results(done=lambda i: announce(i + 1))
        metrics_out: SetsMetrics = {n: {} for n in names}
        kept: dict[str, SimulationResult] = {}
        for c, (per_set, kept_result) in zip(controllers, results, strict=True):
            for n in names:
                metrics_out[n][c] = per_set[n]
            kept[c] = kept_result
        return metrics_out, kept

    return collect


SetsJob = tuple[Config, Any, PlantBatch, tuple[tuple[str, int, int], ...], str, float]


def _simulate_sets_job(job: SetsJob) -> tuple[dict[str, dict[str, NDArray[np.float64]]], SimulationResult]:
    """One controller of :func:`simulate_sets` (run in a worker process): per set its members' metrics, and the
    recorded result of set ``keep``."""
    config, controller, union, cuts, keep, boundary_layer = job
    res = run_scenario(config, union, controller, record="full", on_divergence="stop")
    with np.errstate(all="ignore"):  # a diverged member's NaN samples; its metrics are set to NaN below
        m = measure(config, res, boundary_layer=boundary_layer)
    m = {k: np.where(res.success, v, np.nan) for k, v in m.items()}
    per_set = {n: {k: v[a:b] for k, v in m.items()} for n, a, b in cuts}
    a, b = next((a, b) for n, a, b in cuts if n == keep)
    return per_set, select_members(res, slice(a, b))


Readouts = dict[float, dict[str, dict[str, NDArray[np.float64]]]]  # hold length → controller → metrics


def settle_readouts(config: Config, suite: ControllerSuite, plants: PlantBatch, *, controllers: Sequence[str],
                    lengths: Sequence[float], drift: Mapping[str, tuple[float, float]],
                    jobs: Jobs | None = None) -> Readouts:
    """:func:`hold_readouts` of each controller simulated on ``plants`` in ``config``'s scenario (the long holds):
    length → controller → metrics; ``drift``: controller → its drift bounds (:func:`drift_tolerances`);
    ``jobs`` as in :func:`simulate_sets`."""
    return start_settle_readouts(config, suite, plants, controllers=controllers, lengths=lengths, drift=drift,
                                 jobs=jobs)()


def start_settle_readouts(config: Config, suite: ControllerSuite, plants: PlantBatch, *, controllers: Sequence[str],
                          lengths: Sequence[float], drift: Mapping[str, tuple[float, float]],
                          jobs: Jobs | None = None) -> Callable[[], Readouts]:
    """:func:`settle_readouts` queued to ``jobs``'s workers now; call the result for the read-outs (the long holds
    are a run's longest jobs: queued first, the shorter jobs of later phases fill the other worker)."""
    pending = (jobs or Jobs()).start("settle-readouts", _settle_job, [
        (config, c, suite.controllers[c], plants, tuple(lengths), suite.spec.boundary_layer, drift[c])
        for c in controllers])

    def readouts() -> Readouts:
        per_controller = pending.results()
        return {length: {c: got[length][c] for c, got in zip(controllers, per_controller, strict=True)}
                for length in lengths}

    return readouts


def _settle_job(job: tuple[Config, str, Any, PlantBatch, tuple[float, ...], float, tuple[float, float]],
                ) -> dict[float, dict[str, dict[str, NDArray[np.float64]]]]:
    config, name, controller, plants, lengths, boundary_layer, drift = job
    res = run_scenario(config, plants, controller, record="metrics", on_divergence="stop")
    return hold_readouts(config, {name: res}, lengths=lengths, boundary_layer=boundary_layer, drift={name: drift})
