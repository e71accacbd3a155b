"""The paper's claims judged on populations of plants (:mod:`.population`) and trend sweeps (:mod:`.sweeps`).

Every claim is a statistic of paired per-plant measurements with a bootstrap interval and a band
(:mod:`.claims`); the verdict is the interval's position in the band. The claims, with their source:

1.–3. **FSMC ≈ SMC, FPD ≈ FSMC, FPD ≈ SMC** (section 6: "very similar … in terms of tracking accuracy"): the
      mean over the ``box`` plants of the per-plant RMS-error ratio, band [1 − similar, 1 + similar] — and judged
      again at every design of ``[claims.design_grid]`` (:mod:`.design_grid`): the verdict is the grid's (holds
      only if it holds at every design), the run's own design's is ``verdict_at_design``;
4.–7. **a narrower boundary layer / denser membership functions near zero give a smaller error and more
      chatter** (section 6): Spearman's ρ between the swept value and the mean RMS error (resp. voltage total
      variation per second) over the sweep plants, band [0.8, 1] or [−1, −0.8] by the claimed direction
      (ρ = 0.8 allows about three adjacent swaps among six points) — and, as the effect size, the mean per-plant
      ratio of the metric between the sweep's ends beyond :data:`EFFECT_THRESHOLD` in the claimed direction
      (a rank correlation says nothing of how large the change is); the chatter trends only over the points whose
      sampled-data certificate holds (a chattering design would make the trend), the evidence naming the others;
8.    **P(I+D) lowers the hold error of the FPD** ("Integral action", Fig. 5): a steady-state claim, so it is
      judged where the loop comes to rest: on the ``settle`` plants (the first ``claims.sweep_plants`` of the
      box) in the same scenario with both holds lengthened to ``claims.settle_hold`` — the default 3–4 s holds
      end while the FP(I+D)'s integral still winds the command through the stiction (the evidence counts how
      many ``box`` plants settled there). Statistic: the mean, over the plants on which *both* holds of *both*
      controllers settled (:mod:`stablefuzzy.metrics.hold`, with each controller's drift bounds derived from the
      steer encoder's resolution and its own law and integral rate, :func:`~.population.drift_tolerances`), of
      the ratio of the settled hold errors FP(I+D)/FPD, band [0, 1]. Judged at every hold length of
      ``claims.hold_lengths()`` (default 10, 30 and 60 s: the same simulation read that far into each hold),
      each with the plants that settled then but slip again by the last read-out (a snapshot of one hold
      length is not a property of the controller);
9.    **conventional control performs poorly under significant parametric uncertainty; PID suffers most**
      (section 1): on the ``outside`` plants, each controller's degradation d = RMS(plant) / RMS(nominal plant);
      the statistic is the PID's mean d over the largest mean d of the other controllers (all of the suite),
      band [1, ∞).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments.claims import DOES_NOT_HOLD, HOLDS, bootstrap, claim_record, mean_ratio, trend, verdict
from stablefuzzy.app.experiments.design_grid import GridPoint, grid_rows, grid_verdict
from stablefuzzy.app.experiments.population import Population
from stablefuzzy.app.experiments.sweeps import Sweep
from stablefuzzy.metrics.hold import COMMAND_DRIFT_TOL, ERROR_DRIFT_TOL

__all__ = ["EFFECT_THRESHOLD", "TREND_BAND", "paper_claims", "stuck_fraction"]

#: |ρ| a trend claim needs (module notes).
TREND_BAND = 0.8
#: Practical threshold of a trend's effect size: the metric changes by at least this factor between the sweep's
#: ends (25 %, well above the ±0.01–0.03 widths of the run's intervals), in the claimed direction.
EFFECT_THRESHOLD = 1.25
#: A steer whose largest |γ| stays below this fraction of the profile's amplitude never broke away.
_STUCK_FRACTION = 0.05


def _kw(config: Config, k: int) -> dict[str, Any]:
    c = config.claims
    return {"seed": c.seed * 1000 + k, "n_boot": c.bootstrap, "level": c.level}


def _ci_text(stat: float, ci: Sequence[float], digits: int = 3) -> str:
    if math.isnan(stat):
        return "undefined"
    if not all(math.isfinite(x) for x in ci):
        return f"{stat:.{digits}g} (no interval)"
    return f"{stat:.{digits}g} [{ci[0]:.{digits}g}, {ci[1]:.{digits}g}]"


def _similar(config: Config, box: Population, a: str, b: str, k: int, source: str,
             grid: Sequence[GridPoint] = ()) -> dict[str, Any]:
    ra, rb = box.metrics[a]["rms_error_deg"], box.metrics[b]["rms_error_deg"]
    ok = np.isfinite(ra) & np.isfinite(rb) & (rb > 0)
    stat, ci = mean_ratio(ra[ok], rb[ok], **_kw(config, k))
    s = config.claims.similar
    level = f"{config.claims.level:.0%}"
    ev = (f"per-plant RMS ratio {a}/{b}: mean {_ci_text(stat, ci)} ({level} bootstrap interval) over {ok.sum()} "
          f"plants {'inside the design box'}; median RMS {a} {np.median(ra[ok]):.3f}°, {b} {np.median(rb[ok]):.3f}°; "
          f"the claim asks [{1 - s:.2f}, {1 + s:.2f}]")
    record = claim_record(f"{a.upper()} ≈ {b.upper()} (tracking accuracy within ±{s:.0%}; {source})",
                          statistic=stat, ci=ci, band=(1 - s, 1 + s), n_plants=int(ok.sum()), evidence=ev)
    return _across(config, record, grid, a, b, k) if len(grid) > 1 else record


def _across(config: Config, record: dict[str, Any], grid: Sequence[GridPoint], a: str, b: str,
            k: int) -> dict[str, Any]:
    """The similarity claim ``record`` judged at every design of the grid too (:mod:`.design_grid`): its verdict
    becomes the grid's, the run's own design's is kept as ``verdict_at_design``."""
    band = tuple(record["band"])

    def judge(p: GridPoint) -> dict[str, Any]:
        ra, rb = p.rms[a], p.rms[b]
        ok = np.isfinite(ra) & np.isfinite(rb) & (rb > 0)
        stat, ci = mean_ratio(ra[ok], rb[ok], **_kw(config, k))
        return {"statistic": stat, "ci": list(ci), "verdict": verdict(ci, band), "n_plants": int(ok.sum())}

    rows = grid_rows(grid, judge, (a, b))
    final = grid_verdict([record["verdict"], *(r["verdict"] for r in rows)])
    designed = [r for r in rows if r["verdict"] is not None]
    count = {v: sum(r["verdict"] == v for r in designed) for v in dict.fromkeys(r["verdict"] for r in designed)}
    text = (f"; across the design grid ({len(designed)} designs, {designed[0]['n_plants'] if designed else 0} "
            f"plants each): " + ", ".join(f"{v} at {n}" for v, n in count.items()))
    if len(designed) > 1:
        lo = min(designed, key=lambda r: r["statistic"])
        hi = max(designed, key=lambda r: r["statistic"])
        text += (f"; the ratio runs from {lo['statistic']:.3g} ({lo['design']}) to {hi['statistic']:.3g} "
                 f"({hi['design']})")
    missing = [r["design"] for r in rows if r["verdict"] is None]
    if missing:
        text += f"; not designed (no proof of the margin): {'; '.join(missing)}"
    return {**record, "verdict": final, "holds": {HOLDS: True, DOES_NOT_HOLD: False}.get(final),
            "verdict_at_design": record["verdict"], "design_grid": rows, "evidence": record["evidence"] + text}


