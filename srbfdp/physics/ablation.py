"""Throat and insulator-hole ablation (docs/model.md, LDPM, Eq. 9 and 11; integral form Eq. 21)."""

from __future__ import annotations

import numpy as np

from ..motor import Ablation
from .burn import cumtrapz


def ablation_rate(radius, pressure, initial_radius, ablation: Ablation):
    """Ablation speed of a throat or insulator hole (Eq. 9, 11; Bartz scaling).

    .. math:: \\frac{dr}{dt} = v_{ref} \\left(\\frac{p}{p_{ref}}\\right)^{1-\\beta}
              \\left(\\frac{r}{r_0}\\right)^{-\\beta}

    Negative pressures are clipped to 0.

    Parameters
    ----------
    radius : array_like
        Current radius r, > 0. [m]
    pressure : array_like
        Chamber pressure p. [Pa]
    initial_radius : float or array_like
        Radius r0 at which v_ref is given. [m]
    ablation : Ablation
        v_ref [m/s], p_ref [Pa], beta [-].

    Returns
    -------
    ndarray
        dr/dt. [m/s]
    """
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
    r = np.asarray(radius, dtype=float)
    b = ablation.beta
    return ablation.v_ref * (p / ablation.p_ref) ** (1.0 - b) * (r / np.asarray(initial_radius, dtype=float)) ** (-b)


def radius_from_pressure(time, pressure, initial_radius, ablation: Ablation):
    """Radius history from a pressure trace, the exact integral of the ablation law.

    Separating variables in dr/dt = v (p/p_ref)^(1-beta) (r/r0)^(-beta) gives (the form of
    Eq. 21, exponent 1+beta; Eq. 17 prints 1-beta, which does not follow from Eq. 9/11):

    .. math:: r^{1+\\beta} = r_0^{1+\\beta} + (1+\\beta)\\, v_{ref}\\, r_0^{\\beta}
              \\int_{t_0}^{t} (p/p_{ref})^{1-\\beta} dt'

    The integral is a cumulative trapezoid over the samples, so r(t0) = r0. Negative pressures
    are clipped to 0; a negative v_ref (deposition) cannot take r below 0.

    Parameters
    ----------
    time : array_like
        Sample times, increasing. [s]
    pressure : array_like
        Chamber pressure at those times. [Pa]
    initial_radius : float
        Radius r0 at time[0] (and the reference radius of v_ref). [m]
    ablation : Ablation
        v_ref [m/s], p_ref [Pa], beta [-].

    Returns
    -------
    ndarray
        Radius r(t). [m]
    """
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
    r0 = float(initial_radius)
    b = ablation.beta
    if ablation.v_ref == 0.0:
        return np.full(p.shape, r0)
    integral = cumtrapz((p / ablation.p_ref) ** (1.0 - b), time)
    r_pow = r0 ** (1.0 + b) + (1.0 + b) * ablation.v_ref * r0**b * integral
    return np.maximum(r_pow, 0.0) ** (1.0 / (1.0 + b))
