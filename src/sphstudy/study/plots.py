"""The paper's figures (Figs. 4-6, 8-11) and the cavity flow field, from run files.

Each function takes run Datasets and returns a matplotlib Figure; ``workflow/scripts``
only opens the files and saves what these return. The backend is the caller's choice
(the workflow scripts take Agg): importing this module changes no matplotlib setting.
"""
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Normalize
from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullFormatter

from ..flows.diagnostics import STEADY_WINDOW, steady_indicator
from ..flows.reference import BOTELLA_RE, botella, ghia, tabulated
from ..flows.scenes import SCENES


# The scales of every axis: lengths in L, velocities in U, times in L/U, density in rho0
X, Y, T = "x / L", "y / L", "t U / L"


def _label(ds):
    return f"{ds.attrs['method'].upper()} N={ds.attrs['n_particles']}"


def _methods(runs):
    """The methods of the runs in the paper's order of panels: WCSPH (a), then ISPH (b)."""
    present = {ds.attrs["method"] for ds in runs}
    return [m for m in ("wcsph", "isph") if m in present] + sorted(present - {"wcsph", "isph"})


def _times(runs):
    """'t = 55' (or 't = 0.25-0.5' where the runs end at different times)."""
    ends = sorted({float(ds.attrs["t_end"]) for ds in runs})
    return "t = " + "-".join(f"{t:g}" for t in ends[::max(1, len(ends) - 1)])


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
            ax.plot(ds["ux_exact"].values[k], ds["y_bin"], "k-", lw=0.8,
                    label="exact (6.5)" if k == 0 else None)
            ax.plot(ds["ux"].values[k], ds["y_bin"], "o", ms=3, label=f"SPH, t = {t:g}")
            axd.semilogx(np.abs(ds["ux"].values[k] - ds["ux_exact"].values[k]) + 1e-12,
                         ds["y_bin"], label=f"t = {t:g}")
        ax.set_xlabel("u_x / U"), ax.set_ylabel(Y), ax.legend(fontsize=7)
        axd.set_xlabel("local deviation |u_x - u_x^ex| / U (6.7)"), axd.set_ylabel(Y)
        axd.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _histories(runs, title, rows, log=False):
    """Time series of the runs, one column per method (WCSPH (a), ISPH (b), as in the
    paper), one row per (variable, y label) of ``rows``, one line per run; with ``log`` on
    a log axis, from the first sample after t = 0 (at rest there: no log point)."""
    methods = _methods(runs)
    fig, axes = plt.subplots(len(rows), len(methods), figsize=(6 * len(methods),
                                                               3.5 * len(rows)), squeeze=False)
    first = 1 if log else 0
    for col, m in enumerate(methods):
        for ds in (d for d in runs if d.attrs["method"] == m):
            lab = f"N={ds.attrs['n_particles']}" + (
                "" if ds.attrs["variant"] == "paper"
                else f", {ds.attrs['variant']}") + (
                "" if ds.attrs["status"] == "completed" else " (diverged)")
            t = ds["t_sample"].values[first:]
            for ax, (name, _) in zip(axes[:, col], rows):
                if name in ds:            # a method's own series (ISPH's grid divergence)
                    (ax.semilogy if log else ax.plot)(t, ds[name].values[first:], label=lab)
        axes[0, col].set_title(f"({'abcdefgh'[col]}) {title}: {m.upper()}")
        for ax, (_, ylabel) in zip(axes[:, col], rows):
            ax.set_ylabel(ylabel)
            if ax.lines:
                ax.legend()
            else:
                ax.text(0.5, 0.5, f"not a series of {m.upper()}", transform=ax.transAxes,
                        ha="center", color="grey")
        axes[-1, col].set_xlabel(T)
    fig.tight_layout()
    return fig


def density_history(runs, title):
    """Figs. 5 and 10: mean node density and its RMS (5.3) against time, one column per
    method, WCSPH (a) and ISPH (b) as in the paper."""
    return _histories(runs, title, [("density_mean", "node density mean <rho> / rho0"),
                                    ("density_rms", "node density RMS (5.3) / rho0")])


def divergence(runs, title):
    """How incompressible each method is: the RMS over the particles of the SPH velocity
    divergence (``diagnostics.velocity_divergence``), for ISPH that over its Poisson grid
    cells (``isph.grid_divergence``), and the node density RMS (5.3), against time; one
    column per method, one line per N (and option set)."""
    return _histories(runs, title,
                      [("divergence_rms", "RMS of SPH div u over the particles / (U/L)"),
                       ("grid_divergence_rms", "RMS of grid div u over the cells / (U/L)"),
                       ("density_rms", "node density RMS (5.3) / rho0")], log=True)


def _solver(ds):
    return str(ds.attrs.get("poisson_solver", "")) if ds.attrs["method"] == "isph" else ""


def cpu_time(runs, title):
    """Figs. 6 and 11: CPU time to t_end against N, one line per method and, for ISPH, per
    Poisson solver (the spectral solve and the paper's SOR, where both were run), with
    ISPH's CPU time in the Poisson solve dashed beneath its total (the title gives t_end)."""
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    lines = sorted({(d.attrs["method"], _solver(d)) for d in runs},
                   key=lambda ms: (_methods(runs).index(ms[0]), ms[1]))
    for k, (m, solver) in enumerate(lines):
        sel = sorted((d for d in runs if d.attrs["method"] == m and _solver(d) == solver),
                     key=lambda d: d.attrs["n_particles"])
        n = [d.attrs["n_particles"] for d in sel]
        label = m.upper() + (f", {solver} Poisson solver" if solver else "")
        (line,) = ax.plot(n, [d.attrs["cpu_time_s"] for d in sel], "o-", color=f"C{k}",
                          label=label)
        if solver:
            ax.plot(n, [d.attrs.get("cpu_poisson_s", np.nan) for d in sel], "s--",
                    color=line.get_color(), mfc="none", label=f"{label}: the solve alone")
    ax.set_xlabel("N (fluid particles)"), ax.set_ylabel("CPU time to t_end [s]")
    ax.set_title(f"{title}, {_times(runs)}")
    ax.set_yscale("log"), ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def reference_points(au, av, re):
    """Ghia et al.'s centreline points at Re, and at Re = 1000 the spectral solution's, on
    the axis of u(y) and that of v(x) (either None: not drawn)."""
    for ax, table in ((au, "u"), (av, "v")):
        if ax is None:
            continue
        s, w, _ = ghia(re, table)
        ax.plot(*((w, s) if table == "u" else (s, w)), "ks", mfc="none",
                label="Ghia et al. 1982")
        if float(re) == BOTELLA_RE:
            s, w, _ = botella(table)
            ax.plot(*((w, s) if table == "u" else (s, w)), "r+", ms=8,
                    label="Botella & Peyret 1998 (spectral)")


