"""False-alarm rate and detection delay of the onset detector on simulated firings.

Run: python benchmarks/detector_stats.py [n_nominal]
Nominal: one LDPM firing (and SDE firings with 1 % process noise), analysed under many seeds of
0.2 % pressure and 0.3 % thrust noise. Breaches: side-wall and disk-edge holes at several growth
speeds; the delay is the detector's alarm and its onset estimate minus the time the hole starts
to grow (onset + heating delay).
"""

import sys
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
                  thrust=sim.thrust + 0.003 * sim.thrust.max() * rng.standard_normal(sim.time.size))


def main(n=200):
    motor = load_design(ROOT / "configs" / "subscale-demo.yaml")
    sim = simulate(motor, rate=1000)
    alarms = sum(analyze_firing(measured(sim, s), motor).breach.detected for s in range(n))
    sde_alarms = 0
    n_sde = max(n // 10, 5)
    for s in range(n_sde):
        sde = simulate(motor, rate=1000, process_noise=0.01, seed=1000 + s)
        sde_alarms += analyze_firing(measured(sde, s), motor).breach.detected
    print(f"nominal ODE firings: {alarms} false alarms in {n} ({alarms / n:.1%}); "
          f"with 1 % process noise: {sde_alarms} in {n_sde}")
    print("breach                      growth      detected  alarm-start  onset_est-start  (s)")
    for site in ("side_wall", "port_closure"):
        for v in (0.5e-3, 1e-3, 2e-3, 4e-3):
            f = FaultSpec(motor.site(site), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=v)
            bsim = simulate(motor, rate=1000, fault=f)
            res = [analyze_firing(measured(bsim, s), motor).breach for s in range(5)]
            det = [r for r in res if r.detected]
            start = f.onset + f.delay
            alarm = np.median([r.detector["alarm_s"] - start for r in det]) if det else float("nan")
            est = np.median([r.onset_s - start for r in det]) if det else float("nan")
            print(f"{site:14s} {v * 1e3:4.1f} mm/s radius   {len(det)}/5      {alarm:+.3f}       {est:+.3f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
