"""The public entry point ``run()``: parameter defaults and validation, one simulation,
its Dataset."""
import difflib
import math
import operator
import time

import numba
import numpy as np
import xarray as xr

from . import diagnostics, timers
from . import checkpoint as ckpt
from .io import annotate, attr_value, versions
from .scenes import SCENES
from .solver import CORNERS, METHODS, VISCOUS, Simulation, integrate, schedule, steps_between

# Every parameter: (default, meaning). The defaults are the paper's scheme. h/dx is not
# stated in the paper; 2.0 reproduces its Couette density RMS (~0.7 permil, Fig. 5) -- see
# docs/architecture.md for the measurements behind it. `sphstudy params` prints this table.
PARAMETERS = {
    "h_factor": (2.0, "smoothing length h / particle spacing dx"),
    "c_factor": (10.0, "WCSPH sound speed c / U (paper: c >= 10 max|u|)"),
    "gamma": (7.0, "Tait exponent of (4.1)"),
    "rho0": (1.0, "reference density"),
    "eta2_factor": (0.01, "eta^2 / h^2 in the viscous term (3.13)"),
    "viscous": ("cleary", "viscous term: cleary, (3.13) of the paper; morris, Morris et al. "
                          "(1997)"),
    "viscous_normalise": (False, "scale the viscous operator to be exact for quadratics on "
                                 "the lattice"),
    "density": ("continuity", "WCSPH density: continuity (3.8) or summation (3.9)"),
    "integrator": ("auto", "WCSPH: kdk (two pair passes per step), ab3 (one), auto (ab3 "
                           "where stable with margin 2, e.g. the paper's cavity dt; else kdk)"),
    "corner": ("paper", "velocity of the corner images: paper, (5.2) as printed; lid, exact "
                        "on the moving lid"),
    "Re": (None, "Reynolds number (None: the scene's)"),
    "t_end": (None, "end time (None: the scene's)"),
    "t_out": (None, "profile output times, comma-separated (None: the scene's); t_end is "
                    "always one"),
    "dt": (None, "fixed time step; overrides dt_mode"),
    "dt_mode": ("paper", "paper (the paper's dt where it gives one, else cfl) or cfl"),
    "dt_factor": (1.0, "dt / the CFL dt, in cfl mode"),
    "cfl": (0.25, "dt <= cfl h / (c + U) (WCSPH) or cfl h / U (ISPH)"),
    "visc_cfl": (None, "dt <= visc_cfl h^2 / nu (None: the viscous operator's, 0.03 or "
                       "0.125)"),
    "skin_factor": (0.05, "Verlet skin / h (speed only: results do not depend on it)"),
    "n_samples": (100, "time-series samples between 0 and t_end"),
    "poisson_solver": ("spectral", "ISPH grid solver: spectral (exact, fast) or sor (the "
                                   "paper's iterative one)"),
    "poisson_tol": (1e-6, "SOR relative-residual tolerance"),
    "poisson_max_iter": (20000, "SOR iteration cap (hits are counted in poisson_cap_hits)"),
    "sor_omega": (0.0, "SOR over-relaxation (0: the optimum for the grid)"),
    "delta": (0.0, "WCSPH delta-SPH density diffusion coefficient (0.1 typical; 0: off)"),
    "shifting": (0.0, "particle shifting, D = shifting h U dt (2 typical; 0: off)"),
    "density_correction": (0.0, "ISPH Pozorski-Wawrenczuk density source, relaxation per "
                                "step (0: off)"),
    "isph_divergence": ("sph", "ISPH source of (4.7): sph, (3.8) at the nodes over fluid and "
                               "ghosts; grid, face balance of Shepard node velocities"),
    "isph_gradient": ("sph", "ISPH correction (4.5): sph, (3.12) of p; grid, the grid's face "
                             "gradients"),
    "background_pressure": (0.0, "ISPH with the sph gradient: p_b / (rho0 U^2) added above "
                                 "min p"),
    "grid_factor": (0.5, "Poisson grid nodes per side / particles per side (0.5: N/4 nodes)"),
    "rho_dev_max": (0.2, "guard: the run stops once |rho/rho0 - 1| exceeds this (WCSPH)"),
    "ke_factor": (4.0, "guard: the run stops once E exceeds this times M U^2 / 2"),
    "stop_at_steady": (0.0, "end at the first sample where the steady-state indicator (the "
                            "slope of E over the last 10 % of t_end, over E) is below this "
                            "(0: run to t_end)"),
    "threads": (0, "numba threads (0: all cores)"),
    "variant": ("paper", "name of the option set (a label in the output, no physics)"),
}
DEFAULTS = {key: default for key, (default, _) in PARAMETERS.items()}
BOOLEAN = {"viscous_normalise"}
CHOICES = {"viscous": tuple(VISCOUS), "density": ("continuity", "summation"),
           "corner": tuple(CORNERS), "dt_mode": ("paper", "cfl"),
           "poisson_solver": ("spectral", "sor"), "isph_divergence": ("grid", "sph"),
           "isph_gradient": ("grid", "sph"), "integrator": ("auto", "kdk", "ab3")}
