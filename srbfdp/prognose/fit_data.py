r"""The data of the growth-model fits: increments of the decimated pressure and Eq. 20's known terms.

Data: the measured pressure over the fit window ``[start, at]``, block-averaged
(:func:`srbfdp.numerics.sampling.decimate`) to a step H close to the chamber's
pressure relaxation time tau_p = tau0/(1 - n). Why that step: without process noise the
increments' scatter is sensor noise, whose differences are anti-correlated; treating them as
independent (as Eq. 12 does) overstates the noise of slow parameters by about 2/(lambda H)
(lambda = 1/tau_p), so a step near tau_p keeps the posterior honest while the quasi-steady
trajectory (which changes over seconds) is still resolved. The noise intensity D is profiled
(its maximum-likelihood value, Eq. 13, for every parameter value).

One correction to Eq. 20 (ours; docs/model.md takes T = T0): when the pressure falls the gas
expands and cools, T/T0 = 1 + eps with, quasi-steadily,

.. math:: \epsilon = \frac{\gamma - 1}{\gamma}\, \frac{d\ln p/dt}{\kappa_T}, \qquad
          \kappa_T = \frac{\rho_p R_g T_0 S_b r_b}{p V}

(linearising the energy and mass balances of Eq. 9 about T = T0; kappa_T ~ 1/tau0). The
discharge term of Eq. 20 carries sqrt(T/T0): f = -G p (s_t + s_h) sqrt(1 + eps) + B. With p
falling at 10 %/s eps ~ -3e-4, so s_h read through the plain Eq. 20 is low by ~1.5e-4 s_et;
small, but it pulls the weakly identified pressure exponent M (checked against the simulator,
whose T/T0 - 1 the formula matches to ~2 %). d ln p/dt comes from a Savitzky-Golay
derivative of the decimated pressure over 0.2 s. ``temperature_correction=False`` gives the
plain Eq. 20 likelihood of :func:`srbfdp.inference.pressure_sde.increment_log_likelihood`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..inference.pressure_sde import PressureTerms
from ..motor import Motor
from ..numerics.sampling import block_length, decimate, savgol_smooth, uniform_step
from ..physics.gas import Gamma_of, rgt0_of

__all__ = ["FitData", "decimation_factor", "COOLING_WINDOW_S", "cooling_factor", "prepare", "batch_log_likelihood"]


@dataclass(frozen=True)
class FitData:
    """Increments of the (decimated) pressure over the fit window and Eq. 20's known terms there."""

    t: np.ndarray  # decimated times [s]
    p: np.ndarray  # decimated pressure [Pa]
    tm: np.ndarray  # midpoints [s]
    pm: np.ndarray  # [Pa]
    pdot: np.ndarray  # [Pa/s]
    gain: np.ndarray  # G at the midpoints [1/(m2 s)]
    throat: np.ndarray  # s_t (model, calibrated) at the midpoints [m2]
    source: np.ndarray  # B(p_mid) [Pa/s]
    source_dp: np.ndarray  # dB/dp [1/s]
    cool: np.ndarray  # sqrt(T/T0) at the midpoints (1 without the temperature correction) [-]
    h: float  # step [s]
    factor: int  # block length of the decimation [-]
    terms: PressureTerms
    start: float
    end: float

    @property
    def K(self) -> int:
        return int(self.pm.size)


def decimation_factor(motor: Motor, h: float) -> int:
    """Block length n [-] with n h closest to the pressure relaxation time tau0/(1 - n_b) (module doc).

    The block of :func:`srbfdp.numerics.sampling.decimate` chosen from the chamber time
    tau0 = V0/(Gamma s_t0 sqrt(R_g T0)) [s] (docs/model.md, LDPM time scales) and the step h [s]:
    near the relaxation time, not below it as ``track``'s, because there the sensor noise's
    anti-correlated differences would overstate the noise of the slow growth parameters.
    """
    pr = motor.propellant
    tau0 = motor.grain.initial_free_volume / (Gamma_of(pr) * motor.nozzle.throat_area * math.sqrt(rgt0_of(pr)))
    n_b = float(pr.burn_rate.tabs[0].n)
    return block_length(h, tau0 / (1.0 - n_b), rounding="nearest")


