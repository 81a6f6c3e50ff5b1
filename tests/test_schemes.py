"""The schemes beyond the paper's two (EDAC, TVF, ISPH with the particle Poisson solver,
IISPH) and the scene without walls that tells
them apart (the Taylor-Green vortex): exact solution, rest, conservation, decay."""
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reference_sums
import sphstudy
from sphstudy.core.ghosts import Domain
from sphstudy.core.lists import rebuild
from sphstudy.core.pairs import summation_density
from sphstudy.methods import iisph, tvf
from sphstudy.runner.loop import Walls
from sphstudy.flows.diagnostics import taylor_green_metrics, taylor_green_pressure_noise
from sphstudy.flows.scenes import CAVITY, SCENES, TAYLOR_GREEN, taylor_green_exact


def test_taylor_green_field_solves_navier_stokes():
    """The scene's exact field: divergence-free, and u_t + (u . grad) u = -grad p / rho0 +
    nu lap u at random points, by central differences (step 1e-5: error ~1e-9)."""
    rng = np.random.default_rng(5)
    pts = rng.random((50, 2))
    nu, t, e = 0.01, 0.3, 1e-5

    def field(p, tt=t):
        return taylor_green_exact(p, tt, nu, rho0=1.0)

    vel, _ = field(pts)
    grad_u, grad_p, lap = np.zeros((50, 2, 2)), np.zeros((50, 2)), np.zeros((50, 2))
    for ax in range(2):
        d = np.zeros(2)
        d[ax] = e
        (vp, pp), (vm, pm) = field(pts + d), field(pts - d)
        grad_u[:, :, ax] = (vp - vm) / (2 * e)
        grad_p[:, ax] = (pp - pm) / (2 * e)
        lap += (vp - 2 * vel + vm) / e ** 2
    div = grad_u[:, 0, 0] + grad_u[:, 1, 1]
    u_t = (field(pts, t + e)[0] - field(pts, t - e)[0]) / (2 * e)
    residual = u_t + np.einsum("nij,nj->ni", grad_u, vel) + grad_p - nu * lap
    assert np.max(np.abs(div)) < 1e-8
    assert np.max(np.abs(residual)) < 1e-4


def test_taylor_green_pressure_error_splits_into_mode_and_rest():
    """tg_p_mode and tg_l1_p_rest: a pressure 1.3 times the exact one plus a constant has
    mode error 0.3 and no rest; noise orthogonal to the mode leaves the amplitude and is
    all rest, found by wavenumber where it is; the exact field scores zero on every
    error."""
    n = 40
    g = (np.arange(n) + 0.5) / n
    pos = np.column_stack([a.ravel() for a in np.meshgrid(g, g)])
    t, nu = 0.7, 0.01
    vel, p = taylor_green_exact(pos, t, nu)
    exact = taylor_green_metrics(pos, vel, p, t, nu)
    assert max(abs(exact[k]) for k in ("tg_l1_u", "tg_l1_p", "tg_p_mode",
                                         "tg_l1_p_rest")) < 1e-12
    scaled = taylor_green_metrics(pos, vel, 1.3 * p + 4.0, t, nu)
    assert scaled["tg_p_mode"] == pytest.approx(0.3, abs=1e-12)
    assert scaled["tg_l1_p_rest"] < 1e-12
    assert scaled["tg_l1_p"] == pytest.approx(0.3 * np.mean(np.abs(p - p.mean()))
                                              / np.max(np.abs(p)), rel=1e-12)
    noise = 1e-3 * np.sin(2 * np.pi * pos[:, 0])        # orthogonal to cos 4 pi x + cos 4 pi y
    noisy = taylor_green_metrics(pos, vel, p + noise, t, nu)
    assert abs(noisy["tg_p_mode"]) < 1e-12
    assert noisy["tg_l1_p_rest"] == pytest.approx(np.mean(np.abs(noise)) / np.max(np.abs(p)),
                                                  rel=1e-9)
    # the noise by wavenumber: a sine of wavenumber 1 (10) has rms coefficient
    # amplitude / sqrt 2 in the box's longest modes (the shorter ones), none in the other
    rms = 1e-3 / np.sqrt(2) / np.max(np.abs(p))
    assert max(taylor_green_pressure_noise(pos, p, t, nu)) < 1e-12
    low, high = taylor_green_pressure_noise(pos, p + noise, t, nu)
    assert low == pytest.approx(rms, rel=1e-9) and high < 1e-12 * rms
    low, high = taylor_green_pressure_noise(pos, p + 1e-3 * np.sin(20 * np.pi * pos[:, 1]), t, nu)
    assert high == pytest.approx(rms, rel=1e-9) and low < 1e-12 * rms


