"""A small seeded slice of the validation campaign (issue 13) and property checks of its generator.

The generator (srbfdp/validation/) is independent of the analysis model; see docs/validation.md.
The slice asserts only what the tool does reliably today; the faults issue 13 names as missed are
marked xfail (not strict) with the issue's words, so a fix shows as XPASS.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from srbfdp.commands.analyze import analyze
from srbfdp.commands.common import load_motor
from srbfdp.validation import make_firing, simulate_truth, write_firing
from srbfdp.validation.campaign_priors import FAMILIES, draw, nominal_params
from srbfdp.validation.grain import true_grain
from srbfdp.validation.sensors import lagged

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
SENSOR = {"lag": 2e-3, "noise": 0.003, "bits": 14, "offset": 0.001, "drift": 0.002}
BASE = {"grain_amplitude": 0.08, "grain_coefficients": [0.3, 1.0, -0.5, 0.2], "erosive_fraction": 0.05, "k_axial": 0.8,
            "grain_temperature_C": 30.0, "sigma_p_per_K": 0.002, "rate_Hz": 500.0, "pressure_sensor": SENSOR,
            "thrust_sensor": dict(SENSOR, noise=0.005), "jitter": 0.02, "pre_ignition_s": 0.1}


def _hole(web_fraction, final_fraction, law="accelerating", site="side_wall"):
    return {"family": law, "site": site, "onset_web_fraction": web_fraction, "r0": 1e-3,
            "final_fraction": final_fraction, "tau_a_fraction": 0.5, "delay": 0.1, "tau_1_fraction": 0.2,
            "tau_s_fraction": 0.2, "sat_speed": 2.0}


CASES = {
    "nominal": nominal_params(**BASE),
    "early_breach": nominal_params(**BASE, family="breach", hole=_hole(0.2, 0.3)),
    "nozzle_fast": nominal_params(**BASE, family="nozzle", throat={"family": "fast", "factor": 3.0}),
    "late_breach": nominal_params(**BASE, family="breach", hole=_hole(0.85, 0.08)),
    "breach_and_nozzle": nominal_params(**BASE, family="breach+nozzle", hole=_hole(0.3, 0.2, "heat"),
                                        throat={"family": "step", "step_fraction": 0.04, "t_step_fraction": 0.5}),
    # the throat's radius steps by 3 % (its area by 6.1 %) in 20 ms at 40 % of the burn, no hole
    "nozzle_step": nominal_params(**BASE, family="nozzle",
                                  throat={"family": "step", "step_fraction": 0.03, "t_step_fraction": 0.4}),
}


@pytest.fixture(scope="module")
def motor():
    return load_motor(DESIGN)


@pytest.fixture(scope="module")
def slice_runs(motor, tmp_path_factory):
    folder = tmp_path_factory.mktemp("validation_slice")
    runs = {}
    for name, params in CASES.items():
        firing = make_firing(motor, params, seed=11)
        path = write_firing(firing, folder, name, DESIGN)
        runs[name] = (firing, analyze(path, write=False).result)
    return runs


# ---- the generator's own properties ----------------------------------------------------------
def test_integrator_conserves_mass(motor):
    """Propellant burned = mass expelled (nozzle + hole) + gas stored, within 1e-3 (relative)."""
    params = draw(np.random.default_rng(5), motor, family="breach+nozzle")
    out = simulate_truth(motor, params)
    ch = out["chamber"]
    burned = ch.rho_p * (np.interp(out["R"], ch.grain.web, ch.grain.volume) - ch.grain.volume[0])
    stored = out["m"] - out["m"][0]
    assert np.max(np.abs(burned - out["m_out"] - stored)) < 1e-3 * burned[-1]
    assert np.max(out["A_h"]) > 0  # the hole did open and carried mass


def test_quasi_steady_limit(motor):
    """Mid-burn of an unperturbed firing: Gamma sqrt(R_g T0) p A_t = S_b (rho_p R_g T0 - p) r_b(p)
    (docs/model.md, *Quasi-steady limit*), p solved here independently, within 0.3 %."""
    out = simulate_truth(motor, nominal_params())
    prop = motor.propellant
    g = prop.gamma
    Gam = math.sqrt(g) * (2 / (g + 1)) ** ((g + 1) / (2 * (g - 1)))
    rgt0 = (prop.cstar * Gam) ** 2
    for t in (3.0, 5.0, 7.0):
        i = int(np.searchsorted(out["t"], t))
        Sb, At = out["Sb"][i], out["A_t"][i]
        def balance(p, Sb=Sb, At=At):
            return Gam * math.sqrt(rgt0) * p * At - Sb * (prop.density * rgt0 - p) * float(prop.burn_rate.rate(p))

        p_qs = brentq(balance, 1e5, 5e7)
        assert out["p"][i] == pytest.approx(p_qs, rel=3e-3)


def test_deterministic_for_a_seed(motor):
    params = draw(np.random.default_rng(9), motor, family="breach", max_rate=200.0)
    a, b = make_firing(motor, params, seed=3), make_firing(motor, params, seed=3)
    c = make_firing(motor, params, seed=4)
    assert a.table.equals(b.table) and a.truth.equals(b.truth)
    assert not a.table.equals(c.table)
    r1, r2 = np.random.default_rng(1), np.random.default_rng(1)
    assert draw(r1, motor) == draw(r2, motor)


def test_grain_departure_is_the_drawn_amplitude(motor):
    g = true_grain(motor, 0.12, [0.5, -1.0, 0.3, 0.1])
    dev = g.area / g.design_area - 1.0
    assert np.max(np.abs(dev)) == pytest.approx(0.12, rel=1e-9)


def test_sensor_lag_is_first_order():
    t = np.linspace(0.0, 0.1, 1001)
    x = np.where(t >= 0.02, 1.0, 0.0)
    tf, y = lagged(t, x, 0.004)
    assert np.interp(0.024, tf, y) == pytest.approx(1 - math.exp(-1), abs=0.03)


def test_priors_cover_every_family(motor):
    rng = np.random.default_rng(0)
    fams = {draw(rng, motor)["family"] for _ in range(60)}
    assert fams == set(FAMILIES)


# ---- the analysis on the slice -----------------------------------------------------------------
def test_nominal_gives_no_breach(slice_runs):
    _, r = slice_runs["nominal"]
    assert not r.breach.detected


def test_large_early_breach_is_detected(slice_runs):
    firing, r = slice_runs["early_breach"]
    assert firing.params["derived"]["final_hole_fraction_of_throat"] > 0.2
    assert r.breach.detected
    assert r.fault_mode == "case_breach"


def test_early_breach_onset_within_half_a_second(slice_runs):
    firing, r = slice_runs["early_breach"]
    assert abs(r.breach.onset_s - firing.params["derived"]["onset_s"]) < 0.5


def test_nozzle_anomaly_is_not_a_breach(slice_runs):
    _, r = slice_runs["nozzle_fast"]
    assert not r.breach.detected


def test_nozzle_anomaly_is_named(slice_runs):
    """A throat eroding 3x faster than its design, seen by the load cell's throat growing beyond the
    ablation law's (docs/model.md, *Throat growth*)."""
    _, r = slice_runs["nozzle_fast"]
    assert r.fault_mode == "nozzle_anomaly", r.fault_mode_reason
    g = r.throat_growth
    assert g.departure > g.tolerance > 0, g


