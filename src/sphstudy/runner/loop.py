"""The time loop every method shares, and what it asks of a method.

A method (``Method``: one module per scheme in ``sphstudy.methods``, registered there) takes
its steps inside compiled functions that run many steps per call, so Python only wakes at
sample and output times. ``Simulation`` holds one run: the fluid (``core.lists.Fluid``), its
neighbour lists (``core.lists.Lists``), the constants, the method and the method's own state
object (``method_state``, checkpointed whole); ``integrate`` drives it through the output
schedule, the guard and the timers.
"""
import math
import time
from collections import namedtuple

import numpy as np

from ..core.ghosts import CORNER_LID, CORNER_PAPER, Domain, wrap
from ..core.lattice import lattice_laplacian
from ..core.lists import Fluid, rebuild, refresh
from ..core.pairs import CLEARY, MORRIS, Physics
from . import guard, timers

# operator -> (code, default visc_cfl): lambda dt at 0.50 / 0.83 of the mid-step viscous
# predictor's limit lambda dt < 1 (docs/architecture.md, "Viscous time step")
VISCOUS = {"cleary": (CLEARY, 0.03), "morris": (MORRIS, 0.125)}
CORNERS = {"paper": CORNER_PAPER, "lid": CORNER_LID}
MAX_SKIN = 0.5   # the Verlet skin is at most this times h (``Simulation.verlet_skin``)

Walls = namedtuple("Walls", "reflect force reach")
Walls.__doc__ = """The wall treatment beyond the ghost images, as the step loops take it: the
safety net on (``guard.reflect``), and the wall force's D (0: off) and reach r0
(``pairs.add_wall_force``; parameters wall_reflect, wall_force, wall_force_reach)."""

Tally = namedtuple("Tally", "reflections reflected phase_time")
Tally.__doc__ = """What a step loop adds up for the output: the wall safety net's record
(``guard.reflect``) and the sampled seconds per phase (``timers``)."""


class Method:
    """What the time loop asks of a scheme. A scheme subclasses this in a module of its own
    and is registered in ``sphstudy.methods`` (``register``); its parameters go in
    ``runner.params.PARAMETERS``.

    The loop calls, in this order: ``setup`` once, when the run is made (it returns the
    method's state object, kept as ``sim.method_state`` and saved and restored whole by a
    checkpoint: everything a resumed run needs beyond the fluid and its lists); ``prime``
    once, at t = 0, after dt and the skin are known (a resumed run skips it); then
    ``advance`` for each interval between stopping times, and ``sample`` at each stopping
    time; ``attributes`` when the run ends. The defaults are those of a scheme that needs
    nothing extra.
    """
    name = ""                       # the --method name, set by ``methods.register``
    phases = (timers.NEIGHBOURS, timers.INTERACTIONS, timers.OTHER)   # what its loop laps

    def full_list(self, prm):
        """Whether the run needs the full neighbour list beside the pair loop's runs."""
        return False

    # Whether signal_speed and plan read only the parameters and constants, so that they
    # can be called on a ``Scales`` (no particles, no method state): then the step count is
    # checked and a plan made before anything is allocated. A method whose signal speed
    # needs its state (set up by ``setup``) leaves this False: its plan builds the run, and
    # ``run`` checks the step count once the state exists.
    plans_without_state = False

    def signal_speed(self, sim):
        """The speed the CFL limit adds to U (WCSPH: the sound speed)."""
        return 0.0

    def sums_at_checked_positions(self, sim):
        """Whether every sum of a step is taken where its list was checked (then the lists
        need no skin where the cap binds: ``Simulation.verlet_skin``)."""
        return True

    def setup(self, sim):
        """The method's state object for a new run."""
        return None

    def prime(self, sim):
        """Get ready to step from t = 0 (sim.dt and sim.skin are set): lists of this skin."""
        sim.build_lists()

    def advance(self, sim, n_steps, dt):
        """Take n_steps steps of dt in place; returns (guard status, steps taken)."""
        raise NotImplementedError

    def sample(self, sim):
        """Method-specific values of the time series at a stopping time."""
        return {}

    def attributes(self, sim):
        """Method-specific output attributes."""
        return {}

    def plan(self, sim):
        """Method-specific entries of ``sphstudy.plan``."""
        return {}


MAX_STEPS = 10 ** 10


