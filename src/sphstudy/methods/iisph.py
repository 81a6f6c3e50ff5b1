"""Implicit incompressible SPH (IISPH; Ihmsen, Cornelis, Solenthaler, Horvath & Teschner
2014, IEEE TVCG 20, 426): the pressure that makes the predicted density the rest density,
found by relaxed Jacobi iterations on the density-invariance condition.

One step, all at the positions x^n (every sum over the fluid and its ghosts (5.1)-(5.2)):

1. rho_a = sum_b m_b W_ab (3.9), the self term included;
2. the advected velocity u_adv = u^n + dt (nu lap u^n + f), the viscous term (3.13), and
   the density it would bring, rho_adv = rho + dt sum_b m_b (u_adv,a - u_adv,b) . grad_a W_ab
   (Ihmsen et al. eq. 4; ghosts with their kinematic velocities, as in (3.8));
3. Jacobi on A(p) = rho_rest - rho_adv (eqs. 5-13), A(p)_a = dt^2 sum_b m_b (a^p_a - a^p_b)
   . grad_a W_ab, a^p the pressure acceleration (3.12) (a ghost's mirrored as its
   velocity is): p^(l+1) = p^l + omega (rho_rest - rho_adv - A(p^l)) / a_aa, with the
   diagonal a_aa = -dt^2/rho_a^2 (|sum_b m_b grad W_ab|^2 + m_a sum_b m_b |grad W_ab|^2)
   (eq. 12), omega = ``iisph_omega``, from p^0 = p^n / 2 (the paper's
   warm start; plus p_b = ``background_pressure`` rho0 U^2 where set, not in Ihmsen et al.:
   a uniform pressure under the solved one, whose symmetric gradient (3.12) pushes a
   disordered particle towards its neighbours' gaps, TVF's regulariser; the peer PySPH's
   IISPH builds one, docs/schemes.md; the pressure recorded is the solved one less p_b),
   at least 2 iterations and until the mean |rho^l / rho_rest - 1| is below
   ``iisph_tol`` (0.1 %, the paper's eta) or ``iisph_max_iter`` is reached (the residual
   less its mean: no pressure changes the mean density of a closed box); each
   iteration is two passes of the pair loop (the pressure acceleration, then its
   continuity sum), which read back the kernel gradients of the step's first pass (all
   sums are at x^n: ``pairs.F_STORE``);
4. u^(n+1) = u_adv + dt a^p, x^(n+1) = x^n + dt u^(n+1); with ``shifting`` (not in Ihmsen
   et al.: the particle shifting of ``methods.isph``, Xu et al. 2009, Lind et al. 2012),
   then down the concentration gradient of x^n, by shifting h U dt.

The paper's omega = 0.5 diverges here: at h = 2 dx a particle has ~50 neighbours (the
paper's ~30 in 3-D with a smaller support), the off-diagonal part of A outweighs a_aa, and
Jacobi needs omega < 2 / lambda_max(A / a_aa). On the N = 400 cavity lattice at the CFL
step 0.35 still converges and 0.4 diverges; a disordered state needs less: the Taylor-Green
vortex at nx = 50 diverged at 0.25 (t = 0.9) and runs at 0.15, the default.

rho_rest is the summation density of the initial lattice (its mean): in a closed box no
pressure moves the kernel sum of a lattice (1 - 1.3e-3 at h = 2 dx, not 1), which rho0 as
the target would leave as a density error that never falls below the tolerance. No free
surface: the pressure is not clamped at zero. The time step is the CFL one (cfl h / U; the
scheme is not in the paper).
"""
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from ..core.cells import CHUNKS, SUB
from ..core.lists import maybe_rebuild, refresh
from ..core.pairs import (F_LOAD, F_STORE, QM, QX, QY, add_forces, chunk_total,
                          NO_GRADIENT, concentration_gradient, mass_slots, pair_rates,
                          shift_particles, summation_density)
from ..numba_cache import CALLS_PARALLEL
from ..runner import guard, timers
from ..runner.loop import Method
from ..runner.timers import INTERACTIONS, NEIGHBOURS, OTHER, POISSON, lap

