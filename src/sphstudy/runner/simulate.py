"""The public entry points: ``run()``, one simulation (parameters checked by ``params``) and
its Dataset; ``plan()``, what a run would take."""
import signal
import sys
import threading
import time
from pathlib import Path

import numba

from ..flows import diagnostics
from ..provenance import versions
from . import checkpoint as ckpt
from . import guard, timers
from .io import annotate, attr_value
from .loop import Scales, Simulation, integrate, planned_steps
from .params import resolve
from .recorder import Recorder


def plan(scene="couette", method="wcsph", n=1600, **params):
    """What ``run`` would do with these arguments, without running it: the time step, the
    number of steps to t_end (``loop.planned_steps``) and the run's scales. Nothing is
    allocated or compiled (``loop.Scales``): a plan of 1e7 particles takes no memory."""
    sc, side, prm = resolve(scene, method, n, params)
    from ..methods import METHODS
    kind = Scales if METHODS[method].plans_without_state else Simulation
    scales = kind(sc, method, side, prm)
    scales.dt, steps = planned_steps(scales)
    out = {"scene": sc.name, "method": method, "n_particles": scales.n, "dt": scales.dt,
           "n_steps": steps, "t_end": prm["t_end"], "h": scales.h, "nu": scales.nu}
    out.update(scales.method.plan(scales))
    return out


def warn(message):
    """One line on stderr: what the run changed or found that the caller did not ask for."""
    print(f"sphstudy: warning: {message}", file=sys.stderr)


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
        cores = numba.config.NUMBA_NUM_THREADS
        if prm["threads"] > cores:
            warn(f"threads = {prm['threads']} is more than the {cores} numba can use here: "
                 f"running on {cores}")
        numba.set_num_threads(min(prm["threads"], cores))
    with _Signals(checkpoint is not None) as signals:
        return _run(sc, method, side, prm, progress, checkpoint, checkpoint_every, signals)


def _run(sc, method, side, prm, progress, checkpoint, checkpoint_every, signals):
    """``run`` once its parameters are resolved, under its signal handlers."""
    cpu0, wall0, compile0 = time.process_time(), time.perf_counter(), timers.COMPILE.cpu
    if progress and _cold_cache(method):
        print(f"sphstudy: compiling the {method} step loops (the first run of this code: "
              "about a minute; cached after)", file=sys.stderr)
    sim = Simulation(sc, method, side, prm)
    if not sim.method.plans_without_state:
        planned_steps(sim)              # refuse a run of more than MAX_STEPS (resolve could not)
    rec = Recorder(sim)
    # not threads: a run's results are bitwise the same on any number of threads
    key = repr((sc.name, method, side, sorted(kv for kv in prm.items() if kv[0] != "threads")))
    blob = None if checkpoint is None else ckpt.load(checkpoint, key)
    resumed = blob is not None
    # the times spent before the checkpoint (a checkpoint of other code is set aside)
    before = {"cpu_time_s": 0.0, "wall_time_s": 0.0, "compile_cpu_s": 0.0}
    if resumed:
        ckpt.restore(blob, sim, rec)
        before = blob["spent"]

    def spent():
        """The run's CPU and wall seconds so far, those before its checkpoint included;
        the CPU seconds without numba's compiling (``timers.COMPILE``), which is
        ``compile_cpu_s`` (the wall seconds include it)."""
        compiling = timers.COMPILE.cpu - compile0
        return {"cpu_time_s": before["cpu_time_s"] + time.process_time() - cpu0 - compiling,
                "wall_time_s": before["wall_time_s"] + time.perf_counter() - wall0,
                "compile_cpu_s": before["compile_cpu_s"] + compiling}

    on_chunk = _checkpointer(checkpoint, checkpoint_every, sim, rec, key, spent, signals)
    bar = _Progress(prm["t_end"]) if progress else None
    signals.in_loop = True
    try:
        loop_s = integrate(sim, prm["t_end"], prm["t_out"], prm["n_samples"], rec, bar,
                           resumed, on_chunk, rec.steady_test(prm["stop_at_steady"]))
    finally:
        signals.in_loop = False
        if bar is not None:
            bar.close()
    if signals.received is not None:    # asked for in the last steps, or kept (diverged)
        raise KeyboardInterrupt(f"signal {signals.received}")
    ds = rec.dataset()
    ds["steady_indicator"] = (("t_sample",), diagnostics.steady_indicator(
        ds["t_sample"].values, ds["kinetic_energy"].values, rec.steady_window))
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
        **guard.reflection_attributes(sim.reflection_stats, sim.reflected, sim.dx, sc.U),
    }
    attrs.update(sim.method.attributes(sim))
    attrs.update(timers.split(sim.phase_time, sim.loop_cpu, sim.method.phases))
    attrs.update({f"param_{k}": attr_value(v) for k, v in prm.items()})
    ds.attrs.update(attrs)
    if sc.summary is not None and sim.status == "completed":
        ds.attrs.update(sc.summary(ds, sim))
    return annotate(ds, f"sphstudy: {sc.name} flow, {method}, N = {sim.n}, Re = {prm['Re']:g}")


