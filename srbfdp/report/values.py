"""How the report page writes a value: finite numbers or None, significant digits, per cents
(the page, :mod:`.html`, and its views of the summary's blocks share these)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def finite_or_none(v) -> float | None:
    """``v`` as a finite float, or None (None, a bool, text, NaN or infinity)."""
    if isinstance(v, bool) or v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def fmt_sig(v: float, digits: int = 4) -> str:
    """``v`` rounded to ``digits`` significant digits for reading, with thousands separators.

    Values of ``10**digits`` and more are shown whole (``34,894``), not rounded to ``34,890``;
    below 1e-4 and from 1e9 on in scientific notation (``2.259e-05``).
    """
    f = float(v)
    if not math.isfinite(f):
        return "—"
    if f == 0.0:
        return "0"
    a = abs(f)
    if a < 1e-4 or a >= 1e9:
        return f"{f:.{digits - 1}e}"
    if a >= 10**digits:
        return f"{f:,.0f}"
    decimals = max(digits - 1 - math.floor(math.log10(a)), 0)
    return f"{f:,.{decimals}f}"


def fmt_value(v: Any) -> str:
    """A summary value as the page shows it: numbers to 4 significant digits, yes/no, lists, JSON."""
    if v is None:
        return "—"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return f"{int(v)}"
    if isinstance(v, (float, np.floating)):
        text = fmt_sig(float(v))
        if "." in text and "e" not in text:  # 10.00 -> 10, 0.02000 -> 0.02: no false precision
            text = text.rstrip("0").rstrip(".")
        return text
    if isinstance(v, (list, tuple)):
        if not v:
            return "none"
        items = [fmt_value(x) for x in v[:20]]
        more = f", … ({len(v)} in all)" if len(v) > 20 else ""
        return ", ".join(items) + more
    if isinstance(v, Mapping):
        if not v:
            return "none"
        return json.dumps(v, default=str)
    return str(v)


def pct(fraction: float, digits: int = 3) -> str:
    """A fraction as a per cent with ``digits`` significant digits."""
    return f"{fmt_sig(fraction * 100.0, digits)}\u00a0%"


def flatten(d: Any, prefix: str = "") -> list[tuple[str, str]]:
    """(dotted key, shown value) rows of a nested mapping; a non-mapping is one row."""
    if not isinstance(d, Mapping):
        return [(prefix or "value", fmt_value(d))]
    rows: list[tuple[str, str]] = []
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping) and v:
            rows.extend(flatten(v, key))
        else:
            rows.append((key, fmt_value(v)))
    return rows