GUARD_EVERY = 16

Options = namedtuple("Options",
                     "skin ke_max omega tol max_iter rho_rest walls shift_coef p_back cg")
Options.__doc__ = """IISPH's settings: the Verlet skin, the guard's energy bound, the Jacobi
relaxation, the mean density error to reach, the iteration cap, the rest density, the
wall treatment (``loop.Walls``), the shifting coefficient (shifting U; 0: off), the
background pressure p_b (0: off) and whether conjugate gradients solve instead of Jacobi
(``CG``)."""

Work = namedtuple("Work", "u_adv acc rho_adv diag ap dens record shift krylov")
Work.__doc__ = """The step's arrays: the advected velocity, an acceleration, the advected
density, the diagonal a_aa, the pressure acceleration, A(p) (dt^2 times its density rate:
``_product``; the residual then goes into acc[:, 0]), record =
(last iterations, last density error, iterations summed, steps, cap hits), the
concentration gradient of shifting, and the conjugate gradients' vectors (4, n: z, r, y,
d of ``CG``; (4, 0) with Jacobi)."""

CG = """With ``iisph_solver: cg`` (not in Ihmsen et al.) the same system is solved by
preconditioned conjugate gradients. With z = p / rho^2 the pressure acceleration (3.12) is
a^p = -G z, (G z)_a = sum_b m_b (z_a + z_b) grad_a W_ab, and the continuity sum of a
velocity field v is (D v)_a = sum_b m_b (v_a - v_b) . grad_a W_ab = -(G^T v)_a (summed over
the pairs, grad W odd), so A(p) = -dt^2 G^T G z: symmetric and positive semidefinite in z
where every image is a periodic copy (a wall image's mirrored pressure gradient is not
G^T's: near walls the symmetry is approximate). PCG on dt^2 G^T G z = -(rho_rest -
rho_adv), the right side less its mean, preconditioned by the diagonal -a_aa rho_a^2, from
z^0 = p^0 / rho^2; each iteration is one product (the two pair passes of a Jacobi
iteration), and it stops by Jacobi's measure, the residual less its mean, which one more
product gives for the solved p at the end (the recorded error). The search directions keep
their uniform part (projecting it out, of the residual or of the directions, left the
Taylor-Green pressure error about twice as large: docs/schemes.md). A tolerance the
solver cannot reach is not safe: on the Taylor-Green lattice at 1e-5 it ran into the
iteration cap from the first steps and diverged (t = 0.16; the guard stops such a run)."""


@numba.njit(cache=True, inline="always")
def _diagonal_row(s, c, runs, vals, fk, sums):
    """The pairs of slot s for ``diagonal``: m_t grad_s W_st and m_t |grad W_st|^2 to s,
    m_s grad_t W_ts = -m_s grad_s W_st and m_s |grad W_st|^2 to t; F_st read from fk
    (``pairs.pair_rates``' F_STORE)."""
    xi, yi, mi = vals[QX, s], vals[QY, s], vals[QM, s]
    gx = 0.0
    gy = 0.0
    g2 = 0.0
    for d in range(SUB + 1):
        first = numba.uint64(runs[s, d, 0])
        base = numba.uint64(runs[s, d, 2]) - first
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dx = xi - vals[QX, t]
            dy = yi - vals[QY, t]
            r2 = dx * dx + dy * dy
            f = fk[base + t]
            mt = vals[QM, t]
            gx += mt * f * dx
            gy += mt * f * dy
            g2 += mt * f * f * r2
            sums[c, 0, t] -= mi * f * dx
            sums[c, 1, t] -= mi * f * dy
            sums[c, 2, t] += mi * f * f * r2
    sums[c, 0, s] += gx
    sums[c, 1, s] += gy
    sums[c, 2, s] += g2


