"""``stablefuzzy tune``: tune one fuzzy law under every certificate and write the configuration (issue 26).

Every option and the output path are checked before any work (a bad value: one line, exit 2). The design written
is fully certified (eq. (12)/(14) to the design margin and the sampled-data certificate, :mod:`stablefuzzy.tuning`);
when no candidate of the budget certifies, nothing is written and the exit code is 1. ``--store`` keeps every
evaluated candidate as it is done and resumes from it.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from stablefuzzy.app.cli_support import check_writable

_LAWS = ("fsmc", "fpd", "fpid")
_GOALS = ("rms_error_deg", "voltage_tv_per_s", "hold_error_deg")
_ALIASES = {"rms": "rms_error_deg", "tv": "voltage_tv_per_s", "hold": "hold_error_deg"}


def _objective(_ctx: click.Context, _param: click.Parameter, value: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for part in (p.strip() for p in value.split(",") if p.strip()):
        key, _, w = part.partition("=")
        name = _ALIASES.get(key.strip(), key.strip())
        try:
            weight = float(w) if w else 1.0
        except ValueError:
            weight = float("nan")
        if name not in _GOALS or not weight >= 0 or weight == float("inf"):
            raise click.BadParameter(f"{part!r}: want GOAL[=WEIGHT] with GOAL one of rms, tv, hold and a finite "
                                     "weight ≥ 0", param_hint="'--objective'")
        out[name] = weight
    if not out or sum(out.values()) <= 0:
        raise click.BadParameter(f"{value!r}: no goal with a positive weight", param_hint="'--objective'")
    return out


@click.command("tune")
@click.option("--law", type=click.Choice(_LAWS), required=True, help="The fuzzy law to tune.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Configuration TOML (default: the built-in defaults): the design the law is part of.")
@click.option("--budget", type=click.IntRange(min=1), default=60, show_default=True,
              help="Candidates to evaluate (each simulated on the population; full certificates only for those "
                   "that would lead).")
@click.option("--objective", default="rms=1,tv=1", show_default=True, callback=_objective,
              help="Weighted soft goals, each relative to the default design: rms (tracking RMS), tv (voltage "
                   "total variation), hold (settled hold error).")
@click.option("--plants", type=click.IntRange(min=1, max=1000), default=16, show_default=True,
              help="Population: the nominal plant and PLANTS − 1 draws from the box.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="The one seed of the search and the population (same seed, same design, same bytes).")
@click.option("--method", type=click.Choice(("de", "random")), default="de", show_default=True,
              help="Differential evolution, or uniform random search (for comparison).")
@click.option("--front", is_flag=True,
              help="Also certify every candidate no certified design dominates: the certificates file then lists a "
                   "certified Pareto front of the objective's goals.")
@click.option("--store", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="JSON-lines file of the evaluated candidates: appended as they are done, replayed to resume.")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Configuration TOML to write with the tuned law under [controllers]; its certificates go to "
                   "OUT with the suffix .certificates.json.")
def tune(*, law: str, config_path: Path | None, budget: int, objective: dict[str, float], plants: int, seed: int,
         method: str, front: bool, store: Path | None, out: Path) -> int:
    """Tune a fuzzy law so that every candidate returned is proven stable, and write it."""
    import tomli_w
    from rich.console import Console

    from stablefuzzy._atomic import atomic_write
    from stablefuzzy.app.config import law_section, load_config
    from stablefuzzy.tuning import TuningError
    from stablefuzzy.tuning import tune as run_tune

    config = load_config(config_path)
    check_writable(out, directory=False)
    if store is not None:
        check_writable(store, directory=False)
    spec, fx = config.design_spec(), config.effects.build()
    console = Console(stderr=True, highlight=False)
    with console.status(f"tuning {law}") as status:
        def progress(done: int, total: int, best: float, what: str) -> None:
            status.update(f"tuning {law}: {done}/{total} candidates, incumbent cost {best:.4g} ({what})")

        try:
            res = run_tune(law, uncertainty=config.uncertainty(), spec=spec, effects=fx, budget=budget,
                           weights=objective, plants=plants, seed=seed, method=method, store=store,
                           progress=progress, reference=config.scenario.reference(), front=front)
        except TuningError as exc:
            click.echo(f"stablefuzzy: refused: {exc}", err=True)
            return 1
    doc = config.model_dump(by_alias=True, exclude_none=True)
    doc.setdefault("controllers", {})[law] = law_section(res.law, with_inputs=True)
    certs = {"law": law, "method": method, "seed": seed, "budget": budget, "evaluations": res.evaluations,
             "full_certificates": res.certificates, "objective": objective, "cost": res.cost,
             "default_cost": res.default_cost, "goals": dict(res.goals), "default_goals": dict(res.default_goals),
             "certificate": res.certificate.to_dict(), "sampled": res.sampled.to_dict(),
             "front": [{"x": list(e.x), "cost": e.cost, "goals": dict(e.goals)} for e in res.front]}
    with atomic_write(out.with_name(out.name + ".certificates.json")) as fh:  # first: the TOML names it
        fh.write(json.dumps(certs, indent=2, sort_keys=True, default=str) + "\n")
    with atomic_write(out) as fh:
        fh.write(f"# stablefuzzy configuration with the {law} law tuned under its certificates (stablefuzzy tune "
                 f"--seed {seed} --budget {budget} --method {method}); certificates: {out.name}.certificates.json\n")
        fh.write(tomli_w.dumps(doc))
    g, d = res.goals, res.default_goals
    click.echo(f"{law}: cost {res.cost:.4g} (default {res.default_cost:.4g}); RMS {g['rms_error_deg']:.4g}° "
               f"(default {d['rms_error_deg']:.4g}°), voltage TV {g['voltage_tv_per_s']:.4g} V/s (default "
               f"{d['voltage_tv_per_s']:.4g}); eq. {'12' if law == 'fsmc' else '14'} proven margin "
               f"{res.certificate.certified_lower_bound:.3g}, sampled-data {res.sampled.verdict} (band "
               f"{res.sampled.band:.3g} rad/s); {res.evaluations} candidates, {res.certificates} full certificates")
    click.echo(f"wrote {out}")
    return 0
