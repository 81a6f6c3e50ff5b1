"""EDAC's transport-velocity form on the Taylor-Green vortex (nx = 50, Re = 100): the
disorder the transport velocity passes through as it rearranges the square lattice, in
both codes. Usage:

    python benchmarks/tg_edac_transient.py [--t-end 1]

sphstudy's ``edac_tvf`` (h = 2 dx) is run to --t-end with 40 samples; PySPH's rows are read
from the outputs ``benchmarks/peer_taylor_green.py --schemes edac --peer-kernels example
wendland`` left (every 100th step of its example, with the example's quintic spline at
h = dx and with the Wendland C2 kernel at h = 2 dx). Each row, from the particles of one
output: ``particle_density_rms``, the rms of rho / rho0 - 1 of the code's own summation
density (a number density in EDAC, not its state; PySPH's with its kernel);
``node_density_rms``, the rms of the node density (5.3) less its mean, by one function for
both codes (the Wendland kernel at h = 2 dx on the nx^2 cell centres, periodic); and the
peer's L1 error of |u|. Writes results/benchmarks/tg_edac_transient.csv.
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

from sphstudy.core.kernel import SIGMA  # noqa: E402
from sphstudy.flows.diagnostics import taylor_green_metrics  # noqa: E402
from sphstudy.runner.io import atomic  # noqa: E402

PEER = {"PySPH 1.0b2": "peer_tg_edac_output",
        "PySPH 1.0b2 WendlandQuintic h=2dx": "peer_tg_edac_wendland_output"}
EXPORT = """
import sys, numpy as np
from pysph.solver.utils import load
out = []
for f in sys.argv[2:]:
    d = load(f)
    a = d["arrays"]["fluid"]
    out.append(np.concatenate([[d["solver_data"]["t"]], a.x, a.y, a.u, a.v, a.p, a.rho]))
np.save(sys.argv[1], np.array(out))
"""


NX = 50


def w_kernel(r, h):
    """W(r, h) of (2.5) (``core.kernel.w``) on arrays."""
    q = r / h
    return SIGMA / h ** 2 * np.clip(1.0 - 0.5 * q, 0.0, None) ** 4 * (2.0 * q + 1.0)


def node_density_rms(x, y):
    """rms of the node density (5.3) less its mean: sum_b m_b W(r_node - r_b) / rho0 at
    the cell centres of the periodic unit square, m_b = dx^2 rho0, Wendland C2 at
    h = 2 dx, nearest periodic image."""
    dx = 1.0 / NX
    c = (np.arange(NX) + 0.5) * dx
    nodes = np.stack(np.meshgrid(c, c), -1).reshape(-1, 2)
    total = np.zeros(len(nodes))
    for chunk in np.array_split(np.arange(len(x)), 10):
        d = nodes[:, None, :] - np.stack([x[chunk], y[chunk]], -1)[None]
        d -= np.round(d)                                # nearest image, period 1
        total += dx * dx * w_kernel(np.sqrt(np.sum(d * d, -1)), 2 * dx).sum(1)
    return float(np.sqrt(np.mean((total - total.mean()) ** 2)))


def row(code, t, x, y, u, v, p, rho):
    m = taylor_green_metrics(np.column_stack([x, y]), np.column_stack([u, v]), p, t, 0.01)
    return {"code": code, "t": t,
            "particle_density_rms": float(np.sqrt(np.mean((rho - 1.0) ** 2))),
            "node_density_rms": node_density_rms(x, y), "tg_l1_u": m["tg_l1_u"]}


def pysph_rows(py, code, folder, t_end):
    files = [f for f in glob.glob(str(ROOT / "results" / "benchmarks" / folder / "*_*.*"))
             if Path(f).suffix in (".npz", ".hdf5") and Path(f).stem.rpartition("_")[2].isdigit()]
    if not files:
        raise SystemExit(f"no PySPH output in {folder}: run peer_taylor_green.py first")
    files.sort(key=lambda f: int(Path(f).stem.rpartition("_")[2]))
    npy = ROOT / "results" / "benchmarks" / folder / "transient.npy"
    subprocess.run([str(py), "-c", EXPORT, str(npy), *files], check=True)
    rows = []
    for rec in np.load(npy):
        t, rest = rec[0], rec[1:].reshape(6, -1)
        if t > t_end + 1e-9:
            break
        rows.append(row(code, float(t), *rest))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=1.0)
    args = ap.parse_args()
    if not args.t_end > 0:
        ap.error("--t-end must be > 0")
    import sphstudy
    times = np.linspace(0.0, args.t_end, 41)[1:]
    ds = sphstudy.run("taylor_green", "edac", NX ** 2, t_end=args.t_end, n_samples=2,
                      t_out=",".join(f"{t:.6g}" for t in times), snapshots=True, edac_tvf=True)
    rows = [row("sphstudy edac edac_tvf=True", float(t), *(ds[f"{k}_out"].values[i]
                                                           for k in ("x", "y", "u", "v", "p",
                                                                     "rho")))
            for i, t in enumerate(ds["t_out"].values)]
    py = ensure_pysph()
    for code, folder in PEER.items():
        rows += pysph_rows(py, code, folder, args.t_end)
    df = pd.DataFrame(rows)
    out = ROOT / "results" / "benchmarks" / "tg_edac_transient.csv"
    with atomic(out) as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    print(df.groupby("code")[["particle_density_rms", "node_density_rms", "tg_l1_u"]]
          .agg(["max", "last"]).to_string())


if __name__ == "__main__":
    main()
