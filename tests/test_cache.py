"""The numba disk cache: keyed by the package source, old versions pruned."""
import hashlib
import os
import shutil
import time
from pathlib import Path

import sphstudy
from compiled import compiled_functions
from sphstudy import numba_cache

PKG = Path(sphstudy.__file__).parent


def digest_of(directory):
    """The recipe, reimplemented: SHA-1 over the sorted *.py of a directory tree, each
    file's path relative to it (encoded, / separated) then its bytes; the first 12 hex
    digits."""
    sha = hashlib.sha1()
    root = Path(directory)
    for path in sorted(root.rglob("*.py")):
        sha.update(path.relative_to(root).as_posix().encode())
        sha.update(path.read_bytes())
    return sha.hexdigest()[:12]


def test_cache_dir_is_keyed_by_the_package_source(tmp_path):
    d = numba_cache.cache_dir()
    assert d == numba_cache.cache_dir()
    expect = digest_of(PKG)
    assert sphstudy.source_digest() == expect
    assert os.path.basename(d) == "numba-" + expect
    assert Path(d).parent == PKG / "__pycache__"
    # one changed byte in any source file gives another key (so another cache dir)
    copy = tmp_path / "pkg"
    shutil.copytree(PKG, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert digest_of(copy) == expect
    target = copy / "core" / "kernel.py"
    data = bytearray(target.read_bytes())
    data[-1] ^= 1
    target.write_bytes(bytes(data))
    assert digest_of(copy) != expect


def test_prune_keeps_current_recent_and_newest(tmp_path):
    """Of the other versions' directories the two newest stay, and so does any younger
    than a day; the rest go. The current one always stays."""
    now = time.time()
    ages = {"cur": 9e9, "a": 1e6, "b": 2e6, "c": 3e6, "d": 4e6, "young": 3600.0}
    for name, age in ages.items():
        p = tmp_path / f"numba-{name}"
        p.mkdir()
        (p / "f.nbi").write_text("x")
        os.utime(p, (now - age, now - age))
    numba_cache.prune(str(tmp_path / "numba-cur"))
    left = sorted(p.name[6:] for p in tmp_path.iterdir())
    assert left == ["a", "cur", "young"]
    numba_cache.prune(str(tmp_path / "numba-cur"), keep=0)
    assert sorted(p.name[6:] for p in tmp_path.iterdir()) == ["cur", "young"]


def _callees(fn):
    """The compiled functions fn's source names (its nested code objects included)."""
    from numba.core.registry import CPUDispatcher
    codes, out = [fn.py_func.__code__], set()
    while codes:
        code = codes.pop()
        out |= {fn.py_func.__globals__.get(n) for n in code.co_names}
        codes += [c for c in code.co_consts if hasattr(c, "co_names")]
    return {c for c in out if isinstance(c, CPUDispatcher)}


def test_every_cached_caller_of_a_parallel_function_takes_the_parallel_pipeline():
    """numba issues #4807 / #8578: a cached function compiled by the serial pipeline against
    a parallel callee loaded from the cache segfaults when its own cache is loaded (the
    quick study's summary did). Every cached function that reaches a parallel one, directly
    or through others, is compiled with ``numba_cache.CALLS_PARALLEL``, which converts no
    loop."""
    funcs = compiled_functions()
    assert len(funcs) > 40
    parallel = {f for f in funcs.values() if f.targetoptions.get("parallel")}
    assert {"sphstudy.core.pairs.pair_rates", "sphstudy.core.ghosts.update_ghosts"} <= \
        {n for n, f in funcs.items() if f in parallel}
    reach = {}

    def reaches(fn, path=()):
        if fn not in reach:
            reach[fn] = any(c in parallel or (c not in path and reaches(c, path + (fn,)))
                            for c in _callees(fn))
        return reach[fn]

    cached = {f for f in funcs.values() if type(f._cache).__name__ != "NullCache"}
    assert "sphstudy.core.lists.rebuild" in {n for n, f in funcs.items() if f in cached}
    serial = sorted(n for n, f in funcs.items()
                    if f in cached and f not in parallel and reaches(f))
    assert serial == []
    marked = [n for n, f in funcs.items()
              if f.targetoptions.get("parallel") is numba_cache.CALLS_PARALLEL]
    assert "sphstudy.core.lists.rebuild" in marked
    options = numba_cache.CALLS_PARALLEL           # unchanged by the compiles of any test
    assert options.enabled is True
    assert not any(getattr(options, k) for k in (
        "comprehension", "prange", "numpy", "reduction", "setitem", "stencil", "fusion",
        "inplace_binop"))
