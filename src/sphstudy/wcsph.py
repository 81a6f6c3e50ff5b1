"""Weakly compressible SPH (section 4.1): continuity (3.8), Tait equation (4.1), momentum
with the pressure gradient (3.12) and viscosity (3.13).

Time integration: second-order kick-drift-kick with the velocity-dependent terms taken at
mid-step, one neighbour list per step:

    u_h      = u^n + dt/2 (a_p^n + a_v^(n-1/2))           predicted mid-step velocity
    x_h      = x^n + dt/2 u_h
    rho_dot, a_v = continuity, viscosity (+ body force) at (x_h, u_h)
    x^(n+1)  = x^n + dt u_h
    rho^(n+1)= rho^n + dt rho_dot                         (or summation density (3.9))
    p^(n+1)  = Tait(rho^(n+1));  a_p^(n+1) = pressure gradient at (x^(n+1), rho^(n+1))
    u^(n+1)  = u^n + dt/2 (a_p^n + a_p^(n+1)) + dt a_v

For the pressure-density pair this is velocity Verlet (symplectic, stable for c dt < ~h);
the density rate is taken at mid-step positions -- taken at end-of-step positions it
drifts (docs/architecture.md). The viscous term is midpoint-centred with a lagged predictor
(second order; stable for lambda dt < 1, lambda = ``lattice.viscous_rate_max`` nu / h^2:
nu dt / h^2 < 0.06 for (3.13), < 0.15 for Morris's).

``integrator: ab3`` takes one pair pass per step instead of two: the third-order
Adams-Bashforth scheme on the whole state y = (x, u, rho), y' = F(y), all rates at the same
state (so positions and velocities never come from different times, the cause of the
density drift above):

    y^(n+1) = y^n + c0 F^n + c1 F^(n-1) + c2 F^(n-2)

with the variable-step weights of ``ab_weights`` (the output schedule shortens some steps)
and Euler / AB2 for the first two steps. Its stability region is smaller than velocity
Verlet's: |omega dt| < 0.72 on the imaginary axis (acoustic waves; 2 for KDK) and
lambda dt < 6/11 on the negative real axis (viscous decay; ~1 for the lagged viscous
predictor), so ``integrator: auto`` (the default) takes it only where the step is within
half of both limits -- the paper's cavity dt is 30x inside -- and KDK elsewhere.
"""
import numba
import numpy as np

from . import guard, timers
from .timers import INTERACTIONS, NEIGHBOURS, OTHER, lap
from .eos import tait
from .equations import (F_COMPUTE, add_body_force, concentration_gradient, kernel_sums,
                        pair_buffer, pair_rates, shift_particles)
from .lattice import acoustic_dt_limit, viscous_rate_max
from .kernel import w
from .verlet import maybe_rebuild, refresh

GUARD_EVERY = 64
AB3_IMAG_LIMIT = 0.7236   # largest stable |omega dt| of AB3 on the imaginary axis
AB3_REAL_LIMIT = 6.0 / 11.0   # largest stable lambda dt on the negative real axis
AB3_MARGIN = 0.5          # auto takes AB3 within this fraction of both limits
HIST = 10                 # AB3 history columns: (a_x, a_y, u_x, u_y, drho) at n-1, n-2


@numba.njit(cache=True)
def _summation(rho, n, nb, h):
    s0, _ = kernel_sums(nb[5], n, nb[3], nb[4], nb[5], nb[10], np.zeros((nb[5].shape[0], 0)), h)
    w0 = w(0.0, h)
    for i in range(n):
        rho[i] = s0[i] + nb[10][i] * w0


