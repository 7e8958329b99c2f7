"""Display of a batch for the CLI: a rich table of the rows and a progress bar with a line per firing."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .firing import Row

if TYPE_CHECKING:
    from .run import BatchRun
    from .discover import Task

__all__ = ["render_table", "summary_line", "BatchProgress"]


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
            f"{c['breach']} with a breach; {run.elapsed_s:.1f} s; summary {_esc(run.summary_csv)}"
            + (f"; {hidden} rows not shown" if hidden else "")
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


def summary_line(run: BatchRun) -> str:
    """The last line of the CLI's output: ``12 firings: 10 ok, 1 skipped, 1 failed`` (plain text)."""
    c = run.counts()
    n = len(run.rows)
    return f"{n} firing{'' if n == 1 else 's'}: {c['ok']} ok, {c['skipped']} skipped, {c['error']} failed"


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
