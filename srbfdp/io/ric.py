"""openMotor ``.ric`` motor files (YAML with Python tags) to a :class:`srbfdp.motor.Motor`.

What openMotor stores and how it is read:

- ``data.grains``: in order, each ``{type, properties}``. Understood (openMotor's names and
  property keys, all lengths in m):

  ============  ==========================================================================
  BATES         coreDiameter
  Finocyl       coreDiameter, numFins, finWidth, finLength
  Star Grain    numPoints, pointLength, pointWidth
  X Core        slotWidth, slotLength
  C Grain       slotWidth, slotOffset
  D Grain       slotOffset
  Moon Burner   coreDiameter, coreOffset
  Rod and Tube  coreDiameter, rodDiameter, supportDiameter
  Conical       forwardCoreDiameter, aftCoreDiameter (exact 3-D regression, analytic)
  End Burner    (diameter and length only; burns on one face, no port)
  ============  ==========================================================================

  plus ``diameter``, ``length`` and (all but End Burner) ``inhibitedEnds``. Custom Grain (a
  DXF core) and other types are refused with a DesignError. Each grain burns out on its own;
  the motor's S_b(R) is the sum on a common web grid and its web the largest grain web
  (:func:`srbfdp.physics.grain_base.combine_curves`). A motor of end burners only has no free volume
  at ignition, which the chamber model cannot start from: refused (write a YAML design with
  ``initial_free_volume``).
- Free volume: the sum of the grains' port volumes. openMotor assumes no gap between grains
  and no free volume fore or aft of the grain stack, so neither do we.
- ``data.nozzle``: ``throat`` and ``exit`` are DIAMETERS [m]; ``efficiency`` is the thrust
  efficiency (openMotor does not apply it to the pressure, neither does the model here).
  ``divAngle`` [deg] and ``throatLength`` [m] select openMotor's loss model (docs/model.md
  Eq. 37: divergence (1 + cos a)/2, throat length, skin 0.99, all multiplied with the
  efficiency, as openMotor does); ``erosionCoeff`` [m/(s Pa)] and ``slagCoeff`` [m Pa/s] are its
  throat law (Eq. 38), integrated by the LDPM beside the ablation law. ``convAngle`` is not used
  (nor by openMotor's simulation). ``srbfdp validate`` lists every field and what was done
  with it (:func:`ric_field_report`).
- A finocyl's burning perimeter leaves out the contour within openMotor's casting-tube margin of
  the casing (Eq. 39), as openMotor's does. ``config.burnoutWebThres`` (openMotor stops a grain
  with that much web left) is not applied: every grain burns its whole web; only the burnout
  drop comes later, by burnoutWebThres / r_b.
- ``data.propellant.tabs``: ``a`` [m/(s Pa^n)], ``n``, ``k`` = gamma, ``t`` = flame temperature
  [K], ``m`` = molar mass [g/mol], ``minPressure``/``maxPressure`` [Pa];
  c* = sqrt(R_g T0)/Gamma with R_g = 8314.462618/m (openMotor's own c*). openMotor allows
  gamma, T0 and M to change between tabs; the model here has one c* and gamma, so they are
  taken from the first tab and tabs that differ are refused.
- ``data.config.ambPressure``: the ambient pressure [Pa].
- The motor's name: the file stem, or the folder name when the stem is generic
  (``motor.ric``, ``flight.ric``); the propellant keeps its own name.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from .. import motor as m
from ..errors import DesignError, short_repr
from .limits import MAX_FINS, MAX_GRAINS, MAX_MAP_DIM, MAX_STAR_POINTS, MIN_MAP_DIM, check_count
from ..physics.grain_analytic import conical_burn_area, conical_curve, end_burner_burn_area, end_burner_curve, rod_tube_burn_area, rod_tube_curve
from ..physics.grain_base import (MAP_DIM_DEFAULT, bates_burn_area, bates_curve, bates_free_volume, combine_curves, finocyl_curve,
                                  openmotor_wall_margin)
from ..physics.grain_ports import c_grain_curve, d_grain_curve, moon_burner_curve, star_curve, x_core_curve
from .design_yaml import DesignLoader, read_yaml
from ..physics.gas import cstar_from_thermo
from .design_schema import check_tabs

_GENERIC_STEMS = {"motor", "flight", "design", "ric"}

#: openMotor inhibitedEnds spellings (new: strings; old files: 0..3).
_INHIBITED = {"neither": "neither", "top": "top", "bottom": "bottom", "both": "both", 0: "neither", 1: "top", 2: "bottom", 3: "both"}

SUPPORTED_GRAINS = ("BATES", "Finocyl", "Star Grain", "X Core", "C Grain", "D Grain", "Moon Burner", "Rod and Tube",
                    "Conical", "End Burner")


class RicLoader(DesignLoader):
    """DesignLoader that turns any ``!!python/...`` (or other unknown) tag into plain data."""


def _plain_node(loader, tag_suffix, node):
    if isinstance(node, yaml.MappingNode):
        return loader.construct_mapping(node, deep=True)
    if isinstance(node, yaml.SequenceNode):
        return loader.construct_sequence(node, deep=True)
    return loader.construct_scalar(node)


RicLoader.add_multi_constructor("tag:yaml.org,2002:python/", _plain_node)
RicLoader.add_multi_constructor("!", _plain_node)


def _num(props: dict, key: str, *, source, field, positive=True) -> float:
    if key not in props:
        raise DesignError(f"missing {key!r}", source=source, field=field)
    try:
        v = float(props[key])
    except (TypeError, ValueError, OverflowError):
        raise DesignError(f"{key} must be a number, got {short_repr(props[key])}", source=source, field=f"{field}.{key}") from None
    if not math.isfinite(v):
        raise DesignError(f"{key} must be a finite number, got {v}", source=source, field=f"{field}.{key}")
    if positive and not v > 0:
        raise DesignError(f"{key} must be > 0, got {v:g}", source=source, field=f"{field}.{key}")
    return v


def _grain_curve(i: int, grain: dict, *, source):
    field = f"data.grains[{i}]"
    if not isinstance(grain, dict):
        raise DesignError("a grain must be a mapping {type, properties}", source=source, field=field)
    kind = grain.get("type")
    props = grain.get("properties") or {}
    if kind not in SUPPORTED_GRAINS:
        hint = " (a DXF core)" if kind == "Custom Grain" else ""
        raise DesignError(
            f"grain {i + 1}: type {short_repr(kind)}{hint} is not supported yet; supported: {', '.join(SUPPORTED_GRAINS)}",
            source=source,
            field=field + ".type",
        )
    pf = field + ".properties"

    def num(key, positive=True, default=None):
        if key not in props:
            if default is not None:
                return float(default)
            raise DesignError(f"grain {i + 1} ({kind}): missing {key!r}", source=source, field=pf)
        return _num(props, key, source=source, field=pf, positive=positive)

    def smaller(key, value, than, what):
        if not value < than:
            raise DesignError(f"{key} ({value:g} m) must be smaller than {what} ({than:g} m)", source=source, field=f"{pf}.{key}")

    D = num("diameter")
    L = num("length")
    mm = lambda v: f"{v * 1e3:.1f}"  # noqa: E731
    if kind == "End Burner":
        web, area, v0 = end_burner_curve(D, L)
        return web, area, v0, f"End Burner D {mm(D)} mm L {mm(L)} mm", lambda R: end_burner_burn_area(R, D, L)
    inh_raw = props.get("inhibitedEnds", "Neither")
    inh = _INHIBITED.get(inh_raw.lower() if isinstance(inh_raw, str) else inh_raw) if isinstance(inh_raw, (str, int)) else None
    if inh is None:
        raise DesignError(f"inhibitedEnds {short_repr(inh_raw)} is not Neither, Top, Bottom or Both", source=source, field=pf + ".inhibitedEnds")
    map_dim = check_count(props.get("mapDim", MAP_DIM_DEFAULT), field=pf + ".mapDim", lo=MIN_MAP_DIM, hi=MAX_MAP_DIM,
                          error=DesignError, source=source)
    head = f"{kind} D {mm(D)} mm L {mm(L)} mm"
    exact = None
    if kind in ("BATES", "Finocyl", "Moon Burner", "Rod and Tube"):
        dc = num("coreDiameter")
        smaller("coreDiameter", dc, D, "diameter")
    if kind == "BATES":
        web, area = bates_curve(D, dc, L, 1, inh)
        v0 = bates_free_volume(dc, L, 1)
        desc = f"BATES D {mm(D)} mm core {mm(dc)} mm L {mm(L)} mm"
        exact = lambda R: bates_burn_area(R, D, dc, L, 1, inh)  # noqa: E731
    elif kind == "Finocyl":
        nf = check_count(props.get("numFins", 0), field=pf + ".numFins", lo=0, hi=MAX_FINS, error=DesignError, source=source)
        fw = num("finWidth", positive=nf > 0)
        fl = num("finLength", positive=nf > 0)
        # openMotor's casting-tube margin (Eq. 39): its S_b(R) tail, not the contour to the wall
        web, area, v0 = finocyl_curve(D, dc, L, nf, fw, fl, 1, inh, map_dim=map_dim,
                                      wall_margin=openmotor_wall_margin(map_dim))
        desc = f"Finocyl D {mm(D)} mm core {mm(dc)} mm L {mm(L)} mm {nf} fins {mm(fw)} x {mm(fl)} mm"
    elif kind == "Star Grain":
        num("numPoints")  # present and a number
        n = check_count(props["numPoints"], field=pf + ".numPoints", lo=1, hi=MAX_STAR_POINTS, error=DesignError, source=source)
        pl, pw = num("pointLength"), num("pointWidth")
        web, area, v0 = star_curve(D, L, n, pl, pw, 1, inh, map_dim=map_dim)
        desc = f"{head} {n} points {mm(pl)} mm long, {mm(pw)} mm wide"
    elif kind == "X Core":
        sw, sl = num("slotWidth"), num("slotLength")
        smaller("slotWidth", sw, D, "diameter")
        web, area, v0 = x_core_curve(D, L, sw, sl, 1, inh, map_dim=map_dim)
        desc = f"{head} slots {mm(sw)} x {mm(sl)} mm"
    elif kind == "C Grain":
        sw = num("slotWidth")
        so = num("slotOffset", positive=False, default=0.0)
        smaller("slotWidth", sw, D, "diameter")
        smaller("slotOffset", abs(so), D / 2, "the grain radius")
        web, area, v0 = c_grain_curve(D, L, sw, so, 1, inh, map_dim=map_dim)
        desc = f"{head} slot {mm(sw)} mm wide, offset {mm(so)} mm"
    elif kind == "D Grain":
        so = num("slotOffset", positive=False, default=0.0)
        smaller("slotOffset", abs(so), D / 2, "the grain radius")
        web, area, v0 = d_grain_curve(D, L, so, 1, inh, map_dim=map_dim)
        desc = f"{head} flat at {mm(so)} mm"
    elif kind == "Moon Burner":
        off = num("coreOffset", positive=False, default=0.0)
        if off < 0:
            raise DesignError(f"coreOffset must be >= 0, got {off:g}", source=source, field=pf + ".coreOffset")
        web, area, v0 = moon_burner_curve(D, L, dc, off, 1, inh, map_dim=map_dim)
        desc = f"{head} core {mm(dc)} mm offset {mm(off)} mm"
    elif kind == "Rod and Tube":
        dr = num("rodDiameter")
        ds = num("supportDiameter", positive=False, default=0.0)
        smaller("rodDiameter", dr, dc, "coreDiameter")
        if not 0 <= ds < dr:
            raise DesignError(f"supportDiameter ({ds:g} m) must lie in [0, rodDiameter)", source=source, field=pf + ".supportDiameter")
        web, area, v0 = rod_tube_curve(D, dc, dr, L, ds, 1, inh)
        desc = f"{head} core {mm(dc)} mm rod {mm(dr)} mm support {mm(ds)} mm"
        exact = lambda R: rod_tube_burn_area(R, D, dc, dr, L, ds, 1, inh)  # noqa: E731
    else:  # Conical
        df = num("forwardCoreDiameter", positive=False)
        da = num("aftCoreDiameter", positive=False)
        for key, v in (("forwardCoreDiameter", df), ("aftCoreDiameter", da)):
            if v < 0:
                raise DesignError(f"{key} must be >= 0, got {v:g}", source=source, field=f"{pf}.{key}")
            smaller(key, v, D, "diameter")
        if df == da == 0:
            raise DesignError("a conical core needs a core diameter > 0 at one end at least", source=source, field=pf)
        web, area, v0 = conical_curve(D, df, da, L, inh)
        desc = f"{head} core {mm(df)} to {mm(da)} mm"
        exact = lambda R: conical_burn_area(R, D, df, da, L, inh)  # noqa: E731
    return web, area, v0, desc, exact


def _nozzle_losses(noz: dict, src) -> dict:
    """openMotor's loss and throat fields of ``data.nozzle`` as :class:`srbfdp.motor.Nozzle` fields.

    A nozzle with ``divAngle`` or ``throatLength`` gets openMotor's loss model (Eq. 37; a
    missing one of the two is 0, openMotor's default); one with neither is an old file from
    before openMotor had losses, whose thrust is eta C_F. ``erosionCoeff`` and ``slagCoeff``
    become the throat law of Eq. 38.
    """
    out: dict = {}

    def get(key, hi=math.inf):
        v = _num(noz, key, source=src, field="data.nozzle", positive=False)
        if not 0.0 <= v < hi:
            raise DesignError(f"{key} must lie in [0, {hi:g}), got {v:g}", source=src, field=f"data.nozzle.{key}")
        return v

    if "divAngle" in noz or "throatLength" in noz:
        out["loss_model"] = "openmotor"
        out["divergence_half_angle"] = get("divAngle", 90.0) if "divAngle" in noz else 0.0
        out["throat_length"] = get("throatLength") if "throatLength" in noz else 0.0
    if "erosionCoeff" in noz:
        out["erosion_coefficient"] = get("erosionCoeff")
    if "slagCoeff" in noz:
        out["slag_coefficient"] = get("slagCoeff")
    return out


def ric_cstar(tab: dict) -> float:
    """openMotor's c* of a propellant tab [m/s]: sqrt(R T / M) / Gamma(k), R = 8314.462618 J/(kmol K)."""
    return float(cstar_from_thermo(float(tab["k"]), float(tab["t"]), float(tab["m"]) * 1e-3))  # openMotor: g/mol


