"""Study-level analysis of run files: the summary table, one row per run."""
import numpy as np
import pandas as pd
import xarray as xr

COLUMNS = ["scene", "method", "n_particles", "status", "dt", "n_steps", "t_reached",
           "cpu_time_s", "wall_time_s", "density_rms_final", "density_mean_final",
           "max_error", "ghia_u_rms", "ghia_u_max", "ghia_v_rms", "ghia_v_max",
           "vortex_x", "vortex_y", "steady_indicator_final", "wall_reflections"]


def summary_row(path):
    """One summary row of a run file; NaN where a quantity does not apply or the run
    diverged (never a number from a diverged run's garbage)."""
    with xr.open_dataset(path) as ds:
        a = ds.attrs
        row = {k: a.get(k, np.nan) for k in COLUMNS}
        done = a["status"] == "completed"
        row["density_rms_final"] = float(ds["density_rms"].values[-1]) if done else np.nan
        row["density_mean_final"] = float(ds["density_mean"].values[-1]) if done else np.nan
        row["variant"] = a.get("variant", "paper")
        row["file"] = str(path)
    return row


def summary_table(paths):
    df = pd.DataFrame([summary_row(p) for p in paths])
    df = df.sort_values(["scene", "method", "n_particles"]).reset_index(drop=True)
    return df[["variant"] + COLUMNS + ["file"]]
