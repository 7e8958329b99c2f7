"""Plausibility of a firing against its design, before any physics is fitted to it.

A trace in the wrong unit, on a millisecond clock read as seconds, or with a hole in the record
does not fail loudly in the analysis: it gives a confident verdict on nonsense. These checks
compare orders of magnitude with what the design itself predicts and stop (an
:class:`~srbfdp.errors.InputError`, exit 2) where no design error, breach or sensor drift could
explain the difference, and add a loud note (``WARNING: ...``, which reaches ``summary.json``)
where the difference is large but not impossible.

| check | compares | note beyond | error beyond |
|---|---|---|---|
| pressure level | measured peak / the design's quasi-steady peak | 5x | 30x |
| thrust level | measured F / C_F,eff p A_t at the measured p (a live load cell; eta C_F, Eq. 37 for a .ric) | 3x | 30x |
| time scale | web burned at the measured p over the burn / the design's web | 30x (unit stated) | 30x (no unit) |
| gaps | the longest missing stretch inside the burn / the burn | 5 % (or 10 tau0) | 25 % |
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import FiringFileError
from ..motor import Motor
from ..results import Firing
from . import reconstruct as rc

__all__ = ["check_plausibility", "design_peak_pressure"]

# The measured peak pressure against the design's quasi-steady peak. Real firings sit within
# 0.8-1.3 of their design (openMotor's designs miss by 10-25 %); a breach open from ignition
# with a hole of a few throat areas lowers the level by up to ~10x ((1 + A_h/A_t)^(1/(1-n))), and a
# case bursts at 1.5-2.5x its design pressure. 30x either way is beyond all of that: only a unit
# mix-up (kPa/Pa 1000, psi/Pa 6895, bar/Pa 1e5) or a wrong design explains it.
PRESSURE_RATIO_ERROR = 30.0
# Beyond 5x the analysis still runs, with a loud note: unit slips of 6.9 (psi/kPa), 10 (bar/MPa)
# and 14.5 (psi/bar) land here, and so does a grossly wrong design.
PRESSURE_RATIO_NOTE = 5.0
# The measured thrust against eta C_F p A_t at the measured pressure: C_F of a real nozzle lies
# within ~30 % of the design's (no nozzle beats its vacuum C_F) and an eroding throat grows its
# area by well under 2x, so real firings give 0.8-1.2. A hole venting forward lowers it; 30x is
# beyond any hole that leaves a pressure to read. lbf/N (4.45) and kgf/N (9.8) slips land
# between the note (3x) and the error; kN/N (1000) beyond the error.
THRUST_RATIO_ERROR = 30.0
THRUST_RATIO_NOTE = 3.0
# A live load cell rises with the chamber pressure (F ~ C_F p A_t): its level at high pressure
# stands above its level at low pressure (before ignition, in the tail-off) by many times its
# sample-to-sample noise, in any unit. One that does not (within this many noise sigmas, or a
# channel that reads one constant value) is a dead or unplugged load cell, not a thrust to check.
THRUST_MIN_RISE_SIGMA = 5.0
# The web the design's burn-rate law burns at the measured pressure over the measured burn,
# against the design's web. Real burns give 0.8-1.05 (burn-rate scales 0.5-2 are what calibration
# corrects); 30x is beyond any burn-rate error, and a millisecond clock read as seconds gives 1000x.
TIME_RATIO_ERROR = 30.0
# Gaps in the record inside the burn: a stretch with no samples longer than GAP_STEPS median steps
# (missing samples, not an irregular logger) and longer than 5 % of the burn or GAP_TAU chamber
# time constants (a step of the throat or a hole settles to e^-10 of its new level within 10 tau0:
# the transient that would date it passes unseen) is a loud note; one longer than a quarter of
# the burn leaves too little of it to analyse. Real records: irregular loggers step up to ~4.3x
# their median (openMotor's), up to ~6 tau0 (olympus); none reaches 5 % of its burn.
GAP_STEPS = 5.0
GAP_BURN_NOTE = 0.05
GAP_TAU = 10.0
GAP_BURN_ERROR = 0.25


def design_peak_pressure(motor: Motor) -> float:
    """Largest quasi-steady chamber pressure along the design's web [Pa] (nominal throat, no hole)."""
    from ..physics.burn import quasi_steady_pressure

    g, pr = motor.grain, motor.propellant
    web = np.linspace(0.0, g.web_thickness, 257)
    p = quasi_steady_pressure(g.burn_area(web), motor.nozzle.throat_area, pr.burn_rate, pr.density, pr.cstar)
    p = np.asarray(p, dtype=float)
    return float(np.nanmax(np.where(np.isfinite(p), p, np.nan))) if np.isfinite(p).any() else float("nan")


def _fmt(x: float, unit: str) -> str:
    if unit == "s" and abs(x) >= 1:
        return f"{x:.4g} s"
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return f"{x / scale:.3g} {prefix}{unit}"
    if unit == "s" and 0 < abs(x) < 1:
        return f"{x * 1e3:.3g} ms"
    return f"{x:.3g} {unit}"


