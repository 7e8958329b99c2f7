"""One validation firing: draw -> truth (:mod:`.ballistics`) -> sensors -> file + truth table.

    params = campaign_priors.draw(rng, motor)          # or a hand-made dict
    firing = make_firing(motor, params, seed=7)         # deterministic for (motor, params, seed)
    write_firing(firing, folder, "f001", design_path)   # f001.csv, f001.yaml, f001.truth.csv, f001.params.json

The firing file has ``time_s, pressure_Pa, thrust_N`` or, as drawn, ``Time (ms)``,
``Chamber Pressure (psi)``, ``Thrust (lbf)``. The truth table (noise-free, at the file's nominal
times) has ``time_s, hole_area_m2, throat_area_m2, pressure_head_Pa, pressure_mean_Pa,
thrust_N, web_m``; the params JSON the drawn parameters plus what the run produced (onset time,
burnout, final hole fraction, ...).
"""

from __future__ import annotations

import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .ballistics import Chamber, erosive_alpha, integrate, load_cell, nozzle_losses, vdk
from .grain import true_grain
from .growth import HoleLaw, ThroatLaw
from .sensors import Sensor, dropout_mask, measure, sample_times

PSI = 6894.757293168  # [Pa]
LBF = 4.4482216152605  # [N]

TruthSpec = dict  # the parameter dict of campaign_priors.draw


@dataclass
class Firing:
    table: pd.DataFrame  # what the test stand recorded, in the drawn units
    truth: pd.DataFrame  # noise-free truth at the nominal sample times (SI)
    params: dict  # drawn parameters and derived facts (JSON-serialisable)
    raw: dict  # the integrator's arrays (SI)


def _design_point(motor, f_T: float, rho_p: float, cstar: float) -> tuple[float, float]:
    """Quasi-steady mean pressure [Pa] and burn time [s] of the design (docs/model.md, *Quasi-steady limit*)."""
    At = motor.nozzle.throat_area
    Sb = float(np.mean(motor.grain.area))
    p = 5e6
    for _ in range(80):
        p = rho_p * Sb * f_T * float(motor.propellant.burn_rate.rate(p)) * cstar / At
    return p, motor.grain.web_thickness / (f_T * float(motor.propellant.burn_rate.rate(p)))


