"""Breach onset: a one-sided CUSUM (Page, 1954) on the reconstructed effective-throat excess.

The statistic runs on block means of x = s_h / s_t0 over the burn, blocks as long as the hole
smoothing window (so successive blocks are nearly independent), and ignores the ignition
transient and the tail-off (the reconstruction's ``active`` mask):

    g_b = max(0, g_{b-1} + (x_b - nu_b) / sigma_b),   alarm when g_b > h,

with sigma_b the block noise (robust scatter of the first differences of the block means,
divided by sqrt 2, so slow trends do not inflate it) and the allowance
``nu_b = delta/2 + 2 sigma_cal,b``: half the smallest breach of interest delta (a fraction of the
throat area) plus two sigma of the calibration uncertainty of the nominal flow, so that an
excess within what the calibration cannot resolve never accumulates. The onset estimate is
the start of the run that raised the alarm (the last block where g was 0), the classical CUSUM
change-point estimate, refined by a change-point regression (a level, then a step and a
quadratic growth; the least-squares break within 2 s before the run), and dated by the end of
that block (the hole opened inside it). A breach is declared when the alarm rings and the smoothed hole area
exceeds delta * s_t0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..numerics.sampling import block_means, robust_sigma

#: Smallest breach of interest, as a fraction of the nominal throat area.
DEFAULT_DELTA = 0.02
#: CUSUM decision threshold in noise sigmas.
DEFAULT_THRESHOLD = 10.0


@dataclass(frozen=True)
class OnsetResult:
    detected: bool
    onset_s: float | None
    alarm_s: float | None
    statistic_max: float
    threshold: float
    delta: float
    block_s: float
    noise_sigma: float  # block noise, fraction of s_t0

    def as_dict(self) -> dict:
        return {
            "name": "one-sided CUSUM on s_h/s_t0 block means (Page 1954)",
            "threshold_sigma": self.threshold,
            "min_breach_fraction_of_throat": self.delta,
            "block_s": self.block_s,
            "noise_sigma_fraction_of_throat": self.noise_sigma,
            "statistic_max": self.statistic_max,
            "alarm_s": self.alarm_s,
        }


def detect_onset(
    t, hole_area, active, throat_area0: float, *, block_s: float, calibration_sigma=None,
    delta: float = DEFAULT_DELTA, threshold: float = DEFAULT_THRESHOLD,
) -> OnsetResult:
    """Run the CUSUM of the module docstring.

    Parameters
    ----------
    t : array_like
        Time. [s]
    hole_area : array_like
        Reconstructed (smoothed) hole area. [m2]
    active : array_like of bool
        Samples inside the burn where the reconstruction holds.
    throat_area0 : float
        Nominal initial throat area s_t0. [m2]
    block_s : float
        Block length. [s]
    calibration_sigma : array_like or float, optional
        One-sigma of the hole area due to the calibration per sample. [m2]
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(hole_area, dtype=float) / throat_area0
    active = np.asarray(active, dtype=bool)
    tb, xb = block_means(t, x, active, block_s)
    if xb.size < 4:
        return OnsetResult(False, None, None, 0.0, threshold, delta, block_s, float("nan"))
    if calibration_sigma is None:
        cb = np.zeros_like(xb)
    else:
        cs = np.broadcast_to(np.asarray(calibration_sigma, dtype=float), t.shape) / throat_area0
        cb = block_means(t, cs, active, block_s)[1]
    sigma = robust_sigma(np.diff(xb)) / np.sqrt(2.0)
    sigma = max(sigma, 1e-4 * delta, 1e-12)
    nu = 0.5 * delta + 2.0 * cb
    z = (xb - nu) / sigma
    g = _cusum(z)
    alarm = np.flatnonzero(g > threshold)
    if alarm.size == 0:
        return OnsetResult(False, None, None, float(g.max()), threshold, delta, block_s, float(sigma))
    ia = int(alarm[0])
    zeros = np.flatnonzero(g[: ia + 1] == 0.0)
    i0 = int(zeros[-1]) + 1 if zeros.size else 0
    i0 = min(i0, ia)
    # refine by a change-point regression: before the onset the excess holds a level, from it a
    # hole adds a step (its initial size) and a quadratic growth; the onset is the break that fits
    # best, searched over the REFINE_S seconds before the CUSUM run started
    i0 = _refine_onset(tb, xb, i0, ia, block_s)
    big = np.asarray(hole_area)[active] > delta * throat_area0
    detected = bool(big.any())
    # the hole opened inside block i0: date it by the block's end, where it is surely there
    t_onset = float(tb[i0 + 1]) if i0 + 1 < tb.size else float(tb[i0] + block_s)
    return OnsetResult(
        detected, t_onset if detected else None, float(tb[ia]), float(g.max()), threshold, delta,
        block_s, float(sigma),
    )


#: How far before the start of the CUSUM run the change-point regression looks for the onset [s].
REFINE_S = 2.0


def _refine_onset(tb, xb, i0: int, ia: int, block_s: float) -> int:
    """Least-squares break point of x_b = L + [b >= c] (A + B tau + C tau^2), tau = t_b - t_c.

    Candidates c run from REFINE_S before the CUSUM run's start to it; the fit uses the blocks from
    20 before the first candidate to the alarm. Returns the block index of the break.
    """
    n_back = int(round(REFINE_S / block_s))
    c_lo = max(1, i0 - n_back)
    j0 = max(0, c_lo - 20)
    j1 = max(ia + 1, i0 + 8)
    t = tb[j0:j1]
    y = xb[j0:j1]
    if y.size < 8 or i0 <= c_lo:
        return i0
    best, best_c = np.inf, i0
    for c in range(c_lo, i0 + 1):
        k = c - j0
        on = np.zeros(y.size)
        on[k:] = 1.0
        tau = (t - tb[c]) * on
        X = np.column_stack((np.ones(y.size), on, tau, tau * tau))
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        sse = float(np.sum((y - X @ coef) ** 2))
        if sse < best:
            best, best_c = sse, c
    return best_c


def _cusum(z: np.ndarray) -> np.ndarray:
    """g_b = max(0, g_{b-1} + z_b), vectorised: g = S - min(0, running min of S) (Lindley recursion)."""
    s = np.cumsum(z)
    m = np.minimum.accumulate(np.minimum(s, 0.0))
    return s - m
