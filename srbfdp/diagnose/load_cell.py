"""What the load cell tells the analysis: the nozzle throat under each jet hypothesis, its steps and
its growth against the ablation law, and the fault modes they name (docs/model.md, *When thrust is
measured*, *Throat steps*, *Throat growth*).

The analysis (:mod:`.analysis`) calls these in order: :func:`throats_by_direction` once,
:func:`steps_of` before the hole is read (a step goes into the throat it is read against),
:func:`step_mode` and :func:`growth_mode` after the breach decision.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..motor import Motor
from . import calibration as cal
from . import throat_growth, throat_steps
from .faultmode import FaultModeResult

#: the jet directions a hole's thrust can take, with the sign of its axial part on the load cell
DIRECTIONS = {"radial": 0.0, "forward": -1.0, "aft": 1.0}


def throats_by_direction(t, p, F, motor: Motor, rec, calib, baseline) -> dict[str, np.ndarray]:
    """s_t,F / k_F [m2] per jet direction: the load cell's throat relative to its nominal course,
    k_F the calibration's thrust scale, or the sister firings' k_F(R) along the web."""
    k_f = calib.thrust_scale or 1.0
    if baseline is not None and baseline.thrust_correction is not None:
        # relative to the sister's nominal course of the load cell's throat, along the web; the
        # ablation law's throat times k_F(R) is the nominal throat the load cell shows
        k_f = np.interp(rec.web, baseline.web, baseline.thrust_correction)
    return {d: cal.thrust_throat(t, p, F, motor, rec.effective_throat_area, axial_sign=s) / k_f
            for d, s in DIRECTIONS.items()}


def steps_of(t, by_direction: dict[str, np.ndarray], motor: Motor, rec, block: float) -> tuple:
    """Steps of the load cell's throat relative to the ablation law, seen under the jet direction of
    every fault site and radial (:func:`.throat_steps.find_throat_steps`)."""
    directions = dict.fromkeys(["radial", *(s.jet_direction for s in motor.fault_sites)])
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = {d: by_direction[d] / rec.nozzle_throat_area - 1.0 for d in directions}
    return throat_steps.find_throat_steps(t, ratios, rec.active, block)


def stepped_throats(t, rec, steps, block: float) -> tuple[np.ndarray, np.ndarray]:
    """(the throat the hole is read against, the physical throat) [m2] with the steps: the first
    takes each step as the mass balance sees it, times the local s_et/s_t before it
    (:func:`.throat_steps.stepped_throat`)."""
    law = rec.nozzle_throat_area
    gains = [_flow_ratio_before(t, rec, s.time_s - s.width_s, 3 * block) for s in steps]
    return throat_steps.stepped_throat(t, law, steps, gains), throat_steps.stepped_throat(t, law, steps)


def _flow_ratio_before(t, rec, t_end: float, span: float) -> float:
    """Median s_et/s_t over the ``span`` seconds of the burn before ``t_end`` [-] (1 with none)."""
    sel = rec.active & (t < t_end) & (t >= t_end - span)
    return float(np.median(rec.effective_throat_area[sel] / rec.nozzle_throat_area[sel])) if sel.any() else 1.0


def steps_note(steps) -> str:
    return ("the load cell shows the nozzle throat stepping (" + ", ".join(
        f"{s.fraction:+.1%} +- {s.sigma:.1%} at {s.time_s:.3g} s" for s in steps) + "): the hole is read against "
        "the ablation law's throat with these steps, their sizes' uncertainty in the baseline")


def step_mode(steps, fm: FaultModeResult, detected: bool) -> FaultModeResult:
    """With steps found: ``case_breach+nozzle_anomaly`` when a breach is still found against the
    stepped throat, else ``nozzle_anomaly``; modes other than nominal, case_breach and
    burn_area_anomaly are kept. The load cell names the nozzle; a deficit left after the steps is
    read as their sizes' error."""
    if not steps or fm.mode not in ("nominal", "case_breach", "burn_area_anomaly"):
        return fm
    said = ", ".join(f"{s.fraction:+.1%} of its area at {s.time_s:.3g} s" for s in steps)
    if detected:
        return replace(fm, mode="case_breach+nozzle_anomaly",
                       reason=f"{fm.reason}; and the load cell shows the nozzle throat stepping ({said}), which "
                              "the hole is read against")
    return FaultModeResult("nozzle_anomaly", f"the load cell shows the nozzle throat stepping ({said}) under every "
                           "jet hypothesis of the design's sites: the nozzle throat changed at once, not a hole",
                           chi2=fm.chi2)


def growth_of(t, by_direction: dict[str, np.ndarray], rec):
    """The load cell's throat growth against the ablation law's (:func:`.throat_growth.throat_growth`)."""
    return throat_growth.throat_growth(t, by_direction["radial"], rec.nozzle_throat_area, rec.active)


def growth_mode(growth, motor: Motor, fm: FaultModeResult) -> FaultModeResult:
    """The fault mode of a load-cell throat that departs from the ablation law: a nozzle anomaly, or
    undetermined when a fault site's jet would move the load cell the same way; ``fm`` unchanged
    unless it is nominal or a burning-area anomaly and the growth is anomalous."""
    if growth is None or not growth.anomalous or fm.mode not in ("nominal", "burn_area_anomaly"):
        return fm
    said = (f"the load cell's throat grew {growth.departure:+.1%} of its area beyond the ablation law's own "
            f"{growth.law_growth:+.1%} between {growth.span_s[0]:.3g} and {growth.span_s[1]:.3g} s, more than the "
            f"{growth.tolerance:.1%} the law's speed (within {throat_growth.ABLATION_TOLERANCE:.0%}) and the "
            "transducers' drifts allow")
    jet = "forward" if growth.departure < 0 else "aft"
    sites = [s.name for s in motor.fault_sites if s.jet_direction == jet]
    if sites:
        what = "takes thrust off" if jet == "forward" else "adds thrust to"
        return FaultModeResult(
            "undetermined", f"{said}: the nozzle throat {'closing' if jet == 'forward' else 'eroding faster'}, or a "
                            f"hole at {', '.join(sites)} whose {jet} jet {what} the load cell while the pressure shows "
                            "no breach; check the motor", chi2=fm.chi2)
    how = "faster than" if growth.departure > 0 else "slower than (a deposit?)"
    return FaultModeResult("nozzle_anomaly", f"{said}: the nozzle throat changed {how} its design says, not a hole",
                           chi2=fm.chi2)
