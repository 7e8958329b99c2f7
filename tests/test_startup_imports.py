"""What ``analyze`` imports: pandas (0.4 s) and matplotlib (0.6 s) only when they are needed.

Each check runs in a fresh interpreter: the test session itself has imported everything.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

ROOT = Path(__file__).resolve().parents[1]
FIRING = ROOT / "sample_firings" / "forward_breach.csv"
MOTOR = ROOT / "sample_firings" / "motor.yaml"


@pytest.fixture(scope="module")
def parquet_firing(tmp_path_factory) -> Path:
    from pyarrow import csv as pacsv

    path = tmp_path_factory.mktemp("pq") / "firing.parquet"
    pq.write_table(pacsv.read_csv(FIRING), path)
    return path


def _modules_after(code: str) -> dict:
    probe = textwrap.dedent(code) + textwrap.dedent("""
        import json, sys
        print(json.dumps({m: m in sys.modules for m in ("pandas", "matplotlib", "scipy.ndimage")}))
    """)
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_analyze_a_parquet_firing_without_plots_imports_neither_pandas_nor_matplotlib(parquet_firing, tmp_path):
    loaded = _modules_after(f"""
        from srbfdp.commands.analyze import analyze
        run = analyze({str(parquet_firing)!r}, motor_path={str(MOTOR)!r}, out={str(tmp_path / 'rep')!r}, plots=False)
        assert (run.report / "hole_area.parquet").exists() and (run.report / "thrust.csv").exists()
    """)
    assert loaded["pandas"] is False and loaded["matplotlib"] is False, loaded


def test_the_tables_written_without_pandas_read_back_as_pandas_wrote_them(parquet_firing, tmp_path):
    import pandas as pd

    from srbfdp.commands.analyze import analyze

    run = analyze(parquet_firing, motor_path=MOTOR, out=tmp_path / "rep", plots=False)
    rec = run.result.reconstruction
    for stem in ("hole_area", "thrust"):
        csv = pd.read_csv(run.report / f"{stem}.csv")
        par = pd.read_parquet(run.report / f"{stem}.parquet")
        assert list(csv.columns) == list(par.columns)
        np.testing.assert_array_equal(csv.to_numpy(), par.to_numpy())  # shortest round-trip floats
    hole = pd.read_parquet(run.report / "hole_area.parquet")
    np.testing.assert_array_equal(hole["hole_area_m2"].to_numpy(), np.asarray(rec.hole_area, float))
    # NaN is written as null: an empty CSV cell, as pandas writes it
    table = pa.Table.from_pandas(hole)
    assert table["hole_area_m2"].null_count == int(np.isnan(np.asarray(rec.hole_area, float)).sum())
