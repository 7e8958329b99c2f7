"""Windowed tracking of the effective throat s_et and the noise intensity D over a firing (paper Sec. 4).

The model is Eq. 20 with the effective throat as the one unknown (docs/model.md 'Prognostics';
:func:`srbfdp.inference.pressure_sde.effective_throat_model`):

.. math:: \\dot p = -G(t)\\, p\\, s_{t0}\\, c + B(t, p) + \\sqrt{D}\\,\\xi(t), \\qquad s_{et} = c\\, s_{t0}

inferred window by window with Eq. 13-16 (:func:`srbfdp.inference.sequential.infer_windows`):
the posterior of window k is the prior of window k+1 with its covariance inflated,

.. math:: \\Sigma_{prior,k+1} = \\Sigma_{post,k} + \\Sigma_{diff}, \\qquad
          \\Sigma_{diff} = (f\\, c_k)^2,

a relative random walk of f = :data:`DEFAULT_DRIFT` (0.2 %) per 0.1 s window (scaled with the
square root of the window length), so the track follows the slow nozzle ablation and a step.
Abrupt changes are found by the innovation test of :func:`.sequential.detect_changes`
(chi-square, per-window false-alarm probability 1e-4); a flagged window is redone from the
first window's broad prior (``reset_on_change``) so the track jumps instead of creeping.

Choices, stated:

* **decimation** (sensor noise): the midpoint rule needs ``|df/dp| h << 1``. For Eq. 20,
  ``|df/dp| = G s_t - dB/dp``, about ``gamma (1-n)/tau0`` with tau0 = V/(Gamma s_t sqrt(R_g T0))
  (the p-only model's storage coefficient is the adiabatic one; the two-state LDPM's slow
  isothermal mode is ``(1-n)/tau0``, docs/model.md). It is computed from the data over the burn (its
  95th percentile, lambda). Block means of n samples are used with the largest n such that
  ``lambda n h <= 0.1`` (midpoint bias ``(lambda n h)^2/12 <= 0.1 %``) and a window still holds
  at least 50 increments. Sensor noise of variance sigma^2 then adds ``2 sigma^2/(n^2 h)`` to D
  and no first-order bias to c (pressure_sde). A step coarser than ``lambda h > 1`` is refused:
  the chamber is then in equilibrium at every sample and Eq. 20's increments say nothing
  about its dynamics (use ``analyze``, the quasi-steady Algorithm C).
* **noise intensity**: the sensor-noise variance is estimated from the raw increments' lag-1
  autocovariance (``-cov(dp_k, dp_k+1) = sigma^2`` for white sensor noise; the process-noise
  part, ``D lambda h^2 / 2``, is corrected for), and the reported D is
  ``(D_window - 2 sigma^2/(n^2 h)) / ((2 n^2 + 1)/(3 n^2))`` (block-average factor).
* **span**: only windows inside the burn, from the end of the ignition transient plus five
  relaxation times to web burnout minus the larger of 1 % of the burn and five relaxation times.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, OptionError
from ..motor import Motor
from ..numerics.sampling import block_average_variance_factor, block_length, decimate, uniform_step
from .pressure_sde import PressureTerms, effective_throat_model, pressure_terms
from .sequential import DEFAULT_FALSE_ALARM, WindowedPosterior, detect_changes, infer_windows
from ..numerics.threads import one_blas_thread

__all__ = ["TrackResult", "track", "check_window", "burn_terms", "relaxation_rate", "choose_decimation",
           "sensor_noise_variance", "DEFAULT_WINDOW", "DEFAULT_DRIFT", "PRIOR_RELATIVE_STD",
           "MAX_LAMBDA_H", "REFUSE_LAMBDA_H", "MIN_INCREMENTS"]

#: Default window length T [s] (the paper's Fig. 3).
DEFAULT_WINDOW = 0.1
#: Relative random walk of s_et per 0.1 s window put into Sigma_diff [-].
DEFAULT_DRIFT = 0.002
#: Relative one-sigma of the first window's prior on s_et/s_t0 (also the prior after a reset) [-].
PRIOR_RELATIVE_STD = 0.5
#: Decimate while lambda n h stays below this [-].
MAX_LAMBDA_H = 0.1
#: Refuse the dynamical model above this lambda h [-].
REFUSE_LAMBDA_H = 1.0
#: Fewest increments per window after decimation.
MIN_INCREMENTS = 50


def burn_terms(t, p, motor: Motor, ignition: float, burn_rate_scale: float = 1.0) -> PressureTerms:
    """The known functions of Eq. 20 with S_b = 0 once the web is burned through.

    :func:`.pressure_terms` with ``zero_after_burnout``: past web burnout (R >= the web
    thickness) the grain no longer burns, so S_b is 0 there (the tail-off is then the pure
    blow-down ``dp/dt = -G s_t p``); the web stays clipped at the web thickness for V.

    Parameters
    ----------
    t, p : array_like
        Time [s] and absolute pressure [Pa].
    ignition : float
        Start of the web integral. [s]
    burn_rate_scale : float
        Factor on the design's a_ref. [-]
    """
    return pressure_terms(t, p, motor, ignition=ignition, burn_rate_scale=burn_rate_scale, zero_after_burnout=True)


def relaxation_rate(terms: PressureTerms, t, p) -> np.ndarray:
    """|df/dp| of Eq. 20 at the samples: ``G s_t - dB/dp`` [1/s] (about gamma (1-n)/tau0).

    Parameters
    ----------
    terms : PressureTerms
        Known functions of Eq. 20.
    t, p : array_like
        Times [s] and pressures [Pa] where it is wanted.
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    return np.abs(terms.at("gain", t) * terms.at("throat_area", t) - terms.source_dp(p, t))


