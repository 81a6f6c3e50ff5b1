"""Bitwise regression: every result of the cases of ``bitwise_cases`` is the same, to the
last bit, as the code of the recorded commit gave (``bitwise_cases.RECORDINGS``, a file
per host CPU named by its commit). Guards
refactors that promise "every result stays bitwise the same": no tolerance anywhere.

Each case of ``CASES`` (a short WCSPH / ISPH run of one option: integrators, density
forms, delta-SPH, shifting, density correction, the isph_best set, the grid divergence,
background pressure, SOR, corners, Morris viscosity, CFL time steps, a guard stop, a stop
at steady state; Couette, Poiseuille and cavity) is run in-process and every recorded data
variable, coordinate and attribute compared: arrays with ``np.array_equal(...,
equal_nan=True)`` and the same dtype, attributes with ``==``. A recorded variable or
attribute that the new code no longer gives fails; new ones may be added. The cases of
``RESUME_CASES`` run through ``sphstudy run`` (WCSPH AB3 and ISPH cavity), are killed with
SIGKILL after their first checkpoint, resumed with ``--resume``, and must give the
recorded values of the uninterrupted run.

The values (tests/data/bitwise_1cba534.npz) were recorded from commit 1cba534 on numba
0.68.1 (llvmlite 0.50.0, NumPy 2.4.6, SciPy 1.17.1, Python 3.11.7, glibc 2.36, x86-64, LLVM
host CPU znver3), from the folder tests/, with

    PYTHONPATH=<a checkout of 1cba534>/src python -c \
        "from bitwise_cases import record; record('data/bitwise_1cba534.npz')"

and tests/data/bitwise_de6b852_znver5.npz from commit de6b852 with the same versions on host
CPU znver5 (AMD Zen 5, AVX-512: the pair loop 8 doubles per vector and its runs padded to
8), the same way. Against the znver3 values the znver5 ones part at round-off: the relative
change of u at most 2.2e-10 (isph_cavity_best), 1e-10 and below in the others; the two
long resume cases as round-off realisations do (final kinetic energy 9.3 % (WCSPH) and
1.8 % (ISPH) apart).

Against the values of 47a5886 before them (the pair loop's runs cut from cells four times
narrower and its ghost-ghost pairs dropped, so each sum is taken in another order; ISPH's
shifting gradient and IISPH's diagonal from the kept kernel gradients) the short cases
moved at round-off: the relative change of u at most 2.6e-10 and of x at most 6.8e-11
(isph_cavity_best and isph_cavity_shift, the shifted ones), 7e-12 and below in the others,
the final kinetic energy at most 4e-11. The two long cavity runs of the resume cases
(N = 400 to t = 30 and 20) parted as round-off realisations do: final kinetic energy 5.1 %
(WCSPH) and 3.4 % (ISPH) apart.

Before that, 47a5886 against e9a4ea0: every variable and attribute the same to the last bit
but vortex_x, vortex_y and vortex_psi, whose measure was redefined (the stream function of
lap psi = -omega on the 129^2 measuring grid, flows/field.py). e9a4ea0 against the
index-list pair loop (commit 9854531): the short cases at round-off (u and x at most
1.2e-10, final kinetic energy at most 2e-11), the two resume cases 1.2 % and 0.15 % apart.

They are machine-specific to the extent that the libm is, and the CPU target: the pair
loop is compiled with reassociation only (no fused multiply-add, no finite-math), so LLVM
may sum a run in SIMD lanes, and how many lanes it takes is its choice for the host CPU;
its sums are in a fixed order on any number of threads (run.py), and the solver avoids BLAS
(the spectral Poisson solve has its own fixed-order matrix product, poisson._matmul; BLAS
is used only in lattice.py's stability estimates, which choose integrator=auto with a
margin of 2). What can differ is how exp / pow / sin / cos are rounded by the C library
(and by NumPy's own vectorised loops, in the exact Couette / Poiseuille solutions,
ux_exact and max_error).
If this test fails on a fresh machine with the recorded code itself, suspect the libm (or
a numba / NumPy upgrade): rerecord there with the command above from a checkout of the
recorded commit, never from the code under test.

Takes about 20 s with a warm numba cache (the kill-and-resume cases 11 s of it); the
first run on a cold cache compiles for minutes.
"""
import os
import subprocess
import sys

import llvmlite.binding
import numba
import numpy as np
import pytest
import xarray as xr

from processes import wait_for
from bitwise_cases import (CASES, RECORDINGS, RESUME_CASES, cli_args, data_path, load,
                           run_case, values)

# Bitwise equality is a claim about one toolchain: the compiler, its CPU target and the
# array library that made the recorded values. Elsewhere the comparison says nothing about
# the code.
RECORDED_WITH = {"numba": "0.68.1", "numpy": "2.4.6", "cpu": sorted(RECORDINGS)}
_HERE = {"numba": numba.__version__, "numpy": np.__version__,
         "cpu": llvmlite.binding.get_host_cpu_name()}
