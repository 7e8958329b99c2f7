"""More openMotor grain types as 2-D ports regressing in the plane: star, X core, C, D and moon burner.

Each port is described on the regression map of :mod:`.grain` (lengths in units of the grain radius,
casing = unit circle) by the signed distance from its boundary; the end faces of the perforated grains burn
back as in BATES (:func:`.grain.port_curve`).
"""

from __future__ import annotations

import numpy as np

from .grain_base import MAP_DIM_DEFAULT, map_grid, port_curve, port_regression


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
