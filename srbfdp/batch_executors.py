"""Executors of ``srbfdp batch``: the per-firing function run in this process, in a local
process pool or on dask.distributed workers, each row handed to a ``done`` callback as it completes.
"""

from __future__ import annotations

import os
from collections.abc import Callable

from .batch_discover import Task
from .batch_firing import Row, _empty_row, _one_line, analyze_one
from .errors import OptionError


Job = tuple[Task, str]  # task, absolute report folder


def _run_serial(jobs: list[Job], options, force, done: Callable[[Job, Row], None]) -> None:
    for job in jobs:
        t, rep = job
        done(job, analyze_one(str(t.path.absolute()), str(t.design.absolute()), rep, options, force))


_PRELOAD = ["numpy", "scipy.integrate", "pandas", "srbfdp.pipeline", "srbfdp.diagnose.analysis",
            "srbfdp.report.writer", "srbfdp.io.firing", "srbfdp.io.design"]


def _mp_context():
    import multiprocessing as mp

    # Not fork: the parent has threads (rich's refresh); forkserver starts workers from a clean
    # process that has the numerical stack imported once.
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return mp.get_context("spawn")


def _run_local(jobs: list[Job], options, force, n_procs: int, done) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=n_procs, mp_context=_mp_context())
    try:
        futs = {
            pool.submit(analyze_one, str(t.path.absolute()), str(t.design.absolute()), rep, options, force): (t, rep)
            for t, rep in jobs
        }
        for fut in as_completed(futs):
            job = futs[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker process died (killed, out of memory)
                row = _error_row(job, exc)
            done(job, row)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _error_row(job: Job, exc: BaseException) -> Row:
    t, rep = job
    row = _empty_row(str(t.path), str(t.design) if t.design else None, None)
    row["status"] = "error"
    msg, kind = _one_line(exc)
    row["error"], row["error_type"] = f"{t.path}: the worker failed: {msg}", kind
    return row


def _dask():
    try:
        import distributed  # noqa: F401  (the dask.distributed package)
    except ImportError:
        raise OptionError(
            "the dask executor needs dask.distributed: pip install 'srbfdp[dask]'", field="--executor"
        ) from None
    return distributed


def _run_dask(jobs: list[Job], options, force, n_procs: int, scheduler: str | None, done) -> None:
    distributed = _dask()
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
        for t, rep in jobs:
            f = client.submit(
                analyze_one, str(t.path.absolute()), str(t.design.absolute()), rep, options, force,
                pure=False, key=f"srbfdp-batch-{t.name}-{os.urandom(4).hex()}",
            )
            futs[f] = (t, rep)
        for fut in distributed.as_completed(list(futs)):
            job = futs[fut]
            try:
                row = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection ...
                row = _error_row(job, exc)
            done(job, row)
    except BaseException:
        client.cancel(list(futs))
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
