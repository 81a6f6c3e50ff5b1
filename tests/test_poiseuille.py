"""Start-up Poiseuille flow (not in the paper): the body-force path of both methods against
the exact series of Morris, Fox & Zhu (1997), and what the paper's viscous operator makes of
a flow whose steady state depends on nu."""
import numpy as np
import pytest

import sphstudy
from sphstudy.core.pairs import CLEARY
from sphstudy.core.lattice import lattice_laplacian
from sphstudy.flows.scenes import POISEUILLE, poiseuille_exact

CONSISTENT = {"viscous": "morris", "viscous_normalise": True}


def test_series_solves_the_start_up_problem():
    """u = 0 at t = 0 inside, u = 0 on the walls, the parabola f y (L - y) / (2 nu) at late
    times, and u_t = nu u_yy + f in between (finite differences of the series)."""
    f, nu = 3.0, 0.7
    y = np.linspace(0.05, 0.95, 19)
    assert np.max(np.abs(poiseuille_exact(y, 0.0, f=f, nu=nu))) < 1e-9
    assert np.allclose(poiseuille_exact(np.array([0.0, 1.0]), 0.1, f=f, nu=nu), 0.0,
                       atol=1e-12)
    assert np.allclose(poiseuille_exact(y, 10.0, f=f, nu=nu), 0.5 * f / nu * y * (1 - y),
                       atol=1e-12)
    t, dt, dy = 0.05, 1e-6, 1e-4
    u_t = (poiseuille_exact(y, t + dt, f=f, nu=nu)
           - poiseuille_exact(y, t - dt, f=f, nu=nu)) / (2 * dt)
    u_yy = (poiseuille_exact(y + dy, t, f=f, nu=nu) - 2 * poiseuille_exact(y, t, f=f, nu=nu)
            + poiseuille_exact(y - dy, t, f=f, nu=nu)) / dy ** 2
    assert np.max(np.abs(u_t - nu * u_yy - f)) < 1e-4 * f


def test_scene_force_scales_with_nu():
    """The force keeps the steady centreline speed at U = 1 whatever Re."""
    for re in (1.0, 10.0):
        sim_nu = 1.0 / re
        fx, fy = POISEUILLE.force(sim_nu)
        assert fy == 0.0
        steady = poiseuille_exact(np.array([0.5]), 50.0 * re, f=fx, nu=sim_nu)[0]
        assert steady == pytest.approx(1.0)


@pytest.mark.parametrize("method, opts", [("wcsph", {"integrator": "kdk"}),
                                          ("wcsph", {"integrator": "ab3", "dt": 3e-4}),
                                          ("isph", {})])
def test_body_force_drives_the_exact_flow(method, opts):
    """With the consistent viscous operator the force-driven start-up matches the series to
    1e-2 at N = 400 at every output (measured 7.9e-3), for both WCSPH integrators and ISPH;
    the particles stay in the channel."""
    ds = sphstudy.run("poiseuille", method, 400, **CONSISTENT, **opts)
    assert ds.attrs["status"] == "completed"
    err = np.abs(ds["ux"] - ds["ux_exact"]).max("y_bin").values
    assert np.all(err <= 1e-2), (method, opts, err)
    assert ds["y"].min() > 0 and ds["y"].max() < 1
    assert ds.attrs["wall_reflections"] == 0


def test_body_force_error_converges_with_n():
    """N = 400 -> 1600 (dx halved): the max error at t_end falls by at least 2x (measured
    7.9e-3 -> 1.9e-3)."""
    err = [float(np.abs(ds["ux"] - ds["ux_exact"]).max("y_bin")[-1])
           for ds in (sphstudy.run("poiseuille", "wcsph", n, t_out=[0.5], **CONSISTENT)
                      for n in (400, 1600))]
    assert err[1] < 0.5 * err[0], err


@pytest.mark.slow
def test_paper_operator_overshoots_the_steady_flow_at_every_n():
    """The paper's (3.13) at h = 2 dx is ~5 % weak on the lattice (2 / lattice_laplacian =
    1.055), so the nearly steady flow (t = 1) runs a few percent too fast, and no finer
    lattice removes it (h/dx is fixed): measured centreline excess 4.6 % / 4.4 % at
    N = 400 / 1600."""
    predicted = 2.0 / lattice_laplacian(CLEARY, 2.0, 0.01) - 1.0
    excess = []
    for n in (400, 1600):
        ds = sphstudy.run("poiseuille", "wcsph", n, t_end=1.0, t_out=[1.0])
        assert ds.attrs["status"] == "completed"
        excess.append(float(ds["ux"].values[-1].max()) / float(ds["ux_exact"].values[-1].max()) - 1)
    assert all(0.5 * predicted < e < 1.2 * predicted for e in excess), (excess, predicted)
    assert abs(excess[1] - excess[0]) < 0.25 * predicted, excess
