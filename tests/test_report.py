"""Report folder: tables, summary.json, plots, index.html, atomic writing, decimation."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import ReportExistsError
from srbfdp.report.decimate import decimate_for_plot, decimate_many
from srbfdp.report.html import key_numbers, render_html, verdict_text
from srbfdp.report.plots import analysis_figures
from srbfdp.report.summary import json_safe
from srbfdp.report.tables import hole_area_table, thrust_table
from srbfdp.report.writer import write_analysis_report, write_report
from srbfdp.report.summary import analysis_summary
from srbfdp.results import AnalysisResult, Breach, Firing, Reconstruction, ThrustDecomposition

HOLE_COLS = [
    "time_s",
    "pressure_Pa",
    "web_m",
    "burn_area_m2",
    "nozzle_throat_area_m2",
    "effective_throat_area_m2",
    "hole_area_m2",
    "hole_area_lo_m2",
    "hole_area_hi_m2",
]
THRUST_COLS = ["time_s", "thrust_measured_N", "thrust_nozzle_N", "thrust_hole_N", "thrust_axial_model_N"]
SUMMARY_KEYS = {
    "schema", "firing", "motor", "method", "ignition_s", "burnout_s", "total_impulse_Ns", "fault_mode",
    "fault_mode_reason", "breach", "calibration", "notes", "inputs", "versions", "units",
}
BREACH_KEYS = {
    "detected", "onset_s", "max_hole_area_m2", "time_of_max_s", "site", "site_confidence", "site_scores", "detector",
}
PSI = 6894.757293168361  # Pa, 1 lbf / in^2 (NIST SP 811)


def make_result(with_thrust: bool = True, breach: bool = True, n: int = 400) -> AnalysisResult:
    t = np.linspace(0.0, 4.0, n)
    active = (t >= 0.2) & (t <= 3.8)
    p = np.where(active, 6.0e6 + 0.5e6 * np.sin(t), 1.01325e5)
    st = np.full(n, 1.1e-3) + 1e-5 * t
    sh = np.where(t > 2.0, 312e-6 * (t - 2.0) / 2.0, 0.0) if breach else np.zeros(n)
    sh = np.where(active, sh, np.nan)
    rec = Reconstruction(
        time=t,
        pressure=p,
        web=0.005 * t,
        burn_area=0.3 + 0.01 * t,
        free_volume=0.003 + 1e-4 * t,
        nozzle_throat_area=st,
        effective_throat_area=st + np.nan_to_num(sh),
        hole_area=sh,
        hole_area_lo=sh - 20e-6,
        hole_area_hi=sh + 20e-6,
        pressure_model=np.where(active, 6.0e6 + 0.45e6 * np.sin(t), 1.01325e5),
        method="quasi-steady",
        active=active,
    )
    nozzle = np.where(active, 9.0e3, 0.0)
    hole = np.nan_to_num(sh) * p * 1.2
    measured = nozzle - hole + 10.0 if with_thrust else None
    th = ThrustDecomposition(time=t, nozzle=nozzle, hole=hole, axial_model=nozzle - hole, measured=measured,
                             site="port_closure" if breach else None)
    firing = Firing(time=t, pressure=p, thrust=measured, source="firings/demo_<1>.csv", notes=("a note & more",))
    b = Breach(
        detected=breach,
        onset_s=3.21 if breach else None,
        max_hole_area_m2=312e-6 if breach else 0.0,
        time_of_max_s=3.8 if breach else None,
        site="port_closure" if breach else None,
        site_confidence=np.float64(0.87) if breach else None,
        site_scores={"port_closure": np.float64(0.87), "side_wall": np.float32(0.13)} if breach else {},
        detector={"name": "cusum", "threshold": 5.0, "statistic_max": np.float64(np.inf)},
    )
    return AnalysisResult(
        firing=firing,
        motor_name="subscale-demo",
        motor_source="firings/motor.yaml",
        method="quasi-steady",
        reconstruction=rec,
        thrust=th,
        breach=b,
        fault_mode="case_breach" if breach else "nominal",
        fault_mode_reason="effective throat grew while the nozzle law did not" if breach else "no excess",
        ignition_s=0.2,
        burnout_s=3.8,
        total_impulse_Ns=np.float64(32000.0),
        calibration={"a_ref": {"before": 7.0e-3, "after": 7.1e-3}, "nan_value": float("nan")},
        notes=("a note & more", "<script>alert(1)</script>"),
        inputs={"firing": "firings/demo_<1>.csv", "options": {"method": "quasi-steady", "force": False}},
    )


def file_list(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}


# ---------------------------------------------------------------- tables


def test_hole_area_table_columns_exact():
    df = hole_area_table(make_result())
    assert list(df.columns) == HOLE_COLS, f"expected {HOLE_COLS}, got {list(df.columns)}"
    assert len(df) == 400, f"expected 400 rows, got {len(df)}"


@pytest.mark.parametrize("with_thrust", [True, False])
def test_thrust_table_columns_exact(with_thrust):
    df = thrust_table(make_result(with_thrust=with_thrust))
    want = THRUST_COLS if with_thrust else [c for c in THRUST_COLS if c != "thrust_measured_N"]
    assert list(df.columns) == want, f"expected {want}, got {list(df.columns)}"


# ---------------------------------------------------------------- summary


def test_summary_schema_and_json_safe():
    s = analysis_summary(make_result(), versions={"extra": "1"})
    assert s["schema"] == "srbfdp.summary/1", f"expected schema srbfdp.summary/1, got {s['schema']}"
    missing = SUMMARY_KEYS - set(s)
    assert not missing, f"summary misses {missing}"
    assert BREACH_KEYS <= set(s["breach"]), f"breach misses {BREACH_KEYS - set(s['breach'])}"
    for k in ("python", "numpy", "scipy", "pandas", "srbfdp", "extra"):
        assert k in s["versions"], f"versions misses {k}"
    assert s["units"]["time"] == "s" and s["units"]["pressure"] == "Pa"
    text = json.dumps(s, allow_nan=False)  # raises on NaN/inf or numpy types
    back = json.loads(text)
    assert back["breach"]["detector"]["statistic_max"] is None, "inf must become null"
    assert back["calibration"]["nan_value"] is None, "NaN must become null"
    assert type(back["breach"]["site_confidence"]) is float
    assert back["notes"] == ["a note & more", "<script>alert(1)</script>"], f"notes deduplicated in order, got {back['notes']}"


def test_json_safe_types():
    got = json_safe({"a": np.int64(3), "b": np.array([1.0, np.nan]), "c": (np.bool_(True),), "d": Path("x")})
    assert got == {"a": 3, "b": [1.0, None], "c": [True], "d": "x"}, f"got {got}"


# ---------------------------------------------------------------- html


def test_verdict_text_breach_and_nominal():
    s = analysis_summary(make_result(breach=True))
    v = verdict_text(s)
    # 312e-6 m2 = 312 mm2; / 645.16 mm2 per in2 = 0.4836 in2
    assert v.startswith("Case breach detected at 3.21 s, max hole area 312 mm² (0.48 in²)"), f"got {v!r}"
    assert verdict_text(analysis_summary(make_result(breach=False))) == "No breach detected"


def test_key_numbers_us_units():
    rows = {label: (si, us) for label, si, us in key_numbers({"peak_pressure_Pa": 1000 * PSI, "total_impulse_Ns": 4448.2216152605})}
    assert rows["Peak chamber pressure"] == ("6.895 MPa", "1,000 psi"), f"got {rows['Peak chamber pressure']}"
    assert rows["Total impulse"][1] == "1,000 lbf s", f"got {rows['Total impulse']}"


def test_html_self_contained_and_escaped():
    s = analysis_summary(make_result())
    png = b"\x89PNG\r\n\x1a\nfake"
    html = render_html("t <x>", s, {"a.png": png}, s["inputs"], s["versions"], {"thrust": thrust_table(make_result())})
    assert "data:image/png;base64,iVBORw0KGgpmYWtl" in html, "figure must be inline as a data URI"
    assert "<script>alert(1)</script>" not in html, "notes must be escaped"
    assert "&lt;script&gt;" in html
    assert "Case breach detected at 3.21 s" in html
    assert "case_breach" in html and "effective throat grew" in html


# ---------------------------------------------------------------- writer


@pytest.mark.parametrize("with_thrust", [True, False])
def test_write_analysis_report_folder(tmp_path, with_thrust):
    out = tmp_path / "reports" / "demo"  # parents do not exist yet
    got = write_analysis_report(make_result(with_thrust=with_thrust), out)
    assert got == out.absolute(), f"expected {out}, got {got}"
    want = {
        "summary.json", "index.html", "hole_area.csv", "hole_area.parquet", "thrust.csv", "thrust.parquet",
        "plots/pressure.png", "plots/hole_area.png", "plots/thrust.png", "plots/residuals.png",
    }
    assert file_list(out) == want, f"expected {sorted(want)}, got {sorted(file_list(out))}"
    assert sorted(p.name for p in out.parent.iterdir()) == ["demo"], "no temporary folder may remain"

    for stem, cols in (("hole_area", HOLE_COLS), ("thrust", THRUST_COLS)):
        if not with_thrust and stem == "thrust":
            cols = [c for c in cols if c != "thrust_measured_N"]
        csv = pd.read_csv(out / f"{stem}.csv")
        pq = pd.read_parquet(out / f"{stem}.parquet")
        assert list(csv.columns) == cols, f"{stem}.csv: expected {cols}, got {list(csv.columns)}"
        assert list(pq.columns) == cols, f"{stem}.parquet: expected {cols}, got {list(pq.columns)}"
        # CSV floats are written shortest-round-trip ("9000" for 9000.0): compare as float64, exactly
        pd.testing.assert_frame_equal(csv.astype("float64"), pq, check_exact=True)
        assert all(str(t) == "float64" for t in pq.dtypes), f"parquet columns must be float64, got {pq.dtypes.to_dict()}"

    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary), f"summary.json misses {SUMMARY_KEYS - set(summary)}"
    assert summary["schema"] == "srbfdp.summary/1"

    for png in out.glob("plots/*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{png.name} is not a PNG"

    html = (out / "index.html").read_text()
    uris = re.findall(r'<img src="data:image/png;base64,', html)
    assert len(uris) == 4, f"expected 4 inline images, got {len(uris)}"
    external = re.findall(r'(?:src|href)\s*=\s*"(?!data:)([^"]*)"', html)
    assert external == [], f"expected no external src/href, got {external}"
    assert "<link" not in html and "<script" not in html


def _tiny_parts():
    import matplotlib.figure

    fig = matplotlib.figure.Figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [0, 1])
    return {
        "summary": {"schema": "srbfdp.summary/1", "x": float("nan")},
        "tables": {"t": pd.DataFrame({"time_s": [0.0, 1.0]})},
        "figures": {"f.png": fig},
        "html": "<html>new</html>",
    }


def test_existing_report_not_replaced_without_force(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(ReportExistsError) as exc:
        write_report(out, **_tiny_parts())
    msg = str(exc.value)
    assert "rep" in msg and "use --force to replace it" in msg, f"got {msg!r}"
    assert exc.value.exit_code == 2
    assert file_list(out) == {"old.txt"} and (out / "old.txt").read_text() == "old", "old report must be intact"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"], "nothing may be written beside it"
    with pytest.raises(ReportExistsError):
        write_analysis_report(make_result(), out)


def test_existing_report_replaced_with_force(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "old.txt").write_text("old")
    write_report(out, force=True, **_tiny_parts())
    assert file_list(out) == {"summary.json", "t.csv", "t.parquet", "plots/f.png", "index.html"}, sorted(file_list(out))
    assert json.loads((out / "summary.json").read_text())["x"] is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"], "old and temporary folders must be gone"


@pytest.mark.parametrize("existing", [False, True])
def test_failure_leaves_no_partial_report(tmp_path, monkeypatch, existing):
    out = tmp_path / "rep"
    if existing:
        out.mkdir()
        (out / "old.txt").write_text("old")
    parts = _tiny_parts()

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(parts["figures"]["f.png"], "savefig", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_report(out, force=True, **parts)
    names = sorted(p.name for p in tmp_path.iterdir())
    if existing:
        assert names == ["rep"] and file_list(out) == {"old.txt"}, f"old report must survive, got {names}"
    else:
        assert names == [], f"expected no target and no temp folder, got {names}"


# ---------------------------------------------------------------- plots and decimation


def test_figures_have_labels_and_no_more_than_n_out_points():
    n = 1_200_000
    figs = analysis_figures(make_result(n=n))
    assert set(figs) == {"pressure.png", "hole_area.png", "thrust.png", "residuals.png"}
    for name, fig in figs.items():
        for ax in fig.axes:
            for line in ax.get_lines():
                assert len(line.get_xdata()) <= 4000, f"{name}: a line has {len(line.get_xdata())} points"
        main = fig.axes[0]
        assert main.get_xlabel() == "time [s]" or name == "residuals.png", f"{name}: xlabel {main.get_xlabel()!r}"
        assert "[" in main.get_ylabel() and main.get_title(), f"{name}: ylabel/title missing"


def test_decimate_keeps_extremes_on_1_2m_points():
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 12.0, 1_200_000)
    y = np.sin(x) + rng.normal(0.0, 0.05, x.size)
    y[777_777] = 9.0  # a lone spike must survive
    y[123_456] = -9.0
    xo, yo = decimate_for_plot(x, y, n_out=4000)
    assert xo.size == yo.size <= 4000, f"expected <= 4000 points, got {xo.size}"
    assert yo.max() == 9.0 and yo.min() == -9.0, f"expected extremes +-9, got {yo.min()}, {yo.max()}"
    assert np.all(np.diff(xo) > 0), "x must stay increasing"


def test_decimate_short_and_nan_series():
    x = np.arange(10.0)
    y = np.where(x > 6, np.nan, x)
    xo, yo = decimate_for_plot(x, y, n_out=4000)
    np.testing.assert_array_equal(xo, np.arange(7.0), err_msg="short series kept whole, NaN dropped")
    idx = decimate_many(np.arange(1e5), [np.sin(np.arange(1e5)), np.cos(np.arange(1e5))], n_out=1000)
    assert idx.size <= 1000, f"expected <= 1000 common indices, got {idx.size}"


def test_decimate_stride_fallback(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "tsdownsample", None)  # import fails
    x = np.linspace(0.0, 1.0, 100_000)
    y = x**2
    xo, yo = decimate_for_plot(x, y, n_out=500)
    assert xo.size <= 500, f"expected <= 500 points, got {xo.size}"
    assert yo[0] == 0.0 and yo[-1] == 1.0, f"expected ends 0 and 1, got {yo[0]}, {yo[-1]}"
