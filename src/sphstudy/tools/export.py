"""``sphstudy export RUN.nc --vtk DIR``: the particles of a run file as VTK unstructured-grid
files (``.vtu``, one vertex cell per particle, written by meshio) and a ParaView collection
``<stem>.pvd`` that gives each file its time: ParaView opens the .pvd as one time series.

A file written with ``snapshots=true`` gives one .vtu per output time; any other, one of
the final state. Point data: velocity (u, v, 0), u, v, speed, rho (/ rho0), p, and the
particle index, in the run's non-dimensional units (lengths L, velocities U)."""
import os
from xml.sax.saxutils import quoteattr

import numpy as np

from ..runner.io import atomic
from .states import states


def vtk(ds, folder, stem):
    """Write the .vtu files and the .pvd collection of ``ds`` in ``folder``; the paths, the
    collection first. Each file is written atomically."""
    import meshio
    found = states(ds)                  # no particles: refused before the folder is made
    os.makedirs(folder, exist_ok=True)
    index = ds["particle"].values.astype(np.int32)
    written, entries = [], []
    for k, (t, st) in enumerate(found):
        n = st["x"].size
        points = np.column_stack([st["x"], st["y"], np.zeros(n)])
        data = {"velocity": np.column_stack([st["u"], st["v"], np.zeros(n)]),
                "u": st["u"], "v": st["v"], "speed": np.hypot(st["u"], st["v"]),
                "rho": st["rho"], "p": st["p"], "particle": index}
        name = f"{stem}_{k:04d}.vtu"
        mesh = meshio.Mesh(points, [("vertex", np.arange(n).reshape(-1, 1))], point_data=data)
        with atomic(os.path.join(folder, name)) as tmp:
            meshio.write(tmp, mesh, file_format="vtu")
        written.append(os.path.join(folder, name))
        entries.append(f'    <DataSet timestep="{t!r}" part="0" file={quoteattr(name)}/>')
    pvd = os.path.join(folder, f"{stem}.pvd")
    with atomic(pvd) as tmp, open(tmp, "w") as fh:
        fh.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                 "  <Collection>\n" + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")
    return [pvd, *written]