def _rest_scene(monkeypatch, walled):
    """A scene at rest on the lattice: the Taylor-Green box, or the cavity with its lid
    stopped."""
    base = replace(CAVITY, walls={s: (0.0, 0.0) for s in ("left", "right", "bottom", "top")}) \
        if walled else replace(TAYLOR_GREEN, initial=None)
    monkeypatch.setitem(SCENES, "rest", replace(base, name="rest", profile=None, summary=None,
                                                series=None, paper_dt={}))


@pytest.mark.parametrize("walled", [False, True])
def test_edac_leaves_a_uniform_state_at_rest_unchanged(monkeypatch, walled):
    """At rest with p = 0 on the lattice every term of EDAC is an exact zero, in a periodic
    box and between resting ghost walls (the pressure diffusion included)."""
    _rest_scene(monkeypatch, walled)
    ds = sphstudy.run("rest", "edac", 400, t_end=0.05, t_out="0.05", n_samples=2)
    lattice, _ = SCENES["rest"].lattice(20)
    assert ds.attrs["n_steps"] > 20
    assert np.all(ds["u"].values == 0) and np.all(ds["v"].values == 0)
    assert np.all(ds["p"].values == 0)
    assert np.array_equal(np.column_stack([ds["x"].values, ds["y"].values]), lattice)


@pytest.mark.parametrize("params", [{}, {"shifting": 2.0}, {"background_pressure": 0.5},
                                    {"iisph_solver": "cg"}])
@pytest.mark.parametrize("walled", [False, True])
def test_iisph_leaves_a_uniform_state_at_rest(monkeypatch, walled, params):
    """At rest on the lattice (ghost images completing it at walls) the summation density
    is rho_rest everywhere: no pressure, no motion beyond round-off; with shifting, the
    concentration gradient of the complete lattice is zero too; a background pressure
    moves no particle of the lattice either, and the pressure recorded is the solved one
    less it."""
    _rest_scene(monkeypatch, walled)
    ds = sphstudy.run("rest", "iisph", 400, t_end=0.5, t_out="0.5", n_samples=2, **params)
    lattice, _ = SCENES["rest"].lattice(20)
    assert ds.attrs["n_steps"] > 10
    assert np.max(np.hypot(ds["u"].values, ds["v"].values)) < 1e-10
    xy = np.column_stack([ds["x"].values, ds["y"].values])
    assert np.max(np.abs(xy - lattice)) < 1e-12
    assert np.max(np.abs(ds["p"].values)) < 1e-9


@pytest.mark.parametrize("solver", ["jacobi", "cg"])
def test_iisph_reaches_its_density_tolerance(solver):
    """After each step's iterations the mean |rho / rho_rest - 1| (less its mean, which
    no pressure moves in a closed box) is below iisph_tol, a tenth of the paper's 0.1 %,
    with no step at the cap, in the cavity at Re = 100 from rest through its start-up, by
    relaxed Jacobi and by conjugate gradients (the error of the solved pressure, not the
    recurrence's), the latter in fewer iterations."""
    tol = 1e-4
    ds = sphstudy.run("cavity", "iisph", 900, Re=100, t_end=1.0, n_samples=20,
                      iisph_tol=tol, iisph_max_iter=1000, iisph_solver=solver)
    assert ds.attrs["iisph_cap_hits"] == 0
    err, its = ds["iisph_density_error"].values[1:], ds["iisph_iterations"].values[1:]
    assert np.all(err < tol) and np.all(its >= 2), (err.max(), its)
    assert ds.attrs["iisph_iterations_mean"] > 2        # it did iterate
    # measured: Jacobi 80, CG 38 iterations a step on average
    assert (ds.attrs["iisph_iterations_mean"] < 60) == (solver == "cg")


