"""The numba disk cache: keyed by the package source, old versions pruned."""
import hashlib
import os
import shutil
import time
from pathlib import Path

import sphstudy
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
