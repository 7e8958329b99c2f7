"""File safety (reliability issue, finding 1 and "atomic everything"): the tool never removes or
changes a file it did not write.

Each finding is reproduced as it was seen: ``--force`` with ``--out`` naming the working folder,
an empty path, the input folder or the firing itself removed the user's files, for analyze,
predict and track; predict's ``--force`` wiped the analyze report of the same firing; a folder
without the tool's marker was replaced; leftovers of a killed run were never cleaned; SIGTERM left
temporary folders. A property test (hypothesis) then checks the invariant over random trees and
random ``--out`` choices.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srbfdp.cli import main
from srbfdp.errors import InputError
from srbfdp.io.outputs import (FILES_MANIFEST, PARTIAL_MARKER, REPORT_MARKER, OutputError, check_output_path,
                               clean_stale, write_file_atomically)


def run(capsys, *args) -> tuple[int, str]:
    rc = main([str(a) for a in args])
    return rc, capsys.readouterr().err


def snapshot(root: Path) -> dict[str, str]:
    """Every file under ``root`` by relative path -> sha256 of its bytes (links by their target)."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.is_symlink():
            out[rel] = "link:" + os.readlink(p)
        elif p.is_file():
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        elif p.is_dir():
            out[rel + "/"] = "dir"
    return out


@pytest.fixture
def campaign(tmp_path, monkeypatch, copy_firing):
    """A working folder ``p`` holding a firing, its design and a file of the user's."""
    firing = copy_firing("nominal.csv")
    (tmp_path / "notes.txt").write_text("test plan, do not lose")
    monkeypatch.chdir(tmp_path)
    return tmp_path, firing


