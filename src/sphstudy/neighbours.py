"""Cell-linked neighbour lists (O(N)), stored as compressed rows (CSR).

All particles -- fluid, periodic copies and wall images -- live in one flat array, so the
search itself never wraps: periodicity is carried by the copies (see ``boundary.py``).
Particles are binned into square cells of side >= rc by a counting sort; a query point scans
the 3 x 3 block of cells around it. The list is built with a radius rc = 2h + skin and reused
until some particle has moved more than skin/2 (a Verlet list), which keeps every pair with
r < 2h in the list.
"""
import numba
import numpy as np


@numba.njit(cache=True)
def _cells(lo_x, lo_y, hi_x, hi_y, rc):
    """(1/rc, ncx, ncy): the cells of side >= rc covering the box."""
    inv = 1.0 / rc
    return inv, max(1, int((hi_x - lo_x) * inv) + 1), max(1, int((hi_y - lo_y) * inv) + 1)


@numba.njit(cache=True)
def _cell_of(x, y, lo_x, lo_y, inv, ncx, ncy):
    cx = int((x - lo_x) * inv)
    cy = int((y - lo_y) * inv)
    # Clamp: a particle that escaped the box still lands in a cell (the guard reports it).
    cx = min(max(cx, 0), ncx - 1)
    cy = min(max(cy, 0), ncy - 1)
    return cx, cy


@numba.njit(cache=True)
def bin_particles(pos, n, lo_x, lo_y, inv, ncx, ncy):
    """Counting sort of pos[:n] by cell: returns (order, cell_start) with the particles of
    cell c at order[cell_start[c]:cell_start[c+1]], cells numbered c = cx + ncx*cy. The sort
    is stable: within a cell the particles keep their index order."""
    ncell = ncx * ncy
    cell = np.empty(n, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        cx, cy = _cell_of(pos[i, 0], pos[i, 1], lo_x, lo_y, inv, ncx, ncy)
        c = cx + ncx * cy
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


@numba.njit(cache=True, parallel=True)
def neighbour_list(qpos, nq, pos, npart, lo_x, lo_y, hi_x, hi_y, rc, mode):
    """CSR list of the particles pos[:npart] within rc of each query point qpos[:nq].

    ``mode``: POINTS, the queries are other points (grid nodes); FULL, the queries are the
    particles pos[:nq] themselves, each not listed as its own neighbour; HALF, as FULL but
    only partners j > i (every pair of queries once; every j >= nq, the ghosts, kept).
    Returns (start, idx, mid): the neighbours of query i are idx[start[i]:start[i+1]]; in
    FULL and HALF mode each row holds the query partners (j < nq) first, from start[i] to
    mid[i], then the ghosts, each part in cell order (so HALF is FULL with the partners
    j <= i struck out; POINTS rows are in cell order, mid = start[1:]).

    One distance pass: each query gets room for every particle of its 3 x 3 cell block
    (counted from the cell sizes alone). Queries are taken in blocks of BLOCK: a block fills
    a scratch buffer that is reused by the next one (it stays in cache) and is then packed
    into idx, whose upper-bound capacity is never touched beyond the listed pairs. The
    candidates are read in cell order (positions copied so) and appended without a branch
    (write, then advance by the test's outcome), which keeps the unpredictable distance test
    off the branch predictor. Within a cell the queries come before the ghosts (the sort is
    stable), so the block is scanned twice, queries then ghosts. In HALF mode with the
    queries sorted by cell (as ``verlet`` keeps them), the queries in a lower-numbered cell
    all have lower indices, so they are not scanned, and in its own cell a query scans from
    the query after it; the list is the same, in the same order.
    """
    inv, ncx, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    order, cstart = bin_particles(pos, npart, lo_x, lo_y, inv, ncx, ncy)
    ncell = ncx * ncy
    bx = np.empty(npart)
    by = np.empty(npart)
    for s in range(npart):
        bx[s] = pos[order[s], 0]
        by[s] = pos[order[s], 1]
    skip_lower = mode == HALF and _sorted_by_cell(qpos, nq, lo_x, lo_y, inv, ncx, ncy)
    # where the ghosts of each cell begin: the queries (index < nq) lead it (stable sort);
    # POINTS queries are not particles: the whole cell is one part
    qend = cstart[1:].copy()
    if mode != POINTS:
        for c in range(ncell):
            for s in range(cstart[c], cstart[c + 1]):
                if order[s] >= nq:
                    qend[c] = s
                    break
    rc2 = rc * rc
    room = np.zeros(nq + 1, np.int64)
    for i in numba.prange(nq):
        cx, cy = _cell_of(qpos[i, 0], qpos[i, 1], lo_x, lo_y, inv, ncx, ncy)
        total = 1          # one slot past the last: the branch-free append writes it
        for ny in range(max(cy - 1, 0), min(cy + 2, ncy)):
            c0 = max(cx - 1, 0) + ncx * ny
            c1 = min(cx + 2, ncx) + ncx * ny
            total += cstart[c1] - cstart[c0]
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
            own = cx + ncx * cy
            k0 = room[i] - base
            k = k0
            for part in range(2):
                ghosts = part == 1
                if ghosts:
                    n_first[i] = k - k0
                    if mode == POINTS:
                        break
                for ny in range(max(cy - 1, 0), min(cy + 2, ncy)):
                    for c in range(max(cx - 1, 0) + ncx * ny, min(cx + 2, ncx) + ncx * ny):
                        if ghosts:
                            first, last = qend[c], cstart[c + 1]
                        else:
                            first, last = cstart[c], qend[c]
                            if skip_lower and c < own:
                                first = last
                            elif skip_lower and c == own:   # the queries after i
                                first += i - order[first] + 1
                        for s in range(first, last):
                            j = order[s]
                            dx = xi - bx[s]
                            dy = yi - by[s]
                            if mode == HALF:        # the same branch every time: predicted
                                other = j > i
                            else:
                                other = mode == POINTS or j != i
                            scratch[k] = j
                            k += (dx * dx + dy * dy < rc2) & other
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
def row_starts(pos, n, lo_x, lo_y, hi_x, hi_y, rc):
    """For pos[:n] sorted by cell (``cell_order``, same box and rc): rows[r] is the first
    index in cell row r or above (rows[ncy] = n), so cell rows r0..r1 hold the contiguous
    index range rows[r0]:rows[r1 + 1]."""
    inv, ncx, ncy = _cells(lo_x, lo_y, hi_x, hi_y, rc)
    rows = np.zeros(ncy + 1, np.int64)
    for i in range(n):
        _, cy = _cell_of(pos[i, 0], pos[i, 1], lo_x, lo_y, inv, ncx, ncy)
        rows[cy + 1] = i + 1
    for r in range(ncy):
        rows[r + 1] = max(rows[r + 1], rows[r])
    return rows
