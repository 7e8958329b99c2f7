"""``srbfdp batch``: discovery, report names, input hash, isolation, summaries, exit codes, dask.

The campaign folder (built once per module with ``srbfdp.commands.simulate.simulate_to_file`` from the
subscale demo design at 200 Hz): a nominal firing, two breaches in two folders that both hold a
``firing.csv`` (port closure, onset 3 s; side wall, onset 4 s) and one broken file.
"""

from __future__ import annotations

import csv
import json
import pickle
import shutil
from pathlib import Path

import pytest

from srbfdp.commands.batch.discover import discover, report_names
from srbfdp.commands.batch.firing import COLUMNS, analyze_one, input_hash
from srbfdp.commands.common import ReaderOptions
from srbfdp.commands.batch.run import check_fail_on, exit_code, run_batch
from srbfdp.cli import main
from srbfdp.errors import OptionError

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "configs" / "subscale-demo.yaml"
NOISE = {"pressure_noise": 0.002, "thrust_noise": 0.003}

# relative path -> (breach expected, true onset [s] or None)
EXPECTED = {
    "nominal/n1.csv": (False, None),
    "a/firing.csv": (True, 3.0),
    "b/firing.parquet": (True, 4.0),
}
BROKEN = "broken/firing.csv"


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    from srbfdp.commands.simulate import simulate_to_file

    root = tmp_path_factory.mktemp("campaign") / "campaign"
    simulate_to_file(DEMO, root / "nominal" / "n1.csv", rate=200.0, seed=11, **NOISE)
    shutil.copyfile(DEMO, root / "nominal" / "motor.yaml")
    simulate_to_file(
        DEMO, root / "a" / "firing.csv", rate=200.0, seed=12, **NOISE,
        fault={"site": "port_closure", "onset": 3.0, "delay": 0.5, "erosion_rate": 4e-3},
    )
    shutil.copyfile(DEMO, root / "a" / "firing.yaml")  # <stem>.yaml beside it
    simulate_to_file(
        DEMO, root / "b" / "firing.parquet", rate=200.0, seed=13, **NOISE,
        fault={"site": "side_wall", "onset": 4.0, "delay": 0.5, "erosion_rate": 2e-3},
    )
    shutil.copyfile(DEMO, root / "b" / "motor.yaml")
    (root / "broken").mkdir()
    (root / "broken" / "firing.csv").write_text("time_s,pressure_Pa\n0.0,101325\nnot,a number\n")
    shutil.copyfile(DEMO, root / "broken" / "motor.yaml")
    return root


@pytest.fixture(scope="module")
def first_run(campaign, tmp_path_factory):
    """The first batch of the campaign through the CLI, --jobs 2, --fail-on breach."""
    out = tmp_path_factory.mktemp("out") / "reports"
    code = main(["batch", str(campaign), "--out", str(out), "--jobs", "2", "--fail-on", "breach"])
    return out, code


def test_discover_pairs_designs_and_skips_non_firings(campaign):
    tasks = discover(campaign)
    got = {t.rel: t for t in tasks}
    assert set(got) == set(EXPECTED) | {BROKEN}, f"expected the four firings, got {sorted(got)}"
    assert got["a/firing.csv"].design.name == "firing.yaml", "expected <stem>.yaml first"
    assert got["nominal/n1.csv"].design.name == "motor.yaml", "expected motor.yaml as the fallback"
    names = {t.name for t in tasks}
    assert names == {"nominal__n1", "a__firing", "b__firing", "broken__firing"}, f"got {names}"


def test_discover_skips_report_folders_and_tables(tmp_path):
    (tmp_path / "f.csv").write_text("x")
    (tmp_path / "f.yaml").write_text("x")
    for name in ("f.truth.csv", "batch_summary.csv", "hole_area.parquet", "thrust.csv", "prognosis.csv",
                 "track.csv", ".hidden.csv", "notes.txt"):
        (tmp_path / name).write_text("x")
    for folder in ("old_report", "reports", "deep/x/.f.tmp-123"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "g.csv").write_text("x")
    (tmp_path / "old_report" / "summary.json").write_text("{}")
    (tmp_path / "outdir").mkdir()
    (tmp_path / "outdir" / "h.csv").write_text("x")
    rels = [t.rel for t in discover(tmp_path, out=tmp_path / "outdir")]
    assert rels == ["f.csv"], f"expected only f.csv, got {rels}"


def test_discover_firing_without_design_is_an_error_not_a_guess(tmp_path):
    (tmp_path / "lonely.csv").write_text("time_s,pressure_Pa\n0,1\n")
    (tmp_path / "other.yaml").write_text("name: not-beside\n")
    (t,) = discover(tmp_path)
    assert t.design is None and "no design" in t.design_error, f"expected no design, got {t}"
    run = run_batch(tmp_path, out=tmp_path / "out", jobs=1)
    (row,) = run.rows
    assert row["status"] == "error" and row["error_type"] == "DesignError", f"got {row}"
    assert "lonely.csv" in row["error"], f"expected the firing named in the error, got {row['error']!r}"


