"""The numba disk cache: keyed by the package source, old versions pruned."""
import os
import time

import sphstudy


def test_cache_dir_is_keyed_by_the_package_source():
    d = sphstudy._numba_cache_dir()
    assert os.path.basename(d).startswith("numba-") and d == sphstudy._numba_cache_dir()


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
    sphstudy._prune_numba_caches(str(tmp_path / "numba-cur"))
    left = sorted(p.name[6:] for p in tmp_path.iterdir())
    assert left == ["a", "cur", "young"]
    sphstudy._prune_numba_caches(str(tmp_path / "numba-cur"), keep=0)
    assert sorted(p.name[6:] for p in tmp_path.iterdir()) == ["cur", "young"]
