"""Rule figures: the paper's Figs. 4-6, 8-11, the cavity flow field and its approach to
steady state against the finite-difference reference."""
import os
import sys

import matplotlib
import xarray as xr

from sphstudy.runner.io import atomic
from sphstudy.study import plots

matplotlib.use("Agg")      # files only: no display

sys.stderr = open(snakemake.log[0], "w")
runs = [xr.load_dataset(p) for p in snakemake.input.runs]
reference = [xr.load_dataset(p) for p in snakemake.input.reference]
by_scene = {s: [d for d in runs if d.attrs["scene"] == s] for s in ("couette", "cavity")}
couette, cavity = by_scene["couette"], by_scene["cavity"]
# Figs. 6 and 11 draw ISPH on both Poisson solvers where the campaign solvers ran the other
solvers = [xr.load_dataset(p) for p in snakemake.input.solvers]
other = {s: [d for d in solvers if d.attrs["scene"] == s] for s in ("couette", "cavity")}
largest = max((d.attrs["n_particles"] for d in couette), default=0)
made = {
    "fig04_couette_profiles": lambda: plots.couette_profiles(
        [d for d in couette if d.attrs["n_particles"] == largest]),
    "fig05_couette_density": lambda: plots.density_history(couette, "Couette"),
    "fig06_couette_cpu_time": lambda: plots.cpu_time(couette + other["couette"], "Couette"),
    "fig08_cavity_wcsph_ghia": lambda: plots.cavity_ghia(
        [d for d in cavity if d.attrs["method"] == "wcsph"], "wcsph"),
    "fig09_cavity_isph_ghia": lambda: plots.cavity_ghia(
        [d for d in cavity if d.attrs["method"] == "isph"], "isph"),
    "fig10_cavity_density": lambda: plots.density_history(cavity, "Lid-driven cavity"),
    "fig11_cavity_cpu_time": lambda: plots.cpu_time(cavity + other["cavity"],
                                                     "Lid-driven cavity"),
    "cavity_flow": lambda: plots.cavity_flow(cavity),
    "cavity_steady": lambda: plots.cavity_steady(cavity, *reference),
    "cavity_divergence": lambda: plots.divergence(cavity, "Lid-driven cavity"),
}
for path in snakemake.output:
    name = os.path.splitext(os.path.basename(path))[0]
    fig = made[name]()
    with atomic(path) as tmp:
        fig.savefig(tmp, dpi=110)
