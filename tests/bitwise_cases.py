"""The configurations of the bitwise regression test (``test_bitwise.py``) and ``record``,
which runs them and stores every result they give in one compressed file.

Each entry of ``CASES`` is a dict: its ``name`` and the keyword arguments of
``sphstudy.run(scene=..., method=..., n=..., **params)``. Each is a short run (at most a few
seconds of stepping on one thread) that exercises one option of the solver. ``RESUME_CASES``
are runs of the same form that ``test_bitwise.py`` drives through the command line, killed
with SIGKILL after their first checkpoint and resumed: long enough (about 2 s of stepping
on an AVX2 core, 0.9 s on an AVX-512 one; a checkpoint every 0.3 s) for the kill to land
mid-run. Their recorded values come from uninterrupted runs.

The values are recorded with the code of the commit they guard, never with the code under
test, one recording per host CPU (``RECORDINGS``). From this folder, on znver3::

    PYTHONPATH=<a checkout of 1cba534>/src python -c \
        "from bitwise_cases import record; record('data/bitwise_1cba534.npz')"

and on znver5 the same from a checkout of de6b852 into ``data/bitwise_de6b852_znver5.npz``.

Keys of the file: ``<case>/<variable>`` for every data variable and coordinate of the
returned Dataset, and ``<case>/attrs``: one structured array, a field of its own dtype per
attribute, of every attribute but those that are timings, versions, source digests or
thread counts (``EXCLUDED``). ``load`` gives them back as ``attrs/<attribute>`` arrays.
"""
import os
import time

import numpy as np

# The recorded values by LLVM host CPU, each file named by the commit whose code gave them.
# How many SIMD lanes the pair loop sums a run in is the compiler's choice for the CPU
# (znver3: AVX2, 4 doubles; znver5: AVX-512, 8, and the runs padded to 8: ``cells.LANES``).
RECORDINGS = {"znver3": "bitwise_1cba534.npz", "znver5": "bitwise_de6b852_znver5.npz"}


def data_path(cpu):
    """The file of the values recorded on host CPU ``cpu``
    (``llvmlite.binding.get_host_cpu_name()``), or None where none were."""
    if cpu not in RECORDINGS:
        return None
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", RECORDINGS[cpu])

# An attribute whose name contains one of these is not compared: CPU and wall times,
# library versions, the source digest (in sphstudy_source and source), the number of
# threads and the date of writing (in date_created and history) differ from run to run or
# machine to machine, or (the digest) with every edit of the source. "wall_time" and not
# "wall": the wall_reflection_* attributes are results (the guard's reflections).
EXCLUDED = ("time_s", "version", "source", "threads", "cpu_", "wall_time",
            "date_created", "history")

# The isph_best option set of the campaigns (isph_gradient=grid, shifting, morris)
ISPH_BEST = dict(isph_gradient="grid", shifting=2, h_factor=1.5, viscous="morris",
                 viscous_normalise=True, variant="isph_best")

CASES = [
    # --- WCSPH ---------------------------------------------------------------------
    dict(name="wcsph_couette_kdk", scene="couette", method="wcsph", n=400, threads=1,
         integrator="kdk", t_end=0.1, t_out="0.05"),
    dict(name="wcsph_couette_ab3", scene="couette", method="wcsph", n=400, threads=1,
         integrator="ab3", t_end=0.1, t_out="0.05"),
    dict(name="wcsph_couette_ab3_fixed_dt", scene="couette", method="wcsph", n=400,
         threads=1, integrator="ab3", dt=2e-4, n_samples=20, t_end=0.1, t_out="0.05"),
    dict(name="wcsph_couette_summation", scene="couette", method="wcsph", n=400, threads=1,
         density="summation", t_end=0.1, t_out="0.05"),
    dict(name="wcsph_poiseuille_delta", scene="poiseuille", method="wcsph", n=400,
         threads=1, delta=0.1, t_end=0.1, t_out="0.05"),
    dict(name="wcsph_cavity_ab3_cfl", scene="cavity", method="wcsph", n=400, threads=1,
         integrator="ab3", dt_mode="cfl", t_end=2.0, t_out="1"),
    dict(name="wcsph_cavity_kdk_shift", scene="cavity", method="wcsph", n=400, threads=1,
         integrator="kdk", shifting=2, dt_mode="cfl", t_end=1.0, t_out="0.5"),
    dict(name="wcsph_cavity_lid_morris", scene="cavity", method="wcsph", n=400, threads=1,
         corner="lid", viscous="morris", viscous_normalise=True, dt_mode="cfl",
         t_end=1.0, t_out="0.5"),
    # the guard stops the run mid-way (status "diverged: density outside bound at t=0.52")
    dict(name="wcsph_cavity_guard_stop", scene="cavity", method="wcsph", n=400, threads=1,
         rho_dev_max=0.003, dt_mode="cfl", t_end=2.0, t_out="1"),
    # --- ISPH ----------------------------------------------------------------------
    # ends at the steady state (t = 0.69), before t_end
    dict(name="isph_couette_steady", scene="couette", method="isph", n=400, threads=1,
         t_end=1.0, t_out="0.1", stop_at_steady=0.05),
    dict(name="isph_poiseuille", scene="poiseuille", method="isph", n=400, threads=1,
         t_end=0.1, t_out="0.05"),
    dict(name="isph_cavity_paper", scene="cavity", method="isph", n=400, threads=1,
         t_end=0.5, t_out="0.25"),
    dict(name="isph_cavity_shift", scene="cavity", method="isph", n=400, threads=1,
         shifting=2, dt_mode="cfl", t_end=5.0, t_out="2.5"),
    dict(name="isph_cavity_density_correction", scene="cavity", method="isph", n=400,
         threads=1, density_correction=0.02, dt_mode="cfl", t_end=5.0, t_out="2.5"),
    dict(name="isph_cavity_best", scene="cavity", method="isph", n=400, threads=1,
         dt_mode="cfl", t_end=5.0, t_out="2.5", **ISPH_BEST),
    dict(name="isph_cavity_divergence_grid", scene="cavity", method="isph", n=400,
         threads=1, isph_divergence="grid", dt_mode="cfl", t_end=5.0, t_out="2.5"),
    dict(name="isph_cavity_background_pressure", scene="cavity", method="isph", n=400,
         threads=1, background_pressure=0.1, dt_mode="cfl", t_end=5.0, t_out="2.5"),
    dict(name="isph_cavity_re100_fine_grid", scene="cavity", method="isph", n=400,
         threads=1, Re=100, grid_factor=1.0, dt_mode="cfl", t_end=5.0, t_out="2.5"),
    # SOR to a tight tolerance: 80 iterations a step
    dict(name="isph_cavity_sor", scene="cavity", method="isph", n=400, threads=1,
         poisson_solver="sor", poisson_tol=1e-10, dt_mode="cfl", t_end=1.0, t_out="0.5"),
    # SOR at a given omega stopped by its iteration cap every step (poisson_cap_hits)
    dict(name="isph_cavity_sor_capped", scene="cavity", method="isph", n=400, threads=1,
         poisson_solver="sor", poisson_tol=1e-12, poisson_max_iter=40, sor_omega=1.5,
         dt_mode="cfl", t_end=1.0, t_out="0.5"),
]

