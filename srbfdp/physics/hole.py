"""Case-breach hole geometry: area, inverse, wetted perimeter (docs/model.md 'Hole growth', Eq. 18).

Two site geometries (:class:`srbfdp.motor.FaultSite`):

- ``circular`` (side wall): s_h = pi R_h^2, capped at ``max_radius`` when the site has one.
- ``disk_edge`` (Eq. 18): a leak at the rim of a closure disk of radius R_d growing as a
  circle of radius R_h centred on the rim; s_h is the part of the disk the hole covers,
  x = R_h/R_d in [0, 2], saturating at pi R_d^2.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import DesignError
from ..motor import FaultSite


def circular_area(radius):
    """Area of a circular hole, s_h = pi R_h^2 (docs/model.md, 'circular').

    Parameters
    ----------
    radius : array_like
        Hole radius R_h. [m]

    Returns
    -------
    ndarray
        Hole area. [m2]
    """
    r = np.asarray(radius, dtype=float)
    return np.pi * r * r


def _psi_minus_sin(psi):
    """psi - sin(psi) without cancellation (Taylor series below 0.25, ~1e-16 relative)."""
    psi = np.asarray(psi, dtype=float)
    p2 = psi * psi
    # psi^3/3! - psi^5/5! + ... (Horner, terms to psi^15)
    series = 1.0 - p2 / 210.0
    for d in (156.0, 110.0, 72.0, 42.0, 20.0):
        series = 1.0 - p2 / d * series
    series = psi * p2 / 6.0 * series
    return np.where(psi < 0.25, series, psi - np.sin(psi))


def _lens_fraction(x):
    """Covered fraction a = s_h/(pi R_d^2) of the disk at x = R_h/R_d in [0, 2] (Eq. 18).

    Eq. 18 rewritten without its pi - pi cancellation at small x: with
    psi = 2 arcsin(x/2), pi - 2 arccos(x/2) = psi and x sqrt(1 - x^2/4) = sin(psi), so
    s_h/R_d^2 = x^2 arccos(x/2) + (psi - sin psi), a sum of two non-negative terms.
    """
    psi = 2.0 * np.arcsin(np.clip(0.5 * x, 0.0, 1.0))
    return (x * x * np.arccos(np.clip(0.5 * x, 0.0, 1.0)) + _psi_minus_sin(psi)) / np.pi


def disk_edge_area(radius, disk_radius):
    """Area of the disk covered by a hole centred on its rim (Eq. 18, docs/model.md 'disk_edge').

    .. math:: s_h = R_d^2 \\left[\\pi - (2 - x^2)\\arccos(x/2) - x\\sqrt{1 - x^2/4}\\right],
              \\quad x = R_h/R_d \\in [0, 2]

    (the circle-circle intersection area with centre distance R_d); x is clipped to [0, 2],
    so the area is 0 for R_h <= 0 and pi R_d^2 for R_h >= 2 R_d.

    Parameters
    ----------
    radius : array_like
        Hole radius R_h. [m]
    disk_radius : float or array_like
        Closure disk radius R_d, > 0. [m]

    Returns
    -------
    ndarray
        Hole area s_h. [m2]
    """
    rd = np.asarray(disk_radius, dtype=float)
    x = np.clip(np.asarray(radius, dtype=float) / rd, 0.0, 2.0)
    return np.pi * rd * rd * _lens_fraction(x)


def disk_edge_perimeter(radius, disk_radius):
    """Wetted perimeter of the lens-shaped disk_edge hole.

    The lens is bounded by the arc of the hole circle inside the disk (half-angle arccos(x/2)
    at the hole centre) and the arc of the disk rim inside the hole (half-angle 2 arcsin(x/2)
    at the disk centre):

    .. math:: P = 2 R_h \\arccos(x/2) + 4 R_d \\arcsin(x/2)

    P -> (pi + 2) R_h for a small hole (a half disk) and 2 pi R_d at x = 2.

    Parameters
    ----------
    radius : array_like
        Hole radius R_h. [m]
    disk_radius : float or array_like
        Closure disk radius R_d. [m]

    Returns
    -------
    ndarray
        Perimeter. [m]
    """
    rd = np.asarray(disk_radius, dtype=float)
    x = np.clip(np.asarray(radius, dtype=float) / rd, 0.0, 2.0)
    return rd * (2.0 * x * np.arccos(0.5 * x) + 4.0 * np.arcsin(0.5 * x))


def _disk_radius(site: FaultSite) -> float:
    if not site.disk_radius or site.disk_radius <= 0.0:
        raise DesignError(f"fault site {site.name!r} has geometry disk_edge but no positive disk_radius",
                          field=f"fault_sites.{site.name}.disk_radius")
    return float(site.disk_radius)


def hole_area(site: FaultSite, radius):
    """Hole area s_h(R_h) of a fault site, dispatching on its geometry (Eq. 18).

    Parameters
    ----------
    site : FaultSite
        ``circular`` (capped at ``max_radius`` if set) or ``disk_edge`` (needs ``disk_radius``).
    radius : array_like
        Hole radius R_h; negative radii give area 0. [m]

    Returns
    -------
    ndarray
        Hole area. [m2]
    """
    r = np.maximum(np.asarray(radius, dtype=float), 0.0)
    if site.geometry == "disk_edge":
        return disk_edge_area(r, _disk_radius(site))
    if site.geometry == "circular":
        if site.max_radius:
            r = np.minimum(r, site.max_radius)
        return circular_area(r)
    raise DesignError(f"unknown fault site geometry {site.geometry!r} (known: circular, disk_edge)",
                      field=f"fault_sites.{site.name}.geometry")


_N_TAB = 20001


def _one_minus_fraction_theta(th):
    """1 - a as a function of theta = arccos(x/2): (sin 2th - 2 th cos 2th)/pi, series at small th."""
    th = np.asarray(th, dtype=float)
    t2 = th * th
    series = (8.0 / (3.0 * np.pi)) * th * t2 * (1.0 - 0.4 * t2 * (1.0 - t2 / 7.0 * (1.0 - t2 / 12.0)))
    return np.where(th < 0.05, series, (np.sin(2.0 * th) - 2.0 * th * np.cos(2.0 * th)) / np.pi)


@lru_cache(maxsize=1)
def _lens_inverse_tables():
    """Uniform tables for inverting a(x) in variables in which the inverse is smooth.

    Small holes: a = x^2/2 - x^3/(3 pi) + ..., so x is analytic in v = sqrt(a).
    Nearly saturated: with theta = arccos(x/2), 1 - a = (8/(3 pi)) theta^3 (1 - (2/5) theta^2 ...),
    so theta is analytic in w = (1 - a)^(1/3). Each table is uniform in its variable.
    """
    x = np.linspace(0.0, 2.0, 400001)
    v_nodes = np.linspace(0.0, np.sqrt(0.6), _N_TAB)  # low branch, a in [0, 0.6]
    x_nodes = np.interp(v_nodes, np.sqrt(_lens_fraction(x)), x)
    th = np.linspace(0.0, np.pi / 2.0, 400001)
    w_nodes = np.linspace(0.0, np.cbrt(0.6), _N_TAB)  # high branch, a in [0.4, 1]
    th_nodes = np.interp(w_nodes, np.cbrt(_one_minus_fraction_theta(th)), th)
    for _ in range(2):  # polish the nodes to rounding
        x_nodes = _newton_low(x_nodes, v_nodes)
        th_nodes = _newton_high(th_nodes, w_nodes)
    return v_nodes, x_nodes, w_nodes, th_nodes


def _newton_low(x, v):
    """Newton step on sqrt(a(x)) = v; d sqrt(a)/dx = a'(x)/(2 sqrt a) -> 1/sqrt(2) at x = 0."""
    sa = np.sqrt(_lens_fraction(x))
    da = 2.0 * x * np.arccos(np.clip(0.5 * x, 0.0, 1.0)) / np.pi
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(sa > 0.0, da / (2.0 * sa), np.sqrt(0.5))
    return np.clip(x - (sa - v) / d, 0.0, 2.0)


