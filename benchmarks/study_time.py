"""Wall and CPU time of the full default study: `snakemake --cores C` from an empty results
folder with an empty numba cache (everything compiled and run once). Usage:
python benchmarks/study_time.py [--cores C] [--target T] [--keep DIR] [--out CSV].
The study runs in a new folder (``--keep DIR``, else a temporary one that is removed) through
``--config results=...``, so the repository's results are not touched; the sphstudy imported
is the one on the path. Writes results/benchmarks/study_time.csv by default (one row per
target: wall_s, cpu_s of snakemake and all its jobs, cores, command)."""
import argparse
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import time

import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed(command, cwd, env):
    """(wall seconds, CPU seconds of the finished children) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(command, cwd=cwd, env=env, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main():
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("--cores", type=int, default=2)
    cli.add_argument("--target", default="all", help="the Snakemake target (default: all)")
    cli.add_argument("--keep", help="run in this (new or empty) folder and keep its results")
    cli.add_argument("--out", default=os.path.join(ROOT, "results/benchmarks/study_time.csv"))
    args = cli.parse_args()
    if args.cores < 1:
        cli.error("--cores must be >= 1")
    if args.keep and os.path.exists(args.keep) and os.listdir(args.keep):
        cli.error(f"--keep {args.keep}: not empty (the study starts from an empty folder)")
    import sphstudy
    with tempfile.TemporaryDirectory() as scratch:
        work = os.path.abspath(args.keep) if args.keep else os.path.join(scratch, "study")
        os.makedirs(work, exist_ok=True)
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(scratch, "numba"),   # cold
               "PATH": os.pathsep.join([os.path.dirname(sys.executable),           # the jobs'
                                        os.environ.get("PATH", "")])}              # sphstudy
        command = [sys.executable, "-m", "snakemake", "--snakefile",
                   os.path.join(ROOT, "Snakefile"), args.target, "--cores", str(args.cores),
                   "--config", f"results={os.path.join(work, 'results')}"]   # nargs: last
        wall, cpu = timed(command, work, env)
    row = {"target": args.target, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
           "cores": args.cores, "sphstudy_source": sphstudy.source_digest(),
           "command": f"snakemake --cores {args.cores} {args.target}"}
    df = pd.DataFrame([row])
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = f"{args.out}.tmp-{os.getpid()}"
    df.to_csv(tmp, index=False)
    os.replace(tmp, args.out)          # atomic: a reader never sees half a table
    print(df.to_string(index=False))
    print("ran:", shlex.join(command))


if __name__ == "__main__":
    main()
