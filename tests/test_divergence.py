"""The velocity divergence every run records (``divergence_rms``, ``divergence_max``): the
fast sum against a brute-force one over all pairs, and its exact values for linear fields on
the lattice."""
import numpy as np
import pytest

from sphstudy.flows.diagnostics import divergence_stats, velocity_divergence
from sphstudy.runner.loop import Simulation
from sphstudy.runner.params import resolve

from reference_sums import grad_factor


def _sim(n=400, method="wcsph", scene="cavity"):
    sc, side, prm = resolve(scene, method, n, {})
    return Simulation(sc, method, side, prm)


def _brute_force(sim):
    """sum_b V_b (u_b - u_a) . grad_a W_ab over every particle b (fluid and ghosts), with
    the plain kernel gradient of the reference sums, no neighbour list."""
    every = sim.lists.all
    pos, vel, vol = every.pos, every.vk, every.m / every.rho
    r = pos[:sim.n, None, :] - pos[None, :, :]
    f = grad_factor(np.sqrt(np.sum(r * r, axis=2)), sim.h)
    du = vel[None, :, :] - vel[:sim.n, None, :]
    return np.sum(vol[None, :] * f * np.sum(du * r, axis=2), axis=1)


def _set_velocity(sim, u):
    sim.fluid.vel[:] = u(sim.fluid.pos)
    sim.refresh_ghosts()


def test_fast_divergence_is_the_brute_force_sum():
    sim = _sim()
    rng = np.random.default_rng(4)
    pos = sim.fluid.pos + rng.uniform(-0.2, 0.2, sim.fluid.pos.shape) * sim.dx
    sim.load_state(pos, rng.normal(size=pos.shape), rng.uniform(0.9, 1.1, sim.n))
    sim.refresh_ghosts()
    fast, slow = velocity_divergence(sim), _brute_force(sim)
    assert np.allclose(fast, slow, rtol=0, atol=1e-12 * np.abs(slow).max())
    rms, top = divergence_stats(sim)
    assert rms == pytest.approx(np.sqrt(np.mean(slow ** 2)), rel=1e-12)
    assert top == pytest.approx(np.abs(slow).max(), rel=1e-12)


@pytest.mark.parametrize("field,expected", [
    (lambda p: np.zeros_like(p), 0.0),                               # at rest
    (lambda p: np.column_stack([p[:, 0], -p[:, 1]]), 0.0),           # a straining flow
    (lambda p: np.column_stack([-p[:, 1], p[:, 0]]), 0.0),           # a rotation
    (lambda p: np.column_stack([p[:, 0], p[:, 1]]), 2.0),            # an expansion
])
def test_divergence_of_linear_fields_in_the_interior(field, expected):
    """Away from the walls (beyond the kernel's reach 2h) the lattice is complete and
    symmetric: a divergence-free linear field has SPH divergence 0 to round-off, and the
    expansion (x, y) has -sum_b V_b F(r_ab) r_ab^2 over the lattice's offsets, 2 to the
    lattice sum's consistency (computed here from the offsets: 1.9984 at h = 2 dx)."""
    sim = _sim(1600)
    _set_velocity(sim, field)
    d = velocity_divergence(sim)
    x, y = sim.fluid.pos[:, 0], sim.fluid.pos[:, 1]
    inner = (np.minimum.reduce([x, y, 1 - x, 1 - y]) > 2 * sim.h + sim.dx)
    assert inner.sum() > 400
    k = np.arange(-8, 9) * sim.dx
    r2 = (k[:, None] ** 2 + k[None, :] ** 2).ravel()
    f = grad_factor(np.sqrt(r2), sim.h)
    lattice = -np.sum(sim.dx ** 2 * f * r2)                    # V_b = m / rho0 = dx^2
    assert abs(lattice - 2.0) < 2e-3
    exact = expected * lattice / 2.0
    assert np.abs(d[inner] - exact).max() < 1e-12
    if expected == 0 and field(np.ones((1, 2))).any():
        assert np.abs(d[~inner]).max() > 1e-3      # the walls' images do not follow the field


def test_every_run_file_records_the_divergence():
    import sphstudy
    for method in ("wcsph", "isph"):
        ds = sphstudy.run("cavity", method, 100, t_end=0.2, n_samples=4, threads=1)
        for name in ("divergence_rms", "divergence_max"):
            var = ds[name]
            assert var.dims == ("t_sample",) and var.attrs["units"] == "1"
            assert var.attrs["long_name"].endswith("in units of U/L")
        assert ds["divergence_rms"].values[0] == 0.0                  # at rest
        assert (ds["divergence_max"].values >= ds["divergence_rms"].values).all()
        assert ds["divergence_rms"].values[-1] > 0
        if method == "isph":           # and the grid's, at the Poisson grid cells
            assert ds["grid_divergence_rms"].values[0] == 0.0
            assert ds["grid_divergence_rms"].values[-1] > 0
            assert ds["grid_divergence_max"].attrs["long_name"].endswith("in units of U/L")


def test_grid_divergence_of_smooth_fields():
    """ISPH's grid divergence (``isph.grid_divergence``, recorded as grid_divergence_*) of
    u = (sin pi x, 0) is pi cos pi x at the cell centres, to the Shepard smoothing over h
    away from the walls; of the divergence-free (sin pi x cos pi y, -cos pi x sin pi y),
    tangential at every wall, it is zero to the same order."""
    from sphstudy.methods.isph import grid_divergence
    sim = _sim(1600, "isph")
    sim.method.prime(sim)
    st = sim.method_state
    g = st.grid

    def div_of(u):
        _set_velocity(sim, u)
        return grid_divergence(sim.lists, sim.n, st.cells, g, sim.domain, sim.physics,
                               2.0 * sim.h + sim.skin)

    d = div_of(lambda p: np.column_stack([np.sin(np.pi * p[:, 0]), 0 * p[:, 0]]))
    x = g.nodes[:, 0].reshape(g.ngy, g.ngx)
    y = g.nodes[:, 1].reshape(g.ngy, g.ngx)
    inner = np.minimum.reduce([x, y, 1 - x, 1 - y]) > 2 * sim.h
    exact = np.pi * np.cos(np.pi * x)
    err = np.abs(d - exact)[inner].max() / np.pi
    assert err < 0.01
    free = div_of(lambda p: np.column_stack([
        np.sin(np.pi * p[:, 0]) * np.cos(np.pi * p[:, 1]),
        -np.cos(np.pi * p[:, 0]) * np.sin(np.pi * p[:, 1])]))
    assert np.abs(free[inner]).max() / np.pi < 1e-3
    assert np.sqrt(np.mean(free ** 2)) < 0.1 * np.sqrt(np.mean(d ** 2))
