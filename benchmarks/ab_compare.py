"""Two checkouts of sphstudy timed against each other, interleaved: for each repeat, each
case runs once in each tree (a fresh process per tree and repeat, the order alternating), so
a burst of load from another tenant hits both alike. The fastest repeat of each case and
tree is kept (load only adds time). Usage:

    python benchmarks/ab_compare.py OLD_SRC NEW_SRC [--repeats R] [--out CSV]

OLD_SRC and NEW_SRC are the ``src`` folders of the two checkouts; every numba cache is warmed
first (compilation excluded), and each case is run once untimed in its process (the first
call loads the cached code). The cases: the cavity from rest (N = 3600 and the paper's dt
unless --n, --dt-mode say otherwise), WCSPH (the default integrator), WCSPH with KDK and
ISPH, on one and two threads, timed by ``loop_wall_time_s``. Prints and writes (default
results/benchmarks/ab_compare.csv) ms per step for each tree and the ratio new / old."""
import argparse
import json
import os
import subprocess
import sys

import pandas as pd

CASES = [("wcsph", {}, 400), ("wcsph", {"integrator": "kdk"}, 400), ("isph", {}, 100)]
PAPER_DT = {"wcsph": 3.25e-5, "isph": 3.25e-3}
CHILD = """
import importlib, json, sys
import sphstudy
plan = getattr(sphstudy, "plan", None) or importlib.import_module("sphstudy.run").plan
n, mode = int(sys.argv[2]), sys.argv[3]
out = []
for method, opts, steps, threads in json.loads(sys.argv[1]):
    if mode == "paper":
        dt = {paper_dt}[method]
    else:
        dt = plan("cavity", method, n, dt_mode="cfl", **opts)["dt"]
    sphstudy.run("cavity", method, n, dt=dt, t_end=2 * dt, n_samples=1, threads=threads,
                 **opts)                   # this process's first call loads the cached code
    a = sphstudy.run("cavity", method, n, dt=dt, t_end=steps * dt, n_samples=1,
                     threads=threads, **opts).attrs
    out.append(1e3 * a["loop_wall_time_s"] / a["n_steps"])
print(json.dumps(out))
"""


def timed(src, cases, n=3600, mode="paper"):
    env = {**os.environ, "PYTHONPATH": src}
    r = subprocess.run([sys.executable, "-c", CHILD.replace("{paper_dt}", repr(PAPER_DT)),
                        json.dumps(cases), str(n), mode], env=env, capture_output=True,
                       text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    cli = argparse.ArgumentParser(description="Interleaved timing of two checkouts.")
    cli.add_argument("old")
    cli.add_argument("new")
    cli.add_argument("--repeats", type=int, default=5)
    cli.add_argument("--threads", type=int, nargs="*", default=[1, 2])
    cli.add_argument("--n", type=int, default=3600)
    cli.add_argument("--dt-mode", choices=("paper", "cfl"), default="paper")
    cli.add_argument("--out", default="results/benchmarks/ab_compare.csv")
    args = cli.parse_args()
    cases = [(m, o, s, t) for t in args.threads for m, o, s in CASES]
    trees = {"old": os.path.abspath(args.old), "new": os.path.abspath(args.new)}
    for src in trees.values():                      # warm the caches: compile untimed
        timed(src, [(m, o, 2, 1) for m, o, _ in CASES])
    rows = []
    for repeat in range(args.repeats):
        order = list(trees) if repeat % 2 == 0 else list(trees)[::-1]
        for tree in order:
            for (m, o, s, t), ms in zip(cases, timed(trees[tree], cases, args.n,
                                                    args.dt_mode)):
                rows.append({"tree": tree, "repeat": repeat, "method": m,
                             "integrator": o.get("integrator", "default"), "threads": t,
                             "steps": s, "ms_per_step": ms})
        print(f"repeat {repeat + 1} of {args.repeats} done", flush=True)
    df = pd.DataFrame(rows)
    best = df.groupby(["method", "integrator", "threads", "tree"]).ms_per_step.min().unstack()
    best["new_over_old"] = best["new"] / best["old"]
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = f"{args.out}.tmp-{os.getpid()}"
    best.reset_index().to_csv(tmp, index=False)
    os.replace(tmp, args.out)
    print(best.to_string())


if __name__ == "__main__":
    main()
