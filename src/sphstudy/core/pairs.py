"""SPH pair sums of the governing equations (section 3), one gather loop each.

Each pair (a, b) is visited once (``pair_rates``); its terms are added to a and, for a
fluid b, with the opposite sign to b. Sums are taken in an order that does not depend on
the thread count (bitwise-reproducible results).

Terms (grad_a W_ab = F_ab r_ab, see ``kernel.py``):

* continuity (3.8):  d rho_a/dt = sum_b m_b u_ab . grad_a W_ab, with the kinematic ghost
  velocity (``vk``);
* pressure (3.12):   -(1/rho_a) grad p_a = -sum_b m_b (p_a/rho_a^2 + p_b/rho_b^2) grad_a W_ab
  (the extra 1/rho_a printed in (3.12) is a misprint: the sum already has units of
  grad p / rho);
* viscosity, with the no-slip ghost velocity (``vv``) and eta^2 = 0.01 h^2:
  - ``CLEARY`` (3.13), the paper's: 8 sum_b m_b (nu_a+nu_b)/(rho_a+rho_b)
    (u_ab . r_ab)/(r_ab^2 + eta^2) grad_a W_ab;
  - ``MORRIS`` (Morris, Fox & Zhu 1997): sum_b m_b (mu_a+mu_b)/(rho_a rho_b)
    (r_ab . grad_a W_ab)/(r_ab^2 + eta^2) u_ab, mu = rho nu.
  Both tend to nu lap u for a divergence-free field; on a lattice at fixed h/dx they carry a
  consistency error that does not vanish with N (docs/architecture.md has the numbers).
* summation density (3.9): rho_a = sum_b m_b W_ab (self term included).

Options beyond the paper (off in paper mode):

* delta-SPH density diffusion (Molteni & Colagrossi 2009), added to the continuity rate:
  2 delta h c sum_b V_b (rho_a - rho_b) F_ab, i.e. psi_ab . grad_a W_ab with
  psi_ab = 2 (rho_b - rho_a) r_ba / r_ab^2; it vanishes for a uniform density and is
  antisymmetric in a, b (conserves mass);
* the concentration gradient grad C_a = sum_b V_b grad_a W_ab used by particle shifting.
"""
import math
from collections import namedtuple

import numba
import numpy as np

from .kernel import grad_factor, w

Physics = namedtuple("Physics", "h nu eta2 viscous_form rho0 force has_force uniform_mass")
Physics.__doc__ = """The constants of a run's pair passes and body force, as the compiled loops take
them: h, the viscosity nu of (3.13) (normalised if asked), eta^2, the operator (CLEARY or
MORRIS), rho0, the body force (2,) and whether it is non-zero, and the particles' one mass
(or None: the masses of the list)."""

CLEARY, MORRIS = 0, 1
F_COMPUTE, F_STORE, F_LOAD = 0, 1, 2   # pair_rates: kernel gradients computed / also kept / reused


@numba.njit(cache=True, inline="always")
def _pair(geom, vel, dens, nu, eta2, viscous_form, continuity, viscous, pressure, diffusion):
    """The terms of pair (a, b) per unit mass of the partner: a gains m_b (cont + dif/rho_b)
    in d rho/dt and m_b (fx, fy) in acceleration; a fluid b gains m_a (cont - dif/rho_a)
    and -m_a (fx, fy). geom = (dx, dy, r^2, F_ab) of r_ab; vel = (kx, ky, vx, vy), u_a - u_b
    with the kinematic ghost velocity and with the no-slip one (the same for a fluid b);
    dens = (rho_a, rho_b, p_a/rho_a^2, p_b/rho_b^2). The pressure and the Cleary viscosity
    both act along r_ab: one coefficient carries both."""
    dx, dy, r2, fij = geom
    kx, ky, vx, vy = vel
    rhoi, rhoj, pri, prj = dens
    cont = 0.0
    dif = 0.0
    if continuity:
        cont = fij * (kx * dx + ky * dy)
        if diffusion is not None:
            dif = diffusion * (rhoi - rhoj) * fij
    fx = 0.0
    fy = 0.0
    along = 0.0
    if pressure:
        along = -(pri + prj)
    if viscous:
        if viscous_form == CLEARY:
            visc = 16.0 * nu * (vx * dx + vy * dy) / ((rhoi + rhoj) * (r2 + eta2))
            along = visc - (pri + prj) if pressure else visc
        else:
            c = nu * (rhoi + rhoj) * fij * r2 / (rhoi * rhoj * (r2 + eta2))
            fx = c * vx
            fy = c * vy
    if pressure or (viscous and viscous_form == CLEARY):
        along *= fij
        if viscous and viscous_form == MORRIS:
            fx += along * dx
            fy += along * dy
        else:
            fx = along * dx
            fy = along * dy
    return cont, dif, fx, fy


