"""Ballistic figures of a firing by the standard definitions (pure numpy, no I/O).

Definitions (the usual test-stand ones; NASA SP-8039 and the NAR/TRA motor-classification
rules for the class letter):

- **reference level**: 10 % of the peak chamber pressure ``p_max`` above ambient (the
  ambient given to :func:`ballistic_figures` is subtracted for the time definitions only;
  the pressure figures, c* and C_F use the absolute chamber pressure ``p``).
- **ignition delay** ``t_id``: from the first sample of the record to the first time the
  pressure reaches the reference level [s].
- **action time** ``t_a``: from the first to the last time the pressure is at the reference
  level (linear interpolation between samples) [s].
- **burn time** ``t_b``: from the first reference crossing to the web burnout found by the
  tangent-bisector method: the tangent to the trace in the steady-burning part and the tangent
  to the tail-off (both fitted by least squares on the trace) meet at a point; the bisector of
  the angle between them meets the trace at web burnout [s].
- **total impulse** ``I = integral F dt`` over the whole record (trapezoid) [N s];
  **action-time impulse** the same integral over the action time [N s].
- **average pressure / thrust**: their integral over the action time divided by ``t_a``
  [Pa absolute, N]; **maximum** the largest sample.
- **delivered characteristic velocity** ``c* = A_t integral p dt / m_p`` [m/s], the integral
  over the action time (the mass balance ``m_dot = p A_t / c*`` of docs/model.md integrated
  over the burn, the gas left in the chamber neglected).
- **delivered thrust coefficient** ``C_F = I / (A_t integral p dt)`` [-].
- **delivered specific impulse** ``I_sp = I / (m_p g0)`` [s], ``g0 = 9.80665 m/s^2``.
- **motor class** (NAR/TRA): letter ``A`` for 1.26-2.50 N s, each next letter doubling the
  range (``B`` 2.51-5.00, ``C`` 5.01-10 ... ``O`` 20 480-40 960 N s); below 1.26 N s
  ``1/2A`` (0.626-1.25), ``1/4A`` (0.3126-0.625), ``1/8A`` below. The class is often written
  with the percentage by which the impulse exceeds the bottom of its class: ``62 % K`` is
  ``I = 1.62 x 5120 N s``; ``class_percent`` is that 0-100 figure.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..numerics.sampling import trapezoid, window_integral
from ..numerics.tangent_bisector import REFERENCE_FRACTION, action_bounds, tangent_bisector

__all__ = ["G0", "Ballistics", "ballistic_figures", "format_ballistics", "motor_class", "propellant_mass",
           "burned_propellant_mass", "grain_cylinders",            "tangent_bisector_burnout", "analysis_ballistics"]

#: Standard gravity [m/s^2] (for I_sp = I / (m g0)).
G0 = 9.80665
#: Upper bound of class A [N s]; class k (A = 0) spans (2.5 * 2^(k-1), 2.5 * 2^k].
CLASS_A_UPPER = 2.5
_LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"


@dataclass(frozen=True)
class Ballistics:
    """Ballistic figures of one firing (SI units; None where the data do not give one)."""

    ignition_delay_s: float | None
    action_time_s: float | None
    burn_time_s: float | None
    action_start_s: float | None
    action_end_s: float | None
    web_burnout_s: float | None
    total_impulse_Ns: float | None
    action_impulse_Ns: float | None
    average_pressure_Pa: float | None
    max_pressure_Pa: float | None
    average_thrust_N: float | None
    max_thrust_N: float | None
    pressure_integral_Pa_s: float | None
    delivered_cstar_m_s: float | None
    delivered_cf: float | None
    delivered_isp_s: float | None
    propellant_mass_kg: float | None
    throat_area_m2: float | None
    motor_class: str | None
    class_percent: float | None  # % by which the impulse exceeds its class's lower bound, 0..100
    thrust_source: str = "measured"  # measured | model | none
    notes: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        from dataclasses import asdict

        d = asdict(self)
        d["notes"] = list(self.notes)
        return d


def motor_class(impulse_Ns: float | None) -> tuple[str | None, float | None]:
    """NAR/TRA class letter of a total impulse [N s] and the % by which it exceeds the class's bottom.

    ``A`` = (1.25, 2.5] N s, each following letter doubles: ``B`` (2.5, 5], ``C`` (5, 10] ...
    Below A: ``1/2A`` (0.625, 1.25], ``1/4A`` (0.3125, 0.625], ``1/8A`` (0, 0.3125].
    Returns (None, None) for a missing, non-finite or non-positive impulse.
    """
    if impulse_Ns is None or not math.isfinite(impulse_Ns) or impulse_Ns <= 0:
        return None, None
    # k = 0 is A; the upper bound of class k is 2.5 * 2^k; class k holds (2.5 * 2^(k-1), 2.5 * 2^k]
    k = int(math.ceil(math.log2(impulse_Ns / CLASS_A_UPPER) - 1e-12))
    lower = CLASS_A_UPPER * 2.0 ** (k - 1)
    pct = 100.0 * (impulse_Ns / lower - 1.0)
    if k >= 0:
        if k >= len(_LETTERS):
            return f"beyond {_LETTERS[-1]}", pct
        return _LETTERS[k], pct
    if k == -1:
        return "1/2A", pct
    if k == -2:
        return "1/4A", pct
    return "1/8A", None


def _crossings(t: np.ndarray, x: np.ndarray, level: float) -> tuple[float | None, float | None]:
    """First upward and last downward time ``x`` is at ``level`` [s] (linear between samples;
    :func:`srbfdp.numerics.tangent_bisector.action_bounds` at ``level / max(x)``)."""
    peak = float(np.max(x)) if x.size else 0.0
    if not peak > 0 or not np.any(x >= level):
        return None, None
    return action_bounds(t, x, level / peak)


def tangent_bisector_burnout(t, p, t_on: float, t_off: float) -> float | None:
    """Web burnout time by the tangent-bisector method [s]: the plateau tangent and the tail-off
    tangent meet at a corner, the bisector of their angle meets the trace at web burnout
    (:func:`srbfdp.numerics.tangent_bisector.tangent_bisector`, the one implementation, also used
    by the burn-rate characterisation). None when the trace gives no construction."""
    b = tangent_bisector(t, p, t_on, t_off)
    return None if b is None else b.burnout_s


def ballistic_figures(
    time,
    pressure,
    thrust=None,
    *,
    throat_area_m2: float | None = None,
    propellant_mass_kg: float | None = None,
    ambient: float = 0.0,
    thrust_source: str | None = None,
) -> Ballistics:
    """Ballistic figures of a firing (definitions in the module docstring).

    Parameters
    ----------
    time : array [s]
    pressure : array [Pa] or None; absolute, ``ambient`` [Pa] is subtracted for the 10 % level
        (give the ambient pressure of an absolute trace, 0 for a trace that is already gauge).
        None for a thrust-only firing (a RASP ``.eng`` curve): the time definitions are then
        taken on the thrust trace and the pressure figures, c* and C_F are None.
    thrust : array [N] or None
    throat_area_m2 : A_t [m^2] for c* and C_F (the initial throat of the design).
    propellant_mass_kg : m_p [kg] for c* and I_sp.
    """
    t = np.asarray(time, np.float64)
    thrust_only = pressure is None
    if thrust_only and thrust is None:
        raise ValueError("ballistic_figures needs a pressure or a thrust trace")
    p = None if thrust_only else np.asarray(pressure, np.float64) - float(ambient)
    notes: list[str] = []
    f = None if thrust is None else np.asarray(thrust, np.float64)
    src = thrust_source or ("measured" if f is not None else "none")
    ok = np.isfinite(t)
    if p is not None:
        ok &= np.isfinite(p)
    if f is not None:
        ok &= np.isfinite(f)
    t = t[ok]
    p = None if p is None else p[ok]
    f = None if f is None else f[ok]
    if t.size < 2:
        return Ballistics(*([None] * 20), thrust_source=src, notes=("fewer than 2 samples",))
    if f is not None and not np.any(f != 0):
        notes.append("the thrust channel reads exactly 0 throughout: no load cell; no impulse")
        f = None
        src = "none"
    # the time definitions: on the gauge pressure (its 10 % level is of the rise above ambient),
    # on the thrust for a thrust-only firing
    x = p if p is not None else f
    if x is None:
        return Ballistics(*([None] * 20), thrust_source=src, notes=tuple(notes))
    if thrust_only:
        notes.append("thrust only (no chamber pressure): the times are those of the thrust trace (10 % of "
                     "its peak, the tangent bisector on it); no pressure figures, c* or C_F")
    t_on, t_off = action_bounds(t, x, REFERENCE_FRACTION)
    action = None if t_on is None else t_off - t_on
    delay = None if t_on is None else t_on - float(t[0])
    web = None
    if t_on is not None and action and action > 0:
        web = tangent_bisector_burnout(t, x, t_on, t_off)
    burn = None if web is None else web - t_on
    if web is None and t_on is not None:
        notes.append("no clear tail-off for the tangent-bisector burnout: burn time not given")
    p_int = a_p = p_max = None
    if p is not None:
        pa = p + float(ambient)  # the absolute chamber pressure drives the flow (m_dot = p A_t / c*)
        p_max = float(np.max(pa))
        if action and action > 0:
            p_int = window_integral(t, pa, t_on, t_off)
            a_p = p_int / action
    I = I_a = F_avg = F_max = None
    if f is not None:
        I = trapezoid(f, t)
        F_max = float(np.max(f))
        if action and action > 0:
            I_a = window_integral(t, f, t_on, t_off)
            F_avg = I_a / action
    cstar = cf = isp = None
    mp = propellant_mass_kg if propellant_mass_kg and propellant_mass_kg > 0 else None
    At = throat_area_m2 if throat_area_m2 and throat_area_m2 > 0 else None
    if p_int and At and mp:
        cstar = p_int * At / mp
    if I is not None and p_int and At:
        cf = I / (p_int * At)
    if I is not None and mp:
        isp = I / (mp * G0)
    letter, pct = motor_class(I)
    return Ballistics(
        ignition_delay_s=delay, action_time_s=action, burn_time_s=burn, action_start_s=t_on,
        action_end_s=t_off, web_burnout_s=web, total_impulse_Ns=I, action_impulse_Ns=I_a,
        average_pressure_Pa=a_p, max_pressure_Pa=p_max, average_thrust_N=F_avg, max_thrust_N=F_max,
        pressure_integral_Pa_s=p_int, delivered_cstar_m_s=cstar, delivered_cf=cf, delivered_isp_s=isp,
        propellant_mass_kg=mp, throat_area_m2=At if p is not None else None, motor_class=letter,
        class_percent=pct, thrust_source=src, notes=tuple(notes),
    )


#: One grain of an openMotor design's description (:mod:`srbfdp.io.ric`): its outer diameter
#: and length, "BATES D 127.4 mm core 43.7 mm L 209.6 mm".
_RIC_GRAIN = re.compile(r"\bD ([\d.]+) mm\b.*?\bL ([\d.]+) mm\b")
#: A YAML geometry's description (:mod:`srbfdp.io.design`): "2 x BATES, D 45.7 mm, core 12.7 mm, L 77.5 mm".
_YAML_GRAIN = re.compile(r"^(\d+) x .*?D ([\d.]+) mm.*?L ([\d.]+) mm")


def burned_propellant_mass(motor) -> float:
    """Propellant mass the design burns [kg]: the volume burned from R = 0 to burnout (the
    design curve, ``Grain.propellant_volume``) times the density."""
    return float(motor.grain.propellant_volume * motor.propellant.density)


def grain_cylinders(motor) -> list[tuple[float, float]] | None:
    """Outer diameter and length [m] of each grain of a design read from an openMotor ``.ric``
    (its description lists them to 0.1 mm, :mod:`srbfdp.io.ric`), or of a YAML geometry's
    ``N x TYPE, D .. mm, ..., L .. mm`` (N equal grains); None when the description gives neither."""
    desc = motor.grain.description or ""
    if desc.startswith("openMotor,"):
        found = [_RIC_GRAIN.search(g) for g in desc.split(":", 1)[-1].split(";")]
        if not found or not all(found):
            return None
        return [(float(m.group(1)) * 1e-3, float(m.group(2)) * 1e-3) for m in found]
    m = _YAML_GRAIN.match(desc)
    if m is None:
        return None
    return [(float(m.group(2)) * 1e-3, float(m.group(3)) * 1e-3)] * int(m.group(1))


def propellant_mass(motor) -> float:
    """Loaded propellant mass of a design [kg], for the delivered c* and I_sp.

    For a grain read from an openMotor ``.ric`` (its description lists every grain's outer
    diameter D_i and length L_i, :func:`grain_cylinders`; openMotor puts no free volume beside
    the ports), the grains' cylinders less the free volume at ignition:
    ``m_p = rho_p (sum pi D_i^2 L_i / 4 - V0)``, openMotor's ``propMass``. It holds the sliver a
    finocyl's contour leaves unburned (model Eq. 39; 1.5 % of n2950's grain), which the design
    curve does not burn. For any other design (a YAML V0 may hold free volume beyond the ports)
    the loaded mass is the mass the design burns (:func:`burned_propellant_mass`).
    """
    burned = burned_propellant_mass(motor)
    cyl = grain_cylinders(motor) if (motor.grain.description or "").startswith("openMotor,") else None
    if not cyl:
        return burned
    loaded = (sum(math.pi / 4.0 * d * d * L for d, L in cyl) - motor.grain.initial_free_volume) * motor.propellant.density
    # the description rounds D and L to 0.1 mm (< 0.2 % of the mass): within that the two are one
    # number (a BATES burns all of its grain), and the design's own burned mass is exact
    return float(loaded) if loaded > burned * (1.0 + 2e-3) else burned


def analysis_ballistics(result, motor=None) -> dict:
    """The ``ballistics`` block of an analysis summary (JSON-ready dict).

    The gauge pressure (absolute less the design's ambient) and the measured thrust, or the
    modelled axial thrust without a load cell; throat area the reconstruction's initial one;
    propellant mass ``result.inputs['propellant_mass_kg']`` (``--propellant-mass`` or the
    design), else the design's when ``motor`` is given.
    """
    fir = result.firing
    th = result.thrust
    meas = th.measured if th.measured is not None else fir.thrust
    src = "measured"
    if meas is None or not np.any(np.asarray(meas) != 0):
        model = getattr(th, "axial_model", None)
        if model is not None and np.shape(model) == np.shape(fir.time):
            meas, src = model, "model"
        else:
            meas, src = None, "none"
    At = None
    st = np.asarray(getattr(result.reconstruction, "nozzle_throat_area", []), np.float64)
    if st.size and np.isfinite(st[0]):
        At = float(st[0])
    At = result.inputs.get("throat_area_m2", At)
    mp = result.inputs.get("propellant_mass_kg")
    amb = result.inputs.get("ambient_pressure_Pa", 101325.0)
    if motor is not None:
        At = motor.nozzle.throat_area
        mp = mp or propellant_mass(motor)  # the loaded mass
        amb = motor.ambient_pressure
    b = ballistic_figures(fir.time, fir.pressure, meas, throat_area_m2=At, propellant_mass_kg=mp,
                          ambient=amb, thrust_source=src)
    return b.as_dict()


def format_ballistics(b: Ballistics) -> str:
    """Two lines of text with the figures, for the screen."""
    def num(v, scale=1.0, fmt=".3g", unit=""):
        return "n/a" if v is None else f"{v / scale:{fmt}}{unit}"

    cls = "n/a" if b.motor_class is None else (
        b.motor_class if b.class_percent is None else f"{b.class_percent:.0f} % {b.motor_class}")
    return (
        f"ignition delay {num(b.ignition_delay_s, fmt='.3f', unit=' s')}, action time "
        f"{num(b.action_time_s, fmt='.3f', unit=' s')}, burn time {num(b.burn_time_s, fmt='.3f', unit=' s')}; "
        f"p avg/max {num(b.average_pressure_Pa, 1e6, unit='')}/{num(b.max_pressure_Pa, 1e6, unit=' MPa')}; "
        f"F avg/max {num(b.average_thrust_N)}/{num(b.max_thrust_N, unit=' N')}\n"
        f"total impulse {num(b.total_impulse_Ns, fmt='.1f', unit=' N s')} (class {cls}), action-time impulse "
        f"{num(b.action_impulse_Ns, fmt='.1f', unit=' N s')}; delivered c* {num(b.delivered_cstar_m_s, fmt='.0f', unit=' m/s')}, "
        f"C_F {num(b.delivered_cf, fmt='.3f')}, Isp {num(b.delivered_isp_s, fmt='.1f', unit=' s')}"
    )
