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

Scores (per firing): breach detected, ``breach.probability`` and the log Bayes factor; the
firing's stated detection limit (``breach.detection_limit_fraction_of_throat``) read at the true
onset web fraction, and whether the true hole is above it; onset error (reported - true) [s] and
the time from the true onset to the alarm; whether the true onset lies in the reported 5-95 %
onset interval (``breach.onset_interval_s``) and its rank among the 5/50/95 % quantiles;
hole-area RMS error over the analysed burn (relative to the true maximum for breaches, to the
throat for the rest); coverage of the reported 90 % band (``hole_area_lo/hi_m2`` of
``hole_area.csv``, the 5 and 95 % bounds) at the samples from ignition to burnout (after the onset
for breaches); the fault mode. Tables: PoD against the true final hole with 90 % Wilson
intervals per onset group, false alarms per nominal firing, detections above/below the stated
limit, reliability of ``breach.probability``, onset rank histograms (simulation-based
calibration, Talts et al. 2018), band coverage against the 80-97 % target. Figures (PNG,
:func:`plots`): into ``DIR``, or with ``--doc PAGE`` into the folder named after the page
(``docs/validation/``).

``--score-only`` makes no firing and analyses nothing when ``DIR/reports/batch_summary.json``
exists: it scores the reports as they are (``run_batch(force=False)`` would analyse again every
firing whose input hash changed, e.g. after a new srbfdp version, and every earlier error).
Not a test; the campaign's numbers are documented in docs/validation.md.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DESIGN = ROOT / "configs" / "subscale-demo.yaml"
HOLE_BINS = (0.0, 0.02, 0.05, 0.10, 0.20, math.inf)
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
#: the summary's detection-limit entries and the onset web fraction each is stated for [-]
LIMIT_KEYS = ((0.5, "onset_at_50%_of_web"), (0.9, "onset_at_90%_of_web"))
#: bins of the onset's rank among the reported 5/50/95 % quantiles, and what an honest interval puts there
RANK_LABELS = ("below 5 %", "5-50 %", "50-95 %", "above 95 %")
RANK_EXPECTED = (0.05, 0.45, 0.45, 0.05)


def _onset_interval(breach: dict) -> tuple[float, float] | None:
    """``breach.onset_interval_s`` (5 and 95 % quantiles [s]); older key pairs as a fallback."""
    iv = breach.get("onset_interval_s")
    if isinstance(iv, (list, tuple)) and len(iv) == 2 and None not in iv:
        return float(iv[0]), float(iv[1])
    for lo, hi in (("onset_lo_s", "onset_hi_s"), ("onset_s_lo", "onset_s_hi")):
        if breach.get(lo) is not None and breach.get(hi) is not None:
            return float(breach[lo]), float(breach[hi])
    return None


def onset_rank(truth, lo, median, hi) -> np.ndarray:
    """Bin of the true onset among the reported 5/50/95 % quantiles (all [s]), vectorised.

    0: truth < q05; 1: q05 <= truth < q50; 2: q50 <= truth <= q95; 3: truth > q95. Under an honest
    posterior the truth is one draw from it, so the bins hold 5/45/45/5 % of the firings
    (simulation-based calibration, Talts et al. 2018, with 4 rank bins).
    """
    truth, lo, median, hi = (np.asarray(v, dtype=float) for v in (truth, lo, median, hi))
    return np.where(truth < lo, 0, np.where(truth > hi, 3, np.where(truth < median, 1, 2)))


def detection_limit_at(web_fraction, limits: dict) -> float | None:
    """The firing's stated detection limit (final hole / A_t0 [-]) at an onset web fraction [-].

    Linear between the 50 % and 90 % entries; held at the 50 % one below 50 % of the web and
    at the 90 % one above 90 % (the summary states no more); one entry alone is used as it is.
    """
    pts = [(w, float(limits[k])) for w, k in LIMIT_KEYS if limits.get(k) is not None and math.isfinite(float(limits[k]))]
    if not pts or web_fraction is None:
        return None
    w, v = zip(*pts)
    return float(np.interp(float(web_fraction), w, v))


