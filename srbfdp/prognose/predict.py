"""Prediction from the data up to a cut-off (paper Sec. 7; docs/model.md, Prognostics).

From the data up to the cut-off only (as the on-board algorithm would have had it): Algorithm C
and the onset detector on that data (:func:`srbfdp.diagnose.analysis.analyze_firing`, without
the web calibration, which needs the burnout), the known terms of Eq. 20, the growth models'
posteriors (:mod:`.posterior`), the model choice and the posterior predictive forward pass
(:mod:`.forecast`). Pure: no I/O.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import ConvergenceError, OptionError, SrbfdpError
from ..model.trace import trace_state
from ..numerics.sampling import uniform_step
from ..motor import Motor
from ..numerics.threads import one_blas_thread
from ..results import AnalysisResult, Calibration, Firing
from . import growth
from .fit_data import decimation_factor, prepare
from .growth_posterior import GrowthPosterior
from .physical_fit import fit_physical, physical_prior
from .polynomial_fit import fit_polynomial
from .posterior import choose
from .forecast import Forecast, StartState, forecast

__all__ = ["MODELS", "Prediction", "PredictionSeries", "predict_firing", "predict_series", "replay_cutoffs", "check_request", "PRE_ONSET_LOOKBACK_S"]


MODELS = ("auto", "polynomial", "disk_edge", "circular")


#: Nominal data kept before the detected onset in the fit window. [s]
PRE_ONSET_LOOKBACK_S = 2.0


#: Site restriction in ``auto``: the analysis' site is used alone above this confidence.
SITE_CONFIDENCE = 0.9


@dataclass(frozen=True)
class Prediction:
    """One cut-off's prediction (and its evaluation, when the data go on)."""

    at_s: float
    to_s: float
    model_option: str
    kind: str  # nominal | polynomial | physical
    chosen: GrowthPosterior | None
    forecast: Forecast
    samples_at_to: np.ndarray
    onset_s: float | None
    fit_window_s: tuple[float, float] | None
    scores: dict[str, dict] = field(default_factory=dict)
    alternatives: dict[str, dict] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    evaluation: dict[str, Any] = field(default_factory=dict)
    analysis: AnalysisResult | None = None
    decimation: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def model_name(self) -> str:
        if self.kind == "physical":
            return self.chosen.model.site.geometry
        return self.kind


def _cut(firing: Firing, at: float) -> Firing:
    sel = firing.time <= at + 1e-12
    return replace(firing, time=firing.time[sel], pressure=firing.pressure[sel],
                   thrust=None if firing.thrust is None else firing.thrust[sel],
                   flags=None if firing.flags is None else firing.flags[sel])


def start_state(cut: Firing, motor: Motor, ignition: float, cal: Calibration, factor: int) -> StartState:
    """The state at the cut-off the forecast starts from: its time, pressure (the last block's
    mean), web and throat radius. Web and throat are :func:`srbfdp.model.trace.trace_state`
    integrated from the first sample at or after ``ignition`` (the web clipped at the web
    thickness)."""
    t, p = cut.time, cut.pressure
    f_a = float(cal.burn_rate_scale or 1.0)
    state = trace_state(t, p, motor, ignition=ignition, burn_rate_scale=f_a, origin="ignition")
    web = float(state.web[-1])
    rt = float(state.throat_radius[-1])
    return StartState(
        time=float(t[-1]), pressure=float(np.mean(p[-max(factor, 1):])), web=web, throat_radius=rt,
        burn_rate_scale=f_a, flow_scale=float(cal.flow_scale or 1.0),
        flow_scale_sigma=float(cal.flow_scale_sigma or 0.0), thrust_scale=float(cal.thrust_scale or 1.0),
        baseline=motor.baseline,
    )


def check_request(*, model: str, horizon: float | None, to: float | None) -> None:
    """The options of a prediction that need no data: a growth model of :data:`MODELS` and exactly
    one of ``horizon`` and ``to``. :func:`predict_firing` checks them first; a caller may check them
    before it reads anything."""
    if model not in MODELS:
        raise OptionError(f"unknown model {model!r}; use one of {', '.join(MODELS)}", field="growth model")
    if (to is None) == (horizon is None):
        raise OptionError("give exactly one of a horizon (a duration past the cut-off) or an end time",
                          field="forecast end")


