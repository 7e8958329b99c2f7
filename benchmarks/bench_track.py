"""Timing of ``srbfdp track``: a 12 s firing at 1 kHz tracked with 0.1 s windows.

Run: ``python benchmarks/bench_track.py``. Prints the wall time of the core
(:func:`srbfdp.inference.track.track`: burn window, Eq. 20 terms, windowed inference, change
test) and of the whole command (:func:`srbfdp.commands.track.run_track`: read the CSV, track,
write the report folder with its plots).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from srbfdp.commands.track import run_track
from srbfdp.inference.track import track
from srbfdp.io.design import load_design
from srbfdp.io.firing import write_firing
from srbfdp.model.ldpm import simulate
from srbfdp.results import Firing

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"


def main():
    motor = load_design(CONFIG)
    sim = simulate(motor, duration=12.0, rate=1000.0, process_noise=0.01, seed=1)
    p = sim.pressure + 0.002 * sim.pressure.max() * np.random.default_rng(2).standard_normal(sim.time.size)
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        res = track(sim.time, p, motor, window=0.1)
        best = min(best, time.perf_counter() - t0)
    print(f"track core, {sim.time.size} samples ({sim.time[-1]:.1f} s at 1 kHz), 0.1 s windows: "
          f"{best * 1e3:.0f} ms ({res.time.size} windows, decimation {res.decimation})")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "firing.csv"
        write_firing(Firing(time=sim.time, pressure=p), path)
        t0 = time.perf_counter()
        run_track(path, motor_path=CONFIG, out=Path(tmp) / "rep", window=0.1)
        print(f"run_track (read CSV, track, write report with plots): {(time.perf_counter() - t0) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
