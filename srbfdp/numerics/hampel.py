"""The Hampel filter of isolated spikes and the 7-sample rolling median it stands on.

Pure numerics (no I/O): the reader counts (and with ``--despike`` replaces) the spikes of each
channel with it (:mod:`srbfdp.io.cleaning`), and the analysis bridges the ones the reader left
as measured (:func:`srbfdp.diagnose.analysis.bridge_spikes`), so that one glitched sample cannot
read as a change of the flow.
"""

from __future__ import annotations

import numpy as np

HAMPEL_WINDOW = 7  # samples, centred
HAMPEL_K = 3.0  # threshold in local robust standard deviations (1.4826 MAD over the window)
HAMPEL_K_GLOBAL = 6.0  # ... and never below this many global noise standard deviations
HAMPEL_FLOOR = 0.01  # never call a deviation below 1 % of the robust range a spike
HAMPEL_MAX_RUN = 1  # a spike is a single outlier; longer runs (holds, real peaks) are kept


def true_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start indices and lengths of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    return starts, np.flatnonzero(d == -1) - starts


#: samples per block of the rolling medians [-]: a block's shifted views and comparisons stay a
#: few MB whatever the record's length (and a block of 64 k samples is the fastest, measured)
MEDIAN_BLOCK = 1 << 16


def _median7_plan() -> list[tuple[int, int, bool, bool]]:
    """The compare-exchanges of a 7-input sorting network (16 comparators, depth 6; sorts all 2^7
    inputs of 0 and 1, hence any input) that the median, sorted element 3, depends on: ``(i, j,
    keep min, keep max)``. Min and max pick one of their inputs, so the median is one of the
    window's own samples, the same number as any exact median."""
    net = [(0, 6), (2, 3), (4, 5), (0, 2), (1, 4), (3, 6), (0, 1), (2, 5), (3, 4), (1, 2), (4, 6),
           (2, 3), (4, 5), (1, 2), (3, 4), (5, 6)]
    need, plan = {3}, []
    for i, j in reversed(net):
        lo, hi = i in need, j in need
        if lo or hi:
            plan.append((i, j, lo, hi))
            need |= {i, j}
    return plan[::-1]


_MEDIAN7 = _median7_plan()


def _median7(v: np.ndarray, a: int, b: int) -> np.ndarray:
    """Centred 7-sample median of ``v`` at indices ``a..b-1``, ``mode="nearest"`` at the ends of ``v``
    (its end samples repeated), as ``scipy.ndimage.median_filter(v, 7, mode="nearest")[a:b]``. A NaN
    in a window gives NaN (min and max carry it): the caller then takes the scipy filter."""
    h = 3
    if a >= h and b + h <= v.size:
        w, off = v, a - h
    else:  # an end of v: a small padded copy of the block
        lo, hi = max(a - h, 0), min(b + h, v.size)
        w = np.concatenate((np.full(h - (a - lo), v[0]), v[lo:hi], np.full(h - (hi - b), v[-1])))
        off = 0
    k = b - a
    s = [w[off + j:off + j + k] for j in range(7)]
    for i, j, lo, hi in _MEDIAN7:
        si, sj = s[i], s[j]
        if lo:
            s[i] = np.minimum(si, sj)
        if hi:
            s[j] = np.maximum(si, sj)
    return s[3]


def rolling_median(x: np.ndarray) -> np.ndarray:
    """Centred rolling median over ``HAMPEL_WINDOW`` (7) samples, ``mode="nearest"`` at the ends:
    :math:`m_i = \\mathrm{median}(x_{i-3}, \\dots, x_{i+3})` [unit of x], the numbers of
    ``scipy.ndimage.median_filter(x, 7, mode="nearest")`` by a min/max network over blocks of
    ``MEDIAN_BLOCK`` samples (no scipy import; 2-3x faster on a long record). NaN in ``x``: the
    scipy filter."""
    x = np.asarray(x)
    if HAMPEL_WINDOW != 7 or x.dtype.kind != "f" or x.size < 1:
        return _scipy_median(x)
    out = np.empty(x.size, dtype=x.dtype)
    for a in range(0, x.size, MEDIAN_BLOCK):
        b = min(a + MEDIAN_BLOCK, x.size)
        out[a:b] = _median7(x, a, b)
        if _nan_in(out[a:b]):  # NaN inside: exact by scipy instead
            return _scipy_median(x)
    return out


def _nan_in(a: np.ndarray) -> bool:
    """NaN in ``a`` (or both infinities: then the caller takes the exact scipy path too), by one
    sum, no boolean array."""
    with np.errstate(invalid="ignore"):
        return bool(np.isnan(a.sum()))


def _scipy_median(x: np.ndarray) -> np.ndarray:
    # here, not at import: only for what the network does not take
    from scipy import ndimage

    return ndimage.median_filter(x, size=HAMPEL_WINDOW, mode="nearest")


