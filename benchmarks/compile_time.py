"""Cold compile time: wall seconds for a new process with an empty numba cache to import
sphstudy and take the first steps of each method's default cavity run (everything that run
compiles), and the same with the cache then warm. Usage:
python benchmarks/compile_time.py [--repeats R] [--cases C ...] [--out CSV]; the sphstudy
imported is the one on the path (PYTHONPATH=<tree>/src measures another checkout: the script
uses only ``sphstudy.run``). Writes
results/benchmarks/compile_time.csv by default; compare ratios measured in one sitting."""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import pandas as pd

CASES = {   # method -> the run whose first steps compile what its study runs need
    "wcsph": "sphstudy.run('cavity', 'wcsph', 400, t_end=1e-3, n_samples=1, threads=1)",
    "wcsph_kdk": "sphstudy.run('cavity', 'wcsph', 400, t_end=1e-3, n_samples=1, threads=1, "
                 "integrator='kdk')",
    "isph": "sphstudy.run('cavity', 'isph', 400, t_end=1e-2, n_samples=1, threads=1)",
}


def seconds(code, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", f"import sphstudy; {code}"], env=env, check=True)
    return time.perf_counter() - t0


def main():
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("--repeats", type=int, default=2)
    cli.add_argument("--out", default="results/benchmarks/compile_time.csv")
    cli.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    args = cli.parse_args()
    if args.repeats < 1:
        cli.error("--repeats must be >= 1")
    import sphstudy
    rows = []
    for repeat in range(args.repeats):
        for case in args.cases:
            code = CASES[case]
            with tempfile.TemporaryDirectory() as cache:
                cold = seconds(code, cache)
                warm = seconds(code, cache)
            rows.append({"case": case, "repeat": repeat, "cold_s": cold, "warm_s": warm,
                         "sphstudy_source": sphstudy.source_digest()})
            print(rows[-1], flush=True)
    df = pd.DataFrame(rows)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = f"{args.out}.tmp-{os.getpid()}"
    df.to_csv(tmp, index=False)
    os.replace(tmp, args.out)          # atomic: a reader never sees half a table
    print(df.groupby("case")[["cold_s", "warm_s"]].min().to_string())


if __name__ == "__main__":
    main()
