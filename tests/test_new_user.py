"""What a new user hit (issue 15, item 6), each as it was seen."""

from __future__ import annotations

import json
import shutil

from srbfdp.cli import main


def test_batch_motor_is_the_design_of_firings_without_one(capsys, tmp_path, monkeypatch, small_firing, demo_design):
    """batch said "give one with --motor" but had no --motor."""
    camp = tmp_path / "camp"
    camp.mkdir()
    shutil.copyfile(small_firing.csv, camp / "bare.csv")  # no design beside it
    monkeypatch.chdir(tmp_path)
    assert main(["batch", str(camp), "--out", "r1", "--jobs", "1", "--no-plots"]) == 0
    rows = json.loads((tmp_path / "r1" / "batch_summary.json").read_text())["rows"]
    assert rows[0]["status"] == "error" and "--motor" in rows[0]["error"], rows[0]
    assert main(["batch", str(camp), "--out", "r2", "--jobs", "1", "--no-plots", "--motor", str(demo_design)]) == 0
    rows = json.loads((tmp_path / "r2" / "batch_summary.json").read_text())["rows"]
    assert rows[0]["status"] == "ok" and rows[0]["breach_detected"] is False, rows[0]
    capsys.readouterr()
    assert main(["batch", str(camp), "--out", "r3", "--motor", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml" in capsys.readouterr().err


def test_calibrate_takes_the_design_beside_the_firing(capsys, tmp_path, monkeypatch, copy_firing):
    """calibrate alone required --motor."""
    firing = copy_firing("nominal.csv")
    monkeypatch.chdir(tmp_path)
    rc = main(["calibrate", str(firing), "--out", "cal/calibrated.yaml"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert (tmp_path / "cal" / "calibrated.yaml").is_file(), "the folder of --out is made as needed"


def test_predict_on_a_nominal_firing_scores_against_no_hole(capsys, tmp_path, monkeypatch, copy_firing):
    """predict on a nominal firing scored its own noise estimate as the truth."""
    firing = copy_firing("nominal.csv")
    monkeypatch.chdir(tmp_path)
    rc = main(["predict", str(firing), "--at", "5s", "--to", "7s", "--samples", "50"])
    assert rc == 0, capsys.readouterr().err
    ev = json.loads((tmp_path / "reports" / "nominal-predict" / "summary.json").read_text())["prediction"]["evaluation"]
    assert ev["available"] and ev["hole_area_truth_m2"] == 0.0, ev
    assert ev["truth"].startswith("no breach in the whole trace"), ev["truth"]


def test_track_resamples_an_irregular_trace_when_asked(capsys, tmp_path, monkeypatch, small_firing, demo_design):
    """track refused irregular sampling with "resample first" and offered no way to do it."""
    import numpy as np

    frame = small_firing.frame.copy()
    rng = np.random.default_rng(3)
    h = float(np.median(np.diff(frame["time_s"])))
    frame["time_s"] = frame["time_s"] + rng.uniform(-0.2, 0.2, len(frame)) * h  # 20 % clock jitter, still increasing
    path = tmp_path / "jitter.csv"
    frame.to_csv(path, index=False)
    monkeypatch.chdir(tmp_path)
    rc = main(["track", str(path), "--motor", str(demo_design)])
    err = capsys.readouterr().err
    assert rc == 2 and "--resample" in err and "not uniform" in err, err
    rc = main(["track", str(path), "--motor", str(demo_design), "--resample"])
    assert rc == 0, capsys.readouterr().err
    summary = json.loads((tmp_path / "reports" / "jitter-track" / "summary.json").read_text())
    assert "median step" in summary["inputs"]["resampled"], summary["inputs"]