def cavity_ghia(runs, method):
    """Figs. 8 and 9: centreline profiles at t_end against Ghia et al. (1982) and, at
    Re = 1000, the spectral solution of Botella & Peyret (1998)."""
    fig, (au, av) = plt.subplots(1, 2, figsize=(11, 5))
    re = None
    for ds in sorted(runs, key=lambda d: d.attrs["n_particles"]):
        re = ds.attrs["Re"]
        if ds.attrs["status"] != "completed":
            continue
        au.plot(ds["u_vertical"].values[-1], ds["y_line"], label=f"N={ds.attrs['n_particles']}")
        av.plot(ds["x_line"], ds["v_horizontal"].values[-1],
                label=f"N={ds.attrs['n_particles']}")
    if re is not None and tabulated(re):
        reference_points(au, av, re)
    au.set_xlabel("u(x = 0.5) / U"), au.set_ylabel(Y), au.legend()
    av.set_xlabel(X), av.set_ylabel("v(y = 0.5) / U"), av.legend()
    t = runs[0].attrs["t_end"] if runs else 0
    fig.suptitle(f"{method.upper()} lid-driven cavity, Re={re:g}, t={t:g}")
    fig.tight_layout()
    return fig


def cavity_flow(runs):
    """The final particle field of the largest N of each method: the speed of every
    particle, and streamlines of the velocity interpolated linearly between the particles
    onto a 64^2 grid (scipy's Delaunay interpolation: a picture, not a measurement)."""
    from scipy.interpolate import griddata
    best = {}
    for ds in runs:
        m = ds.attrs["method"]
        if ds.attrs["status"] == "completed" and (
                m not in best or ds.attrs["n_particles"] > best[m].attrs["n_particles"]):
            best[m] = ds
    methods = [m for m in _methods(runs) if m in best] or [None]
    fig, axes = plt.subplots(1, len(methods), figsize=(6 * len(methods), 5.5), squeeze=False)
    g = (np.arange(64) + 0.5) / 64
    gx, gy = np.meshgrid(g, g)
    for k, (ax, m) in enumerate(zip(axes[0], methods)):
        if m is None:
            ax.set_axis_off()
            continue
        ds = best[m]
        x, y, u, v = (ds[c].values for c in ("x", "y", "u", "v"))
        sc = ax.scatter(x, y, c=np.hypot(u, v), s=3, cmap="viridis", vmin=0, vmax=1,
                        alpha=0.8, linewidths=0)
        gu, gv = (griddata((x, y), f, (gx, gy), method="linear") for f in (u, v))
        ax.streamplot(gx, gy, np.nan_to_num(gu), np.nan_to_num(gv), color="k",
                      density=1.2, linewidth=0.8, arrowsize=0.8)
        ax.set_aspect("equal"), ax.set_xlim(0, 1), ax.set_ylim(0, 1)
        ax.set_xlabel(X), ax.set_ylabel(Y)
        ax.set_title(f"({'abcdefgh'[k]}) {_label(ds)}, t = {ds.attrs['t_reached']:g}")
        fig.colorbar(sc, ax=ax, label="particle speed |u| / U")
    fig.tight_layout()
    return fig


# --- campaigns beyond the paper: each takes (table, {run name: Dataset}) ---------------

def cavity_steady(runs, reference=None):
    """The approach to steady state: the kinetic energy against time of each cavity run
    beside the finite-difference reference (``fdcavity.py``), and the steady-state
    indicator |dE/dt|/E of both (``diagnostics.steady_indicator``)."""
    fig, (ax, axi) = plt.subplots(1, 2, figsize=(12, 4.5))
    curves = []
    if reference is not None:
        curves.append((reference, f"finite differences {reference.attrs['grid'] - 1}^2",
                       dict(c="k", ls="-", lw=2)))
    for ds in sorted(runs, key=lambda d: (d.attrs["method"], d.attrs["n_particles"])):
        if ds.attrs["status"] == "completed":
            curves.append((ds, _label(ds), dict(ls="-" if ds.attrs["method"] == "isph"
                                                 else "--", lw=1)))
    for ds, label, style in curves:
        t, e = ds["t_sample"].values, ds["kinetic_energy"].values
        line, = ax.plot(t, e, label=label, **style)
        style["c"] = line.get_color()
        axi.semilogy(t, steady_indicator(t, e, STEADY_WINDOW * float(ds.attrs["t_end"])),
                     label=label, **style)
    axi.axhline(1e-3, c="grey", lw=0.8)
    ax.set_xlabel(T), ax.set_ylabel("kinetic energy / (rho0 U^2 L^2)"), ax.legend(fontsize=7)
    ax.set_title("Lid-driven cavity: kinetic energy")
    axi.set_xlabel(T), axi.set_ylabel("|dE/dt| / E [U / L] (fit over the last 0.1 t_end)")
    axi.set_title("steady-state indicator"), axi.legend(fontsize=7)
    fig.tight_layout()
    return fig


# The centreline rulers of a cavity run: column prefix -> what an axis calls it
RULERS = {"botella": "spectral", "ghia": "Ghia"}


def _ruler(df):
    """"botella" (the spectral solution) where every row of ``df`` has its errors, else
    "ghia"."""
    has = "botella_u_rms" in df and len(df) > 0 and df["botella_u_rms"].notna().all()
    return "botella" if has else "ghia"


