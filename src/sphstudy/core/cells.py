"""Cell-linked neighbour lists (O(N)), stored as compressed rows (CSR).

All particles -- fluid, periodic copies and wall images -- live in one flat array, so the
search itself never wraps: periodicity is carried by the copies (see ``ghosts.py``).
Particles are binned into square cells of side rc/SUB by a counting sort; a query point
scans the (2 SUB + 1)^2 block of cells around it. The list is built with a radius
rc = 2h + skin and reused until some particle has moved more than skin/2 (a Verlet list),
which keeps in the list every pair with r < 2h at the positions checked (``lists.py``).
"""
import math
from collections import namedtuple

import llvmlite.binding
import numba
import numpy as np


Rows = namedtuple("Rows", "start members")
Rows.__doc__ = """Particles by row of cells (``row_members``): row r's particles are
members[start[r]:start[r+1]], in index order."""

SUB = 2   # cells per rc: a query scans the (2 SUB + 1)^2 cells around its own


@numba.njit(cache=True, inline="always")
def _inv_side(rc):
    """1/a for the cells of side a = rc/SUB."""
    return SUB / rc


@numba.njit(cache=True)
def _cells(lo_x, lo_y, hi_x, hi_y, rc):
    """(1/a, ncx, ncy): the cells of side a = rc/SUB covering the box."""
    inv = _inv_side(rc)
    return inv, max(1, int((hi_x - lo_x) * inv) + 1), max(1, int((hi_y - lo_y) * inv) + 1)


@numba.njit(cache=True, inline="always")
def _axis_cell(v, lo, inv, nc):
    # Clamp: a particle that escaped the box still lands in a cell (the guard reports it).
    return min(max(int((v - lo) * inv), 0), nc - 1)


@numba.njit(cache=True)
def _cell_of(x, y, lo_x, lo_y, inv, ncx, ncy):
    return _axis_cell(x, lo_x, inv, ncx), _axis_cell(y, lo_y, inv, ncy)


@numba.njit(cache=True)
def cell_row(y, lo_y, rc, ncy):
    """The row of cells (side rc/SUB, rows from lo_y, ncy of them) holding height y, as
    ``cell_order`` counts it."""
    return _axis_cell(y, lo_y, _inv_side(rc), ncy)


@numba.njit(cache=True)
def bin_particles(pos, n, lo_x, lo_y, inv, ncx, ncy):
    """Counting sort of pos[:n] by cell: returns (order, cell_start) with the particles of
    cell c at order[cell_start[c]:cell_start[c+1]], cells numbered c = cx + ncx*cy. The sort
    is stable: within a cell the particles keep their index order."""
    return bin_cells(pos, n, lo_x, lo_y, inv, inv, ncx, ncy)


