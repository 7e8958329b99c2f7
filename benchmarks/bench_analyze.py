"""End-to-end analyze of a 1.2 M-row Parquet firing (100 kHz, 12 s) against pandas read+write.

Run: python benchmarks/bench_analyze.py  (writes into a temporary folder)
Each measurement runs in a fresh process so its peak memory (ru_maxrss) is its own.
"""

import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

MAKE = textwrap.dedent("""
    import numpy as np, sys
    from srbfdp.io.design import load_design
    from srbfdp.io.firing import write_firing
    from srbfdp.model.ldpm import FaultSpec, simulate
    from srbfdp.results import Firing
    m = load_design(sys.argv[2])
    sim = simulate(m, duration=12.0, rate=100_000,
                   fault=FaultSpec(m.site('port_closure'), onset=3.0, initial_radius=1e-3, delay=0.5, erosion_rate=2e-3))
    rng = np.random.default_rng(1)
    p = sim.pressure + 0.002 * sim.pressure.max() * rng.standard_normal(sim.time.size)
    f = sim.thrust + 0.003 * sim.thrust.max() * rng.standard_normal(sim.time.size)
    write_firing(Firing(time=sim.time, pressure=p, thrust=f), sys.argv[1])
    print(sim.time.size)
""")

PANDAS = textwrap.dedent("""
    import resource, sys, time, json
    import pandas as pd
    t0 = time.perf_counter()
    df = pd.read_parquet(sys.argv[1])
    t1 = time.perf_counter()
    df.to_parquet(sys.argv[2] + '.parquet')
    df.to_csv(sys.argv[2] + '.csv', index=False)
    t2 = time.perf_counter()
    print(json.dumps({"read_s": t1 - t0, "write_s": t2 - t1, "raw_MB": df.memory_usage().sum() / 1e6,
                      "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
""")

ANALYZE = textwrap.dedent("""
    import resource, sys, time, json
    t0 = time.perf_counter()
    from srbfdp.commands.analyze import analyze
    t1 = time.perf_counter()
    run = analyze(sys.argv[1], motor_path=sys.argv[2], out=sys.argv[3], force=True)
    t2 = time.perf_counter()
    print(json.dumps({"import_s": t1 - t0, "analyze_total_s": t2 - t1, **run.timings,
                      "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "detected": run.result.breach.detected, "onset_s": run.result.breach.onset_s}))
""")


def run(code, *args):
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], check=True, capture_output=True, text=True)
    return out.stdout.strip().splitlines()[-1]


def main():
    motor = ROOT / "configs" / "subscale-demo.yaml"
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        firing = d / "fast.parquet"
        n = run(MAKE, firing, motor)
        print(f"firing: {n} rows, {firing.stat().st_size / 1e6:.1f} MB parquet")
        base = json.loads(run(PANDAS, firing, d / "copy"))
        print(f"pandas read {base['read_s']:.2f} s + write (parquet+csv) {base['write_s']:.2f} s = "
              f"{base['read_s'] + base['write_s']:.2f} s; raw table {base['raw_MB']:.0f} MB, peak RSS {base['peak_MB']:.0f} MB")
        res = json.loads(run(ANALYZE, firing, motor, d / "report"))
        print(f"srbfdp analyze: {res['analyze_total_s']:.2f} s end to end (read {res['read_s']:.2f}, analysis "
              f"{res['analyze_s']:.2f}, report {res['write_s']:.2f}; imports {res['import_s']:.2f} s); "
              f"peak RSS {res['peak_MB']:.0f} MB; breach {res['detected']} at {res['onset_s']}")
        ratio = res["analyze_total_s"] / (base["read_s"] + base["write_s"])
        print(f"ratio to pandas read+write: {ratio:.2f}x; peak memory / raw table: {res['peak_MB'] / base['raw_MB']:.1f}x")


if __name__ == "__main__":
    main()
