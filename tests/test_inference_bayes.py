"""Tests of srbfdp.inference.bayes (Eq. 13-16) on simulated SDEs with known coefficients.

Simulations are independent of the code under test: the OU process and the 2-D linear system
are sampled exactly (AR(1) with the analytic transition), the nonlinear ones by Euler-Maruyama
with fine sub-steps, vectorised over independent paths.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg as sla
from scipy.signal import lfilter

from srbfdp.errors import ConvergenceError, InputError
from srbfdp.numerics.sampling import block_average_variance_factor, decimate, uniform_step
from srbfdp.inference.models import block_model, linear_model, ou_model, polynomial_model, scalar_model, time_polynomial_model
from srbfdp.inference.bayes import increments, infer


# ------------------------------------------------------------------------------------------
# simulators
# ------------------------------------------------------------------------------------------
def simulate_ou(theta, D, h, n, seed=0):
    """Exact samples of dx = -theta x dt + sqrt(D) dW, started from the stationary law."""
    rng = np.random.default_rng(seed)
    a = np.exp(-theta * h)
    s = np.sqrt(D * (1.0 - a * a) / (2.0 * theta))
    e = s * rng.standard_normal(n)
    e[0] = np.sqrt(D / (2.0 * theta)) * rng.standard_normal()
    return lfilter([1.0], [1.0, -a], e)


def simulate_linear(A, D, h, n, n_paths, seed=0):
    """Exact samples of dx = A x dt + sqrt(D) dW (vector), n_paths paths from stationarity."""
    rng = np.random.default_rng(seed)
    L = A.shape[0]
    # Van Loan: transition Phi and noise covariance Q over one step
    F = np.block([[-A, D], [np.zeros((L, L)), A.T]]) * h
    E = sla.expm(F)
    Phi = E[L:, L:].T
    Q = Phi @ E[:L, L:]
    Q = 0.5 * (Q + Q.T)
    P = sla.solve_continuous_lyapunov(A, -D)            # stationary covariance
    cq, cp = np.linalg.cholesky(Q), np.linalg.cholesky(P)
    x = np.empty((n, n_paths, L))
    x[0] = rng.standard_normal((n_paths, L)) @ cp.T
    z = rng.standard_normal((n, n_paths, L)) @ cq.T
    for k in range(1, n):                               # loop over time, vectorised over paths
        x[k] = x[k - 1] @ Phi.T + z[k]
    return [x[:, j, :] for j in range(n_paths)]


def simulate_em(drift, D, x0, h, n, n_sub, n_paths, seed=0, t0=0.0):
    """Euler-Maruyama with n_sub sub-steps per sample step h, vectorised over paths (1-D)."""
    rng = np.random.default_rng(seed)
    dt = h / n_sub
    x = np.full(n_paths, float(x0))
    out = np.empty((n, n_paths))
    out[0] = x
    sq = np.sqrt(D * dt)
    t = t0
    for k in range(1, n):
        dw = rng.standard_normal((n_sub, n_paths)) * sq
        for j in range(n_sub):
            x = x + drift(x, t) * dt + dw[j]
            t += dt
        out[k] = x
    return [out[:, j] for j in range(n_paths)]


def within(post, truth, n_sigma=3.0, rtol=None):
    """Assert |c - c_true| < n_sigma * std (and, if given, a relative error bound)."""
    truth = np.asarray(truth, dtype=float)
    err = np.abs(post.mean - truth)
    assert np.all(err < n_sigma * post.std), (
        f"expected |c - c_true| < {n_sigma} sigma: c={post.mean}, truth={truth}, std={post.std}")
    if rtol is not None:
        rel = err / np.abs(truth)
        assert np.all(rel < rtol), f"expected relative error < {rtol}, got {rel}"


# ------------------------------------------------------------------------------------------
# recovery of known coefficients
# ------------------------------------------------------------------------------------------
def test_ou_recovers_theta_and_D():
    theta, D, h, n = 2.0, 0.5, 0.01, 200_000
    x = simulate_ou(theta, D, h, n, seed=1)
    post = infer(x, h, ou_model())
    assert post.converged and post.K == n - 1
    within(post, [theta], rtol=0.06)
    d, d_std = post.D[0, 0], post.D_std[0, 0]
    assert abs(d - D) < 3 * d_std + 0.01 * D, f"expected D = {D} +- {3 * d_std:.3g}, got {d:.5g}"
    # D's rough spread: sqrt(2/K) D
    assert d_std == pytest.approx(np.sqrt(2.0 / post.K) * d, rel=1e-12)
    # the posterior spread agrees with the asymptotic one, sqrt(2 theta / T)
    T = h * n
    assert post.std[0] == pytest.approx(np.sqrt(2.0 * theta / T), rel=0.1), (
        f"expected std ~ {np.sqrt(2 * theta / T):.4g}, got {post.std[0]:.4g}")


def test_time_array_input_equals_step_input():
    x = simulate_ou(1.0, 1.0, 0.01, 5000, seed=2)
    t = 3.0 + 0.01 * np.arange(x.size)
    a, b = infer(x, 0.01, ou_model()), infer(x, t, ou_model())
    np.testing.assert_allclose(a.mean, b.mean, rtol=1e-9, err_msg="time array vs step")
    np.testing.assert_allclose(a.D, b.D, rtol=1e-9)


def test_2d_linear_full_D():
    A = np.array([[-1.0, 0.5], [-2.0, -1.5]])
    D = np.array([[0.5, 0.2], [0.2, 0.3]])
    h = 0.01
    paths = simulate_linear(A, D, h, 2000, 100, seed=3)
    post = infer(paths, h, linear_model(2))
    assert post.converged
    within(post, A.ravel(), rtol=0.1)
    assert np.all(np.abs(post.D - D) < 4 * post.D_std + 0.01 * np.abs(D).max()), (
        f"expected D = {D.tolist()}, got {post.D.tolist()} +- {post.D_std.tolist()}")


def test_block_model_matches_linear_model():
    """The paper's block form I*phi_n with phi_n = x_n is A^T ravelled."""
    A = np.array([[-1.0, 0.5], [-2.0, -1.5]])
    D = np.array([[0.5, 0.2], [0.2, 0.3]])
    paths = simulate_linear(A, D, 0.01, 1000, 20, seed=4)
    blk = block_model(lambda x, t: x, lambda x, t: np.broadcast_to(np.eye(2), (x.shape[0], 2, 2)), 2)
    a, b = infer(paths, 0.01, linear_model(2)), infer(paths, 0.01, blk)
    np.testing.assert_allclose(b.mean, a.mean.reshape(2, 2).T.ravel(), rtol=1e-8, atol=1e-10,
                               err_msg="block model c[n*L+l] should equal A[l, n]")


