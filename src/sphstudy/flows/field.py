"""Whole-field measures of a cavity state on a regular grid: the kinetic energy, the stream
function, the primary vortex and the two lower corner eddies.

One set of functions for every source of a velocity field, so the particle runs and the
finite-difference reference are measured alike:

- a particle run's velocity is SPH-interpolated on the FIELD_CELLS^2 grid
  (``diagnostics.cavity_grid``); the finite-difference reference samples its own grid at
  the same nodes (FIELD_CELLS divides its cell counts);
- the walls are set to their own velocity (``impose_walls``);
- the vorticity is the central difference omega = dv/dx - du/dy (one-sided at the walls,
  ``vorticity``), and the stream function the solution of lap psi = -omega with psi = 0
  on the walls (``stream_function``: the 5-point Laplacian inverted exactly by the type-I
  sine transform), not an integral of u, which depends on its path where the field is not
  exactly solenoidal;
- ``measures`` locates the extrema of psi (refined by a quadratic through the node and its
  neighbours in x and in y) and integrates the energy by the trapezoidal rule.

Arrays are indexed [j, i]: y = j d, x = i d, d = L / cells. Non-dimensional: L = U = 1.
"""
import numpy as np
import scipy.fft

FIELD_CELLS = 128     # the measuring grid: 129^2 nodes, spacing L / 128

# the lower corner eddies' search boxes (x0, x1, y0, y1): psi > 0 there is the eddy's
# counter-rotation (the primary vortex, clockwise under a lid moving in +x, has psi < 0)
EDDIES = {"eddy_br": (0.6, 1.0, 0.0, 0.4), "eddy_bl": (0.0, 0.4, 0.0, 0.4)}
# what ``measures`` returns, in order
MEASURES = ("field_kinetic_energy", "psi_min", "vortex_x", "vortex_y", "vortex_omega") + \
    tuple(f"{e}_{q}" for e in EDDIES for q in ("x", "y", "psi"))


def nodes(cells=FIELD_CELLS, L=1.0):
    """The grid's node coordinates along one side, wall to wall."""
    return np.linspace(0.0, L, cells + 1)


def impose_walls(u, v, lid=1.0):
    """u, v with their wall values: at rest on three walls, u = lid on y = L (the lid's two
    corners at lid / 2, as the finite-difference grid has them). In place, and returned."""
    u[0, :] = u[:, 0] = u[:, -1] = 0.0
    u[-1, :] = lid
    u[-1, 0] = u[-1, -1] = 0.5 * lid
    v[0, :] = v[-1, :] = v[:, 0] = v[:, -1] = 0.0
    return u, v


def vorticity(u, v, d):
    """omega = dv/dx - du/dy by second-order differences (central inside, one-sided on the
    walls)."""
    return np.gradient(v, d, axis=1) - np.gradient(u, d, axis=0)


def laplacian_eigenvalues(m, d):
    """The eigenvalues of the 5-point Laplacian on the interior nodes of an m-cell grid of
    spacing d with zero values on the walls (its eigenvectors: the type-I sine modes), [j, i]."""
    k = np.arange(1, m)
    lam = (2.0 * np.cos(np.pi * k / m) - 2.0) / d ** 2
    return lam[:, None] + lam[None, :]


def stream_function(omega, d, eig=None):
    """psi of lap psi = -omega at the interior nodes, psi = 0 on the walls: the 5-point
    Laplacian, inverted exactly by the type-I discrete sine transform (second order in d).
    ``eig``: its ``laplacian_eigenvalues``, where a caller solving often keeps them."""
    if eig is None:
        eig = laplacian_eigenvalues(omega.shape[0] - 1, d)
    psi = np.zeros_like(omega, dtype=float)
    rhs = scipy.fft.dstn(-omega[1:-1, 1:-1], type=1)
    psi[1:-1, 1:-1] = scipy.fft.idstn(rhs / eig, type=1)
    return psi


def kinetic_energy(u, v, d):
    """E = 1/2 int |u|^2 dA by the trapezoidal rule (rho0 = 1)."""
    w = np.ones(u.shape[0])
    w[0] = w[-1] = 0.5
    return float(0.5 * np.sum(np.outer(w, w) * (u ** 2 + v ** 2)) * d ** 2)


