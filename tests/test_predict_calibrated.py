"""Properties of ``predict`` on firings of the independent validation generator (issue 16).

Two seeded firings from :mod:`srbfdp.validation` (its own integrator, grain and growth laws,
not the LDPM): a side-wall hole that grows by the heat-transfer law, and a nominal firing,
whose hole area is zero at every time (a truth derived without the prognosis). Asserted: the
band holds that zero; a non-zero hole at the cut-off gets a band of non-zero width that holds
the true area there (and the reading); the forecast stops at the predicted burnout and says so;
a mid-burn cut-off's burnout is the predicted one, not the cut-off; the model average's weights
are recorded. Calibration in numbers is ``benchmarks/predict_validation.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from srbfdp.commands.common import load_motor, read
from srbfdp.prognose.predict import predict_firing
from srbfdp.report.prognosis import page_forecast_table, prediction_summary
from srbfdp.prognose.predict import PredictionSeries
from srbfdp.validation import make_firing, write_firing
from srbfdp.validation.campaign_priors import nominal_params

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
SENSOR = {"lag": 2e-3, "noise": 0.003, "bits": 14}


def _hole(law, web_fraction, final_fraction, **kw):
    h = {"family": law, "site": "side_wall", "onset_web_fraction": web_fraction, "r0": 1e-3,
         "final_fraction": final_fraction, "tau_a_fraction": 0.5, "delay": 0.1, "tau_1_fraction": 0.15,
         "tau_s_fraction": 2.0, "sat_speed": 2.0}
    h.update(kw)
    return h


CASES = {
    "heat": dict(family="breach", hole=_hole("heat", 0.3, 0.1)),
    "nominal": {},
}


@pytest.fixture(scope="module")
def motor():
    return load_motor(DESIGN)


@pytest.fixture(scope="module")
def firings(motor, tmp_path_factory):
    folder = tmp_path_factory.mktemp("predict_calibrated")
    out = {}
    for name, kw in CASES.items():
        params = nominal_params(rate_Hz=500.0, pressure_sensor=SENSOR, thrust_sensor=dict(SENSOR, noise=0.005), **kw)
        gen = make_firing(motor, params, seed=5)
        path = write_firing(gen, folder, name, DESIGN)
        out[name] = (read(path, None, motor.ambient_pressure), gen)
    return out


def _truth(gen, t):
    return float(np.interp(t, gen.truth["time_s"].to_numpy(), gen.truth["hole_area_m2"].to_numpy()))


@pytest.fixture(scope="module")
def heat(motor, firings):
    firing, gen = firings["heat"]
    d = gen.params["derived"]
    at = d["onset_s"] + 2.0
    pred = predict_firing(firing, motor, at, to=d["burnout_s"] + 3.0, samples=400, seed=1)
    return pred, gen, at


def test_mid_burn_cutoff_burns_on_to_the_predicted_burnout(heat):
    pred, gen, at = heat
    d = gen.params["derived"]
    bo = pred.burnout
    assert bo is not None and bo["fraction_of_samples"] == 1.0, f"every sample must burn out: {bo}"
    burn = d["burnout_s"] - (gen.params["drawn"]["pre_ignition_s"])
    assert abs(bo["p50"] - d["burnout_s"]) < 0.05 * burn, f"predicted burnout {bo} against the true {d['burnout_s']:.3f} s"
    fc = pred.forecast
    assert fc.stopped_at_burnout and fc.time[-1] < pred.to_s, "the forecast must stop at the burnout, before the horizon"
    last, step = float(np.max(fc.burnout_s)), float(fc.time[1] - fc.time[0])
    assert fc.time[-1] <= last + step * 1.001, \
        f"forecast runs to {fc.time[-1]:.3f} s, more than a step ({step:g} s) past the last sample's burnout {last:.3f} s"
    assert any("past the predicted burnout" in n for n in pred.notes), pred.notes
    summary = prediction_summary(PredictionSeries((pred,), None, None, None))
    assert summary["burnout_s"] == pytest.approx(bo["p50"]) and summary["burnout_s"] > at + 1.0, \
        f"summary burnout {summary['burnout_s']} is the cut-off {at:.3f} s, not the predicted burnout"
    assert summary["prediction"]["horizon_beyond_burnout"] is True
    w = summary["prediction"]["model_average"]["weights"]
    assert len(w) >= 2 and sum(w.values()) == pytest.approx(1.0), f"model-average weights {w}"


def test_non_zero_hole_gets_a_band_that_contains_it(heat):
    """Two seconds after the onset the hole is about 2 % of the throat, at the analysis' threshold:
    the band at the cut-off has a width and holds the true area (and the reading, when one is read)."""
    pred, gen, at = heat
    truth = _truth(gen, at)
    assert truth > 0.01 * 4.68e-4, f"the case must have a hole at the cut-off: {truth:.3e} m2"
    lo, mid, hi = pred.forecast.hole_area[:, 0]
    assert hi - lo > 0, f"zero-width band {lo:.3e}-{hi:.3e} on a hole of {truth:.3e} m2"
    assert lo <= truth <= hi, f"band at the cut-off {lo:.3e}-{hi:.3e} misses the true hole {truth:.3e} m2"
    assert pred.breach_probability is not None and pred.breach_probability > 0.5
    rd = pred.reading
    if rd["hole_area_m2"] > 3 * rd["sigma_m2"]:
        r, s = rd["hole_area_m2"], rd["sigma_m2"]
        assert lo <= r + 2 * s and hi >= r - 2 * s, f"band {lo:.3e}-{hi:.3e} misses the reading {r:.3e} +- {s:.3e}"


def test_nominal_firing_band_is_the_nominal_course_and_the_page_table_is_short(motor, firings):
    firing, gen = firings["nominal"]
    pred = predict_firing(firing, motor, 5.0, to=8.0, samples=200, seed=3)
    q = pred.forecast.at_to()
    assert _truth(gen, float(pred.forecast.time[-1])) == 0.0, "the nominal firing has no hole (the derived truth)"
    assert q["p05"] == 0.0 and q["p95"] < 0.02 * motor.nozzle.throat_area, f"nominal firing: hole band {q}"
    assert pred.breach_probability is not None and 0.0 <= pred.breach_probability <= 1.0
    table = page_forecast_table(pred)
    assert 2 <= len(table) <= 8 and any("mm²" in c for c in table.columns), table
