"""The paper's figures (Figs. 4-6, 8-11) and the cavity flow field, from run files.

Each function takes run Datasets and returns a matplotlib Figure; ``workflow/scripts``
only opens the files and saves what these return.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .reference import ghia  # noqa: E402


def _label(ds):
    return f"{ds.attrs['method'].upper()} N={ds.attrs['n_particles']}"


def _diverged(ax, ds):
    if ds.attrs["status"] != "completed":
        ax.text(0.5, 0.5, ds.attrs["status"], transform=ax.transAxes, ha="center",
                color="red", fontsize=8, wrap=True)
        return True
    return False


def couette_profiles(runs):
    """Fig. 4: u_x(y) at the output times against (6.5), and the local deviation (6.7)."""
    fig, axes = plt.subplots(len(runs), 2, figsize=(10, 3.6 * len(runs)), squeeze=False)
    for (ax, axd), ds in zip(axes, runs):
        ax.set_title(_label(ds))
        if _diverged(ax, ds):
            continue
        for k, t in enumerate(ds["t_out"].values):
            ax.plot(ds["ux_exact"].values[k], ds["y_bin"], "k-", lw=0.8)
            ax.plot(ds["ux"].values[k], ds["y_bin"], "o", ms=3, label=f"t={t:g}")
            axd.semilogx(np.abs(ds["ux"].values[k] - ds["ux_exact"].values[k]) + 1e-12,
                         ds["y_bin"], label=f"t={t:g}")
        ax.set_xlabel("u_x"), ax.set_ylabel("y"), ax.legend(fontsize=7)
        axd.set_xlabel("local deviation |u_x - u_x^ex| (6.7)"), axd.set_ylabel("y")
    fig.tight_layout()
    return fig


def density_history(runs, title):
    """Figs. 5 and 10: mean node density and its RMS (5.3) against time, per method."""
    methods = sorted({ds.attrs["method"] for ds in runs})
    fig, axes = plt.subplots(2, len(methods), figsize=(6 * len(methods), 7), squeeze=False)
    for col, m in enumerate(methods):
        for ds in (d for d in runs if d.attrs["method"] == m):
            lab = f"N={ds.attrs['n_particles']}" + ("" if ds.attrs["status"] == "completed"
                                                    else " (diverged)")
            axes[0, col].plot(ds["time"], ds["density_mean"], label=lab)
            axes[1, col].plot(ds["time"], ds["density_rms"], label=lab)
        axes[0, col].set_title(f"{title}: {m.upper()}")
        axes[0, col].set_ylabel("<rho>/rho0"), axes[1, col].set_ylabel("RMS(rho)/rho0")
        axes[1, col].set_xlabel("t"), axes[0, col].legend(), axes[1, col].legend()
    fig.tight_layout()
    return fig


def cpu_time(runs, title):
    """Figs. 6 and 11: CPU time against N for both methods."""
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for m in sorted({ds.attrs["method"] for ds in runs}):
        sel = sorted((d for d in runs if d.attrs["method"] == m),
                     key=lambda d: d.attrs["n_particles"])
        n = [d.attrs["n_particles"] for d in sel]
        ax.plot(n, [d.attrs["cpu_time_s"] for d in sel], "o-", label=m.upper())
    ax.set_xlabel("N"), ax.set_ylabel("CPU time [s]"), ax.set_title(title)
    ax.set_yscale("log"), ax.legend()
    fig.tight_layout()
    return fig


def cavity_ghia(runs, method):
    """Figs. 8 and 9: centreline profiles at t_end against Ghia et al. (1982)."""
    fig, (au, av) = plt.subplots(1, 2, figsize=(11, 5))
    re = None
    for ds in sorted(runs, key=lambda d: d.attrs["n_particles"]):
        re = ds.attrs["Re"]
        if ds.attrs["status"] != "completed":
            continue
        au.plot(ds["u_vertical"].values[-1], ds["y_line"], label=f"N={ds.attrs['n_particles']}")
        av.plot(ds["x_line"], ds["v_horizontal"].values[-1],
                label=f"N={ds.attrs['n_particles']}")
    if re is not None and int(re) == re and int(re) in (100, 400, 1000, 3200, 5000, 7500,
                                                        10000):
        y, u, _ = ghia(re, "u")
        x, v, _ = ghia(re, "v")
        au.plot(u, y, "ks", mfc="none", label="Ghia et al. 1982")
        av.plot(x, v, "ks", mfc="none", label="Ghia et al. 1982")
    au.set_xlabel("u(x=0.5)"), au.set_ylabel("y"), au.legend()
    av.set_xlabel("x"), av.set_ylabel("v(y=0.5)"), av.legend()
    t = runs[0].attrs["t_end"] if runs else 0
    fig.suptitle(f"{method.upper()} lid-driven cavity, Re={re:g}, t={t:g}")
    fig.tight_layout()
    return fig


def cavity_flow(runs):
    """Speed of the final particle field, one panel per method (largest N of each)."""
    best = {}
    for ds in runs:
        m = ds.attrs["method"]
        if ds.attrs["status"] == "completed" and (
                m not in best or ds.attrs["n_particles"] > best[m].attrs["n_particles"]):
            best[m] = ds
    fig, axes = plt.subplots(1, max(1, len(best)), figsize=(6 * max(1, len(best)), 5.5),
                             squeeze=False)
    for ax, (m, ds) in zip(axes[0], sorted(best.items())):
        sc = ax.scatter(ds["x"], ds["y"], c=np.hypot(ds["u"], ds["v"]), s=4, cmap="viridis",
                        vmin=0, vmax=1)
        ax.quiver(ds["x"].values[::7], ds["y"].values[::7], ds["u"].values[::7],
                  ds["v"].values[::7], scale=12, width=0.002)
        ax.set_aspect("equal"), ax.set_xlim(0, 1), ax.set_ylim(0, 1)
        ax.set_title(f"{_label(ds)}, t={ds.attrs['t_reached']:g}")
        fig.colorbar(sc, ax=ax, label="|u|")
    fig.tight_layout()
    return fig
