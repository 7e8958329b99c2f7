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
from .tables import numeric_column, RawTable, to_si_values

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

    ok = np.flatnonzero(np.isfinite(raw))
    if not ok.size:
        return raw
    first = float(raw[ok[0]])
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


def clean_time(table: RawTable, col: str, unit: str | None, notes: list[str]):
    """Time [s] with exact duplicate rows dropped; returns (time, kept row indices, unit)."""
    raw, kind = numeric_column(table, col, time=True)
    if kind:
        notes.append(f"time: column {col!r} is a {kind}")
        unit = "s"
    else:
        raw = _from_epoch(table, col, raw, unit, notes)
    t = to_si_values(raw, unit, "time")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FiringFileError(
            f"time is missing or not finite at {table.where(i)} ({int(bad.sum())} such rows); "
            "every row needs a time stamp",
            source=table.source,
            field=col,
        )
    rows = np.arange(t.size)
    dt = np.diff(t)
    same = np.flatnonzero(dt == 0) + 1
    if same.size:
        frame = table.frame
        cur = frame.iloc[same].reset_index(drop=True)
        prev = frame.iloc[same - 1].reset_index(drop=True)
        equal = (cur == prev) | (cur.isna() & prev.isna())
        dup = equal.all(axis=1).to_numpy()
        if not dup.all():
            i = int(same[~dup][0])
            raise FiringFileError(
                f"repeated time stamp {float(t[i])!r} at {table.where(i)} with different values than "
                "the row before; each time stamp must appear once",
                source=table.source,
                field=col,
            )
        keep = np.ones(t.size, bool)
        keep[same] = False
        t, rows = t[keep], rows[keep]
        notes.append(f"dropped {same.size} exact duplicate row(s) (same time stamp, same values)")
        dt = np.diff(t)
    back = np.flatnonzero(dt < 0)
    if back.size:
        i = int(rows[back[0] + 1])
        raise FiringFileError(
            f"time goes backwards at {table.where(i)} ({float(t[back[0]])!r} -> {float(t[back[0] + 1])!r} s); "
            "rows must be in time order (sort the file, or check for concatenated runs)",
            source=table.source,
            field=col,
        )
    return t, rows, unit


def clean_channel(table, col, values, t, rows, role, notes):
    """Bridge short NaN gaps; returns (values, flags). ``values`` itself is never changed."""
    # rows are increasing row indices, so as many as the values are all of them: no gathered copy
    # (an array of the caller's is copied below before it is written)
    x = values if rows.size == values.size and values.flags.writeable else values[rows]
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
        i = int(rows[starts[k]])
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


def hampel_spikes(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Isolated spikes by a Hampel filter.

    A sample is an outlier when :math:`|x_i - m_i| > \\max(k \\cdot 1.4826\\,\\mathrm{MAD}_i,
    k_g \\sigma_n, f \\cdot (x_{99.5} - x_{0.5}))`, with :math:`m_i` the centred rolling median
    over ``HAMPEL_WINDOW`` samples, :math:`\\mathrm{MAD}_i` the rolling median of
    :math:`|x - m|` and :math:`\\sigma_n = 1.4826\\,\\mathrm{median}|\\Delta x| / \\sqrt 2` the
    sample-to-sample noise of the whole record; runs of more than ``HAMPEL_MAX_RUN`` outliers are not spikes (steps and
    ramps are kept: a median preserves them).

    Parameters
    ----------
    x : ndarray
        Finite samples. [any unit]

    Returns
    -------
    spikes : ndarray of bool
    median : ndarray
        The rolling median, the replacement value. [unit of x]
    """
    if x.size < HAMPEL_WINDOW:
        return np.zeros(x.size, bool), x.copy()
    from scipy import ndimage  # here, not at import: a bad input exits before scipy loads

    # the global scales first: their temporary copies are gone before the rolling median's arrays
    lo, hi = np.percentile(x, [0.5, 99.5])
    step = np.diff(x)
    np.abs(step, out=step)
    noise = 1.4826 * np.median(step, overwrite_input=True) / np.sqrt(2.0)
    del step
    floor = max(HAMPEL_K_GLOBAL * noise, HAMPEL_FLOOR * (hi - lo))
    med = ndimage.median_filter(x, size=HAMPEL_WINDOW, mode="nearest")
    dev = np.subtract(x, med)
    np.abs(dev, out=dev)
    out = _above_local_mad(dev, floor)
    del dev
    if out.any():
        starts, lengths = _runs(out)
        for_long = lengths > HAMPEL_MAX_RUN
        if for_long.any():
            long_mask = np.zeros(x.size + 1, np.int32)
            np.add.at(long_mask, starts[for_long], 1)
            np.add.at(long_mask, starts[for_long] + lengths[for_long], -1)
            out &= ~np.cumsum(long_mask[:-1]).astype(bool)
    return out, med


def _above_local_mad(dev: np.ndarray, floor: float) -> np.ndarray:
    """``dev > max(HAMPEL_K 1.4826 MAD_i, floor)``, MAD_i the centred ``HAMPEL_WINDOW``-sample median
    of ``dev`` (``mode="nearest"``). The threshold is never below ``floor``, so the local MAD is
    needed only where ``dev`` exceeds it (a few samples): computed there, the same medians as the
    full rolling filter; when many samples do, the full filter is cheaper."""
    cand = np.flatnonzero(dev > floor)
    if cand.size > dev.size // 16:
        from scipy import ndimage

        mad = ndimage.median_filter(dev, size=HAMPEL_WINDOW, mode="nearest")
        return dev > np.maximum(HAMPEL_K * 1.4826 * mad, floor)
    half = HAMPEL_WINDOW // 2
    near = np.arange(-half, half + 1)
    windows = dev[np.clip(cand[:, None] + near, 0, dev.size - 1)]
    mad = np.partition(windows, half, axis=1)[:, half]
    out = np.zeros(dev.size, bool)
    out[cand] = dev[cand] > np.maximum(HAMPEL_K * 1.4826 * mad, floor)
    return out


def find_spikes(x, flags, role, col, despike, notes, found=None):
    """``found``: :func:`hampel_spikes` of ``x`` when the caller has it already (not computed twice)."""
    spikes, med = hampel_spikes(x) if found is None else found
    n = int(spikes.sum())
    if n == 0:
        return x, flags
    if despike:
        x = np.where(spikes, med, x)
        notes.append(f"{role}: replaced {n} isolated spike(s) in {col!r} by the rolling median (flagged)")
        return x, flags | spikes
    notes.append(
        f"{role}: {n} isolated spike(s) in {col!r} left as measured (pass --despike to replace them)"
    )
    return x, flags