# reassoc only, as ``pairs.pair_rates``: SIMD sums of a run, in a fixed order for a build
@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def diagonal(lists, n, dt, out):
    """a_aa of step 3 (Ihmsen et al. eq. 12) for every fluid particle, on the symmetric
    pair loop (each pair within rc once, a ghost's own sums dropped), from the kernel
    gradients a ``pairs.pair_rates`` pass kept at these positions (F_STORE)."""
    rho, m = lists.all.rho, lists.all.m
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    nslot = order.shape[0]
    vals = mass_slots(lists)
    fk = lists.slots.f
    sums = np.empty((CHUNKS, 3, nslot))
    for c in numba.prange(CHUNKS):
        sums[c, :, :] = 0.0
        for s in range(c * nslot // CHUNKS, (c + 1) * nslot // CHUNKS):
            if order[s] >= 0:
                _diagonal_row(s, c, runs, vals, fk, sums)
    for a in numba.prange(n):
        s = slot[a]
        gx, gy, g2 = chunk_total(sums, 0, s), chunk_total(sums, 1, s), chunk_total(sums, 2, s)
        out[a] = -dt * dt / (rho[a] * rho[a]) * (gx * gx + gy * gy + m[a] * g2)


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _density_rate(lists, n, domain, phys, fluid, vel, out, scratch):
    """sum_b m_b (v_a - v_b) . grad_a W_ab of a velocity-like field v (fluid rows: vel;
    ghosts: mirrored as a velocity, kinematically), into out."""
    refresh(fluid.pos, vel, fluid.rho, fluid.p, n, lists, domain)
    pair_rates(lists, n, phys, out, scratch, f_mode=F_LOAD, continuity=True,
               viscous=False, pressure=False, diffusion=None, uniform_mass=phys.uniform_mass)


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _product(lists, n, domain, phys, fluid, work, dt2):
    """dt^2 (D a^p)_a of the pressure in fluid.p into work.dens: A(p) of step 3."""
    refresh(fluid.pos, fluid.vel, fluid.rho, fluid.p, n, lists, domain)
    pair_rates(lists, n, phys, np.empty(0), work.ap, f_mode=F_LOAD, continuity=False,
               viscous=False, pressure=True, diffusion=None, uniform_mass=phys.uniform_mass)
    _density_rate(lists, n, domain, phys, fluid, work.ap, work.dens, work.acc)
    for a in range(n):
        work.dens[a] *= dt2


@numba.njit(cache=True)
def _residual(rho_rest, rho_adv, dens, r, n):
    """r = rho_rest - rho_adv - A(p), step 3's density residual (dens: ``_product``'s A(p))."""
    for a in range(n):
        r[a] = rho_rest - rho_adv[a] - dens[a]


@numba.njit(cache=True)
def _spread(r, n, rho_rest):
    """(mean, error) of a density residual r[:n]: its mean and the mean |r - mean| /
    rho_rest the iterations stop by. The residual less its mean: a uniform pressure moves
    no particle of a lattice (A's null vector, walls and periodic edges alike), so the mean
    density error is beyond any pressure, and Jacobi would feed it into an ever larger
    uniform p."""
    mean = 0.0
    for a in range(n):
        mean += r[a]
    mean /= n
    err = 0.0
    for a in range(n):
        err += abs(r[a] - mean)
    return mean, err / (n * rho_rest)


@numba.njit(cache=True)
def _precondition(r, diag, rho, y, n):
    """y = r / diag(K) (``CG``'s preconditioner), returning r . y. The diagonal of K =
    dt^2 G^T G is -a_aa rho_a^2; a particle clear of every other has none (and no
    neighbour to move: it gets no share)."""
    ry = 0.0
    for a in range(n):
        y[a] = r[a] / (-diag[a] * rho[a] * rho[a]) if diag[a] < 0.0 else 0.0
        ry += r[a] * y[a]
    return ry


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _solve_cg(lists, n, domain, phys, fluid, dt, opts, work):
    """Step 3 by preconditioned conjugate gradients (``CG``) from the pressure in fluid.p:
    returns (iterations, mean density error)."""
    p, rho = fluid.p, fluid.rho
    z, r, y, d = work.krylov[0], work.krylov[1], work.krylov[2], work.krylov[3]
    dt2 = dt * dt
    _product(lists, n, domain, phys, fluid, work, dt2)
    _residual(opts.rho_rest, work.rho_adv, work.dens, r, n)
    mean, err = _spread(r, n, opts.rho_rest)
    for a in range(n):
        z[a] = p[a] / (rho[a] * rho[a])
        r[a] = mean - r[a]              # K z = -b: the residual of z, the mean removed
    ry = _precondition(r, work.diag, rho, y, n)
    for a in range(n):
        d[a] = y[a]
    it = 0
    while it < opts.max_iter and not (it >= 2 and err < opts.tol):
        for a in range(n):
            p[a] = rho[a] * rho[a] * d[a]
        _product(lists, n, domain, phys, fluid, work, dt2)     # K d = -A(rho^2 d)
        dq = 0.0
        for a in range(n):
            dq -= d[a] * work.dens[a]
        if dq <= 0.0:                   # no descent left (round-off, or no longer SPD)
            break
        alpha = ry / dq
        for a in range(n):
            z[a] += alpha * d[a]
            r[a] += alpha * work.dens[a]
        _, err = _spread(r, n, opts.rho_rest)      # Jacobi's measure
        ry_new = _precondition(r, work.diag, rho, y, n)
        beta = ry_new / ry if ry > 0.0 else 0.0
        ry = ry_new
        for a in range(n):
            d[a] = y[a] + beta * d[a]
        it += 1
    for a in range(n):
        p[a] = rho[a] * rho[a] * z[a]
    # the error recorded is that of the solved p, not the recurrence's (which drifts)
    _product(lists, n, domain, phys, fluid, work, dt2)
    _residual(opts.rho_rest, work.rho_adv, work.dens, r, n)
    return it, _spread(r, n, opts.rho_rest)[1]


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def solve_pressure(lists, n, domain, phys, fluid, dt, opts, work):
    """Step 3 in place on fluid.p (from p^n / 2 + p_b): returns (iterations, mean density
    error)."""
    p, diag = fluid.p, work.diag
    for a in range(n):
        p[a] = 0.5 * p[a] + opts.p_back
    if opts.cg:
        return _solve_cg(lists, n, domain, phys, fluid, dt, opts, work)
    dt2 = dt * dt
    res = work.acc[:, 0]
    err = 0.0
    it = 0
    while it < opts.max_iter:
        _product(lists, n, domain, phys, fluid, work, dt2)
        _residual(opts.rho_rest, work.rho_adv, work.dens, res, n)
        mean, err = _spread(res, n, opts.rho_rest)
        for a in range(n):
            if diag[a] < 0.0:          # zero for a particle thrown clear of every other
                p[a] += opts.omega * (res[a] - mean) / diag[a]   # (diverging: the guard stops it)
        it += 1
        if it >= 2 and err < opts.tol:
            break
    return it, err


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _advance(n_steps, dt, fluid, lists, domain, phys, opts, work, tally):
    """n_steps IISPH steps in place; returns (lists, status, steps taken)."""
    pos, vel, rho, p, m = fluid.pos, fluid.vel, fluid.rho, fluid.p, fluid.m
    n = pos.shape[0]
    h = phys.h
    u_adv, acc, rho_adv, rec = work.u_adv, work.acc, work.rho_adv, work.record
    tacc = tally.phase_time
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        lists, _ = maybe_rebuild(False, fluid, (), (), lists, domain, h, opts.skin, False)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        refresh(pos, vel, rho, p, n, lists, domain)
        summation_density(lists, n, h, rho)
        refresh(pos, vel, rho, p, n, lists, domain)
        pair_rates(lists, n, phys, np.empty(0), acc, f_mode=F_STORE, continuity=False,
                   viscous=True, pressure=False, diffusion=None, uniform_mass=phys.uniform_mass)
        add_forces(acc, pos, n, domain, phys, opts.walls)
        if opts.shift_coef > 0.0:      # at x^n, from the kernel gradients just kept
            concentration_gradient(lists, n, h, work.shift, f_mode=F_LOAD)
        for a in range(n):
            for d in range(2):
                u_adv[a, d] = vel[a, d] + dt * acc[a, d]
        _density_rate(lists, n, domain, phys, fluid, u_adv, rho_adv, acc)
        for a in range(n):
            rho_adv[a] = rho[a] + dt * rho_adv[a]
        diagonal(lists, n, dt, work.diag)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        it, err = solve_pressure(lists, n, domain, phys, fluid, dt, opts, work)
        rec[0], rec[1] = it, err
        rec[2] += it
        rec[3] += 1
        if it >= opts.max_iter:
            rec[4] += 1
        refresh(pos, vel, rho, p, n, lists, domain)       # a^p of the solved p
        pair_rates(lists, n, phys, np.empty(0), work.ap, f_mode=F_LOAD, continuity=False,
                   viscous=False, pressure=True, diffusion=None, uniform_mass=phys.uniform_mass)
        t0 = lap(on, tacc, POISSON, t0)
        for a in range(n):
            p[a] -= opts.p_back
            for d in range(2):
                vel[a, d] = u_adv[a, d] + dt * work.ap[a, d]
                pos[a, d] += dt * vel[a, d]
        if opts.shift_coef > 0.0:
            shift_particles(pos, n, opts.shift_coef * h * dt, work.shift, vel, NO_GRADIENT)
        if opts.walls.reflect:
            guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                          tally.reflections, tally.reflected)
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, domain.lo, domain.hi, domain.periodic,
                                 phys.rho0, 1.0, opts.ke_max)
            if status != guard.OK:
                return lists, status, step + 1
        lap(on, tacc, OTHER, t0)
    return lists, guard.OK, n_steps


