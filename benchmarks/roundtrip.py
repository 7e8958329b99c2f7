"""Round trip: simulate firings with known holes, reconstruct them, print the errors.

Run: python benchmarks/roundtrip.py [--quick]
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from srbfdp.diagnose.analysis import AnalyzeOptions, analyze_firing
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.results import Firing

ROOT = Path(__file__).resolve().parents[1]


def noisy(sim, pn=0.002, fn=0.003, seed=0):
    rng = np.random.default_rng(seed)
    p = sim.pressure + pn * sim.pressure.max() * rng.standard_normal(sim.time.size)
    f = sim.thrust + fn * np.abs(sim.thrust).max() * rng.standard_normal(sim.time.size)
    return Firing(time=sim.time, pressure=p, thrust=f, source="sim")


def score(sim, res, motor):
    """Errors on the analysis grid (a fast record is analysed on block means): the truth is
    interpolated there."""
    rec = res.reconstruction
    act = rec.active
    t = rec.time

    def truth(x):
        return np.interp(t, sim.time, x)

    hole = truth(sim.hole_area)
    err = rec.hole_area[act] - hole[act]
    hmax = max(sim.hole_area.max(), 1e-12)
    th = res.thrust

    def rms_rel(a, b, m):
        return float(np.sqrt(np.mean((a[m] - b[m]) ** 2)) / max(np.abs(b[m]).max(), 1e-12))

    return {
        "hole_rms_of_max": float(np.sqrt(np.mean(err**2)) / hmax),
        "hole_max_abs_of_throat": float(np.abs(rec.hole_area[act]).max() / motor.nozzle.throat_area),
        "detected": res.breach.detected, "onset": res.breach.onset_s, "mode": res.fault_mode, "site": res.breach.site,
        "nozzle_rms": rms_rel(th.nozzle, truth(sim.thrust_nozzle), act),
        "hole_thrust_rms": rms_rel(th.hole, truth(sim.thrust_hole), act) if sim.thrust_hole.max() > 0 else 0.0,
        "cell_rms": rms_rel(th.axial_model, truth(sim.thrust), act),
    }


def main():
    motor = load_design(ROOT / "configs" / "subscale-demo.yaml")
    cases = {
        "nominal": None,
        "forward": FaultSpec(motor.site("port_closure"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3),
        "side": FaultSpec(motor.site("side_wall"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3),
        "side_heat": FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=2e-3),
    }
    for method in ("dynamic", "quasi-steady"):
        for name, f in cases.items():
            sim = simulate(motor, rate=1000, fault=f)
            t0 = time.perf_counter()
            res = analyze_firing(noisy(sim), motor, AnalyzeOptions(method=method))
            dt = time.perf_counter() - t0
            s = score(sim, res, motor)
            print(f"{method:12s} {name:9s} " + " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in s.items()) + f" t={dt:.2f}s")


if __name__ == "__main__":
    main()
