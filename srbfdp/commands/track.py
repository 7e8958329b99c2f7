"""``srbfdp track``: window-by-window inference of the effective throat and the noise intensity.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import OptionError
from ..numerics.sampling import uniform_step
from ..report.track import track_summary, track_table
from .common import ReaderOptions, beside_design, check_target, default_report_dir, load_motor, read


@dataclass(frozen=True)
class TrackRun:
    result: object  # srbfdp.inference.track.TrackResult
    summary: dict
    report: Path | None


def run_track(firing_path, *, motor_path=None, out=None, window: float = 0.1, force: bool = False,
              reader: ReaderOptions | None = None, write: bool = True, resample: bool = False) -> TrackRun:
    """``srbfdp track``: read a firing and its design, track s_et and D, write the report folder.

    Parameters
    ----------
    firing_path : path
        The firing (.csv or .parquet).
    motor_path : path, optional
        The design; default the one beside the firing (docs/cli.md, 'Motor design').
    out : path, optional
        Report folder; default ``reports/<stem>-track/``.
    window : float
        Window length. [s]
    resample : bool
        Interpolate an irregularly sampled trace linearly onto its median step first (the
        dynamical inference of Eq. 13-16 needs uniform increments); without it such a trace is
        refused.
    """
    from ..inference.track import check_window, track

    check_window(window)  # before any reading
    out_dir = Path(out) if out is not None else default_report_dir(firing_path, "track")
    mpath = Path(motor_path) if motor_path else beside_design(firing_path)
    if write:
        check_target(out_dir, force, "track", inputs=[firing_path, mpath, (reader or ReaderOptions()).thrust_path])
    motor = load_motor(mpath)
    firing = read(firing_path, reader, motor.ambient_pressure)
    t, p = firing.time, firing.pressure
    inputs = {"firing": str(firing_path), "motor": str(mpath), "reader": (reader or ReaderOptions()).as_dict()}
    h, uniform = uniform_step(t)
    if not uniform:
        if not resample:
            raise OptionError(f"the time steps are not uniform (from {np.diff(t).min():.6g} to {np.diff(t).max():.6g} s); "
                              f"pass --resample to interpolate onto the median step ({h:.6g} s)",
                              source=str(firing_path), field="time")
        t_u = t[0] + h * np.arange(int(np.floor((t[-1] - t[0]) / h)) + 1)
        p = np.interp(t_u, t, p)
        t = t_u
        inputs["resampled"] = f"linear interpolation onto the median step {h:.6g} s ({t.size} samples)"
    result = track(t, p, motor, window=window)
    summary = track_summary(result, str(firing_path), motor, inputs=inputs)
    report = None
    if write:
        from ..report.html import render_html
        from ..report.infer_plots import change_pdf_figure, track_figure
        from ..report.writer import figures_to_png, write_report

        pngs = figures_to_png({"track.png": track_figure(result), "change_posteriors.png": change_pdf_figure(result)})
        table = track_table(result)
        html = render_html(f"srbfdp track: {Path(firing_path).name}", summary, pngs, summary["inputs"],
                           summary["versions"], {"track": table})
        report = write_report(out_dir, summary=summary, tables={"track": table}, figures=pngs, html=html,
                              command="track", force=force)
    return TrackRun(result=result, summary=summary, report=report)
