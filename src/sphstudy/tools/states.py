"""The particle states a run file holds: the final one (``x`` ... ``p``) and, in a file
written with ``snapshots=true``, one per output time (``x_out`` ... ``p_out``); what
``view`` draws and ``export`` writes."""
import numpy as np

from ..runner.io import PARTICLE


class NoParticles(ValueError):
    """The file holds no particles (a reference file, or not a run file)."""


def final_state(ds):
    """(t_reached, {name: values}) of the particles at the end of the run."""
    if not all(name in ds for name in PARTICLE):
        raise NoParticles("the file holds no particles (x, y, u, v, rho, p): a run file of "
                          "sphstudy run is needed")
    return float(ds.attrs.get("t_reached", np.nan)), {n: ds[n].values for n in PARTICLE}


def states(ds):
    """(time, {name: values}) of every particle state the file holds, in time order: the
    snapshots, or the final state alone in a file without them."""
    end = final_state(ds)           # and NoParticles in a file without particles
    if "x_out" not in ds:
        return [end]
    return [(float(t), {n: ds[f"{n}_out"].values[k] for n in PARTICLE})
            for k, t in enumerate(ds["t_out"].values)]
