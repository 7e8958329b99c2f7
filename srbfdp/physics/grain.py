"""Grain geometry: the design curve S_b = f(R) of a grain from its shape (MODEL.md: V = V0 + int f dR).

Two families:

- BATES (cylindrical core, optionally inhibited ends), analytic.
- Any 2D port (finocyl, or a circular core as a check) through a regression map: the port is
  rasterised on a square map over the grain diameter (openMotor's approach, 750 pixels), the
  signed Euclidean distance from the port boundary (``scipy.ndimage.distance_transform_edt``)
  is the web at which each point burns, the burning perimeter at web R is the length of the
  R-contour inside the casing (marching squares, ``contourpy``) and the port area follows from
  integrating the perimeter.

All functions are pure, SI, and take arrays of web where that makes sense.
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


def port_curve(port, outer_diameter, length, segments=1, inhibited_ends="neither", n_points=200, port_area=None):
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
    # Ends of the table by linear extrapolation of the perimeter: at the casing wall the contour
    # leaves the map's circle (the limit from below is wanted), and the zero level of a
    # rasterised mask follows the pixel staircase (about 3 % too long).
    if r_end == web_radial and len(levels) > 3:
        perim[-1] = max(0.0, 2.0 * perim[-2] - perim[-3])
    if port.dtype == bool and len(levels) > 3:
        perim[0] = max(0.0, 2.0 * perim[1] - perim[2])
    if port_area is None:
        a_port0 = float(np.count_nonzero((dist < 0.0) & inside)) * h * h
    else:
        a_port0 = float(port_area) / scale**2
    a_port = a_port0 + np.concatenate(([0.0], np.cumsum(0.5 * (perim[1:] + perim[:-1]) * np.diff(levels))))
    a_case = np.pi
    a_port = np.minimum(a_port, a_case)
    R = levels * scale
    area = segments * (perim * scale * (length - k * R) + k * (a_case - a_port) * scale**2)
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

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = finocyl_distance(X, Y, 0.5 * core_diameter / r, fin_count, fin_width / r, fin_length / r)
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points)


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


# ---------------------------------------------------------------------------------------------
# More openMotor grain types. Lengths on the map are in units of the grain radius (casing = unit
# circle); the end faces of the perforated grains burn back as in BATES (:func:`port_curve`).
# ---------------------------------------------------------------------------------------------


def _segment_distance(X, Y, x0, y0, x1, y1):
    """Euclidean distance from each map point to the segment (x0, y0)-(x1, y1). [-]"""
    dx, dy = x1 - x0, y1 - y0
    ll = dx * dx + dy * dy
    t = np.zeros_like(X) if ll == 0 else np.clip(((X - x0) * dx + (Y - y0) * dy) / ll, 0.0, 1.0)
    return np.hypot(X - (x0 + t * dx), Y - (y0 + t * dy))


def _signed_from_segments(X, Y, port, segments):
    """Signed distance (> 0 in propellant) from a port whose in-casing boundary is ``segments``.

    Exact in the propellant when the nearest port point of every propellant point lies on those
    segments (true for a convex port inside the casing, and for the C and D grains' ports, whose
    boundaries inside the casing are these segments and whose other edges are the casing).
    """
    d = np.full(X.shape, np.inf)
    for x0, y0, x1, y1 in segments:  # loop over 1-3 segments
        d = np.minimum(d, _segment_distance(X, Y, x0, y0, x1, y1))
    return np.where(port, -d, d)


def star_port_mask(X, Y, point_count, point_length, point_width):
    r"""Boolean port of openMotor's star grain on a map, lengths normalised by the grain radius.

    Geometry: ``point_count`` points equally spaced in angle, all meeting on the axis (there is
    no central bore). Point i runs along the unit vector u_i from the axis out to radius
    ``point_length``; its half-width across u_i tapers with the distance r from the axis,

    .. math:: |n_i \cdot p| < \frac{w}{2}\left(1 - \frac{r}{L_p}\right), \quad u_i \cdot p > -0.025

    (w = ``point_width``, the width at the base; the -0.025 grain radii behind the axis is
    openMotor's, it only matters for a one-pointed star). The port is clipped to the casing.
    Burning: the port surface regresses in the plane, the casing does not burn.

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    point_count : int
        Number of points. [-]
    point_length, point_width : float
        Radius of the point tips, width of a point at its base. [-]
    """
    r = np.hypot(X, Y)
    half = 0.5 * point_width * (1.0 - r / point_length)
    port = np.zeros(X.shape, dtype=bool)
    for i in range(int(point_count)):  # loop over points, a handful
        th = 2.0 * np.pi * i / point_count
        along = np.cos(th) * X + np.sin(th) * Y
        across = -np.sin(th) * X + np.cos(th) * Y
        port |= (np.abs(across) < half) & (along > -0.025)
    return port & (r <= 1.0)


def _star_side(s, half_base, taper):
    """Half-width t(s) of a star point at distance s along its axis: t = a - c sqrt(s^2 + t^2) solved for t. [-]"""
    return (half_base - taper * np.sqrt(half_base**2 + (1.0 - taper**2) * s**2)) / (1.0 - taper**2)


def star_distance(X, Y, point_count, point_length, point_width, n_sides=24):
    """Signed distance from openMotor's star port (> 0 in propellant), map units.

    The distance to the union of the points is the smallest distance to any point; each point's
    curved side (:func:`star_port_mask`) is a polyline of ``n_sides`` segments, denser near the
    base where it bends (within 0.1 pixel of the curve at 750 pixels), the sign is the exact mask.
    Points that reach past the casing (``point_length`` > 1) are regressed from the mask instead.

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    point_count : int
        Number of points. [-]
    point_length, point_width : float
        Radius of the tips, base width of a point. [-]
    n_sides : int
        Segments per side of a point. [-]
    """
    port = star_port_mask(X, Y, point_count, point_length, point_width)
    if point_length > 1.0 or not 0.5 * point_width < point_length:
        return port_regression(port) * (X[0, 1] - X[0, 0])
    a, c = 0.5 * point_width, 0.5 * point_width / point_length
    u = np.linspace(np.arcsinh(-0.025 / a), np.arcsinh(point_length / a), int(n_sides) + 1)
    s = a * np.sinh(u)
    t = np.maximum(_star_side(s, a, c), 0.0)
    t[-1] = 0.0
    frames = []
    ub = np.full(X.shape, np.inf)  # upper bound: the distance to the nearest point's axis (inside the point)
    for i in range(int(point_count)):  # loop over points, a handful
        th = 2.0 * np.pi * i / point_count
        along = np.cos(th) * X + np.sin(th) * Y
        across = np.abs(-np.sin(th) * X + np.cos(th) * Y)  # a point is symmetric about its axis
        frames.append((along, across))
        ub = np.minimum(ub, _segment_distance(along, across, s[0], 0.0, point_length, 0.0))
    d = np.where(port, np.inf, ub)
    t_max = a / (1.0 + c)  # the widest half-width, at s = 0
    for along, across in frames:  # loop over points
        # lower bound: the distance to the point's bounding box; only where it can beat ub
        qx = np.maximum(np.maximum(s[0] - along, along - point_length), 0.0)
        qy = np.maximum(across - t_max, 0.0)
        sel = np.nonzero(port | (np.hypot(qx, qy) <= ub))
        al, ac = along[sel], across[sel]
        di = _segment_distance(al, ac, s[0], 0.0, s[0], t[0])  # the back edge
        for k in range(len(s) - 1):  # loop over the side's segments
            di = np.minimum(di, _segment_distance(al, ac, s[k], t[k], s[k + 1], t[k + 1]))
        d[sel] = np.minimum(d[sel], di)
    return np.where(port, -d, d)


def star_curve(outer_diameter, length, point_count, point_length, point_width, segments=1, inhibited_ends="neither",
               n_points=200, map_dim=MAP_DIM_DEFAULT):
    """Design table of openMotor's star grain (:func:`star_port_mask`, :func:`star_distance`).

    Parameters
    ----------
    outer_diameter : float
        Grain outer diameter D. [m]
    length : float
        Segment length L. [m]
    point_count : int
        Number of star points. [-]
    point_length : float
        Distance from the axis to the tip of a point. [m]
    point_width : float
        Width of a point at its base (on the axis). [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points, map_dim : int
        Points of the table; pixels of the map over D. [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = star_distance(X, Y, point_count, point_length / r, point_width / r)
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points)


def x_core_distance(X, Y, slot_width, slot_length):
    r"""Exact signed distance from openMotor's X-core port (> 0 in propellant), map units.

    Geometry: two slots crossing on the axis, a plus sign: the rectangles
    |y| < w/2, |x| < l and |x| < w/2, |y| < l (w = ``slot_width`` the full slot width,
    l = ``slot_length`` the distance from the axis to a slot's end). Burning: the port walls.
    The distance is the smaller of the two boxes' (exact outside the union; the nearest point of
    a box centred on the axis is always inside the casing).

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    slot_width, slot_length : float
        Full slot width, slot half-length (axis to end). [-]
    """
    def box(qx, qy):
        ax, ay = np.abs(qx) - slot_length, np.abs(qy) - 0.5 * slot_width
        return np.hypot(np.maximum(ax, 0.0), np.maximum(ay, 0.0)) + np.minimum(np.maximum(ax, ay), 0.0)

    return np.minimum(box(X, Y), box(Y, X))


def x_core_curve(outer_diameter, length, slot_width, slot_length, segments=1, inhibited_ends="neither",
                 n_points=200, map_dim=MAP_DIM_DEFAULT):
    """Design table of an X-core grain (:func:`x_core_distance`).

    Parameters
    ----------
    outer_diameter, length : float
        D and the segment length L. [m]
    slot_width : float
        Full width of each slot. [m]
    slot_length : float
        Distance from the axis to the end of a slot (openMotor's ``slotLength``). [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points, map_dim : int
        Points of the table; pixels of the map over D. [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = x_core_distance(X, Y, slot_width / r, slot_length / r)
    w, ll = slot_width, slot_length
    exact = 4.0 * ll * w - w * w if np.hypot(ll, 0.5 * w) <= r and ll >= 0.5 * w else None  # inside the casing
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points, port_area=exact)


def c_grain_distance(X, Y, slot_width, slot_offset):
    r"""Exact signed distance from openMotor's C-grain port (> 0 in propellant), map units.

    Geometry: one straight slot of full width w = ``slot_width`` from the casing wall towards the
    axis, |y| < w/2, x > s (s = ``slot_offset``, the slot's end as a signed distance from the
    axis: s < 0 cuts past the axis). Burning: the slot's two sides and its end; the casing
    does not burn. The distance is to those three segments inside the casing.

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    slot_width : float
        Full width of the slot. [-]
    slot_offset : float
        x of the slot's end, -1 < s < 1. [-]
    """
    w2, s = 0.5 * slot_width, slot_offset
    port = (np.abs(Y) < w2) & (X > s)
    y_end = min(w2, np.sqrt(max(1.0 - s * s, 0.0)))  # the end face, clipped by the casing
    segs = [(s, -y_end, s, y_end)]
    x_side = np.sqrt(max(1.0 - w2 * w2, 0.0))  # where the slot's sides meet the casing
    if x_side > s:
        segs += [(s, -w2, x_side, -w2), (s, w2, x_side, w2)]
    return _signed_from_segments(X, Y, port, segs)


def c_grain_curve(outer_diameter, length, slot_width, slot_offset=0.0, segments=1, inhibited_ends="neither",
                  n_points=200, map_dim=MAP_DIM_DEFAULT):
    """Design table of a C grain (:func:`c_grain_distance`).

    Parameters
    ----------
    outer_diameter, length : float
        D and the segment length L. [m]
    slot_width : float
        Full width of the slot. [m]
    slot_offset : float
        Signed distance from the axis to the slot's end (openMotor's ``slotOffset``). [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points, map_dim : int
        Points of the table; pixels of the map over D. [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = c_grain_distance(X, Y, slot_width / r, slot_offset / r)
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points,
                      port_area=c_grain_port_area(outer_diameter, slot_width, slot_offset))


def c_grain_port_area(outer_diameter, slot_width, slot_offset) -> float:
    r"""Port area of a C grain [m2]: the part of the slot |y| < w/2, x > s inside the casing.

    .. math::
        A = 2F(y_m) - 2 s y_m + [s < 0]\, 4\big(F(a) - F(b)\big)^+, \quad
        F(y) = \tfrac{1}{2}\left(y\sqrt{r^2 - y^2} + r^2 \arcsin(y/r)\right)

    with a = min(w/2, r), b = sqrt(r^2 - s^2), y_m = min(a, b): chords x from s to the casing
    for |y| < b, and (s < 0) whole chords beyond. A slot as wide as the grain is the D grain's
    circular segment.

    Parameters
    ----------
    outer_diameter : float
        D = 2 r. [m]
    slot_width, slot_offset : float
        w and s (:func:`c_grain_distance`). [m]
    """
    r = 0.5 * outer_diameter

    def F(y):
        return 0.5 * (y * np.sqrt(max(r * r - y * y, 0.0)) + r * r * np.arcsin(min(y / r, 1.0)))

    a = min(0.5 * slot_width, r)
    b = np.sqrt(max(r * r - slot_offset**2, 0.0))
    ym = min(a, b)
    area = 2.0 * F(ym) - 2.0 * slot_offset * ym
    if slot_offset < 0 and a > b:
        area += 4.0 * (F(a) - F(b))
    return float(area)


def d_grain_distance(X, Y, slot_offset):
    r"""Exact signed distance from openMotor's D-grain port (> 0 in propellant), map units.

    Geometry: the propellant is the part of the disk with x < s (s = ``slot_offset``, signed
    distance of the chord from the axis); the port is the circular segment x > s. Burning: the
    flat face on the chord. The distance is to the chord (for s > 0 the front rounds off near
    the casing, around the chord's ends).

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    slot_offset : float
        x of the chord, -1 < s < 1. [-]
    """
    c = np.sqrt(max(1.0 - slot_offset**2, 0.0))
    return _signed_from_segments(X, Y, X > slot_offset, [(slot_offset, -c, slot_offset, c)])


def d_grain_curve(outer_diameter, length, slot_offset=0.0, segments=1, inhibited_ends="neither",
                  n_points=200, map_dim=MAP_DIM_DEFAULT):
    """Design table of a D grain (:func:`d_grain_distance`).

    Parameters
    ----------
    outer_diameter, length : float
        D and the segment length L. [m]
    slot_offset : float
        Signed distance from the axis to the flat face (openMotor's ``slotOffset``). [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points, map_dim : int
        Points of the table; pixels of the map over D. [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    dist = d_grain_distance(X, Y, slot_offset / (0.5 * outer_diameter))
    # the circular segment beyond the chord = the C grain's slot as wide as the grain
    exact = c_grain_port_area(outer_diameter, outer_diameter, slot_offset)
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points, port_area=exact)


def moon_burner_distance(X, Y, core_radius, core_offset):
    r"""Signed distance from a moon burner's port (> 0 in propellant), map units.

    Geometry: a circular core of radius r_c whose centre is ``core_offset`` = e off the axis
    (along +x), d = sqrt((x - e)^2 + y^2) - r_c: exact while the core lies inside the casing
    (e + r_c <= 1); a core that breaks through the casing is regressed from its mask instead.

    Parameters
    ----------
    X, Y : numpy.ndarray
        Map coordinates. [-] (grain radius = 1)
    core_radius, core_offset : float
        Core radius, offset of its centre from the axis. [-]
    """
    d = np.hypot(X - core_offset, Y) - core_radius
    if core_offset + core_radius <= 1.0:
        return d
    return port_regression((d < 0) & (X**2 + Y**2 <= 1.0)) * (X[0, 1] - X[0, 0])


def moon_burner_curve(outer_diameter, length, core_diameter, core_offset=0.0, segments=1, inhibited_ends="neither",
                      n_points=200, map_dim=MAP_DIM_DEFAULT):
    """Design table of a moon burner: an off-centre circular core (:func:`moon_burner_distance`).

    Parameters
    ----------
    outer_diameter, length : float
        D and the segment length L. [m]
    core_diameter : float
        Core diameter d_c. [m]
    core_offset : float
        Distance of the core's centre from the grain axis. [m]
    segments : int
        Number of identical segments. [-]
    inhibited_ends : str
        neither|top|bottom|both.
    n_points, map_dim : int
        Points of the table; pixels of the map over D. [-]

    Returns
    -------
    web, area, initial_free_volume
        See :func:`port_curve`. [m], [m2], [m3]
    """
    X, Y, _ = map_grid(int(map_dim))
    r = 0.5 * outer_diameter
    dist = moon_burner_distance(X, Y, 0.5 * core_diameter / r, core_offset / r)
    exact = 0.25 * np.pi * core_diameter**2 if core_offset + 0.5 * core_diameter <= r else None
    return port_curve(dist, outer_diameter, length, segments, inhibited_ends, n_points, port_area=exact)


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
