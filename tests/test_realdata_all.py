"""Every real firing in shared/realdata analysed with its design: no breach, and ballistic figures
checked against numbers computed here independently from the raw files.

The firings (realdata README): four openMotor APCP motors with their .ric, HANARO's 5 x BATES KNSB
(tests/data/hanaro_knsb.yaml, thrust in its own file), six raider_ttu firings of one 2 x BATES
grain at five throats (configs/raider_ttu.yaml with each firing's throat), olympus_knsb
(configs/olympus_knsb.yaml). All are nominal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.commands.analyze import analyze
from srbfdp.commands.common import ReaderOptions
from srbfdp.diagnose.ballistics import analysis_ballistics

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")
N_PER_LBF = 4.4482216152605
IN = 0.0254

#: raider_ttu throat diameters per firing [in] (README, example_input_propellant2.yaml)
RAIDER_THROAT_IN = (0.344, 0.327, 0.344, 0.327, 0.3195, 0.289)

#: openMotor's test.yaml "real" stats: burn time [s], specific impulse [s], propellant mass [kg]
OPENMOTOR = {"o3100": (9.8, 206.0, 15.51), "o3800": (7.25, 209.0, 15.51), "n2950": (3.75, 224.0, 5.865),
             "p9100": (8.141, 226.0, 33.34)}


def _raw_thrust(name: str):
    """(time [s], thrust [N]) straight from the raw file, for the independent impulse."""
    if name in OPENMOTOR:
        folder = REALDATA / "openmotor_real" / name
        csv = next(p for p in folder.glob("*.csv"))
        raw = pd.read_csv(csv)
        return raw["time (s)"].to_numpy(float), raw["force (n)"].to_numpy(float)
    if name == "hanaro":
        raw = pd.read_csv(REALDATA / "hanaro_knsb" / "KNSB_250220_thrust.csv")
        return raw["time"].to_numpy(float), raw["thrust"].to_numpy(float)
    if name == "olympus":
        raw = pd.read_csv(REALDATA / "olympus_knsb" / "test_data.csv", skipinitialspace=True)
        raw = raw.dropna(subset=["Pressure (psi)"])  # the padded last row
        return raw["Time (s)"].to_numpy(float), raw["Force (N)"].to_numpy(float)
    i = int(name[-1])
    raw = pd.read_csv(REALDATA / "raider_ttu" / f"fire{i}.csv")
    return raw["Time"].to_numpy(float), raw["LC (lbf)"].to_numpy(float) * N_PER_LBF


def _trapz(y, t) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _case(name: str, tmp: Path):
    """(firing, design, reader) of a named real firing; raider designs get their firing's throat."""
    if name in OPENMOTOR:
        folder = REALDATA / "openmotor_real" / name
        ric = "flight.ric" if name == "p9100" else "motor.ric"
        return next(folder.glob("*.csv")), folder / ric, ReaderOptions()
    if name == "hanaro":
        d = REALDATA / "hanaro_knsb"
        return (d / "KNSB_250220_pressure.csv", ROOT / "tests" / "data" / "hanaro_knsb.yaml",
                ReaderOptions(pressure_unit="bar", thrust_path=str(d / "KNSB_250220_thrust.csv")))
    if name == "olympus":
        return REALDATA / "olympus_knsb" / "test_data.csv", ROOT / "configs" / "olympus_knsb.yaml", ReaderOptions()
    i = int(name[-1])
    text = (ROOT / "configs" / "raider_ttu.yaml").read_text()
    d_in = RAIDER_THROAT_IN[i - 1]
    assert "throat_radius: 0.172 in" in text and "exit_radius: 0.344 in" in text
    text = text.replace("throat_radius: 0.172 in", f"throat_radius: {d_in / 2} in")
    text = text.replace("exit_radius: 0.344 in", f"exit_radius: {d_in} in")
    design = tmp / f"raider_fire{i}.yaml"
    design.write_text(text)
    return REALDATA / "raider_ttu" / f"fire{i}.csv", design, ReaderOptions()


NAMES = [*OPENMOTOR, "hanaro", *(f"fire{i}" for i in range(1, 7)), "olympus"]


@needs_realdata
@pytest.mark.parametrize("name", NAMES)
def test_real_firing(name, tmp_path):
    firing, design, reader = _case(name, tmp_path)
    run = analyze(firing, motor_path=design, reader=reader, write=False)
    res = run.result
    assert not res.breach.detected, f"{name}: false breach at {res.breach.onset_s} s ({res.fault_mode_reason})"
    # nominal; an amber burn-area or nozzle note is not a breach (issue 15 item 6 tracks those)
    assert res.fault_mode in ("nominal", "burn_area_anomaly", "nozzle_anomaly"), res.fault_mode_reason
    b = analysis_ballistics(res)
    t_raw, f_raw = _raw_thrust(name)
    if name in ("fire1", "fire2"):
        # the dead load cell (exactly 0 all through the burn): no measured impulse; the figures
        # come from the modelled thrust and say so
        assert np.all(f_raw == 0)
        assert b["thrust_source"] == "model"
    else:
        assert b["thrust_source"] == "measured"
        ref = _trapz(f_raw, t_raw)
        # the reader keeps every sample of these files (HANARO's thrust is interpolated onto the
        # pressure clock at the same 100 Hz and cut to the common span): 0.5 %
        assert b["total_impulse_Ns"] == pytest.approx(ref, rel=0.005), name
        assert b["max_thrust_N"] == pytest.approx(float(np.max(f_raw)), rel=0.02)
    # times are ordered, the 10 % definitions inside the record
    assert 0 <= b["ignition_delay_s"] < b["action_time_s"]
    if b["burn_time_s"] is not None:
        assert 0 < b["burn_time_s"] <= b["action_time_s"]
    # delivered c* of a solid propellant: 700-1800 m/s (KNSB ~900, APCP ~1500)
    assert 600 < b["delivered_cstar_m_s"] < 1800, b["delivered_cstar_m_s"]
    if name in OPENMOTOR:
        burn, isp, mass = OPENMOTOR[name]
        # openMotor's measured stats: its burn time is the thrust's span, so the 10 % action time
        # is within 10 % of it; its Isp (3 digits) times its propellant mass and g0 is the impulse
        assert b["action_time_s"] == pytest.approx(burn, rel=0.10)
        assert b["total_impulse_Ns"] == pytest.approx(isp * mass * 9.80665, rel=0.02)
    if name == "olympus":
        assert b["motor_class"] == "O"  # "one O-class KNSB firing" (README)
