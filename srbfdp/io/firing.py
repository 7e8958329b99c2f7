"""Firing files in and out: CSV (plain or compressed), Parquet or Excel with time, chamber pressure and thrust.

Everything is converted to SI float64 at this edge (time [s], absolute pressure [Pa],
thrust [N]). The reader repairs only what it can repair honestly (short NaN gaps, exact
duplicate rows, isolated spikes on request), flags the repaired samples and says so in
``Firing.notes``; everything else is a :class:`~srbfdp.errors.FiringFileError` that names the
file, the column and the row. Pre-ignition and post-burnout samples are kept: the analysis
finds ignition and burnout itself. A peak beyond any solid motor (pressure above
``MAX_PEAK_PRESSURE``, thrust above ``MAX_PEAK_THRUST``) is a unit or column mistake and an error
that suggests the likely unit; checks against the design follow in
:mod:`srbfdp.diagnose.plausibility`.

Reading the file into a table is :mod:`.tables` (other formats :mod:`.formats`), the repairs and refusals of samples are
:mod:`.cleaning`; this module puts channels together into a :class:`~srbfdp.results.Firing`
and writes one back.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ..errors import FiringFileError, OptionError
from ..results import Firing
from ..units import SI_UNITS
from .cleaning import clean_channel, clean_time, find_spikes
from ..numerics.sampling import robust_peak
from ..units import ROLE_DIMENSION, unit_guesses
from .columns import GAUGE_UNITS, find_columns, match_columns
from .formats import read_any_table
from .tables import CSV_SUFFIXES, PARQUET_SUFFIXES, Columns, numeric_column, to_si_values

from .cleaning import (
    hampel_spikes,
)

__all__ = ["read_firing", "write_firing", "find_columns", "hampel_spikes"]

MIN_SAMPLES = 10

#: Peak chamber pressure beyond any solid rocket motor [Pa]. Solid motors run at 3-20 MPa, the
#: hottest tactical designs up to about 70 MPa; 150 MPa is twice that, so a reading above it is a
#: unit or column mistake (Pa read as psi gives 41 GPa for a 6 MPa motor), not a motor.
MAX_PEAK_PRESSURE = 150e6
#: Peak thrust beyond any solid rocket motor [N]: the largest ever fired (five-segment boosters)
#: give about 16 MN; 50 MN is three times that.
MAX_PEAK_THRUST = 50e6
#: Where a real peak lies, to suggest the unit of a reading beyond the bounds above [SI]: a
#: propellant needs about 0.5 MPa to burn steadily; the thrust of a small motor is a few N.
PLAUSIBLE_PEAK = {"pressure": (0.5e6, 70e6), "thrust": (1.0, 16e6)}


def _unit_read(role: str, unit: str | None, overrides) -> str:
    si = SI_UNITS[ROLE_DIMENSION[role]]
    if unit is None:
        return f"taken as {si} (no unit in the header)"
    if overrides.get(f"{role}_unit"):
        return f"read in {unit} (--{role}-unit)"
    return f"read in {unit} (the header unit)"


def _check_magnitude(x, role: str, col: str, unit: str | None, overrides, src: str) -> float:
    """A peak beyond any solid motor is a unit or column mistake: exit 2, suggesting the likely unit.
    Returns the peak (:func:`robust_peak` [SI]) for the channel health to reuse."""
    bound = MAX_PEAK_PRESSURE if role == "pressure" else MAX_PEAK_THRUST
    peak = robust_peak(x)
    if not (peak > bound):
        return peak
    lo, hi = PLAUSIBLE_PEAK[role]
    guesses = unit_guesses(peak, unit, role, lo, hi)
    what = ("chamber pressures of solid motors stay below ~70 MPa" if role == "pressure"
            else "the largest solid motors give ~16 MN")
    hint = (f"the numbers look like {' or '.join(guesses)}: " if guesses else "")
    if overrides.get(f"{role}_unit"):
        fix = f"fix --{role}-unit"
    elif unit is not None:
        fix = f"fix the header unit or give --{role}-unit"
    else:
        fix = f"give --{role}-unit"
    raise FiringFileError(
        f"the {role} column {col!r}, {_unit_read(role, unit, overrides)}, peaks at {_si_text(peak, role)}, "
        f"beyond any solid rocket motor ({what}; the limit here is {_si_text(bound, role)}); "
        f"{hint}{fix} (or pick another column with --{role}-col)",
        source=src,
        field=col,
    )


def _si_text(x: float, role: str) -> str:
    unit = "Pa" if role == "pressure" else "N"
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return f"{x / scale:.3g} {prefix}{unit}"
    return f"{x:.3g} {unit}"


def _unit_notes(role: str, col: str, unit: str | None, notes: list[str], assumed: set | None = None) -> str:
    """The unit ``role`` is read in: the header's, else SI with a note (and ``role`` added to ``assumed``)."""
    si = SI_UNITS[ROLE_DIMENSION[role]]
    if unit is None:
        notes.append(f"{role}: column {col!r} has no unit in its header; taken as SI ({si})")
        if assumed is not None:
            assumed.add(role)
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
    sheet: str | int | None = None,
    rate: float | None = None,
    pressure_columns=None,
    thrust_columns=None,
) -> Firing:
    """Read a firing (CSV or Parquet) into SI arrays.

    Parameters
    ----------
    path : str or Path
        CSV (``.csv``, ``.txt``, ``.dat``), compressed CSV (``.csv.gz``, ``.csv.bz2``, ``.csv.xz``),
        Parquet (``.parquet``, ``.pq``) or an Excel workbook (``.xlsx``); other suffixes are read by
        their first bytes, and a suffix that contradicts them is an error (:mod:`.formats`).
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
    sheet : str or int, optional
        The sheet of a workbook, by name or 0-based index; default the first.
    rate : float, optional
        Sampling rate of a file with no time column [Hz]: time is ``t_i = i / rate``.
    pressure_columns, thrust_columns : str or list of str, optional
        The columns of a redundant set (``"P1,P2"``): two or more channels of one quantity, each read
        like a single one, cross-checked and fused (:mod:`.redundant`). Without them a set is found
        by name (``P1``/``P2``, ``p_head``/``p_aft``, ``LC1``/``LC2``: :func:`.columns.redundant_columns`).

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
            f"must be a finite number >= 0 Pa, got {ambient_pressure!r}",
            field="ambient pressure",
        )
    overrides = {
        "time_col": time_col, "pressure_col": pressure_col, "thrust_col": thrust_col,
        "time_unit": time_unit, "pressure_unit": pressure_unit, "thrust_unit": thrust_unit,
    }
    given = _check_redundant_options(pressure_columns, thrust_columns, pressure_col, thrust_col, thrust_path)
    notes: list[str] = []
    pick_over = {k: v for k, v in overrides.items() if k.endswith("_col") and not (thrust_path and k == "thrust_col")}
    table, tnotes = read_any_table(path, sheet=sheet, columns=_projection(pick_over, given=given))
    notes += tnotes
    if table.rows < MIN_SAMPLES:
        raise FiringFileError(
            f"only {table.rows} data rows; a firing needs at least {MIN_SAMPLES} samples",
            source=src,
        )
    main_roles = ("time", "pressure") if thrust_path is not None else ("time", "pressure", "thrust")
    main_over = dict(overrides)
    if thrust_path is not None:
        main_over.pop("thrust_col")
        main_over.pop("thrust_unit")
    if rate is not None:
        main_roles = tuple(r for r in main_roles if r != "time")
    sets = _redundant_sets(table.names, main_roles, main_over, given, src)
    for role, cols in sets.items():  # the first member stands for the set in the detection of the others
        main_over[f"{role}_col"] = cols[0]
    mapping, cnotes = match_columns(table.names, main_over, source=src, roles=main_roles,
                                    frame=table.data, required=("pressure",) if rate is not None else ("time", "pressure"))
    notes += cnotes

    if rate is not None:
        t, rows, tcol, tunit = _time_from_rate(rate, table.rows, notes)
    else:
        tcol, tunit = mapping["time"]
        t, rows, tunit = clean_time(table, tcol, tunit, notes)
    columns = {"time": tcol}
    assumed: set[str] = set()  # roles whose unit the header did not name
    units = {"time": _unit_notes("time", tcol, tunit, notes, assumed)}

    members = {role: _members(role, mapping, sets, overrides) for role in ("pressure", "thrust")
               if role in mapping and (role == "pressure" or thrust_path is None)}
    # a column read for one channel only is the reader's to convert in place (no second copy)
    used = [tcol] + [c for ms in members.values() for c, _ in ms]
    if isinstance(table.data, Columns):
        shared = {c for c in used if used.count(c) > 1}
        if tcol not in shared:
            table.data.drop(tcol)  # its array is t now, or converted into t
    else:
        shared = set(used)  # a pandas frame's arrays are the frame's: never written
    ctx = (table, t, rows, despike, notes, assumed, overrides, src, shared)
    gauge = (pressure_gauge, ambient_pressure)
    pchans = [_read_channel("pressure", c, u, ctx, gauge) for c, u in members["pressure"]]
    fchans = []
    if "thrust" in members:
        fchans = [_read_channel("thrust", c, u, ctx, gauge) for c, u in members["thrust"]]
    del table, ctx, rows  # the file's columns are read: free them before the health checks
    p, f, flags, redundant = _fuse_sets(t, pchans, fchans, ambient_pressure, notes)
    spikes, dropouts = {}, {}
    for role, chans in (("pressure", pchans), ("thrust", fchans)):
        if not chans:
            continue
        used = [c for c in chans if c["used"]]
        columns[role] = " + ".join(c["col"] for c in used)
        units[role] = ", ".join(dict.fromkeys(c["unit"] for c in used))
        spikes[role] = sum(c["spikes"] for c in used)
        dropouts[role] = sum(c["dropouts"] for c in used)

    if thrust_path is not None:
        t, p, (f, fcol, funit), flags = _thrust_from_file(
            thrust_path, overrides, t, p, flags, despike, notes, assumed
        )
        columns["thrust"] = fcol
        units["thrust"] = funit
        notes.append(f"thrust: read from {Path(thrust_path).name}")
    elif not fchans:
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
    # the robust peak the magnitude check took, when the pressure is still that channel as read
    peak = pchans[0]["peak"] if p is pchans[0]["x"] else None
    t, p, f, flags, quality = apply_quality(t, p, f, flags, columns, ambient_pressure, spikes, dropouts,
                                            notes, src, redundant=redundant, pressure_peak=peak)
    dt = np.diff(t)
    step = np.median(dt, overwrite_input=True)  # dt is ours: no second copy of a long record's steps
    del dt
    notes.insert(0, f"{t.size} samples from {t[0]:.6g} s to {t[-1]:.6g} s, median step {step * 1e3:.4g} ms")
    return Firing(
        time=np.ascontiguousarray(t, dtype=np.float64),
        pressure=np.ascontiguousarray(p, dtype=np.float64),
        thrust=None if f is None else np.ascontiguousarray(f, dtype=np.float64),
        source=src,
        columns=columns,
        units=units,
        units_assumed=tuple(r for r in columns if r in assumed),
        flags=flags if flags.any() else None,
        notes=tuple(notes),
        quality=quality,
    )


def _check_redundant_options(pressure_columns, thrust_columns, pressure_col, thrust_col, thrust_path) -> dict:
    """role -> the columns the user named as a redundant set (``--pressure-columns``, ``--thrust-columns``)."""
    given = {}
    for role, value, single in (("pressure", pressure_columns, pressure_col), ("thrust", thrust_columns, thrust_col)):
        if not value:
            continue
        if single:
            raise OptionError(f"give either --{role}-col (one channel) or --{role}-columns (a redundant set), "
                              "not both", field=f"--{role}-columns")
        if role == "thrust" and thrust_path is not None:
            raise OptionError("--thrust-columns names load cells of the firing file; with --thrust-file the "
                              "thrust comes from that file (give --thrust-col)", field="--thrust-columns")
        given[role] = value
    return given


def _redundant_sets(names, roles, overrides, given, src) -> dict[str, list[str]]:
    """role -> columns of its redundant set, named by option or found by name (:func:`.columns.redundant_columns`);
    none for a role whose single column the user picked (``--pressure-col``)."""
    from .columns import redundant_columns

    sets = {}
    for role in ("pressure", "thrust"):
        if role not in roles or overrides.get(f"{role}_col"):
            continue
        cols = redundant_columns(names, role, given=given.get(role), source=src)
        if cols:
            sets[role] = cols
    return sets


def _members(role, mapping, sets, overrides) -> list[tuple[str, str | None]]:
    """(column, unit) of each channel of ``role``: the set's members (each with its header unit, or the
    ``--<role>-unit`` for all), else the one column detected."""
    from .columns import split_header

    if role not in sets:
        return [mapping[role]]
    out = [mapping[role]]
    for col in sets[role][1:]:
        out.append((col, overrides.get(f"{role}_unit") or split_header(col)[1]))
    return out


def _read_channel(role, col, unit, ctx, gauge) -> dict:
    """One channel read, converted to SI and cleaned like any single channel: unit, gauge (pressure),
    NaN gaps, spikes, the magnitude bound."""
    table, t, rows, despike, notes, assumed, overrides, src, shared = ctx
    raw, _ = numeric_column(table, col)
    kept = raw if rows is None else raw[rows]
    dropouts = int(kept.size - np.count_nonzero(np.isfinite(kept)))
    del kept
    own = col not in shared  # the table's array, or a copy of it, used by this channel alone
    if own:
        table.data.drop(col)
    x = to_si_values(raw, unit, role, inplace=own)
    own = own or x is not raw
    del raw
    unit_read = _unit_notes(role, col, unit, notes, assumed)
    if role == "pressure":
        pressure_gauge, ambient = gauge
        header_gauge = unit is not None and unit.strip().lower() in GAUGE_UNITS
        if header_gauge or pressure_gauge:
            x = np.add(x, ambient, out=x) if own and x.flags.writeable else x + ambient
            why = f"unit {unit!r}" if header_gauge else "--pressure-gauge"
            notes.append(f"pressure: gauge readings ({why}); added ambient {ambient:g} Pa")
    x, flags = clean_channel(table, col, x, t, rows, role, notes)
    hampel = hampel_spikes(x, median=despike)  # the rolling median only to replace spikes with
    x, flags = find_spikes(x, flags, role, col, despike, notes, found=hampel)
    spikes = int(hampel[0].sum())
    del hampel
    peak = _check_magnitude(x, role, col, unit, overrides, src)
    return {"col": col, "unit": unit_read, "x": x, "flags": flags, "spikes": spikes,
            "dropouts": dropouts, "used": True, "peak": peak}


def _fuse_sets(t, pchans, fchans, ambient, notes):
    """(pressure, thrust, flags, redundant sets): a role of one channel as read, a redundant one fused
    (:func:`.redundant.combine`); the members left out get ``used`` False and their flags drop out."""
    from ..numerics.fusion import median_rows
    from .redundant import combine

    out, redundant = {}, []
    stacks = {role: _stack(chans) for role, chans in (("pressure", pchans), ("thrust", fchans)) if len(chans) >= 2}
    for role, chans in (("pressure", pchans), ("thrust", fchans)):
        if len(chans) < 2:
            out[role] = chans[0]["x"] if chans else None
            continue
        if role == "pressure":  # the thrust as the pressure's witness: the load cells' median (read only)
            partner = None if not fchans else median_rows(stacks["thrust"]) if len(fchans) > 1 else fchans[0]["x"]
            extra = {}
        else:
            partner = out["pressure"]
            extra = {"pressure": out["pressure"]}
        x, red, rnotes = combine(role, t, [c["col"] for c in chans], stacks.pop(role), ambient=ambient,
                                 spikes=[c["spikes"] for c in chans], dropouts=[c["dropouts"] for c in chans],
                                 partner=partner, **extra)
        for c, rc in zip(chans, red.channels):
            c["used"] = rc.used
        out[role] = x
        redundant.append(red)
        notes += rnotes
    flags = np.zeros(t.size, bool)
    for c in pchans + fchans:
        if c["used"]:
            flags |= c["flags"]
    return out["pressure"], out["thrust"], flags, tuple(redundant)


def _stack(chans) -> np.ndarray:
    """The channels' values as one (channels, samples) array, each channel's ``x`` then a row of it:
    the set is held once, not as its channels and their stacked copy."""
    x = np.empty((len(chans), chans[0]["x"].size))
    for k, c in enumerate(chans):
        x[k] = c["x"]
        c["x"] = x[k]  # the channel's own array goes with its last reference
    return x


def _time_from_rate(rate, n: int, notes: list[str]):
    """Time of a file with no time column: ``t_i = i / rate`` [s]."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise OptionError(f"the sampling rate must be a finite number > 0 Hz, got {rate!r}", field="--rate")
    notes.append(f"time: built from --rate {rate:g} Hz (t = i / rate); no time column read")
    return np.arange(n, dtype=np.float64) / float(rate), None, "(--rate)", "s"


