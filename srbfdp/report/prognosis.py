"""The ``predict`` report: its tables (``prognosis.csv``, ``prognosis_cutoffs.csv``), its
``summary.json`` and the report folder, built from a prediction run.

The page (``index.html``) shows the plots first and then a few short tables in mm^2 (and in^2),
MPa and N at a handful of times; the full forecast stays in ``prognosis.csv`` (SI) and the
full ``prediction`` block in ``summary.json``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..prognose.predict import Prediction, PredictionSeries
from ..units import IN2, MPA

#: Rows of the page's forecast table: the cut-off, the end of the forecast and evenly between.
PAGE_ROWS = 6

#: summary.json blocks the page leaves to its tables (they would be hundreds of raw rows).
PAGE_OMITS = ("prediction", "predictions", "prognostic_metrics")


def prediction_block(pred: Prediction) -> dict[str, Any]:
    """The ``prediction`` block of summary.json (docs/cli.md, 'Report folder')."""
    fc = pred.forecast
    q_p = np.quantile(fc.pressure_at_to, (0.05, 0.5, 0.95))
    bo = pred.burnout
    end = float(fc.time[-1])
    out = {
        "at_s": pred.at_s, "to_s": pred.to_s, "model": pred.model_name,
        "model_detail": pred.chosen.label if pred.chosen is not None else pred.kind,
        "model_option": pred.model_option,
        "hole_area_at_to_m2": fc.at_to(),
        "pressure_at_to_Pa": {"p05": q_p[0], "p50": q_p[1], "p95": q_p[2]},
        "thrust_at_to_N": {"p05": fc.thrust[0, -1], "p50": fc.thrust[1, -1], "p95": fc.thrust[2, -1]},
        "forecast_end_s": end,
        "horizon_beyond_burnout": bool(fc.stopped_at_burnout),
        "burnout_predicted_s": bo,
        "samples": fc.n_samples,
        "onset_s": pred.onset_s,
        "fit_onset_s": pred.fit_onset_s,
        "breach_probability_at_cutoff": pred.breach_probability,
        "reading_at_cutoff": pred.reading,
        "fit_window_s": list(pred.fit_window_s) if pred.fit_window_s else None,
        "decimation": pred.decimation,
        "model_average": {
            "weights": pred.weights,
            "method": ("Bayesian model averaging: posterior model probabilities from the log evidence under equal "
                       "prior odds, samples allocated in proportion; below the detection threshold the growth "
                       "models share the probability that a breach has begun and the nominal course the rest"),
        },
        "model_error": pred.model_error,
        "parameters": pred.chosen.parameters() if pred.chosen is not None else {},
        "priors": pred.chosen.prior if pred.chosen is not None else {},
        "model_description": (pred.chosen.model.describe() if pred.chosen is not None
                              else "nominal course: s_h = 0"),
        "model_choice": ("the average of the growth models (model_average); 'model' names the heaviest, scored by "
                         "the largest log evidence (physical: adaptive importance sampling around the Laplace "
                         "approximation; polynomial: exact at the profiled D)") if pred.scores else None,
        "model_scores": pred.scores,
        "alternatives": pred.alternatives,
        "evaluation": pred.evaluation,
        "notes": list(pred.notes),
    }
    return out


def prognosis_table(pred: Prediction):
    """``prognosis.csv``: the columns of docs/cli.md ('Report folder'), then thrust quantiles."""
    import pandas as pd

    fc = pred.forecast
    return pd.DataFrame({
        "time_s": fc.time,
        "hole_area_p05_m2": fc.hole_area[0], "hole_area_p50_m2": fc.hole_area[1], "hole_area_p95_m2": fc.hole_area[2],
        "pressure_p05_Pa": fc.pressure[0], "pressure_p50_Pa": fc.pressure[1], "pressure_p95_Pa": fc.pressure[2],
        "thrust_p05_N": fc.thrust[0], "thrust_p50_N": fc.thrust[1], "thrust_p95_N": fc.thrust[2],
    })


def cutoffs_table(run: PredictionSeries):
    import pandas as pd

    rows = []
    for p in run.predictions:
        q = p.forecast.at_to()
        ev = p.evaluation or {}
        rows.append({"at_s": p.at_s, "to_s": p.to_s, "hole_area_p05_m2": q["p05"], "hole_area_p50_m2": q["p50"],
                     "hole_area_p95_m2": q["p95"],
                     "hole_area_truth_m2": ev.get("hole_area_truth_m2", np.nan) if ev.get("available") else np.nan,
                     "relative_error": ev.get("relative_error") if ev.get("relative_error") is not None else np.nan})
    return pd.DataFrame(rows)


def page_forecast_table(pred: Prediction, rows: int = PAGE_ROWS):
    """The page's forecast: the mixture's p05/p50/p95 at ``rows`` times from the cut-off to the
    forecast's end (display units: mm^2 and in^2, MPa, N)."""
    import pandas as pd

    fc = pred.forecast
    times = np.unique(np.linspace(fc.time[0], fc.time[-1], rows)) if fc.time.size > 1 else fc.time[:1]
    idx = np.unique(np.clip(np.searchsorted(fc.time, times - 1e-9), 0, fc.time.size - 1))
    a = fc.hole_area[:, idx] * 1e6
    return pd.DataFrame({
        "time [s]": np.round(fc.time[idx], 3),
        "hole area p05 [mm²]": np.round(a[0], 2), "p50 [mm²]": np.round(a[1], 2), "p95 [mm²]": np.round(a[2], 2),
        "p50 [in²]": np.round(a[1] * 1e-6 / IN2, 5),
        "pressure p50 [MPa]": np.round(fc.pressure[1, idx] / MPA, 3),
        "thrust p50 [N]": np.round(fc.thrust[1, idx], 1),
    })


