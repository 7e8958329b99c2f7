"""DAQ workbooks: --sheet NAME|INDEX, every sheet a firing in batch, a units row under the header."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.cli import main
from srbfdp.commands.batch.discover import discover, split_sheet
from srbfdp.io.firing import read_firing

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
RAIDER = REALDATA / "raider_ttu"
BOOK = RAIDER / "example_data_propellant2.xlsx"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")
SHEETS = [f"FIRE{i} Formatted" for i in range(1, 7)]


@needs_realdata
@pytest.mark.parametrize("i", range(6))
def test_each_sheet_reads_as_its_csv(i):
    csv = read_firing(RAIDER / f"fire{i + 1}.csv")
    for sheet in (SHEETS[i], i, str(i)):
        book = read_firing(BOOK, sheet=sheet)
        assert np.array_equal(book.time, csv.time)
        assert np.array_equal(book.pressure, csv.pressure)
        if csv.thrust is None:
            assert book.thrust is None
        else:
            assert np.array_equal(book.thrust, csv.thrust)
        assert book.columns == csv.columns


@needs_realdata
def test_psig_and_lbf_convert():
    f = read_firing(BOOK, sheet="FIRE3 Formatted")
    raw = pd.read_csv(RAIDER / "fire3.csv")
    psi = 4.4482216152605 / 0.0254**2
    assert f.pressure[10] == pytest.approx(raw["PT (psig)"].iloc[10] * psi + 101325.0, rel=1e-12)
    assert f.thrust[10] == pytest.approx(raw["LC (lbf)"].iloc[10] * 4.4482216152605, rel=1e-12)


@needs_realdata
@pytest.mark.parametrize("sheet,what", [("FIRE9 Formatted", "no sheet named"), ("6", "not one of 0..5")])
def test_bad_sheet_exits_2(tmp_path, capsys, sheet, what):
    code = main(["analyze", str(BOOK), "--sheet", sheet, "--motor", str(ROOT / "configs" / "raider_ttu.yaml"),
                 "--out", str(tmp_path / "rep")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and what in err[0] and "--sheet" in err[0]


@needs_realdata
def test_cli_analyze_a_sheet(tmp_path):
    out = tmp_path / "rep"
    assert main(["analyze", str(BOOK), "--sheet", "FIRE3 Formatted", "--motor",
                 str(ROOT / "configs" / "raider_ttu.yaml"), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["inputs"]["reader"]["sheet"] == "FIRE3 Formatted"
    raw = pd.read_csv(RAIDER / "fire3.csv")
    ref = float(np.trapezoid(raw["LC (lbf)"].to_numpy() * 4.4482216152605, raw["Time"].to_numpy()))
    assert s["ballistics"]["total_impulse_Ns"] == pytest.approx(ref, rel=1e-9)


@needs_realdata
def test_batch_takes_every_sheet(tmp_path):
    camp = tmp_path / "camp"
    camp.mkdir()
    shutil.copy(BOOK, camp / "book.xlsx")
    shutil.copy(ROOT / "configs" / "raider_ttu.yaml", camp / "motor.yaml")
    tasks = discover(camp)
    assert [t.name for t in tasks] == [f"book__FIRE{i}_Formatted" for i in range(1, 7)]
    assert [t.rel for t in tasks] == [f"book.xlsx::FIRE{i} Formatted" for i in range(1, 7)]
    assert all(t.design == camp / "motor.yaml" for t in tasks)
    book, sheet = split_sheet(tasks[2].path)
    assert book == camp / "book.xlsx" and sheet == "FIRE3 Formatted"
    # the per-firing function reads the sheet it was given
    from srbfdp.commands.batch.firing import analyze_one
    from srbfdp.commands.common import ReaderOptions

    rep = tmp_path / "out" / tasks[2].name
    row = analyze_one(str(tasks[2].path), str(tasks[2].design), str(rep), {"reader": ReaderOptions()})
    assert row["status"] == "ok", row["error"]
    s = json.loads((rep / "summary.json").read_text())
    assert s["inputs"]["reader"]["sheet"] == "FIRE3 Formatted"
    assert s["n_samples"] == read_firing(RAIDER / "fire3.csv").n_samples


def test_single_sheet_workbook_is_one_firing(tmp_path):
    t = np.linspace(0, 1, 50)
    pd.DataFrame({"time_s": t, "pressure_Pa": 1e6 + t}).to_excel(tmp_path / "one.xlsx", index=False)
    (tmp_path / "motor.yaml").write_text((ROOT / "configs" / "subscale-demo.yaml").read_text())
    tasks = discover(tmp_path)
    assert [t.rel for t in tasks] == ["one.xlsx"] and tasks[0].name == "one"


def _units_frame():
    t = np.round(np.linspace(0, 2, 40), 6)
    p = np.round(300 + 100 * np.sin(t), 6)
    f = np.round(50 + 10 * t, 6)
    return t, p, f


@pytest.mark.parametrize("kind", ["csv", "xlsx"])
def test_units_row_is_used(tmp_path, kind):
    t, p, f = _units_frame()
    frame = pd.DataFrame([["s", "psig", "lbf"], *zip(t, p, f)], columns=["Time", "PT", "LC"])
    path = tmp_path / f"u.{kind}"
    if kind == "csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_excel(path, index=False)
    fir = read_firing(path)
    psi = 4.4482216152605 / 0.0254**2
    assert fir.columns == {"time": "Time (s)", "pressure": "PT (psig)", "thrust": "LC (lbf)"}
    np.testing.assert_allclose(fir.time, t, rtol=1e-12)
    np.testing.assert_allclose(fir.pressure, p * psi + 101325.0, rtol=1e-12)
    np.testing.assert_allclose(fir.thrust, f * 4.4482216152605, rtol=1e-12)
    assert any("units row" in n for n in fir.notes)


def test_units_row_in_brackets_and_a_header_unit_wins(tmp_path):
    t, p, f = _units_frame()
    path = tmp_path / "b.csv"
    frame = pd.DataFrame([["[ms]", "(bar)", "-"], *zip(t * 1e3, p, f)], columns=["time", "pressure (psi)", "thrust_N"])
    frame.to_csv(path, index=False)
    fir = read_firing(path)
    np.testing.assert_allclose(fir.time, t - t[0], rtol=1e-9, atol=1e-12)
    psi = 4.4482216152605 / 0.0254**2
    np.testing.assert_allclose(fir.pressure, p * psi, rtol=1e-12)  # the header's psi, not the row's bar


def test_text_row_that_is_not_units_is_an_error(tmp_path):
    t, p, f = _units_frame()
    path = tmp_path / "c.csv"
    pd.DataFrame([["start", "x", "y"], *zip(t, p, f)], columns=["time_s", "pressure_Pa", "thrust_N"]).to_csv(
        path, index=False)
    from srbfdp.errors import FiringFileError

    with pytest.raises(FiringFileError):
        read_firing(path)
