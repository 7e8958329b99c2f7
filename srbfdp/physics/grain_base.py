"""Grain geometry, the base of :mod:`.grain`: BATES analytically, and the regression map of any
2-D port (rasterised over the grain diameter, the signed distance from the port boundary as the
web at which each point burns, the burning perimeter from the contour at web R; see
:mod:`.grain` for the whole picture). Pure, SI, vectorised over the web.
"""

from __future__ import annotations

import numpy as np

#: Accepted spellings of the inhibited ends -> number of ends that burn.
_BURNING_ENDS = {"neither": 2, "top": 1, "bottom": 1, "both": 0}

#: Pixels over the grain diameter of the regression map (openMotor's ``mapDim``).
MAP_DIM_DEFAULT = 750

#: Margin of the map beyond the casing. [pixel]
MAP_PAD = 4


def burning_ends(inhibited_ends: str) -> int:
    """Number of end faces that burn, k in {0, 1, 2}, for ``inhibited_ends`` neither|top|bottom|both."""
    key = str(inhibited_ends).strip().lower()
    if key not in _BURNING_ENDS:
        raise ValueError(
            f"inhibited_ends {inhibited_ends!r} is not one of: {', '.join(_BURNING_ENDS)}"
        )
    return _BURNING_ENDS[key]


def bates_web_max(outer_diameter: float, core_diameter: float, length: float, inhibited_ends: str = "neither") -> float:
    """Web at which a BATES segment burns out [m].

    .. math:: R_{max} = \\min\\left(\\frac{D - d_c}{2}, \\frac{L}{k}\\right)

    the core reaching the casing or the burning ends (k of them, each regressing at the burn
    rate) meeting, whichever comes first (L/k is infinite for k = 0).

    Parameters
    ----------
    outer_diameter : float
        Grain outer diameter D. [m]
    core_diameter : float
        Initial core diameter d_c. [m]
    length : float
        Segment length L. [m]
    inhibited_ends : str
        neither|top|bottom|both.
    """
    k = burning_ends(inhibited_ends)
    radial = 0.5 * (outer_diameter - core_diameter)
    axial = length / k if k else np.inf
    return float(min(radial, axial))


def bates_burn_area(web, outer_diameter, core_diameter, length, segments=1, inhibited_ends="neither"):
    """Burning surface of a BATES grain S_b(R) [m2].

    .. math::
        S_b = N \\left[ \\pi (d_c + 2R)(L - kR)
              + k \\frac{\\pi}{4}\\left(D^2 - (d_c + 2R)^2\\right) \\right],
        \\quad 0 \\le R \\le R_{max}

    and 0 past the burnout web R_max (:func:`bates_web_max`). At R = R_max the value is the
    limit from below, so a table that ends there holds the last burning area.

    Parameters
    ----------
    web : array_like
        Burnt web distance R. [m]
    outer_diameter : float
        Grain outer diameter D. [m]
    core_diameter : float
        Initial core diameter d_c. [m]
    length : float
        Length of one segment L. [m]
    segments : int
        Number of identical segments N. [-]
    inhibited_ends : str
        neither|top|bottom|both: which end faces do not burn (k = 2, 1, 1, 0 burning ends).

    Returns
    -------
    numpy.ndarray
        Burning surface. [m2]
    """
    R = np.asarray(web, dtype=float)
    k = burning_ends(inhibited_ends)
    d = core_diameter + 2.0 * R
    core = np.pi * d * (length - k * R)
    ends = k * 0.25 * np.pi * (outer_diameter**2 - d**2)
    r_max = bates_web_max(outer_diameter, core_diameter, length, inhibited_ends)
    area = segments * (core + ends)
    return np.where((R > r_max) | (R < 0.0), 0.0, area)


def bates_curve(outer_diameter, core_diameter, length, segments=1, inhibited_ends="neither", n_points=200):
    """Design table ``(web, area)`` of a BATES grain from R = 0 to burnout, :func:`bates_burn_area`.

    Parameters
    ----------
    outer_diameter, core_diameter, length : float
        D, d_c and the segment length L. [m]
    segments : int
        Number of segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points : int
        Points of the table (S_b is quadratic in R, so the linear table error is tiny). [-]

    Returns
    -------
    web : numpy.ndarray
        R from 0 to R_max. [m]
    area : numpy.ndarray
        S_b(R). [m2]
    """
    r_max = bates_web_max(outer_diameter, core_diameter, length, inhibited_ends)
    web = np.linspace(0.0, r_max, int(n_points))
    return web, bates_burn_area(web, outer_diameter, core_diameter, length, segments, inhibited_ends)


