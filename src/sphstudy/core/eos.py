"""Tait equation of state (4.1): p = c^2 rho0 / gamma [(rho/rho0)^gamma - 1]."""
import numba


@numba.njit(cache=True)
def tait(rho, p, n, rho0, c, gamma):
    """Fill p[:n] from rho[:n]; gamma = 7 (the paper's) takes a multiply-only fast path."""
    b = c * c * rho0 / gamma
    for i in range(n):
        r = rho[i] / rho0
        if gamma == 7.0:
            r2 = r * r
            rg = r2 * r2 * r2 * r
        else:
            rg = r ** gamma
        p[i] = b * (rg - 1.0)


def tait_density(p, rho0, c, gamma):
    """The density whose Tait pressure (4.1) is p: rho0 (1 + gamma p / (rho0 c^2))^(1/gamma)
    (numpy; a scene's initial pressure field as WCSPH's initial density)."""
    return rho0 * (1.0 + gamma * p / (rho0 * c * c)) ** (1.0 / gamma)
