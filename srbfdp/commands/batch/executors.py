"""Executors of ``srbfdp batch``: the per-firing function run in supervised local worker
processes (:mod:`srbfdp.commands.batch.pool`) or on dask.distributed workers, each row handed to a
``done(job, row)`` callback in this process as it completes.
"""

from __future__ import annotations

import os
import time

from .discover import Task
from .firing import Row, empty_row, one_line, analyze_one
from .pool import Failure, run_supervised
from ...errors import OptionError


Job = tuple[Task, str]  # task, absolute report folder


def _args(job: Job, options, force) -> tuple:
    t, rep = job
    return (str(t.path.absolute()), str(t.design.absolute()), rep, options, force)


def run_local(jobs: list[Job], options, force, n_procs: int, done, *, fn=analyze_one,
               timeout: float | None = None) -> None:
    """The firings in ``n_procs`` supervised worker processes (:mod:`srbfdp.commands.batch.pool`): a
    worker that dies fails its firing only (after one retry), a firing over ``timeout`` seconds
    is stopped."""

    def on_result(i: int, res) -> None:
        job = jobs[i]
        done(job, _failure_row(job, res) if isinstance(res, Failure) else res)

    run_supervised(fn, [_args(j, options, force) for j in jobs], n_procs, on_result, timeout=timeout, retries=1)


def _failure_row(job: Job, f: Failure) -> Row:
    t, _ = job
    row = empty_row(str(t.path), str(t.design) if t.design else None, None)
    row.update(status="error", error=f"{t.path}: {f.message}", error_type=f.kind, elapsed_s=f.elapsed_s)
    return row


def _error_row(job: Job, exc: BaseException) -> Row:
    t, rep = job
    row = empty_row(str(t.path), str(t.design) if t.design else None, None)
    row["status"] = "error"
    msg, kind = one_line(exc)
    row["error"], row["error_type"] = f"{t.path}: the worker failed: {msg}", kind
    return row


def check_dask():
    try:
        import distributed  # noqa: F401  (the dask.distributed package)
    except ImportError:
        raise OptionError(
            "the dask executor needs dask.distributed: pip install 'srbfdp[dask]'", field="--executor"
        ) from None
    return distributed


def _dask_call(fn, started: str | None, key: str, *args) -> Row:
    """The task of one firing on a dask worker: say it started (the client's clock of
    ``--timeout`` runs from then), then run the per-firing function."""
    if started:
        try:
            import distributed

            distributed.Queue(started).put((key, distributed.get_worker().address))
        except Exception:  # noqa: BLE001  (no time limit for this firing rather than no firing)
            pass
    return fn(*args)


def run_dask(jobs: list[Job], options, force, n_procs: int, scheduler: str | None, done, *, fn=analyze_one,
              timeout: float | None = None) -> None:
    distributed = check_dask()
    cluster = None
    try:
        if scheduler:
            try:
                client = distributed.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise OptionError(f"cannot reach the dask scheduler {scheduler!r}: {exc}", field="--scheduler") from None
        else:
            cluster = distributed.LocalCluster(
                n_workers=n_procs, threads_per_worker=1, processes=True, dashboard_address=None,
            )
            client = distributed.Client(cluster)
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    futs = {}
    try:
        started = f"srbfdp-batch-started-{os.urandom(4).hex()}" if timeout is not None else None
        starts = distributed.Queue(started, client=client) if started else None
        for job in jobs:
            key = f"srbfdp-batch-{job[0].name}-{os.urandom(4).hex()}"
            f = client.submit(_dask_call, fn, started, key, *_args(job, options, force), pure=False, key=key)
            futs[f] = job
        if starts is None:
            for fut in distributed.as_completed(list(futs)):
                done(futs[fut], _dask_row(futs[fut], fut))
        else:
            _dask_wait(distributed, client, futs, starts, timeout, cluster is not None, done)
    except BaseException:
        client.cancel(list(futs))
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _dask_row(job: Job, fut) -> Row:
    try:
        return fut.result()
    except Exception as exc:  # KilledWorker (the task's workers died), a lost connection ...
        row = _error_row(job, exc)
        if type(exc).__name__ == "KilledWorker":
            row["error_type"] = "WorkerDied"
        return row


def _dask_wait(distributed, client, futs: dict, starts, timeout: float, own_cluster: bool, done) -> None:
    """Rows as the futures complete; a firing running longer than ``timeout`` (from the moment
    its task said it started) is cancelled and is a ``Timeout`` row. Dask cannot stop a running
    task: on a cluster of this batch its worker is restarted, on a shared scheduler the task
    runs on in the background and its result is dropped."""
    pending = dict(futs)
    began: dict[str, tuple[float, str]] = {}
    by_key = {f.key: f for f in futs}
    while pending:
        try:
            finished = distributed.wait(list(pending), timeout=0.5, return_when="FIRST_COMPLETED").done
        except TimeoutError:
            finished = set()
        for fut in finished:
            job = pending.pop(fut, None)
            if job is not None:
                done(job, _dask_row(job, fut))
        try:
            news = starts.get(timeout=0.05, batch=True) or []
        except (TimeoutError, OSError):
            news = []
        now = time.monotonic()
        for key, addr in news:
            began.setdefault(key, (now, addr))
        for key, (t0, addr) in list(began.items()):
            fut = by_key.get(key)
            if fut not in pending or now - t0 <= timeout:
                continue
            job = pending.pop(fut)
            del began[key]
            fut.cancel()
            if own_cluster:
                try:
                    client.restart_workers([addr], timeout=30)
                except Exception:  # noqa: BLE001  (the row is what matters)
                    pass
            row = empty_row(str(job[0].path), str(job[0].design), None)
            row.update(status="error", error=f"{job[0].path}: took longer than --timeout {timeout:g} s",
                       error_type="Timeout", elapsed_s=round(now - t0, 4))
            done(job, row)
