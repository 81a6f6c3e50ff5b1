"""The recorder: the time series at every sample, the scene's profiles at output times, and
the final state, as one Dataset."""
import numpy as np
import xarray as xr

from ..flows import diagnostics


class Recorder:
    """Collects the time series at every sample and the scene's profiles at output times."""

    def steady_test(self, tol):
        """None, or a test of sim at a sample time, before it is recorded: the
        steady-state indicator (its window, STEADY_WINDOW of t_end, filled) has stayed
        below tol at every sample for one window. A single sample below tol is not enough:
        the indicator of a particle run scatters (docs/architecture.md), and a dip stopped
        an ISPH cavity at Re = 100 at t = 9 with E still 6.6 % short of its steady value.
        The time it went below (``steady_since``) is kept with the recorder, so a resumed
        run stops where the uninterrupted one does."""
        if not tol:
            return None
        t, e = self.series["t_sample"], self.series["kinetic_energy"]

        def is_steady(sim):
            if sim.t < self.steady_window:
                return False
            rate = diagnostics.steady_rate(t + [sim.t], e + [diagnostics.kinetic_energy(sim)],
                                           self.steady_window)
            if not rate < tol:
                self.steady_since = None
                return False
            if self.steady_since is None:
                self.steady_since = sim.t
            return sim.t - self.steady_since >= self.steady_window - 1e-12
        return is_steady

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "sim"}

    def __setstate__(self, state):
        self.__dict__.update(state)

    def __init__(self, sim):
        self.sim = sim
        self.steady_window = diagnostics.STEADY_WINDOW * sim.prm["t_end"]
        self.steady_since = None        # since when the indicator has been below stop_at_steady
        self.series = {"t_sample": [], "density_mean": [], "density_rms": [], "kinetic_energy": [],
                       "divergence_rms": [], "divergence_max": []}
        self.extra = {}
        self.out_t, self.profiles, self.coords = [], [], {}
        # the particle state at each output time (parameter snapshots), else None
        self.snapshots = [] if sim.prm["snapshots"] else None

    def __call__(self, sim, is_output):
        sim.refresh_ghosts()
        mean, rms = diagnostics.density_stats(sim)
        div_rms, div_max = diagnostics.divergence_stats(sim)
        for k, v in (("t_sample", sim.t), ("density_mean", mean), ("density_rms", rms),
                     ("kinetic_energy", diagnostics.kinetic_energy(sim)),
                     ("divergence_rms", div_rms), ("divergence_max", div_max)):
            self.series[k].append(v)
        more = sim.scene.series(sim) if sim.scene.series is not None else {}
        for k, v in {**more, **sim.method.sample(sim)}.items():
            self.extra.setdefault(k, []).append(v)
        if is_output and (sim.scene.profile is not None or self.snapshots is not None):
            self.out_t.append(sim.t)
            if sim.scene.profile is not None:
                self.coords, prof = sim.scene.profile(sim)
                self.profiles.append(prof)
            if self.snapshots is not None:
                self.snapshots.append(particle_state(sim))

    def dataset(self):
        sim = self.sim
        t = np.array(self.series["t_sample"])
        data = {k: (("t_sample",), np.array(v)) for k, v in self.series.items()
                if k != "t_sample"}
        data.update({k: (("t_sample",), np.array(v)) for k, v in self.extra.items()})
        coords = {"t_sample": t, "particle": np.arange(sim.n)}
        if self.out_t:
            coords["t_out"] = np.array(self.out_t)
        if self.profiles:
            coords.update(self.coords)
            for name, (dims, _) in self.profiles[0].items():
                data[name] = (("t_out",) + dims, np.stack([p[name][1] for p in self.profiles]))
        if sim.scene.final_field is not None:
            more, fields = sim.scene.final_field(sim)
            coords.update(more)
            data.update(fields)
        for name, values in particle_state(sim).items():
            data[name] = (("particle",), values)
            if self.snapshots:
                data[f"{name}_out"] = (("t_out", "particle"),
                                       np.stack([snap[name] for snap in self.snapshots]))
        return xr.Dataset(data, coords=coords)


def particle_state(sim):
    """The fluid particles' x, y, u, v, rho / rho0 and p, in initial lattice order."""
    st = sim.fluid_state()
    return {"x": st["pos"][:, 0].copy(), "y": st["pos"][:, 1].copy(),
            "u": st["vel"][:, 0].copy(), "v": st["vel"][:, 1].copy(),
            "rho": st["rho"] / sim.rho0, "p": st["p"].copy()}
