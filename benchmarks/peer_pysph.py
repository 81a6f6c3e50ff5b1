"""Time-to-solution against the peer PySPH on the lid-driven cavity (Re = 1000, t = 55).

    python benchmarks/peer_pysph.py [--threads 2] [--tf 55] [--re 1000] [--skip-peer]
                                    [--ours "isph 3600 isph_gradient=grid shifting=2 ..."] ...
                                    [--out results/benchmarks/peer.csv]

The same-scheme cavity run of the schemes comparison (docs/schemes.md), PySPH's cavity
example as it comes (Re = 100, t = 10) beside our TVF, one thread each:

    python benchmarks/peer_pysph.py --threads 1 --re 100 --tf 10 --ours "tvf 3600" \
        --out results/benchmarks/peer_cavity_tvf.csv

PySPH 1.0b2 is kept out of the project's dependencies: this script installs it into its own
virtual environment (benchmarks/.peer-venv, built from source, a few minutes, once) and runs
its cavity example with its default transport-velocity scheme:
``pysph run cavity --re 1000 --nx 60 --tf 55 --openmp`` (3600 fluid particles; ``--re``
and ``--tf`` set its Reynolds number and end time).
Its Ghia errors are computed by our code (the same centreline interpolation and Ghia
points as our runs, diagnostics.py) on each of its last 5 outputs and averaged. Then each
``--ours`` configuration (method, N, parameters) runs to the same t_end on the same cores.
Writes results/benchmarks/peer.csv: wall time and Ghia rms errors of each, and the ratio of
PySPH's wall time to ours.
"""
import argparse
import glob
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from sphstudy.runner.io import atomic

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / "benchmarks" / ".peer-venv"
PYSPH = "pysph==1.0b2"


def ensure_pysph():
    py = VENV / "bin" / "python"
    if VENV.is_symlink() and not VENV.exists():      # a link to a venv that is gone
        VENV.unlink()
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    if subprocess.run([str(py), "-c", "import pysph"], capture_output=True).returncode:
        subprocess.run([str(py), "-m", "pip", "install", "-q", PYSPH], check=True)
        # its cyarray wheel is built against numpy 1.x headers: numpy 2 fails to import it
        subprocess.run([str(py), "-m", "pip", "install", "-q", "numpy<2"], check=True)
    return py


