"""Unit strings at the edge: everything inside the package is SI.

pint does the conversion; this module only knows the dimensions the tool needs and the
spellings test engineers write in headers and design files (``psi``, ``psia``, ``lbf``,
``in``, ``in^2``, ``ms``, ``MPa``, ``bar``, ``kgf`` ...).
"""

from __future__ import annotations

import re
from functools import lru_cache

from .errors import UnitError

#: SI unit of each dimension the tool converts to.
SI_UNITS = {
    "time": "s",
    "pressure": "Pa",
    "force": "N",
    "length": "m",
    "area": "m**2",
    "volume": "m**3",
    "density": "kg/m**3",
    "speed": "m/s",
    "temperature": "K",
    "specific_heat": "J/(kg*K)",
    "conductivity": "W/(m*K)",
    "specific_energy": "J/kg",
    "mass": "kg",
    "dimensionless": "",
}

# Spellings pint does not know, or knows differently, mapped to pint expressions.
_ALIASES = {
    "psia": "psi",
    "psig": "psi",
    "psi": "psi",
    "bar": "bar",
    "bara": "bar",
    "barg": "bar",
    "mbar": "mbar",
    # upper-case headers (TIME (S), PC (PSI)) must not read as siemens or megasiemens
    "s": "s",
    "ms": "ms",
    "us": "us",
    "lbf": "lbf",
    "lbs": "lbf",
    "lb": "lbf",
    "kgf": "kgf",
    "n": "N",
    "kn": "kN",
    "pa": "Pa",
    "kpa": "kPa",
    "mpa": "MPa",
    "gpa": "GPa",
    "hpa": "hPa",
    "sec": "s",
    "secs": "s",
    "msec": "ms",
    "usec": "us",
    "atm": "atm",
    "in": "inch",
    "inch": "inch",
    "inches": "inch",
    "degc": "degC",
    "degf": "degF",
    "c": "degC",
    "k": "K",
}

_NUMBER_UNIT = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*)?\s*$"
)


@lru_cache(maxsize=1)
def _registry():
    import pint

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


def _normalise(unit: str) -> str:
    u = unit.strip()
    u = u.replace("²", "**2").replace("³", "**3").replace("^", "**")
    key = u.lower()
    if key in _ALIASES:
        return _ALIASES[key]
    # in2, in^2, m2, mm3 ...
    m = re.fullmatch(r"([a-zA-Z]+?)(?:\*\*)?([23])", u)
    if m:
        base = _ALIASES.get(m.group(1).lower(), m.group(1))
        return f"{base}**{m.group(2)}"
    # words made of aliases: "lbf*s", "in/s"
    return re.sub(r"[A-Za-z]+", lambda w: _ALIASES.get(w.group(0).lower(), w.group(0)), u)


@lru_cache(maxsize=512)
def conversion(unit: str, dimension: str) -> tuple[float, float]:
    """Scale and offset that take a value in ``unit`` to SI: ``si = scale * value + offset``.

    Parameters
    ----------
    unit : str
        A unit string as written by a user (``"psi"``, ``"MPa"``, ``"ms"``, ``"in^2"``).
    dimension : str
        One of :data:`SI_UNITS`.

    Raises
    ------
    UnitError
        When the unit is unknown or of another dimension.
    """
    if dimension not in SI_UNITS:
        raise ValueError(f"unknown dimension {dimension!r}")
    ureg = _registry()
    target = SI_UNITS[dimension]
    try:
        q0 = ureg.Quantity(0.0, _normalise(unit))
        q1 = ureg.Quantity(1.0, _normalise(unit))
        v0 = q0.to(target).magnitude if target else q0.to("dimensionless").magnitude
        v1 = q1.to(target).magnitude if target else q1.to("dimensionless").magnitude
    except Exception as exc:  # pint raises several unrelated types
        raise UnitError(
            f"unit {unit!r} is not a {dimension} unit (expected something like {target or '1'})"
        ) from exc
    return float(v1 - v0), float(v0)


def is_unit_of(unit: str, dimension: str) -> bool:
    """True when ``unit`` converts to ``dimension``."""
    try:
        conversion(unit, dimension)
    except UnitError:
        return False
    return True


def to_si(value, dimension: str, *, what: str = "value") -> float:
    """A number or a string with a unit (``"250ms"``, ``"2 in"``, ``"1000 psi"``) in SI.

    Plain numbers (and numeric strings such as ``"4e-05"``) are taken as SI already.
    """
    if isinstance(value, bool):
        raise UnitError(f"{what}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise UnitError(f"{what}: expected a number or a string with a unit, got {value!r}")
    m = _NUMBER_UNIT.match(value)
    if not m:
        raise UnitError(f"{what}: cannot read {value!r} as a number with a unit")
    number = float(m.group(1))
    unit = (m.group(2) or "").strip()
    if not unit:
        return number
    try:
        scale, offset = conversion(unit, dimension)
    except UnitError as exc:
        raise UnitError(f"{what}: {exc.message}") from None
    return scale * number + offset
