"""Motor design files: the YAML schema (CONTRACT.md, 'Motor design') and openMotor ``.ric``.

:func:`load_design` dispatches on the suffix; :func:`parse_design` turns a mapping into a
:class:`srbfdp.motor.Motor`; :func:`save_design` writes YAML that :func:`load_design` reads back
identically; :func:`describe_design` is what ``srbfdp validate`` prints.

Plain numbers are SI; strings with a unit (``"1000 psi"``, ``"2 in"``) are converted with
:func:`srbfdp.units.to_si` in the dimension of the field. Unknown keys are errors that suggest
the closest valid key. Every error is one :class:`srbfdp.errors.DesignError` line naming the
file and the dotted field.
"""

from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
)

from .. import motor as m
from ..errors import DesignError, UnitError
from ..physics import grain as g
from ..physics.gas import vandenkerckhove
from ..units import to_si

#: Universal gas constant. [J/(kmol K)]
R_UNIVERSAL = 8314.462618

# ---------------------------------------------------------------------------------------------
# YAML loading
# ---------------------------------------------------------------------------------------------

_FLOAT_RE = re.compile(
    r"""^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[0-9][0-9_]*[eE][-+]?[0-9]+
    |\.(?:inf|Inf|INF)|[-+]\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class DesignLoader(yaml.SafeLoader):
    """SafeLoader that reads ``4e-05``, ``1e5`` and ``7.0e-3`` as floats (YAML 1.1 wants a dot and a sign)."""


DesignLoader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in list("-+0123456789."):
    DesignLoader.yaml_implicit_resolvers[_first] = [
        (tag, rx) for tag, rx in DesignLoader.yaml_implicit_resolvers.get(_first, []) if tag != "tag:yaml.org,2002:float"
    ]
DesignLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+0123456789."))


def read_yaml(text: str, *, source: str = "", loader=DesignLoader) -> dict:
    """Parse YAML text into a mapping, or raise DesignError (not YAML, empty, not a mapping)."""
    try:
        data = yaml.load(text, Loader=loader)  # noqa: S506 - loader is a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise DesignError(f"not a valid YAML file{where}: {problem}", source=source) from None
    if data is None:
        raise DesignError("the design file is empty", source=source)
    if not isinstance(data, dict):
        raise DesignError(
            f"a design file must be a YAML mapping (name:, propellant:, grain:, nozzle: ...), got a {type(data).__name__}",
            source=source,
        )
    return data


# ---------------------------------------------------------------------------------------------
# Schema
# ---------------------------------------------------------------------------------------------


#: No SI value of a design is this large; beyond it float arithmetic overflows (``x ** 2``).
MAX_MAGNITUDE = 1e15


def _finite(x: float, *, allow_inf: bool = False, what: str = "") -> float:
    """``x`` unless it is NaN, infinite (unless ``allow_inf``) or beyond :data:`MAX_MAGNITUDE`."""
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{what}must be a finite number, got {x}")
    if math.isfinite(x) and abs(x) > MAX_MAGNITUDE:
        raise ValueError(f"{what}{x:g} is outside any physical range (|value| <= {MAX_MAGNITUDE:g} in SI)")
    return x


def _si(dimension: str, *, allow_inf: bool = False):
    def convert(v):
        if v is None:
            return v
        try:
            return _finite(to_si(v, dimension, what="value"), allow_inf=allow_inf)
        except UnitError as exc:
            raise ValueError(exc.message.removeprefix("value: ")) from None

    return BeforeValidator(convert)


def _si_list(dimension: str):
    def convert(v):
        if not isinstance(v, (list, tuple)):
            raise ValueError("expected a list of numbers")
        out = []
        for i, x in enumerate(v):
            try:
                out.append(_finite(to_si(x, dimension, what=f"item {i}"), what=f"item {i}: "))
            except UnitError as exc:
                raise ValueError(exc.message) from None
        return out

    return BeforeValidator(convert)


Density = Annotated[float, _si("density")]
Speed = Annotated[float, _si("speed")]
Pressure = Annotated[float, _si("pressure")]
PressureBound = Annotated[float, _si("pressure", allow_inf=True)]  # p_min/p_max of a tab (.inf)
Length = Annotated[float, _si("length")]
Volume = Annotated[float, _si("volume")]
Temperature = Annotated[float, _si("temperature")]
SpecificHeat = Annotated[float, _si("specific_heat")]
Conductivity = Annotated[float, _si("conductivity")]
SpecificEnergy = Annotated[float, _si("specific_energy")]
Dimensionless = Annotated[float, _si("dimensionless")]
LengthList = Annotated[list[float], _si_list("length")]
AreaList = Annotated[list[float], _si_list("area")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _positive(v, what):
    if isinstance(v, float):
        _finite(v, what=f"{what} ")
    if v is not None and not v > 0:
        raise ValueError(f"{what} must be > 0, got {v}")
    return v


class _RateBase(_Strict):
    a_ref: Speed | None = None  # [m/s] at p_ref
    a: float | None = None  # [m/(s Pa^n)]
    p_ref: Pressure = m.P_REF_DEFAULT
    n: Dimensionless

    @field_validator("n")
    @classmethod
    def _n(cls, v):
        # n < 0 is real over a pressure range (plateau and mesa propellants, KNSB's middle tabs);
        # the quasi-steady chamber is stable for any n < 1
        if v <= -1:
            raise ValueError(f"the pressure exponent must be > -1, got {v}")
        if v >= 1:
            raise ValueError(f"n = {v}: n >= 1 makes the quasi-steady pressure undefined")
        return v

    @field_validator("a_ref", "a", "p_ref")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)


class RateSpec(_RateBase):
    """``{a_ref, p_ref, n}`` (or ``a`` in m/(s Pa^n) instead of ``a_ref``)."""


class TabSpec(_RateBase):
    """One tab of a piecewise law: ``{a_ref, p_ref, n, p_min, p_max}``."""

    p_min: PressureBound = 0.0
    p_max: PressureBound = math.inf


BurnRateSpec = Annotated[
    Union[Annotated[RateSpec, Tag("single")], Annotated[list[TabSpec], Tag("tabs")]],
    Discriminator(lambda v: "tabs" if isinstance(v, (list, tuple)) else "single"),
]


class PropellantSpec(_Strict):
    name: str = ""
    density: Density
    burn_rate: BurnRateSpec
    cstar: Speed | None = None
    gamma: Dimensionless
    flame_temperature: Temperature | None = None
    molar_mass: float | None = None  # [g/mol] = [kg/kmol], only to derive c*
    aluminum_fraction: Dimensionless = 0.0

    @field_validator("density", "cstar", "flame_temperature", "molar_mass")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)

    @field_validator("gamma")
    @classmethod
    def _gamma(cls, v):
        if not v > 1:
            raise ValueError(f"gamma must be > 1, got {v}")
        return v

    @field_validator("aluminum_fraction")
    @classmethod
    def _al(cls, v):
        if not 0 <= v <= 100:
            raise ValueError(f"aluminum_fraction is a mass percentage in [0, 100], got {v}")
        return v


class CurveSpec(_Strict):
    web: LengthList
    area: AreaList


InhibitedEnds = Literal["neither", "top", "bottom", "both"]


def _lower(v):
    return v.lower() if isinstance(v, str) else v


class BatesSpec(_Strict):
    type: Annotated[Literal["bates"], BeforeValidator(_lower)]
    segments: int = Field(1, ge=1)
    outer_diameter: Length
    core_diameter: Length
    length: Length
    inhibited_ends: Annotated[InhibitedEnds, BeforeValidator(_lower)] = "neither"

    @field_validator("outer_diameter", "core_diameter", "length")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)


class FinocylSpec(BatesSpec):
    """openMotor's finocyl: fins of full width ``fin_width`` protruding ``fin_length`` beyond the core."""

    type: Annotated[Literal["finocyl"], BeforeValidator(_lower)]
    fin_count: int = Field(ge=0)
    fin_width: Length = 0.0
    fin_length: Length = 0.0
    map_dim: int = Field(g.MAP_DIM_DEFAULT, ge=50, le=4000)


GeometrySpec = Annotated[
    Union[Annotated[BatesSpec, Tag("bates")], Annotated[FinocylSpec, Tag("finocyl")]],
    Discriminator(lambda v: str(v["type"]).lower() if isinstance(v, dict) and v.get("type") is not None else None),
]


class GrainSpec(_Strict):
    burn_area_curve: CurveSpec | None = None
    geometry: GeometrySpec | None = None
    initial_free_volume: Volume | None = None
    description: str = ""


class AblationSpec(_Strict):
    v_ref: Speed = 0.0
    p_ref: Pressure = m.P_REF_DEFAULT
    beta: Dimensionless = 0.2

    @field_validator("v_ref")
    @classmethod
    def _v(cls, v):
        if v < 0:
            raise ValueError(f"v_ref must be >= 0, got {v}")
        return v


class NozzleSpec(_Strict):
    throat_radius: Length
    exit_radius: Length
    efficiency: Dimensionless = 1.0
    ablation: AblationSpec = AblationSpec()

    @field_validator("throat_radius", "exit_radius")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)

    @field_validator("efficiency")
    @classmethod
    def _eta(cls, v):
        if not 0 < v <= 1:
            raise ValueError(f"efficiency must lie in (0, 1], got {v}")
        return v


