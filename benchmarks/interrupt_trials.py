"""Ctrl-C at random moments: --runs interrupted runs of one command (the cavity, N = 400,
t_end = 30, CFL dt, one thread), each sent SIGINT at a moment drawn uniformly between
--start and --end seconds after it was started, every other one with --checkpoint-every 0.3.
Each must end with one line on stderr and exit status 130, leaving no output file and no
lock; each checkpointed one is then resumed with --resume and must be bitwise the
uninterrupted run (every variable of its file). One row per trial, then a summary line;
exit status 1 if any trial failed.

    python benchmarks/interrupt_trials.py --runs 20 --seed 1

A moment after the run's end is no trial of an interrupt: it is reported, not counted, and
another trial is drawn.
"""
import argparse
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

RUN = [sys.executable, "-m", "sphstudy", "run", "--scene", "cavity", "--n", "400",
       "--t-end", "30", "--set", "dt_mode=cfl", "--threads", "1", "--quiet"]


def same(a, b):
    """Every variable of two run files bitwise equal (NaN where both are undefined)."""
    da, db = xr.load_dataset(a), xr.load_dataset(b)
    return set(da.data_vars) == set(db.data_vars) and all(
        np.array_equal(da[k].values, db[k].values, equal_nan=True) for k in da.data_vars)


def trial(folder, k, moment, checkpointing, reference):
    out = folder / f"run{k}.nc"
    extra = ["--checkpoint-every", "0.3"] if checkpointing else []
    t0 = time.perf_counter()
    proc = subprocess.Popen([*RUN, *extra, "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    while time.perf_counter() - t0 < moment and proc.poll() is None:
        time.sleep(0.01)
    if proc.poll() is not None:
        proc.communicate()
        return {"result": "finished before the signal"}
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    if proc.returncode == 0 and out.exists() and not err.strip():
        return {"result": "finished before the signal"}   # it came as the process exited
    lines = err.strip().splitlines()
    row = {"status": proc.returncode, "lines": len(lines), "line": lines[-1] if lines else "",
           "traceback": "Traceback" in err}
    left = sorted(p.name for p in folder.iterdir() if p.name.startswith((f"run{k}.",
                                                                         f".run{k}.")))
    ok = (proc.returncode == 130 and len(lines) == 1 and not row["traceback"]
          and not out.exists() and f".run{k}.nc.lock" not in left)
    if checkpointing:
        row["checkpoint"] = (folder / f".run{k}.nc.checkpoint").exists()
        r = subprocess.run([*RUN, *extra, "--resume", "--out", str(out)], capture_output=True,
                           text=True)
        row["bitwise"] = r.returncode == 0 and same(out, reference)
        ok = ok and row["bitwise"]
    row["result"] = "ok" if ok else "FAILED"
    if not ok:
        row["stderr"] = err        # the whole of it: a failure is to be read, not counted
    return row


def main():
    cli = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli.add_argument("--runs", type=int, default=20)
    cli.add_argument("--seed", type=int, default=1)
    cli.add_argument("--start", type=float, default=0.5, help="earliest moment, s")
    cli.add_argument("--end", type=float, default=8.0, help="latest moment, s")
    args = cli.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        reference = folder / "reference.nc"
        t0 = time.perf_counter()
        subprocess.run([*RUN, "--out", str(reference)], check=True)
        print(f"uninterrupted run: {time.perf_counter() - t0:.1f} s wall")
        counted = resumed = failed = 0
        k = 0
        while counted < args.runs and k < 3 * args.runs:    # --runs interrupted ones
            moment = rng.uniform(args.start, args.end)
            row = trial(folder, k, moment, k % 2 == 1, reference)
            print(f"{k:2d} SIGINT at {moment:5.2f} s, checkpointing {k % 2 == 1!s:5}: {row}",
                  flush=True)
            if row["result"] != "finished before the signal":
                counted += 1
                resumed += "bitwise" in row
                failed += row["result"] != "ok"
            k += 1
    print(f"{counted} interrupted runs ({resumed} checkpointed, resumed and compared), "
          f"{failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
