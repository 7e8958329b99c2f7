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
from ..units import SI_UNITS, conversion, is_unit_of

#: role -> dimension of its values
ROLE_DIMENSION = {"time": "time", "pressure": "pressure", "thrust": "force"}

#: role -> header names (normalised: lower case, ``_``/``-`` as spaces) recognised exactly
ROLE_NAMES = {
    "time": {"time", "t", "times", "timestamp", "time stamp", "elapsed time", "elapsed", "relative time", "time elapsed"},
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
) -> tuple[dict[str, tuple[str, str | None]], list[str]]:
    """Like :func:`find_columns`, also returning human-readable notes on the choices made."""
    from ..errors import FiringFileError

    overrides = dict(overrides or {})
    names = [str(n) for n in names]
    notes: list[str] = []
    parsed = {n: split_header(n) for n in names}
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
        best = min(t for t, _ in cands)
        top = [n for t, n in cands if t == best]
        if best == 2 and len(top) > 1:
            continue  # several columns only known by their unit: do not guess
        chosen[role] = top[0]
        if best == 2:
            notes.append(f"{role}: column {top[0]!r} chosen by its unit alone")
        if len(top) > 1:
            notes.append(
                f"{role}: several candidate columns {top}; used {top[0]!r} "
                f"(pick another with --{role}-col)"
            )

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
