"""The study pipeline: quick study end to end, caching, config validation."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.slow   # Snakemake runs of whole studies

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
FIGURES = ["fig04_couette_profiles", "fig05_couette_density", "fig06_couette_cpu_time",
           "fig08_cavity_wcsph_ghia", "fig09_cavity_isph_ghia", "fig10_cavity_density",
           "fig11_cavity_cpu_time", "cavity_flow", "cavity_steady"]


def snakemake(workdir, *args, configfile=ROOT / "workflow" / "quick.yaml"):
    # targets first: --configfile takes every following word as a file
    return subprocess.run([*SNAKEMAKE, "-d", str(workdir), *args, "--configfile",
                           str(configfile)], capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    work = tmp_path_factory.mktemp("quick")
    r = snakemake(work, "--cores", "2")
    assert r.returncode == 0, r.stderr[-3000:]
    return work


def test_quick_study_produces_every_figure_and_summary(quick_study):
    import pandas as pd
    out = quick_study / "results" / "quick"
    for name in FIGURES:
        assert (out / "figures" / f"{name}.png").stat().st_size > 10000, name
    df = pd.read_csv(out / "summary.csv")
    assert len(df) == 8 and set(df["status"]) == {"completed"}
    assert df[["scene", "method", "n_particles", "dt", "n_steps", "cpu_time_s",
               "density_rms_final"]].notna().all().all()
    assert df.loc[df.scene == "couette", "max_error"].notna().all()
    cavity = df.loc[df.scene == "cavity", ["ghia_u_rms", "ghia_v_rms", "vortex_x"]]
    assert cavity.notna().all().all()


def test_second_invocation_runs_nothing(quick_study):
    r = snakemake(quick_study, "--cores", "2", "-n")
    assert r.returncode == 0 and "Nothing to be done" in r.stdout + r.stderr


def test_changing_one_method_parameter_reruns_only_that_method(quick_study, tmp_path):
    cfg = yaml.safe_load((ROOT / "workflow" / "quick.yaml").read_text())
    cfg["params"] = {"isph": {"grid_factor": 0.25}}
    path = tmp_path / "changed.yaml"
    path.write_text(yaml.safe_dump(cfg))
    r = snakemake(quick_study, "--cores", "1", "-n", "--printshellcmds", configfile=path)
    assert r.returncode == 0, r.stderr[-2000:]
    text = r.stdout + r.stderr
    cmds = [line for line in text.splitlines() if "sphstudy run --quiet" in line]
    # the 4 ISPH runs of the study and the 4 on the other Poisson solver that Figs. 6 and 11
    # draw (campaign solvers); no WCSPH run
    assert len(cmds) == 8 and all("--method isph" in c for c in cmds), cmds
    assert sum("poisson_solver=sor" in c for c in cmds) == 4, cmds
    assert "rule summary" in text and "rule figures" in text


BAD = {
    "unknown scene": ({"sweep": {"scenes": ["dambreak"]}}, "scenes"),
    "unknown method": ({"sweep": {"methods": ["mps"]}}, "methods"),
    "n not a square": ({"sweep": {"n": [300]}}, "sweep.n"),
    "negative t_end": ({"scenes": {"couette": {"t_end": -1, "t_out": [0.01]}}}, "t_end"),
    "dt not positive": ({"dt": 0}, "dt"),
    "misspelled key": ({"dt_mod": "paper"}, "dt_mod"),
    "wrong type": ({"threads": "two"}, "threads"),
    "empty sweep": ({"sweep": {"n": []}}, "n"),
    "unknown dt mode": ({"dt_mode": "adaptive"}, "dt_mode"),
    "threads below 1": ({"threads": 0}, "threads"),
    "output beyond t_end": ({"scenes": {"couette": {"t_end": 0.05, "t_out": [0.1]}}}, "t_out"),
    "unknown Poisson solver": ({"poisson_solver": "multigrid"}, "poisson_solver"),
    "campaign: unknown variant": ({"campaigns": {"variants": {"grids": [
        {"scene": "cavity", "method": "isph", "n": 400, "variant": "nope"}]}}}, "variant"),
    "campaign: bad parameter value": ({"campaigns": {"stability": {"grids": [
        {"scene": "cavity", "method": "wcsph", "n": 256, "dt_factor": [1, -2]}]}}},
        "campaigns.stability.grids[0].dt_factor"),
    "variant: unknown parameter": ({"variants": {"x": {"shiftng": 2}}}, "variants.x.shiftng"),
    "reference grid too fine": ({"reference": {"cells": 4096}},
                                "reference.cells: cells (grid cells per side) must be 8 to 2048"),
    "reference grid too coarse": ({"reference": {"cells": 4}}, "reference.cells"),
    "too many particles": ({"sweep": {"n": [400000000]}}, "sweep.n: n must be <= 1e+07"),
    "campaign: n not a square": ({"campaigns": {"stability": {"grids": [
        {"scene": "cavity", "method": "isph", "n": [401]}]}}},
        "campaigns.stability.grids[0].n: n must be a perfect square"),
    "campaign: two runs, one name": ({"campaigns": {"time_vs_error": {"grids": [
        {"scene": "cavity", "method": "isph", "n": [256], "dt_mode": "cfl"},
        {"scene": "cavity", "method": "isph", "n": [256], "dt_mode": "paper"}]}}},
        "a second, different run named cavity_isph_N256"),
}


def test_campaign_n_is_checked_like_the_command_line_and_named_as_an_int():
    """The config and the campaigns check n with params.particle_side, as `sphstudy run` does;
    a campaign's 400.0 or "1600" names the same run file as 400 or 1600."""
    from sphstudy.study.campaigns import campaign_runs
    cfg = _merge(yaml.safe_load((ROOT / "config.yaml").read_text()),
                 yaml.safe_load((ROOT / "workflow" / "quick.yaml").read_text()))
    cfg["campaigns"] = {"stability": {"grids": [
        {"scene": "cavity", "method": "isph", "n": [400.0, "1600"], "t_end": 0.01}]}}
    runs = campaign_runs(cfg, "stability")
    assert sorted(runs) == ["cavity_isph_N1600", "cavity_isph_N400"]
    assert sorted(run[2] for run in runs.values()) == [400, 1600]


