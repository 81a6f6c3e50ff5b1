"""``sphstudy view RUN.nc``: one figure of a run file: the particles coloured by a field,
the scene's profiles against its references, and the time series.

The particles are the final state or, in a file written with ``snapshots=true``, the
snapshot at the output time nearest ``--time``. A reference file (``sphstudy reference``)
has no particles: its figure has the profiles and the time series."""
import numpy as np

from ..flows.reference import tabulated
from ..study.plots import T, X, Y, reference_points
from .states import final_state, states

# --field: name -> (colour bar label, its values from a particle state {name: values})
FIELDS = {
    "speed": ("|u| / U", lambda st: np.hypot(st["u"], st["v"])),
    "u": ("u / U", lambda st: st["u"]),
    "v": ("v / U", lambda st: st["v"]),
    "p": ("p / (rho0 U^2)", lambda st: st["p"]),
    "rho": ("rho / rho0", lambda st: st["rho"]),
}


def shown(ds, time=None):
    """(t, {name: values}, at the end) of the particles drawn: the final state, or in a file
    with snapshots the one at the output time nearest ``time``."""
    if time is None or "x_out" not in ds:
        return (*final_state(ds), True)
    t, state = min(states(ds), key=lambda s: abs(s[0] - time))
    return t, state, False


def figure(ds, field="speed", time=None):
    """The figure of one run file (a matplotlib Figure; the caller shows or saves it): a
    panel of the particles (run files), of each profile (the cavity's two centrelines, the
    channel's u_x(y)) and of the time series."""
    import matplotlib.pyplot as plt
    panels = (["particles"] if "x" in ds else []) + (
        ["u_vertical", "v_horizontal"] if "u_vertical" in ds else ["ux"] if "ux" in ds
        else []) + ["series"]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels) + 1, 4.6))
    title = f"{ds.attrs.get('scene', '?')} {ds.attrs.get('method', '?')}"
    if "n_particles" in ds.attrs:
        title += f", N = {ds.attrs['n_particles']}"
    title += f", Re = {ds.attrs['Re']:g}" if "Re" in ds.attrs else ""
    if "status" in ds.attrs:
        title += f", {ds.attrs['status']}"
    fig.suptitle(title)
    for ax, panel in zip(np.atleast_1d(axes), panels):
        if panel == "particles":
            _particles(fig, ax, ds, field, time)
        elif panel == "series":
            _series(ax, ds)
        elif panel == "ux":
            _channel(ax, ds)
        else:
            _centreline(ax, ds, panel)
    fig.tight_layout()
    return fig


def _particles(fig, ax, ds, field, time):
    label, values = FIELDS[field]
    t, state, at_end = shown(ds, time)
    sc = ax.scatter(state["x"], state["y"], c=values(state),
                    s=max(1.0, 4e3 / state["x"].size), cmap="viridis", linewidths=0)
    fig.colorbar(sc, ax=ax, label=label)
    ax.set_aspect("equal"), ax.set_xlabel(X), ax.set_ylabel(Y)
    ax.set_title(f"particles, t = {t:g}" + (" (end)" if at_end else ""))


def _centreline(ax, ds, name):
    """u along x = 0.5 (against y) or v along y = 0.5 (against x) at the last output time,
    with Ghia's points at a tabulated Re and the spectral ones at Re = 1000."""
    if name == "u_vertical":
        ax.plot(ds["u_vertical"].values[-1], ds["y_line"], label="this run")
        ax.set_xlabel("u(x = 0.5) / U"), ax.set_ylabel(Y)
    else:
        ax.plot(ds["x_line"], ds["v_horizontal"].values[-1], label="this run")
        ax.set_xlabel(X), ax.set_ylabel("v(y = 0.5) / U")
    re = ds.attrs.get("Re")
    if re is not None and tabulated(re):
        reference_points(*((ax, None) if name == "u_vertical" else (None, ax)), re)
    ax.set_title(f"centreline, t = {ds['t_out'].values[-1]:g}")
    ax.legend(fontsize=7)


def _channel(ax, ds):
    """u_x(y) at each output time against the exact solution."""
    for k, t in enumerate(ds["t_out"].values):
        ax.plot(ds["ux_exact"].values[k], ds["y_bin"], "k-", lw=0.8,
                label="exact" if k == 0 else None)
        ax.plot(ds["ux"].values[k], ds["y_bin"], "o", ms=3, label=f"t = {t:g}")
    ax.set_xlabel("u_x / U"), ax.set_ylabel(Y), ax.set_title("profiles")
    ax.legend(fontsize=7)


def _series(ax, ds):
    """The kinetic energy and the node density RMS, on a log axis down to 10^-3 of the
    smaller one's peak (the start from rest is not a decade scale)."""
    t = ds["t_sample"].values
    shown = [("kinetic_energy", "kinetic energy / (rho0 U^2 L^2)"),
             ("density_rms", "node density RMS / rho0 (5.3)")]
    peaks = []
    for name, label in shown:
        if name in ds:
            ax.plot(t, ds[name].values, label=label)
            peaks.append(np.nanmax(ds[name].values))
    ax.set_yscale("log"), ax.set_xlabel(T), ax.set_title("time series")
    if peaks and np.isfinite(min(peaks)) and min(peaks) > 0:
        ax.set_ylim(bottom=1e-3 * min(peaks))
    ax.legend(fontsize=7)
