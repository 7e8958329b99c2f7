"""The figures' worker process (srbfdp.report.plot_worker) and the CLI's fast exit.

The worker must give the same images as drawing in-process, fall back to drawing in-process
whatever happens to it, never run a caller's script a second time, and leave no process behind.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from srbfdp.commands.analyze import analyze
from srbfdp.report.plot_worker import PlotWorker, draw_in_process

ROOT = Path(__file__).resolve().parents[1]
FIRING = ROOT / "sample_firings" / "forward_breach.csv"
MOTOR = ROOT / "sample_firings" / "motor.yaml"


@pytest.fixture(scope="module")
def result():
    return analyze(FIRING, motor_path=MOTOR, write=False).result


def test_worker_draws_the_same_images_as_this_process(result):
    here = draw_in_process(result)
    with PlotWorker() as worker:
        there = worker.draw(result)()
        assert worker.used
    assert set(there) == {"pressure.png", "hole_area.png", "thrust.png", "residuals.png"}
    for name, png in here.items():
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert there[name] == png, name  # Agg draws the same pixels, the PNG the same bytes


def test_a_killed_worker_means_drawing_here(result):
    with PlotWorker() as worker:
        worker._side._proc.kill()
        worker._side._proc.wait()
        pngs = worker.draw(result)()
        assert not worker.used
    assert pngs.keys() == draw_in_process(result).keys()


def test_a_worker_killed_while_drawing_means_drawing_here(result):
    with PlotWorker() as worker:
        pending = worker.draw(result)
        worker._side._proc.kill()
        pngs = pending()
    assert len(pngs) == 4


def test_close_leaves_no_process(result):
    worker = PlotWorker().__enter__()
    proc = worker._side._proc
    assert proc.poll() is None
    worker.close()
    assert proc.poll() is not None
    worker.close()  # twice is harmless


def test_an_unguarded_script_runs_once(tmp_path):
    """A spawned multiprocessing child imports the caller's ``__main__`` again; the worker is a plain
    child process, so a script with no ``if __name__ == "__main__"`` guard analyses once."""
    script = tmp_path / "once.py"
    script.write_text(textwrap.dedent(f"""
        from srbfdp.commands.analyze import analyze
        print("analysing")
        run = analyze({str(FIRING)!r}, motor_path={str(MOTOR)!r}, out={str(tmp_path / 'rep')!r},
                      plot_process=True)
        print("plots", sorted(p.name for p in (run.report / "plots").iterdir()))
    """))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("analysing") == 1
    assert "hole_area.png" in out.stdout


def test_console_entry_flushes_its_output_before_the_fast_exit(tmp_path):
    """``run`` ends with ``os._exit``: what ``analyze`` printed must still reach a pipe, and the
    report be complete."""
    out = subprocess.run(
        [sys.executable, "-c", "from srbfdp.cli import run; run()", "analyze", str(FIRING), "--motor", str(MOTOR),
         "--out", str(tmp_path / "rep")],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "breach" in out.stdout.lower()
    assert sorted(p.name for p in (tmp_path / "rep" / "plots").iterdir()) == [
        "hole_area.png", "pressure.png", "residuals.png", "thrust.png"]
    assert (tmp_path / "rep" / "summary.json").stat().st_size > 0


def test_console_entry_exit_code_of_a_bad_input(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", "from srbfdp.cli import run; run()", "analyze", str(tmp_path / "missing.csv"),
         "--motor", str(MOTOR)],
        capture_output=True, text=True, timeout=120,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "not found" in out.stderr
