"""Tests of srbfdp.inference.sequential: windowed inference and change detection.

The test system is a forced relaxation, dx/dt = -c x + g + sqrt(D) xi, with g known (the shape
of a chamber pressure relaxing towards its equilibrium), sampled exactly (AR(1) per segment of
constant c, with scipy.signal.lfilter carrying the state across segments).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps
from scipy.signal import lfilter

from srbfdp.errors import InputError
from srbfdp.inference.sequential import DEFAULT_FALSE_ALARM, detect_changes, diffusion_covariance, infer_windows
from srbfdp.inference.bayes import infer
from srbfdp.inference.models import scalar_model

G, D, H = 100.0, 0.05, 1e-3


def relax_model():
    return scalar_model([lambda x, t: -x], [lambda x, t: -np.ones_like(x)], names=["c"],
                        known_drift=lambda x, t: np.full_like(x, G))


def simulate(c_of_segment, t_change, duration, seed):
    """Exact samples with c switching at t_change (piecewise constant), x0 at equilibrium."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / H)) + 1
    t = H * np.arange(n)
    x = np.empty(n)
    edges = [0] + [int(np.searchsorted(t, tc)) for tc in t_change] + [n]
    prev = G / c_of_segment[0]
    for (i0, i1), c in zip(zip(edges[:-1], edges[1:]), c_of_segment):
        a = np.exp(-c * H)
        mu = G / c
        s = np.sqrt(D * (1 - a * a) / (2 * c))
        e = s * rng.standard_normal(i1 - i0)
        # y_k = a y_{k-1} + e_k with y = x - mu, y_{-1} = previous sample - mu
        y, _ = lfilter([1.0], [1.0, -a], e, zi=[a * (prev - mu)])
        x[i0:i1] = y + mu
        prev = x[i1 - 1]
    return t, x


def test_step_change_followed_and_detected():
    t_ch = 6.05
    t, x = simulate([100.0, 120.0], [t_ch], 12.0, seed=1)
    res = infer_windows(t, x, relax_model(), 0.1, inflation=0.02)
    assert res.n_windows == 120 and np.all(res.K == 100) and np.all(res.converged)
    before = res.t_end < t_ch - 0.3
    after = res.t_start > t_ch + 1.0
    err_b = np.abs(res.mean[before, 0] - 100.0) / res.std[before, 0]
    err_a = np.abs(res.mean[after, 0] - 120.0) / res.std[after, 0]
    assert np.median(err_b) < 2 and np.median(err_a) < 2, (
        f"expected the track on 100 then 120 within ~2 sigma, median z {np.median(err_b):.2f}, "
        f"{np.median(err_a):.2f}")
    assert np.all(np.abs(res.mean[after, 0] - 120) < 0.05 * 120)
    changes = detect_changes(res)
    assert len(changes) == 1, f"expected one change, got {changes}"
    assert abs(changes[0] - t_ch) <= res.window + 1e-9, (
        f"expected the change within one window ({res.window} s) of {t_ch}, got {changes[0]}")


def test_reset_on_change_jumps_to_new_value():
    t_ch = 6.05
    t, x = simulate([100.0, 120.0], [t_ch], 12.0, seed=2)
    res = infer_windows(t, x, relax_model(), 0.1, inflation=1e-4, reset_on_change=True)
    assert np.any(res.reset)
    i = int(np.flatnonzero(res.t_start > t_ch + 0.15)[0])    # second window after the change
    assert abs(res.mean[i, 0] - 120.0) < 4 * res.std[i, 0], (
        f"expected ~120 right after the change, got {res.mean[i, 0]:.2f} +- {res.std[i, 0]:.2f}")


def test_no_false_alarm_without_change():
    t, x = simulate([100.0], [], 20.0, seed=3)
    res = infer_windows(t, x, relax_model(), 0.1, inflation=0.02)
    assert res.n_windows == 200
    assert detect_changes(res) == [], f"expected no change, got {detect_changes(res)}"
    # without inflation the prior is exactly the posterior of the earlier data, so q is
    # chi-square(1) under no change: median chi2.ppf(0.5, 1) = 0.455
    res0 = infer_windows(t, x, relax_model(), 0.1)
    assert detect_changes(res0) == []
    med = np.median(res0.statistic[1:])
    assert 0.3 < med < 0.65, f"expected median q ~ 0.455, got {med:.3f}"
    # with inflation the test is conservative (prior variance larger than the real spread)
    assert np.median(res.statistic[1:]) < med


