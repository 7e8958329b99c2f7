"""Scores of a prognosis against what happened (issue: predict, item 4).

Single prediction: relative error of the median, coverage of the 5-95 % band, relative band
width. A series of cut-offs: the prognostic metrics of Saxena et al.,

- A. Saxena, J. Celaya, E. Balaban, K. Goebel, B. Saha, S. Saha, M. Schwabacher, "Metrics for
  evaluating performance of prognostic techniques", Int. Conf. on Prognostics and Health
  Management (PHM 2008), Denver, 2008;
- A. Saxena, J. Celaya, B. Saha, S. Saha, K. Goebel, "Metrics for offline evaluation of
  prognostic performance", Int. J. of Prognostics and Health Management 1 (1), 2010 (IJPHM).

Saxena et al. define them on remaining-useful-life predictions r(t) against the true RUL
r*(t). Here the predicted quantity is the hole area at the horizon t_EoP = ``to`` (the
paper's Fig. 9 target, t = 8 s), whose true value x* is fixed (or one per cut-off with a
``--horizon``); the same formulas are applied with x in the place of r, as the 2010 paper
allows for any prediction whose ground truth is known. t_P is the first cut-off (the first
prediction), t_EoP the horizon.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "relative_error",
    "coverage",
    "band_width",
    "alpha_bounds_mass",
    "alpha_lambda_accuracy",
    "relative_accuracy",
    "prognostic_horizon",
    "convergence",
    "series_metrics",
]


def relative_error(predicted, truth) -> float:
    """(x_pred - x*)/x* [-] (x* = 0 gives the absolute error in place of the relative one)."""
    t = float(truth)
    return float((float(predicted) - t) / t) if t != 0 else float(predicted) - t


def coverage(p05, p95, truth) -> bool:
    """Whether the truth lies inside the 5-95 % band."""
    return bool(float(p05) <= float(truth) <= float(p95))


def band_width(p05, p50, p95) -> float:
    """(p95 - p05)/p50 [-]: the width of the 90 % band relative to the median."""
    return float((float(p95) - float(p05)) / float(p50)) if float(p50) != 0 else float("inf")


def alpha_bounds_mass(samples, truth, alpha: float) -> float:
    """Probability mass pi[r | alpha] of the predicted distribution within (1 -+ alpha) x*
    (Saxena 2010, Sec. 6.3: the beta-criterion integrates the prediction's pdf between the
    alpha-bounds)."""
    x = np.asarray(samples, dtype=float)
    t = float(truth)
    lo, hi = sorted(((1 - alpha) * t, (1 + alpha) * t))
    return float(np.mean((x >= lo) & (x <= hi)))


def alpha_lambda_accuracy(times, samples, truths, t_eop: float, *, alpha: float = 0.2, lam: float = 0.5,
                          beta: float = 0.5) -> dict:
    """alpha-lambda accuracy (Saxena 2008, Sec. 5.3; 2010, Sec. 6.4, Eq. 11).

    At t_lambda = t_P + lambda (t_EoP - t_P), the prediction is accurate when the probability
    mass within the alpha-bounds, (1 - alpha) x* <= x <= (1 + alpha) x*, is at least beta.
    The cut-off at or just before t_lambda is used.

    Parameters
    ----------
    times : array_like (n,)
        Cut-off times t_i, increasing. [s]
    samples : sequence of array_like
        Predicted samples at each cut-off. [m2]
    truths : array_like (n,) or float
        True values x*. [m2]
    t_eop : float
        End of prediction (the horizon). [s]
    """
    t = np.asarray(times, dtype=float)
    tr = np.broadcast_to(np.asarray(truths, dtype=float), t.shape)
    t_lam = t[0] + lam * (t_eop - t[0])
    i = int(np.searchsorted(t, t_lam + 1e-9) - 1)
    i = max(i, 0)
    mass = alpha_bounds_mass(samples[i], tr[i], alpha)
    return {"alpha": alpha, "lambda": lam, "beta": beta, "t_lambda_s": float(t_lam), "cutoff_used_s": float(t[i]),
            "mass": mass, "accurate": bool(mass >= beta)}


def relative_accuracy(predicted, truth) -> float:
    """Relative accuracy RA = 1 - |x* - x_pred| / x* (Saxena 2008, Sec. 5.4; 2010, Eq. 12)."""
    t = float(truth)
    return float(1.0 - abs(t - float(predicted)) / t) if t != 0 else float("nan")


def prognostic_horizon(times, samples, truths, t_eop: float, *, alpha: float = 0.2, beta: float = 0.5) -> float | None:
    """Prognostic horizon PH = t_EoP - t_i (Saxena 2008, Sec. 5.2; 2010, Eq. 9-10).

    t_i is the first cut-off from which on every prediction has probability mass >= beta
    inside the alpha-bounds (1 -+ alpha) x*. None when the last prediction fails. [s]
    """
    t = np.asarray(times, dtype=float)
    tr = np.broadcast_to(np.asarray(truths, dtype=float), t.shape)
    ok = np.array([alpha_bounds_mass(s, x, alpha) >= beta for s, x in zip(samples, tr)])
    if not ok.size or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    return float(t_eop - t[first])


def convergence(times, errors, t_p: float | None = None) -> float | None:
    """Convergence C_M: distance from (t_P, 0) to the centroid of the area under the error
    curve M(i) over the cut-offs (Saxena 2008, Sec. 5.5; 2010, Eq. 13-15):

    .. math:: x_c = \\frac{\\tfrac12 \\sum_i (t_{i+1}^2 - t_i^2) M(i)}{\\sum_i (t_{i+1} - t_i) M(i)},\\quad
              y_c = \\frac{\\tfrac12 \\sum_i (t_{i+1} - t_i) M(i)^2}{\\sum_i (t_{i+1} - t_i) M(i)},\\quad
              C_M = \\sqrt{(x_c - t_P)^2 + y_c^2}

    M(i) is here the absolute relative error of the median. Smaller is faster convergence. [s]
    (the y coordinate is in units of the error metric, as in the paper). None for < 2 cut-offs.
    """
    t = np.asarray(times, dtype=float)
    M = np.abs(np.asarray(errors, dtype=float))
    if t.size < 2:
        return None
    t_p = float(t[0]) if t_p is None else float(t_p)
    dt = np.diff(t)
    Mi = M[:-1]
    den = float(np.sum(dt * Mi))
    if den == 0:
        return 0.0
    xc = 0.5 * float(np.sum((t[1:] ** 2 - t[:-1] ** 2) * Mi)) / den
    yc = 0.5 * float(np.sum(dt * Mi**2)) / den
    return float(np.hypot(xc - t_p, yc))


def series_metrics(times, samples, medians, truths, t_eop: float, *, alpha: float = 0.2, beta: float = 0.5,
                   lam: float = 0.5) -> dict:
    """All Saxena metrics for a series of cut-offs, as a JSON-ready dict."""
    t = np.asarray(times, dtype=float)
    tr = np.broadcast_to(np.asarray(truths, dtype=float), t.shape)
    err = [relative_error(m, x) for m, x in zip(medians, tr)]
    al = alpha_lambda_accuracy(t, samples, tr, t_eop, alpha=alpha, lam=lam, beta=beta)
    i = int(np.searchsorted(t, al["t_lambda_s"] + 1e-9) - 1)
    return {
        "definitions": "Saxena et al. 2008 (PHM) and 2010 (IJPHM), applied to the hole area at the horizon",
        "alpha": alpha, "beta": beta,
        "relative_error": err,
        "relative_accuracy": [relative_accuracy(m, x) for m, x in zip(medians, tr)],
        "alpha_lambda": al,
        "relative_accuracy_at_lambda": relative_accuracy(medians[max(i, 0)], tr[max(i, 0)]),
        "prognostic_horizon_s": prognostic_horizon(t, samples, tr, t_eop, alpha=alpha, beta=beta),
        "convergence_s": convergence(t, err),
    }