@numba.njit(cache=True)
def _prime(pos, vel, rho, p, m, pid, acc_p, acc_v, drho, pos_ref, nb, domain, phys, c, gamma,
           skin, full, diffusion, buf):
    """Rates at the initial state (a_p^0, a_v^0) and a fresh neighbour list."""
    n = pos.shape[0]
    h, nu, eta2, viscous_form, rho0, force, _, uniform_mass = phys
    nb, _ = maybe_rebuild(True, pos, vel, rho, p, m, pid, (acc_p, acc_v), (drho,), pos_ref,
                          nb, n, domain, h, skin, full)
    tait(rho, p, n, rho0, c, gamma)
    refresh(pos, vel, rho, p, n, nb, domain)
    pair_rates(nb, n, h, nu, eta2, viscous_form, True, True, False, diffusion, drho, acc_v, buf,
               F_COMPUTE, uniform_mass)
    add_body_force(acc_v, n, force)
    pair_rates(nb, n, h, nu, eta2, viscous_form, False, False, True, None, drho, acc_p, buf,
               F_COMPUTE, uniform_mass)
    return nb


@numba.njit(cache=True)
def _advance(n_steps, dt, pos, vel, rho, p, m, pid, acc_p, acc_v, drho, pos_ref, nb, domain,
             phys, c, gamma, skin, summation, full, rho_dev_max, ke_max, diffusion, shift_coef,
             shift, buf, refl, tacc):
    """Take n_steps steps of size dt in place (with shifting, the particles then move down
    the concentration gradient of x^n: ``equations.shift_particles``); domain and phys:
    ``boundary.Domain``, ``equations.Physics``.
    Returns (nb, status, steps_taken); wall reflections add to refl."""
    n = pos.shape[0]
    lo, hi, periodic, wall_on, _, _ = domain
    h, nu, eta2, viscous_form, rho0, force, has_force, uniform_mass = phys
    uh = np.empty((n, 2))
    xh = np.empty((n, 2))
    acc_new = np.empty((n, 2))
    half = 0.5 * dt
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        nb, _ = maybe_rebuild(False, pos, vel, rho, p, m, pid, (acc_p, acc_v), (drho,),
                              pos_ref, nb, n, domain, h, skin, full)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        if shift_coef > 0.0:    # the list values are those of x^n (the last step's refresh)
            concentration_gradient(nb[5], nb[10], nb[8], n, nb[3], nb[4], h, shift)
        for i in range(n):
            for d in range(2):
                uh[i, d] = vel[i, d] + half * (acc_p[i, d] + acc_v[i, d])
                xh[i, d] = pos[i, d] + half * uh[i, d]
        t0 = lap(on, tacc, OTHER, t0)
        refresh(xh, uh, rho, p, n, nb, domain)
        if summation:
            pair_rates(nb, n, h, nu, eta2, viscous_form, False, True, False, None, drho, acc_v,
                       buf, F_COMPUTE, uniform_mass)
        else:
            pair_rates(nb, n, h, nu, eta2, viscous_form, True, True, False, diffusion, drho,
                       acc_v, buf, F_COMPUTE, uniform_mass)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        if has_force:
            add_body_force(acc_v, n, force)
        for i in range(n):
            for d in range(2):
                pos[i, d] += dt * uh[i, d]
        if shift_coef > 0.0:
            shift_particles(pos, n, shift_coef * h * dt, shift)
        guard.reflect(pos, vel, n, lo, hi, wall_on, refl)
        if summation:
            refresh(pos, vel, rho, p, n, nb, domain)
            _summation(rho, n, nb, h)
        else:
            for i in range(n):
                rho[i] += dt * drho[i]
        tait(rho, p, n, rho0, c, gamma)
        t0 = lap(on, tacc, OTHER, t0)
        refresh(pos, vel, rho, p, n, nb, domain)
        pair_rates(nb, n, h, nu, eta2, viscous_form, False, False, True, None, drho, acc_new,
                   buf, F_COMPUTE, uniform_mass)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        for i in range(n):
            for d in range(2):
                vel[i, d] += half * (acc_p[i, d] + acc_new[i, d]) + dt * acc_v[i, d]
                acc_p[i, d] = acc_new[i, d]
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, lo, hi, periodic, rho0, rho_dev_max,
                                 ke_max)
            if status != guard.OK:
                return nb, status, step + 1
        lap(on, tacc, OTHER, t0)
    return nb, guard.OK, n_steps


