"""The run file as a reader meets it: CF-1.8 metadata (what ``compliance-checker --test=cf:1.8``
checks, here without the checker, which is no dependency: ``benchmarks/cf_check.py`` runs
it), particle snapshots, ``sphstudy view`` and ``sphstudy export``."""
import re
import subprocess
import sys

import netCDF4
import numpy as np
import pytest
import xarray as xr

from sphstudy import run
from sphstudy.flows.fdcavity import solve
from sphstudy.runner import checkpoint
from sphstudy.runner.io import CONVENTIONS, VARIABLES, write_netcdf

COUETTE = dict(scene="couette", method="wcsph", n=100, threads=1)
CAVITY = dict(scene="cavity", method="isph", n=100, t_end=1.0, t_out="0.5,1", threads=1)


def _cf_problems(path):
    """What compliance-checker's high-priority CF-1.8 checks found in the project's files
    before it: 64-bit integers, _FillValue on coordinates, units UDUNITS cannot parse (the
    project writes only "1"), attribute names with other characters than letters, digits
    and _, missing global attributes, and a dimension named like a CF axis ("time", "lat",
    ...) whose coordinate is no CF one."""
    found = []
    with netCDF4.Dataset(path) as nc:
        for key in ("Conventions", "title", "history", "source", "references",
                    "date_created"):
            if not str(getattr(nc, key, "")).strip():
                found.append(f"no global {key}")
        if getattr(nc, "Conventions", None) != CONVENTIONS:
            found.append("Conventions")
        for key in nc.ncattrs():
            if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", key):
                found.append(f"attribute name {key}")
        for dim in nc.dimensions:
            if dim in ("time", "lat", "latitude", "lon", "longitude", "height", "depth",
                       "altitude", "pressure"):
                found.append(f"dimension {dim}")
        for name, var in nc.variables.items():
            if var.dtype in (np.int64, np.uint64):
                found.append(f"{name} is 64-bit")
            if name in nc.dimensions and "_FillValue" in var.ncattrs():
                found.append(f"coordinate {name} has _FillValue")
            if name in VARIABLES and getattr(var, "units", None) != "1":
                found.append(f"units of {name}")
            if "long_name" not in var.ncattrs():
                found.append(f"no long_name on {name}")
    return found


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cf")
    paths = {"couette": folder / "couette.nc", "cavity": folder / "cavity.nc",
             "reference": folder / "reference.nc"}
    write_netcdf(run(**COUETTE), paths["couette"])
    write_netcdf(run(**CAVITY, snapshots=True), paths["cavity"])
    write_netcdf(solve(16, 100.0, 0.5), paths["reference"])
    return paths


@pytest.mark.parametrize("kind", ["couette", "cavity", "reference"])
def test_files_meet_cf_1_8(files, kind):
    assert _cf_problems(files[kind]) == []


def test_the_scale_of_each_quantity_is_in_its_long_name(files):
    with xr.open_dataset(files["couette"]) as ds:
        assert ds["t_sample"].attrs["long_name"].endswith("in units of L/U")
        assert ds["p"].attrs["long_name"].endswith("in units of rho0 U^2")
        assert ds["rho"].attrs["long_name"] == "particle density / rho0 at the end"
        assert ds["particle"].dtype == np.int32 or ds["particle"].encoding["dtype"] == "int32"
        assert "max_error_t0p25" in ds.attrs and ds.attrs["max_error_t0p25"] == ds.attrs[
            "max_error"]


def test_the_checker_problems_are_found(tmp_path):
    """The check above can fail: a file written without the conventions has each problem."""
    path = tmp_path / "plain.nc"
    ds = xr.Dataset({"u": (("time",), np.zeros(3))},
                    coords={"time": np.arange(3.0), "particle": np.arange(3)},
                    attrs={"max_error_t0.25": 1.0})
    ds["u"].attrs.update(units="U", long_name="u")
    ds.to_netcdf(path)
    found = " ".join(_cf_problems(path))
    for problem in ("no global Conventions", "attribute name max_error_t0.25",
                    "dimension time", "particle is 64-bit", "coordinate time has _FillValue",
                    "units of u"):
        assert problem in found


def test_snapshots_hold_the_state_at_each_output_time(files):
    with xr.open_dataset(files["cavity"]) as ds:
        assert list(ds.t_out.values) == [0.5, 1.0]
        for name in ("x", "y", "u", "v", "rho", "p"):
            snap = ds[f"{name}_out"]
            assert snap.dims == ("t_out", "particle") and snap.attrs["units"] == "1"
            # the last output is the end (t_end is always an output time)
            assert np.array_equal(snap.values[-1], ds[name].values)
        assert not np.array_equal(ds["x_out"].values[0], ds["x"].values)   # it moved
    with xr.open_dataset(files["couette"]) as ds:      # off by default
        assert "x_out" not in ds


