"""SPH pair sums of the governing equations (section 3), one gather loop each.

Each pair (a, b) is visited once (``pair_rates``); its terms are added to a and, with the
opposite sign, to b. Sums are taken in an order that does not depend on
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

* a diffusion term added to the continuity rate, D sum_b V_b (q_a - q_b) F_ab: D/2 times
  the Laplacian of q in the form of Brookshaw (1985), 2 sum_b V_b (q_a - q_b)
  (r_ab . grad_a W_ab) / r_ab^2 (``Diffusion``). It vanishes for a uniform q and is
  antisymmetric in a, b (conserves the sum of m q / rho). With q = rho it is delta-SPH
  density diffusion (Molteni & Colagrossi 2009), D = 2 delta h c: psi_ab . grad_a W_ab
  with psi_ab = 2 (rho_b - rho_a) r_ba / r_ab^2. With q = p it is the pressure diffusion
  of EDAC (``methods.edac``);
* the concentration gradient grad C_a = sum_b V_b grad_a W_ab used by particle shifting;
* the XSPH drift correction eps sum_b m_b (u_b - u_a) W_ab / rho_ab (``xsph_velocity``).
"""
import math
from collections import namedtuple

import numba
import numpy as np

from .cells import CHUNKS, SUB
from .kernel import SIGMA, grad_coef, grad_factor, grad_factor_of, w

Physics = namedtuple("Physics", "h nu eta2 viscous_form rho0 force has_force uniform_mass")
Physics.__doc__ = """The constants of a run's pair passes and body force, as the compiled loops take
them: h, the viscosity nu of (3.13) (normalised if asked), eta^2, the operator (CLEARY or
MORRIS), rho0, the body force (2,) and whether it is non-zero, and the particles' one mass
(or None: the masses of the list)."""

Diffusion = namedtuple("Diffusion", "coef of_pressure")
Diffusion.__doc__ = """The diffusion term of ``pair_rates`` (module docstring): its coefficient
D and the quantity diffused, the pressure (of_pressure) or else the density."""

CLEARY, MORRIS = 0, 1
F_COMPUTE, F_STORE, F_LOAD = 0, 1, 2   # pair_rates: kernel gradients computed / also kept / reused


@numba.njit(cache=True, inline="always")
def _pair(geom, vel, dens, nu, eta2, viscous_form, continuity, viscous, pressure, diffusion):
    """The terms of pair (a, b) per unit mass of the partner: a gains m_b (cont + dif/rho_b)
    in d rho/dt and m_b (fx, fy) in acceleration; a fluid b gains m_a (cont - dif/rho_a)
    and -m_a (fx, fy). geom = (dx, dy, r^2, F_ab) of r_ab; vel = (kx, ky, vx, vy), u_a - u_b
    with the kinematic ghost velocity and with the no-slip one (the same for a fluid b);
    dens = (rho_a, rho_b, p_a/rho_a^2, p_b/rho_b^2, q_a, q_b), q the diffused quantity
    (``Diffusion``). The pressure and the Cleary viscosity both act along r_ab: one
    coefficient carries both."""
    dx, dy, r2, fij = geom
    kx, ky, vx, vy = vel
    rhoi, rhoj, pri, prj, qi, qj = dens
    cont = 0.0
    dif = 0.0
    if continuity:
        cont = fij * (kx * dx + ky * dy)
        if diffusion is not None:
            dif = diffusion.coef * (qi - qj) * fij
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


# rows of ``lists.Slots.vals`` (SV, the volume m/rho, for the concentration gradient; SD,
# the quantity a ``Diffusion`` diffuses)
SX, SY, SKX, SKY, SVX, SVY, SRHO, SPR, SM, SV, SD = range(11)


