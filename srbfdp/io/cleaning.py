"""Repairs of a firing's samples that can be made honestly, and refusals of the rest.

Time: exact duplicate rows are dropped; a repeated time stamp with other values, a missing time
or time going backwards is an error; epoch time stamps (over ``EPOCH_MIN_S`` from zero) are counted
from the first sample when their unit is known, and an error asking for it when not. Channels: runs of at most ``MAX_GAP_SAMPLES`` missing
values (and at most ``MAX_GAP_FRACTION`` of all samples) are bridged linearly and flagged;
isolated spikes are found by a Hampel filter and replaced only on request. Every repair is a
line in ``notes``.
"""

from __future__ import annotations

import numpy as np

from ..errors import FiringFileError
from .tables import Columns, numeric_column, RawTable, to_si_values

MAX_GAP_SAMPLES = 5  # longest run of NaN samples bridged by interpolation
MAX_GAP_FRACTION = 0.01  # most NaN samples bridged in total, as a fraction of all samples
HAMPEL_WINDOW = 7  # samples, centred
HAMPEL_K = 3.0  # threshold in local robust standard deviations (1.4826 MAD over the window)
HAMPEL_K_GLOBAL = 6.0  # ... and never below this many global noise standard deviations
HAMPEL_FLOOR = 0.01  # never call a deviation below 1 % of the robust range a spike
HAMPEL_MAX_RUN = 1  # a spike is a single outlier; longer runs (holds, real peaks) are kept


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start indices and lengths of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    return starts, np.flatnonzero(d == -1) - starts


#: A time that starts later than this after its clock's zero is an epoch stamp [s]: 1e8 s is
#: 3.2 years, longer than any logger runs from its own zero; Unix epoch seconds are ~1.7e9 now,
#: epoch milliseconds ~1.7e12.
EPOCH_MIN_S = 1.0e8
#: (lowest value, unit) of epoch clocks written as plain numbers, for the hint: 1e9 s is the year
#: 2001, and the same instant in ms, us and ns
_EPOCH_SCALES = ((1e18, "ns"), (1e15, "us"), (1e12, "ms"), (1e9, "s"))


def _from_epoch(table: RawTable, col: str, raw: np.ndarray, unit: str | None, notes: list[str]) -> np.ndarray:
    """Epoch time stamps counted from the first sample (unit known), else an error asking for the unit."""
    from ..units import conversion

    fin = np.isfinite(raw)
    k = int(np.argmax(fin))  # the first finite stamp (not the indices of all of them)
    if not fin[k]:
        return raw
    del fin
    first = float(raw[k])
    scale = conversion(unit, "time")[0] if unit else 1.0
    if not abs(first) * scale > EPOCH_MIN_S:
        return raw
    if unit is None:
        guess = next((u for lo, u in _EPOCH_SCALES if abs(first) >= lo), None)
        looks = (f"they look like epoch time stamps in {'seconds' if guess == 's' else guess} since 1970 "
                 f"(by their size); give --time-unit {guess}" if guess else
                 "they look like epoch or clock-count time stamps; give their unit with --time-unit (s, ms, us)")
        raise FiringFileError(
            f"the time column has no unit in its header and starts at {first:.10g}, over "
            f"{EPOCH_MIN_S:.0e} s (3 years) from its zero: {looks}; times are then counted from the first sample",
            source=table.source,
            field=col,
        )
    notes.append(
        f"time: column {col!r} holds epoch time stamps ({first:.10g} {unit} at the first sample); "
        "counted from the first sample"
    )
    # subtract in the column's own unit, before scaling, so no digits of the step are lost
    return raw - first


#: samples per block of the passes over the time steps [-]: no full-length array of the steps
TIME_BLOCK = 1 << 20


def _time_steps(t: np.ndarray) -> tuple[np.ndarray, int | None]:
    """(indices ``i`` with ``t[i] == t[i-1]``, the first ``i`` with ``t[i+1] < t[i]`` or None), the
    steps ``dt = t[i+1] - t[i]`` taken block by block."""
    same, back = [], None
    for a in range(0, t.size - 1, TIME_BLOCK):
        b = min(a + TIME_BLOCK, t.size - 1)
        d = np.subtract(t[a + 1:b + 1], t[a:b])
        same.append(np.flatnonzero(d == 0) + (a + 1))
        if back is None:
            neg = np.flatnonzero(d < 0)
            if neg.size:
                back = int(neg[0]) + a
    return (np.concatenate(same) if same else np.zeros(0, np.intp)), back


def _duplicate_rows(table: RawTable, same: np.ndarray) -> np.ndarray:
    """Whether row ``same[k]`` equals the row before it in every column (NaN equal to NaN)."""
    data = table.data
    if isinstance(data, Columns):
        equal = np.ones(same.size, bool)
        for c in data.columns:
            col = data[c]
            cur, prev = col[same], col[same - 1]
            eq = cur == prev
            if col.dtype.kind == "f":
                eq |= np.isnan(cur) & np.isnan(prev)
            equal &= eq
        return equal
    cur = data.iloc[same].reset_index(drop=True)
    prev = data.iloc[same - 1].reset_index(drop=True)
    equal = (cur == prev) | (cur.isna() & prev.isna())
    return equal.all(axis=1).to_numpy()


