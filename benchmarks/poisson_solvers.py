"""ISPH Poisson solvers on the cavity: agreement of SOR (tight tolerance) with the spectral
solver, the Poisson share of the ISPH step, and the speed-up over SOR at the default
tolerance. Usage: python benchmarks/poisson_solvers.py [N] [steps] [threads]
Writes results/benchmarks/poisson_solvers.csv.
"""
import argparse

import numpy as np
import pandas as pd

import sphstudy
from sphstudy.runner.io import atomic
from sphstudy.runner.params import ParameterError, particle_side

_cli = argparse.ArgumentParser(description=__doc__.split("Usage")[0].strip())
_cli.add_argument("n", nargs="?", type=int, default=3600, help="particles (default 3600)")
_cli.add_argument("steps", nargs="?", type=int, default=200, help="ISPH steps (default 200)")
_cli.add_argument("threads", nargs="?", type=int, default=1, help="numba threads (default 1)")
ARGS = _cli.parse_args()
if ARGS.steps < 1 or ARGS.threads < 1:
    _cli.error("steps and threads must be >= 1")
try:
    particle_side(ARGS.n)
except ParameterError as err:
    _cli.error(str(err))
N, STEPS, THREADS = ARGS.n, ARGS.steps, ARGS.threads
DT = 3.25e-3


def run(**kw):
    return sphstudy.run("cavity", "isph", N, t_end=STEPS * DT, dt=DT, n_samples=1,
                        threads=THREADS, **kw)


sphstudy.run("cavity", "isph", 400, t_end=2 * DT, dt=DT, n_samples=1)  # compile
cases = {"spectral": run(poisson_solver="spectral"),
         "sor_tol1e-10": run(poisson_solver="sor", poisson_tol=1e-10, poisson_max_iter=200000),
         "sor_tol1e-6": run(poisson_solver="sor", poisson_tol=1e-6)}
ref = cases["spectral"]
rows = []
for name, ds in cases.items():
    a = ds.attrs
    phases = sum(a[k] for k in ("cpu_neighbours_s", "cpu_interactions_s", "cpu_poisson_s",
                                "cpu_other_s"))
    dv = max(float(np.abs(ds["u"] - ref["u"]).max()), float(np.abs(ds["v"] - ref["v"]).max()))
    rows.append({"solver": name, "N": N, "steps": a["n_steps"],
                 "loop_wall_s": a["loop_wall_time_s"],
                 "cpu_poisson_s": a["cpu_poisson_s"], "poisson_share": a["cpu_poisson_s"] / phases,
                 "max_velocity_diff_vs_spectral": dv,
                 "last_iterations": int(ds["poisson_iterations"].values[-1])})
df = pd.DataFrame(rows)
base = df.set_index("solver")
df["poisson_speedup_of_spectral"] = df["cpu_poisson_s"] / base.loc["spectral", "cpu_poisson_s"]
with atomic("results/benchmarks/poisson_solvers.csv") as tmp:
    df.to_csv(tmp, index=False)
print(df.to_string(index=False))
