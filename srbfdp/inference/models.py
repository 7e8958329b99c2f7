"""Drift models linear in their coefficients, for :func:`srbfdp.inference.bayes.infer` (paper Sec. 4).

:class:`LinearDriftModel` describes ``f(x, t) = U(x, t) c + f0(x, t)`` by its basis ``U``, the
Jacobian term ``v = div U`` of the midpoint rule (Eq. 12, 15) and an optional known drift;
the builders below make the common ones: a scalar sum of basis functions, the paper's block
form, Ornstein-Uhlenbeck, a linear system, a polynomial in x and the multiplicative time
polynomial of docs/model.md Eq. 20 with Eq. 22.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from srbfdp.errors import InputError

__all__ = [
    "LinearDriftModel",
    "scalar_model",
    "block_model",
    "ou_model",
    "linear_model",
    "polynomial_model",
    "time_polynomial_model",
]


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
    """Multiplicative time polynomial, the shape of docs/model.md Eq. 20 with Eq. 22.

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
