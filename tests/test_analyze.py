"""analyze: Algorithm C round trips through the simulator, real firings, fault modes, the report."""

from __future__ import annotations

import dataclasses
import json
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.cli import main
from srbfdp.diagnose.analysis import AnalyzeOptions, analyze_firing
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.motor import Ablation
from srbfdp.commands.common import ReaderOptions, load_motor, read
from srbfdp.results import Firing

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")


@pytest.fixture(scope="module")
def motor():
    return load_design(ROOT / "configs" / "subscale-demo.yaml")


def measured(sim, pressure_noise=0.002, thrust_noise=0.003, seed=0) -> Firing:
    rng = np.random.default_rng(seed)
    p = sim.pressure + pressure_noise * sim.pressure.max() * rng.standard_normal(sim.time.size)
    f = sim.thrust + thrust_noise * np.abs(sim.thrust).max() * rng.standard_normal(sim.time.size)
    return Firing(time=sim.time, pressure=p, thrust=f, source="simulated")


def burn_mask(sim):
    """From 50 ms after ignition to the true burnout: the window the errors are measured on."""
    return (sim.time > 0.05) & (sim.time < sim.burnout_s)


def rms_of_max(est, truth, mask):
    return float(np.sqrt(np.mean((est[mask] - truth[mask]) ** 2)) / np.abs(truth[mask]).max())


FAULTS = {
    "forward_disk_edge": dict(site="port_closure", onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3),
    "side_wall": dict(site="side_wall", onset=2.5, initial_radius=1e-3, delay=0.4, erosion_rate=1.5e-3),
}


@pytest.fixture(scope="module", params=sorted(FAULTS))
def breach_case(request, motor):
    spec = dict(FAULTS[request.param])
    site = motor.site(spec.pop("site"))
    fault = FaultSpec(site=site, **spec)
    sim = simulate(motor, rate=1000, fault=fault)
    # zlib.crc32, not hash(): str hashes are salted per process, so a failure could not be replayed
    res = analyze_firing(measured(sim, seed=zlib.crc32(request.param.encode()) % 1000), motor)
    return request.param, fault, sim, res


def test_round_trip_hole_area(breach_case):
    name, fault, sim, res = breach_case
    m = burn_mask(sim)
    err = rms_of_max(res.reconstruction.hole_area, sim.hole_area, m)
    assert err <= 0.03, f"{name}: hole-area RMS error expected <= 3 % of its maximum, got {err:.2%}"
    # the band covers the truth most of the time
    rec = res.reconstruction
    inside = (sim.hole_area >= rec.hole_area_lo) & (sim.hole_area <= rec.hole_area_hi)
    assert inside[rec.active].mean() > 0.8


def test_round_trip_onset_and_site(breach_case):
    name, fault, sim, res = breach_case
    b = res.breach
    assert b.detected, name
    assert fault.onset <= b.onset_s <= fault.onset + fault.delay + 0.6, f"{name}: onset {b.onset_s}"
    assert res.fault_mode == "case_breach"
    assert b.site == fault.site.name
    assert b.site_confidence > 0.9


def test_round_trip_thrust_decomposition(breach_case):
    name, fault, sim, res = breach_case
    m = burn_mask(sim)
    th = res.thrust
    e_noz = rms_of_max(th.nozzle, sim.thrust_nozzle, m)
    e_hole = rms_of_max(th.hole, sim.thrust_hole, m)
    e_cell = rms_of_max(th.axial_model, sim.thrust, m)
    assert e_noz <= 0.03, f"{name}: nozzle thrust RMS {e_noz:.2%} (<= 3 %)"
    assert e_hole <= 0.05, f"{name}: hole thrust RMS {e_hole:.2%} (<= 5 %)"
    assert e_cell <= 0.03, f"{name}: load-cell thrust RMS {e_cell:.2%} (<= 3 %)"


def test_nominal_firing_shows_no_breach(motor):
    sim = simulate(motor, rate=1000)
    for seed in range(3):
        res = analyze_firing(measured(sim, seed=seed), motor)
        rec = res.reconstruction
        worst = np.abs(rec.hole_area[rec.active]).max() / motor.nozzle.throat_area
        assert worst <= 0.02, f"nominal: max |hole area| expected <= 2 % of the throat area, got {worst:.2%}"
        assert not res.breach.detected
        assert res.fault_mode == "nominal"