@numba.njit(cache=True, inline="always")
def _partner(t, k, vals, fk, mine, consts, f_mode, continuity, viscous, pressure, diffusion,
             uniform_mass):
    """Pair (s, t) of ``pair_rates``, slots s < t: s's gains (d rho/dt, a_x, a_y), mass
    included, and t's per unit mass of s (d rho/dt, -a_x, -a_y); k is the pair's candidate
    number in fk (F per candidate). vals: ``Slots.vals``; mine = s's (x, y, kx, ky, vx, vy,
    rho, p/rho^2, q); consts = (h, nu, eta2, viscous_form, 1/h, grad_coef(h)); the flags as in
    ``pair_rates`` (each an argument: in a tuple they would not stay constants). The
    relative velocities are differences of both partners' kinematic and no-slip velocities,
    so one formula serves a fluid and a ghost partner on either side (a fluid particle's two
    are its velocity)."""
    xi, yi, kxi, kyi, vxi, vyi, rhoi, pri, qi = mine
    h, nu, eta2, viscous_form, inv_h, coef = consts
    dx = xi - vals[SX, t]
    dy = yi - vals[SY, t]
    r2 = dx * dx + dy * dy
    rhoj = vals[SRHO, t]
    if f_mode == F_LOAD:
        fij = fk[k]
    else:
        fij = grad_factor_of(math.sqrt(r2), inv_h, coef)
        if f_mode == F_STORE:
            fk[k] = fij
    cont, dif, fx, fy = _pair((dx, dy, r2, fij), (kxi - vals[SKX, t], kyi - vals[SKY, t],
                                                  vxi - vals[SVX, t], vyi - vals[SVY, t]),
                              (rhoi, rhoj, pri, vals[SPR, t], qi,
                               vals[SD, t] if diffusion is not None else 0.0),
                              nu, eta2, viscous_form,
                              continuity, viscous, pressure, diffusion)
    mj = 1.0 if uniform_mass is not None else vals[SM, t]
    dsi = 0.0
    if continuity:
        dsi = mj * cont
        if diffusion is not None:
            dsi += mj * dif / rhoj
            cont -= dif / rhoi
    return dsi, mj * fx, mj * fy, cont, fx, fy


@numba.njit(cache=True, inline="always")
def _row(at, runs, vals, fk, sums, consts, f_mode, continuity, viscous, pressure, diffusion,
         uniform_mass):
    """The pairs of slot s in ``pair_rates``, at = (s, c): its runs of partners t
    (``cells.Runs.runs``: first, end, offset in fk), each pair's terms added to s and, with
    the opposite sign, to t in chunk c's sums (``Slots.sums``)."""
    s, c = at
    mine = (vals[SX, s], vals[SY, s], vals[SKX, s], vals[SKY, s], vals[SVX, s], vals[SVY, s],
            vals[SRHO, s], vals[SPR, s], vals[SD, s] if diffusion is not None else 0.0)
    mi = 1.0 if uniform_mass is not None else vals[SM, s]
    sd = 0.0
    ax = 0.0
    ay = 0.0
    for d in range(SUB + 1):
        # unsigned indices: no negative-index wrap, so the loads are contiguous
        first = numba.uint64(runs[s, d, 0])
        base = numba.uint64(runs[s, d, 2]) - first
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dsi, axi, ayi, cj, fx, fy = _partner(t, base + t, vals, fk, mine, consts, f_mode,
                                                 continuity, viscous, pressure, diffusion,
                                                 uniform_mass)
            sd += dsi
            ax += axi
            ay += ayi
            if continuity:
                sums[c, 0, t] += mi * cj
            sums[c, 1, t] -= mi * fx
            sums[c, 2, t] -= mi * fy
    sums[c, 0, s] += sd
    sums[c, 1, s] += ax
    sums[c, 2, s] += ay


@numba.njit(cache=True, inline="always")
def chunk_total(sums, k, s):
    """Quantity k of slot s summed over the chunks' rows of ``Slots.sums``, in chunk order
    (the same whatever the thread count)."""
    total = 0.0
    for c in range(sums.shape[0]):
        total += sums[c, k, s]
    return total


