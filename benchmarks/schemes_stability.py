"""The largest stable time step of each scheme, as a multiple of its CFL step.

    python benchmarks/schemes_stability.py [--factors 1 1.5 2 3 4 6 8] [--only CONFIG ...]
                                           [--append]

Every configuration of ``schemes_table.CONFIGS`` on the cavity (Re = 1000, N = 1600, to
t = 10, 50 samples) at dt = dt_factor x its CFL step (``loop.Scales.cfl_time_step``:
min(cfl h / (U + signal speed), visc_cfl h^2 / nu)), the factors in increasing order until
the first run the guard stops (density, energy, a particle outside) or whose kinetic energy
exceeds 4 M U^2 / 2. Writes results/benchmarks/schemes_stability.csv: one row per run, and
per configuration the largest stable factor (``largest_stable``).
"""
import argparse
import os
import sys
from pathlib import Path

import pandas as pd

import sphstudy
from sphstudy.runner.io import atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))
from schemes_table import CONFIGS  # noqa: E402


def main():
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("--factors", type=float, nargs="+", default=[1, 1.5, 2, 3, 4, 6, 8])
    cli.add_argument("--only", nargs="*", choices=CONFIGS, metavar="CONFIG")
    cli.add_argument("--out", default="results/benchmarks/schemes_stability.csv")
    cli.add_argument("--append", action="store_true",
                     help="keep the rows of the other configurations in --out")
    args = cli.parse_args()
    rows = []
    kept = pd.DataFrame()
    if args.append and os.path.exists(args.out):
        kept = pd.read_csv(args.out)
        kept = kept[~kept["config"].isin(args.only or list(CONFIGS))]
    for name, (method, params) in CONFIGS.items():
        if args.only and name not in args.only:
            continue
        largest = 0.0
        for factor in sorted(args.factors):
            prm = {**params, "dt_mode": "cfl", "dt_factor": factor}
            ds = sphstudy.run("cavity", method, 1600, t_end=10, n_samples=50, **prm)
            stable = ds.attrs["status"] == "completed"
            rows.append({"config": name, "method": method, "dt_factor": factor,
                         "dt": ds.attrs["dt"], "status": ds.attrs["status"],
                         "cpu_s": ds.attrs["cpu_time_s"],
                         "ghia_u_rms": ds.attrs.get("ghia_u_rms", float("nan"))})
            print(rows[-1], flush=True)
            if not stable:
                break
            largest = factor
        for r in rows:
            if r["config"] == name:
                r["largest_stable"] = largest
        with atomic(args.out) as tmp:
            pd.concat([kept, pd.DataFrame(rows)], ignore_index=True).to_csv(
                tmp, index=False, float_format="%.6g")


if __name__ == "__main__":
    main()
