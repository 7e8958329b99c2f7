"""Coverage of the spreads of ``srbfdp calibrate`` against known truths (issue 13).

Run: ``python benchmarks/calibrate_coverage.py [--n 40] [--n-ldpm 10] [--seed 2026] [--out DIR]``.

Two sets of nominal firings of ``configs/subscale-demo.yaml``, each calibrated alone:

* ``--n`` firings of the independent validation generator (``srbfdp.validation``,
  ``campaign_priors.draw(rng, motor, family="nominal")``, docs/validation.md), written with
  ``write_firing`` and read back by the tool's reader (units, dropouts, spikes as drawn);
* ``--n-ldpm`` LDPM firings (``srbfdp.model.ldpm.simulate``, what ``srbfdp simulate`` runs) of
  the design with a_ref, c* and the ablation speed scaled by known factors, 0.2 % sensor noise,
  with and without process noise, 1 kHz and 100 Hz.

Truths. The calibrated design holds the design's S_b(R), rho_p and throat law, so what the
quasi-steady level ``p^(1-n) = a rho_p c* S_b / s_t`` identifies is a rho_p c* S_b over the
design's: its **propellant** truth is ``f_T c*_f rho_f`` (f_T = exp(sigma_p (T - T_ref)) the
burn-rate temperature factor, c*_f, rho_f the drawn ratios; a_ref of the design is at T_ref, the
calibrated one at this grain's temperature). The generator also departs from the design where no
propellant parameter can follow (a grain S_b off by 5-20 %, erosive burning, a head-end pressure
above the mean): those are model error the spread has to carry, or not. For a diagnosis the
**effective** truth is printed too: the burn-time mean of the true mass generation over the
design's at the true pressure, ``rho_f c*_f S_b,true r_b,true / (S_b,design rbar_design(p))``
(a_ref*c*), and ``web / integral rbar_design(p_true) dt`` (a_ref). c*: c*_f, effective =
effective a_ref*c* over effective a_ref. Nozzle ablation speed: the drawn factor on the design law.

Printed per parameter and truth: firings with an estimate, empirical coverage of the nominal
90 % interval (|ln est - ln truth| <= 1.645 sigma, sigma the relative spread), median z-score
|ln est - ln truth|/sigma, median spread. The issue's target: 80-97 % coverage.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from srbfdp.commands.common import load_motor, read
from srbfdp.inference.calibrate import calibrate_firings
from srbfdp.model.ldpm import simulate
from srbfdp.validation import make_firing, write_firing
from srbfdp.validation.campaign_priors import draw

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
Z90 = 1.6448536269514722  # two-sided 90 % of N(0, 1)


def validation_truths(motor, fir) -> dict:
    """Propellant and effective truths of one generator firing (module docstring)."""
    dr, raw = fir.params["drawn"], fir.raw
    f_T = fir.params["derived"]["temperature_factor"]
    law = motor.propellant.burn_rate
    t, p, R, Sb, rb = raw["t"], raw["p"], raw["R"], raw["Sb"], raw["rb"]
    burn = Sb > 0
    tb = t[burn]
    # burn-time mean over the burn without its first 5 % and last 2 % (ignition, web burnout)
    mid = burn & (t >= tb[0] + 0.05 * (tb[-1] - tb[0])) & (t <= tb[-1] - 0.02 * (tb[-1] - tb[0]))
    S_d = np.interp(R[mid], motor.grain.web, motor.grain.area)
    gen = dr["density_factor"] * dr["cstar_factor"] * Sb[mid] * rb[mid] / (S_d * law.rate(p[mid]))
    dt = np.gradient(t)
    ac_eff = float(np.sum(gen * dt[mid]) / np.sum(dt[mid]))
    a_eff = float(motor.grain.web_thickness / np.sum(law.rate(p[burn]) * dt[burn]))
    w = dr["throat"]["factor"] if dr["throat"]["family"] == "design" else math.nan
    return {"propellant": {"a_ref*c*": f_T * dr["cstar_factor"] * dr["density_factor"], "a_ref": f_T,
                           "c*": dr["cstar_factor"], "ablation": w},
            "effective": {"a_ref*c*": ac_eff, "a_ref": a_eff, "c*": ac_eff / a_eff, "ablation": w}}


def estimates(post, motor) -> dict:
    """(estimate, relative spread) per parameter; the ablation scale's spread made relative."""
    out = {"a_ref*c*": (post.a_cstar_scale, post.a_cstar_rel_std), "a_ref": (post.a_scale, post.a_rel_std),
           "c*": (post.cstar / motor.propellant.cstar, post.cstar_rel_std), "ablation": (math.nan, math.nan)}
    if post.ablation_scale is not None and post.ablation_scale > 0:
        out["ablation"] = (post.ablation_scale, post.ablation_scale_std / post.ablation_scale)
    return out