def parse_ric(data: dict, source: str = "") -> m.Motor:
    """Build a Motor from the mapping of an openMotor ``.ric`` file (see the module docstring)."""
    src = source or None
    body = data.get("data", data)
    if not isinstance(body, dict) or "grains" not in body:
        raise DesignError("not an openMotor motor: no data.grains", source=src)
    grains = body.get("grains") or []
    if not grains:
        raise DesignError("the motor has no grains", source=src, field="data.grains")
    if not isinstance(grains, list):
        raise DesignError(f"expected a list of grains, got {short_repr(grains)}", source=src, field="data.grains")
    if len(grains) > MAX_GRAINS:
        raise DesignError(f"{len(grains)} grains; at most {MAX_GRAINS} are read", source=src, field="data.grains")
    # mapDim is a motor-wide openMotor setting
    cfg = body.get("config") or {}
    if not isinstance(cfg, dict):
        raise DesignError(f"expected a mapping, got {short_repr(cfg)}", source=src, field="data.config")
    map_dim = check_count(cfg.get("mapDim", MAP_DIM_DEFAULT), field="data.config.mapDim", lo=MIN_MAP_DIM,
                          hi=MAX_MAP_DIM, error=DesignError, source=src)
    curves, v0, descs, exact = [], 0.0, [], []
    for i, gr in enumerate(grains):  # loop over a few grains
        if isinstance(gr, dict) and isinstance(gr.get("properties"), dict):
            gr = {**gr, "properties": {"mapDim": map_dim, **gr["properties"]}}
        web, area, v, desc, f = _grain_curve(i, gr, source=src)
        curves.append((web, area))
        exact.append(f)
        v0 += v
        descs.append(desc)
    if not v0 > 0:
        raise DesignError(
            "the motor has no free volume at ignition (end burners only; openMotor assumes no gap), "
            "which the chamber model cannot start from: write a YAML design with grain.initial_free_volume",
            source=src,
            field="data.grains",
        )
    web, area = combine_curves(curves, functions=exact) if len(curves) > 1 else curves[0]
    grain = m.Grain(
        web=np.asarray(web, float),
        area=np.asarray(area, float),
        initial_free_volume=float(v0),
        description=f"openMotor, {len(grains)} grain(s): " + "; ".join(descs),
    )

    noz = body.get("nozzle") or {}
    dt = _num(noz, "throat", source=src, field="data.nozzle")
    de = _num(noz, "exit", source=src, field="data.nozzle")
    eta = _num(noz, "efficiency", source=src, field="data.nozzle") if "efficiency" in noz else 1.0
    if not 0 < eta <= 1:
        raise DesignError(f"efficiency must lie in (0, 1], got {eta:g}", source=src, field="data.nozzle.efficiency")
    if de < dt:
        raise DesignError(f"exit ({de:g} m) is smaller than throat ({dt:g} m)", source=src, field="data.nozzle.exit")
    nozzle = m.Nozzle(throat_radius=0.5 * dt, exit_radius=0.5 * de, efficiency=eta, **_nozzle_losses(noz, src))

    prop = body.get("propellant") or {}
    tabs_raw = prop.get("tabs") or []
    if not tabs_raw:
        raise DesignError("the propellant has no tabs", source=src, field="data.propellant.tabs")
    rho = _num(prop, "density", source=src, field="data.propellant")
    tabs = []
    for i, t in enumerate(tabs_raw):
        f = f"data.propellant.tabs[{i}]"
        for key in ("a", "n", "k", "t", "m"):
            _num(t, key, source=src, field=f, positive=key != "n")
        n = float(t["n"])
        if not 0 <= n < 1:
            raise DesignError(f"n = {n:g}: n must lie in [0, 1) (n >= 1 makes the quasi-steady pressure undefined)", source=src, field=f + ".n")
        if float(t["k"]) <= 1:
            raise DesignError(f"k (gamma) must be > 1, got {t['k']}", source=src, field=f + ".k")
        p_ref = m.P_REF_DEFAULT
        tabs.append(
            m.BurnRateTab(
                a_ref=float(t["a"]) * p_ref**n,
                n=n,
                p_ref=p_ref,
                p_min=float(t.get("minPressure", 0.0)),
                p_max=float(t.get("maxPressure", math.inf)),
            )
        )
    first = tabs_raw[0]
    for i, t in enumerate(tabs_raw[1:], start=1):
        for key in ("k", "t", "m"):
            if not math.isclose(float(t[key]), float(first[key]), rel_tol=1e-9):
                raise DesignError(
                    f"tab {i} has {key} = {t[key]} but tab 0 has {first[key]}; one c* and gamma per propellant is supported",
                    source=src,
                    field=f"data.propellant.tabs[{i}].{key}",
                )
    law = m.BurnRateLaw(check_tabs(tabs, source=src, field="data.propellant.tabs"))
    pname = prop.get("name") or ""
    if isinstance(pname, bool) or not isinstance(pname, (str, int, float)):
        raise DesignError(f"expected a name, got {short_repr(pname)}", source=src, field="data.propellant.name")
    propellant = m.Propellant(
        density=rho,
        burn_rate=law,
        cstar=ric_cstar(first),
        gamma=float(first["k"]),
        flame_temperature=float(first["t"]),
        name=str(pname),
    )
    amb = float(cfg.get("ambPressure", 101325.0))
    path = Path(source) if source else None
    if path is None:
        name = propellant.name or "openMotor motor"
    elif path.stem.lower() in _GENERIC_STEMS and path.resolve().parent.name:
        name = path.resolve().parent.name
    else:
        name = path.stem
    return m.Motor(
        name=name,
        propellant=propellant,
        grain=grain,
        nozzle=nozzle,
        ambient_pressure=amb,
        uncertainty=m.Uncertainty(burn_area_shape=m.RIC_BURN_AREA_SHAPE),
        source=str(source),
    )


