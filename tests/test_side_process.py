"""The side process (srbfdp.numerics.side_process) and ``predict --replay`` on two processes.

The side process must answer calls in the order they were sent, give None (the caller does the
work) for anything that goes wrong, leave no process behind, and change no prediction.
"""

from __future__ import annotations

import operator
from pathlib import Path

import numpy as np

from srbfdp.commands.predict import run_predict
from srbfdp.numerics.side_process import SideProcess

ROOT = Path(__file__).resolve().parents[1]
FIRING = ROOT / "sample_firings" / "forward_breach.csv"
MOTOR = ROOT / "sample_firings" / "motor.yaml"


def test_calls_come_back_in_order():
    with SideProcess() as side:
        waits = [side.submit(operator.mul, k, 3) for k in range(20)]
        big = side.submit(np.ones, 200_000)  # 1.6 MB each way: more than a pipe holds
        assert [w() for w in waits] == [3 * k for k in range(20)]
        assert big().sum() == 200_000
        assert side.ran == 21


def test_a_call_that_raises_gives_none_and_the_next_still_runs():
    with SideProcess() as side:
        bad = side.submit(operator.truediv, 1, 0)
        good = side.submit(operator.add, 1, 2)
        assert bad() is None
        assert good() == 3


def test_what_does_not_pickle_gives_none():
    with SideProcess() as side:
        assert side.submit(lambda: 1)() is None


def test_a_killed_side_process_gives_none():
    with SideProcess() as side:
        pending = side.submit(operator.add, 1, 2)
        side._proc.kill()
        side._proc.wait()
        assert pending() is None
        assert side.submit(operator.add, 1, 2)() is None


def test_close_leaves_no_process():
    side = SideProcess().__enter__()
    proc = side._proc
    assert proc.poll() is None
    side.close()
    assert proc.poll() is not None
    side.close()


def test_replay_with_the_side_process_gives_the_same_predictions():
    alone = run_predict(FIRING, MOTOR, replay=1.0, to=8.0, write=False, samples=200)
    shared = run_predict(FIRING, MOTOR, replay=1.0, to=8.0, write=False, samples=200, side_process=True)
    assert shared.side_analyses >= 2, "the side process must have analysed cut-offs"
    assert alone.side_analyses == 0
    assert len(alone.series.predictions) == len(shared.series.predictions) >= 4
    for a, b in zip(alone.series.predictions, shared.series.predictions):
        assert a.at_s == b.at_s
        assert a.forecast.at_to() == b.forecast.at_to()
        np.testing.assert_array_equal(a.samples_at_to, b.samples_at_to)
