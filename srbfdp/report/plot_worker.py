"""Draw the figures of ``analyze`` in a second process, beside the reading and the analysis.

Drawing the four figures of a report is about half of an ``analyze`` run on a fast-sampled
firing: importing matplotlib (0.6 s), its first font and the Agg rendering (0.2 s a figure),
all Python-bound. A worker process started before the firing is read imports matplotlib and
loads its font on the second core while the first reads and analyses; it then gets the
:class:`~srbfdp.results.AnalysisResult` (already on the analysis grid, a few MB pickled) and
returns the PNG bytes, while the parent builds the tables and the summary.

The worker draws with the same functions as the parent would (:func:`.plots.analysis_figures`),
so the images are the same either way. Whatever goes wrong with the worker (it could not start,
died, was killed, raised), the parent draws the figures itself: the report is never worse off
for the worker, only slower. A single-core machine, ``srbfdp batch`` (already one process per
firing) and library calls draw in-process.
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..results import AnalysisResult

__all__ = ["PlotWorker", "draw_in_process", "worth_a_worker", "main"]


def draw_in_process(result: "AnalysisResult") -> dict[str, bytes]:
    """The figures of ``analyze`` as PNG bytes, drawn here (imports matplotlib). The figures are on
    their own Agg canvases, not pyplot's: nothing to close."""
    from .plots import analysis_figures, figure_png

    return {name: figure_png(fig) for name, fig in analysis_figures(result).items()}


def worth_a_worker() -> bool:
    """A second process pays off only with a second core to run it on."""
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
    """The worker (``python -m srbfdp.report.plot_worker``): warm up, then draw each result read
    from stdin (pickled) and write back ``("ok", pngs)`` or ``("error", text)``, until stdin ends.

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
            result = pickle.load(requests)
        except (EOFError, OSError):  # the parent is done (or gone)
            return
        try:
            answer = ("ok", draw_in_process(result))
        except Exception as exc:  # the parent draws again and reports the error itself
            answer = ("error", f"{type(exc).__name__}: {exc}")
        try:
            pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
        except OSError:
            return


class PlotWorker:
    """A process that draws the figures of one ``analyze`` run.

    Use as a context manager around the run: starting costs the parent a few milliseconds,
    ``draw`` sends the result and returns a callable that waits for the PNGs, ``close`` ends the
    worker whatever state it is in (also when reading the firing failed and nothing is drawn).

    A plain child process (``python -m srbfdp.report.plot_worker``) talking pickles over its
    stdin and stdout, not :mod:`multiprocessing`: a spawned multiprocessing child imports the
    parent's ``__main__`` again, which would run a caller's unguarded script a second time.
    """

    def __init__(self) -> None:
        self._proc = None
        self.used = False  # True once the worker, not the parent, drew the figures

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

    def draw(self, result: "AnalysisResult") -> Callable[[], dict[str, bytes]]:
        """Start drawing the figures of ``result``; the callable returned waits for their PNG bytes,
        keyed by file name under ``plots/`` (drawn here if the worker failed)."""
        proc = self._proc
        sent = False
        if proc is not None:
            try:
                pickle.dump(result, proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
                proc.stdin.flush()
                sent = True
            except (OSError, ValueError, TypeError, AttributeError, pickle.PicklingError):  # gone, or no pickle
                self.close()

        def wait() -> dict[str, bytes]:
            if sent and self._proc is not None:
                try:
                    status, payload = pickle.load(self._proc.stdout)
                except (EOFError, OSError, pickle.UnpicklingError, ValueError):  # died or was killed
                    status, payload = "error", None
                if status == "ok":
                    self.used = True
                    return payload
                self.close()
            return draw_in_process(result)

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
