"""The transport-velocity formulation (TVF; Adami, Hu & Adams 2013, J. Comput. Phys. 241,
292), the peer PySPH's default scheme for the cavity and the Taylor-Green vortex.

Weakly compressible, with three changes against WCSPH that keep the particles ordered:

* summation density rho_a = m_a sum_b W_ab (3.9) and the linear state equation
  p = c^2 (rho - rho0) (Adami et al. eq. 9 with gamma = 1, as PySPH's TVF takes it);
* the particles move with the transport velocity u~ = u + (dt/2) a_b, where a_b is the
  acceleration of a constant background pressure p_b (``tvf_background`` rho0 c^2; PySPH's
  example: p_b = rho0 c^2), which pushes them toward a uniform arrangement and acts on the
  positions only;
* the momentum equation carries the artificial stress A = rho u (u~ - u) of moving with u~
  instead of u (eq. 4).

Adami et al.'s pair forms (eqs. 5, 8, 9 of the paper; V = m / rho):

    du_a/dt = 1/m_a sum_b (V_a^2 + V_b^2) [ -p~_ab grad_a W_ab
                  + (A_a + A_b)/2 . grad_a W_ab + eta~_ab u_ab (r_ab . grad_a W_ab)/(r^2 + eta^2) ]
    a_b,a   = -p_b/m_a sum_b (V_a^2 + V_b^2) grad_a W_ab

with p~_ab = (rho_b p_a + rho_a p_b)/(rho_a + rho_b) and eta~_ab = 2 eta_a eta_b /
(eta_a + eta_b), eta = rho nu: on a uniform lattice the viscous term is Morris et al.'s
(``viscous`` is not read; ``viscous_normalise`` scales it as it scales Morris's).

Walls are the paper's ghost images (5.1)-(5.2) (Adami et al. use wall particles with an
extrapolated pressure): density and pressure copied, the no-slip image velocity in the
viscous term, no artificial stress from a wall image (a periodic copy carries its
source's). Time integration (PySPH's ``TransportVelocityStep``): u^(n+1/2) = u^n + dt/2 a^n,
u~ = u^(n+1/2) + dt/2 a_b^n, x^(n+1) = x^n + dt u~; density, pressure and both accelerations
at x^(n+1); u^(n+1) = u^(n+1/2) + dt/2 a^(n+1). No paper time step (the scheme is not in the
paper): the CFL limit with c = c_factor U.
"""
import math
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from ..core.kernel import grad_factor
from ..core.lattice import lattice_laplacian
from ..core.lists import maybe_rebuild, refresh
from ..core.pairs import MORRIS, add_forces
from ..runner import guard, timers
from ..runner.loop import Method
from ..runner.timers import INTERACTIONS, NEIGHBOURS, OTHER, lap
from .wcsph import GUARD_EVERY, _summation

Options = namedtuple("Options", "c skin pb nu eta2 rho_dev_max ke_max walls nu_edac")
Options.__doc__ = """The TVF loops' settings: sound speed c, the Verlet skin, the background
pressure p_b, the viscosity nu (normalised if asked) and eta^2, the guard's density and
energy bounds, the wall treatment (``loop.Walls``), and EDAC's pressure diffusivity nu_e
(0: TVF's state equation; > 0: the pressure evolved by EDAC, ``EDAC_FORM``)."""

Rates = namedtuple("Rates", "acc acc_b uhat dp")
Rates.__doc__ = """TVF's state beyond the fluid: the acceleration a, the background-pressure
acceleration a_b and the transport velocity u~, each (n, 2), and EDAC's dp/dt (n,)."""

EDAC_FORM = """With nu_e > 0 (``--method edac --set edac_tvf=true``) the loop is EDAC's form for
flows without a free surface, as the peer PySPH assembles it (Ramachandran & Puri 2019,
section 3.3): the pressure is evolved instead of taken from rho,

    dp_a/dt = sum_b (rho_a / rho_b) c^2 m_b u_ab . grad_a W_ab
              + 1/m_a sum_b (V_a^2 + V_b^2) eta_e,ab (p_a - p_b) (r_ab . grad_a W_ab)/(r^2 + eta^2),

eta_e,ab = 2 nu_e rho_a rho_b / (rho_a + rho_b), stepped as the WCSPH density is, with the
mid-step velocity: p^(n+1) = p^n + dt dp/dt (x^(n+1), u^(n+1/2)), before the force (by
halves around the drift it went unstable on the Taylor-Green vortex at nx = 50), and
the momentum equation takes the pressure less the plain mean of each particle's
neighbours' (p_avg,a, itself included: Basa, Quinlan & Lastiwka 2009)."""