_TRENDS = (
    ("boundary_layer", "rms_error_deg", +1, "a narrower boundary layer gives a smaller error (SMC; section 6)"),
    ("boundary_layer", "voltage_tv_per_s", -1, "a narrower boundary layer gives more chatter (SMC; section 6)"),
    ("input_spacing", "rms_error_deg", -1,
     "denser input membership functions near zero give a smaller error (fuzzy SMC; section 6)"),
    ("input_spacing", "voltage_tv_per_s", +1,
     "denser input membership functions near zero give more chatter (fuzzy SMC; section 6)"),
)


def _trend(config: Config, sweep: Sweep, key: str, sign: int, claim: str, k: int) -> dict[str, Any]:
    """ρ over the sweep (the chatter trends on the points whose sampled-data certificate holds) and, as the
    effect size, the mean per-plant ratio of the metric at the largest to the smallest setting used, against the
    practical threshold :data:`EFFECT_THRESHOLD` in the claimed direction (issue 22)."""
    use = sweep.holding() if key == "voltage_tv_per_s" else np.ones(len(sweep.values), dtype=bool)
    values = np.asarray(sweep.values, dtype=np.float64)[use]
    m = sweep.metrics[key][:, use]
    ok = np.all(np.isfinite(m), axis=1) & (m[:, 0] > 0 if m.shape[1] else False)
    if m.shape[1] >= 3:
        rho, ci = trend(values, m[ok], **_kw(config, k))
        ratio, rci = mean_ratio(m[ok, -1], m[ok, 0], **_kw(config, k + 100))
    else:
        rho, ci, ratio, rci = math.nan, (math.nan, math.nan), math.nan, (math.nan, math.nan)
    band = (TREND_BAND, 1.0) if sign > 0 else (-1.0, -TREND_BAND)
    effect_band = (EFFECT_THRESHOLD, math.inf) if sign > 0 else (0.0, 1.0 / EFFECT_THRESHOLD)
    means = np.mean(m[ok], axis=0) if ok.any() else np.full(values.size, math.nan)
    unit = "°" if key.endswith("_deg") else " V/s"
    pts = ", ".join(f"{v:g}: {x:.3g}{unit}" for v, x in zip(values, means, strict=True))
    what = "RMS error" if key == "rms_error_deg" else "voltage total variation per second"
    name = "Φ [rad/s]" if sweep.parameter == "boundary_layer" else "density exponent"
    ends = f"{what} at {name} = {values[-1]:g} over {values[0]:g}" if values.size else what
    ev = (f"Spearman ρ({name}, mean {what}) = {_ci_text(rho, ci)} over {values.size} points × {ok.sum()} plants of "
          f"the design box; effect: mean per-plant ratio of the {ends} {_ci_text(ratio, rci)}, the claim asks "
          f"{'≥' if sign > 0 else '≤'} {effect_band[0] if sign > 0 else effect_band[1]:.3g}; means {pts}")
    if values.size < 3:
        ev = (f"only {values.size} sweep point(s) where the sampled-data certificate holds: too few to judge a "
              f"trend; {ev}")
    ev += "; " + _certified_text(sweep, name, judged_on_holding=key == "voltage_tv_per_s")
    return claim_record(claim, statistic=rho, ci=ci, band=band, n_plants=int(ok.sum()), evidence=ev,
                        effect={"statistic": ratio, "ci": rci, "band": effect_band,
                                "what": f"mean per-plant ratio of the {ends}"})


