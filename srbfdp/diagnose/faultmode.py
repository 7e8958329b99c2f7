"""Fault mode from pressure and thrust together (paper Sec. 8; docs/model.md, Algorithm C note).

Three throat areas are compared after the calibration (each divided by its nominal ratio):

- s_et, the effective throat of the mass balance (pressure and the design curve);
- s_t,law, the throat of the ablation law;
- s_t,F, the throat read from the load cell, F/(eta C_F p), under a hypothesis on where a hole
  jet points (forward jets take their axial thrust off the load cell).

Each mode says which difference must vanish after the anomaly's onset:

| mode | s_et - s_t,F | s_t,F - s_t,law |
|---|---|---|
| case_breach (site X) | > 0 (the hole) | 0 under X's jet direction |
| nozzle_anomaly | 0 | != 0 (erosion > 0, blocking < 0) |
| burn_area_anomaly | < 0 (more gas than f(R)) | 0 |

The mode with the smallest chi-square of its "must vanish" residual (block means over the
post-onset burn, in units of their noise) wins; site probabilities come from the chi-squares
of the breach hypotheses (exp(-chi2/2), normalised, equal priors). Without thrust only s_et and
s_t,law exist, and an excess of s_et can be a hole, an eroding throat or a burn-area deficit
alike: the mode is then ``undetermined`` and the reason says so.

``sensor_anomaly`` (given the local burn-rate exponent ``n``): the pressure transducer, not the
motor. A gain error ``g(t)`` of the measured pressure ``p_m = g p`` leaves the thrust as it was but
moves both throats read through ``p_m``: the mass balance (docs/model.md, quasi-steady
``s_et = rho_p S_b r(p) c* / p`` with ``r = a p^n``) gives ``s_et ∝ g^(n-1)``, the load cell's
``s_t,F = F/(eta C_F p_m) ∝ 1/g``. Eliminating ``g`` leaves what must vanish:
``s_et - s_t,law^n s_t,F^(1-n)``. As ``n -> 0`` this is the nozzle residual (the two cannot be told
apart), so the sensor wins only when its chi-square is below ``SENSOR_MARGIN`` times every motor
mode's: it never takes a verdict the motor modes explain as well.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..motor import FaultSite
from ..numerics.sampling import block_means, robust_sigma

#: the sensor hypothesis must fit this much better (chi-square ratio) than every motor mode [-]
SENSOR_MARGIN = 0.25


@dataclass(frozen=True)
class FaultModeResult:
    mode: str
    reason: str
    site: str | None = None
    site_confidence: float | None = None
    site_scores: dict[str, float] = field(default_factory=dict)
    chi2: dict[str, float] = field(default_factory=dict)


def _chi2(t, r, mask, block_s, sigma):
    _, rb = block_means(t, r, mask, block_s)
    if rb.size == 0:
        return float("inf")
    return float(np.mean((rb / sigma) ** 2))


def classify(
    t, s_et, s_t_law, s_t_thrust_by_dir: dict[str, np.ndarray] | None, *, anomaly: bool, onset_s: float | None,
    active, block_s: float, sites: tuple[FaultSite, ...], throat_area0: float,
    excess_sign: float,
    exponent=None, pressure_channel: str | None = None,
) -> FaultModeResult:
    """Decide the fault mode; see the module docstring.

    Parameters
    ----------
    s_t_thrust_by_dir : dict
        Thrust-derived throat [m2] per jet direction ('radial', 'forward', 'aft'), or None when
        thrust was not measured.
    anomaly : bool
        Whether the onset detector (on |s_et - s_t,law|) raised an alarm.
    excess_sign : float
        Sign of the post-onset mean of s_et - s_t,law (+1 hole-like, -1 overpressure).
    exponent : float or ndarray, optional
        Local burn-rate exponent n at each sample [-]; enables ``sensor_anomaly``.
    pressure_channel : str, optional
        The pressure column's name, for the sensor verdict.
    """
    if not anomaly:
        return FaultModeResult("nominal", "the effective throat follows the nominal throat within its band")
    if s_t_thrust_by_dir is None:
        return FaultModeResult(
            "undetermined",
            "pressure alone cannot tell a case breach from an eroding or blocked nozzle or a burning-area "
            "anomaly (all act through S_b/s_et); a load-cell trace would separate them",
        )
    t = np.asarray(t, dtype=float)
    post = np.asarray(active, dtype=bool) & (t >= (onset_s if onset_s is not None else t[0]))
    pre = np.asarray(active, dtype=bool) & (t < (onset_s if onset_s is not None else t[0]))
    ref = pre if pre.sum() > 20 else np.asarray(active, dtype=bool)

    def noise(r):
        _, rb = block_means(t, r, ref, block_s)
        s = robust_sigma(np.diff(rb)) / np.sqrt(2.0) if rb.size > 3 else 0.0
        return max(s, 2e-3 * throat_area0)

    chi2: dict[str, float] = {}
    radial = s_t_thrust_by_dir["radial"]
    r_noz = s_et - radial
    chi2["nozzle_anomaly"] = _chi2(t, r_noz, post, block_s, noise(r_noz))
    r_ba = radial - s_t_law
    chi2["burn_area_anomaly"] = _chi2(t, r_ba, post, block_s, noise(r_ba)) if excess_sign < 0 else float("inf")
    site_chi2: dict[str, float] = {}
    for site in sites or (FaultSite(name="unknown", geometry="circular", jet_direction="radial"),):
        st = s_t_thrust_by_dir.get(site.jet_direction, radial)
        r = st - s_t_law
        site_chi2[site.name] = _chi2(t, r, post, block_s, noise(r)) if excess_sign > 0 else float("inf")
    best_site = min(site_chi2, key=site_chi2.get)
    chi2["case_breach"] = site_chi2[best_site]
    mode = min(chi2, key=chi2.get)
    if exponent is not None:
        n = np.clip(np.asarray(exponent, dtype=float), 0.0, 0.99)
        with np.errstate(invalid="ignore", divide="ignore"):
            r_sen = s_et - np.abs(s_t_law) ** n * np.abs(radial) ** (1.0 - n)
        c_sen = _chi2(t, np.nan_to_num(r_sen), post, block_s, noise(np.nan_to_num(r_sen)))
        if c_sen < SENSOR_MARGIN * min(chi2.values()):
            chi2["sensor_anomaly"] = c_sen
            name = f"{pressure_channel!r} " if pressure_channel else ""
            reason = (
                f"the pressure channel {name}drifts: its gain change explains s_et and the thrust-derived throat "
                f"together while the thrust goes on as before (chi2 {c_sen:.2g} against {min(chi2[k] for k in chi2 if k != 'sensor_anomaly'):.2g} "
                "for the best motor mode); not a breach: check the transducer"
            )
            return FaultModeResult("sensor_anomaly", reason, None, None, {}, chi2)
        chi2["sensor_anomaly"] = c_sen
        mode = min((k for k in chi2 if k != "sensor_anomaly"), key=chi2.get)
    finite = {k: v for k, v in site_chi2.items() if np.isfinite(v)}
    scores: dict[str, float] = {}
    if finite:
        c0 = min(finite.values())
        w = {k: np.exp(-0.5 * (v - c0) * max(post.sum() * (t[1] - t[0]) / block_s, 1.0)) for k, v in finite.items()}
        tot = sum(w.values())
        scores = {k: float(v / tot) for k, v in w.items()}
    if mode == "case_breach":
        reason = (
            f"mass leaves through a hole: s_et exceeds the thrust-derived throat while that throat follows the "
            f"ablation law (chi2 {chi2['case_breach']:.2g} against {chi2['nozzle_anomaly']:.2g} for a nozzle anomaly)"
        )
        return FaultModeResult(mode, reason, best_site, scores.get(best_site), scores, chi2)
    if mode == "nozzle_anomaly":
        reason = (
            "the thrust-derived throat departs from the ablation law and carries the whole change of s_et: the "
            f"nozzle throat itself changed (chi2 {chi2['nozzle_anomaly']:.2g} against {chi2['case_breach']:.2g} for a breach)"
        )
        return FaultModeResult(mode, reason, None, None, scores, chi2)
    reason = "more gas is generated than the design curve f(R) gives while the throat follows the ablation law"
    return FaultModeResult(mode, reason, None, None, scores, chi2)
