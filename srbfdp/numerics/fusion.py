"""Redundant channels of one quantity (two or more pressure transducers, or load cells): a robust
cross-check of each against the others and an inverse-variance fusion of the healthy ones.

Pure arrays in, arrays out (SI, any one unit per call); the reader (:mod:`srbfdp.io.redundant`)
decides what to read, which channels the health checks already failed, and how to word it.

Cross-check. Over the steady burn (a window the caller gives, with ``tau`` running 0..1 across
it) each channel ``x_k`` is compared with a reference ``m`` by its relative deviation

    e_k(t) = (x_k - z) / (m - z) - 1 = c_k + g_k tau + noise                     [-]

(``z`` the channel's rest level: ambient for an absolute pressure, 0 for thrust). ``c_k`` is a
constant ratio (an *offset*: a calibration error, or for a head-end and an aft-end transducer the
axial pressure drop of the port, ``p_head/p_aft ~ 1 + gamma M_aft^2``, docs/model.md, 'Physics
beyond the LDPM'); ``g_k`` is a deviation that grows over the burn (a *drift*). The reference is
the median of the channels for three or more (one bad channel cannot move it); for a pair it is
the other channel, since the median of two is their mean and a pair alone cannot say which of
them moved: a third witness decides (:func:`attribute_pair`).

Fusion. The channels used are scaled to the level of their median (a constant factor each, so a
head/aft pair is read at their mean, the lumped chamber pressure of the LDPM, and the weights only
set the noise, not the level), then averaged with weights ``w_k ~ 1/sigma_k^2``, ``sigma_k`` the
high-frequency noise of channel ``k`` (its second differences); the fused noise is
``(sum 1/sigma_k^2)^(-1/2)``.

No loops over samples: every step is a reduction along the sample axis of a (channels, samples)
array.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a constant ratio between redundant channels within this fraction is physics, not a fault [-]:
#: the axial pressure drop ``p_head/p_aft - 1 ~ gamma M_aft^2`` is ~5 % for gamma 1.2 and an aft
#: port Mach number of 0.2; it shrinks as the port opens, so a change over the burn up to the same
#: size is physics too
RATIO_TOLERANCE = 0.05
#: a deviation must exceed this many standard errors of its fit to count [-]
DRIFT_K = 4.0
#: noise floor, relative to a channel's level [-]: a channel quieter than 1 ppm is quantised or
#: held, not noiseless, and must not take an infinite weight
NOISE_FLOOR = 1e-6


def noise_sigmas(x: np.ndarray) -> np.ndarray:
    """High-frequency noise of each row of ``x`` (channels, samples): ``1.4826 median|d2 x| / sqrt 6``
    (second differences remove a level and a slope; white noise of sigma s gives d2 x of sigma
    s sqrt 6). [unit of x]"""
    x = np.atleast_2d(np.asarray(x, np.float64))
    if x.shape[1] < 3:
        return np.full(x.shape[0], np.nan)
    d2 = np.diff(x, 2, axis=1)
    np.abs(d2, out=d2)  # d2 is ours: in place, and the median may sort it (no second copy)
    return 1.4826 * np.median(d2, axis=1, overwrite_input=True) / np.sqrt(6.0)


#: samples per block of the median across channels [-]
MEDIAN_BLOCK = 1 << 16


def median_rows(x: np.ndarray) -> np.ndarray:
    """The median across the channels (rows) of ``x`` at each sample, ``np.median(x, axis=0)``,
    block by block: the same numbers without ``np.median``'s copy of all of ``x``. [unit of x]"""
    x = np.atleast_2d(np.asarray(x, np.float64))
    if x.shape[0] == 1:
        return x[0].copy()
    out = np.empty(x.shape[1])
    for a in range(0, x.shape[1], MEDIAN_BLOCK):
        out[a:a + MEDIAN_BLOCK] = np.median(x[:, a:a + MEDIAN_BLOCK], axis=0)
    return out


@dataclass(frozen=True)
class CrossCheck:
    """Each channel against its reference over the window (arrays of one entry per channel)."""

    reference: str  # "median" (three or more channels) or "other" (a pair)
    offset: np.ndarray  # c_k, the constant relative deviation at the window's start [-]
    drift: np.ndarray  # g_k, the growth of the relative deviation across the window [-]
    drift_sigma: np.ndarray  # standard error of g_k [-]
    drift_noise: np.ndarray  # g_k in the channel's own noise sigmas (g_k (m - z) / sigma_k) [-]
    noise: np.ndarray  # sigma_k, high-frequency noise over the window [unit of x]

    def drifting(self, tolerance: float = RATIO_TOLERANCE, k: float = DRIFT_K) -> np.ndarray:
        """Channels whose deviation grows beyond ``max(k sigma, tolerance)`` over the window."""
        return np.abs(self.drift) > np.maximum(k * self.drift_sigma, tolerance)

    def offsets(self, tolerance: float = RATIO_TOLERANCE) -> np.ndarray:
        """Channels whose constant ratio to the reference is beyond ``tolerance``."""
        return np.abs(self.offset) > tolerance


