"""Truly incompressible SPH (section 4.2): the projection method of the paper's
Incompressible Predictor-Corrector, with the pressure Poisson equation (4.7) on a regular
grid of N/4 nodes (``poisson.py``).

One step, in this order (all at the positions x^n):

1. predictor (4.4): u* = u^n + dt (nu lap u^n + f), viscous term (3.13) with the no-slip
   ghost velocities of u^n;
2. the source of (4.7) at the grid nodes, div u* (``isph_divergence``):
   ``sph`` (the default): the paper's SPH divergence in its difference form (3.8),
   sum_b V_b (u*_b - u*_q) . grad_q W_qb, with u*_q the Shepard interpolation (2.8), over
   the fluid and all its ghosts with their kinematic velocities (5.1): a wall's images
   reverse the normal velocity, so a flux into the wall shows as convergence beside it;
   ``grid``: u* Shepard-interpolated to the nodes from the fluid and its periodic copies,
   averaged onto the cell faces (zero normal velocity on wall faces) and balanced per
   cell -- with ``isph_gradient: grid`` the exact discrete projection at the grid scale;
3. (4.7) with rho = rho0: lap p = rho0 div u* / dt on the five-point stencil, Neumann at
   walls, periodic where the scene is;
4. correction (4.5): u^(n+1) = u* - dt/rho ∇p, with ∇p/rho the SPH pressure term (3.12)
   of the grid pressure interpolated to the particles and their ghosts (5.1), gauged to
   p >= 0 (``isph_gradient: sph``, the paper's SPH form: the default); or the grid's own
   face gradients interpolated bilinearly to the particles (``isph_gradient: grid``; with
   ``isph_divergence: grid`` the exact discrete projection at the grid scale, which
   leaves the particle scale uncorrected: the particles cluster, node density RMS
   97 / 123 % at N = 1600 / 3600 on the cavity at t = 55, ``results/variants.csv``);
5. move with the corrected velocity: x^(n+1) = x^n + dt u^(n+1).

The particles keep rho = rho0; the density deviations the method allows show in the node
density (5.3). The pressure written out is the grid pressure interpolated to particles
(ungauged).
"""
from collections import namedtuple

import numba
import numpy as np

from . import guard, timers
from .timers import INTERACTIONS, NEIGHBOURS, OTHER, POISSON, lap
from .equations import (F_COMPUTE, F_LOAD, F_STORE, add_body_force, concentration_gradient,
                        pair_buffer, pair_rates, shift_particles)
from .neighbours import row_members
from .poisson import (bilinear, face_gradient, face_divergence, grid_sums, node_divergence,
                      solve_sor, solve_spectral, sor_omega, spectral_setup)
from .verlet import maybe_rebuild, refresh

SPECTRAL, SOR = 0, 1

Grid = namedtuple("Grid", "nodes ngx ngy dgx dgy solver pg qx lx qy ly omega tol max_iter")
Grid.__doc__ = """The Poisson grid as the compiled loop takes it: node centres (ngx ngy, 2), node
counts and spacings, the solver (SPECTRAL or SOR), the grid pressure pg (ngy, ngx), updated
in place, the spectral eigenbases (``poisson.spectral_setup``) and SOR's omega, tolerance
and iteration cap."""


@numba.njit(cache=True)
def _maybe_rebuild(force_rebuild, pos, vel, rho, p, m, pid, pos_ref, nb, cells, n, domain, h,
                   skin, full):
    """The particle lists (verlet.maybe_rebuild) and, with them, the fluid and ghosts by
    row of cells (``neighbours.row_members``: ``poisson.grid_sums`` takes the node sums
    from it). Only the state itself is sorted with the fluid: a projection step starts
    from u^n alone and recomputes every rate."""
    nb, rebuilt = maybe_rebuild(force_rebuild, pos, vel, rho, p, m, pid, (), (), pos_ref, nb, n,
                                domain, h, skin, full)
    if rebuilt:
        rc = 2.0 * h + skin
        lo, hi = domain.lo, domain.hi
        pos_all = nb[5]
        cells = row_members(pos_all, pos_all.shape[0], lo[0] - rc, lo[1] - rc, hi[0] + rc,
                           hi[1] + rc, rc)
    return nb, cells


