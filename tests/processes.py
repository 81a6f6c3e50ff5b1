"""Helpers for the tests that run sphstudy in a subprocess."""
import time


def wait_for(path, proc, timeout=600):    # generous: only a hung run takes this long
    """Wait until ``path`` exists (the run's first checkpoint, say), failing if the process
    ``proc`` ends first or ``timeout`` seconds pass."""
    t0 = time.time()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout
        time.sleep(0.05)