def bates_free_volume(core_diameter, length, segments=1) -> float:
    """Initial free volume of the ports of a BATES grain [m3], V0 = N pi/4 d_c^2 L (no gap between segments)."""
    return float(segments * 0.25 * np.pi * core_diameter**2 * length)


# ---------------------------------------------------------------------------------------------
# Map-based (fast-marching-like) regression of an arbitrary 2D port
# ---------------------------------------------------------------------------------------------


def map_grid(map_dim: int):
    """Pixel-centre coordinates of the regression map, lengths in units of the grain radius.

    ``map_dim`` pixels span the grain diameter [-1, 1]; the map has :data:`MAP_PAD` extra pixels
    on each side so that contours at the casing wall are not cut by the map's edge.

    Returns
    -------
    X, Y : numpy.ndarray
        Shape ``(map_dim + 2 MAP_PAD,) * 2``. [-]
    h : float
        Pixel size. [-]
    """
    h = 2.0 / map_dim
    c = -1.0 + h * (np.arange(-MAP_PAD, map_dim + MAP_PAD) + 0.5)
    X, Y = np.meshgrid(c, c, indexing="xy")
    return X, Y, h


def finocyl_port_mask(X, Y, core_radius, fin_count=0, fin_width=0.0, fin_length=0.0):
    """Boolean port of a finocyl on a map, lengths normalised by the grain radius.

    openMotor's definition: a circular core of radius r_c plus ``fin_count`` straight fins equally
    spaced in angle, each of full width ``fin_width`` and running from the axis out to
    r_c + ``fin_length`` (the fin length is what protrudes beyond the core surface).

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    core_radius, fin_width, fin_length : float
        Core radius, fin width, fin protrusion beyond the core. [-]
    fin_count : int
        Number of fins. [-]
    """
    port = X**2 + Y**2 < core_radius**2
    tip = core_radius + fin_length
    for i in range(int(fin_count)):  # loop over fins, a handful
        th = 2.0 * np.pi * i / fin_count
        along = np.cos(th) * X + np.sin(th) * Y
        across = -np.sin(th) * X + np.cos(th) * Y
        port |= (np.abs(across) < 0.5 * fin_width) & (along > 0.0) & (along < tip)
    return port


def port_regression(port):
    """Signed distance from the boundary of a rasterised port, in pixels (> 0 in propellant).

    With a constant burn rate the front reaches a point of the propellant at the web equal to its
    distance from the initial port boundary (the Eikonal solution that fast marching computes).
    ``edt(~port) - edt(port)`` measures from pixel centres; the boundary lies half a pixel from
    the last port pixel and the first propellant pixel, hence the half-pixel shift.

    Parameters
    ----------
    port : numpy.ndarray of bool
        True where the map is open (port). [-]

    Returns
    -------
    numpy.ndarray
        Signed distance. [pixel]
    """
    from scipy.ndimage import distance_transform_edt

    port = np.asarray(port, dtype=bool)
    sd = distance_transform_edt(~port) - distance_transform_edt(port)
    return np.where(sd > 0, sd - 0.5, sd + 0.5)


def finocyl_distance(X, Y, core_radius, fin_count=0, fin_width=0.0, fin_length=0.0):
    r"""Exact signed distance from the port of a finocyl (> 0 in propellant), same units as X, Y.

    The distance to a union of shapes is the smallest distance to any of them, so outside the
    port (where the front travels) this is exact; inside it only has to change sign.

    .. math:: d = \min\left(\sqrt{x^2+y^2} - r_c,\; \min_i d_{box,i}\right)

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    core_radius, fin_width, fin_length : float
        Core radius, full fin width, fin protrusion beyond the core (see :func:`finocyl_port_mask`). [-]
    fin_count : int
        Number of fins. [-]
    """
    d = np.hypot(X, Y) - core_radius
    half = 0.5 * (core_radius + fin_length)
    for i in range(int(fin_count)):  # loop over fins, a handful
        th = 2.0 * np.pi * i / fin_count
        along = np.cos(th) * X + np.sin(th) * Y
        across = -np.sin(th) * X + np.cos(th) * Y
        qx = np.abs(along - half) - half
        qy = np.abs(across) - 0.5 * fin_width
        box = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)
        d = np.minimum(d, box)
    return d


