"""Firing files in and out: CSV or Parquet with time, chamber pressure and (optionally) thrust.

Everything is converted to SI float64 at this edge (time [s], absolute pressure [Pa],
thrust [N]). The reader repairs only what it can repair honestly (short NaN gaps, exact
duplicate rows, isolated spikes on request), flags the repaired samples and says so in
``Firing.notes``; everything else is a :class:`~srbfdp.errors.FiringFileError` that names the
file, the column and the row. Pre-ignition and post-burnout samples are kept: the analysis
finds ignition and burnout itself.

Reading the file into a table is :mod:`.tables`, the repairs and refusals of samples are
:mod:`.cleaning`; this module puts channels together into a :class:`~srbfdp.results.Firing`
and writes one back.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import FiringFileError, OptionError
from ..results import Firing
from ..units import SI_UNITS
from .cleaning import _clean_channel, _clean_time, _spikes
from .columns import GAUGE_UNITS, ROLE_DIMENSION, find_columns, match_columns
from .tables import CSV_SUFFIXES, PARQUET_SUFFIXES, _numeric, _read_table, _to_si

# Re-exported, so that what was importable from srbfdp.io.firing still is.
from .cleaning import (  # noqa: F401
    HAMPEL_FLOOR,
    HAMPEL_K,
    HAMPEL_K_GLOBAL,
    HAMPEL_MAX_RUN,
    HAMPEL_WINDOW,
    MAX_GAP_FRACTION,
    MAX_GAP_SAMPLES,
    hampel_spikes,
)

__all__ = ["read_firing", "write_firing", "find_columns", "hampel_spikes"]

MIN_SAMPLES = 10


def _unit_notes(role: str, col: str, unit: str | None, notes: list[str]) -> str:
    si = SI_UNITS[ROLE_DIMENSION[role]]
    if unit is None:
        notes.append(f"{role}: column {col!r} has no unit in its header; taken as SI ({si})")
        return si
    return unit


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
