"""Dynamical Bayesian inference (paper Sec. 4, Eq. 12-16; docs/model.md 'Dynamical inference').

:mod:`.bayes` fits drift coefficients c and the noise matrix D of ``dx/dt = U(x, t) c + f0 +
noise`` to one sampled series (or several pooled); :mod:`.sequential` does it window by window
with the posterior of one window the prior of the next, and dates abrupt changes. Shared by
``predict``, ``track`` and ``calibrate``.
"""
