"""Figures of ``track`` (the paper's Fig. 3 style) and ``calibrate``. Display units here; SI inside."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .plots import new_figure

__all__ = ["track_figure", "change_pdf_figure"]

_MM2 = 1e6


def _gauss(x, m, s):
    s = max(float(s), 1e-300)
    return np.exp(-0.5 * ((x - m) / s) ** 2) / (s * np.sqrt(2 * np.pi))


def track_figure(result) -> Figure:
    """Tracked s_et with its +-2 sigma band over time, and the noise intensity D."""
    fig, (ax, ax2) = new_figure(2, figsize=(9.0, 6.0), sharex=True)
    t = result.time
    a = result.area * _MM2
    s = result.area_std * _MM2
    ax.fill_between(t, a - 2 * s, a + 2 * s, color="C0", alpha=0.25, lw=0, label="+-2 sigma")
    ax.plot(t, a, color="C0", lw=1.2, label="s_et (window posterior mean)")
    ax.axhline(result.throat_area0 * _MM2, color="0.5", ls=":", lw=1, label="design s_t0")
    for i, tc in enumerate(result.changes):
        ax.axvline(tc, color="C3", ls="--", lw=1, label="change" if i == 0 else None)
        ax2.axvline(tc, color="C3", ls="--", lw=1)
    ax.set_ylabel("effective throat area [mm^2]")
    ax.set_title(f"Tracked effective throat ({result.window:g} s windows)")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    ax2.plot(t, result.noise_intensity, color="C2", lw=1)
    ax2.set_ylabel("noise intensity D [Pa^2/s]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    return fig


def change_pdf_figure(result) -> Figure:
    """Posterior PDFs of s_et before and after each change (Fig. 3 of the paper)."""
    details = result.change_details()
    n = max(len(details), 1)
    fig, axes = new_figure(n, figsize=(7.0, 3.2 * n))
    if not details:
        ax = axes[0]
        k = result.time.size // 2
        m, s = result.area[k] * _MM2, result.area_std[k] * _MM2
        x = np.linspace(m - 5 * s, m + 5 * s, 400)
        ax.plot(x, _gauss(x, m, s), color="C0", label=f"t = {result.time[k]:.2f} s")
        ax.set_title("No abrupt change found: posterior of s_et in the middle window")
        ax.set_xlabel("effective throat area [mm^2]")
        ax.set_ylabel("posterior density [1/mm^2]")
        ax.legend(fontsize=8)
        return fig
    for ax, d in zip(axes, details):
        pairs = [(d.get("before"), "C0", "before"), (d.get("after"), "C3", "after")]
        pts = [(w["area_m2"] * _MM2, w["area_std_m2"] * _MM2) for w, _, _ in pairs if w]
        lo = min(m - 5 * s for m, s in pts)
        hi = max(m + 5 * s for m, s in pts)
        x = np.linspace(lo, hi, 600)
        for w, color, label in pairs:
            if w:
                m, s = w["area_m2"] * _MM2, w["area_std_m2"] * _MM2
                ax.plot(x, _gauss(x, m, s), color=color,
                        label=f"{label}: t = {w['window_centre_s']:.2f} s, {m:.2f} +- {s:.2f} mm^2")
        rel = d.get("relative_change")
        ax.set_title(f"Change at {d['time_s']:.3f} s" + (f" ({rel:+.1%})" if rel is not None else ""))
        ax.set_xlabel("effective throat area [mm^2]")
        ax.set_ylabel("posterior density [1/mm^2]")
        ax.legend(fontsize=8)
    return fig
