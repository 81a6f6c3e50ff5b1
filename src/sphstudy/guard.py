"""Divergence guard: cheap checks that stop a run before it produces garbage."""
import math

import numba

OK, NONFINITE, DENSITY, ESCAPED, KINETIC = 0, 1, 2, 3, 4
REASONS = {NONFINITE: "non-finite values", DENSITY: "density outside bound",
           ESCAPED: "particle outside the domain", KINETIC: "kinetic energy beyond bound"}


@numba.njit(cache=True)
def check(pos, vel, rho, m, n, lo, hi, periodic, rho0, rho_dev_max, ke_max):
    """Return a status code: OK or the first failure found."""
    ke = 0.0
    for i in range(n):
        x = pos[i, 0]
        y = pos[i, 1]
        e = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(e)
                and math.isfinite(rho[i])):
            return NONFINITE
        if abs(rho[i] / rho0 - 1.0) > rho_dev_max:
            return DENSITY
        if (not periodic[0] and (x < lo[0] or x > hi[0])) or \
                (not periodic[1] and (y < lo[1] or y > hi[1])):
            return ESCAPED
        ke += 0.5 * m[i] * e
    if ke > ke_max:
        return KINETIC
    return OK


@numba.njit(cache=True)
def wrap(pos, n, lo, hi, periodic):
    """Bring positions back into [lo, hi) along periodic axes."""
    for ax in range(2):
        if periodic[ax]:
            length = hi[ax] - lo[ax]
            for i in range(n):
                pos[i, ax] = lo[ax] + (pos[i, ax] - lo[ax]) % length


@numba.njit(cache=True)
def reflect(pos, vel, n, lo, hi, wall_on):
    """Mirror back any particle that stepped through a wall (normal velocity reversed);
    returns how many did.

    Ghost images hold particles off walls by pressure, but the kernel gradient vanishes at
    r = 0, so a particle driven into a wall (the lid corners of the cavity) meets a
    vanishing repulsion from its own image in the last fraction of dx. This is the safety
    net; the count is recorded in the output (``wall_reflections``).
    """
    count = 0
    for i in range(n):
        for ax in range(2):
            w_lo = 2 * ax
            if wall_on[w_lo] and pos[i, ax] < lo[ax]:
                pos[i, ax] = 2.0 * lo[ax] - pos[i, ax]
                vel[i, ax] = -vel[i, ax]
                count += 1
            elif wall_on[w_lo + 1] and pos[i, ax] > hi[ax]:
                pos[i, ax] = 2.0 * hi[ax] - pos[i, ax]
                vel[i, ax] = -vel[i, ax]
                count += 1
    return count
