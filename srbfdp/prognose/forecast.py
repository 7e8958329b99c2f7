r"""Posterior predictive forward pass of Eq. 20 (docs/model.md 'Prognostics'; paper Sec. 7, Fig. 9).

N parameter sets drawn from the growth model's posterior are carried forward from the cut-off
``at`` to ``to`` together, as numpy arrays over the samples (a loop over time steps, never over
samples). The chamber is taken quasi-steady, which is exact to O(tau0/T) for the time step T
used here (tau0 ~ 10 ms against steps of 10 ms and changes over seconds): Eq. 20 with
dp/dt = 0,

.. math:: \\Gamma \\sqrt{R_g T_0}\\, p\\, (s_t + s_h) = S_b (\\rho_p R_g T_0 - p)\\, r_b(p)

(the form of p = (a rho_p c* S_b / s_et)^(1/(1-n)) that keeps the p/(rho_p R_g T0) term, solved
by Newton's method on ln p), with the first-order correction for the chamber's lag and the
gas's adiabatic cooling while the pressure changes (the same T/T0 = 1 + eps as in
:mod:`.posterior`): linearising Eq. 20 about p_qs,

.. math:: p = p_{qs} - \frac{\dot p_{qs}}{\lambda}\left[1 + \frac{\gamma - 1}{2}
          \frac{\Gamma\sqrt{R_g T_0}\, s_{et}\, p}{\rho_p R_g T_0 S_b r_b}\right],\qquad
          \lambda = \frac{\gamma}{V}\left[\Gamma\sqrt{R_g T_0}\, s_{et} + S_b r_b
          - (\rho_p R_g T_0 - p)\, n\, r_b / p\right]

(p_qs-dot from the previous step; ~0.3 % when the pressure falls at 10 %/s, which moves a
p^0.8 erosion speed by as much). Per step (explicit Euler, step dt):

- web ``R += r_b(p) dt``, S_b = f(R), burnout when R reaches the web thickness;
- nozzle throat ``r_t += v_n (p/p_ref)^(1-beta) (r_t/r_t0)^(-beta) dt`` (Eq. 9), the model's
  s_t = k pi r_t^2 with the calibration k (as in :func:`srbfdp.inference.pressure_sde.pressure_terms`);
- hole radius by the growth law (:class:`.growth.PhysicalGrowth`), capped at the site's limit;
  or, for the polynomial, s_h(t) from Eq. 22-23 clipped to [0, the largest site area].

After a sample's burnout its pressure is the ambient pressure, its thrust 0 and its hole
frozen; the grid stops when every sample has burned out. Thrust: nozzle and hole jets of
:func:`srbfdp.model.ldpm.thrust_components` with the site's axial sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..motor import FaultSite, Motor
from ..physics import hole as hole_geom
from .growth import PhysicalGrowth
from ..physics.gas import Gamma_of, rgt0_of

__all__ = ["StartState", "Forecast", "forecast", "quantiles", "QUANTILES"]

#: The quantiles reported (p05, p50, p95).
QUANTILES = (0.05, 0.5, 0.95)


@dataclass(frozen=True)
class StartState:
    """The known state at the cut-off (from the measured pressure up to it)."""

    time: float  # [s]
    pressure: float  # [Pa]
    web: float  # R [m]
    throat_radius: float  # physical nozzle throat radius r_t [m]
    burn_rate_scale: float = 1.0  # [-]
    flow_scale: float = 1.0  # calibration k [-]
    flow_scale_sigma: float = 0.0  # relative one-sigma of k [-]
    thrust_scale: float = 1.0  # [-]
    baseline: object | None = None  # motor.Baseline: k(R) along the web instead of flow_scale


@dataclass(frozen=True)
class Forecast:
    """Quantiles over time and the samples at the horizon.

    ``hole_area``, ``pressure``, ``thrust`` are (3, T) arrays of the p05/p50/p95 quantiles;
    ``*_at_to`` hold the N samples at the last time.
    """

    time: np.ndarray  # (T,) [s]
    hole_area: np.ndarray  # (3, T) [m2]
    pressure: np.ndarray  # (3, T) [Pa]
    thrust: np.ndarray  # (3, T) [N]
    hole_area_at_to: np.ndarray  # (N,) [m2]
    pressure_at_to: np.ndarray  # (N,) [Pa]
    burnout_s: np.ndarray  # (N,) [s], inf when not burned out by the last time
    n_samples: int
    model: str
    stopped_at_burnout: bool = False

    def at_to(self) -> dict[str, float]:
        q = np.quantile(self.hole_area_at_to, QUANTILES)
        return {"p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2])}


def quantiles(x, axis=0) -> np.ndarray:
    """p05, p50, p95 along ``axis`` (3, ...)."""
    return np.quantile(np.asarray(x, dtype=float), QUANTILES, axis=axis)


def _qs_pressure(motor: Motor, sb, s_et, p_guess, f_a, n_iter=6):
    """Quasi-steady Eq. 20 (module docstring), Newton on ln p, vectorised. [Pa]"""
    pr = motor.propellant
    rgt0 = rgt0_of(pr)
    c1 = Gamma_of(pr) * math.sqrt(rgt0)
    law = pr.burn_rate
    x = np.log(np.maximum(p_guess, motor.ambient_pressure))
    burning = sb > 0
    sb_ = np.where(burning, sb, 1.0)
    for _ in range(n_iter):
        p = np.exp(x)
        rb = f_a * law.rate(p)
        n = law.exponent(p)
        gap = pr.density * rgt0 - p
        F = math.log(c1) + np.log(s_et) + x - np.log(sb_) - np.log(gap) - np.log(rb)
        dF = 1.0 + p / gap - n
        x = x - F / dF
    p = np.exp(x)
    return np.where(burning, np.maximum(p, motor.ambient_pressure), motor.ambient_pressure)


def _lag(motor: Motor, sb, s_et, p, R, f_a):
    """[1 + (gamma-1)/2 ...]/lambda of the lag correction (module docstring). [s]"""
    pr = motor.propellant
    c1 = Gamma_of(pr) * math.sqrt(rgt0_of(pr))
    rb = f_a * pr.burn_rate.rate(p)
    n = pr.burn_rate.exponent(p)
    V = motor.grain.free_volume(np.minimum(R, motor.grain.web_thickness))
    gen = np.maximum(sb * rb, 1e-300)
    lam = pr.gamma / V * (c1 * s_et + sb * rb - sb * (pr.density * rgt0_of(pr) - p) * n * rb / p)
    bracket = 1.0 + 0.5 * (pr.gamma - 1.0) * c1 * s_et * p / (pr.density * rgt0_of(pr) * gen)
    return np.where(sb > 0, bracket / np.maximum(lam, 1e-9), 0.0)


def forecast(motor: Motor, start: StartState, to: float, kind: str, model, params: np.ndarray,
             *, data_t=None, data_p=None, site: FaultSite | None = None, rng=None, dt: float = 0.01,
             max_area: float | None = None) -> Forecast:
    """Carry N posterior samples forward from ``start.time`` to ``to`` (module docstring).

    Parameters
    ----------
    motor : Motor
        The design.
    start : StartState
        The state at the cut-off.
    to : float
        Horizon (absolute time). [s]
    kind : {"physical", "polynomial", "nominal"}
        Growth model kind; ``nominal`` carries s_h = 0.
    model : PhysicalGrowth or PolynomialGrowth or None
        The growth model.
    params : ndarray (N, P)
        Posterior samples of its parameters (N rows; for ``nominal`` only N is used).
    data_t, data_p : ndarray
        The (decimated) measured trace up to the cut-off, to put the physical hole at its
        radius at ``start.time`` for every sample. [s], [Pa]
    site : FaultSite, optional
        Site whose jet direction sets the thrust sign (the physical model's own by default).
    dt : float
        Largest time step. [s]
    max_area : float, optional
        Cap of the polynomial's area (default: the largest site area of the design). [m2]
    """
    rng = np.random.default_rng() if rng is None else rng
    N = int(params.shape[0])
    t_end = float(to)
    span = max(t_end - start.time, 0.0)
    n_steps = max(1, int(math.ceil(span / dt))) if span > 0 else 1
    tgrid = start.time + np.linspace(0.0, span, n_steps + 1)
    h = span / n_steps if span > 0 else 0.0
    pr = motor.propellant
    abl = motor.nozzle.ablation
    rt0 = motor.nozzle.throat_radius
    web_max = motor.grain.web_thickness
    k_noise = 1.0 + start.flow_scale_sigma * rng.standard_normal(N)
    base = start.baseline

    def k_of(R):  # the nominal s_et/s_t: the learned baseline along the web, else the scalar calibration
        if base is None:
            return start.flow_scale * k_noise
        return np.interp(R, base.web, base.correction) * k_noise

    R = np.full(N, start.web)
    rt = np.full(N, start.throat_radius)
    burn_t = np.full(N, np.inf)
    site = site if site is not None else (model.site if isinstance(model, PhysicalGrowth) else None)
    if kind == "physical":
        t_b, t_d, r0, v, M = model.unpack(params)
        t_e = t_b + t_d
        th_now = np.asarray(params, dtype=float)
        Rh = model.radius(np.asarray(data_t), np.asarray(data_p), th_now)[:, -1]
        Rh = np.where(start.time >= t_b, np.maximum(Rh, r0), 0.0)
    else:
        Rh = np.zeros(N)
    if kind == "polynomial":
        cap = max_area if max_area is not None else (max((s.max_area for s in motor.fault_sites), default=np.inf))

    def hole_now(t, Rh):
        if kind == "physical":
            return np.where(t >= t_b, hole_geom.hole_area(model.site, Rh), 0.0)
        if kind == "polynomial":
            return np.clip(model.hole_area(np.array([t]), params)[:, 0], 0.0, cap)
        return np.zeros(N)

    T = tgrid.size
    SH = np.empty((T, N))
    P = np.empty((T, N))
    ST = np.empty((T, N))
    p = np.full(N, start.pressure)
    p_qs = p
    p_qs_prev = p
    last = T
    for j, t in enumerate(tgrid):
        burning = R < web_max
        sb = np.where(burning, motor.grain.burn_area(np.minimum(R, web_max)), 0.0)
        sh = hole_now(t, Rh)
        if j > 0:
            sh = np.where(burning, sh, SH[j - 1])
        s_et = k_of(R) * np.pi * rt * rt + sh
        p_qs = _qs_pressure(motor, sb, s_et, p_qs if j > 0 else p, start.burn_rate_scale)
        p = p_qs
        if j > 0 and h > 0:
            p = p_qs - _lag(motor, sb, s_et, p_qs, R, start.burn_rate_scale) * (p_qs - p_qs_prev) / h
        p_qs_prev = p_qs
        SH[j], P[j], ST[j] = sh, p, np.pi * rt * rt
        if j == T - 1:
            break
        if not burning.any():
            last = j + 1
            break
        rb = np.where(burning, start.burn_rate_scale * pr.burn_rate.rate(p), 0.0)
        R_new = R + rb * h
        just = burning & (R_new >= web_max)
        burn_t = np.where(just, t + h * (web_max - R) / np.maximum(R_new - R, 1e-300), burn_t)
        R = R_new
        if abl.v_ref:
            rt = rt + np.where(burning, abl.v_ref * (p / abl.p_ref) ** (1.0 - abl.beta) * (rt / rt0) ** (-abl.beta), 0.0) * h
        if kind == "physical":
            grow = burning & (t >= t_e)
            Rh = np.minimum(np.where(grow, Rh + model.speed(p, Rh, v, M) * h, Rh), model.r_max)
    tgrid, SH, P, ST = tgrid[:last], SH[:last], P[:last], ST[:last]
    from ..model.ldpm import thrust_components

    _, _, F = thrust_components(motor, P, ST, SH, site)
    F = np.where(P > motor.ambient_pressure * 1.0001, F * start.thrust_scale, 0.0)
    return Forecast(
        time=tgrid, hole_area=quantiles(SH, axis=1), pressure=quantiles(P, axis=1), thrust=quantiles(F, axis=1),
        hole_area_at_to=SH[-1].copy(), pressure_at_to=P[-1].copy(), burnout_s=burn_t, n_samples=N,
        model=kind if model is None else (model.label if isinstance(model, PhysicalGrowth) else "polynomial"),
        stopped_at_burnout=last < T,
    )
