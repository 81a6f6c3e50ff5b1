"""Lid-driven cavity: the Ghia and spectral (Botella & Peyret) tables and their error
norms, and a short run that keeps particles in and moves fluid."""
import numpy as np
import pytest
import xarray as xr

import sphstudy
from sphstudy.flows import diagnostics
from sphstudy.flows.reference import botella, ghia


def test_ghia_loader_returns_published_values():
    y, u, ok = ghia(1000, "u")
    assert len(y) == 17 and y[0] == 0 and y[-1] == 1 and u[-1] == 1.0
    assert u[list(y).index(0.1719)] == -0.38289           # Table I, Re = 1000
    x, v, ok_v = ghia(1000, "v")
    assert v[list(x).index(0.9063)] == -0.51550            # Table II, Re = 1000
    assert ok.sum() == 15 and ok_v.sum() == 15             # walls left out
    _, _, ok400 = ghia(400, "v")
    assert ok400.sum() == 14                                # suspect x = 0.9063 left out
    with pytest.raises(ValueError):
        ghia(123, "u")


def test_botella_loader_returns_published_values_for_the_plus_x_lid():
    y, u, ok = botella("u")
    x, v, ok_v = botella("v")
    assert list(y) == list(ghia(1000, "u")[0]) and list(x) == list(ghia(1000, "v")[0])
    assert u[-1] == 1.0 and u[0] == 0.0 and ok.sum() == 15 and ok_v.sum() == 15
    # Table 9 (lid -x): u(0.0547) = 0.1812881, sign changed; Table 10: v at the paper's
    # x = 0.9375 is v at 1 - 0.9375 here, value kept
    assert u[list(y).index(0.0547)] == -0.1812881
    assert v[list(x).index(0.0625)] == 0.2807056


def _profiles(u_table, v_table):
    """A one-output Dataset whose centrelines are the given tables' values."""
    (y, u, _), (x, v, _) = u_table, v_table
    return xr.Dataset({"u_vertical": (("t_out", "y_line"), u[None]),
                       "v_horizontal": (("t_out", "x_line"), v[None])},
                      coords={"y_line": y, "x_line": x, "t_out": [55.0]})


def test_ghia_against_the_spectral_ruler():
    """Ghia's Re = 1000 columns scored by the ruler: rms 0.0037 (u) and 0.0100 (v), max
    0.0063 and 0.0185 over the interior points (the reference data's notes)."""
    e = diagnostics.botella_errors(_profiles(ghia(1000, "u"), ghia(1000, "v")))
    assert e["botella_u_rms"] == pytest.approx(0.0037, abs=5e-5)
    assert e["botella_v_rms"] == pytest.approx(0.0100, abs=5e-5)
    assert e["botella_u_max"] == pytest.approx(0.0063, abs=5e-5)
    assert e["botella_v_max"] == pytest.approx(0.0185, abs=5e-5)
    exact = diagnostics.ruler_errors(_profiles(botella("u"), botella("v")), 1000)
    assert exact["botella_u_rms"] == 0.0 and exact["botella_v_max"] == 0.0
    assert exact["ghia_u_rms"] == pytest.approx(0.0037, abs=5e-5)   # and Ghia's the same
    assert "botella_u_rms" not in diagnostics.ruler_errors(
        _profiles(ghia(400, "u"), ghia(400, "v")), 400)             # ruler only at 1000


@pytest.mark.parametrize("method", ["wcsph", "isph"])
def test_short_cavity_run(method):
    ds = sphstudy.run("cavity", method, 400, t_end=1.0, dt_mode="cfl", n_samples=10)
    assert ds.attrs["status"] == "completed"
    x, y, u = ds["x"].values, ds["y"].values, ds["u"].values
    assert np.all((x > 0) & (x < 1) & (y > 0) & (y < 1))
    assert np.mean(u[y > 0.9]) > 0.1                      # fluid under the lid moves in +x
    assert np.mean(u[y < 0.5]) < np.mean(u[y > 0.9])     # and less so below
    assert ds["density_mean"].values[-1] == pytest.approx(1.0, abs=0.03)
    prof = ds["u_vertical"].values[-1]
    assert prof.shape == (129,) and prof[-1] > 0.5        # lid speed seen at y = 1


def test_isph_sph_gradient_keeps_particles_ordered():
    """The paper's SPH correction (3.12) of the grid pressure (gauged to p >= 0) regularises
    the particles that the grid's face gradients leave to cluster: node density RMS at
    t = 5 (N = 400; measured 0.032 against 0.118; with isph_divergence = grid 0.065 against
    0.129)."""
    rms = {}
    for form in ("sph", "grid"):
        ds = sphstudy.run("cavity", "isph", 400, t_end=5.0, isph_gradient=form,
                          n_samples=5, threads=1)
        assert ds.attrs["status"] == "completed"
        rms[form] = float(ds["density_rms"].values[-1])
    assert rms["sph"] < 0.09
    assert rms["sph"] < 0.6 * rms["grid"]


