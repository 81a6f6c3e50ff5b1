"""Bad input: one line naming the parameter, exit status 2, no traceback, no file."""
import subprocess
import sys

import pytest

BAD = [
    (["--scene", "foo"], "scene"),
    (["--method", "sph"], "method"),
    (["--n", "401"], "n must be a perfect square"),
    (["--n", "9"], "n must be a perfect square"),
    (["--n", "abc"], "n must be an integer"),
    (["--n", "400000000"], "n must be <= 1e+07"),     # took 22 GB and 74 s to a traceback
    (["--dt", "0"], "dt"),
    (["--dt", "-1e-3"], "dt"),
    (["--t-end", "0"], "t_end"),
    (["--t-end", "-2"], "t_end"),
    (["--set", "bogus=1"], "bogus"),
    (["--set", "c_factor=abc"], "c_factor"),
    (["--set", "viscous=laplace"], "viscous"),
    (["--threads", "x"], "threads"),
    (["--set", "h_factor=0.5"], "h_factor must be >= 1"),
    (["--set", "n_samples=1e9"], "n_samples must be <= 1e+06"),
    (["--set", "t_out=0.001,nan"], "t_out must be finite numbers"),
    (["--dt", "1e-300"], "(from dt) takes 2.5e+299 steps"),      # was a numba traceback
    (["--set", "Re=1e-12"], "(from the CFL and viscous limits"),  # ran on, ~8e14 steps
    (["--scene", "cavity", "--t-end", "1e6"], "(from dt_mode = paper)"),
    # the lid had no images: its fluid never moved, and the run 'completed'
    (["--scene", "cavity", "--n", "16"], "n = 16 (4 per side) is too few for h_factor = 2"),
    (["--n", "400", "--set", "h_factor=8"], "take n >= 441"),
    # delta-SPH diffusion was silently left out
    (["--set", "delta=0.1", "--set", "density=summation"], "delta > 0 needs density=continuity"),
    (["--method", "isph", "--set", "shift_correct=true"],
     "shift_correct = true does nothing without shifting"),
    (["--method", "wcsph", "--set", "shifting=2", "--set", "shift_correct=true"],
     "shift_correct"),
]


