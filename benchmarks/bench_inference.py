"""Timing of the dynamical inference engine (srbfdp.inference).

Run: ``python benchmarks/bench_inference.py``. Prints the wall time of

* ``infer`` on 1e5 samples of a 1-D model with 6 coefficients (time polynomial, docs/model.md Eq. 20),
* ``infer_windows`` on a 12 s / 1 kHz series with 0.1 s windows (120 windows), same model,
* ``infer`` on 1.2e6 samples (the size of a full firing).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.signal import lfilter

from srbfdp.inference.bayes import infer
from srbfdp.inference.sequential import infer_windows
from srbfdp.inference.models import time_polynomial_model


def series(n, h, seed=0):
    """A forced relaxation x' = -100 (x - 1) + noise, exact AR(1) samples (any data will do)."""
    rng = np.random.default_rng(seed)
    a = np.exp(-100.0 * h)
    y = lfilter([1.0], [1.0, -a], np.sqrt(0.05 * (1 - a * a) / 200.0) * rng.standard_normal(n))
    return h * np.arange(n), 1.0 + y


def best_of(fn, repeat=5):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    model = time_polynomial_model(100.0, orders=range(6), t_scale=10.0,
                                  known_drift=lambda x, t: np.full_like(x, 100.0))
    t, x = series(100_000, 1e-3)
    dt, post = best_of(lambda: infer(x, t, model))
    print(f"infer, 1e5 samples, M=6:            {dt * 1e3:8.1f} ms  ({post.n_iter} iterations)")

    t, x = series(12_001, 1e-3, seed=1)
    prior_mean = np.r_[1.0, np.zeros(5)]
    prior_cov = np.diag(np.r_[1.0, np.full(5, 10.0)])
    dt, res = best_of(lambda: infer_windows(t, x, model, 0.1, prior_mean, prior_cov,
                                            inflation=0.01))
    print(f"infer_windows, 12 s @ 1 kHz, 0.1 s:  {dt * 1e3:8.1f} ms  ({res.n_windows} windows, "
          f"{dt / res.n_windows * 1e6:.0f} us/window)")

    t, x = series(1_200_000, 1e-3, seed=2)
    dt, post = best_of(lambda: infer(x, t, model), repeat=2)
    print(f"infer, 1.2e6 samples, M=6:          {dt * 1e3:8.1f} ms")


if __name__ == "__main__":
    main()