def test_without_a_breach_found_the_band_reaches_the_hole_not_excluded(motor):
    """A hole too small to report (its final area about 1 % of the throat, under the 2 % smallest
    breach of interest) is not a breach, but the band holds it: its top is the largest hole the data
    cannot exclude, and the reading's own band is kept for what needs its noise."""
    site = motor.site("side_wall")
    fault = FaultSpec(site=site, onset=6.0, initial_radius=5e-4, delay=0.2, erosion_rate=2.5e-4)
    sim = simulate(motor, rate=1000, fault=fault)
    assert 0.005 < sim.hole_area.max() / motor.nozzle.throat_area < 0.02
    res = analyze_firing(measured(sim, seed=5), motor)
    rec, b = res.reconstruction, res.breach
    assert not b.detected
    act = rec.active
    inside = (sim.hole_area >= rec.hole_area_lo) & (sim.hole_area <= rec.hole_area_hi)
    assert inside[act & (sim.time >= fault.onset)].mean() > 0.9
    assert np.all(rec.hole_area_hi[act] >= rec.hole_area_read_hi[act])
    assert sim.hole_area.max() / motor.nozzle.throat_area <= b.hole_not_excluded < 0.2


def test_quasi_steady_variant_also_reconstructs(motor):
    spec = dict(FAULTS["side_wall"])
    fault = FaultSpec(site=motor.site(spec.pop("site")), **spec)
    sim = simulate(motor, rate=1000, fault=fault)
    res = analyze_firing(measured(sim), motor, AnalyzeOptions(method="quasi-steady"))
    assert res.method == "quasi-steady"
    assert rms_of_max(res.reconstruction.hole_area, sim.hole_area, burn_mask(sim)) <= 0.03


def test_design_off_by_two_percent_still_gives_the_hole(motor):
    """a_ref and c* both 2 % off: the web and pre-fault calibrations take them out."""
    pr = motor.propellant
    off = motor.with_changes(propellant=dataclasses.replace(pr, cstar=pr.cstar * 1.02, burn_rate=pr.burn_rate.scaled(1.02)))
    spec = dict(FAULTS["forward_disk_edge"])
    fault = FaultSpec(site=motor.site(spec.pop("site")), **spec)
    sim = simulate(motor, rate=1000, fault=fault)
    res = analyze_firing(measured(sim), off)
    err = rms_of_max(res.reconstruction.hole_area, sim.hole_area, burn_mask(sim))
    assert err <= 0.03, f"design off by 2 %: hole RMS {err:.2%}"
    cal = res.calibration
    assert cal.burn_rate_scale == pytest.approx(1 / 1.02, rel=5e-3)
    assert cal.flow_scale == pytest.approx(1.02 * 1.02 * (1 / 1.02), rel=5e-3)


def test_calibrate_on_a_nominal_sister(motor):
    pr = motor.propellant
    off = motor.with_changes(propellant=dataclasses.replace(pr, cstar=pr.cstar * 0.985))
    nominal = measured(simulate(motor, rate=1000), seed=5)
    spec = dict(FAULTS["side_wall"])
    fault = FaultSpec(site=motor.site(spec.pop("site")), onset=1.0, **{k: v for k, v in spec.items() if k != "onset"})
    sim = simulate(motor, rate=1000, fault=fault)
    res = analyze_firing(measured(sim), off, nominal=[nominal])
    assert res.calibration.source.startswith("nominal firing")
    assert res.calibration.flow_scale == pytest.approx(0.985, rel=3e-3)
    assert rms_of_max(res.reconstruction.hole_area, sim.hole_area, burn_mask(sim)) <= 0.03


def test_eroding_nozzle_is_a_nozzle_anomaly_not_a_breach(motor):
    truth = motor.with_changes(nozzle=dataclasses.replace(motor.nozzle, ablation=Ablation(v_ref=1.5e-4)))
    design = motor.with_changes(nozzle=dataclasses.replace(motor.nozzle, ablation=Ablation(v_ref=0.0)))
    sim = simulate(truth, rate=1000)
    assert sim.throat_area[-1] / sim.throat_area[0] > 1.15
    res = analyze_firing(measured(sim), design)
    assert res.fault_mode == "nozzle_anomaly", res.fault_mode_reason
    assert not res.breach.detected


