"""Grains whose regression is analytic: rod and tube, end burner, conical core (exact 3-D regression).
"""

from __future__ import annotations

import numpy as np

from .grain_base import burning_ends


def _step_grid(r_max, steps, n_points):
    """Uniform web grid to r_max plus each burnout web in ``steps`` and a point just past it. [m]"""
    steps = np.asarray([s for s in steps if 0.0 < s < r_max], dtype=float)
    extra = np.concatenate([steps, steps + 1e-9 * r_max])
    return np.unique(np.concatenate([np.linspace(0.0, r_max, int(n_points)), extra]))


def rod_tube_web_max(outer_diameter, core_diameter, rod_diameter, length, support_diameter=0.0,
                     inhibited_ends="neither"):
    """Burnout webs of the tube and of the rod of a rod-and-tube grain, (R_tube, R_rod) [m].

    .. math::
        R_{tube} = \\min\\left(\\frac{D - d_c}{2}, \\frac{L}{k}\\right), \\quad
        R_{rod} = \\min\\left(\\frac{d_r - d_s}{2}, \\frac{L}{k}\\right)

    Parameters
    ----------
    outer_diameter, core_diameter, rod_diameter, length : float
        D, the tube's bore d_c, the rod's diameter d_r, the length L. [m]
    support_diameter : float
        Diameter d_s of the inert support at the rod's centre (0: none). [m]
    inhibited_ends : str
        neither|top|bottom|both.
    """
    k = burning_ends(inhibited_ends)
    axial = length / k if k else np.inf
    return (float(min(0.5 * (outer_diameter - core_diameter), axial)),
            float(min(0.5 * (rod_diameter - support_diameter), axial)))


def rod_tube_burn_area(web, outer_diameter, core_diameter, rod_diameter, length, support_diameter=0.0, segments=1,
                       inhibited_ends="neither"):
    """Burning surface of a rod-and-tube grain S_b(R) [m2] (openMotor's "Rod and Tube").

    Geometry: a BATES tube (outer diameter D, bore d_c) with a rod of propellant (diameter
    d_r < d_c, around an inert support of diameter d_s) on its axis; the annulus between them
    is the port. Burning: the bore outwards, the rod's surface inwards, and the k uninhibited
    end faces of both. Each part burns out on its own (:func:`rod_tube_web_max`).

    .. math::
        S_b = N\\Big[\\pi (d_c + 2R)(L - kR) + k\\frac{\\pi}{4}\\big(D^2 - (d_c + 2R)^2\\big)\\Big]_{R \\le R_{tube}}
            + N\\Big[\\pi (d_r - 2R)(L - kR) + k\\frac{\\pi}{4}\\big((d_r - 2R)^2 - d_s^2\\big)\\Big]_{R \\le R_{rod}}

    Parameters
    ----------
    web : array_like
        Burnt web distance R. [m]
    outer_diameter, core_diameter, rod_diameter, length : float
        D, d_c, d_r, L. [m]
    support_diameter : float
        d_s. [m]
    segments : int
        Number of identical segments N. [-]
    inhibited_ends : str
        neither|top|bottom|both.

    Returns
    -------
    numpy.ndarray
        Burning surface. [m2]
    """
    R = np.asarray(web, dtype=float)
    k = burning_ends(inhibited_ends)
    r_tube, r_rod = rod_tube_web_max(outer_diameter, core_diameter, rod_diameter, length, support_diameter, inhibited_ends)
    dt = core_diameter + 2.0 * R
    dr = rod_diameter - 2.0 * R
    tube = np.pi * dt * (length - k * R) + k * 0.25 * np.pi * (outer_diameter**2 - dt**2)
    rod = np.pi * dr * (length - k * R) + k * 0.25 * np.pi * (dr**2 - support_diameter**2)
    tube = np.where((R > r_tube) | (R < 0.0), 0.0, tube)
    rod = np.where((R > r_rod) | (R < 0.0), 0.0, rod)
    return segments * (tube + rod)


