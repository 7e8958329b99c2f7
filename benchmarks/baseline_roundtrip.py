"""Issue 7 round trip: a design whose S_b(R) is off by 5 % in shape, a nominal sister of the true
motor and a breached firing of it, analysed with a scalar calibration and with the learned baseline.

Run: python benchmarks/baseline_roundtrip.py
"""

import dataclasses
from pathlib import Path

import numpy as np

from srbfdp.diagnose.analysis import analyze_firing
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.results import Firing

ROOT = Path(__file__).resolve().parents[1]


def measured(sim, seed):
    rng = np.random.default_rng(seed)
    return Firing(time=sim.time, pressure=sim.pressure + 0.002 * sim.pressure.max() * rng.standard_normal(sim.time.size),
                  thrust=sim.thrust + 0.003 * sim.thrust.max() * rng.standard_normal(sim.time.size), source=f"sim{seed}")


def shape_off(design, amplitude=0.05):
    """The true motor: the design's S_b(R) tilted by +-5 % along the web (x = R/web): a shape, not a scale."""
    g = design.grain
    x = g.web / g.web_thickness
    factor = 1.0 + amplitude * (2.0 * x - 1.0)
    return design.with_changes(grain=dataclasses.replace(g, area=g.area * factor))


def main():
    design = load_design(ROOT / "configs" / "subscale-demo.yaml")
    true = shape_off(design)
    sister = measured(simulate(true, rate=1000), seed=1)
    for name, fault in {
        "side wall": FaultSpec(true.site("side_wall"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=1.5e-3),
        "forward disk edge": FaultSpec(true.site("port_closure"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3),
        "slow side wall (20 % of throat)": FaultSpec(true.site("side_wall"), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=0.7e-3),
    }.items():
        sim = simulate(true, rate=1000, fault=fault)
        f = measured(sim, seed=2)
        m = (sim.time > 0.05) & (sim.time < sim.burnout_s)
        hmax = sim.hole_area[m].max()
        for label, kw in (("scalar calibration", {}), ("learned baseline", {"nominal": [sister]})):
            res = analyze_firing(f, design, **kw)
            err = np.sqrt(np.mean((res.reconstruction.hole_area[m] - sim.hole_area[m]) ** 2)) / hmax
            print(f"{name:32s} {label:20s} hole RMS {err:6.2%} of max ({hmax * 1e6:.0f} mm2, "
                  f"{hmax / design.nozzle.throat_area:.0%} of throat); detected {res.breach.detected} at {res.breach.onset_s}")
    res = analyze_firing(measured(simulate(true, rate=1000), seed=3), design, nominal=[sister])
    rec = res.reconstruction
    print(f"nominal with baseline: max |hole| {np.abs(rec.hole_area[rec.active]).max() / design.nozzle.throat_area:.2%} of throat, detected {res.breach.detected}")
    res = analyze_firing(measured(simulate(true, rate=1000), seed=3), design)
    rec = res.reconstruction
    print(f"nominal, scalar:       max |hole| {np.abs(rec.hole_area[rec.active]).max() / design.nozzle.throat_area:.2%} of throat, detected {res.breach.detected}")


if __name__ == "__main__":
    main()
