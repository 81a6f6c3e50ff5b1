"""The finite-difference cavity reference (fdcavity.py): exact Poisson solve, Ghia at
Re = 100 and 1000, the steady state it reaches, and its command line."""
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from sphstudy.flows.fdcavity import CavityFD, solve


def test_stream_function_inverts_the_five_point_laplacian_exactly():
    fd = CavityFD(24, 100.0)
    rng = np.random.default_rng(3)
    psi = np.zeros((25, 25))
    psi[1:-1, 1:-1] = rng.standard_normal((23, 23))
    d = fd.d
    omega = np.zeros_like(psi)
    omega[1:-1, 1:-1] = -(psi[1:-1, 2:] + psi[1:-1, :-2] + psi[2:, 1:-1] + psi[:-2, 1:-1]
                          - 4.0 * psi[1:-1, 1:-1]) / d ** 2
    got = fd.stream_function(omega)
    assert np.abs(got - psi).max() < 1e-10
    # Thom's wall vorticity, the lid moving at +1: -2 (psi_1 + d) / d^2 under the lid
    assert omega[-1, 5] == pytest.approx(-2.0 * (psi[-2, 5] + d) / d ** 2)
    assert omega[0, 5] == pytest.approx(-2.0 * psi[1, 5] / d ** 2)


def test_re100_reaches_ghia_and_a_steady_state():
    ds = solve(64, 100.0, 15.0, out_every=5.0)
    assert ds.attrs["ghia_u_rms"] < 0.003 and ds.attrs["ghia_v_rms"] < 0.005
    assert ds["steady_indicator"].values[-1] < 1e-3
    assert list(ds["t_out"].values) == [5.0, 10.0, 15.0]


@pytest.mark.slow
def test_re1000_is_steady_by_t55_at_ghias_distance_of_a_coarse_grid():
    """The physical flow started from rest is steady by t = 55 (at 64^2; the study's 256^2
    reference says the same, results/reference), and the energy rises monotonically to it."""
    ds = solve(64, 1000.0, 55.0, out_every=55.0)
    assert ds["steady_indicator"].values[-1] < 1e-4
    e = ds["kinetic_energy"].values
    assert np.all(np.diff(e[e < 0.99 * e[-1]]) > 0)
    assert ds.attrs["ghia_u_rms"] < 0.05 and ds.attrs["ghia_v_rms"] < 0.05


@pytest.mark.slow
def test_reference_cli(tmp_path):
    out = tmp_path / "fd.nc"
    cmd = [sys.executable, "-m", "sphstudy", "reference", "--cells", "16", "--re", "100",
           "--t-end", "1", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with xr.open_dataset(out) as ds:
        assert ds["kinetic_energy"].attrs["units"] == "1"       # CF: non-dimensional
        assert ds["kinetic_energy"].attrs["long_name"].endswith("in units of rho0 U^2 L^2")
        assert ds.attrs["grid"] == 17 and "sphstudy_version" in ds.attrs
    # bad values: one line naming the value, exit status 2, before any work or allocation
    # (100000 cells asked for 75 GiB and ended in a traceback; an infinite t_end too)
    for flag, value, name in (("--cells", "4", "cells"), ("--cells", "100000", "cells"),
                              ("--re", "inf", "Re"), ("--t-end", "inf", "t_end")):
        args = list(cmd)
        args[args.index(flag) + 1] = value
        bad = subprocess.run(args, capture_output=True, text=True)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and name in bad.stderr, \
            (flag, value, bad.stderr)
    assert sorted(f.name for f in tmp_path.iterdir()) == ["fd.nc"]


def test_reference_errors_measure_profiles_and_energy_at_the_same_time_and_re():
    """diagnostics.reference_errors against a run whose final lines are the reference's
    shifted by 0.01 and whose energy is 10 % above it: exactly those errors; none at
    another Re or at a time the reference has no profile for."""
    from sphstudy.flows.diagnostics import reference_errors
    ref = solve(16, 100.0, 5.0, out_every=5.0)
    run = xr.Dataset(
        {"u_vertical": (("t_out", "y_line"), ref["u_vertical"].values + 0.01),
         "v_horizontal": (("t_out", "x_line"), ref["v_horizontal"].values - 0.01),
         "kinetic_energy": (("t_sample",), 1.1 * ref["kinetic_energy"].values)},
        coords={"t_out": ref["t_out"].values, "y_line": ref["y_line"].values,
                "x_line": ref["x_line"].values, "t_sample": ref["t_sample"].values},
        attrs={"Re": 100.0})
    err = reference_errors(run, ref)
    assert err["fd_u_rms"] == pytest.approx(0.01) and err["fd_v_rms"] == pytest.approx(0.01)
    assert err["fd_ke_error"] == pytest.approx(0.1)
    assert reference_errors(run.assign_attrs(Re=1000.0), ref) == {}
    assert reference_errors(run.assign_coords(t_out=[4.0]), ref) == {}


def test_profiles_at_every_output_time_whatever_the_sample_spacing():
    """The output times and t_end are sampled even off the 0.5 spacing; a t_end below one
    spacing used to leave no step at all (an xarray error instead of a file)."""
    assert list(solve(8, 1000.0, 0.2).t_out.values) == [0.2]
    ds = solve(8, 1000.0, 7.3)
    assert list(ds.t_out.values) == [5.0, 7.3] and ds.t_sample.values[-1] == 7.3
    assert ds.kinetic_energy.values[-1] > ds.kinetic_energy.values[1] > 0