def _times(r: float) -> str:
    return f"{r:.3g}x" if r >= 1 else f"1/{1 / r:.3g}"


def _read_as(firing: Firing, role: str) -> str:

    unit = firing.units.get(role)
    col = firing.columns.get(role)
    name = f"the {role} column {col!r}" if col else f"the {role}"
    if unit is None:
        return name
    return f"{name}, taken as {unit} (no unit in its header)," if role in firing.units_assumed else f"{name}, read in {unit},"


def _mixup(value_si: float, firing: Firing, role: str, target: float) -> str:
    """``"the numbers look like kPa read as Pa"`` when a common unit brings the value near ``target``."""
    from ..units import unit_guesses

    unit = firing.units.get(role)
    guesses = unit_guesses(value_si, unit, role, target / 3.0, target * 3.0)
    if not guesses:
        return ""
    return f"the numbers look like {guesses[0]} read as {unit or 'SI'}"


def check_ignition_hint(firing: Firing, motor: Motor, p_max: float) -> str:
    """For the no-ignition error: the unit that would bring the peak near the design's pressure, or ''."""
    try:
        target = design_peak_pressure(motor)
    except Exception:  # noqa: BLE001 - only a hint; a design that cannot give it gets none
        return ""
    if not (math.isfinite(target) and target > 0):
        return ""
    mix = _mixup(p_max, firing, "pressure", target)
    return f"; {mix} (the design's quasi-steady pressure peaks at {_fmt(target, 'Pa')})" if mix else ""


def check_plausibility(firing: Firing, motor: Motor) -> list[str]:
    """Order-of-magnitude checks of a firing against its design; returns loud notes, raises on nonsense.

    Raises
    ------
    FiringFileError
        Pressure or thrust 30x off the design, a clock that looks like milliseconds read as
        seconds (no unit in the header), or a gap of more than a quarter of the burn.
    """
    from ..numerics.sampling import robust_peak

    t, p = firing.time, firing.pressure
    notes: list[str] = []
    if t.size < 4:
        return notes
    window = rc.find_burn_window(t, p, motor.ambient_pressure)
    _time_scale(firing, motor, window, notes)
    _pressure_level(firing, motor, robust_peak(p), notes)
    if firing.thrust is not None:
        _thrust_level(firing, motor, window, notes)
    _gaps(firing, motor, window, notes)
    return notes


def _error(firing: Firing, role: str, message: str) -> FiringFileError:
    return FiringFileError(message, source=firing.source or None, field=firing.columns.get(role))


def _pressure_level(firing: Firing, motor: Motor, peak: float, notes: list[str]) -> None:
    design = design_peak_pressure(motor)
    if not (math.isfinite(design) and design > 0 and math.isfinite(peak) and peak > 0):
        return
    r = peak / design
    if 1.0 / PRESSURE_RATIO_NOTE <= r <= PRESSURE_RATIO_NOTE:
        return
    mix = _mixup(peak, firing, "pressure", design)
    what = (f"{_read_as(firing, 'pressure')} peaks at {_fmt(peak, 'Pa')} absolute where the design's "
            f"quasi-steady pressure peaks at {_fmt(design, 'Pa')} ({_times(r)} the design)")
    if not (1.0 / PRESSURE_RATIO_ERROR <= r <= PRESSURE_RATIO_ERROR):
        raise _error(firing, "pressure",
                     f"{what}: no design error or breach moves the level {PRESSURE_RATIO_ERROR:g}x; "
                     f"{mix + ': ' if mix else ''}check the pressure column and its unit (--pressure-col, "
                     "--pressure-unit) and the design's burn-rate law, c* and throat")
    notes.append(f"WARNING: {what}; {mix + ', or ' if mix else ''}the design is far from this motor: check the "
                 "pressure unit and the design before trusting the hole area")


