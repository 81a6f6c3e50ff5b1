"""Kernel identities: normalisation (2.4), first moment, gradient antisymmetry."""
import math

import numpy as np
import pytest

from sphstudy.core.kernel import grad_factor, w


def lattice(h_factor, shift=(0.0, 0.0), reach=8):
    k = np.arange(-reach, reach + 1, dtype=float)
    x, y = (a.ravel() for a in np.meshgrid(k + shift[0], k + shift[1]))
    return x, y


# measured lattice errors shrink fast with h/dx: (normalisation, first moment) bounds
LATTICE_TOL = {1.3: (0.011, 5e-3), 2.0: (1.3e-3, 2e-4), 2.5: (5e-4, 6e-5)}


@pytest.mark.parametrize("h_factor", sorted(LATTICE_TOL))
@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.3, 0.7), (0.5, 0.5)])
def test_normalisation_and_first_moment_on_lattice(h_factor, shift):
    """sum_b W(r - r_b) dx^2 = 1 (2.4) and sum_b W (r - r_b) = 0, at and between sites."""
    x, y = lattice(h_factor, shift)
    wv = np.array([w(math.hypot(a, b), h_factor) for a, b in zip(x, y)])
    tol_norm, tol_moment = LATTICE_TOL[h_factor]
    assert abs(wv.sum() - 1.0) < tol_norm
    assert abs(np.sum(wv * x)) < tol_moment and abs(np.sum(wv * y)) < tol_moment


def test_continuum_normalisation():
    h = 0.7
    r = np.linspace(0.0, 2 * h, 200001)
    integral = np.trapezoid([w(s, h) * 2 * math.pi * s for s in r], r)
    assert abs(integral - 1.0) < 1e-8


def test_gradient_matches_finite_difference_and_vanishes_at_support():
    h = 1.1
    for r in (0.1, 0.5, 1.3, 2.1):
        eps = 1e-6
        dwdr = (w(r + eps, h) - w(r - eps, h)) / (2 * eps)
        assert abs(grad_factor(r, h) * r - dwdr) < 1e-7
    # No antisymmetry check here: grad_a W_ab = F(|r_ab|) r_ab is odd in r_ab by
    # construction (comparing it with F(|-r|)(-r) is a tautology). Pair antisymmetry of
    # the assembled forces is tested by
    # tests/test_properties.py::test_pair_forces_conserve_linear_momentum_in_periodic_box.
    assert w(2 * h, h) == 0.0 and grad_factor(2 * h, h) == 0.0