def _vertex(fm, f0, fp):
    """The offset, in node spacings, of the extremum of the parabola through three values."""
    c = fm - 2.0 * f0 + fp
    return 0.0 if c == 0 else float(np.clip(0.5 * (fm - fp) / c, -0.5, 0.5))


def extremum(f, d, box=(0.0, 1.0, 0.0, 1.0), sign=-1):
    """(x, y, value) of the interior minimum (sign -1) or maximum (+1) of the node field f
    within box (x0, x1, y0, y1), refined by the separable quadratic through the node and its
    neighbours; NaNs where the box holds no interior node."""
    g = np.arange(f.shape[0]) * d
    inside = ((g > 0) & (g < g[-1]))
    ix = np.flatnonzero(inside & (g >= box[0]) & (g <= box[1]))
    iy = np.flatnonzero(inside & (g >= box[2]) & (g <= box[3]))
    if not len(ix) or not len(iy):
        return np.nan, np.nan, np.nan
    sub = sign * f[np.ix_(iy, ix)]
    jj, ii = np.unravel_index(np.argmax(sub), sub.shape)
    j, i = iy[jj], ix[ii]
    ox = _vertex(f[j, i - 1], f[j, i], f[j, i + 1])
    oy = _vertex(f[j - 1, i], f[j, i], f[j + 1, i])
    value = f[j, i] - 0.25 * (f[j, i - 1] - f[j, i + 1]) * ox \
        - 0.25 * (f[j - 1, i] - f[j + 1, i]) * oy
    return g[i] + ox * d, g[j] + oy * d, float(value)


def bilinear(f, d, x, y):
    """f at (x, y) by bilinear interpolation of the node field."""
    m = f.shape[0] - 1
    i = min(max(int(x / d), 0), m - 1)
    j = min(max(int(y / d), 0), m - 1)
    s, t = x / d - i, y / d - j
    return float((1 - s) * (1 - t) * f[j, i] + s * (1 - t) * f[j, i + 1]
                 + (1 - s) * t * f[j + 1, i] + s * t * f[j + 1, i + 1])


def measures(u, v, d, psi=None, omega=None):
    """The whole-field measures of the node velocity (u, v) (walls imposed): the kinetic
    energy (``field_kinetic_energy``), the stream-function minimum and the primary-vortex
    centre (``psi_min``, ``vortex_x``, ``vortex_y``), the vorticity there
    (``vortex_omega``), and the bottom-right and bottom-left corner eddies (``eddy_br_x``,
    ``eddy_br_y``, ``eddy_br_psi``, the same for ``eddy_bl``; NaN where psi has no positive
    value in the corner's box, an eddy the field does not resolve). psi and omega are
    computed from (u, v) unless given (the finite-difference reference has its own)."""
    if omega is None:
        omega = vorticity(u, v, d)
    if psi is None:
        psi = stream_function(omega, d)
    out = {"field_kinetic_energy": kinetic_energy(u, v, d)}
    x, y, out["psi_min"] = extremum(psi, d, sign=-1)
    out["vortex_x"], out["vortex_y"] = x, y
    out["vortex_omega"] = bilinear(omega, d, x, y) if np.isfinite(x) else np.nan
    for name, box in EDDIES.items():
        ex, ey, ev = extremum(psi, d, box, sign=+1)
        if not ev > 0:
            ex = ey = ev = np.nan
        out[f"{name}_x"], out[f"{name}_y"], out[f"{name}_psi"] = ex, ey, ev
    return {k: float(out[k]) for k in MEASURES}


def subsample(f, cells=FIELD_CELLS):
    """The nodes of f (on a grid of a multiple of ``cells``) that lie on the measuring grid."""
    m = f.shape[0] - 1
    if m % cells:
        raise ValueError(f"a grid of {m} cells holds no {cells}-cell grid: use a multiple")
    k = m // cells
    return f[::k, ::k]


def field_error(u, v, u_ref, v_ref):
    """The rms of |u - u_ref| over the interior nodes of two fields on the same grid: the
    field-wide velocity error (``field_u_rms`` in the summary)."""
    du = u[1:-1, 1:-1] - u_ref[1:-1, 1:-1]
    dv = v[1:-1, 1:-1] - v_ref[1:-1, 1:-1]
    return float(np.sqrt(np.mean(du ** 2 + dv ** 2)))
