"""Measurements: node density (5.3), kinetic energy, profiles, Ghia errors, vortex centre."""
import numpy as np

from .equations import kernel_sums
from .neighbours import neighbour_list


def _sums(sim, qpts, weight, values):
    """Kernel sums of the current particles (fluid + ghosts) at the query points."""
    pos_all = sim.nb[5]
    lo, hi = sim.lo, sim.hi
    r = 2.0 * sim.h
    start, idx = neighbour_list(qpts, qpts.shape[0], pos_all, pos_all.shape[0],
                                lo[0] - r, lo[1] - r, hi[0] + r, hi[1] + r, r, False)
    return kernel_sums(qpts, qpts.shape[0], start, idx, pos_all, weight, values, sim.h)


def node_density(sim):
    """rho at the n x n regular nodes: sum_b m_b W(r_node - r_b) over fluid and ghosts, /rho0."""
    s0, _ = _sums(sim, sim.nodes, sim.nb[10], np.zeros((sim.nb[5].shape[0], 0)))
    return s0 / sim.rho0


def density_stats(sim):
    """Mean density and RMS of its fluctuation on the nodes, eq. (5.3), both / rho0."""
    r = node_density(sim)
    return float(r.mean()), float(np.sqrt(np.mean((r - r.mean()) ** 2)))


def kinetic_energy(sim):
    return float(0.5 * np.sum(sim.m * np.sum(sim.vel ** 2, axis=1)))


def interpolate_velocity(sim, pts):
    """Shepard-normalised SPH interpolation (2.8) of the velocity at pts, ghosts included
    (with their no-slip velocities, so that walls are seen at their own speed)."""
    vol = sim.nb[10] / sim.nb[8]
    s0, s = _sums(sim, pts, vol, sim.nb[7])
    return s / np.maximum(s0, 1e-300)[:, None]


def binned_mean(values, coord, edges):
    """Mean of values in the bins [edges[k], edges[k+1])."""
    k = np.clip(np.searchsorted(edges, coord, side="right") - 1, 0, len(edges) - 2)
    total = np.bincount(k, weights=values, minlength=len(edges) - 1)
    count = np.bincount(k, minlength=len(edges) - 1)
    return total / np.maximum(count, 1)


def couette_profile(sim):
    """u_x averaged over x in bins of width dx, and the exact series (6.5) at the bin centres."""
    edges = np.arange(sim.n_side + 1) * sim.dx
    centres = 0.5 * (edges[1:] + edges[:-1])
    ux = binned_mean(sim.vel[:, 0], sim.pos[:, 1], edges)
    sc = sim.scene
    exact = sc.exact(centres, sim.t, w=sc.walls["top"][0], L=sc.L, nu=sim.nu)
    return {"y_bin": centres}, {"ux": (("y_bin",), ux), "ux_exact": (("y_bin",), exact)}


def couette_summary(ds):
    """Max deviation (6.7) over the channel at each output time."""
    err = np.abs(ds["ux"] - ds["ux_exact"]).max("y_bin")
    out = {f"max_error_t{t:g}": float(e) for t, e in zip(ds["t_out"].values, err.values)}
    out["max_error"] = float(err.values[-1])
    return out