def _certified_text(sweep: Sweep, name: str, *, judged_on_holding: bool) -> str:
    """What the sweep's points are proven to be: eq. (12) (density sweep) and Theorem S, naming the points that
    do not hold."""
    out = []
    if any(c is not None for c in sweep.certified):
        out.append(f"eq. (12) holds at every point: {'yes' if all(sweep.certified) else 'no'}")
    bad = [f"{v:g} ({s})" for v, s in zip(sweep.values, sweep.sampled, strict=True) if s != "holds"]
    if not bad:
        out.append("the sampled-data certificate (Theorem S) holds at every point")
    else:
        out.append(f"the sampled-data certificate (Theorem S) does not hold at {name} = {', '.join(bad)}"
                   + ("; judged on the points where it holds" if judged_on_holding else
                      "; these points are included"))
    return "; ".join(out)


def _hold(config: Config, box: Population, settle: Population,
          readouts: Mapping[float, Mapping[str, Mapping[str, NDArray[np.float64]]]], k: int,
          drift: Mapping[str, tuple[float, float]] | None = None) -> list[dict[str, Any]]:
    """The hold-error claim read at every hold length of ``readouts`` (:meth:`ClaimsSection.hold_lengths`), each
    with the slips that come after it: plants settled at that length that no longer are, or whose settled error
    moved by more than the error drift bound, at a later one. ``drift``: controller → the (error [rad], command
    [V]) drift bounds its settled holds were judged with (:func:`~.population.drift_tolerances`; default the
    metrics' fixed ones)."""
    lengths = sorted(readouts)
    tol = {c: (ERROR_DRIFT_TOL, COMMAND_DRIFT_TOL) if drift is None or c not in drift else drift[c]
           for c in ("fpid", "fpd")}
    out = []
    for j, hold in enumerate(lengths):
        fpd, fpid = readouts[hold]["fpd"], readouts[hold]["fpid"]
        a, b = fpid["settled_hold_error_deg"], fpd["settled_hold_error_deg"]
        ok = np.isfinite(a) & np.isfinite(b) & (b > 0)
        stat, ci = mean_ratio(a[ok], b[ok], **_kw(config, k + 10 * j))
        n = settle.size
        med = {c: np.median(v[ok]) if ok.any() else math.nan for c, v in (("fpid", a), ("fpd", b))}
        ev = (f"read {hold:g} s into each hold: both controllers settled on {ok.sum()} of {n} plants of the design "
              f"box; settled hold error FP(I+D)/FPD {_ci_text(stat, ci)} (medians {med['fpid']:.3g}° vs "
              f"{med['fpd']:.3g}°); hunting on {int(np.nansum(fpid['hunting']))}/{n}")
        later = lengths[j + 1:]
        if later:
            ev += "; " + ", ".join(f"{c}: {_slips(readouts, c, hold, later, tol[c][0])} of these settled plants "
                                   f"slip again by {later[-1]:g} s" for c in ("fpid", "fpd"))
        if j == 0:
            ev += ("; settled = over the hold's last second the error moves by less than one count of the steer "
                   f"encoder ({math.degrees(tol['fpd'][0]):.3g}°) and the command by less than the law makes of "
                   f"one count (FPD {tol['fpd'][1]:.3g} V; FP(I+D) {tol['fpid'][1]:.3g} V with its integral's "
                   "wind from one count over that second)")
            short = {c: int(box.metrics[c]["hold_settled"].sum()) for c in ("fpd", "fpid")}
            ev += (f". In the default scenario's short holds FPD settled on {short['fpd']}/{box.size} plants, "
                   f"FP(I+D) on {short['fpid']}/{box.size} (median command drift "
                   f"{np.median(box.metrics['fpid']['hold_command_drift_v']):.2f} V over a hold's last second: its "
                   "integral still winds through the steer stiction), so the short-hold read-outs are not compared")
        out.append(claim_record(f"P(I+D) lowers the hold error of the FPD (settled hold error read {hold:g} s into "
                                "the holds; integral action, Fig. 5)", statistic=stat, ci=ci, band=(0.0, 1.0),
                                n_plants=int(ok.sum()), evidence=ev))
    return out