def _ruler_rms(df, ruler):
    """The larger of the u and v rms errors of each cavity row against ``ruler``."""
    return np.maximum(df[f"{ruler}_u_rms"].astype(float), df[f"{ruler}_v_rms"].astype(float))


STEADY = 0.05   # steady-state indicator |dE/dt|/E below which a run counts as steady


def stability_map(df, runs):
    """Outcome of every stability run: WCSPH over dt/dt_CFL x c/U (KDK, with the linear
    acoustic limit of lattice.acoustic_dt_limit; AB3 runs, if any, in a top row with
    their own limit), ISPH over dt/dt_CFL, both over Re.
    Colour: final density RMS (stable runs); red cross: diverged, with its time."""
    from ..core.lattice import acoustic_dt_limit
    from ..methods.wcsph import AB3_IMAG_LIMIT
    integ = df["integrator"].astype(str) if "integrator" in df else ""
    ab3 = (df["method"] == "wcsph") & (integ == "ab3") & (df["dt_mode"] == "cfl")
    ab3_runs, df = df[ab3], df[~ab3]
    fig, axes = plt.subplots(1, 3, figsize=(17, 5))
    ok_all = ~df["diverged"].to_numpy(bool)
    rms = np.log10(df["density_rms_final"].astype(float)[ok_all])
    norm = Normalize(rms.min(), rms.max()) if len(rms) else None
    for method, ykey, ax in (("wcsph", "c_factor", axes[0]), ("isph", None, axes[1])):
        d = df[(df["method"] == method) & (df["dt_mode"] == "cfl")]
        if d.empty:
            ax.set_visible(False)
            continue
        x = d["dt_factor"].astype(float).to_numpy()
        y = d[ykey].astype(float).to_numpy() if ykey else np.ones(len(d))
        ok = ~d["diverged"].to_numpy(bool)
        sc = ax.scatter(x[ok], y[ok], c=np.log10(d["density_rms_final"].astype(float)[ok]),
                        norm=norm, s=140, cmap="viridis", edgecolor="k", zorder=3)
        ax.scatter(x[~ok], y[~ok], marker="x", s=140, c="red", zorder=3)
        for xv, yv, t in zip(x[~ok], y[~ok], d["t_diverged"].astype(float)[~ok]):
            ax.annotate(f"t={t:.2g}", (xv, yv), textcoords="offset points", xytext=(7, 5),
                        fontsize=7, color="red")
        ticks = sorted(set(x))
        ax.set_xscale("log", base=2), ax.set_xticks(ticks, [f"{v:g}" for v in ticks])
        ax.set_xlabel("dt / dt_CFL")
        if ykey:
            h_factor = float(d["h_factor"].iloc[0]) if "h_factor" in d else 2.0
            cs = np.array(sorted(set(y)))
            # dt_CFL = cfl h / (c + U): the acoustic limit c dt/dx < L reads
            # dt/dt_CFL < L (c + U) / (cfl h_factor c)
            limit = acoustic_dt_limit(h_factor) * (cs + 1.0) / (0.25 * h_factor * cs)
            ax.plot(limit, cs, "k--", label="linear acoustic limit (KDK)")
            labels = [f"{v:g}" for v in cs]
            if len(ab3_runs):
                # AB3 is stable for omega dt < AB3_IMAG_LIMIT, omega = c |G|_max and
                # |G|_max dx = 2 / L: a row of its own above the KDK map
                row_y = 2.0 * cs.max()
                c_ab3 = float(ab3_runs["c_factor"].iloc[0])
                xa = ab3_runs["dt_factor"].astype(float).to_numpy()
                oka = ~ab3_runs["diverged"].to_numpy(bool)
                ax.scatter(xa[oka], np.full(oka.sum(), row_y), marker="D", s=110,
                           c=np.log10(ab3_runs["density_rms_final"].astype(float)[oka]),
                           norm=norm, cmap="viridis", edgecolor="k", zorder=3)
                ax.scatter(xa[~oka], np.full((~oka).sum(), row_y), marker="x", s=140,
                           c="red", zorder=3)
                lim_ab3 = (AB3_IMAG_LIMIT * acoustic_dt_limit(h_factor) / 2.0 * (c_ab3 + 1.0)
                           / (0.25 * h_factor * c_ab3))
                ax.plot([lim_ab3, lim_ab3], [row_y / 1.3, row_y * 1.3], "k:",
                        label="linear acoustic limit (AB3)")
                cs = np.append(cs, row_y)
                labels.append(f"AB3, {c_ab3:g}")
            ax.set_yscale("log", base=2), ax.set_yticks(cs, labels)
            ax.set_ylabel("c / U (KDK; top row AB3)"), ax.legend(fontsize=7, loc="upper right")
        else:
            ax.set_yticks([])
        ax.set_title(f"{method.upper()}, cavity N={int(d['n_particles'].iloc[0])}, "
                     f"t_end={float(d['t_end'].iloc[0]):g}")
        fig.colorbar(sc, ax=ax, label="log10 density RMS at t_end (stable runs)")
    ax = axes[2]
    d = df[df["dt_mode"] == "paper"]
    for method, mk in (("wcsph", "o"), ("isph", "s")):
        m = d[d["method"] == method].sort_values("Re", key=lambda s: s.astype(float))
        if m.empty:
            continue
        ok = ~m["diverged"].to_numpy(bool)
        re = m["Re"].astype(float).to_numpy()
        err = _ruler_rms(m, "ghia").to_numpy()     # over Re: Ghia tabulates them all
        steady = m["steady_indicator_final"].astype(float).to_numpy() < STEADY
        line, = ax.plot(re[ok], err[ok], mk + "-", mfc="none", label=method.upper())
        ax.plot(re[ok & steady], err[ok & steady], mk, c=line.get_color())
        ax.plot(re[~ok], np.full((~ok).sum(), 1.0), "rx", ms=10)
    ax.set_xscale("log"), ax.set_yscale("log")
    ax.set_xlabel("Re"), ax.set_ylabel("Ghia rms error at t_end (max of u, v)")
    ax.set_title(f"paper dt over Re (filled: steady, |dE/dt|/E < {STEADY:g}; x: diverged)",
                 fontsize=9)
    ax.legend()
    fig.tight_layout()
    return fig


