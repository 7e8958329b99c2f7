"""Abrupt steps of the nozzle throat, read from the load cell (docs/model.md, *Throat steps*).

A throat that changes at once (a piece of the insert ejected, a crack that opens) moves the mass
balance's effective throat s_et exactly as a hole that opens at once does: from pressure alone the
two are one change of S_b/s_et. The load cell tells them apart. Its throat,
s_t,F = (F/p - sign C_Fh s_et) / (C_F,eff - sign C_Fh) (docs/model.md, *When thrust is measured*),
steps with the nozzle throat under every jet hypothesis, while a hole that opens at once moves it
under some hypotheses and not under the right one. So a step is taken as the throat's when the ratio
s_t,F / s_t,law steps, with the same sign, under the jet direction of every fault site of the design.

The step is measured as a jump of level with a slope allowed on each side (a straight line fitted
to ``WINDOW_BLOCKS`` block means before and after the boundary, each extrapolated to it), so a load
cell that drifts or a throat that erodes smoothly does not read as a step; the smooth part stays
with the evidence's baseline. A found step is put into the nozzle throat the hole is read against,
s_t = s_t,law (1 + sum_k J_k H(t - t_k)), and reported as a nozzle anomaly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..numerics.sampling import block_means, robust_sigma

#: block means fitted on each side of a boundary [-]
WINDOW_BLOCKS = 8
#: a step must stand this many of its one-sigma above the fit (smallest over the jet directions) [-]
THRESHOLD_SIGMA = 8.0
#: and be at least this fraction of the throat: below it a load cell's calibration cannot vouch for it [-]
MIN_STEP_FRACTION = 0.01
#: the size of a step is known to this fraction of it beyond its fit: the delivered C_F's dependence
#: on the expansion ratio and the load cell's calibration carry it from F/p to the throat [-]
SIZE_SIGMA = 0.1
#: the block noise is never taken below this fraction of the throat (a load cell's resolution) [-]
NOISE_FLOOR = 5e-4


@dataclass(frozen=True)
class ThroatStep:
    """One step of the load cell's throat relative to the ablation law."""

    time_s: float  # when the throat stepped [s]
    fraction: float  # jump of s_t,F / s_t,law [-] (> 0: the throat opened)
    z: float  # the jump in units of its one-sigma, the smallest over the jet directions [-]
    sigma: float = 0.0  # one-sigma of the jump's size [-] (its fit, the jet directions' spread, the C_F model)
    width_s: float = 0.0  # duration of the transition, a linear ramp centred on time_s [s]


def level_jumps(rb: np.ndarray, k: int = WINDOW_BLOCKS) -> tuple[np.ndarray, np.ndarray]:
    """Jump of level at each boundary between block i-1 and i, for i = k .. n-k.

    A line is fitted (least squares) to the k block means on each side and extrapolated to the
    boundary; the jump is right minus left. For white block noise of one-sigma s, each
    extrapolation has the variance s^2 (1/k + (k/2)^2 / S_xx), S_xx = k (k^2 - 1)/12, so the jump's
    one-sigma is s sqrt(2 (1/k + 3k / (k^2 - 1))) (about s sqrt(8/k)).

    Returns
    -------
    jump : ndarray
        Right minus left at boundaries k .. n-k [as rb].
    sigma_factor : float array of one value
        The jump's one-sigma per unit block-noise sigma [-].
    """
    rb = np.asarray(rb, dtype=float)
    n = rb.size
    if n < 2 * k:
        return np.empty(0), np.array(np.nan)
    w = np.lib.stride_tricks.sliding_window_view(rb, k)  # w[j] = rb[j:j+k]
    x = np.arange(k) - (k - 1) / 2.0
    sxx = float(np.sum(x * x))
    mean = w.mean(axis=1)
    slope = (w @ x) / sxx
    left = mean[: n - 2 * k + 1] + slope[: n - 2 * k + 1] * (k / 2.0)  # windows ending at i-1
    right = mean[k:] - slope[k:] * (k / 2.0)  # windows starting at i
    factor = np.sqrt(2.0 * (1.0 / k + (k / 2.0) ** 2 / sxx))
    return right - left, np.array(factor)