INTEGER = {"n_samples", "poisson_max_iter", "threads"}
_POSITIVE = ((">", 0, ""),)
_NONNEGATIVE = ((">=", 0, ""),)
# The bounds of every numeric parameter: (comparison, value, why), the reason given where
# the bound is more than a sign
RANGES = {
    **dict.fromkeys(("c_factor", "gamma", "rho0", "Re", "t_end", "dt", "dt_factor", "cfl",
                     "visc_cfl", "skin_factor", "poisson_tol", "grid_factor", "rho_dev_max",
                     "ke_factor", "poisson_max_iter"), _POSITIVE),
    **dict.fromkeys(("background_pressure", "stop_at_steady", "delta", "shifting",
                     "density_correction", "threads"), _NONNEGATIVE),
    "eta2_factor": ((">", 0, "(3.13) divides by r^2 + eta^2, and r = 0 at a wall"),),
    "h_factor": ((">=", 1, "below h = dx the support 2h holds almost no neighbours"),),
    "n_samples": ((">=", 1, ""), ("<=", 10 ** 6, "each sample ends a step and stores a row")),
    "sor_omega": ((">=", 0, ""), ("<", 2, "0 takes the optimum; SOR diverges for 2 and above")),
}
_COMPARE = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}


MAX_PARTICLES = 10 ** 7
MAX_STEPS = 10 ** 10


class ParameterError(ValueError):
    """Bad input; the message names the parameter."""


def convert(key, value):
    """Parse a --set string (or check a Python value) for parameter ``key``."""
    if key not in DEFAULTS:
        close = difflib.get_close_matches(str(key), DEFAULTS, n=3)
        hint = f"did you mean {' or '.join(close)}? " if close else ""
        raise ParameterError(f"unknown parameter '{key}' ({hint}sphstudy params lists "
                             "them all)")
    if key == "variant":
        if not (isinstance(value, str) and value.replace("_", "").isalnum()):
            raise ParameterError(f"variant must be a name of letters, digits and _, got {value!r}")
        return value
    if key in CHOICES:
        if value not in CHOICES[key]:
            raise ParameterError(f"{key} must be one of {', '.join(CHOICES[key])}, got {value!r}")
        return value
    if key in BOOLEAN:
        text = str(value).lower()
        if text not in ("true", "false", "1", "0", "yes", "no"):
            raise ParameterError(f"{key} must be true or false, got {value!r}")
        return text in ("true", "1", "yes")
    if value is None or (isinstance(value, str) and value.lower() == "none"):
        if DEFAULTS[key] is None:
            return None
        raise ParameterError(f"{key} needs a value")
    if key == "t_out":
        items = value.split(",") if isinstance(value, str) else list(value)
        try:
            times = tuple(float(v) for v in items)
        except (TypeError, ValueError):
            times = (math.nan,)
        if not all(math.isfinite(t) for t in times):
            raise ParameterError(f"t_out must be finite numbers separated by commas, got "
                                 f"{value!r}")
        return times
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{key} must be a number, got {value!r}")
    if isinstance(value, bool) or not math.isfinite(number):
        raise ParameterError(f"{key} must be a finite number, got {value!r}")
    if key in INTEGER:
        if number != int(number):
            raise ParameterError(f"{key} must be an integer, got {value!r}")
        number = int(number)
    for op, bound, why in RANGES[key]:
        if not _COMPARE[op](number, bound):
            reason = f" ({why})" if why else ""
            raise ParameterError(f"{key} must be {op} {bound:g}{reason}, got {value!r}")
    return number


