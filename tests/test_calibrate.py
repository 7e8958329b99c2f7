"""srbfdp calibrate: posterior of the identifiable nominal parameters (Eq. 20 linear in c*, a c*^2, a)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from srbfdp.inference.calibrate import (
    calibrate_firings,
    design_level_sigma,
    eq20_parameter_model,
)
from srbfdp.inference.pressure_sde import pressure_terms
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import chamber_time_constant, simulate
from srbfdp.physics.burn import quasi_steady_pressure

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
REAL = Path(__file__).resolve().parents[1].parent / "shared" / "realdata"
A_OFF, C_OFF = 0.98, 1.015  # design a_ref off by -2 %, c* by +1.5 %
PROCESS_NOISE = 0.01


@pytest.fixture(scope="module")
def motor():
    return load_design(CONFIG)


@pytest.fixture(scope="module")
def off_design(motor):
    pr = motor.propellant
    return motor.with_changes(propellant=dataclasses.replace(pr, cstar=pr.cstar * C_OFF,
                                                             burn_rate=pr.burn_rate.scaled(A_OFF)))


@pytest.fixture(scope="module")
def nominal(motor):
    sim = simulate(motor, rate=1000.0, process_noise=PROCESS_NOISE, seed=3)
    rng = np.random.default_rng(13)
    p = sim.pressure + 0.002 * float(sim.pressure.max()) * rng.standard_normal(sim.time.size)
    return sim, p


def test_eq20_algebra_matches_pressure_terms(motor):
    """With u = 1 the linear form reproduces -G p s_t + B(t, p) of pressure_sde (sqrt(R_g T0) = c* Gamma)."""
    sim = simulate(motor, rate=1000.0)
    t, p = sim.time, sim.pressure
    terms = pressure_terms(t, p, motor, ignition=0.0)
    model = eq20_parameter_model(terms, motor, t, p, rate_scale=1.0, burnout=1e9, p_burnout=1.0)
    tm = 0.5 * (t[1:] + t[:-1])[: sim.time.size // 2]
    pm = 0.5 * (p[1:] + p[:-1])[: sim.time.size // 2]
    U = model.basis(pm[:, None], tm)[:, 0, :]
    f_lin = U @ np.ones(5)
    f_ref = -terms.at("gain", tm) * pm * terms.at("throat_area", tm) + terms.source(pm, tm)
    scale = np.max(np.abs(terms.source(pm, tm)))
    np.testing.assert_allclose(f_lin, f_ref, rtol=0, atol=1e-6 * scale,
                               err_msg="expected the (c*, a c*^2, a) form of Eq. 20 to equal pressure_sde's")


def test_recovers_a_cstar_with_covering_spread(nominal, off_design, motor):
    sim, p = nominal
    post = calibrate_firings([(sim.time, p, "sim")], off_design)
    truth = 1.0 / (A_OFF * C_OFF)  # (a c*)_true / (a c*)_design
    err = post.a_cstar_scale / truth - 1.0
    assert abs(err) < 0.005, f"expected a_ref*c* within 0.5 %, got {err:+.3%}"
    assert abs(err) <= 2.0 * post.a_cstar_rel_std, (
        f"expected the spread to cover the truth (2 sigma = {2 * post.a_cstar_rel_std:.3%}), error {err:+.3%}")
    # the separate parameters (burn time and tail-off): looser
    assert post.a_scale == pytest.approx(1 / A_OFF, rel=0.015), f"a/a_d: expected {1 / A_OFF:.4f}, got {post.a_scale:.4f}"
    assert post.cstar == pytest.approx(motor.propellant.cstar, rel=0.02), f"c*: expected {motor.propellant.cstar}, got {post.cstar:.1f}"
    # the level measures a c* (anti-correlating ln c* and ln a), but only up to the design's own
    # rho_p S_b / s_t, whose 5 % floor (a bias shared by all firings) loosens the product; the burn
    # time (a) and the tail-off (c*) do not depend on S_b, so they tighten it again, partly
    assert post.correlation < 0.0, f"expected ln c*, ln a anti-correlated, got {post.correlation:+.3f}"
    assert 0.5 * design_level_sigma(off_design) < post.a_cstar_rel_std < design_level_sigma(off_design)
    # the nozzle ablation law of the design is the truth: its speed scale should come out near 1
    assert post.ablation_scale == pytest.approx(1.0, abs=3 * post.ablation_scale_std + 0.02)


def test_noise_intensity(nominal, off_design, motor):
    sim, p = nominal
    post = calibrate_firings([(sim.time, p, "sim")], off_design)
    p_qs = float(np.max(quasi_steady_pressure(motor.grain.area, motor.nozzle.throat_area, motor.propellant.burn_rate,
                                              motor.propellant.density, motor.propellant.cstar)))
    D_true = (PROCESS_NOISE * p_qs) ** 2 / chamber_time_constant(motor)
    assert post.D[0] == pytest.approx(D_true, rel=0.25), f"expected D ~ {D_true:.3g}, got {post.D[0]:.3g}"


def test_quasi_steady_path_at_low_rate(motor, off_design):
    sim = simulate(motor, rate=40.0)
    post = calibrate_firings([(sim.time, sim.pressure, "qs")], off_design)
    assert post.firings[0].regime == "quasi-steady"
    err = post.a_cstar_scale * A_OFF * C_OFF - 1.0
    assert abs(err) < 0.005, f"expected a_ref*c* within 0.5 % from the level, got {err:+.3%}"
    assert post.firings[0].D is None and post.ablation_scale is None


def _openmotor(name):
    d = REAL / "openmotor_real" / name
    return sorted(d.glob("*.csv"))[0], sorted(d.glob("*.ric"))[0]


@pytest.mark.skipif(not REAL.is_dir(), reason="../shared/realdata not present")
def test_real_openmotor_firings(tmp_path):
    from srbfdp.commands.calibrate import run_calibrate

    runs = {}
    for name in ("o3100", "o3800", "n2950", "p9100"):
        csv, ric = _openmotor(name)
        out = tmp_path / f"{name}.yaml"
        run = run_calibrate([csv], motor_path=ric, out=out)
        post = run.posterior
        back = load_design(out)
        assert back.propellant.cstar == pytest.approx(post.cstar, rel=1e-9)
        assert back.uncertainty.cstar == pytest.approx(post.cstar_rel_std, rel=1e-9)
        assert back.uncertainty.a_ref == pytest.approx(post.a_rel_std, rel=1e-9)
        for v in (post.cstar_rel_std, post.a_rel_std, post.a_cstar_rel_std):
            assert 0 < v < 0.5 and np.isfinite(v), f"{name}: expected a finite spread, got {v}"
        runs[name] = post
    # o3100 and o3800: same grain and propellant, two throats -> consistent propellant parameters
    a, b = runs["o3100"], runs["o3800"]
    for what, x, y, sx, sy in (("a_ref", a.a_scale, b.a_scale, a.a_rel_std, b.a_rel_std),
                               ("a_ref*c*", a.a_cstar_scale, b.a_cstar_scale, a.a_cstar_rel_std, b.a_cstar_rel_std),
                               ("c*", a.cstar, b.cstar, a.cstar_rel_std, b.cstar_rel_std)):
        z = abs(np.log(x / y)) / np.hypot(sx, sy)
        assert z < 2.0, f"{what}: o3100 {x:.4g} vs o3800 {y:.4g} differ by {z:.1f} sigma"


HANARO_DESIGN = Path(__file__).resolve().parent / "data" / "hanaro_knsb.yaml"


@pytest.mark.skipif(not REAL.is_dir(), reason="../shared/realdata not present")
def test_real_hanaro_knsb(tmp_path):
    from srbfdp.commands.calibrate import run_calibrate
    from srbfdp.commands.common import ReaderOptions

    if not HANARO_DESIGN.is_file():
        pytest.skip("tests/data/hanaro_knsb.yaml not present")
    d = REAL / "hanaro_knsb"
    reader = ReaderOptions(pressure_unit="bar", thrust_path=str(d / "KNSB_250220_thrust.csv"))
    run = run_calibrate([d / "KNSB_250220_pressure.csv"], motor_path=HANARO_DESIGN, out=tmp_path / "k.yaml", reader=reader)
    post = run.posterior
    assert post.firings[0].regime == "quasi-steady", "100 Hz does not resolve this chamber (lambda h ~ 0.7)"
    for v in (post.cstar, post.a_scale, post.a_cstar_scale):
        assert np.isfinite(v) and v > 0
    assert 0 < post.a_cstar_rel_std < 0.5
    assert load_design(tmp_path / "k.yaml").propellant.cstar == pytest.approx(post.cstar, rel=1e-9)


@pytest.mark.parametrize("a_factor", [1.0, 1.05])
def test_spreads_cover_the_truth_on_ldpm_firings(motor, a_factor):
    """Issue 13: a firing of a known design (the exact one, and a_ref x1.05) with 0.2 % sensor
    noise: the 90 % intervals of a_ref*c* and of the ablation scale contain the truth (the
    white-noise posterior gave x0.9961 +- 0.01 % and 0.934 +- 0.006 here) and stay narrow."""
    pr = motor.propellant
    true_motor = motor.with_changes(propellant=dataclasses.replace(pr, burn_rate=pr.burn_rate.scaled(a_factor)))
    sim = simulate(true_motor, rate=1000.0)
    rng = np.random.default_rng(29)
    p = sim.pressure + 0.002 * float(sim.pressure.max()) * rng.standard_normal(sim.time.size)
    post = calibrate_firings([(sim.time, p, "sim")], motor)
    z90 = 1.645
    err = np.log(post.a_cstar_scale / a_factor)
    assert abs(err) <= z90 * post.a_cstar_rel_std, (
        f"a_ref*c*: x{post.a_cstar_scale:.4f} +- {post.a_cstar_rel_std:.3%}, truth x{a_factor}")
    assert post.a_cstar_rel_std < 0.05, f"a_ref*c* spread {post.a_cstar_rel_std:.2%} is not informative"
    assert abs(np.log(post.a_scale / a_factor)) <= z90 * post.a_rel_std
    assert abs(np.log(post.cstar / pr.cstar)) <= z90 * post.cstar_rel_std
    assert post.ablation_scale is not None
    assert abs(post.ablation_scale - 1.0) <= z90 * post.ablation_scale_std, (
        f"ablation scale {post.ablation_scale:.3f} +- {post.ablation_scale_std:.3f}, truth 1")
    assert post.ablation_scale_std < 0.5
    assert "sandwich" in post.summary()["spread_method"]
