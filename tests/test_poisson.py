"""Grid Poisson solvers against manufactured solutions; projection properties."""
import math

import numpy as np
import pytest

from sphstudy.methods.poisson import (
    _matmul, eigenbasis, face_divergence, face_gradient, laplacian, node_to_faces,
    second_difference, solve_sor, solve_spectral, sor_omega, spectral_setup)


@pytest.mark.parametrize("n", [2, 3, 8, 31, 120])
@pytest.mark.parametrize("periodic", [False, True])
def test_closed_form_basis_diagonalises_the_second_difference(n, periodic):
    """The DCT-II / real Fourier basis of the spectral solver is orthonormal and turns the
    1-D operator into diag(lam), to round-off; the one zero eigenvalue is the constant."""
    lam, q = eigenbasis(n, 0.05, periodic)
    a = second_difference(n, 0.05, periodic)
    assert np.abs(q.T @ q - np.eye(n)).max() < 1e-13
    assert np.abs(q.T @ a @ q - np.diag(lam)).max() < 1e-13 * np.abs(lam).max()
    assert np.sum(np.abs(lam) < 1e-9 * np.abs(lam).max()) == 1
    assert np.allclose(q[:, np.argmin(np.abs(lam))] ** 2, 1.0 / n)


def test_fixed_order_matmul_is_the_product():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(7, 5)), rng.normal(size=(5, 9))
    assert np.allclose(_matmul(a, b), a @ b, rtol=1e-14, atol=1e-14)
    assert np.allclose(_matmul(a.T.copy().T, b), a @ b, rtol=1e-14, atol=1e-14)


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


def _isph_at_rest(scene, n):
    """An ISPH simulation of ``scene`` on its initial lattice, lists built."""
    from sphstudy.runner.params import resolve
    from sphstudy.runner.loop import Simulation
    sc, side, prm = resolve(scene, "isph", n, {})
    sim = Simulation(sc, "isph", side, prm)
    sim.dt = sim.time_step()
    sim.skin = sim.verlet_skin(sim.dt)
    sim.method.prime(sim)
    return sim


def _grid_pressure(sim, ustar, sph_divergence):
    """The grid pressure of (4.7) that ``isph.project`` finds for velocities ustar."""
    from sphstudy.methods import isph
    from sphstudy.core.lists import refresh
    fl, st = sim.fluid, sim.method_state
    refresh(fl.pos, ustar, fl.rho, fl.p, sim.n, sim.lists, sim.domain)
    grid = st.grid._replace(solver=isph.SPECTRAL)
    opts = isph.ISPH().options(sim)._replace(sph_divergence=sph_divergence, density_relax=0.0)
    isph.project(sim.lists, sim.n, st.cells, grid, sim.domain, sim.physics,
                 2 * sim.h + sim.skin, sim.dt, opts)
    return grid.pg


@pytest.mark.parametrize("sph_divergence", [True, False])
def test_projection_sees_the_fluid_across_a_periodic_edge(sph_divergence):
    """A divergence-free u* (stream function sin(2 pi x) sin^2(pi y): periodic in x, no
    flux through the walls) on the Couette particles: the grid pressure that the
    projection (4.7) finds for it is interpolation error only, and the nodes next to the
    periodic edge take the fluid on the far side through its periodic copies, so their
    correction is no larger than in the interior (from the fluid alone: 3x larger)."""
    sim = _isph_at_rest("couette", 1600)
    x, y = sim.fluid.pos[:, 0], sim.fluid.pos[:, 1]
    ustar = np.column_stack([math.pi * np.sin(2 * math.pi * x) * np.sin(2 * math.pi * y),
                             -2 * math.pi * np.cos(2 * math.pi * x) * np.sin(math.pi * y) ** 2])
    pg = _grid_pressure(sim, ustar, sph_divergence)
    dgx = sim.method_state.grid.dgx
    corr = np.abs(np.diff(pg, axis=1)) * sim.dt / (sim.rho0 * dgx)   # |dt/rho dp/dx|
    edge = max(corr[:, :2].max(), corr[:, -2:].max())
    assert edge <= corr[:, 5:-5].max() < 0.01 * np.abs(ustar).max()


def test_sph_divergence_is_exact_to_the_walls():
    """isph_divergence = sph, (3.8) at the nodes with the ghosts: for u* = (sin pi x,
    sin pi y) in the cavity (normal velocity odd and tangential even about every wall, as
    the kinematic images carry it) the source of (4.7), read back as the grid Laplacian of
    the pressure, is pi (cos pi x + cos pi y) within 1 % at every node, the wall-adjacent
    ones included (measured 0.4 % at N = 1600; the face balance of fluid-only Shepard node
    velocities, isph_divergence = grid: 9 %, at the walls)."""
    sim = _isph_at_rest("cavity", 1600)
    x, y = sim.fluid.pos[:, 0], sim.fluid.pos[:, 1]
    ustar = np.column_stack([np.sin(math.pi * x), np.sin(math.pi * y)])
    pg = _grid_pressure(sim, ustar, True)
    grid = sim.method_state.grid
    div = laplacian(pg, grid.dgx, grid.dgy, False, False) * sim.dt / sim.rho0
    xq, yq = (grid.nodes[:, c].reshape(grid.ngy, grid.ngx) for c in (0, 1))
    exact = math.pi * (np.cos(math.pi * xq) + np.cos(math.pi * yq))
    exact -= exact.mean()          # (4.7) is solved for the source less its mean
    assert np.abs(div - exact).max() < 0.01 * np.abs(exact).max()
