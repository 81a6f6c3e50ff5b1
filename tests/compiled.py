"""The package's compiled functions, for the tests that check their shape and options."""
import importlib
import pkgutil

import numba

import sphstudy


def compiled_functions():
    """{qualified name: dispatcher} of every numba-compiled function the package defines
    (``__main__`` left out: importing it runs the command line)."""
    found = {}
    for info in pkgutil.walk_packages(sphstudy.__path__, "sphstudy."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if (isinstance(obj, numba.core.dispatcher.Dispatcher)
                    and obj.py_func.__module__ == mod.__name__):
                found[f"{mod.__name__}.{name}"] = obj
    return found