def _thrust_level(firing: Firing, motor: Motor, window, notes: list[str]) -> None:
    from ..physics.nozzle_losses import delivered_thrust_coefficient

    t, p, F = firing.time, firing.pressure, firing.thrust
    pa = motor.ambient_pressure
    burn = (t >= window.ignition) & (t <= window.action_end)
    if burn.sum() < 5:
        return
    fb, pb = F[burn], p[burn]
    p_max = float(np.max(pb))
    high = pb > pa + 0.5 * (p_max - pa)
    if high.sum() < 3:
        return
    low = p < pa + 0.2 * (p_max - pa)  # anywhere in the record: before ignition, the tail-off
    step = np.diff(F)
    np.abs(step, out=step)
    noise = 1.4826 * float(np.median(step, overwrite_input=True)) / math.sqrt(2.0)
    del step
    rise = abs(float(np.median(fb[high])) - float(np.median(F[low]))) if low.sum() >= 3 else float("inf")
    if np.ptp(fb) == 0 or not rise > THRUST_MIN_RISE_SIGMA * noise:
        notes.append(f"WARNING: {_read_as(firing, 'thrust')} does not rise with the chamber pressure (a dead or "
                     "unplugged load cell?); its level is not checked against the nozzle")
        return
    noz = motor.nozzle
    # the delivered C_F of the design's nozzle at its initial throat (eta C_F, or Eq. 37 for a .ric)
    model = delivered_thrust_coefficient(noz, motor.propellant.gamma, pb[high], noz.throat_area, pa) * pb[high] * noz.throat_area
    m, f = float(np.median(model)), float(np.median(fb[high]))
    if not (m > 0 and math.isfinite(f)) or f == 0:
        return
    r = abs(f) / m
    if 1.0 / THRUST_RATIO_NOTE <= r <= THRUST_RATIO_NOTE:
        return
    mix = _mixup(abs(f), firing, "thrust", m)
    what = (f"{_read_as(firing, 'thrust')} reads {_fmt(abs(f), 'N')} (median over the burn's upper half) where "
            f"the nozzle gives {'C_F,adj' if noz.loss_model == 'openmotor' else 'eta C_F'} p A_t = {_fmt(m, 'N')} "
            f"at the measured pressure ({_times(r)})")
    if not (1.0 / THRUST_RATIO_ERROR <= r <= THRUST_RATIO_ERROR):
        raise _error(firing, "thrust",
                     f"{what}: no nozzle or breach moves the thrust {THRUST_RATIO_ERROR:g}x from that; "
                     f"{mix + ': ' if mix else ''}check the thrust column and its unit (--thrust-col, --thrust-unit)")
    notes.append(f"WARNING: {what}; {mix + ', or ' if mix else ''}check the load cell's calibration and the "
                 "nozzle in the design")


def _time_scale(firing: Firing, motor: Motor, window, notes: list[str]) -> None:
    from ..physics.burn import web_from_pressure

    t, p = firing.time, firing.pressure
    sel = (t >= window.ignition) & (t <= window.burnout)
    web = motor.grain.web_thickness
    if sel.sum() < 2 or not web > 0:
        return
    burned = float(web_from_pressure(t[sel], p[sel], motor.propellant.burn_rate)[-1])
    r = burned / web
    if not (r > TIME_RATIO_ERROR):
        return
    duration = window.burnout - window.ignition
    expected = duration / r
    what = (f"the burn lasts {_fmt(duration, 's')} on this clock, but at the measured pressure the design's "
            f"burn-rate law burns its {web * 1e3:.3g} mm web in {_fmt(expected, 's')} ({_times(r)} longer)")
    if "time" in firing.units_assumed:
        from ..units import unit_guesses

        guess = (unit_guesses(duration, None, "time", expected / 3.0, expected * 3.0) or ["ms"])[0]
        word = {"ms": "milliseconds", "us": "microseconds"}.get(guess, guess)
        raise _error(firing, "time",
                     f"{what}; the time column has no unit in its header and looks like {word}: give --time-unit {guess}")
    notes.append(f"WARNING: {what}: check the time unit ({firing.units.get('time')!r}) and the design's burn-rate law")


def _gaps(firing: Firing, motor: Motor, window, notes: list[str]) -> None:
    from ..model.ldpm import chamber_time_constant

    t = firing.time
    burn = window.burnout - window.ignition
    if not burn > 0:
        return
    dt = np.diff(t)
    h = float(np.median(dt))
    # only the long steps can be gaps: the overlap with the burn is computed for those alone, so a
    # 12 M-sample record holds one step array, not four full-length temporaries
    long_steps = np.flatnonzero(dt > GAP_STEPS * h)
    del dt
    lo = np.maximum(t[long_steps], window.ignition)
    hi = np.minimum(t[long_steps + 1], window.burnout)
    inside = np.maximum(hi - lo, 0.0)  # the part of each step that lies inside the burn
    try:
        tau0 = float(chamber_time_constant(motor))
    except Exception:  # noqa: BLE001 - a design without a free volume: the burn fraction alone
        tau0 = float("inf")
    limit = max(GAP_STEPS * h, min(GAP_BURN_NOTE * burn, GAP_TAU * tau0))
    picked = inside > limit
    gaps = long_steps[picked]
    if not gaps.size:
        return
    j = int(np.argmax(inside[picked]))
    k = int(gaps[j])
    g = float(t[k + 1] - t[k])
    share = float(inside[picked][j]) / burn
    what = (f"{t[k + 1] - t[k]:.3g} s with no samples inside the burn ({t[k]:.6g}-{t[k + 1]:.6g} s; "
            f"the burn runs {window.ignition:.4g}-{window.burnout:.4g} s, the median step is {_fmt(h, 's')})")
    if share > GAP_BURN_ERROR:
        raise _error(firing, "time",
                     f"the record has {what}: {share:.0%} of the burn is missing, more than "
                     f"{GAP_BURN_ERROR:.0%}; the analysis cannot read the burn across it: give the whole record")
    more = f" ({gaps.size} such gaps)" if gaps.size > 1 else ""
    notes.append(f"WARNING: the record has {what}{more}: {share:.0%} of the burn, {g / tau0:.3g} chamber time "
                 "constants; a breach opening there is seen only after it, and the hole area across it is interpolated"
                 if math.isfinite(tau0) else
                 f"WARNING: the record has {what}{more}: {share:.0%} of the burn; the hole area across it is interpolated")