def rod_tube_curve(outer_diameter, core_diameter, rod_diameter, length, support_diameter=0.0, segments=1,
                   inhibited_ends="neither", n_points=200):
    """Design table of a rod-and-tube grain (:func:`rod_tube_burn_area`) to the later burnout.

    Returns
    -------
    web : numpy.ndarray
        R from 0 to max(R_tube, R_rod), with the earlier burnout and a point just past it. [m]
    area : numpy.ndarray
        S_b(R). [m2]
    initial_free_volume : float
        The port, N pi/4 (d_c^2 - d_r^2) L. [m3]
    """
    ends = rod_tube_web_max(outer_diameter, core_diameter, rod_diameter, length, support_diameter, inhibited_ends)
    web = _step_grid(max(ends), ends, n_points)
    area = rod_tube_burn_area(web, outer_diameter, core_diameter, rod_diameter, length, support_diameter, segments,
                              inhibited_ends)
    v0 = segments * 0.25 * np.pi * (core_diameter**2 - rod_diameter**2) * length
    return web, area, float(v0)


def end_burner_burn_area(web, diameter, length):
    """Burning surface of an end burner (cigarette burner) S_b(R) [m2].

    Geometry: a solid cylinder (no port) burning on one end face only, S_b = pi D^2/4 for
    0 <= R <= L (the web is the length), 0 past it.

    Parameters
    ----------
    web : array_like
        Burnt web distance R (the burnt length). [m]
    diameter, length : float
        Grain diameter D and length L. [m]
    """
    R = np.asarray(web, dtype=float)
    return np.where((R > length) | (R < 0.0), 0.0, 0.25 * np.pi * diameter**2)


def end_burner_curve(diameter, length, n_points=2):
    """Design table of an end burner (:func:`end_burner_burn_area`); its free volume is 0 (no port).

    Returns
    -------
    web, area, initial_free_volume
        R from 0 to L [m], S_b [m2], 0.0 [m3].
    """
    web = np.linspace(0.0, length, max(int(n_points), 2))
    return web, end_burner_burn_area(web, diameter, length), 0.0


def _conical_setup(outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends):
    """(Rc, r0, r1, tan a, cos a, narrow end burns, wide end burns) with z from the narrow end."""
    key = str(inhibited_ends).strip().lower()
    burning_ends(key)  # validates
    fwd = key in ("neither", "bottom")
    aft = key in ("neither", "top")
    if forward_core_diameter <= aft_core_diameter:
        r0, r1, narrow, wide = 0.5 * forward_core_diameter, 0.5 * aft_core_diameter, fwd, aft
    else:
        r0, r1, narrow, wide = 0.5 * aft_core_diameter, 0.5 * forward_core_diameter, aft, fwd
    ta = (r1 - r0) / length
    ca = 1.0 / np.sqrt(1.0 + ta * ta)
    return 0.5 * outer_diameter, r0, r1, ta, ca, narrow, wide


def conical_web_max(outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends="neither") -> float:
    """Web at which a conical grain burns out [m] (see :func:`conical_burn_area`).

    .. math::
        R_{max} = \\min\\left(\\frac{R_c - r_0}{\\tan\\alpha\\,[n] + 1/\\cos\\alpha}, \\frac{L}{k}\\right)

    the narrow end of the core reaching the casing ([n] = 1 if the narrow end face burns, then
    that end also recedes) or the burning ends meeting.
    """
    Rc, r0, _, ta, ca, narrow, wide = _conical_setup(outer_diameter, forward_core_diameter, aft_core_diameter, length,
                                                     inhibited_ends)
    k = int(narrow) + int(wide)
    axial = length / k if k else np.inf
    return float(min((Rc - r0) / (ta * narrow + 1.0 / ca), axial))


