"""Burn law consequences: quasi-steady chamber pressure and the burned web (docs/model.md, LDPM; Algorithm C).

The burn-rate law itself lives on :class:`srbfdp.motor.BurnRateLaw` (``rate``, ``coefficients``).
Tab ranges follow that class: tab i applies for ``p_min,i <= p < p_min,i+1``, the first tab
below its range and the last tab above it (``p_max`` is not used to choose a tab).
"""

from __future__ import annotations

import numpy as np

from ..motor import BurnRateLaw


def cumtrapz(y, x):
    """Cumulative trapezoid integral of y over x, starting at 0 (same length as x)."""
    y = np.asarray(y, dtype=float)
    x = np.asarray(x, dtype=float)
    out = np.empty(np.broadcast(y, x).shape, dtype=float)
    out[..., 0] = 0.0
    np.cumsum(0.5 * (y[..., 1:] + y[..., :-1]) * np.diff(x), axis=-1, out=out[..., 1:])
    return out


def quasi_steady_pressure(burn_area, throat_area, burn_rate_law: BurnRateLaw, density, cstar):
    """Quasi-steady chamber pressure (docs/model.md, 'Quasi-steady limit' of Eq. 9, rho << rho_p).

    Mass generated equals mass discharged, rho_p S_b r_b(p) = p s_et / c*, so for one tab
    (r_b = a p^n, a = a_ref / p_ref^n):

    .. math:: p = \\left(\\frac{a \\rho_p c^* S_b}{s_{et}}\\right)^{1/(1-n)}

    For a piecewise law every tab's root is computed and, per sample, the lowest
    self-consistent one is returned: the root of tab i when it lies in that tab's own range.
    When no tab's root lies in its range, the balance g(p) = K r_b(p) - p (K = rho_p c* S_b /
    s_et) jumps from + to - at a tab boundary (a discontinuous law) and that boundary pressure
    is returned. g > 0 just above 0 and g < 0 at large p (n < 1), so one of the two always
    exists; the lowest crossing is the one a motor reaches from ignition.

    Parameters
    ----------
    burn_area : array_like
        Burning surface S_b; <= 0 gives 0 pressure. [m2]
    throat_area : array_like
        Effective discharge area s_et = s_t + s_h, > 0. [m2]
    burn_rate_law : BurnRateLaw
        Burn-rate law (single or piecewise).
    density : float
        Propellant density rho_p. [kg/m3]
    cstar : float or array_like
        Characteristic velocity c*. [m/s]

    Returns
    -------
    ndarray
        Chamber pressure (absolute; the caller adds nothing for ambient). [Pa]
    """
    sb = np.maximum(np.asarray(burn_area, dtype=float), 0.0)
    st = np.asarray(throat_area, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        K = density * np.asarray(cstar, dtype=float) * sb / st
    K = np.asarray(K, dtype=float)
    tabs = burn_rate_law.tabs
    a = np.array([t.a_ref / t.p_ref**t.n for t in tabs])
    n = np.array([t.n for t in tabs])
    shape = (len(tabs),) + (1,) * K.ndim
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        roots = (a.reshape(shape) * K[None, ...]) ** (1.0 / (1.0 - n.reshape(shape)))
    if len(tabs) == 1:
        p = roots[0]
    else:
        edges = np.array([t.p_min for t in tabs[1:]])  # boundary j sits between tab j and j+1
        lower = np.concatenate(([-np.inf], edges)).reshape(shape)
        upper = np.concatenate((edges, [np.inf])).reshape(shape)
        consistent = (roots >= lower) & (roots < upper)
        eb = edges.reshape((len(edges),) + (1,) * K.ndim)
        bracket = (roots[:-1] >= eb) & (roots[1:] < eb)
        # interleave in increasing pressure: tab 0, boundary 1, tab 1, boundary 2, ..., tab T-1
        T = len(tabs)
        cand = np.empty((2 * T - 1,) + K.shape)
        hit = np.empty((2 * T - 1,) + K.shape, dtype=bool)
        cand[0::2] = roots
        hit[0::2] = consistent
        cand[1::2] = np.broadcast_to(eb, (T - 1,) + K.shape)
        hit[1::2] = bracket
        first = np.argmax(hit, axis=0)
        p = np.take_along_axis(cand, first[None, ...], axis=0)[0]
        p = np.where(hit.any(axis=0), p, roots[-1])
    return np.where(sb > 0.0, p, 0.0)


def web_from_pressure(time, pressure, burn_rate_law: BurnRateLaw):
    """Burned web from a pressure trace, R(t) = integral_t0^t r_b(p) dt (Algorithm C step 2).

    Cumulative trapezoid rule on the samples, R(t0) = 0. Negative pressures burn at rate 0.

    Parameters
    ----------
    time : array_like
        Sample times, increasing. [s]
    pressure : array_like
        Chamber pressure at those times. [Pa]
    burn_rate_law : BurnRateLaw
        Burn-rate law r_b(p).

    Returns
    -------
    ndarray
        Web burned R(t). [m]
    """
    rb = burn_rate_law.rate(np.maximum(np.asarray(pressure, dtype=float), 0.0))
    return cumtrapz(rb, time)
