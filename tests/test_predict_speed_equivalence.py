"""The fast paths of ``predict`` (issue 16) give the answers of the straightforward code.

Each check compares a sped-up piece with the plain reference it replaces: the log posterior of
the physical fits (:class:`LogPosterior` against :func:`log_posterior`, the composition of
``hole_area_on_data``, ``batch_log_likelihood`` and the prior), the remembered optimiser runs
(a refit on a shared posterior against a fresh one), the forward pass's steps (free volume,
quasi-steady pressure, size factor, groups of one model stepped together). No timing here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from srbfdp.commands.common import load_motor
from srbfdp.inference.pressure_sde import pressure_terms
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.prognose import forecast as fc
from srbfdp.prognose import growth
from srbfdp.prognose.fit_data import decimation_factor, prepare
from srbfdp.prognose.physical_fit import (LogPosterior, fit_physical, log_posterior, maximize_physical,
                                          physical_prior)
from srbfdp.prognose.predict import predict_firing
from srbfdp.results import Firing

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"


@pytest.fixture(scope="module")
def motor():
    return load_motor(DESIGN)


@pytest.fixture(scope="module")
def firing(motor):
    sim = simulate(motor, rate=1000.0, fault=FaultSpec(motor.site("port_closure"), onset=3.0, initial_radius=1e-3,
                                                        delay=0.5, erosion_rate=2.0e-3))
    rng = np.random.default_rng(10)
    p = sim.pressure + 0.002 * float(np.max(sim.pressure)) * rng.standard_normal(sim.time.size)
    return Firing(time=sim.time, pressure=p, source="sim-10")


@pytest.fixture(scope="module")
def data(motor, firing):
    sel = firing.time <= 5.0
    t, p = firing.time[sel], firing.pressure[sel]
    terms = pressure_terms(t, p, motor, ignition=float(t[np.argmax(p > 2 * motor.ambient_pressure)]),
                           burn_rate_scale=1.0, flow_scale=1.0, baseline=motor.baseline)
    return prepare(t, p, terms, 2.0, 5.0, decimation_factor(motor, float(t[1] - t[0])))


def _models(motor):
    return growth.physical_models_for(motor)


def test_log_posterior_matches_reference(motor, data):
    """Every law and site, prior draws plus points outside the window, overflowing speeds and
    exponents, a NaN: the same values (to rounding) and the same non-finite entries."""
    rng = np.random.default_rng(3)
    for m in _models(motor):
        prior = physical_prior(motor, m, (data.start, data.end), 5.0e6)
        th = prior.sample(700, rng)  # more than one chunk of LogPosterior.CHUNK
        odd = np.tile(th[:1], (5, 1))
        odd[0, 0] = data.start - 0.5  # before the window: the prior's wall
        odd[1, 3] = 800.0  # exp overflows: infinite speed
        odd[2, 0] = np.nan
        odd[3, 1] = 50.0  # erosion starts long after the window
        if m.fixed_M is None:
            odd[4, 4] = 900.0  # (p/p_ref)^M overflows
        th = np.vstack([th, odd])
        ref = log_posterior(m, data, prior, th)
        new = LogPosterior(m, data, prior)(th)
        fin = np.isfinite(ref)
        assert np.array_equal(fin, np.isfinite(new)), m.label
        np.testing.assert_allclose(new[fin], ref[fin], rtol=1e-12, atol=1e-9, err_msg=m.label)
        # a batch gives what its rows give one by one
        one = np.array([LogPosterior(m, data, prior)(row)[0] for row in th[:20]])
        np.testing.assert_allclose(new[:20], one, rtol=1e-13, atol=1e-9)


def test_shared_posterior_refit_is_the_fresh_fit(motor, data):
    """A refit on a LogPosterior that remembers earlier optimiser runs (the sister-start refit of
    predict) returns exactly what a fit from scratch returns."""
    m = _models(motor)[0]
    prior = physical_prior(motor, m, (data.start, data.end), 5.0e6)
    shared = LogPosterior(m, data, prior)
    first = fit_physical(data, m, prior, importance=200, n_starts=2, f=shared)
    x_probe, lp_probe, _ = maximize_physical(data, m, prior, extra_starts=[first.map], use_grid=False, f=shared)
    again = fit_physical(data, m, prior, importance=200, n_starts=2, f=shared, extra_starts=[first.map])
    fresh = fit_physical(data, m, prior, importance=200, n_starts=2, extra_starts=[first.map])
    assert shared.minimized and shared.grid_starts
    np.testing.assert_array_equal(again.map, fresh.map)
    np.testing.assert_array_equal(again.cov, fresh.cov)
    assert again.log_evidence == fresh.log_evidence
    # the MAP-only path started at the fit's maximum stays there (to the optimiser's tolerance,
    # far inside the posterior's widths of ~1e-2)
    assert lp_probe == pytest.approx(first.log_likelihood + first.log_prior, abs=1e-6)
    np.testing.assert_allclose(x_probe, first.map, atol=1e-5)


def test_free_volume_and_quasi_steady_pressure(motor):
    k = fc._Constants(motor)
    R = np.concatenate([np.linspace(-1e-3, motor.grain.web_thickness * 1.1, 997), motor.grain.web])
    np.testing.assert_array_equal(k.free_volume(R), motor.grain.free_volume(R))
    # the quasi-steady pressure against the plain Newton iteration on ln p (forecast docstring)
    pr = motor.propellant
    rng = np.random.default_rng(1)
    sb = np.interp(rng.uniform(0, motor.grain.web_thickness, 500), motor.grain.web, motor.grain.area)
    sb[:5] = 0.0  # burned out
    s_et = motor.nozzle.throat_area * rng.uniform(0.9, 2.0, 500)
    guess = rng.uniform(1e6, 8e6, 500)
    rgt0 = k.rho_rgt0 / pr.density
    x = np.log(np.maximum(guess, motor.ambient_pressure))
    sb_ = np.where(sb > 0, sb, 1.0)
    for _ in range(8):
        p = np.exp(x)
        rb = 0.97 * pr.burn_rate.rate(p)
        gap = pr.density * rgt0 - p
        F = math.log(k.c1) + np.log(s_et) + x - np.log(sb_) - np.log(gap) - np.log(rb)
        x = x - F / (1.0 + p / gap - pr.burn_rate.exponent(p))
    ref = np.where(sb > 0, np.maximum(np.exp(x), motor.ambient_pressure), motor.ambient_pressure)
    np.testing.assert_allclose(fc._qs_pressure(motor, sb, s_et, guess, 0.97, n_iter=8), ref, rtol=1e-12)
    np.testing.assert_allclose(fc._qs_pressure(motor, sb, s_et, guess, 0.97, n_iter=8, const=k), ref, rtol=1e-12)


def test_size_factor_masked_exact_part(motor):
    for m in _models(motor):
        r_grid, g = m._g_table
        R = np.concatenate([[0.0, 1e-12, 0.5 * r_grid[1], r_grid[1]], np.linspace(0, m.r_max, 301)])
        ref = np.where(R < r_grid[1], m._size_factor_exact(np.maximum(R, 1e-9)), np.interp(R, r_grid, g)) \
            if m.k != 0.0 else np.ones(R.shape)
        np.testing.assert_array_equal(m.size_factor(R), ref)
        assert float(m.size_factor(0.5 * r_grid[1])) == pytest.approx(float(ref[2]), rel=1e-15)


def test_forecast_groups_of_one_model_stepped_together(motor, firing, monkeypatch):
    """An average with several laws and their alternatives' groups: stepping the groups that share
    a model together gives the forecast of stepping every group on its own."""
    captured = []
    real = fc.forecast_mixture

    def spy(*a, **k):
        captured.append((a, k))
        return real(*a, **k)

    import srbfdp.prognose.predict as pred

    monkeypatch.setattr(pred, "forecast_mixture", spy)
    predict_firing(firing, motor, 4.0, to=6.0, model="auto", samples=300, seed=2)
    monkeypatch.undo()
    a, k = captured[-1]
    labels = [g.label for g in a[3]]
    assert len(labels) > len(set(labels)) or len(labels) >= 2

    def run(merge):
        kk = dict(k, rng=np.random.default_rng(7))
        if not merge:
            with monkeypatch.context() as mp:
                mp.setattr(fc, "_merged", lambda states: states)
                return fc.forecast_mixture(*a, **kk)
        return fc.forecast_mixture(*a, **kk)

    fast, plain = run(True), run(False)
    for name in ("hole_area", "pressure", "thrust", "hole_area_at_to", "pressure_at_to"):
        np.testing.assert_allclose(getattr(fast, name), getattr(plain, name), rtol=1e-12, atol=1e-15, err_msg=name)
    np.testing.assert_array_equal(fast.burnout_s, plain.burnout_s)
    assert fast.extra.keys() == plain.extra.keys()
    for lab in fast.extra:
        for q in fast.extra[lab]:
            assert fast.extra[lab][q] == pytest.approx(plain.extra[lab][q], rel=1e-12, abs=1e-15)


def test_radius_at_the_cut_off_only(motor, data):
    """The forward pass's start: R_h at the last time alone is the last column of the history."""
    rng = np.random.default_rng(4)
    for m in _models(motor):
        prior = physical_prior(motor, m, (data.start, data.end), 5.0e6)
        th = prior.sample(300, rng)
        np.testing.assert_array_equal(m.radius(data.t, data.p, th, last_only=True), m.radius(data.t, data.p, th)[:, -1])
        assert float(m.radius(data.t, data.p, th[0], last_only=True)) == float(m.radius(data.t, data.p, th[0])[-1])