def _radius_for_area(law: HoleLaw, area: float) -> float:
    lo, hi = 0.0, min(law.r_limit, 1.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if law.area(mid) < area else (lo, mid)
    return 0.5 * (lo + hi)


def _throat_law(motor, th: dict, t_burn: float) -> ThroatLaw:
    ab, r0 = motor.nozzle.ablation, motor.nozzle.throat_radius
    base = {"r0": r0, "v_ref": ab.v_ref, "p_ref": ab.p_ref, "beta": ab.beta}
    fam = th.get("family", "design")
    if fam in ("design", "fast"):
        return ThroatLaw(family=fam, factor=th.get("factor", 1.0), **base)
    if fam == "accelerating":
        # integral_0^Tb v_a (t/tau)^2 dt = v_a Tb/3 with tau = Tb: v_a = 3 dr / Tb
        return ThroatLaw(family=fam, v_acc=3.0 * th["acc_fraction"] * r0 / t_burn, tau=t_burn, **base)
    if fam == "step":
        return ThroatLaw(family=fam, step=th["step_fraction"] * r0, t_step=th["t_step_fraction"] * t_burn, width=0.02, **base)
    raise ValueError(f"unknown throat family {fam!r}")


def _hole_law(motor, h: dict, t_burn: float) -> tuple[HoleLaw, float]:
    """The hole law with its speed set to reach ``final_fraction`` of A_t0 at burnout (approx.)."""
    if h.get("family", "none") == "none":
        return HoleLaw(), math.inf
    site = motor.site(h["site"])
    geo = {"geometry": site.geometry, "r0": h["r0"], "cap": site.max_radius or math.inf, "disk_radius": site.disk_radius or 0.0}
    probe = HoleLaw(family="accelerating", **geo)
    target = min(h["final_fraction"] * motor.nozzle.throat_area, 0.95 * probe.area(probe.r_limit) if math.isfinite(probe.r_limit) else math.inf)
    dr = max(_radius_for_area(probe, target) - h["r0"], 2e-4)
    T = max((1.0 - h["onset_web_fraction"]) * t_burn, 0.05)
    fam = h["family"]
    if fam == "accelerating":
        ta = h["tau_a_fraction"] * T
        law = HoleLaw(family=fam, v0=dr / (T + T * T / (2 * ta)), tau_a=ta, **geo)
    elif fam == "heat":
        d = min(h["delay"], 0.3 * T)
        law = HoleLaw(family=fam, v0=dr / (T - d), delay=d, p_ref=motor.nozzle.ablation.p_ref, **geo)
        # p^0.8 factor at the design pressure: put it into v0 so the target holds roughly
    elif fam == "stalled":
        t1, ts = h["tau_1_fraction"] * T, h["tau_s_fraction"] * T
        law = HoleLaw(family=fam, v0=0.5 * dr / t1, tau_1=t1, tau_s=ts, v2=0.5 * dr / max(T - t1 - ts, 0.05 * T), **geo)
    elif fam == "saturating":
        tau = T / h["sat_speed"]
        law = HoleLaw(family=fam, tau_s=tau, r_max=h["r0"] + dr / (1.0 - math.exp(-T / tau)), **geo)
    else:
        raise ValueError(f"unknown hole family {fam!r}")
    return law, h["onset_web_fraction"] * motor.grain.web_thickness


def simulate_truth(motor, params: dict) -> dict:
    """Integrate the true chamber for ``params``; the integrator's arrays (SI) and the chamber."""
    prop = motor.propellant
    f_T = math.exp(params["sigma_p_per_K"] * (params["grain_temperature_C"] - params["reference_temperature_C"]))
    rho_p = prop.density * params["density_factor"]
    cstar = prop.cstar * params["cstar_factor"]
    grain = true_grain(motor, params["grain_amplitude"], params["grain_coefficients"])
    p_design, t_burn = _design_point(motor, f_T, rho_p, cstar)
    throat = _throat_law(motor, params["throat"], t_burn)
    hole, R_on = _hole_law(motor, params["hole"], t_burn)
    if hole.family == "heat":  # scale v0 by (p_ref/p_design)^0.8 so the drawn size is reached near the design pressure
        hole = HoleLaw(**{**hole.__dict__, "v0": hole.v0 * (hole.p_ref / p_design) ** 0.8})
    kw = {"grain": grain, "rho_p": rho_p, "cstar": cstar, "gamma": prop.gamma, "burn_rate": prop.burn_rate, "f_T": f_T,
              "k_ax": params["k_axial"], "A_port0": motor.nozzle.throat_area / params["port_J0"], "p_a": motor.ambient_pressure,
              "throat": throat, "hole": hole, "R_onset": R_on}
    kw["alpha"] = erosive_alpha(kw, params["erosive_fraction"])
    ch = Chamber(**kw)
    out = integrate(ch, t_end_max=max(20.0 * t_burn, 5.0))
    sign = 0.0
    if hole.family != "none":
        sign = motor.site(params["hole"]["site"]).axial_sign
    # the design's own nozzle losses (openMotor's for a .ric), restated in .ballistics
    out["thrust"] = load_cell(prop.gamma, motor.nozzle.efficiency * params["eta_factor"], motor.nozzle.exit_area,
                              out["p_aft"], out["p"], out["A_t"], out["A_h"], sign, motor.ambient_pressure,
                              losses=nozzle_losses(motor.nozzle))
    out["chamber"] = ch
    out["t_burn_design"] = t_burn
    return out


def make_firing(motor, params: dict, seed: int) -> Firing:
    """A firing (file table, truth, params) from a design and parameters; seeded sensors."""
    rng = np.random.default_rng(seed)
    out = simulate_truth(motor, params)
    pre, tail = params["pre_ignition_s"], params["tail_s"]
    t_true = out["t"] + pre
    t_end = float(t_true[-1] + tail)
    rate = params["rate_Hz"]
    nominal, real = sample_times(t_end, rate, params["jitter"], rng)
    p_peak = float(np.max(out["p_head"]))
    ps = Sensor(**params["pressure_sensor"]) if params["pressure_sensor"] is not None else Sensor()
    p_meas = measure(t_true, out["p_head"], real, ps, p_peak, rng)
    F_meas = None
    if params["thrust_sensor"] is not None:
        F_peak = float(np.max(out["thrust"]))
        F_meas = measure(t_true, out["thrust"], real, Sensor(**params["thrust_sensor"]), F_peak, rng)
    keep = dropout_mask(nominal.size, params["n_dropouts"], rng)
    tcol, pcol, fcol = "time_s", "pressure_Pa", "thrust_N"
    tv, pv, fv = nominal[keep], p_meas[keep], (F_meas[keep] if F_meas is not None else None)
    if params["time_unit"] == "ms":
        tcol, tv = "Time (ms)", tv * 1e3
    if params["units"] == "imperial":
        pcol, pv = "Chamber Pressure (psi)", pv / PSI
        fcol, fv = "Thrust (lbf)", (fv / LBF if fv is not None else None)
    cols = {tcol: tv, pcol: pv}
    if fv is not None:
        cols[fcol] = fv
    table = pd.DataFrame(cols)

    def at(x):
        return np.interp(nominal, t_true, x, left=x[0], right=x[-1])

    hole_true = at(out["A_h"])
    truth = pd.DataFrame({
        "time_s": nominal, "hole_area_m2": hole_true, "throat_area_m2": at(out["A_t"]),
        "pressure_head_Pa": at(out["p_head"]), "pressure_mean_Pa": at(out["p"]),
        "thrust_N": at(out["thrust"]), "web_m": at(out["R"]),
    })
    t_on = float(out["t_onset"])
    w = motor.grain.web_thickness
    burned = np.nonzero(out["R"] >= w)[0]
    derived = {
        "seed": int(seed),
        "onset_s": (t_on + pre) if math.isfinite(t_on) else None,
        "burnout_s": float(out["t"][burned[0]] + pre) if burned.size else None,
        "t_burn_design_s": float(out["t_burn_design"]),
        "final_hole_fraction_of_throat": float(np.max(out["A_h"]) / motor.nozzle.throat_area),
        "final_throat_growth": float(out["A_t"][-1] / motor.nozzle.throat_area - 1.0),
        "peak_head_pressure_Pa": p_peak,
        "n_samples": int(keep.sum()),
        "integrator_dt_s": float(out["dt"]),
        "erosive_alpha": float(out["chamber"].alpha),
        "temperature_factor": float(out["chamber"].f_T),
        "has_thrust": F_meas is not None,
    }
    raw = {k: v for k, v in out.items() if isinstance(v, np.ndarray)}
    return Firing(table=table, truth=truth, params={"drawn": params, "derived": derived}, raw=raw)


def write_firing(firing: Firing, folder: str | Path, stem: str, design_path: str | Path) -> Path:
    """Write ``<stem>.csv``, its design ``<stem>.yaml`` (copied), ``<stem>.truth.csv`` and
    ``<stem>.params.json`` into ``folder``; return the firing's path. Benchmark/test output, not a
    command's report: the files are new files in a folder the caller owns."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{stem}.csv"
    firing.table.to_csv(path, index=False, float_format="%.9g")
    shutil.copyfile(design_path, folder / f"{stem}{Path(design_path).suffix}")
    firing.truth.to_csv(folder / f"{stem}.truth.csv", index=False, float_format="%.9g")
    (folder / f"{stem}.params.json").write_text(json.dumps(firing.params, indent=1), encoding="utf-8")
    return path


__all__ = ["Firing", "TruthSpec", "make_firing", "simulate_truth", "vdk", "write_firing"]
