"""Transducer and acquisition effects applied to a true signal (vectorised, seeded).

Applied in this order to each channel:

1. first-order lag tau [s]: y' = (x - y)/tau, exact discrete filter on a fine uniform grid
   (dt_f = tau/5), ``y_k = y_{k-1} + (1 - exp(-dt_f/tau)) (x_k - y_{k-1})``;
2. sampling at the clock's real instants t_k = t_start + k/f_s + jitter_k, jitter ~ N(0, j/f_s),
   while the file records the nominal k/f_s;
3. offset b and linear drift d t/t_end (fractions of the peak);
4. white Gaussian noise sigma (fraction of the peak);
5. spikes: n_spikes single samples displaced by +-(5-30) % of the peak;
6. quantisation to a step q = full_scale/2^bits, full_scale = 1.5 x peak;
7. dropouts: n_drop runs of 1-20 consecutive samples removed (gaps in time).

Returns the nominal times, the values and the mask of kept samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter


@dataclass(frozen=True)
class Sensor:
    lag: float = 0.0  # tau [s]
    offset: float = 0.0  # fraction of peak [-]
    drift: float = 0.0  # fraction of peak over the record [-]
    noise: float = 0.0  # fraction of peak [-]
    bits: int = 0  # 0 = no quantisation
    n_spikes: int = 0
    spike_size: float = 0.1  # fraction of peak [-]


def lagged(t: np.ndarray, x: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """The first-order-lagged signal on a fine uniform grid (t_f, y_f)."""
    if tau <= 0:
        return t, x
    dt = min(tau / 5.0, float(np.min(np.diff(t))) if t.size > 1 else tau / 5.0)
    tf = np.arange(t[0], t[-1], dt)
    xf = np.interp(tf, t, x)
    a = 1.0 - np.exp(-dt / tau)
    y, _ = lfilter([a], [1.0, a - 1.0], xf, zi=[(1.0 - a) * xf[0]])
    return tf, y


def sample_times(t_end: float, rate: float, jitter: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Nominal times k/f_s and the real sampling instants (with clock jitter j/f_s, one sigma)."""
    n = int(np.floor(t_end * rate)) + 1
    nominal = np.arange(n) / rate
    real = np.clip(nominal + rng.normal(0.0, jitter / rate, n), 0.0, t_end)
    return nominal, real


def measure(t: np.ndarray, x: np.ndarray, real_times: np.ndarray, s: Sensor, peak: float,
            rng: np.random.Generator) -> np.ndarray:
    """Steps 1 and 3-6 on one channel at the real sampling instants."""
    tf, yf = lagged(t, x, s.lag)
    y = np.interp(real_times, tf, yf)
    frac = real_times / max(real_times[-1], 1e-9)
    y = y + peak * (s.offset + s.drift * frac)
    if s.noise > 0:
        y = y + rng.normal(0.0, s.noise * peak, y.size)
    if s.n_spikes > 0 and y.size > 10:
        idx = rng.choice(y.size, size=min(s.n_spikes, y.size // 10), replace=False)
        y[idx] += rng.choice([-1.0, 1.0], idx.size) * s.spike_size * peak
    if s.bits > 0:
        q = 1.5 * peak / 2.0**s.bits
        y = np.round(y / q) * q
    return y


def dropout_mask(n: int, n_drop: int, rng: np.random.Generator) -> np.ndarray:
    """True for kept samples: n_drop runs of 1-20 samples removed."""
    keep = np.ones(n, bool)
    if n < 100:
        return keep
    for start, length in zip(rng.integers(n // 20, n - n // 20, n_drop), rng.integers(1, 21, n_drop)):
        keep[start:start + length] = False
    return keep