def _refine(t, r, t_lo: float, t_hi: float) -> float:
    """The sample time inside [t_lo, t_hi] that best splits r into two constant levels (least squares)."""
    sel = (t >= t_lo) & (t <= t_hi) & np.isfinite(r)
    ts, rs = t[sel], r[sel]
    if rs.size < 4:
        return 0.5 * (t_lo + t_hi)
    c1, c2 = np.cumsum(rs), np.cumsum(rs * rs)
    n = np.arange(1, rs.size)  # samples on the left of each split
    left_sse = c2[:-1] - c1[:-1] ** 2 / n
    right_n = rs.size - n
    right_sse = (c2[-1] - c2[:-1]) - (c1[-1] - c1[:-1]) ** 2 / right_n
    j = int(np.argmin(left_sse + right_sse))
    return float(ts[j + 1])


def find_throat_steps(
    t, ratio_by_direction: dict[str, np.ndarray], active, block_s: float, *, k: int = WINDOW_BLOCKS,
    threshold: float = THRESHOLD_SIGMA, min_fraction: float = MIN_STEP_FRACTION,
) -> tuple[ThroatStep, ...]:
    """Steps of the load cell's throat s_t,F / s_t,law - 1 that every jet hypothesis shows.

    Parameters
    ----------
    t : array_like
        Time [s].
    ratio_by_direction : dict
        s_t,F / s_t,law - 1 [-] per jet direction to be consistent over (the motor's fault sites'
        directions, and 'radial').
    active : array_like of bool
        The burning samples the throats are read on.
    block_s : float
        Block length [s] (the analysis's hole smoothing block).

    Returns
    -------
    tuple of ThroatStep, in time order; empty when no step stands out.
    """
    t = np.asarray(t, dtype=float)
    active = np.asarray(active, dtype=bool)
    zs, jumps, tb = [], [], None
    for r in ratio_by_direction.values():
        r = np.asarray(r, dtype=float)
        mask = active & np.isfinite(r)
        tb_d, rb = block_means(t, r, mask, block_s)
        jump, factor = level_jumps(rb, k)
        if jump.size == 0:
            return ()
        if tb is not None and tb_d.size != tb.size:
            return ()  # the directions' blocks disagree (a non-finite reading on one): no step is vouched for
        tb = tb_d
        s = max(robust_sigma(np.diff(rb)) / np.sqrt(2.0), NOISE_FLOOR)
        zs.append(jump / (s * float(factor)))
        jumps.append(jump)
    z = np.array(zs)
    same_sign = np.all(np.sign(z) == np.sign(z[0]), axis=0)
    z_min = np.where(same_sign, np.sign(z[0]) * np.min(np.abs(z), axis=0), 0.0)
    jump = np.median(np.array(jumps), axis=0)
    ok = (np.abs(z_min) >= threshold) & (np.abs(jump) >= min_fraction)
    if not ok.any():
        return ()
    # the strongest first; a boundary within k blocks of one taken is the same step seen again
    taken: list[int] = []
    for i in np.argsort(-np.abs(z_min)):
        if not ok[i]:
            break
        if all(abs(int(i) - j) >= k for j in taken):
            taken.append(int(i))
    first = next(iter(ratio_by_direction.values()))
    steps = []
    for i in sorted(taken):
        b = i + k  # the boundary lies between blocks b-1 and b
        t_step = _refine(t, np.where(active, np.asarray(first, dtype=float), np.nan), tb[b - 1], tb[b] + block_s)
        # the block jump is smeared over the blocks the transition falls in (its own width, the
        # sensors' lags): the size is measured again across a guard of one block on each side
        fits = np.array([_guarded_jump(t, np.asarray(r, dtype=float), active, t_step, block_s, k)
                         for r in ratio_by_direction.values()])
        if np.all(np.isfinite(fits)):
            size = float(np.median(fits[:, 0]))
            stat = float(np.hypot(np.max(fits[:, 1]), np.ptp(fits[:, 0])))
        else:
            size, stat = float(jump[i]), float(abs(jump[i]) / abs(z_min[i]))
        width = _ramp_width(t, np.asarray(first, dtype=float), active, t_step, size, block_s)
        steps.append(ThroatStep(time_s=t_step, fraction=size, z=float(z_min[i]),
                                sigma=float(np.hypot(stat, SIZE_SIGMA * size)), width_s=width))
    return tuple(steps)


