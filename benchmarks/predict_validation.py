"""Calibration of ``predict`` on firings of the independent validation generator (issue 16, item 5).

Run: ``python benchmarks/predict_validation.py [--per-family 10] [--seed 2026] [--out DIR] [--lead S]``.

Firings: ``--per-family`` breach firings for each of the generator's four hole-growth families
(accelerating, heat, stalled, saturating; srbfdp/validation/growth.py), drawn from the campaign
priors (srbfdp/validation/campaign_priors.py, ``draw(..., family="breach")``) with three
restrictions stated here: the hole law is set to the family; the onset web fraction is redrawn
U(0.1, 0.6), so that two seconds after the onset the burn still goes on; the sampling rate is
drawn logU(200 Hz, 2 kHz) (the prior's 20 Hz floor leaves a handful of samples over the fit
window). Everything else (grain departure, temperature, erosive burning, sensors, spikes,
dropouts, units, nozzle) is the prior's. Firing i of a family is the same in every run of a seed.

Each firing is written with ``write_firing`` and read back as the CLI reads it; the prediction is
``predict_firing`` (``--model auto``, 1000 samples) from the data up to the true onset + 2 s
(``--cut``) to the true burnout + 2 s, so the forecast ends at its own predicted burnout. Scored
against the truth table: the true hole area at the end of the forecast (or, with ``--lead S``,
a forecast to cut + S s scored at that time). Printed per family: firings, breaches the data
up to the cut-off show (detected), median relative error of the median (signed and absolute),
empirical coverage of the 5-95 % band, median band width (p95 - p05)/truth, and the wall time.
Not a test; the numbers are what they are.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from srbfdp.commands.common import load_motor, read
from srbfdp.prognose.predict import predict_firing
from srbfdp.validation import make_firing, write_firing
from srbfdp.validation.campaign_priors import draw
from srbfdp.validation.growth import HOLE_LAWS

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"


def params_for(motor, family: str, rng: np.random.Generator) -> dict:
    """The campaign prior's breach firing with this module's three restrictions (module docstring)."""
    p = draw(rng, motor, family="breach")
    p["hole"]["family"] = family
    p["hole"]["onset_web_fraction"] = float(rng.uniform(0.1, 0.6))
    p["rate_Hz"] = float(np.exp(rng.uniform(np.log(200.0), np.log(2000.0))))
    return p


def one(motor, family: str, i: int, seed: int, folder: Path, cut_after: float, lead: float | None, samples: int) -> dict:
    rng = np.random.default_rng(np.random.SeedSequence([seed, HOLE_LAWS.index(family), i]))
    params = params_for(motor, family, rng)
    firing = make_firing(motor, params, seed=int(rng.integers(2**31)))
    path = write_firing(firing, folder, f"{family}_{i:02d}", DESIGN)
    d = firing.params["derived"]
    onset, burnout = d["onset_s"], d["burnout_s"]
    row = {"family": family, "i": i, "onset_s": onset, "burnout_s": burnout, "rate_Hz": params["rate_Hz"],
           "final_fraction": d["final_hole_fraction_of_throat"]}
    if onset is None or burnout is None or onset + cut_after >= burnout - 0.3:
        return {**row, "status": "no forecast span"}
    f = read(path, None, motor.ambient_pressure)
    at = onset + cut_after
    to = at + lead if lead else burnout + 2.0
    t0 = time.perf_counter()
    try:
        pred = predict_firing(f, motor, at, to=to, model="auto", samples=samples, seed=i)
    except Exception as exc:  # a benchmark records what failed and goes on
        return {**row, "status": f"error: {type(exc).__name__}: {exc}"}
    wall = time.perf_counter() - t0
    t_end = float(pred.forecast.time[-1])
    tt = firing.truth["time_s"].to_numpy()
    truth = float(np.interp(t_end, tt, firing.truth["hole_area_m2"].to_numpy()))
    q = pred.forecast.at_to()
    bo = pred.burnout
    return {**row, "status": "ok", "at_s": at, "end_s": t_end, "detected": pred.onset_s is not None,
            "p_breach": pred.breach_probability, "truth_m2": truth, "p05_m2": q["p05"], "p50_m2": q["p50"],
            "p95_m2": q["p95"], "rel_err": (q["p50"] - truth) / truth if truth > 0 else np.nan,
            "covered": bool(q["p05"] <= truth <= q["p95"]), "width": (q["p95"] - q["p05"]) / truth if truth > 0 else np.nan,
            "burnout_pred_s": bo["p50"] if bo else np.nan,
            "reading_m2": pred.reading["hole_area_m2"] if pred.reading else np.nan,
            "truth_at_cut_m2": float(np.interp(at, tt, firing.truth["hole_area_m2"].to_numpy())), "wall_s": wall, "model": pred.model_name,
            "model_error_max": max([v["log_rate_sd_per_s"] or 0.0 for v in pred.model_error.values()], default=0.0),
            "weights": ";".join(f"{k}={v:.2f}" for k, v in pred.weights.items() if v >= 0.01)}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-family", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--cut", type=float, default=2.0, help="cut-off after the true onset [s]")
    ap.add_argument("--lead", type=float, default=None, help="score at cut + LEAD s instead of at burnout")
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=None, help="folder for the firings and scores.csv")
    ap.add_argument("--families", default=",".join(HOLE_LAWS))
    args = ap.parse_args(argv)
    motor = load_motor(DESIGN)
    out = args.out or Path(tempfile.mkdtemp(prefix="predict_validation_"))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    t0 = time.perf_counter()
    for fam in args.families.split(","):
        for i in range(args.per_family):
            r = one(motor, fam, i, args.seed, out, args.cut, args.lead, args.samples)
            rows.append(r)
            if r["status"] == "ok":
                print(f"{fam:12s} {i:2d} truth {r['truth_m2'] * 1e6:8.2f} mm2  p50 {r['p50_m2'] * 1e6:8.2f} "
                      f"[{r['p05_m2'] * 1e6:8.2f}, {r['p95_m2'] * 1e6:8.2f}]  err {r['rel_err']:+.3f} "
                      f"{'in ' if r['covered'] else 'OUT'} det {int(r['detected'])} P {r['p_breach'] if r['p_breach'] is not None else float('nan'):.2f} "
                      f"read {r['reading_m2'] * 1e6:.1f} (true {r['truth_at_cut_m2'] * 1e6:.1f}) c {r['model_error_max']:.3f} "
                      f"{r['wall_s']:.1f} s  {r['weights']}",
                      flush=True)
            else:
                print(f"{fam:12s} {i:2d} {r['status']}", flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(out / "scores.csv", index=False)
    ok = df[df["status"] == "ok"]
    target = "at the predicted burnout" if args.lead is None else f"at cut-off + {args.lead:g} s"
    print(f"\ncut-off {args.cut:g} s after the true onset; hole area {target}; seed {args.seed}; "
          f"{len(ok)} of {len(df)} firings forecast; {time.perf_counter() - t0:.0f} s in all; scores in {out}/scores.csv\n")
    print("| family | forecast | detected at cut-off | median error of p50 | median abs error | 90 % band coverage "
          "| median band width / truth | median wall time |")
    print("|---|---|---|---|---|---|---|---|")
    for fam, g in list(ok.groupby("family")) + [("all", ok)]:
        print(f"| {fam} | {len(g)} | {int(g['detected'].sum())}/{len(g)} | {np.nanmedian(g['rel_err']):+.3f} | "
              f"{np.nanmedian(np.abs(g['rel_err'])):.3f} | {g['covered'].mean():.0%} ({int(g['covered'].sum())}/{len(g)}) | "
              f"{np.nanmedian(g['width']):.2f} | {g['wall_s'].median():.1f} s |")
    bad = df[df["status"] != "ok"]
    if len(bad):
        print("\nnot forecast: " + "; ".join(f"{r.family} {r.i}: {r.status}" for r in bad.itertuples()))


if __name__ == "__main__":
    main()