# Driven through the command line, killed after the first checkpoint and resumed: about
# 2 s of stepping each (the first checkpoint comes after 0.3 s)
RESUME_CASES = [
    dict(name="resume_wcsph_cavity_ab3", scene="cavity", method="wcsph", n=400, threads=1,
         integrator="ab3", dt_mode="cfl", t_end=30.0),
    dict(name="resume_isph_cavity_paper", scene="cavity", method="isph", n=400, threads=1,
         t_end=20.0),
]


def kwargs(case):
    """The keyword arguments of ``sphstudy.run`` of a case (all but its name)."""
    return {k: v for k, v in case.items() if k != "name"}


def cli_args(case):
    """The ``sphstudy run`` arguments of a case: --scene, --method, --n and one --set
    KEY=VALUE for each parameter (parsed by params.convert as run() parses the value)."""
    kw = kwargs(case)
    args = ["--scene", kw.pop("scene"), "--method", kw.pop("method"), "--n", str(kw.pop("n"))]
    for key, value in kw.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["--set", f"{key}={text}"]
    return args


def run_case(case):
    """The Dataset of ``sphstudy.run`` of a case, with the sphstudy on the path."""
    import sphstudy
    return sphstudy.run(**kwargs(case))


def kept(attr):
    """Whether attribute ``attr`` is recorded and compared (see EXCLUDED)."""
    return not any(word in attr for word in EXCLUDED)


def values(ds):
    """{variable or attrs/attribute: numpy array} of a Dataset, as ``record`` stores them."""
    out = {name: np.asarray(ds[name].values) for name in ds.variables}
    for key, value in ds.attrs.items():
        if kept(key):
            out[f"attrs/{key}"] = np.asarray(value)
    return out


def pack(attrs):
    """{attrs/<name>: array} as one 0-d structured array, a field of its own dtype and
    shape per attribute (one file entry per case instead of one per attribute: each entry
    of an .npz costs ~250 bytes of headers)."""
    items = [(key.partition("/")[2], value) for key, value in attrs.items()]
    dtype = [(name, value.dtype, value.shape) for name, value in items]
    return np.array(tuple(value for _, value in items), dtype=dtype)


def current_name(name):
    """The name a recorded variable or attribute has now: for CF-1.8 the time-series
    coordinate ``time`` became ``t_sample`` and the dots of ``max_error_t0.25`` and its kind
    became ``p``; the values are the same."""
    if name == "time":
        return "t_sample"
    if name.startswith("attrs/max_error_t"):
        return name.replace(".", "p")
    return name


def load(path):
    """{case: {variable or attrs/attribute: array}} of a recorded file."""
    out = {}
    with np.load(path, allow_pickle=False) as f:
        for key in f.files:
            case, _, name = key.partition("/")
            found = out.setdefault(case, {})
            if name == "attrs":
                rec = f[key]
                found.update({current_name(f"attrs/{field}"): np.asarray(rec[field])
                              for field in rec.dtype.names})
            else:
                found[current_name(name)] = f[key]
    return out


def record(path, cases=None):
    """Run every case (``CASES`` and ``RESUME_CASES``) and store all their values in one
    compressed .npz at ``path``; prints each case's wall time."""
    cases = CASES + RESUME_CASES if cases is None else cases
    arrays = {}
    for case in cases:
        t0 = time.perf_counter()
        ds = run_case(case)
        print(f"{case['name']}: {time.perf_counter() - t0:.2f} s, {ds.attrs['n_steps']} "
              f"steps, {ds.attrs['status']}", flush=True)
        found = values(ds)
        for name, value in found.items():
            assert value.dtype != object, (case["name"], name)
            if not name.startswith("attrs/"):
                arrays[f"{case['name']}/{name}"] = value
        arrays[f"{case['name']}/attrs"] = pack({k: v for k, v in found.items()
                                                 if k.startswith("attrs/")})
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    np.savez_compressed(path, **arrays)
    print(f"{path}: {len(cases)} cases, {len(arrays)} arrays, {os.path.getsize(path)} bytes")
