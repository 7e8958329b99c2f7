"""The pressure SDE of the prognostics (docs/model.md Eq. 20) as linear-drift models for :mod:`.bayes`.

Only p(t) is measured. With T = p/rho ~ T0 (docs/model.md, 'Prognostics'):

    dp/dt = -G(t) p (s_t(t) + s_h(t)) + B(t, p) + sqrt(D) xi(t)                    (Eq. 20)
    G(t)  = gamma Gamma sqrt(R_g T0) / V(t)                                          [1/(m2 s)]
    B     = (gamma S_b(t) / V(t)) (rho_p R_g T0 - p) r_b(p)                         [Pa/s]

R(t), S_b(t), V(t) and s_t(t) follow from the measured p(t) (Algorithm C steps 1-3, Eq. 21)
and are known functions of time here; they are evaluated at the midpoints by interpolation.
Areas enter the coefficients in units of the initial throat area s_t0, for conditioning.

Sensor noise: white sensor noise of variance sigma^2 adds 2 sigma^2/h to the estimated D and,
under the midpoint rule, no first-order bias to the drift coefficients (the increment and the
midpoint noise are uncorrelated: E[(e1 - e0)(e1 + e0)/2] = 0). Callers block-average the data
(:func:`srbfdp.numerics.sampling.decimate`) when the chamber is slow enough, which shrinks that
term; the increment-variance factor of block averaging is passed through.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.trace import trace_state
from ..numerics.sampling import uniform_step
from ..motor import Motor
from .models import LinearDriftModel
from ..physics.gas import Gamma_of, rgt0_of


@dataclass(frozen=True)
class PressureTerms:
    """Known coefficient functions of Eq. 20 on a time grid (SI).

    Attributes
    ----------
    t : ndarray
        Time grid. [s]
    gain : ndarray
        G(t) = gamma Gamma sqrt(R_g T0) / V(t). [1/(m2 s)]
    burn_area : ndarray
        S_b(t). [m2]
    free_volume : ndarray
        V(t). [m3]
    throat_area : ndarray
        s_t(t) from the ablation law. [m2]
    throat_area0 : float
        s_t0, the unit of the area coefficients. [m2]
    """

    t: np.ndarray
    gain: np.ndarray
    burn_area: np.ndarray
    free_volume: np.ndarray
    throat_area: np.ndarray
    throat_area0: float
    gamma: float
    rgt0: float
    density: float
    burn_rate_scale: float
    motor: Motor

    def at(self, name: str, t_mid) -> np.ndarray:
        """A known function interpolated at the midpoint times."""
        return np.interp(t_mid, self.t, getattr(self, name))

    def source(self, p, t_mid) -> np.ndarray:
        """B(t, p) = (gamma S_b / V) (rho_p R_g T0 - p) r_b(p) [Pa/s] (Eq. 20, second term)."""
        p = np.maximum(np.asarray(p, dtype=float), 0.0)
        rb = self.motor.propellant.burn_rate.rate(p) * self.burn_rate_scale
        sb = self.at("burn_area", t_mid)
        v = self.at("free_volume", t_mid)
        return self.gamma * sb / v * (self.density * self.rgt0 - p) * rb

    def source_dp(self, p, t_mid) -> np.ndarray:
        """dB/dp [1/s], for the Jacobian term when the source is part of a basis."""
        p = np.maximum(np.asarray(p, dtype=float), 1.0)
        rb = self.motor.propellant.burn_rate.rate(p) * self.burn_rate_scale
        n = self.motor.propellant.burn_rate.exponent(p)
        sb = self.at("burn_area", t_mid)
        v = self.at("free_volume", t_mid)
        return self.gamma * sb / v * (-rb + (self.density * self.rgt0 - p) * n * rb / p)


def pressure_terms(t, p, motor: Motor, *, ignition: float | None = None, burn_rate_scale: float = 1.0,
                   flow_scale: float = 1.0, baseline=None, zero_after_burnout: bool = False) -> PressureTerms:
    """Build the known functions of Eq. 20 from a measured trace (Algorithm C steps 1-3, Eq. 21).

    R, S_b, V and s_t are :func:`srbfdp.model.trace.trace_state` over the whole record from
    ``ignition``, the web clipped at the web thickness (the design curve holds its last area
    past it unless ``zero_after_burnout``). ``flow_scale`` (the calibration k = nominal s_et/s_t)
    is folded into the throat so that the nominal Eq. 20 balances at the calibrated level: the
    model's s_t becomes k s_t.

    Parameters
    ----------
    t, p : array_like
        Time [s] and absolute pressure [Pa].
    ignition : float, optional
        Time the web integral starts from [s]; default the first sample.
    burn_rate_scale : float
        f_a on the design's a_ref. [-]
    flow_scale : float
        k, the nominal s_et/s_t. [-]
    baseline : motor.Baseline, optional
        A learned correction k(R) along the web; it replaces the scalar ``flow_scale``.
    zero_after_burnout : bool
        S_b = 0 once the web is burned through (the tail-off is then the pure blow-down).
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    t_ign = t[0] if ignition is None else ignition
    state = trace_state(t, p, motor, ignition=t_ign, burn_rate_scale=burn_rate_scale,
                        zero_after_burnout=zero_after_burnout)
    web, sb, vol = state.web, state.burn_area, state.free_volume
    pr = motor.propellant
    gain = pr.gamma * Gamma_of(pr) * np.sqrt(rgt0_of(pr)) / vol
    return PressureTerms(
        t=t, gain=gain, burn_area=sb, free_volume=vol,
        throat_area=state.throat_area * (np.interp(web, baseline.web, baseline.correction) if baseline is not None else flow_scale),
        throat_area0=motor.nozzle.throat_area, gamma=pr.gamma, rgt0=rgt0_of(pr), density=pr.density,
        burn_rate_scale=burn_rate_scale, motor=motor,
    )


