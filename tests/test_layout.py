"""The code's shape, checked: named state into compiled code, short signatures, named term
selections, and layers that import without side effects."""
import ast
import importlib
import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import sphstudy
from compiled import compiled_functions

PKG = Path(sphstudy.__file__).parent
MAX_PARAMETERS = 12
# the pair-sum routines, whose term selections must be named at every call
PAIR_SUMS = {"pair_rates", "_partner", "_pair", "kernel_sums", "grid_sums",
             "concentration_gradient", "velocity_gradient"}


def _compiled():
    """{qualified name: parameter count} of every compiled function the package defines."""
    return {name: len(inspect.signature(obj.py_func).parameters)
            for name, obj in compiled_functions().items()}


def test_no_compiled_function_takes_more_than_twelve_parameters():
    found = _compiled()
    assert len(found) > 40 and "sphstudy.core.pairs.pair_rates" in found
    assert {k: v for k, v in found.items() if v > MAX_PARAMETERS} == {}


def test_no_positional_state_and_no_bare_flags_to_the_pair_sums():
    """No tuple read by position as the old neighbour list was (``nb[5]``), and no call of
    a pair-sum routine passing True or False positionally."""
    bare = []
    for path in PKG.rglob("*.py"):
        text = path.read_text()
        assert "nb[" not in text, path
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Call):
                name = getattr(node.func, "id", getattr(node.func, "attr", None))
                if name in PAIR_SUMS and any(isinstance(a, ast.Constant)
                                             and isinstance(a.value, bool) for a in node.args):
                    bare.append(f"{path.name}:{node.lineno}")
    assert bare == []


def test_the_layers_import_without_side_effects():
    """Each layer imports in a fresh process without setting matplotlib's backend or
    importing the study layer's config validator (jsonschema) outside it."""
    code = ("import sys, matplotlib\n"
            "def refuse(*a, **k): raise SystemExit('matplotlib.use called at import')\n"
            "matplotlib.use = refuse\n"
            "import sphstudy, sphstudy.core, sphstudy.methods, sphstudy.flows\n"
            "import sphstudy.runner.cli, sphstudy.runner.simulate\n"
            "assert 'jsonschema' not in sys.modules\n"
            "import sphstudy.study.plots, sphstudy.study.tables, sphstudy.study.campaigns\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_every_relative_import_resolves():
    """Imports inside functions are not run by importing the module: each relative import's
    module must exist (a moved module would otherwise fail only when that function runs)."""
    missing = []
    for path in PKG.rglob("*.py"):
        package = ".".join(("sphstudy", *path.relative_to(PKG).parent.parts))
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                name = f"{base}.{node.module}" if node.module else base
                if importlib.util.find_spec(name) is None:
                    missing.append(f"{path.relative_to(PKG)}:{node.lineno} {name}")
    assert missing == []
