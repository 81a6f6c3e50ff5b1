"""Linear analyses of the pair sums on the infinite square lattice (dx = 1, unit mass and
density): what the operators of ``pairs.py`` do at fixed h/dx, and the time steps they
allow. Plain numpy, each value computed once per process (``functools.lru_cache``: a run
asks for its integrator more than once, the stability map for every point).

* ``lattice_laplacian``: the viscous operator's consistency deficit (``viscous_normalise``);
* ``acoustic_dt_limit``: the sound-wave limit of WCSPH (``integrator: auto``, the stability
  map);
* ``viscous_rate_max``: the fastest decay rate of the viscous operator (the viscous time-step
  limits).
"""
import math
from functools import lru_cache

import numpy as np

from .pairs import CLEARY
from .kernel import grad_factor


def _neighbours(h_factor):
    """Lattice offsets (x, y) of the partners of the particle at the origin, r^2 and
    F(r) = W'(r)/r, over a square covering the support 2h (at least 8 spacings: the same
    sums to the last bit as before the reach followed h)."""
    reach = max(8, math.ceil(2.0 * h_factor))
    k = np.arange(-reach, reach + 1, dtype=float)
    x, y = (a.ravel() for a in np.meshgrid(k, k))
    keep = (x != 0) | (y != 0)
    x, y = x[keep], y[keep]
    r2 = x * x + y * y
    return x, y, r2, np.array([grad_factor(math.sqrt(s), h_factor) for s in r2])


def _phases(x, y, n_k):
    """k.r_b of every partner (rows) for the Fourier modes k in [0, pi]^2 on an n_k x n_k
    grid: one (partners, n_k) array per k_x."""
    ky = np.linspace(0.0, math.pi, n_k)
    for kx in np.linspace(0.0, math.pi, n_k):
        yield kx * x[:, None] + ky[None, :] * y[:, None]


@lru_cache
def lattice_laplacian(viscous_form, h_factor, eta2_factor):
    """The viscous operator applied to the divergence-free field u = (y^2, 0) at a particle
    of the lattice; the exact value is 2.

    Its ratio to 2 is the operator's fixed-h/dx consistency deficit (eta^2 included).
    """
    h = h_factor
    x, y, r2, fr = _neighbours(h_factor)
    # a at the origin, b at (x, y): r_ab = -(x, y), u_ab = (-y^2, 0); unit mass and density
    uab = -y * y
    if viscous_form == CLEARY:
        return float(np.sum(16.0 * 0.5 * uab * x * x / (r2 + eta2_factor * h * h) * fr))
    return float(np.sum(2.0 * uab * fr * r2 / (r2 + eta2_factor * h * h)))


@lru_cache
def acoustic_dt_limit(h_factor, n_k=61):
    """Largest stable c dt / dx of the linearised WCSPH scheme on the square lattice.

    Sound waves exp(i k.x) see the pair-sum gradient (3.12) and divergence (3.8) through
    the symbol G(k) = sum_b V_b F(r_b) r_b sin(k.r_b), so omega(k) = c |G(k)|; velocity
    Verlet is stable for omega dt < 2, i.e. c dt / dx < 2 / max_k |G(k)| dx.
    """
    x, y, _, fr = _neighbours(h_factor)
    g = 0.0
    for phase in _phases(x, y, n_k):
        s = np.sin(phase)
        g = max(g, float(np.max(np.hypot((fr * x) @ s, (fr * y) @ s))))
    return 2.0 / g


@lru_cache
def viscous_rate_max(viscous_form, h_factor, eta2_factor, n_k=61):
    """The largest decay rate lambda of the viscous operator over the lattice's Fourier
    modes u = e exp(i k.x), in units of nu / h^2: an explicit step is stable for
    lambda dt below its scheme's bound (~1 for the mid-step predictor of KDK and ISPH,
    6/11 for AB3).

    (3.13) acts along r_ab: its symbol is the 2 x 2 matrix
    8 sum_b |F_b| (1 - cos k.r_b) r_b r_b^T / (r_b^2 + eta^2), whose largest eigenvalue
    includes a stiff grad-div part; Morris's is the scalar
    2 sum_b |F_b| r_b^2 (1 - cos k.r_b) / (r_b^2 + eta^2). At h = 2 dx, eta^2 = 0.01 h^2:
    16.7 and 6.6.
    """
    x, y, r2, fr = _neighbours(h_factor)
    weight = -fr / (r2 + eta2_factor * h_factor ** 2)      # |F| / (r^2 + eta^2)
    best = 0.0
    for phase in _phases(x, y, n_k):
        c = 1.0 - np.cos(phase)
        if viscous_form == CLEARY:
            wc = 8.0 * weight[:, None] * c
            axx, axy, ayy = (x * x) @ wc, (x * y) @ wc, (y * y) @ wc
            lam = 0.5 * (axx + ayy) + np.sqrt(0.25 * (axx - ayy) ** 2 + axy ** 2)
        else:
            lam = (2.0 * weight * r2) @ c
        best = max(best, float(np.max(lam)))
    return best * h_factor ** 2
