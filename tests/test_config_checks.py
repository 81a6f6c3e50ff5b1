"""Config checks of the workflow beyond single keys: every study and campaign run resolved
as `sphstudy run` resolves it, keys the rules read, sweeps without a scene or method, the
PySPH line of the variants figure. Dry runs only (snakemake -n)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytestmark = pytest.mark.slow   # each a Snakemake dry run

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
PEER = ROOT / "results" / "benchmarks" / "peer.csv"


def dry_run(workdir, change=None, config=None, targets=()):
    """`snakemake -n -p` in workdir: config.yaml with ``change`` merged in by --configfile
    (as a user would write it), or ``config`` as the whole config.yaml (to drop keys)."""
    snakefile = ROOT / "Snakefile"
    args = []
    if config is not None:
        wf = workdir / "wf"
        wf.mkdir()
        shutil.copy(snakefile, wf / "Snakefile")
        os.symlink(ROOT / "workflow", wf / "workflow")
        (wf / "config.yaml").write_text(yaml.safe_dump(config))
        snakefile = wf / "Snakefile"
    if change is not None:
        (workdir / "change.yaml").write_text(yaml.safe_dump(change))
        args = ["--configfile", str(workdir / "change.yaml")]
    r = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(snakefile), "-d",
                        str(workdir), "-n", "-p", *targets, *args],
                       capture_output=True, text=True, timeout=300)
    return r.returncode, r.stdout + r.stderr


def without(path):
    """config.yaml without the key at path (dotted)."""
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    *parents, last = path.split(".")
    d = cfg
    for key in parents:
        d = d[key]
    del d[last]
    return cfg


GRID = {"scene": "cavity", "method": "isph", "n": 400}
BAD = {
    # the parameters together, as the run will resolve them
    "variant t_end before the scene's t_out": (
        {"variants": {"isph_best": {"t_end": 5}}},
        "campaigns.time_vs_error.grids[4] (variants.isph_best): t_out must not exceed t_end = 5"),
    "ab3 with summation density in params": (
        {"params": {"wcsph": {"integrator": "ab3", "density": "summation"}}},
        "params.wcsph (the couette wcsph N = 400 run): integrator=ab3 needs density=continuity"),
    "ab3 with summation density in a variant": (
        {"variants": {"wcsph_shift": {"integrator": "ab3"}}},
        "campaigns.time_vs_error.grids[5] (variants.wcsph_shift): integrator=ab3 needs"),
    "empty t_out": ({"scenes": {"couette": {"t_out": []}}},
                    "scenes.couette.t_out: [] should be non-empty"),
    "t_out beyond t_end of a campaign-only scene": (
        {"scenes": {"poiseuille": {"t_end": 0.01}}}, "scenes.poiseuille.t_out"),
    # threads: Snakemake's --threads (the top-level key) overrides any --set threads
    "threads in params": ({"params": {"all": {"threads": 2}}}, "params.all.threads"),
    "threads in a variant": ({"variants": {"isph_best": {"threads": 2}}},
                             "variants.isph_best.threads: not settable here, the top-level "
                             "threads key sets it"),
    "threads in a campaign grid": (
        {"campaigns": {"stability": {"grids": [{**GRID, "threads": [1, 2]}]}}},
        "campaigns.stability.grids[0].threads: not settable here, the top-level threads"),
}
BAD_WHOLE = {   # keys a --configfile cannot remove
    "resources without its keys": (dict(CONFIG, resources={}),
                                   "resources: 'runtime_min' is a required property"),
    "a campaign's scene without times": (
        without("scenes.poiseuille"), "campaigns.poiseuille.grids[0].scene: no times for "
                                      "'poiseuille': add scenes.poiseuille (t_end, t_out)"),
}


@pytest.mark.parametrize("case", sorted(BAD) + sorted(BAD_WHOLE))
def test_conflicting_config_stops_with_one_line_naming_it(case, tmp_path):
    change, message = BAD.get(case, (None, None))
    config, message = BAD_WHOLE.get(case, (None, message))
    rc, text = dry_run(tmp_path, change, config)
    assert rc != 0, case
    assert f"sphstudy config error: {message}" in text, (case, text[-1500:])
    assert "Traceback" not in text and "Exception" not in text
    assert text.count("sphstudy config error") == 1 and not (tmp_path / "results").exists()


def test_couette_only_study_needs_no_cavity_reference(tmp_path):
    cfg = without("scenes.cavity")
    cfg["sweep"]["scenes"] = ["couette"]
    del cfg["campaigns"]
    rc, text = dry_run(tmp_path, config=cfg)
    assert rc == 0, text[-2000:]
    assert "rule reference" not in text and "cavity" not in text
    assert "fig04_couette_profiles.png" in text


def test_couette_only_study_makes_the_reference_for_a_cavity_campaign(tmp_path):
    rc, text = dry_run(tmp_path, {"sweep": {"scenes": ["couette"]}}, targets=["all", "variants"])
    assert rc == 0, text[-2000:]
    summary = text[text.index("rule summary:"):].split("\n\n")[0]
    table = text[text.index("rule variants_table:"):].split("\n\n")[0]
    assert "cavity_fd.nc" not in summary and "cavity_fd.nc" in table


@pytest.mark.parametrize("sweep, absent", [({"methods": ["isph"]}, "fig08_cavity_wcsph_ghia"),
                                           ({"scenes": ["cavity"]}, "fig04_couette_profiles")])
def test_figures_are_those_the_sweep_can_draw(sweep, absent, tmp_path):
    rc, text = dry_run(tmp_path, {"sweep": sweep})
    assert rc == 0, text[-2000:]
    assert absent not in text and "rule figures" in text and "cavity_steady.png" in text


def test_quick_variants_mean_what_they_say():
    """--configfile merges into config.yaml key by key: a variant of config.yaml's name in
    quick.yaml would silently keep config.yaml's other keys of that variant."""
    quick = yaml.safe_load((ROOT / "workflow" / "quick.yaml").read_text())
    assert "variants" not in quick      # its comment: the quick study uses config.yaml's
    for name, keys in (quick.get("variants") or {}).items():
        assert name not in CONFIG["variants"] or keys == CONFIG["variants"][name], name


