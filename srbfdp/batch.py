"""``srbfdp batch``: every firing under a folder, analysed in parallel, one summary row each.

The shape (CONTRACT.md ``batch``, issue 6):

- :func:`discover` walks a folder for firings (``.csv``, ``.parquet``), pairs each with its
  beside-design (:func:`srbfdp.pipeline.beside_design`) and gives each a report folder name that
  cannot collide; report folders, truth files and designs are not taken for firings.
- :func:`analyze_one` is the per-firing function: a top-level pure library call on plain
  arguments (paths and an options dict) that returns a plain dict row and never raises for a
  bad firing. It runs the same in this process, in a process pool or on a dask worker.
- :func:`input_hash` is the content hash that makes a batch incremental: sha256 over the firing
  bytes, the design bytes, the analysis options and the srbfdp version. It is stored in the
  report's ``summary.json`` (``inputs.input_hash``, written atomically with the report); a
  firing whose hash did not change is ``skipped`` and its row read back from that summary.
- :func:`run_batch` drives discovery, the executor (``local`` processes or ``dask``) and writes
  ``batch_summary.csv`` and ``batch_summary.json``; :func:`exit_code` maps rows to the CI exit
  codes (3 breach, 4 error).

Display helpers for the CLI (:func:`render_table`, :class:`BatchProgress`) sit at the bottom.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .errors import DesignError, InputError, OptionError, SrbfdpError

__all__ = [
    "FIRING_SUFFIXES",
    "COLUMNS",
    "FAIL_ON",
    "EXECUTORS",
    "Task",
    "BatchRun",
    "discover",
    "report_names",
    "input_hash",
    "analyze_one",
    "run_batch",
    "write_summary",
    "exit_code",
    "check_fail_on",
    "render_table",
    "BatchProgress",
]

SCHEMA = "srbfdp.batch/1"
HASH_SCHEMA = b"srbfdp.input-hash/1"
FIRING_SUFFIXES = (".csv", ".parquet")
#: stems of the files a report folder holds; never firings
NOT_FIRING_STEMS = frozenset({"batch_summary", "hole_area", "thrust", "prognosis", "track", "summary"})
#: folders that are report folders by name
REPORT_DIR_NAMES = frozenset({"reports"})
#: a folder holding one of these is a report folder (its whole subtree is skipped)
REPORT_MARKERS = ("summary.json", "batch_summary.json")

COLUMNS = (
    "path", "status", "breach_detected", "onset_s", "max_hole_area_m2", "fault_mode", "site",
    "report", "error", "elapsed_s", "input_hash", "design", "error_type",
)
STATUSES = ("ok", "error", "skipped")
FAIL_ON = {"never": None, "breach": 3, "error": 4}
EXECUTORS = ("local", "dask")

Row = dict[str, Any]


# ---- discovery -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Task:
    """One firing found by :func:`discover`.

    ``rel`` is its path relative to the batch folder (POSIX), ``name`` its report folder name
    under ``--out``; ``design`` is None when no design sits beside it, and ``design_error``
    then says why (the row becomes an error, not a guess).
    """

    path: Path
    rel: str
    name: str
    design: Path | None
    design_error: str | None = None


def _is_firing_name(name: str) -> bool:
    low = name.lower()
    if name.startswith("."):
        return False
    suffix = os.path.splitext(low)[1]
    if suffix not in FIRING_SUFFIXES:
        return False
    stem = low[: -len(suffix)]
    if stem.endswith(".truth") or stem in NOT_FIRING_STEMS:
        return False
    return True


def _same(a: Path, b: Path | None) -> bool:
    if b is None:
        return False
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def discover(root: str | Path, out: str | Path | None = None) -> list[Task]:
    """Every firing under ``root`` (recursively), paired with its beside-design, sorted by path.

    Skipped: hidden files and folders, ``*.truth.csv``/``.parquet``, files named like report
    tables (``batch_summary.*``, ``hole_area.*``, ``thrust.*``, ``prognosis.*``, ``track.*``),
    designs (anything not ``.csv``/``.parquet``), and everything inside a report folder: the
    ``out`` folder, a folder named ``reports``, or a folder (below ``root``) that holds
    ``summary.json`` or ``batch_summary.json``.

    Parameters
    ----------
    root : path
        The batch folder.
    out : path, optional
        The batch's output folder; when it lies inside ``root`` it is not searched.

    Raises
    ------
    OptionError
        ``root`` is not a folder.
    """
    root = Path(root)
    if not root.is_dir():
        what = "does not exist" if not root.exists() else "is not a folder"
        raise OptionError(f"{what}; give the folder that holds the firings", source=str(root), field="DIR")
    out_p = Path(out) if out is not None else None
    out_exists = out_p is not None and out_p.is_dir()
    found: list[tuple[Path, str]] = []
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        if here != root and (
            (out_exists and _same(here, out_p)) or any(m in filenames for m in REPORT_MARKERS)
        ):
            dirnames[:] = []
            continue
        dirnames[:] = sorted(
            d for d in dirnames if not d.startswith(".") and d.lower() not in REPORT_DIR_NAMES
        )
        for fn in sorted(filenames):
            if _is_firing_name(fn) and (here / fn).is_file():
                p = here / fn
                found.append((p, p.relative_to(root).as_posix()))
    found.sort(key=lambda t: t[1])
    names = report_names([rel for _, rel in found])
    from .pipeline import beside_design

    tasks = []
    for (p, rel), name in zip(found, names):
        try:
            design, err = beside_design(p), None
        except DesignError as exc:
            design, err = None, exc.one_line()
        tasks.append(Task(path=p, rel=rel, name=name, design=design, design_error=err))
    return tasks


def report_names(rels: Iterable[str]) -> list[str]:
    """Report folder names for firings given by their relative POSIX paths; never two alike.

    ``a/b/firing.csv`` -> ``a__b__firing``. Where two names would be equal (compared without
    case, for case-insensitive file systems), the members of that group get the file suffix
    (``a__b__firing_csv``, ``a__b__firing_parquet``), and where that is not enough, a short hash
    of the relative path (``a__b__firing-1f2e3d4c``).
    """
    rels = list(rels)

    def base(rel: str) -> str:
        parts = rel.split("/")
        stem, _ = os.path.splitext(parts[-1])
        return "__".join([*parts[:-1], stem])

    def with_suffix(rel: str) -> str:
        return base(rel) + "_" + os.path.splitext(rel)[1].lstrip(".").lower()

    def with_hash(rel: str) -> str:
        return base(rel) + "-" + hashlib.sha1(rel.encode()).hexdigest()[:8]

    names = [base(r) for r in rels]
    for fix in (with_suffix, with_hash):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n.casefold(), []).append(i)
        clash = [i for g in groups.values() if len(g) > 1 for i in g]
        if not clash:
            break
        for i in clash:
            names[i] = fix(rels[i])
    assert len({n.casefold() for n in names}) == len(names), "report names must be unique"
    return names


# ---- incremental -----------------------------------------------------------------------------
def _file_digest(h, path: str | Path) -> None:
    size = os.path.getsize(path)
    h.update(f"{Path(path).suffix.lower()}\0{size}\0".encode())
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)


def input_hash(firing_path: str | Path, design_path: str | Path, options: dict[str, Any], version: str = __version__) -> str:
    """sha256 hex digest of what an analysis depends on: firing bytes, design bytes, options, version.

    Paths and file times do not enter, so moving a campaign folder keeps its reports current;
    any changed byte of the firing or the design, any changed option and a new srbfdp version
    make the firing be analysed again.
    """
    h = hashlib.sha256(HASH_SCHEMA)
    h.update(f"\0srbfdp {version}\0".encode())
    h.update(json.dumps(options, sort_keys=True, separators=(",", ":"), default=str).encode())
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
def _empty_row(path: str, design: str | None, report: str | None) -> Row:
    row = dict.fromkeys(COLUMNS)
    row.update(path=path, design=design, report=report)
    return row


def _one_line(exc: BaseException) -> tuple[str, str]:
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
    options: dict[str, Any],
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
        ``method``, ``calibrate_until`` [s] and ``reader`` (a :class:`~srbfdp.pipeline.ReaderOptions`
        as a dict). They enter the input hash.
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
    row = _empty_row(str(firing_path), str(design_path), None)
    try:
        h = input_hash(firing_path, design_path, options)
        row["input_hash"] = h
        prev = None if force else _read_summary(report_dir)
        if prev is not None and (prev.get("inputs") or {}).get("input_hash") == h:
            row.update(_fields_from_summary(prev), status="skipped", report=str(report_dir))
        else:
            from .pipeline import ReaderOptions, analyze
            from .report.writer import write_analysis_report

            run = analyze(
                firing_path, motor_path=design_path, out=report_dir, write=False,
                method=options.get("method", "dynamic"), calibrate_until=options.get("calibrate_until"),
                reader=ReaderOptions(**(options.get("reader") or {})),
            )
            r = run.result
            r.inputs.update({"input_hash": h, "batch_options": dict(options)})
            report = write_analysis_report(r, report_dir, force=True)
            b = r.breach
            row.update(
                status="ok", report=str(report), breach_detected=bool(b.detected),
                onset_s=None if b.onset_s is None else float(b.onset_s),
                max_hole_area_m2=float(b.max_hole_area_m2), fault_mode=r.fault_mode, site=b.site,
            )
    except Exception as exc:  # isolation: one bad firing is a row, not the end of the batch
        row["status"] = "error"
        row["error"], row["error_type"] = _one_line(exc)
    row["elapsed_s"] = round(time.perf_counter() - t0, 4)
    return row


# ---- executors -------------------------------------------------------------------------------
Job = tuple[Task, str]  # task, absolute report folder


def _run_serial(jobs: list[Job], options, force, done: Callable[[Job, Row], None]) -> None:
    for job in jobs:
        t, rep = job
        done(job, analyze_one(str(t.path.absolute()), str(t.design.absolute()), rep, options, force))


_PRELOAD = ["numpy", "scipy.integrate", "pandas", "srbfdp.pipeline", "srbfdp.diagnose.analysis",
            "srbfdp.report.writer", "srbfdp.io.firing", "srbfdp.io.design"]


def _mp_context():
    import multiprocessing as mp

    # Not fork: the parent has threads (rich's refresh); forkserver starts workers from a clean
    # process that has the numerical stack imported once.
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return mp.get_context("spawn")


def _run_local(jobs: list[Job], options, force, n_procs: int, done) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=n_procs, mp_context=_mp_context())
    try:
        futs = {
            pool.submit(analyze_one, str(t.path.absolute()), str(t.design.absolute()), rep, options, force): (t, rep)
            for t, rep in jobs
        }
        for fut in as_completed(futs):
            job = futs[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker process died (killed, out of memory)
                row = _error_row(job, exc)
            done(job, row)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _error_row(job: Job, exc: BaseException) -> Row:
    t, rep = job
    row = _empty_row(str(t.path), str(t.design) if t.design else None, None)
    row["status"] = "error"
    msg, kind = _one_line(exc)
    row["error"], row["error_type"] = f"{t.path}: the worker failed: {msg}", kind
    return row


def _dask():
    try:
        import distributed  # noqa: F401  (the dask.distributed package)
    except ImportError:
        raise OptionError(
            "the dask executor needs dask.distributed: pip install 'srbfdp[dask]'", field="--executor"
        ) from None
    return distributed


def _run_dask(jobs: list[Job], options, force, n_procs: int, scheduler: str | None, done) -> None:
    distributed = _dask()
    cluster = None
    try:
        if scheduler:
            try:
                client = distributed.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise OptionError(f"cannot reach the dask scheduler {scheduler!r}: {exc}", field="--scheduler") from None
        else:
            cluster = distributed.LocalCluster(
                n_workers=n_procs, threads_per_worker=1, processes=True, dashboard_address=None,
            )
            client = distributed.Client(cluster)
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    futs = {}
    try:
        for t, rep in jobs:
            f = client.submit(
                analyze_one, str(t.path.absolute()), str(t.design.absolute()), rep, options, force,
                pure=False, key=f"srbfdp-batch-{t.name}-{os.urandom(4).hex()}",
            )
            futs[f] = (t, rep)
        for fut in distributed.as_completed(list(futs)):
            job = futs[fut]
            try:
                row = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection ...
                row = _error_row(job, exc)
            done(job, row)
    except BaseException:
        client.cancel(list(futs))
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---- the batch -------------------------------------------------------------------------------
@dataclass
class BatchRun:
    """What :func:`run_batch` did: one row per firing (in path order) and where it wrote."""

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
    method: str = "dynamic",
    calibrate_until: float | None = None,
    reader: Any = None,
    on_start: Callable[[list[Task]], None] | None = None,
    on_row: Callable[[Row], None] | None = None,
) -> BatchRun:
    """Analyse every firing under ``root``; write the reports and ``batch_summary.csv``/``.json``.

    Parameters
    ----------
    root : path
        The batch folder, searched recursively (:func:`discover`).
    out : path
        Output folder: one report folder per firing (:func:`report_names`) and the two summaries.
    jobs : int, optional
        Worker processes (default: the cores). ``1`` with the local executor runs in this process.
    executor : str
        ``local`` (a process pool) or ``dask`` (dask.distributed; a LocalCluster of ``jobs``
        workers unless ``scheduler`` is given). ``scheduler`` implies ``dask``.
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``); its workers must see the
        same paths (a shared file system) and have srbfdp installed.
    force : bool
        Analyse again even when a firing's inputs did not change.
    method, calibrate_until, reader
        As for :func:`srbfdp.pipeline.analyze`; the same for every firing.
    on_start, on_row : callable, optional
        Called with the task list before the work, and with each row as it completes.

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
    if method not in ("dynamic", "quasi-steady"):
        raise OptionError(f"unknown method {method!r}; use dynamic or quasi-steady", field="--method")
    if executor == "dask":
        _dask()  # fail before any work when the extra is missing
    root, out = Path(root), Path(out)
    options = {
        "method": method,
        "calibrate_until": calibrate_until,
        "reader": reader.as_dict() if hasattr(reader, "as_dict") else dict(reader or {}),
    }
    tasks = discover(root, out)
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
            row = _empty_row(t.rel, None, None)
            row.update(status="error", error=t.design_error, error_type="DesignError", elapsed_s=0.0)
            done((t, ""), row)
        else:
            runnable.append((t, str((out / t.name).absolute())))
    if runnable:
        out.mkdir(parents=True, exist_ok=True)
        if executor == "dask":
            _run_dask(runnable, options, force, n_procs, scheduler, done)
        elif n_procs == 1 or len(runnable) == 1:
            _run_serial(runnable, options, force, done)
        else:
            _run_local(runnable, options, force, min(n_procs, len(runnable)), done)
    run = BatchRun(
        root=root, out=out, rows=[rows[t.rel] for t in tasks],
        summary_csv=out / "batch_summary.csv", summary_json=out / "batch_summary.json",
        elapsed_s=time.perf_counter() - t0, executor=executor, jobs=n_procs, options=options,
    )
    write_summary(run)
    return run


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_summary(run: BatchRun) -> tuple[Path, Path]:
    """Write ``batch_summary.csv`` (one row per firing, :data:`COLUMNS`) and ``batch_summary.json``.

    Empty CSV cells are missing values; the JSON holds the same rows under ``"rows"`` with the
    run's options, counts and versions.
    """
    from .report.summary import json_safe

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in run.rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    _atomic_write(run.summary_csv, buf.getvalue())
    doc = {
        "schema": SCHEMA,
        "root": run.root.as_posix(),
        "out": run.out.as_posix(),
        "srbfdp": __version__,
        "executor": run.executor,
        "jobs": run.jobs,
        "options": run.options,
        "elapsed_s": round(run.elapsed_s, 3),
        "counts": run.counts(),
        "columns": list(COLUMNS),
        "rows": [{k: r.get(k) for k in COLUMNS} for r in run.rows],
    }
    _atomic_write(run.summary_json, json.dumps(json_safe(doc), indent=2, allow_nan=False) + "\n")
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


