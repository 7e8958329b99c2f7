"""Validation campaign: firings from the independent generator, analysed by ``srbfdp batch``, scored.

    python benchmarks/campaign.py --n 300 --jobs 2 --out DIR          # the full campaign
    python benchmarks/campaign.py --n 12 --out DIR                    # a small seeded slice
    python benchmarks/campaign.py --n 60 --jobs 2 --out DIR --doc docs/validation.md

Steps: print the priors (srbfdp/validation/campaign_priors.py); draw ``--n`` firings with seeds
from ``--seed`` (numpy SeedSequence, one child per firing, so firing i is the same in every run
of the same seed); write each to ``DIR/firings/fNNN.csv`` with its design beside it
(``fNNN.yaml``, the batch beside-design rule), its truth table ``fNNN.truth.csv`` and its drawn
parameters ``fNNN.params.json``; run ``srbfdp batch`` (``run_batch``, local executor, ``--jobs``)
into ``DIR/reports``; score every firing against its truth into ``DIR/scores.csv`` and the
tables ``DIR/results.md``. With ``--doc PATH`` the tables also replace the block between
``<!-- campaign:begin -->`` and ``<!-- campaign:end -->`` of that page.

Scores (per firing): breach detected; onset error (reported - true) [s] and the alarm delay;
whether the true onset lies in the reported onset interval (when the summary has one); hole-area
RMS error over the analysed burn (relative to the true maximum for breaches, to the throat for
the rest); coverage of the reported band (``hole_area_lo/hi_m2`` of ``hole_area.csv``,
+-2 sigma) at the samples from ignition to burnout (after the onset for breaches); the fault mode.
Not a test; the campaign's numbers are documented in docs/validation.md.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DESIGN = ROOT / "configs" / "subscale-demo.yaml"
HOLE_BINS = (0.0, 0.02, 0.05, 0.10, 0.20, math.inf)
ONSET_BINS = (0.0, 0.3, 0.6, 0.8, 0.9, 1.0)
BEGIN, END = "<!-- campaign:begin -->", "<!-- campaign:end -->"


# ---- generation -------------------------------------------------------------------------------
def _one(args) -> str:
    i, child_seed, design, folder, max_rate = args
    from srbfdp.commands.common import load_motor
    from srbfdp.validation import make_firing, write_firing
    from srbfdp.validation.campaign_priors import draw

    motor = load_motor(design)
    rng = np.random.default_rng(child_seed)
    params = draw(rng, motor, max_rate=max_rate)
    firing = make_firing(motor, params, seed=int(rng.integers(2**31)))
    firing.params["derived"]["index"] = i
    return str(write_firing(firing, folder, f"f{i:03d}", design))


def generate(n: int, seed: int, design: Path, folder: Path, jobs: int, max_rate: float) -> list[str]:
    children = np.random.SeedSequence(seed).spawn(n)
    tasks = [(i, children[i], str(design), str(folder), max_rate) for i in range(n)]
    if jobs <= 1:
        return [_one(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        return list(ex.map(_one, tasks))


# ---- scoring ----------------------------------------------------------------------------------
def _onset_interval(breach: dict) -> tuple[float, float] | None:
    for lo, hi in (("onset_lo_s", "onset_hi_s"), ("onset_s_lo", "onset_s_hi")):
        if breach.get(lo) is not None and breach.get(hi) is not None:
            return float(breach[lo]), float(breach[hi])
    iv = breach.get("onset_interval_s")
    if isinstance(iv, (list, tuple)) and len(iv) == 2 and None not in iv:
        return float(iv[0]), float(iv[1])
    return None


def score_one(firing: Path, report: Path | None, row: dict, throat_area: float) -> dict:
    params = json.loads(firing.with_name(firing.stem + ".params.json").read_text(encoding="utf-8"))
    drawn, derived = params["drawn"], params["derived"]
    hole = drawn["hole"]
    true_breach = hole.get("family", "none") != "none"
    s = {
        "firing": firing.stem, "family": drawn["family"], "hole_law": hole.get("family", "none"),
        "site_true": hole.get("site"), "throat_law": drawn["throat"]["family"],
        "onset_true_s": derived["onset_s"], "onset_web_fraction": hole.get("onset_web_fraction"),
        "hole_fraction_true": derived["final_hole_fraction_of_throat"],
        "rate_Hz": drawn["rate_Hz"], "has_thrust": derived["has_thrust"], "units": drawn["units"],
        "grain_amplitude": drawn["grain_amplitude"], "port_J0": drawn["port_J0"],
        "erosive_fraction": drawn["erosive_fraction"], "status": row.get("status"), "error": row.get("error"),
        "elapsed_s": row.get("elapsed_s"),
    }
    if row.get("status") not in ("ok", "skipped") or report is None or not (report / "summary.json").is_file():
        return s
    summ = json.loads((report / "summary.json").read_text(encoding="utf-8"))
    b = summ.get("breach") or {}
    det = b.get("detector") or {}
    s.update(detected=bool(b.get("detected")), fault_mode=summ.get("fault_mode"), site=b.get("site"),
             onset_s=b.get("onset_s"), alarm_s=det.get("alarm_s"),
             hole_fraction_reported=b.get("max_hole_fraction_of_throat"))
    if true_breach and s["detected"] and b.get("onset_s") is not None:
        s["onset_error_s"] = float(b["onset_s"]) - float(derived["onset_s"])
        if det.get("alarm_s") is not None:
            s["alarm_delay_s"] = float(det["alarm_s"]) - float(derived["onset_s"])
        iv = _onset_interval(b)
        s["onset_in_interval"] = None if iv is None else bool(iv[0] <= derived["onset_s"] <= iv[1])
    ha = report / "hole_area.csv"
    if ha.is_file():
        rec = pd.read_csv(ha)
        truth = pd.read_csv(firing.with_name(firing.stem + ".truth.csv"))
        t = rec["time_s"].to_numpy()
        th = np.interp(t, truth["time_s"].to_numpy(), truth["hole_area_m2"].to_numpy())
        ign, bo = summ.get("ignition_s"), summ.get("burnout_s")
        win = np.isfinite(rec["hole_area_m2"].to_numpy())
        if ign is not None and bo is not None:
            win &= (t >= ign) & (t <= bo)
        if true_breach and derived["onset_s"] is not None:
            win &= t >= derived["onset_s"]
        if win.sum() >= 3:
            est = rec["hole_area_m2"].to_numpy()[win]
            lo, hi = rec["hole_area_lo_m2"].to_numpy()[win], rec["hole_area_hi_m2"].to_numpy()[win]
            tw = th[win]
            scale = max(float(np.max(tw)), 1e-12) if true_breach else throat_area
            s["hole_rms_rel"] = float(np.sqrt(np.mean((est - tw) ** 2)) / scale)
            s["band_coverage"] = float(np.mean((lo <= tw) & (tw <= hi)))
            s["band_width_rel"] = float(np.median(hi - lo) / scale)
    return s


# ---- tables -----------------------------------------------------------------------------------
def _md(df: pd.DataFrame) -> str:
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = []
        for v in r.tolist():
            if isinstance(v, float):
                cells.append("" if math.isnan(v) else f"{v:.3g}")
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _frac(k: int, n: int) -> str:
    return f"{k}/{n} ({k / n:.0%})" if n else "0/0"


def tables(sc: pd.DataFrame, meta: dict) -> str:
    out = [(f"Campaign: {meta['n']} firings, seed {meta['seed']}, design `{meta['design']}`, "
           f"f_s up to {meta['max_rate']:g} Hz; generation {meta['gen_s']:.0f} s, batch "
           f"(`--jobs {meta['jobs']}`) {meta['batch_s']:.0f} s, total {meta['total_s']:.0f} s wall time.")]
    ok = sc[sc["status"].isin(["ok", "skipped"])]
    err = sc[~sc["status"].isin(["ok", "skipped"])]
    out.append(f"\nAnalysed: {len(ok)} of {len(sc)}; analysis errors: {len(err)}"
               + ("" if err.empty else " (" + "; ".join(sorted({str(e)[:90] for e in err["error"]})) + ")") + ".")
    is_b = ok["hole_law"] != "none"
    # detection
    rows = []
    for fam, g in ok.groupby("family"):
        det = int(g["detected"].fillna(False).sum())
        rows.append({"true family": fam, "firings": len(g), "breach reported": _frac(det, len(g))})
    out.append("\n**Breach reported, per true family** (nominal and nozzle rows are false alarms):\n")
    out.append(_md(pd.DataFrame(rows)))
    nom = ok[ok["family"] == "nominal"]
    fa = int(nom["detected"].fillna(False).sum())
    out.append(f"\nFalse alarms per nominal firing: {fa}/{len(nom)} = {fa / max(len(nom), 1):.3f}.")
    clean = ok[~is_b].copy()
    if not clean.empty:
        clean["grain departure A"] = pd.cut(clean["grain_amplitude"], (0.05, 0.10, 0.15, 0.20), include_lowest=True).astype(str)
        clean["J0"] = pd.cut(clean["port_J0"], (0.0, 0.15, 0.25, 1.0)).astype(str)
        fa_tab = clean.pivot_table(index="grain departure A", columns="J0", values="detected",
                                   aggfunc=lambda x: f"{int(np.sum(x.fillna(False)))}/{len(x)}")
        out.append("\n**False breach alarms on firings without a breach** (nominal and nozzle; alarms/firings) by the "
                   "grain's S_b departure A (rows) and the port-to-throat ratio J0 = A_t0/A_port0 (columns):\n")
        out.append(_md(fa_tab.reset_index().fillna("")))
    b = ok[is_b].copy()
    if not b.empty:
        b["hole bin"] = pd.cut(b["hole_fraction_true"], HOLE_BINS, right=False).astype(str)
        b["onset bin"] = pd.cut(b["onset_web_fraction"], ONSET_BINS, right=False).astype(str)
        pod = b.pivot_table(index="hole bin", columns="onset bin", values="detected",
                            aggfunc=lambda x: f"{int(np.sum(x.fillna(False)))}/{len(x)}")
        out.append("\n**Probability of detection** (detected/firings), true final hole area / A_t0 (rows) "
                   "against onset web fraction (columns), breach and breach+nozzle firings:\n")
        out.append(_md(pod.reset_index().fillna("")))
        rows = []
        for law, g in b.groupby("hole_law"):
            rows.append({"hole law": law, "firings": len(g), "detected": _frac(int(g["detected"].fillna(False).sum()), len(g))})
        out.append("\n**Detection per hole-growth law:**\n")
        out.append(_md(pd.DataFrame(rows)))
        d = b[b["detected"].fillna(False).astype(bool)]
        if "onset_error_s" in d and d["onset_error_s"].notna().any():
            e = d["onset_error_s"].dropna()
            a = d["alarm_delay_s"].dropna() if "alarm_delay_s" in d else pd.Series(dtype=float)
            out.append(f"\n**Onset error** (reported - true) over {len(e)} detected breaches: median {e.median():+.3f} s, "
                       f"median |error| {e.abs().median():.3f} s, 90th percentile |error| {e.abs().quantile(0.9):.3f} s, "
                       f"worst {e.iloc[np.argmax(e.abs().to_numpy())]:+.3f} s. Alarm delay after the true onset: "
                       f"median {a.median():.3f} s over {len(a)}." if len(a) else "")
            iv = d["onset_in_interval"].dropna() if "onset_in_interval" in d else pd.Series(dtype=float)
            out.append(f"Onset interval: {'not reported by the summary' if iv.empty else _frac(int(iv.sum()), len(iv)) + ' contain the truth'}.")
    # coverage
    rows = []
    for fam, g in ok.groupby("family"):
        c = g["band_coverage"].dropna() if "band_coverage" in g else pd.Series(dtype=float)
        r = g["hole_rms_rel"].dropna() if "hole_rms_rel" in g else pd.Series(dtype=float)
        wdt = g["band_width_rel"].dropna() if "band_width_rel" in g else pd.Series(dtype=float)
        rows.append({"true family": fam, "firings scored": len(c),
                     "mean sample coverage": float(c.mean()) if len(c) else float("nan"),
                     "firings with coverage >= 0.9": _frac(int((c >= 0.9).sum()), len(c)),
                     "median RMS error": float(r.median()) if len(r) else float("nan"),
                     "median band width": float(wdt.median()) if len(wdt) else float("nan")})
    out.append("\n**Hole-area band coverage and error, per true family.** Band: `hole_area_lo/hi_m2` "
               "(+-2 sigma, nominally 95 %; the issue's target is 80-97 % for a 90 % band). Coverage is the "
               "fraction of samples from ignition to burnout (after the true onset for breaches) with the truth "
               "inside the band. RMS error and band width relative to the true maximum hole for breaches, "
               "to A_t0 otherwise.\n")
    out.append(_md(pd.DataFrame(rows)))
    # confusion
    conf = pd.crosstab(ok["family"], ok["fault_mode"].fillna("none"))
    out.append("\n**Fault-mode confusion** (true family rows, reported fault_mode columns):\n")
    out.append(_md(conf.reset_index().rename(columns={"family": "true family"})))
    site = b[b["detected"].fillna(False).astype(bool)] if not b.empty else b
    if not site.empty:
        out.append(f"\nSite right on detected breaches: {_frac(int((site['site'] == site['site_true']).sum()), len(site))}.")
    return "\n".join(out) + "\n"


def write_doc(doc: Path, text: str) -> None:
    page = doc.read_text(encoding="utf-8")
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{doc}: no {BEGIN} ... {END} block to replace")
    head, rest = page.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    doc.write_text(head + BEGIN + "\n" + text + END + tail, encoding="utf-8")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--design", type=Path, default=DEFAULT_DESIGN)
    ap.add_argument("--max-rate", type=float, default=5000.0, help="highest sampling rate drawn [Hz] (generator: up to 1e5)")
    ap.add_argument("--doc", type=Path, default=None, help="page whose campaign block to regenerate")
    ap.add_argument("--score-only", action="store_true", help="score an existing DIR again")
    a = ap.parse_args(argv)
    from srbfdp.commands.batch.run import run_batch
    from srbfdp.commands.common import load_motor
    from srbfdp.validation.campaign_priors import PRIORS_TEXT

    motor = load_motor(a.design)  # before the long work: a bad design stops the campaign at once
    print("Priors (srbfdp/validation/campaign_priors.py):\n" + PRIORS_TEXT, flush=True)
    firings, reports = a.out / "firings", a.out / "reports"
    t0 = time.perf_counter()
    if not a.score_only:
        if firings.exists() and any(firings.iterdir()):
            raise SystemExit(f"{firings} is not empty; give a new --out (or --score-only)")
        generate(a.n, a.seed, a.design, firings, a.jobs, a.max_rate)
    t1 = time.perf_counter()
    print(f"generated {a.n} firings in {t1 - t0:.1f} s", flush=True)
    run = run_batch(firings, out=reports, jobs=a.jobs, force=not a.score_only)
    t2 = time.perf_counter()
    print(f"batch: {len(run.rows)} firings in {t2 - t1:.1f} s (--jobs {a.jobs})", flush=True)
    scores = []
    for row in run.rows:
        fp = firings / row["path"]
        rep = Path(row["report"]) if row.get("report") else None
        scores.append(score_one(fp, rep, row, motor.nozzle.throat_area))
    sc = pd.DataFrame(scores)
    sc.to_csv(a.out / "scores.csv", index=False)
    meta = {"n": len(sc), "seed": a.seed, "design": a.design.name, "max_rate": a.max_rate, "jobs": a.jobs,
            "gen_s": t1 - t0, "batch_s": t2 - t1, "total_s": time.perf_counter() - t0}
    timing = a.out / "timing.json"
    if a.score_only and timing.is_file():  # the wall times of the run that made and analysed the firings
        meta.update({k: v for k, v in json.loads(timing.read_text(encoding="utf-8")).items() if k.endswith("_s") or k == "jobs"})
    elif not a.score_only:
        timing.write_text(json.dumps({k: meta[k] for k in ("gen_s", "batch_s", "total_s", "jobs")}), encoding="utf-8")
    text = tables(sc, meta)
    (a.out / "results.md").write_text(text, encoding="utf-8")
    print(text)
    if a.doc is not None:
        write_doc(a.doc, f"Regenerate: `python benchmarks/campaign.py --n {a.n} --jobs {a.jobs} --seed {a.seed} "
                         f"--max-rate {a.max_rate:g} --out DIR --doc docs/validation.md`\n\n" + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
