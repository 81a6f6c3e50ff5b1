"""The same scheme in both codes: the Taylor-Green vortex (Re = 100, t = 5, nx = 50) by
PySPH's own example (``pysph run taylor_green --scheme S --nx 50 --openmp``, without its
plotting post_process), beside
sphstudy's implementation of scheme S, same N, threads and machine, in one sitting.

    python benchmarks/peer_taylor_green.py [--threads 2] [--schemes wcsph edac tvf iisph]
                                           [--peer-kernels example wendland] [--tf 5]
                                           [--perturb X ...] [--skip-peer] [--append]

PySPH (1.0b2, its own virtual environment: ``peer_pysph.ensure_pysph``) runs each scheme
with the example's settings (quintic spline, h = dx, c0 = 10 U, its dt) and, with
``--peer-kernels ... wendland``, again with sphstudy's kernel and smoothing length (the
Wendland C2 kernel, PySPH's ``WendlandQuintic``, at h = 2 dx; the example's dt, EDAC
diffusivity and viscous eta^2 follow h as ours do), which leaves the scheme the only
difference. Both codes' final
particles are scored by the same function (``diagnostics.taylor_green_metrics``: the peer's
metrics, the pressure less its mean; and that pressure error split into the exact mode's
amplitude error ``tg_p_mode`` and the noise ``tg_l1_p_rest``). A scheme sphstudy does not
have yet gets a PySPH row only. ``p_mean`` is the final particles' mean pressure (rho0 U^2),
which the metrics remove: PySPH's IISPH carries a uniform pressure there (docs/schemes.md).
Writes results/benchmarks/peer_taylor_green.csv.

The square lattice is a symmetric start that round-off alone breaks, and the metrics at
t = 5, when the exact field is 2 % of the initial one, depend on how: ``--perturb X ...``
runs one realisation per amplitude X (in dx), the k-th with seed k, so a pair of single
runs is not read as a difference of the schemes: ours with ``jitter: X, seed: k``, and
PySPH from the same particles (written as a PySPH output file and read by the example's
``--init``). Not by the example's ``--perturb X``: it seeds numpy with 1 whatever X is, so
its realisations would be one pattern scaled, and the pressure noise at t = 5 depends on
the pattern (docs/schemes.md). The ``perturb`` column is 0 for the unperturbed lattice.
The pressure noise oscillates acoustically (a period ~L/c = 0.1), so ``tg_l1_p_late`` and
``tg_l1_u_late`` are also given:
the means over the last time unit, at PySPH's outputs (every 100 steps) in [tf - 1, tf] in
both codes (ours from snapshots at those instants; with ``--skip-peer``, samples every
0.01).
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peer_pysph import ROOT, ensure_pysph  # noqa: E402

from sphstudy.flows.diagnostics import taylor_green_metrics  # noqa: E402
from sphstudy.flows.scenes import TAYLOR_GREEN  # noqa: E402
from sphstudy.runner.loop import initial_positions  # noqa: E402
from sphstudy.runner.io import atomic  # noqa: E402

# sphstudy's configurations for each of PySPH's schemes (method, parameters), h = 2 dx:
# each scheme's default, and the terms PySPH's scheme adds to it. Its WCSPH moves the
# particles with XSPH (eps = 0.5); its WCSPH and IISPH take Morris's viscous operator
# (LaminarViscosity, ViscosityAcceleration) where ours take the paper's (3.13); its edac
# here is the transport-velocity form, edac_tvf's, and the lattice-scaled viscosity too, as
# its decay rate depends on it (docs/schemes.md). Our IISPH's pressure noise falls with its
# Jacobi tolerance, so that scheme also runs at tighter ones, at PySPH's step (0.25 dx / U,
# cfl 0.125 at h = 2 dx; ours is twice that), with the uniform pressure PySPH's carries, and
# solved by conjugate gradients instead of Jacobi.
_MORRIS = {"viscous": "morris"}
OURS = {"wcsph": [("wcsph", {}), ("wcsph", {"xsph": 0.5, "viscous": "morris"})],
        "edac": [("edac", {}), ("edac", {"edac_tvf": True}),
                 ("edac", {"edac_tvf": True, "viscous_normalise": True})],
        "tvf": [("tvf", {})],
        "iisph": [("iisph", {}), ("iisph", _MORRIS),
                  ("iisph", {**_MORRIS, "iisph_tol": 1e-4}),
                  ("iisph", {**_MORRIS, "iisph_tol": 3e-5}),
                  ("iisph", {**_MORRIS, "dt_mode": "cfl", "cfl": 0.125}),
                  ("iisph", {**_MORRIS, "dt_mode": "cfl", "cfl": 0.125, "iisph_tol": 1e-4}),
                  ("iisph", {**_MORRIS, "background_pressure": 0.05}),
                  ("iisph", {**_MORRIS, "iisph_solver": "cg", "iisph_tol": 1e-4}),
                  ("iisph", {**_MORRIS, "iisph_solver": "cg", "iisph_tol": 3e-5})]}
# PySPH's kernels: the example's, or sphstudy's (``--hdx 2`` with it)
PEER_KERNELS = {"example": ("PySPH 1.0b2", []),
                "wendland": ("PySPH 1.0b2 WendlandQuintic h=2dx", ["--hdx", "2"])}
RUN = """
import sys
from pysph.base.kernels import WendlandQuintic
from pysph.examples.taylor_green import TaylorGreen


