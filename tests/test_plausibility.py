"""Plausibility gates before physics (reliability issue): nonsense input is exit 2 or a loud note.

Each case used to exit 0 with a confident verdict: a pressure of 41 GPa read as nominal, a
thrust in kN read as N, an epoch or millisecond clock read as seconds (impulse 1000x), two
pressure columns of which the first was taken silently, a 3 s hole in the record, a calibration
that folds a breach into c*, and compressed or Excel firings that were skipped or called
"Parquet".
"""

from __future__ import annotations

import gzip
import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.commands.batch.discover import discover, report_names
from srbfdp.cli import main
from srbfdp.diagnose.analysis import analyze_firing
from srbfdp.errors import FiringFileError, InputError
from srbfdp.io.design import load_design
from srbfdp.io.firing import read_firing

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_firings"
MOTOR = SAMPLES / "motor.yaml"
PSI = 6894.757293168
LBF = 4.4482216152605


@pytest.fixture(scope="module")
def nominal() -> pd.DataFrame:
    return pd.read_csv(SAMPLES / "nominal.csv")


@pytest.fixture(scope="module")
def motor():
    return load_design(MOTOR)


def run(capsys, *args) -> tuple[int, str, str]:
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got {lines}"
    assert "Traceback" not in err
    return lines[0]


def firing_dir(tmp_path: Path) -> Path:
    """A folder with the sample design as motor.yaml, for firings written into it."""
    d = tmp_path / "f"
    d.mkdir(exist_ok=True)
    (d / "motor.yaml").write_text(MOTOR.read_text())
    return d


def summary_notes(out: Path) -> list[str]:
    return json.loads((out / "summary.json").read_text())["notes"]


# ----------------------------------------------------------------------------- 1. beyond any motor