def _cold_cache(method):
    """Whether numba has no cached step loop of ``method`` for this source yet (its first
    run compiles them: about a minute of silence otherwise)."""
    from ..methods import METHODS
    module = type(METHODS[method]).__module__.rpartition(".")[2]
    return not any(Path(numba.config.CACHE_DIR).glob(f"*/{module}.*.nbc"))


class _Progress:
    """The progress bar (tqdm) ``integrate`` updates, made at the first update after the
    first chunk: that chunk includes compiling the loops, which would make the bar's rate
    and ETA (hours at 0 %) meaningless."""

    def __init__(self, total):
        self.total, self.n, self.updates, self.bar = total, 0.0, 0, None

    def update(self, dt):
        self.n += dt
        self.updates += 1
        if self.bar is None and self.updates > 2:      # the first two: start, first chunk
            from tqdm import tqdm
            self.bar = tqdm(total=self.total, initial=self.n, unit="t", delay=2.0,
                            leave=False, bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} "
                                                    "[{elapsed}<{remaining}]")
        elif self.bar is not None:
            self.bar.update(dt)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class _Signals:
    """SIGINT and SIGTERM while a run lasts, handled wherever they land.

    Outside the step loop the signal stops the run at once, as KeyboardInterrupt. Inside it
    the handler must not raise: it runs wherever the compiled loop calls back into Python
    (the sampled clock, numba's own unpickling of constants), and an exception raised there
    by a handler came out as numba's SystemError, a traceback. So it asks for the stop
    (``timers.STOP``) and ``timers.now``, the sampled clock, raises it within EVERY steps
    (``run`` raises it too if the loop ends first). While numba compiles the loops (pure
    Python, a minute on a cold cache) it stops at once. With checkpointing, the first
    signal in the loop is kept until the chunk ends: the checkpointer then writes the
    checkpoint and raises Interrupted; a second one stops as above. The previous handlers
    come back when the run ends (a run outside the main thread leaves signals alone: Python
    allows no handler there).

    A stop raised where Python cannot pass it on (a callback from C: llvmlite's object-cache
    notice while numba compiles, a finalizer) is "ignored" and printed by
    ``sys.unraisablehook`` (1 in 30 random interrupts, benchmarks/interrupt_trials.py): the
    run's hook keeps it quiet and asks for the stop again, where it cannot be lost (the
    checkpointer, or ``timers.STOP``)."""

    def __init__(self, checkpointing):
        self.checkpointing, self.in_loop, self.received = checkpointing, False, None
        self.old, self.old_hook = {}, None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self.old = {s: signal.signal(s, self.handler) for s in (signal.SIGINT,
                                                                    signal.SIGTERM)}
            self.old_hook, sys.unraisablehook = sys.unraisablehook, self.unraisable
        return self

    def __exit__(self, *exc):
        for s, h in self.old.items():
            signal.signal(s, h)
        if self.old_hook is not None:
            sys.unraisablehook = self.old_hook
        timers.STOP.exception = None

    def unraisable(self, info):
        """sys.unraisablehook while the run lasts: a stop of this run's handler that was
        swallowed is asked for again, silently; anything else goes to the previous hook."""
        if self.received is not None and isinstance(info.exc_value, KeyboardInterrupt):
            if not self.checkpointing:          # (the checkpointer stops at the chunk's end)
                timers.STOP.exception = info.exc_value
            return
        self.old_hook(info)

    def handler(self, signum, frame):
        first, self.received = self.received is None, signum
        stop = KeyboardInterrupt(f"signal {signum}")
        if not self.in_loop or _compiling(frame):
            raise stop
        if first and self.checkpointing:
            return                          # the checkpointer stops at the chunk's end
        timers.STOP.exception = stop        # timers.now raises it, and numba passes it on


def _compiling(frame):
    """Whether ``frame`` is in numba's compiler (Python all the way down: an exception
    raised there comes out as itself)."""
    while frame is not None:
        name = frame.f_code.co_filename.replace("\\", "/")
        if "/numba/core/" in name and name.endswith(("/compiler.py", "/dispatcher.py",
                                                     "/typed_passes.py", "/caching.py")):
            return True
        frame = frame.f_back
    return False


def _checkpointer(path, every, sim, rec, key, spent, signals):
    """The on_chunk callback of periodic and on-signal checkpoints (None without a
    checkpoint path); spent() gives the times spent so far that they record. A checkpoint
    that cannot be written is warned about once and the run goes on: it loses nothing the
    run itself needs."""
    if path is None:
        return None
    state = {"last": time.perf_counter(), "failed": None}

    def save():
        try:
            ckpt.save(path, sim, rec, key, spent())
            return True
        except OSError as err:      # a full disk, a folder gone, no permission
            if state["failed"] is None:
                warn(f"cannot write the checkpoint {path} ({type(err).__name__}: {err}); "
                     "the run goes on without it")
            state["failed"] = err
            return False
        finally:
            state["last"] = time.perf_counter()

    def on_chunk(sim):
        due = every is not None and time.perf_counter() - state["last"] >= every
        if signals.received is not None:
            where = f"checkpoint {path}" if save() else "no checkpoint written"
            raise Interrupted(f"stopped by signal {signals.received} at t={sim.t:.6g}; "
                              f"{where}")
        if due:
            save()

    return on_chunk
