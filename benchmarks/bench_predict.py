"""Timing and accuracy of ``predict`` (srbfdp.prognose), issues 8 and 16.

Run: ``python benchmarks/bench_predict.py [--repeat 3] [--accuracy] [--seeds N]``. Prints, after
imports and a warm-up, the median of ``--repeat`` (>= 3) runs, wall and CPU time:

* the yardstick: ``analyze_firing`` of the same firing (the whole trace);
* ``predict_firing --model auto --samples 1000`` from a cut-off at 5 s to an 8 s horizon, with
  its parts (analysis of the data up to the cut-off, fits, model error, forward pass);
* ``srbfdp predict --replay`` of 8 cut-offs (``run_predict`` without writing the report: the
  whole-trace analysis for the scores and one prediction per cut-off);

and with ``--accuracy`` the 10 predictions of issue 8 (forward-closure and side-wall breaches,
constant speed and heat-transfer law, 0.2 % pressure noise, 2.0 s and 2.5 s of data after the
onset, horizon 8 s): the physical model (site geometry given) side by side with the paper's
polynomial, with relative error, 5-95 % coverage and band width; with ``--seeds N`` the coverage
over N noise realisations. Calibration on the independent generator: predict_validation.py.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.commands.common import load_motor
from srbfdp.prognose.predict import predict_firing
from srbfdp.results import Firing

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
CASES = [
    ("port_closure", 3.0, dict(delay=0.5, erosion_rate=2.0e-3)),
    ("port_closure", 2.5, {}),
    ("side_wall", 2.5, dict(delay=0.4, erosion_rate=1.0e-3)),
    ("side_wall", 3.5, {}),
    ("port_closure", 3.5, dict(delay=0.3, erosion_rate=1.2e-3, erosion_exponent=0.5)),
]
GEOMETRY = {"port_closure": "disk_edge", "side_wall": "circular"}


def noisy(sim, seed, frac=0.002):
    rng = np.random.default_rng(seed)
    return Firing(time=sim.time, pressure=sim.pressure + frac * sim.pressure.max() * rng.standard_normal(sim.time.size),
                  source=f"sim-{seed}")


def median_of(fn, repeat=3):
    """(median wall time, median CPU time, last result) of ``repeat`` calls. [s]"""
    walls, cpus, out = [], [], None
    for _ in range(max(repeat, 3)):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return float(np.median(walls)), float(np.median(cpus)), out


def timed_once(fn):
    """(wall time, CPU time, result) of one call. [s]"""
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--accuracy", action="store_true", help="also the 10 predictions of issue 8")
    args = ap.parse_args()
    motor = load_motor(DESIGN)
    sims = [(s, o, kw, simulate(motor, rate=1000.0, fault=FaultSpec(motor.site(s), onset=o, initial_radius=1e-3, **kw)))
            for s, o, kw in CASES]

    # timing: the first case (forward-closure breach at 3 s), 1 kHz
    firing = noisy(sims[0][3], 10)
    from srbfdp.diagnose.analysis import analyze_firing

    analyze_firing(firing, motor)
    predict_firing(firing, motor, 5.0, to=8.0, model="auto", samples=200)  # warm-up
    w_an, c_an, _ = median_of(lambda: analyze_firing(firing, motor), args.repeat)
    print(f"yardstick: analyze_firing of the whole trace ({firing.time.size} samples): wall {w_an:.3f} s, CPU {c_an:.3f} s")
    w, c, pred = median_of(lambda: predict_firing(firing, motor, 5.0, to=8.0, model="auto", samples=1000), args.repeat)
    print(f"predict_firing --model auto --samples 1000 (5 s -> 8 s): wall {w:.3f} s, CPU {c:.3f} s "
          f"({w / w_an:.1f} x the analysis); last run: " + ", ".join(f"{k} {v:.3f} s" for k, v in pred.timings.items()))
    print(f"   averaged: {', '.join(f'{k} {v:.2f}' for k, v in pred.weights.items())}")

    import tempfile
    from srbfdp.commands.predict import run_predict
    from srbfdp.io.firing import write_firing as write_csv

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "replay.csv"
        write_csv(firing, path)
        # one process, and as the CLI runs it (the cut-offs' analyses but the first in a side
        # process; CPU is this process's only), alternated round by round: this machine's speed
        # drifts by up to 2x within minutes, and a ratio is only honest from back-to-back runs
        rounds = []
        for _ in range(max(args.repeat, 3)):
            one = timed_once(lambda: run_predict(path, DESIGN, replay=0.6, to=8.0, write=False))
            two = timed_once(lambda: run_predict(path, DESIGN, replay=0.6, to=8.0, write=False, side_process=True))
            rounds.append((one, two))
        w_r = float(np.median([a[0] for a, _ in rounds]))
        c_r = float(np.median([a[1] for a, _ in rounds]))
        w_s = float(np.median([b[0] for _, b in rounds]))
        c_s = float(np.median([b[1] for _, b in rounds]))
        ratios = [a[0] / b[0] for a, b in rounds]
        run, run_s = rounds[-1][0][2], rounds[-1][1][2]
        n = len(run.series.predictions)
        print(f"predict --replay 0.6 s --to 8 s ({n} cut-offs, 1000 samples each, with the whole-trace analysis), "
              f"in one process: wall {w_r:.3f} s, CPU {c_r:.3f} s ({w_r / n:.3f} s per cut-off)")
        same = all(a.forecast.at_to() == b.forecast.at_to()
                   for a, b in zip(run.series.predictions, run_s.series.predictions))
        print(f"  with the side process (the CLI): wall {w_s:.3f} s, this process's CPU {c_s:.3f} s; "
              f"{float(np.median(ratios)):.2f}x (rounds: {', '.join(f'{r:.2f}' for r in ratios)}); "
              f"the side process analysed {run_s.side_analyses} cut-offs; the same predictions: {same}")
    if not args.accuracy:
        return

    header = f"{'case':58s} {'truth':>7s} | {'physical p50 [p05, p95]':>28s} {'err':>7s} cov  w    | {'polynomial p50':>14s} {'err':>7s} cov"
    covered, n, widths, errs, perrs = 0, 0, [], [], []
    for seed in range(args.seeds):
        if seed == 0 or args.seeds == 1:
            print(header)
        for i, (site, onset, kw, sim) in enumerate(sims):
            f = noisy(sim, 10 + i + 100 * seed)
            truth = float(np.interp(8.0, sim.time, sim.hole_area))
            for dt in (2.0, 2.5):
                ph = predict_firing(f, motor, onset + dt, to=8.0, model=GEOMETRY[site], samples=1000, seed=1, compare=False)
                po = predict_firing(f, motor, onset + dt, to=8.0, model="polynomial", samples=1000, seed=1, compare=False)
                q, qp = ph.forecast.at_to(), po.forecast.at_to()
                e, ep = (q["p50"] - truth) / truth, (qp["p50"] - truth) / truth
                c, cp = q["p05"] <= truth <= q["p95"], qp["p05"] <= truth <= qp["p95"]
                # a prediction of no hole (p50 = 0) has no relative band width
                w = (q["p95"] - q["p05"]) / q["p50"] if q["p50"] > 0 else float("inf")
                covered += c
                n += 1
                widths.append(w)
                errs.append(e)
                perrs.append(ep)
                if args.seeds == 1:
                    law = ph.chosen.model.law if ph.chosen is not None else ph.kind  # nominal: no growth law
                    name = f"{site} {kw or 'heat law'} at {onset + dt:g} s ({law})"
                    print(f"{name:58s} {truth * 1e6:7.1f} | {q['p50'] * 1e6:8.1f} [{q['p05'] * 1e6:7.1f}, {q['p95'] * 1e6:7.1f}] "
                          f"{e:+7.3f} {'yes' if c else 'no ':3s} {w:.3f} | {qp['p50'] * 1e6:14.1f} {ep:+7.3f} {'yes' if cp else 'no'}")
    print(f"physical: max |err| {np.max(np.abs(errs)):.3f}, median |err| {np.median(np.abs(errs)):.3f}, "
          f"covered {covered}/{n}, median band width {np.median(widths):.3f}")
    print(f"polynomial: max |err| {np.max(np.abs(perrs)):.3f}, median |err| {np.median(np.abs(perrs)):.3f}")


if __name__ == "__main__":
    main()