@pytest.mark.parametrize("args,name", BAD)
def test_bad_input(tmp_path, args, name):
    out = tmp_path / "run.nc"
    r = subprocess.run([sys.executable, "-m", "sphstudy", "run", "--quiet",
                        "--out", str(out), *args], capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in r.stderr
    assert not out.exists()


def test_every_numeric_parameter_has_its_range():
    """No number goes unchecked: RANGES covers every numeric parameter, and its edges hold
    (eta2 = 0 divides by zero at a wall, SOR diverges for omega >= 2)."""
    from sphstudy.runner.params import BOOLEAN, CHOICES, DEFAULTS, RANGES, ParameterError, convert
    numeric = set(DEFAULTS) - set(CHOICES) - BOOLEAN - {"t_out", "variant"}
    assert numeric == set(RANGES)
    for key, value in [("eta2_factor", 0), ("sor_omega", 2), ("sor_omega", -0.1),
                       ("n_samples", 0), ("threads", -1), ("rho0", 0)]:
        with pytest.raises(ParameterError, match=f"^{key} must be"):
            convert(key, value)
    assert convert("sor_omega", 1.9) == 1.9 and convert("eta2_factor", "0.01") == 0.01
    assert convert("threads", "0") == 0 and convert("n_samples", 10 ** 6) == 10 ** 6


def test_params_lists_every_parameter_as_set_takes_it():
    """`sphstudy params` names every parameter once, with a meaning, and its default in the
    form --set takes back unchanged."""
    from sphstudy.runner.params import DEFAULTS, convert
    r = subprocess.run([sys.executable, "-m", "sphstudy", "params"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == ""
    lines = r.stdout.splitlines()
    heads = [k for k, line in enumerate(lines) if not line.startswith(" ")]
    assert [lines[k].partition("=")[0] for k in heads] == list(DEFAULTS)
    assert all(lines[k + 1].startswith("    ") for k in heads)      # its meaning
    for line in (lines[k] for k in heads):
        key, _, rest = line.partition("=")
        assert convert(key, rest.split("  (")[0]) == DEFAULTS[key], line


@pytest.mark.parametrize("command", ["run", "reference"])
def test_unwritable_out_is_refused_before_any_work(tmp_path, command):
    """--out a folder, under a file (its folder cannot be made) or not a .nc file: one line
    naming --out, exit status 2, before the run (not a traceback after it), and nothing
    left behind."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    folder = tmp_path / "folder.nc"
    folder.mkdir()
    for out in (folder, blocker / "run.nc", tmp_path / "run.txt"):
        r = subprocess.run([sys.executable, "-m", "sphstudy", command, "--out", str(out),
                            "--t-end", "1e-3", *(["--quiet"] if command == "run" else [])],
                           capture_output=True, text=True)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1, r.stderr
        assert "--out" in lines[0] and "Traceback" not in r.stderr
        assert sorted(f.name for f in tmp_path.iterdir()) == ["file", "folder.nc"]
        assert not any(folder.iterdir())


@pytest.mark.slow
def test_good_run_writes_annotated_netcdf(tmp_path):
    import xarray as xr
    out = tmp_path / "c.nc"
    r = subprocess.run([sys.executable, "-m", "sphstudy", "run", "--quiet", "--n", "256",
                        "--t-end", "0.02", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ds = xr.open_dataset(out)
    for key in ("scene", "method", "n_particles", "dt", "n_steps", "t_end", "h", "nu", "Re",
                "c", "cpu_time_s", "wall_time_s", "status", "sphstudy_version"):
        assert key in ds.attrs, key
    assert ds.attrs["status"] == "completed" and ds.attrs["n_particles"] == 256
    import sphstudy
    assert ds.attrs["sphstudy_source"] == sphstudy.source_digest()     # which code made it
    # the one line it prints ends with the scene's headline result, as written
    assert r.stdout.strip().endswith(f"max_error {ds.attrs['max_error']:.3g}"), r.stdout
    # --dry-run foretells the step count and dt, writes nothing, and needs no --out
    args = [sys.executable, "-m", "sphstudy", "run", "--n", "256", "--t-end", "0.02"]
    plan = subprocess.run([*args, "--dry-run"], capture_output=True, text=True, cwd=tmp_path)
    assert plan.returncode == 0, plan.stderr
    assert f"dt {ds.attrs['dt']:.4g}, {ds.attrs['n_steps']} steps to t = 0.02" in plan.stdout
    assert sorted(f.name for f in tmp_path.iterdir()) == ["c.nc"]
    missing = subprocess.run([*args, "--quiet"], capture_output=True, text=True)
    assert missing.returncode == 2 and "--out" in missing.stderr.strip()
    assert len(missing.stderr.strip().splitlines()) == 1
    for name in ("density_mean", "density_rms", "kinetic_energy", "ux", "ux_exact", "x", "y",
                 "u", "v", "rho", "p"):
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".tmp-")]


@pytest.mark.parametrize("method", ["wcsph", "isph"])
def test_plan_counts_the_steps_the_run_takes(method):
    """run.plan (sphstudy run --dry-run) takes the run's dt and splits uneven intervals
    between stopping times (samples every 0.02/7, an output at 0.0137) as the run does."""
    from sphstudy import plan, run
    kw = dict(t_end=0.02, t_out=(0.0137,), n_samples=7)
    p = plan("couette", method, 256, **kw)
    ds = run("couette", method, 256, **kw)
    assert (p["n_steps"], p["dt"]) == (ds.attrs["n_steps"], ds.attrs["dt"])
    assert p["n_steps"] > 7                        # steps are shorter than the intervals


def test_outputs_fall_on_their_times_with_shorter_equal_steps():
    """An interval between stopping times shorter than a whole number of dt is split into
    equal shorter steps: the outputs land exactly on their times, ``dt`` stays the largest
    step and ``dt_mean`` says what was taken (0.0015 = 2 x 7.5e-4, twice)."""
    import sphstudy
    ds = sphstudy.run("couette", "wcsph", 256, dt=1e-3, t_end=3e-3, t_out=[1.5e-3, 3e-3],
                      n_samples=1)
    assert list(ds["t_out"].values) == [1.5e-3, 3e-3]
    assert ds.attrs["n_steps"] == 4 and ds.attrs["dt"] == 1e-3
    assert ds.attrs["dt_mean"] == pytest.approx(7.5e-4, rel=1e-12)
