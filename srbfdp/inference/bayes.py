"""Dynamical Bayesian inference of drift coefficients and noise intensity (paper Sec. 4, Eq. 12-16).

The model (docs/model.md, 'Dynamical inference'; Smelyanskiy et al., Phys. Rev. E 72, 026202, 2005)
is the stochastic differential equation

.. math:: \\dot x = U(x, t)\\, c + f_0(x, t) + \\sqrt{D}\\, \\xi(t)

with the drift *linear* in the M unknown coefficients ``c``, an optional known drift ``f0``,
an L-dimensional state ``x`` sampled on a uniform step ``h`` and white noise of (unknown, full)
intensity matrix ``D``. With the midpoint rule (Eq. 12) the minus log-likelihood of the
increments is

.. math::

    -\\ln \\ell = \\frac{K}{2} \\ln\\det(2\\pi h D)
                 + \\frac{h}{2} \\sum_k \\left[ v(x^*_k) \\cdot c
                 + (\\dot x_k - f_k)^T D^{-1} (\\dot x_k - f_k) \\right]

(``f_k = U_k c + f0_k``); with a Gaussian prior its minimum gives Eq. 13-16, iterated to a fixed
point in (c, D). With a Gaussian prior and the drift linear in ``c`` the c-step is exact
Bayesian linear regression on the increments.

Everything is vectorised over the samples: the per-increment basis ``U`` (K, L, M) enters only
through a few sums (``sum U^T U``, ``sum U^T r``, ``sum r r^T``, ``sum v``), computed once with
BLAS and reused by the fixed-point iteration, which is small-matrix algebra.

Validity: the midpoint (Euler) discretisation needs ``|df/dx| h << 1``; the relative bias of a
relaxation rate ``lambda`` is of order ``(lambda h)^2 / 12``. Sensor noise is not in the model:
see :func:`srbfdp.numerics.sampling.decimate`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import linalg as sla

from srbfdp.errors import ConvergenceError, InputError
from .models import LinearDriftModel
from ..numerics.sampling import uniform_step

__all__ = ["Posterior", "Increments", "infer", "infer_increments", "increments"]

#: Relative precision of the "flat" (improper) prior: this fraction of the data precision
#: on each coefficient (scale-invariant, negligible, keeps the Cholesky factor defined).
FLAT_PRIOR_RELATIVE_PRECISION = 1e-12


# --------------------------------------------------------------------------------------------
# increments (Eq. 12)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Increments:
    """Per-increment quantities of one or several trajectories (midpoint rule, Eq. 12).

    Attributes: ``t_mid`` (K,) [s], ``x_mid`` (K, L), ``r`` (K, L) = xdot - f0 [x/s],
    ``U`` (K, L, M), ``v`` (K, M), ``h`` [s].
    """

    t_mid: np.ndarray
    x_mid: np.ndarray
    r: np.ndarray
    U: np.ndarray
    v: np.ndarray
    h: float

    @property
    def K(self) -> int:
        return self.r.shape[0]


def _paths(x, h, t):
    """Normalise the input to a list of (t_i, x_i (N_i, L)) and a scalar step h."""
    xs = list(x) if isinstance(x, (list, tuple)) else [x]
    xs = [np.asarray(xi, dtype=float) for xi in xs]
    xs = [xi[:, None] if xi.ndim == 1 else xi for xi in xs]
    if any(xi.ndim != 2 for xi in xs):
        raise InputError("x must have shape (N,) or (N, L)", field="x")
    if np.ndim(h) == 0:
        step = float(h)
        if not step > 0:
            raise InputError(f"step h must be positive, got {h!r}", field="h")
        if t is None:
            ts = [step * np.arange(xi.shape[0]) for xi in xs]
        else:
            ts = list(t) if isinstance(t, (list, tuple)) else [t]
            ts = [np.asarray(ti, dtype=float) for ti in ts]
    else:
        ts = list(h) if isinstance(h, (list, tuple)) else [h]
        ts = [np.asarray(ti, dtype=float) for ti in ts]
        steps = [uniform_step(ti, rtol=1e-3, require=True)[0] for ti in ts]
        step = float(np.mean(steps))
        if max(abs(s - step) for s in steps) > 1e-3 * step:
            raise InputError("trajectories have different steps", field="t")
    if len(ts) != len(xs):
        raise InputError(f"{len(xs)} trajectories but {len(ts)} time arrays", field="t")
    for ti, xi in zip(ts, xs):
        if ti.shape != (xi.shape[0],):
            raise InputError(f"t has shape {ti.shape} but x has {xi.shape[0]} samples", field="t")
        if xi.shape[0] < 2:
            raise InputError("need at least 2 samples per trajectory", field="x")
    if not np.all(np.isfinite(np.concatenate([xi.ravel() for xi in xs]))):
        raise InputError("x holds NaN or infinite values", field="x")
    return ts, xs, step


def increments(x, h, model: LinearDriftModel, *, t=None) -> Increments:
    """Midpoints, velocities and basis values of all increments (Eq. 12).

    Parameters
    ----------
    x : array_like or list of array_like
        Samples (N,) or (N, L); a list pools independent trajectories (same step). [any]
    h : float or array_like or list of array_like
        The step [s], or the time array(s) (uniform; the step is derived from them). [s]
    model : LinearDriftModel
        The drift model.
    t : array_like or list, optional
        Sample times when ``h`` is a step (default ``h * arange(N)``). [s]

    Returns
    -------
    Increments
    """
    ts, xs, step = _paths(x, h, t)
    L = xs[0].shape[1]
    if any(xi.shape[1] != L for xi in xs) or L != model.dim:
        raise InputError(f"x has dimension {L} but the model has {model.dim}", field="x")
    x_mid = np.concatenate([0.5 * (xi[1:] + xi[:-1]) for xi in xs])
    t_mid = np.concatenate([0.5 * (ti[1:] + ti[:-1]) for ti in ts])
    xdot = np.concatenate([np.diff(xi, axis=0) for xi in xs]) / step
    K, M = x_mid.shape[0], model.n_coef
    U = np.asarray(model.basis(x_mid, t_mid), dtype=float)
    v = np.asarray(model.divergence(x_mid, t_mid), dtype=float)
    if U.shape != (K, L, M):
        raise InputError(f"model basis returned shape {U.shape}, expected {(K, L, M)}", field="model")
    if v.shape != (K, M):
        raise InputError(f"model divergence returned shape {v.shape}, expected {(K, M)}",
                         field="model")
    r = xdot
    if model.known_drift is not None:
        f0 = np.asarray(model.known_drift(x_mid, t_mid), dtype=float)
        if f0.shape != (K, L):
            raise InputError(f"model known_drift returned shape {f0.shape}, expected {(K, L)}",
                             field="model")
        r = xdot - f0
    return Increments(t_mid, x_mid, r, U, v, step)


# --------------------------------------------------------------------------------------------
# sufficient statistics and the fixed point of Eq. 13-16
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SufficientStats:
    """Sums over a set of increments: Srr (L,L), SUr (L,M,L), SUU (L,M,L,M), Sv (M,), K."""

    Srr: np.ndarray
    SUr: np.ndarray
    SUU: np.ndarray
    Sv: np.ndarray
    K: int

    def normal(self, Dinv, h, jacobian=True):
        """Data precision ``h sum U^T D^-1 U`` (Eq. 16) and score ``h sum [U^T D^-1 r - v/2]`` (Eq. 15)."""
        A = h * np.einsum("ij,imjn->mn", Dinv, self.SUU)
        A = 0.5 * (A + A.T)
        w = h * np.einsum("ij,imj->m", Dinv, self.SUr)
        if jacobian:
            w = w - 0.5 * h * self.Sv
        return A, w

    def scatter(self, c):
        """``sum (r - U c)(r - U c)^T`` from the sums (Eq. 13 without the factor h/K)."""
        cross = np.einsum("imj,m->ij", self.SUr, c)
        E = self.Srr - cross - cross.T + np.einsum("imjn,m,n->ij", self.SUU, c, c)
        return 0.5 * (E + E.T)


def sufficient_stats(inc: Increments) -> SufficientStats:
    K, L, M = inc.U.shape
    Uf = inc.U.reshape(K, L * M)
    SUU = (Uf.T @ Uf).reshape(L, M, L, M)
    SUr = (Uf.T @ inc.r).reshape(L, M, L)
    return SufficientStats(inc.r.T @ inc.r, SUr, SUU, inc.v.sum(axis=0), K)


@dataclass(frozen=True)
class Posterior:
    """Gaussian posterior of the drift coefficients and the ML noise matrix (Eq. 13-16).

    Attributes
    ----------
    mean : ndarray (M,)
        Posterior mean of c (Eq. 14). [units of c]
    cov : ndarray (M, M)
        Posterior covariance A^-1 (Eq. 16). [units of c squared]
    D : ndarray (L, L)
        Noise intensity matrix (Eq. 13). [x^2/s]
    D_std : ndarray (L, L)
        Rough standard error of D, ``sqrt((D_ii D_jj + D_ij^2)/K)`` (Wishart; sqrt(2/K) D_ii on
        the diagonal); zeros when D was held fixed. [x^2/s]
    n_iter : int
        Fixed-point iterations done.
    converged : bool
        Whether the relative change fell below ``tol``.
    K : int
        Number of increments used.
    h : float
        Sampling step. [s]
    minus_log_likelihood : float
        ``-ln l`` of the increments at the optimum (excluding the prior and the divergence of
        the known drift, which does not depend on c). [-]
    names : tuple of str
        Coefficient names.
    D_fixed : bool
        True when D was given and held fixed.
    """

    mean: np.ndarray
    cov: np.ndarray
    D: np.ndarray
    D_std: np.ndarray
    n_iter: int
    converged: bool
    K: int
    h: float
    minus_log_likelihood: float
    names: tuple[str, ...] = field(default=())
    D_fixed: bool = False

    @property
    def std(self) -> np.ndarray:
        """Posterior standard deviations of c. [units of c]"""
        return np.sqrt(np.diag(self.cov))

    def as_dict(self) -> dict:
        """Plain-python summary (for summary.json)."""
        return {
            "names": list(self.names), "mean": self.mean.tolist(), "std": self.std.tolist(),
            "cov": self.cov.tolist(), "D": self.D.tolist(), "D_std": self.D_std.tolist(),
            "n_iter": self.n_iter, "converged": self.converged, "K": self.K, "h": self.h,
            "minus_log_likelihood": self.minus_log_likelihood, "D_fixed": self.D_fixed,
        }


def prior_precision(prior_mean, prior_cov, M):
    """Prior mean and precision; precision None means flat."""
    m0 = np.zeros(M) if prior_mean is None else np.asarray(prior_mean, dtype=float).reshape(M)
    if prior_cov is None:
        return m0, None
    P = np.asarray(prior_cov, dtype=float)
    if P.ndim == 1:
        P = np.diag(P)
    if P.shape != (M, M):
        raise InputError(f"prior_cov has shape {P.shape}, expected {(M, M)}", field="prior_cov")
    try:
        cf = sla.cho_factor(P)
    except np.linalg.LinAlgError as exc:
        raise InputError("prior_cov is not positive definite", field="prior_cov") from exc
    prec = sla.cho_solve(cf, np.eye(M))
    return m0, 0.5 * (prec + prec.T)


def chol_solve(A, b, what="posterior precision"):
    try:
        cf = sla.cho_factor(A)
    except np.linalg.LinAlgError as exc:
        raise ConvergenceError(
            f"{what} is not positive definite: a coefficient is not identified by the data "
            "(basis functions zero or collinear)") from exc
    return cf, sla.cho_solve(cf, b)


def _inv_spd(D, what="noise matrix D"):
    try:
        cf = sla.cho_factor(D)
    except np.linalg.LinAlgError as exc:
        raise ConvergenceError(
            f"{what} is singular or not positive definite: x may hold a noiseless component "
            "(keep only the noisy ones)") from exc
    return sla.cho_solve(cf, np.eye(D.shape[0])), cf


def fixed_point(stats: SufficientStats, h, m0, prec0, *, D0=None, fix_D=False, max_iter=50, tol=1e-8,
                 jacobian=True, variance_factor=1.0, scatter=None):
    """Iterate Eq. 13 (D) and Eq. 14-16 (c) to a fixed point.

    Returns (c, cov, D, n_iter, converged, A_data, w_data, E).
    """
    M = stats.Sv.shape[0]
    L = stats.Srr.shape[0]
    K = stats.K
    scatter = stats.scatter if scatter is None else scatter
    if fix_D and D0 is None:
        raise InputError("fix_D needs D0", field="D0")

    def solve_c(Dinv):
        A_d, w_d = stats.normal(Dinv, h, jacobian)
        if prec0 is None:
            _check_identified(A_d)
            prec = np.diag(FLAT_PRIOR_RELATIVE_PRECISION * np.diag(A_d))
            A, w = A_d + prec, w_d
        else:
            A, w = A_d + prec0, w_d + prec0 @ m0
        cf, c = chol_solve(A, w)
        return c, cf, A_d, w_d

    def D_of(c):
        E = scatter(c)
        return (h / K) * E / variance_factor, E

    if D0 is not None:
        D = np.atleast_2d(np.asarray(D0, dtype=float))
        if D.shape != (L, L):
            raise InputError(f"D0 has shape {D.shape}, expected {(L, L)}", field="D0")
    else:
        # start: data-only fit with D = I (exact for L = 1), then its residual D
        # (the Jacobian term scales with D, so a second data-only pass at the right scale)
        c = _solve_c_flat(stats, np.eye(L), h, jacobian)[0]
        D, _ = D_of(c)
        c = _solve_c_flat(stats, _inv_spd(D)[0], h, jacobian)[0]
        D, _ = D_of(c)

    c_old = None
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        Dinv, _ = _inv_spd(D)
        c, cf, A_d, w_d = solve_c(Dinv)
        if fix_D:
            converged = True
            break
        D_new, _ = D_of(c)
        if not np.all(np.isfinite(D_new)) or np.max(np.abs(D_new)) > 1e12 * np.max(np.abs(D)):
            raise ConvergenceError(
                "the (c, D) iteration of Eq. 13-16 diverged: the step is too coarse for the "
                "dynamics (|df/dx| h not small) or increment_variance_factor is too small")
        cov_diag = np.diag(sla.cho_solve(cf, np.eye(M)))
        dD = np.max(np.abs(D_new - D)) / max(np.max(np.abs(D_new)), 1e-300)
        dc = 0.0 if c_old is None else np.max(np.abs(c - c_old) / (np.abs(c) + np.sqrt(cov_diag)))
        D = D_new
        if c_old is not None and max(dc, dD) < tol:
            converged = True
            break
        c_old = c
    if not fix_D:
        # final c consistent with the last D
        Dinv, _ = _inv_spd(D)
        c, cf, A_d, w_d = solve_c(Dinv)
    cov = sla.cho_solve(cf, np.eye(M))
    cov = 0.5 * (cov + cov.T)
    E = scatter(c)
    return c, cov, D, n_iter, converged, A_d, w_d, E


def _check_identified(A_d, floor=1e-11):
    """Raise when the data precision is (numerically) singular and no prior fills the gap."""
    d = np.diag(A_d)
    if np.any(~(d > 0)):
        raise ConvergenceError(
            f"coefficient(s) {np.flatnonzero(~(d > 0)).tolist()} not identified: their basis "
            "functions are zero on the data; give a prior")
    s = 1.0 / np.sqrt(d)
    ev = np.linalg.eigvalsh(A_d * np.outer(s, s))
    if ev[0] < floor * ev[-1]:
        raise ConvergenceError(
            f"coefficients not identified: basis functions collinear on the data (scaled "
            f"eigenvalue ratio {ev[0] / ev[-1]:.1e}); give a prior or fewer coefficients")


def _solve_c_flat(stats, Dinv, h, jacobian):
    """Data-only c for a given D^-1 (flat prior)."""
    A_d, w_d = stats.normal(Dinv, h, jacobian)
    _check_identified(A_d)
    A = A_d + np.diag(FLAT_PRIOR_RELATIVE_PRECISION * np.diag(A_d))
    cf, c = chol_solve(A, w_d)
    return c, cf, A_d, w_d


def _minus_log_likelihood(K, h, D, E, Sv, c, jacobian=True):
    L = D.shape[0]
    Dinv, cf = _inv_spd(D)
    logdet = 2.0 * np.sum(np.log(np.diag(cf[0])))
    # (h/2) sum (xdot - f)^T D^-1 (xdot - f) = (h/2) tr(D^-1 E)
    val = 0.5 * K * (L * np.log(2.0 * np.pi * h) + logdet) + 0.5 * h * float(np.sum(Dinv * E))
    if jacobian:
        val += 0.5 * h * float(Sv @ c)
    return float(val)


def _D_std(D, K, fixed):
    if fixed:
        return np.zeros_like(D)
    d = np.diag(D)
    return np.sqrt((np.outer(d, d) + D * D) / K)


def infer(x, h, model: LinearDriftModel, prior_mean=None, prior_cov=None, D0=None,
          max_iter: int = 50, tol: float = 1e-8, *, t=None, fix_D: bool = False,
          jacobian_term: bool = True, increment_variance_factor: float = 1.0,
          raise_on_failure: bool = False) -> Posterior:
    """Infer drift coefficients c and noise matrix D from a sampled trajectory (Eq. 13-16).

    .. math::

        D = \\frac{h}{K} \\sum_k (\\dot x_k - U_k c - f_{0k})(\\ldots)^T            \\quad (13)

        A = \\Sigma_{pr}^{-1} + h \\sum_k U_k^T D^{-1} U_k                          \\quad (16)

        w = \\Sigma_{pr}^{-1} c_{pr} + h \\sum_k [U_k^T D^{-1}(\\dot x_k - f_{0k}) - v_k/2]  \\quad (15)

        c = A^{-1} w                                                             \\quad (14)

    iterated in (c, D) to a fixed point; all quantities at the midpoints x*_k (Eq. 12).

    Parameters
    ----------
    x : array_like or list of array_like
        Samples (N,) or (N, L); a list pools independent trajectories. [units of x]
    h : float or array_like
        Sampling step, or the (uniform) time array from which it is derived. [s]
    model : LinearDriftModel
        Basis U, Jacobian term v and optional known drift f0.
    prior_mean : array_like (M,), optional
        Prior mean c_pr. [units of c]
    prior_cov : array_like (M, M) or (M,), optional
        Prior covariance (a vector is its diagonal). None: flat (improper) prior, implemented
        as a precision of 1e-12 times the data precision on each coefficient. [units of c^2]
    D0 : array_like (L, L), optional
        Starting noise matrix, or the known one with ``fix_D``. [x^2/s]
    max_iter : int
        Largest number of fixed-point iterations.
    tol : float
        Convergence on the relative change of D and of c (relative to |c| + its std). [-]
    t : array_like, optional
        Sample times when ``h`` is a step (default ``h * arange(N)``). [s]
    fix_D : bool
        Hold D = D0 (known noise); one linear solve.
    jacobian_term : bool
        Keep the ``-v/2`` term of Eq. 15 (default; dropping it biases c, for tests only).
    increment_variance_factor : float
        Known ratio E[D_estimated]/D from preprocessing (e.g.
        :func:`~srbfdp.numerics.sampling.block_average_variance_factor` after
        :func:`~srbfdp.numerics.sampling.decimate`); D of Eq. 13
        is divided by it. [-]
    raise_on_failure : bool
        Raise ConvergenceError instead of returning ``converged=False``.

    Returns
    -------
    Posterior
    """
    inc = increments(x, h, model, t=t)
    return infer_increments(inc, model, prior_mean, prior_cov, D0, max_iter, tol, fix_D=fix_D,
                            jacobian_term=jacobian_term,
                            increment_variance_factor=increment_variance_factor,
                            raise_on_failure=raise_on_failure)


def infer_increments(inc: Increments, model: LinearDriftModel, prior_mean=None, prior_cov=None,
                     D0=None, max_iter: int = 50, tol: float = 1e-8, *, fix_D: bool = False,
                     jacobian_term: bool = True, increment_variance_factor: float = 1.0,
                     raise_on_failure: bool = False) -> Posterior:
    """:func:`infer` on precomputed :class:`Increments` (same parameters)."""
    M = model.n_coef
    if inc.K < M + 1:
        raise InputError(f"{inc.K} increments cannot determine {M} coefficients", field="x")
    m0, prec0 = prior_precision(prior_mean, prior_cov, M)
    stats = sufficient_stats(inc)

    def scatter(c):      # direct residuals: no cancellation in Srr - ... for long series
        K, L, M = inc.U.shape
        res = inc.r - (inc.U.reshape(K * L, M) @ c).reshape(K, L)
        return res.T @ res

    c, cov, D, n_iter, conv, _, _, E = fixed_point(
        stats, inc.h, m0, prec0, D0=D0, fix_D=fix_D, max_iter=max_iter, tol=tol,
        jacobian=jacobian_term, variance_factor=float(increment_variance_factor), scatter=scatter)
    if raise_on_failure and not conv:
        raise ConvergenceError(f"inference did not converge in {max_iter} iterations")
    mll = _minus_log_likelihood(inc.K, inc.h, D, E, stats.Sv, c, jacobian_term)
    return Posterior(c, cov, D, _D_std(D, inc.K, fix_D), n_iter, conv, inc.K, inc.h, mll,
                     model.coef_names(), fix_D)