@numba.njit(cache=True, inline="always")
def _partner(k, j, values, mine, consts, f_mode, continuity, viscous, pressure, diffusion,
             uniform_mass, ghost):
    """Pair (i, j = idx[k]) of ``pair_rates``, j a ghost or not: i's gains (d rho/dt, a_x,
    a_y), mass included, and j's per unit mass of i (d rho/dt, -a_x, -a_y). values = the
    list's (pos, vk, vv, rho, p/rho^2, m, F per pair); mine = i's (x, y, u_x, u_y, rho,
    p/rho^2); consts = (h, nu, eta2, viscous_form)."""
    xi, yi, vix, viy, rhoi, pri = mine
    pos, vk, vv, rho, pr, m, fk = values
    h, nu, eta2, viscous_form = consts
    dx = xi - pos[j, 0]
    dy = yi - pos[j, 1]
    r2 = dx * dx + dy * dy
    rhoj = rho[j]
    if f_mode == F_LOAD:
        fij = fk[k]
    else:
        fij = grad_factor(math.sqrt(r2), h)
        if f_mode == F_STORE:
            fk[k] = fij
    vx = vix - vv[j, 0]
    vy = viy - vv[j, 1]
    kx = vix - vk[j, 0] if ghost else vx
    ky = viy - vk[j, 1] if ghost else vy
    cont, dif, fx, fy = _pair((dx, dy, r2, fij), (kx, ky, vx, vy),
                              (rhoi, rhoj, pri, pr[j]), nu, eta2, viscous_form, continuity,
                              viscous, pressure, diffusion)
    mj = 1.0 if uniform_mass is not None else m[j]
    dsi = 0.0
    if continuity:
        dsi = mj * cont
        if diffusion is not None:
            dsi += mj * dif / rhoj
            cont -= dif / rhoi
    return dsi, mj * fx, mj * fy, cont, fx, fy


def pair_buffer(n, chunks=4):
    """Scratch space for ``pair_rates``: one (d rho/dt, a_x, a_y) row set per chunk."""
    return np.zeros((chunks, n, 3))


