"""The time loop both methods share: set-up, output schedule, diagnostics, guard, timing.

The steps themselves run inside compiled ``advance`` functions (``wcsph.py``,
``isph.py``) that take many steps per call, so Python only wakes at sample and output times.
"""
import math
import time

import numpy as np

from . import guard, isph, wcsph
from .boundary import CORNER_LID, CORNER_PAPER, Domain
from .equations import CLEARY, MORRIS, Physics
from .lattice import lattice_laplacian
from .verlet import rebuild, refresh

METHODS = {"wcsph": wcsph, "isph": isph}
# operator -> (code, default visc_cfl). The largest decay rate of each operator on the
# lattice (h = 2 dx, lattice.viscous_rate_max) is lambda h^2/nu = 16.7 for (3.13), whose
# grad-div part is stiff, and 6.6 for Morris's; the mid-step viscous predictor is stable
# for lambda dt < 1 (measured: the Couette, N = 400, KDK, completes at visc_cfl 0.055,
# lambda dt 0.92, and diverges at 0.065, 1.09). The defaults put lambda dt at 0.50 / 0.83.
VISCOUS = {"cleary": (CLEARY, 0.03), "morris": (MORRIS, 0.125)}
CORNERS = {"paper": CORNER_PAPER, "lid": CORNER_LID}
MAX_SKIN = 0.5   # the Verlet skin is at most this times h (``Simulation.verlet_skin``)