def _candidates(motor: Motor, option: str, analysis: AnalysisResult, notes: list[str]):
    """(polynomial wanted, physical models) for a growth-model option of :data:`MODELS`."""
    if option == "polynomial":
        return True, []
    if option in ("disk_edge", "circular"):
        phys = growth.physical_models_for(motor, geometry=option)
        if not phys:
            raise OptionError(f"the design has no fault site of geometry {option}; its sites: "
                              + (", ".join(f"{s.name} ({s.geometry})" for s in motor.fault_sites) or "none"),
                              field="growth model")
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
    check_request(model=model, horizon=horizon, to=to)
    t_data = firing.time
    at = float(t_data[-1]) if at is None else float(at)
    if not (t_data[0] < at <= t_data[-1] + 1e-9):
        raise OptionError(f"{at:g} s is outside the data ({t_data[0]:.3g}-{t_data[-1]:.3g} s)", field="cut-off time")
    to = at + float(horizon) if to is None else float(to)
    if not to > at:
        raise OptionError(f"the horizon ({to:g} s) must lie after the cut-off ({at:g} s)",
                          field="forecast end" if horizon is None else "horizon")
    if samples < 10:
        raise OptionError(f"need at least 10 samples, got {samples}", field="samples")
    rng = np.random.default_rng(seed)
    cut = _cut(firing, at)
    if cut.time.size < 50:
        raise OptionError(f"only {cut.time.size} samples up to {at:g} s", field="cut-off time")
    try:
        an = analyze_firing(cut, motor, AnalyzeOptions(web_calibration=False))
    except SrbfdpError:
        raise
    except Exception as exc:  # the cut is too short for the analysis
        raise OptionError(f"the data up to {at:g} s cannot be analysed ({exc}); choose a later cut-off",
                          field="cut-off time") from None
    timings["analyze_cut_s"] = _time.perf_counter() - t0
    if at <= an.ignition_s:
        raise OptionError(f"{at:g} s is before the ignition ({an.ignition_s:.3f} s)", field="cut-off time")
    cal = an.calibration
    h, _ = uniform_step(cut.time)
    factor = decimation_factor(motor, h)
    start = start_state(cut, motor, an.ignition_s, cal, factor)
    notes: list[str] = []
    onset = an.breach.onset_s if an.breach.detected else None
    if onset is None:
        notes.append(f"no breach found in the data up to {at:g} s: predicting the nominal course (hole area 0)")
        params = np.zeros((samples, 0))
        t1 = _time.perf_counter()
        fc = forecast(motor, start, to, "nominal", None, params, rng=rng)
        timings["forecast_s"] = _time.perf_counter() - t1
        return Prediction(at_s=at, to_s=to, model_option=model, kind="nominal", chosen=None, forecast=fc,
                          samples_at_to=fc.hole_area_at_to, onset_s=None, fit_window_s=None, notes=tuple(notes),
                          analysis=an, decimation={"factor": factor, "step_s": factor * h}, timings=timings)
    t1 = _time.perf_counter()
    terms = pressure_terms(cut.time, cut.pressure, motor, ignition=an.ignition_s,
                           burn_rate_scale=float(cal.burn_rate_scale or 1.0),
                           flow_scale=float(cal.flow_scale or 1.0), baseline=motor.baseline)
    cal_end = (cal.window_s or (an.ignition_s, an.ignition_s))[1]
    w0 = max(float(cal_end), onset - PRE_ONSET_LOOKBACK_S)
    data = prepare(cut.time, cut.pressure, terms, w0, at, factor)
    if data.K < 12:
        raise OptionError(f"too little data between {w0:.3f} s and the cut-off at {at:g} s for the fit ({data.K} "
                          f"steps of {data.h * 1e3:.1f} ms); choose a later cut-off", field="cut-off time")
    want_poly, phys = _candidates(motor, model, an, notes)
    fits: list[GrowthPosterior] = []
    if want_poly:
        max_area = max((s.max_area for s in motor.fault_sites if np.isfinite(s.max_area)), default=3 * motor.nozzle.throat_area)
        poly = growth.PolynomialGrowth(t0=onset, t_scale=max(at - onset, data.h), throat_area0=motor.nozzle.throat_area,
                                       max_area=max_area)
        try:
            fits.append(fit_polynomial(data, poly))
        except (ConvergenceError, np.linalg.LinAlgError) as exc:
            notes.append(f"polynomial model not fitted: {exc}")
    sel = (cut.time > onset - 0.2) & (cut.time <= onset)
    p_onset = float(np.median(cut.pressure[sel])) if sel.any() else float(start.pressure)
    phys_fits = []
    for m in phys:
        prior = physical_prior(motor, m, (w0, at), p_onset)
        phys_fits.append((m, prior, fit_physical(data, m, prior)))
    # a second pass started from the sister models' maxima on the same site: the delay and breach
    # time are shared, and one law's optimum is a good start for the other's
    for i, (m, prior, fit) in enumerate(phys_fits):
        sisters = [g.map for (mm, _, g) in phys_fits if mm.site is m.site and mm is not m and g.map is not None]
        if sisters:
            probe = fit_physical(data, m, prior, extra_starts=sisters, use_grid=False, importance=0)
            if probe.log_likelihood + probe.log_prior > fit.log_likelihood + fit.log_prior + 1e-6:
                phys_fits[i] = (m, prior, fit_physical(data, m, prior, extra_starts=sisters + [fit.map]))
    fits.extend(f for (_, _, f) in phys_fits)
    if not fits:
        raise ConvergenceError("no growth model could be fitted")
    timings["fit_s"] = _time.perf_counter() - t1
    best, scores = choose(fits)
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
        alternatives=alternatives, notes=tuple(notes), analysis=an,
        decimation={"factor": factor, "step_s": data.h, "increments": data.K,
                    "why": "block means over about the pressure relaxation time tau0/(1-n)"},
        timings=timings,
    )


