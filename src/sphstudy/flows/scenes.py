"""Scenes are data: geometry, walls, defaults and reference solutions of each test case.

A scene never touches the solver: it declares its box, which sides are walls (and their
velocities) and which are periodic, an optional body force, its default parameters (the
paper's), the initial lattice, and what it measures at output times.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from . import diagnostics
from ..core.ghosts import BOTTOM, LEFT, RIGHT, TOP

SIDES = {"left": LEFT, "right": RIGHT, "bottom": BOTTOM, "top": TOP}


@dataclass(frozen=True)
class Scene:
    name: str
    description: str
    walls: dict                      # side name -> wall velocity (ux, uy); others periodic
    U: float = 1.0                   # reference velocity (lid / wall speed)
    L: float = 1.0                   # box side and reference length
    Re: float = 1.0
    t_end: float = 1.0
    t_out: tuple = ()
    paper_dt: dict = field(default_factory=dict)   # method -> the paper's time step
    force: object = None             # nu -> body force (fx, fy) per unit mass; None: none
    profile: object = None           # sim -> (coords, {name: (dims, values)}) at t_out
    summary: object = None           # (Dataset, sim) -> {attribute: value} at the end
    exact: object = None             # (y, t, nu) -> exact u_x(y, t), where known
    exact_terms: object = None       # (t, nu) -> about how many series terms exact sums
    initial: object = None           # (pos, t, nu, rho0) -> (vel, p); None: at rest, p = 0
    series: object = None            # sim -> {name: value}, more time series at each sample
    final_field: object = None       # sim -> (coords, {name: (dims, values)}) at the end

    @property
    def periodic(self):
        px = "left" not in self.walls and "right" not in self.walls
        py = "bottom" not in self.walls and "top" not in self.walls
        return np.array([px, py])

    def wall_arrays(self):
        on = np.zeros(4, np.bool_)
        vel = np.zeros((4, 2))
        for side, uw in self.walls.items():
            on[SIDES[side]] = True
            vel[SIDES[side]] = uw
        return on, vel

    def lattice(self, n):
        """n x n particles on the square lattice of spacing dx = L/n, cell-centred."""
        dx = self.L / n
        c = (np.arange(n) + 0.5) * dx
        x, y = np.meshgrid(c, c)
        return np.column_stack([x.ravel(), y.ravel()]), dx


def couette_exact(y, t, w=1.0, L=1.0, nu=1.0, tol=1e-12):
    """Start-up Couette flow, eq. (6.5): the series summed until its terms fall below tol.

    At t <= 0 the initial state (fluid at rest, wall at y = L moving at w) is returned.
    """
    y = np.asarray(y, float)
    if t <= 0.0:
        return np.where(y >= L, w, 0.0)
    u = w * y / L
    k = 1
    while True:
        amp = 2.0 * w / (k * math.pi) * math.exp(-nu * k * k * math.pi ** 2 * t / L ** 2)
        if amp < tol:
            return u
        u = u + amp * (-1) ** k * np.sin(k * math.pi * y / L)
        k += 1


def couette_terms(t, nu, tol=1e-12):
    """About how many terms ``couette_exact`` sums at t > 0 (it stops at the first below
    tol): k with exp(-nu k^2 pi^2 t) = tol k pi / 2 is at most sqrt(ln(2 / (pi tol)) /
    (nu pi^2 t)), and never more than 2 / (pi tol). It grows as sqrt(Re / t): params
    refuses a run whose analysis this would make unbounded."""
    most = 2.0 / (math.pi * tol)
    k = math.sqrt(max(math.log(most), 0.0) / (nu * math.pi ** 2 * t)) if nu * t > 0 else most
    return min(k, most)


def poiseuille_exact(y, t, f=8.0, L=1.0, nu=1.0, tol=1e-12):
    """Start-up Poiseuille flow between resting walls y = 0 and y = L, driven from rest by
    the body force f along x (Morris, Fox & Zhu 1997, eq. 21):

        u = f/(2 nu) y (L - y)
            - sum_{k odd} 4 f L^2 / (nu pi^3 k^3) sin(k pi y / L) exp(-nu k^2 pi^2 t / L^2),

    the series summed until its terms fall below tol. Steady centreline speed f L^2/(8 nu).
    """
    y = np.asarray(y, float)
    u = 0.5 * f / nu * y * (L - y)
    k = 1
    while True:
        amp = 4.0 * f * L * L / (nu * math.pi ** 3 * k ** 3)
        amp *= math.exp(-nu * k * k * math.pi ** 2 * max(t, 0.0) / L ** 2)
        if amp < tol:
            return u
        u = u - amp * np.sin(k * math.pi * y / L)
        k += 2


COUETTE = Scene(
    name="couette",
    description="start-up Couette flow between a resting wall (y=0) and a wall moving at "
                "w=1 (y=1), periodic in x, Re=1 (section 6.1)",
    walls={"bottom": (0.0, 0.0), "top": (1.0, 0.0)},
    Re=1.0, t_end=0.25, t_out=(0.01, 0.02, 0.05, 0.1, 0.25),
    profile=diagnostics.channel_profile, summary=diagnostics.channel_summary,
    exact=lambda y, t, nu: couette_exact(y, t, w=1.0, L=1.0, nu=nu),
    exact_terms=couette_terms,
)

def poiseuille_force(nu, U=1.0, L=1.0):
    """The body force f = 8 nu U / L^2 whose steady Poiseuille flow has centreline speed U."""
    return 8.0 * nu * U / (L * L)


# Not in the paper: the one scene with a body force (U is the steady centreline speed at
# every Re), to check that term against an exact solution.
POISEUILLE = Scene(
    name="poiseuille",
    description="start-up Poiseuille flow between resting walls y=0 and y=1, periodic in x, "
                "driven by the body force f = 8 nu U / L^2 along x (steady centreline speed "
                "U = 1), Re=1 (Morris, Fox & Zhu 1997)",
    walls={"bottom": (0.0, 0.0), "top": (0.0, 0.0)},
    Re=1.0, t_end=0.5, t_out=(0.02, 0.05, 0.1, 0.25, 0.5),
    force=lambda nu: (poiseuille_force(nu), 0.0),
    profile=diagnostics.channel_profile, summary=diagnostics.channel_summary,
    exact=lambda y, t, nu: poiseuille_exact(y, t, f=poiseuille_force(nu), L=1.0, nu=nu),
)

CAVITY = Scene(
    name="cavity",
    description="lid-driven cavity, lid y=1 moving at w=1, Re=1000 (section 6.2)",
    walls={"left": (0.0, 0.0), "right": (0.0, 0.0), "bottom": (0.0, 0.0), "top": (1.0, 0.0)},
    Re=1000.0, t_end=55.0, t_out=tuple(float(t) for t in range(5, 56, 5)),
    paper_dt={"wcsph": 3.25e-5, "isph": 3.25e-3, "isph_pps": 3.25e-3},   # ISPH's for its PPS
    profile=diagnostics.cavity_profile, summary=diagnostics.cavity_summary,
    final_field=diagnostics.cavity_field,
)

def taylor_green_exact(pos, t, nu, rho0=1.0, U=1.0, L=1.0):
    """The Taylor-Green vortex in the periodic square of side L (Taylor & Green 1937):

        u = -U e^(bt) cos(2 pi x / L) sin(2 pi y / L),
        v =  U e^(bt) sin(2 pi x / L) cos(2 pi y / L),
        p = -rho0 U^2 e^(2bt) (cos(4 pi x / L) + cos(4 pi y / L)) / 4,

    b = -8 pi^2 nu / L^2: an exact solution of the Navier-Stokes equations, whose nonlinear
    term a pressure gradient balances. Returns (vel (n, 2), p (n,)) at the points pos."""
    k = 2.0 * math.pi / L
    f = U * math.exp(taylor_green_rate(nu, L) * t)
    x, y = pos[:, 0], pos[:, 1]
    vel = np.column_stack([-f * np.cos(k * x) * np.sin(k * y),
                           f * np.sin(k * x) * np.cos(k * y)])
    p = -0.25 * rho0 * f * f * (np.cos(2 * k * x) + np.cos(2 * k * y))
    return vel, p


def taylor_green_rate(nu, L=1.0):
    """The decay rate b = -8 pi^2 nu / L^2 of the Taylor-Green velocity, e^(bt)."""
    return -8.0 * math.pi ** 2 * nu / (L * L)


# Not in the paper: the scene without walls (issue: the schemes side by side), where schemes
# differ by the disorder they let the particles take; the peer PySPH's taylor_green example
# (nx = 50, Re = 100, t = 5) and its metrics (diagnostics.taylor_green_series).
TAYLOR_GREEN = Scene(
    name="taylor_green",
    description="Taylor-Green vortex, periodic unit square, U=1, Re=100, decaying as "
                "exp(-8 pi^2 t / Re) (Taylor & Green 1937)",
    walls={},
    Re=100.0, t_end=5.0, t_out=(1.0, 2.0, 3.0, 4.0, 5.0),
    initial=lambda pos, t, nu, rho0: taylor_green_exact(pos, t, nu, rho0),
    series=diagnostics.taylor_green_series, summary=diagnostics.taylor_green_summary,
)

SCENES = {s.name: s for s in (COUETTE, CAVITY, POISEUILLE, TAYLOR_GREEN)}
