"""analyze against the floor: whole processes, alternated, against the fastest honest yardstick.

Run: python benchmarks/bench_floor.py [--repeat 3] [--big]   (writes into a temporary folder)

Firings (written once, then timed): a 1.2 M-row, 3-channel Parquet firing (100 kHz, 12 s) and a
20-channel one of the same rows of which the analysis uses 3 (the other 17 are auxiliary
channels in volts); with ``--big`` also a 12 M-row, 3-channel one (100 kHz, 120 s). The trace is a
``srbfdp simulate`` firing of ``configs/subscale-demo.yaml`` with a case breach at 1 kHz,
interpolated to 100 kHz, with measurement noise.

For each firing, alternated ``--repeat`` times, each a fresh process:

(a) the yardstick: ``python -c`` that reads the Parquet with pandas and writes it back as
    Parquet (the floor: reading the firing and writing a table of it);
(b) ``srbfdp analyze FILE --motor configs/subscale-demo.yaml --out DIR --force`` (and, for the
    1.2 M-row 3-channel firing, the same with ``--no-plots``).

Printed: the median wall time of each, their ratio (median of the per-round ratios, each round
timing both back to back), the same for CPU time (user + system of the child: less moved by
other load on the machine than wall time), the peak RSS of each (ru_maxrss of the child) and
its ratio to the used channels' raw size, and srbfdp's own breakdown from the ``analyze``
library call in a third process (figures drawn by the worker process, as the CLI does): import,
read (design, firing, cleaning, channel health), analysis, and the report's tables, the wait for
the figures, page and files.
Also ``srbfdp --help`` start-up against ``python -c pass`` and a failed-input exit. The
machine's load (``os.getloadavg``) is printed before and after: timings are only comparable
within one run. srbfdp's sources are byte-compiled first, as ``pip install`` leaves them.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MOTOR = ROOT / "configs" / "subscale-demo.yaml"
RATE = 100_000.0

MAKE = textwrap.dedent("""
    import sys, tempfile
    from pathlib import Path
    import numpy as np, pyarrow as pa, pyarrow.parquet as pq
    from srbfdp.commands.simulate import simulate_to_file
    out, motor, seconds, channels = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
    rate = float(sys.argv[5])
    with tempfile.TemporaryDirectory() as d:
        sim_path = Path(d) / "sim.parquet"
        simulate_to_file(motor, sim_path, duration=min(seconds, 12.0), rate=1000.0, seed=1,
                         fault={"site": "port_closure", "onset": 3.0, "initial_radius": 1e-3,
                                "delay": 0.5, "erosion_rate": 2e-3})
        sim = pq.read_table(sim_path).to_pandas()
    ts, ps, fs = (sim[c].to_numpy() for c in ("time_s", "pressure_Pa", "thrust_N"))
    n = int(round(seconds * rate))
    t = ts[0] + np.arange(n) / rate
    tw = np.mod(t - ts[0], ts[-1] - ts[0]) + ts[0]   # a longer record repeats the firing
    rng = np.random.default_rng(1)
    p = np.interp(tw, ts, ps); p += 0.002 * ps.max() * rng.standard_normal(n)
    f = np.interp(tw, ts, fs); f += 0.003 * fs.max() * rng.standard_normal(n)
    cols = {"time_s": t, "pressure_Pa": p, "thrust_N": f}
    for k in range(channels - 3):
        cols[f"aux{k + 1:02d}_V"] = rng.standard_normal(n)
    pq.write_table(pa.table(cols), out)
    print(n)
""")

YARDSTICK = textwrap.dedent("""
    import sys
    import pandas as pd
    pd.read_parquet(sys.argv[1]).to_parquet(sys.argv[2], index=False)
