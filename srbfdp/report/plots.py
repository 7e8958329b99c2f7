"""Figures of an analysis (matplotlib, Agg canvas, no pyplot state). SI inside; display units here.

Every series is decimated first (:mod:`.decimate`): a 1.2 M-sample firing never reaches
matplotlib whole.
"""

from __future__ import annotations

import io

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..results import AnalysisResult
from ..units import IN2, LBF, MPA, PSI
from .decimate import decimate_for_plot, decimate_many

__all__ = ["analysis_figures", "figure_png", "new_figure", "DPI"]

DPI = 110
N_OUT = 4000
_MPA_TO_PSI = MPA / PSI
_MM2_TO_IN2 = 1e-6 / IN2
_KN_TO_LBF = 1e3 / LBF


def new_figure(nrows: int = 1, figsize=(9.0, 4.8), sharex: bool = False):
    """A Figure on an Agg canvas (independent of any pyplot backend) and its axes."""
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def figure_png(fig: Figure) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def secondary_axis(ax, factor: float, label: str):
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * factor, lambda v: v / factor))
    sec.set_ylabel(label)
    return sec


def _line(ax, t, y, scale: float, **kw):
    if y is None:
        return None
    xs, ys = decimate_for_plot(np.asarray(t, dtype=float), np.asarray(y, dtype=float) * scale, N_OUT)
    if xs.size == 0:
        return None
    return ax.plot(xs, ys, **kw)


def _window(result: AnalysisResult) -> tuple[float, float] | None:
    """(start, end) of the analysis window [s]: the active samples, else ignition to burnout."""
    rec = result.reconstruction
    active = np.asarray(rec.active, dtype=bool)
    t = np.asarray(rec.time, dtype=float)
    if active.shape == t.shape and active.any():
        return float(t[active].min()), float(t[active].max())
    if result.ignition_s is not None and result.burnout_s is not None:
        return float(result.ignition_s), float(result.burnout_s)
    return None


def _active_span(ax, result: AnalysisResult):
    span = _window(result)
    if span is not None:
        ax.axvspan(span[0], span[1], color="tab:green", alpha=0.08, label="analysis window")


def _inside(t: np.ndarray, span: tuple[float, float] | None) -> np.ndarray:
    if span is None:
        return np.ones(t.shape, dtype=bool)
    return (t >= span[0]) & (t <= span[1])


def _finish(ax, title: str, ylabel: str):
    ax.set_title(title)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.35)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="best", fontsize="small")


def pressure_figure(result: AnalysisResult) -> Figure:
    """Measured chamber pressure against the nominal (no-hole) model, MPa with a psi axis.

    The model is drawn full only inside the analysis window, where it is compared with the data;
    outside (ignition transient, tail-off) it is drawn faint.
    """
    fig, (ax,) = new_figure()
    f, rec = result.firing, result.reconstruction
    _active_span(ax, result)
    _line(ax, f.time, f.pressure, 1e-6, color="tab:blue", lw=1.0, label="measured")
    t = np.asarray(rec.time, dtype=float)
    pm = np.asarray(rec.pressure_model, dtype=float)
    span = _window(result)
    inside = _inside(t, span)
    if span is not None:  # before and after the window apart: a NaN gap would be bridged
        for part in (t < span[0], t > span[1]):
            _line(ax, t, np.where(part, pm, np.nan), 1e-6, color="tab:orange", lw=0.8, ls=":", alpha=0.5)
    _line(ax, t, np.where(inside, pm, np.nan), 1e-6, color="tab:orange", lw=1.2, ls="--", label="nominal model")
    _onset(ax, result)
    secondary_axis(ax, _MPA_TO_PSI, "pressure [psi]")
    _finish(ax, f"Chamber pressure: {_name(result)}", "pressure (absolute) [MPa]")
    return fig


def _onset(ax, result: AnalysisResult):
    b = result.breach
    if b.detected and b.onset_s is not None and np.isfinite(b.onset_s):
        ax.axvline(float(b.onset_s), color="tab:red", lw=1.0, ls=":", label=f"breach onset {b.onset_s:.3f} s")


def _name(result: AnalysisResult) -> str:
    from pathlib import PurePath

    return PurePath(result.firing.source).name if result.firing.source else result.motor_name


