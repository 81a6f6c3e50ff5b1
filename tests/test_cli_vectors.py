"""Random command lines, extreme values among them (+-1e308, 1e-320, inf, nan, integers of
hundreds of digits, odd strings): each ends with an exit status, never a traceback or a hang,
and a refusal leaves no file. In-process and cheap: what would run is replaced by a stand-in
that only records that it would have run (a refused vector is refused before it), so no
vector compiles or steps anything; --dry-run vectors plan for real (``sphstudy.plan``)."""
import contextlib
import io
import os
import signal
import tempfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sphstudy.flows import fdcavity
from sphstudy.runner import cli, simulate
from sphstudy.runner.params import DEFAULTS
from sphstudy.tools import export, view

EXTREME = ["1e308", "-1e308", "1.7976931348623157e308", "1e-320", "-1e-320", "5e-324", "inf",
           "-inf", "nan", "-nan", "0", "-0", "0.0", "1e-3", "0.25", "2", "1e6", "1e10"]
INTEGERS = ["16", "36", "64", "400", "401", "-1", "-400", "9998244", "10000000000",
            "9" * 30, "-" + "9" * 30, "1" + "0" * 400, "1" * 5000, "0x10", "1_000", "1e2"]
ODD = ["", " ", "=", "==", "none", "None", "true", "false", "--", "-", "a\nb", "é", "1,2,",
       "0.1,nan", ",", "1e", "couette", "cavity", "poiseuille", "wcsph", "isph", "\t", "'"]
VALUE = st.one_of(st.sampled_from(EXTREME), st.sampled_from(INTEGERS), st.sampled_from(ODD),
                  st.floats().map(repr), st.integers(-2 ** 80, 2 ** 80).map(str),
                  st.text(max_size=6))
KEYS = st.one_of(st.sampled_from(sorted(DEFAULTS)), st.sampled_from(["bogus", "", "Re ", "x"]))
OPTION = st.one_of(
    st.tuples(st.sampled_from(["--scene", "--method", "--n", "--t-end", "--dt", "--threads",
                               "--checkpoint-every"]), VALUE),
    st.builds(lambda k, v: ("--set", f"{k}={v}"), KEYS, VALUE),
    st.tuples(st.sampled_from(["--set"]), VALUE),
    st.tuples(st.sampled_from(["--dry-run", "--quiet", "--resume", "--force"])),
    st.tuples(st.sampled_from(["--out"]), st.sampled_from(["", ".", "sub", "x.txt", "sub/r.nc",
                                                            "/", "/proc/sphstudy.nc", "a\nb.nc"])),
)
REFERENCE = st.tuples(st.sampled_from(["--cells", "--re", "--t-end"]), VALUE)
# view and export meet a run file, a junk one, a folder or nothing
TARGET = st.sampled_from(["run.nc", "junk.nc", "missing.nc", ".", "", "-"])
LOOK = st.one_of(
    st.tuples(st.sampled_from(["--field", "--time"]), VALUE),
    st.tuples(st.sampled_from(["--field"]), st.sampled_from(["speed", "u", "v", "p", "rho"])),
    st.tuples(st.sampled_from(["--out", "--vtk"]),
              st.sampled_from(["", ".", "v.png", "v.pdf", "v.txt", "run.nc", "sub/v.png", "d",
                               "/proc/v.png", "a\nb.png"])),
)


class WouldRun(Exception):
    """What the stand-ins of simulate.run and fdcavity.solve raise: the vector was taken."""


class Hung(BaseException):
    pass


def _stand_in(*args, **kw):
    raise WouldRun


def _alarm(signum, frame):
    raise Hung


@pytest.fixture(scope="module")
def stand_ins():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(simulate, "run", _stand_in)
        mp.setattr(fdcavity, "solve", _stand_in)
        mp.setattr(view, "figure", _stand_in)
        mp.setattr(export, "vtk", _stand_in)
        yield


def _run_file(path):
    """A small file with what a run file has (a real run would compile)."""
    n = 4
    ds = xr.Dataset({"kinetic_energy": (("t_sample",), [0.0, 1.0]),
                     **{k: (("particle",), np.zeros(n)) for k in ("x", "y", "u", "v", "rho",
                                                                   "p")}},
                    coords={"t_sample": [0.0, 1.0], "particle": np.arange(n)},
                    attrs={"n_particles": n, "t_reached": 1.0})
    ds.to_netcdf(path)


def _files(root):
    return sorted(str(Path(d, f).relative_to(root)) for d, _, fs in os.walk(root) for f in fs)


def check(argv, inputs=False):
    """cli.main(argv) in an empty folder (or, with ``inputs``, one holding run.nc and
    junk.nc) under a 10 s timer: an exit status (or WouldRun), at most one line on stderr
    and no traceback; a refusal leaves no file."""
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        given = ["junk.nc", "run.nc"] if inputs else []
        if inputs:
            _run_file("run.nc")
            Path("junk.nc").write_text("not netCDF")
        err = io.StringIO()
        old = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, 10.0)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    code = cli.main(argv)
                except SystemExit as exc:
                    code = exc.code
                except WouldRun:
                    code = "would run"
        except Hung:
            pytest.fail(f"no answer in 10 s: {argv!r}")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
        text = err.getvalue()
        assert "Traceback" not in text and len(text.strip().splitlines()) <= 1, (argv, text)
        assert code in (0, 2, "would run"), (argv, code, text)
        if code == 2:
            assert text.startswith("sphstudy: error: "), (argv, text)
            assert _files(tmp) == given, (argv, text, _files(tmp))
        if code == "would run":
            assert _files(tmp) == given, (argv, _files(tmp))    # the lock is gone too
    event(f"exit {code}")
    return code


@settings(max_examples=400, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(OPTION, max_size=7), st.booleans())
def test_random_run_command_lines(stand_ins, options, with_out):
    argv = ["run", *[a for option in options for a in option]]
    if with_out:
        argv += ["--out", "run.nc"]
    check(argv)


@settings(max_examples=100, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(REFERENCE, max_size=4))
def test_random_reference_command_lines(stand_ins, options):
    check(["reference", *[a for option in options for a in option], "--out", "ref.nc"])


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["view", "export"]), TARGET, st.lists(LOOK, max_size=4), st.booleans())
def test_random_view_and_export_command_lines(stand_ins, command, target, options, good):
    """Half of them start from a good command line (a run file, a figure or a folder to
    write), the random options after it."""
    start = [command, "run.nc", "--out" if command == "view" else "--vtk",
             "v.png" if command == "view" else "vtk"] if good else [command, target]
    check([*start, *[a for option in options for a in option]], inputs=True)


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["couette", "cavity", "poiseuille"]), st.sampled_from(["wcsph", "isph"]),
       st.sampled_from(["64", "400"]), st.lists(OPTION, min_size=1, max_size=2),
       st.booleans())
def test_one_extreme_value_in_a_good_command_line(stand_ins, scene, method, n, options,
                                                  dry_run):
    """Mostly accepted command lines, one or two options random: the plan itself (or the
    checks before a run) meets the extreme values."""
    argv = ["run", "--scene", scene, "--method", method, "--n", n,
            *[a for option in options for a in option], "--out", "run.nc"]
    check(argv + ["--dry-run"] * dry_run)
