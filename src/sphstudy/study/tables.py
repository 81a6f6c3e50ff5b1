"""Study-level analysis of run files: the summary table, one row per run."""
import numpy as np
import pandas as pd
import xarray as xr

from ..flows import diagnostics

COLUMNS = ["scene", "method", "n_particles", "status", "dt", "n_steps", "t_reached",
           "cpu_time_s", "wall_time_s", "density_rms_final", "density_mean_final",
           "max_error", "ghia_u_rms", "ghia_u_max", "ghia_v_rms", "ghia_v_max",
           "fd_u_rms", "fd_v_rms", "fd_ke_error", "vortex_x", "vortex_y", "steady_indicator_final",
           "wall_reflections", "wall_reflection_speed_max", "wall_reflection_depth_max",
           "integrator"]


def summary_row(path, reference=None):
    """One summary row of a run file; NaN where a quantity does not apply or the run
    diverged (never a number from a diverged run's garbage). With a reference Dataset
    (``fdcavity.solve``), a cavity run's profiles are also compared with it at t_end
    (``fd_u_rms``, ``fd_v_rms``, ``fd_ke_error``)."""
    with xr.open_dataset(path) as ds:
        a = ds.attrs
        row = {k: a.get(k, np.nan) for k in COLUMNS}
        done = a["status"] == "completed"
        row["density_rms_final"] = float(ds["density_rms"].values[-1]) if done else np.nan
        row["density_mean_final"] = float(ds["density_mean"].values[-1]) if done else np.nan
        if "steady_indicator_final" in a:   # recomputed: one definition for old files too
            row["steady_indicator_final"] = float(diagnostics.steady_rate(
                ds["time"].values, ds["kinetic_energy"].values,
                diagnostics.STEADY_WINDOW * a["t_end"]))
        if reference is not None and done and "u_vertical" in ds:
            row.update(diagnostics.reference_errors(ds, reference))
        row["variant"] = a.get("variant", "paper")
        row["file"] = str(path)
    return row


def _reference(path):
    return xr.load_dataset(path) if path else None


def summary_table(paths, reference=None):
    """The summary rows of run files (``reference``: an optional path of the cavity's
    finite-difference reference)."""
    ref = _reference(reference)
    df = pd.DataFrame([summary_row(p, ref) for p in paths])
    df = df.sort_values(["scene", "method", "n_particles"]).reset_index(drop=True)
    return df[["variant"] + COLUMNS + ["file"]]


KEY_PARAMS = ("dt_mode", "dt_factor", "c_factor", "Re", "t_end", "h_factor")


def campaign_table(paths, names, reference=None):
    """One row per campaign run: the summary columns, the run's name, every parameter
    that varies across the campaign (``param_*`` attributes) and, for a diverged run,
    the time it diverged."""
    rows = []
    ref = _reference(reference)
    for name, path in zip(names, paths):
        row = summary_row(path, ref)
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
