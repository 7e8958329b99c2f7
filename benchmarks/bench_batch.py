"""Wall time of ``srbfdp batch`` on 20 firings: --jobs 1, --jobs 2, and a dask LocalCluster.

Run: ``python benchmarks/bench_batch.py [n_firings] [rate_hz]`` (defaults 20 and 1000 Hz).
Simulates six firings (the subscale demo design; two thirds with a breach), copies them to
``n_firings`` in four folders, then times forced batches of them. Prints seconds and speed-ups;
not a test. The cores may be shared with other processes: the load average is printed too.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from srbfdp.commands.batch.run import run_batch
from srbfdp.commands.simulate import simulate_to_file

DEMO = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"


def make_campaign(root: Path, n: int, rate: float, distinct: int = 6) -> None:
    """``n`` firings in four folders: ``distinct`` simulated ones (a third nominal, a third port
    closure, a third side wall), copied round-robin; each copy is a firing of its own to batch."""
    sims = []
    for i in range(min(n, distinct)):
        fault = None
        if i % 3 == 1:
            fault = {"site": "port_closure", "onset": 3.0 + 0.1 * i, "delay": 0.5, "erosion_rate": 4e-3}
        elif i % 3 == 2:
            fault = {"site": "side_wall", "onset": 4.0 + 0.1 * i, "delay": 0.5, "erosion_rate": 2e-3}
        path = root / "_sim" / f"sim{i}.csv"
        simulate_to_file(DEMO, path, rate=rate, fault=fault, pressure_noise=0.002, thrust_noise=0.003, seed=100 + i)
        sims.append(path)
    for i in range(n):
        folder = root / f"day{i % 4}"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(sims[i % len(sims)], folder / f"firing{i:02d}.csv")
        shutil.copyfile(DEMO, folder / "motor.yaml")
    shutil.rmtree(root / "_sim")


def timed(label: str, **kw) -> float:
    t0 = time.perf_counter()
    run = run_batch(kw.pop("root"), force=True, **kw)
    dt = time.perf_counter() - t0
    c = run.counts()
    print(f"{label:<28} {dt:7.2f} s   ({c['ok']} ok, {c['error']} failed, {c['breach']} breaches)", flush=True)
    assert c["error"] == 0, [r["error"] for r in run.rows if r["error"]]
    return dt


def main(n: int = 20, rate: float = 1000.0) -> None:
    print(f"{n} firings at {rate:g} Hz, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        root, out = Path(tmp) / "campaign", Path(tmp) / "reports"
        t0 = time.perf_counter()
        make_campaign(root, n, rate)
        print(f"{'simulate the campaign':<28} {time.perf_counter() - t0:7.2f} s", flush=True)
        t1 = timed("--jobs 1 (this process)", root=root, out=out, jobs=1)
        t2 = timed("--jobs 2 (process pool)", root=root, out=out, jobs=2)
        t0 = time.perf_counter()
        run_batch(root, out=out, jobs=2)
        print(f"{'--jobs 2, all unchanged':<28} {time.perf_counter() - t0:7.2f} s", flush=True)
        try:
            import distributed
        except ImportError:
            print("dask: not installed (pip install 'srbfdp[dask]')")
            td = None
        else:
            t0 = time.perf_counter()
            with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                          dashboard_address=None) as cluster:
                print(f"{'dask LocalCluster start':<28} {time.perf_counter() - t0:7.2f} s", flush=True)
                td = timed("dask, 2 workers (running)", root=root, out=out, scheduler=cluster.scheduler_address)
            tdl = timed("--executor dask (own cluster)", root=root, out=out, jobs=2, executor="dask")
        print(f"load average now {os.getloadavg()[0]:.2f} (other processes share the cores when it is above 0)")
        print(f"speed-up --jobs 2 over --jobs 1: {t1 / t2:.2f}x")
        if td is not None:
            print(f"speed-up dask (2 workers, cluster running) over --jobs 1: {t1 / td:.2f}x; "
                  f"with the cluster started by batch: {t1 / tdl:.2f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20, float(sys.argv[2]) if len(sys.argv) > 2 else 1000.0)
