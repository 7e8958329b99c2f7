"""Report writers: tables, plots, ``summary.json`` and ``index.html``, written atomically.

Names are imported lazily so that ``import srbfdp.report`` does not load matplotlib.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "write_report": "writer",
    "write_analysis_report": "writer",
    "hole_area_table": "tables",
    "thrust_table": "tables",
    "analysis_tables": "tables",
    "analysis_summary": "summary",
    "json_safe": "summary",
    "analysis_figures": "plots",
    "figure_png": "plots",
    "render_html": "html",
    "verdict_text": "html",
    "decimate_for_plot": "decimate",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