def _pareto(t, e):
    """Indices of the runs no other run beats in both time and error, by time."""
    order = np.argsort(t)
    front, best = [], np.inf
    for i in order:
        if e[i] < best:
            front.append(i)
            best = e[i]
    return front


def _series_order(series):
    """Paper mode first (WCSPH, ISPH, then the schemes beyond the paper by name), then the
    option sets by name."""
    method, variant = series
    return variant != "paper", variant, method not in ("wcsph", "isph"), method != "wcsph", method


def time_vs_error(df, runs):
    """CPU time (the runs are single-threaded; wall time on a shared machine is noise) against
    error, one marker per run (colour: method and option set, shape: dt mode), the Pareto
    front of each method and option set drawn: cavity (rms error at t_end against the
    spectral solution where every run has it, else against Ghia) and Couette (max error at
    t = 0.25)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    ok = ~df["diverged"].to_numpy(bool)
    ruler = _ruler(df[ok & (df["scene"] == "cavity")])
    for ax, scene, err, label in (
            (axes[0], "cavity", lambda d: _ruler_rms(d, ruler),
             {"botella": "rms error vs spectral (Botella & Peyret 1998; max of u, v)",
              "ghia": "Ghia rms error (max of u, v)"}[ruler]),
            (axes[1], "couette", lambda d: d["max_error"].astype(float),
             "max |u_x - u_exact| at t = 0.25")):
        d = df[(df["scene"] == scene) & ok]
        series = sorted(set(zip(d["method"], d["variant"])), key=_series_order)
        for k, (method, variant) in enumerate(series):
            m = d[(d["method"] == method) & (d["variant"] == variant)]
            colour = f"C{k}"
            t, e = m["cpu_time_s"].to_numpy(float), err(m).to_numpy(float)
            name = method.upper() + ("" if variant == "paper" else f" {variant}")
            for mode, mk in (("paper", "o"), ("cfl", "^")):
                sel = (m["dt_mode"] == mode).to_numpy()
                if not sel.any():
                    continue
                if mode == "paper" and method not in SCENES[scene].paper_dt:
                    mode = "cfl (the paper gives no dt)"      # paper mode takes the CFL dt
                ax.scatter(t[sel], e[sel], c=colour, marker=mk, s=50, label=f"{name} dt {mode}")
                for ti, ei, n in zip(t[sel], e[sel], m["n_particles"][sel]):
                    ax.annotate(str(n), (ti, ei), textcoords="offset points", xytext=(4, 3),
                                fontsize=6)
            front = _pareto(t, e)
            ax.step(t[front], e[front], where="post", c=colour, lw=1)
        ax.set_xscale("log"), ax.set_yscale("log")
        # ticks at 1, 2, 5 x 10^k, labelled: the minor labels of a short log axis overlap
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(LogFormatterSciNotation(labelOnlyBase=False))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("CPU time to t_end [s] (one thread)"), ax.set_ylabel(label)
        ax.set_title(f"{scene}: time against error (lines: Pareto fronts)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _pysph_ghia(peer):
    """PySPH's (u, v) Ghia rms errors from a peer.csv table (benchmarks/peer_pysph.py), or
    () without one or without its PySPH row."""
    rows = peer[peer["code"].str.startswith("PySPH")] if peer is not None else ()
    return tuple(rows.iloc[0][["ghia_u_rms", "ghia_v_rms"]].astype(float)) if len(rows) else ()


def variants_ghia(df, runs, peer=None):
    """Cavity runs of the variants at their largest N and Re = 1000: centreline profiles
    against Ghia, and per variant the Ghia rms errors and the density RMS at t_end, beside
    PySPH's Ghia errors where ``peer`` (the table results/benchmarks/peer.csv) is given.
    (The variants' Couette and Re = 100 checks are rows of the table.)"""
    cav = df[(df["scene"] == "cavity") & (df["Re"].astype(float) == 1000.0)]
    cav = cav[cav["n_particles"] == cav["n_particles"].max()]
    fig, (au, av, ab) = plt.subplots(1, 3, figsize=(17, 6.5))
    for name in cav["name"]:
        ds = runs[name]
        if ds.attrs["status"] != "completed":
            continue
        label = f"{ds.attrs['method'].upper()} {ds.attrs.get('variant', 'paper')}"
        au.plot(ds["u_vertical"].values[-1], ds["y_line"], label=label)
        av.plot(ds["x_line"], ds["v_horizontal"].values[-1], label=label)
    reference_points(au, av, 1000)
    n = cav["n_particles"].max() if len(cav) else 0
    au.set_title(f"cavity Re = 1000, N = {n}, t = 55")
    au.set_xlabel("u(x = 0.5) / U"), au.set_ylabel(Y)
    av.set_xlabel(X), av.set_ylabel("v(y = 0.5) / U")
    # one legend for both profile panels, below them, where it has room to be read
    handles, names = au.get_legend_handles_labels()
    fig.legend(handles, names, loc="lower left", bbox_to_anchor=(0.0, 0.0), ncol=4,
               fontsize=8, frameon=False)
    k = np.arange(len(cav))
    labels = [f"{m.upper()} {v}" for m, v in zip(cav["method"], cav["variant"])]
    ruler = _ruler(cav)
    ab.bar(k - 0.27, cav[f"{ruler}_u_rms"].astype(float), 0.27, label=f"{RULERS[ruler]} rms u")
    ab.bar(k, cav[f"{ruler}_v_rms"].astype(float), 0.27, label=f"{RULERS[ruler]} rms v")
    ab.bar(k + 0.27, cav["density_rms_final"].astype(float), 0.27, label="density RMS")
    for value, what, ls in zip(_pysph_ghia(peer), "uv", (":", "-.")):
        ab.axhline(value, color="grey", ls=ls, lw=1, label=f"PySPH TVF {what} ({value:.3f})")
    ab.set_xticks(k, labels, rotation=45, ha="right", fontsize=7)
    ab.set_yscale("log"), ab.legend(fontsize=7)
    ab.set_ylabel(f"at t_end: {RULERS[ruler]} rms error / U, node density RMS / rho0")
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    return fig


def monotone_prefix(e):
    """The length of the leading run of ``e`` (errors from coarse to fine) that decreases
    strictly: the range a convergence order is fitted over (points that have stopped
    improving say nothing about the order)."""
    k = 1
    while k < len(e) and np.isfinite(e[k]) and e[k] < e[k - 1]:
        k += 1
    return k if np.isfinite(e[0]) else 0


def convergence(df, runs):
    """Error against dx (log-log) per method and variant: the cavity against the spectral
    solution at Re = 1000 (Ghia's steady tables otherwise: ``_ruler``) and, where the table
    has it, against the finite-difference reference at t_end
    (``fd_*_rms``); a channel (Couette, Poiseuille) against its exact solution
    (``max_error`` at t_end). The order is fitted over the coarsest points while the error
    still falls (``monotone_prefix``) and its N range named; WCSPH has filled markers and
    solid lines, ISPH open markers and dashed lines offset by 2 % in dx, so one is seen
    where it lies on the other."""
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    ruler = _ruler(df[df["scene"] == "cavity"]) if "scene" in df else "ghia"
    columns = ((f"{ruler}_u_rms", "o", f"u rms vs {RULERS[ruler]}"),
               (f"{ruler}_v_rms", "s", f"v rms vs {RULERS[ruler]}"),
               ("fd_u_rms", "^", "u rms vs FD(t_end)"), ("fd_v_rms", "v", "v rms vs FD(t_end)"),
               ("max_error", "d", "max error vs exact"))
    groups = df[~df["diverged"].to_numpy(bool)].groupby(["method", "variant"])
    for k, ((method, variant), g) in enumerate(groups):
        g = g.sort_values("n_particles")
        n = g["n_particles"].to_numpy(int)
        isph = method == "isph"
        dx = 1.0 / np.sqrt(n.astype(float)) * (1.02 if isph else 1.0)
        for col, mk, what in columns:
            e = g[col].to_numpy(float) if col in g else np.full(len(g), np.nan)
            if np.isnan(e).all():
                continue
            m = monotone_prefix(e)
            fit = (f"order {np.polyfit(np.log(dx[:m]), np.log(e[:m]), 1)[0]:.2f} "
                   f"(N {n[0]}-{n[m - 1]})" if m > 1 else "no monotone range")
            ax.loglog(dx, e, mk + ("--" if isph else "-"), c=f"C{k}",
                      mfc="none" if isph else f"C{k}",
                      label=f"{method.upper()} {variant} {what}: {fit}")
    ax.set_xlabel("dx / L (ISPH offset by 2 %)"), ax.set_ylabel("error at t_end / U")
    ax.set_title("convergence: orders fitted over the monotone range only", fontsize=9)
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def pressure_gauge(df, runs):
    """ISPH's pressure level in (3.12), which the projection leaves free and the paper does
    not state (paper mode: min p = 0 over the particles; ``background_pressure`` p_b puts
    min p at p_b rho0 U^2): per N, the Ghia rms errors and the node density RMS (5.3) at
    t_end against p_b, and the density RMS over time at the largest N. Diverged runs are
    left out (NaN)."""
    cav = df[df["scene"] == "cavity"]
    cav = cav.assign(pb=cav["background_pressure"].astype(float)
                     if "background_pressure" in cav else 0.0)
    fig, (ae, ad, ah) = plt.subplots(1, 3, figsize=(16, 4.8))
    for k, (n, g) in enumerate(cav.sort_values("pb").groupby("n_particles")):
        ae.plot(g["pb"], g["ghia_u_rms"].astype(float), "o-", c=f"C{k}", label=f"N={n}: u")
        ae.plot(g["pb"], g["ghia_v_rms"].astype(float), "s--", c=f"C{k}", label=f"N={n}: v")
        ad.plot(g["pb"], g["density_rms_final"].astype(float), "o-", c=f"C{k}", label=f"N={n}")
    for ax, what in ((ae, "Ghia rms error at t_end"), (ad, "node density RMS / rho0 at t_end")):
        ax.set_xscale("symlog", linthresh=0.03), ax.set_yscale("log")
        ax.set_xlabel("background pressure p_b (min p / (rho0 U^2))"), ax.set_ylabel(what)
        ax.legend(fontsize=7)
    largest = cav[cav["n_particles"] == cav["n_particles"].max()].sort_values("pb")
    for name, pb in zip(largest["name"], largest["pb"]):
        ds = runs[name]
        if ds.attrs["status"] == "completed":
            ah.plot(ds["t_sample"], ds["density_rms"], label=f"p_b = {pb:g}")
    ah.set_xlabel(T), ah.set_ylabel("node density RMS / rho0"), ah.legend(fontsize=7)
    ah.set_title(f"N = {largest['n_particles'].max() if len(largest) else 0}")
    ae.set_title("ISPH cavity: the pressure level of (3.12)")
    fig.tight_layout()
    return fig


def smoothing_length(df, runs):
    """The choice of h / dx, which the paper does not state: against it, (a) the Couette
    node density RMS (5.3) and max deviation (6.7) at t_end, (b) the cavity's centreline
    rms against the spectral solution (Ghia's at another Re) and its node density RMS,
    both methods."""
    fig, (ac, ak) = plt.subplots(1, 2, figsize=(12, 4.8))
    styles = {"wcsph": ("C0", "o"), "isph": ("C1", "s")}
    for method, (colour, marker) in styles.items():
        for scene, ax in (("couette", ac), ("cavity", ak)):
            d = df[(df.scene == scene) & (df.method == method)].sort_values("h_factor")
            if d.empty:
                continue
            ok = d[~d.diverged]
            if scene == "couette":
                ax.semilogy(ok.h_factor, ok.max_error, "-" + marker, color=colour,
                            label=f"{method.upper()} max deviation (6.7) / U")
            else:
                ruler = _ruler(ok)
                for c, ls in (("u", "-"), ("v", ":")):
                    ax.semilogy(ok.h_factor, ok[f"{ruler}_{c}_rms"], ls + marker,
                                color=colour, mfc=colour if c == "u" else "none",
                                label=f"{method.upper()} {c} rms against {RULERS[ruler]} / U")
            ax.semilogy(ok.h_factor, ok.density_rms_final, "--", marker=marker,
                        color=colour, alpha=0.6, label=f"{method.upper()} node density RMS")
            for h in d[d.diverged].h_factor:
                ax.axvline(h, color=colour, lw=0.8, ls=":")
    n = int(df.n_particles.iloc[0]) if len(df) else 0
    ac.set_title(f"(a) Couette, N = {n}, t = {_end(df, 'couette')}")
    ak.set_title(f"(b) lid-driven cavity, N = {n}, t = {_end(df, 'cavity')}")
    for ax in (ac, ak):
        ax.set_xlabel("h / dx"), ax.legend(fontsize=7)
        ax.set_ylabel("error / U; node density RMS (5.3) / rho0")
    fig.tight_layout()
    return fig


def implied_sound_speed(df):
    """{N: the c / U whose CFL step, dt = cfl h / (c + U), is the paper's dt}, from the
    sound-speed table: each CFL row's (c + U) dt_CFL over a paper-dt row's dt, less U
    (U = 1), averaged over the CFL rows of that N (they agree to round-off)."""
    out = {}
    for n, d in df[df.scene == "cavity"].groupby("n_particles"):
        paper, cfl = d[d.dt_mode == "paper"], d[d.dt_mode == "cfl"]
        dt_paper = (paper.dt.astype(float).iloc[0] if len(paper)
                    else SCENES["cavity"].paper_dt["wcsph"])
        out[int(n)] = float(np.mean((cfl.c_factor.astype(float) + 1.0)
                                    * cfl.dt.astype(float) / dt_paper - 1.0))
    return out


def sound_speed(df, runs):
    """WCSPH cavity against c / U at the paper's dt and at each c's own CFL step: (a) the
    larger of the u and v rms errors against the spectral solution, (b) the node density
    RMS (5.3) at t_end, (c) CPU time; one line per N and time-step rule, the c whose CFL
    step is the paper's dt marked for each N."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    implied = implied_sound_speed(df)
    for k, ((n, mode), d) in enumerate(df.groupby(["n_particles", "dt_mode"])):
        d = d.sort_values("c_factor")
        ok = d[~d.diverged]
        c = ok.c_factor.astype(float)
        style = dict(color=f"C{sorted(implied).index(n) if n in implied else k}",
                     ls="-" if mode == "paper" else "--", marker="o" if mode == "paper" else "s")
        label = f"N = {n}, " + ("the paper's dt" if mode == "paper" else "CFL step")
        axes[0].loglog(c, _ruler_rms(ok, _ruler(ok)), label=label, **style)
        axes[1].loglog(c, ok.density_rms_final.astype(float), label=label, **style)
        axes[2].loglog(c, ok.cpu_time_s.astype(float), label=label, **style)
        for cd in d[d.diverged].c_factor:
            axes[0].plot(float(cd), 0.3, "x", color=style["color"], ms=9)
    for n, c in implied.items():
        for ax in axes:
            ax.axvline(c, color=f"C{sorted(implied).index(n)}", lw=0.8, ls=":")
        axes[0].text(c, 0.03 + 0.2 * sorted(implied).index(n),
                     f" the paper's dt is the\n CFL step of c = {c:.0f} U\n (N = {n})",
                     fontsize=7, color=f"C{sorted(implied).index(n)}", va="bottom",
                     ha="right", transform=axes[0].get_xaxis_transform())
    ruler = RULERS[_ruler(df[~df.diverged])]
    axes[0].set_ylabel(f"max(u, v) rms against {ruler} / U")
    axes[1].set_ylabel("node density RMS (5.3) / rho0 at t_end")
    axes[2].set_ylabel("CPU time to t_end [s]")
    for ax, t in zip(axes, ("(a) error", "(b) density", "(c) cost")):
        ax.set_xlabel("c / U"), ax.set_title(f"{t}, WCSPH cavity, t = {_end(df, 'cavity')}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _wall_case(row):
    if str(row.get("wall_reflect", "True")) in ("False", "0", "0.0"):
        return "net off"
    if float(row.get("wall_force", 0.0) or 0.0) > 0:
        return "wall force"
    return "net on (paper mode)"


def wall_safety_net(df, runs):
    """The wall safety net (``guard.reflect``) in the cavity: per method and N, (a) the
    error against the spectral solution with the net (paper mode), without it (a cross at
    the time the run stopped: a particle left the cavity) and with Monaghan's wall force
    instead; (b) how often the net acted and on how many particles."""
    fig, (ae, ar) = plt.subplots(1, 2, figsize=(13, 4.8))
    df = df.assign(case=[_wall_case(r) for _, r in df.iterrows()])
    groups = [(m, n) for m in ("wcsph", "isph") for n in sorted(df.n_particles.unique())
              if len(df[(df.method == m) & (df.n_particles == n)])]
    cases = ("net on (paper mode)", "net off", "wall force")
    ruler = _ruler(df[~df.diverged])
    for j, case in enumerate(cases):
        for k, (m, n) in enumerate(groups):
            r = df[(df.method == m) & (df.n_particles == n) & (df.case == case)]
            if r.empty:
                continue
            r = r.iloc[0]
            x = k + (j - 1) * 0.27
            if r.diverged:
                ae.plot(x, 0.3, "x", color=f"C{j}", ms=10)
                ae.text(x, 0.3, f" t = {r.t_diverged:.3g}", fontsize=7, rotation=90,
                        va="bottom")
                continue
            ae.bar(x, max(float(r[f"{ruler}_u_rms"]), float(r[f"{ruler}_v_rms"])), 0.27,
                   color=f"C{j}", label=case if k == 0 else None)
            if case == "net off":
                continue
            x = k + (j - 1) * 0.2
            ar.bar(x - 0.05, max(float(r.wall_reflections), 0.5), 0.1, color=f"C{j}",
                   label=f"{case}: reflections" if k == 0 else None)
            ar.bar(x + 0.05, max(float(r.wall_reflected_particles), 0.5), 0.1,
                   color=f"C{j}", alpha=0.5,
                   label=f"{case}: particles reflected" if k == 0 else None)
    ticks = [f"{m.upper()} N={n}" for m, n in groups]
    ae.plot([], [], "x", color="C1", label="net off: stopped, a particle left the cavity")
    for ax in (ae, ar):
        ax.set_xticks(range(len(groups)), ticks), ax.set_yscale("log")
        ax.legend(fontsize=7)
    ae.set_ylabel(f"max(u, v) rms against {RULERS[ruler]} / U at t_end")
    ar.set_ylabel("count over the run (0 drawn at 0.5)")
    ae.set_title(f"(a) cavity error, t = {_end(df, 'cavity')}")
    ar.set_title("(b) the safety net's uses")
    fig.tight_layout()
    return fig


def poisson_cost(df, runs):
    """ISPH's Poisson solve, the paper's SOR against the spectral solve: (a) CPU time to
    t_end (solid) and in the solve (dashed) against N, Couette and cavity; (b) the solve's
    share of the run's CPU time and SOR's mean iterations per step."""
    fig, (at, ash) = plt.subplots(1, 2, figsize=(13, 4.8))
    for k, ((scene, solver), d) in enumerate(df.groupby(["scene", "poisson_solver"])):
        d = d[~d.diverged].sort_values("n_particles")
        n = d.n_particles.astype(int)
        style = dict(color=f"C{k}", marker="o" if solver == "spectral" else "s")
        label = f"{scene}, {solver}"
        at.loglog(n, d.cpu_time_s.astype(float), "-", label=f"{label}: run", **style)
        at.loglog(n, d.cpu_poisson_s.astype(float), "--", mfc="none",
                  label=f"{label}: the solve", **style)
        share = d.cpu_poisson_s.astype(float) / d.cpu_time_s.astype(float)
        ash.semilogx(n, 100 * share, "-", label=label, **style)
        if solver == "sor":
            for x, y, it in zip(n, 100 * share, d.poisson_iterations_mean.astype(float)):
                ash.annotate(f"{it:.0f} it.", (x, y), fontsize=7, xytext=(3, 3),
                             textcoords="offset points")
    at.set_xlabel("N (fluid particles)"), at.set_ylabel("CPU time [s]")
    ash.set_xlabel("N (fluid particles)")
    ash.set_ylabel("Poisson solve / run CPU time [%] (SOR: mean iterations per step)")
    at.set_title("(a) ISPH: the run and its Poisson solve"), at.legend(fontsize=7)
    ash.set_title("(b) the solve's share"), ash.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _end(df, scene):
    ends = df[df.scene == scene].t_reached
    return f"{ends.max():g}" if len(ends) else "?"


def _config(row):
    """'ISPH isph_best N=3600': a configuration of a campaign row."""
    v = row["variant"]
    return f"{row['method'].upper()}{'' if v == 'paper' else ' ' + v} N={int(row['n_particles'])}"


def ensemble(df, runs):
    """The ensemble campaign: each configuration's K realisations (dots) and their mean
    +- one standard deviation (bars) of the centreline rms against the spectral solution, u
    and v, and of the final steady-state indicator, against N (configurations offset in
    N so the bars are seen apart)."""
    ok = df[~df["diverged"].to_numpy(bool)]
    ruler = _ruler(ok)
    cols = ((f"{ruler}_u_rms", f"u rms vs {RULERS[ruler]}"),
            (f"{ruler}_v_rms", f"v rms vs {RULERS[ruler]}"),
            ("steady_indicator_final", "steady indicator |dE/dt|/E at t_end"))
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    groups = list(ok.groupby(["method", "variant"]))
    for k, ((method, variant), g) in enumerate(groups):
        style = dict(c=f"C{k}", mfc="none" if method == "isph" else f"C{k}")
        shift = 1.0 + 0.04 * (k - (len(groups) - 1) / 2)
        for ax, (col, _) in zip(axes, cols):
            stats = g.groupby("n_particles")[col].agg(["mean", "std", "count"])
            n = stats.index.to_numpy(float) * shift
            ax.plot(g["n_particles"] * shift, g[col], ".", ms=4, c=f"C{k}", alpha=0.6)
            ax.errorbar(n, stats["mean"], yerr=stats["std"], fmt="o-" if method == "wcsph"
                        else "s--", capsize=4, ms=6, **style,
                        label=f"{method.upper()} {variant} (K = {int(stats['count'].min())})")
    for ax, (_, what) in zip(axes, cols):
        ax.set_xscale("log"), ax.set_yscale("log")
        ax.set_xlabel("N (offset per configuration)"), ax.set_ylabel(what)
    axes[0].legend(fontsize=7)
    fig.suptitle("Ensemble: realisations differing by a seeded lattice perturbation of "
                 "1e-6 dx; mean +- one standard deviation (Re = 1000, t = 55)", fontsize=10)
    fig.tight_layout()
    return fig


def steady_re(df, runs):
    """The steady campaign: the centreline profiles u(x = 0.5) and v(y = 0.5) at the end of
    each run, per Re, against Ghia et al.'s columns (and the spectral points at Re = 1000)."""
    by_re = {}
    for ds in runs.values():
        by_re.setdefault(float(ds.attrs["Re"]), []).append(ds)
    res = sorted(by_re)
    fig, axes = plt.subplots(2, len(res), figsize=(5 * len(res), 9), squeeze=False)
    for c, re in enumerate(res):
        au, av = axes[0, c], axes[1, c]
        for k, ds in enumerate(sorted(by_re[re], key=lambda d: (d.attrs["method"],
                                                              d.attrs.get("variant", "")))):
            v = ds.attrs.get("variant", "paper")
            label = f"{ds.attrs['method'].upper()} {v}, t = {ds.attrs['t_reached']:g}"
            if _diverged(au, ds):
                continue
            ls = "-" if ds.attrs["method"] == "wcsph" else "--"
            au.plot(ds["u_vertical"].values[-1], ds["y_line"], ls, c=f"C{k}", label=label)
            av.plot(ds["x_line"], ds["v_horizontal"].values[-1], ls, c=f"C{k}", label=label)
        if tabulated(re):
            reference_points(au, av, re)
        au.set_title(f"Re = {re:g}, N = {by_re[re][0].attrs['n_particles']}")
        au.set_xlabel("u(x = 0.5) / U"), au.set_ylabel(Y)
        av.set_xlabel(X), av.set_ylabel("v(y = 0.5) / U")
        au.legend(fontsize=6), av.legend(fontsize=6)
    fig.tight_layout()
    return fig


# stream-function and vorticity contour levels of Ghia et al. (1982), Table III
PSI_LEVELS = sorted([-0.1175, -0.115, -0.11, -0.1, -0.09, -0.07, -0.05, -0.03, -0.01,
                     -1e-4, -1e-5, -1e-7, 1e-8, 1e-7, 1e-6, 1e-5, 5e-5, 1e-4, 2.5e-4, 5e-4,
                     1e-3, 1.5e-3, 3e-3])
OMEGA_LEVELS = [-5, -4, -3, -2, -1, -0.5, 0, 0.5, 1, 2, 3, 4, 5]
# one pressure scale for every panel (the lid's corners, where p is singular, clipped)
P_LEVELS = np.linspace(-0.1, 0.3, 21)


def _fields(ds):
    """(x, psi, omega, p or None, measures) of a run file's or the reference's final
    field on the measuring grid; the measures are those the file records (the tables')."""
    from ..flows import field
    g = ds["x_field"].values
    d = g[1] - g[0]
    u, v = ds["u_field"].values, ds["v_field"].values
    if "psi_field" in ds:             # the finite-difference reference: its own
        psi, omega, p = ds["psi_field"].values, ds["omega_field"].values, None
    else:
        omega = field.vorticity(u, v, d)
        psi, p = field.stream_function(omega, d), ds["p_field"].values
        p = p - field.bilinear(p, d, 0.5, 0.5)      # relative to the centre, as Botella's
    return g, psi, omega, p, {k: float(ds.attrs[k]) for k in field.MEASURES}


def cavity_fields(df, runs, reference=None):
    """The flow at t_end: vorticity contours, stream-function contours (Ghia's levels, the
    corner eddies' included; the primary vortex and the eddies' centres marked) and the
    pressure relative to the centre's, for the finite-difference reference and each run (the
    particles' fields SPH-interpolated on the measuring grid; psi from lap psi = -omega)."""
    rows = ([("finite differences " f"{reference.attrs['grid'] - 1}^2", reference)]
            if reference is not None and "u_field" in reference else [])
    rows += [(_label(ds) + ("" if ds.attrs.get("variant", "paper") == "paper"
                             else f" {ds.attrs['variant']}"), ds) for ds in runs.values()]
    fig, axes = plt.subplots(len(rows), 3, figsize=(13, 4.1 * len(rows)), squeeze=False)
    for r, (name, ds) in enumerate(rows):
        ao, ap, ar = axes[r]
        if "u_field" not in ds or ("status" in ds.attrs and _diverged(ao, ds)):
            for ax in axes[r]:
                ax.set_axis_off()
            ao.text(0.5, 0.5, f"{name}: no field", ha="center", transform=ao.transAxes)
            continue
        g, psi, omega, p, m = _fields(ds)
        ao.contour(g, g, omega, OMEGA_LEVELS, cmap="RdBu_r", linewidths=0.8)
        ap.contour(g, g, psi, [lv for lv in PSI_LEVELS if lv < 0], colors="k",
                   linewidths=0.6)
        ap.contour(g, g, psi, [lv for lv in PSI_LEVELS if lv > 0], colors="C3",
                   linewidths=0.7)
        ap.plot(m["vortex_x"], m["vortex_y"], "b+", ms=10)
        for e in ("eddy_br", "eddy_bl"):
            ap.plot(m[f"{e}_x"], m[f"{e}_y"], "rx", ms=7)
        ao.set_title(f"{name}: vorticity (levels {OMEGA_LEVELS[0]} ... {OMEGA_LEVELS[-1]})",
                     fontsize=8)
        ap.set_title(f"stream function: psi_min = {m['psi_min']:.4f} at "
                     f"({m['vortex_x']:.3f}, {m['vortex_y']:.3f}); eddies (red)", fontsize=8)
        if p is None:
            ar.text(0.5, 0.5, "the vorticity / stream-function\nreference has no pressure",
                    ha="center", va="center", transform=ar.transAxes, fontsize=8)
        else:
            cf = ar.contourf(g, g, p, P_LEVELS, cmap="viridis", extend="both")
            fig.colorbar(cf, ax=ar, label="(p - p(0.5, 0.5)) / (rho0 U^2)")
            ar.set_title("pressure (one scale; the lid's corners clipped)", fontsize=8)
        for ax in axes[r]:
            ax.set_aspect("equal"), ax.set_xlim(0, 1), ax.set_ylim(0, 1)
            ax.set_xlabel(X, fontsize=7), ax.set_ylabel(Y, fontsize=7)
            ax.tick_params(labelsize=6)
    fig.tight_layout()
    return fig


CAMPAIGN_PLOTS = {"stability": stability_map, "time_vs_error": time_vs_error,
                  "variants": variants_ghia, "convergence": convergence,
                  "poiseuille": convergence, "gauge": pressure_gauge,
                  "hdx": smoothing_length, "sound": sound_speed, "walls": wall_safety_net,
                  "solvers": poisson_cost, "ensemble": ensemble, "steady": steady_re,
                  "flow": cavity_fields}