DATA = data_path(_HERE["cpu"])
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(DATA is None or any(_HERE[k] != RECORDED_WITH[k]
                                                     for k in ("numba", "numpy")),
                                 reason=f"values recorded with {RECORDED_WITH}, this is "
                                        f"{_HERE}")]


@pytest.fixture(scope="module")
def recorded():
    assert os.path.exists(DATA), f"no recorded values {DATA} (see this module's docstring)"
    return load(DATA)


def _describe(a, b):
    """How two arrays differ, in one line."""
    if a.shape != b.shape:
        return f"shape {a.shape} recorded, {b.shape} now"
    if a.dtype.kind in "fc" and b.dtype.kind in "fc" and a.size:
        bad = ~((a == b) | (np.isnan(a) & np.isnan(b)))
        diff = np.abs(a - b)[bad]
        return (f"{int(bad.sum())} of {a.size} values differ, max |diff| "
                f"{np.nanmax(diff) if diff.size else float('nan'):.3g}")
    if a.size == 1:
        return f"{a.item()!r} recorded, {b.item()!r} now"
    return f"{int(np.sum(a != b))} of {a.size} values differ"


def _same(a, b):
    numeric = a.dtype.kind in "biufc" and b.dtype.kind in "biufc"
    if numeric:
        return np.array_equal(a, b, equal_nan=a.dtype.kind in "fc" or b.dtype.kind in "fc")
    return a.dtype.kind == b.dtype.kind and np.array_equal(a, b)


def compare(case, recorded, ds, skip=()):
    """Assert every recorded value of case equals the Dataset's, naming what differs."""
    old = recorded[case]
    new = values(ds)
    missing = sorted(set(old) - set(new) - set(skip))
    assert not missing, f"{case}: recorded but no longer given: {', '.join(missing)}"
    wrong = []
    for name in sorted(set(old) - set(skip)):
        a, b = old[name], new[name]
        if name.startswith("attrs/"):
            ok = _same(a, b)      # ==, with NaN equal to NaN and 1 == 1.0 (netCDF ints)
        elif a.dtype != b.dtype and not a.dtype.kind == b.dtype.kind == "i":
            # (integers: a file holds 32-bit ones, for CF-1.8; their values are compared)
            wrong.append(f"{name}: dtype {a.dtype} recorded, {b.dtype} now")
            continue
        else:
            ok = np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
        if not ok:
            wrong.append(f"{name}: {_describe(a, b)}")
    assert not wrong, f"{case}: not bitwise the recorded values:\n  " + "\n  ".join(wrong)


def test_every_case_is_recorded(recorded):
    names = [c["name"] for c in CASES + RESUME_CASES]
    assert len(names) == len(set(names))
    assert set(recorded) == set(names), "rerecord (see the docstring)"


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_bitwise(case, recorded):
    compare(case["name"], recorded, run_case(case))



def _checkpoint_time(path):
    """The checkpoint's clock, or None if it cannot be read."""
    from sphstudy.runner import checkpoint
    try:
        return float(checkpoint.read(path)["sim"]["t"])
    except Exception:
        return None


@pytest.mark.parametrize("case", RESUME_CASES, ids=[c["name"] for c in RESUME_CASES])
def test_sigkill_then_resume_is_bitwise_the_recorded_run(case, recorded, tmp_path):
    import sphstudy
    env = dict(os.environ)     # the child runs the code this process imported
    src = os.path.dirname(os.path.dirname(os.path.abspath(sphstudy.__file__)))
    env["PYTHONPATH"] = os.pathsep.join([src, *filter(None, [env.get("PYTHONPATH")])])
    out = tmp_path / f"{case['name']}.nc"
    ckpt = tmp_path / f".{out.name}.checkpoint"
    cmd = [sys.executable, "-m", "sphstudy", "run", *cli_args(case), "--quiet",
           "--checkpoint-every", "0.3", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=env)
    try:
        wait_for(ckpt, proc)                       # the first checkpoint: then kill
    finally:
        proc.kill()
        proc.communicate()
    t_ckpt = _checkpoint_time(ckpt)
    if t_ckpt is not None:
        assert 0 < t_ckpt < case["t_end"]           # the kill came mid-run
    assert not out.exists()                         # a killed run leaves no result
    r = subprocess.run([*cmd[:-2], "--resume", "--out", str(out)], capture_output=True,
                       text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "set aside" not in r.stderr, r.stderr    # it resumed, not started afresh
    ds = xr.load_dataset(out)
    assert ds.attrs["resumed"] == "True"
    compare(case["name"], recorded, ds, skip={"attrs/resumed"})
    assert not ckpt.exists()                        # removed once complete