@numba.njit(cache=True, parallel=True)
def edac_rate(lists, n, h, opts, dp):
    """EDAC's dp/dt (``EDAC_FORM``) of every fluid particle into dp, by gather over the
    full list, ghosts with their kinematic velocities (as in (3.8))."""
    pos, vk, rho, p, m = lists.all.pos, lists.all.vk, lists.all.rho, lists.all.p, lists.all.m
    start, idx = lists.full.start, lists.full.idx
    # the settings as scalars: a parallel loop takes no nested tuple (opts.walls)
    c2, nu_edac, eta2 = opts.c * opts.c, opts.nu_edac, opts.eta2
    for a in numba.prange(n):
        va = m[a] / rho[a]
        total = 0.0
        for k in range(start[a], start[a + 1]):
            b = idx[k]
            dx = pos[a, 0] - pos[b, 0]
            dy = pos[a, 1] - pos[b, 1]
            r2 = dx * dx + dy * dy
            f = grad_factor(math.sqrt(r2), h)
            vb = m[b] / rho[b]
            eta = 2.0 * nu_edac * rho[a] * rho[b] / (rho[a] + rho[b])
            total += rho[a] / rho[b] * c2 * m[b] * f * ((vk[a, 0] - vk[b, 0]) * dx +
                                                        (vk[a, 1] - vk[b, 1]) * dy)
            total += (va * va + vb * vb) / m[a] * eta * (p[a] - p[b]) * f * r2 / (r2 + eta2)
        dp[a] = total


@numba.njit(cache=True, parallel=True)
def tvf_rates(lists, n, h, opts, uhat, acc, acc_b):
    """Fill acc[:n] and acc_b[:n] with the two sums of the module docstring, by gather
    over the full list (fluid and ghosts), u~ = uhat[:n]; for EDAC's form (opts.nu_edac >
    0) with the pressure less its neighbours' mean (``EDAC_FORM``). The order of each
    particle's sum is that of its list: the same on any number of threads."""
    pos, vv, rho, p, m = lists.all.pos, lists.all.vv, lists.all.rho, lists.all.p, lists.all.m
    src, mirror = lists.ghosts.src, lists.ghosts.mirror
    start, idx = lists.full.start, lists.full.idx
    ntot = pos.shape[0]
    pavg = np.zeros(n)
    if opts.nu_edac > 0.0:
        for a in numba.prange(n):
            total = p[a]
            for k in range(start[a], start[a + 1]):
                total += p[idx[k]]
            pavg[a] = total / (start[a + 1] - start[a] + 1)
    stress = np.zeros((ntot, 4))           # A_xx, A_xy, A_yx, A_yy of (4)
    for a in numba.prange(n):
        for k in range(2):
            for d in range(2):
                stress[a, 2 * k + d] = rho[a] * vv[a, k] * (uhat[a, d] - vv[a, d])
    for g in numba.prange(src.shape[0]):
        if mirror[g, 0] == 0 and mirror[g, 1] == 0:     # a periodic copy (a wall image: 0)
            for c in range(4):
                stress[n + g, c] = stress[src[g], c]
    nu, eta2, pb = opts.nu, opts.eta2, opts.pb
    for a in numba.prange(n):
        va = m[a] / rho[a]
        pa = p[a] - pavg[a]
        ax = 0.0
        ay = 0.0
        bx = 0.0
        by = 0.0
        for k in range(start[a], start[a + 1]):
            b = idx[k]
            dx = pos[a, 0] - pos[b, 0]
            dy = pos[a, 1] - pos[b, 1]
            r2 = dx * dx + dy * dy
            f = grad_factor(math.sqrt(r2), h)
            vb = m[b] / rho[b]
            w2 = (va * va + vb * vb) / m[a]
            pab = (rho[b] * pa + rho[a] * (p[b] - pavg[a])) / (rho[a] + rho[b])
            visc = 2.0 * nu * rho[a] * rho[b] / (rho[a] + rho[b]) * f * r2 / (r2 + eta2)
            sx = 0.5 * ((stress[a, 0] + stress[b, 0]) * dx + (stress[a, 1] + stress[b, 1]) * dy)
            sy = 0.5 * ((stress[a, 2] + stress[b, 2]) * dx + (stress[a, 3] + stress[b, 3]) * dy)
            ax += w2 * ((sx - pab * dx) * f + visc * (vv[a, 0] - vv[b, 0]))
            ay += w2 * ((sy - pab * dy) * f + visc * (vv[a, 1] - vv[b, 1]))
            bx -= pb * w2 * f * dx
            by -= pb * w2 * f * dy
        acc[a, 0] = ax
        acc[a, 1] = ay
        acc_b[a, 0] = bx
        acc_b[a, 1] = by


@numba.njit(cache=True)
def _rates(fluid, rates, lists, domain, phys, opts, dt):
    """Density (3.9), pressure and both accelerations at the fluid's positions, u~ =
    rates.uhat (the lists hold those positions: ``maybe_rebuild`` was called). The
    pressure: TVF's state equation; EDAC's form, its rate at u^(n+1/2) and the step
    p += dt dp/dt (0 at t = 0)."""
    pos, vel, rho, p = fluid.pos, fluid.vel, fluid.rho, fluid.p
    n = pos.shape[0]
    refresh(pos, vel, rho, p, n, lists, domain)
    _summation(rho, n, lists, phys.h)
    if opts.nu_edac > 0.0:
        refresh(pos, vel, rho, p, n, lists, domain)
        edac_rate(lists, n, phys.h, opts, rates.dp)
        for i in range(n):
            p[i] += dt * rates.dp[i]
    else:
        c2 = opts.c * opts.c
        for i in range(n):
            p[i] = c2 * (rho[i] - phys.rho0)
    refresh(pos, vel, rho, p, n, lists, domain)
    tvf_rates(lists, n, phys.h, opts, rates.uhat, rates.acc, rates.acc_b)
    add_forces(rates.acc, pos, n, domain, phys, opts.walls)


