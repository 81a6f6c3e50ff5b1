"""ISPH with the pressure Poisson equation solved on the particles: the paper's section 4.2.1
"Particle Poisson Solver" (Cummins & Rudman 1999), which the paper describes and sets aside
for the grid (``isph``); its outlook asks for the comparison of the two.

One step, all at the positions x^n, as ``isph`` takes it but for the Poisson equation:

1. predictor (4.4): u* = u^n + dt (nu lap u^n + f), the viscous term (3.13);
2. the source: the SPH divergence (3.8) of u* at each particle, sum_b V_b (u*_b - u*_a) .
   grad_a W_ab, over the fluid and its ghosts with their kinematic velocities (5.1);
3. the Poisson equation div(grad p / rho) = div u* / dt at the particles, with the
   Laplacian in the form of the viscous term (3.13) (Cummins & Rudman 1999, eq. 17):

       div(grad p / rho)_a = sum_b 8 m_b / (rho_a + rho_b)^2 (p_a - p_b)
                             (r_ab . grad_a W_ab) / (r_ab^2 + eta^2),

   a ghost taking its source particle's pressure (5.1): the walls are Neumann, the
   matrix symmetric with a constant null vector (the source is made compatible by
   removing its mean). ``pps_laplacian: consistent`` scales the operator so that it is
   exact for quadratics on the lattice (the scale of ``viscous_normalise``); the paper's
   form is short of exact by the lattice factor at h = 2 dx (docs/schemes.md). The sparse
   matrix (CSR) is solved by scipy's conjugate gradients with a Jacobi preconditioner, from
   the last step's pressure, to ``poisson_tol`` (relative residual);
4. correction (4.5): u^(n+1) = u* - dt grad p / rho with the SPH pressure term (3.12),
   p gauged to min p = p_b (``background_pressure`` rho0 U^2), as ``isph`` gauges it;
5. x^(n+1) = x^n + dt u^(n+1) (with ``shifting``, then down the concentration gradient).

The step runs in Python around compiled pieces (the solve is scipy's); the particles keep
rho = rho0.
"""
import math
import time
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import LinearOperator, cg

from ..core.kernel import grad_factor
from ..core.lattice import lattice_laplacian
from ..core.lists import maybe_rebuild, refresh
from ..core.pairs import (F_COMPUTE, MORRIS, NO_GRADIENT, add_forces,
                          concentration_gradient, divergence_sums, pair_rates,
                          shift_particles)
from ..numba_cache import CALLS_PARALLEL
from ..runner import guard, timers
from ..runner.loop import Method
from ..runner.timers import INTERACTIONS, NEIGHBOURS, OTHER, POISSON

GUARD_EVERY = 16