def apply_quality(t, p, f, flags, columns, ambient, spikes, dropouts, notes, src, redundant=(), pressure_peak=None):
    """Channel health (:mod:`.quality`) and what the reader does about it: a dead thrust channel
    becomes not measured, a dead pressure channel is an error, a held pressure is resampled onto
    its change points (the samples the logger really took). ``pressure_peak``: the robust peak of
    ``p`` when the reader has it."""
    from .quality import assess, resample_on_changes

    q = assess(t, p, f, columns=columns, ambient=ambient, spikes=spikes, dropouts=dropouts,
               pressure_peak=pressure_peak)
    if redundant:  # the fused channels' health above; each member's and the cross-check here
        from dataclasses import replace

        q = replace(q, redundant=tuple(redundant), notes=q.notes + tuple(n for r in redundant for n in r.notes))
    pq, fq = q.channel("pressure"), q.channel("thrust")
    if pq.status == "dead":
        raise FiringFileError(
            f"the pressure channel reads {p[0]:g} Pa throughout the record: a dead transducer; "
            "nothing to analyse (pick another column with --pressure-col)",
            source=src, field=columns.get("pressure"),
        )
    if fq is not None and fq.status == "dead":
        unit = "N"
        notes.append(
            f"thrust channel {columns.get('thrust')!r} reads {f[len(f) // 2]:g} {unit} throughout the burn: "
            "treated as not measured (pressure only, no impulse)"
        )
        f = None
    t, p, f, flags = _trim_idle(t, p, f, flags, q, notes)
    if pq.status == "held" or (pq.status == "drifting" and pq.held_ratio < _held_ratio()):
        tn, pn, fn, idx = resample_on_changes(t, p, f)
        if tn.size >= MIN_SAMPLES:
            notes.append(
                f"pressure: held values ({pq.effective_rate_hz:.4g} changes/s against {pq.row_rate_hz:.4g} rows/s): "
                f"resampled onto its {tn.size} change points, the samples the logger took"
            )
            t, p, f, flags = tn, pn, fn, flags[idx]
    return t, p, f, flags, q


