"""Sampled series: the step, Savitzky-Golay smoothing, robust scatter, block means and decimation.

The helpers every part of the core uses on a measured trace, written once:

* :func:`uniform_step`: the sampling step and whether the sampling is uniform;
* :func:`savgol_smooth`: Savitzky-Golay smoothing or derivative with a window in seconds (on
  :func:`savgol_filter`, scipy.signal's filter computed the same way without importing it);
* :func:`robust_sigma`: 1.4826 MAD;
* :func:`block_means`: means over consecutive blocks of a given duration inside a mask (the
  onset detector, the fault mode, the baseline);
* the decimation rule: :func:`decimate` takes block means of ``factor`` samples (a trailing
  partial block dropped), :func:`block_length` chooses ``factor`` from a time scale and the
  step, :func:`block_average_variance_factor` is what block means do to the increment variance
  of a diffusion (Eq. 12-13). The three analysis decimations use them: Algorithm C's
  fast-record block means (:func:`srbfdp.diagnose.analysis.decimate_firing`), the windows of
  ``track`` and ``calibrate`` (:func:`srbfdp.inference.track.choose_decimation`) and the data
  of the growth-model fits (:func:`srbfdp.prognose.fit_data.decimation_factor`). Each chooses
  its block from the chamber time for its own reason (stated where it is chosen).

Plot decimation (drawing many points) is another purpose and lives in ``srbfdp.report``.
No I/O, no physics.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["UNIFORM_RTOL", "uniform_step", "trapezoid", "window_integral", "savgol_smooth", "savgol_filter", "robust_sigma", "block_means", "decimate",
           "block_length", "block_average_variance_factor"]

#: Default relative tolerance of :func:`uniform_step`: every step within 1 % of the step. [-]
UNIFORM_RTOL = 0.01

#: Longest Savitzky-Golay window applied directly, in samples (longer ones go on block means).
_MAX_WINDOW = 201


def uniform_step(t, rtol: float = UNIFORM_RTOL, *, require: bool = False) -> tuple[float, bool]:
    """The sampling step h of a time array and whether the sampling is uniform within ``rtol``.

    Two uses, one rule ("every step within ``rtol`` h of h"):

    * ``require=False`` (the analysis): h is the median step, which a few gaps or repeated
      samples do not move; ``uniform`` says whether every step is within ``rtol`` h of it (an
      irregular trace is then resampled by :func:`savgol_smooth`). Nothing is raised.
    * ``require=True`` (the inference, Eq. 12): the midpoint rule needs one step for all
      increments, so a series that is not uniform is refused. h is the mean step
      ``(t_N - t_0)/(N - 1)``, the step whose sum is the span of the increments (for a uniform
      series it equals the median to rounding); ``uniform`` is then always True.

    Parameters
    ----------
    t : array_like
        Sample times, increasing. [s]
    rtol : float
        Largest relative deviation of any step from h. [-]
    require : bool
        Raise instead of reporting a non-uniform (or too short, or not increasing) series.

    Returns
    -------
    h : float
        The step. [s]
    uniform : bool
        Every step within ``rtol`` h of h.

    Raises
    ------
    InputError
        With ``require``: fewer than 3 samples, not 1-D, or steps not uniform within ``rtol``
        or not positive.
    """
    t = np.asarray(t, dtype=float)
    if not require:
        dt = np.diff(t)
        if dt.size == 0:
            h = float(np.median(dt))
            return h, bool(np.all(np.abs(dt - h) <= rtol * h))
        # every |dt - h| <= rtol h is the largest and the smallest step within it (a rounded
        # subtraction is monotonic): two reductions instead of two arrays of the record's length
        lo, hi = float(dt.min()), float(dt.max())
        h = float(np.median(dt, overwrite_input=True))
        return h, bool(abs(hi - h) <= rtol * h and abs(lo - h) <= rtol * h)
    if t.ndim != 1 or t.size < 3:
        raise InputError("need a 1-D time array with at least 3 samples", field="t")
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if not h > 0 or np.max(np.abs(dt - h)) > rtol * h:
        raise InputError(
            f"time steps are not uniform within {rtol:g} (from {dt.min():.6g} to {dt.max():.6g} s);"
            " resample first", field="t")
    return float(h), True


def savgol_smooth(t, y, window_s: float, order: int = 2, deriv: int = 0):
    """Savitzky-Golay smoothing (or derivative) of y(t) with a window in seconds.

    Irregular sampling (:func:`uniform_step`) is resampled onto a uniform grid of the median
    step first and the result interpolated back. A window longer than 201 samples on a long
    trace is applied to block means (the cost of a direct filter grows as N times the window)
    and interpolated back. The window is made odd, at least ``order + 3`` samples and at most
    the trace; a trace shorter than that gets ``np.gradient`` (or itself).

    Parameters
    ----------
    t : array_like
        Sample times, increasing. [s]
    y : array_like
        Samples. [any]
    window_s : float
        Window length. [s]
    order : int
        Polynomial order. [-]
    deriv : int
        Derivative order (0: smoothing). [-]

    Returns
    -------
    ndarray
        Like ``y`` ([y] / s^deriv).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    h, uniform = uniform_step(t)
    if uniform:
        tu, yu = t, y
    else:
        tu = np.arange(t[0], t[-1] + 0.5 * h, h)
        yu = np.interp(tu, t, y)
    n = int(round(window_s / h))
    if n > _MAX_WINDOW and yu.size >= 4 * _MAX_WINDOW:
        # a long window on a fast-sampled trace: the same smoothing on block means (the cost of
        # a direct filter grows as N * window), interpolated back to the samples
        q = n // (_MAX_WINDOW // 2)
        m = yu.size // q
        yc = yu[: m * q].reshape(m, q).mean(axis=1)
        tc = tu[: m * q].reshape(m, q).mean(axis=1)
        nc = max(int(round(window_s / (h * q))) | 1, order + 3 if (order + 3) % 2 else order + 4)
        oc = savgol_filter(yc, min(nc, m if m % 2 else m - 1), order, deriv=deriv, delta=h * q)
        out = np.interp(tu, tc, oc)
        return out if uniform else np.interp(t, tu, out)
    n = max(n | 1, order + 3 if (order + 3) % 2 else order + 4)
    if n > yu.size:
        n = yu.size if yu.size % 2 else yu.size - 1
    if n <= order:
        out = np.gradient(yu, tu) if deriv else yu
    else:
        out = savgol_filter(yu, n, order, deriv=deriv, delta=h)
    return out if uniform else np.interp(t, tu, out)