@numba.njit(cache=True)
def project(pos, ustar, n, nb, cells, rc, grid, lo, px, py, h, rho0, dt, density_relax,
            sph_divergence, on, tacc, t0):
    """Steps 2-3 for velocities ustar at pos (ghost arrays in nb already refreshed; the
    particles by row of cells rc in ``cells`` = (rows, members)): the grid pressure
    grid.pg of (4.7); returns (iterations, residual, timer start)."""
    nodes, ngx, ngy, dgx, dgy, solver, pg, qx, lx, qy, ly, omega, tol, max_iter = grid
    pos_all = nb[5]
    ntot = pos_all.shape[0]
    rows, members = cells
    vol = nb[10] / nb[8]
    if sph_divergence:
        # (3.8) at the nodes over the fluid and all its images, with their kinematic
        # velocities: a wall's images carry the fluid's normal velocity reversed, so a flux
        # into the wall shows as convergence at the nodes beside it
        s0, s, g = grid_sums(nodes, ngx, ngy, pos_all, rows, members, lo[1] - rc, rc, vol,
                             nb[6], h, True)
        div = node_divergence(s0, s, g).reshape(ngy, ngx)
    else:
        # Shepard node velocities from the fluid and its periodic copies (the same fluid
        # across a periodic edge), not the wall images: mirrored ghosts would cancel the
        # normal velocity of the particles next to a wall, hiding from the face balance
        # the very flux into the wall it must remove
        mirror = nb[2]
        for k in range(ntot - n):
            if mirror[k, 0] != 0 or mirror[k, 1] != 0:
                vol[n + k] = 0.0
        s0, s, _ = grid_sums(nodes, ngx, ngy, pos_all, rows, members, lo[1] - rc, rc, vol,
                             nb[6], h, False)
        ug = (s[:, 0] / s0).reshape(ngy, ngx)
        vg = (s[:, 1] / s0).reshape(ngy, ngx)
        div = face_divergence(ug, vg, dgx, dgy, px, py)
    rhs = div * (rho0 / dt)
    if density_relax > 0.0:
        # Pozorski & Wawrenczuk (2002) second, density-invariant source: pushes the node
        # density (fluid and ghosts) back to rho0 over ~1/density_relax steps
        rho_node, _, _ = grid_sums(nodes, ngx, ngy, pos_all, rows, members, lo[1] - rc, rc,
                                   nb[10], np.zeros((ntot, 0)), h, False)
        rhs -= (density_relax / (dt * dt)) * (rho_node.reshape(ngy, ngx) - rho0)
    rhs -= rhs.mean()
    t0 = lap(on, tacc, INTERACTIONS, t0)
    if solver == SPECTRAL:
        pg[:] = solve_spectral(rhs, qx, lx, qy, ly)
        iters, res = 1, 0.0
    else:
        iters, res = solve_sor(pg, rhs, dgx, dgy, px, py, omega, tol, max_iter)
    t0 = lap(on, tacc, POISSON, t0)
    return iters, res, t0


@numba.njit(cache=True)
def grid_correction(grid, pos, n, lo, px, py, rho0, dt, corr):
    """The correction -dt/rho0 grad p of (4.5) as the grid's own face gradients (zero on
    wall faces: Neumann), interpolated bilinearly to the particles: exactly the discrete
    projection at the grid scale. (Cancelling the wall-adjacent node velocity on wall faces
    instead was tried: it feeds back on itself and grows step by step.)"""
    ngx, ngy, dgx, dgy = grid.ngx, grid.ngy, grid.dgx, grid.dgy
    c = dt / rho0
    gx, gy = face_gradient(grid.pg, dgx, dgy, px, py)
    gx *= -c
    gy *= -c
    bilinear(gx, lo[0], lo[1] + 0.5 * dgy, dgx, dgy, ngx if px else ngx + 1, ngy, px, py,
             pos, n, corr, 0)
    bilinear(gy, lo[0] + 0.5 * dgx, lo[1], dgx, dgy, ngx, ngy if py else ngy + 1, px, py,
             pos, n, corr, 1)