def test_without_thrust_the_mode_cannot_be_told(motor):
    spec = dict(FAULTS["side_wall"])
    fault = FaultSpec(site=motor.site(spec.pop("site")), **spec)
    sim = simulate(motor, rate=1000, fault=fault)
    f = measured(sim)
    res = analyze_firing(dataclasses.replace(f, thrust=None), motor)
    assert res.breach.detected
    assert res.fault_mode == "undetermined"
    assert "pressure alone" in res.fault_mode_reason


REAL = [
    ("openmotor_real/o3100/223.csv", "openmotor_real/o3100/motor.ric", {}),
    ("openmotor_real/o3800/225.csv", "openmotor_real/o3800/motor.ric", {}),
    ("openmotor_real/n2950/226.csv", "openmotor_real/n2950/motor.ric", {}),
    ("openmotor_real/p9100/72.csv", "openmotor_real/p9100/flight.ric", {}),
    ("hanaro_knsb/KNSB_250220_pressure.csv", None, {"pressure_unit": "bar", "thrust_path": "hanaro_knsb/KNSB_250220_thrust.csv"}),
]


@needs_realdata
@pytest.mark.parametrize("firing,design,reader", REAL, ids=[r[0].split("/")[-2] for r in REAL])
def test_real_firings_show_no_breach(firing, design, reader):
    if "thrust_path" in reader:
        reader = {**reader, "thrust_path": str(REALDATA / reader["thrust_path"])}
    mpath = REALDATA / design if design else ROOT / "tests" / "data" / "hanaro_knsb.yaml"
    motor = load_motor(mpath)
    f = read(REALDATA / firing, ReaderOptions(**reader), motor.ambient_pressure)
    res = analyze_firing(f, motor)
    assert not res.breach.detected, f"{firing}: false breach at {res.breach.onset_s}"
    assert res.fault_mode in ("nominal", "burn_area_anomaly", "nozzle_anomaly")
    assert 0.5 < res.calibration.burn_rate_scale < 2.0


def test_cli_analyze_writes_the_contract_report(tmp_path, motor):
    firing = ROOT / "sample_firings" / "forward_breach.csv"
    out = tmp_path / "rep"
    assert main(["analyze", str(firing), "--out", str(out)]) == 0
    for name in ("summary.json", "hole_area.csv", "hole_area.parquet", "thrust.csv", "thrust.parquet", "index.html"):
        assert (out / name).is_file(), name
    assert list((out / "plots").glob("*.png"))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["schema"] == "srbfdp.summary/1"
    for key in ("firing", "motor", "method", "ignition_s", "burnout_s", "total_impulse_Ns", "fault_mode", "breach"):
        assert key in summary
    assert summary["breach"]["detected"] is True
    truth = pd.read_csv(firing.with_name("forward_breach.truth.csv"))
    table = pd.read_parquet(out / "hole_area.parquet")
    assert list(table.columns)[:9] == ["time_s", "pressure_Pa", "web_m", "burn_area_m2", "nozzle_throat_area_m2",
                                       "effective_throat_area_m2", "hole_area_m2", "hole_area_lo_m2", "hole_area_hi_m2"]
    onset = summary["breach"]["onset_s"]
    assert 3.0 <= onset <= 3.0 + 0.5 + 0.6
    # the largest hole inside the burn (it keeps growing in the tail-off, where nothing reads it)
    t_max = summary["breach"]["time_of_max_s"]
    true_at = float(np.interp(t_max, truth["time_s"], truth["hole_area_m2"]))
    assert summary["breach"]["max_hole_area_m2"] == pytest.approx(true_at, rel=0.03)
    # not replaced without --force
    assert main(["analyze", str(firing), "--out", str(out)]) == 2
    assert main(["analyze", str(firing), "--out", str(out), "--force"]) == 0


