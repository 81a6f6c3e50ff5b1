"""The pull of ISPH's approximate projection on the cavity at Re = 1000, N = 3600: how far
the projection step of ``isph_best`` (config.yaml) moves the flow a run should hold.

The finite-difference reference at t = 55 (``results/reference/cavity_fd.nc``, the
velocity on its measuring grid, bilinearly interpolated) is set on the final particles of
an ``isph_best`` run (two round-off realisations, ``jitter`` 1e-6 dx, seeds 1 and 2, as
``best_sweep.py`` runs them), and the projection step is repeated with the particles held
still (a step of 1e-7, no viscosity, no shifting) until it stops changing the velocity.
An exact projection would leave a divergence-free field where it is; the SPH divergence
(3.8) at the nodes reads part of this one as divergence (the shear beside the lid on a
sheared arrangement of particles, the lid's corners) and removes it. A run applies the
step once per time step, so the pull acts at a rate that grows as dt falls, as the best
set's kinetic-energy error does when its step is halved (``best_sweep.csv``, "dt half").
Reported for the set's source (``isph_divergence: sph``) and the grid's face
divergence (``grid``): the rms over the particles of the change, per component, and over
the interior only (the particles more than 0.1 from every wall), the change after the
first step, the change of the kinetic energy per unit mass, and the rms of (3.8) of the
reference's field at the nodes (the row next to the lid, and the interior) on the run's
particles and on the initial lattice.

    python benchmarks/projection_pull.py [--keep DIR] [--reference FILE]

Writes results/benchmarks/projection_pull.csv.
"""
import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from best_sweep import BASE, ROOT, SEEDS, run_file
from sphstudy.methods.poisson import grid_sums, node_divergence
from sphstudy.runner.io import atomic
from sphstudy.runner.loop import Simulation, initial_positions
from sphstudy.runner.params import resolve

N, STEPS, DT, EDGE = 3600, 40, 1e-7, 0.1


def interior(x, y):
    """Points more than EDGE from every wall of the unit box."""
    return np.minimum(np.minimum(x, 1.0 - x), np.minimum(y, 1.0 - y)) > EDGE


def node_divergence_rms(sim):
    """(lid row, interior) rms of the SPH divergence (3.8) at the Poisson nodes of the
    velocity sim's particles hold: the nodes' row next to the lid, and those more than EDGE
    from every wall."""
    st = sim.method_state
    lists, grid = sim.lists, st.grid
    rc = 2.0 * sim.h + sim.skin
    sim.refresh_ghosts()
    s0, s, g = grid_sums(grid.nodes, grid.ngx, grid.ngy, lists.all.pos, st.cells,
                         sim.lo[1] - rc, rc, lists.all.m / lists.all.rho, lists.all.vk,
                         sim.h, moments=True)
    div = node_divergence(s0, s, g).reshape(grid.ngy, grid.ngx)
    inner = interior(*(grid.nodes[:, c].reshape(div.shape) for c in (0, 1)))
    return float(np.sqrt(np.mean(div[-1] ** 2))), float(np.sqrt(np.mean(div[inner] ** 2)))


def projector(x, y, rho, reference, divergence="sph"):
    """A still ISPH simulation of the set (no viscosity, no shifting; the source of (4.7)
    ``divergence``) at particles (x, y) holding the reference's velocity there, and that
    velocity."""
    sc, side, prm = resolve("cavity", "isph", N, {**BASE, "Re": 1e12, "shifting": 0.0,
                                                  "isph_divergence": divergence})
    sim = Simulation(sc, "isph", side, prm)
    grid = (reference["y_field"].values, reference["x_field"].values)
    vel = np.column_stack([RegularGridInterpolator(grid, reference[k].values)(np.c_[y, x])
                           for k in ("u_field", "v_field")])
    sim.load_state(np.column_stack([x, y]), vel, rho * sim.rho0)
    sim.method.prime(sim)
    return sim, vel


def pull(run, reference, divergence):
    """The projection's pull on the reference field at run's particles."""
    x, y = run["x"].values, run["y"].values
    sim, vel = projector(x, y, run["rho"].values, reference, divergence)
    first = None
    for step in range(STEPS):
        sim.method.advance(sim, 1, DT)
        if step == 0:
            now = sim.fluid.vel[np.argsort(sim.fluid.pid)]
            first = float(np.sqrt(np.mean(np.sum((now - vel) ** 2, axis=1))))
    now = sim.fluid.vel[np.argsort(sim.fluid.pid)]
    change = now - vel
    inner = interior(x, y)
    return {"isph_divergence": divergence,
            "pull_u_rms": float(np.sqrt(np.mean(change[:, 0] ** 2))),
            "pull_v_rms": float(np.sqrt(np.mean(change[:, 1] ** 2))),
            "pull_u_interior": float(np.sqrt(np.mean(change[inner, 0] ** 2))),
            "pull_v_interior": float(np.sqrt(np.mean(change[inner, 1] ** 2))),
            "first_step_rms": first,
            "ke_change": float(0.5 * np.mean(np.sum(now ** 2 - vel ** 2, axis=1)))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", default=None,
                    help="folder for the two runs' files (default: a temporary one)")
    ap.add_argument("--reference", default=str(ROOT / "results/reference/cavity_fd.nc"),
                    help="the finite-difference reference file (`snakemake --cores 1 "
                         "results/reference/cavity_fd.nc` makes it)")
    args = ap.parse_args()
    if not Path(args.reference).exists():
        sys.exit(f"projection_pull: no reference file {args.reference} "
                 "(`snakemake --cores 1 results/reference/cavity_fd.nc`)")
    reference = xr.open_dataset(args.reference)
    # (3.8) of the field on the initial lattice, whose arrangement is not sheared
    lattice = initial_positions(resolve("cavity", "isph", N, {})[0], round(np.sqrt(N)))[0]
    lat_lid, lat_inner = node_divergence_rms(projector(*lattice.T, np.ones(N), reference)[0])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or tmp
        Path(folder).mkdir(parents=True, exist_ok=True)
        for seed in SEEDS:
            run = xr.open_dataset(run_file("base", seed, folder))
            div_lid, div_inner = node_divergence_rms(projector(
                run["x"].values, run["y"].values, run["rho"].values, reference)[0])
            for div in ("sph", "grid"):
                rows.append({"seed": seed, **pull(run, reference, div),
                             "div_lid_row": div_lid, "div_interior": div_inner,
                             "lattice_div_lid_row": lat_lid,
                             "lattice_div_interior": lat_inner})
    df = pd.DataFrame(rows)
    with atomic(ROOT / "results" / "benchmarks" / "projection_pull.csv") as tmp:
        df.to_csv(tmp, index=False, float_format="%.6g")
    print(df.to_string(float_format=lambda v: f"{v:.4g}"))


if __name__ == "__main__":
    main()
