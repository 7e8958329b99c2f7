"""A prediction scored against what really happened: the Algorithm C reconstruction of the whole
trace (:mod:`.scoring` holds the metrics)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..results import AnalysisResult, Firing
from . import scoring

#: Half width of the window over which the reconstruction is averaged for the truth. [s]
TRUTH_HALF_WINDOW_S = 0.05


def reconstructed_truth(full: AnalysisResult, t_query: float) -> tuple[float | None, str | None]:
    """Hole area of the full trace's Algorithm C reconstruction at ``t_query`` (median over
    +-TRUTH_HALF_WINDOW_S inside the active window) [m2], and a note when it is not available."""
    rec = full.reconstruction
    t = np.asarray(rec.time)
    act = np.asarray(rec.active, dtype=bool)
    sel = act & (np.abs(t - t_query) <= TRUTH_HALF_WINDOW_S)
    if not sel.any():
        return None, f"the reconstruction does not cover {t_query:g} s (active {t[act][0]:.3f}-{t[act][-1]:.3f} s)" \
            if act.any() else "no active window in the reconstruction"
    return float(np.median(np.maximum(np.asarray(rec.hole_area)[sel], 0.0))), None


def evaluate(pred, full: AnalysisResult, firing: Firing) -> dict[str, Any]:
    """Scores of one prediction against the reconstruction of the whole trace.

    ``pred`` is a :class:`srbfdp.prognose.predict.Prediction` (its ``to_s``, ``forecast`` and
    ``alternatives``); :mod:`.predict` calls this module, not the other way round.
    """
    # a forecast that stopped at its predicted burnout is scored there (the hole is frozen after it)
    t_q = float(pred.forecast.time[-1]) if pred.forecast.stopped_at_burnout else pred.to_s
    if firing.time[-1] < t_q - 1e-9:
        return {"available": False, "reason": f"the data end at {firing.time[-1]:.3f} s, before the horizon"}
    b = full.breach
    if not b.detected or (b.onset_s is not None and b.onset_s > t_q):
        # no breach by the horizon: the truth is no hole, not the reconstruction's noise there
        truth, source = 0.0, ("no breach in the whole trace (analyze): no hole" if not b.detected
                              else f"the breach of the whole trace begins at {b.onset_s:.3f} s, after the horizon: no hole")
    else:
        rec = full.reconstruction
        act_end = float(np.asarray(rec.time)[np.asarray(rec.active, bool)][-1]) if np.any(rec.active) else t_q
        # past the end of the reconstruction's active window (the tail-off) the hole is its last value
        truth, why = reconstructed_truth(full, min(t_q, act_end - TRUTH_HALF_WINDOW_S))
        if truth is None:
            return {"available": False, "reason": why}
        source = f"Algorithm C reconstruction of the whole trace (analyze), median over +-{TRUTH_HALF_WINDOW_S:g} s"
    q = pred.forecast.at_to()
    sel = np.abs(firing.time - t_q) <= TRUTH_HALF_WINDOW_S
    p_meas = float(np.median(firing.pressure[sel])) if sel.any() else None
    qp = np.quantile(pred.forecast.pressure_at_to, (0.05, 0.5, 0.95))
    ev = {
        "available": True,
        "scored_at_s": t_q,
        "truth": source,
        "hole_area_truth_m2": truth,
        "relative_error": scoring.relative_error(q["p50"], truth) if truth > 0 else None,
        "absolute_error_m2": q["p50"] - truth,
        "covered_5_95": scoring.coverage(q["p05"], q["p95"], truth),
        "band_width_relative": scoring.band_width(q["p05"], q["p50"], q["p95"]),
        "pressure_measured_Pa": p_meas,
        "pressure_relative_error": (float(qp[1]) - p_meas) / p_meas if p_meas else None,
        "pressure_covered_5_95": bool(qp[0] <= p_meas <= qp[2]) if p_meas else None,
        "breach_in_full_trace": {"detected": full.breach.detected, "onset_s": full.breach.onset_s,
                                 "site": full.breach.site},
    }
    if pred.alternatives and truth > 0:
        ev["alternatives_relative_error"] = {k: scoring.relative_error(v["p50"], truth) for k, v in pred.alternatives.items()}
    return ev