class Scales:
    """A run's constants, without its particles: the scene, the method, the spacing, h, nu
    and the viscous operator's scale, and so its time step (``time_step``). What a plan
    needs (``planned_steps``, ``sphstudy run --dry-run``), so planning allocates nothing
    and compiles nothing; ``Simulation`` is one with its particles."""

    def __init__(self, scene, method, n_side, prm):
        from ..methods import METHODS
        self.scene, self.method_name, self.prm = scene, method, prm
        self.method = METHODS[method]
        self.n_side, self.dx = n_side, scene.L / n_side     # as scene.lattice spaces them
        self.n = n_side * n_side
        self.h = prm["h_factor"] * self.dx
        self.rho0 = prm["rho0"]
        self.nu = scene.U * scene.L / prm["Re"]
        self.eta2 = prm["eta2_factor"] * self.h ** 2
        self.viscous_form, self.visc_cfl_default = VISCOUS[prm["viscous"]]
        self.visc_cfl = prm["visc_cfl"] or self.visc_cfl_default
        # optional consistency fix: scale the operator so it is exact for quadratic fields
        # on the particle lattice (removes the fixed-h/dx and eta^2 deficit, see pairs.py)
        self.viscous_scale = 1.0
        if prm["viscous_normalise"]:
            self.viscous_scale = 2.0 / lattice_laplacian(self.viscous_form, prm["h_factor"],
                                                        prm["eta2_factor"])
        self.nu_visc = self.nu * self.viscous_scale

    def dt_source(self):
        """Where ``time_step`` takes dt from: "dt" (given), "paper" (dt_mode = paper, where
        the scene has the paper's dt for this method) or "cfl" (the CFL and viscous limits)."""
        if self.prm["dt"] is not None:
            return "dt"
        if (self.prm["dt_mode"] == "paper"
                and self.scene.paper_dt.get(self.method_name) is not None):
            return "paper"
        return "cfl"

    def time_step(self):
        """The time step from ``dt_source``."""
        source = self.dt_source()
        if source == "dt":
            return self.prm["dt"]
        if source == "paper":
            return self.scene.paper_dt[self.method_name]
        return self.prm["dt_factor"] * self.cfl_time_step()

    def cfl_time_step(self):
        """min(cfl h / (U + the method's signal speed), visc_cfl h^2 / nu_eff)."""
        v = self.scene.U + self.method.signal_speed(self)
        return min(self.prm["cfl"] * self.h / v, self.visc_cfl * self.h ** 2 / self.nu_visc)


def initial_positions(scene, n_side, jitter=0.0, seed=0):
    """The particles at t = 0: the scene's lattice of n_side per side, each coordinate moved
    by jitter dx times a uniform draw in [-1, 1) (numpy's ``default_rng(seed)``), a
    realisation of an ensemble when jitter > 0. Returns (positions (n, 2), lattice, dx)."""
    lattice, dx = scene.lattice(n_side)
    pos = lattice.copy()
    if jitter > 0.0:
        pos += jitter * dx * np.random.default_rng(seed).uniform(-1.0, 1.0, pos.shape)
    return pos, lattice, dx


def planned_steps(scales):
    """(dt, the number of steps to t_end) of a new run (``Scales`` or ``Simulation``): each
    interval between stopping times in equal steps no longer than dt, as ``integrate``
    takes them. ValueError if that is more than MAX_STEPS, or dt so small against t_end
    that their ratio overflows (dt = 1e-320)."""
    prm = scales.prm
    dt = scales.time_step()
    ratio = prm["t_end"] / dt if dt > 0 else math.inf
    steps = ratio      # past MAX_STEPS the count needs no exact value (and may overflow)
    if ratio <= MAX_STEPS:
        stops = schedule(prm["t_end"], prm["t_out"], prm["n_samples"])
        steps = sum(steps_between(t0, t1, dt) for t0, t1 in zip((0.0, *stops[:-1]), stops))
    if not steps <= MAX_STEPS:
        source = {"dt": "dt", "paper": "dt_mode = paper", "cfl": "the CFL and viscous "
                  "limits: cfl, visc_cfl, dt_factor, c_factor, Re"}[scales.dt_source()]
        raise ValueError(
            f"t_end = {prm['t_end']:g} at dt = {dt:.3g} (from {source}) takes {steps:.2g} "
            f"steps, more than {MAX_STEPS:.0e} (at a microsecond or more per step: over 3 "
            f"hours)")
    return dt, steps