def page_models_table(pred: Prediction):
    """The page's model average: each growth model's weight, model error and own forecast."""
    import pandas as pd

    rows = []
    for label, w in sorted(pred.weights.items(), key=lambda kv: -kv[1]):
        me = pred.model_error.get(label, {})
        own = pred.forecast.at_to(label) if label in pred.forecast.groups and np.any(
            pred.forecast.group == pred.forecast.groups.index(label)) else pred.alternatives.get(label)
        rows.append({"model": label, "weight": round(float(w), 4),
                     "model error [log-sd per s]": (round(me["log_rate_sd_per_s"], 4)
                                                    if me.get("log_rate_sd_per_s") is not None else None),
                     "own p50 at end [mm²]": round(own["p50"] * 1e6, 2) if own else None})
    return pd.DataFrame(rows)


def page_cutoffs_table(run: PredictionSeries):
    """The page's cut-offs: the hole area at each one's end in mm^2 against the reconstruction."""
    df = cutoffs_table(run)
    out = df[["at_s", "to_s"]].rename(columns={"at_s": "data to [s]", "to_s": "horizon [s]"})
    for k, name in (("hole_area_p05_m2", "p05 [mm²]"), ("hole_area_p50_m2", "p50 [mm²]"),
                    ("hole_area_p95_m2", "p95 [mm²]"), ("hole_area_truth_m2", "reconstructed [mm²]")):
        out[name] = np.round(df[k].to_numpy(float) * 1e6, 2)
    out["error of p50"] = np.round(df["relative_error"].to_numpy(float), 3)
    return out


