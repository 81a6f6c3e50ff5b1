"""The paper's further work: ISPH with the Poisson equation on the grid (``isph``) against
the particle Poisson solver (``isph_pps``), on the Couette flow (t = 0.25, against the exact
series; N <= 6400) and the cavity at Re = 100 (t = 10, against Ghia et al. 1982), N = 400
... 14400, at the paper's ISPH dt (the cavity's; Couette's is the CFL one), one thread, in
one sitting.

    python benchmarks/pps_vs_grid.py [--n 400 1600 3600 6400 14400] [--out CSV]

Each row: the error, CPU seconds per step split into neighbour search, pair and node sums,
and the Poisson phase (for isph_pps: its matrix assembly and solve apart), the last solve's
iterations, the matrix entries. Then the observed order of each method's error in dx,
fitted over the N where it still falls (results/benchmarks/pps_vs_grid_order.csv).
Writes results/benchmarks/pps_vs_grid.csv.
"""
import argparse

import numpy as np
import pandas as pd

import sphstudy
from sphstudy.runner.io import atomic

METHODS = {"isph": ("isph", {}), "isph_pps": ("isph_pps", {}),
           "isph_pps_consistent": ("isph_pps", {"pps_laplacian": "consistent"})}
# (scene, parameters, error, largest N): the Couette step count grows as N (its dt is the
# viscous limit, ~h^2), to 3e4 steps at N = 14400
CASES = {"couette": ("couette", {}, "max_error", 6400),
         "cavity_re100": ("cavity", {"Re": 100, "t_end": 10}, "ghia_u_rms", 14400)}


def observed_order(df):
    """The slope of log error against log dx for each (case, config), over the N from the
    smallest to where the error stops falling."""
    rows = []
    for (case, config), g in df.groupby(["case", "config"]):
        g = g.sort_values("n")
        err = g["error"].to_numpy()
        stop = next((k for k in range(1, len(err)) if err[k] >= err[k - 1]), len(err))
        if stop >= 2:
            dx = 1.0 / np.sqrt(g["n"].to_numpy()[:stop])
            order = float(np.polyfit(np.log(dx), np.log(err[:stop]), 1)[0])
        else:
            order = float("nan")
        rows.append({"case": case, "config": config, "order": order,
                     "n_fitted": int(g["n"].iloc[stop - 1]) if stop else 0})
    return pd.DataFrame(rows)


def main():
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("--n", type=int, nargs="+", default=[400, 1600, 3600, 6400, 14400])
    cli.add_argument("--out", default="results/benchmarks/pps_vs_grid.csv")
    args = cli.parse_args()
    rows = []
    for case, (scene, extra, key, n_max) in CASES.items():
        for n in (n for n in args.n if n <= n_max):
            for config, (method, params) in METHODS.items():
                ds = sphstudy.run(scene, method, n, **params, **extra)
                steps = max(ds.attrs["n_steps"], 1)
                row = {"case": case, "config": config, "n": n, "status": ds.attrs["status"],
                       "n_steps": steps, "error": ds.attrs.get(key, np.nan),
                       "error_kind": key, "ghia_v_rms": ds.attrs.get("ghia_v_rms", np.nan),
                       "cpu_s": ds.attrs["cpu_time_s"],
                       "ms_per_step": 1e3 * ds.attrs["cpu_time_s"] / steps,
                       "ms_neighbours": 1e3 * ds.attrs["cpu_neighbours_s"] / steps,
                       "ms_interactions": 1e3 * ds.attrs["cpu_interactions_s"] / steps,
                       "ms_poisson": 1e3 * ds.attrs["cpu_poisson_s"] / steps,
                       "ms_assembly": 1e3 * ds.attrs.get("pps_assembly_s", np.nan) / steps,
                       "ms_solve": 1e3 * ds.attrs.get("pps_solve_s", np.nan) / steps,
                       "iterations_last": int(ds["poisson_iterations"].values[-1]),
                       "matrix_nnz": ds.attrs.get("poisson_matrix_nnz", 0)}
                rows.append(row)
                print(row, flush=True)
                df = pd.DataFrame(rows)
                with atomic(args.out) as tmp:
                    df.to_csv(tmp, index=False, float_format="%.6g")
    order = observed_order(pd.DataFrame(rows))
    with atomic(args.out.replace(".csv", "_order.csv")) as tmp:
        order.to_csv(tmp, index=False, float_format="%.4g")
    print(order.to_string(index=False))


if __name__ == "__main__":
    main()
