"""Sequential (windowed) dynamical Bayesian inference and change detection.

The series is cut into consecutive windows of T seconds; each window is inferred with Eq. 13-16
(:mod:`srbfdp.inference.bayes`), its posterior becoming the prior of the next window with the
covariance inflated (Stankovski et al., Phys. Rev. Lett. 109, 024101, 2012; our addition, not
the paper's):

.. math:: \\Sigma_{prior,k+1} = \\Sigma_{post,k} + \\Sigma_{diff}

so that abrupt parameter changes can be followed (the paper's Fig. 3 and Table 1).

Vectorised: the per-increment basis is reduced once to per-window sums (``U^T U``, ``U^T r``,
``r r^T``, ``v``) with one batched matrix product; the loop over windows (not samples) carries
the prior forward and iterates D with small-matrix algebra.

Change detection uses the innovation of each window: the data-only score at the prior mean,
``g = w_data - A_data m_prior`` (Eq. 15-16 with the window's D), has covariance
``A_data + A_data Sigma_prior A_data`` when the coefficients did not change, so

.. math:: q_k = g^T (A + A \\Sigma_{prior} A)^{+} g \\sim \\chi^2_{r}

(r its rank). For a well-determined window this is the Mahalanobis distance
``(c_data - m_prior)^T (A^{-1} + Sigma_prior)^{-1} (c_data - m_prior)``. A window is flagged when
q_k exceeds the chi-square quantile of the chosen per-window false-alarm probability (default
1e-4); runs of flagged windows merge into one change, dated at the start of the run. With
D estimated from the window itself the tail is a little heavier than chi-square.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import linalg as sla
from scipy import stats as sps

from srbfdp.errors import InputError
from .models import LinearDriftModel
from .bayes import fixed_point, prior_precision, SufficientStats, increments

__all__ = ["WindowedPosterior", "infer_windows", "detect_changes", "diffusion_covariance",
           "DEFAULT_FALSE_ALARM"]

#: Default per-window false-alarm probability of :func:`detect_changes`.
DEFAULT_FALSE_ALARM = 1e-4


@dataclass(frozen=True)
class WindowedPosterior:
    """Per-window posteriors of a sequential inference (W windows, M coefficients, L dims).

    Attributes
    ----------
    t_start, t_end, t_centre : ndarray (W,)
        Window limits and centre (first and last sample time of its increments). [s]
    mean, std : ndarray (W, M)
        Posterior mean and standard deviation. [units of c]
    cov : ndarray (W, M, M)
        Posterior covariance. [units of c^2]
    prior_mean : ndarray (W, M)
        Prior mean used in each window (NaN where the prior was flat). [units of c]
    D : ndarray (W, L, L)
        Noise matrix of each window (Eq. 13). [x^2/s]
    K : ndarray (W,)
        Increments per window.
    n_iter : ndarray (W,)
        Fixed-point iterations per window.
    converged : ndarray of bool (W,)
    statistic : ndarray (W,)
        Innovation statistic q_k (see the module docstring); 0 where the prior was flat.
    dof : ndarray of int (W,)
        Degrees of freedom of q_k (0: not testable).
    reset : ndarray of bool (W,)
        Windows whose prior was reset after a detected change (``reset_on_change``).
    names : tuple of str
        Coefficient names.
    h, window : float
        Sampling step and window length. [s]
    """

    t_start: np.ndarray
    t_end: np.ndarray
    t_centre: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    cov: np.ndarray
    prior_mean: np.ndarray
    D: np.ndarray
    K: np.ndarray
    n_iter: np.ndarray
    converged: np.ndarray
    statistic: np.ndarray
    dof: np.ndarray
    reset: np.ndarray
    names: tuple[str, ...] = field(default=())
    h: float = float("nan")
    window: float = float("nan")

    @property
    def n_windows(self) -> int:
        return self.t_centre.shape[0]


def diffusion_covariance(inflation, mean, M):
    """The covariance Sigma_diff added to each posterior before it becomes the next prior.

    Parameters
    ----------
    inflation : None, float, array_like (M,) or (M, M)
        None or 0: none. A float f: ``diag((f * mean)^2)``, i.e. a relative random walk of
        each coefficient by the fraction f per window. A vector: the diagonal. A matrix: as is.
        [-] or [units of c^2]
    mean : ndarray (M,)
        Current posterior mean. [units of c]
    M : int
        Number of coefficients.

    Returns
    -------
    ndarray (M, M)
    """
    if inflation is None:
        return np.zeros((M, M))
    a = np.asarray(inflation, dtype=float)
    if a.ndim == 0:
        return np.diag((float(a) * np.asarray(mean)) ** 2)
    if a.shape == (M,):
        return np.diag(a)
    if a.shape == (M, M):
        return 0.5 * (a + a.T)
    raise InputError(f"inflation has shape {a.shape}; expected a scalar, ({M},) or ({M}, {M})",
                     field="inflation")


def _window_stats(inc, n):
    """Per-window sums over blocks of n increments (trailing partial window dropped)."""
    K, L, M = inc.U.shape
    W = K // n
    Kw = W * n
    Ub = inc.U[:Kw].reshape(W, n, L * M)
    rb = inc.r[:Kw].reshape(W, n, L)
    Ubt = Ub.transpose(0, 2, 1)
    SUU = (Ubt @ Ub).reshape(W, L, M, L, M)
    SUr = (Ubt @ rb).reshape(W, L, M, L)
    Srr = rb.transpose(0, 2, 1) @ rb
    Sv = inc.v[:Kw].reshape(W, n, M).sum(axis=1)
    return W, Srr, SUr, SUU, Sv


def _spd_inverse(S):
    """Inverse of a small symmetric positive-definite matrix via Cholesky."""
    inv = sla.cho_solve(sla.cho_factor(S), np.eye(S.shape[0]))
    return 0.5 * (inv + inv.T)


def _innovation(A_d, w_d, m_prior, cov_prior, rcond=1e-10):
    """q = g^T (A + A P A)^+ g and its rank (module docstring)."""
    g = w_d - A_d @ m_prior
    S = A_d + A_d @ cov_prior @ A_d
    S = 0.5 * (S + S.T)
    ev, V = np.linalg.eigh(S)
    keep = ev > rcond * max(ev.max(), 0.0)
    if not np.any(keep):
        return 0.0, 0
    z = V[:, keep].T @ g
    return float(np.sum(z * z / ev[keep])), int(keep.sum())


def infer_windows(t, x, model: LinearDriftModel, window: float, prior_mean=None, prior_cov=None,
                  inflation=None, *, D0=None, fix_D: bool = False, max_iter: int = 50,
                  tol: float = 1e-8, reset_on_change: bool = False,
                  false_alarm: float = DEFAULT_FALSE_ALARM) -> WindowedPosterior:
    """Sequential inference in consecutive windows, each posterior the next prior (Eq. 13-16).

    .. math:: \\Sigma_{prior,k+1} = \\Sigma_{post,k} + \\Sigma_{diff}, \\qquad
              m_{prior,k+1} = m_{post,k}

    Parameters
    ----------
    t : array_like (N,)
        Uniform sample times. [s]
    x : array_like (N,) or (N, L)
        Samples. [units of x]
    model : LinearDriftModel
        Basis U, Jacobian term v, optional known drift.
    window : float
        Window length T; rounded to a whole number of increments. [s]
    prior_mean, prior_cov : array_like, optional
        Prior of the first window (flat when ``prior_cov`` is None). [units of c], [units of c^2]
    inflation : None, float, array_like
        Sigma_diff, see :func:`diffusion_covariance`. [-] or [units of c^2]
    D0 : array_like (L, L), optional
        Starting (or, with ``fix_D``, known) noise matrix. [x^2/s]
    fix_D : bool
        Hold D = D0 in every window.
    max_iter, tol
        Fixed-point controls per window (as in :func:`srbfdp.inference.bayes.infer`).
    reset_on_change : bool
        When a window's innovation exceeds the threshold, redo it with the first window's prior
        so that the track jumps to the new value instead of drifting there.
    false_alarm : float
        Per-window false-alarm probability used for ``reset_on_change``. [-]

    Returns
    -------
    WindowedPosterior
        The trailing partial window (fewer than T) is dropped.
    """
    inc = increments(x, t, model)
    h = inc.h
    n = int(round(float(window) / h))
    M, L = model.n_coef, model.dim
    if n < M + 1:
        raise InputError(f"window {window:g} s holds {n} increments, fewer than the {M} + 1 "
                         "needed", field="window")
    W, Srr, SUr, SUU, Sv = _window_stats(inc, n)
    if W < 1:
        raise InputError(f"series of {inc.K} increments is shorter than one window ({n})",
                         field="window")
    m_first, prec_first = prior_precision(prior_mean, prior_cov, M)
    cov_first = None if prec_first is None else _spd_inverse(prec_first)

    mean = np.empty((W, M))
    cov = np.empty((W, M, M))
    prior_m = np.full((W, M), np.nan)
    Dw = np.empty((W, L, L))
    n_iter = np.empty(W, dtype=int)
    conv = np.empty(W, dtype=bool)
    q = np.zeros(W)
    dof = np.zeros(W, dtype=int)
    reset = np.zeros(W, dtype=bool)

    m_pr, prec_pr, cov_pr = m_first, prec_first, cov_first
    D_start = D0
    for k in range(W):
        st = SufficientStats(Srr[k], SUr[k], SUU[k], Sv[k], n)
        res = fixed_point(st, h, m_pr, prec_pr, D0=D_start, fix_D=fix_D, max_iter=max_iter,
                           tol=tol)
        if prec_pr is not None:
            q[k], dof[k] = _innovation(res[5], res[6], m_pr, cov_pr)
            prior_m[k] = m_pr
            if reset_on_change and dof[k] > 0 and q[k] > sps.chi2.isf(false_alarm, dof[k]):
                reset[k] = True
                res = fixed_point(st, h, m_first, prec_first, D0=D0, fix_D=fix_D,
                                   max_iter=max_iter, tol=tol)
        c, P, D, it, ok = res[:5]
        mean[k], cov[k], Dw[k], n_iter[k], conv[k] = c, P, D, it, ok
        cov_pr = P + diffusion_covariance(inflation, c, M)
        m_pr = c
        prec_pr = _spd_inverse(cov_pr)
        if not fix_D:
            D_start = D

    idx = np.arange(W) * n
    t_start = inc.t_mid[idx] - 0.5 * h
    t_end = inc.t_mid[idx + n - 1] + 0.5 * h
    std = np.sqrt(np.einsum("wmm->wm", cov))
    return WindowedPosterior(t_start, t_end, 0.5 * (t_start + t_end), mean, std, cov, prior_m, Dw,
                             np.full(W, n), n_iter, conv, q, dof, reset, model.coef_names(),
                             h, n * h)


def detect_changes(result: WindowedPosterior, threshold=None,
                   false_alarm: float = DEFAULT_FALSE_ALARM) -> list[float]:
    """Times of abrupt coefficient changes from the windows' innovation statistics.

    A window is flagged when its innovation statistic q_k (module docstring; chi-square with
    ``dof_k`` degrees of freedom when nothing changed) exceeds the threshold; consecutive flagged
    windows merge into one change, dated at the start of the first (the boundary between that
    window and the previous one). The date is therefore within one window of the true time.

    Parameters
    ----------
    result : WindowedPosterior
        Output of :func:`infer_windows`.
    threshold : float, optional
        Threshold on q_k. Default: the chi-square quantile ``chi2.isf(false_alarm, dof_k)``.
    false_alarm : float
        Per-window false-alarm probability for the default threshold. [-]

    Returns
    -------
    list of float
        Change times. [s]
    """
    dof = np.asarray(result.dof)
    if threshold is None:
        thr = np.where(dof > 0, sps.chi2.isf(false_alarm, np.maximum(dof, 1)), np.inf)
    else:
        thr = np.where(dof > 0, float(threshold), np.inf)
    flag = np.asarray(result.statistic) > thr
    starts = np.flatnonzero(flag & ~np.concatenate([[False], flag[:-1]]))
    return [float(result.t_start[i]) for i in starts]
