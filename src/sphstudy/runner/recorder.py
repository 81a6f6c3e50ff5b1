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
        t, e = self.series["time"], self.series["kinetic_energy"]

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
