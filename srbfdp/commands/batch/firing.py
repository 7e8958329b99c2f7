"""The per-firing function of ``srbfdp batch`` and the input hash that makes a batch incremental.

- :func:`analyze_one` is the per-firing function: a top-level pure library call on plain,
  picklable arguments (paths and an options dict holding a frozen ReaderOptions) that returns
  a plain dict row and never raises for a bad firing. It runs the same in this process, in a process pool or on a dask worker (both
  pickle it by reference, so it stays a top-level function of an importable module).
- :func:`input_hash` is the content hash that makes a batch incremental: sha256 over the firing
  bytes, the design bytes, the analysis options and the srbfdp version. It is stored in the
  report's ``summary.json`` (``inputs.input_hash``, written atomically with the report); a
  firing whose hash did not change is ``skipped`` and its row read back from that summary.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ... import __version__
from ...errors import SrbfdpError
from ..common import ReaderOptions

__all__ = ["COLUMNS", "Row", "input_hash", "options_record", "analyze_one"]

HASH_SCHEMA = b"srbfdp.input-hash/1"

COLUMNS = (
    "path", "status", "breach_detected", "onset_s", "max_hole_area_m2", "fault_mode", "site",
    "report", "error", "elapsed_s", "input_hash", "design", "error_type",
)

Row = dict[str, Any]


# ---- incremental -----------------------------------------------------------------------------
def options_record(options: Mapping[str, Any]) -> dict[str, Any]:
    """The batch options as they are written (the input hash, each report's ``inputs``, the
    ``batch_summary.json``): the same keys, the :class:`ReaderOptions` as its dict."""
    reader = options.get("reader")
    return {**options, "reader": reader.as_dict()} if isinstance(reader, ReaderOptions) else dict(options)


def _file_digest(h, path: str | Path) -> None:
    size = os.path.getsize(path)
    h.update(f"{Path(path).suffix.lower()}\0{size}\0".encode())
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)


def input_hash(firing_path: str | Path, design_path: str | Path, options: Mapping[str, Any], version: str = __version__) -> str:
    """sha256 hex digest of what an analysis depends on: firing bytes, design bytes, options, version.

    Paths and file times do not enter, so moving a campaign folder keeps its reports current;
    any changed byte of the firing or the design, any changed option and a new srbfdp version
    make the firing be analysed again.
    """
    h = hashlib.sha256(HASH_SCHEMA)
    h.update(f"\0srbfdp {version}\0".encode())
    h.update(json.dumps(options_record(options), sort_keys=True, separators=(",", ":"), default=str).encode())
    h.update(b"\0firing\0")
    _file_digest(h, firing_path)
    h.update(b"\0design\0")
    _file_digest(h, design_path)
    return h.hexdigest()


def _read_summary(report_dir: str | Path) -> dict | None:
    p = Path(report_dir) / "summary.json"
    try:
        with open(p, encoding="utf-8") as f:
            s = json.load(f)
    except (OSError, ValueError):
        return None
    return s if isinstance(s, dict) else None


def _fields_from_summary(s: dict) -> Row:
    b = s.get("breach") or {}
    return {
        "breach_detected": bool(b.get("detected")) if b.get("detected") is not None else None,
        "onset_s": b.get("onset_s"),
        "max_hole_area_m2": b.get("max_hole_area_m2"),
        "fault_mode": s.get("fault_mode"),
        "site": b.get("site"),
    }


# ---- the per-firing function -----------------------------------------------------------------
def empty_row(path: str, design: str | None, report: str | None) -> Row:
    row = dict.fromkeys(COLUMNS)
    row.update(path=path, design=design, report=report)
    return row


def one_line(exc: BaseException) -> tuple[str, str]:
    if isinstance(exc, SrbfdpError):
        msg = exc.one_line()
    else:
        text = str(exc).strip().splitlines()
        msg = f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")
    msg = " ".join(msg.split())
    return (msg[:497] + "...") if len(msg) > 500 else msg, type(exc).__name__


def analyze_one(
    firing_path: str,
    design_path: str,
    report_dir: str,
    options: Mapping[str, Any],
    force: bool = False,
) -> Row:
    """Analyse one firing and write its report; return its summary row. Never raises for a firing.

    A top-level function on plain, picklable arguments, so it runs unchanged in a process pool
    or on a dask worker (which must see the same paths).

    Parameters
    ----------
    firing_path, design_path : str
        The firing and its design.
    report_dir : str
        Its report folder. An existing report is replaced when the inputs changed.
    options : dict
        ``method``, ``calibrate_until`` [s], ``reader`` (a :class:`~srbfdp.commands.common.ReaderOptions`)
        and ``options_path``/``options_text``. They enter the input hash (:func:`options_record`).
    force : bool
        Analyse even when the report's input hash matches.

    Returns
    -------
    dict
        The row (keys :data:`COLUMNS`): ``status`` is ``ok``, ``skipped`` (inputs unchanged, the
        row read from the existing ``summary.json``) or ``error`` with ``error`` one line and
        ``error_type`` the exception's class name.
    """
    t0 = time.perf_counter()
    row = empty_row(str(firing_path), str(design_path), None)
    try:
        from dataclasses import replace

        from .discover import split_sheet

        book, sheet = split_sheet(firing_path)
        if sheet is not None:  # one sheet of a workbook (discover: book.xlsx::SHEET)
            firing_path = str(book)
            options = {**options, "reader": replace(options.get("reader") or ReaderOptions(), sheet=sheet)}
        h = input_hash(firing_path, design_path, options)
        row["input_hash"] = h
        prev = None if force else _read_summary(report_dir)
        if prev is not None and (prev.get("inputs") or {}).get("input_hash") == h:
            row.update(_fields_from_summary(prev), status="skipped", report=str(report_dir))
        else:
            from ..analyze import analyze
            from ...report.writer import write_analysis_report

            record = options_record(options)
            run = analyze(
                firing_path, motor_path=design_path, out=report_dir, write=False,
                method=options.get("method"), calibrate_until=options.get("calibrate_until"),
                reader=options.get("reader"), options_path=options.get("options_path"),
                inputs={"input_hash": h, "batch_options": {k: v for k, v in record.items() if k != "options_text"}},
            )
            r = run.result
            report = write_analysis_report(r, report_dir, force=True, plots=bool(options.get("plots", True)))
            b = r.breach
            row.update(
                status="ok", report=str(report), breach_detected=bool(b.detected),
                onset_s=None if b.onset_s is None else float(b.onset_s),
                max_hole_area_m2=float(b.max_hole_area_m2), fault_mode=r.fault_mode, site=b.site,
            )
    except Exception as exc:  # isolation: one bad firing is a row, not the end of the batch
        row["status"] = "error"
        row["error"], row["error_type"] = one_line(exc)
    row["elapsed_s"] = round(time.perf_counter() - t0, 4)
    return row
