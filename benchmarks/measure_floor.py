"""The centreline measurement's own error: the finite-difference reference's final field
(a ``sphstudy reference`` file) set on the particle lattice of N particles (cubic
interpolation of its 129^2 measuring grid), then measured on the centrelines as a run is,
by the Shepard sum (2.8) the runs record (``diagnostics.interpolate_velocity``) and by
quadratic MLS (``diagnostics.mls_interpolate``), against the spectral table of Botella &
Peyret (1998). Whatever a measure adds to the reference's own distance from that table (the
row ``reference``) is the measure's floor: no run can be scored closer than that by it.

    python benchmarks/measure_floor.py REFERENCE.nc [--n 1600 3600 6400 14400]
                                       [--h 1.5 2.0] [--out CSV]

Writes results/benchmarks/measure_floor.csv.
"""
import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from sphstudy.flows import diagnostics
from sphstudy.flows.reference import botella
from sphstudy.runner.io import atomic
from sphstudy.runner.loop import Simulation
from sphstudy.runner.params import resolve

ROOT = Path(__file__).resolve().parents[1]


def rms(line, s, values):
    c, ref, ok = botella(line)
    return float(np.sqrt(np.mean((np.interp(c[ok], s, values) - ref[ok]) ** 2)))


def floor(ref, n, h_factor):
    """{shepard_u_rms, shepard_v_rms, mls_u_rms, mls_v_rms} of the reference's field on the
    lattice of n particles at h / dx = h_factor."""
    g = ref["x_field"].values
    field = {c: RegularGridInterpolator((g, g), ref[f"{c}_field"].values, method="cubic")
             for c in "uv"}
    sc, side, prm = resolve("cavity", "isph", n, {"h_factor": h_factor})
    sim = Simulation(sc, "isph", side, prm)
    yx = sim.fluid.pos[:, ::-1]
    sim.fluid.vel[:, 0], sim.fluid.vel[:, 1] = field["u"](yx), field["v"](yx)
    sim.refresh_ghosts()
    s = np.linspace(0.0, 1.0, diagnostics.N_LINE)
    lines = {"u": np.column_stack([np.full_like(s, 0.5), s]),
             "v": np.column_stack([s, np.full_like(s, 0.5)])}
    out = {"n": n, "h_factor": h_factor}
    for k, c in enumerate("uv"):
        out[f"shepard_{c}_rms"] = rms(c, s, diagnostics.interpolate_velocity(sim, lines[c])[:, k])
        out[f"mls_{c}_rms"] = rms(c, s, diagnostics.mls_interpolate(sim, lines[c],
                                                                    sim.lists.all.vv)[:, k])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("reference", help="a sphstudy reference file at Re = 1000 with u_field")
    ap.add_argument("--n", type=int, nargs="+", default=[1600, 3600, 6400, 14400])
    ap.add_argument("--h", type=float, nargs="+", default=[1.5, 2.0])
    ap.add_argument("--out", default=str(ROOT / "results/benchmarks/measure_floor.csv"))
    args = ap.parse_args(argv)
    ref = xr.load_dataset(args.reference)
    s = ref["y_line"].values
    rows = [{"n": 0, "h_factor": np.nan, "cells": int(ref.attrs["grid"]) - 1,
             "reference_u_rms": rms("u", s, ref["u_vertical"].values[-1]),
             "reference_v_rms": rms("v", s, ref["v_horizontal"].values[-1])}]
    rows += [floor(ref, n, h) for n in args.n for h in args.h]
    df = pd.DataFrame(rows)
    with atomic(args.out) as tmp:
        df.to_csv(tmp, index=False)
    print(df.to_string(index=False))


if __name__ == "__main__":
    main()