def cross_check(x: np.ndarray, window: np.ndarray, tau: np.ndarray, zero) -> CrossCheck:
    """Relative deviation of each channel from the reference, fitted as ``c_k + g_k tau`` (module text).

    Parameters
    ----------
    x : ndarray, (channels, samples)
        The channels on one time base, two or more. [unit]
    window : ndarray of bool, (samples,)
        The steady burn, where the reference is well above its rest level.
    tau : ndarray, (window.sum(),)
        0..1 across the window. [-]
    zero : float or ndarray (channels,)
        Rest level of each channel, subtracted before the ratio. [unit]
    """
    x = np.asarray(x, np.float64)
    z = np.broadcast_to(np.asarray(zero, np.float64), (x.shape[0],))[:, None]
    w = x[:, window] - z
    if x.shape[0] == 2:  # a pair: each against the other
        ref, reference = w[::-1], "other"
    else:
        ref, reference = np.broadcast_to(np.median(w, axis=0), w.shape), "median"
    e = w / ref - 1.0
    tc = tau - tau.mean()
    sxx = float(tc @ tc)
    g = (e @ tc) / sxx
    c = e.mean(axis=1) - g * tau.mean()
    res = e - c[:, None] - g[:, None] * tau[None, :]
    dof = max(e.shape[1] - 2, 1)
    s = np.sqrt(np.sum(res**2, axis=1) / dof)
    noise = noise_sigmas(x[:, window])
    level = np.median(ref, axis=1)
    floor = NOISE_FLOOR * np.abs(level)
    return CrossCheck(reference=reference, offset=c, drift=g, drift_sigma=s / np.sqrt(sxx),
                      drift_noise=np.abs(g * level) / np.maximum(noise, floor), noise=noise)


def attribute_pair(drift: float, witness: np.ndarray, witness_sigma: np.ndarray, k: float = DRIFT_K) -> int | None:
    """Which of a drifting pair moved, by a third witness: index 0 or 1, or None when it cannot tell.

    ``witness`` holds each channel's own deviation against something independent of the pair (its
    gain trend against the other quantity, pressure against thrust; or its rest level's move between
    ignition and burnout), ``witness_sigma`` their standard errors. The channel whose witness deviates
    more moved, when the witnesses differ by more than ``k`` of their joint sigma and in the sense of
    the pair's ``drift`` (channel 1 against channel 0): ``w_1 - w_0`` has the sign of ``drift``.
    """
    w = np.asarray(witness, np.float64)
    s = np.asarray(witness_sigma, np.float64)
    if w.shape != (2,) or not np.all(np.isfinite(w)) or not np.all(np.isfinite(s)):
        return None
    diff = w[1] - w[0]
    if not abs(diff) > k * float(np.hypot(s[0], s[1])) or np.sign(diff) != np.sign(drift):
        return None
    return int(np.argmax(np.abs(w)))


@dataclass(frozen=True)
class Fusion:
    """The fused channel and how it was made."""

    value: np.ndarray  # (samples,) [unit]
    weights: np.ndarray  # (channels used,) summing to 1 [-]
    scale: np.ndarray  # (channels used,) each channel's ratio to their median, divided out [-]
    sigma: float  # high-frequency noise of the fused channel [unit]


def fuse(x: np.ndarray, window: np.ndarray, zero) -> Fusion:
    """Inverse-variance fusion of the channels ``x`` (channels, samples), each scaled to the level of
    their median over ``window`` about its rest level ``zero`` (module text)."""
    x = np.atleast_2d(np.asarray(x, np.float64))
    z = np.broadcast_to(np.asarray(zero, np.float64), (x.shape[0],))[:, None]
    if x.shape[0] == 1:
        sigma = float(noise_sigmas(x[:, window])[0])
        return Fusion(value=x[0].copy(), weights=np.ones(1), scale=np.ones(1), sigma=sigma)
    w = x[:, window] - z
    scale = np.median(w / np.median(w, axis=0), axis=1)
    scaled = z + (x - z) / scale[:, None]
    level = np.abs(np.median(w, axis=1) / scale)
    noise = np.maximum(noise_sigmas(scaled[:, window]), NOISE_FLOOR * level)
    inv = 1.0 / noise**2
    weights = inv / inv.sum()
    return Fusion(value=weights @ scaled, weights=weights, scale=scale, sigma=float(1.0 / np.sqrt(inv.sum())))
