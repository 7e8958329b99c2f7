"""Motor design files: the YAML schema (docs/cli.md, 'Motor design') and openMotor ``.ric``.

:func:`load_design` dispatches on the suffix; :func:`parse_design` turns a mapping into a
:class:`srbfdp.motor.Motor`; :func:`save_design` writes YAML that :func:`load_design` reads back
identically; :func:`describe_design` is what ``srbfdp validate`` prints.

Plain numbers are SI; strings with a unit (``"1000 psi"``, ``"2 in"``) are converted with
:func:`srbfdp.units.to_si` in the dimension of the field. Unknown keys are errors that suggest
the closest valid key. Every error is one :class:`srbfdp.errors.DesignError` line naming the
file and the dotted field.

The pieces live beside this module, which keeps their public names importable from here:
:mod:`.design_yaml` (YAML text to a mapping), :mod:`.design_schema` (the pydantic schema and
its error messages), :mod:`.design_save` (Motor to YAML) and :mod:`.describe` (the text of
``srbfdp validate``). This module turns a checked schema into a Motor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import motor as m
from ..errors import DesignError
from ..physics.grain_base import bates_curve, bates_free_volume, finocyl_curve
from ..physics.gas import cstar_from_thermo
from .design_schema import GrainSpec, MaterialSpec, TabSpec, RateBase, check_tabs, validate_design
from .design_yaml import read_yaml


def _tab(spec: RateBase, *, source, field) -> m.BurnRateTab:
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
            web, area = bates_curve(geo.outer_diameter, geo.core_diameter, geo.length, geo.segments, geo.inhibited_ends)
            v0_geo = bates_free_volume(geo.core_diameter, geo.length, geo.segments)
            kind = "BATES"
        else:
            if geo.fin_count and (geo.fin_width <= 0 or geo.fin_length <= 0):
                raise DesignError("fins need fin_width > 0 and fin_length > 0", source=source, field="grain.geometry")
            web, area, v0_geo = finocyl_curve(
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
    spec = validate_design(mapping, source)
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
        cstar = float(cstar_from_thermo(p.gamma, p.flame_temperature, p.molar_mass * 1e-3))  # the design states g/mol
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
        loss_model=n.loss_model, divergence_half_angle=n.divergence_half_angle, throat_length=n.throat_length,
        erosion_coefficient=n.erosion_coefficient, slag_coefficient=n.slag_coefficient,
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
    from .design_yaml import read_design_text

    text = read_design_text(path)
    return parse_design(read_yaml(text, source=str(path)), source=str(path))
