"""The public entry points: ``run()``, one simulation (parameters checked by ``params``) and
its Dataset; ``plan()``, what a run would take."""
import time

import numba

from ..flows import diagnostics
from ..provenance import versions
from . import checkpoint as ckpt
from . import guard, timers
from .io import annotate, attr_value
from .loop import Simulation, integrate, schedule, steps_between
from .params import ParameterError, resolve
from .recorder import Recorder

MAX_STEPS = 10 ** 10


def planned_steps(sim):
    """(dt, the number of steps to t_end) of a new run: each interval between stopping times
    in equal steps no longer than dt, as ``loop.integrate`` takes them. ParameterError if
    that is more than MAX_STEPS."""
    prm = sim.prm
    dt = sim.time_step()
    stops = schedule(prm["t_end"], prm["t_out"], prm["n_samples"])
    steps = sum(steps_between(t0, t1, dt) for t0, t1 in zip((0.0, *stops[:-1]), stops))
    if steps > MAX_STEPS:
        source = {"dt": "dt", "paper": "dt_mode = paper", "cfl": "the CFL and viscous "
                  "limits: cfl, visc_cfl, dt_factor, c_factor, Re"}[sim.dt_source()]
        raise ParameterError(
            f"t_end = {prm['t_end']:g} at dt = {dt:.3g} (from {source}) takes {steps:.2g} "
            f"steps, more than {MAX_STEPS:.0e} (at a microsecond or more per step: over 3 "
            f"hours)")
    return dt, steps


def plan(scene="couette", method="wcsph", n=1600, **params):
    """What ``run`` would do with these arguments, without running it: the time step, the
    number of steps to t_end (``planned_steps``) and the run's scales."""
    sc, side, prm = resolve(scene, method, n, params)
    sim = Simulation(sc, method, side, prm)
    sim.dt, steps = planned_steps(sim)
    out = {"scene": sc.name, "method": method, "n_particles": sim.n, "dt": sim.dt,
           "n_steps": steps, "t_end": prm["t_end"], "h": sim.h, "nu": sim.nu}
    out.update(sim.method.plan(sim))
    return out


class Interrupted(Exception):
    """SIGINT/SIGTERM arrived; a checkpoint was written (if checkpointing)."""


def run(scene="couette", method="wcsph", n=1600, progress=False, checkpoint=None,
        checkpoint_every=None, **params):
    """Run one simulation and return its xarray Dataset (see README: Output).

    With ``checkpoint`` (a file path) the run resumes from that checkpoint if it exists,
    writes it every ``checkpoint_every`` wall seconds, on SIGINT/SIGTERM (then raises
    Interrupted). The checkpoint outlives the run: the caller removes it once the output is
    safely written (``sphstudy run`` does), so a failed write loses no work. One of another
    run or other source code is set aside (``checkpoint.load``). A resumed run's times
    (cpu_time_s, wall_time_s, loop_wall_time_s, cpu_<phase>_s) are the totals of its parts.
    """
    sc, side, prm = resolve(scene, method, n, params)
    if prm["threads"]:
        numba.set_num_threads(min(prm["threads"], numba.config.NUMBA_NUM_THREADS))
    cpu0, wall0 = time.process_time(), time.perf_counter()
    sim = Simulation(sc, method, side, prm)
    planned_steps(sim)                          # refuse a run of more than MAX_STEPS
    rec = Recorder(sim)
    # not threads: a run's results are bitwise the same on any number of threads
    key = repr((sc.name, method, side, sorted(kv for kv in prm.items() if kv[0] != "threads")))
    blob = None if checkpoint is None else ckpt.load(checkpoint, key)
    resumed = blob is not None
    before = {"cpu_time_s": 0.0, "wall_time_s": 0.0}    # spent before the checkpoint
    if resumed:
        ckpt.restore(blob, sim, rec)
        before = blob["spent"]

    def spent():
        """The run's CPU and wall seconds so far, those before its checkpoint included."""
        return {"cpu_time_s": before["cpu_time_s"] + time.process_time() - cpu0,
                "wall_time_s": before["wall_time_s"] + time.perf_counter() - wall0}

    on_chunk, stop = _checkpointer(checkpoint, checkpoint_every, sim, rec, key, spent)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=prm["t_end"], unit="t", delay=2.0, leave=False,
                   bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}]")
    try:
        loop_s = integrate(sim, prm["t_end"], prm["t_out"], prm["n_samples"], rec, bar,
                           resumed, on_chunk, rec.steady_test(prm["stop_at_steady"]))
    finally:
        stop()
        if bar is not None:
            bar.close()
    ds = rec.dataset()
    ds["steady_indicator"] = (("time",), diagnostics.steady_indicator(
        ds["time"].values, ds["kinetic_energy"].values, rec.steady_window))
    attrs = {
        "scene": sc.name, "method": method, "n_particles": sim.n, "dt": sim.dt,
        # dt is the largest step: each interval between stopping times (samples, outputs) is
        # split into equal steps no longer than dt, so the mean step can be shorter
        "dt_mean": sim.t / max(sim.steps, 1),
        "n_steps": sim.steps, "t_end": prm["t_end"], "t_reached": sim.t, "h": sim.h,
        "dx": sim.dx, "nu": sim.nu, "Re": prm["Re"], "U": sc.U, "L": sc.L,
        **spent(), "loop_wall_time_s": loop_s, "status": sim.status, **versions(),
        "threads": numba.get_num_threads(),
        "description": sc.description, "resumed": str(resumed),
        "stopped_at_steady": sim.stopped_steady_at,
        "variant": prm["variant"],
        **guard.reflection_attributes(sim.reflection_stats, sim.dx, sc.U),
    }
    attrs.update(sim.method.attributes(sim))
    attrs.update(timers.split(sim.phase_time, sim.loop_cpu, sim.method.phases))
    attrs.update({f"param_{k}": attr_value(v) for k, v in prm.items()})
    ds.attrs.update(attrs)
    if sc.summary is not None and sim.status == "completed":
        ds.attrs.update(sc.summary(ds, sim))
    return annotate(ds)


def _checkpointer(path, every, sim, rec, key, spent):
    """(on_chunk callback, cleanup): periodic and on-signal checkpoints; spent() gives the
    times spent so far that they record."""
    import signal

    if path is None:
        return None, lambda: None
    state = {"last": time.perf_counter(), "signal": None}

    def handler(signum, frame):
        state["signal"] = signum

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}

    def on_chunk(sim):
        due = every is not None and time.perf_counter() - state["last"] >= every
        if due or state["signal"] is not None:
            ckpt.save(path, sim, rec, key, spent())
            state["last"] = time.perf_counter()
        if state["signal"] is not None:
            raise Interrupted(f"stopped by signal {state['signal']} at t={sim.t:.6g}; "
                              f"checkpoint {path}")

    def stop():
        for s, h in old.items():
            signal.signal(s, h)

    return on_chunk, stop