@numba.njit(cache=True)
def bin_cells(pos, n, lo_x, lo_y, inv_x, inv_y, ncx, ncy):
    """``bin_particles`` for cells of width 1/inv_x and height 1/inv_y."""
    ncell = ncx * ncy
    cell = np.empty(n, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        c = _axis_cell(pos[i, 0], lo_x, inv_x, ncx) + ncx * _axis_cell(pos[i, 1], lo_y, inv_y,
                                                                         ncy)
        cell[i] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    fill = count[:ncell].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, start


@numba.njit(cache=True, inline="always")
def _append_sorted(xi, yi, xs, ys, first, last, rc2, scratch, k):
    """``_append_within`` for a bin in index order (order[s] = s) whose candidates are all
    partners (HALF mode from i + 1 on): no index lookup, no partner test."""
    for s in range(first, last):
        dx = xi - xs[s]
        dy = yi - ys[s]
        scratch[k] = s
        k += dx * dx + dy * dy < rc2
    return k


POINTS, FULL, HALF = 0, 1, 2
BLOCK = 1024   # queries per scratch fill in neighbour_list


@numba.njit(cache=True)
def _sorted_by_cell(pos, n, lo_x, lo_y, inv, ncx, ncy):
    """Whether the cell numbers of pos[:n] never decrease with the index."""
    last = 0
    for i in range(n):
        cx, cy = _cell_of(pos[i, 0], pos[i, 1], lo_x, lo_y, inv, ncx, ncy)
        c = cx + ncx * cy
        if c < last:
            return False
        last = c
    return True


@numba.njit(cache=True, inline="always")
def _append_within(xi, yi, i, bin_, first, last, rc2, mode, scratch, k):
    """Append to scratch[k:] the candidates s in first..last of one bin (bin_ = (xs, ys,
    order, offset): positions in bin order, particle offset + order[s]) within rc of query i
    at (xi, yi), without a branch: each is written, and k advances by the test's outcome.
    Returns the new k."""
    xs, ys, order, offset = bin_
    for s in range(first, last):
        j = offset + order[s]
        dx = xi - xs[s]
        dy = yi - ys[s]
        if mode == HALF:        # the same branch every time: predicted
            other = j > i
        else:
            other = mode == POINTS or j != i
        scratch[k] = j
        k += (dx * dx + dy * dy < rc2) & other
    return k


@numba.njit(cache=True, parallel=True)
def neighbour_list(qpos, nq, pos, npart, lo_x, lo_y, hi_x, hi_y, rc, mode):
    """CSR list of the particles pos[:npart] within rc of each query point qpos[:nq].

    ``mode``: POINTS, the queries are other points (grid nodes); FULL, the queries are the
    particles pos[:nq] themselves, each not listed as its own neighbour; HALF, as FULL but
    only partners j > i (every pair of queries once; every j >= nq, the ghosts, kept).
    Returns (start, idx, mid): the neighbours of query i are idx[start[i]:start[i+1]]; in
    FULL and HALF mode each row holds the query partners (j < nq) first, from start[i] to
    mid[i], then the ghosts, each part row of cells by row of cells (so HALF is FULL with
    the partners j <= i struck out; POINTS rows are one part, mid = start[1:]).

    The particles are binned into cells of side rc/SUB, the fluid (j < nq) and the ghosts
    each by its own counting sort, so that the cells of one row of the block around a
    query are one contiguous run of each bin: a query reads 2 (2 SUB + 1) runs, and the
    finer cells leave fewer candidates per pair (a 3 x 3 block of cells of side rc holds
    5.7 times the area within rc, the 5 x 5 block of side rc/2 4.0 times). Each query gets
    room for every candidate (counted from the bins alone). Queries are taken in blocks of
    BLOCK: a block fills a scratch buffer that is reused by the next one (it stays in
    cache) and is then packed into idx, whose upper-bound capacity is never touched beyond
    the listed pairs. The candidates are read in bin order (positions copied so) and
    appended without a branch (write, then advance by the test's outcome), which keeps the
    unpredictable distance test off the branch predictor. In HALF mode with the queries
    sorted by cell (as ``verlet`` keeps them) the fluid bin is the index order, so the
    fluid partners of query i are found from index i + 1 on: the rows of cells below its
    own are not read, and its own row from the query after it.
    """
    inv, ncx, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    n1 = npart if mode == POINTS else nq         # the queries' own bin; the ghosts after
    n2 = npart - n1
    order1, start1 = bin_particles(pos, n1, lo_x, lo_y, inv, ncx, ncy)
    order2, start2 = bin_particles(pos[n1:npart], n2, lo_x, lo_y, inv, ncx, ncy)
    x1, y1 = np.empty(n1), np.empty(n1)
    for s in range(n1):
        x1[s] = pos[order1[s], 0]
        y1[s] = pos[order1[s], 1]
    x2, y2 = np.empty(n2), np.empty(n2)
    for s in range(n2):
        x2[s] = pos[n1 + order2[s], 0]
        y2[s] = pos[n1 + order2[s], 1]
    skip_lower = mode == HALF and _sorted_by_cell(qpos, nq, lo_x, lo_y, inv, ncx, ncy)
    rc2 = rc * rc
    room = np.zeros(nq + 1, np.int64)
    for i in numba.prange(nq):
        cx, cy = _cell_of(qpos[i, 0], qpos[i, 1], lo_x, lo_y, inv, ncx, ncy)
        total = 1          # one slot past the last: the branch-free append writes it
        for ny in range(max(cy - SUB, 0), min(cy + SUB + 1, ncy)):
            c0 = max(cx - SUB, 0) + ncx * ny
            c1 = min(cx + SUB + 1, ncx) + ncx * ny
            total += start1[c1] - start1[c0] + start2[c1] - start2[c0]
        room[i + 1] = total
    for i in range(nq):
        room[i + 1] += room[i]
    widest = 0
    for b0 in range(0, nq, BLOCK):
        widest = max(widest, room[min(b0 + BLOCK, nq)] - room[b0])
    scratch = np.empty(widest, np.int64)
    count = np.zeros(nq + 1, np.int64)
    n_first = np.empty(nq, np.int64)
    idx = np.empty(room[nq], np.int64)
    for b0 in range(0, nq, BLOCK):
        b1 = min(b0 + BLOCK, nq)
        base = room[b0]
        for i in numba.prange(b0, b1):
            xi = qpos[i, 0]
            yi = qpos[i, 1]
            cx, cy = _cell_of(xi, yi, lo_x, lo_y, inv, ncx, ncy)
            k0 = room[i] - base
            k = k0
            for ny in range(max(cy - SUB, 0), min(cy + SUB + 1, ncy)):
                first = start1[max(cx - SUB, 0) + ncx * ny]
                last = start1[min(cx + SUB + 1, ncx) + ncx * ny]
                if skip_lower:
                    k = _append_sorted(xi, yi, x1, y1, max(first, i + 1), last, rc2, scratch,
                                       k)
                else:
                    k = _append_within(xi, yi, i, (x1, y1, order1, 0), first, last, rc2,
                                       mode, scratch, k)
            n_first[i] = k - k0
            for ny in range(max(cy - SUB, 0), min(cy + SUB + 1, ncy)):
                k = _append_within(xi, yi, i, (x2, y2, order2, n1),
                                   start2[max(cx - SUB, 0) + ncx * ny],
                                   start2[min(cx + SUB + 1, ncx) + ncx * ny], rc2, mode,
                                   scratch, k)
            count[i + 1] = k - k0
        for i in range(b0, b1):
            count[i + 1] += count[i]
        for i in numba.prange(b0, b1):
            n_i = count[i + 1] - count[i]
            k = room[i] - base
            idx[count[i]:count[i] + n_i] = scratch[k:k + n_i]
    mid = count[:nq] + n_first
    return count, idx[:count[nq]], mid


@numba.njit(cache=True)
def cell_order(pos, n, lo_x, lo_y, hi_x, hi_y, rc):
    """Permutation of pos[:n] that sorts particles by cell (row-major), for cache locality."""
    inv, ncx, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    order, _ = bin_particles(pos, n, lo_x, lo_y, inv, ncx, ncy)
    return order


@numba.njit(cache=True)
def row_members(pos, npart, lo_x, lo_y, hi_x, hi_y, rc):
    """The particles pos[:npart] by row of cells (side rc/SUB, rows of the box counted as in
    ``cell_order``): ``Rows`` with row r's particles at members[start[r]:start[r+1]] in
    index order (a stable counting sort), so rows r0..r1 are the one contiguous run
    members[start[r0]:start[r1 + 1]]."""
    inv, _, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    members, rows = bin_particles(pos, npart, lo_x, lo_y, inv, 1, ncy)
    return Rows(rows, members)


XSUB = 4     # the pair loop's cells are this many times narrower than high


def _simd_doubles():
    """The doubles per vector LLVM packs the pair loop into on this host: 8 where the CPU
    has AVX-512 (zmm registers), else 4 (AVX2's ymm)."""
    return 8 if llvmlite.binding.get_host_cpu_features().get("avx512f", False) else 4


# the pair loop's runs are padded to a multiple of the vector width: its vectorised loop
# then has no remainder (docs/architecture.md, "Pair loops")
LANES = _simd_doubles()
CHUNKS = 4   # fixed slot ranges of the pair loop, each summing into its own buffer

Runs = namedtuple("Runs", "order slot runs candidates shell")
Runs.__doc__ = """The particles in cell order for the pair loop (``cell_runs``): slot s holds
particle order[s] (-1: an empty slot), particle a sits in slot[a]; the half-shell partners
of slot s are the slots runs[s, d, 0] <= t < runs[s, d, 1], d = 0 .. SUB (its own row of
cells from s + 1 on, then the SUB rows above), and a pass that keeps one value per
candidate keeps that of t at runs[s, d, 2] + t - runs[s, d, 0] (``candidates`` in all).
If asked for, the full shell of each kept particle a for a gather loop: the slots
shell[a, d, 0] <= t < shell[a, d, 1], d = 0 .. 2 SUB (the rows of cells from SUB below
its own to SUB above), every partner within rc, itself included (else shape (0, 2 SUB + 1,
2))."""


@numba.njit(cache=True)
def cell_runs(pos, npart, nkept, lo_x, lo_y, hi_x, hi_y, rc, shell=False):
    """``Runs`` of pos[:npart] for a pair loop over contiguous runs of partners, whose sums
    are kept for the particles below nkept only (the fluid; a ghost's are dropped).

    The particles are sorted by cell into slots, row-major, each row of cells followed by
    LANES - 1 empty slots. The cells are rc/SUB high and XSUB times narrower (a few
    particles each), so that a run ends within a particle spacing or so of the reach it
    needs. The partners of slot s within rc lie in SUB + 1 runs of consecutive slots: its
    own row of cells from s + 1 to the cell of x + rc, and in each of the SUB rows above,
    the cells within sqrt(rc^2 - dy_min^2) of x (dy_min the height of that row above the
    particle). A ghost's runs are then trimmed to the span of their kept particles: the
    pairs of two ghosts add only to sums that are dropped. Every pair within rc with a kept
    member is in exactly one run (of its lower slot); the others of a run are farther than
    rc or two ghosts. Each run is lengthened to a multiple of LANES: the slots it takes on
    lie past the run's last cell, or are the row's empty slots, so they are farther than
    rc (or empty, or two ghosts) and add exact zeros to kept sums, and the vectorised loop
    has no scalar remainder.

    With ``shell``, also the full shells of the kept particles (``Runs``), cut and padded
    the same way, for a loop that gathers each particle's sum over all its partners and
    stores nothing per pair: a symmetric loop's stores to its partners' sums, one row per
    quantity, make LLVM check at every run that no two rows overlap (rows an unknown
    distance apart in one array), which costs more than the pairs of a short run when the
    rows are many (``methods.tvf``)."""
    inv_y, _, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    inv_x = XSUB * inv_y
    ncx = max(1, int((hi_x - lo_x) * inv_x) + 1)
    part, cstart = bin_cells(pos, npart, lo_x, lo_y, inv_x, inv_y, ncx, ncy)
    pad = LANES - 1
    nslot = npart + ncy * pad
    order = np.full(nslot, -1, np.int64)
    slot = np.empty(npart, np.int64)
    for c in range(ncx * ncy):
        shift = (c // ncx) * pad
        for k in range(cstart[c], cstart[c + 1]):
            order[k + shift] = part[k]
            slot[part[k]] = k + shift
    kept_before = np.zeros(nslot + 1, np.int64)     # kept particles in slots [0, t)
    for t in range(nslot):
        kept_before[t + 1] = kept_before[t] + (0 <= order[t] < nkept)
    runs = np.zeros((nslot, SUB + 1, 3), np.int64)
    grid = (lo_x, lo_y, inv_x, inv_y, ncx, ncy)
    for k in range(npart):
        i = part[k]
        s = slot[i]
        x = pos[i, 0]
        y = pos[i, 1]
        cy = _axis_cell(y, lo_y, inv_y, ncy)
        for d in range(SUB + 1):
            r = cy + d
            if r >= ncy:
                break
            reached, row_first, row_last = _row_slots(x, y, r, cy, cstart, grid, pad, rc)
            if not reached:
                break
            first = s + 1 if d == 0 else row_first
            last = max(row_last, first)
            if i >= nkept:       # a ghost: trimmed to its run's kept slots, if any
                if kept_before[last] == kept_before[first]:
                    first = last
                while first < last and not 0 <= order[first] < nkept:
                    first += 1
                while last > first and not 0 <= order[last - 1] < nkept:
                    last -= 1
            runs[s, d, 0] = first
            runs[s, d, 1] = _padded(first, last)
    total = 0
    for s in range(nslot):
        for d in range(SUB + 1):
            runs[s, d, 2] = total
            total += runs[s, d, 1] - runs[s, d, 0]
    full = np.zeros((nkept if shell else 0, 2 * SUB + 1, 2), np.int64)
    if shell:
        _shells(pos, nkept, cstart, grid, pad, rc, full)
    return Runs(order, slot, runs, total, full)


@numba.njit(cache=True, inline="always")
def _row_slots(x, y, r, cy, cstart, grid, pad, rc):
    """(reached, first, last): whether row of cells r (the particle's own: cy) comes within
    rc of (x, y), and the slots first <= t < last of its cells within sqrt(rc^2 - dy_min^2)
    of x (dy_min the row's distance from y), in the slot layout of ``cell_runs``."""
    lo_x, lo_y, inv_x, inv_y, ncx, ncy = grid
    a = 1.0 / inv_y
    if r > cy:
        dy = max(lo_y + r * a - y, 0.0)
    elif r < cy:
        dy = max(y - (lo_y + (r + 1) * a), 0.0)
    else:
        dy = 0.0
    if dy >= rc:
        return False, 0, 0
    ext = math.sqrt(rc * rc - dy * dy)
    c0 = _axis_cell(x - ext, lo_x, inv_x, ncx) + ncx * r
    c1 = _axis_cell(x + ext, lo_x, inv_x, ncx) + ncx * r
    return True, cstart[c0] + r * pad, cstart[c1 + 1] + r * pad


@numba.njit(cache=True, inline="always")
def _padded(first, last):
    """The end of a run from first lengthened from last to a multiple of LANES."""
    return first + (last - first + LANES - 1) // LANES * LANES


@numba.njit(cache=True)
def _shells(pos, nkept, cstart, grid, pad, rc, full):
    """The full shells of ``cell_runs`` into full: for kept particle i, in each row of
    cells from SUB below its own to SUB above that comes within rc of it, the slots of
    ``_row_slots``, padded to a multiple of LANES (the slots taken on lie farther along
    the row, or are its empty slots)."""
    lo_y, inv_y, ncy = grid[1], grid[3], grid[5]
    for i in range(nkept):
        x = pos[i, 0]
        y = pos[i, 1]
        cy = _axis_cell(y, lo_y, inv_y, ncy)
        for d in range(2 * SUB + 1):
            r = cy + d - SUB
            if 0 <= r < ncy:
                reached, first, last = _row_slots(x, y, r, cy, cstart, grid, pad, rc)
                if reached:
                    full[i, d, 0] = first
                    full[i, d, 1] = _padded(first, last)
