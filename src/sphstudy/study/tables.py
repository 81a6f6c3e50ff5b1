"""Study-level analysis of run files: the summary table, one row per run."""
import os

import numpy as np
import pandas as pd
import xarray as xr

from ..flows import diagnostics, field
from ..flows.reference import BOTELLA_RE, global_errors

COLUMNS = ["scene", "method", "n_particles", "status", "dt", "n_steps", "t_reached",
           "cpu_time_s", "wall_time_s", "density_rms_final", "density_mean_final",
           "max_error", "ghia_u_rms", "ghia_u_max", "ghia_v_rms", "ghia_v_max",
           "botella_u_rms", "botella_u_max", "botella_v_rms", "botella_v_max",
           "ghia_mls_u_rms", "ghia_mls_u_max", "ghia_mls_v_rms", "ghia_mls_v_max",
           "botella_mls_u_rms", "botella_mls_u_max", "botella_mls_v_rms", "botella_mls_v_max",
           "fd_u_rms", "fd_v_rms", "fd_ke_error", "fd_field_rms", "vortex_x", "vortex_y",
           "vortex_psi", "vortex_omega", "field_kinetic_energy", "eddy_br_x", "eddy_br_y",
           "eddy_br_psi", "eddy_bl_x", "eddy_bl_y", "eddy_bl_psi",
           "kinetic_energy_final", "psi_min_error", "ke_error", "vortex_distance",
           "steady_indicator_final",
           "wall_reflections", "wall_reflected_particles", "wall_reflection_speed_max",
           "wall_reflection_depth_max", "divergence_rms_final", "grid_divergence_rms_final",
           "cpu_poisson_s", "poisson_iterations_mean", "integrator"]


def file_label(path, root=None):
    """The run file as a table names it: under the results folder ``root`` (wherever
    the study put it: ``snakemake --config results=...``), results/<path inside it>, so a
    table names the same file on every machine; without a root, the path as given."""
    if root is None:
        return str(path)
    return "/".join(("results", *os.path.relpath(path, root).split(os.sep)))


def summary_row(path, reference=None, root=None):
    """One summary row of a run file; NaN where a quantity does not apply or the run
    diverged (never a number from a diverged run's garbage). With a reference Dataset
    (``fdcavity.solve``), a cavity run's profiles are also compared with it at t_end
    (``fd_u_rms``, ``fd_v_rms``, ``fd_ke_error``); ``root``: the results folder
    (``file_label``)."""
    with xr.open_dataset(path) as ds:
        a = ds.attrs
        row = {k: a.get(k, np.nan) for k in COLUMNS}
        done = a["status"] == "completed"
        row["density_rms_final"] = float(ds["density_rms"].values[-1]) if done else np.nan
        row["density_mean_final"] = float(ds["density_mean"].values[-1]) if done else np.nan
        for var in ("divergence_rms", "grid_divergence_rms"):
            if done and var in ds:
                row[f"{var}_final"] = float(ds[var].values[-1])
        if "poisson_iterations" in ds:     # the solve's iterations, over the samples after t = 0
            row["poisson_iterations_mean"] = float(ds["poisson_iterations"].values[1:].mean())
        if "steady_indicator_final" in a:   # recomputed: one definition for old files too
            row["steady_indicator_final"] = float(diagnostics.steady_rate(
                ds["t_sample"].values, ds["kinetic_energy"].values,
                diagnostics.STEADY_WINDOW * a["t_end"]))
        if done and "u_vertical" in ds:    # from the profiles: files older than the ruler
            row.update(diagnostics.ruler_errors(ds, a["Re"]))
            if "x" in ds:                  # and by MLS of the final particles
                row.update(diagnostics.mls_ruler_errors(ds))
        if done:
            row["kinetic_energy_final"] = float(ds["kinetic_energy"].values[-1])
        if done and "vortex_psi" in a and float(a["Re"]) == BOTELLA_RE:
            # 1/2 int |u|^2 dA of the interpolated field where the file has it (the
            # particles' sum misses the half-spacing strip along the lid)
            row.update(global_errors(a["vortex_psi"], a["vortex_x"], a["vortex_y"],
                                     a.get("field_kinetic_energy",
                                           row["kinetic_energy_final"])))
        if reference is not None and done and "u_vertical" in ds:
            row.update(diagnostics.reference_errors(ds, reference))
        if not done:           # a diverged run's final field is no measure
            row.update({k: np.nan for k in field.MEASURES if k in row})
        row["variant"] = a.get("variant", "paper")
        row["file"] = file_label(path, root)
    return row


def _reference(path):
    return xr.load_dataset(path) if path else None


def summary_table(paths, reference=None, root=None):
    """The summary rows of run files (``reference``: an optional path of the cavity's
    finite-difference reference; ``root``: the results folder, ``file_label``)."""
    ref = _reference(reference)
    df = pd.DataFrame([summary_row(p, ref, root) for p in paths])
    df = df.sort_values(["scene", "method", "n_particles"]).reset_index(drop=True)
    return df[["variant"] + COLUMNS + ["file"]]


