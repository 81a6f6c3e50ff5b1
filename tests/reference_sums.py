"""Plain numpy versions of the SPH pair sums (equations.py docstring), written from the
formulas and independent of the solver's loops: the fast kernels are tested against these."""
import numba
import numpy as np

from sphstudy.equations import F_COMPUTE, pair_rates
from sphstudy.kernel import SIGMA


def grad_factor(r, h):
    """F(r) = W'(r)/r of the quintic kernel (2.5), zero beyond 2h."""
    q = r / h
    return np.where(q < 2.0, -5.0 * SIGMA / h ** 4 * np.clip(1.0 - 0.5 * q, 0, None) ** 3, 0.0)


def rates(nb, n, h, nu, eta2, cleary, diffusion):
    """(d rho/dt, pressure acceleration, viscous acceleration) of the fluid particles by
    gather over the full neighbour list nb[3], nb[4] (fluid and ghosts)."""
    pos, vk, vv, rho, p, m = nb[5], nb[6], nb[7], nb[8], nb[9], nb[10]
    start, idx = nb[3], nb[4]
    i = np.repeat(np.arange(n), np.diff(start[:n + 1]))
    j = idx[:start[n]]
    r = pos[i] - pos[j]
    r2 = np.sum(r * r, axis=1)
    fij = grad_factor(np.sqrt(r2), h)
    grad = fij[:, None] * r
    mj = m[j][:, None]
    drho = m[j] * np.sum((vv[i] - vk[j]) * grad, axis=1)            # (3.8)
    drho += diffusion * m[j] / rho[j] * (rho[i] - rho[j]) * fij      # delta-SPH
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


@numba.njit
def fast_rates(nb, n, h, nu, eta2, form, diffusion, uniform_mass):
    """The solver's kernel (equations.pair_rates), term by term, in the same layout
    (diffusion and uniform_mass: None or a value, as there)."""
    buf = np.zeros((4, n, 3))
    drho, pres, visc, unused = np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n)
    pair_rates(nb, n, h, nu, eta2, form, True, False, False, diffusion, drho, np.zeros((n, 2)),
               buf, F_COMPUTE, uniform_mass)
    pair_rates(nb, n, h, nu, eta2, form, False, False, True, None, unused, pres, buf, F_COMPUTE,
               uniform_mass)
    pair_rates(nb, n, h, nu, eta2, form, False, True, False, None, unused, visc, buf, F_COMPUTE,
               uniform_mass)
    return drho, pres, visc
