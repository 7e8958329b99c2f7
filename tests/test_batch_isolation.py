"""``srbfdp batch`` isolation: a worker that dies fails only its firing, ``--timeout``, counts, signals.

The campaigns are copies of the small simulated firing (tests/conftest.py); the per-firing
functions that kill their own process, exit, sleep or raise for one firing are in
tests/isolation_helpers.py (the worker processes import them by reference).
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import isolation_helpers as helpers
from srbfdp.commands.batch.display import summary_line
from srbfdp.commands.batch.run import exit_code, run_batch
from srbfdp.commands.batch.pool import Failure, death_cause, run_supervised
from srbfdp.cli import main

TESTS = Path(__file__).resolve().parent


def _campaign(copy_firing, *odd: str, n_ok: int = 3) -> Path:
    """One firing per name in ``odd`` and ``n_ok`` plain ones (``w0.csv`` ..., after the odd ones in
    path order, so that those start first); returns the folder."""
    paths = [copy_firing(f"w{i}.csv") for i in range(n_ok)] + [copy_firing(f"{name}.csv") for name in odd]
    return paths[0].parent


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _gone(pids, within: float = 5.0) -> bool:
    end = time.monotonic() + within
    while any(_alive(p) for p in pids) and time.monotonic() < end:
        time.sleep(0.05)
    return not any(_alive(p) for p in pids)


def _with_fn(monkeypatch, fn) -> None:
    """Make the CLI's batch run ``fn`` per firing."""
    from srbfdp.commands.batch import run as batch_run

    monkeypatch.setattr(batch_run, "run_batch", functools.partial(run_batch, fn=fn))


def _rows(out: Path) -> tuple[dict, dict[str, dict]]:
    doc = json.loads((out / "batch_summary.json").read_text())
    return doc, {r["path"]: r for r in doc["rows"]}


def _assert_others_ok(rows: dict[str, dict], odd: set[str], out: Path) -> None:
    for path, r in rows.items():
        if path in odd:
            continue
        assert r["status"] == "ok", f"{path}: expected ok beside the failed firing, got {r}"
        assert (Path(r["report"]) / "summary.json").is_file(), f"{path}: expected its report written, got {r['report']}"


def test_a_killed_worker_fails_only_its_firing_after_one_retry(copy_firing, tmp_path, monkeypatch, capsys):
    root = _campaign(copy_firing, "doomed")
    out = tmp_path / "reports"
    _with_fn(monkeypatch, helpers.misbehave)
    code = main(["batch", str(root), "--out", str(out), "--jobs", "2", "--fail-on", "error"])
    assert code == 4, f"expected exit 4 (a firing failed, --fail-on error), got {code}"

    doc, rows = _rows(out)
    bad = rows["doomed.csv"]
    assert bad["status"] == "error" and bad["error_type"] == "WorkerDied", f"got {bad}"
    assert "killed by signal 9 (SIGKILL; out of memory?)" in bad["error"] and "\n" not in bad["error"], \
        f"expected the signal named on one line, got {bad['error']!r}"
    tries = helpers.calls(root / "doomed.csv")
    assert len(tries) == 2 and tries[0] != tries[1], f"expected one retry in a fresh process, got pids {tries}"
    _assert_others_ok(rows, {"doomed.csv"}, out)
    assert {k: doc["counts"][k] for k in ("ok", "skipped", "error")} == {"ok": 3, "skipped": 0, "error": 1}, \
        f"got {doc['counts']}"
    assert capsys.readouterr().out.rstrip().splitlines()[-1] == "4 firings: 3 ok, 0 skipped, 1 failed"
    workers = {p for f in root.glob("*.csv") for p in helpers.calls(f)}
    assert _gone(workers), "expected no worker process left after the batch"


def test_a_firing_over_the_timeout_is_stopped_and_the_others_finish(copy_firing, tmp_path, monkeypatch):
    root = _campaign(copy_firing, "slow", n_ok=2)
    out = tmp_path / "reports"
    _with_fn(monkeypatch, helpers.misbehave)
    t0 = time.monotonic()
    # the limit leaves a real firing (about 1 s, the first in a process 2 s) room on a loaded machine
    code = main(["batch", str(root), "--out", str(out), "--jobs", "2", "--timeout", "20s", "--fail-on", "error"])
    took = time.monotonic() - t0
    assert code == 4, f"expected exit 4 (a firing timed out), got {code}"
    assert took < 30, f"expected the sleeping firing stopped at its limit, the batch took {took:.1f} s"
    _, rows = _rows(out)
    slow = rows["slow.csv"]
    assert slow["status"] == "error" and slow["error_type"] == "Timeout", f"got {slow}"
    assert slow["error"] == f"{root / 'slow.csv'}: took longer than --timeout 20 s", f"got {slow['error']!r}"
    pids = helpers.calls(root / "slow.csv")
    assert len(pids) == 1, f"expected a timed-out firing not retried, got {len(pids)} calls"
    assert _gone(pids), "expected the timed-out worker killed"
    _assert_others_ok(rows, {"slow.csv"}, out)