def test_nonlinear_drift_needs_jacobian_term():
    """dx = (c1 x - c3 x^3) dt + sqrt(D) dW: v = (1, 3x^2) must be kept (Eq. 15)."""
    c1, c3, D, h = 1.0, 1.0, 0.5, 0.01
    paths = simulate_em(lambda x, t: c1 * x - c3 * x**3, D, 0.0, h, 5000, 10, 100, seed=5)
    model = polynomial_model((1, 3))
    post = infer(paths, h, model)
    within(post, [c1, -c3], rtol=0.05)
    assert post.D[0, 0] == pytest.approx(D, rel=0.02)
    biased = infer(paths, h, model, jacobian_term=False)
    z = np.abs(biased.mean - [c1, -c3]) / post.std
    assert np.all(z > 10), f"expected a bias > 10 sigma without the v/2 term, got {z}"


def test_pressure_like_time_polynomial():
    """docs/model.md Eq. 20 shape: dp/dt = -K p (s_t + sum a_m tau^m) + k2 p^n + sqrt(D) xi."""
    Kg, s_t, k2, n_exp = 100.0, 1.0, 100.0, 0.35
    a_true = np.array([0.3, 0.2])
    t_scale, D, h = 3.0, 0.013, 1e-3

    def s_h(t):
        tau = t / t_scale
        return a_true[0] * tau + a_true[1] * tau**2

    def drift(p, t):
        return -Kg * p * (s_t + s_h(t)) + k2 * p**n_exp

    paths = simulate_em(drift, D, 1.0, h, 3000, 10, 10, seed=6)
    known = lambda p, t: -Kg * p * s_t + k2 * p**n_exp  # noqa: E731
    model = time_polynomial_model(Kg, orders=(1, 2), t_scale=t_scale, known_drift=known)
    post = infer(paths, h, model)
    within(post, a_true, rtol=0.02)
    assert post.D[0, 0] == pytest.approx(D, rel=0.03), f"expected D = {D}, got {post.D[0, 0]}"
    # the Jacobian term v_m = -K tau^m shifts c by D (sum U U^T)^-1 sum v / 2 (1-D, Eq. 15);
    # here (small D T / p^2) that shift is below one sigma, but it has the predicted size
    biased = infer(paths, h, model, jacobian_term=False, D0=post.D, fix_D=True)
    inc = increments(paths, h, model)
    U, v = inc.U[:, 0, :], inc.v
    shift = post.D[0, 0] * np.linalg.solve(U.T @ U, v.sum(axis=0)) / 2
    np.testing.assert_allclose(biased.mean - post.mean, shift, rtol=1e-6,
                               err_msg="shift from dropping v/2")


