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

from ..core.kernel import grad_coef, grad_factor_of
from ..core.lattice import lattice_laplacian
from ..core.lists import maybe_rebuild, refresh
from ..core.pairs import MORRIS, add_forces, summation_density
from ..numba_cache import CALLS_PARALLEL
from ..runner import guard, timers
from ..runner.loop import Method
from ..runner.timers import INTERACTIONS, NEIGHBOURS, OTHER, lap
from .wcsph import GUARD_EVERY, density_bound

Options = namedtuple("Options", "c skin pb nu eta2 rho_dev_max ke_max walls nu_edac")
Options.__doc__ = """The TVF loops' settings: sound speed c, the Verlet skin, the background
pressure p_b, the viscosity nu (normalised if asked) and eta^2, the guard's density and
energy bounds, the wall treatment (``loop.Walls``), and EDAC's pressure diffusivity nu_e
(0: TVF's state equation; > 0: the pressure evolved by EDAC, ``EDAC_FORM``)."""

Rates = namedtuple("Rates", "acc acc_b uhat dp drift u0 p0 pavg")
Rates.__doc__ = """TVF's state beyond the fluid: the acceleration a, the background-pressure
acceleration a_b and the transport velocity u~, each (n, 2), EDAC's dp/dt (n,), the
predictor-corrector's drift dt/2 u~ and start of step u^n, p^n, and the neighbours' mean
pressure p_avg (EDAC's form)."""

EDAC_FORM = """With nu_e > 0 (``--method edac --set edac_tvf=true``) the loop is EDAC's form for
flows without a free surface, as the peer PySPH assembles it (Ramachandran & Puri 2019,
section 3.3): the pressure is evolved instead of taken from rho,

    dp_a/dt = sum_b (rho_a / rho_b) c^2 m_b u_ab . grad_a W_ab
              + 1/m_a sum_b (V_a^2 + V_b^2) eta_e,ab (p_a - p_b) (r_ab . grad_a W_ab)/(r^2 + eta^2),

eta_e,ab = 2 nu_e rho_a rho_b / (rho_a + rho_b), u_ab with the kinematic ghost velocity (as
in (3.8)); the momentum equation takes the pressure less the plain mean of each particle's
neighbours' within the kernel's support 2h, itself included (p_avg,a: Basa, Quinlan &
Lastiwka 2009; PySPH's ``ComputeAveragePressure``). Its sums are taken in TVF's gather
loop (``tvf_rates``). The step is the peer's predictor-corrector (``_advance_pec``), not TVF's
kick-drift-kick: a half step with the rates of the last midpoint, the rates there, then the
whole step from the start with them (docs/schemes.md has what each step gives)."""

# rows of the slot record of TVF's pair loop (``cells.Runs`` order, as ``pairs.pair_rates``):
# position, no-slip velocity, density, pressure, V^2 = (m / rho)^2, the artificial stress
# A_xx, A_xy, A_yx, A_yy of (4); for EDAC's form also the kinematic velocity and V
TX, TY, TVX, TVY, TRHO, TP, TV2, TA = range(8)
TKX, TKY, TVOL = 11, 12, 13
NROW = 14


@numba.njit(cache=True, inline="always")
def _gather_row(s, shell, vals, consts, edac):
    """The sums of slot s for ``tvf_rates`` over its full shell (``cells.Runs.shell``, its
    row): sum_t T_st (module docstring, the sum's terms before 1/m_s) and sum_t (V_s^2 +
    V_t^2) grad_s W_st; with ``edac`` (a constant of each copy of the loop) also the
    pressure rate's sums (``EDAC_FORM``), sum_t V_t u_st . grad_s W_st (times c^2 rho at the
    end) and the diffusion sum (divided by m_s at the end). s itself is among its partners:
    every term has a factor r_st or u_st, so it adds exact zeros."""
    two_nu, eta2, inv_h, coef, two_nu_e = consts
    xi, yi, vxi, vyi = vals[TX, s], vals[TY, s], vals[TVX, s], vals[TVY, s]
    rhoi, pri, v2i = vals[TRHO, s], vals[TP, s], vals[TV2, s]
    a0, a1, a2, a3 = vals[TA, s], vals[TA + 1, s], vals[TA + 2, s], vals[TA + 3, s]
    kxi, kyi = vals[TKX, s], vals[TKY, s]
    ax = 0.0
    ay = 0.0
    gx = 0.0
    gy = 0.0
    cont = 0.0
    dif = 0.0
    for d in range(shell.shape[0]):
        first = numba.uint64(shell[d, 0])
        for t in range(first, numba.uint64(shell[d, 1])):
            dx = xi - vals[TX, t]
            dy = yi - vals[TY, t]
            r2 = dx * dx + dy * dy
            rhoj = vals[TRHO, t]
            prj = vals[TP, t]
            f = grad_factor_of(math.sqrt(r2), inv_h, coef)
            w2f = (v2i + vals[TV2, t]) * f
            inv_sum = 1.0 / (rhoi + rhoj)
            pab = (rhoj * pri + rhoi * prj) * inv_sum
            visc = two_nu * rhoi * rhoj * inv_sum * r2 / (r2 + eta2)
            sx = 0.5 * ((a0 + vals[TA, t]) * dx + (a1 + vals[TA + 1, t]) * dy)
            sy = 0.5 * ((a2 + vals[TA + 2, t]) * dx + (a3 + vals[TA + 3, t]) * dy)
            ax += w2f * (sx - pab * dx + visc * (vxi - vals[TVX, t]))
            ay += w2f * (sy - pab * dy + visc * (vyi - vals[TVY, t]))
            gx += w2f * dx
            gy += w2f * dy
            if edac:
                k = f * ((kxi - vals[TKX, t]) * dx + (kyi - vals[TKY, t]) * dy)
                cont += vals[TVOL, t] * k
                dif += two_nu_e * rhoi * rhoj * inv_sum * r2 / (r2 + eta2) * w2f * (pri - prj)
    return ax, ay, gx, gy, cont, dif


