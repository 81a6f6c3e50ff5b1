"""The wall treatments beyond the ghost images: Monaghan's (1994) Lennard-Jones wall force
(``pairs.add_wall_force``) and the switch of the safety net (``wall_reflect``)."""
import numpy as np
import pytest
from scipy.optimize import brentq

from sphstudy.core.pairs import add_wall_force

LO, HI = np.zeros(2), np.ones(2)
WALLS = np.array([True, True, True, True])


def _force(x, y, d=1.0, r0=0.05, walls=WALLS):
    acc = np.zeros((1, 2))
    add_wall_force(acc, np.array([[x, y]]), 1, LO, HI, walls, d, r0)
    return acc[0]


def test_the_wall_force_is_the_lennard_jones_form_along_the_inward_normal():
    """D/r ((r0/r)^12 - (r0/r)^4) pointing away from each wall within r0, none beyond r0,
    none through an open side, and the two walls of a corner add."""
    r0, d = 0.05, 2.0
    r = 0.04
    q = r0 / r
    f = d / r * (q ** 12 - q ** 4)
    np.testing.assert_allclose(_force(r, 0.5, d, r0), [f, 0.0], rtol=1e-12)
    np.testing.assert_allclose(_force(1 - r, 0.5, d, r0), [-f, 0.0], rtol=1e-12)
    np.testing.assert_allclose(_force(0.5, 1 - r, d, r0), [0.0, -f], rtol=1e-12)
    np.testing.assert_allclose(_force(r, r, d, r0), [f, f], rtol=1e-12)
    assert not _force(0.5, r0, d, r0).any() and not _force(0.5, 0.5, d, r0).any()
    assert not _force(0.5, -0.01, d, r0).any()          # past the wall: the net's case
    open_x = np.array([False, False, True, True])
    assert not _force(r, 0.5, d, r0, open_x).any()


def test_a_particle_driven_at_the_wall_stops_where_the_force_potential_takes_its_energy():
    """A particle entering the reach r0 at speed v turns back at the distance where the
    force's potential, D ((q^12 - 1)/12 - (q^4 - 1)/4) with q = r0/r, equals v^2/2,
    and leaves with the speed it came in at (a conservative force)."""
    r0, d, v = 0.025, 1.0, 0.46
    pos, vel = np.array([[0.5, r0]]), np.array([[0.0, -v]])
    dt = 1e-6
    acc = np.zeros((1, 2))
    nearest = r0
    for _ in range(200000):                               # leapfrog (KDK)
        acc[:] = 0.0
        add_wall_force(acc, pos, 1, LO, HI, WALLS, d, r0)
        vel += 0.5 * dt * acc
        pos += dt * vel
        acc[:] = 0.0
        add_wall_force(acc, pos, 1, LO, HI, WALLS, d, r0)
        vel += 0.5 * dt * acc
        nearest = min(nearest, pos[0, 1])
        if pos[0, 1] >= r0 and vel[0, 1] > 0:
            break
    q = brentq(lambda q: d * ((q ** 12 - 1) / 12 - (q ** 4 - 1) / 4) - 0.5 * v * v, 1, 10)
    assert nearest == pytest.approx(r0 / q, rel=1e-4)
    assert vel[0, 1] == pytest.approx(v, rel=1e-4)


@pytest.mark.parametrize("method", ["wcsph", "isph"])
def test_the_wall_options_are_off_in_paper_mode_and_act_when_on(method):
    """Paper mode has no wall force; with it on, a cavity run differs. With the net off, a
    run the net never acted on is bitwise the default run."""
    from sphstudy.runner.simulate import run
    base = dict(scene="cavity", method=method, n=100, t_end=0.2, n_samples=2)
    a = run(**base)
    b = run(**base, wall_reflect=False)
    c = run(**base, wall_force=1.0)
    assert a.attrs["wall_reflections"] == 0 and a.attrs["wall_reflected_particles"] == 0
    np.testing.assert_array_equal(a["u"], b["u"])
    assert not np.array_equal(a["u"], c["u"])