def test_scalar_model_builder_equals_ou_model():
    x = simulate_ou(3.0, 0.2, 0.005, 20000, seed=7)
    m = scalar_model([lambda x, t: -x], [lambda x, t: -np.ones_like(x)], names=["theta"])
    a, b = infer(x, 0.005, ou_model()), infer(x, 0.005, m)
    np.testing.assert_allclose(a.mean, b.mean, rtol=1e-12)
    assert b.names == ("theta",)


# ------------------------------------------------------------------------------------------
# priors and least squares
# ------------------------------------------------------------------------------------------
def test_flat_prior_is_least_squares():
    """Without the v/2 term and with a flat prior Eq. 14-16 is ordinary least squares on xdot."""
    x = simulate_ou(2.0, 0.5, 0.01, 20000, seed=8)
    h = 0.01
    model = polynomial_model((0, 1, 2))
    post = infer(x, h, model, jacobian_term=False)
    xm = 0.5 * (x[1:] + x[:-1])
    xdot = np.diff(x) / h
    X = np.stack([np.ones_like(xm), xm, xm**2], axis=1)
    c_ls, *_ = np.linalg.lstsq(X, xdot, rcond=None)
    np.testing.assert_allclose(post.mean, c_ls, rtol=1e-7, atol=1e-9,
                               err_msg="flat prior should give least squares")
    res = xdot - X @ c_ls
    assert post.D[0, 0] == pytest.approx(h * np.mean(res**2), rel=1e-8)
    cov_ls = post.D[0, 0] / h * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(post.cov, cov_ls, rtol=1e-6)


def test_flat_prior_with_jacobian_is_corrected_least_squares():
    """With v: sum U U^T c = sum U r - (D/2) sum v (1-D, at the converged D)."""
    x = simulate_ou(2.0, 0.5, 0.01, 20000, seed=9)
    h = 0.01
    post = infer(x, h, ou_model())
    xm = 0.5 * (x[1:] + x[:-1])
    xdot = np.diff(x) / h
    D = post.D[0, 0]
    c = (np.sum(-xm * xdot) - 0.5 * D * np.sum(-np.ones_like(xm))) / np.sum(xm**2)
    assert post.mean[0] == pytest.approx(c, rel=1e-9)
    assert D == pytest.approx(h * np.mean((xdot + c * xm) ** 2), rel=1e-7)


def test_tight_prior_gives_prior():
    x = simulate_ou(2.0, 0.5, 0.01, 20000, seed=10)
    m0, s0 = np.array([5.0]), np.array([[1e-14]])
    post = infer(x, 0.01, ou_model(), prior_mean=m0, prior_cov=s0)
    assert post.mean[0] == pytest.approx(5.0, rel=1e-6), f"expected the prior 5, got {post.mean}"
    assert post.cov[0, 0] == pytest.approx(1e-14, rel=1e-3)


def test_gaussian_prior_is_conjugate_update():
    """With D known the posterior is the conjugate Gaussian update (computed here by hand)."""
    x = simulate_ou(2.0, 0.5, 0.01, 5000, seed=11)
    h, D = 0.01, 0.5
    m0, P0 = np.array([1.0, 1.5]), np.array([[0.04, 0.01], [0.01, 0.09]])
    model = polynomial_model((0, 1))
    post = infer(x, h, model, prior_mean=m0, prior_cov=P0, D0=[[D]], fix_D=True)
    xm = 0.5 * (x[1:] + x[:-1])
    xdot = np.diff(x) / h
    U = np.stack([np.ones_like(xm), xm], axis=1)
    v = np.stack([np.zeros_like(xm), np.ones_like(xm)], axis=1)
    Pi = np.linalg.inv(P0)
    A = Pi + h * U.T @ U / D
    w = Pi @ m0 + h * (U.T @ xdot / D - 0.5 * v.sum(axis=0))
    np.testing.assert_allclose(post.mean, np.linalg.solve(A, w), rtol=1e-10)
    np.testing.assert_allclose(post.cov, np.linalg.inv(A), rtol=1e-10)
    assert post.D_fixed and np.all(post.D_std == 0) and post.D[0, 0] == D


def test_fix_D_at_converged_value_reproduces_mean():
    x = simulate_ou(2.0, 0.5, 0.01, 20000, seed=12)
    free = infer(x, 0.01, ou_model())
    fixed = infer(x, 0.01, ou_model(), D0=free.D, fix_D=True)
    np.testing.assert_allclose(fixed.mean, free.mean, rtol=1e-7)
    assert fixed.n_iter == 1