def conical_burn_area(web, outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends="neither"):
    """Burning surface of a conical grain S_b(R) [m2], exact (the front at distance R from the surfaces).

    Geometry: a cylinder of diameter D = 2 R_c and length L whose core is a cone frustum, radius
    r_0 at the narrow end and r_1 at the wide one (openMotor's forward/aft core diameters),
    half-angle tan(alpha) = (r_1 - r_0)/L. Burning: the conical core and the uninhibited end
    faces. With z from the narrow end, the core at web R is the cone shifted along its normal,

    .. math:: \\rho(z, R) = r_0 + z\\tan\\alpha + R/\\cos\\alpha

    over z_lo <= z <= z_hi (z_lo = R if the narrow face burns, else 0; z_hi = L - R if the wide
    face burns, else L - R sin(alpha), where a torus of radius R round the wide rim closes it up
    to the inhibited face), cut where rho reaches the casing. Then

    .. math::
        S_b = \\frac{2\\pi}{\\cos\\alpha}\\int \\rho\\,dz
            + [n]\\,\\pi (R_c^2 - \\rho(z_{lo})^2)^+ + [w]\\,\\pi (R_c^2 - \\rho(z_{hi})^2)^+
            + [\\bar w]\\,2\\pi R \\int (r_1 + R\\cos\\phi)\\, d\\phi

    the last over 0 <= phi <= alpha where r_1 + R cos(phi) < R_c. openMotor itself grows the core
    diameters by 2 R cos(alpha) (not 2 R / cos(alpha)); the two differ by O(alpha^2) R.
    Zero past :func:`conical_web_max`; equal core diameters give the BATES formula.

    Parameters
    ----------
    web : array_like
        Burnt web distance R. [m]
    outer_diameter : float
        Grain outer diameter D. [m]
    forward_core_diameter, aft_core_diameter : float
        Core diameter at the forward (top) and aft (bottom) end. [m]
    length : float
        Grain length L. [m]
    inhibited_ends : str
        neither|top|bottom|both (top = forward).

    Returns
    -------
    numpy.ndarray
        Burning surface. [m2]
    """
    R = np.asarray(web, dtype=float)
    Rc, r0, r1, ta, ca, narrow, wide = _conical_setup(outer_diameter, forward_core_diameter, aft_core_diameter,
                                                      length, inhibited_ends)
    r_max = conical_web_max(outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends)
    sa = ta * ca
    z_lo = R * narrow
    z_hi = length - R if wide else length - R * sa
    if ta > 0:
        z_cut = (Rc - r0 - R / ca) / ta  # the core meets the casing there
    else:
        z_cut = np.where(r0 + R <= Rc, np.inf, -np.inf)
    b = np.maximum(np.minimum(z_hi, z_cut), z_lo)
    rho_a = r0 + z_lo * ta + R / ca
    rho_b = r0 + b * ta + R / ca
    area = 2.0 * np.pi / ca * 0.5 * (rho_a + rho_b) * (b - z_lo)
    if narrow:
        area = area + np.pi * np.maximum(Rc**2 - rho_a**2, 0.0)
    if wide:
        rho_w = r0 + z_hi * ta + R / ca
        area = area + np.pi * np.maximum(Rc**2 - rho_w**2, 0.0) * (z_hi >= z_lo)
    elif ta > 0:
        alpha = np.arctan(ta)
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(R > 0, (Rc - r1) / np.where(R > 0, R, 1.0), np.inf)
        phi_lo = np.where(c >= 1.0, 0.0, np.arccos(np.clip(c, -1.0, 1.0)))  # r1 + R cos(phi) < Rc for phi > phi_lo
        phi_lo = np.minimum(phi_lo, alpha)
        area = area + 2.0 * np.pi * R * (r1 * (alpha - phi_lo) + R * (np.sin(alpha) - np.sin(phi_lo)))
    return np.where((R > r_max) | (R < 0.0), 0.0, area)


def conical_curve(outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends="neither",
                  n_points=400):
    """Design table of a conical grain (:func:`conical_burn_area`) from R = 0 to burnout.

    Returns
    -------
    web : numpy.ndarray
        R. [m]
    area : numpy.ndarray
        S_b(R). [m2]
    initial_free_volume : float
        The frustum, pi L (r_0^2 + r_0 r_1 + r_1^2)/3. [m3]
    """
    r_max = conical_web_max(outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends)
    Rc, r0, r1, ta, ca, narrow, wide = _conical_setup(outer_diameter, forward_core_diameter, aft_core_diameter,
                                                      length, inhibited_ends)
    # kinks: the wide end of the core reaching the casing, the torus starting to be cut
    kinks = [(Rc - r1) * ca, Rc - r1, (Rc - r1) / (1.0 / ca - ta) if wide and ta < 1.0 / ca else 0.0]
    web = _step_grid(r_max, kinks, n_points)
    area = conical_burn_area(web, outer_diameter, forward_core_diameter, aft_core_diameter, length, inhibited_ends)
    v0 = np.pi * length * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0
    return web, area, float(v0)