@numba.njit(cache=True)
def poisson_matrix(lists, n, h, eta2, scale):
    """The Poisson matrix M = -L of step 3 (L the Laplacian div(grad / rho) of the module
    docstring, times ``scale``) over the fluid's pressures, in CSR (data, indices, indptr),
    and its diagonal: (M p)_a = sum_b K_ab (p_a - p_src(b)), K_ab = -8 scale m_b / (rho_a +
    rho_b)^2 F_ab r^2 / (r^2 + eta^2) >= 0, src(b) = b for a fluid b and a ghost's source
    particle (a ghost of a itself adds nothing). Row a's entries are its list's, then the
    diagonal; the same column may come twice (two images of one particle), which a
    product sums."""
    pos, m, rho = lists.all.pos, lists.all.m, lists.all.rho
    src = lists.ghosts.src
    start, idx = lists.full.start, lists.full.idx
    size = start[n] + n
    data = np.empty(size)
    cols = np.empty(size, np.int64)
    indptr = np.zeros(n + 1, np.int64)
    diag = np.zeros(n)
    k_out = 0
    for a in range(n):
        for k in range(start[a], start[a + 1]):
            b = idx[k]
            col = b if b < n else src[b - n]
            if col == a:
                continue
            dx = pos[a, 0] - pos[b, 0]
            dy = pos[a, 1] - pos[b, 1]
            r2 = dx * dx + dy * dy
            f = grad_factor(math.sqrt(r2), h)
            rab = rho[a] + rho[b]
            kab = -8.0 * scale * m[b] / (rab * rab) * f * r2 / (r2 + eta2)
            diag[a] += kab
            data[k_out] = -kab
            cols[k_out] = col
            k_out += 1
        data[k_out] = diag[a]
        cols[k_out] = a
        k_out += 1
        indptr[a + 1] = k_out
    return data[:k_out], cols[:k_out], indptr, diag


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _predict(fluid, lists, domain, phys, walls, dt, acc_v, ustar, shift, shift_on):
    """Steps 1-2: u* (into ustar, refreshed into the lists) and its SPH divergence at
    each particle (returned); with shifting, the concentration gradient of x^n (into
    shift)."""
    pos, vel, rho, p = fluid.pos, fluid.vel, fluid.rho, fluid.p
    n = pos.shape[0]
    refresh(pos, vel, rho, p, n, lists, domain)
    pair_rates(lists, n, phys, np.empty(0), acc_v, f_mode=F_COMPUTE, continuity=False,
               viscous=True, pressure=False, diffusion=None, uniform_mass=phys.uniform_mass)
    if shift_on:
        concentration_gradient(lists, n, phys.h, shift, f_mode=F_COMPUTE)
    add_forces(acc_v, pos, n, domain, phys, walls)
    for a in range(n):
        for d in range(2):
            ustar[a, d] = vel[a, d] + dt * acc_v[a, d]
    refresh(pos, ustar, rho, p, n, lists, domain)
    everyone = lists.all
    return divergence_sums(everyone.pos, everyone.vk, n, lists.full.start, lists.full.idx,
                           everyone.pos, everyone.vk, everyone.m / everyone.rho, phys.h)


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _correct(fluid, lists, domain, phys, walls, dt, ustar, corr, p_back, shift, shift_coef,
             tally):
    """Steps 4-5 with the solved pressure in fluid.p (gauged here); the safety net's
    record adds to tally."""
    pos, vel, rho, p = fluid.pos, fluid.vel, fluid.rho, fluid.p
    n = pos.shape[0]
    p[:n] += p_back - p[:n].min()
    refresh(pos, ustar, rho, p, n, lists, domain)
    pair_rates(lists, n, phys, np.empty(0), corr, f_mode=F_COMPUTE, continuity=False,
               viscous=False, pressure=True, diffusion=None, uniform_mass=phys.uniform_mass)
    for a in range(n):
        for d in range(2):
            vel[a, d] = ustar[a, d] + dt * corr[a, d]
            pos[a, d] += dt * vel[a, d]
    if shift_coef > 0.0:
        shift_particles(pos, n, shift_coef * phys.h * dt, shift, vel, NO_GRADIENT)
    if walls.reflect:
        guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                      tally.reflections, tally.reflected)


def solve_pressure(data, cols, indptr, diag, rhs, p0, tol, max_iter):
    """Step 3's solve, M p = rhs (mean removed: M's null vector is the constant), by
    Jacobi-preconditioned conjugate gradients from p0: (p, iterations, relative
    residual)."""
    n = len(rhs)
    mat = sparse.csr_matrix((data, cols, indptr), shape=(n, n))
    rhs = rhs - rhs.mean()
    inv = 1.0 / diag
    pre = LinearOperator((n, n), matvec=lambda x: inv * x, dtype=float)
    count = [0]

    def tick(_):
        count[0] += 1

    norm = np.linalg.norm(rhs)
    if norm == 0.0:
        return np.zeros(n), 0, 0.0
    p, _ = cg(mat, rhs, x0=p0, rtol=tol, atol=0.0, maxiter=max_iter, M=pre, callback=tick)
    return p, count[0], float(np.linalg.norm(rhs - mat @ p) / norm)


@dataclass
class State:
    """isph_pps's part of a run: the Laplacian's scale, the loop's scratch, the last
    solve's iterations and residual, how often it hit its cap, the last matrix's entries,
    and the CPU seconds spent assembling the matrices and solving them (of the POISSON
    phase, which is both)."""
    scale: float
    acc_v: np.ndarray
    ustar: np.ndarray
    corr: np.ndarray
    shift: np.ndarray
    last_iters: int = 0
    last_res: float = 0.0
    cap_hits: int = 0
    matrix_nnz: int = 0
    assembly_s: float = 0.0      # seconds in the matrix assembly and in the solve
    solve_s: float = 0.0


