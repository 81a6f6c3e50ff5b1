"""Verlet-list bookkeeping shared by both methods: when to rebuild, and the rebuild itself.

A rebuild sorts the fluid by cell (cache locality), lists the ghosts of every particle within
rc = 2h + skin of the box edges, and builds the fluid neighbour list of radius rc as a half
list (each pair once, for the symmetric pair loop) and, where an option needs it, in full (every
partner of each particle: summation density, shifting). Between
rebuilds the same ghosts and pairs are reused; only their values are refreshed
(``boundary.update_ghosts``). A rebuild is due when some particle has moved more than skin/2
since the last one, so no pair closer than 2h at the checked positions is missed. KDK sums
also at x_h and x^(n+1), up to dt |u| farther on, where a pair within 2 dt |u| of 2h can go
unlisted: its F is ~(2 dt |u| / h)^4 of a pair's at r ~ h (~1e-9 at the paper's Couette dt, N = 400).
"""
import numba
import numpy as np

from . import guard
from .boundary import make_ghosts, update_ghosts
from .neighbours import FULL, HALF, cell_order, neighbour_list


@numba.njit(cache=True)
def refresh(pos, vel, rho, p, n, nb, domain):
    """Refresh the value arrays of the list nb (fluid rows and ghost images) from the fluid
    state (pos, vel, rho, p), keeping its ghosts and pairs (domain: ``boundary.Domain``)."""
    update_ghosts(pos, vel, rho, p, n, nb[0], nb[1], nb[2], domain.lo, domain.hi,
                  domain.wall_vel, domain.corner_mode, nb[5], nb[6], nb[7], nb[8], nb[9])


@numba.njit(cache=True)
def moved_too_far(pos, pos_ref, n, half_skin):
    lim2 = half_skin * half_skin
    for i in range(n):
        dx = pos[i, 0] - pos_ref[i, 0]
        dy = pos[i, 1] - pos_ref[i, 1]
        # a particle wrapped across a periodic edge has "moved" by a period: rebuild then
        if dx * dx + dy * dy > lim2:
            return True
    return False


@numba.njit(cache=True)
def maybe_rebuild(force_rebuild, pos, vel, rho, p, m, pid, more2, more1, pos_ref, nb, n,
                  domain, h, skin, full):
    """(nb, rebuilt): a fresh ``rebuild`` when forced or due, with the fluid sorted by cell
    first (pos, vel, rho, p, m, pid and the method's per-particle arrays more2 (n, 2) and
    more1 (n,) permuted alike); else nb as it was."""
    rc = 2.0 * h + skin
    if not (force_rebuild or moved_too_far(pos, pos_ref, n, 0.5 * skin)):
        return nb, False
    # Positions are wrapped into the box only here: between rebuilds a particle may sit
    # just past a periodic edge, where its copies (built with fixed shifts) still match.
    guard.wrap(pos, n, domain.lo, domain.hi, domain.periodic)
    sort_by_cell((pos, vel) + more2, (rho, p, m) + more1, pid, n, domain.lo, domain.hi,
                 rc)  # pos_ref: reset below
    nb = rebuild(pos, vel, rho, p, m, n, domain, rc, full)
    pos_ref[:n] = pos[:n]
    return nb, True


@numba.njit(cache=True)
def sort_by_cell(arrays2, arrays1, iarr, n, lo, hi, rc):
    """Reorder the fluid rows of every array in place by cell of arrays2[0] (positions)."""
    pos = arrays2[0]
    order = cell_order(pos, n, lo[0] - rc, lo[1] - rc, hi[0] + rc, hi[1] + rc, rc)
    for a in arrays2:
        tmp = a[order]
        a[:n] = tmp
    for a in arrays1:
        tmp = a[order]
        a[:n] = tmp
    tmp_i = iarr[order]
    iarr[:n] = tmp_i


@numba.njit(cache=True)
def rebuild(pos, vel, rho, p, m, n, domain, rc, full):
    """Ghost list, value arrays for fluid + ghosts (domain: ``boundary.Domain``), and the
    fluid neighbour lists:
    (src, shift, mirror, start, idx, pos_all, vk_all, vv_all, rho_all, p_all, m_all,
    hstart, hidx, pr, fk, hmid); the full list (start, idx) is empty unless ``full``; the
    half list's rows hold the fluid partners first, its ghosts from hmid[i]; pr (fluid +
    ghosts) and fk (one per listed pair) are scratch of ``equations.pair_rates``."""
    lo, hi = domain.lo, domain.hi
    src, shift, mirror = make_ghosts(pos, n, lo, hi, domain.periodic, domain.wall_on, rc)
    ntot = n + src.shape[0]
    pos_all = np.empty((ntot, 2))
    vk_all = np.empty((ntot, 2))
    vv_all = np.empty((ntot, 2))
    rho_all = np.empty(ntot)
    p_all = np.empty(ntot)
    m_all = np.empty(ntot)
    m_all[:n] = m[:n]
    for g in range(src.shape[0]):
        m_all[n + g] = m[src[g]]
    update_ghosts(pos, vel, rho, p, n, src, shift, mirror, lo, hi, domain.wall_vel,
                  domain.corner_mode, pos_all, vk_all, vv_all, rho_all, p_all)
    box = (lo[0] - rc, lo[1] - rc, hi[0] + rc, hi[1] + rc)
    if full:
        start, idx, mid = neighbour_list(pos_all, n, pos_all, ntot, *box, rc, FULL)
        hstart, hidx, hmid = half_list(start, idx, mid, n)
    else:
        start, idx = np.zeros(0, np.int64), np.zeros(0, np.int64)
        hstart, hidx, hmid = neighbour_list(pos_all, n, pos_all, ntot, *box, rc, HALF)
    return (src, shift, mirror, start, idx, pos_all, vk_all, vv_all, rho_all, p_all, m_all,
            hstart, hidx, np.empty(ntot), np.empty(hidx.shape[0]), hmid)


@numba.njit(cache=True)
def half_list(start, idx, mid, n):
    """The pairs of the full list (fluid partners of row i before mid[i]) taken once:
    fluid partners j > i, then every ghost; returns (start, idx, mid) of the half list."""
    hstart = np.zeros(n + 1, np.int64)
    hidx = np.empty(idx.shape[0], np.int64)
    hmid = np.empty(n, np.int64)
    k = 0
    for i in range(n):
        for s in range(start[i], mid[i]):
            j = idx[s]
            if j > i:
                hidx[k] = j
                k += 1
        hmid[i] = k
        for s in range(mid[i], start[i + 1]):
            hidx[k] = idx[s]
            k += 1
        hstart[i + 1] = k
    return hstart, hidx[:k], hmid