def score(rows, label):
    """Coverage of the 90 % interval and median |z| per parameter over ``rows``."""
    print(f"\n{label}")
    print(f"  {'parameter':10s} {'n':>4s} {'covered (90 %)':>16s} {'median |z|':>11s} {'median spread':>14s} {'median |err|':>13s}")
    for name in ("a_ref*c*", "a_ref", "c*", "ablation"):
        z, sd, err = [], [], []
        for est, truth in rows:
            (e, s), tv = est[name], truth[name]
            if not (np.isfinite(e) and np.isfinite(s) and np.isfinite(tv) and s > 0):
                continue
            d = math.log(e / tv) if name != "ablation" else (e - tv) / e  # ablation: spread is relative to est
            z.append(abs(d) / s)
            sd.append(s)
            err.append(abs(d))
        if not z:
            print(f"  {name:10s} {0:4d}   (no estimate)")
            continue
        z = np.array(z)
        cov = int(np.sum(z <= Z90))
        print(f"  {name:10s} {z.size:4d} {cov:6d}/{z.size:<3d} ({cov / z.size:4.0%}) {np.median(z):11.2f} "
              f"{np.median(sd):14.2%} {np.median(err):13.2%}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40, help="validation-generator firings")
    ap.add_argument("--n-ldpm", type=int, default=10, help="LDPM firings with known scales")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--max-rate", type=float, default=5000.0)
    ap.add_argument("--out", type=Path, default=None, help="folder for the generated firings (default: temporary)")
    ap.add_argument("--verbose", action="store_true", help="one line per firing")
    args = ap.parse_args(argv)
    motor = load_motor(DESIGN)
    tmp = tempfile.TemporaryDirectory() if args.out is None else None
    folder = Path(tmp.name) if tmp else args.out
    t_start = time.perf_counter()
    t_cal = 0.0
    prop_rows, eff_rows, ldpm_rows, failures = [], [], [], []
    regimes = {"dynamic": 0, "quasi-steady": 0}
    for i, child in enumerate(np.random.SeedSequence(args.seed).spawn(args.n)):
        rng = np.random.default_rng(child)
        params = draw(rng, motor, family="nominal", max_rate=args.max_rate)
        fir = make_firing(motor, params, seed=int(rng.integers(2 ** 31)))
        path = write_firing(fir, folder, f"v{i:03d}", DESIGN)
        f = read(path, None, motor.ambient_pressure)
        t0 = time.perf_counter()
        try:
            post = calibrate_firings([(f.time, f.pressure, path.name)], motor)
        except Exception as exc:  # a benchmark counts failures instead of stopping
            failures.append(f"{path.name}: {type(exc).__name__}: {exc}")
            continue
        t_cal += time.perf_counter() - t0
        regimes[post.firings[0].regime] += 1
        tr = validation_truths(motor, fir)
        est = estimates(post, motor)
        prop_rows.append((est, tr["propellant"]))
        eff_rows.append((est, tr["effective"]))
        if args.verbose:
            print(f"{path.name} {params['rate_Hz']:7.0f} Hz {post.firings[0].regime:12s} " + " ".join(
                f"{k}={est[k][0]:.4f}+-{est[k][1]:.4f}(p {tr['propellant'][k]:.4f}, e {tr['effective'][k]:.4f})"
                for k in est), flush=True)
    rng = np.random.default_rng(args.seed + 1)
    pr = motor.propellant
    for j in range(args.n_ldpm):
        ka, kc, kw = rng.uniform(0.95, 1.05), rng.uniform(0.97, 1.03), rng.uniform(0.8, 1.2)
        ab = motor.nozzle.ablation
        true_motor = motor.with_changes(
            propellant=dataclasses.replace(pr, cstar=pr.cstar * kc, burn_rate=pr.burn_rate.scaled(ka)),
            nozzle=dataclasses.replace(motor.nozzle, ablation=dataclasses.replace(ab, v_ref=ab.v_ref * kw)))
        rate = 1000.0 if j % 3 else 100.0
        sim = simulate(true_motor, rate=rate, process_noise=0.01 if j % 2 else 0.0, seed=j)
        p = sim.pressure + 0.002 * float(sim.pressure.max()) * rng.standard_normal(sim.time.size)
        t0 = time.perf_counter()
        try:
            post = calibrate_firings([(sim.time, p, f"ldpm{j}")], motor)
        except Exception as exc:
            failures.append(f"ldpm{j}: {type(exc).__name__}: {exc}")
            continue
        t_cal += time.perf_counter() - t0
        est = estimates(post, motor)
        ldpm_rows.append((est, {"a_ref*c*": ka * kc, "a_ref": ka, "c*": kc, "ablation": kw}))
        if args.verbose:
            print(f"ldpm{j} {rate:5.0f} Hz " + " ".join(f"{k}={est[k][0]:.4f}+-{est[k][1]:.4f}" for k in est)
                  + f" truth a {ka:.4f} c {kc:.4f} w {kw:.3f}", flush=True)
    print(f"design {DESIGN.name}; validation firings {args.n} (seed {args.seed}, f_s up to {args.max_rate:g} Hz; "
          f"{regimes['dynamic']} dynamic, {regimes['quasi-steady']} quasi-steady), LDPM firings {args.n_ldpm}; "
          f"failures {len(failures)}; calibration {t_cal:.1f} s, total {time.perf_counter() - t_start:.0f} s")
    for fl in failures:
        print("  failed:", fl)
    score(prop_rows, "validation generator, propellant truth (f_T c*_f rho_f; f_T; c*_f; ablation factor)")
    score(eff_rows, "validation generator, effective truth (burn-mean mass generation over the design's; web burn time)")
    score(ldpm_rows, "LDPM, known scales")
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
