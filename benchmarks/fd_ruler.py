"""The finite-difference cavity reference as a whole-field ruler: the transient vorticity /
stream-function solver (``flows/fdcavity.py``) on 256^2 and 512^2 cells at Re = 1000 to
t = 55, each against the spectral solution of Botella & Peyret (1998) and the global values
(``flows/reference.global_values``), and the Richardson estimate of the 512^2 grid's own
error (second order: (f_512 - f_256) / 3 on the spectral table's points, and for each
global value).

    python benchmarks/fd_ruler.py [--cells 256 512] [--t-end 55] [--files A.nc B.nc]
                                  [--out CSV]

Runs ``sphstudy reference`` for each grid unless --files gives their files (512^2 takes
about an hour on one core). Writes results/benchmarks/fd_ruler.csv: a row per grid, then the
row ``richardson`` with the estimate of the finest grid's error.
"""
import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from sphstudy.flows import field
from sphstudy.flows.reference import botella, global_errors, global_values
from sphstudy.runner.io import atomic

ROOT = Path(__file__).resolve().parents[1]
MEASURES = field.MEASURES


def at_points(ds):
    """The final centrelines at the spectral table's interior points: (u, v)."""
    out = []
    for line, var, coord in (("u", "u_vertical", "y_line"), ("v", "v_horizontal", "x_line")):
        c, _, ok = botella(line)
        out.append(np.interp(c[ok], ds[coord].values, ds[var].values[-1]))
    return out


def row(ds):
    a = ds.attrs
    r = {"cells": int(a["grid"]) - 1, "t_end": float(a["t_end"]), "dt": float(a["dt"]),
         "wall_time_s": float(a["wall_time_s"]),
         "steady_indicator_final": float(a["steady_indicator_final"])}
    r.update({k: float(a[k]) for k in a if k.startswith("botella_")})
    r.update({k: float(a[k]) for k in MEASURES})
    r.update(global_errors(a["psi_min"], a["vortex_x"], a["vortex_y"],
                           a["field_kinetic_energy"]))
    r["vortex_omega_error"] = abs(a["vortex_omega"]) / global_values()["vorticity_centre"] - 1
    return r


def richardson(coarse, fine, order=2.0):
    """The estimate of the fine grid's error, |f_fine - f_coarse| / (2^order - 1): rms and
    max over the spectral points for u and v, and for each global value."""
    k = 2.0 ** order - 1.0
    r = {"cells": "richardson"}
    for line, fc, ff in zip("uv", at_points(coarse), at_points(fine)):
        d = np.abs(ff - fc) / k
        r[f"botella_{line}_rms"] = float(np.sqrt(np.mean(d ** 2)))
        r[f"botella_{line}_max"] = float(d.max())
    for m in MEASURES:
        r[m] = abs(fine.attrs[m] - coarse.attrs[m]) / k
    if "u_field" in coarse and "u_field" in fine:
        r["field_rms"] = field.field_error(fine["u_field"].values, fine["v_field"].values,
                                           coarse["u_field"].values,
                                           coarse["v_field"].values) / k
    return r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--t-end", type=float, default=55.0)
    ap.add_argument("--files", nargs="+", help="the grids' reference files, coarse to fine")
    ap.add_argument("--out", default=str(ROOT / "results/benchmarks/fd_ruler.csv"))
    args = ap.parse_args(argv)
    files = args.files
    if not files:
        files = []
        for m in args.cells:
            f = ROOT / f"results/benchmarks/fd_ruler_{m}.nc"
            subprocess.run([sys.executable, "-m", "sphstudy", "reference", "--cells", str(m),
                            "--re", "1000", "--t-end", f"{args.t_end:g}", "--out", str(f),
                            "--force"], check=True)
            files.append(f)
    refs = [xr.load_dataset(f) for f in files]
    refs.sort(key=lambda d: d.attrs["grid"])
    rows = [row(d) for d in refs]
    if len(refs) >= 2:
        rows.append(richardson(refs[-2], refs[-1]))
    df = pd.DataFrame(rows)
    with atomic(args.out) as tmp:
        df.to_csv(tmp, index=False)
    print(df.T.to_string())


if __name__ == "__main__":
    main()
