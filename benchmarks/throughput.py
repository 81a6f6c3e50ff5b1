"""Throughput: fluid particle-updates per second (N x steps / loop wall seconds; the first,
compiling call excluded and reported) for WCSPH and ISPH on the cavity, from rest, with the
CPU split by phase, at the paper's fixed dt and at the CFL dt (dt ~ h: the same Courant
number, so the same list-rebuild frequency, at every N). The cost exponent is fitted over
N = 1600-57600 for each. Then, where the study's run files exist, the same in a developed
flow: the final (t = 55) state of results/runs/cavity/{method}_N3600.nc loaded and stepped
at the paper's dt (a disordered state: lists less regular, rebuilt more often, than from
rest). Usage: python benchmarks/throughput.py [--repeats R] [threads ...] (default: 3; 1 2).

Every case is measured R times, the whole sweep over again each time (so a burst of load
from another tenant of the machine hits one repeat of many cases, not every repeat of one),
and the fastest repeat is kept: load only ever adds time. ``updates_per_s_median`` and
``spread`` (fastest over slowest) say how noisy the machine was. ``pairs`` counts the
lattice's pairs within the support 2h at rest (``support_pairs``) and ``ns_per_pair`` is the
step's wall time over them. Writes
results/benchmarks/throughput.csv; ratios within one run are what to compare.
"""
import argparse
import os
import subprocess
import sys
import time

import numba
import numpy as np
import pandas as pd

import sphstudy
from sphstudy.runner.io import atomic
from sphstudy.runner.params import resolve
from sphstudy.runner.loop import Simulation

_cli = argparse.ArgumentParser(description="Throughput of the cavity step loops.")
_cli.add_argument("threads", nargs="*", type=int, default=[1, 2])
_cli.add_argument("--repeats", type=int, default=3)
ARGS = _cli.parse_args()
if ARGS.repeats < 1 or min(ARGS.threads, default=1) < 1:
    _cli.error("--repeats and the thread counts must be >= 1")
if max(ARGS.threads, default=1) > numba.config.NUMBA_NUM_THREADS:
    _cli.error(f"this machine runs at most {numba.config.NUMBA_NUM_THREADS} threads")
THREADS, REPEATS = ARGS.threads, ARGS.repeats
# A new process: the N = 3600 WCSPH cavity at the paper's dt, argv[1] untimed steps, then
# argv[2] steps whose loop wall seconds it prints, with the integrator taken.
CAVITY_STEPS = """
import sys, time
import sphstudy
from sphstudy.runner.params import resolve
from sphstudy.runner.loop import Simulation
sc, side, prm = resolve("cavity", "wcsph", 3600, {})
sim = Simulation(sc, "wcsph", side, prm)
sim.dt = sim.time_step()
sim.skin = sim.verlet_skin(sim.dt)
sim.method.prime(sim)
sim.method.advance(sim, int(sys.argv[1]), sim.dt)
t = time.perf_counter()
sim.method.advance(sim, int(sys.argv[2]), sim.dt)
print(time.perf_counter() - t, sim.method_state.integrator)
"""


def side_by_side(jobs, steps=2000):
    """(aggregate fluid updates/s, integrator) of ``jobs`` single-thread WCSPH N = 3600
    processes run at once (how Snakemake runs the study's single-thread jobs on two cores)."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    procs = [subprocess.Popen([sys.executable, "-c", CAVITY_STEPS, "100", str(steps)],
                              env=env, stdout=subprocess.PIPE, text=True) for _ in range(jobs)]
    out = [p.communicate()[0].split() for p in procs]
    return sum(3600 * steps / float(w) for w, _ in out), out[0][1]


def first_step_seconds():
    """Wall seconds for a new process to import sphstudy, set up the N = 3600 cavity and
    take its first step (the numba cache is warm after the runs above)."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", CAVITY_STEPS, "0", "1"], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0

SIZES = [400, 1600, 3600, 14400, 57600]
STEPS = {"wcsph": 400, "isph": 100}
# compile (or load from the disk cache) every loop the cases below take, so that no timed
# loop includes it: with a cold cache the first KDK case had taken 31 ms per step
t0 = time.perf_counter()
sphstudy.run("cavity", "wcsph", 400, t_end=1e-3, n_samples=1)
sphstudy.run("cavity", "wcsph", 400, t_end=1e-3, n_samples=1, integrator="kdk")
sphstudy.run("cavity", "isph", 400, t_end=1e-2, n_samples=1)
compile_s = time.perf_counter() - t0


def cfl_dt(method, n):
    """The run's dt in dt_mode cfl."""
    sc, side, prm = resolve("cavity", method, n, {"dt_mode": "cfl"})
    return Simulation(sc, method, side, prm).time_step()


def support_pairs(n):
    """The cavity lattice's pairs at rest within the kernel's support 2h that have a fluid
    member (fluid-fluid and fluid-ghost), each counted once: the pairs whose terms a pass
    adds (its runs also hold candidates beyond 2h, which add exact zeros)."""
    from scipy.spatial import cKDTree
    sc, side, prm = resolve("cavity", "wcsph", n, {})
    sim = Simulation(sc, "wcsph", side, prm)
    pairs = cKDTree(sim.lists.all.pos).query_pairs(2.0 * sim.h * (1.0 - 1e-12),
                                                   output_type="ndarray")
    return int((pairs < sim.n).any(axis=1).sum())


