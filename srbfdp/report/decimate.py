"""Thin a long series before it reaches matplotlib (1.2 M points never should).

Uses tsdownsample's MinMaxLTTB (min-max preselection, then largest-triangle-three-buckets),
which keeps the visual shape of a trace; falls back to a plain stride when the package is
missing. The global minimum and maximum are always kept.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["decimate_for_plot", "decimate_indices", "decimate_many"]


def _stride_indices(n: int, n_out: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, n_out).round().astype(np.int64))


def _lttb_indices(x: np.ndarray, y: np.ndarray, n_out: int) -> np.ndarray:
    try:
        from tsdownsample import MinMaxLTTBDownsampler
    except ImportError:  # pragma: no cover - depends on the environment
        return _stride_indices(y.size, n_out)
    try:
        idx = MinMaxLTTBDownsampler().downsample(x, y, n_out=n_out)
    except (ValueError, TypeError):  # dtype or size the Rust side does not take
        return _stride_indices(y.size, n_out)
    return np.asarray(idx, dtype=np.int64)


def decimate_indices(x: np.ndarray | None, y: np.ndarray, n_out: int = 4000) -> np.ndarray:
    """Indices into ``y`` of at most ``n_out`` points that keep the shape of the trace.

    Non-finite samples are never selected; the global minimum and maximum of the finite
    samples always are. ``x`` (strictly increasing) may be None for an evenly sampled ``y``.
    """
    y = np.asarray(y, dtype=np.float64)
    if x is not None:
        x = np.asarray(x, dtype=np.float64)
        if x.shape != y.shape:
            raise ValueError(f"x and y differ in shape: {x.shape} vs {y.shape}")
    if n_out < 3:
        raise ValueError(f"n_out must be at least 3, got {n_out}")
    finite = np.isfinite(y) if x is None else np.isfinite(y) & np.isfinite(x)
    keep = np.flatnonzero(finite)
    n = keep.size
    if n <= n_out:
        return keep
    yf = y[keep]
    xf = None if x is None else x[keep]
    if xf is None:
        local = _lttb_indices(np.arange(n, dtype=np.float64), yf, n_out - 2)
    else:
        local = _lttb_indices(xf, yf, n_out - 2)
    local = np.union1d(local, [int(np.argmin(yf)), int(np.argmax(yf))])
    return keep[local]


def decimate_for_plot(x, y, n_out: int = 4000):
    """Thin ``(x, y)`` to at most ``n_out`` points for plotting.

    Parameters
    ----------
    x : array_like or None
        Abscissa, strictly increasing (time [s]). With None the indices are returned as x.
    y : array_like
        Ordinate, any unit; NaN and inf samples are dropped.
    n_out : int
        Largest number of points returned.

    Returns
    -------
    (x_out, y_out) : tuple of ndarray
        ``x_out`` is ``x`` at the kept points (or the kept indices when ``x`` is None).
    """
    y = np.asarray(y)
    idx = decimate_indices(x, y, n_out)
    x_out = idx if x is None else np.asarray(x)[idx]
    return x_out, y[idx]


def decimate_many(x: np.ndarray, ys: Sequence[np.ndarray], n_out: int = 4000) -> np.ndarray:
    """Common indices for several series on one ``x`` (for bands): at most ``n_out`` in all.

    Each series gets an equal share of the budget; the union keeps every series' extremes.
    """
    ys = [np.asarray(v, dtype=np.float64) for v in ys if v is not None]
    if not ys:
        return np.arange(0)
    share = max(3, n_out // len(ys))
    parts = [decimate_indices(x, v, share) for v in ys]
    return np.unique(np.concatenate(parts))
