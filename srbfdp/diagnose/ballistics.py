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
from dataclasses import dataclass

import numpy as np

from ..numerics.sampling import trapezoid, window_integral

__all__ = ["G0", "Ballistics", "ballistic_figures", "format_ballistics", "motor_class", "propellant_mass",
           "tangent_bisector_burnout", "analysis_ballistics"]

#: Standard gravity [m/s^2] (for I_sp = I / (m g0)).
G0 = 9.80665
#: Reference level of the time definitions, a fraction of the peak pressure [-].
REFERENCE_FRACTION = 0.10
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
    """First upward and last downward time ``x`` is at ``level`` (linear between samples)."""
    above = x >= level
    if not above.any():
        return None, None
    i0 = int(np.argmax(above))
    if i0 == 0:
        t_on = float(t[0])
    else:
        t_on = float(np.interp(level, [x[i0 - 1], x[i0]], [t[i0 - 1], t[i0]]))
    i1 = int(x.size - 1 - np.argmax(above[::-1]))
    if i1 == x.size - 1:
        t_off = float(t[-1])
    else:
        # x[i1] >= level > x[i1 + 1]: interpolate on the decreasing segment
        t_off = float(np.interp(level, [x[i1 + 1], x[i1]], [t[i1 + 1], t[i1]]))
    return t_on, t_off