def load_ric(path) -> m.Motor:
    """Read an openMotor ``.ric`` file into a Motor (tolerates its ``!!python/...`` tags)."""
    path = Path(path)
    from .design_yaml import read_design_text

    text = read_design_text(path)
    return parse_ric(read_yaml(text, source=str(path), loader=RicLoader), source=str(path))


# --- what validate says about each field of a .ric -------------------------------------------

_CONFIG_FIELDS = {
    "ambPressure": "used: ambient pressure p_a",
    "mapDim": "used: pixels of the regression map of port grains over the grain diameter",
    "burnoutWebThres": "ignored: openMotor stops a grain with this much web left; every grain burns its whole web "
                       "here (the burnout drop comes burnoutWebThres/r_b later)",
    "burnoutThrustThres": "ignored: openMotor's stop criterion (thrust below this % of the peak); "
                          "simulate runs through the tail-off to its --duration",
    "timestep": "ignored: openMotor's fixed time step; the LDPM integrates adaptively and samples at --rate",
    "igniterPressure": "ignored: openMotor's first pressure sample; the LDPM starts at ambient and fills the chamber itself",
}
_LIMIT_FIELDS = ("maxPressure", "maxMassFlux", "minPortThroat", "flowSeparationWarnPercent", "sepPressureRatio")

