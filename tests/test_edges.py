"""The edges of the command line and the config: bounds checked before any work, refusals in
one line, an output neither overwritten unasked nor written by two runs at once, a result
kept when its write fails, a diverged run unmistakable. In-process and fast: the run itself
is replaced by a stand-in (``fake_run``) wherever the test is about the command around it."""
import contextlib
import io
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from sphstudy.runner import cli, io as rio
from sphstudy.runner import simulate

ROOT = Path(__file__).resolve().parents[1]
BASE = yaml.safe_load((ROOT / "config.yaml").read_text())


def call(argv):
    """cli.main(argv) in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def dataset(status="completed"):
    ds = xr.Dataset({"kinetic_energy": (("t_sample",), np.zeros(2))},
                    coords={"t_sample": [0.0, 1.0]})
    ds.attrs.update(status=status, n_steps=2, wall_time_s=0.1)
    return ds


@pytest.fixture
def fake_run(monkeypatch):
    """simulate.run replaced: records its calls (and whether the output's lock was held)
    and returns a small Dataset of the status in ``calls.status``."""
    class Calls(list):
        status = "completed"

    calls = Calls()

    def run(scene, method, n, progress=False, checkpoint=None, checkpoint_every=None, **kw):
        calls.append({"params": kw, "checkpoint": checkpoint})
        return dataset(calls.status)

    monkeypatch.setattr(simulate, "run", run)
    return calls


def one_line(err, *names):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for name in names:
        assert name in lines[0], (name, err)
    return lines[0]


def test_version():
    import sphstudy
    code, out, err = call(["--version"])
    assert code == 0 and out.strip() == (f"sphstudy {sphstudy.__version__} (source "
                                         f"{sphstudy.source_digest()})"), (out, err)


REFUSED = [
    (["--set", "Re=1e308"], "series terms"),      # hung in couette_exact after the run
    # Re within bounds, but an output so early that the exact series needs ~5e7 terms
    (["--set", "Re=1e6", "--set", "t_out=1e-9"], "series terms"),
    (["--t-end", "1e300", "--dt", "1e-300"], "steps, more than"),   # were OverflowErrors
    (["--set", "t_end=1e308"], "steps, more than"),
    (["--dt", "1e-320"], "steps, more than"),
    (["--dry-run", "--t-end", "1e308"], "steps, more than"),
    (["--set", "eta2_factor=2"], "eta2_factor must be <= 1"),
    (["--set", "c_factor=" + "9" * 400], "c_factor must be"),
    # a parameter of the other method did nothing, yet was recorded in the file
    (["--method", "isph", "--set", "delta=0.1"], "delta does nothing for --method isph"),
    (["--set", "poisson_solver=sor"], "poisson_solver does nothing for --method wcsph"),
    # --t-end silently overrode --set t_end
    (["--t-end", "1", "--set", "t_end=2"], "--t-end 1 and --set t_end=2 both given"),
    (["--dt", "1e-3", "--set", "dt=2e-3"], "both given"),
    (["--scene", "a\nb"], "unknown scene"),                # one line, whatever the value
]


@pytest.mark.parametrize("args,name", REFUSED)
def test_refused_before_any_work(tmp_path, fake_run, args, name):
    out = tmp_path / "run.nc"
    code, _, err = call(["run", "--quiet", "--out", str(out), *args])
    assert code == 2
    one_line(err, name)
    assert not fake_run and not any(tmp_path.iterdir())


@pytest.mark.parametrize("args,name", [(["--t-end", "1e300"], "t_end = 1e+300 takes"),
                                       (["--re", "1e-300"], "steps of dt"),
                                       # a subnormal Re: nu = inf, dt = 0 (ZeroDivisionError)
                                       (["--re", "2.2250738585e-313"], "inf steps of dt = 0"),
                                       (["--re", "nan"], "Re must be")])
def test_reference_bounds_before_any_work(tmp_path, args, name):
    """`sphstudy reference --t-end 1e300` printed NumPy's 'Maximum allowed size exceeded'."""
    out = tmp_path / "ref.nc"
    code, _, err = call(["reference", "--cells", "8", "--out", str(out), *args])
    assert code == 2
    one_line(err, name)
    assert not any(tmp_path.iterdir())


def test_t_out_may_be_one_number():
    """sphstudy.run(..., t_out=0.01) raised a raw TypeError."""
    from sphstudy import plan
    from sphstudy.runner.params import resolve
    assert resolve("couette", "wcsph", 64, {"t_out": 0.01})[2]["t_out"] == (0.01, 0.25)
    assert plan("couette", "wcsph", 64, t_out=0.01)["n_steps"] > 0


def test_dry_run_allocates_nothing():
    """The plan of a 1e7-particle run: it built the run's particles (a MemoryError traceback
    under a memory limit); now its constants only (loop.Scales)."""
    from sphstudy import plan
    plan("cavity", "isph", 1000 ** 2)       # caches warmed (the lattice analyses)
    tracemalloc.start()
    p = plan("cavity", "isph", 3162 ** 2)     # just under the 1e7 limit
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert p["n_particles"] == 3162 ** 2 and peak < 2 ** 20, peak     # under 1 MB


def test_params_say_which_method_reads_each(capsys):
    from sphstudy.runner.params import METHOD_OF
    assert cli.main(["params"]) == 0
    text = capsys.readouterr().out
    assert "delta=0.0  (number >= 0; wcsph only)" in text
    assert "poisson_solver=spectral  (spectral | sor; isph only)" in text
    assert set(METHOD_OF) == {line.partition("=")[0] for line in text.splitlines()
                              if line.endswith(" only)")}


def test_params_all_gives_each_method_its_own_keys():
    """config `params.all` is for every run: a key of one method goes to its runs only (the
    other method refuses it), and the study and its campaigns still resolve."""
    from sphstudy.study.campaigns import study_params
    from sphstudy.study.config import semantic_error
    cfg = yaml.safe_load(yaml.safe_dump(BASE))
    cfg["params"]["all"] = {"gamma": 7.5, "poisson_tol": 1e-7, "shifting": 1}
    assert semantic_error(cfg) is None
    wc, isph = study_params(cfg, "cavity", "wcsph"), study_params(cfg, "cavity", "isph")
    assert wc["gamma"] == 7.5 and "poisson_tol" not in wc and wc["shifting"] == 1
    assert isph["poisson_tol"] == 1e-7 and "gamma" not in isph and isph["shifting"] == 1
    # named for one method's runs, it is refused for the other's, naming where
    cfg["params"]["all"], cfg["params"]["isph"] = {}, {"delta": 0.1}
    assert "params.isph" in semantic_error(cfg) and "delta does nothing" in semantic_error(cfg)


def test_job_priorities_put_the_longest_runs_first():
    """Snakemake's priorities (campaigns.run_priority) rank the default study's runs by
    their cost: the paper-dt WCSPH cavity by N, above the ISPH cavity (~100x fewer steps)
    and the Couette runs; a run that cannot be planned gets 0 (its job then says why)."""
    from sphstudy.study.campaigns import run_priority, study_params
    cfg = yaml.safe_load(yaml.safe_dump(BASE))
    prio = {(s, m, n): run_priority(s, m, n, study_params(cfg, s, m))
            for s in ("cavity", "couette") for m in ("wcsph", "isph") for n in (400, 3600)}
    assert (prio["cavity", "wcsph", 3600] > prio["cavity", "wcsph", 400]
            > prio["cavity", "isph", 3600] > prio["cavity", "isph", 400])
    assert prio["cavity", "wcsph", 3600] > 10 * prio["couette", "wcsph", 3600]
    assert run_priority("cavity", "wcsph", 400, {"dt": 1e-300}) == 0


def test_config_counts_written_as_integers_and_yaml_errors_with_their_line(tmp_path):
    """sweep n = 400.0 passed the schema, then asked for wcsph_N400.0.nc, which no rule
    makes (a 29-line MissingInputException); malformed YAML had no line number."""
    from sphstudy.study.config import semantic_error, yaml_error
    for path, value in ((("sweep", "n"), [400.0]), (("reference", "cells"), 256.0)):
        cfg = yaml.safe_load(yaml.safe_dump(BASE))
        cfg[path[0]][path[1]] = value
        assert semantic_error(cfg).startswith(".".join(path) + ": write"), semantic_error(cfg)
    bad = tmp_path / "config.yaml"
    bad.write_text("results: results\nsweep:\n  n: [400, 1600\nthreads: 1\n")
    message = yaml_error(bad)
    assert message.startswith(f"{bad}, line 4, column 8:") and "\n" not in message, message
    assert yaml_error(ROOT / "config.yaml") is None


def test_existing_out_is_refused_unless_force_or_resume(tmp_path, fake_run):
    out = tmp_path / "run.nc"
    out.write_text("an earlier result")
    code, _, err = call(["run", "--quiet", "--out", str(out)])
    assert code == 2 and not fake_run
    one_line(err, "exists", "--force")
    assert out.read_text() == "an earlier result"
    for flag in ("--force", "--resume"):       # the pipeline passes --resume
        code, _, err = call(["run", "--quiet", "--out", str(out), flag])
        assert code == 0 and err == "", err
    assert len(fake_run) == 2 and xr.load_dataset(out).attrs["status"] == "completed"


def test_one_writer_per_output(tmp_path, monkeypatch, fake_run):
    """Two runs of one --out raced (the first to finish deleted the other's checkpoint): the
    lock beside the output refuses the second before any work; a lock whose process is gone
    (SIGKILL leaves it) is taken over; the lock is held during the run, gone after it."""
    out = tmp_path / "run.nc"
    lock = Path(rio.lock_path(out))
    assert lock == tmp_path / ".run.nc.lock"
    import socket
    lock.write_text(f"{os.getppid()} {socket.gethostname()}\n")       # a live process
    code, _, err = call(["run", "--quiet", "--out", str(out)])
    assert code == 2 and not fake_run and not out.exists()
    one_line(err, "is being written by process", str(os.getppid()))
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    lock.write_text(f"{gone.pid} {socket.gethostname()}\n")           # stale
    held = []
    real = simulate.run
    monkeypatch.setattr(simulate, "run", lambda *a, **k: (held.append(lock.read_text()),
                                                          real(*a, **k))[1])
    code, _, err = call(["run", "--quiet", "--out", str(out)])
    assert code == 0 and err == "", err
    assert held == [f"{os.getpid()} {socket.gethostname()}\n"] and not lock.exists()


def test_checkpoint_path_that_is_a_folder_is_refused_before_the_run(tmp_path, fake_run):
    """It ran to the end, wrote its output, then IsADirectoryError, exit 1."""
    out = tmp_path / "run.nc"
    (tmp_path / ".run.nc.checkpoint").mkdir()
    code, _, err = call(["run", "--quiet", "--out", str(out), "--checkpoint-every", "1"])
    assert code == 2 and not fake_run and not out.exists()
    one_line(err, "checkpoint", "is a folder")


def test_rerun_without_resume_says_it_replaces_the_checkpoint(tmp_path, fake_run):
    out = tmp_path / "run.nc"
    ckpt = tmp_path / ".run.nc.checkpoint"
    ckpt.write_text("an earlier run's")
    code, _, err = call(["run", "--quiet", "--out", str(out), "--checkpoint-every", "5"])
    assert code == 0 and not ckpt.exists()
    one_line(err, "starting afresh", "--resume")


def test_diverged_run_has_its_own_exit_status_and_a_loud_line(tmp_path, fake_run):
    out = tmp_path / "run.nc"
    fake_run.status = "diverged: density deviation at t=0.5"
    code, stdout, err = call(["run", "--quiet", "--out", str(out)])
    assert code == cli.EXIT["diverged"] == 3
    assert one_line(err, "DIVERGED", str(out), "exit status 3").startswith("sphstudy: ")
    assert xr.load_dataset(out).attrs["status"].startswith("diverged")   # still recorded
    # the pipeline records it without failing the workflow: its rules take 3 as success
    for rule in ("simulate.smk", "campaigns.smk"):
        shell = (ROOT / "workflow" / "rules" / rule).read_text()
        assert "--out {output} > {log} 2>&1 || [ $? -eq 3 ]\"" in shell, rule
    for status, ok in ((0, True), (3, True), (1, False), (130, False)):
        r = subprocess.run(["bash", "-euo", "pipefail", "-c",
                            f"(exit {status}) > /dev/null 2>&1 || [ $? -eq 3 ]"])
        assert (r.returncode == 0) == ok, status


def test_failed_final_write_keeps_the_result(tmp_path, monkeypatch, fake_run):
    """A full disk at the final write: RuntimeError 'NetCDF: HDF error' (not an OSError), a
    traceback, and the result lost. Now one line saying where the result is kept."""
    out = tmp_path / "run.nc"
    real = rio.write_netcdf

    def full_disk(ds, path):
        if Path(path) == out:
            raise RuntimeError("NetCDF: HDF error")
        real(ds, path)

    monkeypatch.setattr(rio, "write_netcdf", full_disk)
    code, _, err = call(["run", "--quiet", "--out", str(out)])
    assert code == 1 and not out.exists()
    line = one_line(err, "cannot write", "RuntimeError: NetCDF: HDF error", "kept in")
    kept = Path(line.rpartition("kept in ")[2])
    assert kept.parent == tmp_path and kept.name.startswith("run.kept-")
    assert xr.load_dataset(kept).attrs["status"] == "completed"


def test_checkpoint_failure_and_thread_clamp_are_warned_and_the_run_goes_on(
        tmp_path, monkeypatch, capsys):
    """A failed checkpoint write ended a run that could go on; --threads 99 was clamped to
    the cores numba has without a word."""
    import numba

    import sphstudy
    from sphstudy.runner import checkpoint

    def failing(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(checkpoint, "save", failing)
    threads = numba.config.NUMBA_NUM_THREADS + 1
    ds = sphstudy.run("couette", "wcsph", 64, t_end=2e-3, n_samples=3, threads=threads,
                      checkpoint=str(tmp_path / "ck"), checkpoint_every=1e-9)
    assert ds.attrs["status"] == "completed" and ds.attrs["t_reached"] == 2e-3
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "Traceback" not in "".join(lines), lines
    assert f"threads = {threads} is more than" in lines[0]
    assert "cannot write the checkpoint" in lines[1] and "No space left" in lines[1]
    assert not any(tmp_path.iterdir())


def test_a_stop_swallowed_by_a_callback_from_c_is_asked_for_again(capsys, monkeypatch):
    """A KeyboardInterrupt the run's handler raised inside a callback from C (llvmlite's,
    while numba compiles: 1 in 30 random interrupts printed its 9-line "Exception ignored"
    traceback) reaches sys.unraisablehook: the run's hook prints nothing and sets the stop
    that timers.now raises in the loop. Any other unraisable exception is printed as
    before, and the previous hook is back after the run."""
    from types import SimpleNamespace

    from sphstudy.runner import timers
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", seen.append)
    before = sys.unraisablehook
    with simulate._Signals(checkpointing=False) as signals:
        assert sys.unraisablehook == signals.unraisable
        signals.received = 2
        stop = KeyboardInterrupt("signal 2")
        sys.unraisablehook(SimpleNamespace(exc_type=KeyboardInterrupt, exc_value=stop,
                                           exc_traceback=None, err_msg=None, object=None))
        assert timers.STOP.exception is stop
        assert capsys.readouterr().err == ""
        try:
            raise ValueError("elsewhere")
        except ValueError as err:
            other = SimpleNamespace(exc_type=ValueError, exc_value=err,
                                    exc_traceback=err.__traceback__, err_msg=None,
                                    object=None)
        sys.unraisablehook(other)
        assert seen == [other]
    assert sys.unraisablehook == before and timers.STOP.exception is None


def test_compiling_is_left_out_of_the_run_times(monkeypatch):
    """numba's compiling (a first run of new code: 30 to 90 s in its first step) is not the
    method's cost: a run's cpu_time_s and loop phase times leave it out, compile_cpu_s
    records it. Here each step call 'compiles' for 1 s of CPU (a numba:compile event
    around a busy loop), and the run itself takes well under a second."""
    import time

    from numba.core import event

    from sphstudy.methods import METHODS
    from sphstudy.runner import timers
    cls = type(METHODS["wcsph"])
    real = cls.advance

    def advance(self, sim, n_steps, dt):
        with event.trigger_event("numba:compile"):
            t = time.process_time()
            while time.process_time() - t < 1.0:
                pass
        return real(self, sim, n_steps, dt)

    monkeypatch.setattr(cls, "advance", advance)
    ds = simulate.run("cavity", "wcsph", 100, t_end=0.05, n_samples=2, threads=1)
    a = ds.attrs
    calls = len(ds["t_sample"]) - 1
    assert calls == 2 and a["compile_cpu_s"] >= 1.0 * calls - 1e-3
    assert a["cpu_time_s"] < 1.0
    assert sum(a[k] for k in timers.NAMES if k in a) < 1.0
