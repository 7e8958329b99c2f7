"""Figures of an analysis (matplotlib, Agg canvas, no pyplot state). SI inside; display units here.

Display units follow the file: a firing read in psi or lbf is drawn in psi, lbf and in^2 with
the SI scale on the right axis; one read in bar in bar; otherwise MPa, N and mm^2 with the US
customary scale on the right. A hole area is never negative: the band and the held value are
drawn clipped at 0 (the tables keep the signed reconstruction), and the breach threshold
delta * s_t0 of the detector is drawn as a line.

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
from .html import breach_threshold_m2, fmt_sig

__all__ = ["ANALYSIS_FIGURES", "analysis_figures", "figure_png", "new_figure", "display_units", "DPI"]

DPI = 110
N_OUT = 4000


#: fixed margins of the analysis figures [in]: room for the tick labels and y label on the left, the
#: secondary axis's tick labels and label on the right, the title above and the time axis below.
#: Fixed instead of matplotlib's constrained layout, which measures every text of a figure again at
#: each draw (a third of the figures' CPU time for the four figures of ``analyze``)
MARGINS_IN = {"left": 0.85, "right": 0.95, "top": 0.42, "bottom": 0.52}
#: the right margin of a figure without a secondary axis [in]
MARGIN_RIGHT_PLAIN_IN = 0.25
#: vertical space between stacked axes, a fraction of the mean axes height [-]: a title and the
#: tick labels of the axes above fit in it
HSPACE = 0.3


def new_figure(nrows: int = 1, figsize=(9.0, 4.8), sharex: bool = False, margins: dict | None = None):
    """A Figure on an Agg canvas (independent of any pyplot backend) and its axes.

    ``margins`` (left, right, top, bottom [in]) places the axes by fixed margins (see
    ``MARGINS_IN``); without it the figure uses matplotlib's constrained layout."""
    if margins is None:
        fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    else:
        fig = Figure(figsize=figsize, dpi=DPI)
        w, h = figsize
        fig.subplots_adjust(left=margins["left"] / w, right=1.0 - margins["right"] / w,
                            top=1.0 - margins["top"] / h, bottom=margins["bottom"] / h, hspace=HSPACE)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def figure_png(fig: Figure) -> bytes:
    """The figure as PNG bytes. zlib level 1, not 6: the four figures of ``analyze`` encode in
    0.11 s instead of 0.16 s for 12 % more bytes (290 kB in all)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, pil_kwargs={"compress_level": 1})
    return buf.getvalue()


def secondary_axis(ax, factor: float, label: str):
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * factor, lambda v: v / factor))
    sec.set_ylabel(label)
    return sec


def display_units(result: AnalysisResult) -> dict[str, tuple[str, float]]:
    """Display unit and its SI value per quantity, from the units the firing was read in.

    Keys ``pressure``/``pressure2`` (primary and right-axis unit, [Pa] per unit), ``thrust``/
    ``thrust2`` ([N] per unit), ``area``/``area2`` ([m^2] per unit); ``gauge`` is
    ("gauge"|"absolute", offset [Pa] subtracted before display).
    """
    units = {k: str(v).strip().lower() for k, v in (getattr(result.firing, "units", None) or {}).items()}
    p_unit, f_unit = units.get("pressure", ""), units.get("thrust", "")
    us = p_unit.startswith("psi") or f_unit in ("lbf", "lbs", "lb")
    if p_unit.startswith("psi"):
        pressure, pressure2 = ("psi", PSI), ("MPa", MPA)
    elif p_unit.startswith("bar"):
        pressure, pressure2 = ("bar", 1e5), ("psi", PSI)
    else:
        pressure, pressure2 = ("MPa", MPA), ("psi", PSI)
    if f_unit in ("lbf", "lbs", "lb"):
        thrust, thrust2 = ("lbf", LBF), ("N", 1.0)
    elif f_unit == "n":
        thrust, thrust2 = ("N", 1.0), ("lbf", LBF)
    else:  # kN, kgf or unknown: kN reads well from model rockets to large motors
        thrust, thrust2 = ("kN", 1e3), ("lbf", LBF)
    mm2, in2 = ("mm²", 1e-6), ("in²", IN2)  # Unicode, not mathtext: its parser cost 6 % of the figures
    area, area2 = (in2, mm2) if us else (mm2, in2)
    # a gauge file (psig, barg, --pressure-gauge) is read as gauge: draw it so, minus the ambient
    reader = (result.inputs or {}).get("reader")
    gauge = p_unit.endswith("g") or (isinstance(reader, dict) and bool(reader.get("pressure_gauge")))
    ambient = _finite((result.inputs or {}).get("ambient_pressure_Pa"))
    offset = ("gauge", ambient if ambient is not None else 101325.0) if gauge else ("absolute", 0.0)
    return {"pressure": pressure, "pressure2": pressure2, "thrust": thrust, "thrust2": thrust2,
            "area": area, "area2": area2, "gauge": offset}


def _finite(v) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if np.isfinite(f) else None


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
    ax.set_title(title, y=1.0)  # nothing is drawn above the axes: skip the search for room (10-15 % of a draw)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.35)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="best", fontsize="small")


def pressure_figure(result: AnalysisResult) -> Figure:
    """Measured chamber pressure against the nominal (no-hole) model, in the file's unit (psi,
    bar, else MPa) with a second unit on the right; gauge when the file was gauge.

    The model is drawn full only inside the analysis window, where it is compared with the data;
    outside (ignition transient, tail-off) it is drawn faint.
    """
    fig, (ax,) = new_figure(margins=MARGINS_IN)
    f, rec = result.firing, result.reconstruction
    du = display_units(result)
    (unit, per), (unit2, per2), (ref, offset) = du["pressure"], du["pressure2"], du["gauge"]
    _active_span(ax, result)
    _line(ax, f.time, np.asarray(f.pressure, float) - offset, 1.0 / per, color="tab:blue", lw=1.0, label="measured")
    t = np.asarray(rec.time, dtype=float)
    pm = np.asarray(rec.pressure_model, dtype=float) - offset
    span = _window(result)
    inside = _inside(t, span)
    if span is not None:  # before and after the window apart: a NaN gap would be bridged
        for part in (t < span[0], t > span[1]):
            _line(ax, t, np.where(part, pm, np.nan), 1.0 / per, color="tab:orange", lw=0.8, ls=":", alpha=0.5)
    _line(ax, t, np.where(inside, pm, np.nan), 1.0 / per, color="tab:orange", lw=1.2, ls="--", label="nominal model")
    _onset(ax, result)
    secondary_axis(ax, per / per2, f"pressure, {ref} [{unit2}]")
    _finish(ax, f"Chamber pressure: {_name(result)}", f"pressure, {ref} [{unit}]")
    return fig


def _onset(ax, result: AnalysisResult):
    b = result.breach
    if b.detected and b.onset_s is not None and np.isfinite(b.onset_s):
        ax.axvline(float(b.onset_s), color="tab:red", lw=1.0, ls=":", label=f"breach onset {b.onset_s:.3f} s")


def _name(result: AnalysisResult) -> str:
    from pathlib import PurePath

    return PurePath(result.firing.source).name if result.firing.source else result.motor_name


def _threshold_m2(result: AnalysisResult) -> float | None:
    """delta * s_t0 [m^2] of the detector (docs/model.md, CUSUM onset), s_t0 from the inputs or,
    without them, the nozzle throat at the start of the analysis window."""
    rec = result.reconstruction
    st = np.asarray(rec.nozzle_throat_area, float)
    active = np.asarray(rec.active, dtype=bool)
    first = st[active & np.isfinite(st)] if active.shape == st.shape else st[np.isfinite(st)]
    return breach_threshold_m2(result.breach.detector, result.inputs, float(first[0]) if first.size else None)


def hole_area_figure(result: AnalysisResult) -> Figure:
    """Reconstructed hole area s_h = s_et - s_t (docs/model.md, Algorithm C) with its lo/hi band,
    clipped at 0, in mm^2 (in^2 for a psi/lbf file) with the other unit on the right, and the
    detector's breach threshold delta * s_t0 [m^2] as a line.

    A hole area is never negative: a negative raw reading means the flow is below the calibrated
    nominal (no hole), so the line, the band and the held value are drawn as max(., 0); the
    tables keep the signed values. The band is drawn inside the analysis window only (outside it
    the reconstruction has no meaning); after the window the held last value is drawn dashed.
    """
    fig, (ax,) = new_figure(margins=MARGINS_IN)
    rec = result.reconstruction
    du = display_units(result)
    (unit, per), (unit2, per2) = du["area"], du["area2"]
    t = np.asarray(rec.time, dtype=float)
    _active_span(ax, result)
    span = _window(result)
    inside = _inside(t, span)
    raw = np.asarray(rec.hole_area, float)
    sh = np.maximum(raw, 0.0)  # NaN stays NaN
    lo = np.maximum(np.where(inside, np.asarray(rec.hole_area_lo, float), np.nan), 0.0)
    hi = np.maximum(np.where(inside, np.asarray(rec.hole_area_hi, float), np.nan), 0.0)
    idx = decimate_many(t, [lo, hi], N_OUT)
    if idx.size:
        ax.fill_between(t[idx], lo[idx] / per, hi[idx] / per, color="tab:purple", alpha=0.25, lw=0,
                        label="uncertainty band")
    _line(ax, t, np.where(inside, sh, np.nan), 1.0 / per, color="tab:purple", lw=1.2, label="hole area sₕ")
    if span is not None:
        after = t >= span[1]
        if after.sum() > 1 and np.isfinite(sh[after]).any():
            _line(ax, t, np.where(after, sh, np.nan), 1.0 / per, color="tab:purple", lw=1.0, ls="--", alpha=0.7,
                  label="held after the window")
    threshold = _threshold_m2(result)
    if threshold is not None:
        ax.axhline(threshold / per, color="tab:red", lw=1.1, ls="--",
                   label=f"breach threshold {fmt_sig(threshold / per, 3)} {unit}")
    ax.axhline(0.0, color="0.4", lw=0.6)
    _onset(ax, result)
    raw_lo = np.fmin(raw, np.asarray(rec.hole_area_lo, float))[inside]  # the signed line or band, lowest
    if np.any(raw_lo < 0.0):  # say in the legend where clipping hid a reading, and what it means
        ax.plot([], [], " ", label=f"raw below 0 (to {fmt_sig(np.nanmin(raw_lo) / per, 3)} {unit}): flow below\n"
                                   "the calibrated nominal, no hole; drawn as 0")
    top = max(np.nanmax(hi, initial=0.0), np.nanmax(np.where(inside, sh, np.nan), initial=0.0), threshold or 0.0)
    top = top / per if top > 0 else 1.0
    ax.set_ylim(-0.03 * top, 1.15 * top)  # from 0 up, with room for the note above the band
    secondary_axis(ax, per / per2, f"hole area [{unit2}]")
    verdict = f"breach at {result.breach.onset_s:.3f} s" if result.breach.detected and result.breach.onset_s is not None \
        else ("breach" if result.breach.detected else "no breach detected")
    _finish(ax, f"Case-breach hole area (Algorithm C, {rec.method}): {verdict}", f"hole area [{unit}]")
    return fig


def thrust_figure(result: AnalysisResult) -> Figure:
    """Measured thrust, nozzle and hole thrust and the load-cell model, in the file's unit (lbf,
    N, else kN) with a second unit on the right."""
    fig, (ax,) = new_figure(margins=MARGINS_IN)
    du = display_units(result)
    (unit, per), (unit2, per2) = du["thrust"], du["thrust2"]
    th = result.thrust
    # measured wide and pale underneath, so the model drawn over it does not hide it
    measured = dict(color="tab:blue", lw=2.6, alpha=0.45, label="measured", zorder=1)
    if th.measured is not None:
        _line(ax, th.time, th.measured, 1.0 / per, **measured)
    elif result.firing.thrust is not None:
        _line(ax, result.firing.time, result.firing.thrust, 1.0 / per, **measured)
    _line(ax, th.time, th.nozzle, 1.0 / per, color="tab:orange", lw=1.1, label="nozzle $F_N$")
    _line(ax, th.time, th.hole, 1.0 / per, color="tab:red", lw=1.1, label="hole jet $F_h$")
    site = f", site {th.site}" if th.site else ""
    _line(ax, th.time, th.axial_model, 1.0 / per, color="k", lw=1.0, ls="--", label=f"load-cell model{site}")
    _onset(ax, result)
    secondary_axis(ax, per / per2, f"thrust [{unit2}]")
    _finish(ax, "Thrust decomposition", f"thrust [{unit}]")
    return fig


def residuals_figure(result: AnalysisResult) -> Figure:
    """Pressure residual against the nominal model and effective-throat excess, in % (active window)."""
    fig, (ax1, ax2) = new_figure(2, figsize=(9.0, 6.4), sharex=True,
                                 margins={**MARGINS_IN, "right": MARGIN_RIGHT_PLAIN_IN})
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
    threshold = _threshold_m2(result)
    if threshold is not None:  # the breach threshold delta s_t0 seen as an excess of s_t: 100 delta s_t0 / s_t [%]
        with np.errstate(divide="ignore", invalid="ignore"):
            level = np.where(active & (st > 0), threshold / st * 100.0, np.nan)
        _line(ax2, t, level, 1.0, color="tab:red", lw=1.0, ls="--", label="breach threshold")
    ax2.axhline(0.0, color="0.4", lw=0.6)
    _onset(ax2, result)
    _finish(ax2, "Effective-throat excess over the nozzle throat", "excess [%]")
    return fig


#: the figures of ``analyze`` by file name under ``plots/``, in the page's order
ANALYSIS_FIGURES = {
    "pressure.png": pressure_figure,
    "hole_area.png": hole_area_figure,
    "thrust.png": thrust_figure,
    "residuals.png": residuals_figure,
}


def analysis_figures(result: AnalysisResult, names=None) -> dict[str, Figure]:
    """The four figures of ``analyze`` (or those of ``names``), keyed by file name under ``plots/``."""
    return {name: draw(result) for name, draw in ANALYSIS_FIGURES.items() if names is None or name in names}
