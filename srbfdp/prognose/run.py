"""``srbfdp predict``: the library entry point (CONTRACT.md 'predict').

From the data up to ``--at`` only (as the on-board algorithm would have had it): Algorithm C
and the onset detector on that data (:func:`srbfdp.diagnose.analysis.analyze_firing`, without
the web calibration, which needs the burnout), the known terms of Eq. 20, the growth models'
posteriors (:mod:`.posterior`), the model choice and the posterior predictive forward pass
(:mod:`.forecast`). Where the file continues past ``--at``, the whole trace is analysed as
``analyze`` would and the prediction is scored against its reconstruction (:mod:`.scoring`).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConvergenceError, OptionError, SrbfdpError
from ..limits import MAX_CUTOFFS, MAX_HORIZON_S, MAX_SAMPLES, check_count, check_forecast_budget
from ..motor import Motor
from ..results import AnalysisResult, Firing
from . import growth, posterior as po, scoring
from .forecast import Forecast, StartState, forecast
from .._threads import one_blas_thread

__all__ = ["MODELS", "Prediction", "PredictRun", "predict_firing", "run_predict", "prognosis_table",
           "PRE_ONSET_LOOKBACK_S", "TRUTH_HALF_WINDOW_S"]

MODELS = ("auto", "polynomial", "disk_edge", "circular")
#: Nominal data kept before the detected onset in the fit window. [s]
PRE_ONSET_LOOKBACK_S = 2.0
#: Half width of the window over which the reconstruction is averaged for the truth. [s]
TRUTH_HALF_WINDOW_S = 0.05
#: Site restriction in ``auto``: the analysis' site is used alone above this confidence.
SITE_CONFIDENCE = 0.9


@dataclass
class Prediction:
    """One cut-off's prediction (and its evaluation, when the data go on)."""

    at_s: float
    to_s: float
    model_option: str
    kind: str  # nominal | polynomial | physical
    chosen: po.GrowthPosterior | None
    forecast: Forecast
    samples_at_to: np.ndarray
    onset_s: float | None
    fit_window_s: tuple[float, float] | None
    scores: dict[str, dict] = field(default_factory=dict)
    alternatives: dict[str, dict] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    evaluation: dict[str, Any] = field(default_factory=dict)
    analysis: AnalysisResult | None = None
    decimation: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def model_name(self) -> str:
        if self.kind == "physical":
            return self.chosen.model.site.geometry
        return self.kind

    def block(self) -> dict[str, Any]:
        """The CONTRACT ``prediction`` block of summary.json."""
        fc = self.forecast
        q_p = np.quantile(fc.pressure_at_to, (0.05, 0.5, 0.95))
        finite_bo = fc.burnout_s[np.isfinite(fc.burnout_s)]
        out = {
            "at_s": self.at_s, "to_s": self.to_s, "model": self.model_name,
            "model_detail": self.chosen.label if self.chosen is not None else self.kind,
            "model_option": self.model_option,
            "hole_area_at_to_m2": fc.at_to(),
            "pressure_at_to_Pa": {"p05": q_p[0], "p50": q_p[1], "p95": q_p[2]},
            "thrust_at_to_N": {"p05": fc.thrust[0, -1], "p50": fc.thrust[1, -1], "p95": fc.thrust[2, -1]},
            "forecast_end_s": float(fc.time[-1]),
            "burnout_predicted_s": ({"p05": float(np.quantile(finite_bo, 0.05)), "p50": float(np.median(finite_bo)),
                                     "p95": float(np.quantile(finite_bo, 0.95)), "fraction_of_samples": finite_bo.size / fc.n_samples}
                                    if finite_bo.size else None),
            "samples": fc.n_samples,
            "onset_s": self.onset_s,
            "fit_window_s": list(self.fit_window_s) if self.fit_window_s else None,
            "decimation": self.decimation,
            "parameters": self.chosen.parameters() if self.chosen is not None else {},
            "priors": self.chosen.prior if self.chosen is not None else {},
            "model_description": (self.chosen.model.describe() if self.chosen is not None
                                  else "nominal course: s_h = 0"),
            "model_choice": "largest log evidence (physical: adaptive importance sampling around the Laplace approximation; polynomial: exact at the profiled D)" if self.scores else None,
            "model_scores": self.scores,
            "alternatives": self.alternatives,
            "evaluation": self.evaluation,
            "notes": list(self.notes),
        }
        return out