@numba.njit(cache=True)
def _prime(fluid, rates, lists, domain, phys, opts):
    """Fresh lists and the rates at t = 0 (u~ = u)."""
    lists, _ = maybe_rebuild(True, fluid, (rates.acc, rates.acc_b, rates.uhat), (), lists,
                             domain, phys.h, opts.skin, True)
    rates.uhat[:] = fluid.vel
    _rates(fluid, rates, lists, domain, phys, opts, 0.0)
    return lists


@numba.njit(cache=True)
def _advance(n_steps, dt, fluid, rates, lists, domain, phys, opts, tally):
    """Take n_steps TVF steps of dt in place (module docstring). Returns (lists, status,
    steps taken)."""
    pos, vel, rho, m = fluid.pos, fluid.vel, fluid.rho, fluid.m
    acc, acc_b, uhat = rates.acc, rates.acc_b, rates.uhat
    n = pos.shape[0]
    half = 0.5 * dt
    tacc = tally.phase_time
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        for i in range(n):
            for d in range(2):
                vel[i, d] += half * acc[i, d]
                uhat[i, d] = vel[i, d] + half * acc_b[i, d]
                pos[i, d] += dt * uhat[i, d]
        if opts.walls.reflect:
            guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                          tally.reflections, tally.reflected)
        t0 = lap(on, tacc, OTHER, t0)
        lists, _ = maybe_rebuild(False, fluid, (acc, acc_b, uhat), (), lists, domain, phys.h,
                                 opts.skin, True)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        _rates(fluid, rates, lists, domain, phys, opts, dt)
        t0 = lap(on, tacc, INTERACTIONS, t0)
        for i in range(n):
            for d in range(2):
                vel[i, d] += half * acc[i, d]
        if (step + 1) % GUARD_EVERY == 0 or step == n_steps - 1:
            status = guard.check(pos, vel, rho, m, n, domain.lo, domain.hi, domain.periodic,
                                 phys.rho0, opts.rho_dev_max, opts.ke_max)
            if status != guard.OK:
                return lists, status, step + 1
        lap(on, tacc, OTHER, t0)
    return lists, guard.OK, n_steps


@dataclass
class State:
    """TVF's part of a run: its settings and the rates it carries between steps."""
    c: float
    pb: float
    nu: float
    nu_edac: float = 0.0
    rates: object = None


class TVF(Method):
    """The transport-velocity formulation (module docstring)."""

    plans_without_state = True          # c = c_factor U, from the parameters
    edac = False                        # EDAC's form (EDAC_FORM): methods.edac sets it

    def __init__(self, edac=False):
        self.edac = edac

    def signal_speed(self, sim):
        return sim.prm["c_factor"] * sim.scene.U

    def full_list(self, prm):
        """Summation density and the gather of ``tvf_rates`` take the full list."""
        return True

    def setup(self, sim):
        """c, p_b and the viscosity of Adami et al.'s operator (Morris's on a lattice, so
        ``viscous_normalise`` takes Morris's scale)."""
        prm = sim.prm
        c = self.signal_speed(sim)
        nu = sim.nu
        if prm["viscous_normalise"]:
            nu *= 2.0 / lattice_laplacian(MORRIS, prm["h_factor"], prm["eta2_factor"])
        nu_edac = prm["edac_alpha"] * sim.h * c / 8.0 if self.edac else 0.0
        return State(c=c, pb=prm["tvf_background"] * sim.rho0 * c * c, nu=nu, nu_edac=nu_edac)

    def options(self, sim):
        st, prm = sim.method_state, sim.prm
        return Options(st.c, sim.skin, st.pb, st.nu, sim.eta2, prm["rho_dev_max"], sim.ke_max,
                       sim.walls, st.nu_edac)

    def prime(self, sim):
        n = sim.n
        st = sim.method_state
        st.rates = Rates(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n))
        sim.lists = _prime(sim.fluid, st.rates, sim.lists, sim.domain, sim.physics,
                           self.options(sim))

    def advance(self, sim, n_steps, dt):
        sim.lists, status, done = _advance(n_steps, dt, sim.fluid, sim.method_state.rates,
                                           sim.lists, sim.domain, sim.physics,
                                           self.options(sim), sim.tally)
        return status, done

    def attributes(self, sim):
        st = sim.method_state
        out = {"c": st.c, "tvf_pb": st.pb}
        if self.edac:
            out["edac_nu"] = st.nu_edac
        return out

    def plan(self, sim):
        return {"c": self.signal_speed(sim)}