@dataclass
class State:
    """IISPH's part of a run: the rest density, the step's arrays and the solver's
    record (``Work``)."""
    rho_rest: float
    work: Work


class IISPH(Method):
    """Implicit incompressible SPH (module docstring)."""

    plans_without_state = True
    phases = (timers.NEIGHBOURS, timers.INTERACTIONS, timers.POISSON, timers.OTHER)

    def full_list(self, prm):
        """Every sum is on the symmetric pair loop."""
        return False

    def setup(self, sim):
        """The rest density: the mean summation density of the initial particles."""
        n = sim.n
        rho = sim.fluid.rho.copy()
        summation_density(sim.lists, n, sim.h, rho)
        cg = sim.prm["iisph_solver"] == "cg"
        work = Work(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n),
                    np.zeros((n, 2)), np.zeros(n), np.zeros(5), np.zeros((n, 2)),
                    np.zeros((4, n if cg else 0)))
        return State(rho_rest=float(rho.mean()), work=work)

    def options(self, sim):
        prm = sim.prm
        return Options(sim.skin, sim.ke_max, prm["iisph_omega"], prm["iisph_tol"],
                       int(prm["iisph_max_iter"]), sim.method_state.rho_rest, sim.walls,
                       prm["shifting"] * sim.scene.U,
                       prm["background_pressure"] * sim.rho0 * sim.scene.U ** 2,
                       prm["iisph_solver"] == "cg")

    def prime(self, sim):
        sim.lists, _ = maybe_rebuild(True, sim.fluid, (), (), sim.lists, sim.domain, sim.h,
                                     sim.skin, False)

    def advance(self, sim, n_steps, dt):
        st = sim.method_state
        sim.lists, status, done = _advance(n_steps, dt, sim.fluid, sim.lists, sim.domain,
                                           sim.physics, self.options(sim), st.work,
                                           sim.tally)
        return status, done

    def sample(self, sim):
        rec = sim.method_state.work.record
        return {"iisph_iterations": int(rec[0]), "iisph_density_error": float(rec[1])}

    def attributes(self, sim):
        rec = sim.method_state.work.record
        return {"iisph_rho_rest": sim.method_state.rho_rest,
                "iisph_iterations_mean": float(rec[2] / max(rec[3], 1.0)),
                "iisph_cap_hits": int(rec[4])}
