"""Hole geometry: circular and disk_edge (Eq. 18) areas, inverse, perimeter, hydraulic diameter."""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.errors import DesignError
from srbfdp.motor import FaultSite
from srbfdp.physics import hole

RD = 0.05
DISK = FaultSite("closure", "disk_edge", jet_direction="forward", disk_radius=RD)
SIDE = FaultSite("side", "circular", max_radius=0.03)


def test_disk_edge_limits_and_monotonic():
    assert float(hole.disk_edge_area(0.0, RD)) == 0.0
    full = float(hole.disk_edge_area(2 * RD, RD))
    assert full == pytest.approx(np.pi * RD**2, rel=1e-15), f"expected pi R_d^2 at x = 2, got {full}"
    assert float(hole.disk_edge_area(5 * RD, RD)) == pytest.approx(np.pi * RD**2, rel=1e-15), "x clipped at 2"
    assert float(hole.disk_edge_area(-RD, RD)) == 0.0, "x clipped at 0"
    s = hole.disk_edge_area(np.linspace(0, 2 * RD, 100001), RD)
    assert np.all(np.diff(s) > 0), "area must grow strictly with the hole radius on [0, 2 R_d]"
    # small holes cover half their own circle: s -> pi R_h^2 / 2
    r = 1e-6
    got = float(hole.disk_edge_area(r, RD))
    assert got == pytest.approx(np.pi * r**2 / 2, rel=1e-4), f"expected half disk {np.pi * r * r / 2}, got {got}"
    # x = sqrt(2): the hole circle passes through the ends of the disk diameter normal to the
    # centre line; the lens is a half disk (pi R_d^2/2) plus the segment of the hole circle
    # beyond that diameter, R_h^2 (pi/4 - 1/2) = R_d^2 (pi/2 - 1): total R_d^2 (pi - 1)
    got = float(hole.disk_edge_area(np.sqrt(2) * RD, RD))
    assert got == pytest.approx(RD**2 * (np.pi - 1), rel=1e-14), f"expected R_d^2 (pi - 1), got {got}"


@pytest.mark.parametrize("x", [0.3, 0.8, 1.0, 1.5, 1.9])
def test_disk_edge_matches_grid_intersection(x):
    # count cell centres of a fine grid inside both circles: disk centred at the origin,
    # hole centred on the rim at (R_d, 0); the miscount is bounded by the boundary cells
    rh = x * RD
    n = 2400
    lo, hi = RD - rh, RD + rh  # hole bounding box in x (and -rh..rh in y)
    h = (hi - lo) / n
    gx = lo + (np.arange(n) + 0.5) * h
    gy = -rh + (np.arange(n) + 0.5) * h
    X, Y = np.meshgrid(gx, gy, sparse=True)
    inside = ((X - RD) ** 2 + Y**2 <= rh**2) & (X**2 + Y**2 <= RD**2)
    grid_area = inside.sum() * h * h
    got = float(hole.disk_edge_area(rh, RD))
    perimeter = float(hole.disk_edge_perimeter(rh, RD))
    bound = 0.5 * perimeter * h  # every miscounted cell touches the boundary; this bound is generous
    assert abs(got - grid_area) < bound, f"x={x}: expected grid area {grid_area:.6e} +- {bound:.1e}, got {got:.6e}"


def test_disk_edge_inverse_round_trip():
    r = np.concatenate((np.linspace(0, 2 * RD, 200001), np.geomspace(1e-10, 1e-3, 200)))
    back = hole.hole_radius_from_area(DISK, hole.hole_area(DISK, r))
    err = np.abs(back - r)
    ok = r < 1.99 * RD  # near saturation the area itself is flat (ds/dR -> 0): test in area there
    rel = err[ok & (r > 0)] / r[ok & (r > 0)]
    assert rel.max() < 1e-12, f"expected relative round trip < 1e-12, got {rel.max():.3g}"
    s = hole.hole_area(DISK, r)
    s_back = hole.hole_area(DISK, back)
    assert np.max(np.abs(s_back - s)) < 1e-14 * np.pi * RD**2, "area round trip"
    edge = hole.hole_radius_from_area(DISK, np.array([-1.0, 0.0, np.pi * RD**2, 2.0, np.nan]))
    assert edge[0] == 0 and edge[1] == 0 and edge[2] == 2 * RD and edge[3] == 2 * RD and np.isnan(edge[4])


