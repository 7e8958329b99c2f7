"""Channel health on real firings (../shared/realdata, see its README): a dead load cell, held
values, a datetime logger export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from srbfdp.commands.analyze import analyze
from srbfdp.commands.common import ReaderOptions
from srbfdp.diagnose.reconstruct import find_burn_window
from srbfdp.io.firing import read_firing

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
BAR = 1.0e5
AMBIENT = 101325.0
INCH = 0.0254
#: throat diameter per firing, fire1..fire6 [in] (realdata README)
RAIDER_THROAT_IN = (0.344, 0.327, 0.344, 0.327, 0.3195, 0.289)

pytestmark = pytest.mark.skipif(not REALDATA.is_dir(), reason="real firings not present")


def _raider_design(tmp_path, i: int) -> Path:
    """configs/raider_ttu.yaml with firing ``i``'s throat (and exit at twice the throat)."""
    src = ROOT / "configs" / "raider_ttu.yaml"
    if src.is_file():
        d = yaml.safe_load(src.read_text())
    else:  # built from the README: 2 x BATES 3.05 in x 0.5 in core x 1.8 in OD, 0.0556 lb/in^3
        d = {"name": "raider-ttu", "propellant": {
            "density": 0.0556 * 0.45359237 / INCH**3, "burn_rate": {"a_ref": 4.454e-3, "p_ref": 1e6, "n": 0.241},
            "cstar": 916, "gamma": 1.1361, "flame_temperature": 1600},
            "grain": {"geometry": {"type": "bates", "segments": 2, "outer_diameter": "1.8 in",
                                   "core_diameter": "0.5 in", "length": "3.05 in"}},
            "nozzle": {"efficiency": 0.85}, "uncertainty": {"burn_area_shape": 0.2}}
    dt = RAIDER_THROAT_IN[i - 1]
    d["nozzle"]["throat_radius"] = f"{dt / 2} in"
    d["nozzle"]["exit_radius"] = f"{dt} in"
    path = tmp_path / f"raider{i}.yaml"
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.mark.parametrize("i", [1, 2])
def test_raider_dead_load_cell_is_missing(tmp_path, i):
    res = analyze(REALDATA / "raider_ttu" / f"fire{i}.csv", motor_path=_raider_design(tmp_path, i),
                  write=False).result
    fq = res.firing.quality.channel("thrust")
    assert fq.status == "dead" and fq.column == "LC (lbf)"
    assert res.firing.thrust is None
    assert res.total_impulse_Ns is None  # no impulse claimed, not even the model's
    assert any("treated as not measured" in n for n in res.firing.notes)
    assert res.firing.quality.channel("pressure").status == "ok"
    assert not res.breach.detected  # the README: no known anomaly


@pytest.mark.parametrize("i", [3, 4, 5, 6])
def test_raider_with_thrust(tmp_path, i):
    res = analyze(REALDATA / "raider_ttu" / f"fire{i}.csv", motor_path=_raider_design(tmp_path, i),
                  write=False).result
    q = res.firing.quality
    assert res.firing.has_thrust
    assert q.channel("thrust").status == "ok" and q.channel("pressure").status == "ok"
    # 175 Hz uniform (README): every row is a sample
    assert q.channel("pressure").row_rate_hz == pytest.approx(175.0, rel=0.01)
    assert q.channel("pressure").effective_rate_hz > 0.9 * 175.0
    assert q.channel("pressure").zero_offset is None  # trimmed to the burn: no idle baseline
    assert res.total_impulse_Ns is not None and res.total_impulse_Ns > 0
    assert not res.breach.detected


def test_olympus_held_values():
    fi = read_firing(REALDATA / "olympus_knsb" / "test_data.csv")
    pq, fq = fi.quality.channel("pressure"), fi.quality.channel("thrust")
    # README: the pressure changes ~40 times a second, the force ~80, rows every ~4 ms
    assert 30.0 < pq.effective_rate_hz < 50.0
    assert 60.0 < fq.effective_rate_hz < 100.0
    assert pq.row_rate_hz > 200.0
    assert pq.held_ratio < 0.25 and fq.status == "held"
    # the analysis sees the change points only: the step follows the effective rate
    assert np.median(np.diff(fi.time)) > 3 * (1.0 / pq.row_rate_hz)
    assert any("resampled onto its" in n for n in fi.notes)


def test_hanaro_raw_logger_export_same_as_cleaned():
    design = ROOT / "tests" / "data" / "hanaro_knsb.yaml"
    raw_path = REALDATA / "hanaro_knsb" / "KNSB_250220_pressure_raw.csv"
    cleaned = analyze(REALDATA / "hanaro_knsb" / "KNSB_250220_pressure.csv", motor_path=design,
                      reader=ReaderOptions(pressure_unit="bar"), write=False).result
    raw = analyze(raw_path, motor_path=design, write=False).result
    # README: raw peak 46.16 bar (10 Hz), cleaned 45.88 bar (100 Hz resampling), both absolute
    assert raw.firing.pressure.max() == pytest.approx(46.16 * BAR, rel=1e-6)
    assert cleaned.firing.pressure.max() == pytest.approx(45.88 * BAR, rel=1e-3)
    assert raw.firing.pressure.max() == pytest.approx(cleaned.firing.pressure.max(), rel=0.01)
    # action time at the 10 % level (the burn-time convention): equal within one logger step
    wr = find_burn_window(raw.firing.time, raw.firing.pressure, AMBIENT)
    wc = find_burn_window(cleaned.firing.time, cleaned.firing.pressure, AMBIENT)
    assert wr.action_end - wr.ignition == pytest.approx(wc.action_end - wc.ignition, abs=0.1 + 0.01)
    assert not raw.breach.detected and not cleaned.breach.detected
    assert raw.fault_mode == cleaned.fault_mode
    # the logger's own idle data: rest at about 1.29 bar absolute, a zero offset against ambient
    pq = raw.firing.quality.channel("pressure")
    assert pq.idle_samples > 1000
    assert pq.zero_offset == pytest.approx(1.29 * BAR - AMBIENT, abs=0.01 * BAR)
    assert any("idle data: kept" in n for n in raw.firing.notes)
