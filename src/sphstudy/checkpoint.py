"""Checkpoints: the full state of a run, written atomically, so a run can resume exactly.

A checkpoint holds every array the step loop reads (fluid state, stored rates, ghost and
neighbour lists -- their order fixes the summation order, so a resumed run is bitwise the
run that was never stopped), the clock, counters and everything recorded so far. It is
taken between output chunks; it is refused on resume if the run's parameters differ.
"""
import os
import pickle

from . import __version__
from .io import atomic

STATE = ("pos", "vel", "rho", "p", "m", "uniform_mass", "pid", "acc_p", "acc_v", "drho", "pos_ref",
         "nb", "skin", "t", "steps", "reflection_stats", "phase_time", "dt", "status")
METHOD_STATE = ("pg", "last_iters", "last_res", "cap_hits", "node_cells", "integrator", "hist",
                "ab_state")


def path_for(out):
    """Checkpoint file of the run writing ``out``."""
    folder, name = os.path.split(os.path.abspath(os.fspath(out)))
    return os.path.join(folder, f".{name}.checkpoint")


def save(path, sim, recorder, key):
    state = {k: getattr(sim, k) for k in STATE}
    state.update({k: getattr(sim, k) for k in METHOD_STATE if hasattr(sim, k)})
    blob = {"version": __version__, "key": key, "sim": state,
            "recorder": recorder.__getstate__()}
    with atomic(path) as tmp, open(tmp, "wb") as fh:
        pickle.dump(blob, fh, protocol=pickle.HIGHEST_PROTOCOL)


def load(path, key):
    """The saved blob, or None if there is none; ValueError if it belongs to another run."""
    if not os.path.exists(path):
        return None
    with open(path, "rb") as fh:
        blob = pickle.load(fh)
    # a blob without every STATE entry was written by code whose state differed (the same
    # version string): restored, its missing entries would silently start afresh
    if (blob.get("version") != __version__ or blob.get("key") != key
            or not set(STATE) <= set(blob.get("sim", ()))):
        raise ValueError(f"checkpoint {path} belongs to another run or version; delete it")
    return blob


def restore(blob, sim, recorder):
    for k, v in blob["sim"].items():
        setattr(sim, k, v)
    recorder.__setstate__(blob["recorder"])
