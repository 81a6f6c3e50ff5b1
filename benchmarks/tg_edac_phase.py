"""EDAC's late Taylor-Green pressure noise, instant by instant in both codes: the box's
longest modes ring acoustically (|k| = 1: wavelength L, period L / c = 0.1), so a pressure
error read at one instant depends on the phase it catches. One realisation of the perturbed
lattice, the same particles in both codes (PySPH's EDAC with sphstudy's kernel and h, as
``peer_taylor_green``, started from them by its ``--init``;
ours ``edac_tvf``), scored at every PySPH output (every 100 steps, 1/11) after ``--from``:
the pressure error ``tg_l1_p`` and the noise's rms Fourier amplitude in the shells
|k| = 1, 2, 3 (``k1``, ``k2``, ``k3``; ``diagnostics.taylor_green_noise_spectrum``), ours
from snapshots at the same instants.

    python benchmarks/tg_edac_phase.py [--perturb 3e-6] [--seed 3] [--from 4]

Writes results/benchmarks/tg_edac_phase.csv: one row per code and instant.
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
                                        taylor_green_noise_spectrum)
from sphstudy.runner.io import atomic  # noqa: E402

NU = 0.01   # Re = 100, U = L = 1


def shells(pos, p, t, kmax=3):
    """{k1, k2, k3}: the rms Fourier amplitude of the pressure noise
    (``diagnostics.taylor_green_noise_spectrum``) over the integer wavevectors with |k|
    within 1/2 of 1, 2, 3."""
    kr, coef = taylor_green_noise_spectrum(pos, p, t, NU, k_max=kmax + 1)
    return {f"k{s}": float(np.sqrt(np.sum(coef[np.abs(kr - s) < 0.5] ** 2)))
            for s in range(1, kmax + 1)}


def row(code, pos, vel, p, t):
    return {"code": code, "t": t, "tg_l1_p": taylor_green_metrics(pos, vel, p, t, NU)["tg_l1_p"],
            **shells(pos, p, t)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--perturb", type=float, default=3e-6, help="lattice perturbation, dx")
    ap.add_argument("--seed", type=int, default=3,
                    help="the jitter's seed (both codes start from its particles)")
    ap.add_argument("--from", dest="start", type=float, default=4.0,
                    help="score the outputs from this time to t = 5")
    args = ap.parse_args()
    if not 0 < args.perturb < 0.5 or not 0 <= args.start < 5:
        ap.error("--perturb must be in (0, 0.5) dx and --from in [0, 5)")
    out = ROOT / "results" / "benchmarks" / "peer_tg_edac_phase_output"
    py = ensure_pysph()
    run_pysph(py, "edac", "wendland", 50, 5.0, 1, out, args.perturb, args.seed)
    files = {int(Path(f).stem.rpartition("_")[2]): f for f in glob.glob(f"{out}/*_*.npz")
             if Path(f).stem.rpartition("_")[2].isdigit()}
    rows, times = [], []
    for step in sorted(files):
        if step / 1100 < args.start - 1e-9:
            continue
        npz = out / "scored.npz"
        subprocess.run([str(py), "-c", EXPORT, str(npz), files[step]], check=True)
        d = np.load(npz)
        t = float(d["t"])
        times.append(min(t, 5.0))
        rows.append(row("PySPH 1.0b2 WendlandQuintic h=2dx", np.column_stack([d["x"], d["y"]]),
                        np.column_stack([d["u"], d["v"]]), d["p"], t))
    ds = sphstudy.run("taylor_green", "edac", 2500, t_end=5.0, n_samples=50, threads=1,
                      edac_tvf=True, jitter=args.perturb, seed=args.seed, snapshots=True,
                      t_out=",".join(f"{t:.12g}" for t in times))
    for i, t in enumerate(ds["t_out"].values):
        rows.append(row("sphstudy edac edac_tvf=True",
                        np.column_stack([ds["x_out"].values[i], ds["y_out"].values[i]]),
                        np.column_stack([ds["u_out"].values[i], ds["v_out"].values[i]]),
                        ds["p_out"].values[i], float(t)))
    df = pd.DataFrame(rows).assign(perturb=args.perturb)
    with atomic(ROOT / "results" / "benchmarks" / "tg_edac_phase.csv") as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    df["t"] = df["t"].round(6)
    print(df.pivot_table(index="t", columns="code", values=["tg_l1_p", "k1"]).to_string())
    rms = df.groupby("code")[["k1", "k2", "k3"]].apply(lambda g: np.sqrt((g ** 2).mean()))
    print(rms.to_string(), df.groupby("code")["tg_l1_p"].mean().to_string(), sep="\n")


if __name__ == "__main__":
    main()