def _slips(readouts: Mapping[float, Mapping[str, Mapping[str, NDArray[np.float64]]]], name: str, hold: float,
           later: Sequence[float], error_tol: float = ERROR_DRIFT_TOL) -> int:
    """Plants on which ``name`` settled ``hold`` s into the holds but, at a later read-out, has not or its settled
    error moved by more than ``error_tol`` [rad] (a slip after settling)."""
    first = readouts[hold][name]["settled_hold_error_deg"]
    slipped = np.zeros(first.shape, dtype=bool)
    for t in later:
        err = readouts[t][name]["settled_hold_error_deg"]
        with np.errstate(invalid="ignore"):
            slipped |= np.isfinite(first) & ~(np.abs(err - first) <= math.degrees(error_tol))
    return int(slipped.sum())


def stuck_fraction(population: Population, name: str, amplitude_deg: float) -> float:
    """Share of ``population``'s plants on which controller ``name`` never moved the steer (largest |γ| < 5 %)."""
    return float(np.mean(population.metrics[name]["max_steer_angle_deg"] < _STUCK_FRACTION * amplitude_deg))


def _robustness(config: Config, outside: Population, nominal: Mapping[str, Mapping[str, float]], k: int,
                amplitude_deg: float) -> dict[str, Any]:
    names = list(outside.metrics)
    deg = {c: outside.metrics[c]["rms_error_deg"] / nominal[c]["rms_error_deg"] for c in names}
    ok = np.all([np.isfinite(d) for d in deg.values()], axis=0)
    arrays = [deg[c][ok] for c in names]
    i_pid = names.index("pid")

    def ratio(*d: NDArray[np.float64]) -> NDArray[np.float64]:
        means = np.stack([np.mean(x, axis=-1) for x in d])
        return np.asarray(means[i_pid] / np.max(np.delete(means, i_pid, axis=0), axis=0))

    stat, ci = bootstrap(arrays, ratio, **_kw(config, k))
    each = {c: bootstrap([deg[c][ok]], lambda x: np.mean(x, axis=-1), **_kw(config, k))
            for c in names}
    order = sorted(names, key=lambda c: -each[c][0])
    text = ", ".join(f"{c} ×{_ci_text(*each[c])}" for c in order)
    ev = (f"degradation = RMS on the plant / RMS on the nominal plant, mean over {ok.sum()} plants OUTSIDE the "
          f"design box (around the perturbed plant): {text}. Largest: {order[0]}; PID / largest other "
          f"{_ci_text(stat, ci)}")
    stuck = {c: stuck_fraction(outside, c, amplitude_deg) for c in names}
    for c, f in stuck.items():
        if f > 0:
            ev += f"; {c} never breaks the steer away on {f:.0%} of these plants"
    return claim_record("conventional control performs poorly under parametric uncertainty; PID suffers most "
                        "(section 1; plants outside the design box)", statistic=stat, ci=ci, band=(1.0, math.inf),
                        n_plants=int(ok.sum()), evidence=ev)


