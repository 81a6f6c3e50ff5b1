"""Whole-field measures (flows/field.py): the stream-function solve on a manufactured field,
the extremum refinement, the energy quadrature, and the same measures of a known field set
on the particle lattice and SPH-interpolated (diagnostics.cavity_grid)."""
import numpy as np
import pytest

from sphstudy.flows import diagnostics, field

A = 0.1


def _vortex(cells):
    """psi = -A sin^2(pi x) sin^2(pi y) (psi = 0 and d psi/dn = 0 on the walls), its
    velocity u = d psi/dy, v = -d psi/dx and vorticity omega = -lap psi, on the nodes."""
    g = field.nodes(cells)
    x, y = np.meshgrid(g, g)
    sx, sy = np.sin(np.pi * x), np.sin(np.pi * y)
    psi = -A * sx ** 2 * sy ** 2
    u = -A * np.pi * sx ** 2 * np.sin(2 * np.pi * y)
    v = A * np.pi * np.sin(2 * np.pi * x) * sy ** 2
    lap = -A * 2 * np.pi ** 2 * (np.cos(2 * np.pi * x) * sy ** 2
                                 + sx ** 2 * np.cos(2 * np.pi * y))
    return psi, u, v, -lap, 1.0 / cells


def test_stream_function_of_a_manufactured_field_converges_at_second_order():
    """lap psi = -omega solved with psi = 0 on the walls: from the exact vorticity, and from
    the vorticity of the node velocity (the path of a particle run), the error falls 4x per
    halving of d."""
    errs, errs_uv = [], []
    for cells in (32, 64, 128):
        psi, u, v, omega, d = _vortex(cells)
        errs.append(np.abs(field.stream_function(omega, d) - psi).max())
        errs_uv.append(np.abs(field.stream_function(field.vorticity(u, v, d), d)
                              - psi).max())
    assert errs[-1] < 3e-4 * A            # 2.0e-4 A measured
    for e in (errs, errs_uv):
        assert 3.6 < e[0] / e[1] < 4.4 and 3.6 < e[1] / e[2] < 4.4


def test_measures_of_the_manufactured_vortex():
    """Centre (0.5, 0.5) by symmetry, psi_min = -A and omega there = -4 pi^2 A to the
    grid's second order, the energy 3 pi^2 A^2 / 16 (the trapezoidal rule is exact for
    these trigonometric products), and no corner eddy (psi < 0 everywhere inside)."""
    _, u, v, _, d = _vortex(128)
    m = field.measures(u, v, d)
    assert tuple(m) == field.MEASURES
    assert abs(m["vortex_x"] - 0.5) < 1e-12 and abs(m["vortex_y"] - 0.5) < 1e-12
    assert m["psi_min"] == pytest.approx(-A, rel=5e-4)       # 2.0e-4 measured
    assert m["vortex_omega"] == pytest.approx(-4 * np.pi ** 2 * A, rel=1e-3)
    assert m["field_kinetic_energy"] == pytest.approx(3 * np.pi ** 2 * A ** 2 / 16,
                                                      rel=1e-12)
    assert all(np.isnan(m[k]) for k in field.MEASURES if k.startswith("eddy"))


def test_extremum_is_exact_for_a_paraboloid_off_the_nodes():
    """The separable quadratic refinement finds a paraboloid's vertex between nodes, and its
    value; a box restricts the search (a corner eddy)."""
    cells = 64
    g = field.nodes(cells)
    x, y = np.meshgrid(g, g)
    f = 2e-3 - (x - 0.8631) ** 2 - 3 * (y - 0.1117) ** 2
    ex, ey, ev = field.extremum(f, 1.0 / cells, field.EDDIES["eddy_br"], sign=+1)
    assert (ex, ey, ev) == pytest.approx((0.8631, 0.1117, 2e-3), abs=1e-12)
    assert np.isnan(field.extremum(f, 1.0 / cells, (0.3, 0.31, 0.3, 0.31))[0])


def test_subsample_and_field_error():
    """A 512-cell grid's nodes on the 128-cell measuring grid are every fourth; a grid that
    is no multiple is refused; the field-wide error of a field against itself is 0, and of
    a uniform offset (du, dv) the offset's length."""
    f = np.add.outer(np.arange(513.0), 1000 * np.arange(513.0))
    s = field.subsample(f, 128)
    assert s.shape == (129, 129) and s[1, 1] == f[4, 4] and s[-1, -1] == f[-1, -1]
    with pytest.raises(ValueError, match="multiple"):
        field.subsample(np.zeros((101, 101)), 128)
    _, u, v, _, _ = _vortex(64)
    assert field.field_error(u, v, u, v) == 0.0
    assert field.field_error(u + 3e-3, v - 4e-3, u, v) == pytest.approx(5e-3, rel=1e-12)