def test_timeout_applies_with_one_job_too(copy_firing, tmp_path):
    root = _campaign(copy_firing, "raises", "slow", n_ok=0)  # neither is analysed: no time is spent but the limit
    run = run_batch(root, out=tmp_path / "r", jobs=1, timeout=2.0, fn=helpers.misbehave)
    st = {r["path"]: (r["status"], r["error_type"]) for r in run.rows}
    assert st == {"raises.csv": ("error", "RuntimeError"), "slow.csv": ("error", "Timeout")}, f"got {st}"
    assert 2.0 <= run.rows[1]["elapsed_s"] < 10, f"expected the time it ran, got {run.rows[1]['elapsed_s']}"
    assert "raised on purpose" in run.rows[0]["error"] and "\n" not in run.rows[0]["error"], f"got {run.rows[0]}"


def test_a_clean_campaign_is_all_ok_and_leaves_no_process(copy_firing, tmp_path):
    root = _campaign(copy_firing)
    run = run_batch(root, out=tmp_path / "r", jobs=2, timeout=60.0, fn=helpers.misbehave)
    assert [r["status"] for r in run.rows] == ["ok"] * 3, f"got {run.rows}"
    assert run.counts()["error"] == 0 and exit_code(run.rows, "error") == 0
    pids = {p for f in root.glob("*.csv") for p in helpers.calls(f)}
    assert 1 <= len(pids) <= 2, f"expected the firings shared two long-lived workers, got pids {pids}"
    assert _gone(pids), "expected the workers stopped at the end"
    assert summary_line(run) == "3 firings: 3 ok, 0 skipped, 0 failed"


def test_the_pool_reports_each_way_a_job_can_end():
    got: dict[int, object] = {}
    jobs = [(3,), (-1,), (4,), (-2,), (-3,), (-4,), (5,)]
    t0 = time.monotonic()
    run_supervised(helpers.square, jobs, 2, got.__setitem__, timeout=2.0)
    assert time.monotonic() - t0 < 20, "expected the sleeping job stopped at its limit"
    assert [got[i] for i in (0, 2, 6)] == [9, 16, 25], f"expected the good jobs done, got {got}"
    assert got[1] == Failure("WorkerDied", "the worker process was killed by signal 9 (SIGKILL; out of memory?) on each of 2 tries",
                             got[1].elapsed_s), f"got {got[1]}"
    assert got[3].kind == "WorkerDied" and got[3].message == "the worker process exited with code 3 on each of 2 tries", f"got {got[3]}"
    assert got[4].kind == "Timeout" and got[4].message == "took longer than --timeout 2 s", f"got {got[4]}"
    assert got[5].kind == "ValueError" and got[5].message == "ValueError: no squares of -4", f"got {got[5]}"
    assert death_cause(-15) == "the worker process was killed by signal 15 (SIGTERM)"


def test_bad_timeout_is_a_usage_error(tmp_path, capsys):
    for value in ("0", "-3s", "3kg"):
        assert main(["batch", str(tmp_path), "--out", str(tmp_path / "o"), "--timeout", value]) == 2, value
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--timeout" in err[0], f"{value}: expected one line naming --timeout, got {err}"


@pytest.mark.parametrize("sig, codes", [(signal.SIGTERM, (130, 143)), (signal.SIGINT, (130,))])
def test_a_signal_stops_the_workers_and_ends_with_one_line(copy_firing, tmp_path, sig, codes):
    root = _campaign(copy_firing, "slow_a", "slow_b", n_ok=0)
    # a foreground command has SIGINT at its default; a test run started in the background of a
    # non-interactive shell has it ignored, which the child would inherit, and Ctrl-C would not reach it
    driver = (
        "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "import functools, sys; import isolation_helpers as h; from srbfdp import cli; "
        "from srbfdp.commands.batch import run as batch_run; "
        "batch_run.run_batch = functools.partial(batch_run.run_batch, fn=h.misbehave); "
        f"sys.exit(cli.main(['batch', {str(root)!r}, '--out', {str(tmp_path / 'r')!r}, '--jobs', '2']))"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", driver], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (helpers.calls(root / "slow_a.csv") and helpers.calls(root / "slow_b.csv")):
            assert proc.poll() is None, f"the batch ended early: {proc.communicate()}"
            time.sleep(0.1)
        workers = helpers.calls(root / "slow_a.csv") + helpers.calls(root / "slow_b.csv")
        assert len(workers) == 2, f"expected both workers busy, got {workers}"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode in codes, f"expected exit {codes}, got {proc.returncode}: {err}"
    lines = [ln for ln in err.splitlines() if ln.strip() and "analysing" not in ln]
    assert len(lines) == 1 and lines[0].startswith("srbfdp: "), f"expected one line on stderr, got {err!r}"
    assert _gone(workers), "expected no worker process left behind"


@pytest.mark.slow
def test_dask_timeout_is_a_timeout_row(copy_firing, tmp_path):
    pytest.importorskip("distributed")
    root = _campaign(copy_firing, "slow", n_ok=2)
    run = run_batch(root, out=tmp_path / "d", jobs=2, executor="dask", timeout=20.0, fn=helpers.misbehave)
    st = {r["path"]: (r["status"], r["error_type"]) for r in run.rows}
    assert st == {"w0.csv": ("ok", None), "w1.csv": ("ok", None), "slow.csv": ("error", "Timeout")}, f"got {st}"
    assert run.rows[0]["error"].endswith("took longer than --timeout 20 s"), f"got {run.rows[0]['error']!r}"
