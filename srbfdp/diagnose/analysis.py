"""The analysis of one firing: calibration, Algorithm C, onset, fault mode, thrust decomposition.

A pure library call on arrays and a :class:`~srbfdp.motor.Motor`; it reads and writes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import FiringFileError, OptionError
from ..model.trace import trace_state
from ..motor import FaultSite, Motor
from ..numerics.hampel import hampel_spikes
from ..numerics.sampling import decimate, savgol_smooth, uniform_step
from ..results import AnalysisResult, BaselineInfo, Breach, Calibration, Firing, ThrustDecomposition
from ..units import MPA
from . import calibration as cal
from . import evidence, faultmode, load_cell, onset, throat_steps
from . import reconstruct as rc
from .plausibility import check_plausibility
from ..numerics.threads import one_blas_thread


#: How Algorithm C reads the pressure trace (docs/model.md, Algorithm C).
METHODS = ("dynamic", "quasi-steady")


def check_method(method: str) -> str:
    """``method`` when it is one of :data:`METHODS`, else an :class:`OptionError` on the analysis method."""
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r}; use dynamic or quasi-steady", field="analysis method")
    return method


@dataclass(frozen=True)
class AnalyzeOptions:
    method: str = "dynamic"  # dynamic | quasi-steady
    calibrate_until: float | None = None  # [s]
    kappa: float | None = None
    delta: float = onset.DEFAULT_DELTA
    threshold: float = onset.DEFAULT_THRESHOLD
    web_calibration: bool = True


#: Analysis rate floor [Hz]; the analysis also keeps at least 20 samples per chamber time constant.
MIN_ANALYSIS_RATE = 2000.0


def decimate_firing(firing: Firing, motor: Motor) -> tuple[Firing, str | None]:
    """Block means of a fast-sampled firing down to the analysis rate.

    Algorithm C resolves the chamber (time constant tau0 [s], milliseconds) and the hole growth
    (seconds); samples much faster than tau0/20 add only noise, which block averaging reduces by
    sqrt(q). The analysis rate is max(2 kHz, 20/tau0); a slower record is left as it is.

    The block means are :func:`srbfdp.numerics.sampling.decimate`. The factor is chosen from the
    chamber time for resolution (20 samples per tau0), not for the inference's midpoint bias
    (``track``) or posterior honesty (the growth fits), and it is the record's rate over the
    analysis rate in floor division of the rates, q = rate // target: a record at exactly q
    times the analysis rate keeps q (the same bound written as a block time over the step,
    :func:`~srbfdp.numerics.sampling.block_length`, differs by one for some such records, by
    the rounding of the two times). A block is flagged if any of its samples is.
    """
    from ..model.ldpm import chamber_time_constant

    t = firing.time
    if t.size < 2:
        return firing, None
    rate = (t.size - 1) / (t[-1] - t[0])
    target = max(MIN_ANALYSIS_RATE, 20.0 / chamber_time_constant(motor))
    q = int(rate // target)
    if q < 2:
        return firing, None
    m = t.size // q
    tb, pb = decimate(t, firing.pressure, q, min_blocks=0)
    fb = None if firing.thrust is None else decimate(t, firing.thrust, q, min_blocks=0)[1]
    flags = None if firing.flags is None else firing.flags[: m * q].reshape(m, q).any(axis=1)
    out = replace(firing, time=tb, pressure=pb, thrust=fb, flags=flags)
    return out, f"analysed at {rate / q:.0f} Hz: block means of {q} samples of the {rate:.0f} Hz record"


def bridge_spikes(firing: Firing) -> tuple[Firing, list[str]]:
    """The firing the analysis reads: the isolated spikes the reader found and left as measured
    (without ``--despike``) bridged linearly from their neighbours, and a note per channel.

    A DAQ glitch is one sample off by tens of percent; the reconstruction differentiates the
    pressure (dp/dt) and the breach evidence weighs block means, so one such sample reads as a
    step of the flow: in the validation campaign every nominal firing reported as a breach had
    spikes (3 of 31 with spikes, 0 of 78 without). Only the channels whose health record counts
    spikes are filtered again (the Hampel filter of :mod:`srbfdp.numerics.hampel`, the reader's
    own); spikes already replaced are no longer outliers and leave the firing as it is. The
    firing itself is returned when nothing is bridged."""
    channels = firing.quality.channels if firing.quality is not None else ()
    changed, notes = {}, []
    for role in (c.role for c in channels if c.spikes > 0):
        x = getattr(firing, role, None)
        if x is None or x.size < 3:
            continue
        spikes = hampel_spikes(x, median=False)[0]
        n = int(np.count_nonzero(spikes))
        if n == 0:
            continue
        good = ~spikes
        y = x.copy()
        y[spikes] = np.interp(firing.time[spikes], firing.time[good], x[good])
        changed[role] = y
        notes.append(f"{role}: the analysis reads the {n} isolated spike(s) left in the trace as bridged from their "
                     "neighbours (a one-sample glitch is not a change of the flow); the measured values stay in the "
                     "record")
    return (replace(firing, **changed) if changed else firing), notes


def check_ignition(firing: Firing, motor: Motor) -> None:
    """A firing must show a burn: the pressure must rise clearly above ambient."""
    p = firing.pressure
    pa = motor.ambient_pressure
    p_max = float(np.nanmax(p))
    if p_max < max(2.0 * pa, pa + 2.0e5):
        from .plausibility import check_ignition_hint

        raise FiringFileError(
            f"no ignition found: the peak pressure is {p_max / MPA:.3f} MPa absolute, close to ambient "
            f"({pa / MPA:.3f} MPa); check the pressure column and its unit (gauge readings need --pressure-gauge)"
            f"{check_ignition_hint(firing, motor, p_max)}",
            source=firing.source, field=firing.columns.get("pressure"),
        )


@one_blas_thread
def analyze_firing(
    firing: Firing, motor: Motor, options: AnalyzeOptions = AnalyzeOptions(), *, nominal: list[Firing] | None = None,
) -> AnalysisResult:
    """Analyse a firing against its design (docs/cli.md, 'analyze').

    Parameters
    ----------
    firing : Firing
        The measured traces, SI.
    motor : Motor
        The nominal design.
    options : AnalyzeOptions
        Method and detector settings.
    nominal : list of Firing, optional
        Nominal firings of the same motor to calibrate on (``--calibrate-on``); else the
        firing's own start is taken as nominal up to ``calibrate_until``.
    """
    check_method(options.method)
    check_ignition(firing, motor)
    plausibility_notes = check_plausibility(firing, motor)  # units, clock and gaps against the design
    bridged, spike_notes = bridge_spikes(firing)
    measured, note = decimate_firing(firing, motor)  # the result keeps the traces as measured
    firing = measured if bridged is firing else decimate_firing(bridged, motor)[0]
    t, p, F = firing.time, firing.pressure, firing.thrust
    window = rc.find_burn_window(t, p, motor.ambient_pressure)
    if options.calibrate_until is not None and not (window.ignition < options.calibrate_until <= t[-1]):
        raise OptionError(
            f"{options.calibrate_until:g} s is outside the burn ({window.ignition:.3g}-{window.burnout:.3g} s)",
            field="calibration end",
        )
    notes: list[str] = list(firing.notes) + plausibility_notes + spike_notes + ([note] if note else [])
    calib = _calibration(firing, motor, window, options, nominal)
    notes.extend(calib.notes)
    baseline = _baseline(motor, nominal, options, notes)
    h, _ = uniform_step(t)
    burn_time = window.burnout - window.ignition
    block = max(rc.hole_smoothing_window(h, burn_time), 3 * h)
    s_t0 = motor.nozzle.throat_area

    def reconstruct_and_detect(calib, throat=None, templates=None):
        web_ref = _calibration_web(t, p, motor, window, calib)
        level_sigma = cal.web_scale_sigma(t, window) if baseline is not None else calib.flow_scale_sigma
        rec = rc.reconstruct(
            t, p, motor, window, method=options.method, kappa=options.kappa, burn_rate_scale=calib.burn_rate_scale,
            flow_scale=calib.flow_scale, flow_scale_sigma=level_sigma, web_ref=web_ref, baseline=baseline,
            throat=throat,
        )
        # what the model cannot resolve: the calibration's own spread and the design curve's shape error
        cal_sigma = np.abs(rec.effective_throat_area) * rec.model_sigma
        det = onset.detect_onset(t, rec.hole_area, rec.active, s_t0, block_s=block, calibration_sigma=cal_sigma,
                                 delta=options.delta, threshold=options.threshold)
        ev, ev_neg = _evidence_both(t, rec, motor, block, level_sigma, learned=baseline is not None,
                                    templates=templates)
        return web_ref, level_sigma, rec, cal_sigma, det, ev, ev_neg

    web_ref, level_sigma, rec, cal_sigma, det, ev, ev_neg = reconstruct_and_detect(calib)
    early = [e for e in ((ev[1].onset_s if _found(ev) else None), (det.onset_s if det.detected else None))
             if e is not None and calib.window_s is not None and e < calib.window_s[1]]
    if early and not nominal and baseline is None and options.calibrate_until is None:
        # the hole opened inside the default nominal window and biased the flow scale: calibrate
        # again on the firing up to two blocks before the onset, and read the hole again
        until = max(min(early) - 2 * block, window.settled + 5 * block)
        calib = cal.calibrate(t, p, motor, window, thrust=F, until=until, method=options.method,
                              source=f"self until {until:.3g} s (before the onset)", use_web=options.web_calibration)
        notes.append(f"the breach opened inside the default calibration window: calibrated again on the firing up to "
                     f"{until:.3g} s")
        web_ref, level_sigma, rec, cal_sigma, det, ev, ev_neg = reconstruct_and_detect(calib)
    # the load cell's throat per jet direction (s_et, which it reads through, does not depend on
    # the throat the hole is read against)
    by_dir = None if F is None else load_cell.throats_by_direction(t, p, F, motor, rec, calib, baseline)
    steps = () if by_dir is None else load_cell.steps_of(t, by_dir, motor, rec, block)
    if steps:
        # the load cell shows the throat stepping: read the hole against the ablation law with the steps
        read_against, physical = load_cell.stepped_throats(t, rec, steps, block)
        web_ref, level_sigma, rec, cal_sigma, det, ev, ev_neg = reconstruct_and_detect(
            calib, throat=read_against, templates=throat_steps.step_columns(t, steps))
        rec = replace(rec, nozzle_throat_area=physical)
        notes.append(load_cell.steps_note(steps))
    if baseline is not None:
        past = rec.active & ((rec.web > baseline.web[-1]) | (rec.web < baseline.web[0]))
        if past.any():
            notes.append(
                f"the burn runs past the baseline's web ({baseline.web[0] * 1e3:.2f}-{baseline.web[-1] * 1e3:.2f} mm) "
                f"for {past.mean():.0%} of its samples: there the correction is held at its edge and the design's "
                "shape uncertainty applies")
        calib = replace(calib, baseline=BaselineInfo(
            sources=tuple(baseline.sources), web_m=(float(baseline.web[0]), float(baseline.web[-1])),
            correction_range=(float(np.min(baseline.correction)), float(np.max(baseline.correction))),
            spread_max=float(np.max(baseline.spread))))
    # an overpressure (s_et below s_t) is an anomaly too: run the detector on the mirror image
    det_neg = onset.detect_onset(t, -rec.hole_area, rec.active, s_t0, block_s=block, calibration_sigma=cal_sigma,
                                 delta=options.delta, threshold=options.threshold)
    # the decision is the breach evidence (a change point against a smooth unknown baseline, for an
    # excess and, ev_neg, a deficit); the CUSUM stays as the alarm a sequential monitor would have raised
    # a throat or burning-area change that is smooth enough for the baseline to take may still be
    # seen by the CUSUM; it raises an anomaly for the fault mode (which needs the load cell to name
    # a nozzle anomaly), never a breach by itself
    anomaly = _found(ev) or _found(ev_neg) or det.detected or det_neg.detected
    if _found(ev) and _found(ev_neg):
        sign = 1.0 if ev[1].log_bayes_factor >= ev_neg[1].log_bayes_factor else -1.0
    else:
        sign = 1.0 if _found(ev) else -1.0 if _found(ev_neg) else 1.0 if det.detected else -1.0 if det_neg.detected else 1.0
    if _found(ev):
        ev = (ev[0], _onset_estimate(ev[1], det))
    breach_found = _breach(ev, det)
    both = _both_ways(ev, ev_neg)
    on = (ev[1].onset_s if _found(ev) else ev_neg[1].onset_s if _found(ev_neg)
          else det.onset_s if det.detected else det_neg.onset_s)

    fm = faultmode.classify(
        t, rec.effective_throat_area, rec.nozzle_throat_area, by_dir, anomaly=anomaly, onset_s=on, active=rec.active,
        block_s=block, sites=motor.fault_sites, throat_area0=s_t0, excess_sign=sign,
        exponent=motor.propellant.burn_rate.exponent(p), pressure_channel=firing.columns.get("pressure"),
    )
    if fm.mode == "burn_area_anomaly" and not _found(ev_neg):
        # more gas than f(R), but only as smoothly as the design's burning-area uncertainty allows
        p_o = ev_neg[1].probability if ev_neg is not None else 0.0
        fm = faultmode.FaultModeResult(
            "nominal", f"the flow exceeds the design curve only as smoothly as the design's burning-area uncertainty "
                       f"allows (probability of a change point {p_o:.2g})", chi2=fm.chi2)
    if fm.mode in ("case_breach", "undetermined") and not breach_found:
        # the CUSUM alarmed on an excess the smooth baseline explains: no breach, and no other mode
        p_b = ev[1].probability if ev is not None else 0.0
        fm = faultmode.FaultModeResult(
            "nominal", f"the effective throat departs from the nominal throat only as smoothly as the design's "
                       f"burning-area uncertainty allows (probability of a breach {p_b:.2g})", chi2=fm.chi2)
    site = _site(motor, fm.site)
    detected = breach_found and fm.mode in ("case_breach", "undetermined")
    if fm.mode == "nozzle_anomaly" and by_dir is not None:
        # the throat changed: read the hole against the throat the load cell sees
        rec = rc.reconstruct(
            t, p, motor, window, method=options.method, kappa=options.kappa, burn_rate_scale=calib.burn_rate_scale,
            flow_scale=calib.flow_scale, flow_scale_sigma=level_sigma, web_ref=web_ref, baseline=baseline,
            throat=savgol_smooth(t, by_dir["radial"], block),
        )
        # the load cell's throat has its own shape error (C_F model, load-cell calibration)
        # a breach beside the nozzle anomaly needs the evidence both against the ablation law's throat
        # and against the load cell's
        first = breach_found
        det2 = onset.detect_onset(t, rec.hole_area, rec.active, s_t0, block_s=block, calibration_sigma=cal_sigma,
                                  delta=options.delta, threshold=options.threshold)
        ev2 = _evidence(t, rec, motor, block, level_sigma, 1.0, extra_shape=evidence.SHAPE_FLOOR, learned=baseline is not None)
        if ev2 is not None:
            ev = ev2
        detected = first and _breach(ev, det2)
        notes.append("nozzle anomaly: the hole area is read against the thrust-derived throat")
    if fm.mode == "undetermined" and len(motor.fault_sites) > 1:
        notes.append("several fault sites and no thrust: the breached site cannot be told")
    if ev is not None:
        # the hole read against the baseline the evidence learned: conditioned on the blocks surely
        # before the breach (below the onset interval) when there is one, on all blocks otherwise
        tb, xb, wb, kw = ev[0]
        kw = dict(kw, noise_sigma=ev[1].noise_sigma, shape_scale=ev[1].shape_scale, length_scale=ev[1].length_scale)
        rec0 = rec
        clean_until = ev[1].onset_interval_s[0] if detected and ev[1].onset_interval_s else None
        reading = evidence.read_hole(t, rec0, motor, tb, xb, wb, kw, clean_until)
        rec = replace(rec0, hole_area=reading.hole_area, hole_area_lo=reading.lo, hole_area_hi=reading.hi)
    if detected and both:
        closes = _hole_closes(ev[1], ev[0])
        if closes:
            detected = False
            notes.append(f"the flow departs from the design curve decisively both up and down ({both}) and the excess "
                         f"falls back ({closes}): a hole does not close, so it is not read as a breach")
            fm = faultmode.FaultModeResult("nominal", "the excess over the nominal throat rises and falls back: not a hole "
                                           "(a hole does not close)", chi2=fm.chi2)
            reading = evidence.read_hole(t, rec0, motor, tb, xb, wb, kw, None)
            rec = replace(rec0, hole_area=reading.hole_area, hole_area_lo=reading.lo, hole_area_hi=reading.hi)
    if detected:
        after = rec.active & (t >= ev[1].onset_s)
        # a breach is refused as too small only when the data exclude one of interest: the reading
        # and the hole given a breach (its mean and 95 % quantile, the baseline marginalised) all
        # stay below delta. A late breach's reading extrapolates the baseline past the onset,
        # which can absorb most of the hole
        later = ev[1].block_time >= ev[1].onset_s
        given = ev[1].hole_given_breach[later]
        if ev[1].hole_bound is not None:
            given = np.maximum(given, ev[1].hole_bound[later])
        largest = max(np.max(rec.hole_area[after], initial=-np.inf), np.max(given, initial=-np.inf) * s_t0)
        if not (after.any() and largest > options.delta * s_t0):
            # a change point, but the hole it reads stays below the smallest breach of interest
            detected = False
            notes.append(f"a change of the flow at {ev[1].onset_s:.3g} s reads as a hole below {options.delta:.0%} of the "
                         "throat (the smallest breach of interest), even at the 95 % bound of the hole given a breach: "
                         "not reported as a breach")
            fm = faultmode.FaultModeResult("nominal", "no breach of interest: the change point reads as a hole below "
                                           f"{options.delta:.0%} of the throat", chi2=fm.chi2)
            reading = evidence.read_hole(t, rec0, motor, tb, xb, wb, kw, None)
            rec = replace(rec0, hole_area=reading.hole_area, hole_area_lo=reading.lo, hole_area_hi=reading.hi)
    if detected and fm.mode == "nozzle_anomaly":
        # both faults: the load cell's throat departs from the ablation law, and the hole read
        # against that throat still holds the evidence of a breach
        fm = replace(fm, mode="case_breach+nozzle_anomaly",
                     reason=f"{fm.reason}; and a case breach beside it: the hole read against the throat the load "
                            f"cell shows holds the evidence of a breach (probability {ev[1].probability:.3g})")
    fm = load_cell.step_mode(steps, fm, detected)
    growth = None
    if by_dir is not None and not steps and not detected and _dead_channel(firing, "thrust") is None:
        # no breach and no step: does the load cell's throat grow as the ablation law says?
        growth = load_cell.growth_of(t, by_dir, rec)
        fm = load_cell.growth_mode(growth, motor, fm)
    if ev is not None and ev[1].hole_bound is not None:
        # the band holds the hole whichever reading is right: no breach found, it reaches the largest
        # hole the data cannot exclude (the 95 % quantile of the hole given a breach), so a hole the
        # baseline could take stays inside it; a breach found, it also spans the hole's 5-95 %
        # given a breach with the baseline marginalised (the reading takes one baseline, the one
        # conditioned before the onset, which a throat or grain change after it can bias)
        e1 = ev[1]
        top = np.maximum(rec.hole_area_hi, np.interp(t, e1.block_time, e1.hole_bound) * s_t0)
        bottom = (np.minimum(rec.hole_area_lo, np.interp(t, e1.block_time, e1.hole_bound_lo) * s_t0)
                  if detected else rec.hole_area_lo)
        rec = replace(rec, hole_area_read_hi=rec.hole_area_hi, hole_area_read_lo=rec.hole_area_lo,
                      hole_area_hi=np.where(rec.active, top, rec.hole_area_hi),
                      hole_area_lo=np.where(rec.active, bottom, rec.hole_area_lo))
    hole = np.where(rec.active | (t > t[rec.active][-1] if rec.active.any() else False), rec.hole_area, 0.0)
    if rec.active.any():  # nothing is read before the chamber settled
        before = t < t[rec.active][0]
        rec = replace(rec, hole_area_lo=np.where(before, 0.0, rec.hole_area_lo),
                      hole_area_hi=np.where(before, 0.0, rec.hole_area_hi))
    if not detected:
        site_for_thrust = None
    else:
        site_for_thrust = site
    k_thrust = calib.thrust_scale or 1.0
    if baseline is not None and baseline.thrust_correction is not None:
        k_thrust = np.interp(rec.web, baseline.web, baseline.thrust_correction)
    thrust = _thrust(motor, t, p, rec, F, site_for_thrust, k_thrust, detected)
    i_max = int(np.argmax(np.where(rec.active, hole, -np.inf))) if rec.active.any() else 0
    breach = Breach(
        detected=bool(detected),
        onset_s=(ev[1].onset_s if detected else None),
        probability=(ev[1].probability if ev is not None else None),
        onset_interval_s=(tuple(ev[1].onset_interval_s) if detected and ev[1].onset_interval_s else None),
        detection_limit=(ev[1].detection_limit if ev is not None else {}),
        hole_not_excluded=(float(max(ev[1].hole_bound[-1], 0.0))
                           if not detected and ev is not None and ev[1].hole_bound is not None else None),
        max_hole_area_m2=float(max(hole[i_max], 0.0)) if rec.active.any() else 0.0,
        time_of_max_s=float(t[i_max]) if detected else None,
        site=(site.name if (detected and site is not None) else None),
        site_confidence=(fm.site_confidence if detected else None),
        site_scores=fm.site_scores if detected else {},
        detector={**det.as_dict(), "overpressure_alarm_s": det_neg.alarm_s, "fault_mode_chi2": fm.chi2,
                  "evidence": ev[1].as_dict() if ev is not None else None,
                  "overpressure_probability": ev_neg[1].probability if ev_neg is not None else None},
    )
    sel = (t >= window.ignition) & (t <= window.action_end)
    dead = _dead_channel(firing, "thrust")
    if F is not None:
        impulse = float(np.trapezoid(F[sel], t[sel]))
    elif dead is not None:  # a load cell that measured nothing: the model's impulse would read as the firing's
        impulse = None
        notes.append(f"no total impulse: the thrust channel {dead!r} is dead (not measured)")
    else:
        impulse = float(np.trapezoid(thrust.axial_model[sel], t[sel]))
        notes.append("total impulse from the thrust model (no thrust measured)")
    if not (window.settled > window.ignition or window.ignition > t[0]):
        notes.append("the record starts during the burn: the web burned before it is not known")
    return AnalysisResult(
        firing=measured, motor_name=motor.name, motor_source=motor.source, method=options.method,
        # outside the burn window the table states s_et = s_t + s_h with the reported (held) hole
        reconstruction=replace(rec, hole_area=hole, effective_throat_area=np.where(
            rec.active, rec.effective_throat_area, rec.nozzle_throat_area + hole)),
        thrust=thrust, breach=breach, fault_mode=fm.mode, fault_mode_reason=fm.reason,
        ignition_s=window.ignition, burnout_s=window.burnout, total_impulse_Ns=impulse,
        calibration=calib, notes=tuple(notes), throat_steps=tuple(steps), throat_growth=growth,
        inputs={"method": options.method, "calibrate_until_s": options.calibrate_until,
                "detector_delta": options.delta, "detector_threshold": options.threshold,
                "calibrate_on": [n.source for n in nominal] if nominal else []},
    )


def _evidence_both(t, rec, motor: Motor, block: float, level_sigma: float, learned: bool = False, templates=None):
    """(_evidence for the excess, for the deficit) from one pass (:func:`.evidence.breach_evidence` with
    both signs: the baseline covariance does not depend on the sign, so the deficit's inputs are the
    excess's with the data negated); (None, None) with too few blocks."""
    tb, xb, wb, kw = plus = evidence.block_inputs(t, rec, motor, block, level_sigma, 1.0, 0.0, learned, templates)
    pair = evidence.breach_evidence(tb, xb, wb, signs=(1.0, -1.0), **kw)
    if pair is None:
        return None, None
    return (plus, pair[0]), ((tb, -xb, wb, kw), pair[1])


def _evidence(t, rec, motor: Motor, block: float, level_sigma: float, sign: float, extra_shape: float = 0.0,
              learned: bool = False):
    """((tb, xb, wb, kwargs), Evidence) of :mod:`.evidence` for ``sign`` * the hole, or None (too few blocks)."""
    inputs = evidence.block_inputs(t, rec, motor, block, level_sigma, sign, extra_shape, learned)
    tb, xb, wb, kw = inputs
    ev = evidence.breach_evidence(tb, xb, wb, **kw)
    return None if ev is None else (inputs, ev)


def _onset_estimate(ev: evidence.Evidence, det) -> evidence.Evidence:
    """The onset point estimate: the CUSUM's change point (Page 1954, refined by its regression) when it
    lies inside the evidence's 5-95 % interval, else the evidence's posterior median.

    The posterior median of a hole that grows smoothly from a small size is pulled early (an early
    onset with slow growth fits nearly as well); the CUSUM dates the change where the excess took
    off, which the interval vouches for.
    """
    iv = ev.onset_interval_s
    if det.detected and det.onset_s is not None and iv is not None and iv[0] <= det.onset_s <= iv[1]:
        return replace(ev, onset_s=float(det.onset_s))
    return ev


def _hole_closes(ev, ev_inputs) -> str | None:
    """Why the excess after the onset is not a hole that stays open, or None (a hole's area does not
    shrink): the hole the evidence fits (E[h | x, H1], its growth family's shape, not the baseline's
    extrapolation) falls after its largest value below half of it, or the data themselves (block
    means x_b) fall after their largest value below their level just before the onset by more than
    three block noises (what opened has closed)."""
    xb = ev_inputs[1]
    after = ev.block_time >= ev.onset_s
    h = ev.hole_given_breach[after]
    if h.size < 3 or not np.any(~after):
        return None
    i = int(np.argmax(h))
    low = float(np.min(h[i:]))
    if h[i] > 0 and low < 0.5 * h[i]:
        return f"the fitted hole reaches {h[i]:.3g} of the throat, then {low:.3g}"
    x = xb[after]
    before = float(xb[~after][-1])
    j = int(np.argmax(x))
    x_low = float(np.min(x[j:]))
    if x_low < before - 3.0 * ev.noise_sigma:
        return (f"the excess over the throat rises to {x[j]:.3g} and falls to {x_low:.3g}, below its "
                f"{before:.3g} before the onset")
    return None


def _breach(ev, det) -> bool:
    """The breach decision: the CUSUM alarm confirmed by the evidence (P >= DECISION), or decisive evidence
    (P >= DECISIVE) where the CUSUM's growing web-end allowance kept it silent (a late breach)."""
    if ev is None or ev[1].onset_s is None:
        return False
    p_b = ev[1].probability
    return (det.detected and p_b >= evidence.DECISION) or p_b >= evidence.DECISIVE


def _both_ways(ev, ev_neg) -> str | None:
    """When the excess over the nominal throat changes decisively both up and down (both evidences at
    P >= DECISIVE), where and how sure; else None. A hole only opens; a grain or a sensor departing
    from the design can rise and fall back (the analysis then asks whether the hole read closes)."""
    if not (_found(ev) and _found(ev_neg)):
        return None
    up, down = ev[1], ev_neg[1]
    if min(up.probability, down.probability) < evidence.DECISIVE:
        return None
    return (f"{up.onset_s:.3g} s up, {down.onset_s:.3g} s down (probabilities {up.probability:.3g}, "
            f"{down.probability:.3g})")


def _found(ev) -> bool:
    """Whether the evidence declares the change point (posterior probability at least the decision)."""
    return ev is not None and ev[1].probability >= evidence.DECISION and ev[1].onset_s is not None


def _dead_channel(firing: Firing, role: str) -> str | None:
    """The column of ``role`` when the reader's channel health (``firing.quality``) found it dead."""
    q = firing.quality
    ch = q.channel(role) if q is not None else None
    return ch.column if ch is not None and ch.status == "dead" else None


def _baseline(motor: Motor, nominal, options, notes: list[str]):
    """The learned correction k(R): from the sisters given now, else the design's ``baseline:``."""
    from .baseline import learn_baseline

    if nominal:
        sources = [getattr(n, "source", "") for n in nominal]
        base = learn_baseline(nominal, motor, method=options.method, sources=sources)
        notes.append(f"baseline k(R) learned from {len(nominal)} sister firing(s) over web "
                     f"{base.web[0] * 1e3:.2f}-{base.web[-1] * 1e3:.2f} mm")
        return base
    if motor.baseline is not None:
        notes.append(f"baseline k(R) from the design (sources: {', '.join(motor.baseline.sources) or 'not given'})")
        return motor.baseline
    return None


def _calibration_web(t, p, motor: Motor, window, calib) -> float:
    """Web [m] at the middle of the calibration window (mid-web for a sister's whole burn).

    :func:`srbfdp.model.trace.trace_state` up to that time, integrated from the first sample
    at or after ignition and clipped at the web thickness (as the forecast's start state).
    """
    if calib.window_s is None:
        return 0.5 * motor.grain.web_thickness
    t_mid = 0.5 * (calib.window_s[0] + calib.window_s[1])
    sel = (t >= window.ignition) & (t <= t_mid)
    if sel.sum() < 2:
        return 0.0
    upto = t <= t_mid
    state = trace_state(t[upto], p[upto], motor, ignition=window.ignition, burn_rate_scale=calib.burn_rate_scale,
                        origin="ignition")
    return float(state.web[-1])


def _site(motor: Motor, name: str | None) -> FaultSite | None:
    if name is None:
        return motor.fault_sites[0] if len(motor.fault_sites) == 1 else None
    for s in motor.fault_sites:
        if s.name == name:
            return s
    return None


def _calibration(firing, motor, window, options, nominal):
    if nominal:
        cals = []
        for nf in nominal:
            check_ignition(nf, motor)
            check_plausibility(nf, motor)  # a nominal firing in the wrong unit must not set the scale
            w = rc.find_burn_window(nf.time, nf.pressure, motor.ambient_pressure)
            cals.append(cal.calibrate(nf.time, nf.pressure, motor, w, thrust=nf.thrust, method=options.method,
                                      whole_burn=True, source=f"nominal firing {nf.source}",
                                      use_web=options.web_calibration))
        k = float(np.mean([c.flow_scale for c in cals]))
        spread = float(np.std([c.flow_scale for c in cals]) / k) if len(cals) > 1 else 0.0
        sig = float(np.hypot(np.mean([c.flow_scale_sigma or 0.0 for c in cals]), spread))
        kf = [c.thrust_scale for c in cals if c.thrust_scale is not None]
        # the burn-rate scale of this firing's own web still applies (same motor, another day)
        f_a, note = cal.web_burn_rate_scale(firing.time, firing.pressure, motor, window) if options.web_calibration else (1.0, None)
        return Calibration(
            burn_rate_scale=f_a, flow_scale=k, flow_scale_sigma=sig,
            thrust_scale=float(np.mean(kf)) if kf and firing.thrust is not None else None,
            source="; ".join(c.source for c in cals), window_s=None,
            notes=tuple(n for c in cals for n in c.notes) + ((note,) if note else ()),
            per_firing=tuple(cals),
        )
    return cal.calibrate(
        firing.time, firing.pressure, motor, window, thrust=firing.thrust, until=options.calibrate_until,
        method=options.method, source="self" if options.calibrate_until is None else f"self until {options.calibrate_until:g} s",
        use_web=options.web_calibration,
    )


def _thrust(motor, t, p, rec, F, site, k_f, detected) -> ThrustDecomposition:
    from ..model.ldpm import thrust_components

    s_h = np.maximum(rec.hole_area, 0.0) if detected else np.zeros_like(rec.hole_area)
    f_noz, f_hole, _ = thrust_components(motor, p, rec.nozzle_throat_area, s_h, site)
    f_noz = f_noz * k_f  # the nominal eta*s_t the load cell showed (scalar, or along the web)
    sign = site.axial_sign if site is not None else 0.0
    return ThrustDecomposition(time=t, nozzle=f_noz, hole=f_hole, axial_model=f_noz + sign * f_hole,
                               measured=F, site=site.name if site is not None else None)
