"""The ``batch`` summaries: ``batch_summary.csv`` (one row per firing) and ``batch_summary.json``
(schema ``srbfdp.batch/1``), built from a :class:`~srbfdp.commands.batch.run.BatchRun`.

The batch run writes them (atomically); this module only builds their text and document.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from typing import Any

from .summary import json_safe

__all__ = ["BATCH_SCHEMA", "batch_summary_csv", "batch_summary"]

BATCH_SCHEMA = "srbfdp.batch/1"


def batch_summary_csv(rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """``batch_summary.csv``: one row per firing in ``columns``; empty cells are missing values."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    return buf.getvalue()


def batch_summary(run, columns: Sequence[str], options: Mapping[str, Any], version: str) -> dict[str, Any]:
    """``batch_summary.json``: the rows of ``run`` (a BatchRun) with its options (as written,
    see :func:`srbfdp.commands.batch.firing.options_record`), counts and versions. JSON-safe."""
    doc = {
        "schema": BATCH_SCHEMA,
        "root": run.root.as_posix(),
        "out": run.out.as_posix(),
        "srbfdp": version,
        "executor": run.executor,
        "jobs": run.jobs,
        "options": dict(options),
        "elapsed_s": round(run.elapsed_s, 3),
        "counts": run.counts(),
        "columns": list(columns),
        "rows": [{k: r.get(k) for k in columns} for r in run.rows],
    }
    return json_safe(doc)
