"""The nominal baseline k(R) learned from sister firings (issue: baseline along the web)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from srbfdp.diagnose import reconstruct as rc
from srbfdp.diagnose.analysis import analyze_firing
from srbfdp.diagnose.baseline import learn_baseline
from srbfdp.diagnose.calibration import web_burn_rate_scale
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.commands.common import load_motor, read
from srbfdp.results import Firing

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")


def measured(sim, seed):
    rng = np.random.default_rng(seed)
    return Firing(time=sim.time, pressure=sim.pressure + 0.002 * sim.pressure.max() * rng.standard_normal(sim.time.size),
                  thrust=sim.thrust + 0.003 * sim.thrust.max() * rng.standard_normal(sim.time.size), source=f"sim-{seed}")


@pytest.fixture(scope="module")
def design():
    return load_design(ROOT / "configs" / "subscale-demo.yaml")


@pytest.fixture(scope="module")
def true_motor(design):
    """The design's S_b(R) tilted by +-5 % along the web: wrong in shape, right on average."""
    g = design.grain
    x = g.web / g.web_thickness
    return design.with_changes(grain=dataclasses.replace(g, area=g.area * (1.0 + 0.05 * (2.0 * x - 1.0))))


@pytest.fixture(scope="module")
def sister(true_motor):
    return measured(simulate(true_motor, rate=1000), seed=1)


def _rms(res, sim):
    m = (sim.time > 0.05) & (sim.time < sim.burnout_s)
    return float(np.sqrt(np.mean((res.reconstruction.hole_area[m] - sim.hole_area[m]) ** 2)) / sim.hole_area[m].max())


def test_learned_baseline_recovers_the_shape(design, true_motor, sister):
    base = learn_baseline([sister], design)
    x = base.web / design.grain.web_thickness
    expected = 1.0 / (1.0 + 0.05 * (2.0 * x - 1.0))  # design/true S_b along the web
    # the web calibration and the flow level absorb a common factor: compare shapes
    ratio = base.correction / expected
    assert np.std(ratio) / np.mean(ratio) < 4e-3
    assert np.all(base.spread > 0) and np.all(base.spread < 0.01)