def test_circular_area_cap_and_inverse():
    r = np.array([0.0, 0.01, 0.03, 0.05])
    s = hole.hole_area(SIDE, r)
    expected = np.pi * np.minimum(r, 0.03) ** 2
    assert np.allclose(s, expected, rtol=1e-15, atol=0), f"expected {expected}, got {s}"
    back = hole.hole_radius_from_area(SIDE, np.pi * np.array([0.0, 0.01, 0.03, 0.05]) ** 2)
    assert np.allclose(back, [0.0, 0.01, 0.03, 0.03], rtol=1e-15, atol=0), f"got {back}"
    assert np.all(hole.hydraulic_diameter(SIDE, r) == 2 * np.minimum(r, 0.03))


def test_perimeter_and_hydraulic_diameter():
    # small hole: a half disk, P = (pi + 2) R_h; saturated: the whole rim, 2 pi R_d
    r = 1e-7
    assert float(hole.disk_edge_perimeter(r, RD)) == pytest.approx((np.pi + 2) * r, rel=1e-5)
    assert float(hole.disk_edge_perimeter(2 * RD, RD)) == pytest.approx(2 * np.pi * RD, rel=1e-15)
    assert float(hole.hydraulic_diameter(DISK, 2 * RD)) == pytest.approx(2 * RD, rel=1e-14)
    # the hole-circle part of the perimeter is ds/dR_h (the area grows across that arc);
    # the rim part is 2 R_d alpha with alpha the half-angle of the intersection points
    for x in (0.4, 1.0, 1.6):
        rh = x * RD
        d = 1e-7 * RD
        ds = (float(hole.disk_edge_area(rh + d, RD)) - float(hole.disk_edge_area(rh - d, RD))) / (2 * d)
        alpha = np.arccos(1 - x * x / 2)  # |(R_d cos a - R_d, R_d sin a)| = R_h
        expected = ds + 2 * RD * alpha
        got = float(hole.disk_edge_perimeter(rh, RD))
        assert got == pytest.approx(expected, rel=1e-7), f"x={x}: expected perimeter {expected}, got {got}"
    dh = float(hole.hydraulic_diameter(DISK, 0.02))
    expected = 4 * float(hole.disk_edge_area(0.02, RD)) / float(hole.disk_edge_perimeter(0.02, RD))
    assert dh == pytest.approx(expected, rel=1e-15), f"expected 4 s_h / P = {expected}, got {dh}"
    assert float(hole.hydraulic_diameter(DISK, 0.0)) == 0.0


def test_disk_edge_without_radius_is_a_design_error():
    bad = FaultSite("closure", "disk_edge")
    with pytest.raises(DesignError):
        hole.hole_area(bad, 0.01)
    with pytest.raises(DesignError):
        hole.hole_radius_from_area(bad, 1e-4)


def test_disk_edge_small_hole_has_no_cancellation():
    # series of Eq. 18 at small x: s/R_d^2 = pi x^2/2 - x^3/3 + O(x^5); Eq. 18 as printed
    # loses (1e-16/x^2) relative to the cancellation pi - pi, the implementation must not
    x = np.geomspace(1e-8, 1e-3, 50)
    got = hole.disk_edge_area(x * RD, RD) / RD**2
    series = np.pi * x**2 / 2 - x**3 / 3
    err = np.max(np.abs(got / series - 1))
    assert err < 1e-10, f"expected small-hole area to match its series to 1e-10, got {err:.3g}"