def test_minus_log_likelihood_matches_direct_sum():
    """-ln l = K/2 ln(2 pi h D) + (h/2) sum[(xdot - f)^2 / D + v c] (1-D, midpoint rule)."""
    x = simulate_ou(2.0, 0.5, 0.01, 5000, seed=13)
    h = 0.01
    post = infer(x, h, ou_model())
    xm = 0.5 * (x[1:] + x[:-1])
    xdot = np.diff(x) / h
    th, D = post.mean[0], post.D[0, 0]
    direct = (0.5 * xm.size * np.log(2 * np.pi * h * D)
              + 0.5 * h * np.sum((xdot + th * xm) ** 2 / D - th))
    assert post.minus_log_likelihood == pytest.approx(direct, rel=1e-9)


# ------------------------------------------------------------------------------------------
# sensor noise and decimation
# ------------------------------------------------------------------------------------------
def test_block_average_variance_factor_random_walk():
    """Monte Carlo of block means of a random walk: var(diff)/(n h) = D (2n^2+1)/(3n^2)."""
    rng = np.random.default_rng(14)
    n, h, D = 10, 1e-3, 2.0
    w = np.cumsum(np.sqrt(D * h) * rng.standard_normal(2_000_000))
    t = h * np.arange(w.size)
    tb, wb = decimate(t, w, n)
    np.testing.assert_allclose(wb[:3], w[:3 * n].reshape(3, n).mean(axis=1), rtol=1e-12)
    assert uniform_step(tb, rtol=1e-3, require=True)[0] == pytest.approx(n * h, rel=1e-9)
    est = np.var(np.diff(wb)) / (n * h) / D
    assert est == pytest.approx(block_average_variance_factor(n), rel=0.02), (
        f"expected {block_average_variance_factor(n):.4f}, got {est:.4f}")
    assert block_average_variance_factor(1) == 1.0
    assert block_average_variance_factor(10**6) == pytest.approx(2.0 / 3.0, rel=1e-9)


def test_sensor_noise_bias_falls_with_decimation():
    """D_est ~ D (2n^2+1)/(3n^2) + 2 sigma^2/(n^2 h) (docstring of decimate)."""
    theta, D, h, sigma = 1.0, 0.5, 1e-3, 0.01
    x = simulate_ou(theta, D, h, 1_000_000, seed=15)
    x = x + sigma * np.random.default_rng(16).standard_normal(x.size)
    t = h * np.arange(x.size)
    for n in (1, 4, 16):
        tb, xb = decimate(t, x, n)
        post = infer(xb, tb, ou_model())
        expected = D * block_average_variance_factor(n) + 2 * sigma**2 / (n * n * h)
        assert post.D[0, 0] == pytest.approx(expected, rel=0.05), (
            f"n={n}: expected D_est {expected:.4g}, got {post.D[0, 0]:.4g}")
    # with the correction factor, n = 16 gives D back within a few per cent
    tb, xb = decimate(t, x, 16)
    post = infer(xb, tb, ou_model(), increment_variance_factor=block_average_variance_factor(16))
    assert post.D[0, 0] == pytest.approx(D + 2 * sigma**2 / (256 * h) / (2 / 3), rel=0.05)


# ------------------------------------------------------------------------------------------
# input errors
# ------------------------------------------------------------------------------------------
def test_errors():
    x = simulate_ou(1.0, 1.0, 0.01, 1000, seed=17)
    t = 0.01 * np.arange(x.size)
    t[500] += 0.005
    with pytest.raises(InputError):
        infer(x, t, ou_model())
    with pytest.raises(InputError):
        infer(np.c_[x, x], 0.01, ou_model())            # dimension mismatch
    with pytest.raises(InputError):
        infer(x, 0.01, ou_model(), fix_D=True)          # fix_D without D0
    with pytest.raises(InputError):
        infer(np.r_[x[:10], np.nan, x[11:]], 0.01, ou_model())
    with pytest.raises(ConvergenceError):
        # two identical basis functions: not identified
        infer(x, 0.01, scalar_model([lambda x, t: x, lambda x, t: x],
                                    [lambda x, t: np.ones_like(x)] * 2))
    with pytest.raises(ConvergenceError):
        infer(x, 0.01, ou_model(), D0=[[0.0]], fix_D=True)   # singular D


def test_increments_shapes():
    inc = increments(simulate_ou(1.0, 1.0, 0.01, 100, seed=18), 0.01, polynomial_model((0, 1, 2)))
    assert inc.U.shape == (99, 1, 3) and inc.v.shape == (99, 3) and inc.r.shape == (99, 1)