def test_report_names_never_collide():
    rels = ["a/b/firing.csv", "a/b/firing.parquet", "a__b/firing.csv", "c/firing.csv", "C/firing.csv", "x.csv"]
    names = report_names(rels)
    assert len({n.casefold() for n in names}) == len(rels), f"expected unique names, got {names}"
    assert names[-1] == "x" and names[3].casefold() != names[4].casefold(), f"got {names}"
    assert report_names(["a/b/firing.csv"]) == ["a__b__firing"]
    assert report_names(["a/b/firing.csv", "a/b/firing.parquet"]) == ["a__b__firing_csv", "a__b__firing_parquet"]


def test_input_hash_follows_content_options_and_version(tmp_path):
    f, d = tmp_path / "f.csv", tmp_path / "f.yaml"
    f.write_bytes(b"time_s,pressure_Pa\n0,1\n")
    d.write_bytes(b"name: x\n")
    opts = {"method": "dynamic", "calibrate_until": None, "reader": ReaderOptions()}
    h = input_hash(f, d, opts)
    assert input_hash(f, d, {**opts, "reader": {}}) == h, \
        "expected the reader options hashed as their dict (the hash stored by earlier batches)"
    assert input_hash(f, d, {**opts, "reader": ReaderOptions(despike=True)}) != h, "expected the reader to enter"
    moved = tmp_path / "elsewhere"
    moved.mkdir()
    shutil.copy(f, moved / "g.csv"), shutil.copy(d, moved / "motor.yaml")
    assert input_hash(moved / "g.csv", moved / "motor.yaml", dict(reversed(list(opts.items())))) == h, \
        "expected the same hash for the same bytes and options under other names and key order"
    assert input_hash(f, d, {**opts, "method": "quasi-steady"}) != h, "expected options to enter"
    assert input_hash(f, d, opts, version="9.9.9") != h, "expected the version to enter"
    d.write_bytes(b"name: y\n")
    assert input_hash(f, d, opts) != h, "expected the design bytes to enter"


def test_first_run_rows_reports_and_breach_exit(first_run, campaign):
    out, code = first_run
    assert code == 3, f"expected exit 3 (breach, --fail-on breach), got {code}"
    rows = {r["path"]: r for r in _read_csv(out / "batch_summary.csv")}
    assert set(rows) == set(EXPECTED) | {BROKEN}, f"expected four rows, got {sorted(rows)}"
    assert list(_read_csv(out / "batch_summary.csv")[0]) == list(COLUMNS), "expected the documented columns"
    doc = json.loads((out / "batch_summary.json").read_text())
    assert doc["schema"] == "srbfdp.batch/1" and len(doc["rows"]) == 4, f"got {doc['schema']}, {len(doc['rows'])} rows"
    assert doc["counts"] == {"ok": 3, "error": 1, "skipped": 0, "breach": 2}, f"got {doc['counts']}"

    reports = sorted(p.parent.name for p in out.glob("*/summary.json"))
    assert reports == ["a__firing", "b__firing", "nominal__n1"], f"expected three reports, got {reports}"
    for rel, (breach, onset) in EXPECTED.items():
        r = rows[rel]
        assert r["status"] == "ok" and r["error"] == "", f"{rel}: expected ok, got {r}"
        s = json.loads((Path(r["report"]) / "summary.json").read_text())
        assert r["breach_detected"] == str(s["breach"]["detected"]) == str(breach), f"{rel}: got {r}"
        assert r["fault_mode"] == s["fault_mode"], f"{rel}: expected the report's fault mode, got {r}"
        assert s["inputs"]["input_hash"] == r["input_hash"] and len(r["input_hash"]) == 64, f"{rel}: hash"
        if breach:
            assert onset <= float(r["onset_s"]) <= onset + 2.0, f"{rel}: expected onset in [{onset}, {onset + 2}], got {r['onset_s']}"
            assert float(r["max_hole_area_m2"]) == pytest.approx(s["breach"]["max_hole_area_m2"], rel=1e-12, abs=0)
    bad = rows[BROKEN]
    assert bad["status"] == "error" and bad["error_type"] == "FiringFileError", f"got {bad}"
    assert "broken" in bad["error"] and "firing.csv" in bad["error"] and "\n" not in bad["error"], f"got {bad['error']!r}"
    assert bad["report"] == "" and not (out / "broken__firing").exists(), "expected no report for the broken firing"


