"""WCSPH time integrators: the one-pass AB3 scheme against its own theory and against KDK."""
import numpy as np
import pytest

import sphstudy
from sphstudy.core.lattice import acoustic_dt_limit
from sphstudy.runner.params import ParameterError
from sphstudy.methods.wcsph import AB3_IMAG_LIMIT, AB3_REAL_LIMIT, ab_weights


@pytest.mark.parametrize("levels, degree", [(0, 0), (1, 1), (2, 2)])
def test_ab_weights_integrate_polynomials_exactly(levels, degree):
    """Variable-step Adams-Bashforth of order levels + 1 integrates rates that are
    polynomials of degree <= levels exactly over the next step, for any step sizes."""
    rng = np.random.default_rng(levels)
    for _ in range(20):
        dt, h1, h2 = rng.uniform(0.2, 2.0, 3)
        coef = rng.normal(size=degree + 1)
        rate = np.polynomial.Polynomial(coef)
        exact = rate.integ()(dt) - rate.integ()(0.0)
        c = ab_weights(levels, dt, h1, h2)
        got = c[0] * rate(0.0) + c[1] * rate(-h1) + c[2] * rate(-h1 - h2)
        assert got == pytest.approx(exact, rel=1e-12, abs=1e-12)
    # one degree more is not exact: the order is what it claims
    rate = np.polynomial.Polynomial([0.0] * (degree + 1) + [1.0])
    c = ab_weights(levels, 1.0, 1.0, 1.0)
    got = c[0] * rate(0.0) + c[1] * rate(-1.0) + c[2] * rate(-2.0)
    assert abs(got - (rate.integ()(1.0) - rate.integ()(0.0))) > 1e-3


def _ab3_growth(z):
    """Largest root modulus of constant-step AB3 for y' = (z/dt) y."""
    c0, c1, c2 = (w * z for w in ab_weights(2, 1.0, 1.0, 1.0))
    return np.abs(np.roots([1.0, -(1.0 + c0), -c1, -c2])).max()


@pytest.mark.parametrize("axis, limit", [(1j, AB3_IMAG_LIMIT), (-1.0, AB3_REAL_LIMIT)])
def test_ab3_stability_limits(axis, limit):
    assert _ab3_growth(0.99 * limit * axis) < 1.0
    assert _ab3_growth(1.01 * limit * axis) > 1.0


@pytest.mark.parametrize("factor, stable", [(0.8, True), (1.3, False)])
def test_ab3_cavity_at_rest_is_stable_below_its_limit_and_not_above(factor, stable):
    """The lattice analysis (omega_max = c |G|_max) with AB3's imaginary-axis limit."""
    n_side, c_factor = 16, 10.0
    dx = 1.0 / n_side
    g_max = 2.0 / (acoustic_dt_limit(2.0) * dx)
    dt = factor * AB3_IMAG_LIMIT / ((c_factor + 1.0) * g_max)
    ds = sphstudy.run("cavity", "wcsph", n_side ** 2, dt=dt, t_end=600 * dt, n_samples=4,
                      Re=1e9, threads=1, integrator="ab3")
    assert (ds.attrs["status"] == "completed") == stable, ds.attrs["status"]


@pytest.mark.slow
def test_ab3_and_kdk_agree_on_the_paper_cavity():
    """At the paper's dt both integrators are far inside their limits and of order >= 2, so
    they must give the same flow (t = 1, N = 400; measured: Ghia errors equal to 1e-7)."""
    runs = {k: sphstudy.run("cavity", "wcsph", 400, t_end=1.0, n_samples=4, threads=1,
                            integrator=k) for k in ("kdk", "ab3")}
    a, b = runs["kdk"], runs["ab3"]
    assert a.attrs["integrator"] == "kdk" and b.attrs["integrator"] == "ab3"
    for key in ("ghia_u_rms", "ghia_v_rms"):
        assert a.attrs[key] == pytest.approx(b.attrs[key], abs=1e-5)
    du = np.abs(a["u_vertical"].values[-1] - b["u_vertical"].values[-1]).max()
    assert du < 1e-4
    for key in ("density_mean", "density_rms"):
        assert abs(b[key].values[-1] - a[key].values[-1]) < 1e-6


def test_auto_takes_ab3_only_inside_its_margin():
    cav = sphstudy.run("cavity", "wcsph", 64, t_end=50 * 3.25e-5, n_samples=1, threads=1)
    assert cav.attrs["integrator"] == "ab3"            # paper dt: 30x inside
    cou = sphstudy.run("couette", "wcsph", 64, t_end=1e-3, n_samples=1, threads=1)
    assert cou.attrs["integrator"] == "kdk"            # CFL dt at the viscous limit
    summ = sphstudy.run("cavity", "wcsph", 64, t_end=50 * 3.25e-5, n_samples=1, threads=1,
                        density="summation")
    assert summ.attrs["integrator"] == "kdk"
    with pytest.raises(ParameterError, match="integrator"):
        sphstudy.run("cavity", "wcsph", 64, integrator="ab3", density="summation")
