"""Per-firing functions for tests/test_batch_isolation.py that misbehave on purpose.

They run in the batch's worker processes, which import them by reference, so they live in a
module of their own (tests/ is on ``sys.path`` under pytest, and the workers get the parent's
``sys.path``). Each has the signature of :func:`srbfdp.commands.batch.firing.analyze_one`, writes the pid
of every call to ``<firing>.calls`` beside the firing, and misbehaves only for firings whose
name starts with a marker word; the others are analysed for real.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from srbfdp.commands.batch.firing import analyze_one


def calls(firing: str | Path) -> list[int]:
    """The pids of the calls for this firing, in order."""
    p = Path(firing).with_suffix(".calls")
    return [int(x) for x in p.read_text().split()] if p.exists() else []


def _record(firing_path: str) -> str:
    with open(Path(firing_path).with_suffix(".calls"), "a") as f:
        f.write(f"{os.getpid()}\n")
    return Path(firing_path).stem


def misbehave(firing_path, design_path, report_dir, options, force=False):
    """``doomed*``: SIGKILL itself (what the out-of-memory killer does); ``exits*``: ``os._exit(3)``;
    ``slow*``: sleep a minute; ``raises*``: raise; any other: :func:`analyze_one`."""
    stem = _record(firing_path)
    if stem.startswith("doomed"):
        os.kill(os.getpid(), signal.SIGKILL)
    if stem.startswith("exits"):
        os._exit(3)
    if stem.startswith("slow"):
        time.sleep(60)
    if stem.startswith("raises"):
        raise RuntimeError("raised on purpose\nsecond line")
    return analyze_one(firing_path, design_path, report_dir, options, force)


def square(x):
    """A trivial job for the pool itself: ``x * x``; ``-1`` kills, ``-2`` exits 3, ``-3`` sleeps."""
    if x == -1:
        os.kill(os.getpid(), signal.SIGKILL)
    if x == -2:
        os._exit(3)
    if x == -3:
        time.sleep(60)
    if x == -4:
        raise ValueError("no squares of -4")
    return x * x


def pid_of(_x):
    return os.getpid()
