"""Checkpoints: the full state of a run, written atomically, so a run can resume exactly.

A checkpoint holds every array the step loop reads (fluid state, ghost and neighbour lists --
their order fixes the summation order, so a resumed run is bitwise the run that was never
stopped -- and the method's state object whole: its stored rates, grid, counters), the clock,
counters, the time spent so far and everything recorded so far. It is taken between output
chunks. On resume, a checkpoint of another run (other parameters), written by other source
code (``sphstudy.source_digest``: a file made by two codes could claim neither) or
unreadable is set aside with one line on stderr: the run starts afresh and its own
checkpoints replace it.

The file is a NumPy ``.npz`` archive read with ``allow_pickle=False``: the arrays, and one
JSON document (entry ``__tree__``) saying how they nest. Only what that document can name
comes back: numbers, strings, None, lists, tuples, dicts, arrays of plain dtypes, and the
namedtuples and dataclasses of sphstudy's own, already imported, modules. Nothing a
checkpoint holds can run code on ``--resume`` (a pickle could, and the pipeline always
resumes).
"""
import dataclasses
import json
import os
import sys

import numpy as np

from ..provenance import source_digest
from .io import atomic

STATE = ("fluid", "uniform_mass", "lists", "skin", "t", "steps", "reflection_stats",
         "reflected", "phase_time", "loop_wall", "loop_cpu", "dt", "status", "method_state")
TREE = "__tree__"


def path_for(out):
    """Checkpoint file of the run writing ``out``."""
    folder, name = os.path.split(os.path.abspath(os.fspath(out)))
    return os.path.join(folder, f".{name}.checkpoint")


def _name(cls):
    return f"{cls.__module__}:{cls.__qualname__}"


def _encode(obj, arrays):
    """obj as JSON, its arrays moved into ``arrays`` (TypeError for anything else)."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return {"float": float(obj).hex()}          # exact, and inf / nan too
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise TypeError("checkpoint: an array of Python objects cannot be stored")
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"array": key}
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return {"namedtuple": _name(type(obj)), "items": [_encode(v, arrays) for v in obj]}
    if isinstance(obj, tuple):
        return {"tuple": [_encode(v, arrays) for v in obj]}
    if isinstance(obj, list):
        return [_encode(v, arrays) for v in obj]
    if isinstance(obj, dict):
        if not all(isinstance(k, str) for k in obj):
            raise TypeError("checkpoint: dict keys must be strings")
        return {"dict": {k: _encode(v, arrays) for k, v in obj.items()}}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"dataclass": _name(type(obj)),
                "fields": {f.name: _encode(getattr(obj, f.name), arrays)
                           for f in dataclasses.fields(obj)}}
    raise TypeError(f"checkpoint: cannot store a {type(obj).__name__}")


def _class(name, kind):
    """The namedtuple or dataclass ``name`` of a sphstudy module already imported (no
    import: a checkpoint must not make this process run a module); ValueError else."""
    module, _, qualname = str(name).partition(":")
    if not (module == "sphstudy" or module.startswith("sphstudy.")) or module not in sys.modules:
        raise ValueError(f"checkpoint names a class outside sphstudy: {name}")
    cls = sys.modules[module]
    for part in qualname.split("."):
        cls = getattr(cls, part, None)
    ok = (isinstance(cls, type) and (issubclass(cls, tuple) and hasattr(cls, "_fields")
                                     if kind == "namedtuple" else dataclasses.is_dataclass(cls)))
    if not ok:
        raise ValueError(f"checkpoint names no {kind}: {name}")
    return cls


def _decode(node, arrays):
    if node is None or isinstance(node, (bool, int, str)):
        return node
    if isinstance(node, list):
        return [_decode(v, arrays) for v in node]
    if not isinstance(node, dict) or len(node) not in (1, 2):
        raise ValueError("checkpoint: malformed tree")
    if "float" in node:
        return float.fromhex(node["float"])
    if "array" in node:
        return arrays[node["array"]]
    if "tuple" in node:
        return tuple(_decode(v, arrays) for v in node["tuple"])
    if "dict" in node:
        return {str(k): _decode(v, arrays) for k, v in node["dict"].items()}
    if "namedtuple" in node:
        return _class(node["namedtuple"], "namedtuple")(*(_decode(v, arrays)
                                                         for v in node["items"]))
    if "dataclass" in node:
        return _class(node["dataclass"], "dataclass")(**{k: _decode(v, arrays)
                                                        for k, v in node["fields"].items()})
    raise ValueError("checkpoint: malformed tree")


def write(path, blob):
    """Write ``blob`` (the types the module docstring lists) to ``path``, atomically."""
    arrays = {}
    tree = json.dumps(_encode(blob, arrays))
    with atomic(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **{TREE: np.array(tree)}, **arrays)


def read(path):
    """The blob written to ``path`` (ValueError, OSError and the like if it is none)."""
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    return _decode(json.loads(str(arrays.pop(TREE))), arrays)


def save(path, sim, recorder, key, spent):
    """Write the checkpoint; spent: the run's times so far ({"cpu_time_s": ..,
    "wall_time_s": ..})."""
    write(path, {"source": source_digest(), "key": key, "spent": spent,
                 "sim": {k: getattr(sim, k) for k in STATE},
                 "recorder": recorder.__getstate__()})


def load(path, key):
    """The saved blob of the run ``key``, or None: if there is no checkpoint, or if it is of
    another run, of other source code or unreadable (then set aside, see above)."""
    if not os.path.exists(path):
        return None
    try:
        blob = read(path)
        source, its_key = blob.get("source", "unknown"), blob.get("key")
    except Exception as err:    # a damaged or foreign file fails in many ways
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
