"""Wall time of the LDPM solve: a 12 s firing sampled at 1 kHz (ODE and SDE).

Run: python benchmarks/bench_simulate.py
"""

import time
from pathlib import Path

from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate

ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, n=5):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    motor = load_design(ROOT / "configs" / "subscale-demo.yaml")
    site = motor.site("port_closure")
    cases = {
        "nominal ODE, 12 s, 1 kHz": lambda: simulate(motor, duration=12.0, rate=1000),
        "disk-edge breach ODE, 12 s, 1 kHz": lambda: simulate(
            motor, duration=12.0, rate=1000, fault=FaultSpec(site, onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3)),
        "side-wall breach, heat-transfer law, ODE": lambda: simulate(
            motor, duration=12.0, rate=1000, fault=FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=2e-3)),
        "nominal SDE (process noise 1 %), 12 s, 1 kHz": lambda: simulate(motor, duration=12.0, rate=1000, process_noise=0.01, seed=1),
    }
    for name, fn in cases.items():
        n = 1 if "SDE" in name else 5
        dt, sim = best_of(fn, n)
        print(f"{name:48s} {dt * 1e3:8.1f} ms  ({sim.n_rhs} right-hand-side calls, solver {sim.solver})")


if __name__ == "__main__":
    main()