@dataclass
class PredictRun:
    predictions: list[Prediction]
    motor: Motor
    firing: Firing
    full_analysis: AnalysisResult | None
    series_metrics: dict | None = None
    report: Path | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def primary(self) -> Prediction:
        return self.predictions[-1]


# --------------------------------------------------------------------------------------------
def _cut(firing: Firing, at: float) -> Firing:
    sel = firing.time <= at + 1e-12
    return replace(firing, time=firing.time[sel], pressure=firing.pressure[sel],
                   thrust=None if firing.thrust is None else firing.thrust[sel],
                   flags=None if firing.flags is None else firing.flags[sel])


def _start_state(cut: Firing, motor: Motor, ignition: float, cal: dict, factor: int) -> StartState:
    from ..physics import ablation, burn

    t, p = cut.time, cut.pressure
    sel = t >= ignition
    pb = np.maximum(p[sel], 0.0)
    f_a = float(cal.get("burn_rate_scale") or 1.0)
    law = motor.propellant.burn_rate.scaled(f_a) if f_a != 1.0 else motor.propellant.burn_rate
    web = float(min(burn.web_from_pressure(t[sel], pb, law)[-1], motor.grain.web_thickness))
    rt = float(ablation.radius_from_pressure(t[sel], pb, motor.nozzle.throat_radius, motor.nozzle.ablation)[-1])
    return StartState(
        time=float(t[-1]), pressure=float(np.mean(p[-max(factor, 1):])), web=web, throat_radius=rt,
        burn_rate_scale=f_a, flow_scale=float(cal.get("flow_scale") or 1.0),
        flow_scale_sigma=float(cal.get("flow_scale_sigma") or 0.0), thrust_scale=float(cal.get("thrust_scale") or 1.0),
        baseline=motor.baseline,
    )


def _candidates(motor: Motor, option: str, analysis: AnalysisResult, notes: list[str]):
    """(polynomial wanted, physical models) for a --model option."""
    if option not in MODELS:
        raise OptionError(f"unknown model {option!r}; use one of {', '.join(MODELS)}", field="--model")
    if option == "polynomial":
        return True, []
    if option in ("disk_edge", "circular"):
        phys = growth.physical_models_for(motor, geometry=option)
        if not phys:
            raise OptionError(f"the design has no fault site of geometry {option}; its sites: "
                              + (", ".join(f"{s.name} ({s.geometry})" for s in motor.fault_sites) or "none"),
                              field="--model")
        return False, phys
    b = analysis.breach
    sites = None
    if b.site is not None and (b.site_confidence or 0.0) >= SITE_CONFIDENCE:
        sites = [b.site]
        notes.append(f"auto: the analysis places the breach at site {b.site} (probability {b.site_confidence:.2f}); "
                     "only that site's models are compared with the polynomial")
    return True, growth.physical_models_for(motor, sites=sites)


