"""Posterior of the polynomial growth model (docs/model.md Eq. 20 with Eq. 22-23).

Exact Bayesian linear regression on the increments through
:func:`srbfdp.inference.bayes.infer` (drift linear in a_m, Jacobian term kept).
Prior: a_m ~ N(0, 1) in units of s_t0 (a hole as large as the throat over the data span).
"""

from __future__ import annotations

import math

import numpy as np

from ..inference.models import LinearDriftModel
from ..inference.bayes import infer
from ..inference.pressure_sde import PressureTerms
from .fit_data import FitData, batch_log_likelihood
from .growth import PolynomialGrowth
from .growth_posterior import GrowthPosterior

__all__ = ["POLY_PRIOR_SD", "polynomial_drift_model", "fit_polynomial"]

#: Prior standard deviation of the polynomial coefficients, in units of s_t0.
POLY_PRIOR_SD = 1.0


def polynomial_drift_model(terms: PressureTerms, model: PolynomialGrowth, data: FitData | None = None) -> LinearDriftModel:
    """Eq. 20 + Eq. 22-23 as a linear-drift model: U_m = -G p s_t0 tau^m (0 before t0),
    v_m = -G s_t0 tau^m, known drift B - G p s_t; G carries sqrt(T/T0) of ``data``."""
    a0 = model.throat_area0

    def gain(t):
        g = terms.at("gain", t)
        return g if data is None else g * np.interp(t, data.tm, data.cool)

    def basis(x, t):
        return (-(gain(t) * x[:, 0] * a0)[:, None] * model.basis(t))[:, None, :]

    def divergence(x, t):
        return -(gain(t) * a0)[:, None] * model.basis(t)

    def known(x, t):
        return (terms.source(x[:, 0], t) - gain(t) * x[:, 0] * terms.at("throat_area", t))[:, None]

    return LinearDriftModel(basis, divergence, len(model.orders), 1, tuple(f"a{m}" for m in model.orders), known,
                            model.describe())


def fit_polynomial(data: FitData, model: PolynomialGrowth, prior_sd: float = POLY_PRIOR_SD) -> GrowthPosterior:
    """Exact Bayesian linear regression of Eq. 20 + Eq. 22-23 on the increments."""
    M = len(model.orders)
    lin = polynomial_drift_model(data.terms, model, data)
    post = infer(data.p, data.t, lin, prior_mean=np.zeros(M), prior_cov=np.full(M, prior_sd**2))
    mean, cov = post.mean, post.cov
    ll, D = batch_log_likelihood(data, model.hole_area(data.tm, mean))
    lp = float(-0.5 * np.sum(mean**2) / prior_sd**2 - M * math.log(prior_sd) - 0.5 * M * math.log(2 * math.pi))
    _, logdet = np.linalg.slogdet(cov)
    log_ev = float(ll + lp + 0.5 * M * math.log(2 * math.pi) + 0.5 * logdet)
    return GrowthPosterior(
        model=model, kind="polynomial", names=lin.coef_names(), mean=mean, cov=cov, D=float(D),
        log_likelihood=float(ll), log_prior=lp, log_evidence=log_ev, bic=float(-2 * ll + M * math.log(data.K)),
        K=data.K, prior={"a_m": f"N(0, {prior_sd:g}^2) in units of s_t0", "basis": model.describe()},
        converged=bool(post.converged),
    )
