"""Dynamical Bayesian inference of drift coefficients and noise intensity (paper Sec. 4, Eq. 12-16).

The model (MODEL.md, 'Dynamical inference'; Smelyanskiy et al., Phys. Rev. E 72, 026202, 2005)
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
see :func:`decimate_for_inference`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy import linalg as sla

from srbfdp.errors import ConvergenceError, InputError

__all__ = [
    "LinearDriftModel",
    "Posterior",
    "Increments",
    "infer",
    "infer_increments",
    "increments",
    "uniform_step",
    "decimate_for_inference",
    "block_average_variance_factor",
    "scalar_model",
    "block_model",
    "ou_model",
    "linear_model",
    "polynomial_model",
    "time_polynomial_model",
]

#: Relative precision of the "flat" (improper) prior: this fraction of the data precision
#: on each coefficient (scale-invariant, negligible, keeps the Cholesky factor defined).
FLAT_PRIOR_RELATIVE_PRECISION = 1e-12


# --------------------------------------------------------------------------------------------
# model description
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinearDriftModel:
    """A drift linear in its coefficients: ``f(x, t) = U(x, t) c + f0(x, t)``.

    All callables are vectorised over the K midpoints: ``x_mid`` has shape (K, L) (also for
    L = 1) and ``t_mid`` shape (K,).

    Attributes
    ----------
    basis : callable
        ``basis(x_mid, t_mid) -> (K, L, M)``, the matrix U. [units of x / s per unit of c]
    divergence : callable
        ``divergence(x_mid, t_mid) -> (K, M)``, ``v_m = sum_l dU_lm/dx_l`` (the Jacobian term
        of the midpoint rule, Eq. 15). [1/s per unit of c]
    n_coef : int
        Number of coefficients M.
    dim : int
        Dimension L of the state.
    names : tuple of str, optional
        Coefficient names, for reports.
    known_drift : callable, optional
        ``known_drift(x_mid, t_mid) -> (K, L)``, subtracted from the increments. [units of x / s]
    description : str
        One line saying what the model is.
    """

    basis: Callable[[np.ndarray, np.ndarray], np.ndarray]
    divergence: Callable[[np.ndarray, np.ndarray], np.ndarray]
    n_coef: int
    dim: int = 1
    names: tuple[str, ...] | None = None
    known_drift: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    description: str = ""

    def coef_names(self) -> tuple[str, ...]:
        """Coefficient names (``c0, c1, ...`` when none were given)."""
        if self.names is not None:
            return tuple(self.names)
        return tuple(f"c{m}" for m in range(self.n_coef))


def _as_time_fn(value):
    """A constant or a callable of t, as a vectorised callable of t."""
    if callable(value):
        return value
    const = float(value)
    return lambda t: np.full(np.shape(t), const)


def scalar_model(functions, derivatives, *, names=None, known_drift=None, description=""):
    """A 1-D model ``dx/dt = sum_m c_m phi_m(x, t) + f0(x, t) + noise`` from simple pieces.

    Parameters
    ----------
    functions : sequence of callable
        ``phi_m(x, t) -> (K,)`` with x of shape (K,). [units of x / s per unit of c_m]
    derivatives : sequence of callable
        ``dphi_m/dx (x, t) -> (K,)`` (the Jacobian term v_m). [1/s per unit of c_m]
    names : sequence of str, optional
        Coefficient names.
    known_drift : callable, optional
        ``f0(x, t) -> (K,)``. [units of x / s]
    description : str
        One line saying what the model is.

    Returns
    -------
    LinearDriftModel
    """
    functions = tuple(functions)
    derivatives = tuple(derivatives)
    if len(functions) != len(derivatives):
        raise InputError(
            f"{len(functions)} basis functions but {len(derivatives)} derivatives", field="model"
        )

    def basis(x, t):
        x1 = x[:, 0]
        return np.stack([np.broadcast_to(f(x1, t), x1.shape) for f in functions], axis=-1)[:, None, :]

    def divergence(x, t):
        x1 = x[:, 0]
        return np.stack([np.broadcast_to(g(x1, t), x1.shape) for g in derivatives], axis=-1)

    f0 = None
    if known_drift is not None:
        def f0(x, t):
            return np.asarray(known_drift(x[:, 0], t), dtype=float).reshape(-1, 1)

    return LinearDriftModel(basis, divergence, len(functions), 1,
                            tuple(names) if names is not None else None, f0, description)


def block_model(phi, grad_phi, dim, *, names=None, known_drift=None, description=""):
    """The paper's block form ``U = [I phi_1(x), ..., I phi_N(x)]`` (Sec. 4, after Eq. 16).

    Each scalar function phi_n drives every component with its own coefficient: coefficient
    ``c[n * L + l]`` multiplies ``phi_n`` in component ``l``, so ``v[n * L + l] = dphi_n/dx_l``.

    Parameters
    ----------
    phi : callable
        ``phi(x, t) -> (K, N)``, x of shape (K, L). [units of x / s per unit of c]
    grad_phi : callable
        ``grad_phi(x, t) -> (K, N, L)``, the gradients ``dphi_n/dx_l``. [1/s per unit of c]
    dim : int
        State dimension L.
    names, known_drift, description
        As in :class:`LinearDriftModel`.

    Returns
    -------
    LinearDriftModel
    """
    L = int(dim)
    eye = np.eye(L)

    def basis(x, t):
        p = np.asarray(phi(x, t), dtype=float)            # (K, N)
        # U[k, l, n*L + j] = phi_n delta_lj
        return np.einsum("kn,lj->klnj", p, eye).reshape(p.shape[0], L, -1)

    def divergence(x, t):
        g = np.asarray(grad_phi(x, t), dtype=float)       # (K, N, L)
        return g.reshape(g.shape[0], -1)

    probe = np.asarray(phi(np.zeros((1, L)), np.zeros(1)))
    return LinearDriftModel(basis, divergence, probe.shape[1] * L, L,
                            tuple(names) if names is not None else None, known_drift, description)


def ou_model() -> LinearDriftModel:
    """Ornstein-Uhlenbeck process ``dx/dt = -theta x + sqrt(D) xi``: one coefficient theta [1/s].

    ``U = -x``, ``v = -1``.
    """
    return LinearDriftModel(
        basis=lambda x, t: -x[:, :, None],
        divergence=lambda x, t: -np.ones((x.shape[0], 1)),
        n_coef=1, dim=1, names=("theta",), description="Ornstein-Uhlenbeck dx/dt = -theta x",
    )


def linear_model(dim: int, *, offset: bool = False) -> LinearDriftModel:
    """Linear system ``dx/dt = A x (+ b) + noise`` with a full L x L matrix A.

    Coefficients: ``c[l * L + j] = A[l, j]`` (row-major, ``A = c[:L*L].reshape(L, L)``), then,
    with ``offset``, ``c[L*L + l] = b[l]``. The Jacobian term is ``v[l * L + j] = delta_lj``.

    Parameters
    ----------
    dim : int
        State dimension L.
    offset : bool
        Also infer a constant drift b. [units of x / s]
    """
    L = int(dim)
    eye = np.eye(L)
    names = [f"A{l}{j}" for l in range(L) for j in range(L)]
    if offset:
        names += [f"b{l}" for l in range(L)]

    def basis(x, t):
        K = x.shape[0]
        U = np.einsum("lp,kj->klpj", eye, x).reshape(K, L, L * L)
        if offset:
            U = np.concatenate([U, np.broadcast_to(eye, (K, L, L))], axis=2)
        return U

    v_row = eye.reshape(-1)
    if offset:
        v_row = np.concatenate([v_row, np.zeros(L)])

    def divergence(x, t):
        return np.broadcast_to(v_row, (x.shape[0], v_row.size))

    return LinearDriftModel(basis, divergence, v_row.size, L, tuple(names),
                            description=f"{L}-D linear drift dx/dt = A x" + (" + b" if offset else ""))


def polynomial_model(powers: Sequence[int] = (0, 1, 2, 3)) -> LinearDriftModel:
    """1-D polynomial drift ``dx/dt = sum_m c_m x^p_m + noise``.

    ``U_m = x^p_m``, ``v_m = p_m x^(p_m - 1)``.

    Parameters
    ----------
    powers : sequence of int
        Non-negative powers p_m.
    """
    p = np.asarray(powers, dtype=int)
    if np.any(p < 0):
        raise InputError("polynomial powers must be >= 0", field="powers")
    pf = p.astype(float)
    pm1 = np.maximum(p - 1, 0).astype(float)

    def basis(x, t):
        return (x[:, :, None] ** pf)

    def divergence(x, t):
        return pf * x ** pm1           # (K, 1) * (M,) -> (K, M); p = 0 gives 0

    return LinearDriftModel(basis, divergence, p.size, 1, tuple(f"x^{k}" for k in p),
                            description="polynomial drift sum c_m x^p_m")


def time_polynomial_model(gain, orders=(1, 2, 3, 4, 5), *, t0=0.0, t_scale=1.0,
                          known_drift=None) -> LinearDriftModel:
    """Multiplicative time polynomial, the shape of MODEL.md Eq. 20 with Eq. 22.

    .. math:: \\dot x = -g(t)\\, x \\sum_m a_m \\tau^m + f_0(x, t) + \\sqrt{D}\\xi,
              \\qquad \\tau = (t - t_0)/T_{scale}

    so ``U_m = -g(t) x tau^m`` and ``v_m = dU_m/dx = -g(t) tau^m`` (this Jacobian term is not
    zero and must be kept).

    Parameters
    ----------
    gain : float or callable
        ``g(t)``, e.g. ``gamma Gamma sqrt(R_g T0) / V(t)`` times the area scale. [1/s]
    orders : sequence of int
        Powers m of tau (Eq. 22 uses 1..5; Eq. 23 lists 0..5).
    t0 : float
        Origin of tau (the fault time). [s]
    t_scale : float
        Time scale of tau, for conditioning. [s]
    known_drift : callable, optional
        ``f0(x, t) -> (K,)`` on 1-D x (the burning and throat terms of Eq. 20). [units of x / s]
    """
    g = _as_time_fn(gain)
    m = np.asarray(list(orders), dtype=int)
    if m.ndim != 1 or m.size == 0 or np.any(m < 0):
        raise InputError("orders must be non-negative integers", field="orders")

    def tau_pow(t):      # (K, M); np.vander multiplies up, much faster than a float power
        tau = (np.asarray(t, dtype=float) - t0) / t_scale
        return np.vander(tau, int(m.max()) + 1, increasing=True)[:, m]

    def basis(x, t):
        return (-(g(t) * x[:, 0])[:, None] * tau_pow(t))[:, None, :]

    def divergence(x, t):
        return -g(t)[:, None] * tau_pow(t)

    f0 = None
    if known_drift is not None:
        def f0(x, t):
            return np.asarray(known_drift(x[:, 0], t), dtype=float).reshape(-1, 1)

    return LinearDriftModel(basis, divergence, m.size, 1, tuple(f"a{k}" for k in m), f0,
                            description="multiplicative time polynomial -g(t) x sum a_m tau^m")


# --------------------------------------------------------------------------------------------
# data preparation
# --------------------------------------------------------------------------------------------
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
        steps = [uniform_step(ti) for ti in ts]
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
class _Stats:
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


def _stats(inc: Increments) -> _Stats:
    K, L, M = inc.U.shape
    Uf = inc.U.reshape(K, L * M)
    SUU = (Uf.T @ Uf).reshape(L, M, L, M)
    SUr = (Uf.T @ inc.r).reshape(L, M, L)
    return _Stats(inc.r.T @ inc.r, SUr, SUU, inc.v.sum(axis=0), K)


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


def _prior_precision(prior_mean, prior_cov, M):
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


def _chol_solve(A, b, what="posterior precision"):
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


def _fixed_point(stats: _Stats, h, m0, prec0, *, D0=None, fix_D=False, max_iter=50, tol=1e-8,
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
        cf, c = _chol_solve(A, w)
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
    cf, c = _chol_solve(A, w_d)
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
        :func:`block_average_variance_factor` after :func:`decimate_for_inference`); D of Eq. 13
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
    m0, prec0 = _prior_precision(prior_mean, prior_cov, M)
    stats = _stats(inc)

    def scatter(c):      # direct residuals: no cancellation in Srr - ... for long series
        K, L, M = inc.U.shape
        res = inc.r - (inc.U.reshape(K * L, M) @ c).reshape(K, L)
        return res.T @ res

    c, cov, D, n_iter, conv, _, _, E = _fixed_point(
        stats, inc.h, m0, prec0, D0=D0, fix_D=fix_D, max_iter=max_iter, tol=tol,
        jacobian=jacobian_term, variance_factor=float(increment_variance_factor), scatter=scatter)
    if raise_on_failure and not conv:
        raise ConvergenceError(f"inference did not converge in {max_iter} iterations")
    mll = _minus_log_likelihood(inc.K, inc.h, D, E, stats.Sv, c, jacobian_term)
    return Posterior(c, cov, D, _D_std(D, inc.K, fix_D), n_iter, conv, inc.K, inc.h, mll,
                     model.coef_names(), fix_D)
