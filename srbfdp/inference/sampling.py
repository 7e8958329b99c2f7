"""The sampled series before inference: its uniform step, and block averaging against sensor noise.

:func:`uniform_step` checks and returns the step the midpoint rule (Eq. 12) needs;
:func:`decimate_for_inference` block-averages a trace so that sensor noise, which the model
does not have, biases D and the drift less; :func:`block_average_variance_factor` is the ratio
by which that averaging lowers the estimated D (to pass to :func:`srbfdp.inference.bayes.infer`).
"""

from __future__ import annotations

import numpy as np

from srbfdp.errors import InputError

__all__ = ["uniform_step", "decimate_for_inference", "block_average_variance_factor"]


def uniform_step(t, rtol: float = 1e-3) -> float:
    """The sampling step of a uniform time array.

    Parameters
    ----------
    t : array_like
        Sample times, increasing. [s]
    rtol : float
        Largest allowed relative deviation of any step from the mean step. [-]

    Returns
    -------
    float
        The mean step h. [s]

    Raises
    ------
    InputError
        If the steps are not uniform within ``rtol`` or not positive.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise InputError("need a 1-D time array with at least 3 samples", field="t")
    dt = np.diff(t)
    h = (t[-1] - t[0]) / (t.size - 1)
    if not h > 0 or np.max(np.abs(dt - h)) > rtol * h:
        raise InputError(
            f"time steps are not uniform within {rtol:g} (from {dt.min():.6g} to {dt.max():.6g} s);"
            " resample first", field="t")
    return float(h)


def decimate_for_inference(t, x, factor: int):
    """Block-average a trace by ``factor`` before inference, to reduce sensor-noise bias.

    Sensor (measurement) noise of variance sigma^2 is not in the model (Eq. 12). It adds
    ``2 sigma^2 / h`` to the estimate of D and through the Jacobian term biases the drift
    coefficients. Averaging blocks of n samples divides the sensor-noise variance by n and
    multiplies the step by n, so that bias falls as ``2 sigma^2 / (n^2 h)``. The price:

    * the averaged process is smoother than the true one: the increments of block means of a
      diffusion have variance ``D H (2 n^2 + 1) / (3 n^2)`` (H = n h), so D comes out low by
      :func:`block_average_variance_factor` (2/3 for large n). Pass that factor to
      :func:`infer` (``increment_variance_factor``) to correct D and, through the Jacobian
      term, the drift coefficients;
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

    Returns
    -------
    t_dec, x_dec : ndarray
        Block means of t and x; a trailing partial block is dropped. [s], [as x]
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
    if nb < 3:
        raise InputError(f"decimation by {n} leaves {nb} samples", field="factor")
    tb = t[: nb * n].reshape(nb, n).mean(axis=1)
    xb = x[: nb * n].reshape((nb, n) + x.shape[1:]).mean(axis=1)
    return tb, xb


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
