"""Draw the figures of ``analyze`` in a worker process, beside the reading and the analysis.

Drawing the four figures of a report is about half of an ``analyze`` run on a fast-sampled
firing: importing matplotlib (0.6 s), its first font and the Agg rendering (0.2 s a figure),
all Python-bound. A worker process started before the firing is read imports matplotlib and
loads its font on the second core while the main process reads and analyses; it then gets the
:class:`~srbfdp.results.AnalysisResult` (already on the analysis grid, a few MB pickled) and
returns the PNG bytes, while the main process builds the tables and the summary. Measured on
the 1.2 M-row benchmark firing (2 cores, whole CLI runs alternated, median of 5): one worker
3.9 s, two workers with two figures each 4.15 s (their start-up takes CPU from the analysis);
a lower priority (``nice 10``) for the worker 3.8 s against 3.7 s without: one worker, same
priority.

The worker draws with the same functions as the main process would
(:func:`.plots.analysis_figures`), so the images are the same bytes either way. Whatever goes
wrong with the worker (it could not start, died, was killed, raised), the figures are drawn in
the main process: the report is never worse off for the worker, only slower. A single-core
machine, ``srbfdp batch`` (already one process per firing) and library calls draw in-process.
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..results import AnalysisResult

__all__ = ["PlotWorker", "draw_in_process", "main", "worth_a_worker"]


def draw_in_process(result: "AnalysisResult", names: Sequence[str] | None = None) -> dict[str, bytes]:
    """The figures of ``analyze`` (those of ``names``) as PNG bytes, drawn here (imports
    matplotlib). The figures are on their own Agg canvases, not pyplot's: nothing to close."""
    from .plots import analysis_figures, figure_png

    return {name: figure_png(fig) for name, fig in analysis_figures(result, names).items()}


def worth_a_worker() -> bool:
    """A worker pays off only with a second core to run it on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        cores = os.cpu_count() or 1
    return cores > 1


def _warm_up() -> None:
    """Import matplotlib and load the font of the figures (the first text drawn reads it)."""
    from .plots import new_figure

    fig, (ax,) = new_figure(figsize=(1.0, 1.0))
    ax.set_title("0.5 s")
    fig.canvas.draw()


def main() -> None:
    """A worker (``python -m srbfdp.report.plot_worker``): warm up, then draw each ``(result,
    names)`` read from stdin (pickled) and write back ``("ok", pngs)`` or ``("error", text)``,
    until stdin ends.

    The answers go to the stdout it was started with; ``sys.stdout`` itself is pointed at stderr, so
    that nothing printed while drawing (a library's warning) can corrupt the stream."""
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent decides
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    sys.stdout = sys.stderr
    requests = sys.stdin.buffer
    try:
        _warm_up()
    except Exception:  # a broken matplotlib fails the drawing below, and the parent reports it
        pass
    while True:
        try:
            result, names = pickle.load(requests)
        except (EOFError, OSError):  # the parent is done (or gone)
            return
        try:
            answer = ("ok", draw_in_process(result, names))
        except Exception as exc:  # the parent draws again and reports the error itself
            answer = ("error", f"{type(exc).__name__}: {exc}")
        try:
            pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
        except OSError:
            return


def _write(pipe, data: bytes) -> None:
    """Write and flush; a worker that died meanwhile shows as an EOF when its answer is read."""
    try:
        pipe.write(data)
        pipe.flush()
    except (OSError, ValueError):
        pass


class PlotWorker:
    """A process that draws the figures of one ``analyze`` run.

    A plain child process (``python -m srbfdp.report.plot_worker``) talking pickles over its
    stdin and stdout, not :mod:`multiprocessing`: a spawned multiprocessing child imports the
    parent's ``__main__`` again, which would run a caller's unguarded script a second time.
    Use as a context manager; ``close`` ends the process whatever state it is in.
    """

    def __init__(self) -> None:
        self._proc = None
        self.used = False  # True once the worker, not the parent, drew its figures

    def __enter__(self) -> "PlotWorker":
        import subprocess
        import sys
        from pathlib import Path

        package_root = str(Path(__file__).resolve().parents[2])  # the worker imports this srbfdp
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "srbfdp.report.plot_worker"], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, env=env, close_fds=True,
            )
        except OSError:  # no worker (no fork/exec here): draw in-process
            self._proc = None
        return self

    def draw(self, result: "AnalysisResult", names: Sequence[str] | None = None) -> Callable[[], dict[str, bytes]]:
        """Start drawing the figures of ``result`` (those of ``names``); the callable returned waits
        for their PNG bytes, keyed by file name under ``plots/`` (drawn here if the worker failed)."""
        import threading

        proc = self._proc
        sending = None
        if proc is not None:
            try:
                data = pickle.dumps((result, names), protocol=pickle.HIGHEST_PROTOCOL)
            except (TypeError, AttributeError, pickle.PicklingError):  # no pickle: draw here
                self.close()
            else:
                # the pipe holds 64 kB and a worker still warming up reads nothing yet: write from a
                # thread (the write releases the GIL) instead of blocking the tables behind it
                sending = threading.Thread(target=_write, args=(proc.stdin, data), daemon=True)
                sending.start()

        def wait() -> dict[str, bytes]:
            if sending is not None:
                sending.join()
            if sending is not None and self._proc is not None:
                try:
                    status, payload = pickle.load(self._proc.stdout)
                except (EOFError, OSError, pickle.UnpicklingError, ValueError):  # died or was killed
                    status, payload = "error", None
                if status == "ok":
                    self.used = True
                    return payload
                self.close()
            return draw_in_process(result, names)

        return wait

    def close(self) -> None:
        proc, self._proc = self._proc, None
        if proc is None:
            return
        for pipe in (proc.stdin, proc.stdout):
            try:
                pipe.close()
            except OSError:
                pass
        # it holds no file and nothing to flush: end it now rather than wait out its
        # interpreter's teardown (half a second with matplotlib loaded)
        proc.kill()
        proc.wait()

    def __exit__(self, *exc: Any) -> None:
        self.close()


if __name__ == "__main__":
    main()