def test_first_window_equals_infer_on_its_data():
    t, x = simulate([100.0], [], 1.0, seed=4)
    res = infer_windows(t, x, relax_model(), 0.1)
    direct = infer(x[:101], t[:101], relax_model())
    assert res.mean[0, 0] == pytest.approx(direct.mean[0], rel=1e-9)
    assert res.cov[0, 0, 0] == pytest.approx(direct.cov[0, 0], rel=1e-8)
    assert res.D[0, 0, 0] == pytest.approx(direct.D[0, 0], rel=1e-8)
    assert res.t_start[0] == pytest.approx(0.0, abs=1e-12)
    assert res.t_end[0] == pytest.approx(0.1, abs=1e-12)
    assert res.dof[0] == 0 and res.statistic[0] == 0


def test_innovation_is_mahalanobis_of_data_estimate():
    """q_k = (c_data - m_prior)^2 / (var_data + var_prior) for one well-determined coefficient."""
    t, x = simulate([100.0, 110.0], [0.25], 0.4, seed=5)
    res = infer_windows(t, x, relax_model(), 0.1, inflation=0.01)
    k = 2
    sl = slice(k * 100, k * 100 + 101)
    data = infer(x[sl], t[sl], relax_model(), D0=res.D[k], fix_D=True)
    prior_var = res.cov[k - 1, 0, 0] + (0.01 * res.mean[k - 1, 0]) ** 2
    q = (data.mean[0] - res.mean[k - 1, 0]) ** 2 / (data.cov[0, 0] + prior_var)
    assert res.statistic[k] == pytest.approx(q, rel=1e-6)
    assert res.prior_mean[k, 0] == pytest.approx(res.mean[k - 1, 0], rel=1e-12)


def test_posterior_is_next_prior_without_inflation():
    """With no inflation, sequential windows give the posterior of all the data at once."""
    t, x = simulate([100.0], [], 1.0, seed=6)
    res = infer_windows(t, x, relax_model(), 0.1, D0=[[D]], fix_D=True)
    full = infer(x, t, relax_model(), D0=[[D]], fix_D=True)
    assert res.mean[-1, 0] == pytest.approx(full.mean[0], rel=1e-9)
    assert res.cov[-1, 0, 0] == pytest.approx(full.cov[0, 0], rel=1e-6)


def test_detect_changes_merges_runs_and_threshold():
    t, x = simulate([100.0], [], 1.0, seed=7)
    res = infer_windows(t, x, relax_model(), 0.1)
    fake = res.__class__(**{**res.__dict__,
                            "statistic": np.array([0, 1, 50, 60, 1, 1, 70, 1, 1, 1.0])})
    assert detect_changes(fake) == pytest.approx([res.t_start[2], res.t_start[6]])
    assert detect_changes(fake, threshold=55.0) == pytest.approx([res.t_start[3], res.t_start[6]])
    assert sps.chi2.isf(DEFAULT_FALSE_ALARM, 1) == pytest.approx(15.137, rel=1e-3)


def test_diffusion_covariance_forms_and_errors():
    m = np.array([2.0, -4.0])
    np.testing.assert_allclose(diffusion_covariance(0.1, m, 2), np.diag([0.04, 0.16]))
    np.testing.assert_allclose(diffusion_covariance([1.0, 2.0], m, 2), np.diag([1.0, 2.0]))
    np.testing.assert_allclose(diffusion_covariance(None, m, 2), np.zeros((2, 2)))
    with pytest.raises(InputError):
        diffusion_covariance(np.ones(3), m, 2)
    t, x = simulate([100.0], [], 0.05, seed=8)
    with pytest.raises(InputError):
        infer_windows(t, x, relax_model(), 0.1)          # shorter than one window