@pytest.mark.parametrize("walled", [False, True])
@pytest.mark.parametrize("method,params", [("tvf", {}), ("edac", {"edac_tvf": True})])
def test_tvf_leaves_a_uniform_state_at_rest(monkeypatch, walled, method, params):
    """At rest on the lattice TVF's summation density is uniform (the lattice's kernel sum,
    not rho0: TVF's pressure is uniform but not zero, EDAC's stays zero), and every sum
    cancels by the lattice's symmetry, ghost images completing it at walls: the particles
    stay put to round-off."""
    _rest_scene(monkeypatch, walled)
    ds = sphstudy.run("rest", method, 400, t_end=0.05, t_out="0.05", n_samples=2, **params)
    lattice, _ = SCENES["rest"].lattice(20)
    assert ds.attrs["n_steps"] > 20
    assert np.max(np.hypot(ds["u"].values, ds["v"].values)) < 1e-10
    xy = np.column_stack([ds["x"].values, ds["y"].values])
    assert np.max(np.abs(xy - lattice)) < 1e-12
    assert np.ptp(ds["p"].values) < 1e-10
    assert (ds["p"].values[0] != 0.0) == (method == "tvf")


@pytest.mark.parametrize("method,params", [
    ("edac", {"integrator": "kdk"}), ("edac", {"integrator": "ab3"}), ("tvf", {}),
    ("iisph", {}), ("iisph", {"shifting": 2}), ("iisph", {"background_pressure": 0.2}),
    ("wcsph", {"xsph": 0.5})])
def test_conserves_momentum_in_a_periodic_box(method, params):
    """Each pair's pressure, viscous and continuity terms are equal and opposite
    (TVF's background pressure moves positions only); periodic images are copies: the
    total momentum of a disordered Taylor-Green state (lattice jittered by 0.2 dx) stays
    where it was to round-off, EDAC with both integrators, TVF, IISPH (with a background
    pressure too: a uniform p in the symmetric gradient) and WCSPH with XSPH (shifting and
    XSPH move positions only)."""
    ds = sphstudy.run("taylor_green", method, 400, t_end=0.2, t_out="0,0.2", n_samples=2,
                      jitter=0.2, seed=3, dt_mode="cfl", snapshots=True, **params)
    u, v = ds["u_out"].values, ds["v_out"].values        # (t = 0, 0.2) x particle
    scale = np.sum(np.hypot(u[-1], v[-1]))
    for name, c in (("u", u), ("v", v)):
        change = abs(c[-1].sum() - c[0].sum())
        assert change < 1e-12 * scale, (name, change / scale)
    assert np.max(np.abs(u[-1] - u[0])) > 1e-3          # it did move


@pytest.mark.parametrize("method,params,t_end,bound", [
    # before the particles disorder (t < 0.15 at nx = 32): the viscous operator's decay
    ("edac", {}, 0.1, 0.05),
    ("wcsph", {}, 0.1, 0.05),
    # (ISPH decays too fast here from the first step: 14 % in paper mode, 10 % with the
    # grid's face gradients; docs/schemes.md)
    ("isph", {"isph_gradient": "grid", "viscous": "morris", "viscous_normalise": True},
     0.1, 0.06),
    # to t = 1, through the disorder that grows at the stagnation points from t ~ 0.15
    # (docs/schemes.md): with shifting and the consistent viscous operator
    ("edac", {"viscous": "morris", "viscous_normalise": True, "shifting": 2}, 1.0, 0.2),
    ("tvf", {}, 1.0, 0.08),
    ("edac", {"edac_tvf": True}, 1.0, 0.06),
    ("iisph", {}, 0.1, 0.05),
    ("isph", {"viscous": "morris", "viscous_normalise": True, "shifting": 2,
              "isph_gradient": "grid"}, 1.0, 0.1),
])
def test_taylor_green_decays_at_the_exact_rate(method, params, t_end, bound):
    """The kinetic energy of the Taylor-Green vortex at nx = 32 (h = 2 dx, the CFL dt)
    decays as e^(2bt), b = -8 pi^2 / Re: the slope of log E over the samples to t_end is 2b
    to within ``bound``; and the peer's metrics are recorded at every sample."""
    ds = sphstudy.run("taylor_green", method, 32 ** 2, dt_mode="cfl", t_end=t_end,
                      t_out=str(t_end), n_samples=20, **params)
    t, e = ds["t_sample"].values, ds["kinetic_energy"].values
    rate = np.polyfit(t, np.log(e), 1)[0] / 2
    b = -8 * math.pi ** 2 / 100
    assert ds.attrs["tg_decay_rate_exact"] == pytest.approx(b)
    assert abs(rate / b - 1) < bound, rate / b - 1
    for name in ("tg_u_max", "tg_l1_u", "tg_l1_p", "tg_linf"):
        assert ds[name].dims == ("t_sample",) and np.all(np.isfinite(ds[name].values))
    assert ds["tg_l1_u"].values[0] < 1e-12       # the exact field at t = 0