def _newton_high(th, w):
    """Newton step on (1 - a(theta))^(1/3) = w; the slope -> (8/(3 pi))^(1/3) at theta = 0."""
    b = _one_minus_fraction_theta(th)
    cb = np.cbrt(b)
    db = 4.0 * th * np.sin(2.0 * th) / np.pi
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(cb > 0.0, db / (3.0 * cb * cb), np.cbrt(8.0 / (3.0 * np.pi)))
    return np.clip(th - (cb - w) / d, 0.0, np.pi / 2.0)


def _uniform_interp(q, nodes, values):
    dq = nodes[1] - nodes[0]
    f = np.clip((q - nodes[0]) / dq, 0.0, len(nodes) - 1.0)
    i = np.minimum(f.astype(np.intp), len(nodes) - 2)
    w = f - i
    return values[i] * (1.0 - w) + values[i + 1] * w


def _lens_x_from_fraction(a):
    """Inverse of the covered fraction: x = R_h/R_d from a = s_h/(pi R_d^2) in [0, 1]."""
    v_nodes, x_nodes, w_nodes, th_nodes = _lens_inverse_tables()
    a = np.clip(a, 0.0, 1.0)
    x = np.empty(a.shape)
    lo = a < 0.5
    v = np.sqrt(a[lo])
    x[lo] = _newton_low(_uniform_interp(v, v_nodes, x_nodes), v)
    hi = ~lo
    w = np.cbrt(1.0 - a[hi])
    x[hi] = 2.0 * np.cos(_newton_high(_uniform_interp(w, w_nodes, th_nodes), w))
    return np.where(a <= 0.0, 0.0, np.where(a >= 1.0, 2.0, x))