#: Properties each grain type reads (besides diameter, length, inhibitedEnds, mapDim).
_GRAIN_PROPS = {
    "BATES": ("coreDiameter",),
    "Finocyl": ("coreDiameter", "numFins", "finWidth", "finLength"),
    "Star Grain": ("numPoints", "pointLength", "pointWidth"),
    "X Core": ("slotWidth", "slotLength"),
    "C Grain": ("slotWidth", "slotOffset"),
    "D Grain": ("slotOffset",),
    "Moon Burner": ("coreDiameter", "coreOffset"),
    "Rod and Tube": ("coreDiameter", "rodDiameter", "supportDiameter"),
    "Conical": ("forwardCoreDiameter", "aftCoreDiameter"),
    "End Burner": (),
}

_TAB_FIELDS = {
    "a": "used: burn-rate coefficient a [m/(s Pa^n)]",
    "n": "used: burn-rate exponent n",
    "k": "used: gamma",
    "t": "used: flame temperature T0 [K], in c*",
    "m": "used: molar mass [g/mol], in c*",
    "minPressure": "used: lower pressure bound of the tab [Pa]",
    "maxPressure": "used: upper pressure bound of the tab [Pa]",
}

_UNKNOWN = "not read: unknown to srbfdp's .ric reader"


def _nozzle_field(key: str, noz: dict) -> str:
    from ..physics.nozzle_losses import divergence_factor, throat_length_factor

    lossy = "divAngle" in noz or "throatLength" in noz
    try:
        if key == "divAngle":
            return f"used: divergence loss (1 + cos a)/2 = {float(divergence_factor(float(noz[key]))):.4f} (model Eq. 37a)"
        if key == "throatLength":
            lam = float(throat_length_factor(float(noz[key]), float(noz["throat"])))
            return f"used: throat-length loss {lam:.4f} at the initial throat, follows the throat (model Eq. 37b)"
    except (TypeError, ValueError, KeyError, ZeroDivisionError):
        return "refused: not a valid number"
    return {
        "throat": "used: throat diameter (r_t0 = throat/2)",
        "exit": "used: exit diameter",
        "efficiency": ("used: eta, multiplied with openMotor's divergence, throat-length and skin (0.99) factors (model Eq. 37)"
                       if lossy else "used: thrust efficiency eta (F = eta C_F p A*)"),
        "convAngle": "ignored: openMotor does not use the convergent half-angle in its simulation either",
        "erosionCoeff": "used: throat erosion, dr_t/dt += erosionCoeff p (model Eq. 38)",
        "slagCoeff": "used: slag deposition, dr_t/dt -= slagCoeff / p (model Eq. 38)",
    }.get(key, _UNKNOWN)