def choose_decimation(lam: float, h: float, window: float, *, max_lambda_h: float = MAX_LAMBDA_H,
                      min_increments: int = MIN_INCREMENTS) -> int:
    """Block length n: the largest with ``lam n h <= max_lambda_h`` and ``window/(n h) >= min_increments``.

    The block of :func:`srbfdp.numerics.sampling.decimate` chosen from the measured relaxation
    rate (about gamma (1-n)/tau0) rather than tau0 itself: the midpoint rule's bias is
    ``(lam n h)^2 / 12``, so the block is bounded in relaxation times (lam h is the step in
    those units), and a window must still hold ``min_increments`` increments.

    Parameters
    ----------
    lam : float
        Relaxation rate |df/dp|. [1/s]
    h : float
        Raw sampling step. [s]
    window : float
        Window length (use the whole span for a single fit). [s]
    """
    n_rate = block_length(max(lam * h, 1e-300), max_lambda_h)
    n_win = block_length(min_increments * h, window)
    return min(n_rate, n_win)


def sensor_noise_variance(p, lam: float = 0.0, h: float = 0.0, D: float = 0.0) -> float:
    """White sensor-noise variance from the lag-1 autocovariance of the increments [Pa^2].

    .. math:: \\sigma^2 = -\\overline{\\Delta p_k \\Delta p_{k+1}} - D \\lambda h^2 / 2

    (the second term is the process-noise part for an Ornstein-Uhlenbeck chamber; clipped at 0).

    Parameters
    ----------
    p : array_like
        Pressure samples at the raw step. [Pa]
    lam : float
        Relaxation rate. [1/s]
    h : float
        Step. [s]
    D : float
        Process-noise intensity estimate. [Pa^2/s]
    """
    d = np.diff(np.asarray(p, dtype=float))
    if d.size < 3:
        return 0.0
    d = d - d.mean()
    s2 = -float(np.mean(d[1:] * d[:-1])) - 0.5 * D * lam * h * h
    return max(s2, 0.0)


@dataclass(frozen=True)
class TrackResult:
    """Per-window effective throat and noise intensity (W windows); SI.

    Attributes
    ----------
    time : ndarray (W,)
        Window centres. [s]
    area, area_std : ndarray (W,)
        Posterior mean and standard deviation of s_et. [m2]
    noise_intensity : ndarray (W,)
        Process-noise intensity D of Eq. 20 after the sensor-noise and block-average
        corrections. [Pa^2/s]
    noise_intensity_raw : ndarray (W,)
        D of Eq. 13 as the window estimated it. [Pa^2/s]
    changes : list of float
        Change times. [s]
    windows : WindowedPosterior
        The engine's output (coefficient s_et/s_t0).
    """

    time: np.ndarray
    area: np.ndarray
    area_std: np.ndarray
    noise_intensity: np.ndarray
    noise_intensity_raw: np.ndarray
    changes: list[float]
    windows: WindowedPosterior
    throat_area0: float
    window: float
    decimation: int
    step: float
    relaxation_rate: float
    sensor_noise_std: float
    inflation: float
    false_alarm: float
    span: tuple[float, float]
    burn: dict
    notes: tuple[str, ...] = field(default_factory=tuple)

    def change_details(self) -> list[dict]:
        """For each change: the windows just before and after it (a flagged run merged) and their posteriors."""
        thr_flag = self._flags()
        out = []
        for tc in self.changes:
            i = int(np.argmin(np.abs(self.windows.t_start - tc)))
            j = i
            while j < thr_flag.size and thr_flag[j]:
                j += 1
            before = i - 1 if i > 0 else None
            after = j if j < self.time.size else None
            d = {"time_s": tc}
            for name, k in (("before", before), ("after", after)):
                d[name] = None if k is None else {
                    "window_centre_s": float(self.time[k]), "area_m2": float(self.area[k]),
                    "area_std_m2": float(self.area_std[k])}
            if before is not None and after is not None:
                d["relative_change"] = float(self.area[after] / self.area[before] - 1.0)
            out.append(d)
        return out

    def _flags(self) -> np.ndarray:
        from scipy import stats as sps

        dof = np.asarray(self.windows.dof)
        thr = np.where(dof > 0, sps.chi2.isf(self.false_alarm, np.maximum(dof, 1)), np.inf)
        return np.asarray(self.windows.statistic) > thr