class MaterialSpec(_Strict):
    density: Density
    specific_heat: SpecificHeat
    conductivity: Conductivity
    melting_point: Temperature
    latent_heat: SpecificEnergy = 0.0
    initial_temperature: Temperature = 293.15
    burning_velocity: Speed = 0.0
    thickness: Length | None = None

    @field_validator("density", "specific_heat", "conductivity", "melting_point", "initial_temperature", "thickness")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)


class CaseSpec(_Strict):
    metal: MaterialSpec | None = None
    insulator: MaterialSpec | None = None


class FaultSiteSpec(_Strict):
    name: str
    geometry: Literal["circular", "disk_edge"]
    jet_direction: Literal["forward", "aft", "radial"] = "radial"
    disk_radius: Length | None = None
    max_radius: Length | None = None

    @field_validator("disk_radius", "max_radius")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)


class UncertaintySpec(_Strict):
    a_ref: float = Field(0.0, ge=0)
    cstar: float = Field(0.0, ge=0)
    density: float = Field(0.0, ge=0)
    throat_radius: float = Field(0.0, ge=0)
    efficiency: float = Field(0.0, ge=0)
    burn_area: float = Field(0.0, ge=0)
    burn_area_shape: float = Field(0.0, ge=0)
    web_spread: float = Field(0.1, ge=0)