def paper_claims(config: Config, *, box: Population, outside: Population, settle: Population,
                 nominal: Mapping[str, Mapping[str, float]], sweeps: Mapping[str, Sweep],
                 readouts: Mapping[float, Mapping[str, Mapping[str, NDArray[np.float64]]]],
                 grid: Sequence[GridPoint] = (),
                 drift: Mapping[str, tuple[float, float]] | None = None) -> list[dict[str, Any]]:
    """The claims of the module notes, in order. ``nominal``: controller → metrics on the nominal plant;
    ``settle``: the FPD and FP(I+D) with lengthened holds; ``readouts``: their metrics read at each hold length
    (:func:`~stablefuzzy.app.experiments.population.hold_readouts`); ``grid``: the design grid's points
    (:func:`~stablefuzzy.app.experiments.design_grid.run_design_grid`; empty: the similarity claims are judged at
    the run's design only); ``drift``: the FPD's and FP(I+D)'s settled-hold drift bounds
    (:func:`~stablefuzzy.app.experiments.population.drift_tolerances`)."""
    out = [
        _similar(config, box, "fsmc", "smc", 1, "section 6", grid),
        _similar(config, box, "fpd", "fsmc", 2, "section 6", grid),
        _similar(config, box, "fpd", "smc", 3, "section 6", grid),
    ]
    for k, (param, key, sign, claim) in enumerate(_TRENDS, start=4):
        out.append(_trend(config, sweeps[param], key, sign, claim, k))
    out += _hold(config, box, settle, readouts, 8, drift)
    amplitude_deg = math.degrees(abs(config.scenario.profile.amplitude))
    out.append(_robustness(config, outside, nominal, 9, amplitude_deg))
    if len(grid) > 1:  # say which claims the grid does not judge
        for rec in out[3:]:
            rec["evidence"] += "; judged at the run's design only (the design grid judges the similarity claims)"
    return out