def test_variants_figure_takes_pysph_from_peer_csv(tmp_path):
    from sphstudy.study import plots
    df = pd.DataFrame(columns=["name", "scene", "Re", "n_particles", "method", "variant",
                               "ghia_u_rms", "ghia_v_rms", "density_rms_final"])
    lines = lambda fig: [ln.get_label() for ln in fig.axes[2].get_lines()]   # noqa: E731
    peer = pd.read_csv(PEER)
    pysph = peer[peer["code"].str.startswith("PySPH")]
    assert len(pysph) == 1
    u, v = float(pysph["ghia_u_rms"].iloc[0]), float(pysph["ghia_v_rms"].iloc[0])
    assert f"{u:.3f}" != f"{v:.3f}"     # else a u/v swap would go unseen
    assert lines(plots.variants_ghia(df, {}, peer)) == [
        f"PySPH TVF u ({u:.3f})", f"PySPH TVF v ({v:.3f})"]
    assert lines(plots.variants_ghia(df, {})) == []
    (tmp_path / "results" / "benchmarks").mkdir(parents=True)
    shutil.copy(PEER, tmp_path / "results" / "benchmarks")
    rc, text = dry_run(tmp_path, targets=["variants"])
    assert rc == 0, text[-2000:]
    table = text[text.index("rule variants_table:"):].split("\n\n")[0]
    assert "results/benchmarks/peer.csv" in table


def test_output_times_reach_the_runs_with_every_digit():
    """The study's and the campaigns' t_out reach `sphstudy run` exactly: short where that
    is exact (the default's command lines), every digit where not (0.1000001 was sent as
    0.1)."""
    from sphstudy.study.campaigns import study_params, times_arg
    assert times_arg([5.0, 10, 0.25]) == "5,10,0.25"
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    cfg["scenes"]["couette"]["t_out"] = [0.1000001, 0.25]
    assert study_params(cfg, "couette", "wcsph")["t_out"] == "0.1000001,0.25"
