"""Ghost particles: periodic copies, wall images (5.1) and inner-corner images (5.2).

The domain is an axis-aligned box [lo, hi]. Each axis is either periodic or closed by a
straight wall at each end; a wall has a velocity u_w (tangential: walls slide, never move
normally). Walls are numbered LEFT, RIGHT, BOTTOM, TOP.

Every ghost is a copy of one fluid particle ``src``: first shifted by a whole period
(periodic copy), then mirrored across at most one x-wall and at most one y-wall. A particle
within reach of one wall gets its image a' (5.1); within reach of two walls that meet in an
inner corner it gets a', a'' and the double image a''' (5.2); within reach of both walls of
an axis (a box less than twice the reach across), an image across each. Nothing is built for a scene
without walls or corners: the image list simply holds none.

Each ghost carries two velocities:

* ``vv`` (viscous): the no-slip image velocity of (5.1), 2 u_w - u_a, which makes the
  velocity vanish relative to the wall midway between a and a'. The double image takes
  u_a''' = u_a, (5.2) as printed. For two resting walls this is no-slip on both walls. For a
  corner where the lid (moving at U) meets a resting wall no choice satisfies both walls:
  the lid would need u_a''' = 2U + u_a, the side wall u_a - 2U (4U apart). (5.2)'s u_a sits
  midway: the image pairs straddling the lid (a'', a''') then average to 0 instead of U, and
  those straddling the side wall (a', a''') to U instead of 0 -- an error of U confined to
  the corner quadrant of images, i.e. felt only by fluid within 2h of the corner.
  ``corner_mode = 1`` ("lid") instead makes the y-wall (the lid) exact:
  u_a''' = 2 (u_lid - u_side) + u_a.
* ``vk`` (kinematic): the velocity of the mirror point itself -- tangential component
  copied, normal component reversed. It is used in the continuity equation and in the
  divergence for ISPH, where the no-slip image velocity would put a spurious tangential
  shear into div u next to the moving lid (see docs/architecture.md).

Density and pressure are copied (5.1), and so is the mass.
"""
from collections import namedtuple

import numba
import numpy as np

LEFT, RIGHT, BOTTOM, TOP = 0, 1, 2, 3
CORNER_PAPER, CORNER_LID = 0, 1

Domain = namedtuple("Domain", "lo hi periodic wall_on wall_vel corner_mode")
Domain.__doc__ = """A scene's box [lo, hi], its periodic axes (two bools), its walls (wall_on (4,),
wall_vel (4, 2), numbered as above: ``scenes.wall_arrays``) and the corner rule (CORNER_PAPER
or CORNER_LID), as the compiled loops take them."""

Ghosts = namedtuple("Ghosts", "src shift mirror")
Ghosts.__doc__ = """The ghost list of ``make_ghosts``: ghost g copies fluid particle src[g],
shifted by shift[g] (whole periods), then mirrored as mirror[g] says."""

Particles = namedtuple("Particles", "pos vk vv rho p m")
Particles.__doc__ = """The values the pair sums read, of the fluid (rows 0..n-1) and then its
ghosts: positions, the kinematic and viscous velocities (module docstring), density,
pressure, mass. ``update_ghosts`` fills every column but the mass."""


@numba.njit(cache=True)
def make_ghosts(pos, n, lo, hi, periodic, wall_on, reach):
    """List the ghosts of pos[:n] needed within ``reach`` of the fluid box.

    Returns (src, shift, mirror): ghost g copies fluid particle src[g], shifted by
    shift[g] (whole periods) and then mirrored: mirror[g, 0] in {0, LEFT+1, RIGHT+1} and
    mirror[g, 1] in {0, BOTTOM+1, TOP+1} (0 = no mirror on that axis).
    """
    src, shift = _periodic_copies(pos, n, lo, hi, periodic, reach)
    return _wall_images(pos, n, lo, hi, wall_on, reach, src, shift)


# Two functions, each array assigned once: an array variable reassigned in a loop (a grown
# buffer) makes numba count its references at every access (CHANGELOG has the cost).
@numba.njit(cache=True)
def _periodic_copies(pos, n, lo, hi, periodic, reach):
    """(src, shift): pos[:n] itself (entries 0..n-1, shift 0), then every image within
    reach of the box along each periodic axis, x first."""
    length = hi - lo
    kmax = np.zeros(2, np.int64)
    cap = n
    for ax in range(2):
        if periodic[ax]:
            kmax[ax] = int(reach / length[ax]) + 1
            cap *= 2 * kmax[ax] + 1
    src = np.empty(cap, np.int64)
    shift = np.zeros((cap, 2))
    for i in range(n):
        src[i] = i
    ng = n
    for ax in range(2):
        nbase = ng
        for g in range(nbase):
            c = pos[src[g], ax] + shift[g, ax]
            for k in range(-kmax[ax], kmax[ax] + 1):
                if k == 0:
                    continue
                ck = c + k * length[ax]
                if ck > lo[ax] - reach and ck < hi[ax] + reach:
                    src[ng] = src[g]
                    shift[ng, 0] = shift[g, 0]
                    shift[ng, 1] = shift[g, 1]
                    shift[ng, ax] += k * length[ax]
                    ng += 1
    return src[:ng], shift[:ng]