@one_blas_thread
def predict_firing(firing: Firing, motor: Motor, at: float | None = None, *, to: float | None = None,
                   horizon: float | None = None, model: str = "auto", samples: int = 1000, seed: int | None = 0,
                   compare: bool = True) -> Prediction:
    """Predict from the data up to ``at`` to ``to`` (or ``at + horizon``). Pure library call."""
    from ..diagnose.analysis import AnalyzeOptions, analyze_firing
    from ..inference.pressure_sde import pressure_terms

    timings: dict[str, float] = {}
    t0 = _time.perf_counter()
    t_data = firing.time
    at = float(t_data[-1]) if at is None else float(at)
    if not (t_data[0] < at <= t_data[-1] + 1e-9):
        raise OptionError(f"{at:g} s is outside the data ({t_data[0]:.3g}-{t_data[-1]:.3g} s)", field="--at")
    if (to is None) == (horizon is None):
        raise OptionError("give exactly one of --horizon DURATION or --to TIME", field="--to")
    to = at + float(horizon) if to is None else float(to)
    if not to > at:
        raise OptionError(f"the horizon ({to:g} s) must lie after --at ({at:g} s)", field="--to" if horizon is None else "--horizon")
    if samples < 10:
        raise OptionError(f"need at least 10 samples, got {samples}", field="--samples")
    rng = np.random.default_rng(seed)
    cut = _cut(firing, at)
    if cut.time.size < 50:
        raise OptionError(f"only {cut.time.size} samples up to {at:g} s", field="--at")
    try:
        an = analyze_firing(cut, motor, AnalyzeOptions(web_calibration=False))
    except SrbfdpError:
        raise
    except Exception as exc:  # the cut is too short for the analysis
        raise OptionError(f"the data up to {at:g} s cannot be analysed ({exc}); choose a later --at", field="--at") from None
    timings["analyze_cut_s"] = _time.perf_counter() - t0
    if at <= an.ignition_s:
        raise OptionError(f"{at:g} s is before the ignition ({an.ignition_s:.3f} s)", field="--at")
    cal = an.calibration
    h = float(np.median(np.diff(cut.time)))
    factor = po.decimation_factor(motor, h)
    start = _start_state(cut, motor, an.ignition_s, cal, factor)
    notes: list[str] = []
    onset = an.breach.onset_s if an.breach.detected else None
    if onset is None:
        notes.append(f"no breach found in the data up to {at:g} s: predicting the nominal course (hole area 0)")
        params = np.zeros((samples, 0))
        t1 = _time.perf_counter()
        fc = forecast(motor, start, to, "nominal", None, params, rng=rng)
        timings["forecast_s"] = _time.perf_counter() - t1
        return Prediction(at_s=at, to_s=to, model_option=model, kind="nominal", chosen=None, forecast=fc,
                          samples_at_to=fc.hole_area_at_to, onset_s=None, fit_window_s=None, notes=notes,
                          analysis=an, decimation={"factor": factor, "step_s": factor * h}, timings=timings)
    t1 = _time.perf_counter()
    terms = pressure_terms(cut.time, cut.pressure, motor, ignition=an.ignition_s,
                           burn_rate_scale=float(cal.get("burn_rate_scale") or 1.0),
                           flow_scale=float(cal.get("flow_scale") or 1.0), baseline=motor.baseline)
    cal_end = (cal.get("window_s") or [an.ignition_s, an.ignition_s])[1]
    w0 = max(float(cal_end), onset - PRE_ONSET_LOOKBACK_S)
    data = po.prepare(cut.time, cut.pressure, terms, w0, at, factor)
    if data.K < 12:
        raise OptionError(f"too little data between {w0:.3f} s and --at {at:g} s for the fit ({data.K} steps of "
                          f"{data.h * 1e3:.1f} ms); choose a later --at", field="--at")
    want_poly, phys = _candidates(motor, model, an, notes)
    fits: list[po.GrowthPosterior] = []
    if want_poly:
        max_area = max((s.max_area for s in motor.fault_sites if np.isfinite(s.max_area)), default=3 * motor.nozzle.throat_area)
        poly = growth.PolynomialGrowth(t0=onset, t_scale=max(at - onset, data.h), throat_area0=motor.nozzle.throat_area,
                                       max_area=max_area)
        try:
            fits.append(po.fit_polynomial(data, poly))
        except (ConvergenceError, np.linalg.LinAlgError) as exc:
            notes.append(f"polynomial model not fitted: {exc}")
    sel = (cut.time > onset - 0.2) & (cut.time <= onset)
    p_onset = float(np.median(cut.pressure[sel])) if sel.any() else float(start.pressure)
    phys_fits = []
    for m in phys:
        prior = po.physical_prior(motor, m, (w0, at), p_onset)
        phys_fits.append((m, prior, po.fit_physical(data, m, prior)))
    # a second pass started from the sister models' maxima on the same site: the delay and breach
    # time are shared, and one law's optimum is a good start for the other's
    for i, (m, prior, fit) in enumerate(phys_fits):
        sisters = [g.map for (mm, _, g) in phys_fits if mm.site is m.site and mm is not m and g.map is not None]
        if sisters:
            probe = po.fit_physical(data, m, prior, extra_starts=sisters, use_grid=False, importance=0)
            if probe.log_likelihood + probe.log_prior > fit.log_likelihood + fit.log_prior + 1e-6:
                phys_fits[i] = (m, prior, po.fit_physical(data, m, prior, extra_starts=sisters + [fit.map]))
    fits.extend(f for (_, _, f) in phys_fits)
    if not fits:
        raise ConvergenceError("no growth model could be fitted")
    timings["fit_s"] = _time.perf_counter() - t1
    best, scores = po.choose(fits)
    for f in fits:
        notes.extend(f"{f.label}: {n}" for n in f.notes)
    runner_up = sorted((s["probability"], k) for k, s in scores.items() if k != best.label)
    if runner_up and runner_up[-1][0] > 0.1:
        notes.append(f"the data do not tell {best.label} from {runner_up[-1][1]} (probability "
                     f"{scores[best.label]['probability']:.2f} against {runner_up[-1][0]:.2f}); see the alternatives")
    t2 = _time.perf_counter()
    site = None
    if best.kind == "polynomial" and an.breach.site is not None:
        site = motor.site(an.breach.site)

    def run_fc(fit, n):
        par = fit.sample(n, rng)
        return forecast(motor, start, to, fit.kind, fit.model, par, data_t=data.t, data_p=data.p, rng=rng,
                        site=site if fit.kind == "polynomial" else None)

    fc = run_fc(best, samples)
    timings["forecast_s"] = _time.perf_counter() - t2
    alternatives = {}
    if compare:
        for f in fits:
            if f is best:
                continue
            alternatives[f.label] = run_fc(f, samples).at_to()
    timings["alternatives_s"] = _time.perf_counter() - t2 - timings["forecast_s"]
    if fc.stopped_at_burnout:
        notes.append(f"every sample burned out before {to:g} s: the forecast stops at {fc.time[-1]:.3f} s")
    return Prediction(
        at_s=at, to_s=to, model_option=model, kind=best.kind, chosen=best, forecast=fc,
        samples_at_to=fc.hole_area_at_to, onset_s=onset, fit_window_s=(data.start, data.end), scores=scores,
        alternatives=alternatives, notes=notes, analysis=an,
        decimation={"factor": factor, "step_s": data.h, "increments": data.K,
                    "why": "block means over about the pressure relaxation time tau0/(1-n)"},
        timings=timings,
    )