def _merge(base, change):
    out = dict(base)
    for k, v in change.items():
        out[k] = _merge(base.get(k, {}), v) if isinstance(v, dict) and k != "scenes" else v
    return out


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_stops_before_any_job(case, tmp_path):
    change, key = BAD[case]
    cfg = _merge(yaml.safe_load((ROOT / "workflow" / "quick.yaml").read_text()), change)
    if "scenes" in change:
        cfg["scenes"] = {**yaml.safe_load((ROOT / "workflow" / "quick.yaml").read_text())["scenes"],
                         **change["scenes"]}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    r = snakemake(tmp_path, "--cores", "1", configfile=path)
    text = r.stdout + r.stderr
    assert r.returncode != 0, case
    assert key in text, (case, text[-1500:])
    assert "Traceback" not in text
    assert not (tmp_path / "results").exists()


def test_slurm_profile_dry_run_parses(tmp_path):
    r = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "-n", "--profile",
                        str(ROOT / "workflow" / "profiles" / "slurm")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    # every simulate job carries the resources config.yaml gives it (not the profile's
    # default-resources, runtime=60 and mem_mb=1000, which a rule without them would get)
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    want = {"mem_mb": str(cfg["resources"]["mem_mb"]),
            "runtime": str(cfg["resources"]["runtime_min"]),
            "cpus_per_task": str(cfg["threads"])}
    jobs = [job for job in (r.stdout + r.stderr).split("rule ")[1:]
            if job.startswith("simulate:")]
    assert jobs, r.stdout[-2000:]
    for job in jobs:
        line = next(ln for ln in job.splitlines() if ln.strip().startswith("resources:"))
        got = dict(kv.split("=", 1) for kv in line.split(":", 1)[1].replace(" ", "").split(","))
        assert {k: got.get(k) for k in want} == want, line


