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

# ---- fixed factors: the SI value of one unit --------------------------------------------------
# For display (reports, the screen) and the few formulas written in US customary units. Input
# strings go through pint (:func:`conversion`); these are the same exact definitions, named once.

#: 1 in = 0.0254 m exactly (international yard and pound, 1959). [m]
INCH = 0.0254
#: 1 in^2 = 6.4516e-4 m^2. [m^2]
IN2 = INCH**2
#: 1 in^3 = 1.6387064e-5 m^3. [m^3]
IN3 = INCH**3
#: 1 lb (avoirdupois pound) = 0.45359237 kg exactly (1959). [kg]
LB = 0.45359237
#: 1 lbf = 1 lb x standard gravity 9.80665 m/s^2 = 4.4482216152605 N exactly. [N]
LBF = 4.4482216152605
#: 1 psi = 1 lbf / in^2 = 6894.757... Pa. [Pa]
PSI = LBF / IN2
#: 1 MPa = 1e6 Pa. [Pa]
MPA = 1.0e6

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


#: Units of header and design files with exact SI factors (by definition: 1 lbf = 0.45359237 kg x
#: 9.80665 m/s^2, 1 in = 0.0254 m), converted without loading pint (whose registry takes most of a
#: second to build): normalised spelling -> (dimension, scale to SI). Equal to pint's factors.
_EXACT = {
    "s": ("time", 1.0), "ms": ("time", 1e-3), "us": ("time", 1e-6),
    "Pa": ("pressure", 1.0), "hPa": ("pressure", 1e2), "kPa": ("pressure", 1e3), "MPa": ("pressure", 1e6),
    "GPa": ("pressure", 1e9), "bar": ("pressure", 1e5), "mbar": ("pressure", 1e2),
    "psi": ("pressure", 0.45359237 * 9.80665 / 0.0254**2),
    "N": ("force", 1.0), "kN": ("force", 1e3), "lbf": ("force", 0.45359237 * 9.80665), "kgf": ("force", 9.80665),
}
#: Logger channel units of no dimension the tool converts (volts, amperes, hertz): never a time,
#: pressure or force, so a header such as ``aux01_V`` is ruled out without loading pint.
_OTHER = {"V", "mV", "uV", "kV", "A", "mA", "Hz", "kHz", "ohm"}


def _exact(unit: str, dimension: str) -> tuple[float, float] | None:
    """(scale, 0) of a unit in :data:`_EXACT`; UnitError when it is known to be of another dimension;
    None when pint must decide."""
    key = _normalise(unit)
    if key in _EXACT:
        dim, scale = _EXACT[key]
        if dim == dimension:
            return scale, 0.0
    elif key not in _OTHER or dimension == "dimensionless":
        return None
    raise UnitError(f"unit {unit!r} is not a {dimension} unit (expected something like {SI_UNITS[dimension] or '1'})")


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
    fast = _exact(unit, dimension)
    if fast is not None:
        return fast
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


#: role -> dimension of its values
ROLE_DIMENSION = {"time": "time", "pressure": "pressure", "thrust": "force"}


#: units a test engineer's logger writes, per dimension: what a unit mix-up is likely to be
COMMON_UNITS = {
    "pressure": ("Pa", "kPa", "MPa", "bar", "psi"),
    "force": ("N", "kN", "lbf", "kgf"),
    "time": ("s", "ms", "us"),
}


def unit_guesses(value_si: float, unit_read: str | None, role: str, lo: float, hi: float) -> list[str]:
    """Units in which a value read as ``unit_read`` (None: SI) would lie in ``[lo, hi]`` (SI), best first.

    The value's raw number is ``value_si`` back in ``unit_read``; each of :data:`COMMON_UNITS`
    other than the one read is tried, and those that land in the range are returned, the one
    closest to the range's geometric middle first. Offsets (gauge, degrees) are ignored: this
    is about orders of magnitude.
    """
    import math

    dim = ROLE_DIMENSION[role]
    try:
        scale_read = conversion(unit_read, dim)[0] if unit_read else 1.0
    except UnitError:
        return []
    if not (math.isfinite(value_si) and value_si > 0 and scale_read > 0):
        return []
    raw = value_si / scale_read
    mid = math.sqrt(lo * hi)
    out = []
    for u in COMMON_UNITS[dim]:
        scale = conversion(u, dim)[0]
        if math.isclose(scale, scale_read, rel_tol=1e-9):  # the unit read (psig is psi here)
            continue
        v = raw * scale
        if lo <= v <= hi:
            out.append((abs(math.log(v / mid)), u))
    return [u for _, u in sorted(out)]
