"""Write a report folder atomically, with its ownership marker.

Everything goes into a temporary folder beside the target (same parent, so the final move is
a rename on one file system) and is moved into place at the end. An existing report is kept
unless ``force``, and even then only a report this command wrote is replaced
(:mod:`srbfdp.io.outputs`): the old one is renamed aside, the new one moved in, and only then
the old one deleted. A crash never leaves no report nor half a report.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .summary import json_safe
from .tables import Table

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from ..results import AnalysisResult

__all__ = ["write_report", "write_analysis_report"]


def _close(fig: Any) -> None:
    plt = sys.modules.get("matplotlib.pyplot")  # only if the caller uses pyplot; never pick a backend here
    if plt is not None:
        plt.close(fig)


def figures_to_png(figures: Mapping[str, Any]) -> dict[str, bytes]:
    """Render each figure to PNG bytes once (for plots/ and the page alike), closing every figure."""
    from .plots import figure_png

    pngs: dict[str, bytes] = {}
    try:
        for name, fig in figures.items():
            pngs[name] = figure_png(fig)
    finally:
        for fig in figures.values():
            _close(fig)
    return pngs


def _check_name(name: str, what: str) -> str:
    if not name or Path(name).name != name or name in (".", ".."):
        raise ValueError(f"{what} {name!r} must be a plain file name")
    return name


_PLAIN_NAME = re.compile(r"^[A-Za-z0-9_.\- ]+$")


def _write_csv(df: "Table | pd.DataFrame", path: Path) -> None:
    """CSV with shortest round-trip floats. Arrow for numeric tables (8x faster than pandas on 1 M rows)."""
    if isinstance(df, Table):
        numeric = all(np.issubdtype(df[c].dtype, np.number) for c in df.columns)
    else:
        import pandas as pd

        numeric = all(pd.api.types.is_numeric_dtype(t) for t in df.dtypes)
    plain = all(isinstance(c, str) and _PLAIN_NAME.match(c) for c in df.columns)
    if not (numeric and plain and len(df.columns)):
        (df.to_pandas() if isinstance(df, Table) else df).to_csv(path, index=False)
        return
    import pyarrow as pa
    import pyarrow.csv as pacsv

    table = df.to_arrow() if isinstance(df, Table) else pa.Table.from_pandas(df, preserve_index=False)
    with open(path, "wb") as fh:
        fh.write((",".join(df.columns) + "\n").encode("utf-8"))
        pacsv.write_csv(table, fh, write_options=pacsv.WriteOptions(include_header=False))


def _write_parquet(df: "Table | pd.DataFrame", path: Path) -> None:
    """Parquet through arrow directly (pandas adds its own metadata pass)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if isinstance(df, Table):
        pq.write_table(df.to_arrow(), path)
        return
    if not all(isinstance(c, str) for c in df.columns):
        df.to_parquet(path, index=False)
        return
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), path)


def _write_contents(
    tmp: Path,
    summary: Mapping[str, Any],
    tables: Mapping[str, "Table | pd.DataFrame"],
    figures: Mapping[str, Any],
    html: str | None,
) -> None:
    # the table files are independent and arrow releases the GIL: write them side by side
    from concurrent.futures import ThreadPoolExecutor

    for stem in tables:
        _check_name(stem, "table")
    jobs = [(_write_csv, df, tmp / f"{stem}.csv") for stem, df in tables.items()]
    jobs += [(_write_parquet, df, tmp / f"{stem}.parquet") for stem, df in tables.items()]
    with ThreadPoolExecutor(max_workers=min(4, max(len(jobs), 1))) as pool:
        for fut in [pool.submit(fn, df, path) for fn, df, path in jobs]:
            fut.result()
    if figures:
        plots = tmp / "plots"
        plots.mkdir()
        try:
            for name, fig in figures.items():
                _check_name(name, "figure")
                target = plots / name
                if isinstance(fig, (bytes, bytearray, memoryview)):
                    target.write_bytes(bytes(fig))
                else:
                    fig.savefig(target)
                    _close(fig)
        finally:  # also the figures a failure left unsaved
            for fig in figures.values():
                if not isinstance(fig, (bytes, bytearray, memoryview)):
                    _close(fig)
    text = json.dumps(json_safe(dict(summary)), indent=2, allow_nan=False, ensure_ascii=False)
    (tmp / "summary.json").write_text(text + "\n", encoding="utf-8")
    if html is not None:
        (tmp / "index.html").write_text(html, encoding="utf-8")