def replay_cutoffs(firing: Firing, full: AnalysisResult, step: float, to: float | None) -> list[float]:
    """Cut-offs every ``step`` from the full trace's onset (or ignition) + step to the horizon/end."""
    if not step > 0:
        raise OptionError("must be positive", field="replay step")
    base = full.breach.onset_s if full.breach.detected else full.ignition_s
    end = min(to if to is not None else firing.time[-1], firing.time[-1])
    cuts = list(np.arange(base + step, end - 1e-9, step))
    if not cuts:
        raise OptionError(f"no cut-off between {base:.3f} s + {step:g} s and {end:.3f} s", field="replay step")
    return [float(c) for c in cuts]


@dataclass(frozen=True)
class PredictionSeries:
    """Predictions at one or more cut-offs of one firing, each scored where the data go on."""

    predictions: tuple[Prediction, ...]
    motor: Motor
    firing: Firing
    full_analysis: AnalysisResult | None
    series_metrics: dict | None = None  # Saxena's metrics over the cut-offs, when every one was scored

    @property
    def primary(self) -> Prediction:
        return self.predictions[-1]


def predict_series(firing: Firing, motor: Motor, cuts, *, to: float | None = None, horizon: float | None = None,
                   model: str = "auto", samples: int = 1000, seed: int | None = 0, compare: bool = True,
                   full: AnalysisResult | None = None) -> PredictionSeries:
    """Predict from each cut-off (``None`` = the end of the data) and score each against ``full``,
    the analysis of the whole trace, where there is one. Pure library call."""
    from .evaluate import evaluate
    from . import scoring

    preds = []
    for c in cuts:
        p = predict_firing(firing, motor, c, to=to, horizon=horizon, model=model, samples=samples, seed=seed,
                           compare=compare)
        ev = evaluate(p, full, firing) if full is not None else {"available": False,
                                                                 "reason": "the data end at the cut-off"}
        preds.append(replace(p, evaluation=ev))
    metrics = None
    ok = [p for p in preds if p.evaluation.get("available") and p.evaluation.get("hole_area_truth_m2", 0) > 0]
    if len(preds) > 1 and len(ok) == len(preds):
        metrics = scoring.series_metrics(
            [p.at_s for p in preds], [p.samples_at_to for p in preds], [p.forecast.at_to()["p50"] for p in preds],
            [p.evaluation["hole_area_truth_m2"] for p in preds], preds[-1].to_s)
    return PredictionSeries(predictions=tuple(preds), motor=motor, firing=firing, full_analysis=full,
                            series_metrics=metrics)
