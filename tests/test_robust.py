"""Robust runs: kill and resume bitwise, signals, no half-written results."""
import os
import pickle
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from sphstudy import __version__, checkpoint
from sphstudy.io import atomic

# t = 30: ~2 s of stepping after the first checkpoint, so a kill up to 0.8 s after it comes
# mid-run (at t = 12 the run took 0.75 s in all and a late kill failed the test by chance)
RUN = [sys.executable, "-m", "sphstudy.cli", "run", "--scene", "cavity", "--n", "400",
       "--t-end", "30", "--set", "dt_mode=cfl", "--threads", "1", "--quiet"]


def _start(out, *extra):
    return subprocess.Popen([*RUN, *extra, "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(path, proc, timeout=120):
    t0 = time.time()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout
        time.sleep(0.05)


def test_sigkill_then_resume_is_bitwise_the_uninterrupted_run(tmp_path):
    out = tmp_path / "run.nc"
    ckpt = tmp_path / ".run.nc.checkpoint"
    proc = _start(out, "--checkpoint-every", "0.3")
    _wait_for(ckpt, proc)
    time.sleep(random.uniform(0.0, 0.8))          # a random moment after the first one
    assert proc.poll() is None                    # still running: the kill is mid-run
    proc.kill()
    proc.wait()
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
    proc = _start(out, "--checkpoint-every", "1000", "--t-end", "200")
    time.sleep(4.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "checkpoint" in err and "--resume" in err and "Traceback" not in err
    assert ckpt.exists() and not out.exists()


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


def test_checkpoint_of_other_state_is_refused(tmp_path):
    """A checkpoint that lacks an entry of checkpoint.STATE (written by code that kept
    other state, e.g. a reflection count instead of reflection_stats) is refused, not
    restored with that entry silently started afresh."""
    path = tmp_path / "old.checkpoint"
    state = {k: None for k in checkpoint.STATE if k != "reflection_stats"}
    state["reflections"] = 3
    with open(path, "wb") as fh:
        pickle.dump({"version": __version__, "key": "k", "sim": state, "recorder": {}}, fh)
    with pytest.raises(ValueError, match="another run or version"):
        checkpoint.load(path, "k")
    state["reflection_stats"] = None
    with open(path, "wb") as fh:
        pickle.dump({"version": __version__, "key": "k", "sim": state, "recorder": {}}, fh)
    assert checkpoint.load(path, "k")["sim"]["reflections"] == 3