def test_campaigns_record_divergence_and_reuse_identical_runs(quick_study):
    import pandas as pd
    targets = ["stability", "time_vs_error", "variants", "convergence", "poiseuille",
               "gauge"]
    r = snakemake(quick_study, *targets, "--cores", "2", "-n", "--quiet", "rules")
    assert r.returncode == 0, r.stderr[-2000:]
    # stability 8 runs; time_vs_error reuses the study's runs, 2 new (isph_shift at N=256,
    # 400); variants: 0 new (paper = the study's run, isph_shift time_vs_error's);
    # convergence: 0 new (time_vs_error's);
    # poiseuille 4 (a scene outside the sweep); gauge 1 (p_b = 0 is the study's run)
    counts = dict(line.split()[:2] for line in r.stdout.splitlines()
                  if line.split()[:1] in (["campaign_run"], ["simulate"]))
    assert counts == {"campaign_run": "15"}, r.stdout
    r = snakemake(quick_study, *targets, "--cores", "2")
    assert r.returncode == 0, r.stderr[-3000:]
    out = quick_study / "results" / "quick"
    df = pd.read_csv(out / "stability.csv")
    assert len(df) == 8
    bad = df[df["name"] == "cavity_wcsph_N256_dt_factor12"].iloc[0]
    assert bad["status"].startswith("diverged: ") and "at t=" in bad["status"]
    assert bad["diverged"] and 0 < bad["t_diverged"] < 0.3
    assert pd.isna(bad["density_rms_final"])                   # no number from garbage
    ok = df[~df["diverged"]]
    assert len(ok) == 7 and np.isfinite(ok[["density_rms_final", "ghia_u_rms",
                                            "ghia_v_rms"]].to_numpy(float)).all()
    tve = pd.read_csv(out / "benchmarks" / "time_vs_error.csv")
    paper = tve["variant"] == "paper"
    assert len(tve) == 10 and tve.loc[paper, "file"].str.contains("/runs/").all()
    assert (tve.loc[~paper, "file"].str.contains("/time_vs_error/").all()
            and set(tve.loc[~paper, "variant"]) == {"isph_shift"})
    for name in ("stability_map", "time_vs_error", "variants_ghia", "convergence",
                 "poiseuille_convergence", "pressure_gauge"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10000, name
    assert len(pd.read_csv(out / "convergence.csv")) == 2
    pois = pd.read_csv(out / "poiseuille.csv")
    assert len(pois) == 4 and set(pois["variant"]) == {"paper", "viscous_consistent"}
    assert np.isfinite(pois["max_error"].to_numpy(float)).all()
    gauge = pd.read_csv(out / "gauge.csv")
    assert sorted(gauge["background_pressure"]) == [0, 1]
    assert gauge.loc[gauge["background_pressure"] == 0, "file"].str.contains("/runs/").all()
    assert np.isfinite(gauge[["ghia_u_rms", "density_rms_final"]].to_numpy(float)).all()
    # a deleted run file is redone by its target (Snakemake by itself ignores deleted inputs
    # of an up-to-date table: snakemake/snakemake#1978)
    sorted((out / "stability").glob("*.nc"))[0].unlink()
    sorted((out / "runs").rglob("*.nc"))[0].unlink()
    for target, rule in (("stability", "campaign_run"), ("all", "simulate")):
        r = snakemake(quick_study, target, "--cores", "2", "-n", "--quiet", "rules")
        assert r.returncode == 0, r.stderr[-2000:]
        counts = dict(line.split()[:2] for line in r.stdout.splitlines()
                      if len(line.split()) == 2)
        assert counts.get(rule) == "1", (target, r.stdout)
