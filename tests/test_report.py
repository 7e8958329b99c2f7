"""Report folder: tables, summary.json, plots, index.html, atomic writing, decimation."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import ReportExistsError
from srbfdp.io.outputs import OutputError
from srbfdp.report.decimate import decimate_for_plot, decimate_many
from srbfdp.report.html import key_numbers, render_html, verdict_text
from srbfdp.report.plots import analysis_figures
from srbfdp.report.summary import json_safe
from srbfdp.report.tables import hole_area_table, thrust_table
from srbfdp.report.writer import write_analysis_report, write_report
from srbfdp.report.summary import analysis_summary
from srbfdp.results import AnalysisResult, Breach, Calibration, Firing, Reconstruction, ThrustDecomposition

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
        calibration=Calibration(burn_rate_scale=0.99, flow_scale=1.01, flow_scale_sigma=float("nan"), source="self",
                                window_s=(0.3, 0.8)),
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
    assert back["calibration"]["flow_scale_sigma"] is None, "NaN must become null"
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
    undetermined = dict(analysis_summary(make_result(breach=False)), fault_mode="undetermined")
    assert verdict_text(undetermined).startswith("No breach detected in the pressure; the load cell departs")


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
        ".srbfdp-report", "summary.json", "index.html", "hole_area.csv", "hole_area.parquet", "thrust.csv", "thrust.parquet",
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
        "command": "analyze",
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


def test_force_refuses_a_folder_srbfdp_did_not_write(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(OutputError) as exc:
        write_report(out, force=True, **_tiny_parts())
    assert exc.value.exit_code == 2 and "was not written by srbfdp" in str(exc.value), str(exc.value)
    assert file_list(out) == {"old.txt"} and (out / "old.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"], "nothing may be left beside it"


def test_existing_report_replaced_with_force(tmp_path):
    out = tmp_path / "rep"
    write_report(out, **{**_tiny_parts(), "summary": {"schema": "srbfdp.summary/1", "x": 1.0}})
    assert json.loads((out / "summary.json").read_text())["x"] == 1.0
    write_report(out, force=True, **_tiny_parts())
    assert file_list(out) == {".srbfdp-report", "summary.json", "t.csv", "t.parquet", "plots/f.png", "index.html"}, \
        sorted(file_list(out))
    assert json.loads((out / "summary.json").read_text())["x"] is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"], "old and temporary folders must be gone"


def test_force_refuses_an_own_report_with_a_user_file_added(tmp_path):
    out = tmp_path / "rep"
    write_report(out, **_tiny_parts())
    (out / "my_notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="my_notes.txt"):
        write_report(out, force=True, **_tiny_parts())
    assert (out / "my_notes.txt").read_text() == "mine"


def test_force_refuses_another_commands_report(tmp_path):
    out = tmp_path / "rep"
    write_report(out, **_tiny_parts())
    with pytest.raises(OutputError, match="srbfdp analyze"):
        write_report(out, force=True, **{**_tiny_parts(), "command": "predict"})
    assert json.loads((out / ".srbfdp-report").read_text())["command"] == "analyze"


@pytest.mark.parametrize("existing", [False, True])
def test_failure_leaves_no_partial_report(tmp_path, monkeypatch, existing):
    out = tmp_path / "rep"
    if existing:
        write_report(out, **{**_tiny_parts(), "html": "<html>old</html>"})
    parts = _tiny_parts()

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(parts["figures"]["f.png"], "savefig", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_report(out, force=True, **parts)
    names = sorted(p.name for p in tmp_path.iterdir())
    if existing:
        assert names == ["rep"] and (out / "index.html").read_text() == "<html>old</html>", \
            f"old report must survive, got {names}"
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


# ---------------------------------------------------------------- page layout and readability

NBSP = "\u00a0"


def _page(result=None, **summary_changes):
    s = analysis_summary(result or make_result())
    s.update(summary_changes)
    figs = {"pressure.png": b"\x89PNG\r\n\x1a\nfake", "hole_area.png": b"\x89PNG\r\n\x1a\nfake"}
    html = render_html("t", s, figs, s["inputs"], s["versions"], {"hole_area": hole_area_table(make_result())})
    return s, html


@pytest.mark.parametrize(
    ("value", "want"),
    [
        (34893.878959735965, "34,894"),  # whole from 10**4 on, not rounded to 34,890
        (6.0710439177947305, "6.071"),
        (880.54, "880.5"),
        (0.000467595, "0.0004676"),
        (2.2588330676465754e-05, "2.259e-05"),
        (-0.00274221, "-0.002742"),
        (3.214e10, "3.214e+10"),
        (0.0, "0"),
    ],
)
def test_fmt_sig_rounds_to_four_significant_digits(value, want):
    from srbfdp.report.html import fmt_sig

    assert fmt_sig(value) == want, f"expected {want!r}, got {fmt_sig(value)!r}"


def test_sections_in_reading_order():
    _, html = _page()
    order = ['id="verdict"', 'id="key-numbers"', 'id="plots"', 'id="detector"', 'id="calibration"',
             'id="notes"', 'id="tables"', 'id="inputs"', 'id="versions"']
    pos = [html.find(k) for k in order]
    assert all(p >= 0 for p in pos), f"missing sections: {[k for k, p in zip(order, pos) if p < 0]}"
    assert pos == sorted(pos), f"expected sections in the order {order}, got positions {pos}"


def test_verdict_facts_breach():
    from srbfdp.report.html import verdict_facts

    s = analysis_summary(make_result())
    facts = dict(verdict_facts(s))
    assert facts["Onset"].startswith("3.210 s"), f"got {facts['Onset']!r}"
    # 312 mm2 / 645.16 mm2 per in2 = 0.4836 in2; d = sqrt(4 * 312 / pi) = 19.93 mm = 0.7847 in
    area = facts["Max hole area"]
    for part in (f"312.0{NBSP}mm²", f"0.484{NBSP}in²", "at 3.800 s", f"19.9{NBSP}mm", f"0.785{NBSP}in"):
        assert part in area, f"expected {part!r} in {area!r}"
    assert facts["Site"].startswith(f"port_closure, confidence 87{NBSP}%"), f"got {facts['Site']!r}"
    assert f"side_wall 13{NBSP}%" in facts["Site"], f"got {facts['Site']!r}"
    assert facts["Fault mode"] == "case_breach: effective throat grew while the nozzle law did not", facts["Fault mode"]


def test_verdict_box_kinds():
    _, html = _page()
    assert 'class="verdict bad"' in html and ">CASE BREACH<" in html
    nominal = analysis_summary(make_result(breach=False))
    nominal["breach"]["detector"] = {"threshold_sigma": 10.0, "statistic_max": 2.5}
    _, html = _page(make_result(breach=False), breach=nominal["breach"])
    assert 'class="verdict ok"' in html and ">NO BREACH<" in html
    assert "peak statistic 2.5 against the alarm threshold 10 (no alarm)" in html, \
        "a nominal verdict says how far the detector was from its alarm"
    _, html = _page(make_result(breach=False), fault_mode="nozzle_anomaly", fault_mode_reason="the throat grew")
    assert 'class="verdict warn"' in html and "NO CASE BREACH — nozzle anomaly" in html
    assert "nozzle_anomaly: the throat grew" in html
    # the load cell departs as a forward jet would: not "no case breach"
    _, html = _page(make_result(breach=False), fault_mode="undetermined", fault_mode_reason="a hole at port_closure")
    assert 'class="verdict warn"' in html and "UNDETERMINED — NO BREACH IN THE PRESSURE, CHECK THE MOTOR" in html
    assert "NO CASE BREACH" not in html


def test_max_hole_fraction_of_throat_in_summary():
    s = analysis_summary(make_result())
    # make_result: s_t = 1.1e-3 + 1e-5 t [m2]; max 312e-6 m2 at 3.8 s -> 312e-6 / 1.138e-3 = 0.2742
    got = s["breach"]["max_hole_fraction_of_throat"]
    assert got == pytest.approx(312e-6 / 1.138e-3, rel=2e-4), f"expected 0.2742, got {got}"
    assert "max_hole_fraction_of_throat" in s["units"]


def test_key_numbers_hole_rows_and_thrust_in_newtons():
    rows = {label: (si, us) for label, si, us in key_numbers(analysis_summary(make_result()))}
    assert rows["Max hole area"] == ("312.0 mm²", "0.484 in²"), f"got {rows['Max hole area']}"
    assert rows["Equivalent hole diameter"] == ("19.9 mm", "0.785 in"), f"got {rows['Equivalent hole diameter']}"
    assert rows["Max hole area / nozzle throat"][0] == f"27.4{NBSP}%", f"got {rows['Max hole area / nozzle throat']}"
    rows = {label: (si, us) for label, si, us in key_numbers({"peak_thrust_measured_N": 4448.2216152605})}
    assert rows["Peak thrust (measured)"] == ("4,448 N", "1,000 lbf"), f"got {rows['Peak thrust (measured)']}"
    nominal = {label for label, _, _ in key_numbers(analysis_summary(make_result(breach=False)))}
    assert "Max hole area" not in nominal and "Largest hole-area estimate (not significant)" in nominal, nominal


def _calibration_with_baseline():
    return {
        "source": "nominal firing a.csv", "window_s": None,
        "burn_rate_scale": 1.0, "flow_scale": 0.9996, "flow_scale_sigma": 0.0003, "thrust_scale": 1.0231,
        "meaning": {"flow_scale": "nominal s_et/s_t"},
        "notes": ["one sister only"],
        "per_firing": [{"source": "a.csv", "window_s": [0.128, 9.774], "burn_rate_scale": 0.9996,
                        "flow_scale": 0.9996, "flow_scale_sigma": 0.0003, "thrust_scale": 1.0231}],
        "baseline": {"sources": ["a.csv"], "web_m": [0.000533, 0.037588], "correction_range": [0.99950, 0.99957],
                     "spread_max": 0.0013088, "smoother": "cubic smoothing spline"},
    }


def test_calibration_view_readable():
    from srbfdp.report.html import calibration_view

    view = calibration_view(_calibration_with_baseline())
    rows = {label: (value, meaning) for label, value, meaning in view["rows"]}
    flow = ("×0.9996 ± 0.0003 (−0.04 %)".replace(" ", NBSP), "nominal s_et/s_t")
    assert rows["Flow scale"] == flow, f"got {rows['Flow scale']}"
    assert rows["Thrust scale"][0] == f"×1.0231{NBSP}(+2.31{NBSP}%)", f"got {rows['Thrust scale']}"
    assert rows["Burn-rate scale"][0] == f"×1.0000{NBSP}(0.00{NBSP}%)", f"got {rows['Burn-rate scale']}"
    assert rows["Window"][0] == "whole burn", f"got {rows['Window']}"
    assert view["per_firing"][0]["window"] == "0.128 – 9.774 s", f"got {view['per_firing'][0]}"
    base = dict(view["baseline"])
    # 0.533 mm = 0.0210 in, 37.588 mm = 1.480 in
    assert base["Web covered"] == "0.53 – 37.59 mm (0.021 – 1.480 in)", f"got {base['Web covered']!r}"
    assert base["Correction k(R)"] == "0.99950 – 0.99957", f"got {base['Correction k(R)']!r}"
    assert base["Largest spread of k(R)"] == f"0.131{NBSP}%", f"got {base['Largest spread of k(R)']!r}"
    assert view["notes"] == ["one sister only"] and view["extra"] == [], view


def test_calibration_rendered_as_table_not_json():
    _, html = _page(calibration=_calibration_with_baseline())
    section = html[html.find('id="calibration"'):html.find('id="notes"')]
    assert 'id="baseline"' in section and "Baseline k(R)" in section, "the baseline entry must be shown"
    assert "Sister firings" in section and "cubic smoothing spline" in section
    assert "{" not in section and "&#34;" not in section, "calibration must not be raw JSON"
    assert "×0.9996" in section


def test_table_preview_rows_at_events():
    from srbfdp.report.html import _preview

    s = analysis_summary(make_result())
    p = _preview(hole_area_table(make_result()), s)
    labelled = [e for e in p["events"] if e]
    # ignition 0.2 s, onset 3.21 s, max 3.8 s and burnout 3.8 s (same row)
    assert labelled == ["ignition", "breach onset", "max hole area, burnout"], f"got {labelled}"
    assert len(p["rows"]) == 8, f"expected 8 rows, got {len(p['rows'])}"
    times = [float(r[0]) for r in p["rows"]]
    assert times == sorted(times), f"rows must run in time, got {times}"


def test_page_offline_and_wraps_long_text():
    long_note = "x" * 400
    s, html = _page(notes=[long_note, "second"])
    assert "http://" not in html and "https://" not in html, "no network reference may remain"
    assert "url(" not in html and "@import" not in html, "no stylesheet may load anything"
    assert f"<li>{long_note}</li>" in html and "<li>second</li>" in html, "notes are a list"
    style = html[html.find("<style>"):html.find("</style>")]
    assert re.search(r"ul\.notes li \{[^}]*overflow-wrap: anywhere", style), "long notes must wrap"
    assert re.search(r"\.scroll \{[^}]*overflow-x: auto", style), "wide tables scroll inside their box"
    tables = re.findall(r"(<div class=\"scroll\">\s*)?<table class=\"data\">", html)
    assert tables and all(t for t in tables), "every data table preview sits in a scroll box"
    assert re.search(r"figure img \{[^}]*max-width: 100%", style), "plots shrink to the page"


def test_inputs_not_repeated():
    _, html = _page()
    section = html[html.find('id="inputs"'):html.find('id="versions"')]
    assert section.count("firings/demo_&lt;1&gt;.csv") == 1, "the firing path must be listed once under Inputs"
    assert "subscale-demo" in section, "the motor name stays"


def test_plots_band_and_model_only_inside_the_window():
    from matplotlib.collections import PolyCollection

    from dataclasses import replace

    r = make_result()
    rec = r.reconstruction  # a band that is finite outside the window too, as the reconstruction gives it
    r = replace(r, reconstruction=replace(rec, hole_area_lo=np.nan_to_num(rec.hole_area_lo, nan=-5e-4),
                                          hole_area_hi=np.nan_to_num(rec.hole_area_hi, nan=5e-4)))
    figs = analysis_figures(r)
    t0, t1 = 0.2, 3.8  # make_result: active for 0.2 <= t <= 3.8 (within one sample)
    step = 4.0 / 399
    ax = figs["hole_area.png"].axes[0]
    bands = [c for c in ax.collections if isinstance(c, PolyCollection) and c.get_label() == "uncertainty band"]
    assert len(bands) == 1, f"expected one band, got {len(bands)}"
    xs = np.concatenate([p.vertices[:, 0] for p in bands[0].get_paths()])
    assert xs.min() >= t0 - step and xs.max() <= t1 + step, f"band spans {xs.min():.3f}-{xs.max():.3f} s"
    ax = figs["pressure.png"].axes[0]
    model = [ln for ln in ax.get_lines() if ln.get_label() == "nominal model"]
    assert len(model) == 1, "one labelled model line"
    x = np.asarray(model[0].get_xdata(), float)
    assert x.min() >= t0 - step and x.max() <= t1 + step, f"model drawn over {x.min():.3f}-{x.max():.3f} s"


def test_other_summary_keys_grouped():
    s = analysis_summary(make_result())
    s.update({"window_s": 0.1, "n_windows": 103, "prediction": {"at_s": 6.0, "model": "disk_edge"}})
    html = render_html("t", s, {}, s["inputs"], s["versions"])
    assert html.count('id="results"') == 1 and "n_windows" in html, "scalars share one table"
    assert "prediction.at_s" in html and "<h2>Prediction</h2>" in html, "a mapping keeps its own section"


def test_detector_rows_labelled_with_units():
    from srbfdp.report.html import detector_rows

    det = {"name": "cusum", "threshold_sigma": 10.0, "min_breach_fraction_of_throat": 0.02, "block_s": 0.05356,
           "alarm_s": 4.365, "overpressure_alarm_s": None,
           "fault_mode_chi2": {"nozzle_anomaly": 56281.77, "burn_area_anomaly": None}}
    rows = {label: (value, key) for label, value, key in detector_rows(det)}
    assert rows["Alarm threshold"] == ("10 σ", "threshold_sigma"), f"got {rows['Alarm threshold']}"
    assert rows["Smallest breach sought"][0] == f"2{NBSP}% of the throat", f"got {rows['Smallest breach sought']}"
    assert rows["Block length"][0] == "53.6 ms", f"got {rows['Block length']}"  # 0.05356 s
    assert rows["Alarm"][0] == "4.365 s" and rows["Overpressure alarm (s_et below s_t)"][0] == "none"
    chi2 = rows["χ² of nozzle_anomaly"]
    assert chi2 == ("56,282", "fault_mode_chi2.nozzle_anomaly"), f"got {chi2}"
    assert rows["χ² of burn_area_anomaly"][0] == "not tested"
    assert "name" not in {key for _, _, key in detector_rows(det)}, "the name is shown as the heading"


# ---------------------------------------------------------------- a hole area is never negative (issue 15)


def _negative_nominal():
    """A nominal result whose raw reconstruction reads below zero, as real nominal firings do:
    the band reaches -1500 mm^2 inside the window and -600 mm^2 is held after it."""
    from dataclasses import replace

    r = make_result(breach=False)
    rec = r.reconstruction
    t = np.asarray(rec.time)
    sh = np.where(rec.active, -100e-6 * np.sin(np.pi * (t - 0.2) / 3.6), np.nan)
    sh = np.where(t > 3.8, -600e-6, sh)  # held after the window
    lo = np.where(rec.active, sh - 1400e-6 * (t / 4.0), np.nan)
    hi = np.where(rec.active, sh + 30e-6, np.nan)
    rec = replace(rec, hole_area=sh, hole_area_lo=lo, hole_area_hi=hi)
    det = {"name": "cusum", "threshold_sigma": 10.0, "min_breach_fraction_of_throat": 0.02, "statistic_max": 0.0,
           "alarm_s": None}
    return replace(r, reconstruction=rec, breach=replace(r.breach, detector=det, max_hole_area_m2=-40e-6),
                   inputs={**r.inputs, "throat_area_m2": 1.1e-3})


def test_hole_plot_clips_band_and_held_value_and_draws_the_threshold():
    from matplotlib.collections import PolyCollection

    r = _negative_nominal()
    assert np.nanmin(r.reconstruction.hole_area_lo) < -1.3e-3, "the fixture must read well below zero"
    ax = analysis_figures(r)["hole_area.png"].axes[0]
    band = [c for c in ax.collections if isinstance(c, PolyCollection) and c.get_label() == "uncertainty band"]
    ys = np.concatenate([p.vertices[:, 1] for p in band[0].get_paths()])
    assert ys.min() >= 0.0, f"the band must be clipped at 0 mm2, reaches {ys.min():.1f}"
    lines = {ln.get_label(): np.asarray(ln.get_ydata(), float) for ln in ax.get_lines()}
    held = lines["held after the window"]
    assert held.size and np.all(held == 0.0), f"the held -600 mm2 must be drawn at 0, got {np.unique(held)}"
    assert np.nanmin(lines["hole area sₕ"]) >= 0.0
    # threshold delta * s_t0 = 0.02 * 1.1e-3 m2 = 22 mm2
    thr = [y for label, y in lines.items() if label.startswith("breach threshold")]
    assert len(thr) == 1 and np.allclose(thr[0], 22.0), f"expected one threshold line at 22 mm2, got {thr}"
    assert ax.get_ylim()[0] > -0.05 * ax.get_ylim()[1], f"the axis starts at 0, got {ax.get_ylim()}"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    note = [x for x in labels if x.startswith("raw below 0")]
    # raw minimum inside the window: lo at t = 3.8 s: -100 sin(pi 3.6/3.6) - 1400 * 0.95 = -1330 mm2 (about)
    assert note and "no hole" in note[0], f"the legend must say what a negative reading means, got {labels}"
    got = float(re.search(r"to (-[\d.,]+)", note[0]).group(1).replace(",", ""))
    assert got == pytest.approx(np.nanmin(np.where(r.reconstruction.active, r.reconstruction.hole_area_lo, np.nan)) * 1e6,
                                rel=1e-2), note[0]


def test_page_shows_clipped_values_and_says_what_negative_means():
    from srbfdp.report.html import hole_area_view

    r = _negative_nominal()
    s = analysis_summary(r)
    table = hole_area_table(r)
    assert np.nanmin(table["hole_area_lo_m2"]) < -1.3e-3 and table["hole_area_m2"][-1] == pytest.approx(-600e-6), \
        "the table keeps the raw signed reconstruction"
    view = hole_area_view(s, table)
    assert view["threshold_m2"] == pytest.approx(22e-6) and view["held_m2"] == pytest.approx(-600e-6)
    html = render_html("t", s, {"hole_area.png": b"\x89PNG\r\n\x1a\nfake"}, s["inputs"], s["versions"],
                       {"hole_area": table})
    rows = {label: (si, us) for label, si, us in key_numbers(s, view)}
    assert rows["Hole area held after the window"][0] == "0 mm² (raw -600.0)", rows["Hole area held after the window"]
    assert rows["Largest hole-area estimate (not significant)"] == ("0 mm²", "0 in²"), "clipped at 0"
    assert rows["Breach threshold (δ s_t0)"][0] == "22.00 mm²", rows["Breach threshold (δ s_t0)"]
    note = re.search(r'<p class="truth" id="hole-note">(.*?)</p>', html, re.S)
    assert note, "the page must carry the note under the hole plot"
    text = note.group(1)
    assert "never negative" in text and "no hole" in text and "below the calibrated nominal" in text, text
    assert f"-600.0{NBSP}mm²" in text, f"the held raw value is named: {text}"
    facts = dict(re.findall(r"<dt>(.*?)</dt><dd>(.*?)</dd>", html))
    assert facts["Onset"] == "none (no breach)", facts
    assert facts["Hole area"] == f"largest estimate 0{NBSP}mm², below the breach threshold 22.00{NBSP}mm²", facts
    header = html[html.find('<table class="data">'):]
    header = header[:header.find("</thead>")]
    for col in ("hole_area_m2", "hole_area_lo_m2", "hole_area_hi_m2"):
        assert f'class="signed"' in header and f"<code>{col}</code>*" in header, f"{col} must carry the column note"
    assert "* hole_area_m2, hole_area_lo_m2, hole_area_hi_m2: raw signed reconstruction" in html


def test_page_without_negative_readings_has_no_clipping_note():
    from srbfdp.report.html import hole_area_view

    r = make_result(breach=True)  # s_h >= 0 and lo = s_h - 20 mm2: only the band dips below 0
    view = hole_area_view(analysis_summary(r), hole_area_table(r))
    assert view["raw_min_m2"] == pytest.approx(-20e-6) and "band reaches" in view["note"]
    from dataclasses import replace

    rec = r.reconstruction
    r2 = replace(r, reconstruction=replace(rec, hole_area_lo=np.abs(rec.hole_area_lo)))
    assert hole_area_view(analysis_summary(r2), hole_area_table(r2))["note"] is None, "nothing negative: no note"


def test_plots_in_the_units_of_the_file():
    from dataclasses import replace

    r = make_result()
    f = replace(r.firing, units={"time": "s", "pressure": "psig", "thrust": "lbf"})
    r = replace(r, firing=f, inputs={**r.inputs, "ambient_pressure_Pa": 101325.0, "throat_area_m2": 1.1e-3})
    figs = analysis_figures(r)
    ax = figs["pressure.png"].axes[0]
    assert ax.get_ylabel() == "pressure, gauge [psi]", ax.get_ylabel()
    measured = [ln for ln in ax.get_lines() if ln.get_label() == "measured"][0]
    want = (np.max(r.firing.pressure) - 101325.0) / PSI  # gauge psi
    assert np.max(measured.get_ydata()) == pytest.approx(want, rel=1e-9), "gauge psi: p minus the ambient, / psi"
    assert figs["thrust.png"].axes[0].get_ylabel() == "thrust [lbf]"
    hole = figs["hole_area.png"].axes[0]
    assert hole.get_ylabel() == "hole area [in²]", hole.get_ylabel()
    sh = [ln for ln in hole.get_lines() if ln.get_label() == "hole area sₕ"][0]
    rec = r.reconstruction  # largest s_h inside the window: about 312 mm2 x 1.8 / 2 = 280.8 mm2 = 0.4352 in2 (last active sample)
    want = np.nanmax(np.where(rec.active, rec.hole_area, np.nan)) / 0.0254**2
    assert np.nanmax(sh.get_ydata()) == pytest.approx(want, rel=1e-9) and want == pytest.approx(0.4352, rel=2e-3)
    # a file in SI stays SI: MPa absolute, N, mm2
    r_si = replace(r, firing=replace(f, units={"time": "s", "pressure": "Pa", "thrust": "N"}))
    figs = analysis_figures(r_si)
    assert figs["pressure.png"].axes[0].get_ylabel() == "pressure, absolute [MPa]"
    assert figs["thrust.png"].axes[0].get_ylabel() == "thrust [N]"
    assert figs["hole_area.png"].axes[0].get_ylabel() == "hole area [mm²]"


def test_onset_and_threshold_marked_on_a_breach():
    from dataclasses import replace

    r = make_result()
    r = replace(r, breach=replace(r.breach, detector={**r.breach.detector, "min_breach_fraction_of_throat": 0.02}),
                inputs={**r.inputs, "throat_area_m2": 1.1e-3})
    figs = analysis_figures(r)
    for name in ("pressure.png", "hole_area.png", "thrust.png"):
        labels = [ln.get_label() for ln in figs[name].axes[0].get_lines()]
        assert "breach onset 3.210 s" in labels, f"{name}: onset not marked, got {labels}"
    assert figs["hole_area.png"].axes[0].get_title().endswith("breach at 3.210 s")
    excess = figs["residuals.png"].axes[1]
    level = [ln for ln in excess.get_lines() if ln.get_label() == "breach threshold"]
    # 100 * 0.02 * 1.1e-3 / s_t, s_t = 1.1e-3 + 1e-5 t: 2 % at t = 0, 1.96 % at 4 s
    assert level and 1.9 < np.nanmin(level[0].get_ydata()) <= np.nanmax(level[0].get_ydata()) <= 2.0, \
        "the excess panel carries the threshold as a percentage of the throat"


def test_responsive_css_for_a_phone():
    _, html = _page()
    style = html[html.find("<style>"):html.find("</style>")]
    media = re.search(r"@media \(max-width: (\d+)px\) \{(.*?)\n  \}", style, re.S)
    assert media and int(media.group(1)) >= 390, "a media query for narrow screens"
    assert "grid-template-columns: minmax(0, 1fr)" in media.group(2), "verdict labels stack on a phone"
    assert re.search(r"(^|\n)\s*img \{[^}]*max-width: 100%", style), "every image shrinks to the page"
    # every table sits in a scroll box, so no table widens the page body
    bare = re.findall(r"(?<!<div class=\"scroll\">\n)<table", html)
    assert bare == [], f"{len(bare)} table(s) outside a scroll box"


def test_the_nozzle_block_reads_as_sentences_not_json():
    """The load cell's throat steps and growth (summary.json ``nozzle``) on the page: in per cent,
    seconds and milliseconds, not as the raw block; nothing when the block says nothing."""
    from srbfdp.report.nozzle_view import nozzle_view

    nozzle = {"throat_steps": [{"time_s": 2.890685, "fraction_of_throat": 0.09634, "sigma": 0.0153, "width_s": 0.0625,
                                "z": 41.0}],
              "throat_growth": {"departure_fraction": 0.0413, "tolerance_fraction": 0.0252, "law_growth_fraction": 0.0141,
                                "span_s": [3.8, 8.3], "anomalous": True}}
    rows = nozzle_view(nozzle)
    assert rows[0][:2] == ("Throat step", "+9.6% ± 1.5% of the throat area at 2.891 s (over 62 ms)"), rows[0]
    assert rows[1][:2] == ("Throat growth beyond the ablation law",
                           "+4.1% of the area from 3.80 to 8.30 s (beyond ±2.5%; the law itself +1.4%)"), rows[1]
    assert nozzle_view({"throat_steps": [], "throat_growth": None}) is None and nozzle_view(None) is None
    _, html = _page(nozzle=nozzle)
    assert "Nozzle throat from the load cell" in html and "+9.6% ± 1.5% of the throat area at 2.891 s" in html
    assert "fraction_of_throat" not in html, "the raw block is not shown beside its rows"
