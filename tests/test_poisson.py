"""Grid Poisson solvers against manufactured solutions; projection properties."""
import math

import numpy as np
import pytest

from sphstudy.poisson import (face_divergence, face_gradient, laplacian, node_to_faces,
                              solve_sor, solve_spectral, sor_omega, spectral_setup)


def manufactured(n, periodic_x):
    """p = cos(pi x) cos(pi y) (Neumann on both axes) or cos(2 pi x) cos(pi y)
    (periodic in x); returns grid, exact p (mean removed) and rhs = lap p."""
    d = 1.0 / n
    c = (np.arange(n) + 0.5) * d
    x, y = np.meshgrid(c, c)
    kx = 2 * math.pi if periodic_x else math.pi
    p = np.cos(kx * x) * np.cos(math.pi * y)
    rhs = -(kx ** 2 + math.pi ** 2) * p
    return d, p - p.mean(), rhs


@pytest.mark.parametrize("periodic_x", [False, True])
@pytest.mark.parametrize("solver", ["spectral", "sor"])
def test_second_order_convergence(periodic_x, solver):
    errs = []
    for n in (16, 32, 64):
        d, exact, rhs = manufactured(n, periodic_x)
        per = np.array([periodic_x, False])
        if solver == "spectral":
            p = solve_spectral(rhs - rhs.mean(), *spectral_setup(n, n, d, d, per))
        else:
            p = np.zeros((n, n))
            it, res = solve_sor(p, rhs - rhs.mean(), d, d, periodic_x, False,
                                sor_omega(n, n), 1e-11, 100000)
            assert res < 1e-11
        assert abs(p.mean()) < 1e-10                  # the pressure level is pinned
        errs.append(np.max(np.abs(p - exact)))
    order = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert min(order) > 1.9, (errs, order)


def test_projected_face_velocity_is_divergence_free():
    rng = np.random.default_rng(1)
    n = 20
    d = 1.0 / n
    ug, vg = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    for px in (False, True):
        per = np.array([px, False])
        div = face_divergence(ug, vg, d, d, px, False)
        rhs = div - div.mean()
        p = solve_spectral(rhs, *spectral_setup(n, n, d, d, per))
        assert np.allclose(laplacian(p, d, d, px, False), rhs, atol=1e-9)
        fx, fy = node_to_faces(ug, vg, px, False)
        gx, gy = face_gradient(p, d, d, px, False)
        fx, fy = fx - gx, fy - gy
        corrected = (fx[:, 1:] - fx[:, :-1]) / d + (fy[1:] - fy[:-1]) / d
        assert np.max(np.abs(corrected)) < 1e-9 * np.max(np.abs(div))
        assert abs(div.mean()) < 1e-12            # compatible: wall faces carry no flux