@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def tvf_rates(lists, n, h, opts, uhat, acc, acc_b, dp, pavg):
    """Fill acc[:n] and acc_b[:n] with the two sums of the module docstring, u~ =
    uhat[:n], fluid and ghosts alike; for EDAC's form (opts.nu_edac > 0) with the pressure
    less its neighbours' mean pavg[:n] (``pairs.summation_density``), and its rate dp/dt
    into dp[:n] (``EDAC_FORM``). Each particle gathers its sums over its full shell
    (``lists.rebuild`` with ``shell``; ``cells.cell_runs`` says why not the symmetric
    loop), which reads contiguous runs and stores nothing per pair; LLVM vectorises it as
    ``pairs.pair_rates``. Each sum is one particle's, so its order does not depend on the
    thread count. With p_avg,a the mean, the momentum sum is that of p less p_avg,a
    (V_a^2 + V_b^2) grad_a W_ab summed, which is -a_b,a m_a / p_b: one more term per
    particle, not per pair."""
    pos, vk, vv, rho, p, m = (lists.all.pos, lists.all.vk, lists.all.vv, lists.all.rho,
                              lists.all.p, lists.all.m)
    src, mirror = lists.ghosts.src, lists.ghosts.mirror
    order, slot, shell = lists.runs.order, lists.runs.slot, lists.runs.shell
    if shell.shape[0] < n:
        raise ValueError("tvf_rates: the lists have no full shells (rebuild with shell)")
    edac = opts.nu_edac > 0.0
    ntot = pos.shape[0]
    stress = np.zeros((ntot, 4))
    for a in numba.prange(n):
        for k in range(2):
            for d in range(2):
                stress[a, 2 * k + d] = rho[a] * vv[a, k] * (uhat[a, d] - vv[a, d])
    for g in numba.prange(src.shape[0]):
        if mirror[g, 0] == 0 and mirror[g, 1] == 0:     # a periodic copy (a wall image: 0)
            for c in range(4):
                stress[n + g, c] = stress[src[g], c]
    nslot = order.shape[0]
    vals = np.empty((NROW, nslot))
    for s in numba.prange(nslot):
        a = order[s]
        if a >= 0:
            vol = m[a] / rho[a]
            vals[TX, s], vals[TY, s] = pos[a, 0], pos[a, 1]
            vals[TVX, s], vals[TVY, s] = vv[a, 0], vv[a, 1]
            vals[TRHO, s], vals[TP, s], vals[TV2, s] = rho[a], p[a], vol * vol
            for c in range(4):
                vals[TA + c, s] = stress[a, c]
            if edac:                   # rows only EDAC's form reads
                vals[TKX, s], vals[TKY, s], vals[TVOL, s] = vk[a, 0], vk[a, 1], vol
        else:                          # an empty slot: far away, at rest, no volume
            for r in range(NROW):
                vals[r, s] = 0.0
            vals[TX, s], vals[TY, s], vals[TRHO, s] = 1e9, 1e9, 1.0
    consts = (2.0 * opts.nu, opts.eta2, 1.0 / h, grad_coef(h), 2.0 * opts.nu_edac)
    pb = opts.pb
    c2 = opts.c * opts.c
    for i in numba.prange(n):
        if edac:               # the form as a constant of each copy of the row loop
            fx, fy, gx, gy, cont, dif = _gather_row(slot[i], shell[i], vals, consts, True)
        else:
            fx, fy, gx, gy, cont, dif = _gather_row(slot[i], shell[i], vals, consts, False)
        inv_m = 1.0 / m[i]
        mean = 0.0
        if edac:
            mean = pavg[i]
            dp[i] = c2 * rho[i] * cont + dif * inv_m
        acc[i, 0] = (fx + mean * gx) * inv_m
        acc[i, 1] = (fy + mean * gy) * inv_m
        acc_b[i, 0] = -pb * gx * inv_m
        acc_b[i, 1] = -pb * gy * inv_m


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _rates(fluid, rates, lists, domain, phys, opts):
    """Density (3.9), pressure and both accelerations at the fluid's positions, u~ =
    rates.uhat (the lists hold those positions: ``maybe_rebuild`` was called). The
    pressure: TVF's state equation; in EDAC's form it is the state, and its rate goes to
    rates.dp."""
    pos, vel, rho, p = fluid.pos, fluid.vel, fluid.rho, fluid.p
    n = pos.shape[0]
    refresh(pos, vel, rho, p, n, lists, domain)
    if opts.nu_edac == 0.0:
        summation_density(lists, n, phys.h, rho)
        c2 = opts.c * opts.c
        for i in range(n):
            p[i] = c2 * (rho[i] - phys.rho0)
    else:
        summation_density(lists, n, phys.h, rho, rates.pavg)
    refresh(pos, vel, rho, p, n, lists, domain)
    tvf_rates(lists, n, phys.h, opts, rates.uhat, rates.acc, rates.acc_b, rates.dp,
              rates.pavg)
    add_forces(rates.acc, pos, n, domain, phys, opts.walls)


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _prime(fluid, rates, lists, domain, phys, opts):
    """Fresh lists and the rates at t = 0 (u~ = u)."""
    lists, _ = maybe_rebuild(True, fluid, (rates.acc, rates.acc_b, rates.uhat), (), lists,
                             domain, phys.h, opts.skin, False, True)
    rates.uhat[:] = fluid.vel
    _rates(fluid, rates, lists, domain, phys, opts)
    return lists


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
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
                                 opts.skin, False, True)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        _rates(fluid, rates, lists, domain, phys, opts)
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


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def _advance_pec(n_steps, dt, fluid, rates, lists, domain, phys, opts, tally):
    """Take n_steps steps of EDAC's form (``EDAC_FORM``) in place by the peer's
    predictor-corrector (PySPH's ``PECIntegrator`` with ``EDACTVFStep``): from y^n =
    (x, u, p)^n and the rates of the last midpoint, u = u^n + dt/2 a, u~ = u + dt/2 a_b,
    x = x^n + dt/2 u~, p = p^n + dt/2 dp/dt; the rates at that midpoint; then the same
    from y^n with dt. The corrector moves a particle from its midpoint by dt u~ less the
    predictor's drift, not from x^n: a rebuild at the midpoint may have wrapped it across
    a periodic edge. Returns (lists, status, steps taken)."""
    pos, vel, rho, p, m = fluid.pos, fluid.vel, fluid.rho, fluid.p, fluid.m
    acc, acc_b, uhat, dp = rates.acc, rates.acc_b, rates.uhat, rates.dp
    drift, u0, p0 = rates.drift, rates.u0, rates.p0
    n = pos.shape[0]
    half = 0.5 * dt
    tacc = tally.phase_time
    for step in range(n_steps):
        on = step % timers.EVERY == 0
        t0 = timers.clock(on)
        for i in range(n):                      # the predictor, with the last rates
            for d in range(2):
                u0[i, d] = vel[i, d]
                vel[i, d] = u0[i, d] + half * acc[i, d]
                uhat[i, d] = vel[i, d] + half * acc_b[i, d]
                drift[i, d] = half * uhat[i, d]
                pos[i, d] += drift[i, d]
            p0[i] = p[i]
            p[i] = p0[i] + half * dp[i]
        t0 = lap(on, tacc, OTHER, t0)
        lists, _ = maybe_rebuild(False, fluid, (acc, acc_b, uhat, drift, u0), (dp, p0), lists,
                                 domain, phys.h, opts.skin, False, True)
        t0 = lap(on, tacc, NEIGHBOURS, t0)
        _rates(fluid, rates, lists, domain, phys, opts)     # at the midpoint
        t0 = lap(on, tacc, INTERACTIONS, t0)
        for i in range(n):                      # the corrector, from y^n
            for d in range(2):
                vel[i, d] = u0[i, d] + dt * acc[i, d]
                uhat[i, d] = vel[i, d] + dt * acc_b[i, d]
                pos[i, d] += dt * uhat[i, d] - drift[i, d]
            p[i] = p0[i] + dt * dp[i]
        if opts.walls.reflect:
            guard.reflect(pos, vel, fluid.pid, n, domain.lo, domain.hi, domain.wall_on,
                          tally.reflections, tally.reflected)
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
        """Every sum, EDAC's form's too, is on the cell runs (``tvf_rates``)."""
        return False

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
        return Options(st.c, sim.skin, st.pb, st.nu, sim.eta2, density_bound(prm, self.edac),
                       sim.ke_max, sim.walls, st.nu_edac)

    def prime(self, sim):
        n = sim.n
        st = sim.method_state
        st.rates = Rates(np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n),
                         np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n))
        sim.lists = _prime(sim.fluid, st.rates, sim.lists, sim.domain, sim.physics,
                           self.options(sim))

    def advance(self, sim, n_steps, dt):
        step = _advance_pec if self.edac else _advance
        sim.lists, status, done = step(n_steps, dt, sim.fluid, sim.method_state.rates,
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