PAIRS = {n: support_pairs(n) for n in SIZES}

# WCSPH with the default integrator (auto: AB3, one pair pass per step, at both dt modes
# here) and with KDK (two passes), ISPH
CASES = [("wcsph", {}), ("wcsph", {"integrator": "kdk"}), ("isph", {})]


def from_rest(method, opts, mode, n, threads):
    """One timed loop of STEPS[method] steps from rest: its row."""
    dt = sphstudy.flows.scenes.CAVITY.paper_dt[method] if mode == "paper" else cfl_dt(method, n)
    a = sphstudy.run("cavity", method, n, dt=dt, t_end=STEPS[method] * dt, n_samples=1,
                     threads=threads, **opts).attrs
    row = {"method": method, "integrator": a.get("integrator", ""), "dt_mode": mode, "dt": dt,
           "N": n, "threads": threads, "steps": a["n_steps"],
           "loop_wall_s": a["loop_wall_time_s"],
           "ms_per_step": 1e3 * a["loop_wall_time_s"] / a["n_steps"],
           "updates_per_s": n * a["n_steps"] / a["loop_wall_time_s"],
           # the step per pair within 2h: for the one-pass AB3 step, the pair loop's cost
           "pairs": PAIRS[n], "ns_per_pair": 1e9 * a["loop_wall_time_s"] / a["n_steps"] / PAIRS[n]}
    row.update({k: a.get(k, 0.0) for k in ("cpu_neighbours_s", "cpu_interactions_s",
                                            "cpu_poisson_s", "cpu_other_s")})
    return row


def developed(method, threads, steps):
    """(ms per step, updates per s, integrator) from the final state of the study's N = 3600
    run."""
    import xarray as xr
    with xr.open_dataset(f"results/runs/cavity/{method}_N3600.nc") as d:
        sc, side, prm = resolve("cavity", method, d.sizes["particle"], {})
        sim = Simulation(sc, method, side, prm)
        sim.load_state(np.column_stack([d.x.values, d.y.values]),
                       np.column_stack([d.u.values, d.v.values]), d.rho.values * sim.rho0)
    sim.dt = sc.paper_dt[method]
    sim.skin = sim.verlet_skin(sim.dt)
    numba.set_num_threads(threads)
    sim.method.prime(sim)
    sim.method.advance(sim, 10, sim.dt)
    t = time.perf_counter()
    sim.method.advance(sim, steps, sim.dt)
    wall = time.perf_counter() - t
    return 1e3 * wall / steps, sim.n * steps / wall, getattr(sim.method_state, "integrator", "")


def sweep():
    """Every case once: from rest, developed, side by side."""
    out = []
    for threads in THREADS:
        for mode, (method, opts) in [(m, c) for m in ("paper", "cfl") for c in CASES]:
            for n in SIZES:
                out.append(from_rest(method, opts, mode, n, threads))
    for threads in THREADS:
        for method in ("wcsph", "isph"):
            if os.path.exists(f"results/runs/cavity/{method}_N3600.nc"):
                ms, ups, integrator = developed(method, threads, STEPS[method])
                out.append({"method": method, "integrator": integrator,
                            "dt_mode": "paper, developed (t = 55)",
                            "dt": sphstudy.flows.scenes.CAVITY.paper_dt[method], "N": 3600,
                            "threads": threads, "steps": STEPS[method], "ms_per_step": ms,
                            "updates_per_s": ups})
    for jobs in THREADS:
        ups, integrator = side_by_side(jobs)
        out.append({"method": "wcsph", "integrator": integrator,
                    "dt_mode": f"paper, {jobs} single-thread jobs at once",
                    "N": 3600, "threads": 1, "updates_per_s": ups})
    return out


rows = []
for repeat in range(REPEATS):
    rows += [{**row, "case": k, "repeat": repeat} for k, row in enumerate(sweep())]
    print(f"repeat {repeat + 1} of {REPEATS} done", flush=True)
every = pd.DataFrame(rows)
fastest = every.loc[every.groupby("case").updates_per_s.idxmax()].set_index("case")
stats = every.groupby("case").updates_per_s
df = fastest.assign(repeats=stats.size(), updates_per_s_median=stats.median(),
                    spread=stats.max() / stats.min()).reset_index(drop=True)
df = df.drop(columns="repeat")
df["compile_s"] = compile_s
df["second_process_first_step_s"] = min(first_step_seconds() for _ in range(REPEATS))
for _, g in df.groupby(["method", "integrator", "dt_mode", "threads"]):
    big = g[g.N >= 1600]
    if len(big) < 2:
        continue
    slope = np.polyfit(np.log(big.N), np.log(big.ms_per_step), 1)[0]
    df.loc[g.index, "cost_exponent_1600_57600"] = slope
with atomic("results/benchmarks/throughput.csv") as tmp:
    df.to_csv(tmp, index=False)
print(df.to_string(index=False))
