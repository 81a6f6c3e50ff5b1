"""The IOOS compliance checker (CF-1.8) on a Couette, a cavity and a reference file.

    python benchmarks/cf_check.py [--keep DIR]

The checker is no project dependency: it is installed, once, in its own virtual environment
(benchmarks/.cf-venv, about a minute). The three files are written by the command line (the
cavity with snapshots, so its particle variables along t_out are checked too) in a temporary
folder (or DIR), the checker is run on each with ``--test=cf:1.8 --format json``, and the
scores and the failures by priority are written to results/benchmarks/cf_check.csv.
"""
import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / "benchmarks" / ".cf-venv"
CHECKER = "compliance-checker==6.1.0"
OUT = ROOT / "results" / "benchmarks" / "cf_check.csv"
FILES = {
    "couette": ["run", "--scene", "couette", "--method", "wcsph", "--n", "400"],
    "cavity": ["run", "--scene", "cavity", "--method", "isph", "--n", "400", "--t-end", "1",
               "--set", "snapshots=true"],
    "reference": ["reference", "--cells", "32", "--re", "1000", "--t-end", "1"],
}


def checker():
    """The checker's executable, installed in its own environment if need be."""
    exe = VENV / "bin" / "compliance-checker"
    if not exe.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(VENV / "bin" / "python"), "-m", "pip", "install", "-q", CHECKER],
                       check=True)
    return exe


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", type=Path, help="write the three files here and keep them")
    args = ap.parse_args()
    exe = checker()
    version = subprocess.run([str(exe), "--version"], capture_output=True, text=True,
                             check=True).stdout.strip().rsplit(" ", 1)[-1]
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        rows = []
        for kind, cmd in FILES.items():
            path = folder / f"{kind}.nc"
            path.unlink(missing_ok=True)
            subprocess.run([sys.executable, "-m", "sphstudy", *cmd, "--out", str(path),
                            *(["--quiet"] if cmd[0] == "run" else [])], check=True,
                           stdout=subprocess.DEVNULL)
            report = subprocess.run([str(exe), "--test=cf:1.8", "--format", "json", "-o", "-",
                                     str(path)], capture_output=True, text=True)
            result = json.loads(report.stdout)["cf:1.8"]
            rows.append({"file": kind, "checker": version, "scored": result["scored_points"],
                         "possible": result["possible_points"], "high": result["high_count"],
                         "medium": result["medium_count"], "low": result["low_count"]})
            for level in ("high", "medium"):
                for item in result[f"{level}_priorities"]:
                    for msg in item.get("msgs", []):
                        print(f"{kind}: {level}: {item['name']}: {msg}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with open(OUT, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for row in rows:
        print(f"{row['file']}: {row['scored']}/{row['possible']} points, high {row['high']}, "
              f"medium {row['medium']}, low {row['low']} failures")
    return 1 if any(row["high"] for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