# ---- finding 1: --force deleted whatever --out named -----------------------------------------
COMMANDS = {
    "analyze": [],
    "predict": ["--horizon", "1s", "--samples", "50"],
    "track": [],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("out", ["", ".", "HERE", "nominal.csv", "nominal.yaml", "..", "/"])
def test_force_never_removes_the_users_folder(capsys, campaign, command, out):
    root, firing = campaign
    out = str(root) if out == "HERE" else out
    before = snapshot(root)
    rc, err = run(capsys, command, firing.name, "--out", out, "--force", *COMMANDS[command])
    assert rc == 2, f"{command} --out {out!r} --force: expected exit 2, got {rc}: {err}"
    assert len(err.strip().splitlines()) == 1 and "--out" in err, err
    assert snapshot(root) == before, f"{command} --out {out!r} --force changed the working folder"


def test_out_may_not_hold_an_input(tmp_path, monkeypatch, copy_firing):
    firing = copy_firing("nominal.csv")
    monkeypatch.chdir(tmp_path.parent)
    with pytest.raises(OutputError, match="holds the input"):
        check_output_path(tmp_path, inputs=[firing])
    with pytest.raises(OutputError, match="is an input"):
        check_output_path(firing, inputs=[firing], folder=False)
    assert check_output_path(tmp_path / "reports" / "x", inputs=[firing]) == tmp_path / "reports" / "x"


def test_force_refuses_a_folder_without_the_marker(capsys, campaign):
    root, firing = campaign
    data = root / "reports" / "nominal"
    data.mkdir(parents=True)
    (data / "raw_logger.bin").write_bytes(b"\x00\x01 irreplaceable")
    before = snapshot(root)
    rc, err = run(capsys, "analyze", firing.name, "--force")
    assert rc == 2 and "was not written by srbfdp" in err, err
    assert snapshot(root) == before


def test_predict_force_keeps_the_analyze_report(capsys, campaign):
    """Issue 15, 'what a new user hit': predict --force wiped reports/<stem>/ of analyze."""
    root, firing = campaign
    assert run(capsys, "analyze", firing.name)[0] == 0
    analysis = snapshot(root / "reports" / "nominal")
    rc, err = run(capsys, "predict", firing.name, "--horizon", "1s", "--samples", "50", "--force")
    assert rc == 0, err
    rc, err = run(capsys, "track", firing.name, "--force")
    assert rc == 0, err
    assert snapshot(root / "reports" / "nominal") == analysis, "the analyze report must be untouched"
    for name, command in (("nominal", "analyze"), ("nominal-predict", "predict"), ("nominal-track", "track")):
        marker = json.loads((root / "reports" / name / REPORT_MARKER).read_text())
        assert marker["command"] == command
    # and an explicit --out onto another command's report is refused, not replaced
    rc, err = run(capsys, "predict", firing.name, "--horizon", "1s", "--out", "reports/nominal", "--force")
    assert rc == 2 and "srbfdp analyze" in err, err
    assert snapshot(root / "reports" / "nominal") == analysis


def test_force_replaces_an_own_report_and_only_it(capsys, campaign):
    root, firing = campaign
    assert run(capsys, "analyze", firing.name)[0] == 0
    (root / "reports" / "nominal" / "engineer.txt").write_text("my reading of the plot")
    rc, err = run(capsys, "analyze", firing.name, "--force")
    assert rc == 2 and "engineer.txt" in err, err
    (root / "reports" / "nominal" / "engineer.txt").unlink()
    summary = root / "reports" / "nominal" / "summary.json"
    summary.write_text(summary.read_text().replace('"schema"', '"schema_edited"', 1))
    rc, err = run(capsys, "analyze", firing.name, "--force")
    assert rc == 2 and "summary.json" in err, "a file the user changed is not the tool's to replace"


def test_calibrate_out_is_never_the_design_or_a_users_file(capsys, campaign):
    root, firing = campaign
    design = firing.with_suffix(".yaml")
    before = snapshot(root)
    rc, err = run(capsys, "calibrate", firing.name, "--motor", design.name, "--out", design.name, "--force")
    assert rc == 2 and "input" in err, err
    (root / "mine.yaml").write_text("propellant: mine\n")
    before = snapshot(root)
    rc, err = run(capsys, "calibrate", firing.name, "--motor", design.name, "--out", "mine.yaml", "--force")
    assert rc == 2 and "was not written by srbfdp" in err, err
    assert snapshot(root) == before


# ---- atomic single files and stale leftovers ------------------------------------------------
def test_single_file_replaced_only_while_unchanged(tmp_path):
    target = tmp_path / "sim.csv"
    write_file_atomically(target, lambda p: p.write_text("a\n"), force=False, command="simulate")
    assert json.loads((tmp_path / FILES_MANIFEST).read_text())["files"]["sim.csv"]["command"] == "simulate"
    write_file_atomically(target, lambda p: p.write_text("b\n"), force=True, command="simulate")
    assert target.read_text() == "b\n"
    target.write_text("edited by hand\n")
    with pytest.raises(OutputError, match="changed after srbfdp wrote it"):
        write_file_atomically(target, lambda p: p.write_text("c\n"), force=True, command="simulate")
    assert target.read_text() == "edited by hand\n"


def test_failed_write_leaves_nothing(tmp_path):
    def boom(p: Path):
        p.write_text("half")
        raise OSError("No space left on device")

    with pytest.raises(OSError):
        write_file_atomically(tmp_path / "d.yaml", boom, force=False, command="calibrate")
    assert list(tmp_path.iterdir()) == [], "no .tmp file may stay after a failed write"


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_leftovers_of_a_killed_run_are_cleaned(tmp_path):
    target = tmp_path / "rep"
    pid = _dead_pid()
    tmp = tmp_path / f".rep.tmp-{pid}-0123abcd"
    tmp.mkdir()
    (tmp / PARTIAL_MARKER).write_text(str(pid))
    (tmp / "summary.json").write_text("{}")
    stale_file = tmp_path / f".rep.tmp-{pid}-89abcdef"
    stale_file.write_text("half a file")
    users = tmp_path / f".rep.tmp-{pid}-deadbeef"  # same shape of name, but no partial marker: not ours
    users.mkdir()
    (users / "keep").write_text("x")
    live = tmp_path / f".rep.tmp-{os.getpid()}-00000000"  # a run still going on
    live.mkdir()
    (live / PARTIAL_MARKER).write_text("")
    removed = clean_stale(target)
    assert sorted(p.name for p in removed) == sorted([tmp.name, stale_file.name])
    assert users.is_dir() and (users / "keep").read_text() == "x" and live.is_dir()


def test_a_report_moved_aside_by_a_killed_run_is_put_back(tmp_path):
    from srbfdp.report.writer import write_report

    target = tmp_path / "rep"
    write_report(target, summary={"schema": "srbfdp.summary/1"}, tables={}, figures={}, html=None, command="analyze")
    aside = tmp_path / f".rep.old-{_dead_pid()}-0123abcd"
    os.rename(target, aside)  # the run died between its two renames
    clean_stale(target)
    assert (target / "summary.json").is_file() and not aside.exists()


@pytest.mark.slow
def test_sigterm_ends_with_one_line_and_no_leftovers(tmp_path, demo_design):
    """SIGTERM mid-write: exit 143, one line, no temporary file, no half-written firing."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "srbfdp.cli", "simulate", "--motor", str(demo_design), "--out", "big.csv",
         "--rate", "200000", "--duration", "12"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(p.name.startswith(".") and ".tmp-" in p.name for p in tmp_path.iterdir()):
        time.sleep(0.02)  # wait until the write has begun
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, f"expected exit 143, got {proc.returncode}: {err}"
    assert err.strip().splitlines() == ["srbfdp: terminated; nothing half-written was left"], err
    left = sorted(p.name for p in tmp_path.iterdir())
    assert "big.csv" not in left and not any(".tmp-" in n for n in left), left


# ---- the property: any --out, any pre-existing tree -------------------------------------------
NAMES = st.sampled_from(["a", "b", "rep", "reports", "nominal", "x.csv", "notes.txt"])


@st.composite
def trees(draw):
    """A small tree of folders and files, maybe with an own report (pristine or touched) in it."""
    files = draw(st.lists(st.tuples(st.lists(NAMES, min_size=1, max_size=3), st.binary(max_size=20)), max_size=8))
    report_at = draw(st.one_of(st.none(), st.lists(NAMES, min_size=1, max_size=2)))
    touched = draw(st.booleans())
    return files, report_at, touched


def _build(root: Path, spec) -> None:
    from srbfdp.report.writer import write_report

    files, report_at, touched = spec
    for parts, data in files:
        p = root.joinpath(*parts)
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
            if not p.exists():
                p.write_bytes(data)
        except (FileExistsError, NotADirectoryError, IsADirectoryError):
            pass  # a name already taken by the other kind
    if report_at is not None:
        rep = root.joinpath(*report_at)
        if not rep.exists() and all(not q.is_file() for q in rep.parents):
            write_report(rep, summary={"schema": "srbfdp.summary/1"}, tables={}, figures={}, html="<p>old</p>",
                         command="analyze")
            if touched:
                (rep / "mine.txt").write_text("user's")


OUTS = st.one_of(
    st.sampled_from(["", ".", "..", "/", "HERE", "firing.csv", "firing.yaml"]),
    st.lists(NAMES, min_size=1, max_size=3).map(lambda parts: "/".join(parts)),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(spec=trees(), out=OUTS, force=st.booleans(), command=st.sampled_from(["analyze", "predict"]))
def test_no_file_outside_an_own_report_is_ever_removed_or_changed(spec, out, force, command):
    """Invariants, for any --out and any pre-existing tree:

    1. a file outside the report folder the tool owns is never removed or changed;
    2. inside it, files are replaced only when it was this command's untouched report and --force;
    3. a refused write leaves the tree exactly as it was (nothing added, nothing left behind);
    4. an accepted write leaves exactly the new report plus what was there, no temporary names.
    """
    from srbfdp.commands.common import check_target
    from srbfdp.report.writer import write_report

    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as d:
        root = Path(d) / "p"
        root.mkdir()
        _build(root, spec)
        firing, design = root / "firing.csv", root / "firing.yaml"
        if not firing.exists():
            firing.write_text("time_s,pressure_Pa\n")
        if not design.exists() and not design.is_dir():
            design.write_text("name: x\n")
        target = str(root) if out == "HERE" else out
        before = snapshot(root)
        os.chdir(root)
        try:
            try:
                check_target(Path(target), force, command, inputs=[firing, design])
                write_report(Path(target), summary={"schema": "srbfdp.summary/1", "new": True}, tables={},
                             figures={}, html="<p>new</p>", command=command, force=force)
                written = Path(os.path.realpath(target))
            except InputError:
                written = None
        finally:
            os.chdir(cwd)
        after = snapshot(root)
        if written is None:
            assert after == before, "a refused write must leave the tree as it was"
            return
        assert root in written.parents, f"wrote outside the working folder: {written}"
        rel = written.relative_to(root).as_posix()
        inside = {k for k in after if k == rel + "/" or k.startswith(rel + "/")}
        for k, v in before.items():
            if k == rel + "/" or k.startswith(rel + "/"):
                continue
            assert after.get(k) == v, f"{k} outside the report was removed or changed"
        parents = {q.relative_to(root).as_posix() + "/" for q in written.parents if root in q.parents}
        assert set(after) - set(before) <= inside | parents, "nothing may appear outside the report and its parents"
        assert not any(".tmp-" in k or ".old-" in k for k in after), "no temporary name may stay"
        replaced = {k for k in before if k == rel + "/" or k.startswith(rel + "/")}
        if replaced:
            assert force, "an existing folder may be replaced only with --force"
            assert before.get(f"{rel}/{REPORT_MARKER}"), "only a folder with the marker may be replaced"
            assert not any(k.endswith("mine.txt") for k in replaced), "a touched report may not be replaced"
            assert command == "analyze", "only the command that wrote a report may replace it"


# ---- finding 2: batch replaced folders it did not own -----------------------------------------
@pytest.fixture
def camp(tmp_path, monkeypatch, copy_firing):
    """``camp/firing01.csv`` (+ design) beside a data folder ``camp/firing01/`` named like its report."""
    camp = tmp_path / "camp"
    camp.mkdir()
    src = copy_firing("firing01.csv")
    for p in (src, src.with_suffix(".yaml")):
        p.rename(camp / p.name)
    data = camp / "firing01"
    data.mkdir()
    (data / "strain_gauges.dat").write_text("t e\n0 1\n")  # not a firing suffix
    monkeypatch.chdir(tmp_path)
    return camp


def test_batch_out_may_not_be_the_campaign_folder(capsys, camp):
    before = snapshot(camp)
    for force in ([], ["--force"]):
        rc, err = run(capsys, "batch", camp, "--out", camp, "--jobs", "1", *force)
        assert rc == 2 and "input" in err and len(err.strip().splitlines()) == 1, err
        assert snapshot(camp) == before, "the campaign folder must be untouched"


@pytest.mark.parametrize("force", [False, True])
def test_batch_never_replaces_a_folder_it_does_not_own(capsys, camp, force):
    out = camp.parent / "reports"
    users = out / "firing01"
    users.mkdir(parents=True)
    (users / "my_plot.png").write_bytes(b"\x89PNG mine")
    rc, err = run(capsys, "batch", camp, "--out", out, "--jobs", "1", "--fail-on", "error", *(["--force"] if force else []))
    assert rc == 4, f"the refused firing is a failed row: expected exit 4, got {rc}: {err}"
    assert sorted(p.name for p in users.iterdir()) == ["my_plot.png"], "the user's folder must be untouched"
    rows = json.loads((out / "batch_summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["error"] and "was not written by srbfdp" in rows[0]["error"], rows


def test_batch_replaces_its_own_reports_and_summaries_only(capsys, camp):
    out = camp.parent / "reports"
    assert run(capsys, "batch", camp, "--out", out, "--jobs", "1")[0] == 0
    assert (out / "firing01" / REPORT_MARKER).is_file()
    assert run(capsys, "batch", camp, "--out", out, "--jobs", "1", "--force")[0] == 0, "its own report is replaced"
    (out / "batch_summary.csv").write_text("my edited summary\n")
    rc, err = run(capsys, "batch", camp, "--out", out, "--jobs", "1")
    assert rc == 2 and "batch_summary.csv" in err, err
    assert (out / "batch_summary.csv").read_text() == "my edited summary\n"