def clean_time(table: RawTable, col: str, unit: str | None, notes: list[str]):
    """Time [s] with exact duplicate rows dropped; returns (time, kept row indices or None for
    all of them, unit)."""
    raw, kind = numeric_column(table, col, time=True)
    if kind:
        notes.append(f"time: column {col!r} is a {kind}")
        unit = "s"
    else:
        raw = _from_epoch(table, col, raw, unit, notes)
    t = to_si_values(raw, unit, "time")
    del raw
    fin = np.isfinite(t)
    if not fin.all():
        bad = ~fin
        i = int(np.flatnonzero(bad)[0])
        raise FiringFileError(
            f"time is missing or not finite at {table.where(i)} ({int(bad.sum())} such rows); "
            "every row needs a time stamp",
            source=table.source,
            field=col,
        )
    del fin
    rows = None  # all rows, in order
    same, back = _time_steps(t)
    if same.size:
        dup = _duplicate_rows(table, same)
        if not dup.all():
            i = int(same[~dup][0])
            raise FiringFileError(
                f"repeated time stamp {float(t[i])!r} at {table.where(i)} with different values than "
                "the row before; each time stamp must appear once",
                source=table.source,
                field=col,
            )
    if back is not None:  # dropping a repeated stamp changes no backward step: the first one is here
        raise FiringFileError(
            f"time goes backwards at {table.where(back + 1)} ({float(t[back])!r} -> {float(t[back + 1])!r} s); "
            "rows must be in time order (sort the file, or check for concatenated runs)",
            source=table.source,
            field=col,
        )
    if same.size:
        keep = np.ones(t.size, bool)
        keep[same] = False
        t, rows = t[keep], np.flatnonzero(keep)
        notes.append(f"dropped {same.size} exact duplicate row(s) (same time stamp, same values)")
    return t, rows, unit


def clean_channel(table, col, values, t, rows, role, notes):
    """Bridge short NaN gaps; returns (values, flags). ``values`` itself is never changed.
    ``rows``: the row indices kept (:func:`clean_time`), None for all of them."""
    # all rows: no gathered copy (an array of the caller's is copied below before it is written)
    x = values if rows is None else values[rows]
    inf = np.isinf(x)
    if inf.any():
        x = np.where(inf, np.nan, x)
        notes.append(f"{role}: {int(inf.sum())} infinite value(s) in {col!r} treated as missing")
    miss = np.isnan(x)
    flags = np.zeros(x.size, bool)
    if not miss.any():
        return x, flags
    if miss.all():
        raise FiringFileError(
            f"the {role} column has no numbers (all {x.size} cells empty or NaN); pick another "
            f"column with --{role}-col or fix the file",
            source=table.source,
            field=col,
        )
    starts, lengths = _runs(miss)
    n_miss = int(miss.sum())
    if lengths.max() > MAX_GAP_SAMPLES or n_miss > MAX_GAP_FRACTION * x.size:
        k = int(np.argmax(lengths))
        i = int(starts[k]) if rows is None else int(rows[starts[k]])
        raise FiringFileError(
            f"{n_miss} missing {role} values; the longest gap is {int(lengths[k])} samples from "
            f"{table.where(i)} (t = {t[starts[k]]:.6g} s); only gaps of <= {MAX_GAP_SAMPLES} "
            f"samples and <= {MAX_GAP_FRACTION:.0%} of all samples are bridged; fill or cut the gap",
            source=table.source,
            field=col,
        )
    if x is values:
        x = x.copy()
    x[miss] = np.interp(t[miss], t[~miss], x[~miss])
    flags |= miss
    notes.append(
        f"{role}: bridged {n_miss} missing value(s) in {len(lengths)} gap(s) by linear "
        "interpolation (flagged)"
    )
    return x, flags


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
    from scipy import ndimage  # here, not at import: only for what the network does not take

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
        starts, lengths = _runs(out)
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


def find_spikes(x, flags, role, col, despike, notes, found=None):
    """``found``: :func:`hampel_spikes` of ``x`` when the caller has it already (not computed twice)."""
    spikes, med = hampel_spikes(x, median=despike) if found is None else found
    n = int(spikes.sum())
    if n == 0:
        return x, flags
    if despike:
        if med is None:
            med = hampel_spikes(x)[1]
        x = np.where(spikes, med, x)
        notes.append(f"{role}: replaced {n} isolated spike(s) in {col!r} by the rolling median (flagged)")
        return x, flags | spikes
    notes.append(
        f"{role}: {n} isolated spike(s) in {col!r} left as measured (pass --despike to replace them)"
    )
    return x, flags