@numba.njit(cache=True, parallel=True)
def pair_rates(lists, n, phys, drho, acc, buf, f_mode, continuity, viscous, pressure,
               diffusion, uniform_mass):
    """Fill drho[:n] (if ``continuity``) and acc[:n] with the selected terms of the module
    docstring, from ``lists`` (``lists.rebuild``) and the constants ``phys`` (``Physics``);
    ``diffusion`` is the delta-SPH coefficient 2 delta h c, or None (off).

    The loop runs over the half list (``lists.half_list``: each fluid pair once, every
    fluid-ghost pair; in each row the fluid partners first) and adds the pair terms to both
    partners: half the kernel evaluations of a gather over full lists (tests/reference_sums.py
    is that gather, in numpy, for the tests). A row's fluid partners take one velocity for
    both ghost kinds and are updated in turn; its ghosts are not.

    ``f_mode``: F_COMPUTE evaluates F_ab; F_STORE also keeps it in ``lists.f_pair``;
    F_LOAD reads it back instead, for a second pass at the same positions (an ISPH step:
    the sqrt and kernel are 45 % of a pressure pass), bitwise the same sums.
    ``uniform_mass``: ``phys.uniform_mass``, the mass of every particle, or None (the masses
    of the list): with one mass the sums are taken per unit mass and scaled once per
    particle.

    Callers name every selection by keyword (``continuity=True, viscous=False, ...``). The
    three term flags and f_mode must be constants (the loop is compiled for each
    combination); diffusion and uniform_mass select a variant by their type (None or a
    float), which numba does only for an argument of its own (so they are not read from
    ``phys``): a runtime test in the loop cost 14 % of the pass. The fluid is cut into
    buf.shape[0] fixed chunks, each adding into its own rows of buf; the rows are then
    summed in chunk order. The chunks do not depend on the thread count, so neither do the
    results (bitwise).
    """
    numba.literally(continuity)
    numba.literally(viscous)
    numba.literally(pressure)
    numba.literally(f_mode)
    # a parallel loop takes arrays and numbers, not tuples that hold arrays: unpacked here
    pos, vk, vv, rho, p, m = (lists.all.pos, lists.all.vk, lists.all.vv, lists.all.rho,
                              lists.all.p, lists.all.m)
    start, idx, mid = lists.half.start, lists.half.idx, lists.half.mid
    pr, fk = lists.p_rho2, lists.f_pair
    h, nu, eta2, viscous_form = phys.h, phys.nu, phys.eta2, phys.viscous_form
    if pressure:
        for j in numba.prange(pos.shape[0]):
            pr[j] = p[j] / (rho[j] * rho[j])
    nchunk = buf.shape[0]
    for c in numba.prange(nchunk):
        b = buf[c]
        b[:n] = 0.0
        values = (pos, vk, vv, rho, pr, m, fk)
        consts = (h, nu, eta2, viscous_form)
        for i in range(c * n // nchunk, (c + 1) * n // nchunk):
            rhoi = rho[i]
            mine = (pos[i, 0], pos[i, 1], vv[i, 0], vv[i, 1], rhoi, pr[i])
            mi = 1.0 if uniform_mass is not None else m[i]
            sd = 0.0
            ax = 0.0
            ay = 0.0
            for k in range(start[i], mid[i]):          # fluid partners: both gain
                j = idx[k]
                dsi, axi, ayi, cj, fx, fy = _partner(
                    k, j, values, mine, consts, f_mode, continuity, viscous, pressure,
                    diffusion, uniform_mass, ghost=False)
                sd += dsi
                ax += axi
                ay += ayi
                if continuity:
                    b[j, 0] += mi * cj
                b[j, 1] -= mi * fx
                b[j, 2] -= mi * fy
            for k in range(mid[i], start[i + 1]):      # ghosts: only i gains
                dsi, axi, ayi, _, _, _ = _partner(
                    k, idx[k], values, mine, consts, f_mode, continuity, viscous,
                    pressure, diffusion, uniform_mass, ghost=True)
                sd += dsi
                ax += axi
                ay += ayi
            b[i, 0] += sd
            b[i, 1] += ax
            b[i, 2] += ay
    scale = 1.0
    if uniform_mass is not None:
        scale = uniform_mass
    for i in numba.prange(n):
        sd = 0.0
        ax = 0.0
        ay = 0.0
        for c in range(nchunk):
            sd += buf[c, i, 0]
            ax += buf[c, i, 1]
            ay += buf[c, i, 2]
        if continuity:
            drho[i] = scale * sd
        acc[i, 0] = scale * ax
        acc[i, 1] = scale * ay


@numba.njit(cache=True, parallel=True)
def kernel_sums(qpos, nq, start, idx, pos, weight, values, h):
    """Kernel-weighted sums at query points: s0[q] = sum_j weight_j W_qj and
    s[q, c] = sum_j weight_j values[j, c] W_qj over the listed neighbours j.

    Summation density (3.9) and the node density (5.3) are s0 with weight = m; a Shepard
    interpolation (2.8) of a field A is s / s0 with weight = m / rho.
    """
    nc = values.shape[1]
    if nc > 2:
        raise ValueError("kernel_sums: at most 2 value columns")
    s0 = np.zeros(nq)
    s = np.zeros((nq, nc))
    for q in numba.prange(nq):
        xq = qpos[q, 0]
        yq = qpos[q, 1]
        a0 = 0.0   # sums in registers: accumulating in s0/s costs a store per pair
        a1 = 0.0
        a2 = 0.0
        for k in range(start[q], start[q + 1]):
            j = idx[k]
            dx = xq - pos[j, 0]
            dy = yq - pos[j, 1]
            wq = weight[j] * w(math.sqrt(dx * dx + dy * dy), h)
            a0 += wq
            if nc > 0:
                a1 += wq * values[j, 0]
            if nc > 1:
                a2 += wq * values[j, 1]
        s0[q] = a0
        if nc > 0:
            s[q, 0] = a1
        if nc > 1:
            s[q, 1] = a2
    return s0, s


@numba.njit(cache=True, parallel=True)
def divergence_sums(qpos, qvel, nq, start, idx, pos, vel, weight, h):
    """The SPH velocity divergence at query points q that are particles of velocity qvel:
    div_q = sum_j weight_j (u_j - u_q) . grad_q W_qj over the listed neighbours j, i.e.
    -(1/rho_q) d rho_q/dt of the continuity equation (3.8) with weight = m / rho (the
    difference form: zero for a uniform velocity, whatever the particle order)."""
    out = np.zeros(nq)
    for q in numba.prange(nq):
        xq = qpos[q, 0]
        yq = qpos[q, 1]
        uq = qvel[q, 0]
        vq = qvel[q, 1]
        a = 0.0
        for k in range(start[q], start[q + 1]):
            j = idx[k]
            dx = xq - pos[j, 0]
            dy = yq - pos[j, 1]
            f = weight[j] * grad_factor(math.sqrt(dx * dx + dy * dy), h)
            a += f * ((vel[j, 0] - uq) * dx + (vel[j, 1] - vq) * dy)
        out[q] = a
    return out


@numba.njit(cache=True, parallel=True)
def concentration_gradient(lists, n, h, out):
    """grad C_a = sum_b (m_b/rho_b) grad_a W_ab over fluid and ghosts, from the full list
    (zero on a perfect, complete lattice); particle shifting moves particles down this
    gradient."""
    pos, m, rho = lists.all.pos, lists.all.m, lists.all.rho
    start, idx = lists.full.start, lists.full.idx
    for i in numba.prange(n):
        gx = 0.0
        gy = 0.0
        for k in range(start[i], start[i + 1]):
            j = idx[k]
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            c = m[j] / rho[j] * grad_factor(math.sqrt(dx * dx + dy * dy), h)
            gx += c * dx
            gy += c * dy
        out[i, 0] = gx
        out[i, 1] = gy


@numba.njit(cache=True)
def add_body_force(acc, n, force):
    """acc[:n] += f, the body force per unit mass of (3.1) (callers skip it where the scene
    has none)."""
    for a in range(n):
        acc[a, 0] += force[0]
        acc[a, 1] += force[1]


@numba.njit(cache=True)
def add_wall_force(acc, pos, n, lo, hi, wall_on, d_coef, r0):
    """acc[:n] += the Lennard-Jones boundary force of Monaghan (1994, J. Comput. Phys. 110,
    399, eq. (4.4); p1 = 12, p2 = 4) of every wall within r0, as a function of the
    distance r to the wall plane (the limit of boundary particles placed densely along
    it): D/r ((r0/r)^12 - (r0/r)^4) along the inward normal, zero from r0 on. D = d_coef
    (a squared speed); nothing for a particle past the wall (the safety net's case)."""
    for a in range(n):
        for ax in range(2):
            for side in range(2):
                if not wall_on[2 * ax + side]:
                    continue
                r = pos[a, ax] - lo[ax] if side == 0 else hi[ax] - pos[a, ax]
                if r <= 0.0 or r >= r0:
                    continue
                q = r0 / r
                q4 = q * q * q * q
                f = d_coef / r * (q4 * q4 * q4 - q4)
                acc[a, ax] += f if side == 0 else -f


@numba.njit(cache=True)
def shift_particles(pos, n, d, grad_c):
    """Particle shifting (Xu, Stansby & Laurence 2009; Skillen et al. 2013): move each
    particle down the concentration gradient, x -= d grad C, d = shifting h U dt (so the
    shift per unit time does not depend on dt). The velocity and density are not
    re-interpolated to the new position (an O(dr) correction skipped)."""
    for a in range(n):
        pos[a, 0] -= d * grad_c[a, 0]
        pos[a, 1] -= d * grad_c[a, 1]
