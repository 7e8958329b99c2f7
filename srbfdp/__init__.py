"""srbfdp: post-test analysis of solid rocket motor firings.

Case-breach diagnosis (Algorithm C), prognosis and dynamical Bayesian inference built on the
low-dimensional performance model (LDPM) of Osipov, Smelyanskiy et al., "Model based IVHM
system for the solid rocket booster" (NASA Ames).
"""

__version__ = "0.1.0"