""")

BREAKDOWN = textwrap.dedent("""
    import json, resource, sys, time
    t0 = time.perf_counter()
    from srbfdp.commands.analyze import analyze
    t1 = time.perf_counter()
    run = analyze(sys.argv[1], motor_path=sys.argv[2], out=sys.argv[3], force=True,
                  plots=sys.argv[4] == "plots", plot_process=True)  # as the CLI draws them
    t2 = time.perf_counter()
    print(json.dumps({"import_s": t1 - t0, "total_s": t2 - t1, **run.timings,
                      "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "detected": bool(run.result.breach.detected)}))
""")


def srbfdp_exe() -> list[str]:
    exe = shutil.which("srbfdp", path=str(Path(sys.executable).parent)) or shutil.which("srbfdp")
    return [exe] if exe else [sys.executable, "-m", "srbfdp.cli"]


def timed(cmd: list[str], *, ok=(0,)) -> tuple[float, float, float]:
    """(wall seconds, peak RSS MB, CPU seconds) of one child process: ru_maxrss, ru_utime and
    ru_stime of a fresh wait4."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    if code not in ok:
        err = proc.stderr.read().decode(errors="replace")[-2000:]
        raise SystemExit(f"{cmd} exited {code}:\n{err}")
    proc.stderr.close()
    return wall, usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime


def compare(name: str, a: list[str], b: list[str], repeat: int, *, ok_b=(0,)) -> dict:
    """Alternate a (yardstick) and b; medians, median per-round ratio, peak RSS."""
    ta, tb, ra, rb, ratio, ca, cb, cratio = [], [], [], [], [], [], [], []
    for i in range(repeat):
        order = (("a", a), ("b", b)) if i % 2 == 0 else (("b", b), ("a", a))
        got = {}
        for key, cmd in order:
            got[key] = timed(cmd, ok=ok_b if key == "b" else (0,))
        ta.append(got["a"][0]); ra.append(got["a"][1])
        tb.append(got["b"][0]); rb.append(got["b"][1])
        ratio.append(got["b"][0] / got["a"][0])
        ca.append(got["a"][2]); cb.append(got["b"][2])
        cratio.append(got["b"][2] / max(got["a"][2], 1e-9))
    out = {"name": name, "yard_s": statistics.median(ta), "srbfdp_s": statistics.median(tb),
           "ratio": statistics.median(ratio), "ratios": ratio,
           "yard_cpu_s": statistics.median(ca), "srbfdp_cpu_s": statistics.median(cb),
           "cpu_ratio": statistics.median(cratio),
           "yard_MB": max(ra), "srbfdp_MB": max(rb)}
    print(f"{name}: yardstick {out['yard_s']:.2f} s ({out['yard_MB']:.0f} MB), srbfdp {out['srbfdp_s']:.2f} s "
          f"({out['srbfdp_MB']:.0f} MB); ratio {out['ratio']:.2f}x "
          f"(rounds: {', '.join(f'{r:.2f}' for r in ratio)}); CPU {out['yard_cpu_s']:.2f} s vs "
          f"{out['srbfdp_cpu_s']:.2f} s, ratio {out['cpu_ratio']:.2f}x", flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--big", action="store_true", help="also the 12 M-row firing")
    args = ap.parse_args(argv)
    exe = srbfdp_exe()
    print(f"load average {os.getloadavg()}; {os.cpu_count()} CPUs", flush=True)
    # pip byte-compiles what it installs (pandas and pyarrow of the yardstick are); an editable
    # install under PYTHONDONTWRITEBYTECODE would compile srbfdp's sources in every process (0.3 s)
    import compileall

    compileall.compile_dir(str(ROOT / "srbfdp"), quiet=1)
    print("srbfdp byte-compiled, as pip installs it", flush=True)
    with tempfile.TemporaryDirectory(prefix="srbfdp-bench-") as d:
        d = Path(d)
        firings = [("1.2M rows x 3 channels", d / "fast3.parquet", 12.0, 3),
                   ("1.2M rows x 20 channels (3 used)", d / "fast20.parquet", 12.0, 20)]
        if args.big:
            firings.append(("12M rows x 3 channels", d / "big3.parquet", 120.0, 3))
        for label, path, seconds, channels in firings:
            subprocess.run([sys.executable, "-c", MAKE, str(path), str(MOTOR), str(seconds), str(channels),
                            str(RATE)], check=True, capture_output=True)
            rows = int(seconds * RATE)
            used_mb = rows * 3 * 8 / 1e6
            print(f"\n{label}: {path.stat().st_size / 1e6:.0f} MB Parquet; the used channels are "
                  f"{used_mb:.0f} MB of float64", flush=True)
            yard = [sys.executable, "-c", YARDSTICK, str(path), str(d / "copy.parquet")]
            ana = [*exe, "analyze", str(path), "--motor", str(MOTOR), "--out", str(d / "report"), "--force"]
            res = compare(label, yard, ana, args.repeat)
            print(f"  peak RSS / used channels' raw size: {res['srbfdp_MB'] / used_mb:.1f}x")
            if channels == 3 and seconds == 12.0:
                compare(f"{label}, analyze --no-plots", yard, [*ana, "--no-plots"], args.repeat)
            br = subprocess.run([sys.executable, "-c", BREAKDOWN, str(path), str(MOTOR), str(d / "report2"), "plots"],
                                check=True, capture_output=True, text=True)
            b = json.loads(br.stdout.strip().splitlines()[-1])
            print(f"  breakdown (library call, {b['total_s'] + b['import_s']:.2f} s): import {b['import_s']:.2f} s, "
                  f"read {b['read_s']:.2f} s, analysis {b['analyze_s']:.2f} s, report {b['write_s']:.2f} s "
                  f"(tables {b.get('tables_s', 0):.2f}, plots {b.get('plots_s', 0):.2f} waiting for the figures' worker, page {b.get('page_s', 0):.2f}, "
                  f"files {b.get('files_s', 0):.2f}); peak {b['peak_MB']:.0f} MB; breach detected: {b['detected']}",
                  flush=True)
        print()
        compare("start-up: python -c pass vs srbfdp --help", [sys.executable, "-c", "pass"], [*exe, "--help"],
                max(args.repeat, 5))
        compare("failed input: python -c pass vs srbfdp analyze missing.csv (exit 2)",
                [sys.executable, "-c", "pass"], [*exe, "analyze", str(d / "missing.csv"), "--motor", str(MOTOR)],
                max(args.repeat, 5), ok_b=(2,))
    print(f"\nload average {os.getloadavg()}", flush=True)


if __name__ == "__main__":
    main()