def test_steady_indicator_measures_drift_not_noise():
    from sphstudy.flows.diagnostics import steady_indicator
    t = np.linspace(0.0, 55.0, 101)
    rng = np.random.default_rng(1)
    e = 0.03 * (1.0 + 2e-4 * t) * (1.0 + 0.01 * rng.standard_normal(t.size))
    si = steady_indicator(t, e, 5.5)
    assert np.isnan(si[:2]).all()                        # window not yet filled
    assert si[-1] < 2e-3                                  # 1 % noise, 2e-4 drift
    step = np.abs(np.diff(e) / np.diff(t)) / e[1:]        # sample-to-sample: noise
    assert np.median(step) > 5 * si[-1]
    ramp = steady_indicator(t, 1.0 + 0.1 * t, 5.5)        # exact for a straight line
    assert ramp[-1] == pytest.approx(0.1 / (1.0 + 0.1 * 52.25), rel=1e-9)
    assert np.isnan(steady_indicator(t, np.zeros_like(t), 5.5)).all()


@pytest.mark.slow
def test_stop_at_steady_ends_the_run_once_the_flow_is_steady_and_says_so():
    """stop_at_steady ends a run once the indicator has stayed below tol for one window
    (10 % of t_end), and then the flow is steady: its kinetic energy is within 2 % of the
    same run's, unstopped, over t = 20-40. (Stopping at the first sample below tol, as it
    did, ended this run at t ~ 9 on a dip of the indicator, E ~6 % short.)"""
    opts = dict(Re=100, t_end=40.0, n_samples=80, threads=1)
    full = sphstudy.run("cavity", "isph", 400, **opts)
    ds = sphstudy.run("cavity", "isph", 400, stop_at_steady=1e-2, **opts)
    stop, window = ds.attrs["stopped_at_steady"], 0.1 * opts["t_end"]
    assert ds.attrs["status"] == "completed" and 2 * window <= stop < 40.0
    assert ds["t_sample"].values[-1] == pytest.approx(stop)
    last = ds["t_sample"].values >= stop - window - 1e-9
    assert (ds["steady_indicator"].values[last] < 1e-2).all()
    t, e = full["t_sample"].values, full["kinetic_energy"].values
    assert abs(ds["kinetic_energy"].values[-1] / e[t >= 20].mean() - 1) < 0.02


def test_load_state_reproduces_the_runs_final_profiles():
    """A run file's final particles loaded into a new Simulation (how the benchmarks load
    developed flows and foreign particle sets) give the run's own final centrelines."""
    from sphstudy.runner.params import resolve
    from sphstudy.runner.loop import Simulation
    ds = sphstudy.run("cavity", "wcsph", 400, t_end=0.5, dt_mode="cfl", n_samples=2)
    sc, side, prm = resolve("cavity", "wcsph", 400, {})
    sim = Simulation(sc, "wcsph", side, prm)
    sim.load_state(np.column_stack([ds.x.values, ds.y.values]),
                   np.column_stack([ds.u.values, ds.v.values]), ds.rho.values)
    _, fields = sc.profile(sim)
    for name in ("u_vertical", "v_horizontal"):
        assert np.allclose(fields[name][1], ds[name].values[-1], atol=1e-12, rtol=0)
    with pytest.raises(ValueError, match="load_state"):
        sim.load_state(np.zeros((3, 2)), np.zeros((3, 2)), np.ones(3))


def test_the_re1000_reference_values_and_their_errors():
    """The Re = 1000 reference values are the published ones, and a state with exactly
    those values has no error (the measures themselves: tests/test_field.py)."""
    from sphstudy.flows.reference import global_errors, global_values
    ref = global_values()
    assert ref == {"psi_min": -0.1189366, "vortex_x": 0.5308, "vortex_y": 0.5652,
                   "vorticity_centre": 2.06775, "kinetic_energy": 0.044503}
    zero = global_errors(ref["psi_min"], ref["vortex_x"], ref["vortex_y"],
                         ref["kinetic_energy"])
    assert zero == {"psi_min_error": 0.0, "ke_error": 0.0, "vortex_distance": 0.0}
    off = global_errors(-0.1, 0.5308 + 0.003, 0.5652 - 0.004, 0.044503 * 1.02)
    assert off["psi_min_error"] == pytest.approx(0.1 / 0.1189366 - 1)
    assert off["vortex_distance"] == pytest.approx(0.005)
    assert off["ke_error"] == pytest.approx(0.02)