def _ramp(t, step: ThroatStep) -> np.ndarray:
    """0 before the step, 1 after it, a linear ramp of ``width_s`` centred on ``time_s`` [-]."""
    if step.width_s <= 0:
        return (np.asarray(t) >= step.time_s).astype(float)
    return np.clip(0.5 + (np.asarray(t) - step.time_s) / step.width_s, 0.0, 1.0)


def _ramp_width(t, r, active, t_step: float, size: float, block_s: float) -> float:
    """The transition's duration [s]: of ramps 0 to 2 blocks long, the one whose step of ``size``
    (levels held flat either side, each the median of a block beyond the ramp's reach) fits the
    samples within two blocks of the step best (least squares)."""
    sel = active & np.isfinite(r) & (np.abs(t - t_step) <= 2 * block_s)
    ts, rs = t[sel], r[sel]
    before = active & np.isfinite(r) & (t < t_step - 2 * block_s) & (t >= t_step - 3 * block_s)
    if rs.size < 4 or not before.any():
        return 0.0
    level = float(np.median(r[before]))
    widths = block_s * np.array([0.0, 1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0, 2.0])
    x = (ts[None, :] - t_step) / np.where(widths > 0, widths, 1.0)[:, None]
    g = np.where(widths[:, None] > 0, np.clip(0.5 + x, 0.0, 1.0), (ts[None, :] >= t_step).astype(float))
    sse = np.sum((rs[None, :] - level - size * g) ** 2, axis=1)
    return float(widths[int(np.argmin(sse))])


def _guarded_jump(t, r, active, t_step: float, block_s: float, k: int) -> tuple[float, float]:
    """(jump, its one-sigma) of r at t_step between straight lines fitted to k blocks' samples on
    each side, each starting one block away from the step and extrapolated to it; NaNs with too
    few samples."""
    ok = active & np.isfinite(r)
    ends, var = [], 0.0
    for lo, hi in ((t_step - (k + 1) * block_s, t_step - block_s), (t_step + block_s, t_step + (k + 1) * block_s)):
        sel = ok & (t >= lo) & (t <= hi)
        if sel.sum() < 8:
            return float("nan"), float("nan")
        (_, level), cov = np.polyfit(t[sel] - t_step, r[sel], 1, cov=True)
        ends.append(level)
        var += cov[1, 1]
    return float(ends[1] - ends[0]), float(np.sqrt(var))


def step_columns(t, steps: tuple[ThroatStep, ...]) -> np.ndarray:
    """sigma_J H(t - t_k), one column per step [-]: the steps' sizes as uncertain templates of the
    baseline (docs/model.md, *Breach evidence*), so what the correction left of a step is not a hole."""
    t = np.asarray(t, dtype=float)
    return np.column_stack([s.sigma * _ramp(t, s) for s in steps]) if steps else np.zeros((t.size, 0))


def stepped_throat(t, law, steps: tuple[ThroatStep, ...], gains=None) -> np.ndarray:
    """s_t,law (1 + sum_k g_k J_k H_k(t)) [m2]: the ablation law's throat with the load cell's steps,
    H_k the step's ramp, g_k a gain on each (1: the throat itself).

    The hole is read against the throat with ``gains`` = the local ratio s_et/s_t before each step:
    the mass balance reads the exit area through the grain's departure from its design, s_et = k(R)
    (s_t + s_h), so a throat step dA moves s_et by k dA, and the baseline (k - 1) s_t the evidence
    subtracts steps with it by (k - 1) dA unless the step is taken k times.
    """
    t = np.asarray(t, dtype=float)
    factor = np.ones_like(t)
    for j, s in enumerate(steps):
        factor = factor + (1.0 if gains is None else gains[j]) * s.fraction * _ramp(t, s)
    return np.asarray(law, dtype=float) * factor
