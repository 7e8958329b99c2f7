"""The ``track`` report: its table (``track.csv``) and its ``summary.json``, built from a
:class:`~srbfdp.inference.track.TrackResult`.
"""

from __future__ import annotations

import numpy as np


def _median(x):
    return np.median(x) if len(x) else float("nan")


TRACK_COLUMNS = ("time_s", "effective_throat_area_m2", "effective_throat_area_std_m2", "noise_intensity")


def track_table(result):
    """``track.csv``: exactly the columns of docs/cli.md, 'Report folder' (SI; D in Pa^2/s)."""
    import pandas as pd

    return pd.DataFrame({
        "time_s": result.time, "effective_throat_area_m2": result.area,
        "effective_throat_area_std_m2": result.area_std, "noise_intensity": result.noise_intensity,
    }, columns=list(TRACK_COLUMNS))


def track_summary(result, firing: str, motor, inputs: dict | None = None) -> dict:
    """``summary.json`` of a track report: ``changes_s`` plus what was chosen and why, and last
    the ``inputs`` the command was given (when given)."""
    from .summary import default_versions

    summary = {
        "schema": "srbfdp.track/1",
        "firing": firing,
        "motor": motor.name,
        "motor_source": motor.source,
        "method": "sequential dynamical inference of Eq. 20 (effective throat s_et, noise intensity D)",
        "changes_s": list(result.changes),
        "changes": result.change_details(),
        "window_s": result.window,
        "n_windows": int(result.time.size),
        "span_s": list(result.span),
        "step_s": result.step,
        "decimation": result.decimation,
        "relaxation_rate_per_s": result.relaxation_rate,
        "lambda_h": result.relaxation_rate * result.step * result.decimation,
        "sensor_noise_std_Pa": result.sensor_noise_std,
        "inflation_relative_per_window": result.inflation,
        "false_alarm_per_window": result.false_alarm,
        "change_test": "innovation q_k = g^T (A + A Sigma_prior A)^+ g > chi2.isf(false_alarm, dof); "
                       "flagged runs merge; dated at the start of the first flagged window",
        "throat_area0_m2": result.throat_area0,
        "effective_throat_area_median_m2": float(_median(result.area)),
        "noise_intensity_median_Pa2_s": float(_median(result.noise_intensity)),
        **result.burn,
        "units": {"time_s": "s", "effective_throat_area_m2": "m2", "effective_throat_area_std_m2": "m2",
                  "noise_intensity": "Pa^2/s"},
        "notes": list(result.notes),
        "versions": default_versions(),
    }
    if inputs is not None:
        summary["inputs"] = dict(inputs)
    return summary
