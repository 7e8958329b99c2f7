"""``summary.json`` of an analysis: a JSON-safe dict (schema ``srbfdp.summary/1``)."""

from __future__ import annotations

import dataclasses
import math
import platform
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any

import numpy as np

from ..results import AnalysisResult, BaselineInfo, Calibration

__all__ = [
    "SCHEMA",
    "UNITS",
    "analysis_summary",
    "calibration_summary",
    "json_safe",
    "default_versions",
]

SCHEMA = "srbfdp.summary/1"

UNITS = {
    "time": "s",
    "pressure": "Pa",
    "area": "m2",
    "length": "m",
    "thrust": "N",
    "impulse": "N s",
    "site_confidence": "probability 0..1",
    "max_hole_fraction_of_throat": "s_h / s_t at the time of the max, 0..1",
}


def json_safe(obj: Any) -> Any:
    """Turn numpy scalars/arrays, tuples, paths and dataclasses into plain JSON values.

    NaN and +-inf become None, so the output passes ``json.dumps(..., allow_nan=False)``.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, Mapping):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, PurePath):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return json_safe(dataclasses.asdict(obj))
    if isinstance(obj, np.generic):
        return json_safe(obj.item())
    return str(obj)


def default_versions() -> dict[str, str]:
    """Versions of Python and the numerical stack that produced a report (a library not loaded by
    this run is looked up in its installed metadata, not imported: pandas costs 0.4 s)."""
    from .. import __version__

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": _version_of("scipy"),
        "pandas": _version_of("pandas"),
        "srbfdp": __version__,
    }


def _version_of(name: str) -> str:
    import sys

    module = sys.modules.get(name)
    if module is not None and getattr(module, "__version__", None):
        return str(module.__version__)
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"


def _finite_max(values) -> float | None:
    if values is None:
        return None
    arr = np.asarray(values, dtype=np.float64)
    arr = arr[np.isfinite(arr)]
    return float(arr.max()) if arr.size else None


def _hole_fraction_of_throat(result: AnalysisResult) -> float | None:
    """Max hole area over the nozzle throat area s_h / s_t at the time of the max [-] (display only)."""
    rec, b = result.reconstruction, result.breach
    t = np.asarray(rec.time, dtype=np.float64)
    st = np.asarray(rec.nozzle_throat_area, dtype=np.float64)
    area = b.max_hole_area_m2
    if t.size == 0 or st.shape != t.shape or area is None or not np.isfinite(area):
        return None
    if b.time_of_max_s is not None and np.isfinite(b.time_of_max_s):
        i = int(np.clip(np.searchsorted(t, float(b.time_of_max_s)), 0, t.size - 1))
    else:
        active = np.asarray(rec.active, dtype=bool)
        hole = np.asarray(rec.hole_area, dtype=np.float64)
        if active.shape != t.shape or not active.any():
            return None
        i = int(np.nanargmax(np.where(active & np.isfinite(hole), hole, -np.inf)))
    throat = float(st[i])
    return float(area) / throat if np.isfinite(throat) and throat > 0 else None


#: What each calibration scale means, as ``summary.json`` states it.
CALIBRATION_MEANING = {
    "burn_rate_scale": "factor applied to the design's a_ref (from web / integral of r_b dt)",
    "flow_scale": "nominal s_et/s_t; the design's a*rho_p*c*/s_t product is off by this factor",
    "thrust_scale": "nominal F/(eta C_F p s_t); eta*s_t from thrust vs the design's",
}


def _baseline_summary(b: BaselineInfo) -> dict[str, Any]:
    return {
        "sources": list(b.sources),
        "web_m": list(b.web_m),
        "correction_range": list(b.correction_range),
        "spread_max": b.spread_max,
        "smoother": b.smoother,
    }


def calibration_summary(cal: Calibration) -> dict[str, Any]:
    """The ``calibration`` block of ``summary.json``: the scales, their meaning and notes, then each
    sister firing's own block (``per_firing``, with ``--calibrate-on``) and the learned ``baseline``."""
    out: dict[str, Any] = {
        "source": cal.source,
        "window_s": list(cal.window_s) if cal.window_s else None,
        "burn_rate_scale": cal.burn_rate_scale,
        "flow_scale": cal.flow_scale,
        "flow_scale_sigma": cal.flow_scale_sigma,
        "thrust_scale": cal.thrust_scale,
        "meaning": dict(CALIBRATION_MEANING),
        "notes": list(cal.notes),
    }
    if cal.per_firing:
        out["per_firing"] = [calibration_summary(c) for c in cal.per_firing]
    if cal.baseline is not None:
        out["baseline"] = _baseline_summary(cal.baseline)
    return out


