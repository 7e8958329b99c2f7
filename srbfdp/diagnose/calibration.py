"""Calibration of the nominal baseline before a breach is read (docs/model.md, end of Algorithm C).

A 1 % error in any of eta, c*, a, rho_p goes straight into s_h = s_et - s_t, and real designs
miss real motors by more. Two corrections are made, both recorded in ``summary.json``:

- **burn-rate scale** f_a from the web: the web burned between ignition and web burnout is the
  design's web thickness, so ``f_a = web / integral r_b(p) dt`` over the measured burn. This
  holds with a breach too (the hole lowers p and so r_b, and the integral sees that).
- **flow scale** k, the nominal ratio s_et/s_t (the paper's pre-fault normalisation): the median
  of s_et/s_t over a window where the motor is taken as nominal: this firing before
  ``--calibrate-until`` (default: the first 15 % of the burn after the ignition transient), or
  the whole burn of a nominal firing of the same motor (``--calibrate-on``).
- with thrust, the **thrust scale** k_F, the nominal ratio of the thrust-derived throat
  F/(C_F,eff p) to the law's throat over the same window (C_F,eff = eta C_F, or openMotor's
  C_F,adj for a ``.ric`` design, Eq. 37).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.trace import trace_state
from ..motor import Motor
from ..numerics.sampling import robust_sigma, uniform_step
from ..results import Calibration
from . import reconstruct as rc

#: Default calibration window: this fraction of the burn after the ignition transient.
DEFAULT_SELF_FRACTION = 0.15
#: Web calibration is applied only within this range of f_a (else the burnout is not credible).
WEB_SCALE_RANGE = (0.6, 1.6)


def web_scale_sigma(t, window: rc.BurnWindow) -> float:
    """Relative one-sigma of the web calibration f_a [-]: the web burnout is known to half the
    spread between the tail-off knee and the steepest fall (or to the sampling step, if larger),
    over the burn time."""
    h, _ = uniform_step(np.asarray(t, dtype=float))
    burn = max(window.burnout - window.ignition, h)
    knee = window.tail_start if np.isfinite(window.tail_start) else window.burnout
    return float(max(h, abs(window.burnout - knee)) / burn)


def web_burn_rate_scale(t, p, motor: Motor, window: rc.BurnWindow) -> tuple[float, str | None]:
    """f_a = web / integral_{ignition}^{burnout} r_b(p) dt [-], and a note when not applied.

    The integral is the design law's web of :func:`srbfdp.model.trace.trace_state` from the
    first sample at or after ignition to the burnout, not clipped (web_clip None) [m].
    """
    sel = (t >= window.ignition) & (t <= window.burnout)
    if sel.sum() < 5:
        return 1.0, "web calibration skipped: too few samples between ignition and burnout"
    upto = t <= window.burnout
    R_end = float(trace_state(t[upto], p[upto], motor, ignition=window.ignition, origin="ignition",
                              web_clip=None).web[-1])
    if R_end <= 0:
        return 1.0, "web calibration skipped: no burn found"
    f = motor.grain.web_thickness / R_end
    lo, hi = WEB_SCALE_RANGE
    if not lo <= f <= hi:
        return 1.0, (
            f"web calibration not applied: it asks for a burn-rate factor of {f:.3f}, outside {lo}-{hi};"
            " the burnout in the data does not match the design's web"
        )
    return f, None


def thrust_throat(t, p, thrust, motor: Motor, s_et=None, axial_sign: float = 0.0):
    """Nozzle throat read from the load cell [m2]: s_t = (F/p - sign C_Fh s_et)/(C_F,eff - sign C_Fh).

    From F = C_F,eff p s_t + sign C_Fh p (s_et - s_t) (docs/model.md, 'When thrust is measured'),
    C_F,eff the delivered thrust coefficient of the design's nozzle (eta C_F, or openMotor's
    C_F,adj of Eq. 37 for a ``.ric`` design: :func:`srbfdp.physics.nozzle_losses.delivered_thrust_coefficient`,
    the one the forward model's thrust uses): the axial part of a sonic hole jet (C_Fh = C_F at
    eps = 1) is taken off when the hypothesis is a forward (sign -1) or aft (+1) jet. C_F,eff
    depends on s_t (eps = A_e/s_t, and the throat-length factor on D_t), so three fixed-point
    passes are made (C_F changes by < 0.1 % per % of throat).
    """
    from ..physics import gas
    from ..physics.nozzle_losses import delivered_thrust_coefficient

    pr = motor.propellant
    p = np.maximum(np.asarray(p, dtype=float), 1.0)
    F = np.asarray(thrust, dtype=float)
    cf_h = gas.thrust_coefficient(pr.gamma, np.ones_like(p), p, motor.ambient_pressure)
    s_t = np.full_like(p, motor.nozzle.throat_area)
    s_et = np.zeros_like(p) if s_et is None else np.asarray(s_et, dtype=float)
    for _ in range(3):
        cf = delivered_thrust_coefficient(motor.nozzle, pr.gamma, p, np.maximum(s_t, 1e-12), motor.ambient_pressure)
        s_t = (F / p - axial_sign * cf_h * s_et) / (cf - axial_sign * cf_h)
    return s_t


def calibrate(
    t, p, motor: Motor, window: rc.BurnWindow, *, thrust=None, until: float | None = None,
    method: str = "dynamic", whole_burn: bool = False, source: str = "self", use_web: bool = True,
) -> Calibration:
    """Burn-rate, flow and thrust scales from a window of a firing taken as nominal.

    Parameters
    ----------
    t, p : array_like
        Time [s], absolute pressure [Pa].
    until : float, optional
        End of the nominal window [s] on the firing's clock. Default: the first 15 % of the
        burn after the ignition transient (or the whole burn when ``whole_burn``).
    whole_burn : bool
        Take the whole burn as nominal (a sister firing).
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    notes: list[str] = []
    f_a, note = web_burn_rate_scale(t, p, motor, window) if use_web else (1.0, None)
    if note:
        notes.append(note)
    burn_time = window.burnout - window.ignition
    t0 = window.settled
    if whole_burn:
        t1 = window.burnout - 0.03 * burn_time
    elif until is not None:
        t1 = float(until)
    else:
        t1 = t0 + DEFAULT_SELF_FRACTION * burn_time
    rec = rc.reconstruct(t, p, motor, window, method=method, burn_rate_scale=f_a)
    ratio = rec.effective_throat_area / rec.nozzle_throat_area
    sel = (t >= t0) & (t <= t1) & rec.active & np.isfinite(ratio)
    if sel.sum() < 3:
        # short records (or --calibrate-until at the start): widen to the first samples of the burn
        sel = rec.active & np.isfinite(ratio)
        idx = np.flatnonzero(sel)[: max(3, int(0.1 * sel.sum()))]
        sel = np.zeros_like(sel)
        sel[idx] = True
        notes.append("calibration window too short: the first burning samples were used")
        if sel.sum() < 3:
            return Calibration(source="none", notes=tuple(notes + ["no burning samples to calibrate on"]))
    k = float(np.median(ratio[sel]))
    h, _ = uniform_step(t)
    n_eff = max(sel.sum() * h / max(rc.hole_smoothing_window(h, burn_time), h), 1.0)
    k_sigma = float(robust_sigma(ratio[sel]) / k / np.sqrt(n_eff))
    # a slow drift inside the window is model error too: add half the change across it
    tt = t[sel]
    if tt.size > 5 and tt[-1] > tt[0]:
        slope = np.polyfit(tt - tt[0], ratio[sel], 1)[0]
        k_sigma = float(np.hypot(k_sigma, 0.5 * abs(slope) * (tt[-1] - tt[0]) / k))
    k_f = None
    if thrust is not None:
        s_tf = thrust_throat(t, p, thrust, motor)
        r_f = s_tf / rec.nozzle_throat_area
        good = sel & np.isfinite(r_f)
        if good.sum() >= 3:
            k_f = float(np.median(r_f[good]))
    return Calibration(
        burn_rate_scale=f_a, flow_scale=k, flow_scale_sigma=k_sigma, thrust_scale=k_f, source=source,
        window_s=(float(t[sel][0]), float(t[sel][-1])), notes=tuple(notes),
    )


def with_source(cal: Calibration, source: str) -> Calibration:
    return replace(cal, source=source)