def allowed(key):
    """What parameter ``key`` accepts, in words (``sphstudy params``)."""
    if key in CHOICES:
        return " | ".join(CHOICES[key])
    if key in BOOLEAN:
        return "true | false"
    if key == "t_out":
        return "numbers, comma-separated"
    if key == "variant":
        return "letters, digits and _"
    bounds = ", ".join(f"{op} {bound:g}" for op, bound, _ in RANGES[key])
    kind = "integer" if key in INTEGER else "number"
    return f"{kind} {bounds}" + (" or none" if DEFAULTS[key] is None else "")


def particle_side(n):
    """Particles per side of the n-particle lattice; ParameterError unless n is a perfect
    square from 16 to MAX_PARTICLES (the command line, the config and the campaigns all
    check n here)."""
    if isinstance(n, bool) or (isinstance(n, float) and not n.is_integer()):
        raise ParameterError(f"n must be an integer, got {n!r}")
    try:
        n = int(n)
    except (TypeError, ValueError):
        raise ParameterError(f"n must be an integer, got {n!r}")
    side = math.isqrt(n) if n >= 0 else 0
    if n < 16 or side * side != n:
        raise ParameterError(f"n must be a perfect square >= 16, got {n}")
    if n > MAX_PARTICLES:
        raise ParameterError(f"n must be <= {MAX_PARTICLES:.0e} (each particle takes ~1 kB "
                             f"and ~0.2-0.7 us of one core per step), got {n}")
    return side


def resolve(scene, method, n, params):
    """Validated (scene object, particles per side, full parameter dict)."""
    if scene not in SCENES:
        raise ParameterError(f"unknown scene '{scene}' (known: {', '.join(SCENES)})")
    if method not in METHODS:
        raise ParameterError(f"unknown method '{method}' (known: {', '.join(METHODS)})")
    side = particle_side(n)
    sc = SCENES[scene]
    prm = dict(DEFAULTS)
    for key, value in params.items():
        prm[key] = convert(key, value)
    prm["Re"] = prm["Re"] or sc.Re
    prm["t_end"] = prm["t_end"] or sc.t_end
    t_out = prm["t_out"] if prm["t_out"] is not None else sc.t_out
    t_out = tuple(t for t in t_out if t <= prm["t_end"] + 1e-12)
    if prm["t_out"] is not None and len(t_out) < len(prm["t_out"]):
        raise ParameterError(f"t_out must not exceed t_end = {prm['t_end']:g}")
    if any(t < 0 for t in t_out):
        raise ParameterError("t_out must be >= 0")
    prm["t_out"] = tuple(sorted(set(t_out) | {prm["t_end"]}))
    if prm["integrator"] == "ab3" and prm["density"] == "summation":
        raise ParameterError("integrator=ab3 needs density=continuity (summation density "
                             "is a function of the positions, not a rate to integrate)")
    return sc, side, prm