def _line_fit(t: np.ndarray, x: np.ndarray) -> tuple[float, float] | None:
    """Least-squares line x = m t + c, or None with fewer than 2 distinct points."""
    if t.size < 2 or np.ptp(t) <= 0:
        return None
    m, c = np.polyfit(t, x, 1)
    return float(m), float(c)


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over ``n`` samples (fewer at the ends)."""
    if n < 2:
        return x
    c = np.concatenate(([0.0], np.cumsum(x)))  # O(N) whatever the window
    i = np.arange(x.size)
    lo = np.clip(i - n // 2, 0, x.size)
    hi = np.clip(i - n // 2 + n, 0, x.size)
    return (c[hi] - c[lo]) / (hi - lo)


def _runs_end(mask: np.ndarray, i: int) -> tuple[int, int]:
    """The first and last index of the run of True in ``mask`` that holds index ``i``."""
    off = np.flatnonzero(~mask)
    before = off[off < i]
    after = off[off > i]
    return (int(before[-1]) + 1 if before.size else 0), (int(after[0]) - 1 if after.size else mask.size - 1)


def tangent_bisector_burnout(t, p, t_on: float, t_off: float) -> float | None:
    """Web burnout time by the tangent-bisector method [s].

    On the trace between the action-time bounds ``[t_on, t_off]``, with time scaled by the
    action time and pressure by the peak (so the angle does not depend on the units), and the
    trace smoothed over 1 % of its samples for the slopes only:

    1. the *tail-off* is the steepest descent after the peak: the run of samples around the
       steepest point whose slope is at least half the steepest; the **tail tangent** is the
       least-squares line through it;
    2. the **steady tangent** is the least-squares line through the trace over the 10 % of the
       action time before the tail-off starts (the end of the burn, whatever its level: a
       boost-sustain or a regressive trace has its tangent where the web runs out);
    3. the two lines meet at a corner; the bisector of the angle they form there (between the
       steady line pointing back in time and the tail line pointing forward) meets the trace
       at web burnout (the crossing nearest the corner).

    None when there are fewer than 6 samples, no descent after the peak, fewer than 2 samples
    in either fit, parallel lines, or no crossing.
    """
    t = np.asarray(t, np.float64)
    p = np.asarray(p, np.float64)
    sel = (t >= t_on) & (t <= t_off) & np.isfinite(p)
    tt, pp = t[sel], p[sel]
    if tt.size < 6 or np.ptp(tt) <= 0:
        return None
    ts = t_off - t_on
    ps = max(float(np.max(pp)), 1e-12)
    u, v = (tt - t_on) / ts, pp / ps
    vs = _smooth(v, max(1, int(round(0.01 * tt.size))))
    slope = np.gradient(vs, u)
    i_max = int(np.argmax(vs))
    if i_max >= tt.size - 2:
        return None
    i_steep = i_max + int(np.argmin(slope[i_max:]))
    steepest = float(slope[i_steep])
    if not steepest < 0:
        return None
    a, b = _runs_end(slope <= 0.5 * steepest, i_steep)
    knee = u[a]
    steady = (u >= knee - 0.10) & (u <= knee)
    steady[:i_max] = False  # not the rise
    if steady.sum() < 2 or b - a + 1 < 2:
        return None
    f1 = _line_fit(u[steady], v[steady])
    f2 = _line_fit(u[a : b + 1], v[a : b + 1])
    if f1 is None or f2 is None:
        return None
    (m1, c1), (m2, c2) = f1, f2
    if abs(m1 - m2) < 1e-9:
        return None
    ux = (c2 - c1) / (m1 - m2)  # the corner
    vx = m1 * ux + c1
    d1 = np.array([-1.0, -m1]) / math.hypot(1.0, m1)  # back along the steady tangent
    d2 = np.array([1.0, m2]) / math.hypot(1.0, m2)  # forward along the tail tangent
    bis = d1 + d2
    if np.linalg.norm(bis) < 1e-12:
        return None
    du, dv = u - ux, v - vx
    dist = du * bis[1] - dv * bis[0]  # signed distance from the bisector line (times |bis|)
    along = du * bis[0] + dv * bis[1]  # position along the bisector from the corner
    after = np.arange(tt.size - 1) >= i_max  # the trace from its peak on (not the rise)
    cross = np.flatnonzero((dist[:-1] * dist[1:] <= 0) & (dist[:-1] != dist[1:]) & after)
    if cross.size == 0:
        return None
    j = int(cross[np.argmin(np.abs(along[cross]) + np.abs(along[cross + 1]))])
    w = dist[j] / (dist[j] - dist[j + 1])
    return float(tt[j] + w * (tt[j + 1] - tt[j]))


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
    pressure : array [Pa], absolute; ``ambient`` [Pa] is subtracted for the 10 % level (give the
        ambient pressure of an absolute trace, 0 for a trace that is already gauge).
    thrust : array [N] or None
    throat_area_m2 : A_t [m^2] for c* and C_F (the initial throat of the design).
    propellant_mass_kg : m_p [kg] for c* and I_sp.
    """
    t = np.asarray(time, np.float64)
    p = np.asarray(pressure, np.float64) - float(ambient)
    notes: list[str] = []
    f = None if thrust is None else np.asarray(thrust, np.float64)
    src = thrust_source or ("measured" if f is not None else "none")
    ok = np.isfinite(t) & np.isfinite(p)
    if f is not None:
        ok &= np.isfinite(f)
    t, p = t[ok], p[ok]
    f = None if f is None else f[ok]
    if t.size < 2:
        return Ballistics(*([None] * 20), thrust_source=src, notes=("fewer than 2 samples",))
    pmax = float(np.max(p))  # gauge: the 10 % level is of the rise above ambient
    t_on = t_off = None
    if pmax > 0:
        t_on, t_off = _crossings(t, p, REFERENCE_FRACTION * pmax)
    if f is not None and not np.any(f != 0):
        notes.append("the thrust channel reads exactly 0 throughout: no load cell; no impulse")
        f = None
        src = "none"
    action = None if t_on is None else t_off - t_on
    delay = None if t_on is None else t_on - float(t[0])
    web = None
    if t_on is not None and action and action > 0:
        web = tangent_bisector_burnout(t, p, t_on, t_off)
    burn = None if web is None else web - t_on
    if web is None and t_on is not None:
        notes.append("no clear tail-off for the tangent-bisector burnout: burn time not given")
    p_int = a_p = None
    pa = p + float(ambient)  # the absolute chamber pressure drives the flow (m_dot = p A_t / c*)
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
        average_pressure_Pa=a_p, max_pressure_Pa=pmax + float(ambient), average_thrust_N=F_avg, max_thrust_N=F_max,
        pressure_integral_Pa_s=p_int, delivered_cstar_m_s=cstar, delivered_cf=cf, delivered_isp_s=isp,
        propellant_mass_kg=mp, throat_area_m2=At, motor_class=letter, class_percent=pct,
        thrust_source=src, notes=tuple(notes),
    )


def propellant_mass(motor) -> float:
    """Propellant mass of a design [kg]: burned volume from R = 0 to burnout times density."""
    return float(motor.grain.propellant_volume * motor.propellant.density)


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
        mp = mp or propellant_mass(motor)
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