class Simulation:
    """State of one run: fluid arrays, ghosts and neighbour list, parameters."""

    def __init__(self, scene, method, n_side, prm):
        self.scene, self.method_name, self.prm = scene, method, prm
        self.method = METHODS[method]
        pos, dx = scene.lattice(n_side)
        self.n_side, self.dx = n_side, dx
        self.n = n = pos.shape[0]
        self.h = prm["h_factor"] * dx
        self.rho0 = prm["rho0"]
        self.nu = scene.U * scene.L / prm["Re"]
        self.eta2 = prm["eta2_factor"] * self.h ** 2
        self.c = prm["c_factor"] * scene.U
        self.skin = min(prm["skin_factor"], MAX_SKIN) * self.h   # integrate() sets its own
        self.viscous_form, self.visc_cfl_default = VISCOUS[prm["viscous"]]
        self.visc_cfl = prm["visc_cfl"] or self.visc_cfl_default
        # optional consistency fix: scale the operator so it is exact for quadratic fields
        # on the particle lattice (removes the fixed-h/dx and eta^2 deficit, see equations)
        self.viscous_scale = 1.0
        if prm["viscous_normalise"]:
            self.viscous_scale = 2.0 / lattice_laplacian(self.viscous_form, prm["h_factor"],
                                                        prm["eta2_factor"])
        self.nu_visc = self.nu * self.viscous_scale
        self.corner_mode = CORNERS[prm["corner"]]
        self.lo = np.zeros(2)
        self.hi = np.array([scene.L, scene.L])
        self.periodic = scene.periodic
        self.wall_on, self.wall_vel = scene.wall_arrays()
        self.domain = Domain(self.lo, self.hi, self.periodic, self.wall_on, self.wall_vel,
                             self.corner_mode)
        self.force = np.array(scene.force(self.nu) if scene.force else (0.0, 0.0), float)
        self.has_force = bool(np.any(self.force != 0.0))
        self.pos = pos
        self.vel = np.zeros((n, 2))
        self.rho = np.full(n, self.rho0)
        self.p = np.zeros(n)
        self.m = np.full(n, self.rho0 * dx * dx)
        self.uniform_mass = self.m[0]      # one mass for all (else None): no mass per pair
        self.pid = np.arange(n)
        self.acc_p = np.zeros((n, 2))
        self.acc_v = np.zeros((n, 2))
        self.drho = np.zeros(n)
        self.pos_ref = pos.copy()
        self.build_lists()
        self.nodes = pos.copy()            # as many regular nodes as particles (5.3)
        self.ke_max = prm["ke_factor"] * 0.5 * self.m.sum() * scene.U ** 2
        self.t = 0.0
        self.steps = 0
        self.status = "completed"
        self.reflection_stats = np.zeros(4)   # guard.reflect: the wall safety net's record
        self.phase_time = np.zeros(4)      # sampled seconds per phase (timers.py)
        self.loop_wall = self.loop_cpu = 0.0   # wall and CPU seconds in the step loop so far
        self.method.setup(self)

    @property
    def physics(self):
        """The pair passes' constants (``equations.Physics``), made afresh at each call: a
        checkpoint or ``load_state`` may change the mass."""
        return Physics(self.h, self.nu_visc, self.eta2, self.viscous_form, self.rho0,
                       self.force, self.has_force, self.uniform_mass)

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

    def verlet_skin(self, dt):
        """8 U dt within [skin_factor h, h/2]: a particle at the reference speed crosses half
        the skin in about 4 steps, so lists are rebuilt rarely whatever dt (ISPH's paper step
        is 100 WCSPH steps), and the lists stay within 1.56x the pairs within 2h (measured:
        an uncapped skin made ISPH cost grow as N^1.5 at the paper's fixed dt).

        Where the cap binds (8 U dt > h/2: a list would serve fewer than ~4 steps) and the
        method takes every sum of a step at the positions the list was checked at, no skin:
        the list is rebuilt whenever a particle has moved and is exact for the step. Its
        extra pairs cost more in every pass than the rebuilds they save (measured, ISPH at
        the paper's dt, ms per step with skin 0 / h/2: 63 / 93 at N = 57600, 15 / 17 at
        14400, 3.9 / 4.2 at 3600). Speed only: every pair within 2h is listed."""
        cap = MAX_SKIN * self.h
        if 8.0 * self.scene.U * dt > cap and self.method.sums_at_checked_positions(self):
            return 0.0
        return min(max(self.prm["skin_factor"] * self.h, 8.0 * self.scene.U * dt), cap)

    def cfl_time_step(self):
        """min(cfl h / v_signal, visc_cfl h^2 / nu_eff), v_signal = c + U (WCSPH) or U (ISPH)."""
        v = self.scene.U + (self.c if self.method_name == "wcsph" else 0.0)
        return min(self.prm["cfl"] * self.h / v, self.visc_cfl * self.h ** 2 / self.nu_visc)

    def refresh_ghosts(self):
        """Bring the value arrays of the neighbour list (fluid rows and ghost images) up to
        the current fluid state. The step loops refresh them at the start of each step, so
        after a step they hold the state before it; diagnostics read them."""
        refresh(self.pos, self.vel, self.rho, self.p, self.n, self.nb, self.domain)

    def load_state(self, pos, vel, rho, m=None):
        """Replace the fluid state by given particles (as many as this run has), e.g. a run
        file's final state or another code's output, and rebuild ghosts and lists."""
        if len(pos) != self.n:
            raise ValueError(f"load_state: {len(pos)} particles for a run of {self.n}")
        self.pos[:] = pos
        self.vel[:] = vel
        self.rho[:] = rho
        if m is not None:
            self.m[:] = m
            self.uniform_mass = self.m[0] if np.all(self.m == self.m[0]) else None
        self.pos_ref[:] = self.pos
        self.build_lists()

    def build_lists(self):
        """Ghosts and neighbour lists of the current fluid state (``verlet.rebuild``)."""
        self.nb = rebuild(self.pos, self.vel, self.rho, self.p, self.m, self.n, self.domain,
                          2.0 * self.h + self.skin, self.method.full_list(self.prm))

    def fluid_state(self):
        """Fluid arrays in the original particle order."""
        order = np.argsort(self.pid)
        st = {k: getattr(self, k)[order] for k in ("pos", "vel", "rho", "p")}
        guard.wrap(st["pos"], self.n, self.lo, self.hi, self.periodic)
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
        t0, c0 = time.perf_counter(), time.process_time()
        status, done = sim.method.advance(sim, k, dt)
        sim.loop_wall += time.perf_counter() - t0
        sim.loop_cpu += time.process_time() - c0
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