def effective_throat_model(terms: PressureTerms) -> LinearDriftModel:
    """Eq. 20 with the effective throat s_et = s_t + s_h as one unknown c (in units of s_t0).

    ``dp/dt = -G p s_t0 c + B(t, p)``: U = -G p s_t0, v = dU/dp = -G s_t0, known drift B.
    This is the model of ``track`` (paper Sec. 4, Fig. 3).
    """
    a0 = terms.throat_area0

    def basis(x, t):
        return (-terms.at("gain", t) * x[:, 0] * a0)[:, None, None]

    def divergence(x, t):
        return (-terms.at("gain", t) * a0)[:, None]

    def known(x, t):
        return terms.source(x[:, 0], t)[:, None]

    return LinearDriftModel(basis, divergence, 1, 1, ("s_et/s_t0",), known,
                            "Eq. 20: dp/dt = -G p s_t0 c + B(t, p)")


def hole_polynomial_model(terms: PressureTerms, t0: float, t_scale: float, orders=(1, 2, 3, 4, 5)) -> LinearDriftModel:
    """Eq. 20 with Eq. 22: s_h(t) = s_t0 sum_m a_m tau^m, tau = (t - t0)/t_scale.

    Known drift ``B - G p s_t``; basis ``U_m = -G p s_t0 tau^m``; Jacobian term
    ``v_m = -G s_t0 tau^m`` (docs/model.md: it must be kept).
    """
    a0 = terms.throat_area0
    m = np.asarray(list(orders), dtype=int)

    def tau_pow(t):
        tau = (np.asarray(t, dtype=float) - t0) / t_scale
        return np.vander(tau, int(m.max()) + 1, increasing=True)[:, m]

    def basis(x, t):
        return (-(terms.at("gain", t) * x[:, 0] * a0)[:, None] * tau_pow(t))[:, None, :]

    def divergence(x, t):
        return -(terms.at("gain", t) * a0)[:, None] * tau_pow(t)

    def known(x, t):
        return (terms.source(x[:, 0], t) - terms.at("gain", t) * x[:, 0] * terms.at("throat_area", t))[:, None]

    return LinearDriftModel(basis, divergence, int(m.size), 1, tuple(f"a{k}" for k in m), known,
                            "Eq. 20 + Eq. 22: s_h = s_t0 sum a_m tau^m")


def drift_with_hole(terms: PressureTerms, p_mid, t_mid, hole_area_mid) -> np.ndarray:
    """The full drift of Eq. 20 for a given hole area at the midpoints [Pa/s].

    For growth models nonlinear in their parameters (a delay, an erosion speed): the caller
    evaluates the likelihood of the increments with this drift for each parameter value.
    """
    g = terms.at("gain", t_mid)
    return -g * p_mid * (terms.at("throat_area", t_mid) + hole_area_mid) + terms.source(p_mid, t_mid)


def increment_log_likelihood(t, p, terms: PressureTerms, hole_area_fn, D: float | None = None):
    """Log-likelihood of the pressure increments under Eq. 20 with a given s_h(t) (midpoint rule).

    ``-ln L = K/2 ln(2 pi h D) + h/2 sum [ v_k + (pdot_k - f_k)^2 / D ]`` with the Jacobian term
    v_k = df/dp at the midpoint (docs/model.md, Eq. 12-16). With ``D=None`` the D that maximises it is
    used (Eq. 13). Returns (log L, D).
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    h, _ = uniform_step(t)
    pm = 0.5 * (p[1:] + p[:-1])
    tm = 0.5 * (t[1:] + t[:-1])
    pdot = np.diff(p) / np.diff(t)
    sh = np.asarray(hole_area_fn(tm), dtype=float)
    f = drift_with_hole(terms, pm, tm, sh)
    g = terms.at("gain", tm)
    v = -g * (terms.at("throat_area", tm) + sh) + terms.source_dp(pm, tm)
    r = pdot - f
    K = r.size
    if D is None:
        D = float(h * np.mean(r**2))
    ll = -0.5 * K * np.log(2 * np.pi * h * D) - 0.5 * h * np.sum(v + r**2 / D)
    return float(ll), float(D)
