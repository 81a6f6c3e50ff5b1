"""Plain numpy versions of the SPH pair sums (``core/pairs.py`` docstring), written from the
formulas and independent of the solver's loops: the fast kernels are tested against these."""
import numba
import numpy as np

from sphstudy.core.pairs import CLEARY, F_COMPUTE, F_STORE, Diffusion, Physics, pair_rates
from sphstudy.core.kernel import SIGMA


def grad_factor(r, h):
    """F(r) = W'(r)/r of the quintic kernel (2.5), zero beyond 2h."""
    q = r / h
    return np.where(q < 2.0, -5.0 * SIGMA / h ** 4 * np.clip(1.0 - 0.5 * q, 0, None) ** 3, 0.0)


def rates(lists, n, h, nu, eta2, cleary, diffusion, of_pressure=False):
    """(d rho/dt, pressure acceleration, viscous acceleration) of the fluid particles by
    gather over the full neighbour list (fluid and ghosts) of ``lists``; the diffusion
    term (coefficient ``diffusion``) diffuses p if ``of_pressure``, else rho."""
    pos, vk, vv, rho, p, m = lists.all
    start, idx = lists.full.start, lists.full.idx
    i = np.repeat(np.arange(n), np.diff(start[:n + 1]))
    j = idx[:start[n]]
    r = pos[i] - pos[j]
    r2 = np.sum(r * r, axis=1)
    fij = grad_factor(np.sqrt(r2), h)
    grad = fij[:, None] * r
    mj = m[j][:, None]
    drho = m[j] * np.sum((vv[i] - vk[j]) * grad, axis=1)            # (3.8)
    q = p if of_pressure else rho
    drho += diffusion * m[j] / rho[j] * (q[i] - q[j]) * fij          # delta-SPH, EDAC
    pres = -mj * (p[i] / rho[i] ** 2 + p[j] / rho[j] ** 2)[:, None] * grad    # (3.12)
    u = vv[i] - vv[j]
    if cleary:                                                        # (3.13)
        visc = (16 * mj[:, 0] * nu / (rho[i] + rho[j]) * np.sum(u * r, axis=1)
                / (r2 + eta2))[:, None] * grad
    else:                                                             # Morris et al.
        visc = (mj[:, 0] * nu * (rho[i] + rho[j]) / (rho[i] * rho[j]) * fij * r2
                / (r2 + eta2))[:, None] * u

    def total(values):
        out = np.zeros((n,) + values.shape[1:])
        np.add.at(out, i, values)
        return out
    return total(drho), total(pres), total(visc)


def fast_rates(lists, n, h, nu, eta2, form, diffusion, uniform_mass, of_pressure=False):
    """The solver's kernel (``core.pairs.pair_rates``), term by term, in the same layout
    (diffusion, the coefficient of a ``Diffusion`` of p if ``of_pressure`` else of rho,
    and uniform_mass: None or a value, as there)."""
    dif = None if diffusion is None else Diffusion(float(diffusion), of_pressure)
    return _fast_rates(lists, n, h, nu, eta2, form, dif, uniform_mass)


@numba.njit
def _fast_rates(lists, n, h, nu, eta2, form, dif, uniform_mass):
    drho, pres, visc, unused = np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n)
    phys = Physics(h, nu, eta2, form, 1.0, np.zeros(2), False, uniform_mass)
    pair_rates(lists, n, phys, drho, np.zeros((n, 2)), f_mode=F_COMPUTE, continuity=True,
               viscous=False, pressure=False, diffusion=dif, uniform_mass=uniform_mass)
    pair_rates(lists, n, phys, unused, pres, f_mode=F_COMPUTE, continuity=False,
               viscous=False, pressure=True, diffusion=None, uniform_mass=uniform_mass)
    pair_rates(lists, n, phys, unused, visc, f_mode=F_COMPUTE, continuity=False,
               viscous=True, pressure=False, diffusion=None, uniform_mass=uniform_mass)
    return drho, pres, visc


@numba.njit
def keep_kernel_gradients(lists, n, h):
    """A viscous pass with F_STORE: F_ab of every candidate kept in ``lists.slots.f``, as
    the first pass of an IISPH step leaves them for its diagonal (compiled: a call of
    ``pair_rates`` from Python redoes its literal dispatch, seconds a call)."""
    phys = Physics(h, 0.0, 0.0, CLEARY, 1.0, np.zeros(2), False, None)
    pair_rates(lists, n, phys, np.empty(0), np.zeros((n, 2)), f_mode=F_STORE, continuity=False,
               viscous=True, pressure=False, diffusion=None, uniform_mass=None)


def kernel(r, h):
    """W(r) of the quintic kernel (2.5), zero beyond 2h."""
    q = r / h
    return SIGMA / h ** 2 * np.clip(1.0 - 0.5 * q, 0, None) ** 4 * (2 * q + 1)


def xsph(lists, n, h, eps):
    """The XSPH drift correction of the fluid particles (Monaghan 1989, eq. 2.6), eps
    sum_b m_b (u_b - u_a) W_ab / ((rho_a + rho_b) / 2), gather over the full list, a ghost
    with its kinematic velocity."""
    pos, vk, vv, rho, p, m = lists.all
    start, idx = lists.full.start, lists.full.idx
    i = np.repeat(np.arange(n), np.diff(start[:n + 1]))
    j = idx[:start[n]]
    wij = kernel(np.linalg.norm(pos[i] - pos[j], axis=1), h)
    terms = (eps * m[j] * wij / (0.5 * (rho[i] + rho[j])))[:, None] * (vk[j] - vk[i])
    out = np.zeros((n, 2))
    np.add.at(out, i, terms)
    return out


