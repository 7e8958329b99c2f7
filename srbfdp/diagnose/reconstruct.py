"""Algorithm C: the hole area from a pressure trace (paper Sec. 6; docs/model.md 'Algorithm C').

Steps, each vectorised over the samples (1-4 are :func:`srbfdp.model.trace.trace_state`, which
holds the clipping rules: no burning before ignition, p >= 0 in the integrals; here the web is
clipped just past the web thickness, so S_b = 0 once it is burned through):

1. nozzle throat s_t(t) from the ablation law integrated with the measured p(t) (Eq. 21 form);
2. web R(t) = integral a p^n dt from ignition;
3. S_b(t) = f(R(t)) and V(t) = V0 + integral f dR;
4. effective throat s_et from the mass balance, quasi-steady (the paper)
   ``s_et = c* rho_p S_b r_b / p`` or dynamic (keeps the gas storage)
   ``s_et = c* [(rho_p - rho) S_b r_b - V/(kappa R_g T0) dp/dt] / p``;
5. s_h = s_et / k - s_t, with k the calibration of the nominal flow (the pre-fault ratio
   s_et / s_t, see :mod:`srbfdp.diagnose.calibration`).

The hole-area band (``hole_area_lo/hi``) is +-2 sigma with sigma^2 the sum of
(a) the measurement noise of s_h, estimated from the scatter of the raw s_h about its smoothed
course (a robust MAD over a moving window) reduced by the smoothing window's sqrt(N);
(b) the calibration uncertainty sigma_k of the flow scale k times s_et (the scatter of the
calibration window over its effective sample count, or the design's ``uncertainty`` when the
flow scale was not calibrated); (c) the throat uncertainty (design ``uncertainty.throat_radius``,
doubled for the area); (d) the design curve's shape error, ``uncertainty.burn_area_shape``
times the web distance from the calibration window over the web thickness, and the error of
uneven regression (the design curve against itself blurred by ``uncertainty.web_spread``,
:func:`burnout_spread_sigma`), both times s_et (:func:`design_shape_sigma`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.trace import PAST_WEB, trace_state
from ..motor import Baseline, Motor
from ..numerics.sampling import gaussian_blur, robust_sigma, savgol_smooth, uniform_step
from ..physics import burn
from ..results import Reconstruction
from ..physics.gas import Gamma_of, rgt0_of


@dataclass(frozen=True)
class BurnWindow:
    """Times that bound the analysis [s]."""

    ignition: float  # first time p exceeds p_a + 10 % of (p_max - p_a)
    settled: float  # end of the ignition transient (the rise has levelled off)
    burnout: float  # web burnout: midway between the tail-off knee and its steepest fall
    action_end: float  # last time p exceeds p_a + 10 % of (p_max - p_a)
    i_ignition: int
    i_burnout: int
    tail_start: float = float("nan")  # the knee where the final descent starts


def find_burn_window(t: np.ndarray, p: np.ndarray, ambient_pressure: float) -> BurnWindow:
    """Ignition, end of the ignition transient, web burnout and end of action [s].

    Ignition and the end of action use the 10 % level of (p_max - p_a), the usual convention
    for action time. The steepest fall of the (lightly smoothed) pressure after the last time it
    was above 50 % of its maximum marks the blow-down (after burnout the chamber empties
    exponentially, so the fall is fastest right after it); the web burnout is midway between
    that and the knee where the final descent starts (:func:`_tail_knee`).
    """
    h, _ = uniform_step(t)
    span = t[-1] - t[0]
    ps = savgol_smooth(t, p, max(5 * h, span / 400))
    p_max = float(np.max(ps))
    level = ambient_pressure + 0.1 * (p_max - ambient_pressure)
    above = np.flatnonzero(ps > level)
    i_ign = int(above[0]) if above.size else 0
    i_end = int(above[-1]) if above.size else t.size - 1
    # end of the ignition transient: first time p reaches 90 % of the running max of the next 10 % of the burn
    half = np.flatnonzero(ps > ambient_pressure + 0.5 * (p_max - ambient_pressure))
    i_half_last = int(half[-1]) if half.size else i_end
    i_half_first = int(half[0]) if half.size else i_ign
    dp = savgol_smooth(t, p, max(5 * h, span / 200), deriv=1)
    j0 = max(i_half_last - max(3, int(0.02 * (i_end - i_ign))), i_ign)
    j1 = min(i_end + 1, t.size)
    i_steep = j0 + int(np.argmin(dp[j0:j1])) if j1 > j0 else i_end
    i_knee = _tail_knee(t, ps, dp, i_ign, i_steep, p_max)
    i_bo = (i_knee + i_steep) // 2
    # settled: the rise rate has fallen below 10 %/(1 % of the burn), i.e. p is on its plateau
    burn = max(t[i_bo] - t[i_ign], h)
    rate_lim = 0.1 * p_max / (0.01 * burn) * 0.1
    after = np.flatnonzero((np.arange(t.size) >= i_half_first) & (dp < rate_lim))
    i_set = int(after[0]) if after.size else i_half_first
    i_set = min(i_set, i_knee)
    return BurnWindow(
        ignition=float(t[i_ign]), settled=float(t[i_set]), burnout=float(t[i_bo]), action_end=float(t[i_end]),
        i_ignition=i_ign, i_burnout=i_bo, tail_start=float(t[i_knee]),
    )


def _tail_knee(t, ps, dp, i_ign: int, i_steep: int, p_max: float) -> int:
    """Index of the knee where the final pressure descent starts (the tail-off of web burnout).

    The descent is the run of falling pressure that ends at the steepest fall, bounded to the last
    30 % of the burn; the knee is its point farthest above the chord from its start to the
    steepest point, in axes scaled by the burn time and the peak pressure (the "knee" of the
    tangent-bisector construction of motor testing). A sharp BATES burnout gives a knee at the
    top of the cliff; a grain whose web burns out unevenly gives an earlier knee, and the web
    burnout is taken midway between the knee and the steepest fall (its average).
    """
    if i_steep <= i_ign + 3:
        return i_steep
    burn = t[i_steep] - t[i_ign]
    j = i_steep
    rising = np.flatnonzero(dp[i_ign:i_steep] >= 0)
    j_run = i_ign + int(rising[-1]) + 1 if rising.size else i_ign
    j_lim = int(np.searchsorted(t, t[i_steep] - 0.3 * burn))
    j0 = max(j_run, j_lim, i_ign)
    if i_steep - j0 < 3:
        return i_steep
    x = (t[j0:j + 1] - t[j0]) / burn
    y = ps[j0:j + 1] / p_max
    chord = y[0] + (y[-1] - y[0]) * x / x[-1]
    k = int(np.argmax(y - chord))
    return j0 + k if (y - chord)[k] > 0 else i_steep


def derivative_window(motor: Motor, step: float, burn_time: float) -> float:
    """Savitzky-Golay window for dp/dt [s], chosen from the chamber time and the sampling step.

    The storage term contributes tau0 * (dp/dt)/p to s_et/s_t. A quadratic SG derivative over N
    samples of width W has noise ~ sqrt(12) sigma_p / (W sqrt(N)); asking it to add no more
    than the pressure noise itself to s_et gives W^1.5 >= sqrt(12) tau0 sqrt(step). The window is
    that, at least 7 samples, at most 2 % of the burn.
    """
    pr = motor.propellant
    tau0 = motor.grain.initial_free_volume / (Gamma_of(pr) * motor.nozzle.throat_area * np.sqrt(rgt0_of(pr)))
    w = (np.sqrt(12.0) * tau0 * np.sqrt(step)) ** (2.0 / 3.0)
    return float(np.clip(w, 7 * step, max(7 * step, 0.02 * burn_time)))


def hole_smoothing_window(step: float, burn_time: float) -> float:
    """Window over which the hole area is smoothed [s]: 0.5 % of the burn, at least 7 samples.

    A breach grows over seconds; half a percent of the burn resolves that growth while it
    averages the sample noise of s_h down by sqrt(N).
    """
    return float(max(7 * step, 0.005 * burn_time))


def design_shape_sigma(web, motor: Motor, web_ref: float | None = None):
    """Relative one-sigma error of the design's S_b(R) a c* product along the web [-].

    Two parts in quadrature: ``burn_area_shape * |R - R_ref| / web`` (the shape error grows with
    the distance from where the flow was calibrated) and the uneven-burnout term
    :func:`burnout_spread_sigma`.
    """
    unc = motor.uncertainty
    w = motor.grain.web_thickness
    web = np.asarray(web, dtype=float)
    shape = unc.burn_area_shape * np.abs(web - (web_ref or 0.0)) / w
    return np.hypot(shape, burnout_spread_sigma(web, motor))


def burnout_spread_sigma(web, motor: Motor, signed: bool = False):
    """Relative error of S_b(R) from uneven regression [-].

    A real grain does not regress as one surface: its local webs differ by about
    ``web_spread`` times the web (erosive burning, casting, inhibitor), so the burning area it
    shows is the design curve averaged over a Gaussian spread of webs. Where the design curve
    changes steeply (the web end of a BATES, the fins of a finocyl burning out) that average
    departs from the curve; the departure ``|f * N(0, spread) - f| / f`` is taken as the one-sigma
    error. Past the web the curve is zero (burnt out); before R = 0 it is f(0). With ``signed`` it
    returns the signed excess ``f / (f * N(0, spread)) - 1`` the mass balance reads there instead
    (the template of :mod:`.evidence`).
    """
    unc = motor.uncertainty
    g = motor.grain
    w = g.web_thickness
    web = np.asarray(web, dtype=float)
    if unc.web_spread <= 0:
        return np.zeros_like(web)
    n = 1024
    dx = 2.0 * w / n
    grid = np.arange(-0.5 * w, 1.5 * w, dx)
    f = np.where(grid < 0, g.burn_area(0.0), g.burn_area(np.clip(grid, 0.0, None)))
    blurred = gaussian_blur(f, unc.web_spread * w / dx)
    with np.errstate(divide="ignore", invalid="ignore"):
        if signed:  # the excess the design curve reads where the grain burns out unevenly: f/blurred - 1
            rel = np.where(blurred > 0, f / blurred - 1.0, 0.0)
            return np.interp(web, grid, np.clip(rel, -1.0, 1.0))
        rel = np.where(f > 0, np.abs(blurred - f) / f, 1.0)
    return np.interp(web, grid, np.minimum(rel, 1.0))


def baseline_scale(baseline: Baseline, web, motor: Motor):
    """k(R) and its relative sigma along a firing's web, and the mask where R is past the baseline.

    ``baseline`` is a learned correction (:func:`srbfdp.diagnose.baseline.learn_baseline`).

    Beyond the learned range k is held at its edge value and the design's shape uncertainty
    (``burn_area_shape`` per web from the edge, and the web-end spread) takes over.
    """
    web = np.asarray(web, dtype=float)
    k = np.interp(web, baseline.web, baseline.correction)
    sig = np.interp(web, baseline.web, baseline.spread)
    lo, hi = float(baseline.web[0]), float(baseline.web[-1])
    outside = (web < lo) | (web > hi)
    edge = np.where(web > hi, hi, lo)
    # held at the edge: the error grows with the distance times the edge slope, and the design's shape error
    dk = np.gradient(baseline.correction, baseline.web)
    slope = np.where(web > hi, abs(dk[-1] / baseline.correction[-1]), abs(dk[0] / baseline.correction[0]))
    beyond = np.hypot(motor.uncertainty.burn_area_shape / motor.grain.web_thickness, slope) * np.abs(web - edge)
    end = burnout_spread_sigma(web, motor)
    extra = np.where(outside, np.hypot(beyond, np.where(web > hi, end, 0.0)), 0.0)
    return k, np.hypot(sig, extra), outside


def reconstruct(
    t, p, motor: Motor, window: BurnWindow, *, method: str = "dynamic", kappa: float | None = None,
    burn_rate_scale: float = 1.0, flow_scale: float = 1.0, flow_scale_sigma: float | None = None,
    throat: np.ndarray | None = None, web_ref: float | None = None, baseline=None,
) -> Reconstruction:
    """Run Algorithm C on a measured trace; see the module docstring for the steps and the band.

    Parameters
    ----------
    t, p : array_like
        Time [s] and absolute chamber pressure [Pa], strictly increasing time.
    motor : Motor
        Nominal design.
    window : BurnWindow
        From :func:`find_burn_window`.
    burn_rate_scale : float
        Factor on the design's burn-rate coefficient (web calibration). [-]
    flow_scale : float
        k: the nominal ratio s_et/s_t the calibration found; s_et is divided by it. [-]
    flow_scale_sigma : float, optional
        One-sigma relative uncertainty of k. Default: the design's a, c*, rho_p uncertainties
        in quadrature.
    throat : array_like, optional
        Nozzle throat area to subtract instead of the ablation law's [m2] (e.g. read from thrust).
    web_ref : float, optional
        Web at the middle of the calibration window [m]; the design's shape uncertainty
        grows with the distance from it (band term (d)).
    baseline : motor.Baseline, optional
        A learned correction k(R) (:mod:`.baseline`): it replaces ``flow_scale`` along the web,
        its spread replaces terms (b) and (d) inside its range; ``flow_scale_sigma`` is then the
        relative uncertainty of this firing's web calibration, added to the spread.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    pr = motor.propellant
    h, _ = uniform_step(t)
    burn_time = max(window.burnout - window.ignition, 10 * h)
    w_dp = derivative_window(motor, h, burn_time)
    # steps 1-4: S_b = 0 once the web is burned through (clipped just past the table), V full
    state = trace_state(t, p, motor, ignition=window.ignition, burn_rate_scale=burn_rate_scale, web_clip=PAST_WEB,
                        dp_window=w_dp, method=method, kappa=kappa)
    law = state.burn_rate_law
    web, s_b, vol = state.web, state.burn_area, state.free_volume
    s_t = state.throat_area if throat is None else np.asarray(throat, dtype=float)
    s_et_raw = state.effective_throat_area
    unc = motor.uncertainty
    if baseline is not None:
        flow_scale, k_sigma, _ = baseline_scale(baseline, web, motor)
        # this firing's own web calibration sets the level it is read at
        k_sigma = np.hypot(k_sigma, flow_scale_sigma or 0.0)
        shape = np.zeros_like(web)
    else:
        if flow_scale_sigma is None:
            flow_scale_sigma = float(np.sqrt(unc.a_ref**2 + unc.cstar**2 + unc.density**2 + unc.burn_area**2))
        k_sigma = flow_scale_sigma
        # (d) the design curve's shape error and its uneven burnout near the web end
        shape = design_shape_sigma(web, motor, web_ref)
    s_et = s_et_raw / flow_scale
    s_h_raw = s_et - s_t
    w_h = hole_smoothing_window(h, burn_time)
    s_h = savgol_smooth(t, s_h_raw, w_h, order=2)
    # the tail-off knee is excluded: within a few derivative windows of burnout the smoothed
    # dp/dt and the web integral mix the burning and the blow-down regimes
    t_end = min(window.burnout - max(0.01 * burn_time, 3.0 * w_dp, 5.0 * h),
                window.tail_start if np.isfinite(window.tail_start) else np.inf)
    active = (t >= window.settled) & (t <= t_end) & (web < 0.995 * motor.grain.web_thickness)
    # (a) noise: local robust scatter of the raw s_h about the smoothed one, over the window count
    n_w = max(w_h / h, 1.0)
    resid = s_h_raw - s_h
    sig_noise = robust_sigma(resid[active]) / np.sqrt(n_w) if active.any() else 0.0
    # (b) calibration of the flow scale, (c) throat
    model_sigma = np.hypot(k_sigma, shape) * np.ones_like(web)
    sig = np.sqrt(sig_noise**2 + (s_et * model_sigma) ** 2 + (s_t * 2 * unc.throat_radius) ** 2)
    # Outside the burn the mass balance says nothing about the hole: 0 before the chamber has
    # settled (no breach is read into the ignition transient), and the last burning value held
    # through the tail-off (a hole does not close; it cannot grow much in the blow-down).
    s_h, sig = _hold_outside(t, s_h, sig, active, window)
    p_model = burn.quasi_steady_pressure(s_b, s_t, law, pr.density, pr.cstar / flow_scale)
    p_model = np.where(s_b > 0, np.maximum(p_model, motor.ambient_pressure), motor.ambient_pressure)
    return Reconstruction(
        time=t, pressure=p, web=web, burn_area=s_b, free_volume=vol, nozzle_throat_area=s_t,
        effective_throat_area=s_et, hole_area=s_h,
        hole_area_lo=s_h - 2 * sig, hole_area_hi=s_h + 2 * sig, pressure_model=p_model,
        method=method, active=active, model_sigma=model_sigma, flow_scale=flow_scale,
    )


def _hold_outside(t, s_h, sig, active, window: BurnWindow):
    sig = np.broadcast_to(sig, s_h.shape).copy()
    out = s_h.copy()
    if not active.any():
        return np.zeros_like(s_h), sig
    before = t < window.settled
    out[before] = 0.0
    last = int(np.flatnonzero(active)[-1])
    after = np.arange(t.size) > last
    out[after] = s_h[last]
    sig[after] = sig[last]
    return out, sig