class Simulation(Scales):
    """One run: the fluid and its lists, the constants (``Scales``), the method and its
    state."""

    def __init__(self, scene, method, n_side, prm):
        super().__init__(scene, method, n_side, prm)
        pos, lattice, dx = initial_positions(scene, n_side, prm["jitter"], prm["seed"])
        n = self.n
        self.skin = min(prm["skin_factor"], MAX_SKIN) * self.h   # integrate() sets its own
        self.lo = np.zeros(2)
        self.hi = np.array([scene.L, scene.L])
        self.periodic = scene.periodic
        wall_on, wall_vel = scene.wall_arrays()
        self.domain = Domain(self.lo, self.hi, self.periodic, wall_on, wall_vel,
                             CORNERS[prm["corner"]])
        self.force = np.array(scene.force(self.nu) if scene.force else (0.0, 0.0), float)
        m = np.full(n, self.rho0 * dx * dx)
        vel, p = np.zeros((n, 2)), np.zeros(n)
        if scene.initial is not None:      # the scene's field at t = 0 (the method may
            vel, p = scene.initial(pos, 0.0, self.nu, self.rho0)   # derive rho from p)
        self.fluid = Fluid(pos=pos, vel=np.ascontiguousarray(vel), rho=np.full(n, self.rho0),
                           p=np.ascontiguousarray(p), m=m, pid=np.arange(n),
                           pos_ref=pos.copy())
        self.uniform_mass = m[0]           # one mass for all (else None): no mass per pair
        self.build_lists()
        self.nodes = lattice               # as many regular nodes as particles (5.3)
        self.ke_max = prm["ke_factor"] * 0.5 * m.sum() * scene.U ** 2
        self.t = 0.0
        self.steps = 0
        self.status = "completed"
        self.stopped_steady_at = -1.0      # the time stop_at_steady ended the run, if it did
        self.reflection_stats = np.zeros(4)   # guard.reflect: the wall safety net's record
        self.reflected = np.zeros(n, np.int8)  # and the particles (by id) it acted on
        self.phase_time = np.zeros(4)      # sampled seconds per phase (timers.py)
        self.loop_wall = self.loop_cpu = 0.0   # wall and CPU seconds in the step loop so far
        self.method_state = self.method.setup(self)

    @property
    def physics(self):
        """The pair passes' constants (``core.pairs.Physics``), made afresh at each call: a
        checkpoint or ``load_state`` may change the mass."""
        return Physics(self.h, self.nu_visc, self.eta2, self.viscous_form, self.rho0,
                       self.force, bool(np.any(self.force != 0.0)), self.uniform_mass)

    @property
    def walls(self):
        """The step loops' ``Walls`` of this run."""
        prm = self.prm
        return Walls(bool(prm["wall_reflect"]), prm["wall_force"] * self.scene.U ** 2,
                     prm["wall_force_reach"] * self.dx)

    @property
    def tally(self):
        """The arrays the step loops add their record to (``Tally``)."""
        return Tally(self.reflection_stats, self.reflected, self.phase_time)

    def verlet_skin(self, dt):
        """8 U dt within [skin_factor h, h/2]: a particle at the reference speed crosses half
        the skin in about 4 steps, so lists are rebuilt rarely whatever dt, and the lists
        stay within 1.56x the pairs within 2h (an uncapped skin made ISPH's cost grow as
        N^1.5 at the paper's fixed dt).

        Where the cap binds (8 U dt > h/2: a list would serve fewer than ~4 steps) and the
        method takes every sum of a step at the positions the list was checked at, no skin:
        the list is rebuilt whenever a particle has moved and is exact for the step, and its
        extra pairs would cost more in every pass than the rebuilds they save
        (docs/architecture.md, "Verlet skin"). Speed only: every pair within 2h is
        listed."""
        cap = MAX_SKIN * self.h
        if 8.0 * self.scene.U * dt > cap and self.method.sums_at_checked_positions(self):
            return 0.0
        return min(max(self.prm["skin_factor"] * self.h, 8.0 * self.scene.U * dt), cap)

    def refresh_ghosts(self):
        """Bring the values of the neighbour lists (fluid rows and ghost images) up to the
        current fluid state. The step loops refresh them at the start of each step, so
        after a step they hold the state before it; diagnostics read them."""
        fl = self.fluid
        refresh(fl.pos, fl.vel, fl.rho, fl.p, self.n, self.lists, self.domain)

    def load_state(self, pos, vel, rho, m=None):
        """Replace the fluid state by given particles (as many as this run has), e.g. a run
        file's final state or another code's output, and rebuild ghosts and lists."""
        if len(pos) != self.n:
            raise ValueError(f"load_state: {len(pos)} particles for a run of {self.n}")
        fl = self.fluid
        fl.pos[:] = pos
        fl.vel[:] = vel
        fl.rho[:] = rho
        if m is not None:
            fl.m[:] = m
            self.uniform_mass = fl.m[0] if np.all(fl.m == fl.m[0]) else None
        fl.pos_ref[:] = fl.pos
        self.build_lists()

    def build_lists(self):
        """Ghosts and neighbour lists of the current fluid state (``core.lists.rebuild``)."""
        fl = self.fluid
        self.lists = rebuild(fl.pos, fl.vel, fl.rho, fl.p, fl.m, self.n, self.domain,
                             2.0 * self.h + self.skin, self.method.full_list(self.prm))

    def fluid_state(self):
        """Fluid arrays in the original particle order."""
        order = np.argsort(self.fluid.pid)
        st = {k: getattr(self.fluid, k)[order] for k in ("pos", "vel", "rho", "p")}
        wrap(st["pos"], self.n, self.lo, self.hi, self.periodic)
        return st


