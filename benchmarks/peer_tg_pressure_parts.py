"""EDAC's Taylor-Green pressure error in both codes, over time and in its two parts: the
amplitude error of the exact pressure mode (``tg_p_mode``) and the particle noise left
(``tg_l1_p_rest``), from the same particles in both codes (the lattice jittered by
``--perturb`` dx with ``--seed``, PySPH started from them by its ``--init``); and
that noise by wavenumber (the rms Fourier amplitude in the box's longest modes, |k| < 4, and
in the rest to |k| = 25).

    python benchmarks/peer_tg_pressure_parts.py [--perturb 3e-6] [--seed 3] [--times ...]

PySPH (its example's EDAC, sphstudy's kernel and h, as ``peer_taylor_green``) runs once
and writes every 100 steps; ours runs to each of those times (``edac_tvf``, the lattice
jittered by the amplitude with the seed), one thread each. Writes
results/benchmarks/peer_tg_pressure_parts.csv: one row per code and time.
"""
import argparse
import glob
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peer_pysph import ROOT, ensure_pysph  # noqa: E402
from peer_taylor_green import EXPORT, run_pysph  # noqa: E402

import sphstudy  # noqa: E402
from sphstudy.flows.diagnostics import (taylor_green_metrics,  # noqa: E402
                                        taylor_green_pressure_noise)
from sphstudy.runner.io import atomic  # noqa: E402

KEYS = ("tg_l1_u", "tg_l1_p", "tg_p_mode", "tg_l1_p_rest")


def noise(pos, p, t):
    """The noise's rms Fourier amplitude in the box's longest modes (|k| < 4) and in the
    shorter ones (4 <= |k| <= 25): ``diagnostics.taylor_green_pressure_noise``."""
    low, high = taylor_green_pressure_noise(pos, p, t, 0.01)
    return {"noise_k_below_4": low, "noise_k_4_to_25": high}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--perturb", type=float, default=3e-6, help="lattice perturbation, dx")
    ap.add_argument("--seed", type=int, default=3,
                    help="the jitter's seed (both codes start from its particles)")
    ap.add_argument("--times", nargs="+", type=float,
                    default=[1 / 11, 5 / 11, 1.0, 2.0, 3.0, 4.0, 5.0],
                    help="output times (multiples of PySPH's 100 steps of 1/1100)")
    args = ap.parse_args()
    if not 0 < args.perturb < 0.5:
        ap.error("--perturb must be in (0, 0.5) dx")
    tf = max(args.times)
    out = ROOT / "results" / "benchmarks" / "peer_tg_edac_parts_output"
    py = ensure_pysph()
    run_pysph(py, "edac", "wendland", 50, tf, 1, out, args.perturb, args.seed)
    files = {int(Path(f).stem.rpartition("_")[2]): f for f in glob.glob(f"{out}/*_*.npz")
             if Path(f).stem.rpartition("_")[2].isdigit()}
    rows = []
    for t in args.times:
        step = round(t * 1100)
        if step not in files:
            sys.exit(f"error: --times: PySPH wrote no output at t = {t:g} (step {step})")
        npz = out / "scored.npz"
        subprocess.run([str(py), "-c", EXPORT, str(npz), files[step]], check=True)
        d = np.load(npz)
        pos = np.column_stack([d["x"], d["y"]])
        m = taylor_green_metrics(pos, np.column_stack([d["u"], d["v"]]), d["p"], float(d["t"]),
                                 0.01)
        rows.append({"code": "PySPH 1.0b2 WendlandQuintic h=2dx", "t": float(d["t"]),
                     **{k: m[k] for k in KEYS},
                     **noise(pos, d["p"], float(d["t"]))})
        ds = sphstudy.run("taylor_green", "edac", 2500, t_end=float(d["t"]), n_samples=1,
                          threads=1, edac_tvf=True, jitter=args.perturb, seed=args.seed)
        pos = np.column_stack([ds["x"].values, ds["y"].values])
        rows.append({"code": "sphstudy edac edac_tvf=True", "t": float(ds.attrs["t_reached"]),
                     **{k: float(ds[k].values[-1]) for k in KEYS},
                     **noise(pos, ds["p"].values, float(ds.attrs["t_reached"]))})
        print(rows[-2], rows[-1], sep="\n", flush=True)
    df = pd.DataFrame(rows).assign(perturb=args.perturb)
    with atomic(ROOT / "results" / "benchmarks" / "peer_tg_pressure_parts.csv") as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    print(df.to_string(index=False))


if __name__ == "__main__":
    main()