class ISPHParticles(Method):
    """ISPH with the particle Poisson solver (module docstring)."""

    plans_without_state = True
    phases = (timers.NEIGHBOURS, timers.INTERACTIONS, timers.POISSON, timers.OTHER)

    def full_list(self, prm):
        """The matrix and the source are gathered over the full list."""
        return True

    def setup(self, sim):
        prm, n = sim.prm, sim.n
        scale = 1.0
        if prm["pps_laplacian"] == "consistent":
            # (3.13)'s scalar form on a lattice is Morris's: its lattice factor
            scale = 2.0 / lattice_laplacian(MORRIS, prm["h_factor"], prm["eta2_factor"])
        return State(scale=scale, acc_v=np.zeros((n, 2)), ustar=np.zeros((n, 2)),
                     corr=np.zeros((n, 2)), shift=np.zeros((n, 2)))

    def prime(self, sim):
        sim.lists, _ = maybe_rebuild(True, sim.fluid, (), (), sim.lists, sim.domain, sim.h,
                                     sim.skin, True)

    def advance(self, sim, n_steps, dt):
        st, prm, fl = sim.method_state, sim.prm, sim.fluid
        phys, walls, domain, tally = sim.physics, sim.walls, sim.domain, sim.tally
        shift_coef = prm["shifting"] * sim.scene.U
        p_back = prm["background_pressure"] * sim.rho0 * sim.scene.U ** 2
        tol, max_iter = prm["poisson_tol"], int(prm["poisson_max_iter"])
        acc = sim.phase_time
        for step in range(n_steps):
            t0 = timers.now()            # raises a stop asked for by a signal
            sim.lists, _ = maybe_rebuild(False, fl, (), (), sim.lists, domain, sim.h, sim.skin,
                                         True)
            t1 = time.perf_counter()
            div = _predict(fl, sim.lists, domain, phys, walls, dt, st.acc_v, st.ustar,
                           st.shift, shift_coef > 0.0)
            t15, c15 = time.perf_counter(), time.process_time()
            data, cols, indptr, diag = poisson_matrix(sim.lists, sim.n, sim.h, sim.eta2,
                                                      st.scale)
            c2 = time.process_time()
            p, st.last_iters, st.last_res = solve_pressure(
                data, cols, indptr, diag, -div / dt, fl.p[:sim.n], tol, max_iter)
            st.cap_hits += st.last_iters >= max_iter
            st.matrix_nnz = len(data)
            fl.p[:] = p
            t3, c3 = time.perf_counter(), time.process_time()
            _correct(fl, sim.lists, domain, phys, walls, dt, st.ustar, st.corr, p_back,
                     st.shift, shift_coef, tally)
            t4 = time.perf_counter()
            acc[NEIGHBOURS] += t1 - t0
            acc[INTERACTIONS] += (t15 - t1) + (t4 - t3)
            acc[POISSON] += t3 - t15
            st.assembly_s += c2 - c15
            st.solve_s += c3 - c2
            if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
                status = guard.check(fl.pos, fl.vel, fl.rho, fl.m, sim.n, domain.lo, domain.hi,
                                     domain.periodic, phys.rho0, 1.0, sim.ke_max)
                if status != guard.OK:
                    return status, step + 1
            acc[OTHER] += time.perf_counter() - t4
        return guard.OK, n_steps

    def sample(self, sim):
        st = sim.method_state
        return {"poisson_iterations": st.last_iters, "poisson_residual": st.last_res}

    def attributes(self, sim):
        st = sim.method_state
        return {"poisson_solver": "cg_jacobi", "poisson_matrix_nnz": st.matrix_nnz,
                "poisson_cap_hits": st.cap_hits, "pps_laplacian": sim.prm["pps_laplacian"],
                "pps_assembly_s": st.assembly_s, "pps_solve_s": st.solve_s}