def test_late_breach_is_detected(slice_runs):
    firing, r = slice_runs["late_breach"]
    assert firing.params["derived"]["final_hole_fraction_of_throat"] > 0.05
    assert r.breach.detected


def test_breach_with_nozzle_anomaly_is_detected(slice_runs):
    _, r = slice_runs["breach_and_nozzle"]
    assert r.breach.detected
    assert r.fault_mode == "case_breach+nozzle_anomaly", r.fault_mode_reason


def test_a_throat_step_seen_by_the_load_cell_is_a_nozzle_anomaly_not_a_breach(slice_runs):
    """The generator's throat steps by 6.1 % of its area; pressure alone reads that as a hole opening
    at once. The load cell's throat steps with it under both jet directions of the design's sites."""
    firing, r = slice_runs["nozzle_step"]
    assert not r.breach.detected, r.fault_mode_reason
    assert r.fault_mode == "nozzle_anomaly", r.fault_mode_reason
    assert _throat_error_after(firing, r) < 0.01, "expected the reported throat to follow the true one after the step"
    note = next(n for n in r.notes if "throat stepping" in n)
    size, t_step = (float(v) for v in re.search(r"\(([+-][0-9.]+)% \+- [0-9.]+% at ([0-9.]+) s", note).groups())
    # the generator centres the step at t_step_fraction of the design's burn time, on the integrator's clock
    true_time = 0.4 * firing.params["derived"]["t_burn_design_s"] + firing.params["drawn"]["pre_ignition_s"]
    assert abs(size / 100 - (1.03**2 - 1)) < 0.01, f"expected a step of 6.1 % of the area, got {size} %"
    assert abs(t_step - true_time) < 0.05, f"expected the step at {true_time:.3f} s, got {t_step} s"


def test_without_the_step_test_the_same_throat_step_is_not_named(slice_runs, monkeypatch, tmp_path):
    """The twin of the test above with the load-cell step test switched off, so it can fail: the
    step is then not named and the throat the hole is read against misses it (on the 300-firing
    campaign two such steps read as breaches)."""
    from srbfdp.diagnose import throat_steps

    firing, _ = slice_runs["nozzle_step"]
    monkeypatch.setattr(throat_steps, "find_throat_steps", lambda *a, **k: ())
    path = write_firing(firing, tmp_path, "nozzle_step", DESIGN)
    r = analyze(path, write=False).result
    assert r.throat_steps == () and "stepping" not in r.fault_mode_reason, r.fault_mode_reason
    assert _throat_error_after(firing, r) > 0.04, "expected the ablation law's throat to miss the step"


def _throat_error_after(firing, r) -> float:
    """Median |reported - true| nozzle throat over the last third of the analysed burn, a fraction of the true [-]."""
    rec = r.reconstruction
    t = rec.time[rec.active]
    late = t >= t[0] + 2 / 3 * (t[-1] - t[0])
    true = np.interp(t[late], firing.truth["time_s"], firing.truth["throat_area_m2"])
    return float(np.median(np.abs(rec.nozzle_throat_area[rec.active][late] / true - 1.0)))


def test_breach_beside_a_throat_step_is_dated_by_the_hole_not_the_step(slice_runs):
    firing, r = slice_runs["breach_and_nozzle"]
    lo, hi = r.breach.onset_interval_s
    onset = firing.params["derived"]["onset_s"]
    assert lo <= onset <= hi, f"expected the true onset {onset:.3f} s inside [{lo:.3f}, {hi:.3f}] s"
    assert any("throat stepping" in n for n in r.notes), r.notes