class WendlandTaylorGreen(TaylorGreen):
    def configure_scheme(self):
        super().configure_scheme()
        pfreq = 10 if self.options.scheme.endswith("isph") else 100   # the example's
        self.scheme.configure_solver(kernel=WendlandQuintic(dim=2), tf=self.tf, dt=self.dt,
                                     pfreq=pfreq)


kernel, args = sys.argv[1], sys.argv[2:]
(WendlandTaylorGreen if kernel == "wendland" else TaylorGreen)().run(args)
"""
LATE = 1.0      # the window of the *_late means: the last time unit
LATTICE = """
import sys, numpy as np
from pysph.base.utils import get_particle_array
from pysph.solver.utils import dump
pos = np.load(sys.argv[2])
dump(sys.argv[1], [get_particle_array(name="fluid", x=pos[:, 0], y=pos[:, 1])],
     {"t": 0.0, "dt": 0.0, "count": 0})
"""
EXPORT = """
import sys, numpy as np
from pysph.solver.utils import load
d = load(sys.argv[2])
a = d["arrays"]["fluid"]
np.savez(sys.argv[1], x=a.x, y=a.y, u=a.u, v=a.v, p=a.p, t=d["solver_data"]["t"])
"""


def run_pysph(py, scheme, kernel, nx, tf, threads, out, perturb=0.0, seed=0):
    """PySPH's example run of ``scheme`` from our realisation's particles (the lattice
    jittered by ``perturb`` dx with ``seed``, as ``run_ours`` starts), or from its own
    lattice if perturb is 0: (wall s, t reached, metrics, status)."""
    out = Path(out)
    shutil.rmtree(out, ignore_errors=True)      # no output of an earlier run is read
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    start = []
    if perturb:
        out.mkdir(parents=True)
        np.save(out / "positions.npy", initial_positions(TAYLOR_GREEN, nx, perturb, seed)[0])
        subprocess.run([str(py), "-c", LATTICE, str(out / "start.npz"),
                        str(out / "positions.npy")], check=True)
        start = ["--init", str(out / "start.npz")]
    # the example's application without its post_process (plots: matplotlib, not installed)
    cmd = [str(py), "-c", RUN, kernel, "--scheme", scheme, "--nx", str(nx), "--tf", str(tf),
           "--openmp", "-d", str(out), *PEER_KERNELS[kernel][1], *start]
    t0 = time.perf_counter()
    run = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True)
    wall = time.perf_counter() - t0
    # outputs <name>_<iteration>.npz / .hdf5 (the name is the script's: "-c" here)
    files = [f for f in glob.glob(f"{out}/*_*.*") if Path(f).suffix in (".npz", ".hdf5")
             and Path(f).stem.rpartition("_")[2].isdigit()]
    files.sort(key=lambda f: int(Path(f).stem.rpartition("_")[2]))
    scored = []                  # (t, metrics) of the outputs from the last one back to tf - 1
    for f in reversed(files):
        npz = out / "scored.npz"
        subprocess.run([str(py), "-c", EXPORT, str(npz), f], check=True)
        d = np.load(npz)
        scored.append((float(d["t"]), {**taylor_green_metrics(
            np.column_stack([d["x"], d["y"]]), np.column_stack([d["u"], d["v"]]), d["p"],
            float(d["t"]), 0.01), "p_mean": float(np.mean(d["p"]))}))
        if scored[-1][0] < scored[0][0] - LATE + 1e-9 or run.returncode != 0:
            break
    t_last, metrics = scored[0]
    late = [(t, m) for t, m in scored if t >= t_last - LATE - 1e-9]
    metrics.update({f"{k}_late": float(np.mean([m[k] for _, m in late]))
                    for k in ("tg_l1_u", "tg_l1_p")})
    metrics["late_times"] = sorted(t for t, _ in late)
    # PySPH has no guard: a run that blows up stops on an error (its particles beyond
    # any cell grid), scored at its last output
    lines = run.stderr.strip().splitlines()
    status = "completed" if run.returncode == 0 else \
        f"failed: {lines[-1] if lines else run.returncode}"
    return wall, t_last, metrics, status


def run_ours(method, params, nx, tf, threads, perturb=0.0, seed=0, late_times=None):
    """Our run of the vortex: (wall s, t reached, metrics, status). The *_late means are
    over the snapshots at ``late_times`` (PySPH's outputs in the last time unit, so both
    codes are scored at the same instants), else over samples every 0.01. Either way not
    every 0.1: the pressure noise's longest acoustic mode (wavelength L, c = 10 U) rings
    with period L / c = 0.1, and samples that far apart all catch it at one phase."""
    import sphstudy
    # compiled (or loaded from the cache) before the clock starts, snapshots included
    sphstudy.run("taylor_green", method, 16 ** 2, t_end=0.01, t_out="0.005,0.01",
                 snapshots=True, n_samples=1, **params)
    lattice = {"jitter": perturb, "seed": seed} if perturb else {}
    late_times = [min(t, tf) for t in late_times or ()]
    sampling = ({"t_out": ",".join(f"{t:.12g}" for t in late_times), "snapshots": True,
                 "n_samples": 50} if late_times else {"n_samples": round(100 * tf)})
    t0 = time.perf_counter()
    ds = sphstudy.run("taylor_green", method, nx * nx, t_end=tf, threads=threads,
                      **sampling, **params, **lattice)
    wall = time.perf_counter() - t0
    metrics = {k: float(ds[k].values[-1]) for k in ("tg_u_max", "tg_u_max_exact", "tg_linf",
                                                    "tg_l1_u", "tg_l1_p", "tg_p_mode",
                                                    "tg_l1_p_rest")}
    metrics["p_mean"] = float(ds["p"].values.mean())
    if late_times:
        late = [taylor_green_metrics(
            np.column_stack([ds["x_out"].values[i], ds["y_out"].values[i]]),
            np.column_stack([ds["u_out"].values[i], ds["v_out"].values[i]]),
            ds["p_out"].values[i], float(t), float(ds.attrs["nu"]))
            for i, t in enumerate(ds["t_out"].values)]
        metrics.update({f"{k}_late": float(np.mean([m[k] for m in late]))
                        for k in ("tg_l1_u", "tg_l1_p")})
    else:
        late = ds["t_sample"].values >= float(ds.attrs["t_reached"]) - LATE - 1e-9
        metrics.update({f"{k}_late": float(ds[k].values[late].mean())
                        for k in ("tg_l1_u", "tg_l1_p")})
    return wall, float(ds.attrs["t_reached"]), metrics, ds.attrs["status"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--nx", type=int, default=50)
    ap.add_argument("--tf", type=float, default=5.0)
    ap.add_argument("--schemes", nargs="+", default=["wcsph", "edac", "tvf"])
    ap.add_argument("--peer-kernels", nargs="+", default=["example"],
                    choices=sorted(PEER_KERNELS))
    ap.add_argument("--perturb", nargs="+", type=float, default=[0.0],
                    help="lattice perturbations in dx, one realisation each (0: none)")
    ap.add_argument("--skip-peer", action="store_true")
    ap.add_argument("--append", action="store_true",
                    help="keep the rows of the other schemes in the table")
    args = ap.parse_args()
    csv = ROOT / "results" / "benchmarks" / "peer_taylor_green.csv"
    kept = pd.DataFrame()
    if args.append and csv.exists():
        kept = pd.read_csv(csv)
        if "perturb" not in kept:
            kept["perturb"] = 0.0
        redone = kept["scheme"].isin(args.schemes) & kept["perturb"].isin(args.perturb)
        if args.skip_peer:          # PySPH's rows of these schemes stay
            redone &= ~kept["code"].str.startswith("PySPH")
        kept = kept[~redone]
    if not 1 <= args.threads <= (os.cpu_count() or 1) or not args.tf > 0:
        ap.error(f"--threads must be 1 to {os.cpu_count() or 1} and --tf > 0")
    if not all(0 <= x < 0.5 for x in args.perturb):
        ap.error("--perturb must be in [0, 0.5) dx")
    rows = []
    py = None if args.skip_peer else ensure_pysph()
    for scheme in args.schemes:
        for seed, x in enumerate(args.perturb, start=1):
            late_times = None            # the last PySPH run's, for ours (``run_ours``)
            for kernel in args.peer_kernels if py is not None else []:
                suffix = "" if kernel == "example" else f"_{kernel}"
                out = ROOT / "results" / "benchmarks" / f"peer_tg_{scheme}{suffix}_output"
                wall, t, m, status = run_pysph(py, scheme, kernel, args.nx, args.tf,
                                               args.threads, out, x, seed)
                late_times = m.pop("late_times") if status == "completed" else None
                rows.append({"scheme": scheme, "code": PEER_KERNELS[kernel][0], "perturb": x,
                             "wall_s": wall, "t_reached": t, "status": status, **m})
                print(rows[-1], flush=True)
            for method, params in OURS.get(scheme, []):
                wall, t, m, status = run_ours(method, params, args.nx, args.tf, args.threads,
                                              x, seed, late_times)
                name = " ".join([f"sphstudy {method}"] +
                                [f"{k}={v}" for k, v in params.items()])
                rows.append({"scheme": scheme, "code": name, "perturb": x, "wall_s": wall,
                             "t_reached": t, "status": status, **m})
                print(rows[-1], flush=True)
        df = pd.DataFrame(rows)
        df["threads"], df["nx"] = args.threads, args.nx
        df = pd.concat([kept, df], ignore_index=True)
        with atomic(csv) as tmp:
            df.to_csv(tmp, index=False, float_format="%.6g")
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