class BaselineSpec(_Strict):
    web: LengthList
    correction: list[float]
    spread: list[float]
    sources: list[str] = []
    thrust_correction: list[float] | None = None


class DesignSpec(_Strict):
    name: str = ""
    propellant: PropellantSpec
    grain: GrainSpec
    nozzle: NozzleSpec
    case: CaseSpec = CaseSpec()
    fault_sites: list[FaultSiteSpec] = []
    ambient_pressure: Pressure = 101325.0
    uncertainty: UncertaintySpec = UncertaintySpec()
    baseline: BaselineSpec | None = None
    calibration: dict[str, Any] | None = None  # provenance, free-form, ignored by the physics

    @field_validator("ambient_pressure")
    @classmethod
    def _pa(cls, v):
        if v < 0:
            raise ValueError(f"ambient_pressure must be >= 0, got {v}")
        return v


_TAGS = {"single", "tabs", "bates", "finocyl"}


def _models_in(annotation) -> list[type[BaseModel]]:
    """BaseModel classes reachable in a type annotation (through Optional, Union, list, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out = []
    for arg in get_args(annotation):
        out.extend(_models_in(arg))
    if get_origin(annotation) is None and not out:
        return []
    return out


def _suggest(loc: tuple) -> str:
    """For an unknown key at ``loc``, the closest valid key of the model it was found in."""
    models: list[type[BaseModel]] = [DesignSpec]
    for part in loc[:-1]:
        if isinstance(part, int) or part in _TAGS:
            continue
        nxt = []
        for mod in models:
            if part in mod.model_fields:
                nxt.extend(_models_in(mod.model_fields[part].annotation))
        models = nxt or models
    tag = next((p for p in loc if p in ("bates", "finocyl")), None)
    if tag:
        models = [BatesSpec if tag == "bates" else FinocylSpec]
    valid = sorted({f for mod in models for f in mod.model_fields})
    close = difflib.get_close_matches(str(loc[-1]), valid, n=1, cutoff=0.6)
    if close:
        return f"unknown field; did you mean {close[0]!r}?"
    return f"unknown field; valid fields here: {', '.join(valid)}"


_PLAIN_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")


def _dotted(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _TAGS:
            continue
        else:
            key = str(part)
            if not _PLAIN_KEY.match(key):  # an odd key ('', spaces, a newline): quoted, visible, one line
                key = repr(key)
            out += ("." if out else "") + key
    return out


def _first_error(exc: ValidationError, source: str) -> DesignError:
    errors = exc.errors()
    # a misspelt key usually also makes a required one "missing": report the misspelling
    e = next((x for x in errors if x["type"] == "extra_forbidden"), errors[0])
    loc = tuple(e.get("loc", ()))
    if e["type"] == "extra_forbidden":
        msg = _suggest(loc)
    elif e["type"] == "missing":
        msg = "required field is missing"
    elif e["type"] == "union_tag_invalid":
        ctx = e.get("ctx", {})
        msg = f"unknown type {ctx.get('tag')!r}; supported: {ctx.get('expected_tags')}"
    elif e["type"] == "union_tag_not_found":
        msg = "a 'type' is required (bates or finocyl)"
    else:
        msg = e["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        msg = re.sub(r" or instance of \w+", "", msg)
        if e["type"] in ("float_parsing", "float_type"):
            msg += f" (got {e.get('input')!r})"
    more = len(errors) - 1
    if more:
        msg += f" (and {more} more error{'s' if more > 1 else ''})"
    return DesignError(msg, source=source or None, field=_dotted(loc) or None)


# ---------------------------------------------------------------------------------------------
# Spec -> Motor
# ---------------------------------------------------------------------------------------------


def cstar_from_thermo(flame_temperature: float, molar_mass: float, gamma: float) -> float:
    """Characteristic velocity from thermochemistry [m/s] (MODEL.md symbols).

    .. math:: c^* = \\frac{\\sqrt{R_g T_0}}{\\Gamma(\\gamma)}, \\quad R_g = \\frac{8314.462618}{M}

    Parameters
    ----------
    flame_temperature : float
        T0. [K]
    molar_mass : float
        M of the combustion products. [g/mol]
    gamma : float
        Ratio of specific heats. [-]
    """
    return float(math.sqrt(R_UNIVERSAL / molar_mass * flame_temperature) / vandenkerckhove(gamma))


def check_tabs(tabs, *, source="", field="propellant.burn_rate") -> tuple[m.BurnRateTab, ...]:
    """Tabs sorted by p_min, checked contiguous (p_max of one = p_min of the next) and non-empty."""
    tabs = sorted(tabs, key=lambda t: t.p_min)
    for i, t in enumerate(tabs):
        if not t.p_max > t.p_min:
            raise DesignError(f"tab {i}: p_max ({t.p_max:g} Pa) must exceed p_min ({t.p_min:g} Pa)", source=source, field=field)
    for i in range(len(tabs) - 1):
        a, b = tabs[i].p_max, tabs[i + 1].p_min
        if not math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-3):
            what = "overlap" if b < a else "leave a gap"
            raise DesignError(
                f"tabs {i} and {i + 1} {what}: p_max {a:g} Pa vs p_min {b:g} Pa; the pressure ranges must be contiguous",
                source=source,
                field=field,
            )
    return tuple(tabs)


def _tab(spec: _RateBase, *, source, field) -> m.BurnRateTab:
    if (spec.a_ref is None) == (spec.a is None):
        raise DesignError("give exactly one of a_ref [m/s at p_ref] or a [m/(s Pa^n)]", source=source, field=field)
    a_ref = spec.a_ref if spec.a_ref is not None else spec.a * spec.p_ref**spec.n
    kw = {}
    if isinstance(spec, TabSpec):
        kw = {"p_min": spec.p_min, "p_max": spec.p_max}
    return m.BurnRateTab(a_ref=float(a_ref), n=float(spec.n), p_ref=float(spec.p_ref), **kw)


def _check_curve(web, area, *, source, field):
    web = np.asarray(web, dtype=float)
    area = np.asarray(area, dtype=float)
    if len(web) != len(area):
        raise DesignError(f"web has {len(web)} points but area has {len(area)}; they must match", source=source, field=field)
    if len(web) < 2:
        raise DesignError("the burn-area curve needs at least 2 points", source=source, field=field + ".web")
    if not np.all(np.isfinite(web)) or not np.all(np.isfinite(area)):
        raise DesignError("web and area must be finite numbers", source=source, field=field)
    if web[0] != 0.0:
        raise DesignError(f"web must start at 0, starts at {web[0]:g} m", source=source, field=field + ".web")
    bad = np.nonzero(np.diff(web) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise DesignError(
            f"web must be strictly increasing (item {i + 1}: {web[i + 1]:g} m after {web[i]:g} m)", source=source, field=field + ".web"
        )
    neg = np.nonzero(area < 0)[0]
    if neg.size:
        raise DesignError(f"areas must be >= 0 (item {int(neg[0])}: {area[neg[0]]:g} m2)", source=source, field=field + ".area")
    return web, area


def _grain(spec: GrainSpec, *, source) -> m.Grain:
    if (spec.burn_area_curve is None) == (spec.geometry is None):
        raise DesignError("give exactly one of burn_area_curve or geometry", source=source, field="grain")
    if spec.burn_area_curve is not None:
        web, area = _check_curve(spec.burn_area_curve.web, spec.burn_area_curve.area, source=source, field="grain.burn_area_curve")
        if spec.initial_free_volume is None:
            raise DesignError(
                "required with a burn_area_curve (the free volume at R = 0) [m3]", source=source, field="grain.initial_free_volume"
            )
        v0 = spec.initial_free_volume
        desc = spec.description or f"burn-area table of {len(web)} points"
    else:
        geo = spec.geometry
        if geo.core_diameter >= geo.outer_diameter:
            raise DesignError(
                f"core_diameter ({geo.core_diameter:g} m) must be smaller than outer_diameter ({geo.outer_diameter:g} m)",
                source=source,
                field="grain.geometry.core_diameter",
            )
        if geo.type == "bates":
            web, area = g.bates_curve(geo.outer_diameter, geo.core_diameter, geo.length, geo.segments, geo.inhibited_ends)
            v0_geo = g.bates_free_volume(geo.core_diameter, geo.length, geo.segments)
            kind = "BATES"
        else:
            if geo.fin_count and (geo.fin_width <= 0 or geo.fin_length <= 0):
                raise DesignError("fins need fin_width > 0 and fin_length > 0", source=source, field="grain.geometry")
            web, area, v0_geo = g.finocyl_curve(
                geo.outer_diameter,
                geo.core_diameter,
                geo.length,
                geo.fin_count,
                geo.fin_width,
                geo.fin_length,
                geo.segments,
                geo.inhibited_ends,
                map_dim=geo.map_dim,
            )
            kind = f"finocyl ({geo.fin_count} fins)"
        v0 = spec.initial_free_volume if spec.initial_free_volume is not None else v0_geo
        desc = spec.description or (
            f"{geo.segments} x {kind}, D {geo.outer_diameter * 1e3:.1f} mm, core {geo.core_diameter * 1e3:.1f} mm, "
            f"L {geo.length * 1e3:.1f} mm, inhibited ends: {geo.inhibited_ends}"
        )
    if not v0 > 0:
        raise DesignError(f"must be > 0, got {v0:g} m3", source=source, field="grain.initial_free_volume")
    return m.Grain(web=np.asarray(web, float), area=np.asarray(area, float), initial_free_volume=float(v0), description=desc)


def _material(spec: MaterialSpec | None) -> m.Material | None:
    return None if spec is None else m.Material(**spec.model_dump())


def parse_design(mapping: dict, source: str = "") -> m.Motor:
    """Build a :class:`~srbfdp.motor.Motor` from a design mapping (the YAML schema).

    Raises
    ------
    DesignError
        One line ``<source>: <dotted.field>: <what is wrong>`` for the first problem.
    """
    if not isinstance(mapping, dict):
        raise DesignError("a design must be a mapping", source=source or None)
    try:
        spec = DesignSpec.model_validate(mapping)
    except ValidationError as exc:
        raise _first_error(exc, source) from None
    src = source or None

    # propellant
    p = spec.propellant
    if isinstance(p.burn_rate, list):
        if not p.burn_rate:
            raise DesignError("the list of burn-rate tabs is empty", source=src, field="propellant.burn_rate")
        tabs = [_tab(t, source=src, field=f"propellant.burn_rate[{i}]") for i, t in enumerate(p.burn_rate)]
        law = m.BurnRateLaw(check_tabs(tabs, source=src))
    else:
        law = m.BurnRateLaw((_tab(p.burn_rate, source=src, field="propellant.burn_rate"),))
    cstar = p.cstar
    if cstar is None:
        if p.flame_temperature is None or p.molar_mass is None:
            raise DesignError(
                "required (or give flame_temperature [K] and molar_mass [g/mol] to derive it)", source=src, field="propellant.cstar"
            )
        cstar = cstar_from_thermo(p.flame_temperature, p.molar_mass, p.gamma)
    prop = m.Propellant(
        density=p.density,
        burn_rate=law,
        cstar=float(cstar),
        gamma=p.gamma,
        flame_temperature=p.flame_temperature,
        aluminum_fraction=p.aluminum_fraction,
        name=p.name,
    )

    grain = _grain(spec.grain, source=src)

    n = spec.nozzle
    if n.exit_radius < n.throat_radius:
        raise DesignError(
            f"exit_radius ({n.exit_radius:g} m) is smaller than throat_radius ({n.throat_radius:g} m)", source=src, field="nozzle.exit_radius"
        )
    nozzle = m.Nozzle(
        throat_radius=n.throat_radius,
        exit_radius=n.exit_radius,
        efficiency=n.efficiency,
        ablation=m.Ablation(**n.ablation.model_dump()),
    )

    sites = []
    seen = set()
    for i, s in enumerate(spec.fault_sites):
        field = f"fault_sites[{i}]"
        if s.name in seen:
            raise DesignError(f"duplicate fault site name {s.name!r}", source=src, field=field + ".name")
        seen.add(s.name)
        if s.geometry == "disk_edge" and s.disk_radius is None:
            raise DesignError("a disk_edge site needs disk_radius [m]", source=src, field=field + ".disk_radius")
        sites.append(m.FaultSite(**s.model_dump()))

    baseline = None
    if spec.baseline is not None:
        b = spec.baseline
        if not (len(b.web) == len(b.correction) == len(b.spread)):
            raise DesignError(
                f"web, correction and spread must have the same length (got {len(b.web)}, {len(b.correction)}, {len(b.spread)})",
                source=src,
                field="baseline",
            )
        if len(b.web) < 1 or np.any(np.diff(b.web) <= 0):
            raise DesignError("web must be non-empty and strictly increasing", source=src, field="baseline.web")
        if b.thrust_correction is not None and len(b.thrust_correction) != len(b.web):
            raise DesignError("thrust_correction must have the length of web", source=src,
                              field="baseline.thrust_correction")
        if not (np.all(np.isfinite(b.correction)) and np.all(np.asarray(b.correction) > 0)):
            raise DesignError("correction must be finite and > 0", source=src, field="baseline.correction")
        baseline = m.Baseline(
            web=np.asarray(b.web, float),
            correction=np.asarray(b.correction, float),
            spread=np.asarray(b.spread, float),
            sources=tuple(b.sources),
            thrust_correction=None if b.thrust_correction is None else np.asarray(b.thrust_correction, float),
        )

    name = spec.name or (Path(source).stem if source else "motor")
    return m.Motor(
        name=name,
        propellant=prop,
        grain=grain,
        nozzle=nozzle,
        case=m.Case(metal=_material(spec.case.metal), insulator=_material(spec.case.insulator)),
        fault_sites=tuple(sites),
        ambient_pressure=spec.ambient_pressure,
        uncertainty=m.Uncertainty(**spec.uncertainty.model_dump()),
        baseline=baseline,
        source=str(source),
    )


def load_design(path) -> m.Motor:
    """Read a motor design: ``.yaml``/``.yml`` (this schema) or ``.ric`` (openMotor)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".ric":
        from .ric import load_ric

        return load_ric(path)
    if suffix not in (".yaml", ".yml"):
        raise DesignError(f"unknown design file type {path.suffix!r}; expected .yaml, .yml or .ric", source=str(path))
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignError("file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DesignError(f"cannot read the file: {exc}", source=str(path)) from None
    return parse_design(read_yaml(text, source=str(path)), source=str(path))


# ---------------------------------------------------------------------------------------------
# Motor -> YAML
# ---------------------------------------------------------------------------------------------


def _f(x):
    return None if x is None else float(x)


def _material_dict(mat: m.Material | None):
    if mat is None:
        return None
    d = {k: _f(v) for k, v in mat.__dict__.items()}
    if d["thickness"] is None:
        del d["thickness"]
    return d


def design_to_dict(motor: m.Motor) -> dict:
    """The design mapping of a Motor (plain Python floats, SI); :func:`parse_design` inverts it."""
    p = motor.propellant
    tabs = [
        {"a_ref": _f(t.a_ref), "p_ref": _f(t.p_ref), "n": _f(t.n), "p_min": _f(t.p_min), "p_max": _f(t.p_max)} for t in p.burn_rate.tabs
    ]
    if p.burn_rate.is_single:
        t = p.burn_rate.tabs[0]
        burn_rate = {"a_ref": _f(t.a_ref), "p_ref": _f(t.p_ref), "n": _f(t.n)}
        if t.p_min != 0.0 or t.p_max != math.inf:
            burn_rate = [tabs[0]]
    else:
        burn_rate = tabs
    prop = {"name": p.name, "density": _f(p.density), "burn_rate": burn_rate, "cstar": _f(p.cstar), "gamma": _f(p.gamma)}
    if p.flame_temperature is not None:
        prop["flame_temperature"] = _f(p.flame_temperature)
    if p.aluminum_fraction:
        prop["aluminum_fraction"] = _f(p.aluminum_fraction)
    gr = motor.grain
    out = {
        "name": motor.name,
        "propellant": prop,
        "grain": {
            "burn_area_curve": {"web": [float(x) for x in gr.web], "area": [float(x) for x in gr.area]},
            "initial_free_volume": _f(gr.initial_free_volume),
            "description": gr.description,
        },
        "nozzle": {
            "throat_radius": _f(motor.nozzle.throat_radius),
            "exit_radius": _f(motor.nozzle.exit_radius),
            "efficiency": _f(motor.nozzle.efficiency),
            "ablation": {k: _f(v) for k, v in motor.nozzle.ablation.__dict__.items()},
        },
    }
    case = {k: _material_dict(getattr(motor.case, k)) for k in ("metal", "insulator")}
    case = {k: v for k, v in case.items() if v is not None}
    if case:
        out["case"] = case
    if motor.fault_sites:
        out["fault_sites"] = [
            {
                k: (_f(v) if k in ("disk_radius", "max_radius") else v)
                for k, v in s.__dict__.items()
                if not (k in ("disk_radius", "max_radius") and v is None)
            }
            for s in motor.fault_sites
        ]
    out["ambient_pressure"] = _f(motor.ambient_pressure)
    unc = {k: _f(v) for k, v in motor.uncertainty.__dict__.items()}
    if any(unc.values()):
        out["uncertainty"] = unc
    if motor.baseline is not None:
        b = motor.baseline
        out["baseline"] = {
            "web": [float(x) for x in b.web],
            "correction": [float(x) for x in b.correction],
            "spread": [float(x) for x in b.spread],
            "sources": list(b.sources),
        }
        if b.thrust_correction is not None:
            out["baseline"]["thrust_correction"] = [float(x) for x in b.thrust_correction]
    return out


def save_design(motor: m.Motor, path, *, comments: str | None = None, extra: dict | None = None) -> Path:
    """Write ``motor`` as a YAML design that :func:`load_design` reads back identically.

    Parameters
    ----------
    motor : Motor
        The design.
    path : str or Path
        Target ``.yaml`` file (written via a temporary file beside it, then renamed).
    comments : str, optional
        Text written as ``#`` comment lines at the top.
    extra : dict, optional
        Further top-level blocks, e.g. ``{"calibration": {...}}`` (provenance; must be keys the
        schema accepts, so the file stays loadable).
    """
    path = Path(path)
    data = design_to_dict(motor)
    if extra:
        unknown = set(extra) - set(DesignSpec.model_fields)
        if unknown:
            raise DesignError(f"extra blocks {sorted(unknown)} are not part of the design schema", source=str(path))
        data.update(_plain(extra))
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    if comments:
        text = "".join(f"# {line}\n" if line else "#\n" for line in comments.splitlines()) + text
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def _plain(x):
    """numpy scalars/arrays and tuples to plain Python for safe_dump."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_plain(v) for v in x.tolist()]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    return x


# ---------------------------------------------------------------------------------------------
# Human description
# ---------------------------------------------------------------------------------------------

_PSI = 6894.757293168
_INCH = 0.0254
_LBF = 4.4482216152605


def quasi_steady_pressure(motor: m.Motor, web) -> np.ndarray:
    """Quasi-steady chamber pressure along the web [Pa] (MODEL.md, quasi-steady limit).

    .. math:: p = \\left(\\frac{a \\rho_p c^* S_b}{s_t}\\right)^{1/(1-n)}, \\quad a = a_{ref} p_{ref}^{-n}

    With tabs, each tab's solution is kept where it falls in that tab's pressure range
    (below the first range the first tab applies, above the last the last tab).

    Parameters
    ----------
    motor : Motor
        The design (throat at its initial radius, no hole).
    web : array_like
        Burnt web R. [m]
    """
    R = np.asarray(web, dtype=float)
    sb = motor.grain.burn_area(R)
    k = motor.propellant.density * motor.propellant.cstar * sb / motor.nozzle.throat_area
    tabs = motor.propellant.burn_rate.tabs
    p = np.full(R.shape, np.nan)
    for i, t in enumerate(tabs):  # loop over a few tabs
        a = t.a_ref / t.p_ref**t.n
        cand = (a * k) ** (1.0 / (1.0 - t.n))
        lo = -np.inf if i == 0 else t.p_min
        hi = np.inf if i == len(tabs) - 1 else t.p_max
        ok = np.isnan(p) & (cand >= lo) & (cand < hi)
        p = np.where(ok, cand, p)
    # no consistent tab (a discontinuous law): the lower tab's edge
    if np.any(np.isnan(p)):
        edges = np.array([t.p_min for t in tabs[1:]])
        p = np.where(np.isnan(p), edges[np.clip(np.searchsorted(edges, 0.0), 0, len(edges) - 1)], p)
    return p


def burn_time_estimate(motor: m.Motor, n_points: int = 2000, cutoff: float = 0.1) -> float:
    r"""Quasi-steady burn time [s] until the pressure falls below ``cutoff`` of its maximum.

    .. math:: t_b = \int_0^{R_c} \frac{dR}{r_b(p(R))}

    R_c is the last web where the quasi-steady pressure is at least ``cutoff`` times its
    maximum: a sliver tail-off (finocyl) burns at a vanishing pressure and would otherwise count
    for seconds (openMotor likewise ends the burn at 10 % of the peak thrust).

    Parameters
    ----------
    motor : Motor
        The design.
    n_points : int
        Web points of the integration. [-]
    cutoff : float
        Fraction of the peak pressure that ends the burn. [-]
    """
    R = np.linspace(0.0, motor.grain.web_thickness, n_points)
    p = quasi_steady_pressure(motor, R)
    rb = motor.propellant.burn_rate.rate(p)
    inv = 1.0 / np.maximum(rb, 1e-12)
    t = np.concatenate(([0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(R))))
    last = int(np.nonzero(p >= cutoff * np.max(p))[0][-1])
    return float(t[last])


def _p(x):
    return f"{x / 1e6:.3f} MPa ({x / _PSI:.0f} psi)"


def _len(x):
    return f"{x * 1e3:.2f} mm ({x / _INCH:.3f} in)"


def _area(x):
    return f"{x:.5g} m2 ({x / _INCH**2:.2f} in2)"


def describe_design(motor: m.Motor) -> str:
    """Multi-line text of what the design says, SI with psi/in for pressures and lengths."""
    p, gr, nz = motor.propellant, motor.grain, motor.nozzle
    L = [f"Motor {motor.name!r}" + (f"  (from {motor.source})" if motor.source else "")]
    L.append(f"Propellant {p.name or ''}".rstrip())
    L.append(f"  density           {p.density:.1f} kg/m3")
    for i, t in enumerate(p.burn_rate.tabs):
        rng = "" if p.burn_rate.is_single else f"  for {t.p_min / 1e6:.3g}-{t.p_max / 1e6:.3g} MPa"
        L.append(
            f"  burn rate{'' if p.burn_rate.is_single else f' tab {i}'}       r_b = {t.a_ref * 1e3:.4g} mm/s "
            f"({t.a_ref / _INCH:.4g} in/s) x (p / {_p(t.p_ref)})^{t.n:.4g}{rng}"
        )
    L.append(f"  c*                {p.cstar:.1f} m/s ({p.cstar / 0.3048:.0f} ft/s)")
    L.append(f"  gamma             {p.gamma:.4g}   (Gamma = {p.Gamma:.4f}, R_g T0 = {p.rgt0:.4g} J/kg)")
    if p.flame_temperature is not None:
        L.append(f"  flame temperature {p.flame_temperature:.0f} K")
    if p.aluminum_fraction:
        L.append(f"  aluminum          {p.aluminum_fraction:.3g} % by mass")
    L.append("Grain " + gr.description)
    L.append(f"  web thickness     {_len(gr.web_thickness)}   ({len(gr.web)} points)")
    L.append(
        f"  burn area S_b     {_area(gr.area[0])} at R = 0; min {gr.area.min():.5g}, max {gr.area.max():.5g} m2"
    )
    L.append(f"  free volume V0    {gr.initial_free_volume:.5g} m3 ({gr.initial_free_volume / _INCH**3:.1f} in3)")
    mass = gr.propellant_volume * p.density
    L.append(f"  propellant        {gr.propellant_volume:.5g} m3, {mass:.3f} kg ({mass / 0.45359237:.2f} lb)")
    L.append("Nozzle")
    L.append(f"  throat radius     {_len(nz.throat_radius)}   (A_t = {_area(nz.throat_area)})")
    L.append(f"  exit radius       {_len(nz.exit_radius)}   (expansion ratio {nz.exit_area / nz.throat_area:.3f})")
    L.append(f"  efficiency        {nz.efficiency:.3g}")
    ab = nz.ablation
    L.append(
        f"  ablation          v_ref = {ab.v_ref:.3g} m/s ({ab.v_ref / _INCH:.3g} in/s) at {_p(ab.p_ref)}, beta = {ab.beta:.3g}"
    )
    for role in ("metal", "insulator"):
        mat = getattr(motor.case, role)
        if mat is not None:
            L.append(
                f"Case {role:9s} rho {mat.density:.0f} kg/m3, c {mat.specific_heat:.0f} J/(kg K), k {mat.conductivity:.3g} W/(m K), "
                f"T_mel {mat.melting_point:.0f} K, q_m {mat.latent_heat:.3g} J/kg, T_0 {mat.initial_temperature:.1f} K"
                + (f", thickness {_len(mat.thickness)}" if mat.thickness else "")
            )
    if motor.fault_sites:
        L.append("Fault sites")
        for s in motor.fault_sites:
            extra = ""
            if s.disk_radius is not None:
                extra += f", disk radius {_len(s.disk_radius)}"
            if s.max_radius is not None:
                extra += f", max radius {_len(s.max_radius)}"
            L.append(f"  {s.name}: {s.geometry}, jet {s.jet_direction} (axial sign {s.axial_sign:+.0f}){extra}")
    L.append(f"Ambient pressure    {motor.ambient_pressure:.0f} Pa ({motor.ambient_pressure / _PSI:.2f} psi)")
    R = np.linspace(0.0, gr.web_thickness, 400)
    pq = quasi_steady_pressure(motor, R)
    mid = float(quasi_steady_pressure(motor, 0.5 * gr.web_thickness))
    L.append("Quasi-steady estimate (initial throat, no hole)")
    L.append(f"  Kn = S_b/A_t      {gr.area[0] / nz.throat_area:.1f} at R = 0, max {gr.area.max() / nz.throat_area:.1f}")
    L.append(f"  pressure          {_p(pq[0])} at R = 0, {_p(mid)} at mid-web, max {_p(float(np.max(pq)))}")
    L.append(f"  burn time         {burn_time_estimate(motor):.2f} s (until p < 10 % of its maximum)")
    if motor.baseline is not None:
        b = motor.baseline
        L.append(
            f"Baseline k(R)       {len(b.web)} points, k in [{b.correction.min():.4f}, {b.correction.max():.4f}]"
            + (f", from {', '.join(b.sources)}" if b.sources else "")
        )
    unc = {k: v for k, v in motor.uncertainty.__dict__.items() if v}
    if unc:
        L.append("Uncertainty (1 sigma) " + ", ".join(f"{k} {v:.2%}" for k, v in unc.items()))
    return "\n".join(L)