def wilson(k, n, level: float = 0.90) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of a binomial proportion k/n (Wilson 1927), two-sided ``level``.

    centre = (p + z^2/(2n)) / (1 + z^2/n), half width = z sqrt(p(1-p)/n + z^2/(4n^2)) / (1 + z^2/n),
    z the standard normal quantile at (1 + level)/2 (1.645 for 90 %). Vectorised; n = 0 gives [0, 1].
    """
    from statistics import NormalDist

    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    z = NormalDist().inv_cdf(0.5 + level / 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(n > 0, k / n, 0.0)
        d = 1 + z * z / n
        c = (p + z * z / (2 * n)) / d
        h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return np.where(n > 0, np.clip(c - h, 0, 1), 0.0), np.where(n > 0, np.clip(c + h, 0, 1), 1.0)


def reweighted_probability(log_bayes_factor, prior: float) -> np.ndarray:
    """P(breach | data) for another prior: P = sigmoid(log B + logit(prior)) (evidence module docstring)."""
    x = np.asarray(log_bayes_factor, dtype=float) + math.log(prior / (1 - prior))
    return 0.5 * (1 + np.tanh(0.5 * x))  # the logistic function, stable for large |x|


def campaign_breach_rate() -> float:
    """The generator's prior probability of a breach [-]: the weights of the families with one."""
    from srbfdp.validation.campaign_priors import FAMILIES, FAMILY_WEIGHTS

    return float(sum(w for f, w in zip(FAMILIES, FAMILY_WEIGHTS) if "breach" in f))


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
    ev = det.get("evidence") or {}
    limits = b.get("detection_limit_fraction_of_throat") or {}
    s.update(detected=bool(b.get("detected")), fault_mode=summ.get("fault_mode"), site=b.get("site"),
             onset_s=b.get("onset_s"), alarm_s=det.get("alarm_s"),
             hole_fraction_reported=b.get("max_hole_fraction_of_throat"),
             probability=b.get("probability"), log_bayes_factor=ev.get("log_bayes_factor"),
             prior_probability=ev.get("prior_probability", ev.get("prior")),
             overpressure_probability=det.get("overpressure_probability"),
             **{f"limit_{w:.0%}".replace("%", "pct"): limits.get(k) for w, k in LIMIT_KEYS})
    if true_breach:  # the firing's own limit against its true hole
        lim = detection_limit_at(hole.get("onset_web_fraction"), limits)
        s["limit_at_onset"] = lim
        s["above_limit"] = None if lim is None else bool(derived["final_hole_fraction_of_throat"] >= lim)
    ev_iv = ev.get("onset_interval_s")
    if true_breach and isinstance(ev_iv, (list, tuple)) and len(ev_iv) == 2 and None not in ev_iv:
        # the evidence's onset interval given a breach, stated on missed breaches too: scored on every breach
        s["onset_in_evidence_interval"] = bool(ev_iv[0] <= derived["onset_s"] <= ev_iv[1])
    if true_breach and s["detected"] and b.get("onset_s") is not None:
        s["onset_error_s"] = float(b["onset_s"]) - float(derived["onset_s"])
        if det.get("alarm_s") is not None:
            s["alarm_delay_s"] = float(det["alarm_s"]) - float(derived["onset_s"])
        iv = _onset_interval(b)
        if iv is not None:
            s.update(onset_lo_s=iv[0], onset_hi_s=iv[1],
                     onset_in_interval=bool(iv[0] <= derived["onset_s"] <= iv[1]),
                     onset_rank=int(onset_rank(derived["onset_s"], iv[0], b["onset_s"], iv[1])))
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
            s["band_coverage"] = float(np.mean((lo <= tw) & (tw <= hi)))  # 90 % band (5 and 95 % bounds)
            s["band_below"] = float(np.mean(tw < lo))  # truth under the band: the hole is over-read
            s["band_above"] = float(np.mean(tw > hi))
            s["band_width_rel"] = float(np.median(hi - lo) / scale)
    return s


# ---- tables -----------------------------------------------------------------------------------
#: onset web-fraction groups of the PoD curve [-]
POD_GROUPS = ((0.0, 0.6, "onset < 0.6"), (0.6, 0.9, "onset 0.6-0.9"), (0.9, 1.0 + 1e-9, "onset >= 0.9"))
#: bins of the reported breach probability for the reliability table [-]
PROB_BINS = (0.0, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0)
BAND_TARGET = (0.80, 0.97)  # the target for the sample coverage of a 90 % band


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


def _wfrac(k: int, n: int) -> str:
    """``k/n = p [lo, hi]``: the proportion with its 90 % Wilson interval."""
    if not n:
        return "0/0"
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {k / n:.2f} [{float(lo):.2f}, {float(hi):.2f}]"


def _flag(x) -> pd.Series:
    return x.astype("boolean").fillna(False).astype(bool)


def _col(df: pd.DataFrame, name: str) -> pd.Series:
    return df[name] if name in df else pd.Series(np.nan, index=df.index, dtype=float)


