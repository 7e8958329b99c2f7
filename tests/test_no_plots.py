"""``analyze --no-plots``: the same report without figures, matplotlib never imported."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRING = ROOT / "sample_firings" / "forward_breach.csv"
MOTOR = ROOT / "sample_firings" / "motor.yaml"

CHILD = """
import sys
from srbfdp.cli import main
try:
    main(["analyze", sys.argv[1], "--motor", sys.argv[2], "--out", sys.argv[3], "--no-plots"])
except SystemExit as exc:
    assert not exc.code, exc.code
print("matplotlib" in sys.modules)
"""


def test_no_plots_writes_tables_summary_and_page_without_images(tmp_path):
    out = tmp_path / "rep"
    res = subprocess.run([sys.executable, "-c", CHILD, str(FIRING), str(MOTOR), str(out)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "False", "matplotlib was imported with --no-plots"
    names = {p.name for p in out.iterdir()}
    for name in ("summary.json", "index.html", "hole_area.csv", "hole_area.parquet", "thrust.csv"):
        assert name in names, f"{name} missing from {sorted(names)}"
    assert not (out / "plots").exists(), "--no-plots must write no plots/ folder"
    assert "data:image/png" not in (out / "index.html").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary, "summary.json is empty"


def test_batch_no_plots(tmp_path):
    import shutil

    from srbfdp.commands.batch.run import run_batch

    root = tmp_path / "campaign"
    root.mkdir()
    shutil.copyfile(FIRING, root / "f1.csv")
    shutil.copyfile(MOTOR, root / "motor.yaml")
    run = run_batch(root, out=tmp_path / "reports", jobs=1, plots=False)
    rows = [r for r in run.rows]
    assert len(rows) == 1 and rows[0]["status"] == "ok", rows
    report = Path(rows[0]["report"])
    assert (report / "summary.json").is_file() and (report / "index.html").is_file()
    assert not (report / "plots").exists(), "batch --no-plots must write no plots/"
