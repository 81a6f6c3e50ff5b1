"""Pressure Poisson equation (4.7) on a regular cell-centred grid, and the grid <-> particle
transfer used by ISPH.

Grid: ngx x ngy nodes at the cell centres ((i+1/2) dgx, (j+1/2) dgy) of the box; arrays are
indexed [j, i]. Velocities at the nodes are averaged onto the cell faces; the divergence is
the flux balance of a cell and the pressure gradient lives on the faces, so the five-point
Laplacian is exactly div(grad): after the correction the face velocities are discretely
divergence-free to the solver's tolerance.

Boundary conditions: a wall face carries the wall's normal velocity (zero: walls only
slide) and no pressure gradient -- homogeneous Neumann, imposed by dropping the missing
neighbour from the stencil. Periodic sides wrap. The problem is then singular (constants
are in the null space); it is made well posed by removing the mean of the right-hand side
(for compatible data it is already zero up to round-off) and pinning the mean pressure to 0.

Solvers (``poisson_solver``):
* ``spectral`` (default): the operator is separable and constant during a run, so it is
  diagonalised once by the eigenvectors of the two 1-D second-difference matrices (the
  DCT-II basis for Neumann sides, the Fourier basis for periodic ones); a solve is two
  small dense transforms per direction, exact to round-off.
* ``sor``: the paper's five-point iterative solver, lexicographic Gauss-Seidel with
  over-relaxation, warm-started from the previous pressure, stopped at the relative
  residual ``poisson_tol`` or ``poisson_max_iter`` iterations (reported).
"""
import math

import numba
import numpy as np

from ..core.kernel import grad_factor, w
from ..core.cells import SUB, cell_row


def second_difference(n, d, periodic):
    """1-D five-point-stencil factor: (p[i+1] - 2 p[i] + p[i-1]) / d^2, Neumann or periodic."""
    a = np.zeros((n, n))
    for i in range(n):
        for k in (i - 1, i + 1):
            if periodic:
                k %= n
            elif not 0 <= k < n:
                continue
            a[i, k] += 1.0
            a[i, i] -= 1.0
    return a / (d * d)


