"""A :class:`srbfdp.motor.Motor` back to a YAML design file that :func:`srbfdp.io.design.load_design` reads identically."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from .. import motor as m
from ..errors import DesignError
from .design_schema import DesignSpec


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
    noz = motor.nozzle  # openMotor's loss model and throat laws (docs/model.md Eq. 37-38), when set
    if noz.loss_model != "efficiency":
        out["nozzle"].update(loss_model=noz.loss_model, divergence_half_angle=_f(noz.divergence_half_angle),
                             throat_length=_f(noz.throat_length))
    for key in ("erosion_coefficient", "slag_coefficient"):
        if getattr(noz, key):
            out["nozzle"][key] = _f(getattr(noz, key))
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


def save_design(motor: m.Motor, path, *, comments: str | None = None, extra: dict | None = None,
                force: bool = False, command: str = "calibrate") -> Path:
    """Write ``motor`` as a YAML design that :func:`load_design` reads back identically.

    Parameters
    ----------
    motor : Motor
        The design.
    path : str or Path
        Target ``.yaml`` file (written via a temporary file beside it, then renamed; an existing
        file is replaced only with ``force`` and only if srbfdp wrote it, see
        :func:`srbfdp.io.outputs.write_file_atomically`).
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
    from .outputs import write_file_atomically

    return write_file_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"), force=force,
                                 command=command)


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