def _lstsq(a, b, rcond: float) -> np.ndarray:
    from scipy.linalg import lstsq  # the LAPACK driver scipy.signal uses (gelsd): the same bits

    return lstsq(a, b, cond=rcond)[0]


def savgol_coeffs(window: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Convolution coefficients of a Savitzky-Golay filter (``scipy.signal.savgol_coeffs``, ``use="conv"``).

    The least-squares fit of a polynomial of degree ``order`` to ``window`` samples centred on
    each sample, evaluated (or differentiated ``deriv`` times) at the centre; ``delta`` is the
    sample step [s], the coefficients of a derivative are in 1/s^deriv.
    """
    if order >= window:
        raise ValueError("polyorder must be less than window_length.")
    if deriv > order:
        return np.zeros(window)
    half, rem = divmod(window, 2)
    pos = half if rem else half - 0.5
    x = np.arange(-pos, window - pos, dtype=np.float64)[::-1]
    A = x ** np.arange(order + 1, dtype=np.float64).reshape(-1, 1)
    y = np.zeros(order + 1)
    y[deriv] = float(math.factorial(deriv)) / (delta ** deriv)
    return _lstsq(A, y, np.finfo(np.float64).eps * max(A.shape))


def _fit_edge(x, y, start: int, stop: int, i0: int, i1: int, order: int, deriv: int, delta: float) -> None:
    """``y[i0:i1]`` from the polynomial fitted to ``x[start:stop]`` (scipy.signal's ``_fit_edge``)."""
    w = stop - start
    # np.polyfit's scaled Vandermonde system, as scipy.signal solves it
    xs = np.arange(0, w, dtype=np.float64)
    lhs = xs[:, None] ** np.arange(order, -1, -1, dtype=np.float64)[None, :]
    scale = np.sqrt(np.sum(lhs * lhs, axis=0))
    lhs /= scale
    c = (_lstsq(lhs, x[start:stop].reshape(w, 1), w * np.finfo(np.float64).eps).T / scale).T
    if deriv > 0:
        n = c.shape[0]
        if n <= deriv:
            c = np.zeros_like(c[:1])
        else:
            c = c[:-deriv].copy()
            for k in range(deriv):
                c *= np.arange(n - k - 1, deriv - k - 1, -1, dtype=c.dtype).reshape(n - deriv, 1)
    at = np.arange(i0 - start, i1 - start, dtype=c.dtype).reshape(-1, 1)
    v = np.zeros_like(at)
    for j in range(c.shape[0]):  # Horner over the few coefficients
        v = v * at + c[j]
    y[i0:i1] = (v / (delta ** deriv)).reshape(-1)


def savgol_filter(x, window: int, order: int, deriv: int = 0, delta: float = 1.0) -> np.ndarray:
    """Savitzky-Golay filter of a 1-D series, ``mode="interp"``: ``scipy.signal.savgol_filter``
    computed the same way (the same coefficients and the same polynomial fit of the first and last
    ``window`` samples at the ends), without importing ``scipy.signal`` (about a second) or
    ``scipy.ndimage`` (0.3-0.6 s with scipy 1.17): the interior is ``np.convolve``, which sums
    in another order than ``scipy.ndimage.convolve1d`` (results within a few ulps) and is faster
    (0.07 s against 0.13 s for 1.2 M samples and a 201-sample window).

    Parameters
    ----------
    x : array_like
        Evenly spaced samples, 1-D. [any]
    window : int
        Odd window length, at most ``x.size``. [samples]
    order : int
        Polynomial order, below ``window``. [-]
    deriv : int
        Derivative order. [-]
    delta : float
        Sample step. [s]

    Returns
    -------
    ndarray
        [x] / s^deriv.
    """
    x = np.asarray(x)
    if x.dtype != np.float64 and x.dtype != np.float32:
        x = x.astype(np.float64)
    if x.ndim != 1:
        raise ValueError("savgol_filter here takes a 1-D series")
    if window > x.shape[0]:
        raise ValueError("If mode is 'interp', window_length must be less than or equal to the size of x.")
    y = np.convolve(x, savgol_coeffs(window, order, deriv, delta), mode="same")
    half = window // 2
    n = x.shape[0]
    _fit_edge(x, y, 0, window, 0, half, order, deriv, delta)
    _fit_edge(x, y, n - window, n, n - half, n, order, deriv, delta)
    return y


def gaussian_blur(x, sigma: float, truncate: float = 4.0) -> np.ndarray:
    """Gaussian smoothing of a 1-D series with its end samples repeated beyond the ends:
    ``scipy.ndimage.gaussian_filter1d(x, sigma, mode="nearest")`` (the same normalised kernel,
    cut at ``truncate`` sigma), as ``np.convolve`` of the padded series, without importing
    ``scipy.ndimage``.

    Parameters
    ----------
    x : array_like
        Evenly spaced samples, 1-D. [any]
    sigma : float
        Standard deviation of the kernel, > 0. [samples]
    truncate : float
        Half-width of the kernel. [sigma]

    Returns
    -------
    ndarray
        Like ``x``. [x]
    """
    x = np.asarray(x, dtype=np.float64)
    radius = int(truncate * float(sigma) + 0.5)
    if radius < 1 or x.size == 0:
        return x.copy()
    k = np.arange(-radius, radius + 1, dtype=np.float64)
    w = np.exp(-0.5 * (k / sigma) ** 2)
    w /= w.sum()
    return np.convolve(np.pad(x, radius, mode="edge"), w, mode="valid")


def robust_sigma(x) -> float:
    """1.4826 * MAD: the standard deviation of Gaussian samples, robust to outliers.

    Non-finite samples are left out; no finite sample gives 0.

    Parameters
    ----------
    x : array_like
        Samples. [any]

    Returns
    -------
    float
        [as x]
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def block_means(t, x, mask, block_s: float):
    """Means of x over consecutive blocks of ``block_s`` seconds inside ``mask``.

    Blocks start at the first masked sample and are counted in time, so a block holds the
    masked samples whose time falls in it (irregular sampling and gaps give blocks of unequal
    count; an empty block is not reported).

    Parameters
    ----------
    t : array_like
        Sample times. [s]
    x : array_like
        Samples. [any]
    mask : array_like of bool
        Samples to use.
    block_s : float
        Block length. [s]

    Returns
    -------
    t_start, mean : ndarray
        First masked time in each block [s] and the block's mean [as x].
    """
    t = np.asarray(t)[mask]
    x = np.asarray(x)[mask]
    if t.size == 0:
        return np.empty(0), np.empty(0)
    idx = np.floor((t - t[0]) / block_s).astype(np.int64)
    starts = np.flatnonzero(np.r_[True, np.diff(idx) != 0])
    sums = np.add.reduceat(x, starts)
    counts = np.diff(np.r_[starts, x.size])
    return t[starts], sums / counts


def decimate(t, x, factor: int, *, min_blocks: int = 3):
    """Block means of ``factor`` consecutive samples: the decimation of the analysis.

    Averaging blocks of n samples divides white sensor-noise variance by n and multiplies the
    step by n. For the inference (Eq. 12) the sensor noise, which the model does not have,
    adds ``2 sigma^2 / h`` to the estimate of D and through the Jacobian term biases the drift
    coefficients; after averaging that bias falls as ``2 sigma^2 / (n^2 h)``. The price:

    * the averaged process is smoother than the true one: the increments of block means of a
      diffusion have variance ``D H (2 n^2 + 1) / (3 n^2)`` (H = n h), so D comes out low by
      :func:`block_average_variance_factor` (2/3 for large n). Pass that factor to
      :func:`srbfdp.inference.bayes.infer` (``increment_variance_factor``) to correct D and,
      through the Jacobian term, the drift coefficients;
    * consecutive averaged increments are correlated (lag-1 correlation up to 1/4), so the
      posterior spread is somewhat too narrow;
    * the coarser step must still resolve the dynamics (``lambda n h << 1``), and there are n
      times fewer increments.

    So: pick the smallest n for which ``2 sigma^2 / (n^2 h)`` is small against D.

    Parameters
    ----------
    t : array_like
        Sample times, shape (N,). [s]
    x : array_like
        Samples, shape (N,) or (N, L). [any]
    factor : int
        Block length n (1 returns copies). [-]
    min_blocks : int
        Fewest blocks accepted (the inference needs a few increments). [-]

    Returns
    -------
    t_dec, x_dec : ndarray
        Block means of t and x; a trailing partial block is dropped. [s], [as x]

    Raises
    ------
    InputError
        If ``factor`` is not a positive integer, the lengths differ, or fewer than
        ``min_blocks`` blocks remain.
    """
    n = int(factor)
    if n < 1 or n != factor:
        raise InputError(f"decimation factor must be a positive integer, got {factor!r}",
                         field="factor")
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if x.shape[0] != t.shape[0]:
        raise InputError(f"t has {t.shape[0]} samples but x has {x.shape[0]}", field="x")
    nb = t.shape[0] // n
    if nb < min_blocks:
        raise InputError(f"decimation by {n} leaves {nb} samples", field="factor")
    tb = t[: nb * n].reshape(nb, n).mean(axis=1)
    xb = x[: nb * n].reshape((nb, n) + x.shape[1:]).mean(axis=1)
    return tb, xb


def block_length(step: float, span: float, *, rounding: str = "floor") -> int:
    """Block length n [-] of :func:`decimate`: how many ``step`` fit in ``span``, at least 1.

    ``rounding="floor"``: the longest block not longer than ``span``, ``floor(span/step)``;
    ``"nearest"``: the block closest to it, ``round(span/step)``. ``step`` and ``span`` are in
    any one unit (seconds, or relaxation times: ``block_length(lambda h, 0.1)`` is the longest
    block with ``lambda n h <= 0.1``).

    Parameters
    ----------
    step : float
        Sampling step (or the time per block unit). [s or -]
    span : float
        Longest (or wanted) block. [same unit]
    rounding : str
        ``"floor"`` or ``"nearest"``.
    """
    ratio = span / step
    if rounding == "floor":
        n = int(np.floor(ratio))
    elif rounding == "nearest":
        n = int(round(ratio))
    else:
        raise ValueError(f"unknown rounding {rounding!r}")
    return max(1, n)


def block_average_variance_factor(factor: int) -> float:
    """Ratio E[D_estimated] / D for block means of ``factor`` samples of a diffusion.

    .. math:: \\frac{2 n^2 + 1}{3 n^2}

    (the increments of consecutive block means of a random walk have triangular weights;
    1 for n = 1, 2/3 for large n).

    Parameters
    ----------
    factor : int
        Block length n. [-]
    """
    n = float(factor)
    return (2.0 * n * n + 1.0) / (3.0 * n * n)


def robust_peak(x: np.ndarray) -> float:
    """Largest value of ``x`` that holds for 3 of 5 neighbouring samples (a lone glitch is no peak):
    the maximum of the 5-sample running median (``mode="nearest"`` at the ends).

    Computed without the running median of every sample: three consecutive samples lie in one
    5-sample window, so the largest minimum of three neighbours is a lower bound ``lo`` of the
    peak, and only the windows around the (few) samples at or above ``lo`` can reach it; their
    exact medians give the same value as the full filter. A record with NaN, or with many samples
    at the bound (a flat top), takes the full filter.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    if n < 5:
        return float(np.nanmax(x)) if n else float("nan")
    m = np.minimum(x[:-2], x[1:-1])
    np.minimum(m, x[2:], out=m)
    lo = m.max()  # NaN anywhere in x propagates here
    idx = np.flatnonzero(x >= lo) if np.isfinite(lo) else None
    if idx is None or idx.size > n // 8:
        from scipy import ndimage

        return float(np.nanmax(ndimage.median_filter(x, size=5, mode="nearest")))
    near = np.arange(-2, 3)
    centres = np.unique(np.clip((idx[:, None] + near).ravel(), 0, n - 1))
    windows = x[np.clip(centres[:, None] + near, 0, n - 1)]
    return float(np.max(np.partition(windows, 2, axis=1)[:, 2]))


def trapezoid(y, t) -> float:
    """integral y dt by the trapezoid rule on the samples (0 for fewer than two). [y s]"""
    y, t = np.asarray(y, dtype=float), np.asarray(t, dtype=float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def window_samples(t, y, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples of y(t) on [a, b] with both ends interpolated, for exact partial integrals."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    inner = (t > a) & (t < b)
    return (np.concatenate(([a], t[inner], [b])),
            np.concatenate(([np.interp(a, t, y)], y[inner], [np.interp(b, t, y)])))


def window_integral(t, y, a: float, b: float) -> float:
    """integral_a^b y dt by the trapezoid rule on the samples, the ends interpolated. [y s]"""
    tt, yy = window_samples(t, y, a, b)
    return trapezoid(yy, tt)
