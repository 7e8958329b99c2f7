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
priority. A second worker started only once the first is warm (two figures each) cut the wait
for the figures from 1.1 s to 0.75 s but slowed the analysis it overlapped by 0.3 s: the same
wall time (8 alternated runs each), so not kept.

The worker draws with the same functions as the main process would
(:func:`.plots.analysis_figures`), so the images are the same bytes either way. Whatever goes
wrong with the worker (it could not start, died, was killed, raised), the figures are drawn in
the main process: the report is never worse off for the worker, only slower. A single-core
machine, ``srbfdp batch`` (already one process per firing) and library calls draw in-process.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..results import AnalysisResult

__all__ = ["PlotWorker", "draw_in_process"]


def draw_in_process(result: AnalysisResult, names: Sequence[str] | None = None) -> dict[str, bytes]:
    """The figures of ``analyze`` (those of ``names``) as PNG bytes, drawn here (imports
    matplotlib). The figures are on their own Agg canvases, not pyplot's: nothing to close."""
    from .plots import analysis_figures, figure_png

    return {name: figure_png(fig) for name, fig in analysis_figures(result, names).items()}


def _warm_up() -> None:
    """Import matplotlib and load the font of the figures (the first text drawn reads it)."""
    from .plots import new_figure

    fig, (ax,) = new_figure(figsize=(1.0, 1.0))
    ax.set_title("0.5 s")
    fig.canvas.draw()


class PlotWorker:
    """A :class:`~srbfdp.numerics.side_process.SideProcess` that draws the figures of one
    ``analyze`` run: it imports the figure code when started and loads the font with its first
    call, then draws what :meth:`draw` sends. Use as a context manager; ``close`` ends it
    whatever state it is in (also when reading the firing failed and nothing is drawn)."""

    def __init__(self) -> None:
        from ..numerics.side_process import SideProcess

        self._side = SideProcess(preload=("srbfdp.report.plots",))
        self._warm = None
        self.used = False  # True once the worker, not the main process, drew the figures

    def __enter__(self) -> PlotWorker:
        self._side.__enter__()
        self._warm = self._side.submit(_warm_up)
        return self

    def draw(self, result: AnalysisResult, names: Sequence[str] | None = None) -> Callable[[], dict[str, bytes]]:
        """Start drawing the figures of ``result`` (those of ``names``); the callable returned waits
        for their PNG bytes, keyed by file name under ``plots/`` (drawn here if the worker failed)."""
        pending = self._side.submit(draw_in_process, result, names)

        def wait() -> dict[str, bytes]:
            if self._warm is not None:  # its answer comes first
                self._warm()
                self._warm = None
            pngs = pending()
            if pngs is None:
                return draw_in_process(result, names)
            self.used = True
            return pngs

        return wait

    def close(self) -> None:
        self._side.close()

    def __exit__(self, *exc: Any) -> None:
        self.close()