def write_report(
    out_dir: str | os.PathLike,
    *,
    summary: Mapping[str, Any],
    tables: Mapping[str, "Table | pd.DataFrame"],
    figures: Mapping[str, "Figure | bytes"],
    html: str | None,
    command: str,
    force: bool = False,
) -> Path:
    """Write a report folder atomically and return its path.

    Parameters
    ----------
    out_dir : path
        The report folder to create; its parents are created as needed.
    summary : dict
        Written as ``summary.json`` (indent 2; NaN/inf as null).
    tables : dict of Table or DataFrame
        Each written as ``<stem>.csv`` and ``<stem>.parquet``.
    figures : dict of Figure or PNG bytes
        Each saved as ``plots/<name>``; figures are closed once saved.
    html : str or None
        Written as ``index.html`` when given.
    command : str
        The command that writes it (``analyze``, ``predict``, ``track``), recorded in the
        ownership marker :data:`~srbfdp.io.outputs.REPORT_MARKER`.
    force : bool
        Replace an existing folder, and only one this command wrote and nobody changed since
        (:func:`~srbfdp.io.outputs.check_report_target`). Without it an existing folder raises
        :class:`~srbfdp.errors.ReportExistsError` before anything is written.
    """
    from .. import __version__
    from ..io.outputs import check_report_target, make_temp_report_dir, replace_report_dir, report_marker

    out = Path(out_dir).absolute()
    check_report_target(out, force=force, command=command)
    tmp = make_temp_report_dir(out)
    try:
        _write_contents(tmp, summary, tables, figures, html)
        report_marker(tmp, command, __version__)
        replace_report_dir(tmp, out, force=force, command=command)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def write_analysis_report(
    result: "AnalysisResult",
    out_dir: str | os.PathLike,
    force: bool = False,
    versions: dict | None = None,
    plots: bool = True,
    progress=None,
    timings: dict | None = None,
    draw=None,
) -> Path:
    """Build tables, ``summary.json``, plots and ``index.html`` from an analysis and write them.

    ``plots=False`` (``--no-plots``) draws no figures and never imports matplotlib: the folder has
    the tables, ``summary.json`` and an ``index.html`` without images, and no ``plots/``.
    ``progress(stage)``, optional, is called as each stage starts: ``"tables"``, ``"plots"`` (only
    with plots), ``"page"``, ``"writing"``; ``timings``, optional, gets the seconds of each
    (``tables_s``, ``plots_s``, ``page_s``, ``files_s``). ``draw(result)``, optional, starts drawing
    the figures and returns a callable that waits for their PNG bytes by name (a
    :class:`~srbfdp.report.plot_worker.PlotWorker`'s ``draw``, which draws in another process while
    the tables are built here); without it they are drawn here.
    """
    import time

    from ..io.outputs import check_report_target

    tick = progress or (lambda stage: None)
    clock = {} if timings is None else timings
    out = Path(out_dir)
    check_report_target(out, force=force, command="analyze")  # fail before spending time on plots
    pending = draw(result) if (plots and draw is not None) else None  # drawn elsewhere meanwhile
    tick("tables")
    t0 = time.perf_counter()
    from .summary import analysis_summary
    from .tables import analysis_tables

    tables = analysis_tables(result)
    summary = analysis_summary(result, versions)
    clock["tables_s"] = time.perf_counter() - t0
    pngs: dict[str, bytes] = {}
    if plots:
        tick("plots")
        t0 = time.perf_counter()
        if pending is None:
            from .plot_worker import draw_in_process  # matplotlib loads only when a plot is drawn

            pngs = draw_in_process(result)
        else:
            pngs = pending()
        clock["plots_s"] = time.perf_counter() - t0
    tick("page")
    t0 = time.perf_counter()
    from .html import render_html

    name = Path(result.firing.source).name if result.firing.source else result.motor_name
    html = render_html(
        f"srbfdp analysis: {name}",
        summary,
        pngs,
        summary.get("inputs", {}),
        summary.get("versions", {}),
        tables,
    )
    clock["page_s"] = time.perf_counter() - t0
    tick("writing")
    t0 = time.perf_counter()
    path = write_report(out, summary=summary, tables=tables, figures=pngs, html=html, command="analyze", force=force)
    clock["files_s"] = time.perf_counter() - t0
    return path
