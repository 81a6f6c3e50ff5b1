"""Robust runs: kill and resume bitwise, signals, no half-written results."""
import os
import pickle
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from sphstudy import run, source_digest
from sphstudy.runner import checkpoint, timers
from sphstudy.runner.io import atomic

from processes import wait_for

pytestmark = pytest.mark.slow   # runs killed and resumed in subprocesses

# t = 100: ~2 s of stepping after the first checkpoint. The signal tests wait for the first
# checkpoint file (the step loop has started, the signal handlers are in place) instead of
# sleeping, and take "mid-run" from the checkpoint's own clock (t < t_end), not from timing.
RUN = [sys.executable, "-m", "sphstudy", "run", "--scene", "cavity", "--n", "400",
       "--t-end", "100", "--set", "dt_mode=cfl", "--threads", "1", "--quiet"]
T_END = float(RUN[RUN.index("--t-end") + 1])


def _start(out, *extra):
    return subprocess.Popen([*RUN, *extra, "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)



def test_sigkill_then_resume_is_bitwise_the_uninterrupted_run(tmp_path):
    out = tmp_path / "run.nc"
    ckpt = tmp_path / ".run.nc.checkpoint"
    proc = _start(out, "--checkpoint-every", "0.3")
    wait_for(ckpt, proc)                         # the first checkpoint: then kill
    proc.kill()
    proc.wait()
    t_ckpt = checkpoint.read(ckpt)["sim"]["t"]    # written atomically: always whole
    assert 0 < t_ckpt < T_END                     # the kill came mid-run
    assert not out.exists()                       # a killed run leaves no result
    r = subprocess.run([*RUN, "--resume", "--checkpoint-every", "0.3", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ref = tmp_path / "ref.nc"
    assert subprocess.run([*RUN, "--out", str(ref)]).returncode == 0
    a, b = xr.load_dataset(out), xr.load_dataset(ref)
    assert a.attrs["resumed"] == "True"
    for name in a.data_vars:   # NaN where a quantity is undefined (the indicator at rest)
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name
    assert not ckpt.exists()                      # removed once complete


def test_sigterm_writes_checkpoint_and_exits_cleanly(tmp_path):
    out = tmp_path / "run.nc"
    ckpt = tmp_path / ".run.nc.checkpoint"
    # long enough (t = 200) never to finish before the signal; the last --t-end wins
    proc = _start(out, "--checkpoint-every", "0.5", "--t-end", "200")
    wait_for(ckpt, proc)                         # the loop runs, the handler is in place
    t_first = checkpoint.read(ckpt)["sim"]["t"]
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "checkpoint" in err and "--resume" in err and "Traceback" not in err
    assert ckpt.exists() and not out.exists()
    t_ckpt = checkpoint.read(ckpt)["sim"]["t"]
    assert t_first <= t_ckpt < 200                # mid-run, by the checkpoint's clock
    # the checkpoint on file is the one written on the signal, at the time it reports
    assert f"stopped by signal {int(signal.SIGTERM)} at t={t_ckpt:.6g};" in err, err


def _cpu_seconds(pid):
    """User + system CPU seconds of a running process (/proc/PID/stat)."""
    fields = open(f"/proc/{pid}/stat").read().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not os.path.exists("/proc/self/stat"), reason="needs /proc")
def test_ctrl_c_in_the_compiled_loop_without_checkpoint_is_one_line(tmp_path):
    """Ctrl-C on a run without --checkpoint-every landed in the compiled loop's clock
    callback: a 20-line traceback ending in SystemError, exit 1. Sent once the run has used
    6 s of CPU (imports and loading the compiled loops take ~2): in the step loop."""
    out = tmp_path / "run.nc"
    # t = 2000: ~40 s of stepping at 0.05 ms a step, never done before the signal (t = 200
    # had been: the run finished in the 6 s)
    proc = _start(out, "--t-end", "2000")
    t0 = time.time()
    while _cpu_seconds(proc.pid) < 6.0:
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 600
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err.strip() == "sphstudy: interrupted; no output written", err
    assert sorted(p.name for p in tmp_path.iterdir()) == []     # no file, no lock


def test_atomic_write_gives_plain_permissions_and_leaves_nothing_on_failure(tmp_path):
    """io.atomic: the file appears whole with the mode a plain open() gives under the umask
    (mkstemp's own is 0600: results unreadable to a group sharing them); a writer that
    fails leaves neither the target nor its temporary file."""
    old = os.umask(0o022)
    try:
        target = tmp_path / "sub" / "table.csv"
        with atomic(target) as tmp:
            assert tmp.endswith(".csv") and not target.exists()
            with open(tmp, "w") as fh:
                fh.write("a,b\n1,2\n")
        assert target.read_text() == "a,b\n1,2\n"
        assert target.stat().st_mode & 0o777 == 0o644
        failed = tmp_path / "failed.nc"
        with pytest.raises(RuntimeError):
            with atomic(failed) as tmp:
                open(tmp, "w").write("half")
                raise RuntimeError("writer died")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]
        assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["table.csv"]
    finally:
        os.umask(old)


# in-process runs, each a fraction of a second (t = 4 at N = 400)
CAVITY = dict(scene="cavity", method="wcsph", n=400, t_end=4.0, dt_mode="cfl", threads=1)


class _Killed(Exception):
    pass


def _checkpoint_at(path, t, monkeypatch, **params):
    """The checkpoint of CAVITY (with params) written at the first chunk at or after t, the
    run killed right after it."""
    save = checkpoint.save

    def save_then_die(path, sim, *args):
        save(path, sim, *args)
        if sim.t >= t:
            raise _Killed

    with monkeypatch.context() as m:
        m.setattr(checkpoint, "save", save_then_die)
        with pytest.raises(_Killed):
            run(**{**CAVITY, **params}, checkpoint=path, checkpoint_every=1e-9)
    return checkpoint.read(path)


def test_resumed_run_times_are_the_totals_of_its_parts(tmp_path, monkeypatch):
    """The checkpoint carries the CPU, wall and step-loop times spent so far (the sampled
    phase times are state); a resumed run's cpu_time_s, wall_time_s, loop_wall_time_s and
    cpu_<phase>_s are the totals: at least the time recorded at the checkpoint plus the
    resumed part, at most that plus the resume's whole time. They covered only the resumed
    part, and the cost figures use them."""
    path = tmp_path / ".run.nc.checkpoint"
    blob = _checkpoint_at(path, 2.0, monkeypatch)
    cpu, wall = time.process_time(), time.perf_counter()
    a = run(**CAVITY, checkpoint=path).attrs
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    before, sim = blob["spent"], blob["sim"]
    assert a["resumed"] == "True" and sim["t"] < a["t_reached"]
    assert before["cpu_time_s"] >= sim["loop_cpu"] > 0 and sim["phase_time"].sum() > 0
    loop_cpu = sum(a[k] for k in timers.NAMES if k in a)       # the phases split the loop
    assert loop_cpu > sim["loop_cpu"] and a["loop_wall_time_s"] > sim["loop_wall"]
    assert (before["cpu_time_s"] + loop_cpu - sim["loop_cpu"] <= a["cpu_time_s"]
            <= before["cpu_time_s"] + cpu)
    assert (before["wall_time_s"] + a["loop_wall_time_s"] - sim["loop_wall"] <= a["wall_time_s"]
            <= before["wall_time_s"] + wall)


def test_checkpoint_resumes_on_another_thread_count(tmp_path, monkeypatch):
    """threads is not in the run's key: results are bitwise the same on any number. (threads
    = 0, "all cores", leaves numba on the one thread the first part set: two threads on a
    busy machine cost seconds.)"""
    path = tmp_path / ".run.nc.checkpoint"
    _checkpoint_at(path, 2.0, monkeypatch)
    a = run(**{**CAVITY, "threads": 0}, checkpoint=path)
    assert a.attrs["resumed"] == "True"
    b = run(**CAVITY)                                   # uninterrupted, one thread
    assert b.attrs["resumed"] == "False" and set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:   # NaN where a quantity is undefined (the indicator at rest)
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


def test_checkpoint_of_another_run_or_source_is_set_aside(tmp_path, monkeypatch, capsys):
    """A checkpoint of another run (other parameters), written by other source code (a file
    made by two codes would claim one) or unreadable does not block the run (an interrupted
    Snakemake job, then a config or code change): one line on stderr, the run starts afresh
    and its own checkpoints replace it."""
    path = tmp_path / ".run.nc.checkpoint"
    other_run = _checkpoint_at(path, 2.0, monkeypatch, t_end=3.0)
    this_run = _checkpoint_at(path, 2.0, monkeypatch)
    cases = {"other parameters": other_run,
             "other source": {**this_run, "source": "0" * 12},
             "unreadable": b"not a checkpoint"}
    for why, data in cases.items():
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            checkpoint.write(path, data)
        capsys.readouterr()
        a = run(**CAVITY, checkpoint=path, checkpoint_every=1e-9).attrs
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and why in err[0] and str(path) in err[0], err
        assert "set aside" in err[0], err
        assert a["resumed"] == "False" and a["t_reached"] == CAVITY["t_end"], why
        own = checkpoint.read(path)
        assert own["source"] == source_digest() and own["sim"]["t"] == CAVITY["t_end"], why


class _Payload:
    """What a crafted pickle would run on loading: it creates the file ``marker``."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_crafted_checkpoint_runs_no_code(tmp_path, monkeypatch, capsys):
    """A checkpoint is never unpickled: a pickle whose loading would run code, an archive
    hiding one in an object array, and a tree naming a callable outside sphstudy's
    namedtuples and dataclasses are each refused with one line (set aside, the run starts
    afresh), and nothing of theirs runs."""
    path = tmp_path / ".run.nc.checkpoint"
    marker = tmp_path / "payload-ran"
    blob = _checkpoint_at(path, 2.0, monkeypatch)
    crafted = {"pickle": lambda: path.write_bytes(pickle.dumps(_Payload(str(marker))))}

    def object_array():
        with open(path, "wb") as fh:
            np.savez(fh, __tree__=np.array('{"array": "a0"}'),
                     a0=np.array([_Payload(str(marker))], dtype=object))

    def foreign_class():
        checkpoint.write(path, blob)
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["__tree__"] = np.array(str(arrays["__tree__"]).replace(
            "sphstudy.core.lists:Fluid", "os:system", 1))
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)

    crafted.update({"object array": object_array, "foreign class": foreign_class})
    for how, make in crafted.items():
        make()
        capsys.readouterr()
        a = run(**CAVITY, checkpoint=path).attrs
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and "unreadable" in err[0] and "set aside" in err[0], (how, err)
        assert a["resumed"] == "False" and not marker.exists(), how