def _ballistics_block(result: AnalysisResult) -> dict[str, Any] | None:
    """Ballistic figures by the standard definitions (:mod:`srbfdp.diagnose.ballistics`)."""
    from ..diagnose.ballistics import analysis_ballistics

    try:
        return analysis_ballistics(result)
    except (ValueError, TypeError, AttributeError):  # a result without the traces: no block
        return None


def analysis_summary(result: AnalysisResult, versions: dict | None = None) -> dict[str, Any]:
    """The ``summary.json`` dict of an analysis (docs/cli.md, 'Report folder'). JSON-safe."""
    b = result.breach
    th = result.thrust
    measured = th.measured if th.measured is not None else result.firing.thrust
    vers = default_versions()
    if versions:
        vers.update({str(k): str(v) for k, v in versions.items()})
    burn_time = None
    if result.ignition_s is not None and result.burnout_s is not None:
        burn_time = float(result.burnout_s) - float(result.ignition_s)
    summary = {
        "schema": SCHEMA,
        "firing": result.firing.source,
        "motor": result.motor_name,
        "motor_source": result.motor_source,
        "method": result.method,
        "ignition_s": result.ignition_s,
        "burnout_s": result.burnout_s,
        "burn_time_s": burn_time,
        "total_impulse_Ns": result.total_impulse_Ns,
        "peak_pressure_Pa": _finite_max(result.firing.pressure),
        "peak_thrust_measured_N": _finite_max(measured),
        "peak_thrust_model_N": _finite_max(th.axial_model),
        "n_samples": result.firing.n_samples,
        "has_thrust": measured is not None,
        "fault_mode": result.fault_mode,
        "fault_mode_reason": result.fault_mode_reason,
        "breach": {
            "detected": bool(b.detected),
            "onset_s": b.onset_s,
            # the evidence of srbfdp.diagnose.evidence: P(a breach has begun), the onset's 5-95 %
            # interval, and the smallest final hole (fraction of the throat) this firing could reveal
            "probability": b.probability,
            "onset_interval_s": list(b.onset_interval_s) if b.onset_interval_s else None,
            "detection_limit_fraction_of_throat": dict(b.detection_limit),
            # no breach found: the largest hole the data cannot exclude at the end of the burn (95 %)
            "hole_not_excluded_fraction_of_throat": b.hole_not_excluded,
            "max_hole_area_m2": b.max_hole_area_m2,
            "time_of_max_s": b.time_of_max_s,
            "max_hole_fraction_of_throat": _hole_fraction_of_throat(result),
            "site": b.site,
            "site_confidence": b.site_confidence,
            "site_scores": dict(b.site_scores),
            "detector": dict(b.detector),
        },
        # abrupt steps of the nozzle throat the load cell showed (docs/model.md, Throat steps)
        "nozzle": {"throat_steps": [
            {"time_s": st.time_s, "fraction_of_throat": st.fraction, "sigma": st.sigma, "width_s": st.width_s,
             "z": st.z} for st in result.throat_steps],
            # the load cell's throat growth beyond the ablation law's, and what the design allows
            "throat_growth": None if result.throat_growth is None else {
                "departure_fraction": result.throat_growth.departure, "tolerance_fraction": result.throat_growth.tolerance,
                "law_growth_fraction": result.throat_growth.law_growth, "span_s": list(result.throat_growth.span_s),
                "anomalous": result.throat_growth.anomalous}},
        "calibration": calibration_summary(result.calibration),
        "ballistics": _ballistics_block(result),
        "data_quality": (result.firing.quality.as_dict() if getattr(result.firing, "quality", None) is not None
                         else None),  # channel health (srbfdp.io.quality)
        "notes": list(dict.fromkeys((*result.firing.notes, *result.notes))),
        "inputs": dict(result.inputs),
        "versions": vers,
        "units": dict(UNITS),
    }
    return json_safe(summary)