def prediction_summary(run: PredictionSeries, inputs: dict | None = None, timings: dict | None = None) -> dict[str, Any]:
    """``summary.json`` of ``predict``: the analysis summary of the data up to the (last) cut-off,
    plus the ``prediction`` block (docs/cli.md, 'Report folder') (and ``predictions`` / ``prognostic_metrics`` for a
    series of cut-offs). A cut-off before the burnout does not end the burn: ``burnout_s`` is
    then the predicted burnout (``burnout_source`` says which)."""
    from .summary import analysis_summary, json_safe

    pred = run.primary
    summary = analysis_summary(pred.analysis) if pred.analysis is not None else {}
    summary["command"] = "predict"
    bo = pred.burnout
    data_end_burnout = any("reach the burnout" in n for n in pred.notes)
    if bo is not None and not data_end_burnout:
        summary["burnout_s"] = bo["p50"]
        if summary.get("ignition_s") is not None:
            summary["burn_time_s"] = bo["p50"] - float(summary["ignition_s"])
        summary["burnout_source"] = (f"predicted (median over the samples): the design's remaining web burned on "
                                     f"from the cut-off at {pred.at_s:g} s")
    elif not data_end_burnout:
        summary["burnout_s"] = None
        summary["burn_time_s"] = None
        summary["burnout_source"] = (f"not reached by the end of the forecast ({float(pred.forecast.time[-1]):.3f} s); "
                                     f"the data end at the cut-off {pred.at_s:g} s, mid-burn")
    else:
        summary["burnout_source"] = "the data up to the cut-off (analysis)"
    summary["prediction"] = prediction_block(pred)
    if len(run.predictions) > 1:
        summary["predictions"] = [prediction_block(p) for p in run.predictions]
        summary["prognostic_metrics"] = run.series_metrics or {
            "available": False, "reason": "not every cut-off could be scored against the reconstruction"}
    notes = list(summary.get("notes", []))
    for p in run.predictions:
        notes.extend(f"cut-off {p.at_s:g} s: {n}" for n in p.notes)
    summary["notes"] = list(dict.fromkeys(notes))
    if inputs:
        summary.setdefault("inputs", {}).update(inputs)
    summary["timings_s"] = dict(timings or {})
    return json_safe(summary)


def page_summary(summary: dict) -> dict:
    """What the page shows of summary.json: without the raw prediction blocks (their numbers are in
    the page's tables), with the headline of the prediction as a few values."""
    out = {k: v for k, v in summary.items() if k not in PAGE_OMITS and k != "timings_s"}
    pr = summary.get("prediction") or {}
    q = pr.get("hole_area_at_to_m2") or {}
    if q:
        out["predicted hole area at the end [mm²]"] = " / ".join(f"{q[k] * 1e6:.2f}" for k in ("p05", "p50", "p95")) \
            + f" (p05 / p50 / p95 at {pr.get('forecast_end_s', float('nan')):.3f} s)"
    if pr.get("breach_probability_at_cutoff") is not None:
        out["breach probability at the cut-off"] = round(float(pr["breach_probability_at_cutoff"]), 3)
    return out


def write_prediction_report(run: PredictionSeries, out_dir, *, force: bool = False, inputs: dict | None = None,
                            timings: dict | None = None) -> Path:
    """Write the ``predict`` report folder (docs/cli.md, 'Report folder') atomically."""
    from .html import render_html
    from .prognosis_plots import prognosis_figures
    from .writer import figures_to_png, write_report

    summary = prediction_summary(run, inputs, timings)
    tables = {"prognosis": prognosis_table(run.primary)}
    if len(run.predictions) > 1:
        tables["prognosis_cutoffs"] = cutoffs_table(run)
    page_tables = {"forecast (display units)": page_forecast_table(run.primary),
                   "growth models averaged": page_models_table(run.primary)}
    if len(run.predictions) > 1:
        page_tables["cut-offs"] = page_cutoffs_table(run)
    pngs = figures_to_png(prognosis_figures(run))
    name = Path(run.firing.source).name if run.firing.source else run.motor.name
    html = render_html(f"srbfdp prediction: {name}", page_summary(summary), pngs, summary.get("inputs", {}),
                       summary.get("versions", {}), page_tables)
    return write_report(out_dir, summary=summary, tables=tables, figures=pngs, html=html, command="predict",
                        force=force)
