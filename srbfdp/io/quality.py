"""Channel health of a firing before any physics: the instrument is a fault site too.

Per channel (pressure, thrust) on the samples as read, in SI:

- **dead**: the channel does not change over the burn (a load cell that was not recorded reads
  exactly 0 throughout). A dead channel is treated as missing by the reader, never as a reading.
- **held**: the logger repeats the last value. The effective rate is the number of value changes
  per second over the burn, against the row rate; below ``HELD_RATIO`` of it the channel is held
  and the reader resamples the firing onto the change points (:func:`resample_on_changes`).
- **clipped**: a run of at least ``CLIP_MIN_STEPS`` effective samples at the channel's maximum
  (over the record) or minimum (over the burn): a transducer or ADC at its range limit.
- **drifting**: a slow gain drift of the pressure that the thrust does not follow. For a healthy
  pair ``F = C_F A_t (p - p_a) + b`` (docs/model.md, thrust of the nozzle, with the ambient term
  folded into ``b``) holds with ``C_F A_t`` nearly constant over the burn; a pressure gain that
  drifts by ``delta`` over the burn makes the fit ``F = a p + b + c p tau`` (``tau`` 0..1 over the
  burn window) give ``c / a = -delta``. Drift beyond ``max(DRIFT_K * sigma, DRIFT_TOLERANCE)``
  is reported.
- spikes (the reader's Hampel count, :func:`srbfdp.io.cleaning.hampel_spikes`), dropouts (missing
  values the reader bridged), a pre-ignition zero offset (on the idle samples before ignition;
  none measured when the file starts in the burn) and a gauge/absolute mix-up (an absolute
  pressure that sits near 0 Pa at rest).

No physics beyond the ratio above and no Python loops over samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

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
#: over a burn (its weak dependence on p_c/p_a, throat erosion), so 5 % is a sensor, not the motor
DRIFT_TOLERANCE = 0.05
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

    def channel(self, role: str) -> ChannelQuality | None:
        return next((c for c in self.channels if c.role == role), None)

    def as_dict(self) -> dict:
        return {
            "channels": {c.role: c.as_dict() for c in self.channels},
            "burn_s": list(self.burn_s) if self.burn_s else None,
            "notes": list(self.notes),
        }


def burn_window(t: np.ndarray, p: np.ndarray) -> tuple[int, int, int, float]:
    """(first, last + 1) indices of the burn, the idle samples before it and the rest level [Pa].

    The burn is where ``p`` exceeds ``rest + BURN_FRACTION (peak - rest)``; ``rest`` is the low
    end of the record (its 1st percentile), ``peak`` a 5-sample median peak.
    """
    rest = float(np.percentile(p, 1.0))
    peak = robust_peak(p)
    above = np.flatnonzero(p > rest + BURN_FRACTION * (peak - rest))
    if above.size < 2:
        return 0, p.size, 0, rest
    i0, i1 = int(above[0]), int(above[-1]) + 1
    n_idle = int(np.argmax(p > rest + IDLE_FRACTION * (peak - rest)))
    return i0, i1, n_idle, rest


def _held(t, x, i0, i1):
    seg_t, seg = t[i0:i1], x[i0:i1]
    dur = float(seg_t[-1] - seg_t[0]) if seg.size > 1 else 0.0
    if dur <= 0:
        return float("nan"), float("nan"), float("nan"), 0
    changes = int(np.count_nonzero(np.diff(seg)))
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


def _drift(t, p, f, i0, i1, rest):
    """(delta, sigma): relative pressure gain change over the steady burn from the fit
    ``F = a p + b + c p tau`` (least squares), ``delta = -c / a``."""
    seg = slice(i0, i1)
    pp, ff, tt = p[seg], f[seg], t[seg]
    peak = np.max(pp)
    keep = pp > rest + DRIFT_WINDOW_FRACTION * (peak - rest)
    if keep.sum() < 20:
        return None, None
    pp, ff, tt = pp[keep], ff[keep], tt[keep]
    tau = (tt - tt[0]) / max(tt[-1] - tt[0], 1e-12)
    A = np.column_stack([pp, np.ones_like(pp), pp * tau])
    coef, res, rank, _ = np.linalg.lstsq(A, ff, rcond=None)
    if rank < 3 or not coef[0] > 0:
        return None, None
    dof = max(pp.size - 3, 1)
    s2 = float(np.sum((ff - A @ coef) ** 2)) / dof
    cov = s2 * np.linalg.pinv(A.T @ A)
    a, c = coef[0], coef[2]
    delta = -c / a
    # delta method on -c/a
    g = np.array([c / a**2, 0.0, -1.0 / a])
    sigma = float(np.sqrt(max(g @ cov @ g, 0.0)))
    return float(delta), sigma


def assess_channel(role, column, t, x, i0, i1, n_idle, *, expected_rest, ambient=101325.0,
                   spikes=0, dropouts=0, pressure=None, rest=None) -> ChannelQuality:
    """One channel's health (see the module text); ``pressure`` given for thrust's partner."""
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
    return ChannelQuality(
        role=role, column=column, status=status, row_rate_hz=row_rate, effective_rate_hz=eff_rate,
        held_ratio=held_ratio, clipped_samples=nclip, clip_level=clip_level, spikes=int(spikes),
        dropouts=int(dropouts), zero_offset=offset, idle_samples=int(n_idle), gauge_suspect=gauge,
        notes=tuple(notes),
    )


def assess(t, p, f=None, *, columns=None, ambient=101325.0, spikes=None, dropouts=None) -> DataQuality:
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
    """
    t = np.asarray(t, np.float64)
    p = np.asarray(p, np.float64)
    columns = columns or {}
    spikes = spikes or {}
    dropouts = dropouts or {}
    i0, i1, n_idle, rest = burn_window(t, p)
    pq = assess_channel("pressure", columns.get("pressure", "pressure"), t, p, i0, i1, n_idle,
                        expected_rest=ambient, ambient=ambient, spikes=spikes.get("pressure", 0),
                        dropouts=dropouts.get("pressure", 0))
    chans = [pq]
    if f is not None:
        f = np.asarray(f, np.float64)
        fq = assess_channel("thrust", columns.get("thrust", "thrust"), t, f, i0, i1, n_idle,
                            expected_rest=0.0, ambient=ambient, spikes=spikes.get("thrust", 0),
                            dropouts=dropouts.get("thrust", 0))
        chans.append(fq)
        if pq.status in ("ok", "held") and fq.status in ("ok", "held"):
            delta, sigma = _drift(t, p, f, i0, i1, rest)
            if delta is not None:
                drifting = abs(delta) > max(DRIFT_K * sigma, DRIFT_TOLERANCE)
                note = (f"pressure: gain drift {delta:+.2%} over the burn against the thrust "
                        f"(+/- {sigma:.2%}; F/p is C_F A_t, nearly constant for a healthy pair; a throat that "
                        "erodes shows the same way: the fault mode tells them apart)")
                chans[0] = _replace(pq, drift=delta, drift_sigma=sigma,
                                    status="drifting" if drifting else pq.status,
                                    notes=pq.notes + ((note,) if drifting else ()))
    burn = (float(t[i0]), float(t[i1 - 1])) if i1 > i0 else None
    return DataQuality(channels=tuple(chans), burn_s=burn)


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