#: Window of the Savitzky-Golay derivative for the temperature correction. [s]
COOLING_WINDOW_S = 0.2


def cooling_factor(terms: PressureTerms, t, p, tm, pm) -> np.ndarray:
    """sqrt(T/T0) = sqrt(1 + eps) at the midpoints (module docstring). [-]"""
    h, _ = uniform_step(t)
    win = max(COOLING_WINDOW_S, 5 * h)
    if t.size < 7:
        return np.ones_like(tm)
    dp = np.interp(tm, t, savgol_smooth(t, p, min(win, h * (t.size - 1)), deriv=1))
    pm = np.maximum(pm, 1.0)
    rb = terms.motor.propellant.burn_rate.rate(pm) * terms.burn_rate_scale
    kT = terms.density * terms.rgt0 * terms.at("burn_area", tm) * rb / (pm * terms.at("free_volume", tm))
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = np.where(kT > 0, (terms.gamma - 1.0) / terms.gamma * (dp / pm) / kT, 0.0)
    return np.sqrt(1.0 + np.clip(eps, -0.1, 0.1))


def prepare(t, p, terms: PressureTerms, start: float, end: float, factor: int, *,
            temperature_correction: bool = True) -> FitData:
    """Cut ``[start, end]``, block-average by ``factor`` and evaluate Eq. 20's known terms."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    sel = (t >= start) & (t <= end)
    td, pd = decimate(t[sel], p[sel], factor) if factor > 1 else (t[sel], p[sel])
    tm = 0.5 * (td[1:] + td[:-1])
    pm = 0.5 * (pd[1:] + pd[:-1])
    h, _ = uniform_step(td)
    cool = cooling_factor(terms, td, pd, tm, pm) if temperature_correction else np.ones_like(tm)
    return FitData(
        t=td, p=pd, tm=tm, pm=pm, pdot=np.diff(pd) / np.diff(td), gain=terms.at("gain", tm) * cool,
        throat=terms.at("throat_area", tm), source=terms.source(pm, tm), source_dp=terms.source_dp(pm, tm),
        cool=cool, h=h, factor=int(factor), terms=terms, start=float(td[0]), end=float(td[-1]),
    )


def batch_log_likelihood(data: FitData, hole_area) -> tuple[np.ndarray, np.ndarray]:
    """Log-likelihood of the increments for many hole-area histories at once (midpoint rule).

    Same as :func:`srbfdp.inference.pressure_sde.increment_log_likelihood` with D profiled:
    ``ln L = -K/2 ln(2 pi h D) - h/2 sum v_k - K/2``, D = h mean (pdot - f)^2 (Eq. 13),
    f = -G p (s_t + s_h) + B, v = df/dp.

    Parameters
    ----------
    hole_area : array_like (K,) or (N, K)
        s_h at the midpoints. [m2]

    Returns
    -------
    ll, D : ndarray (N,) or scalars
        [-], [Pa^2/s]
    """
    sh = np.asarray(hole_area, dtype=float)
    one = sh.ndim == 1
    sh = np.atleast_2d(sh)
    s_et = data.throat[None, :] + sh
    r = data.pdot[None, :] - (data.source[None, :] - data.gain[None, :] * data.pm[None, :] * s_et)
    v = data.source_dp[None, :] - data.gain[None, :] * s_et
    K = data.K
    D = data.h * np.mean(r * r, axis=1)
    ll = -0.5 * K * np.log(2.0 * np.pi * data.h * D) - 0.5 * data.h * np.sum(v, axis=1) - 0.5 * K
    return (ll[0], D[0]) if one else (ll, D)
