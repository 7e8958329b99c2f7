"""The report page's view of the ``calibration`` block of ``summary.json``: the scales with their
meaning, each sister firing's own, the learned baseline k(R)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..units import INCH
from .values import finite_or_none as _num
from .values import flatten as _flatten
from .values import fmt_sig
from .values import fmt_value as _fmt
from .values import pct as _pct

_SCALES = (("burn_rate_scale", "Burn-rate scale"), ("flow_scale", "Flow scale"), ("thrust_scale", "Thrust scale"))


def _scale_text(v: Any, sigma: Any = None) -> str:
    f = _num(v)
    if f is None:
        return "—"
    nb = "\u00a0"  # one unbreakable group in a narrow column
    text = f"×{f:.4f}"
    s = _num(sigma)
    if s is not None:
        text += f"{nb}±{nb}{s:.4f}"
    change = (f - 1.0) * 100.0
    if abs(change) < 0.005:
        return text + f"{nb}(0.00{nb}%)"
    return text + f"{nb}({'+' if change > 0 else '−'}{abs(change):.2f}{nb}%)"


def _window_text(w: Any) -> str:
    if isinstance(w, Sequence) and not isinstance(w, str) and len(w) == 2 and all(_num(x) is not None for x in w):
        return f"{float(w[0]):.3f} – {float(w[1]):.3f} s"
    return _fmt(w)


def _range_text(r: Any, scale: float = 1.0, unit: str = "", digits: int = 4) -> str:
    if isinstance(r, Sequence) and not isinstance(r, str) and len(r) == 2 and all(_num(x) is not None for x in r):
        lo, hi = (fmt_sig(float(x) * scale, digits) for x in r)
        return f"{lo} – {hi}{(' ' + unit) if unit else ''}"
    return _fmt(r)


def _baseline_rows(b: Mapping[str, Any]) -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    done = set()

    def row(key, label, text):
        if key in b:
            rows.append((label, text))
            done.add(key)

    row("sources", "Sister firings", _fmt(b.get("sources")))
    web = b.get("web_m")
    if isinstance(web, Sequence) and len(web) == 2 and all(_num(x) is not None for x in web):
        mm = f"{float(web[0]) * 1e3:.2f} – {float(web[1]) * 1e3:.2f} mm"
        inch = f"{float(web[0]) / INCH:.3f} – {float(web[1]) / INCH:.3f} in"
        row("web_m", "Web covered", f"{mm} ({inch})")
    else:
        row("web_m", "Web covered", _fmt(web))
    row("correction_range", "Correction k(R)", _range_text(b.get("correction_range"), digits=5))
    if _num(b.get("spread_max")) is not None:
        row("spread_max", "Largest spread of k(R)", _pct(float(b["spread_max"])))
    tc = b.get("thrust_correction")
    if isinstance(tc, Sequence) and not isinstance(tc, str) and tc:
        vals = [x for x in (_num(v) for v in tc) if x is not None]
        text = f"{len(tc)} points, {fmt_sig(min(vals), 5)} – {fmt_sig(max(vals), 5)}" if vals else _fmt(tc)
        row("thrust_correction", "Load-cell throat correction k_F(R)", text)
    row("smoother", "Smoother", _fmt(b.get("smoother")))
    for k, v in b.items():
        if k not in done:
            rows.extend((key, text) for key, text in _flatten(v, str(k)))
    return rows


def calibration_view(cal: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The calibration block as display rows: scales with their meaning, per-firing rows, baseline."""
    if not cal:
        return None
    meaning = cal.get("meaning") if isinstance(cal.get("meaning"), Mapping) else {}
    rows: list[tuple[str, str, str]] = []
    if "source" in cal:
        source = _fmt(cal.get("source"))
        if source == "self":
            source = "self (this firing's own start)"
        rows.append(("Source", source, "where the nominal parameters were learned"))
    if "window_s" in cal:
        rows.append(("Window", _window_text(cal.get("window_s")) if cal.get("window_s") is not None else "whole burn",
                     "time span of the firing used to calibrate"))
    for key, label in _SCALES:
        if key in cal:
            sigma = cal.get("flow_scale_sigma") if key == "flow_scale" else None
            rows.append((label, _scale_text(cal.get(key), sigma), str(meaning.get(key, ""))))
    per_firing = []
    for item in cal.get("per_firing") or []:
        if isinstance(item, Mapping):
            per_firing.append({
                "source": _fmt(item.get("source")),
                "window": _window_text(item.get("window_s")),
                **{key: _scale_text(item.get(key), item.get("flow_scale_sigma") if key == "flow_scale" else None)
                   for key, _ in _SCALES},
            })
    baseline = _baseline_rows(cal["baseline"]) if isinstance(cal.get("baseline"), Mapping) else None
    known = {"source", "window_s", "meaning", "notes", "per_firing", "baseline", "flow_scale_sigma"}
    known |= {k for k, _ in _SCALES}
    extra = [(k, t) for key, v in cal.items() if key not in known for k, t in _flatten(v, str(key))]
    return {
        "rows": rows,
        "per_firing": per_firing,
        "scale_labels": [label for _, label in _SCALES],
        "baseline": baseline,
        "notes": [str(n) for n in (cal.get("notes") or [])],
        "extra": extra,
    }