def test_second_run_is_incremental_and_exit_codes(first_run, campaign):
    out, _ = first_run
    code = main(["batch", str(campaign), "--out", str(out), "--jobs", "2", "--fail-on", "error"])
    assert code == 4, f"expected exit 4 (a firing failed, --fail-on error), got {code}"
    rows = {r["path"]: r for r in _read_csv(out / "batch_summary.csv")}
    assert {rows[k]["status"] for k in EXPECTED} == {"skipped"}, f"expected skips, got {[rows[k]['status'] for k in EXPECTED]}"
    assert rows[BROKEN]["status"] == "error", "expected the broken firing tried again and failing again"
    assert rows["a/firing.csv"]["breach_detected"] == "True", "expected a skipped row filled from its summary"
    assert main(["batch", str(campaign), "--out", str(out), "--jobs", "1"]) == 0, "expected 0 with --fail-on never"

    # a changed design makes that firing run again; --force makes all run again
    design = campaign / "nominal" / "motor.yaml"
    original = design.read_bytes()
    try:
        design.write_bytes(original + b"\n# edited\n")
        run = run_batch(campaign, out=out, jobs=1)
        st = {r["path"]: r["status"] for r in run.rows}
        assert st == {"nominal/n1.csv": "ok", "a/firing.csv": "skipped", "b/firing.parquet": "skipped",
                      BROKEN: "error"}, f"got {st}"
    finally:
        design.write_bytes(original)
    run = run_batch(campaign, out=out, jobs=2, force=True)
    assert [r["status"] for r in run.rows if r["path"] in EXPECTED] == ["ok"] * 3, f"got {run.rows}"


def test_out_inside_the_input_folder_is_not_input(campaign, tmp_path):
    root = tmp_path / "c"
    shutil.copytree(campaign, root)
    shutil.rmtree(root / "broken")
    shutil.rmtree(root / "b")
    out = root / "results"  # not named "reports"
    assert main(["batch", str(root), "--out", str(out), "--jobs", "1"]) == 0
    assert sorted(t.rel for t in discover(root)) == ["a/firing.csv", "nominal/n1.csv"], \
        "expected the report folders (summary.json inside) not taken as firings"
    run = run_batch(root, out=tmp_path / "elsewhere", jobs=1)
    assert sorted(r["path"] for r in run.rows) == ["a/firing.csv", "nominal/n1.csv"], f"got {[r['path'] for r in run.rows]}"


def test_analyze_one_row_is_plain_and_never_raises(tmp_path):
    (tmp_path / "f.csv").write_text("garbage")
    (tmp_path / "f.yaml").write_text("name: [unclosed\n")
    row = analyze_one(str(tmp_path / "f.csv"), str(tmp_path / "f.yaml"), str(tmp_path / "r"), {"reader": ReaderOptions()})
    assert row["status"] == "error" and row["error"], f"expected an error row, got {row}"
    assert set(row) == set(COLUMNS), f"expected the columns, got {sorted(row)}"
    assert pickle.loads(pickle.dumps(row)) == row and json.loads(json.dumps(row)) == row, "expected a plain dict"
    row = analyze_one(str(tmp_path / "missing.csv"), str(tmp_path / "f.yaml"), str(tmp_path / "r"), {})
    assert row["status"] == "error" and row["error_type"] == "FileNotFoundError", f"got {row}"


def test_exit_code_rules():
    ok = {"status": "ok", "breach_detected": False}
    br = {"status": "ok", "breach_detected": True}
    sk = {"status": "skipped", "breach_detected": True}
    er = {"status": "error", "breach_detected": None}
    cases = [
        ([ok], "breach", 0), ([ok, br], "breach", 3), ([sk], "breach", 3), ([ok, er], "breach", 4),
        ([br, er], "breach", 3), ([br], "error", 0), ([br, er], "error", 4), ([br, er], "never", 0), ([], "error", 0),
    ]
    for rows, mode, want in cases:
        assert exit_code(rows, mode) == want, f"{mode} on {rows}: expected {want}"
    with pytest.raises(OptionError):
        check_fail_on("sometimes")
    assert main(["batch", ".", "--fail-on", "sometimes"]) == 2, "expected a usage error"


def test_bad_options_fail_before_work(tmp_path):
    with pytest.raises(OptionError, match="does not exist"):
        run_batch(tmp_path / "nope", out=tmp_path / "o")
    with pytest.raises(OptionError, match="executor"):
        run_batch(tmp_path, out=tmp_path / "o", executor="slurm")
    with pytest.raises(OptionError, match="at least 1"):
        run_batch(tmp_path, out=tmp_path / "o", jobs=0)


def test_dask_missing_is_a_clear_option_error(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(OptionError, match=r"pip install 'srbfdp\[dask\]'"):
        run_batch(tmp_path, out=tmp_path / "o", executor="dask")


def test_dask_local_cluster_gives_the_same_rows(first_run, campaign, tmp_path):
    distributed = pytest.importorskip("distributed")
    out, _ = first_run
    local = {r["path"]: r for r in _read_csv(out / "batch_summary.csv")}
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None,
    ) as cluster:
        code = main(["batch", str(campaign), "--out", str(tmp_path / "d"), "--scheduler", cluster.scheduler_address,
                     "--fail-on", "breach"])
    assert code == 3, f"expected exit 3 through dask too, got {code}"
    rows = {r["path"]: r for r in _read_csv(tmp_path / "d" / "batch_summary.csv")}
    assert set(rows) == set(local), f"got {sorted(rows)}"
    for k, r in rows.items():
        for col in ("status", "breach_detected", "onset_s", "max_hole_area_m2", "fault_mode", "site", "input_hash", "error_type"):
            assert r[col] == local[k][col], f"{k} {col}: expected {local[k][col]!r} as locally, got {r[col]!r}"