def ric_field_report(data: dict) -> list[tuple[str, str, str]]:
    """Every field of an openMotor ``.ric`` mapping with what the reader does with it.

    Returns ``(field, value, what)`` rows in file order: ``used: ...``, ``ignored: why`` or, for a
    key this reader does not know, ``not read: ...``. Used by ``srbfdp validate`` so that no
    design value is dropped without a word.
    """
    rows: list[tuple[str, str, str]] = []

    def add(path, value, what):
        rows.append((path, short_repr(value), what))

    body = data.get("data", data) if isinstance(data, dict) else {}
    for key, value in (data.items() if isinstance(data, dict) else ()):
        if key == "data":
            continue
        add(key, value, {"type": "ignored: openMotor's file-type tag",
                         "version": "ignored: the openMotor version that wrote the file"}.get(key, _UNKNOWN))
    for section, value in body.items():
        if section == "config" and isinstance(value, dict):
            for k, v in value.items():
                what = _CONFIG_FIELDS.get(k) or ("ignored: a warning limit of openMotor's, not part of the motor"
                                                 if k in _LIMIT_FIELDS else _UNKNOWN)
                add(f"data.config.{k}", v, what)
        elif section == "nozzle" and isinstance(value, dict):
            for k, v in value.items():
                add(f"data.nozzle.{k}", v, _nozzle_field(k, value))
        elif section == "propellant" and isinstance(value, dict):
            for k, v in value.items():
                if k == "tabs" and isinstance(v, list):
                    for i, tab in enumerate(v):
                        for tk, tv in (tab.items() if isinstance(tab, dict) else ()):
                            what = _TAB_FIELDS.get(tk, _UNKNOWN)
                            if i > 0 and tk in ("k", "t", "m"):
                                what = "used: checked equal to tab 0 (one c* and gamma per propellant)"
                            add(f"data.propellant.tabs[{i}].{tk}", tv, what)
                else:
                    add(f"data.propellant.{k}", v, {"name": "used: propellant name",
                                                    "density": "used: propellant density [kg/m3]"}.get(k, _UNKNOWN))
        elif section == "grains" and isinstance(value, list):
            for i, g in enumerate(value):
                g = g if isinstance(g, dict) else {}
                kind = g.get("type")
                for k, v in g.items():
                    if k == "properties" and isinstance(v, dict):
                        wanted = ("diameter", "length", "mapDim") + _GRAIN_PROPS.get(kind, ()) + (
                            ("inhibitedEnds",) if kind != "End Burner" else ())
                        for pk, pv in v.items():
                            what = "used: grain geometry" if pk in wanted else (
                                f"ignored: not a property of a {kind} grain" if kind in _GRAIN_PROPS else _UNKNOWN)
                            add(f"data.grains[{i}].properties.{pk}", pv, what)
                    else:
                        add(f"data.grains[{i}].{k}", v, "used: grain type" if k == "type" else _UNKNOWN)
        else:
            add(f"data.{section}", value, _UNKNOWN)
    return rows


def ric_field_report_file(path) -> list[tuple[str, str, str]]:
    """:func:`ric_field_report` of a ``.ric`` file."""
    from .design_yaml import read_design_text

    path = Path(path)
    return ric_field_report(read_yaml(read_design_text(path), source=str(path), loader=RicLoader))