# ---- display (for the CLI) -------------------------------------------------------------------
_STYLE = {"ok": "green", "skipped": "cyan", "error": "bold red"}


def _esc(text: Any) -> str:
    from rich.markup import escape

    return escape(str(text))


def _verdict(r: Row) -> str:
    if r.get("status") == "error":
        return "-"
    if r.get("breach_detected"):
        return "BREACH" + (f" at {r['onset_s']:.3f} s" if r.get("onset_s") is not None else "")
    return "no breach"


def render_table(run: BatchRun, max_rows: int = 200):
    """A rich Table of the rows (breaches and errors first when there are more than ``max_rows``)."""
    from rich.table import Table

    c = run.counts()
    rows = run.rows
    hidden = 0
    if len(rows) > max_rows:
        keyed = sorted(rows, key=lambda r: (r["status"] != "error", not r.get("breach_detected")))
        rows, hidden = keyed[:max_rows], len(rows) - max_rows
    t = Table(
        title=_esc(f"srbfdp batch: {run.root} ({len(run.rows)} firings)"),
        caption=(
            f"{c['ok']} analysed, {c['skipped']} unchanged, {c['error']} failed, {c['breach']} with a breach; "
            f"{run.elapsed_s:.1f} s; summary {_esc(run.summary_csv)}" + (f"; {hidden} rows not shown" if hidden else "")
        ),
    )
    t.add_column("firing", overflow="fold", ratio=2)
    t.add_column("status", no_wrap=True)
    t.add_column("verdict", ratio=1)
    t.add_column("max hole [mm^2]", justify="right")
    t.add_column("fault mode (site)", overflow="fold", ratio=1)
    t.add_column("report / error", overflow="fold", ratio=3)
    for r in rows:
        area = r.get("max_hole_area_m2")
        mode = (r.get("fault_mode") or "-") + (f" ({r['site']})" if r.get("site") else "")
        t.add_row(
            _esc(r["path"]), f"[{_STYLE.get(r['status'], '')}]{r['status']}[/]", _verdict(r),
            "-" if area is None else f"{area * 1e6:.1f}", _esc(mode),
            _esc(_short_error(r) if r["status"] == "error" else (r.get("report") or "")),
        )
    return t