def test_pa_data_read_as_psi_is_exit_2_naming_column_unit_and_likely_unit(tmp_path, capsys):
    """6 MPa in Pa read as psi is 41 GPa: no solid motor (they stay under ~70 MPa)."""
    rc, _, err = run(capsys, "analyze", SAMPLES / "nominal.csv", "--pressure-unit", "psi", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    for part in ("pressure_Pa", "psi", "GPa", "150 MPa", "look like Pa", "--pressure-unit"):
        assert part in line, f"expected {part!r} in: {line}"
    assert not (tmp_path / "r").exists()


def test_thrust_beyond_any_motor_is_an_error(tmp_path, nominal):
    df = nominal.rename(columns={"thrust_N": "thrust_kN"})  # 4.4 kN of N values read as kN: 4.4 MN ... x1e4
    df["thrust_kN"] *= 1e4
    path = tmp_path / "big.csv"
    df.to_csv(path, index=False)
    with pytest.raises(FiringFileError, match="thrust_kN.*beyond any solid rocket motor"):
        read_firing(path)


# ----------------------------------------------------------------------------- 2. against the design


def test_thrust_in_kn_labelled_n_is_exit_2_naming_the_mixup(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    df = nominal.copy()
    df["thrust_N"] = df["thrust_N"] / 1e3  # the logger wrote kN under an N header
    df.to_csv(d / "kn.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "kn.csv", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    for part in ("thrust_N", "eta C_F p A_t", "kN read as N", "--thrust-unit"):
        assert part in line, f"expected {part!r} in: {line}"
    # the right unit makes it the nominal firing it is
    rc, _, err = run(capsys, "analyze", d / "kn.csv", "--thrust-unit", "kN", "--out", tmp_path / "r2")
    assert rc == 0, err


def test_thrust_in_lbf_labelled_n_is_a_loud_note(tmp_path, nominal, motor):
    df = nominal.copy()
    df["thrust_N"] = df["thrust_N"] / LBF
    path = tmp_path / "lbf.csv"
    df.to_csv(path, index=False)
    res = analyze_firing(read_firing(path), motor)
    loud = [n for n in res.notes if n.startswith("WARNING") and "thrust" in n]
    assert loud and "lbf read as N" in loud[0], res.notes


def test_pressure_orders_of_magnitude_below_the_design_is_exit_2(tmp_path, capsys, motor):
    """A high-pressure motor (~50 MPa) whose logger wrote bar under a kPa header: 1/100 of its design."""
    import dataclasses

    import yaml

    from srbfdp.diagnose.plausibility import design_peak_pressure
    from srbfdp.model.ldpm import simulate

    hot = dataclasses.replace(motor, nozzle=dataclasses.replace(motor.nozzle, throat_radius=motor.nozzle.throat_radius / 2))
    assert design_peak_pressure(hot) > 30e6
    d = firing_dir(tmp_path)
    design = yaml.safe_load(MOTOR.read_text())
    design["nozzle"]["throat_radius"] = hot.nozzle.throat_radius
    (d / "motor.yaml").write_text(yaml.safe_dump(design))
    sim = simulate(hot, rate=1000)
    pd.DataFrame({"time_s": sim.time, "pressure_kPa": sim.pressure / 1e5}).to_csv(d / "bar.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "bar.csv", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    for part in ("pressure_kPa", "quasi-steady pressure", "bar read as kPa", "--pressure-unit"):
        assert part in line, f"expected {part!r} in: {line}"


def test_pressure_an_order_below_the_design_is_a_loud_note(tmp_path, nominal, motor):
    df = nominal.rename(columns={"pressure_Pa": "pressure_psi"})
    df["pressure_psi"] = df["pressure_psi"] / 1e5  # bar under a psi header: 1/14.5 of the truth
    path = tmp_path / "bar.csv"
    df.to_csv(path, index=False)
    res = analyze_firing(read_firing(path), motor)
    loud = [n for n in res.notes if n.startswith("WARNING") and "quasi-steady" in n]
    assert loud and "bar read as psi" in loud[0], res.notes


def test_pressure_in_bar_without_unit_says_bar_in_the_no_ignition_error(tmp_path, nominal, motor):
    df = pd.DataFrame({"time": nominal["time_s"], "pressure": nominal["pressure_Pa"] / 1e5})
    path = tmp_path / "bar.csv"
    df.to_csv(path, index=False)
    with pytest.raises(FiringFileError, match="no ignition found.*look like bar"):
        analyze_firing(read_firing(path), motor)


# ----------------------------------------------------------------------------- 3. the clock


def test_epoch_milliseconds_without_unit_is_exit_2_asking_for_the_unit(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    df = nominal.rename(columns={"time_s": "time"})
    df["time"] = 1.7398e12 + np.round(df["time"] * 1e3)
    df.to_csv(d / "epoch.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "epoch.csv", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    assert "epoch" in line and "--time-unit ms" in line, line
    # with the unit the stamps count from the first sample, and the impulse is the nominal one
    rc, _, err = run(capsys, "analyze", d / "epoch.csv", "--time-unit", "ms", "--out", tmp_path / "r")
    assert rc == 0, err
    rc, _, err = run(capsys, "analyze", SAMPLES / "nominal.csv", "--out", tmp_path / "ref")
    assert rc == 0, err
    got = json.loads((tmp_path / "r" / "summary.json").read_text())
    ref = json.loads((tmp_path / "ref" / "summary.json").read_text())
    assert got["total_impulse_Ns"] == pytest.approx(ref["total_impulse_Ns"], rel=1e-3)
    assert any("epoch" in n for n in got["notes"]), got["notes"]


def test_epoch_seconds_with_unit_count_from_the_first_sample(tmp_path, nominal):
    df = nominal.rename(columns={"time_s": "time (s)"})
    df["time (s)"] = 1.7398e9 + df["time (s)"]
    path = tmp_path / "epoch_s.csv"
    df.to_csv(path, index=False)
    fi = read_firing(path)
    np.testing.assert_allclose(fi.time, nominal["time_s"] - nominal["time_s"][0], atol=1e-6)


def test_milliseconds_without_unit_is_exit_2(tmp_path, capsys, nominal):
    """A ms clock with a bare 'time' header made the impulse 1000x too large."""
    d = firing_dir(tmp_path)
    df = nominal.rename(columns={"time_s": "time"})
    df["time"] = df["time"] * 1e3
    df.to_csv(d / "ms.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "ms.csv", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    assert "looks like milliseconds" in line and "--time-unit ms" in line, line
    rc, _, err = run(capsys, "analyze", d / "ms.csv", "--time-unit", "ms", "--out", tmp_path / "r")
    assert rc == 0, err


# ----------------------------------------------------------------------------- 4. two candidates


def test_two_pressure_columns_are_exit_2_naming_both_and_the_option(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    path = d / "two.csv"
    p2 = (nominal["pressure_Pa"] * 1.03).to_numpy()
    lines = ["time_s,pressure_Pa,pressure_Pa,thrust_N"] + [
        f"{t:.17g},{a:.17g},{b:.17g},{f:.17g}" for t, a, b, f in zip(nominal["time_s"], nominal["pressure_Pa"], p2, nominal["thrust_N"])
    ]
    path.write_text("\n".join(lines) + "\n")
    rc, _, err = run(capsys, "analyze", path, "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    for part in ("'pressure_Pa'", "'pressure_Pa.1'", "--pressure-col"):
        assert part in line, f"expected {part!r} in: {line}"
    rc, _, err = run(capsys, "analyze", path, "--pressure-col", "pressure_Pa.1", "--out", tmp_path / "r")
    assert rc == 0, err


def test_two_named_pressure_channels_need_a_choice(tmp_path, nominal):
    df = pd.DataFrame({"time_s": nominal["time_s"], "pressure 1 (Pa)": nominal["pressure_Pa"],
                       "pressure 2 (Pa)": nominal["pressure_Pa"] * 0.98})
    path = tmp_path / "p12.csv"
    df.to_csv(path, index=False)
    # numbered channels are a redundant set (issue 14, tests/test_redundant.py): both read and fused
    assert read_firing(path).quality.redundant_set("pressure").used == ("pressure 1 (Pa)", "pressure 2 (Pa)")
    assert read_firing(path, pressure_col="pressure 2 (Pa)").columns["pressure"] == "pressure 2 (Pa)"


def test_one_channel_in_two_units_is_not_ambiguous(tmp_path, nominal):
    """One transducer exported in psi and MPa (and a raw ADC column) is one channel."""
    df = pd.DataFrame({"Time (s)": nominal["time_s"], "Pressure(raw)": np.round(nominal["pressure_Pa"] / 300),
                       "Pressure (psi)": nominal["pressure_Pa"] / PSI, "Pressure (MPa)": nominal["pressure_Pa"] / 1e6,
                       "Force (N)": nominal["thrust_N"]})
    path = tmp_path / "same.csv"
    df.to_csv(path, index=False)
    fi = read_firing(path)
    np.testing.assert_allclose(fi.pressure, nominal["pressure_Pa"], rtol=1e-9)
    assert any("same channel" in n for n in fi.notes), fi.notes


# ----------------------------------------------------------------------------- 5. gaps


def _cut(nominal: pd.DataFrame, t0: float, t1: float) -> pd.DataFrame:
    return nominal[(nominal["time_s"] < t0) | (nominal["time_s"] > t1)]


def test_a_gap_cutting_the_burn_is_exit_2(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    _cut(nominal, 3.0, 6.0).to_csv(d / "gap.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "gap.csv", "--out", tmp_path / "r")
    line = one_error_line(err)
    assert rc == 2, line
    assert "no samples inside the burn" in line and "of the burn is missing" in line, line


def test_a_shorter_gap_is_a_loud_note_in_summary_json(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    _cut(nominal, 3.0, 3.8).to_csv(d / "gap.csv", index=False)
    rc, _, err = run(capsys, "analyze", d / "gap.csv", "--out", tmp_path / "r")
    assert rc == 0, err
    loud = [n for n in summary_notes(tmp_path / "r") if n.startswith("WARNING") and "no samples inside the burn" in n]
    assert loud, summary_notes(tmp_path / "r")


def test_the_shipped_samples_give_no_plausibility_note(motor):
    for name in ("nominal.csv", "forward_breach.csv", "side_breach.csv"):
        res = analyze_firing(read_firing(SAMPLES / name), motor)
        assert not [n for n in res.notes if n.startswith("WARNING")], (name, res.notes)


# ----------------------------------------------------------------------------- 6. calibrate


def test_calibrate_refuses_a_breached_firing(tmp_path, capsys):
    out = tmp_path / "cal.yaml"
    rc, _, err = run(capsys, "calibrate", SAMPLES / "forward_breach.csv", "--motor", MOTOR, "--out", out)
    line = one_error_line(err)
    assert rc == 2, line
    for part in ("forward_breach.csv", "case breach from 3.", "--allow-anomalous"):
        assert part in line, f"expected {part!r} in: {line}"
    assert not out.exists()


def test_calibrate_allow_anomalous_proceeds_with_a_loud_warning(tmp_path, capsys):
    out = tmp_path / "cal.yaml"
    rc, _, err = run(capsys, "calibrate", SAMPLES / "forward_breach.csv", "--motor", MOTOR, "--out", out,
                     "--allow-anomalous")
    assert rc == 0, err
    assert out.is_file()
    assert "WARNING" in err and "forward_breach.csv" in err and "case breach" in err, err


def test_run_calibrate_library_warns_when_allowed(tmp_path):
    from srbfdp.commands.calibrate import run_calibrate
    from srbfdp.diagnose.screen import AnomalousFiringWarning

    with pytest.raises(InputError, match="case breach"):
        run_calibrate([SAMPLES / "forward_breach.csv"], motor_path=MOTOR)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run_calibrate([SAMPLES / "forward_breach.csv"], motor_path=MOTOR, allow_anomalous=True)
    assert any(issubclass(w.category, AnomalousFiringWarning) for w in caught)


# ----------------------------------------------------------------------------- 7. formats


def _same(fi, nominal):
    np.testing.assert_allclose(fi.time, nominal["time_s"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fi.pressure, nominal["pressure_Pa"], rtol=1e-12)
    np.testing.assert_allclose(fi.thrust, nominal["thrust_N"], rtol=1e-12)


@pytest.mark.parametrize("suffix", [".csv.gz", ".csv.bz2", ".csv.xz"])
def test_compressed_csv_reads_like_csv(tmp_path, nominal, suffix):
    path = tmp_path / f"firing{suffix}"
    nominal.to_csv(path, index=False)  # pandas compresses by the suffix
    _same(read_firing(path), nominal)


def test_compressed_psi_csv_gets_the_same_unit_detection(tmp_path, nominal):
    path = tmp_path / "psi.csv.gz"
    df = pd.DataFrame({"Time (ms)": nominal["time_s"] * 1e3, "Pc (psi)": nominal["pressure_Pa"] / PSI,
                       "Thrust (lbf)": nominal["thrust_N"] / LBF})
    df.to_csv(path, index=False)
    fi = read_firing(path)
    np.testing.assert_allclose(fi.pressure, nominal["pressure_Pa"], rtol=1e-9)
    assert fi.units == {"time": "ms", "pressure": "psi", "thrust": "lbf"}


def test_xlsx_first_sheet_and_by_name(tmp_path, nominal):
    path = tmp_path / "firing.xlsx"
    small = nominal.iloc[::20].reset_index(drop=True)
    with pd.ExcelWriter(path, engine="openpyxl") as xw:
        small.rename(columns={"pressure_Pa": "Pc (psi)"}).assign(**{"Pc (psi)": small["pressure_Pa"] / PSI}).to_excel(
            xw, sheet_name="FIRE1", index=False)
        small.to_excel(xw, sheet_name="FIRE2", index=False)
    fi = read_firing(path)
    np.testing.assert_allclose(fi.pressure, small["pressure_Pa"], rtol=1e-9)
    assert any("FIRE1" in n for n in fi.notes), fi.notes
    fi2 = read_firing(path, sheet="FIRE2")
    np.testing.assert_allclose(fi2.pressure, small["pressure_Pa"], rtol=1e-12)
    with pytest.raises(InputError, match="no sheet named"):
        read_firing(path, sheet="FIRE9")


def test_cli_analyzes_csv_gz_and_xlsx(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    nominal.to_csv(d / "n.csv.gz", index=False)
    nominal.iloc[::4].to_excel(d / "n.xlsx", index=False, engine="openpyxl")  # 250 Hz: a workbook is slow to write
    for name in ("n.csv.gz", "n.xlsx"):
        rc, _, err = run(capsys, "analyze", d / name, "--motor", d / "motor.yaml", "--out", tmp_path / name)
        assert rc == 0, err


def test_batch_discovers_compressed_and_workbook_firings(tmp_path, nominal):
    d = firing_dir(tmp_path)
    nominal.iloc[:50].to_csv(d / "a.csv.gz", index=False)
    nominal.iloc[:50].to_excel(d / "b.xlsx", index=False, engine="openpyxl")
    nominal.iloc[:50].to_csv(d / "c.csv", index=False)
    nominal.iloc[:50].to_csv(d / "a.truth.csv.gz", index=False)
    tasks = discover(d)
    assert [t.rel for t in tasks] == ["a.csv.gz", "b.xlsx", "c.csv"]
    assert [t.name for t in tasks] == ["a", "b", "c"]
    assert all(t.design is not None for t in tasks)
    assert report_names(["x.csv", "x.csv.gz"]) == ["x_csv", "x_csv_gz"]


def test_batch_runs_a_csv_gz_firing(tmp_path, capsys, nominal):
    d = firing_dir(tmp_path)
    nominal.to_csv(d / "n.csv.gz", index=False)
    rc, out, err = run(capsys, "batch", d, "--out", tmp_path / "out")
    assert rc == 0, out + err
    rows = json.loads((tmp_path / "out" / "batch_summary.json").read_text())
    rows = rows["rows"] if isinstance(rows, dict) else rows
    assert len(rows) == 1 and rows[0]["status"] == "ok", rows


@pytest.mark.parametrize(
    "name, payload, looks",
    [
        ("f.parquet", gzip.compress(b"time_s,pressure_Pa\n0,1\n"), "gzip"),
        ("f.csv", b"PK\x03\x04" + b"\x00" * 60, ".xlsx"),
        ("f.csv", b"PAR1" + b"\x00" * 60, "Parquet"),
        ("f.csv.gz", b"time_s,pressure_Pa\n0,1\n", "text"),
        ("f.xlsx", gzip.compress(b"x"), "gzip"),
    ],
    ids=["gzip-as-parquet", "xlsx-as-csv", "parquet-as-csv", "text-as-gz", "gzip-as-xlsx"],
)
def test_wrong_suffix_says_what_the_bytes_look_like(tmp_path, name, payload, looks):
    path = tmp_path / name
    path.write_bytes(payload)
    with pytest.raises(FiringFileError) as info:
        read_firing(path)
    msg = str(info.value)
    assert str(path) in msg and looks in msg, msg
    assert "is it a Parquet file" not in msg, msg


def test_truncated_gzip_is_one_clear_error(tmp_path, nominal):
    path = tmp_path / "t.csv.gz"
    nominal.to_csv(path, index=False)
    path.write_bytes(path.read_bytes()[:2000])
    with pytest.raises(FiringFileError, match="not a readable gzip file"):
        read_firing(path)