def hole_radius_from_area(site: FaultSite, area):
    """Hole radius R_h from the hole area s_h, the inverse of :func:`hole_area` (vectorised).

    ``circular``: R_h = sqrt(s_h/pi); areas above the site's max area return ``max_radius``.
    ``disk_edge``: a(x) = s_h/(pi R_d^2) is monotonic on x in [0, 2]; it is inverted by linear
    interpolation in tables uniform in sqrt(a) (a < 1/2) and in (1 - a)^(1/3) (a >= 1/2), the
    variables in which the inverse is smooth, then one Newton step in the same variable
    (relative error ~1e-15 except near saturation, where the input 1 - a itself cancels).
    Areas at or above pi R_d^2 return 2 R_d. Negative areas (Algorithm C can give s_h < 0 for
    a burning-area anomaly) return radius 0; NaN stays NaN.

    Parameters
    ----------
    site : FaultSite
        The fault site.
    area : array_like
        Hole area s_h. [m2]

    Returns
    -------
    ndarray
        Hole radius R_h. [m]
    """
    s = np.asarray(area, dtype=float)
    nan = np.isnan(s)
    s = np.where(nan, 0.0, np.maximum(s, 0.0))
    if site.geometry == "disk_edge":
        rd = _disk_radius(site)
        r = rd * _lens_x_from_fraction(s / (np.pi * rd * rd))
    elif site.geometry == "circular":
        r = np.sqrt(s / np.pi)
        if site.max_radius:
            r = np.minimum(r, site.max_radius)
    else:
        raise DesignError(f"unknown fault site geometry {site.geometry!r} (known: circular, disk_edge)",
                          field=f"fault_sites.{site.name}.geometry")
    return np.where(nan, np.nan, r)


def hydraulic_diameter(site: FaultSite, radius):
    """Hydraulic diameter D_h = 4 s_h / P of the hole, the length in the Bartz/Dittus-Boelter h_g.

    ``circular``: D_h = 2 R_h (also above a ``max_radius`` cap, where it is 2 max_radius).
    ``disk_edge``: D_h = 4 s_h / P with P the lens perimeter (:func:`disk_edge_perimeter`);
    this is our choice for the non-circular hole (docs/model.md asks to state it): D_h ->
    2 pi R_h/(pi + 2) ~ 1.22 R_h for a small hole and 2 R_d at saturation. Zero radius gives 0.

    Parameters
    ----------
    site : FaultSite
        The fault site.
    radius : array_like
        Hole radius R_h. [m]

    Returns
    -------
    ndarray
        Hydraulic diameter. [m]
    """
    r = np.maximum(np.asarray(radius, dtype=float), 0.0)
    if site.geometry == "circular":
        if site.max_radius:
            r = np.minimum(r, site.max_radius)
        return 2.0 * r
    if site.geometry == "disk_edge":
        rd = _disk_radius(site)
        perim = disk_edge_perimeter(r, rd)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = 4.0 * disk_edge_area(r, rd) / perim
        return np.where(perim > 0.0, d, 0.0)
    raise DesignError(f"unknown fault site geometry {site.geometry!r} (known: circular, disk_edge)",
                      field=f"fault_sites.{site.name}.geometry")
