"""ISPH Poisson solvers on the cavity: agreement of SOR (tight tolerance) with the spectral
solver, the Poisson share of the ISPH step, and the speed-up over SOR at the default
tolerance. Usage: python benchmarks/poisson_solvers.py [N] [steps] [threads]
Writes results/benchmarks/poisson_solvers.csv.
"""
import sys

import numpy as np
import pandas as pd

import sphstudy
from sphstudy.io import atomic

N = int(sys.argv[1]) if len(sys.argv) > 1 else 3600
STEPS = int(sys.argv[2]) if len(sys.argv) > 2 else 200
THREADS = int(sys.argv[3]) if len(sys.argv) > 3 else 1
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
    rows.append({"solver": name, "N": N, "steps": a["n_steps"], "loop_wall_s": a["loop_wall_time_s"],
                 "cpu_poisson_s": a["cpu_poisson_s"], "poisson_share": a["cpu_poisson_s"] / phases,
                 "max_velocity_diff_vs_spectral": dv,
                 "last_iterations": int(ds["poisson_iterations"].values[-1])})
df = pd.DataFrame(rows)
base = df.set_index("solver")
df["poisson_speedup_of_spectral"] = df["cpu_poisson_s"] / base.loc["spectral", "cpu_poisson_s"]
with atomic("results/benchmarks/poisson_solvers.csv") as tmp:
    df.to_csv(tmp, index=False)
print(df.to_string(index=False))