def hole_area_figure(result: AnalysisResult) -> Figure:
    """Reconstructed hole area with its lo/hi band, mm^2 with an in^2 axis.

    The band is drawn inside the analysis window only (outside it the reconstruction has no
    meaning); after the window the held last value is drawn dashed.
    """
    fig, (ax,) = new_figure()
    rec = result.reconstruction
    t = np.asarray(rec.time, dtype=float)
    _active_span(ax, result)
    span = _window(result)
    inside = _inside(t, span)
    sh = np.asarray(rec.hole_area, float)
    lo = np.where(inside, np.asarray(rec.hole_area_lo, float), np.nan)
    hi = np.where(inside, np.asarray(rec.hole_area_hi, float), np.nan)
    idx = decimate_many(t, [lo, hi], N_OUT)
    if idx.size:
        ax.fill_between(t[idx], lo[idx] * 1e6, hi[idx] * 1e6, color="tab:purple", alpha=0.25, lw=0,
                        label="uncertainty band")
    _line(ax, t, np.where(inside, sh, np.nan), 1e6, color="tab:purple", lw=1.2, label="hole area $s_h$")
    if span is not None:
        after = t >= span[1]
        if after.sum() > 1 and np.isfinite(sh[after]).any():
            _line(ax, t, np.where(after, sh, np.nan), 1e6, color="tab:purple", lw=1.0, ls="--", alpha=0.7,
                  label="held after the window")
    ax.axhline(0.0, color="0.4", lw=0.6)
    _onset(ax, result)
    secondary_axis(ax, _MM2_TO_IN2, "hole area [in$^2$]")
    _finish(ax, f"Case-breach hole area (Algorithm C, {rec.method})", "hole area [mm$^2$]")
    return fig


def thrust_figure(result: AnalysisResult) -> Figure:
    """Measured thrust, nozzle and hole thrust and the load-cell model, kN with an lbf axis."""
    fig, (ax,) = new_figure()
    th = result.thrust
    # measured wide and pale underneath, so the model drawn over it does not hide it
    measured = dict(color="tab:blue", lw=2.6, alpha=0.45, label="measured", zorder=1)
    if th.measured is not None:
        _line(ax, th.time, th.measured, 1e-3, **measured)
    elif result.firing.thrust is not None:
        _line(ax, result.firing.time, result.firing.thrust, 1e-3, **measured)
    _line(ax, th.time, th.nozzle, 1e-3, color="tab:orange", lw=1.1, label="nozzle $F_N$")
    _line(ax, th.time, th.hole, 1e-3, color="tab:red", lw=1.1, label="hole jet $F_h$")
    site = f", site {th.site}" if th.site else ""
    _line(ax, th.time, th.axial_model, 1e-3, color="k", lw=1.0, ls="--", label=f"load-cell model{site}")
    _onset(ax, result)
    secondary_axis(ax, _KN_TO_LBF, "thrust [lbf]")
    _finish(ax, "Thrust decomposition", "thrust [kN]")
    return fig


def residuals_figure(result: AnalysisResult) -> Figure:
    """Pressure residual against the nominal model and effective-throat excess, in % (active window)."""
    fig, (ax1, ax2) = new_figure(2, figsize=(9.0, 6.4), sharex=True)
    rec = result.reconstruction
    t = np.asarray(rec.time, dtype=float)
    active = np.asarray(rec.active, dtype=bool)
    if active.shape != t.shape:
        active = np.ones_like(t, dtype=bool)
    p, pm = np.asarray(rec.pressure, float), np.asarray(rec.pressure_model, float)
    st, set_ = np.asarray(rec.nozzle_throat_area, float), np.asarray(rec.effective_throat_area, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        resid = np.where(active & (pm > 0), (p - pm) / pm * 100.0, np.nan)
        excess = np.where(active & (st > 0), (set_ / st - 1.0) * 100.0, np.nan)
    _line(ax1, t, resid, 1.0, color="tab:blue", lw=0.9, label="(p - p_model) / p_model")
    ax1.axhline(0.0, color="0.4", lw=0.6)
    _onset(ax1, result)
    _finish(ax1, "Pressure residual against the nominal model", "residual [%]")
    ax1.set_xlabel("")
    _line(ax2, t, excess, 1.0, color="tab:purple", lw=0.9, label="s_et / s_t - 1")
    ax2.axhline(0.0, color="0.4", lw=0.6)
    _onset(ax2, result)
    _finish(ax2, "Effective-throat excess over the nozzle throat", "excess [%]")
    return fig


def analysis_figures(result: AnalysisResult) -> dict[str, Figure]:
    """The four figures of ``analyze``, keyed by file name under ``plots/``."""
    return {
        "pressure.png": pressure_figure(result),
        "hole_area.png": hole_area_figure(result),
        "thrust.png": thrust_figure(result),
        "residuals.png": residuals_figure(result),
    }
