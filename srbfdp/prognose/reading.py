r"""What the data up to the cut-off say about the hole now: the reading and, below the detection
threshold, the probability that a breach has begun (docs/model.md 'Prognostics').

The reading is the Algorithm C reconstruction (docs/model.md, Algorithm C, s_h = s_et - s_t)
of the data up to the cut-off: the median over its last :data:`READING_WINDOW_S` inside the
active window, with a one-sigma from its +-2 sigma band there, ``(hi - lo)/4``: the systematic part (the
reconstruction's ``model_sigma`` times s_et) as it is, the rest (sensor noise) divided by the
square root of the number of samples averaged.

Probability that a breach has begun, when the analysis does not give one
(``result.breach.probability``): Bayes' rule on the reading r with one-sigma s, prior odds 1:1
between no hole (s_h = 0) and a hole uniform on [0, a_max], a_max the detector's smallest
breach (its ``min_breach_fraction_of_throat`` times s_t0, or r + 3 s when the reading is larger):

.. math:: B = \frac{\frac{1}{a_{max}}\int_0^{a_{max}} N(r; a, s)\,da}{N(r; 0, s)}
            = \frac{s\sqrt{2\pi}\,[\Phi((a_{max} - r)/s) - \Phi(-r/s)]/a_{max}}{\exp(-r^2/2s^2)},
   \qquad P = \frac{B}{1 + B}

(dimensionless; r, s, a_max in m^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr

__all__ = ["READING_WINDOW_S", "Reading", "reading_at_cutoff", "breach_probability"]

#: Span before the end of the active window over which the reading is taken. [s]
READING_WINDOW_S = 0.25

#: Detector's smallest breach when the analysis does not state it [fraction of s_t0].
DEFAULT_MIN_FRACTION = 0.02


@dataclass(frozen=True)
class Reading:
    """The reconstructed hole area at the cut-off and its one-sigma. [m2], [m2]"""

    hole_area: float
    sigma: float
    time: float  # end of the active window the reading is taken at [s]
    model_sigma: float = 0.0  # relative one-sigma of s_et from the calibration and the design shape [-]

    def as_dict(self) -> dict:
        return {"hole_area_m2": self.hole_area, "sigma_m2": self.sigma, "time_s": self.time,
                "model_sigma_relative": self.model_sigma,
                "how": f"median of the Algorithm C reconstruction over the last {READING_WINDOW_S:g} s of "
                       "its active window up to the cut-off; sigma: the band's systematic part and its noise "
                       "part averaged over the window"}


def reading_at_cutoff(analysis) -> Reading | None:
    """The reading (module docstring) of an analysis of the data up to the cut-off, or None
    when its reconstruction has no active window."""
    rec = analysis.reconstruction
    act = np.asarray(rec.active, dtype=bool)
    if not act.any():
        return None
    t = np.asarray(rec.time)[act]
    sel = t >= t[-1] - READING_WINDOW_S
    hole = np.asarray(rec.hole_area)[act][sel]
    # the reading's own band, not the bound of a hole it cannot exclude (which is no noise)
    hi = rec.hole_area_read_hi if rec.hole_area_read_hi is not None else rec.hole_area_hi
    lo = rec.hole_area_read_lo if rec.hole_area_read_lo is not None else rec.hole_area_lo
    half = 0.25 * (np.asarray(hi) - np.asarray(lo))[act][sel]
    ms = rec.model_sigma
    model_sigma = float(np.median(np.broadcast_to(ms, act.shape)[act][sel])) if ms is not None else 0.0
    # the band's sigma is sensor noise (independent from sample to sample: it averages down over
    # the window) and a systematic part (calibration and design shape: it does not)
    sys_sigma = model_sigma * float(np.median(np.abs(np.asarray(rec.effective_throat_area)[act][sel])))
    noise = float(np.sqrt(max(float(np.median(half)) ** 2 - sys_sigma**2, 0.0)))
    n = max(int(sel.sum()), 1)
    scatter = 1.4826 * float(np.median(np.abs(hole - np.median(hole))))
    sigma = max(math.hypot(max(noise, scatter) / math.sqrt(n), sys_sigma), 1e-12)
    return Reading(hole_area=float(np.median(hole)), sigma=sigma, time=float(t[-1]), model_sigma=model_sigma)


def breach_probability(reading: Reading, throat_area: float, min_fraction: float | None = None) -> float:
    """P that a breach has begun given the reading (module docstring). [-]"""
    r, s = float(reading.hole_area), float(reading.sigma)
    a_max = max(float(min_fraction or DEFAULT_MIN_FRACTION) * float(throat_area), r + 3.0 * s)
    # log B, stably: log(s sqrt(2 pi)/a_max) + log(Phi((a_max - r)/s) - Phi(-r/s)) + r^2/(2 s^2)
    hi, lo = log_ndtr((a_max - r) / s), log_ndtr(-r / s)
    log_diff = hi + math.log1p(-math.exp(lo - hi)) if lo < hi else -math.inf
    log_b = math.log(s * math.sqrt(2.0 * math.pi) / a_max) + log_diff + 0.5 * (r / s) ** 2
    if log_b > 50:
        return 1.0
    return float(1.0 / (1.0 + math.exp(-log_b)))
