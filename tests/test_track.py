"""srbfdp track: windowed dynamical inference of the effective throat (paper Sec. 4, Fig. 3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import InputError, ReportExistsError
from srbfdp.inference.track import (burn_terms, choose_decimation, sensor_noise_variance, track)
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, chamber_time_constant, simulate
from srbfdp.physics.burn import quasi_steady_pressure

from pathlib import Path

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
ONSET = 5.0
PROCESS_NOISE = 0.01
SENSOR = 0.002


@pytest.fixture(scope="module")
def motor():
    return load_design(CONFIG)


def _measured(sim, seed):
    rng = np.random.default_rng(seed)
    return sim.pressure + SENSOR * float(sim.pressure.max()) * rng.standard_normal(sim.time.size)


@pytest.fixture(scope="module")
def step_run(motor):
    """+10 % effective throat at 5 s: a side-wall hole pi r^2 = 0.10 s_t0 that never grows."""
    r = math.sqrt(0.10 * motor.nozzle.throat_area / math.pi)
    fault = FaultSpec(site=motor.site("side_wall"), onset=ONSET, initial_radius=r, delay=100.0, erosion_rate=0.0)
    sim = simulate(motor, rate=1000.0, fault=fault, process_noise=PROCESS_NOISE, seed=11)
    p = _measured(sim, 12)
    return sim, p, track(sim.time, p, motor, window=0.1)


def test_step_tracked_within_1_1_percent(step_run):
    sim, _, res = step_run
    truth = np.interp(res.time, sim.time, sim.throat_area + sim.hole_area)
    err = np.abs(res.area / truth - 1.0)
    far = np.abs(res.time - ONSET) > 1.5 * res.window  # windows more than one window from the step
    before, after = far & (res.time < ONSET), far & (res.time > ONSET)
    assert before.sum() > 30 and after.sum() > 30, f"expected > 30 windows each side, got {before.sum()}, {after.sum()}"
    e_b, e_a = err[before].mean(), err[after].mean()
    assert e_b <= 0.011, f"expected mean relative error <= 1.1 % before the step, got {e_b:.2%}"
    assert e_a <= 0.011, f"expected mean relative error <= 1.1 % after the step, got {e_a:.2%}"


def test_step_change_placed_within_one_window(step_run):
    _, _, res = step_run
    assert len(res.changes) == 1, f"expected exactly one change, got {res.changes}"
    assert abs(res.changes[0] - ONSET) <= res.window, f"expected the change within {res.window} s of {ONSET} s, got {res.changes[0]}"
    d = res.change_details()[0]
    assert d["relative_change"] == pytest.approx(0.10, abs=0.02), f"expected a +10 % step, got {d['relative_change']:+.2%}"


def test_noise_intensity_and_sensor_noise(step_run, motor):
    sim, _, res = step_run
    # the simulator's noise amplitude: process_noise * p_qs,max / sqrt(tau0) (model/ldpm.py docstring)
    p_qs = float(np.max(quasi_steady_pressure(motor.grain.area, motor.nozzle.throat_area, motor.propellant.burn_rate,
                                              motor.propellant.density, motor.propellant.cstar)))
    D_true = (PROCESS_NOISE * p_qs) ** 2 / chamber_time_constant(motor)
    D_med = float(np.median(res.noise_intensity))
    assert D_med == pytest.approx(D_true, rel=0.25), f"expected D ~ {D_true:.3g} Pa^2/s, got {D_med:.3g}"
    sigma = SENSOR * float(sim.pressure.max())
    assert res.sensor_noise_std == pytest.approx(sigma, rel=0.2), f"expected sensor noise {sigma:.0f} Pa, got {res.sensor_noise_std:.0f}"


def test_nominal_firing_no_change(motor):
    sim = simulate(motor, rate=1000.0, process_noise=PROCESS_NOISE, seed=21)
    res = track(sim.time, _measured(sim, 22), motor)
    assert res.changes == [], f"expected no change in a nominal firing, got {res.changes}"
    truth = np.interp(res.time, sim.time, sim.throat_area)
    err = np.mean(np.abs(res.area / truth - 1))
    assert err < 0.011, f"expected < 1.1 % mean error on the ablating throat, got {err:.2%}"


def test_choose_decimation_rule():
    # lambda n h <= 0.1 and at least 50 increments per window
    assert choose_decimation(50.0, 1e-3, 1.0) == 2, "0.1 / (50 * 1e-3) = 2"
    assert choose_decimation(10.0, 1e-3, 0.1) == 2, "window 0.1 s / (50 * 1 ms) = 2 limits it"
    assert choose_decimation(500.0, 1e-3, 1.0) == 1, "never below 1"


def test_sensor_noise_variance_white_plus_walk():
    rng = np.random.default_rng(3)
    walk = np.cumsum(rng.standard_normal(200_000)) * 10.0
    sigma = 30.0
    s2 = sensor_noise_variance(walk + sigma * rng.standard_normal(walk.size))
    assert s2 == pytest.approx(sigma ** 2, rel=0.05), f"expected {sigma ** 2}, got {s2:.1f}"


def test_burn_terms_no_burning_past_the_web(motor):
    sim = simulate(motor, rate=1000.0)
    terms = burn_terms(sim.time, sim.pressure, motor, 0.0)
    late = sim.time > sim.burnout_s + 0.05
    assert np.all(terms.burn_area[late] == 0.0), "S_b must be 0 after web burnout"
    assert np.all(terms.burn_area[sim.time < 0.9 * sim.burnout_s] > 0.0)


def test_coarse_sampling_refused(motor):
    sim = simulate(motor, rate=20.0)
    with pytest.raises(InputError, match="too coarse"):
        track(sim.time, sim.pressure, motor)


def test_run_track_writes_contract_files(tmp_path, step_run):
    from srbfdp.commands.track import run_track
    from srbfdp.io.firing import write_firing
    from srbfdp.results import Firing

    sim, p, _ = step_run
    path = tmp_path / "step.csv"
    write_firing(Firing(time=sim.time, pressure=p), path)
    out = tmp_path / "rep"
    run = run_track(path, motor_path=CONFIG, out=out, window=0.1)
    df = pd.read_csv(out / "track.csv")
    assert list(df.columns) == ["time_s", "effective_throat_area_m2", "effective_throat_area_std_m2", "noise_intensity"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["changes_s"] == pytest.approx(run.result.changes)
    assert len(summary["changes_s"]) == 1
    assert (out / "index.html").is_file() and (out / "plots" / "change_posteriors.png").is_file()
    with pytest.raises(ReportExistsError):
        run_track(path, motor_path=CONFIG, out=out)