@numba.njit(cache=True)
def _wall_images(pos, n, lo, hi, wall_on, reach, src, shift):
    """``make_ghosts``' list from the periodic copies (src, shift): the copies themselves
    (entries n and on) and the wall and corner images of the particles and their copies,
    across every wall within reach (both walls of an axis where the reach exceeds half the
    box) and, for each x-wall and y-wall pair within reach, the corner image."""
    ng = src.shape[0]
    nout = 0
    osrc = np.empty(9 * ng, np.int64)
    oshift = np.empty((9 * ng, 2))
    omir = np.zeros((9 * ng, 2), np.int8)
    for g in range(ng):
        x = pos[src[g], 0] + shift[g, 0]
        y = pos[src[g], 1] + shift[g, 1]
        # the mirrors of each axis: 0 (none), then the low wall's, then the high wall's
        # (0 where that wall is out of reach)
        mxs = (0, LEFT + 1 if wall_on[LEFT] and x - lo[0] < reach else 0,
               RIGHT + 1 if wall_on[RIGHT] and hi[0] - x < reach else 0)
        mys = (0, BOTTOM + 1 if wall_on[BOTTOM] and y - lo[1] < reach else 0,
               TOP + 1 if wall_on[TOP] and hi[1] - y < reach else 0)
        # g >= n are periodic copies: keep them unmirrored too; g < n is the fluid itself.
        for a in range(3):
            mx = mxs[a]
            if a > 0 and mx == 0:
                continue
            for b in range(3):
                my = mys[b]
                if (b > 0 and my == 0) or (a == 0 and b == 0 and g < n):
                    continue
                osrc[nout] = src[g]
                oshift[nout, 0] = shift[g, 0]
                oshift[nout, 1] = shift[g, 1]
                omir[nout, 0] = mx
                omir[nout, 1] = my
                nout += 1
    return osrc[:nout].copy(), oshift[:nout].copy(), omir[:nout].copy()


@numba.njit(cache=True, parallel=True)
def update_ghosts(pos, vel, rho, p, n, ghosts, domain, out):
    """Fill ``out`` (``Particles``) from the fluid state (pos, vel, rho, p)[:n]: rows 0..n-1
    the fluid itself (both velocities u_a), rows n.. its ghosts (``Ghosts``), by (5.1),
    (5.2) and ``domain.corner_mode`` (module docstring)."""
    src, shift, mirror = ghosts.src, ghosts.shift, ghosts.mirror
    lo, hi, wall_vel, corner_mode = domain.lo, domain.hi, domain.wall_vel, domain.corner_mode
    pos_all, vk_all, vv_all, rho_all, p_all = out.pos, out.vk, out.vv, out.rho, out.p
    for i in numba.prange(n):
        pos_all[i, 0] = pos[i, 0]
        pos_all[i, 1] = pos[i, 1]
        vk_all[i, 0] = vel[i, 0]
        vk_all[i, 1] = vel[i, 1]
        vv_all[i, 0] = vel[i, 0]
        vv_all[i, 1] = vel[i, 1]
        rho_all[i] = rho[i]
        p_all[i] = p[i]
    for g in numba.prange(src.shape[0]):
        a = src[g]
        k = n + g
        x = pos[a, 0] + shift[g, 0]
        y = pos[a, 1] + shift[g, 1]
        ux = vel[a, 0]
        uy = vel[a, 1]
        mx = mirror[g, 0]
        my = mirror[g, 1]
        kx = ux
        ky = uy
        vx = ux
        vy = uy
        if mx != 0:
            w = mx - 1
            x = 2.0 * (lo[0] if w == LEFT else hi[0]) - x
            kx = -kx
        if my != 0:
            w = my - 1
            y = 2.0 * (lo[1] if w == BOTTOM else hi[1]) - y
            ky = -ky
        if (mx != 0) != (my != 0):
            # single wall image (5.1): no slip relative to that wall
            w = mx - 1 if mx != 0 else my - 1
            vx = 2.0 * wall_vel[w, 0] - ux
            vy = 2.0 * wall_vel[w, 1] - uy
        elif mx != 0:
            # double (corner) image (5.2): u_a''' = u_a, or honour the moving y-wall
            if corner_mode == CORNER_LID:
                wy = my - 1
                wx = mx - 1
                vx = 2.0 * (wall_vel[wy, 0] - wall_vel[wx, 0]) + ux
                vy = 2.0 * (wall_vel[wy, 1] - wall_vel[wx, 1]) + uy
        pos_all[k, 0] = x
        pos_all[k, 1] = y
        vk_all[k, 0] = kx
        vk_all[k, 1] = ky
        vv_all[k, 0] = vx
        vv_all[k, 1] = vy
        rho_all[k] = rho[a]
        p_all[k] = p[a]


@numba.njit(cache=True)
def wrap(pos, n, lo, hi, periodic):
    """Bring positions back into [lo, hi) along periodic axes."""
    for ax in range(2):
        if periodic[ax]:
            length = hi[ax] - lo[ax]
            for i in range(n):
                pos[i, ax] = lo[ax] + (pos[i, ax] - lo[ax]) % length