def velocity_gradient(lists, n, h):
    """grad u of the fluid particles, sum_b (m_b / rho_b) (u_b - u_a) (x) grad_a W_ab, as
    (du_x/dx, du_x/dy, du_y/dx, du_y/dy), gather over the full list, a ghost with its
    no-slip velocity."""
    pos, vk, vv, rho, p, m = lists.all
    start, idx = lists.full.start, lists.full.idx
    i = np.repeat(np.arange(n), np.diff(start[:n + 1]))
    j = idx[:start[n]]
    r = pos[i] - pos[j]
    gw = grad_factor(np.linalg.norm(r, axis=1), h)[:, None] * r
    du = (m[j] / rho[j])[:, None] * (vv[j] - vv[i])
    out = np.zeros((n, 4))
    np.add.at(out, i, np.column_stack([du[:, 0] * gw[:, 0], du[:, 0] * gw[:, 1],
                                       du[:, 1] * gw[:, 0], du[:, 1] * gw[:, 1]]))
    return out


def tvf_rates(lists, n, h, nu, eta2, pb, uhat, edac, c=0.0, nu_e=0.0):
    """(summation density, acceleration, background-pressure acceleration, EDAC's dp/dt)
    of the transport-velocity formulation (``methods.tvf`` docstring: Adami, Hu & Adams
    2013, eqs. 4, 5, 8, 9), gather over the full list; with ``edac`` the pressure less the
    mean of each particle's neighbours' within 2h (itself included) in the momentum sum,
    and the pressure rate of ``tvf.EDAC_FORM`` (sound speed c, diffusivity nu_e; zeros
    without). The density sum is at the list's positions and the rates take the list's
    rho."""
    pos, vk, vv, rho, p, m = lists.all
    src, mirror = lists.ghosts.src, lists.ghosts.mirror
    start, idx = lists.full.start, lists.full.idx
    count = np.diff(start[:n + 1])
    i = np.repeat(np.arange(n), count)
    j = idx[:start[n]]
    r = pos[i] - pos[j]
    r2 = np.sum(r * r, axis=1)
    fij = grad_factor(np.sqrt(r2), h)

    def total(values):
        out = np.zeros((n,) + values.shape[1:])
        np.add.at(out, i, values)
        return out
    density = total(m[j] * kernel(np.sqrt(r2), h)) + m[:n] * kernel(0.0, h)
    near = r2 < 4 * h * h
    pavg = ((p[:n] + total(np.where(near, p[j], 0.0))) / (total(near * 1.0) + 1) if edac
            else np.zeros(n))
    stress = np.zeros((len(pos), 2, 2))                   # A = rho u (u~ - u), eq. 4
    stress[:n] = rho[:n, None, None] * vv[:n, :, None] * (uhat[:n] - vv[:n])[:, None, :]
    periodic = (mirror[:, 0] == 0) & (mirror[:, 1] == 0)  # a wall image carries none
    stress[n:][periodic] = stress[src[periodic]]
    vol2 = (m / rho) ** 2
    w2 = (vol2[i] + vol2[j]) / m[i]
    p_ab = (rho[j] * (p[i] - pavg[i]) + rho[i] * (p[j] - pavg[i])) / (rho[i] + rho[j])
    eta_ab = 2 * nu * rho[i] * rho[j] / (rho[i] + rho[j])
    a_r = 0.5 * np.einsum("kcd,kd->kc", stress[i] + stress[j], r)
    acc = w2[:, None] * ((a_r - p_ab[:, None] * r) * fij[:, None]
                         + (eta_ab * fij * r2 / (r2 + eta2))[:, None] * (vv[i] - vv[j]))
    acc_b = -pb * (w2 * fij)[:, None] * r
    cont = rho[i] / rho[j] * c ** 2 * m[j] * fij * np.sum((vk[i] - vk[j]) * r, axis=1)
    eta_e = 2 * nu_e * rho[i] * rho[j] / (rho[i] + rho[j])
    damp = w2 * eta_e * fij * r2 / (r2 + eta2) * (p[i] - p[j])
    dp = total(cont + damp) if edac else np.zeros(n)
    return density, total(acc), total(acc_b), dp


def iisph_diagonal(lists, n, h, dt):
    """IISPH's a_aa (Ihmsen et al. 2014, eq. 12), gather over the full list:
    -dt^2 / rho_a^2 (|sum_b m_b grad_a W_ab|^2 + m_a sum_b m_b |grad_a W_ab|^2)."""
    pos, _, _, rho, _, m = lists.all
    start, idx = lists.full.start, lists.full.idx
    i = np.repeat(np.arange(n), np.diff(start[:n + 1]))
    j = idx[:start[n]]
    r = pos[i] - pos[j]
    grad = grad_factor(np.sqrt(np.sum(r * r, axis=1)), h)[:, None] * r
    g, g2 = np.zeros((n, 2)), np.zeros(n)
    np.add.at(g, i, m[j][:, None] * grad)
    np.add.at(g2, i, m[j] * np.sum(grad * grad, axis=1))
    return -dt ** 2 / rho[:n] ** 2 * (np.sum(g * g, axis=1) + m[:n] * g2)
