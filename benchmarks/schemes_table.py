"""The schemes side by side: every method and its best option set on the same checks.

    python benchmarks/schemes_table.py [--out results/benchmarks/schemes.csv] [--skip-long]
                                       [--only CONFIG ...] [--checks CHECK ...] [--append]

For each configuration (method + option set, ``CONFIGS``), one thread:
- Couette, N = 1600, t = 0.25: max error (6.7) against the exact series;
- cavity Re = 100, N = 1600, t = 10: rms against Ghia et al. (1982);
- cavity Re = 1000, N = 3600, t = 55: rms against Ghia and against the spectral solution of
  Botella & Peyret (1998), node density RMS (5.3), CPU seconds (``--skip-long`` leaves out
  the paper-dt WCSPH run: 1.7e6 steps; the study's own run is in results/summary.csv);
- Taylor-Green, nx = 50, Re = 100, t = 5: the peer PySPH's metrics (``tg_*``), CPU seconds.
One row per configuration and check; the CPU seconds exclude numba's compiling.
"""
import argparse
import os
import time

import pandas as pd

import sphstudy
from sphstudy.runner.io import atomic

CONSISTENT = {"viscous": "morris", "viscous_normalise": True}
CONFIGS = {
    "wcsph_paper": ("wcsph", {}),
    "wcsph_shift": ("wcsph", {"dt_mode": "cfl", "shifting": 2, "density": "summation",
                              **CONSISTENT}),
    "isph_paper": ("isph", {}),
    "isph_best": ("isph", {"isph_gradient": "grid", "shifting": 2, "h_factor": 1.5,
                           **CONSISTENT}),
    # delta+-SPH (Sun et al. 2017) as WCSPH's option set: delta-SPH density diffusion and
    # particle shifting on the continuity density (their diffusion has Antuono et al.'s
    # renormalised density gradient, and their shift its own coefficient: not here)
    "delta_plus": ("wcsph", {"dt_mode": "cfl", "delta": 0.1, "shifting": 2, **CONSISTENT}),
    "edac": ("edac", {}),
    "edac_shift": ("edac", {"shifting": 2, **CONSISTENT}),
    "edac_tvf": ("edac", {"edac_tvf": True}),
    "tvf": ("tvf", {}),
    "tvf_consistent": ("tvf", {"viscous_normalise": True}),
    "isph_pps": ("isph_pps", {}),
    "isph_pps_consistent": ("isph_pps", {"pps_laplacian": "consistent"}),
    "iisph": ("iisph", {}),
    "iisph_shift": ("iisph", {"shifting": 2}),
    # the schemes above whose best form had the paper's viscous operator, with the
    # consistent one (the Couette target is set for it)
    "edac_tvf_consistent": ("edac", {"edac_tvf": True, "viscous_normalise": True}),
    "isph_pps_best": ("isph_pps", {"pps_laplacian": "consistent", "shifting": 2,
                                   **CONSISTENT}),
    "iisph_best": ("iisph", {"shifting": 2, **CONSISTENT}),
}
CHECKS = {
    "couette": ("couette", 1600, {}, ("max_error",)),
    "cavity_re100": ("cavity", 1600, {"Re": 100, "t_end": 10},
                     ("ghia_u_rms", "ghia_v_rms")),
    "cavity_re1000": ("cavity", 3600, {}, ("ghia_u_rms", "ghia_v_rms", "botella_u_rms",
                                           "botella_v_rms")),
    "taylor_green": ("taylor_green", 2500, {}, ("tg_l1_u", "tg_l1_p", "tg_linf",
                                                "tg_decay_rate_error")),
}


def main():
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("--out", default="results/benchmarks/schemes.csv")
    cli.add_argument("--skip-long", action="store_true")
    cli.add_argument("--only", nargs="*", choices=CONFIGS, metavar="CONFIG",
                     help=f"configuration names (default: all): {', '.join(CONFIGS)}")
    cli.add_argument("--checks", nargs="*", choices=CHECKS, metavar="CHECK",
                     help=f"checks to run (default: all): {', '.join(CHECKS)}")
    cli.add_argument("--append", action="store_true",
                     help="keep the rows of the other configurations and checks in --out")
    args = cli.parse_args()
    rows = []
    kept = pd.DataFrame()
    if args.append and os.path.exists(args.out):
        kept = pd.read_csv(args.out)
        kept = kept[~(kept["config"].isin(args.only or list(CONFIGS))
                      & kept["check"].isin(args.checks or list(CHECKS)))]
    for name, (method, params) in CONFIGS.items():
        if args.only and name not in args.only:
            continue
        for check, (scene, n, extra, keys) in CHECKS.items():
            if args.checks and check not in args.checks:
                continue
            if (args.skip_long and method == "wcsph" and scene == "cavity" and n == 3600
                    and params.get("dt_mode", "paper") == "paper"):
                continue
            prm = {**params, **extra}
            if scene == "couette" and "h_factor" in prm:   # the Couette check at h = 2 dx
                prm.pop("h_factor")
            t0 = time.perf_counter()
            ds = sphstudy.run(scene, method, n, **prm)
            row = {"config": name, "method": method, "check": check, "scene": scene,
                   "n": n, "status": ds.attrs["status"], "dt": ds.attrs["dt"],
                   "n_steps": ds.attrs["n_steps"], "cpu_s": ds.attrs["cpu_time_s"],
                   "wall_s": time.perf_counter() - t0,
                   "density_rms_final": float(ds["density_rms"].values[-1])}
            row.update({k: ds.attrs.get(k, float("nan")) for k in keys})
            rows.append(row)
            print(row, flush=True)
            frame = pd.concat([kept, pd.DataFrame(rows)], ignore_index=True)
            with atomic(args.out) as tmp:
                frame.to_csv(tmp, index=False, float_format="%.6g")


if __name__ == "__main__":
    main()
