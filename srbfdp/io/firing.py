"""Firing files in and out: CSV or Parquet with time, chamber pressure and (optionally) thrust.

Everything is converted to SI float64 at this edge (time [s], absolute pressure [Pa],
thrust [N]). The reader repairs only what it can repair honestly (short NaN gaps, exact
duplicate rows, isolated spikes on request), flags the repaired samples and says so in
``Firing.notes``; everything else is a :class:`~srbfdp.errors.FiringFileError` that names the
file, the column and the row. Pre-ignition and post-burnout samples are kept: the analysis
finds ignition and burnout itself.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import ndimage

from ..errors import FiringFileError, OptionError
from ..results import Firing
from ..units import SI_UNITS, conversion
from .columns import GAUGE_UNITS, ROLE_DIMENSION, find_columns, match_columns

__all__ = ["read_firing", "write_firing", "find_columns", "hampel_spikes"]

CSV_SUFFIXES = {".csv", ".txt", ".dat", ".tsv"}
PARQUET_SUFFIXES = {".parquet", ".pq"}

MIN_SAMPLES = 10
MAX_GAP_SAMPLES = 5  # longest run of NaN samples bridged by interpolation
MAX_GAP_FRACTION = 0.01  # most NaN samples bridged in total, as a fraction of all samples
HAMPEL_WINDOW = 7  # samples, centred
HAMPEL_K = 3.0  # threshold in local robust standard deviations (1.4826 MAD over the window)
HAMPEL_K_GLOBAL = 6.0  # ... and never below this many global noise standard deviations
HAMPEL_FLOOR = 0.01  # never call a deviation below 1 % of the robust range a spike
HAMPEL_MAX_RUN = 1  # a spike is a single outlier; longer runs (holds, real peaks) are kept

_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


@dataclass
class _Table:
    frame: pd.DataFrame
    source: str
    first_line: int | None  # file line of the first data row (CSV), None for Parquet

    def where(self, row: int) -> str:
        """Human-readable location of 0-based data row ``row``."""
        if self.first_line is None:
            return f"row {row + 1}"
        return f"data row {row + 1} (line {self.first_line + row} of the file)"


# ----------------------------------------------------------------------------- reading tables


def _kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in PARQUET_SUFFIXES:
        return "parquet"
    if suffix in CSV_SUFFIXES:
        return "csv"
    with open(path, "rb") as fh:
        return "parquet" if fh.read(4) == b"PAR1" else "csv"


def _sniff_csv(path: Path, src: str) -> dict:
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    if not head.strip():
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src)
    if head[:2] in (b"\xff\xfe", b"\xfe\xff"):
        encoding = "utf-16"
        text = head.decode("utf-16", errors="replace")
    else:
        if b"\x00" in head:
            raise FiringFileError(
                "the file holds binary data, not CSV text (is it a Parquet file with a wrong "
                "suffix, or corrupt?)",
                source=src,
            )
        encoding = "utf-8-sig"
        try:
            text = head.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            if exc.start < len(head) - 4:
                encoding = "latin-1"
            text = head.decode(encoding, errors="replace")
    lines = text.splitlines()
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip().startswith("#")):
        skip += 1
    if skip >= len(lines):
        raise FiringFileError(
            "the file holds only comments or blank lines; expected a header line and data rows",
            source=src,
        )
    header = lines[skip]
    sample = [ln for ln in lines[skip + 1 : skip + 50] if ln.strip()]
    counts = {sep: header.count(sep) for sep in ("\t", ";", ",")}
    sep = max(counts, key=lambda s: counts[s])
    if counts[sep] == 0:
        width = len(header.split())
        whitespace = width > 1 and sample and all(len(ln.split()) == width for ln in sample[:20])
        sep = r"\s+" if whitespace else ","
    decimal = "."
    if sep != "," and any(re.search(r"\d,\d", ln) for ln in sample):
        decimal = ","
    return {"sep": sep, "decimal": decimal, "skiprows": skip, "encoding": encoding}


def _read_csv(path: Path, src: str) -> _Table:
    opts = _sniff_csv(path, src)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pd.errors.DtypeWarning)  # mixed columns are checked below
            frame = pd.read_csv(
                path,
                sep=opts["sep"],
                decimal=opts["decimal"],
                skiprows=opts["skiprows"],
                encoding=opts["encoding"],
                encoding_errors="replace",
                engine="c",
                skipinitialspace=True,
            )
    except pd.errors.EmptyDataError:
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src) from None
    except (pd.errors.ParserError, ValueError, UnicodeError, OverflowError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FiringFileError(
            f"cannot read the file as CSV ({msg}); check that every row has the same number "
            f"of fields and that the file is not truncated or binary",
            source=src,
        ) from None
    frame.columns = [str(c).strip() for c in frame.columns]
    return _Table(frame, src, first_line=opts["skiprows"] + 2)


def _read_parquet(path: Path, src: str) -> _Table:
    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ... for broken files
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FiringFileError(
            f"not a readable Parquet file ({msg}); it may be truncated or not Parquet at all",
            source=src,
        ) from None
    frame = frame.reset_index(drop=True)
    frame.columns = [str(c).strip() for c in frame.columns]
    return _Table(frame, src, first_line=None)


def _read_table(path, what: str = "firing file") -> _Table:
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise FiringFileError(f"{what} not found; check the path", source=src)
    if path.is_dir():
        raise FiringFileError(f"{what} is a folder, not a file", source=src)
    if path.stat().st_size == 0:
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src)
    table = _read_parquet(path, src) if _kind(path) == "parquet" else _read_csv(path, src)
    names = list(table.frame.columns)
    if names and all(_NUMBER.match(re.sub(r"\.\d+$", "", n)) for n in names):
        raise FiringFileError(
            f"the first line holds numbers ({', '.join(names[:3])}), not column names; add a "
            "header line such as 'time_s,pressure_Pa,thrust_N'",
            source=src,
        )
    if len(table.frame) == 0:
        raise FiringFileError(
            f"the file has only a header ({names}) and no data rows", source=src
        )
    return table


# ----------------------------------------------------------------------------- channels


def _numeric(table: _Table, col: str, *, time: bool = False) -> tuple[np.ndarray, str | None]:
    """Column as float64 (NaN where empty); text cells are an error naming the row."""
    s = table.frame[col]
    if isinstance(s, pd.DataFrame):  # duplicate header
        s = s.iloc[:, 0]
    if time and pd.api.types.is_datetime64_any_dtype(s):
        secs = (s - s.iloc[0]).dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan)
        return secs, "datetime (seconds from the first sample)"
    if time and pd.api.types.is_timedelta64_dtype(s):
        return s.dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan), "timedelta"
    if pd.api.types.is_bool_dtype(s):
        raise FiringFileError(
            f"holds true/false values, not numbers ({table.where(0)}: {s.iloc[0]!r})",
            source=table.source,
            field=col,
        )
    if pd.api.types.is_numeric_dtype(s):
        return s.to_numpy(dtype=np.float64, na_value=np.nan), None
    coerced = pd.to_numeric(s, errors="coerce")
    bad = coerced.isna().to_numpy() & s.notna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FiringFileError(
            f"text {str(s.iloc[i])!r} in a numeric column at {table.where(i)} "
            f"({int(bad.sum())} non-numeric cell(s) in this column); fix or delete them",
            source=table.source,
            field=col,
        )
    return coerced.to_numpy(dtype=np.float64, na_value=np.nan), None


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start indices and lengths of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    return starts, np.flatnonzero(d == -1) - starts


def _to_si(raw: np.ndarray, unit: str | None, role: str) -> np.ndarray:
    if unit is None:
        return raw
    scale, offset = conversion(unit, ROLE_DIMENSION[role])
    return raw * scale + offset if offset else raw * scale


def _unit_notes(role: str, col: str, unit: str | None, notes: list[str]) -> str:
    si = SI_UNITS[ROLE_DIMENSION[role]]
    if unit is None:
        notes.append(f"{role}: column {col!r} has no unit in its header; taken as SI ({si})")
        return si
    return unit


def _clean_time(table: _Table, col: str, unit: str | None, notes: list[str]):
    """Time [s] with exact duplicate rows dropped; returns (time, kept row indices, unit)."""
    raw, kind = _numeric(table, col, time=True)
    if kind:
        notes.append(f"time: column {col!r} is a {kind}")
        unit = "s"
    t = _to_si(raw, unit, "time")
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


def _clean_channel(table, col, values, t, rows, role, notes):
    """Bridge short NaN gaps; returns (values, flags)."""
    x = values[rows]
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
    med = ndimage.median_filter(x, size=HAMPEL_WINDOW, mode="nearest")
    dev = np.abs(x - med)
    mad = ndimage.median_filter(dev, size=HAMPEL_WINDOW, mode="nearest")
    lo, hi = np.percentile(x, [0.5, 99.5])
    noise = 1.4826 * np.median(np.abs(np.diff(x))) / np.sqrt(2.0)
    floor = max(HAMPEL_K_GLOBAL * noise, HAMPEL_FLOOR * (hi - lo))
    thr = np.maximum(HAMPEL_K * 1.4826 * mad, floor)
    out = dev > thr
    if out.any():
        starts, lengths = _runs(out)
        for_long = lengths > HAMPEL_MAX_RUN
        if for_long.any():
            long_mask = np.zeros(x.size + 1, np.int32)
            np.add.at(long_mask, starts[for_long], 1)
            np.add.at(long_mask, starts[for_long] + lengths[for_long], -1)
            out &= ~np.cumsum(long_mask[:-1]).astype(bool)
    return out, med


def _spikes(x, flags, role, col, despike, notes):
    spikes, med = hampel_spikes(x)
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


# ----------------------------------------------------------------------------- public API


def read_firing(
    path,
    *,
    time_col: str | None = None,
    pressure_col: str | None = None,
    thrust_col: str | None = None,
    time_unit: str | None = None,
    pressure_unit: str | None = None,
    thrust_unit: str | None = None,
    pressure_gauge: bool = False,
    ambient_pressure: float = 101325.0,
    thrust_path=None,
    despike: bool = False,
) -> Firing:
    """Read a firing (CSV or Parquet) into SI arrays.

    Parameters
    ----------
    path : str or Path
        CSV (``.csv``, ``.txt``, ``.dat``) or Parquet (``.parquet``, ``.pq``); other suffixes are
        sniffed (``PAR1`` magic means Parquet).
    time_col, pressure_col, thrust_col : str, optional
        Exact (case-insensitive) column names that override detection. ``time_col`` and
        ``time_unit`` also apply to ``thrust_path``.
    time_unit, pressure_unit, thrust_unit : str, optional
        Units that override the header (``"ms"``, ``"bar"``, ``"lbf"`` ...).
    pressure_gauge : bool
        The pressure is gauge: add ``ambient_pressure``. Headers in ``psig``/``barg`` are gauge
        without this flag.
    ambient_pressure : float
        Added to gauge readings. [Pa]
    thrust_path : str or Path, optional
        A second file with time and thrust; thrust is interpolated onto the pressure time
        base over the common span of both files.
    despike : bool
        Replace isolated spikes (Hampel filter) by the rolling median and flag them.

    Returns
    -------
    Firing
        time [s] strictly increasing, absolute pressure [Pa], thrust [N] or None.

    Raises
    ------
    FiringFileError, UnitError, OptionError
        With ``source`` the file and ``field`` the column or option.
    """
    src = str(path)
    if not (isinstance(ambient_pressure, (int, float)) and math.isfinite(ambient_pressure)
            and ambient_pressure >= 0):
        raise OptionError(
            f"ambient pressure must be a finite number >= 0 Pa, got {ambient_pressure!r}",
            field="--ambient-pressure",
        )
    overrides = {
        "time_col": time_col, "pressure_col": pressure_col, "thrust_col": thrust_col,
        "time_unit": time_unit, "pressure_unit": pressure_unit, "thrust_unit": thrust_unit,
    }
    notes: list[str] = []
    table = _read_table(path)
    if len(table.frame) < MIN_SAMPLES:
        raise FiringFileError(
            f"only {len(table.frame)} data rows; a firing needs at least {MIN_SAMPLES} samples",
            source=src,
        )
    main_roles = ("time", "pressure") if thrust_path is not None else ("time", "pressure", "thrust")
    main_over = dict(overrides)
    if thrust_path is not None:
        main_over.pop("thrust_col")
        main_over.pop("thrust_unit")
    mapping, cnotes = match_columns(table.frame.columns, main_over, source=src, roles=main_roles)
    notes += cnotes

    tcol, tunit = mapping["time"]
    t, rows, tunit = _clean_time(table, tcol, tunit, notes)
    columns = {"time": tcol}
    units = {"time": _unit_notes("time", tcol, tunit, notes)}

    pcol, punit = mapping["pressure"]
    praw, _ = _numeric(table, pcol)
    p = _to_si(praw, punit, "pressure")
    columns["pressure"] = pcol
    units["pressure"] = _unit_notes("pressure", pcol, punit, notes)
    header_gauge = punit is not None and punit.strip().lower() in GAUGE_UNITS
    if header_gauge or pressure_gauge:
        p = p + ambient_pressure
        why = f"unit {punit!r}" if header_gauge else "--pressure-gauge"
        notes.append(f"pressure: gauge readings ({why}); added ambient {ambient_pressure:g} Pa")
    p, flags = _clean_channel(table, pcol, p, t, rows, "pressure", notes)
    p, flags = _spikes(p, flags, "pressure", pcol, despike, notes)

    f = None
    if thrust_path is not None:
        t, p, (f, fcol, funit), flags = _thrust_from_file(
            thrust_path, overrides, t, p, flags, despike, notes
        )
        columns["thrust"] = fcol
        units["thrust"] = funit
        notes.append(f"thrust: read from {Path(thrust_path).name}")
    elif "thrust" in mapping:
        fcol, funit = mapping["thrust"]
        fraw, _ = _numeric(table, fcol)
        f = _to_si(fraw, funit, "thrust")
        columns["thrust"] = fcol
        units["thrust"] = _unit_notes("thrust", fcol, funit, notes)
        f, fflags = _clean_channel(table, fcol, f, t, rows, "thrust", notes)
        f, fflags = _spikes(f, fflags, "thrust", fcol, despike, notes)
        flags = flags | fflags
    else:
        notes.append("no thrust column found: pressure only")

    if t.size < MIN_SAMPLES:
        raise FiringFileError(
            f"only {t.size} usable samples; a firing needs at least {MIN_SAMPLES}",
            source=src,
            field=tcol,
        )
    if p.min() < 0:
        notes.append(
            f"pressure goes below zero (min {p.min():.4g} Pa): if the transducer reads gauge "
            "pressure, pass --pressure-gauge"
        )
    step = np.median(np.diff(t))
    notes.insert(0, f"{t.size} samples from {t[0]:.6g} s to {t[-1]:.6g} s, median step {step * 1e3:.4g} ms")
    return Firing(
        time=np.ascontiguousarray(t, dtype=np.float64),
        pressure=np.ascontiguousarray(p, dtype=np.float64),
        thrust=None if f is None else np.ascontiguousarray(f, dtype=np.float64),
        source=src,
        columns=columns,
        units=units,
        flags=flags if flags.any() else None,
        notes=tuple(notes),
    )


def _thrust_from_file(thrust_path, overrides, t, p, flags, despike, notes):
    src = str(thrust_path)
    table = _read_table(thrust_path, what="thrust file")
    over = {k: overrides[k] for k in ("time_col", "time_unit", "thrust_col", "thrust_unit")}
    mapping, cnotes = match_columns(
        table.frame.columns, over, source=src, roles=("time", "thrust"), required=("time", "thrust")
    )
    sub: list[str] = list(cnotes)
    tcol, tunit = mapping["time"]
    tf, rows, tunit = _clean_time(table, tcol, tunit, sub)
    fcol, funit = mapping["thrust"]
    fraw, _ = _numeric(table, fcol)
    f = _to_si(fraw, funit, "thrust")
    unit = _unit_notes("thrust", fcol, funit, sub)
    _unit_notes("time", tcol, tunit, sub)
    f, fflags = _clean_channel(table, fcol, f, tf, rows, "thrust", sub)
    f, fflags = _spikes(f, fflags, "thrust", fcol, despike, sub)
    notes += [f"thrust file: {n}" for n in sub]
    lo, hi = max(t[0], tf[0]), min(t[-1], tf[-1])
    keep = (t >= lo) & (t <= hi)
    if keep.sum() < 2:
        raise FiringFileError(
            f"the thrust file spans {tf[0]:.6g}..{tf[-1]:.6g} s and the pressure file "
            f"{t[0]:.6g}..{t[-1]:.6g} s: they do not overlap; check the time columns",
            source=src,
            field=tcol,
        )
    dropped = int(t.size - keep.sum())
    t, p, flags = t[keep], p[keep], flags[keep]
    fi = np.interp(t, tf, f)
    flags = flags | (np.interp(t, tf, fflags.astype(np.float64)) > 0)
    msg = f"thrust interpolated linearly onto the pressure time base over {lo:.6g}..{hi:.6g} s"
    if dropped:
        msg += f" ({dropped} pressure sample(s) outside the thrust record dropped)"
    notes.append(msg)
    return t, p, (fi, fcol, unit), flags


def write_firing(firing: Firing, path) -> None:
    """Write a firing as CSV or Parquet (by suffix) with columns ``time_s, pressure_Pa[, thrust_N]``.

    The file is written to a temporary name and moved into place, so a reader never sees
    half a file.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CSV_SUFFIXES | PARQUET_SUFFIXES:
        raise OptionError(
            f"cannot tell the format from the suffix {suffix!r}; use .csv or .parquet",
            source=str(path),
        )
    data = {"time_s": np.asarray(firing.time, np.float64),
            "pressure_Pa": np.asarray(firing.pressure, np.float64)}
    if firing.thrust is not None:
        data["thrust_N"] = np.asarray(firing.thrust, np.float64)
    frame = pd.DataFrame(data)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        if suffix in PARQUET_SUFFIXES:
            frame.to_parquet(tmp, index=False)
        else:
            frame.to_csv(tmp, index=False)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
