"""The best option set one change at a time: ISPH ``isph_best`` (config.yaml) on the cavity
at Re = 1000, N = 3600, to t = 55 at the paper's dt, with one of its options or one more
option changed, two round-off realisations each (``jitter`` 1e-6 dx, seeds 1 and 2), scored
as the study scores a run (``study.tables.summary_row``: the spectral table of Botella &
Peyret 1998 by the Shepard sum and by MLS, the vortex centre, psi_min and the kinetic
energy). The question it answers: does any single change bring the set below the rms 0.008
in u and v that the whole-field ruler asks for?

    python benchmarks/best_sweep.py [--jobs 2] [--keep DIR] [--only NAME ...]

Writes results/benchmarks/best_sweep.csv (a row per run; ``change`` names the change,
``base`` the set itself); with ``--only`` the named changes' rows replace theirs in it.
"""
import argparse
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd
import yaml

import sphstudy
from sphstudy.runner.io import atomic
from sphstudy.study.tables import summary_row

ROOT = Path(__file__).resolve().parents[1]
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())["variants"]["isph_best"]
CHANGES = {
    "base": {},
    "grid_factor 0.4": {"grid_factor": 0.4},
    "grid_factor 0.45": {"grid_factor": 0.45},
    "grid_factor 0.625": {"grid_factor": 0.625},
    "grid_factor 0.75": {"grid_factor": 0.75},
    "grid_factor 1": {"grid_factor": 1.0},
    "h_factor 1.3": {"h_factor": 1.3},
    "h_factor 1.4": {"h_factor": 1.4},
    "h_factor 1.6": {"h_factor": 1.6},
    "h_factor 1.7": {"h_factor": 1.7},
    "shifting 1": {"shifting": 1.0},
    "shifting 1.5": {"shifting": 1.5},
    "shifting 4": {"shifting": 4.0},
    "shift_correct": {"shift_correct": True},
    "corner lid": {"corner": "lid"},
    "dt_mode cfl": {"dt_mode": "cfl"},
    "dt half": {"dt": 0.001625},       # the paper's step at N = 3600, halved
    "shifting 2.5": {"shifting": 2.5},
    "shifting 3": {"shifting": 3.0},
    "isph_divergence grid": {"isph_divergence": "grid"},
}
SEEDS = (1, 2)
COLUMNS = ("status", "t_reached", "cpu_time_s", "botella_u_rms", "botella_v_rms",
           "botella_mls_u_rms", "botella_mls_v_rms", "vortex_distance", "psi_min_error",
           "ke_error")


def run_file(change, seed, folder):
    """The run file of (change, seed) in folder, run into it unless it is there."""
    path = Path(folder) / f"{change.replace(' ', '_')}_s{seed}.nc"
    if not path.exists():
        ds = sphstudy.run("cavity", "isph", 3600, Re=1000, threads=1, jitter=1e-6,
                          seed=seed, **{**BASE, **CHANGES[change]})
        with atomic(path) as tmp:
            ds.to_netcdf(tmp)
    return path


def one(job):
    """Run (change, seed) into folder, unless its file is there: its row."""
    change, seed, folder = job
    row = summary_row(str(run_file(change, seed, folder)))
    return {"change": change, "seed": seed, **{k: row.get(k) for k in COLUMNS}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", help="folder for the run files (default: a temporary one)")
    ap.add_argument("--only", nargs="+", choices=sorted(CHANGES), metavar="NAME")
    args = ap.parse_args()
    if not 1 <= args.jobs <= (os.cpu_count() or 1):
        ap.error(f"--jobs must be 1 to {os.cpu_count() or 1}")
    changes = args.only or list(CHANGES)
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or tmp
        Path(folder).mkdir(parents=True, exist_ok=True)
        jobs = [(c, s, folder) for c in changes for s in SEEDS]
        with ProcessPoolExecutor(args.jobs) as ex:
            rows = list(ex.map(one, jobs))
    df = pd.DataFrame(rows)
    csv = ROOT / "results" / "benchmarks" / "best_sweep.csv"
    if args.only and csv.exists():
        kept = pd.read_csv(csv)
        df = pd.concat([kept[~kept.change.isin(changes)], df], ignore_index=True)
        order = {c: k for k, c in enumerate(CHANGES)}
        df = df.sort_values("change", key=lambda c: c.map(order), kind="stable")
    with atomic(csv) as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    means = df.groupby("change", sort=False)[list(COLUMNS[3:])].mean()
    print(means.to_string(float_format=lambda v: f"{v:.4f}"))


if __name__ == "__main__":
    main()