def eigenbasis(n, d, periodic):
    """(lam, Q): the eigenvalues and orthonormal eigenvectors (columns of Q) of
    ``second_difference(n, d, periodic)``, in closed form: the DCT-II basis
    cos(pi k (i + 1/2) / n) for Neumann ends, lam_k = -(4/d^2) sin^2(pi k / 2n); the real
    Fourier basis cos / sin(2 pi k i / n) for periodic ones, lam_k = -(4/d^2) sin^2(pi k / n).
    Taken from Python's math (the platform libm) rather than LAPACK, whose result depends on
    the BLAS build and the CPU: every machine then solves with the same basis."""
    lam = np.empty(n)
    q = np.empty((n, n))
    if not periodic:
        for k in range(n):
            lam[k] = -4.0 / (d * d) * math.sin(math.pi * k / (2 * n)) ** 2
            scale = math.sqrt((1.0 if k == 0 else 2.0) / n)
            for i in range(n):
                q[i, k] = scale * math.cos(math.pi * k * (i + 0.5) / n)
        return lam, q
    col = 0
    for k in range(n // 2 + 1):
        lam_k = -4.0 / (d * d) * math.sin(math.pi * k / n) ** 2
        single = k == 0 or 2 * k == n
        scale = math.sqrt((1.0 if single else 2.0) / n)
        for part in ((math.cos,) if single else (math.cos, math.sin)):
            lam[col] = lam_k
            for i in range(n):
                q[i, col] = scale * part(2.0 * math.pi * k * i / n)
            col += 1
    return lam, q


def spectral_setup(ngx, ngy, dgx, dgy, periodic):
    """Eigen-decomposition of the separable grid Laplacian: (Qx, lam_x, Qy, lam_y)."""
    lx, qx = eigenbasis(ngx, dgx, bool(periodic[0]))
    ly, qy = eigenbasis(ngy, dgy, bool(periodic[1]))
    return qx, lx, qy, ly


@numba.njit(cache=True)
def _matmul(a, b):
    """a @ b in a fixed order of operations (each element summed over k in turn, no fused
    multiply-add): BLAS, which np.dot calls, picks its kernel by CPU and version, and the
    round-off it leaves grows into visible differences over a cavity run."""
    rows, inner = a.shape
    c = np.zeros((rows, b.shape[1]))
    for i in range(rows):
        for k in range(inner):
            aik = a[i, k]
            for j in range(b.shape[1]):
                c[i, j] += aik * b[k, j]
    return c


@numba.njit(cache=True)
def solve_spectral(rhs, qx, lx, qy, ly):
    """Solve L p = rhs exactly; the null (constant) mode of the rhs is dropped, so p has
    zero mean."""
    ph = _matmul(_matmul(qy.T, rhs), qx)
    tiny = 1e-10 * (np.abs(lx).max() + np.abs(ly).max())
    for j in range(ly.shape[0]):
        for i in range(lx.shape[0]):
            den = ly[j] + lx[i]
            ph[j, i] = 0.0 if abs(den) < tiny else ph[j, i] / den
    return _matmul(_matmul(qy, ph), np.ascontiguousarray(qx.T))


@numba.njit(cache=True, inline="always")
def _stencil(p, j, i, cx, cy, px, py):
    """Five-point neighbours of node (j, i): (sum of c_k p_k, sum of c_k), with the missing
    neighbours of a wall side dropped (Neumann) and periodic sides wrapped."""
    ngy, ngx = p.shape
    s = 0.0
    diag = 0.0
    for di, dj, c in ((-1, 0, cx), (1, 0, cx), (0, -1, cy), (0, 1, cy)):
        ii = i + di
        jj = j + dj
        if px:
            ii %= ngx
        if py:
            jj %= ngy
        if 0 <= ii < ngx and 0 <= jj < ngy:
            s += c * p[jj, ii]
            diag += c
    return s, diag


@numba.njit(cache=True)
def laplacian(p, dgx, dgy, px, py):
    """Five-point Laplacian with Neumann (walls) or periodic sides."""
    ngy, ngx = p.shape
    cx = 1.0 / (dgx * dgx)
    cy = 1.0 / (dgy * dgy)
    out = np.empty_like(p)
    for j in range(ngy):
        for i in range(ngx):
            s, diag = _stencil(p, j, i, cx, cy, px, py)
            out[j, i] = s - diag * p[j, i]
    return out


@numba.njit(cache=True)
def solve_sor(p, rhs, dgx, dgy, px, py, omega, tol, max_iter):
    """SOR on L p = rhs in place (warm start from p). Returns (iterations, rel. residual)."""
    ngy, ngx = p.shape
    norm = math.sqrt(np.sum(rhs * rhs))
    if norm == 0.0:
        p[:] = 0.0
        return 0, 0.0
    cx = 1.0 / (dgx * dgx)
    cy = 1.0 / (dgy * dgy)
    res = 1.0
    it = 0
    while it < max_iter:
        for j in range(ngy):
            for i in range(ngx):
                s, diag = _stencil(p, j, i, cx, cy, px, py)
                p[j, i] += omega * ((s - rhs[j, i]) / diag - p[j, i])
        it += 1
        if it % 4 == 0 or it == max_iter:
            r = laplacian(p, dgx, dgy, px, py) - rhs
            res = math.sqrt(np.sum(r * r)) / norm
            if res < tol:
                break
    p -= p.mean()
    return it, res


def sor_omega(ngx, ngy):
    """Optimal over-relaxation for the five-point Laplacian on an n x n grid."""
    n = max(ngx, ngy)
    return 2.0 / (1.0 + math.sin(math.pi / n))


@numba.njit(cache=True)
def face_divergence(ug, vg, dgx, dgy, px, py):
    """Cell flux balance of the node velocities averaged onto faces (wall faces carry 0)."""
    ngy, ngx = ug.shape
    fx, fy = node_to_faces(ug, vg, px, py)
    div = np.empty((ngy, ngx))
    for j in range(ngy):
        for i in range(ngx):
            div[j, i] = (fx[j, i + 1] - fx[j, i]) / dgx + (fy[j + 1, i] - fy[j, i]) / dgy
    return div


@numba.njit(cache=True)
def _faces(a, b, cl, cr, dx, dy, px, py):
    """(cl q_left + cr q_right) / d on every face: of the cell field a on the x-faces
    fx[j, k] (k = 0..ngx) and of b on the y-faces fy[k, i]; zero on wall faces, wrapped
    on periodic ones."""
    ngy, ngx = a.shape
    fx = np.zeros((ngy, ngx + 1))
    fy = np.zeros((ngy + 1, ngx))
    for j in range(ngy):
        for k in range(ngx + 1):
            if 0 < k < ngx:
                fx[j, k] = (cl * a[j, k - 1] + cr * a[j, k]) / dx
            elif px:
                fx[j, k] = (cl * a[j, ngx - 1] + cr * a[j, 0]) / dx
    for k in range(ngy + 1):
        for i in range(ngx):
            if 0 < k < ngy:
                fy[k, i] = (cl * b[k - 1, i] + cr * b[k, i]) / dy
            elif py:
                fy[k, i] = (cl * b[ngy - 1, i] + cr * b[0, i]) / dy
    return fx, fy


@numba.njit(cache=True)
def node_to_faces(ug, vg, px, py):
    """Face-normal velocities, the average of the two cells: x-faces fx[j, k], y-faces fy[k, i]."""
    return _faces(ug, vg, 0.5, 0.5, 1.0, 1.0, px, py)


@numba.njit(cache=True)
def face_gradient(p, dgx, dgy, px, py):
    """Pressure gradient on the faces (zero on wall faces: Neumann)."""
    return _faces(p, p, -1.0, 1.0, dgx, dgy, px, py)


@numba.njit(cache=True, inline="always")
def _lerp_index(s, n, periodic):
    """Cell index and weight for linear interpolation between samples at 0..n-1 (unit
    spacing); outside the samples the end value is held (walls) or wrapped (periodic)."""
    k = math.floor(s)
    t = s - k
    if periodic:
        return k % n, (k + 1) % n, t
    if k < 0:
        return 0, 0, 0.0
    if k >= n - 1:
        return n - 1, n - 1, 0.0
    return k, k + 1, t


@numba.njit(cache=True)
def bilinear(field, samples, pos, n, out, col):
    """Bilinear interpolation of samples field[j, i] at (x0 + i dgx, y0 + j dgy) to pos[:n],
    into out[:n, col]; samples = (x0, y0, dgx, dgy, nx, ny, px, py): i < nx, j < ny distinct
    samples (a periodic duplicate end column is not counted), px, py the periodic axes."""
    x0, y0, dgx, dgy, nx, ny, px, py = samples
    for a in range(n):
        i0, i1, tx = _lerp_index((pos[a, 0] - x0) / dgx, nx, px)
        j0, j1, ty = _lerp_index((pos[a, 1] - y0) / dgy, ny, py)
        out[a, col] = ((1 - ty) * ((1 - tx) * field[j0, i0] + tx * field[j0, i1])
                       + ty * ((1 - tx) * field[j1, i0] + tx * field[j1, i1]))


@numba.njit(cache=True, parallel=True)
def grid_sums(nodes, ngx, ngy, pos, cells, lo_y, rc, weight, values, h, moments):
    """``pairs.kernel_sums`` at the grid nodes (nodes[j ngx + i] = node (j, i)) without
    a node list: s0[q] = sum_b weight_b W_qb and s[q, c] = sum_b weight_b values[b, c] W_qb;
    with ``moments`` (a constant) also the kernel-gradient moments
    g[q] = sum_b weight_b F_qb ((r_qb . values_b), x_qb, y_qb), r_qb = r_q - r_b, of which
    ``node_divergence`` takes the SPH divergence (else g has no rows).

    The particles come by row of cells (``cells``: ``cells.row_members`` with rc, rows from
    lo_y, built when the particles last moved less than (rc - 2h)/2 from where they are): a
    node row takes the members of its cell row and the SUB rows on each side (those within
    rc), one contiguous run, and each particle adds to the nodes of that row within 2h of
    it. A node thus sums its particles row by row of cells, each row in index order: for
    fluid sorted by cell (and zero weight elsewhere) the order of a gather over a node list
    built from the same sort, so the sums are those of ``kernel_sums`` to the last bit.
    Rows in parallel: each node is written by one thread (results independent of the
    thread count).
    """
    numba.literally(moments)
    rows, members = cells.start, cells.members
    nc = values.shape[1]
    if nc > 2:
        raise ValueError("grid_sums: at most 2 value columns")
    nq = ngx * ngy
    s0 = np.zeros(nq)
    s = np.zeros((nq, nc))
    g = np.zeros((nq if moments else 0, 3))
    reach = 2.0 * h
    ncy = rows.shape[0] - 1
    x0 = nodes[0, 0]
    idg = 1.0 / (nodes[1, 0] - x0) if ngx > 1 else 1.0
    for r in numba.prange(ngy):
        yq = nodes[r * ngx, 1]
        cy = cell_row(yq, lo_y, rc, ncy)
        for k in range(rows[max(cy - SUB, 0)], rows[min(cy + SUB + 1, ncy)]):
            j = members[k]
            dy = yq - pos[j, 1]
            if abs(dy) >= reach or weight[j] == 0.0:
                continue
            # the nodes of this row strictly inside the support (those on its edge add 0)
            xj = pos[j, 0]
            half = math.sqrt(reach * reach - dy * dy)
            i0 = max(int(math.ceil((xj - half - x0) * idg)), 0)
            i1 = min(int(math.floor((xj + half - x0) * idg)), ngx - 1)
            wj = weight[j]
            u = values[j, 0] if nc > 0 else 0.0
            v = values[j, 1] if nc > 1 else 0.0
            for i in range(i0, i1 + 1):
                q = r * ngx + i
                dx = nodes[q, 0] - xj
                r_qj = math.sqrt(dx * dx + dy * dy)
                wq = wj * w(r_qj, h)
                s0[q] += wq
                if nc > 0:
                    s[q, 0] += wq * u
                if nc > 1:
                    s[q, 1] += wq * v
                if moments:
                    fq = wj * grad_factor(r_qj, h)
                    g[q, 0] += fq * (dx * u + dy * v)
                    g[q, 1] += fq * dx
                    g[q, 2] += fq * dy
    return s0, s, g


@numba.njit(cache=True)
def node_divergence(s0, s, g):
    """div u at the nodes from the sums of ``grid_sums`` (weight m/rho, values u, with
    moments): the paper's difference form (3.8), sum_b V_b (u_b - u_q) . grad_q W_qb, with
    the node velocity u_q the Shepard interpolation (2.8) s/s0 (exact for a uniform
    field)."""
    return g[:, 0] - (s[:, 0] * g[:, 1] + s[:, 1] * g[:, 2]) / s0