def _short_error(r: Row) -> str:
    """The error without the firing's own path in front (the table shows it already)."""
    err = r.get("error") or ""
    head, sep, tail = err.partition(": ")
    if sep and head.replace("\\", "/").endswith(str(r.get("path"))):
        return tail
    return err


class BatchProgress:
    """A rich progress bar on stderr with one status line per finished firing.

    Use as a context manager; pass :meth:`start` and :meth:`row` to :func:`run_batch`.
    """

    def __init__(self, console=None):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.console = console or Console(stderr=True, highlight=False)
        self.progress = Progress(
            TextColumn("analysing"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
            TextColumn("{task.description}"), console=self.console,
        )
        self.task = None

    def __enter__(self):
        self.progress.__enter__()
        return self

    def __exit__(self, *exc):
        return self.progress.__exit__(*exc)

    def start(self, tasks: list[Task]) -> None:
        self.task = self.progress.add_task("", total=len(tasks))

    def row(self, r: Row) -> None:
        st = r["status"]
        detail = _short_error(r) if st == "error" else _verdict(r)
        self.progress.console.print(
            f"[{_STYLE.get(st, '')}]{st:>7}[/] {_esc(r['path'])}: {_esc(detail)} ({r.get('elapsed_s') or 0:.1f} s)",
            markup=True, highlight=False,
        )
        if self.task is not None:
            self.progress.update(self.task, advance=1, description=r["path"])