def run_pysph(py, out, tf, threads, re):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [str(VENV / "bin" / "pysph"), "run", "cavity", "--re", f"{re:g}", "--nx", "60",
           "--tf", str(tf), "--openmp", "-d", str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


EXPORT = """
import sys, numpy as np
from pysph.solver.utils import load
for i, f in enumerate(sys.argv[2:]):
    d = load(f)
    a = d["arrays"]["fluid"]
    np.savez(f"{sys.argv[1]}/peer_{i}.npz", x=a.x, y=a.y, u=a.u, v=a.v, m=a.m, rho=a.rho,
             t=d["solver_data"]["t"])
"""


def peer_errors(py, out, re):
    """Ghia rms errors (u, v) of PySPH's last five outputs at Reynolds number re, by our
    interpolation."""
    files = sorted(glob.glob(f"{out}/cavity_*.*5")) or sorted(glob.glob(f"{out}/cavity_*.npz"))
    files = sorted(files, key=lambda f: int(Path(f).stem.split("_")[-1]))[-5:]
    subprocess.run([str(py), "-c", EXPORT, str(out), *files], check=True)
    errs = [particle_ghia_errors(np.load(f"{out}/peer_{i}.npz"), re)
            for i in range(len(files))]
    return np.mean(errs, axis=0), len(files)


def particle_ghia_errors(d, re):
    """Our centreline profiles and Ghia errors for a foreign particle set (fluid only):
    the particles are put into a cavity Simulation, ghosts and all, as if it were ours."""
    import xarray as xr

    from sphstudy.flows import diagnostics
    from sphstudy.runner.params import resolve
    from sphstudy.runner.loop import Simulation

    n = len(d["x"])
    sc, side, prm = resolve("cavity", "wcsph", n, {})
    sim = Simulation(sc, "wcsph", side, prm)
    sim.load_state(np.column_stack([d["x"], d["y"]]), np.column_stack([d["u"], d["v"]]),
                   d["rho"], d["m"])
    coords, fields = sc.profile(sim)
    ds = xr.Dataset({k: (("t_out",) + dims, np.asarray(v)[None])     # a profile or a value
                     for k, (dims, v) in fields.items()}, coords=coords)
    e = diagnostics.ghia_errors(ds, re)
    return e["ghia_u_rms"], e["ghia_v_rms"]


def parse_ours(spec, tf, re):
    """(method, N, parameters) of an --ours entry, checked as ``sphstudy run`` checks them
    (ParameterError naming the fault) before any run, PySPH's included, starts."""
    from sphstudy.runner.params import ParameterError, resolve
    words = spec.split()
    if len(words) < 2 or any("=" not in s for s in words[2:]):
        raise ParameterError(f"--ours {spec!r}: expected 'method N key=value ...'")
    method, n, *sets = words
    params = dict(s.split("=", 1) for s in sets)
    resolve("cavity", method, n, {**params, "t_end": tf, "Re": re})
    return method, n, params


def run_ours(spec, tf, threads, re):
    import sphstudy
    method, n, params = parse_ours(spec, tf, re)
    # compile (or load from the disk cache) the loops this configuration takes, untimed
    sphstudy.run("cavity", method, 400, **{"dt_mode": "cfl", **params, "t_end": 0.01,
                                          "n_samples": 1})
    t0 = time.perf_counter()
    ds = sphstudy.run("cavity", method, int(n), t_end=tf, threads=threads, n_samples=20,
                      Re=re, **params)
    wall = time.perf_counter() - t0
    nan = float("nan")      # a run the guard stopped has no Ghia errors
    return wall, ds.attrs.get("ghia_u_rms", nan), ds.attrs.get("ghia_v_rms", nan), \
        ds.attrs["status"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--tf", type=float, default=55.0)
    ap.add_argument("--re", type=float, default=1000.0, help="Reynolds number (Ghia's: 100, "
                    "400, 1000, 3200, 5000, 7500, 10000)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "benchmarks" / "peer.csv")
    ap.add_argument("--skip-peer", action="store_true",
                    help="only our runs; the PySPH row of the last peer.csv is kept, marked "
                         "as from an earlier run")
    ap.add_argument("--ours", action="append",
                    default=None, help='"method N key=value ..." (repeatable)')
    args = ap.parse_args()
    if not 1 <= args.threads <= (os.cpu_count() or 1) or not args.tf > 0:
        ap.error(f"--threads must be 1 to {os.cpu_count() or 1} (the cores) and --tf > 0")
    # default: the variant isph_best of config.yaml at its CFL step on N = 1600 (the fastest
    # configuration of the study no worse than PySPH in u and v) and at the paper's on 3600
    # (the study's most accurate cavity)
    best = "isph_gradient=grid shifting=2 h_factor=1.5 viscous=morris viscous_normalise=true"
    ours = args.ours or [f"isph 1600 {best} dt_mode=cfl", f"isph 3600 {best}"]
    from sphstudy.runner.params import ParameterError
    for spec in ours:
        try:
            parse_ours(spec, args.tf, args.re)
        except ParameterError as err:
            ap.error(str(err))
    rows = []
    csv = args.out
    if args.skip_peer and csv.exists():
        old = pd.read_csv(csv)
        if "Re" in old and not (old["Re"] == args.re).all():
            ap.error(f"--re {args.re:g} with --skip-peer: the kept PySPH row ran at "
                     f"Re = {old['Re'].iloc[0]:g}")
        if "t_end" in old and not (old["t_end"] == args.tf).all():
            ap.error(f"--tf {args.tf:g} with --skip-peer: the kept PySPH row ran to "
                     f"t = {old['t_end'].iloc[0]:g}, so the times would not compare")
        for _, r in old[old["code"].str.startswith("PySPH")].iterrows():
            rows.append({k: r[k] for k in ("code", "wall_s", "ghia_u_rms", "ghia_v_rms",
                                           "status")})
            rows[-1]["code"] += " [earlier run]"
    if not args.skip_peer:
        py = ensure_pysph()
        out = ROOT / "results" / "benchmarks" / "peer_pysph_output"
        wall = run_pysph(py, out, args.tf, args.threads, args.re)
        (eu, ev), k = peer_errors(py, out, args.re)
        rows.append({"code": f"PySPH 1.0b2 TVF nx=60 ({k} last outputs)", "wall_s": wall,
                     "ghia_u_rms": eu, "ghia_v_rms": ev, "status": "completed"})
        print(rows[-1], flush=True)
    for spec in ours:
        wall, eu, ev, status = run_ours(spec, args.tf, args.threads, args.re)
        rows.append({"code": f"sphstudy {spec}", "wall_s": wall, "ghia_u_rms": eu,
                     "ghia_v_rms": ev, "status": status})
        print(rows[-1], flush=True)
    df = pd.DataFrame(rows)
    df["threads"] = args.threads
    df["t_end"] = args.tf
    df["Re"] = args.re
    if df["code"].iloc[0].startswith("PySPH"):
        df["pysph_time_over_this"] = df["wall_s"].iloc[0] / df["wall_s"]
    with atomic(csv) as tmp:
        df.to_csv(tmp, index=False)
    print(df.to_string(index=False))


if __name__ == "__main__":
    main()
