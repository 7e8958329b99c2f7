"""Dynamical Bayesian inference (paper Sec. 4, Eq. 12-16; MODEL.md 'Dynamical inference').

``infer`` fits drift coefficients c and the noise matrix D of ``dx/dt = U(x, t) c + f0 + noise``
to one sampled series (or several pooled); ``infer_windows`` does it window by window with the
posterior of one window the prior of the next, and ``detect_changes`` dates abrupt changes.
Shared by ``predict``, ``track`` and ``calibrate``.
"""

from srbfdp.inference.bayes import (
    Increments,
    LinearDriftModel,
    Posterior,
    block_average_variance_factor,
    block_model,
    decimate_for_inference,
    increments,
    infer,
    infer_increments,
    linear_model,
    ou_model,
    polynomial_model,
    scalar_model,
    time_polynomial_model,
    uniform_step,
)
from srbfdp.inference.sequential import (
    DEFAULT_FALSE_ALARM,
    WindowedPosterior,
    detect_changes,
    diffusion_covariance,
    infer_windows,
)

__all__ = [
    "Increments", "LinearDriftModel", "Posterior", "block_average_variance_factor", "block_model",
    "decimate_for_inference", "increments", "infer", "infer_increments", "linear_model",
    "ou_model", "polynomial_model", "scalar_model", "time_polynomial_model", "uniform_step",
    "DEFAULT_FALSE_ALARM", "WindowedPosterior", "detect_changes", "diffusion_covariance",
    "infer_windows",
]