# --------------------------------------------------------------------------------------------
def reconstructed_truth(full: AnalysisResult, t_query: float) -> tuple[float | None, str | None]:
    """Hole area of the full trace's Algorithm C reconstruction at ``t_query`` (median over
    +-TRUTH_HALF_WINDOW_S inside the active window) [m2], and a note when it is not available."""
    rec = full.reconstruction
    t = np.asarray(rec.time)
    act = np.asarray(rec.active, dtype=bool)
    sel = act & (np.abs(t - t_query) <= TRUTH_HALF_WINDOW_S)
    if not sel.any():
        return None, f"the reconstruction does not cover {t_query:g} s (active {t[act][0]:.3f}-{t[act][-1]:.3f} s)" \
            if act.any() else "no active window in the reconstruction"
    return float(np.median(np.maximum(np.asarray(rec.hole_area)[sel], 0.0))), None


def evaluate(pred: Prediction, full: AnalysisResult, firing: Firing) -> dict[str, Any]:
    """Scores of one prediction against the reconstruction of the whole trace."""
    if firing.time[-1] < pred.to_s - 1e-9:
        return {"available": False, "reason": f"the data end at {firing.time[-1]:.3f} s, before the horizon"}
    truth, why = reconstructed_truth(full, pred.to_s)
    if truth is None:
        return {"available": False, "reason": why}
    q = pred.forecast.at_to()
    sel = np.abs(firing.time - pred.to_s) <= TRUTH_HALF_WINDOW_S
    p_meas = float(np.median(firing.pressure[sel])) if sel.any() else None
    qp = np.quantile(pred.forecast.pressure_at_to, (0.05, 0.5, 0.95))
    ev = {
        "available": True,
        "truth": "Algorithm C reconstruction of the whole trace (analyze), median over "
                 f"+-{TRUTH_HALF_WINDOW_S:g} s",
        "hole_area_truth_m2": truth,
        "relative_error": scoring.relative_error(q["p50"], truth) if truth > 0 else None,
        "absolute_error_m2": q["p50"] - truth,
        "covered_5_95": scoring.coverage(q["p05"], q["p95"], truth),
        "band_width_relative": scoring.band_width(q["p05"], q["p50"], q["p95"]),
        "pressure_measured_Pa": p_meas,
        "pressure_relative_error": (float(qp[1]) - p_meas) / p_meas if p_meas else None,
        "pressure_covered_5_95": bool(qp[0] <= p_meas <= qp[2]) if p_meas else None,
        "breach_in_full_trace": {"detected": full.breach.detected, "onset_s": full.breach.onset_s,
                                 "site": full.breach.site},
    }
    if pred.alternatives and truth > 0:
        ev["alternatives_relative_error"] = {k: scoring.relative_error(v["p50"], truth) for k, v in pred.alternatives.items()}
    return ev