def _contour_length_inside(gen, level: float, inside_radius: float) -> float:
    """Length of the level contour whose segments have their midpoints within ``inside_radius``."""
    total = 0.0
    for line in gen.lines(level):  # a few polylines per level
        if len(line) < 2:
            continue
        seg = np.diff(line, axis=0)
        mid = 0.5 * (line[1:] + line[:-1])
        keep = np.hypot(mid[:, 0], mid[:, 1]) < inside_radius
        total += float(np.sum(np.hypot(seg[keep, 0], seg[keep, 1])))
    return total


def port_curve(port, outer_diameter, length, segments=1, inhibited_ends="neither", n_points=200, port_area=None,
               wall_margin=0.0):
    """Design table of a grain with an arbitrary 2D port from its port map.

    .. math::
        S_b(R) = N\\left[P(R)\\,(L - kR) + k\\,(A_c - A_p(R))\\right], \\quad
        A_p(R) = A_p(0) + \\int_0^R P\\, dR'

    P(R) is the length of the R-contour of the regression map inside the casing, A_c = pi D^2/4
    the casing cross-section, A_p the port area. Burnout when the front has swept the whole
    cross-section or the burning ends meet (R = L/k).

    Parameters
    ----------
    port : numpy.ndarray
        Square map over the grain diameter, pixel centres as in :func:`map_grid`: either a bool
        port mask (True = open, e.g. :func:`finocyl_port_mask`), regressed with
        :func:`port_regression`, or a float signed distance from the port boundary in units of
        the grain radius (> 0 in propellant, e.g. :func:`finocyl_distance`).
    outer_diameter : float
        Grain outer diameter D. [m]
    length : float
        Segment length L. [m]
    segments : int
        Number of identical segments N. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points : int
        Points of the table. [-]
    port_area : float or None, optional
        A_p(0) of one segment when known exactly (plane geometry); None counts the map's
        pixels in the port. [m2]
    wall_margin : float, optional
        openMotor's casting-tube convention (docs/model.md Eq. 39): contour within this distance
        of the casing does not count in the burning perimeter P of the core surface (the port
        area still grows with the whole contour). 0 counts all of it. [-] (grain radius = 1)

    Returns
    -------
    web : numpy.ndarray
        R from 0 to burnout. [m]
    area : numpy.ndarray
        S_b(R). [m2]
    initial_free_volume : float
        N A_p(0) L. [m3]
    """
    import contourpy

    port = np.asarray(port)
    map_dim = port.shape[0] - 2 * MAP_PAD
    X, Y, h = map_grid(map_dim)
    inside = X**2 + Y**2 <= 1.0
    scale = 0.5 * outer_diameter  # map unit -> m
    if port.dtype == bool:
        dist = port_regression(port) * h  # [-], grain radius = 1
    else:
        dist = port.astype(float)
    k = burning_ends(inhibited_ends)
    # the cross-section is swept when the front reaches the last point of the casing wall
    from scipy.ndimage import map_coordinates

    th = np.linspace(0.0, 2.0 * np.pi, 8 * map_dim, endpoint=False)
    idx = (np.vstack([np.sin(th), np.cos(th)]) + 1.0) / h - 0.5 + MAP_PAD  # (row = y, col = x)
    web_radial = float(max(map_coordinates(dist, idx, order=1, mode="nearest").max(), dist[inside].max()))
    web_axial = (length / k) / scale if k else np.inf
    r_end = min(web_radial, web_axial)
    levels = np.linspace(0.0, r_end, int(n_points))
    gen = contourpy.contour_generator(X, Y, dist, name="serial")
    perim = np.array([_contour_length_inside(gen, lv, 1.0) for lv in levels])  # loop over web levels
    if wall_margin > 0.0:
        burning = np.array([_contour_length_inside(gen, lv, 1.0 - wall_margin) for lv in levels])
        # the grain is burned out once the whole contour lies in the margin (what is left is a
        # sliver along the casing, whose faces would burn at ambient pressure): the table ends there
        last = int(np.flatnonzero(burning > 0.0)[-1]) + 1 if np.any(burning > 0.0) else len(levels)
        if last < len(levels):
            levels, perim, burning = levels[:last], perim[:last], burning[:last]
            r_end = float(levels[-1])
    else:
        burning = perim
    # Ends of the table by linear extrapolation of the perimeter: at the casing wall the contour
    # leaves the map's circle (the limit from below is wanted), and the zero level of a
    # rasterised mask follows the pixel staircase (about 3 % too long).
    for pr in (perim, burning) if burning is not perim else (perim,):
        if r_end == web_radial and len(levels) > 3:
            pr[-1] = max(0.0, 2.0 * pr[-2] - pr[-3])
        if port.dtype == bool and len(levels) > 3:
            pr[0] = max(0.0, 2.0 * pr[1] - pr[2])
    if port_area is None:
        a_port0 = float(np.count_nonzero((dist < 0.0) & inside)) * h * h
    else:
        a_port0 = float(port_area) / scale**2
    a_port = a_port0 + np.concatenate(([0.0], np.cumsum(0.5 * (perim[1:] + perim[:-1]) * np.diff(levels))))
    a_case = np.pi
    a_port = np.minimum(a_port, a_case)
    R = levels * scale
    area = segments * (burning * scale * (length - k * R) + k * (a_case - a_port) * scale**2)
    v0 = segments * a_port0 * scale**2 * length
    return R, np.maximum(area, 0.0), float(v0)


