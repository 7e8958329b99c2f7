"""Channel health of a firing before any physics: the instrument is a fault site too.

Per channel (pressure, thrust) on the samples as read, in SI:

- **dead**: the channel does not change over the burn (a load cell that was not recorded reads
  exactly 0 throughout). A dead channel is treated as missing by the reader, never as a reading.
- **held**: the logger repeats the last value. The effective rate is the number of value changes
  per second over the burn, against the row rate; below ``HELD_RATIO`` of it the channel is held
  and the reader resamples the firing onto the change points (:func:`resample_on_changes`).
- **clipped**: a run of at least ``CLIP_MIN_STEPS`` effective samples at the channel's maximum
  (over the record) or minimum (over the burn): a transducer or ADC at its range limit.
- **drifting**: a transducer whose reading moved against what it measures. Two kinds of evidence
  count, never the burn's own shape (a motor's pressure rises and falls by itself: progressive
  grain, nozzle erosion):

  * *a zero that moved*: the rest level after burnout against the rest level before ignition
    (idle data on both sides, ``MIN_IDLE_SAMPLES`` each). A pressure zero that moved by more than
    ``max(DRIFT_K * sigma, ZERO_SHIFT_TOLERANCE * rise)`` is a drift. A load cell's zero is reported
    and not flagged: on a vertical stand the burnt propellant's weight moves it by design.
  * *against the other channel*: for a healthy pair ``F = eta C_F A_t p + b`` (docs/model.md,
    Thrust; the ambient term folded into ``b``), so ``F/p`` follows the throat. A pressure gain that
    drifts by ``delta`` over the burn makes the fit ``F = a p + b + c p tau`` (``tau`` 0..1 over the
    burn window) give ``c / a = -delta``; but a throat that erodes (or a slag deposit that narrows it)
    moves ``F/p`` in the same way, by 5-25 % on real nominal firings. So the ``F/p`` trend counts as a
    drift only when the idle data confirm it: an absolute transducer's rest level after burnout moves
    with its gain (by ``delta * rest``), a throat does not touch it. Beyond
    ``max(DRIFT_K * sigma, DRIFT_TOLERANCE)`` and unconfirmed, the trend is a note, not a finding:
    the fault mode (with the design's throat law) tells the motor from the transducer.
- spikes (the reader's Hampel count, :func:`srbfdp.io.cleaning.hampel_spikes`), dropouts (missing
  values the reader bridged), a pre-ignition zero offset (on the idle samples before ignition;
  none measured when the file starts in the burn) and a gauge/absolute mix-up (an absolute
  pressure that sits near 0 Pa at rest).

No physics beyond the ratio above and no Python loops over samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..numerics.fusion import noise_sigmas
from ..numerics.sampling import robust_peak

#: a channel that changes on fewer than this fraction of the rows in the burn is held [-]: a
#: sampled, noisy channel changes on nearly every row; one held for two rows in three is a logger
#: writing rows faster than it samples
HELD_RATIO = 0.5
#: the burn: where the pressure exceeds its rest level by this fraction of its rise [-]
BURN_FRACTION = 0.1
#: idle (rest) samples end where the pressure first exceeds its rest level by this fraction of its rise [-]
IDLE_FRACTION = 0.02
#: the drift fit uses the steady part of the burn: pressure above this fraction of its rise [-]
DRIFT_WINDOW_FRACTION = 0.5
#: a drift must exceed this many standard errors of the fit to count [-]
DRIFT_K = 4.0
#: relative gain change over the burn a healthy pair may show [-]: C_F varies by a few per cent
#: over a burn (its weak dependence on p_c/p_a); beyond 5 % it is a sensor or the throat, and the
#: idle data decide which (module text)
DRIFT_TOLERANCE = 0.05
#: a pressure zero that moved by more than this fraction of the rise between ignition and burnout
#: is a drift [-]: a transducer's thermal zero shift is specified at ~1 % of its range, and a firing
#: uses its transducer over half of the range or more
ZERO_SHIFT_TOLERANCE = 0.02
#: the idle data after burnout start this many tail-off times (from the 50 % to the 10 % level of
#: the rise) after the burn's end [-]: the chamber has emptied by then (the blow-down decays
#: exponentially, so two more of its fall times take it from 10 % to well under 1 %)
SETTLE_FALLS = 2.0
#: at least this many effective samples at a range limit make a clip [-]: a real peak of a noisy
#: channel is hit once or twice; a flat top of five held steps is a limit
CLIP_MIN_STEPS = 5
#: idle samples needed before ignition to measure a zero offset [-]
MIN_IDLE_SAMPLES = 10
#: an absolute pressure whose rest level is below this fraction of ambient is a gauge reading
#: read as absolute [-]: nothing on a test stand rests at a near vacuum
GAUGE_REST_FRACTION = 0.3

STATUSES = ("ok", "dead", "clipped", "held", "drifting")


@dataclass(frozen=True)
class ChannelQuality:
    """Health of one channel; SI units (pressure [Pa], thrust [N], rates [Hz])."""

    role: str  # pressure | thrust
    column: str
    status: str  # ok | dead | clipped | held | drifting (the worst finding, in that order)
    row_rate_hz: float
    effective_rate_hz: float
    held_ratio: float  # value changes per row over the burn [-]
    clipped_samples: int
    clip_level: float | None
    spikes: int
    dropouts: int
    zero_offset: float | None  # rest level minus its expected value (ambient for pressure, 0 for thrust)
    idle_samples: int
    gauge_suspect: bool = False
    drift: float | None = None  # relative pressure gain change over the burn [-] (pressure, with thrust)
    drift_sigma: float | None = None
    zero_shift: float | None = None  # rest level after burnout minus the one before ignition [Pa or N]
    zero_shift_sigma: float | None = None
    idle_after_samples: int = 0  # idle samples after burnout the zero shift was measured on
    drift_confirmed: bool | None = None  # the idle data confirm the F/p trend as a gain drift (pressure)
    notes: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        d = asdict(self)
        d["notes"] = list(self.notes)
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in d.items()}


@dataclass(frozen=True)
class DataQuality:
    channels: tuple[ChannelQuality, ...] = ()
    burn_s: tuple[float, float] | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    #: roles read from several channels (srbfdp.io.redundant.RedundantSet); ``channels`` then holds the fused one
    redundant: tuple = ()

    def channel(self, role: str) -> ChannelQuality | None:
        return next((c for c in self.channels if c.role == role), None)

    def redundant_set(self, role: str):
        """The redundant set of ``role`` (``srbfdp.io.redundant.RedundantSet``), or None."""
        return next((r for r in self.redundant if r.role == role), None)

    def as_dict(self) -> dict:
        d = {
            "channels": {c.role: c.as_dict() for c in self.channels},
            "burn_s": list(self.burn_s) if self.burn_s else None,
            "notes": list(self.notes),
        }
        if self.redundant:  # only then: the block of a one-channel firing stays as it was
            d["redundant"] = {r.role: r.as_dict() for r in self.redundant}
        return d


def burn_window(t: np.ndarray, p: np.ndarray, peak: float | None = None) -> tuple[int, int, int, float]:
    """(first, last + 1) indices of the burn, the idle samples before it and the rest level [Pa].

    The burn is where ``p`` exceeds ``rest + BURN_FRACTION (peak - rest)``; ``rest`` is the low
    end of the record (its 1st percentile), ``peak`` a 5-sample median peak
    (:func:`srbfdp.numerics.sampling.robust_peak` of ``p``, computed here unless the caller has it).
    """
    rest = float(np.percentile(p, 1.0))
    peak = robust_peak(p) if peak is None else peak
    above = p > rest + BURN_FRACTION * (peak - rest)
    i0, i1 = _first_last(above)  # not the indices of every sample above: a long burn's are 8 bytes each
    if i0 is None or i1 - i0 < 2:  # fewer than two samples above
        return 0, p.size, 0, rest
    del above
    n_idle = int(np.argmax(p > rest + IDLE_FRACTION * (peak - rest)))
    return i0, i1, n_idle, rest


def _first_last(mask: np.ndarray) -> tuple[int | None, int | None]:
    """(first index where ``mask`` is True, last + 1), or (None, None) when it is nowhere."""
    i0 = int(np.argmax(mask)) if mask.size else 0
    if not mask.size or not mask[i0]:
        return None, None
    return i0, int(mask.size - np.argmax(mask[::-1]))


def idle_after(t: np.ndarray, p: np.ndarray, i1: int, rest: float, peak: float | None = None) -> int:
    """First index of the idle data after burnout: ``SETTLE_FALLS`` tail-off times (50 % to 10 % of
    the rise) after the burn's end ``i1`` (from :func:`burn_window`); ``p.size`` when none. ``peak``:
    the robust peak of ``p`` when the caller has it (as for :func:`burn_window`)."""
    if i1 < 1 or i1 >= p.size:
        return int(p.size)
    peak = robust_peak(p) if peak is None else peak
    _, last = _first_last(p[:i1] > rest + DRIFT_WINDOW_FRACTION * (peak - rest))
    t_end = float(t[i1 - 1])
    fall = t_end - float(t[last - 1]) if last is not None else 0.0
    return int(np.searchsorted(t, t_end + SETTLE_FALLS * fall, side="right"))


def zero_shift(x: np.ndarray, n_idle: int, j_after: int) -> tuple[float | None, float | None, int]:
    """(shift, sigma, samples after): the median rest level after burnout (from ``j_after``) minus the
    one before ignition (the first ``n_idle`` samples); None without ``MIN_IDLE_SAMPLES`` on each side.
    The sigma of a median of n samples of white noise s is ``1.2533 s / sqrt n``, s the high-frequency
    noise (:func:`srbfdp.numerics.fusion.noise_sigmas`) [unit of x]."""
    n_after = int(x.size - j_after)
    if n_idle < MIN_IDLE_SAMPLES or n_after < MIN_IDLE_SAMPLES:
        return None, None, max(n_after, 0)
    before, after = x[:n_idle], x[j_after:]
    s = np.hypot(noise_sigmas(before)[0] / np.sqrt(before.size), noise_sigmas(after)[0] / np.sqrt(after.size))
    return float(np.median(after) - np.median(before)), float(1.2533 * s), n_after


def _held(t, x, i0, i1):
    seg_t, seg = t[i0:i1], x[i0:i1]
    dur = float(seg_t[-1] - seg_t[0]) if seg.size > 1 else 0.0
    if dur <= 0:
        return float("nan"), float("nan"), float("nan"), 0
    changes = sum(int(np.count_nonzero(np.diff(seg[a:a + _BLOCK + 1])))  # no full-length steps array
                  for a in range(0, seg.size - 1, _BLOCK))
    rows = seg.size - 1
    return rows / dur, changes / dur, changes / rows, changes


def _clip(t, x, i0, i1, held_ratio):
    """Samples at the record's max (or the burn's min) and the level, when they make a clip."""
    steps_per_row = held_ratio if np.isfinite(held_ratio) and held_ratio > 0 else 1.0
    best = (0, None)
    seg = x[i0:i1]
    for level, where in ((np.max(x), x), (np.min(seg), seg)):
        n = int(np.count_nonzero(where == level))
        # held rows are not extra evidence: count effective samples (rows x changes per row)
        if n * steps_per_row >= CLIP_MIN_STEPS and n > best[0]:
            best = (n, float(level))
    return best


#: samples per block of the passes over a channel's steps [-]: their temporaries stay a few MB
_BLOCK = 1 << 18

#: samples per block of the drift fit's sums [-]: the fit's temporaries stay a few MB whatever
#: the record's length (a 12 M-row firing's full design matrix and its least-squares copy were 0.6 GB)
TREND_BLOCK = 1 << 18


def gain_trend(t, p, f, i0, i1, rest):
    """(delta, sigma): relative pressure gain change over the steady burn from the fit
    ``F = a p + b + c p tau`` (least squares), ``delta = -c / a`` (module text; p [Pa], F [N],
    tau 0..1 over the fitted samples).

    The same least squares as on the full design matrix ``[p, 1, p tau]``, from its normal equations
    on centred columns, accumulated block by block (``TREND_BLOCK`` samples): with the intercept
    profiled out, ``(a, c)`` solve the 2 x 2 system of the centred cross products ``S`` and their
    covariance is ``s^2 S^-1``; ``s^2`` is the residual sum of squares over ``n - 3`` (a third pass on
    the residuals themselves, not the cancelling identity ``S_ff - beta . S_xf``). sigma by the
    delta method on ``-c / a``.
    """
    pp = p[i0:i1]
    if pp.size < 20:
        return None, None
    keep = pp > rest + DRIFT_WINDOW_FRACTION * (np.max(pp) - rest)
    n = int(np.count_nonzero(keep))
    if n < 20:
        return None, None
    first, last = int(np.argmax(keep)), int(keep.size - 1 - np.argmax(keep[::-1]))
    t0, t1 = float(t[i0 + first]), float(t[i0 + last])
    span = max(t1 - t0, 1e-12)

    def blocks():  # (p, F, p tau) of the kept samples, one block at a time
        for a in range(first, last + 1, TREND_BLOCK):
            b = min(a + TREND_BLOCK, last + 1)
            k = keep[a:b]
            pb = pp[a:b][k]
            yield pb, f[i0 + a:i0 + b][k], pb * ((t[i0 + a:i0 + b][k] - t0) / span)

    sums = np.zeros(3)
    for pb, fb, vb in blocks():
        sums += (pb.sum(), fb.sum(), vb.sum())
    mp, mf, mv = sums / n
    S = np.zeros((3, 3))  # centred cross products of (p, p tau, F)
    for pb, fb, vb in blocks():
        X = np.column_stack((pb - mp, vb - mv, fb - mf))
        S += X.T @ X
    sxx, sxf = S[:2, :2], S[:2, 2]
    # rank as lstsq judges it: the centred columns' singular values against eps * n
    scale = np.sqrt(np.diag(sxx))
    if not np.all(scale > 0):
        return None, None
    sv = np.linalg.svd(sxx / np.outer(scale, scale), compute_uv=False)
    if not sv[-1] > (np.finfo(float).eps * n) ** 2 * sv[0]:
        return None, None
    a, c = np.linalg.solve(sxx, sxf)
    if not a > 0:
        return None, None
    b = mf - a * mp - c * mv
    rss = 0.0
    for pb, fb, vb in blocks():
        r = fb - (a * pb + b + c * vb)
        rss += float(r @ r)
    s2 = rss / max(n - 3, 1)
    cov = s2 * np.linalg.inv(sxx)
    delta = -c / a
    g = np.array([c / a**2, -1.0 / a])  # d(-c/a) / d(a, c)
    sigma = float(np.sqrt(max(g @ cov @ g, 0.0)))
    return float(delta), sigma


def assess_channel(role, column, t, x, i0, i1, n_idle, *, expected_rest, ambient=101325.0,
                   spikes=0, dropouts=0, pressure=None, rest=None, j_after=None) -> ChannelQuality:
    """One channel's health (see the module text); ``pressure`` given for thrust's partner;
    ``j_after`` the first idle sample after burnout (:func:`idle_after`), None for none."""
    notes: list[str] = []
    seg = x[i0:i1]
    row_rate, eff_rate, held_ratio, _ = _held(t, x, i0, i1)
    dead = seg.size == 0 or float(np.ptp(seg)) == 0.0
    unit = "Pa" if role == "pressure" else "N"
    if dead:
        level = float(seg[0]) if seg.size else float("nan")
        notes.append(f"{role} channel {column!r} reads {level:g} {unit} throughout the burn")
    idle = x[:n_idle]
    offset = None
    if n_idle >= MIN_IDLE_SAMPLES:
        offset = float(np.median(idle)) - expected_rest
        notes.append(f"{role}: zero offset {offset:.4g} {unit} on {n_idle} idle samples before ignition")
    else:
        notes.append(f"{role}: no idle data before ignition ({n_idle} samples): zero offset not measured")
    gauge = False
    if role == "pressure":
        rest_level = float(np.median(idle)) if n_idle >= MIN_IDLE_SAMPLES else float(np.min(x))
        if rest_level < GAUGE_REST_FRACTION * ambient:
            gauge = True
            notes.append(f"pressure rests at {rest_level:.4g} Pa absolute, near 0: gauge readings read as "
                         "absolute? (pass --pressure-gauge)")
    nclip, clip_level = (0, None) if dead else _clip(t, x, i0, i1, held_ratio)
    if nclip:
        notes.append(f"{role}: {nclip} samples at the range limit {clip_level:.6g} {unit}")
    held = (not dead) and np.isfinite(held_ratio) and held_ratio < HELD_RATIO
    if held:
        notes.append(f"{role}: values held: {eff_rate:.4g} changes/s against {row_rate:.4g} rows/s")
    status = "dead" if dead else "clipped" if nclip else "held" if held else "ok"
    shift, shift_sigma, n_after = (None, None, 0) if j_after is None or dead else zero_shift(x, n_idle, j_after)
    if shift is not None:
        rise = robust_peak(seg) - float(np.median(idle))
        moved = abs(shift) > max(DRIFT_K * shift_sigma, ZERO_SHIFT_TOLERANCE * abs(rise))
        line = (f"{role}: zero moved by {shift:+.4g} {unit} (+/- {shift_sigma:.2g}; {shift / rise:+.2%} of the rise) "
                f"between the {n_idle} idle samples before ignition and the {n_after} after burnout")
        if role == "pressure" and moved:
            status = "drifting" if status in ("ok", "held") else status
            line += f": beyond {ZERO_SHIFT_TOLERANCE:.0%} of the rise, a transducer drift"
        elif role == "thrust" and moved:
            line += ": not flagged (on a vertical stand the burnt propellant's weight moves a load cell's zero)"
        notes.append(line)
    return ChannelQuality(
        role=role, column=column, status=status, row_rate_hz=row_rate, effective_rate_hz=eff_rate,
        held_ratio=held_ratio, clipped_samples=nclip, clip_level=clip_level, spikes=int(spikes),
        dropouts=int(dropouts), zero_offset=offset, idle_samples=int(n_idle), gauge_suspect=gauge,
        zero_shift=shift, zero_shift_sigma=shift_sigma, idle_after_samples=int(n_after), notes=tuple(notes),
    )


def assess(t, p, f=None, *, columns=None, ambient=101325.0, spikes=None, dropouts=None,
           pressure_peak: float | None = None) -> DataQuality:
    """Health of the pressure and (when given) thrust channels of one firing.

    Parameters
    ----------
    t : ndarray
        Time [s], increasing.
    p : ndarray
        Absolute chamber pressure [Pa].
    f : ndarray, optional
        Thrust [N].
    columns : dict, optional
        role -> column name in the file.
    ambient : float
        Ambient pressure [Pa], the pressure's expected rest level.
    spikes, dropouts : dict, optional
        role -> counts from the reader.
    pressure_peak : float, optional
        :func:`srbfdp.numerics.sampling.robust_peak` of ``p`` [Pa] when the reader has it already
        (it bounds each channel's peak); computed here otherwise.
    """
    t = np.asarray(t, np.float64)
    p = np.asarray(p, np.float64)
    columns = columns or {}
    spikes = spikes or {}
    dropouts = dropouts or {}
    peak = robust_peak(p) if pressure_peak is None else pressure_peak
    i0, i1, n_idle, rest = burn_window(t, p, peak)
    j_after = idle_after(t, p, i1, rest, peak)
    pq = assess_channel("pressure", columns.get("pressure", "pressure"), t, p, i0, i1, n_idle,
                        expected_rest=ambient, ambient=ambient, spikes=spikes.get("pressure", 0),
                        dropouts=dropouts.get("pressure", 0), j_after=j_after)
    chans = [pq]
    if f is not None:
        f = np.asarray(f, np.float64)
        fq = assess_channel("thrust", columns.get("thrust", "thrust"), t, f, i0, i1, n_idle,
                            expected_rest=0.0, ambient=ambient, spikes=spikes.get("thrust", 0),
                            dropouts=dropouts.get("thrust", 0), j_after=j_after)
        chans.append(fq)
        if pq.status in ("ok", "held", "drifting") and fq.status in ("ok", "held"):
            chans[0] = gain_drift(t, p, f, i0, i1, n_idle, rest, pq)
    burn = (float(t[i0]), float(t[i1 - 1])) if i1 > i0 else None
    return DataQuality(channels=tuple(chans), burn_s=burn)


def gain_drift(t, p, f, i0, i1, n_idle, rest, pq: ChannelQuality) -> ChannelQuality:
    """``pq`` with the pressure's gain drift against the thrust (module text): the ``F/p`` trend over
    the burn, a finding only when the rest level after burnout moved with it."""
    delta, sigma = gain_trend(t, p, f, i0, i1, rest)
    if delta is None:
        return pq
    if not abs(delta) > max(DRIFT_K * sigma, DRIFT_TOLERANCE):
        return _replace(pq, drift=delta, drift_sigma=sigma)
    trend = f"pressure: F/p changes by {-delta:+.2%} over the burn (+/- {sigma:.2%}; a gain drift of {delta:+.2%})"
    confirmed = False
    if pq.zero_shift is not None:
        # an absolute transducer rests at ~ambient: a gain change delta moves that rest by delta * rest
        level = float(np.median(p[:n_idle]))
        d_idle, s_idle = pq.zero_shift / level, pq.zero_shift_sigma / level
        confirmed = bool(np.sign(d_idle) == np.sign(delta) and abs(d_idle) > DRIFT_K * s_idle
                         and abs(d_idle) >= 0.5 * abs(delta))
        why = (f"the rest level after burnout moved by {d_idle:+.2%} (+/- {s_idle:.2%}) of itself")
    else:
        why = "no idle data on both sides of the burn to check it on"
    if confirmed:
        note = (f"{trend}, and {why}: a drifting transducer (a throat change leaves the rest level alone)")
        status = pq.status if pq.status in ("dead", "clipped") else "drifting"
    else:
        note = (f"{trend}; {why}: not called a drift, since the throat moves F/p the same way (erosion "
                "widens it, slag narrows it; F = eta C_F p A*); the fault mode with the design tells them apart")
        status = pq.status
    return _replace(pq, drift=delta, drift_sigma=sigma, drift_confirmed=confirmed, status=status,
                    notes=pq.notes + (note,))


def _replace(q: ChannelQuality, **kw) -> ChannelQuality:
    from dataclasses import replace

    return replace(q, **kw)


def change_points(x: np.ndarray) -> np.ndarray:
    """Indices where ``x`` takes a new value (the first sample included): the samples a held
    channel really measured."""
    x = np.asarray(x)
    return np.concatenate(([0], np.flatnonzero(np.diff(x) != 0) + 1))


def resample_on_changes(t, p, f=None):
    """The firing on the change points of the held pressure: ``(t, p, f, index)``.

    Pressure keeps its values at its change points; thrust is interpolated linearly from its own
    change points, so its held copies do not weigh in either.
    """
    idx = change_points(p)
    tn, pn = t[idx], p[idx]
    fn = None
    if f is not None:
        jf = change_points(f)
        fn = np.interp(tn, t[jf], f[jf])
    return tn, pn, fn, idx
