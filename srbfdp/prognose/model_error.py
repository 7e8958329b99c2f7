r"""The model-error term of the forecast bands, calibrated out of sample on the data before the
cut-off (docs/model.md 'Prognostics').

The posterior of a growth law carries the noise of the data, not the error of the law itself:
a heat-transfer law fitted to a hole that accelerates otherwise extrapolates with a narrow band
around a wrong curve. Each law is therefore also fitted on the first part of the fit window
only, ``[start, at - L]``, for the holdouts L of :data:`HOLDOUT_FRACTIONS` of the span after
the onset (at least :data:`MIN_HOLDOUT_S`), and its hole area s_h over each held-out last part
(on the measured pressure: the fits' Eq. 20 hole history) is compared with that of the fit on
the whole window. With e(l) = ln(s_h,trunc / s_h,full) at lead l = t - (at - L) of the held-out
midpoints, pooled over the holdouts,

.. math:: c^2 = \frac{\sum_l e(l)^2}{\sum_l l^2}\qquad [1/s^2]

is the least-squares slope of |e| against the lead through the origin: a log-rate error. In
the forward pass each sample carries d = c z, z ~ N(0, 1), and its hole area after the cut-off
becomes s_h(t) exp(d (t - at)) (:class:`srbfdp.prognose.forecast.Group`): a discrepancy whose
log-sd c (t - at) grows with the forecast lead and is zero at the cut-off. The truncated fit
has less data than the full one, so c errs on the wide side.

The same truncated fits weight the model average (:func:`predictive_weights`): the log density
of the held-out pressure increments under each truncated fit, the likelihood of
:func:`.fit_data.batch_log_likelihood` on the held-out midpoints, scores how well a law
*predicts*, where the evidence of the whole window scores how well it *fits* (a quintic
polynomial fits anything and extrapolates nowhere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError
from .fit_data import FitData, prepare
from .growth import PolynomialGrowth
from .growth_posterior import GrowthPosterior
from .physical_fit import hole_area_on_data, maximize_physical, physical_prior
from .polynomial_fit import fit_polynomial

__all__ = ["HOLDOUT_FRACTIONS", "MIN_HOLDOUT_S", "ModelError", "holdout_error", "held_out_log_density",
           "predictive_weights"]

#: Held-out shares of the data after the onset, one truncated fit each. [-]
HOLDOUT_FRACTIONS = (1.0 / 3.0, 1.0 / 2.0)
#: Shortest held-out span. [s]
MIN_HOLDOUT_S = 0.3
#: Hole areas below this fraction of s_t0 are left out of e(l) (the log of a closed hole). [-]
AREA_FLOOR_FRACTION = 1e-3


@dataclass(frozen=True)
class ModelError:
    """The calibrated log-rate model error of one growth law (module docstring)."""

    rate: float | None  # c [1/s]; None when it could not be calibrated
    holdout_s: float  # L [s]
    fit_end_s: float  # at - L [s]
    points: int  # held-out midpoints used
    error_at_cutoff: float | None  # e at the cut-off (l = L) [-]
    note: str = ""
    held_out_log_density: float | None = None  # mean over the holdouts of ln p(held-out increments) [-]

    def as_dict(self) -> dict:
        return {"log_rate_sd_per_s": self.rate, "holdout_s": self.holdout_s, "truncated_fit_end_s": self.fit_end_s,
                "points": self.points, "log_error_at_cutoff": self.error_at_cutoff, "note": self.note,
                "held_out_log_density": self.held_out_log_density,
                "method": "out of sample: fit on the window up to the cut-off minus the holdout, scored on the "
                          "held-out part against the fit on the whole window; band log-sd = rate x lead"}


def holdout_spans(onset: float, at: float) -> list[float]:
    """The holdouts L [s] (module docstring)."""
    return [max(f * (at - onset), MIN_HOLDOUT_S) for f in HOLDOUT_FRACTIONS]


def _truncated_errors(fit, data, cut_t, cut_p, motor, onset, end, p_onset, floor, prepared=None):
    """(lead, e) over the part held out after ``end``, or a reason string. ``prepared``: the
    truncated windows already prepared for another law, by ``end`` (the same for every law)."""
    prepared = {} if prepared is None else prepared
    if end not in prepared:
        try:
            prepared[end] = prepare(cut_t, cut_p, data.terms, data.start, end, data.factor)
        except (ValueError, IndexError):
            prepared[end] = None
    data_tr = prepared[end]
    if data_tr is None or data_tr.K < 12 or end <= onset:
        return f"too little data before {end:.3f} s for the out-of-sample fit", None
    try:
        if fit.kind == "physical":
            prior = physical_prior(motor, fit.model, (data.start, end), p_onset)
            # only the truncated fit's maximum is used: no Hessian or importance sampling for it
            x_tr, _, _ = maximize_physical(data_tr, fit.model, prior, extra_starts=[fit.map], use_grid=False)
            a_tr = hole_area_on_data(fit.model, data, x_tr[None, :])[0]
            a_full = hole_area_on_data(fit.model, data, fit.map[None, :])[0]
        else:
            m = fit.model
            poly = PolynomialGrowth(t0=m.t0, t_scale=max(end - m.t0, data.h), throat_area0=m.throat_area0,
                                    max_area=m.max_area, orders=m.orders)
            tr = fit_polynomial(data_tr, poly)
            a_tr = np.clip(poly.hole_area(data.tm, tr.mean), 0.0, m.max_area)
            a_full = np.clip(m.hole_area(data.tm, fit.mean), 0.0, m.max_area)
    except (ConvergenceError, np.linalg.LinAlgError, ValueError) as exc:
        return f"the out-of-sample fit failed ({exc})", None
    held = data.tm > end
    elpd = held_out_log_density(data, a_tr, held)
    sel = held & (a_full > floor)
    if sel.sum() < 3:
        return "the hole is too small over the held-out part", elpd
    e = np.log(np.maximum(a_tr[sel], floor) / a_full[sel])
    return data.tm[sel] - end, e, elpd


def held_out_log_density(data: FitData, hole_area, held) -> float:
    """ln p of the held-out increments under a hole-area history s_h (the truncated fit's), the
    increments' likelihood of :func:`.fit_data.batch_log_likelihood` on the held-out midpoints
    only, D profiled there (Eq. 13). [-]"""
    s_et = data.throat[held] + np.asarray(hole_area)[held]
    r = data.pdot[held] - (data.source[held] - data.gain[held] * data.pm[held] * s_et)
    v = data.source_dp[held] - data.gain[held] * s_et
    n = int(held.sum())
    D = data.h * float(np.mean(r * r))
    return float(-0.5 * n * math.log(2.0 * math.pi * data.h * D) - 0.5 * data.h * float(np.sum(v)) - 0.5 * n)


def holdout_error(fit: GrowthPosterior, data: FitData, cut_t, cut_p, motor, onset: float, at: float,
                  p_onset: float, throat_area0: float, prepared: dict | None = None) -> ModelError:
    """Calibrate the model error of ``fit`` (fitted on ``data``) out of sample (module docstring).

    ``cut_t``, ``cut_p`` are the measured trace up to the cut-off [s], [Pa] (``data`` is its
    block-averaged fit window); ``onset`` [s] the detected onset, ``p_onset`` [Pa] the pressure
    there (for the physical priors), ``throat_area0`` [m2] s_t0. ``prepared``: a dict shared by
    the laws of one prediction, to prepare each truncated window once.
    """
    floor = AREA_FLOOR_FRACTION * throat_area0
    leads, errs, why, e_cut, elpds = [], [], "", None, []
    spans = holdout_spans(onset, at)
    for L in spans:
        r = _truncated_errors(fit, data, cut_t, cut_p, motor, onset, at - L, p_onset, floor, prepared)
        if r[-1] is not None:
            elpds.append(r[-1])
        if isinstance(r[0], str):
            why = r[0]
            continue
        leads.append(r[0])
        errs.append(r[1])
        if e_cut is None:
            e_cut = float(r[1][-1])
    elpd = float(np.mean(elpds)) if len(elpds) == len(spans) else None
    if not leads:
        return ModelError(None, spans[0], at - spans[0], 0, None, why, elpd)
    lead, e = np.concatenate(leads), np.concatenate(errs)
    c = math.sqrt(float(np.sum(e * e) / np.sum(lead * lead)))
    return ModelError(c, spans[0], at - spans[0], int(e.size), e_cut, why, elpd)


def predictive_weights(errors: dict[str, ModelError]) -> dict[str, float] | None:
    """Weights of the model average from the held-out log predictive densities (pseudo-BMA,
    Yao, Vehtari, Simpson & Gelman, Bayesian Analysis 13 (3), 2018, Eq. 8 without the
    Bayesian bootstrap): w_k = exp(elpd_k) / sum_j exp(elpd_j). None when a law has none."""
    if not errors or any(e.held_out_log_density is None for e in errors.values()):
        return None
    lab = list(errors)
    x = np.array([errors[k].held_out_log_density for k in lab])
    w = np.exp(x - x.max())
    w /= w.sum()
    return dict(zip(lab, map(float, w)))
