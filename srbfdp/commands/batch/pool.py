"""A small supervisor of worker processes for ``srbfdp batch``: one crash fails one firing.

``N`` long-lived worker processes (forkserver, with the numerical stack preloaded; spawn where
there is no forkserver) each get one job at a time over a :func:`multiprocessing.Pipe`. The
parent waits on the pipes and on the process sentinels (:func:`multiprocessing.connection.wait`,
with a timeout), so it sees both a result and a death:

- a worker that dies (a signal, the out-of-memory killer, ``os._exit``) fails only its own job;
  the job runs once more in a fresh process, and if that dies too the job is a
  :class:`Failure` (``WorkerDied``) that says how it died; a new worker takes the freed place;
- a job that runs longer than ``timeout`` seconds has its worker stopped (terminate, then kill)
  and is a :class:`Failure` (``Timeout``), not retried; a new worker takes the place;
- when the caller is interrupted (Ctrl-C, SIGTERM turned into :class:`KeyboardInterrupt`, an
  exception of its ``done``), every worker is stopped before the exception goes on: no process
  is left behind.

The job function must be a top-level function of an importable module (the workers receive it
by reference), its arguments and result picklable.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any

__all__ = ["Failure", "run_supervised", "mp_context", "death_cause"]

PRELOAD = ["numpy", "scipy.integrate", "pandas", "srbfdp.commands.common", "srbfdp.diagnose.analysis",
           "srbfdp.report.writer", "srbfdp.io.firing", "srbfdp.io.design"]

_POLL_S = 1.0  # the longest the parent sleeps without looking at the clock
_STOP_GRACE_S = 2.0  # terminate, then kill after this long


@dataclass(frozen=True)
class Failure:
    """A job that gave no result: ``kind`` (``WorkerDied``, ``Timeout`` or the class name of an
    exception the job function raised) and a one-line ``message``."""

    kind: str
    message: str
    elapsed_s: float | None = None  # how long the (last) try ran


def mp_context():
    """forkserver with :data:`PRELOAD` imported once, else spawn.

    Not fork: the parent has threads (rich's refresh); forkserver starts workers from a clean
    process that has the numerical stack imported already.
    """
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(PRELOAD)
        return ctx
    return mp.get_context("spawn")


def death_cause(exitcode: int | None) -> str:
    """How a worker ended, from its exit code: ``killed by signal 9 (SIGKILL; out of memory?)``."""
    if exitcode is None:
        return "the worker process ended without an exit code"
    if exitcode < 0:
        num = -exitcode
        try:
            name = signal.Signals(num).name
        except ValueError:
            name = "unknown signal"
        hint = "; out of memory?" if num == getattr(signal, "SIGKILL", 9) else ""
        return f"the worker process was killed by signal {num} ({name}{hint})"
    return f"the worker process exited with code {exitcode}"


def _exc_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    msg = " ".join(f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ").split())
    return (msg[:497] + "...") if len(msg) > 500 else msg


def _worker_main(conn, fn: Callable[..., Any]) -> None:
    """A worker: run ``fn(*args)`` for each ``(job_id, args)`` received until ``None`` or EOF."""
    # Ctrl-C reaches the whole process group: the parent decides, the workers wait to be stopped.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if msg is None:
            return
        jid, args = msg
        try:
            reply = (jid, True, fn(*args))
        except BaseException as exc:  # noqa: BLE001  (a job's SystemExit is its failure, not the worker's)
            reply = (jid, False, (type(exc).__name__, _exc_line(exc)))
        try:
            conn.send(reply)
        except (EOFError, OSError):
            return
        except Exception as exc:  # an unpicklable result
            conn.send((jid, False, (type(exc).__name__, f"the result could not be sent back: {_exc_line(exc)}")))


class _Worker:
    def __init__(self, ctx, fn):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child, fn), name="srbfdp-batch-worker", daemon=True)
        self.proc.start()
        child.close()
        self.job: int | None = None
        self.started = 0.0
        self.closed = False

    def give(self, jid: int, args: tuple) -> None:
        self.job, self.started = jid, time.monotonic()
        try:
            self.conn.send((jid, args))
        except (EOFError, OSError):  # died already: its sentinel says how
            pass

    def stop(self, grace: float = _STOP_GRACE_S) -> None:
        """Terminate (then kill) the process and reap it; a stopped worker stays stopped."""
        if self.closed:
            return
        if self.proc.exitcode is None:
            self.proc.terminate()
            self.proc.join(grace)
            if self.proc.exitcode is None:
                self.proc.kill()
                self.proc.join()
        self.close()

    def close(self) -> None:
        self.closed = True
        self.conn.close()
        try:
            self.proc.close()
        except ValueError:  # still running (cannot happen after stop/join)
            pass


def run_supervised(
    fn: Callable[..., Any],
    jobs: Sequence[tuple],
    n_workers: int,
    done: Callable[[int, Any], None],
    *,
    timeout: float | None = None,
    retries: int = 1,
    ctx=None,
) -> None:
    """Run ``fn(*jobs[i])`` for every ``i`` in ``n_workers`` processes; ``done(i, result)`` as each ends.

    ``result`` is what ``fn`` returned, or a :class:`Failure` when the job's worker died
    (after ``retries`` more tries in fresh processes), the job ran longer than ``timeout``
    seconds, or ``fn`` raised. ``done`` is called in this process, in completion order.
    """
    ctx = ctx or mp_context()
    n_workers = max(1, min(int(n_workers), len(jobs)))
    pending: deque[int] = deque(range(len(jobs)))
    tries = [0] * len(jobs)
    workers: list[_Worker] = []
    try:
        while pending or any(w.job is not None for w in workers):
            # hand out work: idle workers first, then new ones up to n_workers
            for w in workers:
                if pending and w.job is None:
                    jid = pending.popleft()
                    w.give(jid, jobs[jid])
            while pending and len(workers) < n_workers:
                w = _Worker(ctx, fn)
                workers.append(w)
                jid = pending.popleft()
                w.give(jid, jobs[jid])
            now = time.monotonic()
            wait_s = _POLL_S
            if timeout is not None:
                for w in workers:
                    if w.job is not None:
                        wait_s = min(wait_s, max(0.0, w.started + timeout - now))
            ready = set(wait([w.conn for w in workers] + [w.proc.sentinel for w in workers], timeout=wait_s))
            for w in list(workers):
                dead = w.proc.sentinel in ready
                if w.conn in ready:
                    try:
                        jid, ok, payload = w.conn.recv()
                    except (EOFError, OSError):  # it died (maybe mid-message): its exit code says how
                        dead = True
                    else:
                        w.job = None
                        done(jid, payload if ok else Failure(*payload, round(time.monotonic() - w.started, 4)))
                if not dead:
                    continue
                w.proc.join(_STOP_GRACE_S)
                jid, cause, ran = w.job, death_cause(w.proc.exitcode), round(time.monotonic() - w.started, 4)
                w.stop()
                workers.remove(w)
                if jid is None:  # an idle worker: the next hand-out replaces it
                    continue
                tries[jid] += 1
                if tries[jid] <= retries:  # once more, in a process of its own
                    nw = _Worker(ctx, fn)
                    workers.append(nw)
                    nw.give(jid, jobs[jid])
                else:
                    done(jid, Failure("WorkerDied", cause + (f" on each of {tries[jid]} tries" if tries[jid] > 1 else ""), ran))
            if timeout is not None:
                now = time.monotonic()
                for w in list(workers):
                    if w.job is not None and now - w.started > timeout:
                        jid = w.job
                        w.stop()
                        workers.remove(w)
                        done(jid, Failure("Timeout", f"took longer than --timeout {timeout:g} s", round(now - w.started, 4)))
    except BaseException:
        for w in workers:
            if not w.closed and w.proc.exitcode is None:
                w.proc.terminate()
        for w in workers:
            w.stop()
        workers.clear()
        raise
    finally:
        for w in workers:  # the normal end: ask, then insist
            try:
                w.conn.send(None)
            except (EOFError, OSError):
                pass
        for w in workers:
            if not w.closed:
                w.proc.join(_STOP_GRACE_S)
            w.stop()