def test_cli_analyze_psi_lbf_firing_in_ms(tmp_path):
    """Another unit system and a time base in ms: the same verdict as the SI file."""
    src = pd.read_csv(ROOT / "sample_firings" / "side_breach.csv")
    df = pd.DataFrame({
        "Time (ms)": src["time_s"] * 1e3,
        "Chamber Pressure (psia)": src["pressure_Pa"] / 6894.757293168,
        "Thrust (lbf)": src["thrust_N"] / 4.4482216152605,
    })
    f = tmp_path / "side_psi.csv"
    df.to_csv(f, index=False)
    (tmp_path / "motor.yaml").write_text((ROOT / "sample_firings" / "motor.yaml").read_text())
    assert main(["analyze", str(f), "--out", str(tmp_path / "r")]) == 0
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["breach"]["detected"] and s["breach"]["site"] == "side_wall"


def test_nozzle_blocking_is_a_nozzle_anomaly(motor):
    """A throat that shrinks (slag, a lodged piece) raises the pressure like a burn-area excess;
    the load cell shows the throat itself changed."""
    design = motor.with_changes(nozzle=dataclasses.replace(motor.nozzle, ablation=Ablation(v_ref=0.0)))
    truth = motor.with_changes(nozzle=dataclasses.replace(motor.nozzle, ablation=Ablation(v_ref=-1.0e-4)))
    sim = simulate(truth, rate=1000)
    assert sim.throat_area[-1] / sim.throat_area[0] < 0.9
    res = analyze_firing(measured(sim), design)
    assert res.fault_mode == "nozzle_anomaly", res.fault_mode_reason
    assert not res.breach.detected


def test_grain_crack_is_a_burn_area_anomaly(motor):
    """12 % more burning area from 30 % of the web on (a crack): more gas than f(R), throat unchanged."""
    g = motor.grain
    x = g.web / g.web_thickness
    truth = motor.with_changes(grain=dataclasses.replace(g, area=g.area * (1 + 0.12 * np.clip((x - 0.3) / 0.3, 0, 1))))
    res = analyze_firing(measured(simulate(truth, rate=1000)), motor)
    assert res.fault_mode == "burn_area_anomaly", res.fault_mode_reason
    assert not res.breach.detected


def test_cli_analyze_with_an_options_file(tmp_path):
    """--options sets the analysis; a flag on the command line wins over the file."""
    opts = tmp_path / "opt.yaml"
    opts.write_text("method: quasi-steady\n")
    firing = ROOT / "sample_firings" / "side_breach.csv"
    assert main(["analyze", str(firing), "--out", str(tmp_path / "a"), "--options", str(opts)]) == 0
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["method"] == "quasi-steady"
    assert main(["analyze", str(firing), "--out", str(tmp_path / "b"), "--options", str(opts), "--method", "dynamic"]) == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["method"] == "dynamic"
    opts.write_text("methd: dynamic\n")
    assert main(["analyze", str(firing), "--out", str(tmp_path / "c"), "--options", str(opts)]) == 2
    assert not (tmp_path / "c").exists()


@pytest.mark.xfail(reason="issue 13: a hole that opens just after the calibration window and stalls before it grows "
                          "is dated by its later growth (about 2 s): the evidence's hole family is one onset with a "
                          "polynomial growth, and the step it cannot tell from the baseline", strict=False)
def test_breach_inside_the_default_calibration_window(motor):
    """The paper's case opens at t0 = 1 s, inside the first 15 % of the burn that calibrates the
    flow: the calibration is redone on the firing up to the onset, so the hole is not biased."""
    fault = FaultSpec(motor.site("side_wall"), onset=0.5, initial_radius=2e-3)  # heat-transfer law
    sim = simulate(motor, rate=1000, fault=fault)
    res = analyze_firing(measured(sim, seed=4), motor)
    assert res.breach.detected and fault.onset <= res.breach.onset_s <= fault.onset + 0.6
    assert res.calibration.window_s[1] < res.breach.onset_s
    assert res.calibration.flow_scale == pytest.approx(1.0, abs=2e-3)
    assert rms_of_max(res.reconstruction.hole_area, sim.hole_area, burn_mask(sim)) <= 0.01
    assert any("calibrated again" in n for n in res.notes)
