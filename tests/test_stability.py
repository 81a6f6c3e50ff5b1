"""The WCSPH time-step limit: the linear lattice analysis (lattice.acoustic_dt_limit)
against the scheme itself, on a quiescent box with a density perturbation."""
import numpy as np
import pytest

import sphstudy
from sphstudy.core.lattice import acoustic_dt_limit


def test_acoustic_limit_of_default_kernel_is_above_the_cfl_rule():
    # the CFL rule dt = 0.25 h / (c + U) at h = 2 dx is c dt/dx < 0.5: ~7x inside the limit
    limit = acoustic_dt_limit(2.0)
    assert 3.0 < limit < 4.0
    assert acoustic_dt_limit(1.5) < limit          # smaller h: stiffer pair sums


@pytest.mark.parametrize("factor, stable", [(0.8, True), (1.25, False)])
def test_cavity_at_rest_is_stable_below_the_limit_and_not_above(factor, stable):
    n_side, c_factor = 16, 10.0
    dx = 1.0 / n_side
    dt = factor * acoustic_dt_limit(2.0) * dx / c_factor
    # Re huge: no viscous damping to hide an acoustic instability; the lid drives motion
    ds = sphstudy.run("cavity", "wcsph", n_side ** 2, dt=dt, t_end=400 * dt, n_samples=4,
                      Re=1e9, threads=1)
    assert (ds.attrs["status"] == "completed") == stable, ds.attrs["status"]
    if stable:
        assert np.isfinite(ds["density_rms"].values).all()


@pytest.mark.parametrize("viscous", ["cleary", "morris"])
@pytest.mark.parametrize("factor, stable", [(0.9, True), (1.15, False)])
def test_viscous_limit_of_the_lattice_analysis_holds_for_kdk(viscous, factor, stable):
    """lattice.viscous_rate_max gives the largest decay rate lambda of each viscous operator;
    KDK's lagged mid-step predictor is stable for lambda dt < 1. The Couette at Re = 1 is
    all viscosity: at 0.9 of that step it completes, at 1.15 it blows up."""
    from sphstudy.core.pairs import CLEARY, MORRIS
    from sphstudy.core.lattice import viscous_rate_max
    lam = viscous_rate_max(CLEARY if viscous == "cleary" else MORRIS, 2.0, 0.01)
    ds = sphstudy.run("couette", "wcsph", 400, dt_mode="cfl", visc_cfl=factor / lam,
                      viscous=viscous, integrator="kdk", n_samples=4, threads=1)
    assert ds.attrs["integrator"] == "kdk"
    assert (ds.attrs["status"] == "completed") == stable, ds.attrs["status"]