@numba.njit(cache=True)
def ab_weights(levels, dt, h1, h2):
    """Weights (c0, c1, c2) of the rates at t_n, t_n - h1 and t_n - h1 - h2 in
    y^(n+1) = y^n + c0 F^n + c1 F^(n-1) + c2 F^(n-2): the integral over [t_n, t_n + dt] of
    the polynomial through the levels + 1 stored rates (variable-step Adams-Bashforth)."""
    if levels == 0:
        return dt, 0.0, 0.0
    b = 0.5 * dt * dt
    if levels == 1:
        return dt + b / h1, -b / h1, 0.0
    a = dt * dt * dt / 3.0
    c0 = (a + (2.0 * h1 + h2) * b + h1 * (h1 + h2) * dt) / (h1 * (h1 + h2))
    c1 = -(a + (h1 + h2) * b) / (h1 * h2)
    c2 = (a + h1 * b) / ((h1 + h2) * h2)
    return c0, c1, c2


@numba.njit(cache=True)
def _advance_ab3(n_steps, dt, pos, vel, rho, p, m, pid, acc, drho, hist, ab_state, pos_ref,
                 nb, domain, phys, c, gamma, skin, full, rho_dev_max, ke_max, diffusion,
                 shift_coef, shift, buf, refl, tacc):
    """``_advance`` with the one-pass AB3 scheme (module docstring). hist holds the rates
    of the last two steps, ab_state = (stored levels, their two step sizes)."""
    n = pos.shape[0]
    lo, hi, periodic, wall_on, _, _ = domain
    h, nu, eta2, viscous_form, rho0, force, has_force, uniform_mass = phys
    status = guard.OK
    done = n_steps
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        nb, _ = maybe_rebuild(False, pos, vel, rho, p, m, pid, (hist,), (), pos_ref,
                              nb, n, domain, h, skin, full)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        tait(rho, p, n, rho0, c, gamma)
        refresh(pos, vel, rho, p, n, nb, domain)
        if shift_coef > 0.0:
            concentration_gradient(nb[5], nb[10], nb[8], n, nb[3], nb[4], h, shift)
        pair_rates(nb, n, h, nu, eta2, viscous_form, True, True, True, diffusion, drho, acc, buf,
                   F_COMPUTE, uniform_mass)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        if has_force:
            add_body_force(acc, n, force)
        c0, c1, c2 = ab_weights(int(ab_state[0]), dt, ab_state[1], ab_state[2])
        for i in range(n):
            for d in range(2):
                a = acc[i, d]
                u = vel[i, d]
                pos[i, d] += c0 * u + c1 * hist[i, 2 + d] + c2 * hist[i, 7 + d]
                vel[i, d] += c0 * a + c1 * hist[i, d] + c2 * hist[i, 5 + d]
                hist[i, 5 + d] = hist[i, d]
                hist[i, 7 + d] = hist[i, 2 + d]
                hist[i, d] = a
                hist[i, 2 + d] = u
            rho[i] += c0 * drho[i] + c1 * hist[i, 4] + c2 * hist[i, 9]
            hist[i, 9] = hist[i, 4]
            hist[i, 4] = drho[i]
        if shift_coef > 0.0:
            shift_particles(pos, n, shift_coef * h * dt, shift)
        ab_state[0] = min(ab_state[0] + 1.0, 2.0)
        ab_state[2] = ab_state[1]
        ab_state[1] = dt
        guard.reflect(pos, vel, n, lo, hi, wall_on, refl)
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, lo, hi, periodic, rho0, rho_dev_max,
                                 ke_max)
            if status != guard.OK:
                done = step + 1
                break
        lap(on, tacc, OTHER, t0)
    tait(rho, p, n, rho0, c, gamma)       # the written p belongs to the written rho
    return nb, status, done