def prognosis_table(pred: Prediction):
    """``prognosis.csv``: the CONTRACT columns, then thrust quantiles."""
    import pandas as pd

    fc = pred.forecast
    return pd.DataFrame({
        "time_s": fc.time,
        "hole_area_p05_m2": fc.hole_area[0], "hole_area_p50_m2": fc.hole_area[1], "hole_area_p95_m2": fc.hole_area[2],
        "pressure_p05_Pa": fc.pressure[0], "pressure_p50_Pa": fc.pressure[1], "pressure_p95_Pa": fc.pressure[2],
        "thrust_p05_N": fc.thrust[0], "thrust_p50_N": fc.thrust[1], "thrust_p95_N": fc.thrust[2],
    })


def cutoffs_table(run: PredictRun):
    import pandas as pd

    rows = []
    for p in run.predictions:
        q = p.forecast.at_to()
        ev = p.evaluation or {}
        rows.append({"at_s": p.at_s, "to_s": p.to_s, "hole_area_p05_m2": q["p05"], "hole_area_p50_m2": q["p50"],
                     "hole_area_p95_m2": q["p95"],
                     "hole_area_truth_m2": ev.get("hole_area_truth_m2", np.nan) if ev.get("available") else np.nan,
                     "relative_error": ev.get("relative_error") if ev.get("relative_error") is not None else np.nan})
    return pd.DataFrame(rows)


def replay_cutoffs(firing: Firing, full: AnalysisResult, step: float, to: float | None) -> list[float]:
    """Cut-offs every ``step`` from the full trace's onset (or ignition) + step to the horizon/end."""
    if not step > 0:
        raise OptionError("must be positive", field="--replay")
    base = full.breach.onset_s if full.breach.detected else full.ignition_s
    end = min(to if to is not None else firing.time[-1], firing.time[-1])
    cuts = list(np.arange(base + step, end - 1e-9, step))
    if not cuts:
        raise OptionError(f"no cut-off between {base:.3f} s + {step:g} s and {end:.3f} s", field="--replay")
    return [float(c) for c in cuts]