def test_edac_tvf_rides_through_the_lattice_rearrangement():
    """From the square lattice, edac_tvf's transport velocity rearranges the Taylor-Green
    vortex's particles (nx = 50: the summation density's rms deviation near 0.12 at
    t ~ 0.45, its largest beyond 0.2) and orders them again, as PySPH's EDAC does with the
    same kernel (docs/schemes.md). That density is a number density, not EDAC's state: the
    guard does not stop the run for it (it did, at t = 0.26), and u stays on the exact
    field; EDAC refuses the density bound."""
    from sphstudy.runner.params import ParameterError, resolve
    ds = sphstudy.run("taylor_green", "edac", 50 ** 2, t_end=0.7, t_out="0.7", n_samples=14,
                      edac_tvf=True)
    assert ds.attrs["status"] == "completed"
    rms = ds["density_rms"].values
    assert rms.max() > 0.08 and rms[-1] < 0.7 * rms.max(), rms
    assert ds["tg_l1_u"].values[-1] < 0.05
    with pytest.raises(ParameterError, match="rho_dev_max"):
        resolve("taylor_green", "edac", 2500, {"rho_dev_max": 0.5})


def _pps_lattice(n=900, **params):
    """A cavity run of isph_pps made but not started: the lattice, its ghosts, full lists."""
    from sphstudy.runner.loop import Simulation
    from sphstudy.runner.params import resolve
    sc, side, prm = resolve("cavity", "isph_pps", n, params)
    sim = Simulation(sc, "isph_pps", side, prm)
    sim.skin = 0.0
    sim.build_lists()
    return sim


@pytest.mark.parametrize("form", ["paper", "consistent"])
def test_pps_matrix_on_a_lattice(form):
    """The PPS Laplacian of p = x^2 + 2 y^2 + 3 x y (exact: 6) at the particles whose
    kernel support holds no ghost: exact to round-off with pps_laplacian = consistent; the
    paper's form (3.13) short of it by the lattice factor (the one viscous_normalise
    removes), the same at every such particle. Rows sum to zero (a constant is in the
    null space: Neumann walls)."""
    import scipy.sparse as sparse

    from sphstudy.core.lattice import lattice_laplacian
    from sphstudy.core.pairs import MORRIS
    from sphstudy.methods.isph_pps import poisson_matrix
    sim = _pps_lattice(pps_laplacian=form)
    n = sim.n
    data, cols, indptr, diag = poisson_matrix(sim.lists, n, sim.h, sim.eta2,
                                              sim.method_state.scale)
    mat = sparse.csr_matrix((data, cols, indptr), shape=(n, n))
    x, y = sim.fluid.pos[:, 0], sim.fluid.pos[:, 1]
    lap = -(mat @ (x * x + 2 * y * y + 3 * x * y))       # M = -L, rho = rho0 = 1
    reach = 2 * sim.h
    inner = (np.minimum(np.minimum(x, 1 - x), np.minimum(y, 1 - y)) > reach + 1e-9)
    assert inner.sum() > 50
    factor = lattice_laplacian(MORRIS, 2.0, 0.01) / 2 if form == "paper" else 1.0
    assert np.allclose(lap[inner], 6 * factor, rtol=1e-10, atol=0)
    if form == "paper":
        assert abs(factor - 1) > 1e-3              # not exact: the lattice factor
    assert np.max(np.abs(mat @ np.ones(n))) < 1e-9 * diag.max()
    assert np.array_equal(mat.diagonal(), diag)      # no ghost of a in row a


