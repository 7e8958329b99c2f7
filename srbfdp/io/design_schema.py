"""The YAML design schema (docs/cli.md, 'Motor design') as pydantic models, and its error messages.

Plain numbers are SI; strings with a unit (``"1000 psi"``, ``"2 in"``) are converted with
:func:`srbfdp.units.to_si` in the dimension of the field. Unknown keys are errors that suggest
the closest valid key. :func:`validate_design` checks a mapping against :class:`DesignSpec` and
turns the first problem into one :class:`srbfdp.errors.DesignError` line naming the dotted field.
What the fields mean for the motor (and the checks across fields) is in :mod:`srbfdp.io.design`.
"""

from __future__ import annotations

import difflib
import math
import re
from typing import Annotated, Any, Literal, Union, get_args, get_origin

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
from ..errors import DesignError, UnitError, short_repr
from .limits import MAX_FINS, MAX_MAP_DIM, MAX_QUANTITY_CHARS, MAX_SEGMENTS, MIN_MAP_DIM
from ..physics.grain_base import MAP_DIM_DEFAULT
from ..units import to_si

#: No SI value of a design is this large; beyond it float arithmetic overflows (``x ** 2``).
MAX_MAGNITUDE = 1e15


def _finite(x: float, *, allow_inf: bool = False, what: str = "") -> float:
    """``x`` unless it is NaN, infinite (unless ``allow_inf``) or beyond :data:`MAX_MAGNITUDE`."""
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{what}must be a finite number, got {x}")
    if math.isfinite(x) and abs(x) > MAX_MAGNITUDE:
        raise ValueError(f"{what}{x:g} is outside any physical range (|value| <= {MAX_MAGNITUDE:g} in SI)")
    return x


def _quantity(v, what: str = ""):
    """``v`` unless it is neither a number nor a short string: what to_si would echo in full."""
    if isinstance(v, str) and len(v) > MAX_QUANTITY_CHARS:
        raise ValueError(f"{what}cannot read {short_repr(v)} as a number with a unit "
                         f"(longer than {MAX_QUANTITY_CHARS} characters)")
    if v is not None and not isinstance(v, (int, float, str)):
        raise ValueError(f"{what}expected a number or a string with a unit, got {short_repr(v)}")
    return v


def _si(dimension: str, *, allow_inf: bool = False):
    def convert(v):
        if v is None:
            return v
        _quantity(v)
        try:
            return _finite(to_si(v, dimension, what="value"), allow_inf=allow_inf)
        except UnitError as exc:
            raise ValueError(exc.message.removeprefix("value: ")) from None

    return BeforeValidator(convert)


def _si_list(dimension: str):
    def convert(v):
        if not isinstance(v, (list, tuple)):
            raise ValueError(f"expected a list of numbers, got {short_repr(v)}")
        out = []
        for i, x in enumerate(v):
            _quantity(x, f"item {i}: ")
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


def _positive_fields(*fields: str):
    """Validator for a model body: each of ``fields`` must be > 0 (None passes)."""

    def check(cls, v, info):
        return _positive(v, info.field_name)

    return field_validator(*fields)(classmethod(check))


def _non_negative_fields(*fields: str):
    """Validator for a model body: each of ``fields`` must be >= 0."""

    def check(cls, v, info):
        if v < 0:
            raise ValueError(f"{info.field_name} must be >= 0, got {v}")
        return v

    return field_validator(*fields)(classmethod(check))


class RateBase(_Strict):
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

    _pos = _positive_fields("a_ref", "a", "p_ref")


class RateSpec(RateBase):
    """``{a_ref, p_ref, n}`` (or ``a`` in m/(s Pa^n) instead of ``a_ref``)."""


class TabSpec(RateBase):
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

    _pos = _positive_fields("density", "cstar", "flame_temperature", "molar_mass")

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


def _geometry_tag(kind) -> str:
    """The tag of a geometry's ``type`` (bounded: it is echoed in the error of an unknown type)."""
    return kind.lower() if isinstance(kind, str) and len(kind) <= 60 else short_repr(kind, 60)


