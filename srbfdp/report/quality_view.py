"""The report page's view of the ``data_quality`` block of ``summary.json`` (channel health)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: columns of the channel-health table: (label, key, scale, unit)
_COLUMNS = (
    ("Status", "status", None, ""),
    ("Row rate", "row_rate_hz", 1.0, "Hz"),
    ("Effective rate", "effective_rate_hz", 1.0, "Hz"),
    ("Zero offset", "zero_offset", 1.0, ""),
    ("Spikes", "spikes", None, ""),
    ("Dropouts", "dropouts", None, ""),
    ("Clipped samples", "clipped_samples", None, ""),
    ("Drift over the burn", "drift", 100.0, "%"),
)


def _text(v: Any, scale, unit: str, key: str = "") -> str:
    if v is None:
        return "not measured" if key == "zero_offset" else "–"
    if scale is None or isinstance(v, (str, bool)):
        return str(v)
    return f"{float(v) * scale:.4g} {unit}".strip()


def data_quality_view(dq: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """Header labels, one row per channel, and the channel notes; None without a block."""
    if not isinstance(dq, Mapping) or not dq.get("channels"):
        return None
    rows = []
    notes = []
    for role, ch in dq["channels"].items():
        unit = "Pa" if role == "pressure" else "N"
        cells = [_text(ch.get(key), scale, unit if key == "zero_offset" else u, key) for _, key, scale, u in _COLUMNS]
        rows.append({"role": role, "column": ch.get("column", ""), "cells": cells, "status": ch.get("status")})
        notes += [str(n) for n in ch.get("notes") or ()]
    notes += [str(n) for n in dq.get("notes") or ()]  # the block's own: redundant channels (srbfdp.io.redundant)
    return {"labels": [c[0] for c in _COLUMNS], "rows": rows, "notes": notes}