def finocyl_curve(
    outer_diameter,
    core_diameter,
    length,
    fin_count=0,
    fin_width=0.0,
    fin_length=0.0,
    segments=1,
    inhibited_ends="neither",
    n_points=200,
    map_dim=MAP_DIM_DEFAULT,
    wall_margin=0.0,
):
    """Design table of a finocyl grain (openMotor definition, :func:`finocyl_port_mask`).

    Parameters
    ----------
    outer_diameter : float
        Grain outer diameter D. [m]
    core_diameter : float
        Core diameter d_c. [m]
    length : float
        Segment length L. [m]
    fin_count : int
        Number of fins. [-]
    fin_width : float
        Full width of a fin. [m]
    fin_length : float
        How far a fin protrudes beyond the core surface. [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points : int
        Points of the table. [-]
    map_dim : int
        Pixels of the regression map over the grain diameter. [-]
    wall_margin : float
        See :func:`port_curve` (:func:`openmotor_wall_margin` for a ``.ric``). [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = finocyl_distance(X, Y, 0.5 * core_diameter / r, fin_count, fin_width / r, fin_length / r)
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points, wall_margin=wall_margin)


def openmotor_wall_margin(map_dim: int) -> float:
    """openMotor's casting-tube margin in grain radii (docs/model.md Eq. 39) [-].

    openMotor drops the contour points closer than 3 pixels to the edge of its ``map_dim``
    map, whose pixel centres span the diameter: a circle of (map_dim/2 - 3) pixels against the
    casing's (map_dim - 1)/2, i.e. a margin of 5/(map_dim - 1) grain radii.
    """
    return 5.0 / (int(map_dim) - 1.0)


def combine_curves(curves, n_points=400, functions=None):
    """Sum of several grains' S_b(R) on one web grid; each grain burns out on its own.

    .. math:: S_b(R) = \\sum_i f_i(R), \\quad f_i(R) = 0 \\text{ for } R > R_{max,i}

    The grid is uniform up to the largest burnout web, plus each grain's burnout web and a
    point just past it, so the drop at a grain's burnout stays a step in the linear table.

    Parameters
    ----------
    curves : sequence of (web, area)
        Each grain's table. [m], [m2]
    n_points : int
        Points of the uniform part of the grid. [-]
    functions : sequence of callables or None, optional
        Per grain, ``f(R) -> S_b`` [m2] to evaluate exactly on the common grid (e.g. the BATES
        formula) instead of interpolating that grain's table; None entries interpolate.

    Returns
    -------
    web, area : numpy.ndarray
        The motor's table. [m], [m2]
    """
    ends = np.array([float(w[-1]) for w, _ in curves])
    r_max = float(ends.max())
    eps = 1e-9 * r_max
    extra = np.concatenate([ends, ends[ends < r_max] + eps])
    inner = [np.asarray(w, dtype=float) for w, _ in curves]
    web = np.unique(np.concatenate([np.linspace(0.0, r_max, int(n_points)), extra] + inner))
    web = web[web <= r_max]
    area = np.zeros_like(web)
    functions = list(functions) if functions is not None else [None] * len(curves)
    for (w, a), end, f in zip(curves, ends, functions):  # loop over grains
        s = np.interp(web, w, a) if f is None else f(np.minimum(web, end))
        area += np.where(web > end, 0.0, s)
    return web, area

