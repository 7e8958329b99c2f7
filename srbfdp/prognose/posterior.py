r"""Posterior of the growth-model parameters from the pressure increments (docs/model.md 'Prognostics',
Eq. 20 with Eq. 12-16; paper Sec. 7).

The parts, one module each:

- :mod:`.fit_data`: the data, the measured pressure over the fit window block-averaged to a
  step near the pressure relaxation time, Eq. 20's known terms there (with a temperature
  correction) and the increments' log-likelihood for many hole-area histories at once;
- :mod:`.polynomial_fit` (Eq. 22-23): exact Bayesian linear regression on the increments;
- :mod:`.physical_fit` (:class:`.growth.PhysicalGrowth`): the Laplace approximation with
  adaptive importance sampling, the stated priors, and a brute-force grid to check them;
- :mod:`.growth_posterior`: :class:`GrowthPosterior`, what every fit returns;
- here: the model choice.

Model choice (``auto``): the largest log evidence (Laplace; exact for the polynomial at the
profiled D). BIC = -2 ln L + d ln K is recorded beside it.
"""

from __future__ import annotations

import numpy as np

from .growth_posterior import GrowthPosterior

__all__ = ["choose"]


def choose(fits: list[GrowthPosterior]) -> tuple[GrowthPosterior, dict[str, dict[str, float]]]:
    """The fit with the largest log evidence, and every candidate's scores (with posterior
    model probabilities under equal prior odds)."""
    ev = np.array([f.log_evidence for f in fits])
    prob = np.exp(ev - ev.max())
    prob /= prob.sum()
    scores = {}
    for f, pr in zip(fits, prob):
        s = f.scores()
        s["probability"] = float(pr)
        scores[f.label] = s
    return fits[int(np.argmax(ev))], scores