def test_snapshots_survive_a_resume_bitwise(tmp_path, monkeypatch):
    """The snapshots taken before a checkpoint are in it: the resumed run's are those of
    the uninterrupted one."""
    path = tmp_path / ".run.nc.checkpoint"
    save = checkpoint.save

    class Killed(Exception):
        pass

    def save_then_die(path, sim, *args):
        save(path, sim, *args)
        if sim.t >= 0.6:
            raise Killed

    with monkeypatch.context() as m:
        m.setattr(checkpoint, "save", save_then_die)
        with pytest.raises(Killed):
            run(**CAVITY, snapshots=True, checkpoint=path, checkpoint_every=1e-9)
    a = run(**CAVITY, snapshots=True, checkpoint=path)
    b = run(**CAVITY, snapshots=True)
    assert a.attrs["resumed"] == "True"
    for name in ("x_out", "u_out", "p_out"):
        assert np.array_equal(a[name].values, b[name].values), name


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sphstudy", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


def test_view_writes_the_figure_of_a_run(files, tmp_path):
    import matplotlib.image
    for kind, extra in (("cavity", ["--field", "p", "--time", "0.4"]), ("couette", []),
                        ("reference", [])):
        png = tmp_path / f"{kind}.png"
        r = _cli("view", files[kind], "--out", png, *extra)
        assert r.returncode == 0, r.stderr
        height, width, _ = matplotlib.image.imread(png).shape
        assert width > 2 * height > 500          # a row of panels
    from sphstudy.tools.view import shown
    with xr.open_dataset(files["cavity"]) as ds:
        t, state, at_end = shown(ds, 0.4)
        assert t == 0.5 and not at_end
        assert np.array_equal(state["x"], ds["x_out"].values[0])
        t, state, at_end = shown(ds, None)
        assert t == ds.attrs["t_reached"] and at_end
        assert np.array_equal(state["x"], ds["x"].values)


def test_export_writes_vtk_files_meshio_reads_back(files, tmp_path):
    import meshio
    r = _cli("export", files["cavity"], "--vtk", tmp_path / "vtk")
    assert r.returncode == 0, r.stderr
    pvd = (tmp_path / "vtk" / "cavity.pvd").read_text()
    assert pvd.count("<DataSet") == 2 and 'timestep="0.5"' in pvd
    with xr.open_dataset(files["cavity"]) as ds:
        for k in range(2):
            mesh = meshio.read(tmp_path / "vtk" / f"cavity_{k:04d}.vtu")
            assert mesh.points.shape == (ds.sizes["particle"], 3)
            assert np.array_equal(mesh.points[:, 0], ds["x_out"].values[k])
            for name in ("u", "v", "rho", "p"):
                assert np.array_equal(mesh.point_data[name], ds[f"{name}_out"].values[k])
            assert np.array_equal(mesh.point_data["velocity"][:, 1], ds["v_out"].values[k])
    r = _cli("export", files["couette"], "--vtk", tmp_path / "one")      # no snapshots
    assert r.returncode == 0 and len(list((tmp_path / "one").glob("*.vtu"))) == 1


@pytest.mark.parametrize("args,says", [
    (["view", "missing.nc", "--out", "a.png"], "no such file"),
    (["view", "{couette}", "--field", "w", "--out", "a.png"], "--field"),
    (["view", "{couette}", "--out", "a.txt"], "--out"),
    (["view", "{couette}", "--time", "nan", "--out", "a.png"], "--time"),
    (["view", "{junk}", "--out", "a.png"], "not a readable netCDF"),
    (["export", "{reference}", "--vtk", "out"], "no particles"),
    (["export", "{couette}", "--vtk", "{couette}"], "is a file"),
])
def test_view_and_export_refuse_bad_input_in_one_line(files, tmp_path, args, says):
    junk = tmp_path / "junk.nc"
    junk.write_text("not netCDF")
    names = {**{k: str(v) for k, v in files.items()}, "junk": str(junk)}
    r = _cli(*[a.format(**names) for a in args], cwd=tmp_path)
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert sorted(f.name for f in tmp_path.iterdir()) == ["junk.nc"]      # nothing written



def test_tables_name_run_files_inside_the_results_folder():
    """A table's file column is the same on every machine: the path inside the results
    folder, wherever the study put it."""
    from sphstudy.study.tables import file_label
    assert file_label("/srv/run7/out/cavity/a.nc", "/srv/run7/out") == "results/cavity/a.nc"
    assert file_label("results/a.nc", "results") == "results/a.nc"
    assert file_label("x/a.nc") == "x/a.nc"