def planned_steps(sim):
    """(dt, the number of steps to t_end) of a new run: each interval between stopping times
    in equal steps no longer than dt, as ``solver.integrate`` takes them. ParameterError if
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
    if method == "wcsph":
        out.update(c=sim.c, integrator=sim.method.choose_integrator(sim))
    return out


class Interrupted(Exception):
    """SIGINT/SIGTERM arrived; a checkpoint was written (if checkpointing)."""


def run(scene="couette", method="wcsph", n=1600, progress=False, checkpoint=None,
        checkpoint_every=None, **params):
    """Run one simulation and return its xarray Dataset (see README: Output).

    With ``checkpoint`` (a file path) the run resumes from that checkpoint if it exists,
    writes it every ``checkpoint_every`` wall seconds, on SIGINT/SIGTERM (then raises
    Interrupted). The checkpoint outlives the run: the caller removes it once the output is
    safely written (``sphstudy run`` does), so a failed write loses no work.
    """
    sc, side, prm = resolve(scene, method, n, params)
    if prm["threads"]:
        numba.set_num_threads(min(prm["threads"], numba.config.NUMBA_NUM_THREADS))
    cpu0, wall0 = time.process_time(), time.perf_counter()
    sim = Simulation(sc, method, side, prm)
    planned_steps(sim)                          # refuse a run of more than MAX_STEPS
    rec = Recorder(sim)
    key = repr((sc.name, method, side, sorted(prm.items())))
    resumed = False
    if checkpoint is not None:
        blob = ckpt.load(checkpoint, key)
        if blob is not None:
            ckpt.restore(blob, sim, rec)
            resumed = True
    on_chunk, stop = _checkpointer(checkpoint, checkpoint_every, sim, rec, key)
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
        "cpu_time_s": time.process_time() - cpu0, "wall_time_s": time.perf_counter() - wall0,
        "loop_wall_time_s": loop_s, "status": sim.status, **versions(),
        "threads": numba.get_num_threads(),
        "description": sc.description, "resumed": str(resumed),
        "stopped_at_steady": getattr(sim, "stopped_steady_at", -1.0),
        "variant": prm["variant"],
    }
    if method == "wcsph":
        attrs["c"] = sim.c
    attrs.update(sim.method.attributes(sim))
    attrs.update(timers.split(sim.phase_time, sim.loop_cpu, sim.method.PHASES))
    attrs.update({f"param_{k}": attr_value(v) for k, v in prm.items()})
    ds.attrs.update(attrs)
    if sc.summary is not None and sim.status == "completed":
        ds.attrs.update(sc.summary(ds, sim))
    return annotate(ds)


def _checkpointer(path, every, sim, rec, key):
    """(on_chunk callback, cleanup): periodic and on-signal checkpoints."""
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
            ckpt.save(path, sim, rec, key)
            state["last"] = time.perf_counter()
        if state["signal"] is not None:
            raise Interrupted(f"stopped by signal {state['signal']} at t={sim.t:.6g}; "
                              f"checkpoint {path}")

    def stop():
        for s, h in old.items():
            signal.signal(s, h)

    return on_chunk, stop


class Recorder:
    """Collects the time series at every sample and the scene's profiles at output times."""

    def steady_test(self, tol):
        """None, or a test of sim at a sample time, before it is recorded: the
        steady-state indicator there is below tol (its window, STEADY_WINDOW of t_end,
        filled)."""
        if not tol:
            return None
        t, e = self.series["time"], self.series["kinetic_energy"]

        def is_steady(sim):
            if sim.t < self.steady_window:
                return False
            return diagnostics.steady_rate(t + [sim.t], e + [diagnostics.kinetic_energy(sim)],
                                           self.steady_window) < tol
        return is_steady

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "sim"}

    def __setstate__(self, state):
        self.__dict__.update(state)

    def __init__(self, sim):
        self.sim = sim
        self.steady_window = diagnostics.STEADY_WINDOW * sim.prm["t_end"]
        self.series = {"time": [], "density_mean": [], "density_rms": [], "kinetic_energy": []}
        self.extra = {}
        self.out_t, self.profiles, self.coords = [], [], {}

    def __call__(self, sim, is_output):
        sim.refresh_ghosts()
        mean, rms = diagnostics.density_stats(sim)
        for k, v in (("time", sim.t), ("density_mean", mean), ("density_rms", rms),
                     ("kinetic_energy", diagnostics.kinetic_energy(sim))):
            self.series[k].append(v)
        for k, v in sim.method.sample(sim).items():
            self.extra.setdefault(k, []).append(v)
        if is_output and sim.scene.profile is not None:
            self.coords, prof = sim.scene.profile(sim)
            self.out_t.append(sim.t)
            self.profiles.append(prof)

    def dataset(self):
        sim = self.sim
        t = np.array(self.series["time"])
        data = {k: (("time",), np.array(v)) for k, v in self.series.items() if k != "time"}
        data.update({k: (("time",), np.array(v)) for k, v in self.extra.items()})
        coords = {"time": t, "particle": np.arange(sim.n)}
        if self.profiles:
            coords["t_out"] = np.array(self.out_t)
            coords.update(self.coords)
            for name, (dims, _) in self.profiles[0].items():
                data[name] = (("t_out",) + dims, np.stack([p[name][1] for p in self.profiles]))
        st = sim.fluid_state()
        for name, values in (("x", st["pos"][:, 0]), ("y", st["pos"][:, 1]),
                             ("u", st["vel"][:, 0]), ("v", st["vel"][:, 1]),
                             ("rho", st["rho"] / sim.rho0), ("p", st["p"])):
            data[name] = (("particle",), values)
        return xr.Dataset(data, coords=coords)
