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

``xsph: eps`` (not in the paper; 0: off) moves the particles with the XSPH velocity
u + eps sum_b m_b (u_b - u_a) W_ab / rho_ab (Monaghan 1989; ``pairs.xsph_velocity``) in
both integrators' drift (AB3: the position rate; KDK: x^(n+1) = x^n + dt (u_h + XSPH at
x_h)), the velocity itself unchanged. PySPH's WCSPH scheme takes eps = 0.5.
"""
import math
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from ..core.eos import tait, tait_density
from ..core.kernel import w
from ..core.lattice import acoustic_dt_limit, viscous_rate_max
from ..core.lists import maybe_rebuild, refresh
from ..core.pairs import (F_COMPUTE, Diffusion, add_body_force, add_forces,
                          NO_GRADIENT, concentration_gradient, kernel_sums, pair_rates,
                          shift_particles, xsph_velocity)
from ..numba_cache import CALLS_PARALLEL
from ..runner import guard, timers
from ..runner.loop import Method
from ..runner.timers import INTERACTIONS, NEIGHBOURS, OTHER, lap

GUARD_EVERY = 64
AB3_IMAG_LIMIT = 0.7236   # largest stable |omega dt| of AB3 on the imaginary axis
AB3_REAL_LIMIT = 6.0 / 11.0   # largest stable lambda dt on the negative real axis
AB3_MARGIN = 0.5          # auto takes AB3 within this fraction of both limits
# The AB3 history: the columns of History.past, the rates of one and two steps back
PREV_ACC, PREV_VEL, PREV_DRHO, PREV2_ACC, PREV2_VEL, PREV2_DRHO = 0, 2, 4, 5, 7, 9
HIST = 10

Options = namedtuple("Options", "c gamma skin summation full rho_dev_max ke_max diffusion "
                                "shift_coef xsph walls edac")
Options.__doc__ = """The WCSPH step loops' settings: sound speed c and Tait exponent of (4.1),
the Verlet skin, summation density (else continuity), whether the full list is kept, the
guard's density and energy bounds, the diffusion term (``pairs.Diffusion``: delta-SPH; or
None), the shifting coefficient (shifting U), the XSPH coefficient epsilon
(``pairs.xsph_velocity``; 0: off), the wall treatment (``loop.Walls``) and
whether the pressure is the state (``methods.edac``: the continuity pass's rate is then
dp/dt / c^2, and rho stays rho0)."""

Rates = namedtuple("Rates", "acc_p acc_v drho")
Rates.__doc__ = """KDK's stored rates: the pressure acceleration a_p^n, the viscous (and body
force) acceleration a_v^(n-1/2) and the density rate."""

History = namedtuple("History", "acc drho past levels")
History.__doc__ = """AB3's rates: the acceleration and density rate of this step, those of the
last two steps in past (n, HIST: columns PREV_ACC ... PREV2_DRHO), and levels = (stored
steps, the last two step sizes)."""

Work = namedtuple("Work", "shift xsph")
Work.__doc__ = """Scratch of the step loops: the shifting concentration gradient and the XSPH
drift correction (``pairs.xsph_velocity``)."""


def new_work(n):
    """Zeroed ``Work`` for n particles (a zero XSPH correction is XSPH off)."""
    return Work(np.zeros((n, 2)), np.zeros((n, 2)))


@numba.njit(cache=True)
def _equation_of_state(rho, p, n, rho0, opts):
    """p from rho by the Tait equation (4.1); nothing for EDAC, whose p is its own state."""
    if not opts.edac:
        tait(rho, p, n, rho0, opts.c, opts.gamma)


@numba.njit(cache=True, inline="always")
def _add_rate(rho, p, i, change, opts):
    """Particle i's step of the continuity pass's rate: rho += change; EDAC: p += c^2
    change (its rate is dp/dt / c^2, ``methods.edac``)."""
    if opts.edac:
        p[i] += opts.c * opts.c * change
    else:
        rho[i] += change


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _summation(rho, n, lists, h):
    """Summation density (3.9) from the full list, the self term included."""
    s0, _ = kernel_sums(lists.all.pos, n, lists.full.start, lists.full.idx, lists.all.pos,
                        lists.all.m, np.zeros((lists.all.pos.shape[0], 0)), h)
    w0 = w(0.0, h)
    for i in range(n):
        rho[i] = s0[i] + lists.all.m[i] * w0


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _prime(fluid, rates, lists, domain, phys, opts, work):
    """KDK's rates at the initial state (a_p^0, a_v^0) and a fresh neighbour list."""
    n = fluid.pos.shape[0]
    lists, _ = maybe_rebuild(True, fluid, (rates.acc_p, rates.acc_v), (rates.drho,), lists,
                             domain, phys.h, opts.skin, opts.full)
    _equation_of_state(fluid.rho, fluid.p, n, phys.rho0, opts)
    refresh(fluid.pos, fluid.vel, fluid.rho, fluid.p, n, lists, domain)
    pair_rates(lists, n, phys, rates.drho, rates.acc_v, f_mode=F_COMPUTE,
               continuity=True, viscous=True, pressure=False, diffusion=opts.diffusion,
               uniform_mass=phys.uniform_mass)
    add_body_force(rates.acc_v, n, phys.force)
    pair_rates(lists, n, phys, rates.drho, rates.acc_p, f_mode=F_COMPUTE,
               continuity=False, viscous=False, pressure=True, diffusion=None,
               uniform_mass=phys.uniform_mass)
    return lists


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _advance(n_steps, dt, fluid, rates, lists, domain, phys, opts, work, tally):
    """Take n_steps KDK steps of size dt in place (with shifting, the particles then move
    down the concentration gradient of x^n: ``pairs.shift_particles``); domain and phys:
    ``ghosts.Domain``, ``pairs.Physics``; the safety net's and the timers' record add to
    ``tally``. Returns (lists, status, steps taken)."""
    pos, vel, rho, p, m = fluid.pos, fluid.vel, fluid.rho, fluid.p, fluid.m
    acc_p, acc_v, drho = rates.acc_p, rates.acc_v, rates.drho
    n = pos.shape[0]
    h = phys.h
    tacc = tally.phase_time
    uh = np.empty((n, 2))
    xh = np.empty((n, 2))
    acc_new = np.empty((n, 2))
    half = 0.5 * dt
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        lists, _ = maybe_rebuild(False, fluid, (acc_p, acc_v), (drho,), lists, domain, h,
                                 opts.skin, opts.full)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        if opts.shift_coef > 0.0:    # the list values are those of x^n (the last step's refresh)
            concentration_gradient(lists, n, h, work.shift, f_mode=F_COMPUTE)
        for i in range(n):
            for d in range(2):
                uh[i, d] = vel[i, d] + half * (acc_p[i, d] + acc_v[i, d])
                xh[i, d] = pos[i, d] + half * uh[i, d]
        t0 = lap(on, tacc, OTHER, t0)
        refresh(xh, uh, rho, p, n, lists, domain)
        if opts.summation:
            pair_rates(lists, n, phys, drho, acc_v, f_mode=F_COMPUTE,
                       continuity=False, viscous=True, pressure=False, diffusion=None,
                       uniform_mass=phys.uniform_mass)
        else:
            pair_rates(lists, n, phys, drho, acc_v, f_mode=F_COMPUTE,
                       continuity=True, viscous=True, pressure=False,
                       diffusion=opts.diffusion, uniform_mass=phys.uniform_mass)
        if opts.xsph > 0.0:          # the drift's correction at (x_h, u_h)
            xsph_velocity(lists, n, h, opts.xsph, work.xsph)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        add_forces(acc_v, xh, n, domain, phys, opts.walls)
        for i in range(n):
            for d in range(2):
                pos[i, d] += dt * (uh[i, d] + work.xsph[i, d])
        if opts.shift_coef > 0.0:
            shift_particles(pos, n, opts.shift_coef * h * dt, work.shift, vel, NO_GRADIENT)
        if opts.walls.reflect:
            guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                          tally.reflections, tally.reflected)
        if opts.summation:
            refresh(pos, vel, rho, p, n, lists, domain)
            _summation(rho, n, lists, h)
        else:
            for i in range(n):
                _add_rate(rho, p, i, dt * drho[i], opts)
        _equation_of_state(rho, p, n, phys.rho0, opts)
        t0 = lap(on, tacc, OTHER, t0)
        refresh(pos, vel, rho, p, n, lists, domain)
        pair_rates(lists, n, phys, drho, acc_new, f_mode=F_COMPUTE,
                   continuity=False, viscous=False, pressure=True, diffusion=None,
                   uniform_mass=phys.uniform_mass)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        for i in range(n):
            for d in range(2):
                vel[i, d] += half * (acc_p[i, d] + acc_new[i, d]) + dt * acc_v[i, d]
                acc_p[i, d] = acc_new[i, d]
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, domain.lo, domain.hi, domain.periodic,
                                 phys.rho0, opts.rho_dev_max, opts.ke_max)
            if status != guard.OK:
                return lists, status, step + 1
        lap(on, tacc, OTHER, t0)
    return lists, guard.OK, n_steps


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


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _advance_ab3(n_steps, dt, fluid, history, lists, domain, phys, opts, work, tally):
    """``_advance`` with the one-pass AB3 scheme (module docstring) on ``History``."""
    pos, vel, rho, p, m = fluid.pos, fluid.vel, fluid.rho, fluid.p, fluid.m
    acc, drho, hist, levels = history.acc, history.drho, history.past, history.levels
    n = pos.shape[0]
    h = phys.h
    tacc = tally.phase_time
    status = guard.OK
    done = n_steps
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        lists, _ = maybe_rebuild(False, fluid, (hist,), (), lists, domain, h, opts.skin,
                                 opts.full)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        _equation_of_state(rho, p, n, phys.rho0, opts)
        refresh(pos, vel, rho, p, n, lists, domain)
        if opts.shift_coef > 0.0:
            concentration_gradient(lists, n, h, work.shift, f_mode=F_COMPUTE)
        pair_rates(lists, n, phys, drho, acc, f_mode=F_COMPUTE, continuity=True,
                   viscous=True, pressure=True, diffusion=opts.diffusion,
                   uniform_mass=phys.uniform_mass)
        if opts.xsph > 0.0:
            xsph_velocity(lists, n, h, opts.xsph, work.xsph)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        add_forces(acc, pos, n, domain, phys, opts.walls)
        c0, c1, c2 = ab_weights(int(levels[0]), dt, levels[1], levels[2])
        for i in range(n):
            for d in range(2):
                a = acc[i, d]
                u = vel[i, d] + work.xsph[i, d]     # the drift velocity (zero XSPH: off)
                pos[i, d] += c0 * u + c1 * hist[i, PREV_VEL + d] + c2 * hist[i, PREV2_VEL + d]
                vel[i, d] += c0 * a + c1 * hist[i, PREV_ACC + d] + c2 * hist[i, PREV2_ACC + d]
                hist[i, PREV2_ACC + d] = hist[i, PREV_ACC + d]
                hist[i, PREV2_VEL + d] = hist[i, PREV_VEL + d]
                hist[i, PREV_ACC + d] = a
                hist[i, PREV_VEL + d] = u
            _add_rate(rho, p, i, c0 * drho[i] + c1 * hist[i, PREV_DRHO] +
                      c2 * hist[i, PREV2_DRHO], opts)
            hist[i, PREV2_DRHO] = hist[i, PREV_DRHO]
            hist[i, PREV_DRHO] = drho[i]
        if opts.shift_coef > 0.0:
            shift_particles(pos, n, opts.shift_coef * h * dt, work.shift, vel, NO_GRADIENT)
        levels[0] = min(levels[0] + 1.0, 2.0)
        levels[2] = levels[1]
        levels[1] = dt
        if opts.walls.reflect:
            guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                          tally.reflections, tally.reflected)
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, domain.lo, domain.hi, domain.periodic,
                                 phys.rho0, opts.rho_dev_max, opts.ke_max)
            if status != guard.OK:
                done = step + 1
                break
        lap(on, tacc, OTHER, t0)
    _equation_of_state(rho, p, n, phys.rho0, opts)   # the written p belongs to the written rho
    return lists, status, done


