"""Action time and the tangent-bisector web burnout of a burn trace (pure numpy, no physics).

One implementation for every caller: the ballistic figures (:mod:`srbfdp.diagnose.ballistics`)
and the burn-rate characterisation (:mod:`srbfdp.inference.burn_rate`) take their burn time
from here, so ``analyze`` and ``characterize`` give one burn time for one firing.

Definitions (the usual test-stand ones, NASA SP-8039), for a trace x(t) above its rest level
(gauge pressure [Pa] or thrust [N]; any unit, the construction is scale-free):

* **reference level**: ``REFERENCE_FRACTION`` (10 %) of the trace's peak x_max.
* **action time** [t_on, t_off]: from the first to the last time the trace is at the reference
  level, linear interpolation between samples [s] (:func:`action_bounds`).
* **web burnout** by the tangent-bisector construction (:func:`tangent_bisector`), in axes
  scaled by the action time and the peak (u = (t - t_on)/t_a, v = x/x_max, so the angle does
  not depend on the units):

  1. the **tail-off tangent**: the trace's steepest descent after its peak (slopes of the trace
     smoothed over ``SMOOTH_FRACTION`` of its samples) and the run of samples around it whose
     slope is at least half the steepest; the tangent is the least-squares line through that
     run, and the run's first sample is the **knee** (where the tail-off begins);
  2. the **plateau tangent**: the least-squares line through the trace over the
     ``STEADY_FRACTION`` (10 %) of the action time before the knee (the end of the burn, whatever
     its level: a boost-sustain or a regressive trace has its tangent where the web runs out),
     not reaching back before the peak;
  3. the two tangents meet at the **corner**; the **bisector** of the angle they make there
     (between the plateau tangent pointing back in time and the tail-off tangent pointing
     forward) is drawn from the corner, and its intersection with the trace (the crossing
     nearest the corner, from the peak on) is the web burnout t_bo [s].

  The lines are fitted on the unsmoothed trace (smoothing only finds the steepest run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["REFERENCE_FRACTION", "STEADY_FRACTION", "SMOOTH_FRACTION", "Burnout", "action_bounds",
           "tangent_bisector"]

#: Reference level of the action time, a fraction of the peak [-].
REFERENCE_FRACTION = 0.10
#: Span of the plateau tangent's fit before the knee, a fraction of the action time [-].
STEADY_FRACTION = 0.10
#: Moving-average window of the slopes, a fraction of the samples in the action time [-].
SMOOTH_FRACTION = 0.01


@dataclass(frozen=True)
class Burnout:
    """The tangent-bisector construction of one trace (times [s], levels in the trace's unit)."""

    burnout_s: float  # t_bo: where the bisector meets the trace
    knee_s: float  # first sample of the tail-off run
    steepest_s: float  # the steepest descent
    corner_s: float  # where the two tangents meet
    corner_level: float  # the tangents' level there
    plateau_slope: float  # [unit/s]
    tail_slope: float  # [unit/s]


def action_bounds(t, x, fraction: float = REFERENCE_FRACTION) -> tuple[float | None, float | None]:
    """(t_on, t_off) [s]: the first upward and the last downward time ``x`` is at ``fraction`` of
    its peak (linear between samples; the record's ends when the trace starts or ends above it).
    (None, None) for a trace with no positive peak."""
    t = np.asarray(t, np.float64)
    x = np.asarray(x, np.float64)
    ok = np.isfinite(t) & np.isfinite(x)
    t, x = t[ok], x[ok]
    if x.size == 0 or not np.max(x) > 0:
        return None, None
    level = fraction * float(np.max(x))
    above = x >= level
    i0 = int(np.argmax(above))
    t_on = float(t[0]) if i0 == 0 else float(np.interp(level, [x[i0 - 1], x[i0]], [t[i0 - 1], t[i0]]))
    i1 = int(x.size - 1 - np.argmax(above[::-1]))
    # x[i1] >= level > x[i1 + 1]: interpolate on the decreasing segment
    t_off = float(t[-1]) if i1 == x.size - 1 else float(np.interp(level, [x[i1 + 1], x[i1]], [t[i1 + 1], t[i1]]))
    return t_on, t_off


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over ``n`` samples (fewer at the ends), by cumulative sums."""
    if n < 2:
        return x
    c = np.concatenate(([0.0], np.cumsum(x)))
    i = np.arange(x.size)
    lo = np.clip(i - n // 2, 0, x.size)
    hi = np.clip(i - n // 2 + n, 0, x.size)
    return (c[hi] - c[lo]) / (hi - lo)


def _run_around(mask: np.ndarray, i: int) -> tuple[int, int]:
    """First and last index of the run of True in ``mask`` that holds index ``i``."""
    off = np.flatnonzero(~mask)
    before, after = off[off < i], off[off > i]
    return (int(before[-1]) + 1 if before.size else 0), (int(after[0]) - 1 if after.size else mask.size - 1)


def _line(u: np.ndarray, v: np.ndarray) -> tuple[float, float] | None:
    """Least-squares line v = m u + c, or None with fewer than 2 distinct abscissae."""
    if u.size < 2 or np.ptp(u) <= 0:
        return None
    m, c = np.polyfit(u, v, 1)
    return float(m), float(c)


def tangent_bisector(t, x, t_on: float, t_off: float) -> Burnout | None:
    """The tangent-bisector web burnout of ``x(t)`` on the action time ``[t_on, t_off]`` (module doc).

    Parameters
    ----------
    t : array_like
        Time [s], increasing.
    x : array_like
        The trace above its rest level (gauge pressure [Pa], thrust [N] ...).
    t_on, t_off : float
        The action-time bounds [s] (:func:`action_bounds`).

    Returns
    -------
    Burnout or None
        None when there are fewer than 6 samples, no descent after the peak, fewer than 2
        samples in either fit, parallel tangents, or no crossing of the bisector with the trace.
    """
    t = np.asarray(t, np.float64)
    x = np.asarray(x, np.float64)
    sel = (t >= t_on) & (t <= t_off) & np.isfinite(x) & np.isfinite(t)
    tt, xx = t[sel], x[sel]
    if tt.size < 6 or np.ptp(tt) <= 0 or not t_off > t_on:
        return None
    ts = t_off - t_on
    xs = float(np.max(xx))
    if not xs > 0:
        return None
    u, v = (tt - t_on) / ts, xx / xs
    vs = _smooth(v, max(1, int(round(SMOOTH_FRACTION * tt.size))))
    slope = np.gradient(vs, u)
    i_max = int(np.argmax(vs))
    if i_max >= tt.size - 2:
        return None
    i_steep = i_max + int(np.argmin(slope[i_max:]))
    steepest = float(slope[i_steep])
    if not steepest < 0:
        return None
    a, b = _run_around(slope <= 0.5 * steepest, i_steep)
    a = max(a, i_max)  # the tail-off starts at the peak at the earliest
    knee = u[a]
    steady = (u >= knee - STEADY_FRACTION) & (u <= knee)
    steady[:i_max] = False  # not the rise
    if steady.sum() < 2 or b - a + 1 < 2:
        return None
    f1 = _line(u[steady], v[steady])
    f2 = _line(u[a : b + 1], v[a : b + 1])
    if f1 is None or f2 is None:
        return None
    (m1, c1), (m2, c2) = f1, f2
    if abs(m1 - m2) < 1e-9:
        return None
    ux = (c2 - c1) / (m1 - m2)  # the corner
    vx = m1 * ux + c1
    d1 = np.array([-1.0, -m1]) / math.hypot(1.0, m1)  # back along the plateau tangent
    d2 = np.array([1.0, m2]) / math.hypot(1.0, m2)  # forward along the tail-off tangent
    bis = d1 + d2
    if np.linalg.norm(bis) < 1e-12:
        return None
    du, dv = u - ux, v - vx
    dist = du * bis[1] - dv * bis[0]  # signed distance from the bisector line (times |bis|)
    along = du * bis[0] + dv * bis[1]  # position along the bisector from the corner
    after = np.arange(tt.size - 1) >= i_max  # the trace from its peak on
    cross = np.flatnonzero((dist[:-1] * dist[1:] <= 0) & (dist[:-1] != dist[1:]) & after)
    if cross.size == 0:
        return None
    j = int(cross[np.argmin(np.abs(along[cross]) + np.abs(along[cross + 1]))])
    w = dist[j] / (dist[j] - dist[j + 1])
    return Burnout(
        burnout_s=float(tt[j] + w * (tt[j + 1] - tt[j])), knee_s=float(tt[a]), steepest_s=float(tt[i_steep]),
        corner_s=float(t_on + ux * ts), corner_level=float(vx * xs),
        plateau_slope=float(m1 * xs / ts), tail_slope=float(m2 * xs / ts),
    )