# reassoc only: lets LLVM sum a run's terms in SIMD lanes (a fixed order for a given build
# and CPU, the same on any number of threads); no contraction to FMA, no finite-math
@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def pair_rates(lists, n, phys, drho, acc, f_mode, continuity, viscous, pressure, diffusion,
               uniform_mass):
    """Fill drho[:n] (if ``continuity``) and acc[:n] with the selected terms of the module
    docstring, from ``lists`` (``lists.rebuild``) and the constants ``phys`` (``Physics``);
    ``diffusion``: a ``Diffusion`` (delta-SPH, EDAC), or None (off).

    Fluid and ghosts are first copied into their slots (``lists.Slots``, cell order). Each
    slot s then takes its partners in the runs of ``cells.cell_runs``: consecutive slots
    t > s, each pair within rc once, whose terms go to both partners. The inner loop reads
    contiguous rows, has no branch and no remainder (runs are padded to a multiple of
    LANES with partners beyond rc, which add exact zeros), and LLVM vectorises it (packed
    double sqrt, division and arithmetic; docs/architecture.md, "Pair loops"). A ghost's own
    sums are dropped. tests/reference_sums.py is the plain gather over full lists, in
    numpy, for the tests.

    ``f_mode``: F_COMPUTE evaluates F_ab; F_STORE also keeps it in ``lists.slots.f``;
    F_LOAD reads it back instead, for a second pass at the same positions (an ISPH step).
    ``uniform_mass``: ``phys.uniform_mass``, the mass of every particle, or None (the masses
    of the slots): with one mass the sums are taken per unit mass and scaled once per
    particle.

    Callers name every selection by keyword (``continuity=True, viscous=False, ...``). The
    three term flags and f_mode must be constants (the loop is compiled for each
    combination); diffusion and uniform_mass select a variant by their type (None or a
    float), which numba does only for an argument of its own (so they are not read from
    ``phys``). The slots are cut into CHUNKS fixed ranges, each adding into its own rows of
    the slots' sums, which are then added in chunk order: the results do not depend on the
    thread count (bitwise). The arrays reach the parallel loop one by one, not in tuples,
    so that numba tells LLVM they do not alias (else it does not vectorise).
    """
    numba.literally(continuity)
    numba.literally(viscous)
    numba.literally(pressure)
    numba.literally(f_mode)
    pos, vk, vv, rho, p = (lists.all.pos, lists.all.vk, lists.all.vv, lists.all.rho,
                           lists.all.p)
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    vals, sums, fk = lists.slots.vals, lists.slots.sums, lists.slots.f
    h, nu, eta2, viscous_form = phys.h, phys.nu, phys.eta2, phys.viscous_form
    nslot = order.shape[0]
    for s in numba.prange(nslot):
        a = order[s]
        if a >= 0:
            vals[SX, s] = pos[a, 0]
            vals[SY, s] = pos[a, 1]
            vals[SKX, s] = vk[a, 0]
            vals[SKY, s] = vk[a, 1]
            vals[SVX, s] = vv[a, 0]
            vals[SVY, s] = vv[a, 1]
            vals[SRHO, s] = rho[a]
            if pressure:
                vals[SPR, s] = p[a] / (rho[a] * rho[a])
            if diffusion is not None:
                vals[SD, s] = p[a] if diffusion.of_pressure else rho[a]
    nchunk = sums.shape[0]
    for c in numba.prange(nchunk):
        for k in range(3):
            for t in range(nslot):
                sums[c, k, t] = 0.0
        for s in range(c * nslot // nchunk, (c + 1) * nslot // nchunk):
            if order[s] < 0:
                continue
            # the operator as a constant of each copy of the row loop: a runtime one would
            # have both evaluated in every SIMD lane and blended (1/h stays per slot: hoisted
            # out, reassociation folded it otherwise and the sums moved at round-off)
            if viscous and viscous_form == MORRIS:
                _row((s, c), runs, vals, fk, sums, (h, nu, eta2, MORRIS, 1.0 / h, grad_coef(h)),
                     f_mode, continuity, viscous, pressure, diffusion, uniform_mass)
            else:
                _row((s, c), runs, vals, fk, sums, (h, nu, eta2, CLEARY, 1.0 / h, grad_coef(h)),
                     f_mode, continuity, viscous, pressure, diffusion, uniform_mass)
    scale = 1.0
    if uniform_mass is not None:
        scale = uniform_mass
    for i in numba.prange(n):
        s = slot[i]
        if continuity:
            drho[i] = scale * chunk_total(sums, 0, s)
        acc[i, 0] = scale * chunk_total(sums, 1, s)
        acc[i, 1] = scale * chunk_total(sums, 2, s)


# rows of the slot record of ``mass_slots`` (position, mass, pressure)
QX, QY, QM, QP = range(4)


@numba.njit(cache=True, parallel=True)
def mass_slots(lists):
    """Every particle's position, mass and pressure in slot order (``cells.Runs``), rows
    QX, QY, QM, QP, for the symmetric loops that need no more (summation density, IISPH's
    diagonal): an empty slot is far away with no mass, so its terms are exact zeros."""
    pos, m, p, order = lists.all.pos, lists.all.m, lists.all.p, lists.runs.order
    vals = np.empty((4, order.shape[0]))
    for s in numba.prange(order.shape[0]):
        a = order[s]
        if a >= 0:
            vals[QX, s], vals[QY, s], vals[QM, s], vals[QP, s] = pos[a, 0], pos[a, 1], m[a], p[a]
        else:
            vals[QX, s], vals[QY, s], vals[QM, s], vals[QP, s] = 1e9, 1e9, 0.0, 0.0
    return vals


@numba.njit(cache=True, inline="always")
def _density_row(s, c, runs, vals, sums, consts, mean):
    """The pairs of slot s for summation density: m_t W_st to s and m_s W_st to t; with
    ``mean`` (a constant of each copy of the loop) also, where r < 2h, each partner's
    pressure and a count to the other."""
    inv_h, w_coef, r2_mean = consts
    xi, yi, mi, pri = vals[QX, s], vals[QY, s], vals[QM, s], vals[QP, s]
    total = 0.0
    psum = 0.0
    count = 0.0
    for d in range(SUB + 1):
        first = numba.uint64(runs[s, d, 0])
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dx = xi - vals[QX, t]
            dy = yi - vals[QY, t]
            r2 = dx * dx + dy * dy
            q = math.sqrt(r2) * inv_h
            tq = max(1.0 - 0.5 * q, 0.0)
            wk = w_coef * (tq * tq * tq * tq * (2.0 * q + 1.0))
            total += vals[QM, t] * wk
            sums[c, 0, t] += mi * wk
            if mean:
                near = 1.0 if r2 < r2_mean else 0.0
                psum += near * vals[QP, t]
                count += near
                sums[c, 1, t] += near * pri
                sums[c, 2, t] += near
    sums[c, 0, s] += total
    if mean:
        sums[c, 1, s] += psum
        sums[c, 2, s] += count


# reassoc only, as ``pair_rates``: SIMD sums of a run, in a fixed order for a build
@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def summation_density(lists, n, h, rho, pavg=None):
    """Summation density (3.9), the self term included, into rho[:n], on the symmetric
    pair loop (each pair within rc once, in the runs of ``cells.cell_runs``). With an
    array ``pavg`` also the mean pressure of the particles within the kernel's support 2h,
    a itself included, into pavg[:n] (EDAC's p_avg,a: ``methods.tvf.EDAC_FORM``; None:
    not taken, a variant compiled by the argument's type)."""
    m, p = lists.all.m, lists.all.p
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    nslot = order.shape[0]
    vals = mass_slots(lists)
    mean = pavg is not None
    sums = np.empty((CHUNKS, 3 if mean else 1, nslot))
    consts = (1.0 / h, SIGMA / (h * h), 4.0 * h * h)
    for c in numba.prange(CHUNKS):
        sums[c, :, :] = 0.0
        for s in range(c * nslot // CHUNKS, (c + 1) * nslot // CHUNKS):
            if order[s] >= 0:
                if mean:
                    _density_row(s, c, runs, vals, sums, consts, True)
                else:
                    _density_row(s, c, runs, vals, sums, consts, False)
    w0 = w(0.0, h)
    for i in numba.prange(n):
        s = slot[i]
        rho[i] = chunk_total(sums, 0, s) + m[i] * w0
        if mean:
            pavg[i] = (p[i] + chunk_total(sums, 1, s)) / (1.0 + chunk_total(sums, 2, s))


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


@numba.njit(cache=True, inline="always")
def _gradient_row(at, runs, vals, fk, sums, consts, f_mode):
    """The pairs of slot s in ``concentration_gradient``, at = (s, c), consts = (1/h,
    grad_coef(h)): s gains V_t F_st r_st and t loses V_s F_st r_st, in chunk c's sums; F
    computed, or read from fk (``pair_rates``' f_mode)."""
    s, c = at
    inv_h, coef = consts
    xi = vals[SX, s]
    yi = vals[SY, s]
    vi = vals[SV, s]
    gx = 0.0
    gy = 0.0
    for d in range(SUB + 1):
        first = numba.uint64(runs[s, d, 0])
        base = numba.uint64(runs[s, d, 2]) - first
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dx = xi - vals[SX, t]
            dy = yi - vals[SY, t]
            if f_mode == F_LOAD:
                f = fk[base + t]
            else:
                f = grad_factor_of(math.sqrt(dx * dx + dy * dy), inv_h, coef)
            gx += vals[SV, t] * f * dx
            gy += vals[SV, t] * f * dy
            sums[c, 1, t] -= vi * f * dx
            sums[c, 2, t] -= vi * f * dy
    sums[c, 1, s] += gx
    sums[c, 2, s] += gy


@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def concentration_gradient(lists, n, h, out, f_mode):
    """grad C_a = sum_b (m_b/rho_b) grad_a W_ab over fluid and ghosts (zero on a perfect,
    complete lattice); particle shifting moves particles down this gradient. Each pair once,
    in the runs of ``pair_rates`` (its slots' positions and volumes copied from ``lists.all``
    first), antisymmetric: b gains -V_a F_ab r_ab. ``f_mode``: F_COMPUTE evaluates F_ab;
    F_LOAD reads those a ``pair_rates`` pass at the same positions kept (F_STORE). A
    compile-time constant, named by keyword."""
    numba.literally(f_mode)
    pos, m, rho = lists.all.pos, lists.all.m, lists.all.rho
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    vals, sums, fk = lists.slots.vals, lists.slots.sums, lists.slots.f
    nslot = order.shape[0]
    for s in numba.prange(nslot):
        a = order[s]
        if a >= 0:
            vals[SX, s] = pos[a, 0]
            vals[SY, s] = pos[a, 1]
            vals[SV, s] = m[a] / rho[a]
    nchunk = sums.shape[0]
    for c in numba.prange(nchunk):
        for k in range(1, 3):
            for t in range(nslot):
                sums[c, k, t] = 0.0
        for s in range(c * nslot // nchunk, (c + 1) * nslot // nchunk):
            if order[s] >= 0:
                _gradient_row((s, c), runs, vals, fk, sums, (1.0 / h, grad_coef(h)), f_mode)
    for i in numba.prange(n):
        s = slot[i]
        out[i, 0] = chunk_total(sums, 1, s)
        out[i, 1] = chunk_total(sums, 2, s)


@numba.njit(cache=True, inline="always")
def _velocity_gradient_row(at, runs, vals, fk, sums, consts, f_mode):
    """The pairs of slot s in ``velocity_gradient``, at = (s, c), consts = (1/h,
    grad_coef(h)): with du = u_t - u_s (no-slip velocities), s gains V_t du (x) F_st r_st
    and t gains V_s du (x) F_st r_st (grad_t W_ts = -F_st r_st, u_s - u_t = -du), in chunk
    c's sums (rows 0-3: du_x/dx, du_x/dy, du_y/dx, du_y/dy); F computed or read from fk."""
    s, c = at
    inv_h, coef = consts
    xi = vals[SX, s]
    yi = vals[SY, s]
    uxi = vals[SVX, s]
    uyi = vals[SVY, s]
    vi = vals[SV, s]
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    g3 = 0.0
    for d in range(SUB + 1):
        first = numba.uint64(runs[s, d, 0])
        base = numba.uint64(runs[s, d, 2]) - first
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dx = xi - vals[SX, t]
            dy = yi - vals[SY, t]
            if f_mode == F_LOAD:
                f = fk[base + t]
            else:
                f = grad_factor_of(math.sqrt(dx * dx + dy * dy), inv_h, coef)
            dux = vals[SVX, t] - uxi
            duy = vals[SVY, t] - uyi
            ft = vals[SV, t] * f
            fs = vi * f
            g0 += ft * dux * dx
            g1 += ft * dux * dy
            g2 += ft * duy * dx
            g3 += ft * duy * dy
            sums[c, 0, t] += fs * dux * dx
            sums[c, 1, t] += fs * dux * dy
            sums[c, 2, t] += fs * duy * dx
            sums[c, 3, t] += fs * duy * dy
    sums[c, 0, s] += g0
    sums[c, 1, s] += g1
    sums[c, 2, s] += g2
    sums[c, 3, s] += g3


@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def velocity_gradient(lists, n, h, out, f_mode):
    """grad u_a = sum_b (m_b/rho_b) (u_b - u_a) (x) grad_a W_ab over fluid and ghosts (the
    ghosts' no-slip velocities (5.1), so a wall's shear is seen), into out[:n] as
    (du_x/dx, du_x/dy, du_y/dx, du_y/dy): the velocity's re-interpolation after a shift
    (``shift_particles``). On the symmetric pair loop as ``concentration_gradient``,
    whose f_mode it takes; reads ``lists.all`` as the last refresh left it."""
    numba.literally(f_mode)
    pos, vv, m, rho = lists.all.pos, lists.all.vv, lists.all.m, lists.all.rho
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    vals, fk = lists.slots.vals, lists.slots.f
    nslot = order.shape[0]
    for s in numba.prange(nslot):
        a = order[s]
        if a >= 0:
            vals[SX, s] = pos[a, 0]
            vals[SY, s] = pos[a, 1]
            vals[SVX, s] = vv[a, 0]
            vals[SVY, s] = vv[a, 1]
            vals[SV, s] = m[a] / rho[a]
    sums = np.zeros((CHUNKS, 4, nslot))
    for c in numba.prange(CHUNKS):
        for s in range(c * nslot // CHUNKS, (c + 1) * nslot // CHUNKS):
            if order[s] >= 0:
                _velocity_gradient_row((s, c), runs, vals, fk, sums, (1.0 / h, grad_coef(h)),
                                       f_mode)
    for i in numba.prange(n):
        s = slot[i]
        for k in range(4):
            out[i, k] = chunk_total(sums, k, s)


@numba.njit(cache=True, inline="always")
def _xsph_row(at, runs, vals, sums, consts):
    """The pairs of slot s in ``xsph_velocity``, at = (s, c), consts = (1/h, SIGMA/h^2):
    s gains m_t W_st (k_t - k_s) / (rho_s + rho_t) and t the same with m_s and the sign
    turned, in chunk c's sums (the factor -2 eps is applied once per particle)."""
    s, c = at
    inv_h, w_coef = consts
    xi = vals[SX, s]
    yi = vals[SY, s]
    ki = vals[SKX, s]
    li = vals[SKY, s]
    ri = vals[SRHO, s]
    mi = vals[SM, s]
    gx = 0.0
    gy = 0.0
    for d in range(SUB + 1):
        first = numba.uint64(runs[s, d, 0])
        for t in range(first, numba.uint64(runs[s, d, 1])):
            dx = xi - vals[SX, t]
            dy = yi - vals[SY, t]
            q = math.sqrt(dx * dx + dy * dy) * inv_h
            tq = max(1.0 - 0.5 * q, 0.0)
            wk = w_coef * (tq * tq * tq * tq * (2.0 * q + 1.0)) / (ri + vals[SRHO, t])
            ux = vals[SKX, t] - ki
            uy = vals[SKY, t] - li
            gx += vals[SM, t] * wk * ux
            gy += vals[SM, t] * wk * uy
            sums[c, 1, t] -= mi * wk * ux
            sums[c, 2, t] -= mi * wk * uy
    sums[c, 1, s] += gx
    sums[c, 2, s] += gy


@numba.njit(cache=True, parallel=True, fastmath={"reassoc"})
def xsph_velocity(lists, n, h, eps, out):
    """The XSPH correction of the particles' drift velocity (Monaghan 1989, J. Comput. Phys.
    82, 1, eq. (2.6)): out[:n] = eps sum_b m_b (u_b - u_a) W_ab / rho_ab with rho_ab =
    (rho_a + rho_b) / 2, over fluid and ghosts, a ghost with its kinematic velocity (the
    mirror image of the continuity equation's, so a wall's normal velocity is smoothed
    toward zero). The particles move with u + out; their momentum is not changed. Each pair
    once, in the runs of ``pair_rates``: symmetric in a, b, so sum_a m_a out_a = 0 over a
    periodic box (the drift conserves the centre of mass's motion). Slot values copied from
    ``lists.all`` first (the masses are the slots' own, set at the rebuild)."""
    pos, vk, rho = lists.all.pos, lists.all.vk, lists.all.rho
    order, slot, runs = lists.runs.order, lists.runs.slot, lists.runs.runs
    vals, sums = lists.slots.vals, lists.slots.sums
    nslot = order.shape[0]
    for s in numba.prange(nslot):
        a = order[s]
        if a >= 0:
            vals[SX, s] = pos[a, 0]
            vals[SY, s] = pos[a, 1]
            vals[SKX, s] = vk[a, 0]
            vals[SKY, s] = vk[a, 1]
            vals[SRHO, s] = rho[a]
    nchunk = sums.shape[0]
    for c in numba.prange(nchunk):
        for k in range(1, 3):
            for t in range(nslot):
                sums[c, k, t] = 0.0
        for s in range(c * nslot // nchunk, (c + 1) * nslot // nchunk):
            if order[s] >= 0:
                _xsph_row((s, c), runs, vals, sums, (1.0 / h, SIGMA / (h * h)))
    scale = 2.0 * eps
    for i in numba.prange(n):
        s = slot[i]
        out[i, 0] = scale * chunk_total(sums, 1, s)
        out[i, 1] = scale * chunk_total(sums, 2, s)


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
def add_forces(acc, pos, n, domain, phys, walls):
    """acc[:n] += the scene's body force (where it has one) and the wall force of
    ``add_wall_force`` at the positions pos (where ``walls.force`` > 0; walls:
    ``runner.loop.Walls``): every method's forces beyond the pair sums."""
    if phys.has_force:
        add_body_force(acc, n, phys.force)
    if walls.force > 0.0:
        add_wall_force(acc, pos, n, domain.lo, domain.hi, domain.wall_on, walls.force,
                       walls.reach)


# the grad_u of a shift that carries the velocity unchanged (``shift_particles``)
NO_GRADIENT = np.zeros((0, 4))


@numba.njit(cache=True)
def shift_particles(pos, n, d, grad_c, vel, grad_u):
    """Particle shifting (Xu, Stansby & Laurence 2009; Skillen et al. 2013): move each
    particle down the concentration gradient, dr = -d grad C, d = shifting h U dt (so the
    shift per unit time does not depend on dt). With grad_u (n, 4) of ``velocity_gradient``
    the velocity is re-interpolated to the new position, u += dr . grad u (Xu et al. 2009,
    Lind et al. 2012, to first order); with an empty grad_u it is carried unchanged."""
    correct = grad_u.shape[0] > 0
    for a in range(n):
        sx = -d * grad_c[a, 0]
        sy = -d * grad_c[a, 1]
        pos[a, 0] += sx
        pos[a, 1] += sy
        if correct:
            vel[a, 0] += sx * grad_u[a, 0] + sy * grad_u[a, 1]
            vel[a, 1] += sx * grad_u[a, 2] + sy * grad_u[a, 3]