def test_pps_projection_solves_its_equation_and_removes_the_divergence():
    """One projection of a divergent u* = (0.1 sin(pi x), 0) on the cavity lattice: the
    solve meets its tolerance (relative residual of M p = -div u* / dt), and the SPH
    divergence of the corrected velocity is under 1 % of u*'s (the projection is
    approximate: the divergence of the SPH gradient is not the matrix's Laplacian)."""
    from sphstudy.core.lists import refresh
    from sphstudy.core.pairs import divergence_sums
    from sphstudy.methods.isph_pps import _correct, poisson_matrix, solve_pressure
    sim = _pps_lattice()
    n, fl, dt = sim.n, sim.fluid, 1e-3
    ustar = np.column_stack([0.1 * np.sin(np.pi * fl.pos[:, 0]), np.zeros(n)])

    def divergence(vel):
        refresh(fl.pos, vel, fl.rho, fl.p, n, sim.lists, sim.domain)
        a = sim.lists.all
        return divergence_sums(a.pos, a.vk, n, sim.lists.full.start, sim.lists.full.idx,
                               a.pos, a.vk, a.m / a.rho, sim.h)

    div0 = divergence(ustar)
    data, cols, indptr, diag = poisson_matrix(sim.lists, n, sim.h, sim.eta2, 1.0)
    p, iters, res = solve_pressure(data, cols, indptr, diag, -div0 / dt, np.zeros(n), 1e-8,
                                   10000)
    assert res <= 1e-8 and 0 < iters < 10000
    fl.p[:] = p
    pos0 = fl.pos.copy()
    st = sim.method_state
    _correct(fl, sim.lists, sim.domain, sim.physics, sim.walls, dt, ustar, st.corr, 0.0,
             st.shift, 0.0, sim.tally)
    fl.pos[:] = pos0                       # the divergence of u^(n+1) where it was made
    div1 = divergence(fl.vel)
    ratio = np.sqrt(np.mean(div1 ** 2) / np.mean(div0 ** 2))
    assert ratio < 0.01, ratio          # measured: 0.0044


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(30, 150), st.integers(0, 2**31 - 1), st.booleans(), st.booleans())
def test_scheme_loops_equal_plain_formulas(n, seed, walls, edac):
    """The schemes' pair loops (summation density and IISPH's diagonal: each pair once,
    both partners updated, a ghost's own sums dropped; TVF's two accelerations, gathered
    over each particle's full shell) give the sums of the plain formulas (numpy gather over
    full lists), between ghost walls (a moving lid) and in a periodic box, per-particle
    masses, TVF with and without EDAC's form (the mean-pressure subtraction and the
    pressure rate)."""
    rng = np.random.default_rng(seed)
    pos = 0.02 + 0.96 * rng.random((n, 2))
    vel = rng.normal(size=(n, 2))
    rho = 1 + 0.05 * rng.random(n)
    p = rng.normal(size=n)
    m = rng.uniform(0.5, 1.5, n) / n
    uhat = vel + 0.1 * rng.normal(size=(n, 2))
    h, nu, pb = 0.1, 0.1, 2.0
    domain = Domain(np.zeros(2), np.ones(2), np.array([not walls, not walls]),
                    np.array([walls] * 4), np.array([[0, 0], [0, 0], [0, 0], [1.0, 0]]), 0)
    lists = rebuild(pos, vel, rho, p, m, n, domain, 2.1 * h, True, True)
    c, nu_e = 10.0, 0.3 if edac else 0.0
    opts = tvf.Options(c, 0.1 * h, pb, nu, 0.01 * h * h, 0.1, 1e9, Walls(False, 0.0, 0.0),
                       nu_e)
    density = np.zeros(n)
    summation_density(lists, n, h, density)
    acc, acc_b, dp, pavg = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    if edac:                  # EDAC's density pass, which also takes the neighbours' mean p
        density_e = np.zeros(n)
        summation_density(lists, n, h, density_e, pavg)
        assert np.allclose(density_e, density, rtol=1e-12, atol=0), "EDAC's density pass"
    tvf.tvf_rates(lists, n, h, opts, uhat, acc, acc_b, dp, pavg)
    ref = reference_sums.tvf_rates(lists, n, h, nu, 0.01 * h * h, pb, uhat, edac, c, nu_e)
    diag = np.zeros(n)
    reference_sums.keep_kernel_gradients(lists, n, h)    # what the diagonal reads
    iisph.diagonal(lists, n, 1e-3, diag)
    ref += (reference_sums.iisph_diagonal(lists, n, h, 1e-3),)
    for name, a, b in zip(("density", "acceleration", "background", "EDAC's dp/dt",
                           "IISPH diagonal"), (density, acc, acc_b, dp, diag), ref):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * np.abs(b).max()), name
