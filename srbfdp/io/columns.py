"""Which column of a firing file is time, pressure and thrust, and in which unit.

Headers carry the unit in brackets or after the last ``_``/space: ``Time (ms)``,
``pressure [bar]``, ``p_MPa``, ``Chamber Pressure (psig)``, ``force (n)``, ``[kN]``.
Matching is case-insensitive and tiered: a known name (``time``, ``t``, ``pc``,
``chamber pressure``, ``force`` ...) beats a name that only contains the word
(``motor chamber pressure 1``), which beats a column recognised only by its unit.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from ..errors import OptionError, UnitError
from ..units import ROLE_DIMENSION, SI_UNITS, conversion, is_unit_of


#: role -> header names (normalised: lower case, ``_``/``-`` as spaces) recognised exactly
ROLE_NAMES = {
    "time": {"time", "t", "times", "timestamp", "time stamp", "elapsed time", "elapsed", "relative time", "time elapsed",
             "datetime", "date time", "date and time", "time of day", "clock time"},
    "pressure": {
        "pressure", "p", "pc", "p c", "pch", "pchamber", "p chamber", "chamber pressure",
        "pressure chamber", "motor pressure", "combustion pressure", "chamber p", "press",
    },
    "thrust": {
        "thrust", "force", "f", "load", "load cell", "loadcell", "thrust force", "axial force",
        "axial thrust", "motor thrust",
    },
}

#: role -> words that make a header a weaker candidate when no exact name matches
ROLE_WORDS = {
    "time": {"time"},
    "pressure": {"pressure", "pc"},
    "thrust": {"thrust", "force", "load"},
}

#: pressure units that mean gauge readings
GAUGE_UNITS = {"psig", "barg", "kpag", "mpag"}

_BRACKETED = re.compile(r"^(.*?)[\s_]*[\(\[]\s*([^()\[\]]*?)\s*[\)\]]\s*$")
_TRAILING = re.compile(r"^(.*?)[\s_]+([^\s_]+)$")


def normalise_name(name: str) -> str:
    """Lower case, ``_``/``-``/``.`` as single spaces, trimmed."""
    return re.sub(r"[\s_\-.]+", " ", str(name).strip().lower()).strip()


def _role_of(base: str) -> tuple[str | None, int]:
    """(role, tier) of a normalised base name; tier 0 = exact name, 1 = contains a role word."""
    for role, names in ROLE_NAMES.items():
        if base in names:
            return role, 0
    words = set(base.split())
    for role, keys in ROLE_WORDS.items():
        if words & keys:
            return role, 1
    return None, 3


def split_header(name: str) -> tuple[str, str | None]:
    """Split a header into (normalised base name, unit or None).

    ``"Chamber Pressure (psig)"`` -> ``("chamber pressure", "psig")``;
    ``"p_MPa"`` -> ``("p", "MPa")``; ``"time"`` -> ``("time", None)``.
    A trailing ``_word`` counts as a unit only when the rest is a known name and the word
    converts to that role's dimension (``chamber_pressure`` stays one name).
    """
    text = str(name).strip()
    m = _BRACKETED.match(text)
    if m:
        unit = m.group(2).strip()
        return normalise_name(m.group(1)), (unit or None)
    m = _TRAILING.match(text)
    if m:
        base = normalise_name(m.group(1))
        role, tier = _role_of(base)
        if role is not None and tier == 0 and is_unit_of(m.group(2), ROLE_DIMENSION[role]):
            return base, m.group(2)
    return normalise_name(text), None


def _pick_by_name(names: Sequence[str], wanted: str, option: str, source) -> str:
    by_lower = {str(n).strip().lower(): n for n in names}
    key = wanted.strip().lower()
    if key not in by_lower:
        raise OptionError(
            f"no column named {wanted!r}; the columns are {list(map(str, names))}; "
            f"pass one of them to {option}",
            source=source,
            field=option,
        )
    return by_lower[key]


def match_columns(
    names: Sequence[str],
    overrides: Mapping[str, str | None] | None = None,
    *,
    source: str | None = None,
    roles: Sequence[str] = ("time", "pressure", "thrust"),
    required: Sequence[str] = ("time", "pressure"),
    frame=None,
) -> tuple[dict[str, tuple[str, str | None]], list[str]]:
    """Like :func:`find_columns`, also returning human-readable notes on the choices made.

    Two or more columns that fit a role equally well are an error that names them and the
    ``--<role>-col`` option, unless ``frame`` (the table: a DataFrame, or :class:`.tables.Columns`) shows that they hold the
    same channel in different units (``Pressure (psi)`` and ``Pressure (MPa)`` of one
    transducer, a time base in ms and in s): then the one with fewest missing values is used.
    """
    from ..errors import FiringFileError

    overrides = dict(overrides or {})
    names = [str(n) for n in names]
    notes: list[str] = []
    # a repeated header comes back from pandas as "name.1", "name.2": parse it as the header it repeats
    parsed = {n: split_header(_repeated_of(n, names) or n) for n in names}
    chosen: dict[str, str] = {}

    for role in roles:
        col = overrides.get(f"{role}_col")
        if col:
            chosen[role] = _pick_by_name(names, col, f"--{role}-col", source)

    for role in roles:
        if role in chosen:
            continue
        taken = set(chosen.values())
        cands: list[tuple[int, str]] = []
        for n in names:
            if n in taken:
                continue
            base, unit = parsed[n]
            r, tier = _role_of(base)
            if r == role:
                cands.append((tier, n))
            elif r is None and unit and is_unit_of(unit, ROLE_DIMENSION[role]):
                cands.append((2, n))
        if not cands:
            continue
        # a named column whose header unit is of another kind ("Pressure(raw)", "Force (V)") is a
        # raw or derived channel, not this role, when another candidate has a unit that fits
        dim = ROLE_DIMENSION[role]
        fits = [(t, n) for t, n in cands if parsed[n][1] is None or is_unit_of(parsed[n][1], dim)]
        if fits and len(fits) < len(cands):
            dropped = [n for t, n in cands if (t, n) not in fits]
            notes.append(f"{role}: ignored {dropped} (header unit not a {dim} unit)")
            cands = fits
        best = min(t for t, _ in cands)
        top = [n for t, n in cands if t == best]
        if len(top) > 1:  # several equally good candidates: one channel twice, or the user must say
            chosen[role] = _one_channel(role, top, parsed, frame, source, notes)
        else:
            chosen[role] = top[0]
        if best == 2:
            notes.append(f"{role}: column {chosen[role]!r} chosen by its unit alone")

    for role in required:
        if role not in chosen:
            raise FiringFileError(
                f"no {role} column found; the columns are {names}; name the {role} column "
                f"with --{role}-col (or use a header such as "
                f"{ {'time': 'time_s', 'pressure': 'pressure_Pa', 'thrust': 'thrust_N'}[role]!r})",
                source=source,
                field=role,
            )

    out: dict[str, tuple[str, str | None]] = {}
    for role, col in chosen.items():
        unit_override = overrides.get(f"{role}_unit")
        header_unit = parsed[col][1]
        dim = ROLE_DIMENSION[role]
        if unit_override:
            try:
                conversion(unit_override, dim)
            except UnitError as exc:
                raise UnitError(
                    f"{exc.message}; fix --{role}-unit", source=source, field=f"--{role}-unit"
                ) from None
            if header_unit and header_unit.lower() != unit_override.lower():
                notes.append(
                    f"{role}: --{role}-unit {unit_override!r} overrides the header unit "
                    f"{header_unit!r} of column {col!r}"
                )
            out[role] = (col, unit_override)
            continue
        if header_unit is not None:
            try:
                conversion(header_unit, dim)
            except UnitError:
                raise UnitError(
                    f"the header unit {header_unit!r} is not a {dim} unit; fix the header "
                    f"or pass --{role}-unit (e.g. {SI_UNITS[dim]!r})",
                    source=source,
                    field=col,
                ) from None
        out[role] = (col, header_unit)
    return out, notes


def _repeated_of(name: str, names: Sequence[str]) -> str | None:
    """``"pressure_Pa.1"`` -> ``"pressure_Pa"`` when that header is in ``names`` (pandas' renaming of a repeat)."""
    m = re.match(r"^(.*)\.(\d+)$", name)
    return m.group(1) if m and m.group(1) in names else None


#: two columns hold the same channel when, converted to SI, they differ nowhere by more than this
#: fraction of the channel's range: the rounding of one channel exported twice, far below the
#: independent noise of two transducers (each at least ~0.1 % of range, so their difference
#: exceeds 0.1 % somewhere in a record of a few hundred samples)
SAME_CHANNEL_TOL = 1e-3


def _si_values(frame, col: str, unit: str | None, role: str):
    """Column ``col`` of ``frame`` (a pandas DataFrame or :class:`.tables.Columns` of numpy arrays)
    in SI, a copy, NaN where not a finite number; None when the column is not numbers."""
    import numpy as np

    s = frame[col]
    if isinstance(s, np.ndarray):  # numbers read by pyarrow: no pandas
        if s.dtype.kind not in "iuf":
            return None
        x = np.array(s, dtype=np.float64)  # a copy
    else:
        import pandas as pd

        if isinstance(s, pd.DataFrame):
            s = s.iloc[:, 0]
        if pd.api.types.is_bool_dtype(s) or not (
            pd.api.types.is_numeric_dtype(s) or pd.api.types.is_object_dtype(s) or pd.api.types.is_string_dtype(s)
        ):
            return None
        x = np.array(pd.to_numeric(s, errors="coerce").to_numpy(dtype=np.float64, na_value=np.nan))  # a copy
    if unit is not None:
        try:
            scale, offset = conversion(unit, ROLE_DIMENSION[role])
        except UnitError:
            return None
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is inf, made NaN below
            x = x * scale + offset
    x[~np.isfinite(x)] = np.nan
    if role == "time":  # the origin of a clock is arbitrary: compare from the first sample
        ok = np.flatnonzero(np.isfinite(x))
        if ok.size:
            x = x - x[ok[0]]
    return x


def _same_channel(xs) -> bool:
    import numpy as np

    if any(x is None for x in xs):
        return False
    both = np.logical_and.reduce([np.isfinite(x) for x in xs])
    if both.sum() < 2:
        return False
    ref = xs[0][both]
    span = float(np.max(ref) - np.min(ref))
    if span <= 0:
        return False
    return all(float(np.max(np.abs(x[both] - ref))) <= SAME_CHANNEL_TOL * span for x in xs[1:])


def _one_channel(role, top, parsed, frame, source, notes) -> str:
    """The column to use among several that fit ``role`` equally well; else an error naming them."""
    from ..errors import FiringFileError

    if frame is not None:
        import numpy as np

        xs = [_si_values(frame, n, parsed[n][1], role) for n in top]
        if _same_channel(xs):
            missing = [int(np.isnan(x).sum()) for x in xs]
            pick = top[int(np.argmin(missing))]
            notes.append(
                f"{role}: columns {top} hold the same channel (equal in SI within "
                f"{SAME_CHANNEL_TOL:.1%} of its range); used {pick!r}"
            )
            return pick
    shown = " and ".join(repr(n) for n in top[:2]) + (f" (and {len(top) - 2} more)" if len(top) > 2 else "")
    names = [str(n) for n in (frame.columns if frame is not None else top)]
    if any(_repeated_of(n, names) for n in top):
        shown += " (a repeated header; the repeat reads as '<name>.1')"
    differ = "they hold different values" if frame is not None else "the file cannot tell them apart"
    raise FiringFileError(
        f"{len(top)} columns fit the {role} equally well: {shown}; {differ}, so "
        f"the tool will not guess: say which with --{role}-col (e.g. --{role}-col {top[0]!r})",
        source=source,
        field=role,
    )


def find_columns(
    names: list[str],
    overrides: Mapping[str, str | None] | None = None,
    *,
    source: str | None = None,
) -> dict[str, tuple[str, str | None]]:
    """Map each role (``time``, ``pressure``, ``thrust``) to ``(column, unit)``.

    Parameters
    ----------
    names : list of str
        Column headers as read.
    overrides : mapping, optional
        Keys ``time_col``, ``pressure_col``, ``thrust_col`` (exact, case-insensitive column
        names) and ``time_unit``, ``pressure_unit``, ``thrust_unit`` (unit strings that win
        over the header). ``None`` values are ignored.
    source : str, optional
        File name for error messages.

    Returns
    -------
    dict
        role -> (column name, unit string or None when the header has no unit). ``thrust``
        is absent when no thrust column is found.

    Raises
    ------
    FiringFileError
        No time or no pressure column.
    OptionError
        A ``*_col`` override names no column.
    UnitError
        A header or override unit that does not convert to the role's dimension.
    """
    return match_columns(names, overrides, source=source)[0]


# ----------------------------------------------------------------------------- redundant channels

#: stems of the names of redundant channels (normalised), by role: ``P1``, ``p_head``, ``pressure_2``,
#: ``PT 3``, ``LC1``, ``thrust_a``, ``load cell 2``
REDUNDANT_STEMS = {
    "pressure": {"p", "pc", "pt", "pch", "press", "pressure", "chamber pressure", "pressure transducer",
                 "chamber p", "motor pressure"},
    "thrust": {"f", "lc", "thrust", "force", "load", "load cell", "loadcell", "thrust force"},
}
#: position words that tell redundant channels apart, after or before the stem (``p_aft``, ``head pressure``)
POSITION_TAGS = {"head", "aft", "fwd", "forward", "front", "rear", "nozzle", "top", "bottom", "left", "right",
                 "upper", "lower"}


def redundant_tag(base: str) -> tuple[str, str] | None:
    """``(stem, tag)`` of a normalised base name that numbers or places one of several channels, else None.

    ``"p1"`` -> ``("p", "1")``, ``"pressure 2"`` -> ``("pressure", "2")``, ``"p head"`` -> ``("p", "head")``,
    ``"thrust b"`` -> ``("thrust", "b")``. A one-letter tag needs a stem of two letters or more and a
    separator (``p_a`` is the ambient pressure, ``p_c`` the chamber's); an exact role name (``p c``) is
    never a tagged one.
    """
    if any(base in names for names in ROLE_NAMES.values()):
        return None
    words = base.split()
    if len(words) >= 2:
        last, stem = words[-1], " ".join(words[:-1])
        if last.isdigit() or last in POSITION_TAGS or (len(last) == 1 and last.isalpha() and len(stem) >= 2):
            return stem, last
        if words[0] in POSITION_TAGS:
            return " ".join(words[1:]), words[0]
    m = re.fullmatch(r"([a-z]+?)(\d+)", words[-1]) if words else None
    if m:
        return " ".join(words[:-1] + [m.group(1)]), m.group(2)
    return None


def _option_list(value) -> list[str]:
    if isinstance(value, str):
        value = value.split(",")
    return [str(v).strip() for v in (value or ()) if str(v).strip()]


def redundant_columns(names: Sequence[str], role: str, *, given=None, source: str | None = None) -> list[str] | None:
    """The columns of a redundant set of ``role`` (two or more channels of one quantity), or None.

    ``given`` (``--pressure-columns "P1,P2"``, a comma-separated string or a list) names them; else they
    are found by name: two or more headers with one stem of ``REDUNDANT_STEMS[role]`` and different
    tags (:func:`redundant_tag`), whose header units (if any) fit the role, and no other column with an
    exact name of the role. Anything else (two ``pressure`` columns, ``pressure_Pa`` repeated) is left to
    :func:`match_columns`, which refuses to guess.
    """
    names = [str(n) for n in names]
    option = f"--{role}-columns"
    wanted = _option_list(given)
    if wanted:
        cols = [_pick_by_name(names, w, option, source) for w in wanted]
        if len(set(cols)) < 2:
            raise OptionError(f"names {len(set(cols))} column(s) {cols}; a redundant set needs two or more "
                              "different columns, comma-separated", source=source, field=option)
        for c in cols:
            unit = split_header(c)[1]
            if unit is not None and not is_unit_of(unit, ROLE_DIMENSION[role]):
                raise OptionError(f"column {c!r} has the header unit {unit!r}, not a {ROLE_DIMENSION[role]} unit",
                                  source=source, field=option)
        return list(dict.fromkeys(cols))
    groups: dict[str, list[tuple[str, str]]] = {}
    exact = []
    for n in names:
        if _repeated_of(n, names):
            continue
        base, unit = split_header(n)
        if unit is not None and not is_unit_of(unit, ROLE_DIMENSION[role]):
            continue
        if _role_of(base) == (role, 0):
            exact.append(n)
        st = redundant_tag(base)
        if st and st[0] in REDUNDANT_STEMS[role]:
            groups.setdefault(st[0], []).append((st[1], n))
    sets = [g for g in groups.values() if len(g) >= 2 and len({tag for tag, _ in g}) == len(g)]
    if len(sets) != 1 or exact:
        return None
    return [n for _, n in sets[0]]


def _unit_dimension(text: str) -> str | None:
    """The dimension (time, pressure, force) a unit string converts to, or None."""
    for dim in ("time", "pressure", "force"):
        try:
            conversion(text, dim)
            return dim
        except (UnitError, Exception):  # noqa: BLE001 - pint raises its own errors for non-units
            continue
    return None


def units_row(names: Sequence[str], first_row: Sequence) -> list[str | None] | None:
    """The units of a second header line (a units row under the header), or None when the first
    data row is not one.

    A units row: every cell is empty or text (no numbers), at least one cell holds a time,
    pressure or force unit (``s``, ``psig``, ``lbf``, ``[bar]``, ``(ms)``), and every text cell is
    such a unit or a placeholder (``-``). Returns one entry per column: its unit, or None.
    """
    import math

    out: list[str | None] = []
    found = False
    for name, cell in zip(names, first_row):
        if cell is None or (isinstance(cell, float) and math.isnan(cell)):
            out.append(None)
            continue
        if not isinstance(cell, str):
            return None
        text = cell.strip().strip("()[]").strip()
        if not text or text in ("-", "--"):
            out.append(None)
            continue
        if re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", text):
            return None
        if _unit_dimension(text) is None:
            return None
        out.append(text)
        found = True
    return out if found else None