def check_window(window) -> float:
    """``window`` [s] when it is a finite positive time, else an :class:`OptionError` on the window.
    :func:`track` checks it first; a caller may check it before it reads anything."""
    if isinstance(window, bool) or not isinstance(window, numbers.Real) or not math.isfinite(window) \
            or not window > 0:
        raise OptionError(f"must be a finite positive time, got {window!r}", field="window")
    return float(window)


@one_blas_thread
def track(t, p, motor: Motor, *, window: float = DEFAULT_WINDOW, drift: float | None = None,
          false_alarm: float = DEFAULT_FALSE_ALARM, decimation: int | None = None,
          burn_rate_scale: float = 1.0) -> TrackResult:
    """Track s_et and D window by window over the burn of a firing (module docstring).

    Parameters
    ----------
    t, p : array_like
        Uniformly sampled time [s] and absolute chamber pressure [Pa].
    motor : Motor
        The design (its a, c*, rho_p, S_b(R), V0, ablation law give the known terms of Eq. 20).
    window : float
        Window length T. [s]
    drift : float, optional
        Relative random walk of s_et per window in Sigma_diff; default
        ``DEFAULT_DRIFT * sqrt(window / 0.1 s)``. [-]
    false_alarm : float
        Per-window false-alarm probability of the change test. [-]
    decimation : int, optional
        Block length; default from :func:`choose_decimation`.
    burn_rate_scale : float
        Factor on the design's a_ref (a calibration). [-]

    Returns
    -------
    TrackResult
    """
    from ..diagnose.reconstruct import find_burn_window

    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    check_window(window)
    try:
        h, _ = uniform_step(t, rtol=0.02, require=True)
    except InputError as exc:
        raise InputError(f"track needs uniform sampling: {exc.message}", field="time") from None
    bw = find_burn_window(t, p, motor.ambient_pressure)
    terms = burn_terms(t, p, motor, bw.ignition, burn_rate_scale)
    inside = (t >= bw.settled) & (t <= bw.burnout)
    if inside.sum() < 10:
        raise InputError("the burn holds fewer than 10 samples; nothing to track", field="pressure")
    lam = float(np.percentile(relaxation_rate(terms, t[inside], p[inside]), 95))
    notes: list[str] = []
    if lam * h > REFUSE_LAMBDA_H:
        raise InputError(
            f"sampling too coarse for the dynamical model: step {h * 1e3:.3g} ms against a chamber "
            f"relaxation time 1/|df/dp| = {1e3 / lam:.3g} ms (lambda h = {lam * h:.2g} > {REFUSE_LAMBDA_H:g}); "
            "every sample is in quasi-steady equilibrium - use 'srbfdp analyze' for this firing",
            field="time")
    if lam * h > MAX_LAMBDA_H:
        notes.append(f"lambda h = {lam * h:.2g}: the midpoint rule biases s_et by about "
                     f"{(lam * h) ** 2 / 12:.1%}")
    burn_time = bw.burnout - bw.ignition
    t_a = bw.settled + 5.0 / lam
    t_b = bw.burnout - max(0.01 * burn_time, 5.0 / lam)
    sel = (t >= t_a) & (t <= t_b)
    n_dec = choose_decimation(lam, h, window) if decimation is None else int(decimation)
    if sel.sum() < n_dec * (window / (n_dec * h) + 2):
        raise InputError(f"the burn between {t_a:.3g} s and {t_b:.3g} s is shorter than one window "
                         f"of {window:g} s", field="window")
    td, pd_ = decimate(t[sel], p[sel], n_dec)
    model = effective_throat_model(terms)
    f = DEFAULT_DRIFT * np.sqrt(window / 0.1) if drift is None else float(drift)
    res = infer_windows(td, pd_, model, window, prior_mean=[1.0], prior_cov=[[PRIOR_RELATIVE_STD ** 2]],
                        inflation=f, reset_on_change=True, false_alarm=false_alarm)
    changes = detect_changes(res, false_alarm=false_alarm)
    a0 = terms.throat_area0
    D_raw = res.D[:, 0, 0]
    hd = n_dec * h
    sigma2 = sensor_noise_variance(p[sel], lam, h, float(np.median(D_raw)))
    vf = block_average_variance_factor(n_dec)
    D = np.maximum(D_raw - 2.0 * sigma2 / (n_dec * hd), 0.0) / vf
    burn = {"ignition_s": bw.ignition, "settled_s": bw.settled, "burnout_s": bw.burnout}
    return TrackResult(
        time=res.t_centre, area=res.mean[:, 0] * a0, area_std=res.std[:, 0] * a0,
        noise_intensity=D, noise_intensity_raw=D_raw, changes=changes, windows=res, throat_area0=a0,
        window=res.window, decimation=n_dec, step=h, relaxation_rate=lam,
        sensor_noise_std=float(np.sqrt(sigma2)), inflation=f, false_alarm=false_alarm,
        span=(float(td[0]), float(td[-1])), burn=burn, notes=tuple(notes),
    )