@dataclass
class State:
    """WCSPH's part of a run: its settings (``Options`` less what the loop sets), the
    integrator ``prime`` chose, the rates it carries between steps (``Rates`` or
    ``History``) and its scratch."""
    c: float
    summation: bool
    diffusion: object          # pairs.Diffusion (delta-SPH, EDAC), or None
    shift_coef: float
    work: Work
    integrator: str = ""
    rates: object = None


def density_bound(prm, edac):
    """The guard's bound on |rho/rho0 - 1|: ``rho_dev_max``, where the density is what the
    state equation reads; none for EDAC, whose density is a number density of the
    particles (in ``edac_tvf``, the summation density of their volumes), no state: the
    disorder a square lattice passes through as the transport velocity rearranges it takes
    it past 0.2 (the Taylor-Green vortex at nx = 50, t ~ 0.3) and back, and PySPH's EDAC
    the same (docs/schemes.md). A diverging EDAC run is stopped by the energy, a
    non-finite value or an escaped particle."""
    return math.inf if edac else prm["rho_dev_max"]


class WCSPH(Method):
    """Weakly compressible SPH (module docstring)."""

    plans_without_state = True          # c = c_factor U, the integrator from the parameters
    edac = False                        # the pressure is the state (methods.edac)

    def signal_speed(self, sim):
        """c = c_factor U, from the parameters (a plan has no method state)."""
        return sim.prm["c_factor"] * sim.scene.U

    def full_list(self, prm):
        """Summation density (3.9) needs the full neighbour list."""
        return prm["density"] == "summation"

    def sums_at_checked_positions(self, sim):
        """AB3 yes; KDK's first pass is at mid-step positions, which the skin must cover."""
        return self.choose_integrator(sim) == "ab3"

    def setup(self, sim):
        """The density update (continuity or summation), delta-SPH and shifting."""
        prm = sim.prm
        c = prm["c_factor"] * sim.scene.U
        if np.any(sim.fluid.p != 0.0):      # a scene's initial pressure (Taylor-Green)
            sim.fluid.rho[:] = tait_density(sim.fluid.p, sim.rho0, c, prm["gamma"])
        return State(c=c, summation=prm["density"] == "summation",
                     diffusion=(Diffusion(2.0 * prm["delta"] * sim.h * c, False)
                                if prm["delta"] > 0 else None),
                     shift_coef=prm["shifting"] * sim.scene.U,
                     work=new_work(sim.n))

    def choose_integrator(self, sim):
        """'kdk' or 'ab3' for this run's dt: ``auto`` takes AB3 where omega_max dt and
        lambda_max dt are within AB3_MARGIN of its limits (acoustic: (c + U) |G|_max dt,
        |G| the pair-gradient symbol of ``lattice.acoustic_dt_limit``; viscous: lambda the
        operator's largest lattice decay rate, ``lattice.viscous_rate_max``) and the
        density is continuity."""
        choice = sim.prm["integrator"]
        if choice != "auto":
            return choice
        # from the parameters, as setup() derives the state: a plan has no method state
        if sim.prm["density"] == "summation":
            return "kdk"
        omega_dt = (self.signal_speed(sim) + sim.scene.U) * sim.dt * 2.0 / (
            acoustic_dt_limit(sim.prm["h_factor"]) * sim.dx)
        lambda_dt = sim.dt * sim.nu_visc / sim.h ** 2 * viscous_rate_max(
            sim.viscous_form, sim.prm["h_factor"], sim.prm["eta2_factor"])
        inside = (omega_dt <= AB3_MARGIN * AB3_IMAG_LIMIT and
                  lambda_dt <= AB3_MARGIN * AB3_REAL_LIMIT)
        return "ab3" if inside else "kdk"

    def options(self, sim):
        """The loops' ``Options`` for this run."""
        st, prm = sim.method_state, sim.prm
        return Options(st.c, prm["gamma"], sim.skin, st.summation, self.full_list(prm),
                       density_bound(prm, self.edac), sim.ke_max, st.diffusion, st.shift_coef,
                       prm["xsph"], sim.walls, self.edac)

    def prime(self, sim):
        """The integrator for this dt, a fresh neighbour list and, for KDK, the initial
        rates."""
        st, n = sim.method_state, sim.n
        st.integrator = self.choose_integrator(sim)
        if st.integrator == "ab3":
            st.rates = History(np.zeros((n, 2)), np.zeros(n), np.zeros((n, HIST)), np.zeros(3))
            sim.lists, _ = maybe_rebuild(True, sim.fluid, (st.rates.past,), (), sim.lists,
                                         sim.domain, sim.h, sim.skin, self.full_list(sim.prm))
            return
        st.rates = Rates(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n))
        sim.lists = _prime(sim.fluid, st.rates, sim.lists, sim.domain, sim.physics,
                           self.options(sim), st.work)

    def advance(self, sim, n_steps, dt):
        st = sim.method_state
        step = _advance_ab3 if st.integrator == "ab3" else _advance
        sim.lists, status, done = step(n_steps, dt, sim.fluid, st.rates, sim.lists, sim.domain,
                                       sim.physics, self.options(sim), st.work, sim.tally)
        return status, done

    def attributes(self, sim):
        return {"integrator": sim.method_state.integrator, "c": sim.method_state.c}

    def plan(self, sim):
        return {"c": self.signal_speed(sim), "integrator": self.choose_integrator(sim)}
