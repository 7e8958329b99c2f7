"""Tests of ``predict`` (issue 8): growth laws, posterior, forward pass, scoring, acceptance.

Truth comes from the LDPM simulator (srbfdp.model.ldpm), an independent forward model (stiff
ODE with the heat-transfer laws), never from the prognosis code itself.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from srbfdp.diagnose.analysis import AnalyzeOptions, analyze_firing
from srbfdp.inference.pressure_sde import increment_log_likelihood, pressure_terms
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.commands.common import load_motor
from srbfdp.physics import hole as hole_geom
from srbfdp.prognose import growth, scoring
from srbfdp.prognose.fit_data import batch_log_likelihood, decimation_factor, prepare
from srbfdp.prognose.physical_fit import fit_physical, grid_posterior, hole_area_on_data, log_posterior, physical_prior
from srbfdp.prognose.forecast import forecast
from srbfdp.prognose.predict import start_state
from srbfdp.results import Calibration
from srbfdp.prognose.predict import predict_firing
from srbfdp.results import Firing

REPO = Path(__file__).resolve().parents[1]
DESIGN = REPO / "configs" / "subscale-demo.yaml"
NOISE = 0.002  # pressure noise, fraction of the peak (docs/cli.md, 'simulate': --pressure-noise)
HORIZON = 8.0

# (site, onset [s], growth options): constant speed where erosion_rate is given, else the
# heat-transfer law of the design's steel case (speed falls as the hole grows, follows p)
CASES = [
    ("port_closure", 3.0, dict(delay=0.5, erosion_rate=2.0e-3)),
    ("port_closure", 2.5, {}),
    ("side_wall", 2.5, dict(delay=0.4, erosion_rate=1.0e-3)),
    ("side_wall", 3.5, {}),
    ("port_closure", 3.5, dict(delay=0.3, erosion_rate=1.2e-3, erosion_exponent=0.5)),
]
GEOMETRY = {"port_closure": "disk_edge", "side_wall": "circular"}


@pytest.fixture(scope="module")
def motor():
    return load_motor(DESIGN)


def _noisy(sim, seed):
    rng = np.random.default_rng(seed)
    p = sim.pressure + NOISE * float(np.max(sim.pressure)) * rng.standard_normal(sim.time.size)
    return Firing(time=sim.time, pressure=p, source=f"sim-{seed}")


@pytest.fixture(scope="module")
def simulations(motor):
    out = []
    for i, (site, onset, kw) in enumerate(CASES):
        sim = simulate(motor, rate=1000.0, fault=FaultSpec(motor.site(site), onset=onset, initial_radius=1e-3, **kw))
        out.append((site, onset, kw, sim, _noisy(sim, 10 + i)))
    return out


@pytest.fixture(scope="module")
def predictions(motor, simulations):
    """The 10 predictions of the issue: 2.0 s and 2.5 s of data after the onset, to t = 8 s,
    with the site's physical model and, side by side, the paper's polynomial."""
    rows = []
    for site, onset, kw, sim, firing in simulations:
        truth = float(np.interp(HORIZON, sim.time, sim.hole_area))
        for dt in (2.0, 2.5):
            phys = predict_firing(firing, motor, onset + dt, to=HORIZON, model=GEOMETRY[site], samples=1000, seed=1,
                                  compare=False)
            poly = predict_firing(firing, motor, onset + dt, to=HORIZON, model="polynomial", samples=1000, seed=1,
                                  compare=False)
            rows.append({"case": f"{site} {kw or 'heat law'} at {onset + dt:g}", "truth": truth,
                         "phys": phys.forecast.at_to(), "poly": poly.forecast.at_to(),
                         "label": phys.chosen.label if phys.chosen is not None else phys.kind})
    return rows


# --------------------------------------------------------------------------------------------
# growth laws
# --------------------------------------------------------------------------------------------
def test_erosion_law_closed_form_against_ode(motor):
    """R_h(t) = R0 + v int (p/p_ref)^M dt after t_b + t_d, against solve_ivp of dR/dt = v (p/p_ref)^M."""
    site = motor.site("side_wall")
    mod = [m for m in growth.physical_models_for(motor) if m.site is site and m.law == "erosion"][0]
    t = np.linspace(0.0, 6.0, 3001)
    p = 6e6 * (1.0 - 0.05 * t)  # a falling pressure
    theta = np.array([1.0, np.log(0.5), np.log(1e-3), np.log(1.5e-3), 0.6])
    R = mod.radius(t, p, theta)

    def rhs(tt, y):
        pp = 6e6 * (1.0 - 0.05 * tt)
        return [1.5e-3 * (pp / mod.p_ref) ** 0.6]

    sol = solve_ivp(rhs, (1.5, 6.0), [1e-3], rtol=1e-10, atol=1e-14, dense_output=True)
    sel = t > 1.6
    np.testing.assert_allclose(R[sel], sol.sol(t[sel])[0], rtol=2e-6,
                               err_msg="closed-form radius differs from the ODE solution")
    assert np.all(R[t < 1.0] == 0.0), "hole must be closed before the breach time"
    np.testing.assert_allclose(R[(t >= 1.0) & (t <= 1.5)], 1e-3, rtol=1e-12, err_msg="radius must stay R0 during the delay")


def test_heat_law_closed_form_against_ode_disk_edge(motor):
    """Phi-table form of the heat law on the lens-shaped hole against solve_ivp of
    dR/dt = v (p/p_ref)^0.8 g(R) with g from the hydraulic diameter directly."""
    site = motor.site("port_closure")
    mod = [m for m in growth.physical_models_for(motor) if m.site is site and m.law == "heat"][0]
    t = np.linspace(0.0, 8.0, 4001)
    p = 5.5e6 * np.ones_like(t)
    theta = np.array([0.5, np.log(0.5), np.log(1e-3), np.log(2.5e-3)])
    R = mod.radius(t, p, theta)
    dref = float(hole_geom.hydraulic_diameter(site, mod.r_ref))

    def rhs(tt, y):
        g = ((float(hole_geom.hydraulic_diameter(site, y[0])) / dref) ** -0.2 + mod.beta) / (1 + mod.beta)
        return [2.5e-3 * (5.5e6 / mod.p_ref) ** 0.8 * g if y[0] < mod.r_max else 0.0]

    sol = solve_ivp(rhs, (1.0, 8.0), [1e-3], rtol=1e-9, atol=1e-13, dense_output=True, max_step=0.01)
    sel = t > 1.05
    np.testing.assert_allclose(R[sel], np.minimum(sol.sol(t[sel])[0], mod.r_max), rtol=2e-4,
                               err_msg="tabulated heat-law radius differs from the ODE solution")
    assert R.max() <= mod.r_max + 1e-15, f"radius exceeds the site limit: {R.max()} > {mod.r_max}"


def test_polynomial_basis_is_eq23_and_zero_before_onset():
    g = growth.PolynomialGrowth(t0=2.0, t_scale=0.5, throat_area0=1e-4, max_area=1e-3)
    assert g.orders == (0, 1, 2, 3, 4, 5), f"expected the six terms of Eq. 23, got {g.orders}"
    a = g.hole_area(np.array([1.0, 2.0, 2.5]), np.array([0.1, 0.2, 0, 0, 0, 0]))
    np.testing.assert_allclose(a, [0.0, 1e-5, 3e-5], rtol=1e-12, err_msg="s_h = s_t0 (a0 + a1 tau), 0 before t0")


# --------------------------------------------------------------------------------------------
# likelihood and posterior
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def fitted(motor, simulations):
    site, onset, kw, sim, firing = simulations[0]
    at = onset + 2.0
    sel = firing.time <= at
    cut = Firing(time=firing.time[sel], pressure=firing.pressure[sel])
    an = analyze_firing(cut, motor, AnalyzeOptions(web_calibration=False))
    terms = pressure_terms(cut.time, cut.pressure, motor, ignition=an.ignition_s, flow_scale=an.calibration.flow_scale)
    w0 = max(an.calibration.window_s[1], onset - 2.0)  # the simulated onset: this fixture is about the fit
    data = prepare(cut.time, cut.pressure, terms, w0, at, decimation_factor(motor, 1e-3))
    mod = [m for m in growth.physical_models_for(motor) if m.site.name == site and m.law == "erosion"][0]
    prior = physical_prior(motor, mod, (w0, at), 5.9e6)
    fit = fit_physical(data, mod, prior)
    return dict(cut=cut, terms=terms, data=data, mod=mod, prior=prior, fit=fit, sim=sim, at=at)


def test_batch_likelihood_equals_increment_log_likelihood(fitted, motor):
    cut, terms, mod = fitted["cut"], fitted["terms"], fitted["mod"]
    data = prepare(cut.time, cut.pressure, terms, fitted["data"].start, fitted["at"], 19, temperature_correction=False)
    theta = fitted["fit"].mean
    sh = hole_area_on_data(mod, data, theta[None, :])[0]
    ll, D = batch_log_likelihood(data, sh)
    ll2, D2 = increment_log_likelihood(data.t, data.p, terms, lambda tm: np.interp(tm, data.tm, sh))
    assert ll == pytest.approx(ll2, rel=1e-10), f"batch log L {ll} != increment_log_likelihood {ll2}"
    assert D == pytest.approx(D2, rel=1e-10), f"D {D} != {D2}"


def test_physical_posterior_recovers_simulated_law(fitted):
    """Constant-speed breach at 3.0 s, delay 0.5 s, R0 1 mm, v 2 mm/s: within 3 posterior sd."""
    fit = fitted["fit"]
    truth = np.array([3.0, np.log(0.5), np.log(1e-3), np.log(2e-3), 0.0])
    z = (fit.mean - truth) / fit.std
    assert np.all(np.abs(z[:4]) < 3.0), f"t_b, ln t_d, ln R0, ln v off by {z[:4]} sd (mean {fit.mean}, sd {fit.std})"
    assert abs(z[4]) < 3.0, f"M = {fit.mean[4]:.3f} +- {fit.std[4]:.3f}, truth 0"
    # the optimiser reached at least the posterior value of the truth
    lp_map = log_posterior(fitted["mod"], fitted["data"], fitted["prior"], fit.map[None, :])[0]
    lp_truth = log_posterior(fitted["mod"], fitted["data"], fitted["prior"], truth[None, :])[0]
    assert lp_map >= lp_truth - 1e-6, f"MAP log posterior {lp_map:.2f} below that of the truth {lp_truth:.2f}"


def test_laplace_and_importance_against_brute_force_grid(fitted):
    """The posterior of (ln v, M), the others held at the MAP: Laplace conditional (from the
    Hessian) and a brute-force grid agree in mean and sd."""
    fit, mod, data, prior = fitted["fit"], fitted["mod"], fitted["data"], fitted["prior"]
    x = fit.map
    A = np.linalg.inv(fit.laplace_cov)
    idx = [3, 4]
    C = np.linalg.inv(A[np.ix_(idx, idx)])  # conditional covariance given the others
    sd = np.sqrt(np.diag(C))
    axes = {3: x[3] + np.linspace(-6, 6, 121) * sd[0], 4: x[4] + np.linspace(-6, 6, 121) * sd[1]}
    pts, w = grid_posterior(mod, data, prior, x, axes)
    for k, i in enumerate(idx):
        m = float(w @ pts[:, i])
        s = float(np.sqrt(w @ (pts[:, i] - m) ** 2))
        assert abs(m - x[i]) < 0.2 * sd[k], f"param {i}: grid mean {m:.4f} vs Laplace {x[i]:.4f} (sd {sd[k]:.4f})"
        assert s == pytest.approx(sd[k], rel=0.15), f"param {i}: grid sd {s:.4f} vs Laplace {sd[k]:.4f}"
    # importance sampling: effective sample size is reported and healthy
    assert fit.method.get("ess", 0) > 200, f"importance sampling ESS {fit.method.get('ess')}"


# --------------------------------------------------------------------------------------------
# forward pass
# --------------------------------------------------------------------------------------------
def test_forward_pass_with_true_parameters_reproduces_simulator(motor, simulations):
    site, onset, kw, sim, _ = simulations[0]
    mod = [m for m in growth.physical_models_for(motor) if m.site.name == site and m.law == "erosion"][0]
    at = 5.0
    sel = sim.time <= at
    cut = Firing(time=sim.time[sel], pressure=sim.pressure[sel])
    start = start_state(cut, motor, 0.0, Calibration(), 1)
    th = np.tile([onset, np.log(kw["delay"]), np.log(1e-3), np.log(kw["erosion_rate"]), 0.0], (8, 1))
    fc = forecast(motor, start, HORIZON, "physical", mod, th, data_t=cut.time, data_p=cut.pressure)
    i = np.searchsorted(sim.time, HORIZON)
    assert fc.hole_area[1, -1] == pytest.approx(sim.hole_area[i], rel=1e-6), \
        f"hole area at 8 s {fc.hole_area[1, -1]:.6e} vs simulator {sim.hole_area[i]:.6e}"
    assert fc.pressure[1, -1] == pytest.approx(sim.pressure[i], rel=1e-3), \
        f"pressure at 8 s {fc.pressure[1, -1]:.6e} vs simulator {sim.pressure[i]:.6e}"


def test_forecast_caps_at_site_limit_and_stops_at_burnout(motor):
    site = motor.site("port_closure")
    mod = [m for m in growth.physical_models_for(motor) if m.site is site and m.law == "erosion"][0]
    sim = simulate(motor, rate=500.0)
    sel = sim.time <= 4.0
    cut = Firing(time=sim.time[sel], pressure=sim.pressure[sel])
    start = start_state(cut, motor, 0.0, Calibration(), 1)
    th = np.tile([3.0, np.log(0.1), np.log(1e-3), np.log(2e-2), 0.0], (50, 1))  # very fast growth
    fc = forecast(motor, start, 20.0, "physical", mod, th, data_t=cut.time, data_p=cut.pressure)
    assert np.max(fc.hole_area) <= site.max_area * (1 + 1e-12), \
        f"hole area {np.max(fc.hole_area):.4e} exceeds the disk area {site.max_area:.4e}"
    assert fc.stopped_at_burnout and fc.time[-1] < 20.0, "forecast must stop when every sample burned out"
    assert np.all(np.isfinite(fc.burnout_s)), "every sample must report its burnout"


# --------------------------------------------------------------------------------------------
# acceptance (issue 8, 'Must show')
# --------------------------------------------------------------------------------------------
def test_acceptance_ten_predictions_physical_model(predictions):
    errs = np.array([(r["phys"]["p50"] - r["truth"]) / r["truth"] for r in predictions])
    cover = [r["phys"]["p05"] <= r["truth"] <= r["phys"]["p95"] for r in predictions]
    width = np.median([(r["phys"]["p95"] - r["phys"]["p05"]) / r["phys"]["p50"] for r in predictions])
    table = "\n".join(f"{r['case']}: truth {r['truth'] * 1e6:.1f} mm2, physical p50 {r['phys']['p50'] * 1e6:.1f} "
                      f"[{r['phys']['p05'] * 1e6:.1f}, {r['phys']['p95'] * 1e6:.1f}] ({r['label']}), polynomial p50 "
                      f"{r['poly']['p50'] * 1e6:.1f}" for r in predictions)
    assert np.all(np.abs(errs) < 0.10), f"median within 10 % of the truth expected, got {np.round(errs, 3)}\n{table}"
    assert sum(cover) >= 7, f"truth inside the 5-95 % band in >= 7 of 10 expected, got {sum(cover)}\n{table}"
    assert width < 0.5, f"median band width under half the prediction expected, got {width:.3f}\n{table}"


def test_polynomial_side_by_side_is_finite_and_capped(predictions, motor):
    cap = max(s.max_area for s in motor.fault_sites)
    for r in predictions:
        q = r["poly"]
        assert 0.0 <= q["p05"] <= q["p50"] <= q["p95"] <= cap * (1 + 1e-12), f"{r['case']}: polynomial quantiles {q}"


def test_nominal_firing_predicts_no_hole(motor):
    sim = simulate(motor, rate=1000.0)
    firing = _noisy(sim, 3)
    s_t0 = motor.nozzle.throat_area
    pred = predict_firing(firing, motor, 5.0, to=HORIZON, samples=500)
    q = pred.forecast.at_to()
    assert q["p95"] < 0.02 * s_t0, f"nominal: hole area at the horizon {q['p95']:.3e} >= 2 % of s_t0"
    assert pred.kind == "nominal" and any("no breach" in n for n in pred.notes), f"notes: {pred.notes}"
    i = np.searchsorted(sim.time, HORIZON)
    assert pred.forecast.pressure[1, -1] == pytest.approx(sim.pressure[i], rel=0.01), \
        f"nominal pressure at 8 s {pred.forecast.pressure[1, -1]:.4e} vs simulated {sim.pressure[i]:.4e}"


def test_cut_before_onset_says_so(motor, simulations):
    site, onset, kw, sim, firing = simulations[0]
    pred = predict_firing(firing, motor, onset - 0.5, horizon=2.0, samples=200)
    assert pred.kind == "nominal", f"expected the nominal course, got {pred.kind}"
    assert any("no breach found" in n for n in pred.notes), f"notes: {pred.notes}"


# --------------------------------------------------------------------------------------------
# scoring
# --------------------------------------------------------------------------------------------
def test_saxena_metrics_on_a_hand_computed_series():
    t = np.array([1.0, 2.0, 3.0])
    truth = 100.0
    samples = [np.full(50, 150.0), np.full(50, 110.0), np.full(50, 101.0)]
    med = [150.0, 110.0, 101.0]
    # PH: first prediction outside +-20 %, the next two inside -> t_EoP - t_2
    assert scoring.prognostic_horizon(t, samples, truth, 5.0, alpha=0.2) == pytest.approx(3.0)
    al = scoring.alpha_lambda_accuracy(t, samples, truth, 5.0, alpha=0.2, lam=0.5)
    assert al["t_lambda_s"] == pytest.approx(3.0) and al["accurate"], f"{al}"
    assert scoring.relative_accuracy(110.0, 100.0) == pytest.approx(0.9)
    # convergence: M = 0.5, 0.1 on [1, 2], [2, 3]: x_c = (0.5*3*0.5 + 0.5*5*0.1)/(0.6) = 1.6667,
    # y_c = 0.5 (0.25 + 0.01)/0.6 = 0.21667 -> C = hypot(0.6667, 0.21667)
    c = scoring.convergence(t, [(m - truth) / truth for m in med])
    assert c == pytest.approx(np.hypot(1.0 / 0.6 - 1.0, 0.13 / 0.6), rel=1e-12), f"convergence {c}"
    assert scoring.coverage(90, 110, 100) and not scoring.coverage(101, 110, 100)


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------
def test_cli_predict_writes_report(tmp_path, motor, simulations):
    from srbfdp.cli import main
    from srbfdp.io.firing import write_firing

    site, onset, kw, sim, firing = simulations[0]
    path = tmp_path / "fw.csv"
    write_firing(firing, path)
    out = tmp_path / "rep"
    rc = main([
        "predict", str(path), "--motor", str(DESIGN), "--at", f"{onset + 2.0:g}s", "--to", "8 s", "--samples", "400",
        "--out", str(out),
    ])
    assert rc == 0, f"exit code {rc}"
    s = json.loads((out / "summary.json").read_text())
    pr = s["prediction"]
    for key in ("at_s", "to_s", "model", "hole_area_at_to_m2", "parameters", "evaluation"):
        assert key in pr, f"summary.prediction lacks {key}"
    assert pr["model"] in ("disk_edge", "circular", "polynomial"), f"model {pr['model']}"
    assert pr["evaluation"]["available"], f"evaluation: {pr['evaluation']}"
    header = (out / "prognosis.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == ["time_s", "hole_area_p05_m2", "hole_area_p50_m2", "hole_area_p95_m2", "pressure_p05_Pa",
                          "pressure_p50_Pa", "pressure_p95_Pa"], f"prognosis.csv header {header}"
    assert (out / "plots" / "prognosis.png").is_file() and (out / "index.html").is_file()
    assert main(["predict", str(path), "--motor", str(DESIGN), "--at", "5", "--out", str(tmp_path / "x")]) == 2
