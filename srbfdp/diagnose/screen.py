"""Screening of the firings a calibration learns from: only nominal firings may set the nominal parameters.

``srbfdp calibrate`` fits c*, a_ref and the ablation speed so that the design reproduces the
firings it is given. A breached firing vents mass through the hole; fitted as nominal, the
lost pressure is read as a larger c* (1500 -> 2225 m/s on the shipped forward-breach sample),
and the calibrated design then explains the breach away in every later analysis. So each
firing is first analysed against the design (:func:`~srbfdp.diagnose.analysis.analyze_firing`,
the same analysis as ``srbfdp analyze``), and one that shows an anomaly the calibration would
absorb is refused, unless the caller allows it (``--allow-anomalous``), which then gives a loud
:class:`AnomalousFiringWarning`.

Refused: a detected breach, and the fault modes ``case_breach`` (alone or with a nozzle anomaly),
``undetermined`` (an anomaly that pressure alone cannot attribute: it may be a breach) and
``sensor_anomaly`` (a trace the sensor spoiled). Accepted: ``nominal``, and ``nozzle_anomaly`` and
``burn_area_anomaly``: the throat's erosion and the real grain's departure from its design curve
are what calibration and the baseline k(R) learn (real openMotor firings show both).
"""

from __future__ import annotations

import warnings
from pathlib import Path

from ..errors import FiringFileError
from ..motor import Motor
from ..results import Firing

__all__ = ["AnomalousFiringWarning", "REFUSED_MODES", "screen_calibration_firings", "firing_anomaly"]

#: fault modes that a nominal calibration must not learn from
REFUSED_MODES = ("case_breach", "undetermined", "sensor_anomaly")


class AnomalousFiringWarning(UserWarning):
    """A firing with an anomaly was used for a nominal calibration because the caller allowed it."""


def firing_anomaly(firing: Firing, motor: Motor) -> str | None:
    """What makes ``firing`` unfit for a nominal calibration against ``motor``, or None when it is fit."""
    from .analysis import analyze_firing

    res = analyze_firing(firing, motor)
    mode = res.fault_mode or ""
    if not (res.breach.detected or any(m in mode.split("+") for m in REFUSED_MODES)):
        return None
    det = res.breach.detector or {}
    onset = res.breach.onset_s
    if onset is None:
        onset = det.get("onset_s", det.get("alarm_s"))
    if onset is None:
        onset = det.get("overpressure_alarm_s")
    when = f" from {onset:.3g} s" if onset is not None else ""
    what = "a case breach" if (res.breach.detected or "case_breach" in mode) else f"an anomaly ({mode})"
    return f"shows {what}{when} (srbfdp analyze: fault mode {mode})"


def screen_calibration_firings(firings: list[Firing], motor: Motor, *, allow_anomalous: bool = False) -> list[str]:
    """Refuse (or, when allowed, warn about) firings that are not nominal; returns the warnings given.

    Raises
    ------
    FiringFileError
        The first firing that shows a breach or another anomaly, naming it and the onset.
    """
    given = []
    for f in firings:
        why = firing_anomaly(f, motor)
        if why is None:
            continue
        name = Path(f.source).name if f.source else "a firing"
        if not allow_anomalous:
            raise FiringFileError(
                f"{why}; a calibration on it would fold the anomaly into the nominal parameters (c*, a_ref) and "
                "hide it in every later analysis: calibrate on nominal firings only, or pass --allow-anomalous "
                "to use it anyway",
                source=f.source or None,
            )
        msg = (f"{name} {why}; calibrating on it anyway (--allow-anomalous): the calibrated design absorbs "
               "the anomaly and will not show it again")
        warnings.warn(AnomalousFiringWarning(msg), stacklevel=2)
        given.append(msg)
    return given