@numba.njit(cache=True)
def _particle_pressure(grid, lo, px, py, pos, n, p):
    """Grid pressure interpolated bilinearly to the particles."""
    out = np.empty((n, 1))
    dgx, dgy = grid.dgx, grid.dgy
    bilinear(grid.pg, lo[0] + 0.5 * dgx, lo[1] + 0.5 * dgy, dgx, dgy, grid.ngx, grid.ngy, px,
             py, pos, n, out, 0)
    p[:n] = out[:, 0]


@numba.njit(cache=True)
def _advance(n_steps, dt, pos, vel, rho, p, m, pid, acc_v, pos_ref, nb, cells, domain, phys,
             skin, ke_max, grid, density_relax, sph_divergence, shift_coef, sph_gradient,
             p_back, buf, refl, tacc):
    """n_steps projection steps in place (domain, phys, grid: ``boundary.Domain``,
    ``equations.Physics``, ``Grid``); wall reflections add to refl. Returns (nb, cells,
    status, steps, last iterations, last residual, cap hits)."""
    n = pos.shape[0]
    lo, hi, periodic, wall_on, _, _ = domain
    h, nu, eta2, viscous_form, rho0, force, has_force, uniform_mass = phys
    ustar = np.empty((n, 2))
    shift = np.zeros((n, 2))
    corr = np.zeros((n, 2))
    drho = np.empty(0)
    px, py = periodic[0], periodic[1]
    iters, res, caps = 0, 0.0, 0
    status, done = guard.OK, n_steps
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        nb, cells = _maybe_rebuild(False, pos, vel, rho, p, m, pid, pos_ref, nb, cells, n,
                                   domain, h, skin, shift_coef > 0.0)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        refresh(pos, vel, rho, p, n, nb, domain)
        # the kernel gradients are kept for the pressure pass (3.12) only where it follows
        # (f_mode is a compile-time constant: one call per mode)
        if sph_gradient:
            pair_rates(nb, n, h, nu, eta2, viscous_form, False, True, False, None, drho, acc_v,
                       buf, F_STORE, uniform_mass)
        else:
            pair_rates(nb, n, h, nu, eta2, viscous_form, False, True, False, None, drho, acc_v,
                       buf, F_COMPUTE, uniform_mass)
        if shift_coef > 0.0:
            concentration_gradient(nb[5], nb[10], nb[8], n, nb[3], nb[4], h, shift)
        if has_force:
            add_body_force(acc_v, n, force)
        for a in range(n):
            ustar[a, 0] = vel[a, 0] + dt * acc_v[a, 0]
            ustar[a, 1] = vel[a, 1] + dt * acc_v[a, 1]
        refresh(pos, ustar, rho, p, n, nb, domain)
        iters, res, t0 = project(pos, ustar, n, nb, cells, 2.0 * h + skin, grid, lo, px, py, h,
                                 rho0, dt, density_relax, sph_divergence, on, tacc, t0)
        if iters >= grid.max_iter:
            caps += 1
        if sph_gradient:
            # (3.12) of the grid pressure at the particles, copied to the ghosts by (5.1),
            # gauged to p >= 0 (+ p_back): the symmetric form is free of the tensile
            # instability only for non-negative pressure, and its p_a + p_b sum then pushes
            # clustered particles apart (the projection itself fixes p up to a constant)
            _particle_pressure(grid, lo, px, py, pos, n, p)
            p[:n] += p_back - p[:n].min()
            refresh(pos, ustar, rho, p, n, nb, domain)
            pair_rates(nb, n, h, nu, eta2, viscous_form, False, False, True, None, drho, corr,
                       buf, F_LOAD, uniform_mass)
            corr *= dt
        else:
            grid_correction(grid, pos, n, lo, px, py, rho0, dt, corr)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        for a in range(n):
            vel[a, 0] = ustar[a, 0] + corr[a, 0]
            vel[a, 1] = ustar[a, 1] + corr[a, 1]
        # move; with shifting also down the concentration gradient of x^n (ghosts included,
        # so walls push back)
        for a in range(n):
            pos[a, 0] += dt * vel[a, 0]
            pos[a, 1] += dt * vel[a, 1]
        if shift_coef > 0.0:
            shift_particles(pos, n, shift_coef * h * dt, shift)
        guard.reflect(pos, vel, n, lo, hi, wall_on, refl)
        if (step + 1) % 16 == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, lo, hi, periodic, rho0, 1.0, ke_max)
            if status != guard.OK:
                done = step + 1
                break
        lap(on, tacc, OTHER, t0)
    _particle_pressure(grid, lo, px, py, pos, n, p)     # the written p: ungauged, at x^n
    return nb, cells, status, done, iters, res, caps


