"""Figures of a prognosis (``predict``): fan charts after the cut-off against the reconstruction,
and the paper's Fig. 9 (right), the distribution of the predicted hole area at the horizon
for several cut-offs. Agg canvas, no pyplot state; SI inside, display units here.
"""

from __future__ import annotations

import numpy as np

from ..units import IN2, MPA, PSI
from .decimate import decimate_for_plot
from .plots import N_OUT, secondary_axis, new_figure

__all__ = ["fan_chart", "horizon_distribution", "prognosis_figures"]

_MM2_TO_IN2 = 1e-6 / IN2
_MPA_TO_PSI = MPA / PSI


def _band(ax, t, q, scale, color, label):
    ax.fill_between(t, q[0] * scale, q[2] * scale, color=color, alpha=0.25, lw=0, label=f"{label} 5-95 %")
    ax.plot(t, q[1] * scale, color=color, lw=1.4, label=f"{label} median")


def fan_chart(pred, reconstruction=None, firing=None, title: str = ""):
    """Hole area (top) and pressure (bottom) after the cut-off: median and 5-95 % band of the
    posterior predictive, against the Algorithm C reconstruction and the measured pressure.

    ``reconstruction`` is a :class:`srbfdp.results.Reconstruction` (the whole trace when the
    data go on, else the data up to the cut-off); ``firing`` the measured traces.
    """
    fig, (ax1, ax2) = new_figure(2, figsize=(9.0, 7.0), sharex=True)
    fc = pred.forecast
    t0 = pred.fit_window_s[0] if pred.fit_window_s else pred.at_s - 2.0
    if reconstruction is not None:
        t = np.asarray(reconstruction.time, float)
        t_hi = max(pred.to_s, float(fc.time[-1])) + 0.25 * (pred.to_s - pred.at_s)
        sel = (t >= t0) & (t <= t_hi) & np.asarray(reconstruction.active, bool)
        if sel.any():
            xs, ys = decimate_for_plot(t[sel], np.asarray(reconstruction.hole_area, float)[sel] * 1e6, N_OUT)
            ax1.plot(xs, ys, color="0.3", lw=0.9, label="reconstruction (Algorithm C)")
    _band(ax1, fc.time, fc.hole_area, 1e6, "tab:purple", "predicted")
    rd = getattr(pred, "reading", None)
    if rd:  # what the data up to the cut-off read, +-2 sigma
        ax1.errorbar([rd["time_s"]], [rd["hole_area_m2"] * 1e6], yerr=[[2e6 * rd["sigma_m2"]], [2e6 * rd["sigma_m2"]]],
                     fmt="o", color="k", ms=4, capsize=3, label="reading at the cut-off (+-2 sigma)")
    if firing is not None:
        t = np.asarray(firing.time, float)
        sel = (t >= t0) & (t <= max(pred.to_s, fc.time[-1]) + 0.25 * (pred.to_s - pred.at_s))
        xs, ys = decimate_for_plot(t[sel], np.asarray(firing.pressure, float)[sel] * 1e-6, N_OUT)
        ax2.plot(xs, ys, color="0.3", lw=0.7, label="measured")
    _band(ax2, fc.time, fc.pressure, 1e-6, "tab:blue", "predicted")
    for ax in (ax1, ax2):
        ax.axvline(pred.at_s, color="k", lw=1.0, ls="--", label=f"cut-off {pred.at_s:.2f} s")
        ax.axvline(pred.to_s, color="tab:red", lw=0.8, ls=":", label=f"horizon {pred.to_s:.2f} s")
        if pred.onset_s is not None:
            ax.axvline(pred.onset_s, color="tab:orange", lw=0.8, ls=":", label=f"detected onset {pred.onset_s:.2f} s")
        bo = getattr(pred, "burnout", None)
        if bo:
            ax.axvspan(bo["p05"], bo["p95"], color="0.6", alpha=0.25, lw=0,
                       label=f"predicted burnout {bo['p50']:.2f} s (5-95 %)")
        ax.grid(True, alpha=0.35)
        ax.legend(loc="best", fontsize="small")
    ax1.set_ylabel("hole area [mm$^2$]")
    secondary_axis(ax1, _MM2_TO_IN2, "[in$^2$]")
    w = getattr(pred, "weights", {}) or {}
    what = (f"average of {len(w)} models, heaviest {max(w, key=w.get)} ({max(w.values()):.2f})" if len(w) > 1
            else (pred.chosen.label if pred.chosen else pred.kind))
    ax1.set_title(title or f"Prognosis from {pred.at_s:.2f} s ({what})", fontsize="medium")
    ax2.set_ylabel("chamber pressure [MPa]")
    secondary_axis(ax2, _MPA_TO_PSI, "[psi]")
    ax2.set_xlabel("time [s]")
    return fig


def horizon_distribution(preds, truths=None):
    """The paper's Fig. 9 (right): histograms of the predicted hole area at the horizon, one per
    cut-off, with the true (reconstructed) value when known."""
    fig, (ax,) = new_figure()
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray"]
    allv = np.concatenate([np.asarray(p.samples_at_to, float) for p in preds]) * 1e6
    lo, hi = (float(np.min(allv)), float(np.max(allv))) if allv.size else (0.0, 1.0)
    if hi <= lo:
        hi = lo + 1.0
    bins = np.linspace(lo, hi, 60)
    for i, p in enumerate(preds):
        ax.hist(np.asarray(p.samples_at_to, float) * 1e6, bins=bins, density=True, alpha=0.45,
                color=colors[i % len(colors)], label=f"data to {p.at_s:.2f} s")
    shown = set()
    for t in (truths or []):
        if t is not None and np.isfinite(t) and round(t, 12) not in shown:
            ax.axvline(t * 1e6, color="k", lw=1.2, label="reconstructed" if not shown else None)
            shown.add(round(t, 12))
    to = preds[-1].to_s
    ax.set_title(f"Predicted hole area at t = {to:.2f} s (paper Fig. 9, right)")
    ax.set_xlabel("hole area [mm$^2$]")
    ax.set_ylabel("probability density [1/mm$^2$]")
    ax.grid(True, alpha=0.35)
    ax.legend(loc="best", fontsize="small")
    return fig


def prognosis_figures(run) -> dict:
    """The figures of ``predict``, keyed by file name under ``plots/``."""
    full = run.full_analysis
    pred = run.primary
    rec = full.reconstruction if full is not None else (pred.analysis.reconstruction if pred.analysis else None)
    figs = {"prognosis.png": fan_chart(pred, rec, run.firing)}
    truths = [p.evaluation.get("hole_area_truth_m2") if p.evaluation.get("available") else None for p in run.predictions]
    figs["horizon_distribution.png"] = horizon_distribution(run.predictions, truths)
    return figs