def pod_table(b: pd.DataFrame) -> pd.DataFrame:
    """Detected/firings per true final hole bin (rows) and onset group (columns), with Wilson 90 %."""
    hb = pd.cut(b["hole_fraction_true"], HOLE_BINS, right=False)
    rows = []
    for iv in hb.cat.categories:
        r = {"true final hole / A_t0": str(iv)}
        for lo, hi, name in (*POD_GROUPS, (0.0, 2.0, "all onsets")):
            g = b[(hb == iv) & (b["onset_web_fraction"] >= lo) & (b["onset_web_fraction"] < hi)]
            r[name] = _wfrac(int(_flag(g["detected"]).sum()), len(g)) if len(g) else ""
        rows.append(r)
    return pd.DataFrame(rows)


def rank_table(d: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for fam, g in [*d.groupby("family"), ("all breaches", d)]:
        r = g["onset_rank"].dropna().astype(int).to_numpy()
        n = len(r)
        counts = np.bincount(r, minlength=4)
        row = {"true family": fam, "onsets ranked": n}
        row.update({f"{lab} (expect {e:.0%})": (f"{c} ({c / n:.0%})" if n else "") for lab, e, c in zip(RANK_LABELS, RANK_EXPECTED, counts)})
        if n:
            from scipy.stats import chisquare

            row["chi2 p-value"] = float(chisquare(counts, np.asarray(RANK_EXPECTED) * n).pvalue)
        rows.append(row)
    return pd.DataFrame(rows)


def reliability_table(sc: pd.DataFrame) -> pd.DataFrame:
    """Reported P(breach) bins against the fraction of firings with a true breach (Wilson 90 %)."""
    p = sc["probability"].astype(float)
    y = sc["hole_law"] != "none"
    j = np.digitize(p.to_numpy(float), PROB_BINS[1:-1], right=True)  # (lo, hi], the first bin [0, hi]
    rows = []
    for i, (lo, hi) in enumerate(itertools.pairwise(PROB_BINS)):
        m = pd.Series(j == i, index=p.index)
        n, k = int(m.sum()), int(y[m].sum())
        rows.append({"reported probability": f"{'[' if i == 0 else '('}{lo:g}, {hi:g}]", "firings": n,
                     "mean reported": float(p[m].mean()) if n else float("nan"),
                     "with a true breach": _wfrac(k, n) if n else ""})
    return pd.DataFrame(rows)


def tables(sc: pd.DataFrame, meta: dict, figs: dict[str, str] | None = None) -> str:
    figs = figs or {}

    def fig(key: str, alt: str) -> None:
        if key in figs:
            out.append(f"\n![{alt}]({figs[key]})\n")

    out = [(f"Campaign: {meta['n']} firings, seed {meta['seed']}, design `{meta['design']}`, "
           f"f_s up to {meta['max_rate']:g} Hz; generation {meta['gen_s']:.0f} s, batch "
           f"(`--jobs {meta['jobs']}`) {meta['batch_s']:.0f} s, total {meta['total_s']:.0f} s wall time.")]
    ok = sc[sc["status"].isin(["ok", "skipped"])].copy()
    err = sc[~sc["status"].isin(["ok", "skipped"])]
    out.append(f"\nAnalysed: {len(ok)} of {len(sc)}; analysis errors: {len(err)}"
               + ("" if err.empty else " (" + "; ".join(sorted({str(e)[:90] for e in err["error"]})) + ")") + ".")
    if ok.empty:
        return "\n".join(out) + "\n"
    ok["detected"] = _flag(_col(ok, "detected"))
    is_b = ok["hole_law"] != "none"
    out.append("\nIntervals in brackets are 90 % Wilson score intervals of a binomial proportion.")
    # ---- detection
    rows = [{"true family": fam, "firings": len(g), "breach reported": _wfrac(int(g["detected"].sum()), len(g))}
            for fam, g in ok.groupby("family")]
    out.append("\n**Breach reported, per true family** (nominal and nozzle rows are false alarms):\n")
    out.append(_md(pd.DataFrame(rows)))
    nom = ok[ok["family"] == "nominal"]
    clean = ok[~is_b].copy()
    out.append(f"\nFalse alarms per nominal firing: {_wfrac(int(nom['detected'].sum()), len(nom))}; "
               f"per firing without a breach (nominal and nozzle): {_wfrac(int(clean['detected'].sum()), len(clean))}.")
    if not clean.empty:
        clean["grain departure A"] = pd.cut(clean["grain_amplitude"], (0.05, 0.10, 0.15, 0.20), include_lowest=True).astype(str)
        clean["J0"] = pd.cut(clean["port_J0"], (0.0, 0.15, 0.25, 1.0)).astype(str)
        fa_tab = clean.pivot_table(index="grain departure A", columns="J0", values="detected",
                                   aggfunc=lambda x: f"{int(np.sum(x))}/{len(x)}")
        out.append("\n**False breach alarms on firings without a breach** (nominal and nozzle; alarms/firings) by the "
                   "grain's S_b departure A (rows) and the port-to-throat ratio J0 = A_t0/A_port0 (columns):\n")
        out.append(_md(fa_tab.reset_index().fillna("")))
    b = ok[is_b].copy()
    if not b.empty:
        out.append("\n**Probability of detection** (detected/firings = PoD [90 % interval]) against the true final "
                   "hole area / A_t0 (rows), per onset web-fraction group (columns), breach and breach+nozzle firings:\n")
        out.append(_md(pod_table(b)))
        fig("pod", "PoD against the true final hole, per onset group, with 90 % Wilson intervals")
        lim = b[_col(b, "above_limit").notna()]
        if not lim.empty:
            above = _flag(lim["above_limit"])
            rows = [{"true final hole vs the firing's stated limit": name, "firings": int(m.sum()),
                     "detected": _wfrac(int(lim["detected"][m].sum()), int(m.sum()))}
                    for name, m in (("at or above the limit", above), ("below the limit", ~above))]
            l50, l90 = _col(ok, "limit_50pct").dropna(), _col(ok, "limit_90pct").dropna()
            out.append("\n**The firing's own detection limit against the truth.** Each summary states the smallest final "
                       "hole / A_t0 it could reveal for an onset at 50 % and at 90 % of the web "
                       "(`breach.detection_limit_fraction_of_throat`); it is read at the true onset web fraction "
                       "(linear between the two, the 50 % entry below 50 %, the 90 % one above 90 %). A limit that "
                       "means what it says finds most holes above it and few below.\n")
            out.append(_md(pd.DataFrame(rows)))
            if len(l50) or len(l90):
                out.append(f"\nStated limits over all {len(ok)} analysed firings: at 50 % of the web median "
                           f"{l50.median():.3g} (10-90 %: {l50.quantile(0.1):.3g}-{l50.quantile(0.9):.3g}) over {len(l50)}; "
                           f"at 90 % median {l90.median():.3g} ({l90.quantile(0.1):.3g}-{l90.quantile(0.9):.3g}) over {len(l90)}.")
        rows = [{"hole law": law, "firings": len(g), "detected": _wfrac(int(g["detected"].sum()), len(g))}
                for law, g in b.groupby("hole_law")]
        out.append("\n**Detection per hole-growth law:**\n")
        out.append(_md(pd.DataFrame(rows)))
        d = b[b["detected"]]
        e = _col(d, "onset_error_s").dropna()
        if len(e):
            a = _col(d, "alarm_delay_s").dropna()
            out.append(f"\n**Onset error** (reported - true) over {len(e)} detected breaches: median {e.median():+.3f} s, "
                       f"median |error| {e.abs().median():.3f} s, 90th percentile |error| {e.abs().quantile(0.9):.3f} s, "
                       f"worst {e.iloc[np.argmax(e.abs().to_numpy())]:+.3f} s.")
            if len(a):
                out.append(f"**Time from the true onset to the alarm** (`breach.detector.alarm_s` - true onset) over {len(a)}: "
                           f"median {a.median():+.3f} s, 10-90 % {a.quantile(0.1):+.3f} to {a.quantile(0.9):+.3f} s; "
                           f"alarms before the true onset: {_frac(int((a < 0).sum()), len(a))}.")
        # ---- onset interval: coverage and rank histogram
        iv = d[_col(d, "onset_in_interval").notna()]
        if iv.empty:
            out.append("\nOnset interval: not reported by the summaries.")
        else:
            rows = []
            for fam, g in [*iv.groupby("family"), ("all breaches", iv)]:
                allb = b if fam == "all breaches" else b[b["family"] == fam]
                e_iv = _col(allb, "onset_in_evidence_interval").dropna()
                rows.append({"true family": fam, "detected with an interval": len(g),
                             "truth inside the 5-95 % interval (expect 0.90)": _wfrac(int(_flag(g["onset_in_interval"]).sum()), len(g)),
                             "median interval width [s]": float((g["onset_hi_s"] - g["onset_lo_s"]).median()),
                             "all breaches, evidence interval": _wfrac(int(_flag(e_iv).sum()), len(e_iv))})
            out.append("\n**Onset interval coverage** (`breach.onset_interval_s`, the 5-95 % interval), detected breaches; "
                       "the last column scores `breach.detector.evidence.onset_interval_s` (the same posterior given a "
                       "breach, stated on missed breaches too) over every breach firing:\n")
            out.append(_md(pd.DataFrame(rows)))
            out.append("\n**Rank of the true onset among the reported 5/50/95 % quantiles** (`onset_interval_s` and "
                       "`onset_s`, the posterior median), per family: a simulation-based-calibration histogram "
                       "(Talts et al. 2018) with 4 bins; an honest posterior puts 5/45/45/5 % of the truths in them. "
                       "Only detected breaches carry an interval, so this checks the posterior given a detection. "
                       "The p-value is Pearson's chi-square against 5/45/45/5 (small counts: read it loosely).\n")
            out.append(_md(rank_table(iv)))
            fig("rank", "rank histogram of the true onset among the reported quantiles")
    # ---- reliability of breach.probability
    pr = ok[_col(ok, "probability").notna()].copy()
    if not pr.empty:
        y = (pr["hole_law"] != "none").to_numpy(float)
        p = pr["probability"].to_numpy(float)
        base, rate = float(y.mean()), campaign_breach_rate()
        out.append(f"\n**Reliability of `breach.probability`** over {len(pr)} firings (all families; a true breach is a "
                   "breach or breach+nozzle firing): reported probability bins against the fraction with a true breach.\n")
        out.append(_md(reliability_table(pr)))
        line = (f"\nBrier score {np.mean((p - y) ** 2):.3f}; a constant {base:.2f} (the observed breach fraction) "
                f"scores {base * (1 - base):.3f}.")
        prior = _col(pr, "prior_probability").dropna()
        lb = _col(pr, "log_bayes_factor")
        if len(prior) and lb.notna().all():
            q = reweighted_probability(lb.to_numpy(float), rate)
            line += (f" The analysis' prior is P(breach) = {prior.iloc[0]:g}, the generator draws a breach with "
                     f"probability {rate:.2f} (`FAMILY_WEIGHTS`); the same Bayes factors under the generator's prior, "
                     f"sigmoid(log B + logit {rate:.2f}), score {np.mean((q - y) ** 2):.3f} (drawn green in the figure).")
        out.append(line)
        fig("reliability", "reliability of the reported breach probability")
    # ---- hole-area band
    rows = []
    for fam, g in ok.groupby("family"):
        c = _col(g, "band_coverage").dropna()
        m = float(c.mean()) if len(c) else float("nan")
        rows.append({"true family": fam, "firings scored": len(c), "mean sample coverage": m,
                     "in 80-97 %": ("yes" if BAND_TARGET[0] <= m <= BAND_TARGET[1] else "no") if len(c) else "",
                     "truth below / above band": f"{_col(g, 'band_below').mean():.2f} / {_col(g, 'band_above').mean():.2f}",
                     "firings with coverage >= 0.8": _frac(int((c >= 0.8).sum()), len(c)),
                     "median RMS error": float(_col(g, "hole_rms_rel").median()),
                     "median band width": float(_col(g, "band_width_rel").median())})
    out.append("\n**Hole-area band coverage and error, per true family.** Band: `hole_area_lo/hi_m2`, the 90 % band "
               "(5 and 95 % bounds); the issue's target is a coverage of 80-97 % per family. Coverage is the fraction "
               "of samples from ignition to burnout (after the true onset for breaches) with the truth inside the band; "
               "below/above: the fractions of samples with the truth under/over it. RMS error and band width relative "
               "to the true maximum hole for breaches, to A_t0 otherwise.\n")
    out.append(_md(pd.DataFrame(rows)))
    fig("coverage", "per-firing sample coverage of the 90 % hole-area band, per family")
    # ---- fault mode
    conf = pd.crosstab(ok["family"], _col(ok, "fault_mode").fillna("none"))
    out.append("\n**Fault-mode confusion** (true family rows, reported fault_mode columns):\n")
    out.append(_md(conf.reset_index().rename(columns={"family": "true family"})))
    site = b[b["detected"]] if not b.empty else b
    if not site.empty:
        out.append(f"\nSite right on detected breaches: {_frac(int((site['site'] == site['site_true']).sum()), len(site))}.")
    return "\n".join(out) + "\n"


# ---- plots ------------------------------------------------------------------------------------
FIGURES = ("pod", "reliability", "rank", "coverage")


def _bars(y, lo, hi):
    """Error-bar lengths below and above ``y`` from interval bounds (a Wilson bound can sit a rounding
    error on the wrong side of a proportion of 0 or 1)."""
    y, lo, hi = (np.asarray(v, dtype=float) for v in (y, lo, hi))
    return [np.clip(y - lo, 0.0, None), np.clip(hi - y, 0.0, None)]


def plots(sc: pd.DataFrame, folder: Path) -> dict[str, Path]:
    """Write the campaign's figures (PNG, matplotlib Agg) into ``folder``; return them by key.

    ``pod``: PoD against the true final hole / A_t0 per onset group, Wilson 90 % bars, the
    false-alarm rate and the median stated detection limit; ``reliability``: reported P(breach)
    against the observed breach fraction; ``rank``: the onset rank histogram per family against
    5/45/45/5 %; ``coverage``: per-firing sample coverage of the 90 % band per family.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    ok = sc[sc["status"].isin(["ok", "skipped"])].copy()
    if ok.empty:
        return {}
    ok["detected"] = _flag(_col(ok, "detected"))
    is_b = ok["hole_law"] != "none"
    b = ok[is_b]
    done: dict[str, Path] = {}

    def save(fig, key: str) -> None:
        p = folder / f"{key}.png"
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        done[key] = p

    colours = ("tab:blue", "tab:orange", "tab:red")
    if not b.empty:  # PoD curve
        fig, ax = plt.subplots(figsize=(9.5, 4.5))
        hb = np.digitize(b["hole_fraction_true"].to_numpy(float), HOLE_BINS[1:-1])
        w = b["onset_web_fraction"].to_numpy(float)
        x_true = b["hole_fraction_true"].to_numpy(float)
        rng = np.random.default_rng(0)  # a fixed jitter for the individual outcomes
        for (lo, hi, name), c, dx in zip(POD_GROUPS, colours, (0.93, 1.0, 1.07)):
            g = (w >= lo) & (w < hi)
            k = np.bincount(hb[g], weights=b["detected"].to_numpy(float)[g], minlength=len(HOLE_BINS) - 1)
            n = np.bincount(hb[g], minlength=len(HOLE_BINS) - 1)
            # the median true hole of the bin's firings, not the bin centre (the bins are wide)
            xm = np.array([np.median(x_true[g][hb[g] == j]) if n[j] else np.nan for j in range(len(n))])
            has = n > 0
            lo_w, hi_w = wilson(k, n)
            pod = np.divide(k, n, out=np.full(len(n), np.nan), where=has)
            ax.errorbar(xm[has] * dx, pod[has], yerr=_bars(pod[has], lo_w[has], hi_w[has]), fmt="o-", color=c,
                        capsize=3, label=f"{name} ({int(g.sum())} firings)")
            ax.scatter(x_true[g], b["detected"].to_numpy(float)[g] + rng.uniform(-0.03, 0.03, int(g.sum())),
                       s=40, color=c, alpha=0.5, marker="|")
        clean = ok[~is_b]
        if len(clean):
            k, n = int(clean["detected"].sum()), len(clean)
            flo, fhi = wilson(k, n)
            ax.axhspan(float(flo), float(fhi), color="grey", alpha=0.2, lw=0)
            ax.axhline(k / n, color="grey", ls=":", label=f"false-alarm rate, no breach ({k}/{n})")
        for col, ls, name in (("limit_50pct", "--", "50 %"), ("limit_90pct", "-.", "90 %")):
            v = _col(ok, col).dropna()
            if len(v):
                ax.axvline(float(v.median()), color="k", ls=ls, lw=0.8, label=f"median stated limit, onset at {name} of web")
        ax.set_xscale("log")
        ax.set_xlim(0.005, 1.0)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel("true final hole area / A_t0 [-]")
        ax.set_ylabel("probability of detection [-]")
        ax.set_title("PoD per onset web fraction (90 % Wilson intervals; ticks: single firings)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
        save(fig, "pod")
    pr = ok[_col(ok, "probability").notna()]
    if not pr.empty:  # reliability diagram
        fig, (ax, ax2) = plt.subplots(2, 1, figsize=(5.5, 6), sharex=True, gridspec_kw={"height_ratios": (3, 1)})
        y = (pr["hole_law"] != "none").to_numpy(float)
        base, rate = float(y.mean()), campaign_breach_rate()
        curves = [("reported", pr["probability"].to_numpy(float), "tab:blue")]
        lb = _col(pr, "log_bayes_factor")
        if lb.notna().all():
            curves.append((f"same Bayes factor, prior {rate:.2f} (generator)", reweighted_probability(lb.to_numpy(float), rate),
                           "tab:green"))
        for name, p, c in curves:
            j = np.digitize(p, PROB_BINS[1:-1], right=True)  # the bins of pd.cut in reliability_table
            n = np.bincount(j, minlength=len(PROB_BINS) - 1)
            k = np.bincount(j, weights=y, minlength=len(n))
            sp = np.bincount(j, weights=p, minlength=len(n))
            has = n > 0
            lo_w, hi_w = wilson(k, n)
            f, pm = k[has] / n[has], sp[has] / n[has]
            ax.errorbar(pm, f, yerr=_bars(f, lo_w[has], hi_w[has]), fmt="o-", color=c, capsize=3, label=name)
            ax2.hist(p, bins=PROB_BINS, histtype="step", color=c)
        ax.plot([0, 1], [0, 1], "k--", lw=0.8, label="perfect reliability")
        ax.axhline(base, color="grey", ls=":", lw=0.8, label=f"observed breach fraction {base:.2f}")
        ax.set_ylabel("fraction with a true breach [-]")
        ax.set_title(f"Reliability of breach.probability ({len(pr)} firings)")
        ax.set_xlim(0, 1)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax2.set_xlabel("reported P(breach) [-]")
        ax2.set_ylabel("firings")
        save(fig, "reliability")
    d = b[b["detected"] & _col(b, "onset_rank").notna()] if not b.empty else b
    if not d.empty:  # onset rank histogram
        groups = [*d.groupby("family"), ("all breaches", d)]
        fig, ax = plt.subplots(figsize=(6.5, 4))
        width = 0.8 / len(groups)
        xs = np.arange(4)
        for i, ((fam, g), c) in enumerate(zip(groups, ("tab:blue", "tab:orange", "tab:grey", "tab:green"))):
            n = len(g)
            k = np.bincount(g["onset_rank"].astype(int).to_numpy(), minlength=4)
            lo_w, hi_w = wilson(k, n)
            pos = xs - 0.4 + width * (i + 0.5)
            ax.bar(pos, k / n, width, color=c, alpha=0.75, label=f"{fam} ({n})")
            ax.errorbar(pos, k / n, yerr=_bars(k / n, lo_w, hi_w), fmt="none", ecolor="k", capsize=2, lw=0.8)
        ax.hlines(RANK_EXPECTED, xs - 0.45, xs + 0.45, colors="k", lw=2, label="honest: 5/45/45/5 %")
        ax.set_xticks(xs, [f"truth {lab}" for lab in RANK_LABELS])
        ax.set_ylabel("fraction of detected breaches [-]")
        ax.set_title("Rank of the true onset among the reported quantiles")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, axis="y")
        save(fig, "rank")
    cov = ok[_col(ok, "band_coverage").notna()]
    if not cov.empty:  # band coverage per family
        fams = sorted(cov["family"].unique())
        fig, ax = plt.subplots(figsize=(6.5, 4))
        ax.axhspan(*BAND_TARGET, color="tab:green", alpha=0.15, lw=0, label="target 80-97 %")
        rng = np.random.default_rng(1)
        for i, fam in enumerate(fams):
            c = cov.loc[cov["family"] == fam, "band_coverage"].to_numpy(float)
            ax.scatter(i + rng.uniform(-0.15, 0.15, c.size), c, s=12, alpha=0.6, color="tab:blue")
            ax.hlines(c.mean(), i - 0.3, i + 0.3, colors="k", lw=2, label="family mean" if i == 0 else None)
        ax.set_xticks(range(len(fams)), [f"{f} ({int((cov['family'] == f).sum())})" for f in fams])
        ax.set_ylabel("sample coverage of the 90 % band [-]")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title("Hole-area band coverage per firing")
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7, loc="lower left")
        save(fig, "coverage")
    for key in FIGURES:  # a figure this campaign has no data for must not be left from an earlier one
        if key not in done and (folder / f"{key}.png").is_file():
            (folder / f"{key}.png").unlink()
    return done


def write_doc(doc: Path, text: str) -> None:
    page = doc.read_text(encoding="utf-8")
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{doc}: no {BEGIN} ... {END} block to replace")
    head, rest = page.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    doc.write_text(head + BEGIN + "\n" + text + END + tail, encoding="utf-8")


def existing_rows(reports: Path) -> list[dict] | None:
    """The rows of an earlier batch (``reports/batch_summary.json``), with each report found in
    ``reports`` by its folder name (the campaign folder may have been moved or copied); None
    when there is no such summary. Reads only: nothing is analysed again."""
    p = reports / "batch_summary.json"
    if not p.is_file():
        return None
    rows = json.loads(p.read_text(encoding="utf-8")).get("rows") or []
    for r in rows:
        if r.get("report"):
            r["report"] = str(reports / Path(r["report"]).name)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--design", type=Path, default=DEFAULT_DESIGN)
    ap.add_argument("--max-rate", type=float, default=5000.0, help="highest sampling rate drawn [Hz] (generator: up to 1e5)")
    ap.add_argument("--doc", type=Path, default=None,
                    help="page whose campaign block to regenerate; its figures go to the folder of the page's name")
    ap.add_argument("--score-only", action="store_true",
                    help="score an existing DIR again: no firing is made, the reports are read as they are")
    ap.add_argument("--reanalyse", action="store_true",
                    help="with --score-only: analyse DIR's firings again (the analysis changed), then score")
    ap.add_argument("--no-plots", action="store_true", help="the reports without figures (faster; the scores are the same)")
    a = ap.parse_args(argv)
    from srbfdp.commands.common import load_motor
    from srbfdp.validation.campaign_priors import PRIORS_TEXT

    motor = load_motor(a.design)  # before the long work: a bad design stops the campaign at once
    print("Priors (srbfdp/validation/campaign_priors.py):\n" + PRIORS_TEXT, flush=True)
    firings, reports = a.out / "firings", a.out / "reports"
    timing = a.out / "timing.json"
    t0 = time.perf_counter()
    rows = None
    if a.score_only:
        if not firings.is_dir():
            raise SystemExit(f"{firings}: no firings to score (run without --score-only first)")
        rows = None if a.reanalyse else existing_rows(reports)
    elif firings.exists() and any(firings.iterdir()):
        raise SystemExit(f"{firings} is not empty; give a new --out (or --score-only)")
    else:
        generate(a.n, a.seed, a.design, firings, a.jobs, a.max_rate)
        print(f"generated {a.n} firings in {time.perf_counter() - t0:.1f} s", flush=True)
    t1 = time.perf_counter()
    if rows is None:  # a fresh campaign, or --score-only on firings never analysed: run the batch
        from srbfdp.commands.batch.run import run_batch

        rows = run_batch(firings, out=reports, jobs=a.jobs, force=a.reanalyse or not a.score_only,
                         plots=not a.no_plots).rows
        print(f"batch: {len(rows)} firings in {time.perf_counter() - t1:.1f} s (--jobs {a.jobs})", flush=True)
    else:
        print(f"read {len(rows)} existing reports from {reports} (not analysed again)", flush=True)
    t2 = time.perf_counter()
    scores = []
    for row in rows:
        rep = Path(row["report"]) if row.get("report") else None
        scores.append(score_one(firings / row["path"], rep, row, motor.nozzle.throat_area))
    sc = pd.DataFrame(scores)
    sc.to_csv(a.out / "scores.csv", index=False)
    meta = {"n": len(sc), "seed": a.seed, "design": a.design.name, "max_rate": a.max_rate, "jobs": a.jobs,
            "gen_s": t1 - t0, "batch_s": t2 - t1, "total_s": time.perf_counter() - t0}
    if a.score_only and timing.is_file():  # the wall times and settings of the run that made the firings
        saved = json.loads(timing.read_text(encoding="utf-8"))
        meta.update({k: v for k, v in saved.items() if k.endswith("_s") or k in ("jobs", "seed", "max_rate", "design")})
    elif not a.score_only:
        timing.write_text(json.dumps({k: meta[k] for k in ("gen_s", "batch_s", "total_s", "jobs", "seed", "max_rate", "design")}),
                          encoding="utf-8")
    fig_dir = a.doc.parent / a.doc.stem if a.doc is not None else a.out
    made = plots(sc, fig_dir)
    rel = {k: os.path.relpath(p, a.out).replace(os.sep, "/") for k, p in made.items()}
    text = tables(sc, meta, rel)
    (a.out / "results.md").write_text(text, encoding="utf-8")
    print(text)
    print("figures: " + ", ".join(str(p) for p in made.values()), flush=True)
    if a.doc is not None:
        rel_doc = {k: os.path.relpath(p, a.doc.parent).replace(os.sep, "/") for k, p in made.items()}
        write_doc(a.doc, f"Regenerate: `python benchmarks/campaign.py --n {meta['n']} --jobs {meta['jobs']} --seed {meta['seed']} "
                         f"--max-rate {meta['max_rate']:g} --out DIR --doc docs/validation.md`\n\n" + tables(sc, meta, rel_doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