def sums_at_checked_positions(sim):
    """Every particle and node sum of a projection step is taken at x^n, where the lists
    were checked (``Simulation.verlet_skin``)."""
    return True


def full_list(prm):
    """Whether the run needs the full neighbour list (the shifting concentration gradient)."""
    return prm["shifting"] > 0.0


def setup(sim):
    """The Poisson grid (grid_factor x particles per side, N/4 nodes by default)."""
    prm = sim.prm
    ng = max(2, int(round(prm["grid_factor"] * sim.n_side)))
    sim.ngx = sim.ngy = ng
    sim.dgx, sim.dgy = (sim.hi - sim.lo) / ng
    cx = sim.lo[0] + (np.arange(ng) + 0.5) * sim.dgx
    cy = sim.lo[1] + (np.arange(ng) + 0.5) * sim.dgy
    gx, gy = np.meshgrid(cx, cy)
    sim.grid_nodes = np.column_stack([gx.ravel(), gy.ravel()])
    sim.pg = np.zeros((ng, ng))
    sim.solver = SPECTRAL if prm["poisson_solver"] == "spectral" else SOR
    sim.spectral = spectral_setup(ng, ng, sim.dgx, sim.dgy, sim.periodic)
    sim.omega = prm["sor_omega"] or sor_omega(ng, ng)
    sim.last_iters, sim.last_res, sim.cap_hits = 0, 0.0, 0
    sim.buf = pair_buffer(sim.n)


def prime(sim):
    """Fresh particle lists and rows of cells; each projection step starts from u^n
    alone."""
    sim.nb, sim.node_cells = _maybe_rebuild(
        True, sim.pos, sim.vel, sim.rho, sim.p, sim.m, sim.pid, sim.pos_ref,
        sim.nb, (np.zeros(1, np.int64), np.zeros(0, np.int64)), sim.n, sim.domain, sim.h,
        sim.skin, full_list(sim.prm))


def poisson_grid(sim):
    """The run's ``Grid``, made afresh at each call: a checkpoint restores pg."""
    return Grid(sim.grid_nodes, sim.ngx, sim.ngy, sim.dgx, sim.dgy, sim.solver, sim.pg,
                *sim.spectral, sim.omega, sim.prm["poisson_tol"],
                int(sim.prm["poisson_max_iter"]))


def advance(sim, n_steps, dt):
    prm = sim.prm
    (sim.nb, sim.node_cells, status, done, sim.last_iters, sim.last_res, caps) = _advance(
        n_steps, dt, sim.pos, sim.vel, sim.rho, sim.p, sim.m, sim.pid, sim.acc_v,
        sim.pos_ref, sim.nb, sim.node_cells, sim.domain, sim.physics, sim.skin, sim.ke_max,
        poisson_grid(sim), prm["density_correction"], prm["isph_divergence"] == "sph",
        prm["shifting"] * sim.scene.U, prm["isph_gradient"] == "sph",
        prm["background_pressure"] * sim.rho0 * sim.scene.U ** 2, sim.buf,
        sim.reflection_stats, sim.phase_time)
    sim.cap_hits += caps
    return status, done


def sample(sim):
    return {"poisson_iterations": sim.last_iters, "poisson_residual": sim.last_res}


def attributes(sim):
    return {"poisson_solver": sim.prm["poisson_solver"],
            "poisson_grid": f"{sim.ngx}x{sim.ngy}", "poisson_cap_hits": sim.cap_hits,
            **guard.reflection_attributes(sim.reflection_stats, sim.dx, sim.scene.U)}


PHASES = (timers.NEIGHBOURS, timers.INTERACTIONS, timers.POISSON, timers.OTHER)
