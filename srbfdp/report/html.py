"""``index.html``: one self-contained page a person reads first (jinja2, autoescaped).

Plots are embedded as base64 PNG data URIs; no external file, font, script or CDN.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd
from jinja2 import Environment, FileSystemLoader, select_autoescape

from .summary import M2_PER_IN2, N_PER_LBF, PA_PER_PSI

__all__ = ["render_html", "verdict_text", "key_numbers"]

_TEMPLATES = Path(__file__).with_name("templates")
_HANDLED = {
    "schema", "firing", "motor", "motor_source", "method", "fault_mode", "fault_mode_reason",
    "breach", "calibration", "notes", "inputs", "versions", "units", "ignition_s", "burnout_s",
    "burn_time_s", "total_impulse_Ns", "peak_pressure_Pa", "peak_thrust_measured_N",
    "peak_thrust_model_N", "n_samples", "has_thrust",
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


def _num(v) -> float | None:
    if isinstance(v, bool) or v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        f = float(v)
        if not math.isfinite(f):
            return "—"
        return f"{int(v)}" if isinstance(v, int) else f"{f:.6g}"
    if isinstance(v, (list, tuple)):
        items = [_fmt(x) for x in v[:20]]
        more = f", … ({len(v)} in all)" if len(v) > 20 else ""
        return ", ".join(items) + more
    if isinstance(v, Mapping):
        return json.dumps(v, default=str)
    return str(v)


def verdict_text(summary: Mapping[str, Any]) -> str | None:
    """One sentence: 'No breach detected' or 'Case breach detected at 3.21 s, max hole area ...'."""
    b = summary.get("breach")
    if not isinstance(b, Mapping):
        return None
    if not b.get("detected"):
        return "No breach detected"
    text = "Case breach detected"
    onset = _num(b.get("onset_s"))
    if onset is not None:
        text += f" at {onset:.2f} s"
    area = _num(b.get("max_hole_area_m2"))
    if area is not None:
        text += f", max hole area {area * 1e6:.0f} mm² ({area / M2_PER_IN2:.2f} in²)"
    if b.get("site"):
        text += f", site {b['site']}"
        conf = _num(b.get("site_confidence"))
        if conf is not None:
            text += f" (probability {conf:.0%})"
    return text


def key_numbers(summary: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    """Rows (quantity, SI, US customary) for the numbers present in ``summary``."""
    rows: list[tuple[str, str, str]] = []
    b = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else {}

    def add(label, value, si, us=None):
        v = _num(value)
        if v is not None:
            rows.append((label, si(v), us(v) if us else ""))

    add("Ignition", summary.get("ignition_s"), lambda v: f"{v:.3f} s")
    add("Burnout", summary.get("burnout_s"), lambda v: f"{v:.3f} s")
    add("Burn time", summary.get("burn_time_s"), lambda v: f"{v:.3f} s")
    add("Peak chamber pressure", summary.get("peak_pressure_Pa"),
        lambda v: f"{v / 1e6:.3f} MPa", lambda v: f"{v / PA_PER_PSI:,.0f} psi")
    add("Peak thrust (measured)", summary.get("peak_thrust_measured_N"),
        lambda v: f"{v / 1e3:.3f} kN", lambda v: f"{v / N_PER_LBF:,.0f} lbf")
    add("Peak thrust (load-cell model)", summary.get("peak_thrust_model_N"),
        lambda v: f"{v / 1e3:.3f} kN", lambda v: f"{v / N_PER_LBF:,.0f} lbf")
    add("Total impulse", summary.get("total_impulse_Ns"),
        lambda v: f"{v / 1e3:.3f} kN s", lambda v: f"{v / N_PER_LBF:,.0f} lbf s")
    if b:
        add("Breach onset", b.get("onset_s"), lambda v: f"{v:.3f} s")
        add("Max hole area", b.get("max_hole_area_m2"),
            lambda v: f"{v * 1e6:.1f} mm²", lambda v: f"{v / M2_PER_IN2:.3f} in²")
        add("Time of max hole area", b.get("time_of_max_s"), lambda v: f"{v:.3f} s")
    return rows


def _flatten(d: Any, prefix: str = "") -> list[tuple[str, str]]:
    if not isinstance(d, Mapping):
        return [(prefix or "value", _fmt(d))]
    rows: list[tuple[str, str]] = []
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping) and v:
            rows.extend(_flatten(v, key))
        else:
            rows.append((key, _fmt(v)))
    return rows


def _preview(df: pd.DataFrame, n: int = 8) -> dict[str, Any]:
    head = df.head(n)
    return {
        "columns": [str(c) for c in head.columns],
        "rows": [[_fmt(v.item() if hasattr(v, "item") else v) for v in row] for row in head.itertuples(index=False)],
        "n_rows": int(len(df)),
    }


def render_html(
    title: str,
    summary: Mapping[str, Any],
    figures_png: Mapping[str, bytes],
    inputs: Mapping[str, Any] | None,
    versions: Mapping[str, Any] | None,
    tables_preview: Mapping[str, pd.DataFrame] | None = None,
) -> str:
    """The report page as one string; every plot inline as ``data:image/png;base64``."""
    figures = [
        {"name": name, "uri": "data:image/png;base64," + base64.b64encode(png).decode("ascii")}
        for name, png in figures_png.items()
    ]
    breach = summary.get("breach") if isinstance(summary.get("breach"), Mapping) else None
    breach_rows = []
    if breach:
        for k in ("site", "site_confidence", "site_scores", "detector"):
            if breach.get(k) not in (None, {}, []):
                breach_rows.extend(_flatten(breach[k], k) if isinstance(breach[k], Mapping) else [(k, _fmt(breach[k]))])
    header = [
        (label, _fmt(summary.get(key)))
        for label, key in (("Firing", "firing"), ("Motor", "motor"), ("Motor design", "motor_source"),
                           ("Method", "method"), ("Samples", "n_samples"))
        if summary.get(key) not in (None, "")
    ]
    others = {k: v for k, v in summary.items() if k not in _HANDLED}
    ctx = {
        "title": title,
        "verdict": verdict_text(summary),
        "detected": bool(breach and breach.get("detected")),
        "fault_mode": summary.get("fault_mode"),
        "fault_mode_reason": summary.get("fault_mode_reason"),
        "header": header,
        "key_numbers": key_numbers(summary),
        "breach_rows": breach_rows,
        "others": [(k, _flatten(v, k) if isinstance(v, Mapping) else [(k, _fmt(v))]) for k, v in others.items()],
        "figures": figures,
        "inputs": _flatten(dict(inputs or {})),
        "calibration": _flatten(dict(summary.get("calibration") or {})),
        "notes": [str(n) for n in (summary.get("notes") or [])],
        "versions": _flatten(dict(versions or {})),
        "schema": summary.get("schema"),
        "tables": {name: _preview(df) for name, df in (tables_preview or {}).items()},
    }
    return _env().get_template("report.html").render(**ctx)