def hampel_spikes(x: np.ndarray, *, median: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Isolated spikes by a Hampel filter.

    A sample is an outlier when :math:`|x_i - m_i| > \\max(k \\cdot 1.4826\\,\\mathrm{MAD}_i,
    k_g \\sigma_n, f \\cdot (x_{99.5} - x_{0.5}))`, with :math:`m_i` the centred rolling median
    over ``HAMPEL_WINDOW`` samples, :math:`\\mathrm{MAD}_i` the rolling median of
    :math:`|x - m|` and :math:`\\sigma_n = 1.4826\\,\\mathrm{median}|\\Delta x| / \\sqrt 2` the
    sample-to-sample noise of the whole record; runs of more than ``HAMPEL_MAX_RUN`` outliers are not spikes (steps and
    ramps are kept: a median preserves them).

    The rolling medians are taken block by block (``MEDIAN_BLOCK`` samples with the window's halo,
    :func:`rolling_median`): no full-length array of them or of the deviations is held unless
    ``median`` asks for the rolling median.

    Parameters
    ----------
    x : ndarray
        Finite samples. [any unit]
    median : bool
        Return the rolling median (the replacement value, for ``--despike``); False: None.

    Returns
    -------
    spikes : ndarray of bool
    median : ndarray or None
        The rolling median, the replacement value. [unit of x]
    """
    if x.size < HAMPEL_WINDOW:
        return np.zeros(x.size, bool), (x.copy() if median else None)
    if HAMPEL_WINDOW != 7 or x.dtype.kind != "f":
        return _hampel_full(x, median)
    floor = _hampel_floor(x)
    n, h = x.size, HAMPEL_WINDOW // 2
    out = np.zeros(n, bool)
    med_all = np.empty(n, dtype=x.dtype) if median else None
    for a in range(0, n, MEDIAN_BLOCK):
        b = min(a + MEDIAN_BLOCK, n)
        a0, b0 = max(a - h, 0), min(b + h, n)  # the deviations' halo: the local MAD's windows
        med = _median7(x, a0, b0)
        if _nan_in(med):  # NaN inside: the scipy filter, whole
            return _hampel_full(x, median)
        if median:
            med_all[a:b] = med[a - a0:b - a0]
        dev = np.subtract(x[a0:b0], med, out=med)
        np.abs(dev, out=dev)
        out[a:b] = _above_local_mad(dev, floor, a - a0, b - a0)
    _drop_long_runs(out)
    return out, med_all


def _hampel_floor(x: np.ndarray) -> float:
    """The Hampel threshold's global floor ``max(k_g sigma_n, f (x_99.5 - x_0.5))`` [unit of x]."""
    lo, hi = np.percentile(x, [0.5, 99.5])
    step = np.diff(x)
    np.abs(step, out=step)
    noise = 1.4826 * np.median(step, overwrite_input=True) / np.sqrt(2.0)
    del step
    return max(HAMPEL_K_GLOBAL * noise, HAMPEL_FLOOR * (hi - lo))


def _hampel_full(x: np.ndarray, median: bool = True):
    """:func:`hampel_spikes` by the scipy filter over the whole record (NaN in ``x``, another window)."""
    floor = _hampel_floor(x)
    med = _scipy_median(x)
    dev = np.subtract(x, med)
    np.abs(dev, out=dev)
    out = _above_local_mad(dev, floor)
    del dev
    _drop_long_runs(out)
    return out, (med if median else None)


def _drop_long_runs(out: np.ndarray) -> None:
    """Clear runs of more than ``HAMPEL_MAX_RUN`` outliers in ``out`` (in place): not spikes."""
    if out.any():
        starts, lengths = true_runs(out)
        for_long = lengths > HAMPEL_MAX_RUN
        if for_long.any():
            long_mask = np.zeros(out.size + 1, np.int32)
            np.add.at(long_mask, starts[for_long], 1)
            np.add.at(long_mask, starts[for_long] + lengths[for_long], -1)
            out &= ~np.cumsum(long_mask[:-1]).astype(bool)


def _above_local_mad(dev: np.ndarray, floor: float, a: int = 0, b: int | None = None) -> np.ndarray:
    """``dev > max(HAMPEL_K 1.4826 MAD_i, floor)`` at ``dev[a:b]``, MAD_i the centred
    ``HAMPEL_WINDOW``-sample median of ``dev`` (``mode="nearest"`` at the ends of ``dev``; a block
    carries the window's halo beyond ``a:b``). The threshold is never below ``floor``, so the local
    MAD is needed only where ``dev`` exceeds it (a few samples): computed there, the same medians as
    the full rolling filter; when many samples do, the full filter is cheaper."""
    b = dev.size if b is None else b
    cand = np.flatnonzero(dev[a:b] > floor) + a
    if cand.size > (b - a) // 16:
        mad = (_median7(dev, a, b) if HAMPEL_WINDOW == 7 and dev.dtype.kind == "f"
               else _scipy_median(dev)[a:b])
        if _nan_in(mad):
            mad = _scipy_median(dev)[a:b]
        return dev[a:b] > np.maximum(HAMPEL_K * 1.4826 * mad, floor)
    half = HAMPEL_WINDOW // 2
    near = np.arange(-half, half + 1)
    windows = dev[np.clip(cand[:, None] + near, 0, dev.size - 1)]
    mad = np.partition(windows, half, axis=1)[:, half]
    out = np.zeros(b - a, bool)
    out[cand - a] = dev[cand] > np.maximum(HAMPEL_K * 1.4826 * mad, floor)
    return out
