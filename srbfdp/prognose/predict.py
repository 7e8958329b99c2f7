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

from ..diagnose.analysis import AnalyzeOptions, analyze_firing
from ..errors import ConvergenceError, OptionError, SrbfdpError
from ..inference.pressure_sde import pressure_terms
from ..model.trace import trace_state
from ..numerics.sampling import uniform_step
from ..motor import Motor
from ..numerics.threads import one_blas_thread
from ..results import AnalysisResult, Calibration, Firing
from . import growth
from .fit_data import decimation_factor, prepare
from .growth_posterior import GrowthPosterior
from .physical_fit import LogPosterior, fit_physical, maximize_physical, physical_prior
from .polynomial_fit import fit_polynomial
from .posterior import choose
from .forecast import Forecast, Group, StartState, forecast, forecast_mixture
from .model_error import holdout_error, predictive_weights
from .reading import DEFAULT_MIN_FRACTION, breach_probability, reading_at_cutoff
from . import scoring
from .evaluate import evaluate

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
    weights: dict[str, float] = field(default_factory=dict)  # the model average's weights (sum 1)
    model_error: dict[str, dict] = field(default_factory=dict)  # each law's out-of-sample model error
    reading: dict | None = None  # the hole area the data up to the cut-off read (.reading)
    breach_probability: float | None = None  # that a breach has begun by the cut-off (1 when detected)
    fit_onset_s: float | None = None  # the onset the fit window and the polynomial start from [s]
    maxima: dict[str, np.ndarray] = field(default_factory=dict)  # each physical law's posterior maximum

    @property
    def burnout(self) -> dict[str, float] | None:
        """The predicted burnout (quantiles over the samples that burn out by the forecast's end)."""
        bo = self.forecast.burnout_s[np.isfinite(self.forecast.burnout_s)]
        if not bo.size:
            return None
        q = np.quantile(bo, (0.05, 0.5, 0.95))
        return {"p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2]), "fraction_of_samples": float(bo.size / self.forecast.n_samples)}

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


def _resampled(cut: Firing, h: float) -> Firing:
    """The cut interpolated linearly onto a uniform grid of step h from its first sample."""
    n = int(np.floor((cut.time[-1] - cut.time[0]) / h + 1e-9)) + 1
    t = cut.time[0] + h * np.arange(n)
    return replace(cut, time=t, pressure=np.interp(t, cut.time, cut.pressure),
                   thrust=None if cut.thrust is None else np.interp(t, cut.time, cut.thrust), flags=None)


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


#: Importance samples per round of the physical fits (three rounds; :func:`.physical_fit.importance_correct`).
IMPORTANCE_SAMPLES = 1000

#: Time step of the forward pass [s]: hole area, pressure and burnout move by < 0.1 % against
#: 5 ms steps (the hole grows and the web burns over seconds), at half the cost of 10 ms.
FORECAST_DT = 0.02

#: Starts of the physical fits' optimiser from their coarse grid (the sister laws' maxima are tried too).
N_STARTS = 2

#: Smallest weight a growth model needs to enter the model average. [-]
MIN_WEIGHT = 1e-3

#: Below the detection threshold, the smallest probability of a begun breach for which the growth
#: models are fitted and mixed in (under it the nominal course alone; its 95 % quantile is 0 anyway).
MIN_BRANCH = 0.01

#: Samples of a model's own forecast for its ``alternatives`` entry when the average gives it fewer.
ALTERNATIVE_SAMPLES = 100


def _allocate(weights: np.ndarray, n: int) -> np.ndarray:
    """Samples per model, proportional to the weights (largest remainders), summing to n."""
    w = np.asarray(weights, dtype=float) / np.sum(weights)
    k = np.floor(w * n).astype(int)
    rest = n - int(k.sum())
    if rest > 0:
        k[np.argsort(-(w * n - k))[:rest]] += 1
    return k


def _burned_out_in_data(cut: Firing, an: AnalysisResult, at: float, factor: int) -> bool:
    """Whether the data up to the cut-off already show the burnout: the analysis' burnout lies
    before the cut-off and the pressure there has fallen below half the burn's median."""
    if not an.burnout_s < at - 0.1:
        return False
    burn = (cut.time >= an.ignition_s) & (cut.time <= an.burnout_s)
    if not burn.any():
        return False
    return float(np.mean(cut.pressure[-max(factor, 1):])) < 0.5 * float(np.median(cut.pressure[burn]))


def _onset_guess(an: AnalysisResult, at: float) -> float:
    """Below the detection threshold: where the reconstruction last rose above zero for good
    before the cut-off (at most 3 s back, at least 0.3 s), else 1 s before it. [s]"""
    rec = an.reconstruction
    act = np.asarray(rec.active, bool)
    t = np.asarray(rec.time)[act]
    h = np.asarray(rec.hole_area)[act]
    sel = t >= at - 3.0
    if sel.sum() < 5:
        return at - 1.0
    t, h = t[sel], h[sel]
    if h[-1] <= 0.0:  # nothing read at the cut-off (the analysis reads no hole below its threshold)
        return at - 1.0
    neg = np.flatnonzero(h <= 0.0)
    guess = float(t[neg[-1]]) if neg.size else float(t[0])
    return min(guess, at - 0.3)


def _fit_models(cut, motor, an, model, onset, at, data, notes, warm=None):
    """The growth-model posteriors on the fit window (polynomial and physical laws of the option).

    ``warm`` maps a law's label to its posterior maximum at an earlier cut-off of the same firing:
    that law's optimiser then starts there instead of from its coarse grid (the posterior moves
    little between neighbouring cut-offs)."""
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
    p_onset = float(np.median(cut.pressure[sel])) if sel.any() else float(np.median(cut.pressure[-50:]))
    w0 = data.start
    phys_fits = []
    warm = warm or {}
    post = {}  # each law's log posterior on the window, with its optimiser runs remembered
    for m in phys:
        prior = physical_prior(motor, m, (w0, at), p_onset)
        post[m.label] = f = LogPosterior(m, data, prior)
        if m.label in warm:
            fit = fit_physical(data, m, prior, importance=IMPORTANCE_SAMPLES, use_grid=False, f=f,
                               extra_starts=[np.clip(warm[m.label], [w0] + [-np.inf] * (warm[m.label].size - 1),
                                                     [at] + [np.inf] * (warm[m.label].size - 1))])
        else:
            fit = fit_physical(data, m, prior, importance=IMPORTANCE_SAMPLES, n_starts=N_STARTS, f=f)
        phys_fits.append((m, prior, fit))
    # a second pass started from the sister models' maxima on the same site: the delay and breach
    # time are shared, and one law's optimum is a good start for the other's
    for i, (m, prior, fit) in enumerate(phys_fits):
        sisters = [g.map for (mm, _, g) in phys_fits if mm.site is m.site and mm is not m and g.map is not None]
        if sisters:
            # only the probe's maximum is compared: no Hessian or importance sampling for it
            _, lp_probe, _ = maximize_physical(data, m, prior, extra_starts=sisters, use_grid=False, f=post[m.label])
            if lp_probe > fit.log_likelihood + fit.log_prior + 1e-6:
                # the refit repeats the first fit's grid and optimiser runs: post remembers them
                phys_fits[i] = (m, prior, fit_physical(data, m, prior, extra_starts=sisters + [fit.map],
                                                       importance=IMPORTANCE_SAMPLES, n_starts=N_STARTS,
                                                       use_grid=m.label not in warm, f=post[m.label]))
    fits.extend(f for (_, _, f) in phys_fits)
    if not fits:
        raise ConvergenceError("no growth model could be fitted")
    return fits, p_onset


@one_blas_thread
def predict_firing(firing: Firing, motor: Motor, at: float | None = None, *, to: float | None = None,
                   horizon: float | None = None, model: str = "auto", samples: int = 1000, seed: int | None = 0,
                   compare: bool = True, warm: dict | None = None,
                   cut_analysis: AnalysisResult | None = None) -> Prediction:
    """Predict from the data up to ``at`` to ``to`` (or ``at + horizon``). Pure library call.
    ``warm``: the :attr:`Prediction.maxima` of an earlier cut-off of the same firing (starts of
    the physical fits). ``cut_analysis``: the analysis of exactly these data up to ``at`` (the
    :attr:`Prediction.analysis` of a cut-off that kept the same samples), not repeated.

    The forecast is the average of the growth models weighted by their posterior probabilities
    (:func:`.posterior.choose`), each with its out-of-sample model-error term
    (:mod:`.model_error`); it burns the design's remaining web on from the state at the cut-off
    and stops at the predicted burnout. Below the detection threshold it mixes the nominal
    course with the growth models, weighted by the probability that a breach has begun.
    """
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
        an = cut_analysis if cut_analysis is not None else analyze_firing(cut, motor, AnalyzeOptions(web_calibration=False))
    except SrbfdpError:
        raise
    except Exception as exc:  # the cut is too short for the analysis
        raise OptionError(f"the data up to {at:g} s cannot be analysed ({exc}); choose a later cut-off",
                          field="cut-off time") from None
    timings["analyze_cut_s"] = _time.perf_counter() - t0
    if at <= an.ignition_s:
        raise OptionError(f"{at:g} s is before the ignition ({an.ignition_s:.3f} s)", field="cut-off time")
    cal = an.calibration
    notes: list[str] = []
    h, uniform = uniform_step(cut.time)
    if not uniform:  # gaps or jitter: the fits' increments (Eq. 12) need one step
        cut = _resampled(cut, h)
        notes.append(f"the data up to the cut-off are not uniformly sampled: the fits use them interpolated "
                     f"linearly onto the median step {h:.6g} s")
    factor = decimation_factor(motor, h)
    start = start_state(cut, motor, an.ignition_s, cal, factor)
    ended = _burned_out_in_data(cut, an, at, factor)
    if ended:  # the burn is over in the data: nothing burns on
        start = replace(start, web=motor.grain.web_thickness)
        notes.append(f"the data reach the burnout ({an.burnout_s:.3f} s) before the cut-off at {at:g} s: "
                     "nothing to forecast past it; the values given are those at the cut-off")
    reading = reading_at_cutoff(an)
    if reading is not None and reading.model_sigma > start.flow_scale_sigma:
        # the reconstruction's systematic one-sigma (calibration and design shape) at the cut-off:
        # how uncertain the split of s_et between the nominal throat and the hole is there
        start = replace(start, flow_scale_sigma=reading.model_sigma)
    b = an.breach
    detected = bool(b.detected)
    onset = b.onset_s if detected else None
    p_breach = 1.0 if detected else getattr(b, "probability", None)
    if not detected and (reading is not None or p_breach is not None):
        if reading is None and p_breach is None:
            p_breach = 0.0
        if p_breach is None:
            # an analysis without a breach probability: the reading's own, where it reaches the
            # detector's smallest breach of interest (below it the analysis reports no breach by rule)
            a_min = float((b.detector or {}).get("min_breach_fraction_of_throat") or DEFAULT_MIN_FRACTION)
            if reading.hole_area >= a_min * motor.nozzle.throat_area:
                p_breach = breach_probability(reading, motor.nozzle.throat_area, a_min)
                p_source = "from the reading (srbfdp.prognose.reading)"
            else:
                p_breach = 0.0
                p_source = f"the reading is below the detector's smallest breach, {a_min:.0%} of the throat"
        else:
            p_source = "the analysis' breach probability"
        p_breach = float(np.clip(p_breach, 0.0, 1.0))
        rtxt = (f"; the hole reads {reading.hole_area * 1e6:.2f} +- {reading.sigma * 1e6:.2f} mm^2 there"
                if reading is not None else "")
        notes.append(f"no breach detected in the data up to {at:g} s{rtxt}: probability {p_breach:.3f} that a "
                     f"breach has begun ({p_source})")
    common = dict(at_s=at, to_s=to, model_option=model, analysis=an, timings=timings,
                  reading=reading.as_dict() if reading is not None else None, breach_probability=p_breach)
    if onset is None and (p_breach is None or p_breach < MIN_BRANCH):
        notes.append(f"no breach found in the data up to {at:g} s: predicting the nominal course (hole area 0)")
        t1 = _time.perf_counter()
        fc = forecast(motor, start, to, "nominal", None, np.zeros((samples, 0)), rng=rng, dt=FORECAST_DT)
        timings["forecast_s"] = _time.perf_counter() - t1
        _burnout_notes(fc, to, notes)
        return Prediction(kind="nominal", chosen=None, forecast=fc, samples_at_to=fc.hole_area_at_to, onset_s=None,
                          fit_window_s=None, notes=tuple(notes), decimation={"factor": factor, "step_s": factor * h},
                          weights={"nominal": 1.0}, **common)
    fit_onset = onset if onset is not None else _onset_guess(an, at)
    if onset is None:
        notes.append(f"the growth models are fitted as if a breach had begun by {fit_onset:.3f} s and weighted by "
                     "that probability against the nominal course")
    t1 = _time.perf_counter()
    terms = pressure_terms(cut.time, cut.pressure, motor, ignition=an.ignition_s,
                           burn_rate_scale=float(cal.burn_rate_scale or 1.0),
                           flow_scale=float(cal.flow_scale or 1.0), baseline=motor.baseline)
    cal_end = (cal.window_s or (an.ignition_s, an.ignition_s))[1]
    w0 = max(float(cal_end), fit_onset - PRE_ONSET_LOOKBACK_S)
    data = prepare(cut.time, cut.pressure, terms, w0, at, factor)
    if data.K < 12:
        raise OptionError(f"too little data between {w0:.3f} s and the cut-off at {at:g} s for the fit ({data.K} "
                          f"steps of {data.h * 1e3:.1f} ms); choose a later cut-off", field="cut-off time")
    fits, p_onset = _fit_models(cut, motor, an, model, fit_onset, at, data, notes, warm=warm)
    timings["fit_s"] = _time.perf_counter() - t1
    best, scores = choose(fits)
    for f in fits:
        notes.extend(f"{f.label}: {n}" for n in f.notes)
    # the model-error term of every law that enters the average, out of sample
    t2 = _time.perf_counter()
    use = list(fits)  # every law is scored out of sample: the evidence alone does not weight the average
    prepared: dict = {}  # the truncated windows, the same for every law
    errors = {f.label: holdout_error(f, data, cut.time, cut.pressure, motor, fit_onset, at, p_onset,
                                     motor.nozzle.throat_area, prepared) for f in use}
    rates = [e.rate for e in errors.values() if e.rate is not None]
    for f in use:
        e = errors[f.label]
        if e.rate is None:
            notes.append(f"{f.label}: model error not calibrated ({e.note})"
                         + ("; the largest of the other laws' is used" if rates else "; its band is a noise band"))
    timings["model_error_s"] = _time.perf_counter() - t2
    site = motor.site(b.site) if (b.site is not None and detected) else None
    pw = predictive_weights(errors)
    if pw is None:
        notes.append("the model average is weighted by the evidence (posterior model probabilities): not every "
                     "law could be scored out of sample")
        pw = {f.label: float(scores[f.label]["probability"]) for f in use}
    total = sum(pw.values())
    weights = {k: v / total * (p_breach if onset is None else 1.0) for k, v in pw.items() if v / total >= MIN_WEIGHT}
    use = [f for f in use if f.label in weights]
    norm = sum(weights.values()) / (p_breach if onset is None else 1.0)
    weights = {k: v / norm for k, v in weights.items()}
    best = max(use, key=lambda f: weights[f.label])  # the heaviest law names the prediction
    if onset is None:
        weights["nominal"] = 1.0 - float(p_breach)
    labels = list(weights)
    counts = dict(zip(labels, _allocate(np.array([weights[k] for k in labels]), samples)))
    t3 = _time.perf_counter()
    groups, low = [], []
    fit_of = {f.label: f for f in use}

    def group_for(label, n, rate=None, fit=None):
        if label == "nominal":
            return Group(kind="nominal", model=None, params=np.zeros((n, 0)), label="nominal", weight=weights[label])
        f = fit if fit is not None else fit_of[label]
        c = rate if rate is not None else (errors[label].rate if label in errors and errors[label].rate is not None
                                           else (max(rates) if rates else 0.0))
        return Group(kind=f.kind, model=f.model, params=f.sample(n, rng), label=label,
                     site=site if f.kind == "polynomial" else None, discrepancy=c * rng.standard_normal(n),
                     weight=weights.get(label, 0.0))

    for label in labels:
        n = int(counts[label])
        if n > 0:
            groups.append(group_for(label, n))
        if compare and n < ALTERNATIVE_SAMPLES and label != "nominal":
            low.append(label)
    if compare:  # the models too weak for the average (or with few samples in it), forecast on their own
        for f in fits:
            if f.label in low or (f.label not in weights and f is not best):
                g = group_for(f.label, ALTERNATIVE_SAMPLES, fit=f,
                              rate=errors[f.label].rate if f.label in errors else None)
                groups.append(replace(g, in_mixture=False))
                low.append(f.label)
    fc = forecast_mixture(motor, start, to, groups, data_t=data.t, data_p=data.p, rng=rng, dt=FORECAST_DT)
    timings["forecast_s"] = _time.perf_counter() - t3
    alternatives = {}
    if compare:
        for label in labels:
            if label != "nominal" and label != best.label:
                alternatives[label] = fc.at_to(label) if label not in low else fc.extra[label]
        for label, q in (fc.extra or {}).items():
            alternatives.setdefault(label, q)
    timings["alternatives_s"] = _time.perf_counter() - t3 - timings["forecast_s"]
    ranked = sorted(((w_, k) for k, w_ in weights.items() if k != "nominal"), reverse=True)
    if len(ranked) > 1 and ranked[1][0] > 0.1:
        notes.append(f"the data do not tell {ranked[0][1]} from {ranked[1][1]} (weights {ranked[0][0]:.2f} and "
                     f"{ranked[1][0]:.2f}): the forecast averages them")
    _burnout_notes(fc, to, notes)
    return Prediction(
        kind=best.kind, chosen=best, forecast=fc, samples_at_to=fc.hole_area_at_to, onset_s=onset,
        fit_window_s=(data.start, data.end), scores=scores, alternatives=alternatives, notes=tuple(notes),
        decimation={"factor": factor, "step_s": data.h, "increments": data.K,
                    "why": "block means over about the pressure relaxation time tau0/(1-n)"},
        weights=weights, model_error={k: e.as_dict() for k, e in errors.items()}, fit_onset_s=fit_onset,
        maxima={f.label: f.map for f in fits if f.kind == "physical" and f.map is not None}, **common,
    )


def _burnout_notes(fc: Forecast, to: float, notes: list[str]) -> None:
    """Say where the forecast stops: at the predicted burnout when the horizon lies beyond it."""
    finite = fc.burnout_s[np.isfinite(fc.burnout_s)]
    if fc.stopped_at_burnout and finite.size:
        notes.append(f"the horizon {to:g} s lies past the predicted burnout ({np.median(finite):.3f} s, p05-p95 "
                     f"{np.quantile(finite, 0.05):.3f}-{np.quantile(finite, 0.95):.3f} s): the forecast stops at "
                     f"{fc.time[-1]:.3f} s and the values 'at the horizon' are those at burnout")
    elif finite.size and finite.size < fc.n_samples:
        notes.append(f"{finite.size / fc.n_samples:.0%} of the samples burn out before the horizon {to:g} s "
                     "(their hole is held at its burnout value)")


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


#: Cut-off analyses sent to the side process ahead of the one the fits need next.
IN_FLIGHT = 2


def predict_series(firing: Firing, motor: Motor, cuts, *, to: float | None = None, horizon: float | None = None,
                   model: str = "auto", samples: int = 1000, seed: int | None = 0, compare: bool = True,
                   full: AnalysisResult | None = None, progress=None,
                   analyse_elsewhere=None) -> PredictionSeries:
    """Predict from each cut-off (``None`` = the end of the data) and score each against ``full``,
    the analysis of the whole trace, where there is one. Pure library call; ``progress(i, n)``,
    when given, is called after each cut-off (a progress bar's advance).

    Each cut-off analyses the data up to it again (``analyze_firing`` on the cut): that keeps every
    prediction causal, as the on-board algorithm would have had it (about a third of a cut-off's
    time); cut-offs that keep the same samples share one analysis. What is carried from one
    cut-off to the next is each law's posterior maximum, the start of its optimiser (``warm``).

    ``analyse_elsewhere(cut, motor, options)``, optional, starts ``analyze_firing`` of a cut-off's
    data somewhere else (a second process) and returns a callable waiting for the result (None
    if it failed: then it is analysed here). Those analyses do not depend on the fits: every
    cut-off but the first (analysed here meanwhile) is sent there in order, :data:`IN_FLIGHT` at
    a time (each request holds a copy of the data up to its cut-off). An analysis takes about half
    the time of a cut-off's fits and forecast, so the fits here never wait. Measured on a 12 s
    firing at 1 kHz with 8 cut-offs (``benchmarks/bench_predict.py``, one process and two
    alternated): 1.43x faster than one process (rounds 1.35-1.60), where sending every other
    cut-off there was 1.22x (1.16-1.29)."""
    preds = []
    cuts = list(cuts)
    ahead: dict[int, Any] = {}

    at = [float(firing.time[-1]) if c is None else float(c) for c in cuts]  # each cut-off's time [s]
    unsent = 1 if analyse_elsewhere is not None else len(cuts)  # the next cut-off to send there
    analysed: dict[int, AnalysisResult] = {}  # by the number of samples a cut-off keeps: the same data, one analysis
    for i, c in enumerate(cuts):
        kept = int(np.searchsorted(firing.time, at[i] + 1e-12, side="right"))
        given = ahead.pop(i)() if i in ahead else None  # waited for in the order sent
        while unsent <= min(i + IN_FLIGHT, len(cuts) - 1):  # cut-offs i+1 .. i+IN_FLIGHT in flight meanwhile
            cut = _cut(firing, at[unsent])
            if cut.time.size >= 50:
                ahead[unsent] = analyse_elsewhere(cut, motor, AnalyzeOptions(web_calibration=False))
            unsent += 1
        p = predict_firing(firing, motor, c, to=to, horizon=horizon, model=model, samples=samples, seed=seed,
                           compare=compare, warm=preds[-1].maxima if preds else None,
                           cut_analysis=analysed.get(kept, given))
        if p.analysis is not None:
            analysed[kept] = p.analysis
        ev = evaluate(p, full, firing) if full is not None else {"available": False,
                                                                 "reason": "the data end at the cut-off"}
        preds.append(replace(p, evaluation=ev))
        if progress is not None:
            progress(i + 1, len(cuts))
    metrics = None
    ok = [p for p in preds if p.evaluation.get("available") and p.evaluation.get("hole_area_truth_m2", 0) > 0]
    if len(preds) > 1 and len(ok) == len(preds):
        metrics = scoring.series_metrics(
            [p.at_s for p in preds], [p.samples_at_to for p in preds], [p.forecast.at_to()["p50"] for p in preds],
            [p.evaluation["hole_area_truth_m2"] for p in preds], preds[-1].to_s)
    return PredictionSeries(predictions=tuple(preds), motor=motor, firing=firing, full_analysis=full,
                            series_metrics=metrics)