#: idle data kept on each side of the burn, in burn durations [-]: enough rest level to see
#: ignition and the tail-off, so minutes of a logger's idle data do not widen the analysis
#: windows (they scale with the record's span)
IDLE_MARGIN_BURNS = 1.0
#: only a record longer than this many burn durations is trimmed [-]: a file cut around its burn
#: is read as it is
IDLE_TRIM_BURNS = 5.0


def _trim_idle(t, p, f, flags, q, notes):
    """Cut idle data longer than ``IDLE_MARGIN_BURNS`` burn durations before and after the burn."""
    if q.burn_s is None:
        return t, p, f, flags
    b0, b1 = q.burn_s
    margin = IDLE_MARGIN_BURNS * max(b1 - b0, 0.0)
    keep = (t >= b0 - margin) & (t <= b1 + margin)
    if t[-1] - t[0] <= IDLE_TRIM_BURNS * (b1 - b0) or keep.all() or keep.sum() < MIN_SAMPLES:
        return t, p, f, flags
    notes.append(
        f"idle data: kept {t[keep][0]:.6g}..{t[keep][-1]:.6g} s around the burn ({b0:.6g}..{b1:.6g} s) of the "
        f"{t[0]:.6g}..{t[-1]:.6g} s record ({int((~keep).sum())} idle samples cut; the zero offset was measured first)"
    )
    return t[keep], p[keep], None if f is None else f[keep], flags[keep]


