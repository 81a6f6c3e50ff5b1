"""Couette flow (6.1): exact series, and both methods against it at N = 400."""
import numpy as np
import pytest

import sphstudy
from sphstudy.flows.scenes import couette_exact

# the Couette bounds of the solver-core issue
BOUNDS = {0.02: 1e-2, 0.05: 1e-2, 0.25: 2e-3}


def test_series_initial_and_steady_limits():
    y = np.linspace(0.05, 0.95, 19)
    assert np.allclose(couette_exact(y, 0.0), 0.0)
    assert np.max(np.abs(couette_exact(y, 1e-5))) < 1e-6     # still at rest inside
    assert np.allclose(couette_exact(y, 5.0), y, atol=1e-12)  # linear steady profile
    assert couette_exact(np.array([1.0]), 0.1)[0] == pytest.approx(1.0)
    # off the unit case (as the Poiseuille test does): nu, L and w all enter. Boundary
    # values, limits, and u_t = nu u_yy by finite differences of the series at interior
    # points (measured residual 1.9e-7 against max|u_t| = 7.1; an exponent without / L^2,
    # without nu, or sin(k pi y) without / L gives 5.4, 2.2, 20)
    w, nu, L = 1.5, 0.7, 2.0
    u = lambda y, t: couette_exact(y, t, w=w, L=L, nu=nu)   # noqa: E731
    y = np.linspace(0.1, 1.9, 19)
    assert np.max(np.abs(u(y, 1e-5))) < 1e-6
    assert np.allclose(u(y, 40.0), w * y / L, atol=1e-12)
    for t in (0.05, 0.3):
        assert np.allclose(u(np.array([0.0, L]), t), [0.0, w], atol=1e-12)
    t, dt, dy = 0.05, 1e-6, 1e-4
    u_t = (u(y, t + dt) - u(y, t - dt)) / (2 * dt)
    u_yy = (u(y + dy, t) - 2 * u(y, t) + u(y - dy, t)) / dy ** 2
    assert np.max(np.abs(u_t)) > 1.0                          # not yet steady at t
    assert np.max(np.abs(u_t - nu * u_yy)) < 1e-4 * w


@pytest.mark.parametrize("method", ["wcsph", "isph"])
def test_couette_n400_within_bounds(method):
    """Velocity bounds at N = 400 with the consistent viscous operator. At N = 400 the
    start-up boundary layer (sqrt(nu t) = 0.14 at t = 0.02) is resolved only with
    h = 1.5 dx: at h = 2 dx (h = 0.1) WCSPH measures 1.18e-2 at t = 0.02 (dt-converged).
    From N = 1600 on, the default h = 2 dx meets every bound."""
    ds = sphstudy.run("couette", method, 400, viscous="morris", viscous_normalise=True,
                      h_factor=1.5)
    assert ds.attrs["status"] == "completed"
    err = np.abs(ds["ux"] - ds["ux_exact"]).max("y_bin")
    for t, bound in BOUNDS.items():
        assert float(err.sel(t_out=t)) <= bound, (method, t, float(err.sel(t_out=t)))
    # no particle left the channel, mass is the particles' fixed masses
    assert ds["y"].min() > 0 and ds["y"].max() < 1
    assert ds.attrs["wall_reflections"] == 0


@pytest.mark.parametrize("method", ["wcsph", "isph"])
def test_couette_density_rms_paper_defaults(method):
    """Node density RMS (5.3) at t = 0.25 below 1e-3 with the paper's scheme (h = 2 dx)."""
    ds = sphstudy.run("couette", method, 400)
    assert ds.attrs["status"] == "completed"
    assert ds["density_rms"].values[-1] <= 1e-3
    assert abs(ds["density_mean"].values[-1] - 1.0) < 2e-3
    assert np.all(np.isfinite(ds["u"])) and ds["y"].min() > 0 and ds["y"].max() < 1


def test_paper_operator_has_the_fixed_h_deficit():
    """(3.13) on the lattice at h = 2dx is a few percent low: measurable, not hidden."""
    from sphstudy.core.pairs import CLEARY, MORRIS
    from sphstudy.core.lattice import lattice_laplacian
    assert 1.85 < lattice_laplacian(CLEARY, 2.0, 0.01) < 1.95
    assert abs(lattice_laplacian(MORRIS, 2.0, 0.0) - 2.0) < 0.005