def choose_integrator(sim):
    """'kdk' or 'ab3' for this run's dt: ``auto`` takes AB3 where omega_max dt and
    lambda_max dt are within AB3_MARGIN of its limits (acoustic: (c + U) |G|_max dt, |G| the
    pair-gradient symbol of ``lattice.acoustic_dt_limit``; viscous: lambda the operator's
    largest lattice decay rate, ``lattice.viscous_rate_max``) and the density is
    continuity."""
    choice = sim.prm["integrator"]
    if choice != "auto":
        return choice
    if sim.summation:
        return "kdk"
    omega_dt = (sim.c + sim.scene.U) * sim.dt * 2.0 / (acoustic_dt_limit(sim.prm["h_factor"])
                                                      * sim.dx)
    lambda_dt = sim.dt * sim.nu_visc / sim.h ** 2 * viscous_rate_max(
        sim.viscous_form, sim.prm["h_factor"], sim.prm["eta2_factor"])
    inside = (omega_dt <= AB3_MARGIN * AB3_IMAG_LIMIT and
              lambda_dt <= AB3_MARGIN * AB3_REAL_LIMIT)
    return "ab3" if inside else "kdk"


def sums_at_checked_positions(sim):
    """Whether every pair sum of a step is taken at the positions its list was checked at
    (``Simulation.verlet_skin``): AB3 yes; KDK's first pass is at mid-step positions, which
    the skin must cover."""
    return choose_integrator(sim) == "ab3"


def full_list(prm):
    """Whether the run needs the full neighbour list (summation density (3.9), shifting)."""
    return prm["density"] == "summation" or prm["shifting"] > 0.0


def setup(sim):
    """Density update (continuity or summation), the delta-SPH coefficient and shifting."""
    sim.summation = sim.prm["density"] == "summation"
    sim.diffusion = 2.0 * sim.prm["delta"] * sim.h * sim.c if sim.prm["delta"] > 0 else None
    sim.shift_coef = sim.prm["shifting"] * sim.scene.U
    sim.shift = np.zeros((sim.n, 2))
    sim.buf = pair_buffer(sim.n)


def _constants(sim):
    """The arguments both integrators and ``_prime`` take after the state arrays."""
    return sim.domain, sim.physics, sim.c, sim.prm["gamma"], sim.skin


def _state(sim):
    return (sim.pos, sim.vel, sim.rho, sim.p, sim.m, sim.pid, sim.acc_p, sim.acc_v, sim.drho,
            sim.pos_ref, sim.nb, *_constants(sim))


def prime(sim):
    """The integrator for this dt, a fresh neighbour list and, for KDK, the initial rates."""
    sim.integrator = choose_integrator(sim)
    if sim.integrator == "ab3":
        sim.hist = np.zeros((sim.n, HIST))
        sim.ab_state = np.zeros(3)
        sim.nb, _ = maybe_rebuild(True, sim.pos, sim.vel, sim.rho, sim.p, sim.m, sim.pid,
                                  (sim.hist,), (), sim.pos_ref, sim.nb, sim.n, sim.domain,
                                  sim.h, sim.skin, full_list(sim.prm))
        return
    sim.nb = _prime(*_state(sim), full_list(sim.prm), sim.diffusion, sim.buf)


def advance(sim, n_steps, dt):
    """n_steps steps of dt; returns (guard status, steps taken)."""
    rest = (sim.prm["rho_dev_max"], sim.ke_max, sim.diffusion, sim.shift_coef, sim.shift,
            sim.buf, sim.reflection_stats, sim.phase_time)     # alike for both integrators
    full = full_list(sim.prm)
    if sim.integrator == "ab3":
        sim.nb, status, done = _advance_ab3(
            n_steps, dt, sim.pos, sim.vel, sim.rho, sim.p, sim.m, sim.pid, sim.acc_v, sim.drho,
            sim.hist, sim.ab_state, sim.pos_ref, sim.nb, *_constants(sim), full, *rest)
    else:
        sim.nb, status, done = _advance(n_steps, dt, *_state(sim), sim.summation, full,
                                        *rest)
    return status, done


def sample(sim):
    """Method-specific time series: none for WCSPH."""
    return {}


def attributes(sim):
    return {**guard.reflection_attributes(sim.reflection_stats, sim.dx, sim.scene.U),
            "integrator": sim.integrator}


PHASES = (timers.NEIGHBOURS, timers.INTERACTIONS, timers.OTHER)
