"""``index.html``: one self-contained page a person reads first (jinja2, autoescaped).

Order: the verdict (breach or not, onset, max hole area, site and confidence, fault mode and
its reason), the key numbers in SI and US customary units, the plots, the breach detector, the
calibration, the notes, the table previews, and last the inputs and versions.

Plots are embedded as base64 PNG data URIs; no external file, font, script or CDN.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from jinja2 import Environment, FileSystemLoader, select_autoescape

from ..units import IN2, INCH, LBF, MPA, PSI
from .calibration_view import calibration_view
from .nozzle_view import nozzle_view
from .quality_view import data_quality_view
from .values import finite_or_none as _num
from .values import flatten as _flatten
from .values import fmt_sig
from .values import fmt_value as _fmt
from .values import pct as _pct

__all__ = [
    "render_html", "verdict_text", "key_numbers", "verdict_facts", "detector_rows", "calibration_view", "fmt_sig",
    "breach_threshold_m2", "hole_area_view",
]

_TEMPLATES = Path(__file__).with_name("templates")
_HANDLED = {
    "schema", "firing", "motor", "motor_source", "method", "fault_mode", "fault_mode_reason",
    "breach", "calibration", "notes", "inputs", "versions", "units", "ignition_s", "burnout_s",
    "burn_time_s", "total_impulse_Ns", "peak_pressure_Pa", "peak_thrust_measured_N",
    "peak_thrust_model_N", "n_samples", "has_thrust", "data_quality", "nozzle",
}

# what each analysis plot shows, under the plot
CAPTIONS = {
    "pressure.png": "Measured chamber pressure against the nominal (no-hole) model of the design; "
                    "the shaded span is the analysis window (ignition to the tail-off knee).",
    "hole_area.png": ("Case-breach hole area s_h = s_et - s_t reconstructed by Algorithm C, with its "
                     "90 % band inside the analysis window (with no breach found, its top is the largest hole "
                     "the data cannot exclude); after the window the last value is held. "
                     "A hole area is never negative: the line, the band and the held value are drawn clipped "
                     "at 0. The dashed red line is the detector's breach threshold (2 % of the nozzle throat "
                     "unless set otherwise): a nominal firing stays under it or is not significant."),
    "thrust.png": "Measured thrust against the load-cell model: nozzle thrust F_N plus the hole jet F_h "
                  "projected on the motor axis for the diagnosed site.",
    "residuals.png": "Top: pressure residual against the nominal model. Bottom: excess of the effective "
                     "throat over the nozzle throat given by the ablation law (the hole seen as extra throat).",
}


def _env() -> Environment:
    env = Environment(
        loader=FileSystemLoader(str(_TEMPLATES)),
        autoescape=select_autoescape(["html", "htm", "xml"], default_for_string=True, default=True),
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["fmt"] = _fmt
    return env


def _site_confidence(b: Mapping[str, Any]) -> str | None:
    conf = _num(b.get("site_confidence"))
    return None if conf is None else f"{conf * 100:.0f}\u00a0%"


def verdict_text(summary: Mapping[str, Any]) -> str | None:
    """One sentence: 'No breach detected' or 'Case breach detected at 3.21 s, max hole area ...'."""
    b = summary.get("breach")
    if not isinstance(b, Mapping):
        return None
    if not b.get("detected"):
        if summary.get("fault_mode") == "undetermined":
            return "No breach detected in the pressure; the load cell departs from the nozzle's thrust (see the fault mode)"
        return "No breach detected"
    text = "Case breach detected"
    onset = _num(b.get("onset_s"))
    if onset is not None:
        text += f" at {onset:.2f} s"
    area = _num(b.get("max_hole_area_m2"))
    if area is not None:
        text += f", max hole area {area * 1e6:.0f} mm² ({area / IN2:.2f} in²)"
    if b.get("site"):
        text += f", site {b['site']}"
        conf = _site_confidence(b)
        if conf is not None:
            text += f" (confidence {conf})"
    return text


def breach_threshold_m2(detector: Mapping[str, Any] | None, inputs: Mapping[str, Any] | None,
                        throat_area_m2: float | None = None) -> float | None:
    """The detector's breach threshold on the hole area, delta * s_t0 [m^2], or None.

    docs/model.md, 'CUSUM plus change-point onset': a breach is declared only when the smoothed
    hole area s_h exceeds delta * s_t0, delta (``min_breach_fraction_of_throat``, dimensionless)
    a fraction of the nominal throat area s_t0 [m^2] (``inputs.throat_area_m2``, else
    ``throat_area_m2`` given here).
    """
    delta = _num((detector or {}).get("min_breach_fraction_of_throat")) if isinstance(detector, Mapping) else None
    st0 = _num((inputs or {}).get("throat_area_m2")) if isinstance(inputs, Mapping) else None
    st0 = st0 if st0 is not None else _num(throat_area_m2)
    if delta is None or st0 is None or delta <= 0 or st0 <= 0:
        return None
    return delta * st0


def _area_short(area: float) -> str:
    return f"{fmt_sig(area * 1e6)}\u00a0mm²"


def hole_area_view(summary: Mapping[str, Any], table: Any | None) -> dict[str, Any]:
    """What the page says of the hole area beside the plot: the breach threshold [m^2], the
    raw signed minimum of the band inside the window and the held last value [m^2], and a note
    (None when nothing was negative) saying they are shown clipped at 0 and what a negative
    raw reading means: the flow is below the calibrated nominal, i.e. no hole.
    """
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}
    det = b.get("detector") if isinstance(b.get("detector"), Mapping) else {}
    view: dict[str, Any] = {"threshold_m2": None, "raw_min_m2": None, "held_m2": None, "note": None}
    st0 = None
    if table is not None and "nozzle_throat_area_m2" in table.columns:
        st = np.asarray(table["nozzle_throat_area_m2"], dtype=np.float64)
        st = st[np.isfinite(st) & (st > 0)]
        st0 = float(st[0]) if st.size else None
    view["threshold_m2"] = breach_threshold_m2(det, summary.get("inputs"), st0)
    if table is None or "hole_area_m2" not in table.columns or "time_s" not in table.columns:
        return view
    t = np.asarray(table["time_s"], dtype=np.float64)
    sh = np.asarray(table["hole_area_m2"], dtype=np.float64)
    lo = np.asarray(table["hole_area_lo_m2"], dtype=np.float64) if "hole_area_lo_m2" in table.columns else sh
    t0, t1 = _num(summary.get("ignition_s")), _num(summary.get("burnout_s"))
    inside = np.ones(t.shape, dtype=bool) if t0 is None or t1 is None else (t >= t0) & (t <= t1)
    band = np.concatenate([lo[inside], sh[inside]])
    band = band[np.isfinite(band)]
    finite = np.isfinite(sh)
    held = float(sh[finite][-1]) if finite.any() else None
    raw_min = float(band.min()) if band.size else None
    view["raw_min_m2"], view["held_m2"] = raw_min, held
    negative = [v for v in (raw_min, held) if v is not None and v < 0]
    if negative:
        parts = []
        if raw_min is not None and raw_min < 0:
            parts.append(f"its band reaches {_area_short(raw_min)} inside the analysis window")
        if held is not None and held < 0:
            parts.append(f"the value held after the window is {_area_short(held)}")
        view["note"] = (
            "A hole area is never negative: the plots and this page show the hole area, its band and the "
            "held value clipped at 0. The raw reconstruction s_h = s_et − s_t, kept signed in hole_area.csv, "
            f"reads below zero ({'; '.join(parts)}). A negative raw reading means the flow through the "
            "nozzle is below the calibrated nominal, i.e. no hole."
        )
    return view


def _verdict_kind(summary: Mapping[str, Any]) -> tuple[str, str]:
    """(css class, headline) of the verdict box."""
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}
    mode = summary.get("fault_mode")
    if b.get("detected"):
        return "bad", "CASE BREACH"
    if mode in (None, "nominal"):
        return "ok", "NO BREACH"
    if mode == "undetermined":  # the load cell departs in a way a hole's jet could explain too
        return "warn", "UNDETERMINED — NO BREACH IN THE PRESSURE, CHECK THE MOTOR"
    return "warn", f"NO CASE BREACH — {str(mode).replace('_', ' ')}"


def _area_text(area: float) -> str:
    return f"{fmt_sig(area * 1e6)}\u00a0mm² ({fmt_sig(area / IN2, 3)}\u00a0in²)"


def _diameter_text(area: float) -> str:
    d = math.sqrt(4.0 * area / math.pi)
    return f"{fmt_sig(d * 1e3, 3)}\u00a0mm ({fmt_sig(d / INCH, 3)}\u00a0in)"


def verdict_facts(summary: Mapping[str, Any], hole: Mapping[str, Any] | None = None) -> list[tuple[str, str]]:
    """(label, text) lines under the verdict: onset, hole area, site, fault mode, detector margin.

    ``hole`` is :func:`hole_area_view`'s dict; with it a nominal verdict places the largest hole
    estimate (clipped at 0) against the breach threshold.
    """
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}
    det = b.get("detector") if isinstance(b.get("detector"), Mapping) else {}
    facts: list[tuple[str, str]] = []
    if not b.get("detected") and b:
        facts.append(("Onset", "none (no breach)"))
    if b.get("detected"):
        onset = _num(b.get("onset_s"))
        alarm = _num(det.get("alarm_s"))
        if onset is not None:
            text = f"{onset:.3f} s"
            if alarm is not None:
                text += f" (the detector alarmed at {alarm:.3f} s)"
            facts.append(("Onset", text))
        area = _num(b.get("max_hole_area_m2"))
        if area is not None:
            text = _area_text(area)
            t_max = _num(b.get("time_of_max_s"))
            if t_max is not None:
                text += f" at {t_max:.3f} s"
            if area > 0:
                text += f"; equivalent diameter {_diameter_text(area)}"
            frac = _num(b.get("max_hole_fraction_of_throat"))
            if frac is not None:
                text += f"; {_pct(frac, 3)} of the nozzle throat"
            facts.append(("Max hole area", text))
        if b.get("site"):
            text = str(b["site"])
            conf = _site_confidence(b)
            if conf is not None:
                text += f", confidence {conf}"
            scores = b.get("site_scores")
            if isinstance(scores, Mapping) and len(scores) > 1:
                text += " (" + ", ".join(f"{k} {_num(v) * 100:.0f}\u00a0%" for k, v in scores.items()
                                         if _num(v) is not None) + ")"
            facts.append(("Site", text))
        elif "site" in b:
            facts.append(("Site", "not determined"))
    mode = summary.get("fault_mode")
    if mode:
        reason = summary.get("fault_mode_reason")
        facts.append(("Fault mode", f"{mode}: {reason}" if reason else str(mode)))
    if not b.get("detected") and det:
        stat, thr = _num(det.get("statistic_max")), _num(det.get("threshold_sigma"))
        if stat is not None and thr is not None:
            alarm = _num(det.get("alarm_s"))
            outcome = "no alarm" if alarm is None else f"alarm at {alarm:.3f} s, not confirmed as a breach"
            facts.append(("Detector", f"peak statistic {_fmt(stat)} against the alarm threshold "
                                      f"{_fmt(thr)} ({outcome})"))
        over = _num(det.get("overpressure_alarm_s"))
        if over is not None:
            facts.append(("Overpressure", f"the mirror detector (s_et below s_t) alarmed at {over:.3f} s"))
        threshold = _num((hole or {}).get("threshold_m2"))
        area = _num(b.get("max_hole_area_m2"))
        if threshold is not None and area is not None:
            shown = max(area, 0.0)
            rel = "below" if shown < threshold else "above, but not significant against"
            facts.append(("Hole area", f"largest estimate {_area_short(shown)}, {rel} the breach threshold "
                                       f"{_area_short(threshold)}"))
        bound = _num(b.get("hole_not_excluded_fraction_of_throat"))
        if bound is not None:
            text = (f"a hole of up to {_pct(bound, 2)} of the nozzle throat by the burnout (95 %: what a breach "
                    "the baseline could take may hide; the band's top)")
            facts.append(("Not excluded", text))
    return facts


def key_numbers(summary: Mapping[str, Any], hole: Mapping[str, Any] | None = None) -> list[tuple[str, str, str]]:
    """Rows (quantity, SI, US customary) for the numbers present in ``summary``.

    Hole areas are shown clipped at 0 (a hole is never negative); ``hole`` (:func:`hole_area_view`)
    adds the breach threshold and the value held after the window.
    """
    rows: list[tuple[str, str, str]] = []
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}
    det = b.get("detector") if isinstance(b.get("detector"), Mapping) else {}

    def add(label, value, si, us=None):
        v = _num(value)
        if v is not None:
            rows.append((label, si(v), us(v) if us else ""))

    add("Ignition", summary.get("ignition_s"), lambda v: f"{v:.3f} s")
    add("Burnout", summary.get("burnout_s"), lambda v: f"{v:.3f} s")
    add("Burn time", summary.get("burn_time_s"), lambda v: f"{v:.3f} s")
    add("Peak chamber pressure", summary.get("peak_pressure_Pa"),
        lambda v: f"{fmt_sig(v / MPA)} MPa", lambda v: f"{fmt_sig(v / PSI)} psi")
    add("Peak thrust (measured)", summary.get("peak_thrust_measured_N"),
        lambda v: f"{fmt_sig(v)} N", lambda v: f"{fmt_sig(v / LBF)} lbf")
    add("Peak thrust (load-cell model)", summary.get("peak_thrust_model_N"),
        lambda v: f"{fmt_sig(v)} N", lambda v: f"{fmt_sig(v / LBF)} lbf")
    add("Total impulse", summary.get("total_impulse_Ns"),
        lambda v: f"{fmt_sig(v)} N s", lambda v: f"{fmt_sig(v / LBF)} lbf s")
    if b:
        detected = bool(b.get("detected"))
        add("Breach onset", b.get("onset_s"), lambda v: f"{v:.3f} s")
        if detected:
            add("Detector alarm", det.get("alarm_s"), lambda v: f"{v:.3f} s")
        label = "Max hole area" if detected else "Largest hole-area estimate (not significant)"
        add(label, b.get("max_hole_area_m2"),
            lambda v: f"{fmt_sig(max(v, 0.0) * 1e6)} mm²", lambda v: f"{fmt_sig(max(v, 0.0) / IN2, 3)} in²")
        area = _num(b.get("max_hole_area_m2"))
        if detected and area is not None and area > 0:
            d = math.sqrt(4.0 * area / math.pi)
            rows.append(("Equivalent hole diameter", f"{fmt_sig(d * 1e3, 3)} mm", f"{fmt_sig(d / INCH, 3)} in"))
        if detected:
            add("Max hole area / nozzle throat", b.get("max_hole_fraction_of_throat"), lambda v: _pct(v, 3))
        add("Time of max hole area", b.get("time_of_max_s"), lambda v: f"{v:.3f} s")
        hole = hole or {}
        add("Breach threshold (δ s_t0)", hole.get("threshold_m2"),
            lambda v: f"{fmt_sig(v * 1e6)} mm²", lambda v: f"{fmt_sig(v / IN2, 3)} in²")
        held = _num(hole.get("held_m2"))
        if held is not None:
            raw = f" (raw {fmt_sig(held * 1e6)})" if held < 0 else ""
            rows.append(("Hole area held after the window", f"{fmt_sig(max(held, 0.0) * 1e6)} mm²{raw}",
                         f"{fmt_sig(max(held, 0.0) / IN2, 3)} in²"))
    return rows


# ---------------------------------------------------------------- detector

def _s(v):
    return f"{v:.3f} s"


_DETECTOR = {  # key -> (label, how to show the value)
    "threshold_sigma": ("Alarm threshold", lambda v: f"{_fmt(v)} σ"),
    "min_breach_fraction_of_throat": ("Smallest breach sought", lambda v: f"{_fmt(v * 100)}\u00a0% of the throat"),
    "block_s": ("Block length", lambda v: f"{fmt_sig(v * 1e3, 3)} ms"),
    "noise_sigma_fraction_of_throat": ("Noise σ of s_h", lambda v: f"{_pct(v)} of the throat"),
    "statistic_max": ("Peak statistic", _fmt),
    "alarm_s": ("Alarm", _s),
    "overpressure_alarm_s": ("Overpressure alarm (s_et below s_t)", _s),
}


def detector_rows(det: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """(label, value, summary.json key) of the breach detector block, fault-mode chi2 included."""
    rows: list[tuple[str, str, str]] = []
    for key, value in det.items():
        if key == "name":
            continue
        if key == "fault_mode_chi2" and isinstance(value, Mapping):
            if not value:
                rows.append(("Fault-mode χ²", "not evaluated (no anomaly)", f"{key}"))
            for mode, chi2 in value.items():
                f = _num(chi2)
                rows.append((f"χ² of {mode}", _fmt(f) if f is not None else "not tested", f"{key}.{mode}"))
            continue
        label, show = _DETECTOR.get(key, (key.replace("_", " "), None))
        f = _num(value)
        if value is None:
            text = "none"
        elif show is not None and f is not None:
            text = show(f)
        else:
            text = _fmt(value)
        if isinstance(value, Mapping) and value:
            rows.extend((f"{label}: {k}", t, f"{key}.{k}") for k, t in _flatten(value))
        else:
            rows.append((label, text, key))
    return rows


# ---------------------------------------------------------------- tables and page


def _events(summary: Mapping[str, Any]) -> list[tuple[str, float]]:
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}
    found = [
        ("ignition", _num(summary.get("ignition_s"))),
        ("breach onset", _num(b.get("onset_s"))),
        ("max hole area", _num(b.get("time_of_max_s"))),
        ("burnout", _num(summary.get("burnout_s"))),
    ]
    return [(name, t) for name, t in found if t is not None]


def _cell(column: Any, v: Any) -> str:
    """A table-preview cell: times to the millisecond, other floats to 4 significant digits."""
    v = v.item() if hasattr(v, "item") else v
    f = _num(v) if isinstance(v, float) else None
    if f is None:
        return _fmt(v)
    if str(column) == "time_s" or str(column).endswith("_s"):
        return f"{f:.3f}"
    return fmt_sig(f)


_SIGNED_COLUMNS = ("hole_area_m2", "hole_area_lo_m2", "hole_area_hi_m2")
SIGNED_NOTE = ("raw signed reconstruction s_et − s_t, as in the file: a negative value means the flow is below "
               "the calibrated nominal, i.e. no hole; the plots and the verdict show the hole area and its band "
               "clipped at 0.")


def _preview(df: Any, summary: Mapping[str, Any] | None = None, n: int = 8) -> dict[str, Any]:
    """Rows at the firing's events (ignition, onset, max, burnout) and spread between, or the first rows.

    ``df``: a :class:`~srbfdp.report.tables.Table` or a DataFrame (names in ``columns``, a column
    by ``df[name]``, the rows by ``len``)."""
    labels: dict[int, str] = {}
    how = "first rows"
    columns = [str(c) for c in df.columns]
    n_rows = int(len(df))
    if "time_s" in columns and n_rows > n:
        t = np.asarray(df["time_s"], dtype=np.float64)
        finite = np.isfinite(t)
        if finite.any() and np.all(np.diff(t[finite]) >= 0):
            t0, t1 = float(t[finite][0]), float(t[finite][-1])
            for name, when in _events(summary or {}):
                if t0 <= when <= t1:
                    i = int(np.clip(np.searchsorted(t, when), 0, len(t) - 1))
                    labels[i] = f"{labels[i]}, {name}" if i in labels else name
            fill = max(n - len(labels), 0)
            for i in np.linspace(0, len(t) - 1, fill + 2).round().astype(int)[1:-1]:
                labels.setdefault(int(i), "")
            how = "rows at the events and spread between" if any(labels.values()) else "rows spread over the record"
    idx = sorted(labels) if labels else list(range(min(n, n_rows)))
    picked = [np.asarray(df[c])[idx] for c in df.columns]
    return {
        "columns": columns,
        # the signed reconstruction columns, marked in the header and explained under the table
        "signed": [c for c in columns if c in _SIGNED_COLUMNS],
        "rows": [[_cell(c, v) for c, v in zip(df.columns, row)] for row in zip(*picked)],
        "events": [labels.get(i, "") for i in idx],
        "has_events": any(labels.get(i) for i in idx),
        "how": how,
        "n_rows": n_rows,
    }


def render_html(
    title: str,
    summary: Mapping[str, Any],
    figures_png: Mapping[str, bytes],
    inputs: Mapping[str, Any] | None,
    versions: Mapping[str, Any] | None,
    tables_preview: Mapping[str, Any] | None = None,
) -> str:
    """The report page as one string; every plot inline as ``data:image/png;base64``."""
    figures = [
        {"name": name, "caption": CAPTIONS.get(name, ""),
         "uri": "data:image/png;base64," + base64.b64encode(png).decode("ascii")}
        for name, png in figures_png.items()
    ]
    breach = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else None
    detector = breach.get("detector") if breach and isinstance(breach.get("detector"), Mapping) else {}
    input_rows = _flatten(dict(inputs or {}))
    given = {text for _, text in input_rows}
    identity = [  # what the inputs do not already say
        (label, _fmt(summary.get(key)))
        for label, key in (("Firing", "firing"), ("Motor", "motor"), ("Motor design", "motor_source"),
                           ("Method", "method"), ("Samples", "n_samples"))
        if summary.get(key) not in (None, "") and _fmt(summary.get(key)) not in given
    ]
    subtitle = " · ".join(
        text for text in (
            f"motor {summary['motor']}" if summary.get("motor") else "",
            f"method {summary['method']}" if summary.get("method") else "",
            f"{summary['n_samples']} samples" if summary.get("n_samples") else "",
        ) if text
    )
    kind, headline = _verdict_kind(summary) if breach else ("info", "")
    hole = hole_area_view(summary, (tables_preview or {}).get("hole_area")) if breach else {}
    hole_note = hole.get("note")
    for fig in figures:  # the note goes under the hole plot; without plots, under the key numbers
        if fig["name"] == "hole_area.png" and hole_note:
            fig["note"], hole_note = hole_note, None
    others = {k: v for k, v in summary.items() if k not in _HANDLED}
    ctx = {
        "title": title,
        "subtitle": subtitle,
        "verdict": verdict_text(summary),
        "verdict_kind": kind,
        "headline": headline,
        "facts": verdict_facts(summary, hole) if breach else [],
        "fault_mode": summary.get("fault_mode"),
        "fault_mode_reason": summary.get("fault_mode_reason"),
        "key_numbers": key_numbers(summary, hole),
        "hole_note": hole_note,
        "signed_note": SIGNED_NOTE,
        "detector_name": detector.get("name"),
        "detector_rows": detector_rows(detector) if detector else [],
        "other_values": [(k, _fmt(v)) for k, v in others.items() if not (isinstance(v, Mapping) and v)],
        "others": [(k, _flatten(v, k)) for k, v in others.items() if isinstance(v, Mapping) and v],
        "figures": figures,
        "identity": identity,
        "inputs": input_rows,
        "has_calibration": "calibration" in summary,
        "calibration": calibration_view(summary.get("calibration")),
        "notes": [str(n) for n in (summary.get("notes") or [])],
        "data_quality": data_quality_view(summary.get("data_quality")),
        "nozzle": nozzle_view(summary.get("nozzle")),
        "versions": _flatten(dict(versions or {})),
        "schema": summary.get("schema"),
        "tables": {name: _preview(df, summary) for name, df in (tables_preview or {}).items()},
    }
    return _env().get_template("report.html").render(**ctx)
