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
change-point estimate, moved back to the first block after the last one whose excess was within
two sigma (noise and calibration) of zero, where the hole first shows, and dated by the end of
that block (the hole opened inside it). A breach is declared when the alarm rings and the smoothed hole area
exceeds delta * s_t0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .reconstruct import robust_sigma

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


def block_means(t, x, mask, block_s: float):
    """Means of x over consecutive blocks of ``block_s`` seconds inside ``mask``; returns (t_start, mean)."""
    t = np.asarray(t)[mask]
    x = np.asarray(x)[mask]
    if t.size == 0:
        return np.empty(0), np.empty(0)
    idx = np.floor((t - t[0]) / block_s).astype(np.int64)
    starts = np.flatnonzero(np.r_[True, np.diff(idx) != 0])
    sums = np.add.reduceat(x, starts)
    counts = np.diff(np.r_[starts, x.size])
    return t[starts], sums / counts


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
    # refine: the hole becomes visible before it passes the allowance; go back to the last block
    # (before the run) whose excess is within two sigma of zero (noise and calibration)
    quiet = np.flatnonzero(xb[: i0 + 1] <= 2.0 * sigma + 2.0 * cb[: i0 + 1])
    if quiet.size:
        i0 = min(int(quiet[-1]) + 1, i0)
    big = np.asarray(hole_area)[active] > delta * throat_area0
    detected = bool(big.any())
    # the hole opened inside block i0: date it by the block's end, where it is surely there
    t_onset = float(tb[i0 + 1]) if i0 + 1 < tb.size else float(tb[i0] + block_s)
    return OnsetResult(
        detected, t_onset if detected else None, float(tb[ia]), float(g.max()), threshold, delta,
        block_s, float(sigma),
    )


def _cusum(z: np.ndarray) -> np.ndarray:
    """g_b = max(0, g_{b-1} + z_b), vectorised: g = S - min(0, running min of S) (Lindley recursion)."""
    s = np.cumsum(z)
    m = np.minimum.accumulate(np.minimum(s, 0.0))
    return s - m
