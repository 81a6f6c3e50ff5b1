"""An independent, transient reference for the lid-driven cavity: the incompressible
Navier-Stokes equations in vorticity / stream-function form on a uniform (M + 1)^2 grid.

Ghia et al. (1982) tabulate the steady state only; this answers what their tables cannot:
how the flow started from rest evolves, its kinetic energy E(t), and when it is steady
(the steady-state indicator of ``diagnostics.steady_rate`` on the same samples). Not SPH,
and sharing none of its code but the indicator, so it can check the particle runs.

    d omega/dt + u . grad omega = nu lap omega,   lap psi = -omega,
    u = d psi/dy, v = -d psi/dx;

second-order central differences, Thom's wall vorticity (psi = 0 on the walls, the lid
moving at U), SSP Runge-Kutta 3 in time, and the Poisson equation for psi solved exactly
(type-I discrete sine transform). Non-dimensional: L = U = 1, nu = 1/Re.
"""
import math
import time

import numpy as np

from . import field
from .diagnostics import N_LINE, STEADY_WINDOW, ruler_errors, steady_indicator
from ..provenance import versions
from ..runner.io import annotate

MAX_CELLS = 2048


def check_cells(m):
    """The grid size the reference accepts (``sphstudy reference --cells`` and the config's
    ``reference.cells``): ValueError with the reason otherwise."""
    if not 8 <= m <= MAX_CELLS:
        raise ValueError(f"cells (grid cells per side) must be 8 to {MAX_CELLS} (each "
                         f"doubling costs 8x the time: 512 took 51 min), got {m}")


MAX_STEPS = 10 ** 7
MAX_SAMPLES = 10 ** 6


def check_run(m, re, t_end, sample_dt=0.5, out_every=5.0):
    """ValueError with the reason unless ``solve(m, re, t_end, ...)`` is bounded: the grid
    (``check_cells``), Re, the times, and at most MAX_STEPS time steps and MAX_SAMPLES
    samples (t_end = 1e300 asked NumPy for an array beyond its maximum size). Checked before
    any work."""
    check_cells(m)
    if not 0 < re < math.inf:
        raise ValueError(f"Re must be a finite number > 0, got {re}")
    if not all(0 < v < math.inf for v in (t_end, sample_dt, out_every)):
        raise ValueError("t_end, sample_dt and out_every must be finite numbers > 0")
    dt = time_step(1.0 / m, 1.0 / re)       # 0.0 for a subnormal Re (nu overflows)
    steps = t_end / dt if dt > 0 else math.inf
    if steps > MAX_STEPS or t_end / sample_dt > MAX_SAMPLES:
        raise ValueError(f"t_end = {t_end:g} takes {steps:.2g} steps of dt = {dt:.3g} "
                         f"and {t_end / sample_dt:.2g} samples (at most {MAX_STEPS:.0e} and "
                         f"{MAX_SAMPLES:.0e})")


def time_step(d, nu):
    """The RK3 step on a grid of spacing d at viscosity nu: diffusion (real axis,
    8 nu / d^2 <= 2.5 / dt) and central convection (imaginary axis, |u| + |v| <= 2 with
    sqrt(3) of margin), each with a margin."""
    return min(0.2 * d ** 2 / nu, 0.5 * d)


