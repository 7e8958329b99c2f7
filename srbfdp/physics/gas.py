"""Ideal-gas nozzle flow (MODEL.md, 'Gas flow in the hole and nozzle', Eq. 8)."""

from __future__ import annotations

import numpy as np


def vandenkerckhove(gamma):
    """Vandenkerckhove function Gamma(gamma) [-].

    .. math:: \\Gamma = \\sqrt{\\gamma} \\left(\\frac{2}{\\gamma+1}\\right)^{\\frac{\\gamma+1}{2(\\gamma-1)}}

    Parameters
    ----------
    gamma : array_like
        Ratio of specific heats. [-]
    """
    g = np.asarray(gamma, dtype=float)
    return np.sqrt(g) * (2.0 / (g + 1.0)) ** ((g + 1.0) / (2.0 * (g - 1.0)))
