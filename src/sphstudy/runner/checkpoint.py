"""Checkpoints: the full state of a run, written atomically, so a run can resume exactly.

A checkpoint holds every array the step loop reads (fluid state, ghost and neighbour lists --
their order fixes the summation order, so a resumed run is bitwise the run that was never
stopped -- and the method's state object whole: its stored rates, grid, counters), the clock,
counters, the time spent so far and everything recorded so far. It is taken between output
chunks. On resume, a checkpoint of another run (other parameters), written by other source
code (``sphstudy.source_digest``: a file made by two codes could claim neither) or
unreadable is set aside with one line on stderr: the run starts afresh and its own
checkpoints replace it.
"""
import os
import pickle
import sys

from ..provenance import source_digest
from .io import atomic

STATE = ("fluid", "uniform_mass", "lists", "skin", "t", "steps", "reflection_stats",
         "phase_time", "loop_wall", "loop_cpu", "dt", "status", "method_state")


def path_for(out):
    """Checkpoint file of the run writing ``out``."""
    folder, name = os.path.split(os.path.abspath(os.fspath(out)))
    return os.path.join(folder, f".{name}.checkpoint")


def save(path, sim, recorder, key, spent):
    """Write the checkpoint; spent: the run's times so far ({"cpu_time_s": ..,
    "wall_time_s": ..})."""
    state = {k: getattr(sim, k) for k in STATE}
    blob = {"source": source_digest(), "key": key, "spent": spent, "sim": state,
            "recorder": recorder.__getstate__()}
    with atomic(path) as tmp, open(tmp, "wb") as fh:
        pickle.dump(blob, fh, protocol=pickle.HIGHEST_PROTOCOL)


def load(path, key):
    """The saved blob of the run ``key``, or None: if there is no checkpoint, or if it is of
    another run, of other source code or unreadable (then set aside, see above)."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, "rb") as fh:
            blob = pickle.load(fh)
        source, its_key = blob.get("source", "unknown"), blob.get("key")
    except Exception as err:    # a pickle fails in many ways (a class since renamed, ...)
        return _set_aside(path, f"is unreadable ({type(err).__name__})")
    this = source_digest()
    if source != this:
        return _set_aside(path, f"was written by other source (sphstudy_source {source}, "
                                f"this is {this})")
    if its_key != key:
        return _set_aside(path, "is of a run with other parameters")
    return blob


def _set_aside(path, why):
    print(f"sphstudy: warning: checkpoint {path} {why}: set aside, starting afresh",
          file=sys.stderr)
    return None


def restore(blob, sim, recorder):
    for k, v in blob["sim"].items():
        setattr(sim, k, v)
    recorder.__setstate__(blob["recorder"])