@pytest.mark.parametrize("speed,label", [(1.5e-3, "fast side wall"), (0.7e-3, "slow side wall, ~20 % of throat")])
def test_shape_error_hides_a_breach_without_the_baseline(design, true_motor, sister, speed, label):
    fault = FaultSpec(true_motor.site("side_wall"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=speed)
    sim = simulate(true_motor, rate=1000, fault=fault)
    f = measured(sim, seed=2)
    with_base = analyze_firing(f, design, nominal=[sister])
    scalar = analyze_firing(f, design)
    e_base, e_scalar = _rms(with_base, sim), _rms(scalar, sim)
    assert e_base <= 0.03, f"{label}: hole RMS with the learned baseline expected <= 3 % of max, got {e_base:.2%}"
    assert e_scalar > 3 * e_base, f"{label}: scalar {e_scalar:.2%} vs baseline {e_base:.2%}"
    assert with_base.breach.detected
    assert with_base.calibration.baseline is not None


def test_nominal_with_baseline_is_quiet(design, true_motor, sister):
    res = analyze_firing(measured(simulate(true_motor, rate=1000), seed=3), design, nominal=[sister])
    rec = res.reconstruction
    assert not res.breach.detected
    assert np.abs(rec.hole_area[rec.active]).max() < 0.02 * design.nozzle.throat_area


def test_baseline_round_trips_through_the_design_file(design, sister, tmp_path):
    from srbfdp.io.design_save import save_design

    base = learn_baseline([sister], design, sources=["sister.csv sha256:abc"])
    path = tmp_path / "calibrated.yaml"
    save_design(design.with_changes(baseline=base), path)
    back = load_design(path)
    assert np.allclose(back.baseline.correction, base.correction)
    assert np.allclose(back.baseline.web, base.web)
    assert back.baseline.sources == ("sister.csv sha256:abc",)


def _real(name):
    firing = next((REALDATA / "openmotor_real" / name).glob("*.csv"))
    motor = load_motor(next((REALDATA / "openmotor_real" / name).glob("*.ric")))
    return read(firing), motor


@needs_realdata
@pytest.mark.parametrize("name", ["o3100", "o3800"])
def test_real_firing_against_its_own_other_half(name):
    """Even samples as the sister, odd samples analysed: inside the band, no breach."""
    f, motor = _real(name)
    even = dataclasses.replace(f, time=f.time[0::2], pressure=f.pressure[0::2], thrust=f.thrust[0::2], source="even")
    odd = dataclasses.replace(f, time=f.time[1::2], pressure=f.pressure[1::2], thrust=f.thrust[1::2], source="odd")
    res = analyze_firing(odd, motor, nominal=[even])
    rec = res.reconstruction
    assert not res.breach.detected
    inside = (rec.hole_area_lo <= 0) & (rec.hole_area_hi >= 0)
    assert inside[rec.active].mean() > 0.8  # a 90 % band: the 80-97 % coverage


def _add_breach(f: Firing, motor, s_h_of_t):
    """A radial breach added to a real nominal firing, quasi-steady along the web.

    Along the web R the chamber with a hole burns at p_b = p (s_t/(s_t + s_h))^(1/(1-n)), so the web
    advances more slowly: t_b(R) = t_ign + integral dR / r_b(p_b(R)). Iterated to a fixed point
    (s_h depends on t_b). The load cell scales with p_b/p (a side jet adds no axial thrust).
    """
    t, p = f.time, f.pressure
    window = rc.find_burn_window(t, p, motor.ambient_pressure)
    f_a, _ = web_burn_rate_scale(t, p, motor, window)
    law = motor.propellant.burn_rate.scaled(f_a)
    burning = (t >= window.ignition) & (t <= window.burnout)
    i0, i1 = np.flatnonzero(burning)[[0, -1]]
    tb = t[i0:i1 + 1]
    rb = law.rate(np.maximum(p[i0:i1 + 1], 1.0))
    R = np.concatenate(([0.0], np.cumsum(0.5 * (rb[1:] + rb[:-1]) * np.diff(tb))))
    s_t = motor.nozzle.throat_area
    n = motor.propellant.burn_rate.tabs[0].n
    t_new = tb.copy()
    for _ in range(50):
        factor = (s_t / (s_t + s_h_of_t(t_new))) ** (1.0 / (1.0 - n))
        rb_new = law.rate(np.maximum(p[i0:i1 + 1] * factor, 1.0))
        t_next = tb[0] + np.concatenate(([0.0], np.cumsum(np.diff(R) * 0.5 * (1 / rb_new[1:] + 1 / rb_new[:-1]))))
        done = np.max(np.abs(t_next - t_new)) < 1e-9
        t_new = t_next
        if done:
            break
    shift = t_new[-1] - tb[-1]
    time = np.concatenate((t[:i0], t_new, t[i1 + 1:] + shift))
    scale = np.concatenate((np.ones(i0), factor, np.full(t.size - i1 - 1, factor[-1])))
    tail = np.arange(t.size) > i1
    # after burnout the chamber blows down from the lower pressure: scale the tail-off by the last factor
    pressure = np.where(tail, motor.ambient_pressure + (p - motor.ambient_pressure) * factor[-1], p * scale)
    truth = s_h_of_t(time)
    return dataclasses.replace(f, time=time, pressure=pressure, thrust=f.thrust * scale, source="breached"), truth


@needs_realdata
def test_real_firing_with_an_added_breach_and_its_unbreached_sister():
    f, motor = _real("o3100")
    s_t = motor.nozzle.throat_area

    def s_h(t):  # from 3 s, growing linearly to about 20 % of the throat by 8.5 s
        return np.clip((np.asarray(t) - 3.0) / 5.5, 0.0, None) * 0.2 * s_t

    breached, truth = _add_breach(f, motor, s_h)
    res = analyze_firing(breached, motor, nominal=[f])
    rec = res.reconstruction
    m = rec.active
    err = float(np.sqrt(np.mean((rec.hole_area[m] - truth[m]) ** 2)) / truth[m].max())
    assert err <= 0.10, f"added breach on o3100: hole RMS with the sister baseline {err:.1%} (<= 10 %)"
    assert res.breach.detected
    scalar = analyze_firing(breached, motor)
    e_scalar = float(np.sqrt(np.mean((scalar.reconstruction.hole_area[m] - truth[m]) ** 2)) / truth[m].max())
    assert e_scalar > err


def test_predict_uses_the_designs_baseline(design, true_motor, sister):
    """A design with a learned baseline: the breach hidden by the shape error is found and predicted."""
    from srbfdp.prognose.predict import predict_firing

    with_base = design.with_changes(baseline=learn_baseline([sister], design))
    fault = FaultSpec(true_motor.site("side_wall"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=1e-3)
    sim = simulate(true_motor, rate=1000, fault=fault)
    f = measured(sim, seed=2)
    truth = float(np.interp(8.0, sim.time, sim.hole_area))
    pred = predict_firing(f, with_base, at=5.5, to=8.0, model="circular", samples=400)
    p05, p50, p95 = pred.forecast.hole_area[:, -1]
    assert abs(p50 / truth - 1) < 0.10, f"median {p50 * 1e6:.1f} mm2 vs truth {truth * 1e6:.1f} mm2"
    assert p05 <= truth <= p95
