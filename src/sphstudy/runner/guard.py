"""Divergence guard: cheap checks that stop a run before it produces garbage."""
import math

import numba

from .. import numba_cache  # noqa: F401  (before any compiled function: see numba_cache)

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


COUNT, SPEED_SUM, SPEED_MAX, DEPTH_MAX = 0, 1, 2, 3   # the entries of reflection stats


@numba.njit(cache=True)
def reflect(pos, vel, pid, n, lo, hi, wall_on, stats, hit):
    """Mirror back any particle that stepped through a wall (normal velocity reversed),
    adding to ``stats`` (float array of 4, see ``reflection_attributes``) how many did, the
    normal speeds reversed and how far past the wall they were, and marking in ``hit``
    (by particle id ``pid``) each particle it acted on: without the net, each of those
    would have left the box (parameter ``wall_reflect``).

    Ghost images hold particles off walls by pressure, but the kernel gradient vanishes at
    r = 0, so a particle driven into a wall (the lid corners of the cavity) meets a
    vanishing repulsion from its own image in the last fraction of dx. This is the safety
    net; how often and how hard it acts is recorded in the output.
    """
    for i in range(n):
        for ax in range(2):
            w_lo = 2 * ax
            if wall_on[w_lo] and pos[i, ax] < lo[ax]:
                wall = lo[ax]
            elif wall_on[w_lo + 1] and pos[i, ax] > hi[ax]:
                wall = hi[ax]
            else:
                continue
            depth = abs(pos[i, ax] - wall)
            pos[i, ax] = 2.0 * wall - pos[i, ax]
            speed = abs(vel[i, ax])
            vel[i, ax] = -vel[i, ax]
            hit[pid[i]] = 1
            stats[COUNT] += 1.0
            stats[SPEED_SUM] += speed
            stats[SPEED_MAX] = max(stats[SPEED_MAX], speed)
            stats[DEPTH_MAX] = max(stats[DEPTH_MAX], depth)


def reflection_attributes(stats, hit, dx, U):
    """The output attributes of ``reflect``'s record: how often the safety net acted, on
    how many particles (those that would have left the box without it) and how hard
    (normal speed reversed, in units of the scene's U; depth past the wall, in dx)."""
    count = int(stats[COUNT])
    return {"wall_reflections": count, "wall_reflected_particles": int(hit.sum()),
            "wall_reflection_speed_mean": stats[SPEED_SUM] / count / U if count else 0.0,
            "wall_reflection_speed_max": stats[SPEED_MAX] / U,
            "wall_reflection_depth_max": stats[DEPTH_MAX] / dx}