KEY_PARAMS = ("dt_mode", "dt_factor", "c_factor", "Re", "t_end", "h_factor")


def campaign_table(paths, names, reference=None, root=None):
    """One row per campaign run: the summary columns, the run's name, every parameter
    that varies across the campaign (``param_*`` attributes) and, for a diverged run,
    the time it diverged (``root``: the results folder, ``file_label``)."""
    rows = []
    ref = _reference(reference)
    for name, path in zip(names, paths):
        row = summary_row(path, ref, root)
        with xr.open_dataset(path) as ds:
            for k, v in ds.attrs.items():      # parameters; the measured dt etc. stay
                if k.startswith("param_") and k[len("param_"):] not in row:
                    row[k[len("param_"):]] = v
        row["name"] = name
        row["diverged"] = row["status"] != "completed"
        row["t_diverged"] = row["t_reached"] if row["diverged"] else np.nan
        rows.append(row)
    df = pd.DataFrame(rows)
    params = [c for c in df.columns if c not in COLUMNS and c not in
              ("name", "variant", "file", "diverged", "t_diverged")]
    varying = [c for c in params if c in KEY_PARAMS or df[c].astype(str).nunique() > 1]
    return df[["name", "variant"] + varying + COLUMNS + ["diverged", "t_diverged", "file"]]


SERIES_COLUMNS = ["scene", "method", "variant", "n_particles", "cells", "time",
                  "kinetic_energy", "density_mean", "density_rms", "steady_indicator",
                  "max_error", "ghia_u_rms", "ghia_v_rms", "botella_u_rms", "botella_v_rms"]


def series_rows(path):
    """A run's (or the finite-difference reference's) state at each of its output times:
    the sampled series (kinetic energy, node density mean and RMS (5.3), steady-state
    indicator) interpolated to the time, and the profile errors there (a channel's max
    error against its exact solution, a cavity's Ghia errors at a tabulated Re and the
    spectral ruler's at Re = 1000)."""
    rows = []
    with xr.open_dataset(path) as ds:
        a = ds.attrs
        reference = "n_particles" not in a
        for k, t in enumerate(ds["t_out"].values):
            row = {"scene": a["scene"], "method": a["method"],
                   "variant": a.get("variant", "paper"),
                   "n_particles": np.nan if reference else a["n_particles"],
                   "cells": a["grid"] - 1 if reference else np.nan, "time": float(t)}
            for var in ("kinetic_energy", "density_mean", "density_rms", "steady_indicator"):
                row[var] = (float(np.interp(t, ds["t_sample"].values, ds[var].values))
                            if var in ds else np.nan)
            row["max_error"] = (float(np.max(np.abs(ds["ux"].values[k]
                                                    - ds["ux_exact"].values[k])))
                                if "ux_exact" in ds else np.nan)
            if "u_vertical" in ds:
                row.update(diagnostics.ruler_errors(ds.isel(t_out=slice(0, k + 1)), a["Re"]))
            rows.append(row)
    return rows


def series_table(paths, reference=None):
    """The output-time rows (``series_rows``) of run files and of the cavity's reference,
    by scene, method, N and time."""
    rows = [r for p in [*paths, *([reference] if reference else [])] for r in series_rows(p)]
    df = pd.DataFrame(rows, columns=SERIES_COLUMNS)
    return df.sort_values(["scene", "method", "n_particles", "time"]).reset_index(drop=True)


H_FACTORS = (1.3, 1.5, 2.0, 2.5)


def lattice_table(h_factors=H_FACTORS, eta2_factor=0.01):
    """The linear analyses of ``core.lattice`` at each h/dx: the paper's viscous operator
    (3.13) applied to (y^2, 0) with and without its eta^2 = ``eta2_factor`` h^2 (exact: 2),
    Morris et al.'s, and the acoustic limit of c dt / dx (the CFL rule dt = 0.25 h / (c + U)
    is c dt / dx = 0.25 h/dx c / (c + U))."""
    from ..core.lattice import acoustic_dt_limit, lattice_laplacian
    from ..core.pairs import CLEARY, MORRIS
    rows = [{"h_factor": h,
             "laplacian_paper": lattice_laplacian(CLEARY, h, eta2_factor),
             "laplacian_paper_no_eta": lattice_laplacian(CLEARY, h, 0.0),
             "laplacian_morris": lattice_laplacian(MORRIS, h, eta2_factor),
             "acoustic_c_dt_dx_max": acoustic_dt_limit(h)} for h in h_factors]
    df = pd.DataFrame(rows)
    df["eta_share"] = 1.0 - df["laplacian_paper"] / df["laplacian_paper_no_eta"]
    df["acoustic_over_cfl"] = df["acoustic_c_dt_dx_max"] / (0.25 * df["h_factor"])
    return df