def _held_ratio() -> float:
    from .quality import HELD_RATIO

    return HELD_RATIO


def _projection(overrides, roles=("time", "pressure", "thrust"), given=None):
    """Column projection for the readers: the columns the detection picks from the header names
    alone (:func:`.columns.match_columns`, with the members of a redundant set), or None (read all)
    when it cannot pick from the names alone (equal candidates, whose values decide, or an error the
    full table will name)."""
    from ..errors import SrbfdpError

    def pick(names):
        try:
            over = dict(overrides)
            sets = _redundant_sets(names, roles, over, given or {}, None)
            for role, cols in sets.items():
                over[f"{role}_col"] = cols[0]
            mapping, _ = match_columns(names, over, roles=roles, required=())
        except SrbfdpError:
            return None
        return list(dict.fromkeys([col for col, _ in mapping.values()] + [c for cols in sets.values() for c in cols]))

    return pick


def _thrust_from_file(thrust_path, overrides, t, p, flags, despike, notes, assumed: set):
    src = str(thrust_path)
    over = {k: overrides[k] for k in ("time_col", "time_unit", "thrust_col", "thrust_unit")}
    table, tnotes = read_any_table(thrust_path, what="thrust file", columns=_projection(
        {k: over[k] for k in ("time_col", "thrust_col")}, roles=("time", "thrust")))
    sub_table_notes = list(tnotes)
    mapping, cnotes = match_columns(
        table.names, over, source=src, roles=("time", "thrust"), required=("time", "thrust"),
        frame=table.data,
    )
    sub: list[str] = sub_table_notes + list(cnotes)
    tcol, tunit = mapping["time"]
    tf, rows, tunit = clean_time(table, tcol, tunit, sub)
    fcol, funit = mapping["thrust"]
    fraw, _ = numeric_column(table, fcol)
    f = to_si_values(fraw, funit, "thrust")
    unit = _unit_notes("thrust", fcol, funit, sub, assumed)
    _unit_notes("time", tcol, tunit, sub)
    f, fflags = clean_channel(table, fcol, f, tf, rows, "thrust", sub)
    f, fflags = find_spikes(f, fflags, "thrust", fcol, despike, sub)
    _check_magnitude(f, "thrust", fcol, funit, overrides, src)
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


def write_firing(firing: Firing, path, *, suffix: str | None = None) -> None:
    """Write a firing as CSV or Parquet (by ``suffix``, default the path's) with columns
    ``time_s, pressure_Pa[, thrust_N]``.

    The file is written to a temporary name and moved into place, so a reader never sees
    half a file.
    """
    path = Path(path)
    suffix = (suffix or path.suffix).lower()
    if suffix not in CSV_SUFFIXES | PARQUET_SUFFIXES:
        raise OptionError(
            f"cannot tell the format from the suffix {suffix!r}; use .csv or .parquet",
            source=str(path),
        )
    data = {"time_s": np.asarray(firing.time, np.float64),
            "pressure_Pa": np.asarray(firing.pressure, np.float64)}
    if firing.thrust is not None:
        data["thrust_N"] = np.asarray(firing.thrust, np.float64)
    import pandas as pd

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
