"""``srbfdp batch``: drive discovery and an executor over every firing; write the summaries.

:func:`run_batch` discovers the firings (:mod:`.discover`), runs the per-firing function
(:mod:`.firing`) on the chosen executor (:mod:`.executors`) and writes ``batch_summary.csv`` and
``batch_summary.json``; :func:`exit_code` maps rows to the CI exit codes (3 breach, 4 error).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ... import __version__
from ...errors import OptionError
from ..common import ReaderOptions
from .discover import Task, discover
from .executors import Job, check_dask, run_dask, run_local
from .firing import COLUMNS, Row, analyze_one, empty_row, options_record

__all__ = ["COLUMNS", "FAIL_ON", "EXECUTORS", "BatchRun", "run_batch", "write_summary", "exit_code", "check_fail_on"]

STATUSES = ("ok", "error", "skipped")
FAIL_ON = {"never": None, "breach": 3, "error": 4}
EXECUTORS = ("local", "dask")


# ---- the batch -------------------------------------------------------------------------------
@dataclass(frozen=True)
class BatchRun:
    """What :func:`run_batch` did: one row per firing (in path order) and where it wrote.
    ``options`` as the firings got them (``reader`` a :class:`ReaderOptions`)."""

    root: Path
    out: Path
    rows: list[Row]
    summary_csv: Path
    summary_json: Path
    elapsed_s: float
    executor: str
    jobs: int
    options: dict[str, Any] = field(default_factory=dict)

    def counts(self) -> dict[str, int]:
        c = {s: 0 for s in STATUSES}
        for r in self.rows:
            c[r["status"]] = c.get(r["status"], 0) + 1
        c["breach"] = sum(1 for r in self.rows if r.get("breach_detected"))
        return c


def check_fail_on(value: str) -> str:
    """``breach``, ``error`` or ``never``, else an :class:`OptionError`."""
    v = (value or "").strip().lower()
    if v not in FAIL_ON:
        raise OptionError(f"unknown value {value!r}; use breach, error or never", field="--fail-on")
    return v


def run_batch(
    root: str | Path,
    *,
    out: str | Path = "reports",
    jobs: int | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    force: bool = False,
    method: str | None = None,
    calibrate_until: float | None = None,
    reader: Any = None,
    options_path: str | Path | None = None,
    on_start: Callable[[list[Task]], None] | None = None,
    on_row: Callable[[Row], None] | None = None,
    timeout: float | None = None,
    fn: Callable[..., Row] | None = None,
    plots: bool = True,
    motor: str | Path | None = None,
) -> BatchRun:
    """Analyse every firing under ``root``; write the reports and ``batch_summary.csv``/``.json``.

    Parameters
    ----------
    root : path
        The batch folder, searched recursively (:func:`discover`).
    out : path
        Output folder: one report folder per firing (:func:`report_names`) and the two summaries.
    jobs : int, optional
        Worker processes (default: the cores). The local executor runs even ``1`` in a worker
        process of its own, so that a crash or a time limit stops one firing, not the batch.
    executor : str
        ``local`` (a process pool) or ``dask`` (dask.distributed; a LocalCluster of ``jobs``
        workers unless ``scheduler`` is given). ``scheduler`` implies ``dask``.
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``); its workers must see the
        same paths (a shared file system) and have srbfdp installed.
    force : bool
        Analyse again even when a firing's inputs did not change.
    method, calibrate_until, reader, options_path
        As for :func:`srbfdp.commands.analyze.analyze`; the same for every firing (the options file's
        text enters every firing's input hash).
    on_start, on_row : callable, optional
        Called with the task list before the work, and with each row as it completes.
    timeout : float, optional
        Time limit of one firing [s] (default: none). A firing over it is stopped and is a row
        with status ``error`` and ``error_type`` ``Timeout``; it is not retried.
    motor : path, optional
        The design of every firing without one beside it (``--motor``).
    fn : callable, optional
        The per-firing function (default :func:`analyze_one`): a top-level function of an
        importable module with the signature and contract of :func:`analyze_one`.
    plots : bool
        False (``--no-plots``): reports without figures; matplotlib is never imported.

    With the local executor every firing runs in a supervised worker process
    (:mod:`srbfdp.commands.batch.pool`): a worker that dies (a signal, the out-of-memory killer) fails
    only its own firing, after one retry in a fresh process (``error_type`` ``WorkerDied``).
    A SIGTERM during the batch (where the caller left it at its default action) is handled
    like Ctrl-C: the workers are stopped and :class:`KeyboardInterrupt` is raised.

    Returns
    -------
    BatchRun
        Rows in path order; failed firings are rows with status ``error``.
    """
    t0 = time.perf_counter()
    executor = (executor or "local").strip().lower()
    if scheduler:
        executor = "dask"
    if executor not in EXECUTORS:
        raise OptionError(f"unknown executor {executor!r}; use local or dask", field="--executor")
    n_procs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if n_procs < 1:
        raise OptionError(f"must be at least 1, got {jobs}", field="--jobs")
    if method is not None:  # before any work, by the analysis' own rule
        from ...diagnose.analysis import check_method

        check_method(method)
    if timeout is not None and not (float(timeout) > 0 and math.isfinite(float(timeout))):
        raise OptionError(f"must be a positive time, got {timeout:g} s", field="--timeout")
    fn = analyze_one if fn is None else fn
    if executor == "dask":
        check_dask()  # fail before any work when the extra is missing
    root, out = Path(root), Path(out)
    options = {
        "method": method,
        "calibrate_until": calibrate_until,
        "reader": reader if isinstance(reader, ReaderOptions) else ReaderOptions(**(reader or {})),
    }
    if not plots:  # only when off, so that the input hashes of reports with plots stay as they were
        options["plots"] = False
    if options_path is not None:
        from ...io.options import load_analysis_options

        load_analysis_options(options_path)  # a bad file stops the batch before any work
        options["options_path"] = str(Path(options_path).resolve())
        options["options_text"] = Path(options_path).read_text(encoding="utf-8")
    from ...io.outputs import check_file_target, check_output_path

    # the out folder holds many reports: it may not be the campaign folder, the working folder
    # or an ancestor of either (inside the campaign is fine: discovery skips it)
    check_output_path(out, inputs=[root, options_path, motor])
    for summary in (out / "batch_summary.csv", out / "batch_summary.json"):
        check_file_target(summary, force=True)  # only the summaries an earlier batch wrote are replaced
    if motor is not None and not Path(motor).is_file():
        raise OptionError("design file not found; check the path", source=str(motor), field="design")
    tasks = discover(root, out, motor)
    if on_start is not None:
        on_start(tasks)
    rows: dict[str, Row] = {}

    def done(job: Job, row: Row) -> None:
        t, _ = job
        row["path"] = t.rel
        if row.get("error"):  # name the firing as the user gave the folder, not by its absolute path
            row["error"] = row["error"].replace(str(t.path.absolute()), str(t.path))
        row["design"] = t.design.relative_to(root).as_posix() if t.design and t.design.is_relative_to(root) else row.get("design")
        if row.get("report"):
            row["report"] = (out / t.name).as_posix()
        rows[t.rel] = row
        if on_row is not None:
            on_row(row)

    runnable: list[Job] = []
    for t in tasks:
        if t.design is None:
            row = empty_row(t.rel, None, None)
            row.update(status="error", error=t.design_error, error_type="DesignError", elapsed_s=0.0)
            done((t, ""), row)
        else:
            runnable.append((t, str((out / t.name).absolute())))
    if runnable:
        out.mkdir(parents=True, exist_ok=True)
        with _sigterm_as_interrupt():
            if executor == "dask":
                run_dask(runnable, options, force, n_procs, scheduler, done, fn=fn, timeout=timeout)
            else:
                run_local(runnable, options, force, min(n_procs, len(runnable)), done, fn=fn, timeout=timeout)
    run = BatchRun(
        root=root, out=out, rows=[rows[t.rel] for t in tasks],
        summary_csv=out / "batch_summary.csv", summary_json=out / "batch_summary.json",
        elapsed_s=time.perf_counter() - t0, executor=executor, jobs=n_procs, options=options,
    )
    write_summary(run)
    return run


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`KeyboardInterrupt` while the batch runs, so the executors stop
    their workers on the way out, as on Ctrl-C. Only in the main thread and only where SIGTERM
    has its default action (a handler of the caller, such as the CLI's, stays in charge)."""
    if (not hasattr(signal, "SIGTERM") or threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL):
        yield
        return

    def on_term(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _atomic_write(path: Path, text: str) -> None:
    from ...io.outputs import write_file_atomically

    def fill(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)

    write_file_atomically(path, fill, force=True, command="batch")


def write_summary(run: BatchRun) -> tuple[Path, Path]:
    """Write ``batch_summary.csv`` (one row per firing, :data:`COLUMNS`) and ``batch_summary.json``.

    Empty CSV cells are missing values; the JSON holds the same rows under ``"rows"`` with the
    run's options, counts and versions.
    """
    from ...report.batch import batch_summary, batch_summary_csv

    _atomic_write(run.summary_csv, batch_summary_csv(run.rows, COLUMNS))
    doc = batch_summary(run, COLUMNS, options_record(run.options), __version__)
    _atomic_write(run.summary_json, json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return run.summary_csv, run.summary_json


def exit_code(rows: Iterable[Row], fail_on: str) -> int:
    """The CI exit code of a batch.

    ``breach``: 3 when any firing shows a breach; else 4 when any firing failed (a firing that
    could not be analysed may hide a breach, so a breach gate does not pass it); else 0.
    ``error``: 4 when any firing failed, else 0. ``never``: 0.
    """
    mode = check_fail_on(fail_on)
    rows = list(rows)
    failed = any(r.get("status") == "error" for r in rows)
    if mode == "breach":
        if any(r.get("breach_detected") for r in rows):
            return FAIL_ON["breach"]
        return FAIL_ON["error"] if failed else 0
    if mode == "error":
        return FAIL_ON["error"] if failed else 0
    return 0