class BatesSpec(_Strict):
    type: Annotated[Literal["bates"], BeforeValidator(_lower)]
    segments: int = Field(1, ge=1, le=MAX_SEGMENTS)
    outer_diameter: Length
    core_diameter: Length
    length: Length
    inhibited_ends: Annotated[InhibitedEnds, BeforeValidator(_lower)] = "neither"

    _pos = _positive_fields("outer_diameter", "core_diameter", "length")


class FinocylSpec(BatesSpec):
    """openMotor's finocyl: fins of full width ``fin_width`` protruding ``fin_length`` beyond the core."""

    type: Annotated[Literal["finocyl"], BeforeValidator(_lower)]
    fin_count: int = Field(ge=0, le=MAX_FINS)
    fin_width: Length = 0.0
    fin_length: Length = 0.0
    map_dim: int = Field(MAP_DIM_DEFAULT, ge=MIN_MAP_DIM, le=MAX_MAP_DIM)


GeometrySpec = Annotated[
    Union[Annotated[BatesSpec, Tag("bates")], Annotated[FinocylSpec, Tag("finocyl")]],
    Discriminator(lambda v: _geometry_tag(v.get("type")) if isinstance(v, dict) and v.get("type") is not None else None),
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

    _v = _non_negative_fields("v_ref")


class NozzleSpec(_Strict):
    throat_radius: Length
    exit_radius: Length
    efficiency: Dimensionless = 1.0
    ablation: AblationSpec = AblationSpec()
    # openMotor's nozzle model (docs/model.md Eq. 37-38); "efficiency" keeps F = eta C_F p A*
    loss_model: Annotated[Literal["efficiency", "openmotor"], BeforeValidator(_lower)] = "efficiency"
    divergence_half_angle: float = 0.0  # [deg]
    throat_length: Length = 0.0
    erosion_coefficient: float = 0.0  # [m/(s Pa)]
    slag_coefficient: float = 0.0  # [m Pa/s]

    _pos = _positive_fields("throat_radius", "exit_radius")
    _nn = _non_negative_fields("throat_length", "erosion_coefficient", "slag_coefficient")

    @field_validator("divergence_half_angle")
    @classmethod
    def _angle(cls, v):
        if not 0 <= v < 90:
            raise ValueError(f"divergence_half_angle must lie in [0, 90) degrees, got {v}")
        return v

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

    _pos = _positive_fields("density", "specific_heat", "conductivity", "melting_point", "initial_temperature", "thickness")


class CaseSpec(_Strict):
    metal: MaterialSpec | None = None
    insulator: MaterialSpec | None = None


class FaultSiteSpec(_Strict):
    name: str
    geometry: Literal["circular", "disk_edge"]
    jet_direction: Literal["forward", "aft", "radial"] = "radial"
    disk_radius: Length | None = None
    max_radius: Length | None = None

    _pos = _positive_fields("disk_radius", "max_radius")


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

    _pa = _non_negative_fields("ambient_pressure")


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
    key = str(loc[-1])
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6) if len(key) <= 100 else []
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
            if len(key) > 60:  # a key of any length: shown bounded
                key = short_repr(key, 60)
            elif not _PLAIN_KEY.match(key):  # an odd key ('', spaces, a newline): quoted, visible, one line
                key = repr(key)
            out += ("." if out else "") + key
    return out


#: pydantic errors whose message does not say what was given: the (bounded) input is added.
_ECHO_INPUT = {"float_parsing", "float_type", "int_parsing", "int_type", "int_from_float", "int_parsing_size",
               "greater_than", "greater_than_equal", "less_than", "less_than_equal", "finite_number",
               "string_type", "bool_type", "bool_parsing", "list_type", "dict_type", "model_type", "literal_error"}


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
        if e["type"] in _ECHO_INPUT:
            msg += f" (got {short_repr(e.get('input'))})"
    more = len(errors) - 1
    if more:
        msg += f" (and {more} more error{'s' if more > 1 else ''})"
    return DesignError(msg, source=source or None, field=_dotted(loc) or None)


def validate_design(mapping: dict, source: str = "") -> DesignSpec:
    """``mapping`` checked against :class:`DesignSpec`, SI throughout; the first problem is a DesignError."""
    try:
        return DesignSpec.model_validate(mapping)
    except ValidationError as exc:
        raise _first_error(exc, source) from None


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
