"""The ``predict`` report: its tables (``prognosis.csv``, ``prognosis_cutoffs.csv``), its
``summary.json`` and the report folder, built from a prediction run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..prognose.predict import Prediction, PredictionSeries


def prediction_block(pred: Prediction) -> dict[str, Any]:
    """The ``prediction`` block of summary.json (docs/cli.md, 'Report folder')."""
    fc = pred.forecast
    q_p = np.quantile(fc.pressure_at_to, (0.05, 0.5, 0.95))
    finite_bo = fc.burnout_s[np.isfinite(fc.burnout_s)]
    out = {
        "at_s": pred.at_s, "to_s": pred.to_s, "model": pred.model_name,
        "model_detail": pred.chosen.label if pred.chosen is not None else pred.kind,
        "model_option": pred.model_option,
        "hole_area_at_to_m2": fc.at_to(),
        "pressure_at_to_Pa": {"p05": q_p[0], "p50": q_p[1], "p95": q_p[2]},
        "thrust_at_to_N": {"p05": fc.thrust[0, -1], "p50": fc.thrust[1, -1], "p95": fc.thrust[2, -1]},
        "forecast_end_s": float(fc.time[-1]),
        "burnout_predicted_s": ({"p05": float(np.quantile(finite_bo, 0.05)), "p50": float(np.median(finite_bo)),
                                 "p95": float(np.quantile(finite_bo, 0.95)), "fraction_of_samples": finite_bo.size / fc.n_samples}
                                if finite_bo.size else None),
        "samples": fc.n_samples,
        "onset_s": pred.onset_s,
        "fit_window_s": list(pred.fit_window_s) if pred.fit_window_s else None,
        "decimation": pred.decimation,
        "parameters": pred.chosen.parameters() if pred.chosen is not None else {},
        "priors": pred.chosen.prior if pred.chosen is not None else {},
        "model_description": (pred.chosen.model.describe() if pred.chosen is not None
                              else "nominal course: s_h = 0"),
        "model_choice": "largest log evidence (physical: adaptive importance sampling around the Laplace approximation; polynomial: exact at the profiled D)" if pred.scores else None,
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


def prediction_summary(run: PredictionSeries, inputs: dict | None = None, timings: dict | None = None) -> dict[str, Any]:
    """``summary.json`` of ``predict``: the analysis summary of the data up to the (last) cut-off,
    plus the ``prediction`` block (docs/cli.md, 'Report folder') (and ``predictions`` / ``prognostic_metrics`` for a
    series of cut-offs)."""
    from .summary import analysis_summary, json_safe

    pred = run.primary
    summary = analysis_summary(pred.analysis) if pred.analysis is not None else {}
    summary["command"] = "predict"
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
    pngs = figures_to_png(prognosis_figures(run))
    name = Path(run.firing.source).name if run.firing.source else run.motor.name
    html = render_html(f"srbfdp prediction: {name}", summary, pngs, summary.get("inputs", {}),
                       summary.get("versions", {}), tables)
    return write_report(out_dir, summary=summary, tables=tables, figures=pngs, html=html, command="predict",
                        force=force)