class CavityFD:
    """The square cavity, lid y = 1 moving at +1, on an (M + 1)^2 node grid of spacing 1/M."""

    def __init__(self, m, re):
        check_cells(m)
        if not 0 < re < math.inf:
            raise ValueError(f"Re must be a finite number > 0, got {re}")
        self.m, self.re, self.nu, self.d = m, float(re), 1.0 / re, 1.0 / m
        self.eig = field.laplacian_eigenvalues(m, self.d)   # kept: a solve per RK stage
        self.dt = time_step(self.d, self.nu)
        self.omega = np.zeros((m + 1, m + 1))       # [j, i]: y = j d, x = i d
        self.psi = np.zeros_like(self.omega)
        self.t = 0.0

    def stream_function(self, omega):
        """psi of lap psi = -omega, psi = 0 on the walls, with the wall vorticity of Thom's
        formula set in place on omega's boundary."""
        psi = field.stream_function(omega, self.d, self.eig)
        d2 = self.d ** 2
        omega[0, :] = -2.0 * psi[1, :] / d2
        omega[-1, :] = -2.0 * (psi[-2, :] + self.d) / d2      # the lid: d psi/dy = U = 1
        omega[:, 0] = -2.0 * psi[:, 1] / d2
        omega[:, -1] = -2.0 * psi[:, -2] / d2
        return psi

    def _rate(self, omega):
        psi = self.stream_function(omega)
        d = self.d
        u = (psi[2:, 1:-1] - psi[:-2, 1:-1]) / (2 * d)
        v = -(psi[1:-1, 2:] - psi[1:-1, :-2]) / (2 * d)
        c = omega[1:-1, 1:-1]
        wx = (omega[1:-1, 2:] - omega[1:-1, :-2]) / (2 * d)
        wy = (omega[2:, 1:-1] - omega[:-2, 1:-1]) / (2 * d)
        lap = (omega[1:-1, 2:] + omega[1:-1, :-2] + omega[2:, 1:-1] + omega[:-2, 1:-1]
               - 4.0 * c) / d ** 2
        r = np.zeros_like(omega)
        r[1:-1, 1:-1] = self.nu * lap - u * wx - v * wy
        return r

    def advance(self, t_stop):
        """SSP-RK3 steps of self.dt (the last one shortened) up to t_stop."""
        w = self.omega
        while self.t < t_stop - 1e-12:
            h = min(self.dt, t_stop - self.t)
            w1 = w + h * self._rate(w)
            w2 = 0.75 * w + 0.25 * (w1 + h * self._rate(w1))
            w = w / 3.0 + (2.0 / 3.0) * (w2 + h * self._rate(w2))
            self.t += h
        self.omega = w
        self.psi = self.stream_function(w)

    def velocity(self):
        """(u, v) on the nodes, the walls at their own velocity (the lid corners at 1/2)."""
        u = np.gradient(self.psi, self.d, axis=0)
        v = -np.gradient(self.psi, self.d, axis=1)
        return field.impose_walls(u, v)

    def kinetic_energy(self):
        """E = 1/2 int |u|^2 dA by the trapezoidal rule (rho0 = 1)."""
        return field.kinetic_energy(*self.velocity(), self.d)

    def measures(self):
        """The whole-field measures (``field.measures``) of the state, on this grid with its
        own stream function and vorticity (Thom's on the walls)."""
        u, v = self.velocity()
        return field.measures(u, v, self.d, psi=self.psi, omega=self.omega)

    def centrelines(self, s):
        """u along x = 1/2 and v along y = 1/2 at the points s (linear interpolation)."""
        u, v = self.velocity()
        g = np.linspace(0.0, 1.0, self.m + 1)
        mid = lambda f: np.array([np.interp(0.5, g, row) for row in f])  # noqa: E731
        return np.interp(s, g, mid(u)), np.interp(s, g, mid(v.T))


def solve(m=256, re=1000.0, t_end=55.0, sample_dt=0.5, out_every=5.0):
    """Run the cavity from rest to t_end. Returns an xarray Dataset with the kinetic energy
    and the steady-state indicator at every sample_dt (window STEADY_WINDOW * t_end, as the
    SPH runs) and the centreline profiles ``u_vertical`` / ``v_horizontal`` (129 points, as
    the SPH runs) every out_every and at t_end, with the whole-field measures there
    (``field.measures``: psi_min, the vortex and corner-eddy centres, ...) and, at t_end,
    the velocity, stream function and vorticity on the measuring grid (``u_field``,
    ``v_field``, ``psi_field``, ``omega_field``; on the grid itself where FIELD_CELLS does
    not divide m)."""
    import xarray as xr
    check_run(m, re, t_end, sample_dt, out_every)
    start = time.perf_counter()
    fd = CavityFD(m, re)
    outs = set(np.round(np.append(np.arange(out_every, t_end, out_every), t_end), 9))
    # every sample_dt, and at every output time and t_end whether or not on that spacing
    times = np.unique(np.round(np.concatenate(
        [np.arange(0.0, t_end, sample_dt), sorted(outs)]), 9))
    s = np.linspace(0.0, 1.0, N_LINE)
    energy, prof_t, prof_u, prof_v, meas = [], [], [], [], []
    for t in times:
        fd.advance(t)
        energy.append(fd.kinetic_energy())
        if round(t, 9) in outs:
            u, v = fd.centrelines(s)
            prof_t.append(t)
            prof_u.append(u)
            prof_v.append(v)
            meas.append(fd.measures())
    energy = np.array(energy)
    u, v = fd.velocity()
    cells = field.FIELD_CELLS if m % field.FIELD_CELLS == 0 else m
    grid = {f"{k}_field": (("y_field", "x_field"), field.subsample(f, cells))
            for k, f in (("u", u), ("v", v), ("psi", fd.psi), ("omega", fd.omega))}
    indicator = steady_indicator(times, energy, STEADY_WINDOW * t_end)
    ds = xr.Dataset(
        {"kinetic_energy": (("t_sample",), energy),
         "steady_indicator": (("t_sample",), indicator),
         "u_vertical": (("t_out", "y_line"), np.array(prof_u)),
         "v_horizontal": (("t_out", "x_line"), np.array(prof_v)),
         **{k: (("t_out",), np.array([m_[k] for m_ in meas])) for k in meas[0]},
         **grid},
        coords={"t_sample": times, "t_out": np.array(prof_t), "y_line": s, "x_line": s,
                "y_field": field.nodes(cells), "x_field": field.nodes(cells)},
        attrs={"scene": "cavity", "method": "fd_vorticity_streamfunction", "grid": m + 1,
               "Re": float(re), "dt": fd.dt, "t_end": float(t_end),
               "steady_indicator_final": float(indicator[-1]), **meas[-1]})
    ds.attrs.update(ruler_errors(ds, re))
    ds.attrs.update(versions(), wall_time_s=time.perf_counter() - start)
    return annotate(ds, f"sphstudy: cavity flow, finite-difference vorticity-stream function "
                        f"reference on {m}^2 cells, Re = {re:g}")
