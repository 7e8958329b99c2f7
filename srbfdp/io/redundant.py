"""Redundant channels of a firing: several pressure transducers (``P1``, ``P2``, head and aft end) or
load cells read together, each through the same unit detection and health checks as a single
channel (:mod:`.quality`), cross-checked against the others and fused for the analysis
(:mod:`srbfdp.numerics.fusion`).

What fails is left out and named: a channel the health checks find dead or clipped, and one whose
deviation from the others grows over the burn (a drift). A constant ratio is kept (the scaling
before the fusion divides it out): up to ``RATIO_TOLERANCE`` it is physics (a head-end transducer
reads the axial pressure drop of the port above an aft-end one) and no finding; beyond it, a
finding (an offset) that names the channel. A pair cannot say by itself which of the two moved: a
witness decides, the gain trend of each against the other quantity (``F/p``, which a drifting
pressure transducer moves and a healthy one does not, docs/model.md, Thrust) or else its rest level
between ignition and burnout (a zero that moved); with neither, both are kept and the disagreement
is the finding.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..numerics.fusion import DRIFT_K, RATIO_TOLERANCE, attribute_pair, cross_check, fuse, median_rows
from ..numerics.sampling import robust_peak
from .quality import (DRIFT_TOLERANCE, DRIFT_WINDOW_FRACTION, ChannelQuality, gain_trend, assess_channel,
                      burn_window, idle_after)


@dataclass(frozen=True)
class RedundantChannel:
    """One member of a redundant set: its health, its cross-check, its part in the fusion."""

    column: str
    health: ChannelQuality  # the single-channel checks (dead, clipped, held, zero offset ...)
    finding: str  # ok | offset | drift | disagree | dead | clipped
    used: bool  # in the fused channel
    weight: float = 0.0  # inverse-variance weight in the fusion [-]
    scale: float | None = None  # ratio to the median of the channels used, divided out [-]
    offset: float | None = None  # constant relative deviation from the reference [-]
    drift: float | None = None  # relative deviation's growth over the burn [-]
    drift_sigma: float | None = None
    drift_noise_sigmas: float | None = None  # the drift in the channel's own noise sigmas [-]
    noise: float | None = None  # high-frequency noise over the burn [Pa or N]

    def as_dict(self) -> dict:
        d = asdict(self)
        d["health"] = self.health.as_dict()
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in d.items()}


@dataclass(frozen=True)
class RedundantSet:
    """A role read from several channels (``firing.quality.redundant``)."""

    role: str  # pressure | thrust
    channels: tuple[RedundantChannel, ...]
    reference: str  # median | other (a pair) | none (one channel left)
    witness: str | None = None  # what told a drifting pair apart: thrust | pressure | idle data
    fused_sigma: float | None = None  # noise of the fused channel [Pa or N]
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def used(self) -> tuple[str, ...]:
        return tuple(c.column for c in self.channels if c.used)

    @property
    def failed(self) -> tuple[str, ...]:
        return tuple(c.column for c in self.channels if not c.used)

    def as_dict(self) -> dict:
        return {"role": self.role, "reference": self.reference, "witness": self.witness,
                "used": list(self.used), "failed": list(self.failed), "fused_sigma": self.fused_sigma,
                "channels": [c.as_dict() for c in self.channels], "notes": list(self.notes)}


def _window(t, ref, i0, i1, rest):
    """The steady burn of the reference (above ``DRIFT_WINDOW_FRACTION`` of its rise) and tau 0..1 on it."""
    win = np.zeros(ref.size, bool)
    seg = ref[i0:i1]
    if seg.size:
        win[i0:i1] = seg > rest + DRIFT_WINDOW_FRACTION * (np.max(seg) - rest)
    tw = t[win]
    tau = (tw - tw[0]) / max(tw[-1] - tw[0], 1e-12) if tw.size else tw
    return win, tau


def _witnesses(role, x, cand, partner, t, i0, i1, rest, health):
    """The witnesses of a pair, best first: ``(name, deviation per channel, sigma per channel, bound)``.

    1. The idle data: each channel's rest level after burnout minus before ignition, relative to the
       rest (an absolute transducer's rest moves with its gain) or for a load cell to its burn level.
       The healthy channel's is 0, whatever the motor did.
    2. The other quantity: each channel's gain trend of thrust over pressure (:func:`.quality.gain_trend`;
       for a load cell the pressure is the partner). The healthy channel's is the motor's own ``F/p``
       trend, unknown but within ``DRIFT_TOLERANCE`` for a pair to count as healthy (``bound``).
    """
    a, b = cand
    out = []
    shifts = [health[k].zero_shift for k in (a, b)]
    if all(s is not None for s in shifts):
        norm = np.array([abs(np.median(x[k][i0:i1])) if role == "thrust" else abs(np.median(x[k][:health[k].idle_samples]))
                         for k in (a, b)])
        out.append(("idle data", np.array(shifts) / norm,
                    np.array([health[k].zero_shift_sigma for k in (a, b)]) / norm, None))
    if partner is not None:
        fits = []
        for k in (a, b):
            p, f = (x[k], partner) if role == "pressure" else (partner, x[k])
            d, s = gain_trend(t, p, f, i0, i1, rest)
            fits.append((d, s) if role == "pressure" or d is None else (-d, s))  # a cell's gain: -delta of p
        if all(d is not None for d, _ in fits):
            out.append(("thrust" if role == "pressure" else "pressure", np.array([d for d, _ in fits]),
                        np.array([s for _, s in fits]), DRIFT_TOLERANCE))
    return out


def _attribute(drift, witnesses):
    """(index of the channel that moved, the witness used) or (None, the last witness or None)."""
    for wit in witnesses:
        bad = attribute_pair(drift, wit[1], wit[2])
        if bad is not None and (wit[3] is None or abs(wit[1][1 - bad]) <= wit[3]):
            return bad, wit
    return None, (witnesses[-1] if witnesses else None)


def combine(role: str, t: np.ndarray, columns: list[str], values: list[np.ndarray], *, ambient: float,
            spikes: list[int], dropouts: list[int], partner: np.ndarray | None = None,
            pressure: np.ndarray | None = None):
    """Health, cross-check and fusion of the redundant channels of ``role``.

    Parameters
    ----------
    t : ndarray
        Time [s] of all channels (one table).
    columns, values : list
        The channels' column names and SI values (pressure absolute [Pa], thrust [N]); ``values`` a
        (channels, samples) float64 array is used as it is (no stacked copy).
    ambient : float
        Ambient pressure [Pa], an absolute pressure's rest level.
    spikes, dropouts : list of int
        The reader's counts per channel.
    partner : ndarray, optional
        The other quantity (thrust for pressure channels, pressure for load cells): the witness of a pair.
    pressure : ndarray, optional
        The pressure that sets the burn window of load cells (the fused one).

    Returns
    -------
    (fused values, RedundantSet, notes for the firing)
    """
    if isinstance(values, np.ndarray) and values.ndim == 2 and values.dtype == np.float64:
        x = values
    else:
        x = np.vstack([np.asarray(v, np.float64) for v in values])
    zero = ambient if role == "pressure" else 0.0
    med_all = median_rows(x) if role == "pressure" or pressure is None else None  # once, by blocks
    win_src = med_all if med_all is not None else np.asarray(pressure, np.float64)
    peak = robust_peak(win_src)  # once, for both
    i0, i1, n_idle, rest = burn_window(t, win_src, peak)
    j_after = idle_after(t, win_src, i1, rest, peak)
    health = [assess_channel(role, c, t, x[k], i0, i1, n_idle, expected_rest=zero, ambient=ambient,
                             spikes=spikes[k], dropouts=dropouts[k], j_after=j_after)
              for k, c in enumerate(columns)]
    finding = [h.status if h.status in ("dead", "clipped") else "ok" for h in health]
    cand = [k for k, f in enumerate(finding) if f == "ok"]
    names = ", ".join(repr(c) for c in columns)
    notes: list[str] = []
    failed_health = [k for k, f in enumerate(finding) if f != "ok"]
    for k in failed_health:
        notes.append(f"{role}: redundant channel {columns[k]!r} is {finding[k]} (its health checks): left out")
    if not cand:  # all failed: hand the first on, the reader treats it as a single dead channel
        red = RedundantSet(role, tuple(RedundantChannel(c, health[k], finding[k], used=(k == 0))
                                       for k, c in enumerate(columns)), reference="none", notes=tuple(notes))
        return x[0], red, notes
    per = {k: {} for k in range(len(columns))}
    reference, witness = "none", None
    xc = x if len(cand) == len(columns) else x[cand]  # all healthy: no gathered copy
    med_c = (med_all if xc is x else median_rows(xc)) if role == "pressure" else None
    if role == "pressure" and failed_health:  # the burn of the channels left, not of a dead one's zeros
        i0, i1, n_idle, rest = burn_window(t, med_c)
    win, tau = _window(t, med_c if role == "pressure" else win_src, i0, i1, rest)
    del med_all, med_c
    used = list(cand)
    if len(cand) >= 2 and win.sum() >= 10:
        chk = cross_check(xc, win, tau, zero)
        reference = chk.reference
        for j, k in enumerate(cand):
            per[k] = {"offset": float(chk.offset[j]), "drift": float(chk.drift[j]),
                      "drift_sigma": float(chk.drift_sigma[j]), "drift_noise_sigmas": float(chk.drift_noise[j]),
                      "noise": float(chk.noise[j])}
        drifting = chk.drifting()
        if len(cand) == 2 and drifting.any():
            bad, wit = _attribute(float(chk.drift[1]), _witnesses(role, x, cand, partner, t, i0, i1, rest, health))
            pair = f"{columns[cand[0]]!r} and {columns[cand[1]]!r}"
            if bad is None:
                for k in cand:
                    finding[k] = "disagree"
                how = (f"the {wit[0]} cannot tell which (their deviations {wit[1][0]:+.2%} and {wit[1][1]:+.2%})"
                       if wit else "no witness (no other quantity, no idle data on both sides) to tell which")
                notes.append(f"{role}: redundant channels {pair} disagree by {chk.drift[1]:+.2%} growing over the "
                             f"burn (+/- {chk.drift_sigma[1]:.2%}); {how}: both kept in the fusion")
            else:
                k_bad, k_good = cand[bad], cand[1 - bad]
                witness = wit[0]
                finding[k_bad] = "drift"
                used.remove(k_bad)
                notes.append(
                    f"{role}: redundant channel {columns[k_bad]!r} drifts: its deviation from {columns[k_good]!r} grows "
                    f"by {chk.drift[bad]:+.2%} over the burn (+/- {chk.drift_sigma[bad]:.2%}, {chk.drift_noise[bad]:.3g} "
                    f"noise sigmas); the {wit[0]} {'side' if wit[3] is None else 'sides'} with {columns[k_good]!r} ("
                    f"{'its rest level moved' if wit[3] is None else 'its gain trend against it'} "
                    f"{wit[1][1 - bad]:+.2%}, against {wit[1][bad]:+.2%} for {columns[k_bad]!r}): left out")
        elif len(cand) >= 3:
            bad_k = [cand[j] for j in np.flatnonzero(drifting)]
            if bad_k and len(bad_k) < len(cand) / 2:
                for j in np.flatnonzero(drifting):
                    k = cand[j]
                    finding[k] = "drift"
                    used.remove(k)
                    notes.append(f"{role}: redundant channel {columns[k]!r} drifts: its deviation from the median of "
                                 f"the channels grows by {chk.drift[j]:+.2%} over the burn (+/- {chk.drift_sigma[j]:.2%}, "
                                 f"{chk.drift_noise[j]:.3g} noise sigmas): left out")
            elif bad_k:
                for k in bad_k:
                    finding[k] = "disagree"
                notes.append(f"{role}: {len(bad_k)} of the {len(cand)} redundant channels {names} drift from their "
                             "median: no majority to tell the healthy ones; all kept in the fusion")
        for j, k in enumerate(cand):
            if finding[k] == "ok" and chk.offsets()[j]:
                finding[k] = "offset"
                notes.append(f"{role}: redundant channel {columns[k]!r} reads {chk.offset[j]:+.2%} from the "
                             f"{'other' if len(cand) == 2 else 'median'} throughout the burn, beyond the "
                             f"{RATIO_TOLERANCE:.0%} an axial pressure drop explains: an offset (calibration?); kept, "
                             "scaled to the median")
    del xc
    fz = fuse(x if len(used) == len(columns) else x[used], win if win.any() else np.ones(t.size, bool), zero)
    weights = dict(zip(used, fz.weights))
    scales = dict(zip(used, fz.scale))
    chans = tuple(RedundantChannel(c, health[k], finding[k], used=k in weights, weight=float(weights.get(k, 0.0)),
                                   scale=float(scales[k]) if k in scales else None, **per[k])
                  for k, c in enumerate(columns))
    shown = ", ".join(f"{columns[k]!r} {weights[k]:.0%}" for k in used)
    left = [c.column for c in chans if not c.used]
    notes.append(f"{role}: {len(columns)} redundant channels ({names}); fused {shown} (inverse-variance weights, "
                 f"each scaled to their median level; fused noise {fz.sigma:.3g} {'Pa' if role == 'pressure' else 'N'})"
                 + (f"; left out: {', '.join(repr(c) for c in left)}" if left else ""))
    red = RedundantSet(role, chans, reference=reference, witness=witness, fused_sigma=fz.sigma, notes=tuple(notes))
    return fz.value, red, notes


__all__ = ["RedundantChannel", "RedundantSet", "combine", "DRIFT_K"]