def run_predict(firing_path, motor_path=None, at=None, horizon=None, to=None, model="auto", samples=1000, out=None,
                force=False, reader=None, replay=None, at_list=None, *, write: bool = True, seed: int | None = 0,
                compare: bool = True) -> PredictRun:
    """``srbfdp predict``: read, predict from the data up to ``at`` (or each of ``at_list``, or
    every ``replay`` seconds), score where the data continue, write the report folder."""
    from ..pipeline import beside_design, check_target, default_report_dir, load_motor, read

    tt = _time.perf_counter()
    out_dir = Path(out) if out is not None else default_report_dir(firing_path, "predict")
    if model not in MODELS:
        raise OptionError(f"unknown model {model!r}; use one of {', '.join(MODELS)}", field="--model")
    # bounded work: the limits of srbfdp.limits, checked before anything is read or allocated
    samples = check_count(samples, field="--samples", lo=10, hi=MAX_SAMPLES, error=OptionError)
    for flag, value in (("--horizon", horizon), ("--to", to), ("--replay", replay)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise OptionError(f"must be a finite time, got {value!r}", field=flag)
    for flag, value in (("--horizon", horizon), ("--replay", replay)):
        if value is not None and not value > 0:
            raise OptionError(f"must be positive, got {value!r}", field=flag)
    step = forecast.__kwdefaults__["dt"]  # the forecast's time step [s]
    if horizon is not None:
        if horizon > MAX_HORIZON_S:
            raise OptionError(f"{horizon:g} s is longer than the limit of {MAX_HORIZON_S:g} s", field="--horizon")
        check_forecast_budget(samples, horizon, step, field="--samples", error=OptionError)
    mpath = Path(motor_path) if motor_path else beside_design(firing_path)
    if write:
        check_target(out_dir, force, "predict", inputs=[firing_path, mpath, getattr(reader, "thrust_path", None)])
    motor = load_motor(mpath)
    firing = read(firing_path, reader, motor.ambient_pressure)
    if to is not None:  # the span past the earliest cut-off, now that the data's clock is known
        first = (float(firing.time[0]) if replay is not None else min(at_list) if at_list
                 else float(firing.time[-1]) if at is None else float(at))
        if to - first > MAX_HORIZON_S:
            raise OptionError(f"{to:g} s is {to - first:g} s past the cut-off ({first:g} s), longer than the limit "
                              f"of {MAX_HORIZON_S:g} s", field="--to")
        if to > first:
            check_forecast_budget(samples, to - first, step, field="--samples", error=OptionError)
    if replay is not None:
        span = (float(firing.time[-1]) if to is None else min(float(to), float(firing.time[-1]))) - float(firing.time[0])
        if span / replay > MAX_CUTOFFS:
            raise OptionError(f"steps of {replay:g} s over {span:g} s of data give more than {MAX_CUTOFFS} cut-offs; "
                              "choose a longer step", field="--replay")
    timings = {"read_s": _time.perf_counter() - tt}
    full = None
    need_full = replay is not None or (at is not None and at < firing.time[-1] - 1e-9) or bool(at_list)
    if need_full:
        from ..diagnose.analysis import analyze_firing

        full = analyze_firing(firing, motor)
    cuts: list[float | None]
    if replay is not None:
        if at is not None or at_list:
            raise OptionError("use --replay or --at, not both", field="--replay")
        cuts = replay_cutoffs(firing, full, float(replay), to)
    elif at_list:
        cuts = sorted(float(a) for a in at_list)
    else:
        cuts = [at]
    preds = []
    for c in cuts:
        p = predict_firing(firing, motor, c, to=to, horizon=horizon, model=model, samples=samples, seed=seed,
                           compare=compare)
        if full is not None:
            p.evaluation = evaluate(p, full, firing)
        else:
            p.evaluation = {"available": False, "reason": "the data end at the cut-off"}
        preds.append(p)
    run = PredictRun(predictions=preds, motor=motor, firing=firing, full_analysis=full, timings=timings)
    ok = [p for p in preds if p.evaluation.get("available") and p.evaluation.get("hole_area_truth_m2", 0) > 0]
    if len(preds) > 1 and len(ok) == len(preds):
        run.series_metrics = scoring.series_metrics(
            [p.at_s for p in preds], [p.samples_at_to for p in preds], [p.forecast.at_to()["p50"] for p in preds],
            [p.evaluation["hole_area_truth_m2"] for p in preds], preds[-1].to_s)
    timings["predict_s"] = _time.perf_counter() - tt - timings["read_s"]
    if write:
        run.report = write_prediction_report(run, out_dir, force=force,
                                             inputs={"firing": str(firing_path), "motor": str(mpath), "at_s": at,
                                                     "at_list_s": at_list, "replay_s": replay, "horizon_s": horizon,
                                                     "to_s": to, "model": model, "samples": samples,
                                                     "reader": reader.as_dict() if reader is not None else {}})
    return run


def prediction_summary(run: PredictRun, inputs: dict | None = None) -> dict[str, Any]:
    """``summary.json`` of ``predict``: the analysis summary of the data up to the (last) cut-off,
    plus the CONTRACT ``prediction`` block (and ``predictions`` / ``prognostic_metrics`` for a
    series of cut-offs)."""
    from ..report.summary import analysis_summary, json_safe

    pred = run.primary
    summary = analysis_summary(pred.analysis) if pred.analysis is not None else {}
    summary["command"] = "predict"
    summary["prediction"] = pred.block()
    if len(run.predictions) > 1:
        summary["predictions"] = [p.block() for p in run.predictions]
        summary["prognostic_metrics"] = run.series_metrics or {
            "available": False, "reason": "not every cut-off could be scored against the reconstruction"}
    notes = list(summary.get("notes", []))
    for p in run.predictions:
        notes.extend(f"cut-off {p.at_s:g} s: {n}" for n in p.notes)
    summary["notes"] = list(dict.fromkeys(notes))
    if inputs:
        summary.setdefault("inputs", {}).update(inputs)
    summary["timings_s"] = dict(run.timings)
    return json_safe(summary)


def write_prediction_report(run: PredictRun, out_dir, *, force: bool = False, inputs: dict | None = None) -> Path:
    """Write the ``predict`` report folder (CONTRACT.md 'Report folder') atomically."""
    from ..report.html import render_html
    from ..report.prognosis_plots import prognosis_figures
    from ..report.writer import figures_to_png, write_report

    summary = prediction_summary(run, inputs)
    tables = {"prognosis": prognosis_table(run.primary)}
    if len(run.predictions) > 1:
        tables["prognosis_cutoffs"] = cutoffs_table(run)
    pngs = figures_to_png(prognosis_figures(run))
    name = Path(run.firing.source).name if run.firing.source else run.motor.name
    html = render_html(f"srbfdp prediction: {name}", summary, pngs, summary.get("inputs", {}),
                       summary.get("versions", {}), tables)
    return write_report(out_dir, summary=summary, tables=tables, figures=pngs, html=html, command="predict",
                        force=force)


def print_prediction(run: PredictRun, console) -> None:
    """The screen summary of ``predict`` (rich table), notes first-class."""
    from rich.table import Table

    t = Table(title=f"srbfdp predict: {Path(run.firing.source).name}", show_header=True)
    for col in ("data to", "horizon", "model", "hole area p05 / p50 / p95 [mm^2]", "pressure p50 [MPa]", "scored"):
        t.add_column(col)
    for p in run.predictions:
        q = p.forecast.at_to()
        ev = p.evaluation or {}
        if ev.get("available"):
            rel = ev.get("relative_error")
            scored = (f"truth {ev['hole_area_truth_m2'] * 1e6:.1f} mm^2, "
                      + (f"error {rel:+.1%}, " if rel is not None else "")
                      + ("inside" if ev["covered_5_95"] else "outside") + " the band")
        else:
            scored = ev.get("reason", "-")
        t.add_row(f"{p.at_s:.3f} s", f"{p.to_s:.3f} s", p.chosen.label if p.chosen is not None else "nominal",
                  f"{q['p05'] * 1e6:.1f} / {q['p50'] * 1e6:.1f} / {q['p95'] * 1e6:.1f}",
                  f"{np.median(p.forecast.pressure_at_to) / 1e6:.3f}", scored)
    console.print(t)
    for p in run.predictions:
        for n in p.notes:
            console.print(f"note (cut-off {p.at_s:g} s): {n}")
    m = run.series_metrics
    if m:
        al = m["alpha_lambda"]
        ph = m["prognostic_horizon_s"]
        console.print(f"prognostic metrics (Saxena et al.): alpha-lambda ({al['alpha']:g}, {al['lambda']:g}) "
                      f"{'met' if al['accurate'] else 'not met'}, RA {m['relative_accuracy_at_lambda']:.3f}, "
                      f"PH {'none' if ph is None else f'{ph:.2f} s'}, convergence {m['convergence_s']}")
    if run.report is not None:
        console.print(f"report {run.report}")