def schedule(t_end, t_out, n_samples):
    """Sorted stopping times: evenly spaced samples, the output times and t_end."""
    ts = set(np.round(np.linspace(0.0, t_end, n_samples + 1), 12)) | set(t_out) | {t_end}
    return np.array(sorted(t for t in ts if 0.0 < t <= t_end))


def steps_between(t0, t1, dt_max):
    """The number of equal steps, none longer than dt_max, from t0 to t1 (at least one)."""
    return max(1, math.ceil((t1 - t0) / dt_max - 1e-9))


def integrate(sim, t_end, t_out, n_samples, on_sample, progress=None, resumed=False,
              on_chunk=None, is_steady=None):
    """Advance sim to t_end, calling on_sample(sim, is_output) at each stopping time and
    on_chunk(sim) after it (checkpoints, signals).

    Each interval between stopping times is split into equal steps no longer than dt, so
    outputs fall exactly on their times. Stops early (status 'diverged: ...') if the guard
    trips, or once is_steady(sim) holds (the run then ends there, status 'completed'). A resumed
    sim continues from its own clock and its own loop times. Returns the wall-clock seconds
    spent in the step loop (sim.loop_wall; sim.loop_cpu, the CPU seconds): a resumed sim's
    include those before its checkpoint.
    """
    if not resumed:
        sim.dt = sim.time_step()
        sim.skin = sim.verlet_skin(sim.dt)
        sim.method.prime(sim)
        on_sample(sim, 0.0 in t_out)
    dt_max = sim.dt
    outputs = set(t_out)
    if progress is not None:
        progress.update(sim.t)
    for t_next in schedule(t_end, t_out, n_samples):
        if t_next <= sim.t:
            continue
        k = steps_between(sim.t, t_next, dt_max)
        dt = (t_next - sim.t) / k
        t0, c0, k0 = time.perf_counter(), time.process_time(), timers.COMPILE.cpu
        status, done = sim.method.advance(sim, k, dt)
        sim.loop_wall += time.perf_counter() - t0
        # not numba's compiling, which the first call of new code does (timers.COMPILE)
        sim.loop_cpu += time.process_time() - c0 - (timers.COMPILE.cpu - k0)
        sim.steps += done
        sim.t = t_next if done == k else sim.t + done * dt
        if progress is not None:
            progress.update(sim.t - progress.n)
        if status != guard.OK:
            sim.status = f"diverged: {guard.REASONS[status]} at t={sim.t:.6g}"
            on_sample(sim, False)
            break
        steady = is_steady is not None and is_steady(sim)
        on_sample(sim, t_next in outputs or steady)
        if on_chunk is not None:
            on_chunk(sim)
        if steady:
            sim.stopped_steady_at = sim.t
            break
    return sim.loop_wall
