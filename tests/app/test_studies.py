"""The studies: document shapes, agreement with direct simulations, and interruption/resume of the saved parts.

Every study here runs on a shortened scenario (3.2 s instead of 12 s, holds of 1 s) and with few fuzzy terms,
so that the syntheses and simulations take a fraction of a second each.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stablefuzzy.app.cli import app, main
from stablefuzzy.app.cli_study import study
from stablefuzzy.app.config import Config
from stablefuzzy.app.experiments import studies
from stablefuzzy.app.experiments.paper import evaluate_run
from stablefuzzy.app.report.study_figures import write_study_figure
from stablefuzzy.plant.params import PlantBatch
from stablefuzzy.simulate import simulate
from stablefuzzy.suite import design_controllers

if "study" not in app.commands:  # until cli.py registers the group itself
    app.add_command(study)

PROFILE = {"start": 0.2, "ramp_time": 0.5, "amplitude": 0.1, "hold": 1.0, "return_time": 0.5, "final_hold": 1.0}
TINY_TOML = """\
[scenario]
t_final = 3.2
[scenario.profile]
start = 0.2
ramp_time = 0.5
amplitude = 0.1
hold = 1.0
return_time = 0.5
final_hold = 1.0
[design]
n_terms = 5
"""
# Same arithmetic per member whether a plant runs alone or in a batch (the kernel loops over members); the
# reductions of the metrics may be ordered differently, hence a few ulps rather than bitwise equality.
RTOL_SAME_RUN = 1e-12
ROB = {"samples": 12, "seed": 1, "chunk_size": 4, "controllers": ("pid", "smc")}


def tiny(n_terms: int = 3, t_final: float = 3.2) -> Config:
    return Config.model_validate({"scenario": {"t_final": t_final, "profile": PROFILE}, "design": {"n_terms": n_terms}})


def direct_metrics(config: Config, plants: PlantBatch, controller, boundary_layer: float) -> list[dict[str, float]]:
    sc = config.scenario
    res = simulate(plants, controller, sc.reference(), t_final=sc.t_final, control_period=sc.control_period,
                   plant_dt=sc.plant_dt, effects=config.effects.build(), seed=config.effects.seed, record="full")
    return evaluate_run(config, res, boundary_layer=boundary_layer)


def assert_same(stored: float | None, direct: float | bool, key: str) -> None:
    """A metric read back from a study's JSON equals the direct run's (JSON writes NaN / ∞ as null)."""
    if stored is None:
        assert not np.isfinite(direct), key  # e.g. a settled hold error where the hold did not settle
    else:
        assert stored == pytest.approx(float(direct), rel=RTOL_SAME_RUN, abs=0), key  # bools as 1.0 / 0.0


def leftovers(directory: Path) -> list[Path]:
    return sorted(p for p in directory.rglob("*") if p.name.endswith(".tmp"))


def cli(*args: str) -> tuple[int, str, str]:
    with CliRunner().isolation() as (out, err, _):
        code = main([str(a) for a in args])
        sys.stdout.flush()
        sys.stderr.flush()
        return code, out.getvalue().decode(), err.getvalue().decode()


# ------------------------------------------------------------------------------------------ percentiles
def test_percentiles_of_known_samples() -> None:
    # 0, 1, …, 100: the linear-interpolation percentile q of this sample is exactly q.
    p = studies._percentiles(np.arange(101.0))
    assert (p["p5"], p["p50"], p["p95"], p["mean"], p["finite"]) == (5.0, 50.0, 95.0, 50.0, 101)
    # NaN (a diverged member) is left out; +inf (never settled) is kept and makes the upper tail infinite.
    p = studies._percentiles(np.array([np.nan, 0.0, 1.0, 2.0, 3.0, np.inf]))
    assert p["p50"] == 2.0 and p["p5"] == pytest.approx(0.2, rel=1e-15)  # rank 0.05·4 = 0.2 → 0.2
    assert p["p95"] == np.inf and p["mean"] == np.inf and p["finite"] == 4
    assert studies._percentiles(np.array([np.nan]))["p50"] is None


# ------------------------------------------------------------------------------------------ robustness
@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("rob_a")
    return out, studies.robustness_study(tiny(), out_dir=out, **ROB)


def test_robustness_document_and_members(uninterrupted: tuple[Path, dict]) -> None:
    out, doc = uninterrupted
    assert doc["parameter"] == "robustness" and (doc["samples"], doc["seed"]) == (12, 1)
    assert "chunk_size" not in doc  # the result does not depend on it (the manifest records it for resuming)
    assert set(doc["percentiles"]) == {"pid", "smc"} and doc["diverged"] == {"pid": 0, "smc": 0}
    for per in doc["percentiles"].values():
        assert set(per) == set(studies.METRIC_KEYS)
        assert all(set(q) == {"p5", "p50", "p95", "mean", "finite"} for q in per.values())
    assert json.loads((out / "study.json").read_text()) == doc
    assert not (out / "robustness.png").exists()  # the library stores; the report draws (the CLI calls it)
    assert write_study_figure(out, doc).stat().st_size > 10_000  # a rendered 4-panel figure, not an empty file
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [f"{c}_{k:05d}.npz" for c in ("pid", "smc")
                                                                  for k in range(3)]
    members = np.load(out / "members.npz")
    config = tiny()
    plants = config.uncertainty().sample(12, seed=1)
    np.testing.assert_array_equal(members["plant_values"], plants.values)  # the sample is drawn once, as documented
    rms = members["smc_metrics"][:, studies.METRIC_KEYS.index("rms_error_deg")]
    # p50 of 12 values is the midpoint of the 6th and 7th; np.median rounds the same midpoint (a + b)/2.
    assert doc["percentiles"]["smc"]["rms_error_deg"]["p50"] == pytest.approx(np.median(rms), rel=1e-15)
    # Member 5 (second chunk) as simulated alone, with the same nominal design.
    suite = design_controllers(config.uncertainty(), config.design_spec(), effects=config.effects.build(),
                               only=("smc",))
    alone = direct_metrics(config, PlantBatch(plants.values[5:6]), suite.controllers["smc"],
                           config.design_spec().boundary_layer)[0]
    np.testing.assert_allclose(members["smc_metrics"][5], [alone[k] for k in studies.METRIC_KEYS],
                               rtol=RTOL_SAME_RUN, atol=0)


def test_robustness_killed_and_resumed_equals_uninterrupted(uninterrupted: tuple[Path, dict], tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    out_a, doc_a = uninterrupted
    out = tmp_path / "rob_b"

    def kill_after_two(done: int, total: int, label: str) -> None:
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        studies.robustness_study(tiny(), out_dir=out, progress=kill_after_two, **ROB)
    kept = sorted((out / "chunks").iterdir())
    assert [p.name for p in kept] == ["pid_00000.npz", "pid_00001.npz"]
    assert not (out / "study.json").exists() and leftovers(out) == []
    stamps = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept}

    # A second kill, this time in the middle of writing a chunk: the half-written temporary file goes away.
    real_savez = np.savez

    def savez_then_die(fh, **arrays):
        fh.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", savez_then_die)
    with pytest.raises(KeyboardInterrupt):
        studies.robustness_study(tiny(), out_dir=out, resume=True, **ROB)
    monkeypatch.setattr(np, "savez", real_savez)
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["pid_00000.npz", "pid_00001.npz"]
    assert leftovers(out) == []

    labels: list[str] = []
    doc_b = studies.robustness_study(tiny(), out_dir=out, resume=True, progress=lambda d, t, lab: labels.append(lab),
                                     **ROB)
    assert doc_b == doc_a  # every percentile bit for bit (JSON floats round-trip exactly)
    for name in ("smc_metrics", "pid_metrics", "plant_values"):
        np.testing.assert_array_equal(np.load(out / "members.npz")[name], np.load(out_a / "members.npz")[name])
    assert {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept} == stamps  # never redone
    assert not any("pid: chunk 1/" in lab or "pid: chunk 2/" in lab for lab in labels)
    assert len([lab for lab in labels if "chunk" in lab]) == 4  # the four missing chunks only
    assert leftovers(out) == []


def test_robustness_resume_recomputes_a_damaged_chunk(uninterrupted: tuple[Path, dict], tmp_path: Path) -> None:
    _, doc_a = uninterrupted
    out = tmp_path / "rob_c"
    studies.robustness_study(tiny(), out_dir=out, **ROB)
    (out / "chunks" / "smc_00001.npz").write_bytes(b"not an npz file")
    half = (out / "chunks" / "smc_00002.npz").read_bytes()
    (out / "chunks" / "smc_00002.npz").write_bytes(half[: len(half) // 2])  # a truncated zip: BadZipFile
    with np.load(out / "chunks" / "pid_00002.npz") as z:  # right file, wrong shape: also not intact
        arrays = dict(z)
    np.savez(out / "chunks" / "pid_00002.npz", **(arrays | {"metrics": arrays["metrics"][:2]}))
    assert studies.robustness_study(tiny(), out_dir=out, resume=True, **ROB) == doc_a


def test_robustness_resume_refuses_another_study(uninterrupted: tuple[Path, dict]) -> None:
    out, _ = uninterrupted
    for change, culprit in (({"seed": 2}, "seed = 1, not 2"), ({"samples": 16}, "samples = 12, not 16"),
                            ({"chunk_size": 3}, "chunk_size = 4, not 3")):
        with pytest.raises(studies.StudyResumeError, match=culprit):
            studies.robustness_study(tiny(), out_dir=out, resume=True, **(ROB | change))
    with pytest.raises(studies.StudyResumeError, match="another configuration"):
        studies.robustness_study(tiny(t_final=3.0), out_dir=out, resume=True, **ROB)


def test_resume_refuses_another_kind_of_study(tmp_path: Path) -> None:
    manifest = {"study": "boundary_layer", "format": 1, "config_hash": studies.config_hash(tiny())}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
    with pytest.raises(studies.StudyResumeError, match="study = 'boundary_layer', not 'robustness'"):
        studies.robustness_study(tiny(), out_dir=tmp_path, resume=True, **ROB)
    (tmp_path / "manifest.json").write_text("{ truncated", encoding="utf-8")
    with pytest.raises(studies.StudyResumeError, match="unreadable manifest"):
        studies.robustness_study(tiny(), out_dir=tmp_path, resume=True, **ROB)


def test_robustness_seed_decides_the_result(uninterrupted: tuple[Path, dict], tmp_path: Path) -> None:
    _, doc_a = uninterrupted
    same = studies.robustness_study(tiny(), out_dir=tmp_path / "same", **ROB)
    other = studies.robustness_study(tiny(), out_dir=tmp_path / "other", **(ROB | {"seed": 2}))
    assert same["percentiles"] == doc_a["percentiles"]
    # Another sample of 12 plants: the median RMS moves (the plants' friction alone spans ±50 %).
    a, b = (d["percentiles"]["smc"]["rms_error_deg"]["p50"] for d in (doc_a, other))
    assert abs(a - b) > 1e-6 * a


def test_fresh_run_discards_old_parts(tmp_path: Path) -> None:
    out = tmp_path / "rob"
    studies.robustness_study(tiny(), out_dir=out, **(ROB | {"controllers": ("pid",), "chunk_size": 3}))
    studies.robustness_study(tiny(), out_dir=out, **(ROB | {"controllers": ("pid",)}))
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [f"pid_{k:05d}.npz" for k in range(3)]
    assert json.loads((out / "manifest.json").read_text())["chunk_size"] == 4


# ------------------------------------------------------------------------------------------ sweeps
@pytest.mark.slow  # three fuzzy SMC syntheses with their sampled certificates (the CLI table test is the fast one)
def test_boundary_layer_study(tmp_path: Path) -> None:
    config = tiny(n_terms=5)  # 5 terms: the fuzzy SMC's certificate is decided ("holds"); 3 leave it undecided
    doc = studies.boundary_layer_study(config, widths=(0.2, 0.8), out_dir=tmp_path)
    assert doc["parameter"] == "boundary_layer" and json.loads((tmp_path / "study.json").read_text()) == doc
    assert [(r["value"], r["controller"]) for r in doc["rows"]] == [(0.2, "smc"), (0.2, "fsmc"), (0.8, "smc"),
                                                                    (0.8, "fsmc")]
    assert all({"rms_error_deg", "hold_error_deg", "voltage_tv_per_s"} <= set(r) for r in doc["rows"])
    assert write_study_figure(tmp_path, doc).stat().st_size > 10_000
    # Each re-synthesised fuzzy SMC is certified with the requested margin (eq. (12)); 1e-9: the synthesis's
    # rescaling factor (1 + 1e-9).
    fuzzy = [r for r in doc["rows"] if r["controller"] == "fsmc"]
    # certificate_min_margin is the proven lower bound (issue 11), ≥ 0 when it holds; the sampled verdict is on
    # every row.
    assert all(r["certificate_verdict"] == "holds" and r["certificate_min_margin"] >= 0 for r in fuzzy)
    assert all(r["sampled_verdict"] in ("holds", "small_signal_unstable", "undecided") for r in doc["rows"])
    rows = {(r["value"], r["controller"]): r for r in doc["rows"]}
    # A narrower layer chatters more (section 2): here the SMC's voltage TV grows by far more than 10 %.
    assert rows[0.2, "smc"]["voltage_tv_per_s"] > 1.1 * rows[0.8, "smc"]["voltage_tv_per_s"]
    spec = dataclasses.replace(config.design_spec(), boundary_layer=0.8)
    smc = design_controllers(config.uncertainty(), spec, only=("smc",)).controllers["smc"]
    alone = direct_metrics(config, PlantBatch.from_params([config.nominal_plant()]), smc, 0.8)[0]
    for k in studies.METRIC_KEYS:
        assert_same(rows[0.8, "smc"][k], alone[k], k)

    labels: list[str] = []
    again = studies.boundary_layer_study(config, widths=(0.2, 0.4, 0.8), out_dir=tmp_path, resume=True,
                                         progress=lambda d, t, lab: labels.append(lab))
    assert sum("(on disk)" in lab for lab in labels) == 4 and len(labels) == 6  # only Φ = 0.4 computed
    assert [r for r in again["rows"] if r["value"] != 0.4] == doc["rows"]


@pytest.mark.slow  # syntheses of the fuzzy SMC and PD at three spacings
def test_mf_density_study(tmp_path: Path) -> None:
    doc = studies.mf_density_study(tiny(n_terms=5), spacings=(1.0, 2.0), with_fpd=False, out_dir=tmp_path / "a")
    assert doc["parameter"] == "mf_spacing" and [r["controller"] for r in doc["rows"]] == ["fsmc", "fsmc"]
    # Certified anew (eq. (12)); 1e-9: the synthesis's rescaling factor (1 + 1e-9).
    assert all(r["certificate_verdict"] == "holds" and r["certificate_min_margin"] >= 0 for r in doc["rows"])
    uniform, dense = doc["rows"]
    # A different partition is a different law: the runs differ well beyond rounding.
    assert abs(dense["voltage_tv_per_s"] - uniform["voltage_tv_per_s"]) > 1e-3 * uniform["voltage_tv_per_s"]
    # 5 terms: a 3-term law's ratio to the SMC vanishes at s̄ → 0, so no output scale proves the margin
    # (SynthesisError; the synthesis once returned ~1e9 N·m laws "holding" there).
    with_fpd = studies.mf_density_study(tiny(n_terms=5), spacings=(1.5,), out_dir=tmp_path / "b")
    assert [(r["value"], r["controller"]) for r in with_fpd["rows"]] == [(1.5, "fsmc"), (1.5, "fpd")]
    fpd = design_controllers(tiny(n_terms=5).uncertainty(), dataclasses.replace(tiny(n_terms=5).design_spec(),
                             spacing=1.5), only=("fpd",)).syntheses["fpd"].certificate  # eq. (14)
    assert (with_fpd["rows"][1]["certificate_verdict"], with_fpd["rows"][1]["certificate_min_margin"]) == (
        fpd.verdict, fpd.certified_lower_bound)  # the proven margin (issue 11)


def test_sweep_rejects_bad_values(tmp_path: Path) -> None:
    for widths in ((), (0.2, -0.1), (0.2, 0.2), (float("nan"),)):
        with pytest.raises(ValueError, match="widths"):
            studies.boundary_layer_study(tiny(), widths=widths, out_dir=tmp_path)


# ------------------------------------------------------------------------------------------ complexity
def test_complexity_study(tmp_path: Path) -> None:
    config = tiny()
    doc = studies.complexity_study(config, out_dir=tmp_path, n_terms=5, repeats=1, batch=50, sampled_batch=20)
    assert doc["parameter"] == "complexity" and json.loads((tmp_path / "study.json").read_text()) == doc
    fpid, pid3 = doc["rows"]
    assert (fpid["controller"], fpid["inputs"], fpid["rules"]) == ("fpid", 2, 25)  # 5 × 5
    assert (pid3["controller"], pid3["inputs"], pid3["rules"]) == ("fuzzy_pid3", 3, 125)  # 5 × 5 × 5
    for row in (fpid, pid3):  # measured durations are reported, never compared
        assert all(np.isfinite(row[k]) and row[k] > 0 for k in ("eval_one_s", "eval_batch_s", "eval_sampled_s"))
    assert write_study_figure(tmp_path, doc).stat().st_size > 10_000
    spec = dataclasses.replace(config.design_spec(), n_terms=5)
    ctrl = design_controllers(config.uncertainty(), spec, only=("fpid",)).controllers["fpid"]
    alone = direct_metrics(config, PlantBatch.from_params([config.nominal_plant()]), ctrl, spec.boundary_layer)[0]
    for k in studies.METRIC_KEYS:
        assert_same(fpid[k], alone[k], k)


# ------------------------------------------------------------------------------------------ command line
def assert_one_line_error(code: int, out: str, err: str, *fragments: str) -> None:
    assert code == 2 and out == ""
    assert err.startswith("stablefuzzy: error: ") and err.count("\n") == 1, err
    for fragment in fragments:
        assert fragment in err, err


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["robustness", "--samples", "-3"], "'--samples'"),
        (["robustness", "--chunk-size", "0"], "'--chunk-size'"),
        (["robustness", "--seed", "-1"], "'--seed'"),
        (["robustness", "--controllers", "pid,foo"], "'--controllers'"),
        (["boundary-layer", "--widths", "0.1,,0.4"], "'--widths'"),
        (["boundary-layer", "--widths", "0.1,-0.2"], "'--widths'"),
        (["mf-density", "--spacings", "1,x"], "'--spacings'"),
        (["complexity", "--n-terms", "4"], "'--n-terms'"),
    ],
)
def test_cli_bad_values_are_one_line_errors(args: list[str], fragment: str) -> None:
    assert_one_line_error(*cli("study", *args), fragment)


def test_cli_robustness_run_and_resume_mismatch(tmp_path: Path) -> None:
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_TOML, encoding="utf-8")
    out = tmp_path / "rob"
    code, stdout, _ = cli("study", "robustness", "--samples", "6", "--seed", "3", "--chunk-size", "3",
                          "--controllers", "pid", "--config", cfg, "--out", out)
    assert code == 0 and "pid" in stdout and "study.json" in stdout
    doc = json.loads((out / "study.json").read_text())
    assert (doc["samples"], doc["seed"], doc["controllers"]) == (6, 3, ["pid"])
    # The CLI reads the file into the same configuration as tiny(): the library gives the same numbers.
    lib = studies.robustness_study(tiny(), samples=6, seed=3, chunk_size=3, controllers=("pid",),
                                   out_dir=tmp_path / "lib")
    assert lib["percentiles"] == doc["percentiles"]
    code, out_text, err = cli("study", "robustness", "--samples", "6", "--seed", "4", "--chunk-size", "3",
                              "--controllers", "pid", "--config", cfg, "--out", out, "--resume")
    assert_one_line_error(code, out_text, err, "seed = 3, not 4")


def test_cli_boundary_layer_table(tmp_path: Path) -> None:
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_TOML, encoding="utf-8")
    code, stdout, _ = cli("study", "boundary-layer", "--widths", "0.4", "--config", cfg, "--out", tmp_path / "bl")
    assert code == 0
    doc = json.loads((tmp_path / "bl" / "study.json").read_text())
    rms = {r["controller"]: r["rms_error_deg"] for r in doc["rows"]}
    assert set(rms) == {"smc", "fsmc"} and f"{rms['smc']:.3g}" in stdout  # the table shows the study's numbers
