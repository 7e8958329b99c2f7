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
from ..numerics.hampel import hampel_spikes, true_runs
from .tables import Columns, numeric_column, RawTable, to_si_values

MAX_GAP_SAMPLES = 5  # longest run of NaN samples bridged by interpolation
MAX_GAP_FRACTION = 0.01  # most NaN samples bridged in total, as a fraction of all samples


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
    starts, lengths = true_runs(miss)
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
