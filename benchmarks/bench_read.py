"""Time read_firing against a raw pandas read on a 1.2 M-row firing (CSV and Parquet).

Run: ``python benchmarks/bench_read.py [n_rows]``. Prints seconds; not a test.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from srbfdp.io.firing import read_firing

PSI = 0.45359237 * 9.80665 / 0.0254**2
LBF = 0.45359237 * 9.80665


def _best(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(n: int = 1_200_000) -> None:
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.5e-5, 1.5e-5, n))
    p = 101325 + 5e6 * np.clip(np.sin(np.pi * t / t[-1]), 0, None) + rng.normal(0, 5e3, n)
    f = 2e3 * (p - 101325) / 5e6 + rng.normal(0, 2.0, n)
    daq = pd.DataFrame({"Time (ms)": t * 1e3, "Chamber Pressure (psig)": (p - 101325) / PSI,
                        "Thrust (lbf)": f / LBF})
    with tempfile.TemporaryDirectory() as tmp:
        csv, pq = Path(tmp) / "big.csv", Path(tmp) / "big.parquet"
        daq.to_csv(csv, index=False)
        daq.to_parquet(pq, index=False)
        read_firing(pq)  # warm up imports and the unit registry
        print(f"{n} rows; CSV {csv.stat().st_size / 1e6:.1f} MB, Parquet {pq.stat().st_size / 1e6:.1f} MB")
        for label, path, raw in (("csv", csv, lambda: pd.read_csv(csv)),
                                 ("parquet", pq, lambda: pd.read_parquet(pq))):
            t_raw = _best(raw)
            t_read = _best(lambda: read_firing(path))
            t_desp = _best(lambda: read_firing(path, despike=True))
            print(f"{label:8s} raw pandas {t_raw:.3f} s   read_firing {t_read:.3f} s   "
                  f"read_firing(despike) {t_desp:.3f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_200_000)
