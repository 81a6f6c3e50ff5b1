"""Neighbour lists with a Verlet skin, shared by every method: when to rebuild, and the rebuild.

A rebuild sorts the fluid by cell (cache locality), lists the ghosts of every particle within
rc = 2h + skin of the box edges, and sorts fluid and ghosts together by cell into the runs
of the symmetric pair loop (``cells.cell_runs``: each pair within rc with a fluid member
once, in runs of consecutive slots) and, where an option needs it, builds the full
neighbour list of radius rc (every partner of each particle: summation density). Between
rebuilds the same ghosts and pairs are reused; only their values are refreshed
(``ghosts.update_ghosts``). A rebuild is due when some particle has moved more than skin/2
since the last one, so no pair closer than 2h at the checked positions is missed. KDK sums
also at x_h and x^(n+1), up to dt |u| farther on, where a pair within 2 dt |u| of 2h can go
unlisted: its F is ~(2 dt |u| / h)^4 of a pair's at r ~ h, negligible at the study's steps
(docs/architecture.md).
"""
from collections import namedtuple

import numba
import numpy as np

from ..numba_cache import CALLS_PARALLEL
from .cells import CHUNKS, FULL, cell_order, cell_runs, neighbour_list
from .ghosts import Ghosts, Particles, make_ghosts, update_ghosts, wrap
from .pairs import SD, SM, SRHO, SX, SY

Fluid = namedtuple("Fluid", "pos vel rho p m pid pos_ref")
Fluid.__doc__ = """The fluid particles' state, n rows each: position, velocity, density,
pressure, mass, the particle's original index (rows are re-sorted by cell at each rebuild)
and its position at the last rebuild (the Verlet test)."""

Pairs = namedtuple("Pairs", "start idx mid")
Pairs.__doc__ = """A neighbour list in compressed rows: the partners of fluid particle i are
idx[start[i]:start[i+1]], its fluid partners first, its ghosts from mid[i]."""

Slots = namedtuple("Slots", "vals sums f")
Slots.__doc__ = """The pair loop's copy of every particle in slot order (``cells.Runs``): vals,
one contiguous row per quantity (rows SX ... SD of ``pairs``: position, kinematic and no-slip
velocity, the same for a fluid particle, density, p/rho^2, mass, volume m/rho), which the vectorised
loop reads in runs; an empty slot sits far away at rest. Then its sums (chunk, d rho/dt |
a_x | a_y, slot) and F_ab of every candidate (``pairs.pair_rates``, f_mode)."""

Lists = namedtuple("Lists", "ghosts all runs slots full")
Lists.__doc__ = """What a rebuild makes: the ``Ghosts``, the ``Particles`` (fluid rows, then
ghosts) the sums read, the pair loop's ``cells.Runs`` (each pair within rc with a fluid
member once; a ghost's own sums are dropped) and its ``Slots``, and the full list (every
partner of each particle, as ``Pairs``; empty unless asked for)."""


@numba.njit(cache=True)
def _slots(runs, m):
    """Fresh ``Slots`` for ``runs`` and the masses m of every particle: an empty slot is far
    away (every real particle farther than any rc from it) with unit density, so its terms
    are exact zeros."""
    nslot = runs.order.shape[0]
    vals = np.zeros((SD + 1, nslot))
    for s in range(nslot):
        a = runs.order[s]
        if a >= 0:
            vals[SM, s] = m[a]
        else:
            vals[SX, s] = 1e9
            vals[SY, s] = 1e9
            vals[SRHO, s] = 1.0
    return Slots(vals, np.zeros((CHUNKS, 3, nslot)), np.empty(runs.candidates))


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def refresh(pos, vel, rho, p, n, lists, domain):
    """Refresh the values of ``lists`` (fluid rows and ghost images) from the fluid state
    (pos, vel, rho, p), keeping its ghosts and pairs (domain: ``ghosts.Domain``)."""
    update_ghosts(pos, vel, rho, p, n, lists.ghosts, domain, lists.all)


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


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def maybe_rebuild(force_rebuild, fluid, more2, more1, lists, domain, h, skin, full,
                  shell=False):
    """(lists, rebuilt): a fresh ``rebuild`` when forced or due, with the fluid sorted by
    cell first (``fluid`` and the method's per-particle arrays more2 (n, 2) and more1 (n,)
    permuted alike); else ``lists`` as it was. ``full``, ``shell``: as for ``rebuild``."""
    pos = fluid.pos
    n = pos.shape[0]
    rc = 2.0 * h + skin
    if not (force_rebuild or moved_too_far(pos, fluid.pos_ref, n, 0.5 * skin)):
        return lists, False
    # Positions are wrapped into the box only here: between rebuilds a particle may sit
    # just past a periodic edge, where its copies (built with fixed shifts) still match.
    wrap(pos, n, domain.lo, domain.hi, domain.periodic)
    sort_by_cell((pos, fluid.vel) + more2, (fluid.rho, fluid.p, fluid.m) + more1, fluid.pid,
                 n, domain.lo, domain.hi, rc)  # pos_ref: reset below
    lists = rebuild(pos, fluid.vel, fluid.rho, fluid.p, fluid.m, n, domain, rc, full, shell)
    fluid.pos_ref[:n] = pos[:n]
    return lists, True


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


@numba.njit(cache=True, parallel=CALLS_PARALLEL)
def rebuild(pos, vel, rho, p, m, n, domain, rc, full, shell=False):
    """The ``Lists`` of the fluid state (pos, vel, rho, p, m)[:n] (domain:
    ``ghosts.Domain``): the ghosts within rc of the box, their values, the pair loop's runs
    of radius rc (with the fluid's full shells for a gather loop if ``shell``:
    ``cells.Runs``) and the full neighbour list, only if ``full``."""
    lo, hi = domain.lo, domain.hi
    src, shift, mirror = make_ghosts(pos, n, lo, hi, domain.periodic, domain.wall_on, rc)
    ghosts = Ghosts(src, shift, mirror)
    ntot = n + src.shape[0]
    m_all = np.empty(ntot)
    m_all[:n] = m[:n]
    for g in range(src.shape[0]):
        m_all[n + g] = m[src[g]]
    everyone = Particles(np.empty((ntot, 2)), np.empty((ntot, 2)), np.empty((ntot, 2)),
                         np.empty(ntot), np.empty(ntot), m_all)
    update_ghosts(pos, vel, rho, p, n, ghosts, domain, everyone)
    pos_all = everyone.pos
    box = (lo[0] - rc, lo[1] - rc, hi[0] + rc, hi[1] + rc)
    if full:
        start, idx, mid = neighbour_list(pos_all, n, pos_all, ntot, *box, rc, FULL)
    else:
        start, idx, mid = np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    runs = cell_runs(pos_all, ntot, n, *box, rc, shell)
    return Lists(ghosts, everyone, runs, _slots(runs, m_all), Pairs(start, idx, mid))
