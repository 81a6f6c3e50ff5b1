"""Centreline velocities of the lid-driven cavity: Ghia, Ghia & Shin (1982), the paper's
reference, and the spectral Re = 1000 benchmark of Botella & Peyret (1998), the ruler.

Source: U. Ghia, K. N. Ghia, C. T. Shin, "High-Re solutions for incompressible flow using
the Navier-Stokes equations and a multigrid method", J. Comput. Phys. 48 (1982) 387-411,
Table I (u along x = 0.5) and Table II (v along y = 0.5), the published five-decimal values
unchanged (package data ``data/ghia1982_*.csv``). Entries that do not fit their neighbours
(misprints) are flagged and left out of error norms.

Source of the ruler: O. Botella, R. Peyret, "Benchmark spectral results on the lid-driven
cavity flow", Computers & Fluids 27 (1998) 421-433, Tables 9 and 10 (Chebyshev collocation,
N = 160; velocities to 7 decimals) at Ghia's 17 points (package data
``data/botella1998_re1000_*.csv``), converted to the +x lid used here (in the paper the lid
moves in -x: u changes sign and the Table 10 abscissae become 1 - x). Ghia's Re = 1000
values differ from it by rms 0.0037 (u) and 0.0100 (v) over the interior points
(``tests/test_cavity.py``): below that size of error, runs are ranked against this table.
"""
import functools
from importlib import resources

import numpy as np
import pandas as pd

REYNOLDS = (100, 400, 1000, 3200, 5000, 7500, 10000)
# (table, Re, coordinate) of printed entries that are almost certainly misprints
SUSPECT = {("u", 3200, 0.4531), ("u", 10000, 0.5000), ("v", 400, 0.9063)}


@functools.lru_cache(maxsize=None)
def _read(name):
    with resources.files("sphstudy.flows").joinpath(f"data/{name}").open() as fh:
        return pd.read_csv(fh)


def _table(name):
    """A package data table, read once per process (the series table asks for each ruler at
    every output time of every run); a copy, so that no caller changes the cached one."""
    return _read(name).copy()


def tabulated(re):
    """Whether Ghia et al. tabulate the Reynolds number re (an integer of REYNOLDS)."""
    return float(re) == int(re) and int(re) in REYNOLDS


def ghia(re, table):
    """(coordinate, value, usable) for table 'u' (u at x = 0.5 against y) or 'v' (v at
    y = 0.5 against x); ``usable`` is False at the walls and at the suspect entries."""
    if int(re) not in REYNOLDS:
        raise ValueError(f"Ghia et al. tabulate Re in {REYNOLDS}, not {re}")
    if table == "u":
        df, coord = _table("ghia1982_u_vertical_centerline.csv"), "y"
    elif table == "v":
        df, coord = _table("ghia1982_v_horizontal_centerline.csv"), "x"
    else:
        raise ValueError("table must be 'u' or 'v'")
    c = df[coord].to_numpy(float)
    val = df[f"Re{int(re)}"].to_numpy(float)
    usable = (c > 0.0) & (c < 1.0)
    usable &= ~np.array([(table, int(re), round(x, 4)) in SUSPECT for x in c])
    return c, val, usable


BOTELLA_RE = 1000


def botella(table):
    """(coordinate, value, usable) of the spectral Re = 1000 solution for table 'u' (u at
    x = 0.5 against y) or 'v' (v at y = 0.5 against x); ``usable`` is False at the walls."""
    if table not in ("u", "v"):
        raise ValueError("table must be 'u' or 'v'")
    coord = "y" if table == "u" else "x"
    line = "u_vertical" if table == "u" else "v_horizontal"
    df = _table(f"botella1998_re1000_{line}_centerline.csv")
    c = df[coord].to_numpy(float)
    return c, df[table].to_numpy(float), (c > 0.0) & (c < 1.0)


def global_values():
    """{quantity: value} of the steady Re = 1000 flow (package data
    ``data/re1000_global.csv``, with its sources): the stream-function minimum psi_min
    (lid +x), the primary-vortex centre (vortex_x, vortex_y) and the vorticity magnitude
    there, from Botella & Peyret (1998), and the kinetic energy 1/2 int |u|^2 dA of Bruneau
    & Saad (2006)."""
    df = _table("re1000_global.csv")
    return dict(zip(df["quantity"], df["value"].astype(float)))


def global_errors(psi_min, vortex_x, vortex_y, kinetic_energy):
    """A Re = 1000 cavity state's whole-field errors against ``global_values``: psi_min and
    the kinetic energy relative (psi_min_error, ke_error: value / reference - 1) and the
    distance of the primary-vortex centre from the reference one (vortex_distance, in L)."""
    ref = global_values()
    return {"psi_min_error": psi_min / ref["psi_min"] - 1.0,
            "ke_error": kinetic_energy / ref["kinetic_energy"] - 1.0,
            "vortex_distance": float(np.hypot(vortex_x - ref["vortex_x"],
                                              vortex_y - ref["vortex_y"]))}


# Primary-vortex centre at Re = 1000 (Ghia et al. 1982, Table V)
VORTEX_RE1000 = (0.5313, 0.5625)