def test_whole_field_measures_of_an_exact_field_on_the_particle_lattice():
    """The vortex above set on the N = 1600 particles and SPH-interpolated on the measuring
    grid (the lid at rest, ghosts with their no-slip images): centre (0.5, 0.5) by
    symmetry; psi_min and the energy short of -A and 3 pi^2 A^2 / 16 by the kernel's
    smoothing of the field (h = 2 dx = 0.05 against a vortex of size 1: 1.5 % and 2 %
    measured), which the bounds hold."""
    from dataclasses import replace
    from sphstudy.runner.loop import Simulation
    from sphstudy.runner.params import resolve
    sc, side, prm = resolve("cavity", "wcsph", 1600, {})
    sc = replace(sc, walls={side: (0.0, 0.0) for side in sc.walls})   # the lid at rest
    sim = Simulation(sc, "wcsph", side, prm)
    x, y = sim.fluid.pos[:, 0], sim.fluid.pos[:, 1]
    sim.fluid.vel[:, 0] = -A * np.pi * np.sin(np.pi * x) ** 2 * np.sin(2 * np.pi * y)
    sim.fluid.vel[:, 1] = A * np.pi * np.sin(2 * np.pi * x) * np.sin(np.pi * y) ** 2
    sim.refresh_ghosts()
    u, v, p = diagnostics.cavity_grid(sim)
    assert u.shape == (field.FIELD_CELLS + 1,) * 2 and np.all(p == 0.0)
    m = field.measures(u, v, 1.0 / field.FIELD_CELLS)
    assert abs(m["vortex_x"] - 0.5) < 1e-9 and abs(m["vortex_y"] - 0.5) < 1e-9
    assert -A < m["psi_min"] < -0.97 * A
    exact = 3 * np.pi ** 2 * A ** 2 / 16
    assert 0.96 * exact < m["field_kinetic_energy"] < exact
    # the particles' own sum m |u|^2 / 2: exact (the lattice sums the sines' products exactly)
    assert diagnostics.kinetic_energy(sim) == pytest.approx(exact, rel=1e-12)
    _, ue, ve, _, _ = _vortex(field.FIELD_CELLS)
    assert field.field_error(u, v, ue, ve) < 0.02 * A * np.pi


def test_mls_is_exact_for_a_quadratic_where_shepard_smooths():
    """Quadratic MLS (``diagnostics.mls_interpolate``) of a quadratic field on the particles
    returns it exactly at points whose support lies in the fluid; the Shepard sum (2.8)
    misses its curvature there by O(h^2)."""
    from sphstudy.runner.loop import Simulation
    from sphstudy.runner.params import resolve
    sc, side, prm = resolve("cavity", "isph", 400, {"h_factor": 1.5})
    sim = Simulation(sc, "isph", side, prm)

    def quad(x, y):
        return 0.3 + x - 2 * y + x ** 2 - x * y + 0.5 * y ** 2

    everyone = sim.lists.all
    vals = np.column_stack([quad(everyone.pos[:, 0], everyone.pos[:, 1]),
                            np.ones(len(everyone.pos))])
    g = np.linspace(0.2, 0.8, 7)
    pts = np.column_stack([np.repeat(g, 7), np.tile(g, 7)])
    exact = quad(pts[:, 0], pts[:, 1])
    mls = diagnostics.mls_interpolate(sim, pts, vals)
    assert np.abs(mls[:, 0] - exact).max() < 1e-12 and np.abs(mls[:, 1] - 1).max() < 1e-12
    s0, s = diagnostics._sums(sim, pts, everyone.m / everyone.rho, vals)
    assert np.abs(s[:, 0] / s0 - exact).max() > 1e-4
    # a point beyond every particle (a diverged run's): NaN, the others unchanged
    far = diagnostics.mls_interpolate(sim, np.vstack([pts[:1], [[5.0, 5.0]]]), vals)
    assert np.isnan(far[1]).all() and abs(far[0, 0] - exact[0]) < 1e-12
