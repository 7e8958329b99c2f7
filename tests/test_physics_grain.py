"""Grain geometry: BATES analytic formula and the map-based (finocyl) regression."""

import numpy as np
import pytest

from srbfdp.physics.grain_analytic import conical_burn_area, conical_curve, end_burner_burn_area, end_burner_curve, rod_tube_burn_area, rod_tube_curve
from srbfdp.physics.grain_base import bates_burn_area, bates_curve, bates_free_volume, bates_web_max, combine_curves, finocyl_curve, finocyl_port_mask, map_grid, port_curve
from srbfdp.physics.grain_ports import c_grain_curve, d_grain_curve, moon_burner_curve, star_curve, x_core_curve

# o3100 grain (openMotor .ric), m
D, DC, L = 0.12735585471170943, 0.04368808737617476, 0.20955041910083821


def test_bates_area_hand_formula():
    R = np.array([0.0, 0.01, 0.03])
    got = bates_burn_area(R, D, DC, L, segments=4)
    d = DC + 2 * R
    want = 4 * (np.pi * d * (L - 2 * R) + 2 * np.pi / 4 * (D**2 - d**2))
    np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=f"expected {want}, got {got}")


def test_bates_inhibited_ends_and_burnout():
    R = 0.01
    got = float(bates_burn_area(R, D, DC, L, inhibited_ends="both"))
    want = np.pi * (DC + 2 * R) * L
    assert got == pytest.approx(want, rel=1e-12), f"expected {want}, got {got}"
    top = float(bates_burn_area(R, D, DC, L, inhibited_ends="top"))
    want_top = np.pi * (DC + 2 * R) * (L - R) + np.pi / 4 * (D**2 - (DC + 2 * R) ** 2)
    assert top == pytest.approx(want_top, rel=1e-12), f"expected {want_top}, got {top}"
    r_max = (D - DC) / 2
    assert float(bates_burn_area(r_max * 1.0001, D, DC, L)) == 0.0, "expected 0 past the web"


@pytest.mark.parametrize(
    "length, ends, expected",
    [(0.05, "neither", 0.025), (0.05, "top", 0.04), (0.05, "both", 0.04), (0.07, "neither", 0.035), (0.07, "bottom", 0.04)],
)
def test_bates_which_runs_out_first(length, ends, expected):
    # D = 0.10, d_c = 0.02: radial web 0.04; axial web L/k
    got = bates_web_max(0.10, 0.02, length, ends)
    assert got == pytest.approx(expected, rel=1e-12), f"expected R_max {expected}, got {got}"


@pytest.mark.parametrize("length, ends", [(0.20955, "neither"), (0.05, "neither"), (0.05, "top"), (0.3, "both")])
def test_bates_curve_burns_all_propellant(length, ends):
    # whichever runs out first, at burnout all of the grain has burnt: int S_b dR = pi/4 (D^2 - d_c^2) L N
    web, area = bates_curve(D, DC, length, segments=3, inhibited_ends=ends, n_points=2001)
    vol = np.trapezoid(area, web)
    want = 3 * np.pi / 4 * (D**2 - DC**2) * length
    assert vol == pytest.approx(want, rel=1e-5), f"expected propellant volume {want:.6g} m3, got {vol:.6g}"
    assert web[0] == 0 and np.all(np.diff(web) > 0)


def test_free_volume():
    assert bates_free_volume(0.04, 0.2, 3) == pytest.approx(3 * np.pi / 4 * 0.04**2 * 0.2, rel=1e-12)


def test_finocyl_without_fins_is_bates():
    web, area, v0 = finocyl_curve(D, DC, L, fin_count=0, n_points=80)
    r_max = (D - DC) / 2
    assert web[-1] == pytest.approx(r_max, rel=1e-3), f"expected web {r_max}, got {web[-1]}"
    want = bates_burn_area(np.minimum(web, r_max), D, DC, L)
    err = np.max(np.abs(area / want - 1))
    assert err < 0.01, f"expected < 1 % from the analytic BATES, got {err:.3%}"
    v_want = np.pi / 4 * DC**2 * L
    assert v0 == pytest.approx(v_want, rel=0.005), f"expected V0 {v_want}, got {v0}"


def test_map_of_circle_mask_is_bates():
    # the general path: a rasterised port mask, regressed with the Euclidean distance transform
    X, Y, _ = map_grid(750)
    mask = finocyl_port_mask(X, Y, DC / D)
    web, area, v0 = port_curve(mask, D, L, n_points=60)
    want = bates_burn_area(np.minimum(web, (D - DC) / 2), D, DC, L)
    err = np.max(np.abs(area / want - 1))
    assert err < 0.02, f"expected < 2 % from the analytic BATES, got {err:.3%}"


def _finocyl_hand(Dg, dc, n, w, fl):
    """Port area and perimeter at R = 0 from plane geometry (fins outside the core are rectangles
    capped by the core's arc)."""
    rc = dc / 2
    x0 = np.sqrt(rc**2 - (w / 2) ** 2)  # where a fin's side meets the core
    tip = rc + fl
    half_angle = np.arcsin(w / 2 / rc)
    seg = rc**2 * half_angle - (w / 2) * x0  # circular segment between chord and arc
    a_port = np.pi * rc**2 + n * (w * (tip - x0) - seg)
    perim = 2 * np.pi * rc - n * 2 * half_angle * rc + n * (2 * (tip - x0) + w)
    return a_port, perim


def test_finocyl_initial_area_and_volume():
    # n2950 grain (openMotor .ric)
    Dg, dc, Lg, n, w, fl = 0.086004572, 0.024638049, 0.717551435, 6, 0.005588011, 0.012573025
    web, area, v0 = finocyl_curve(Dg, dc, Lg, n, w, fl, n_points=300)
    a_port, perim = _finocyl_hand(Dg, dc, n, w, fl)
    sb0 = perim * Lg + 2 * (np.pi / 4 * Dg**2 - a_port)
    assert area[0] == pytest.approx(sb0, rel=0.01), f"expected S_b(0) {sb0:.5g} m2, got {area[0]:.5g}"
    assert v0 == pytest.approx(a_port * Lg, rel=0.01), f"expected V0 {a_port * Lg:.5g} m3, got {v0:.5g}"
    burnt = np.trapezoid(area, web)
    want = (np.pi / 4 * Dg**2 - a_port) * Lg
    assert burnt == pytest.approx(want, rel=0.01), f"expected propellant volume {want:.5g} m3, got {burnt:.5g}"


def test_combine_curves_each_grain_burns_out():
    w1, a1 = bates_curve(0.1, 0.02, 0.2)  # web 0.04
    w2, a2 = bates_curve(0.1, 0.05, 0.2)  # web 0.025
    web, area = combine_curves([(w1, a1), (w2, a2)])
    assert web[-1] == pytest.approx(0.04) and np.all(np.diff(web) > 0)
    R = np.array([0.0, 0.01, 0.0249, 0.026, 0.039])
    want = bates_burn_area(R, 0.1, 0.02, 0.2) + bates_burn_area(R, 0.1, 0.05, 0.2)
    got = np.interp(R, web, area)
    np.testing.assert_allclose(got, want, rtol=1e-3, err_msg=f"expected {want}, got {got}")


# ---------------------------------------------------------------------------------------------
# The other openMotor grain types. Grain: D = 0.1 m, L = 0.2 m; maps of 400 pixels. With both
# ends inhibited S_b = P L, so the burning perimeter P(R) is read off the table directly.
# ---------------------------------------------------------------------------------------------

DG, LG, MAP = 0.1, 0.2, 400
RG = DG / 2


def _propellant_check(web, area, v0, what, rtol=0.01):
    """int S_b dR = grain volume - initial port volume."""
    burnt = np.trapezoid(area, web)
    want = np.pi / 4 * DG**2 * LG - v0
    assert burnt == pytest.approx(want, rel=rtol), f"{what}: expected propellant volume {want:.6g} m3, got {burnt:.6g}"


def _perimeter_close(web, area, want, mask, what, tol):
    got = area[mask] / LG
    err = np.max(np.abs(got / want[mask] - 1))
    assert err < tol, f"{what}: expected the perimeter within {tol:.1%} of the plane-geometry value, worst {err:.2%}"


def test_end_burner_is_the_end_face():
    web, area, v0 = end_burner_curve(DG, LG)
    assert web[0] == 0 and web[-1] == pytest.approx(LG), f"expected web = length {LG}, got {web[-1]}"
    np.testing.assert_allclose(area, np.pi / 4 * DG**2, rtol=1e-12, err_msg="expected S_b = pi D^2/4")
    assert v0 == 0.0
    assert float(end_burner_burn_area(LG * 1.001, DG, LG)) == 0.0, "expected 0 past the web"
    _propellant_check(web, area, v0, "end burner", rtol=1e-12)


@pytest.mark.parametrize("offset", [-0.01, 0.0])
def test_d_grain_flat_front(offset):
    # s <= 0: the flat face moves straight into the propellant, its chord at x = s - R
    web, area, v0 = d_grain_curve(DG, LG, offset, inhibited_ends="both", n_points=120, map_dim=MAP)
    e = offset / RG
    segment = RG**2 * (np.arccos(e) - e * np.sqrt(1 - e**2))  # circular segment beyond the chord
    assert v0 == pytest.approx(segment * LG, rel=0.003), f"expected V0 {segment * LG:.6g} (segment), got {v0:.6g}"
    assert web[-1] == pytest.approx(RG + offset, rel=1e-3), f"expected web {RG + offset}, got {web[-1]}"
    chord = 2 * np.sqrt(np.maximum(RG**2 - (offset - web) ** 2, 0.0))
    _perimeter_close(web, area, chord, web < 0.9 * web[-1], "D grain", 0.005)
    _propellant_check(web, area, v0, "D grain")


def test_d_grain_offset_past_axis_volume():
    web, area, v0 = d_grain_curve(DG, LG, 0.015, n_points=150, map_dim=MAP)
    e = 0.015 / RG
    segment = RG**2 * (np.arccos(e) - e * np.sqrt(1 - e**2))
    assert v0 == pytest.approx(segment * LG, rel=0.003), f"expected V0 {segment * LG:.6g}, got {v0:.6g}"
    _propellant_check(web, area, v0, "D grain s > 0")


@pytest.mark.parametrize("core, offset", [(0.03, 0.0), (0.03, 0.01), (0.02, 0.025)])
def test_moon_burner_arc(core, offset):
    # the front is the circle of radius r_c + R round the core's centre, cut by the casing:
    # arc = 2 rho (pi - acos kappa), kappa = (r^2 - e^2 - rho^2) / (2 e rho)
    web, area, v0 = moon_burner_curve(DG, LG, core, offset, inhibited_ends="both", n_points=120, map_dim=MAP)
    rho = core / 2 + web
    if offset:
        kappa = np.clip((RG**2 - offset**2 - rho**2) / (2 * offset * rho), -1, 1)
    else:
        kappa = np.where(rho <= RG, 1.0, -1.0)
    arc = 2 * rho * (np.pi - np.arccos(kappa))
    _perimeter_close(web, area, arc, web < 0.95 * web[-1], "moon burner", 0.01)
    assert web[-1] == pytest.approx(RG + offset - core / 2, rel=2e-3), f"expected web {RG + offset - core / 2}, got {web[-1]}"
    assert v0 == pytest.approx(np.pi / 4 * core**2 * LG, rel=0.003)
    _propellant_check(*moon_burner_curve(DG, LG, core, offset, n_points=150, map_dim=MAP), "moon burner")


def test_x_core_polygon_offset():
    # plus sign of slots w x 2l: 8 convex corners (quarter arcs) and 4 reflex corners (each
    # shortens two edges by R): P = 8 l + (4 pi - 8) R while R < l - w/2; A_p(0) = 4 l w - w^2
    w, ll = 0.006, 0.02
    web, area, v0 = x_core_curve(DG, LG, w, ll, inhibited_ends="both", n_points=150, map_dim=MAP)
    a0 = 4 * ll * w - w**2
    assert v0 == pytest.approx(a0 * LG, rel=0.005), f"expected V0 {a0 * LG:.6g}, got {v0:.6g}"
    _perimeter_close(web, area, 8 * ll + (4 * np.pi - 8) * web, web < ll - w / 2, "X core", 0.006)
    _propellant_check(*x_core_curve(DG, LG, w, ll, n_points=150, map_dim=MAP), "X core")


def test_x_core_shrunk_to_its_centre_is_bates():
    # slots as long as half their width: a w x w square, P = 4 w + 2 pi R = a BATES core of 4w/pi
    w = 0.02
    web, area, _ = x_core_curve(DG, LG, w, w / 2, inhibited_ends="both", n_points=120, map_dim=MAP)
    bates = bates_burn_area(np.minimum(web, (DG - 4 * w / np.pi) / 2), DG, 4 * w / np.pi, LG, inhibited_ends="both")
    m = web < 0.95 * (RG - 2 * w / np.pi)  # until that BATES core reaches the casing
    err = np.max(np.abs(area[m] / bates[m] - 1))
    assert err < 0.006, f"expected the BATES of core 4w/pi within 0.6 %, worst {err:.2%}"


@pytest.mark.parametrize("w, s", [(0.008, 0.0), (0.01, -0.02), (0.01, 0.03)])
def test_c_grain_initial_port(w, s):
    # slot |y| < w/2, x > s, to the casing: A = (w/2) x_e + r^2 asin(w/2r) - s w, P = 2 (x_e - s) + w
    web, area, v0 = c_grain_curve(DG, LG, w, s, inhibited_ends="both", n_points=150, map_dim=MAP)
    x_e = np.sqrt(RG**2 - (w / 2) ** 2)
    a0 = (w / 2) * x_e + RG**2 * np.arcsin(w / 2 / RG) - s * w
    p0 = 2 * (x_e - s) + w
    assert v0 == pytest.approx(a0 * LG, rel=0.005), f"expected V0 {a0 * LG:.6g}, got {v0:.6g}"
    assert area[0] / LG == pytest.approx(p0, rel=0.01), f"expected P(0) {p0:.6g} m, got {area[0] / LG:.6g}"
    _propellant_check(*c_grain_curve(DG, LG, w, s, n_points=150, map_dim=MAP), "C grain")


def _star_hand(n, lp, pw):
    """Port area and perimeter of openMotor's star from its polar outline r(d) = (w/2)/(|sin d| + w/(2 Lp)),
    d the angle to the nearest point's axis (numerical quadrature, no map)."""
    from scipy.integrate import quad

    c = pw / (2 * lp)

    def rho(d):
        return (pw / 2) / (abs(np.sin(d)) + c)

    def drho(d):
        return -(pw / 2) * np.cos(d) / (np.sin(d) + c) ** 2  # for 0 < d < pi/n

    area = 2 * n * quad(lambda d: 0.5 * rho(d) ** 2, 0, np.pi / n)[0]
    perim = 2 * n * quad(lambda d: np.hypot(rho(d), drho(d)), 0, np.pi / n)[0]
    return area, perim


@pytest.mark.parametrize("n, lp, pw", [(5, 0.03, 0.012), (8, 0.035, 0.01), (3, 0.02, 0.02)])
def test_star_initial_port(n, lp, pw):
    web, area, v0 = star_curve(DG, LG, n, lp, pw, inhibited_ends="both", n_points=150, map_dim=MAP)
    a0, p0 = _star_hand(n, lp, pw)
    assert v0 == pytest.approx(a0 * LG, rel=0.005), f"expected V0 {a0 * LG:.6g}, got {v0:.6g}"
    # the sharp tips cost the first contour about one pixel each
    assert area[0] / LG == pytest.approx(p0, rel=0.025), f"expected P(0) {p0:.6g} m, got {area[0] / LG:.6g}"
    _propellant_check(*star_curve(DG, LG, n, lp, pw, n_points=150, map_dim=MAP), "star")


def test_star_of_many_points_tends_to_bates():
    # 64 wide points fill the disk of radius Lp; once the valleys between them have burnt the
    # front is the circle of radius Lp + R
    lp = 0.02
    web, area, _ = star_curve(DG, LG, 64, lp, 2 * lp, inhibited_ends="both", n_points=100, map_dim=MAP)
    m = (web > 0.25 * lp) & (web < 0.9 * web[-1])
    _perimeter_close(web, area, np.pi * (2 * lp + 2 * web), m, "64-point star", 0.01)


def test_rod_and_tube():
    dc, dr, ds = 0.04, 0.02, 0.004
    web, area, v0 = rod_tube_curve(DG, dc, dr, LG, ds, inhibited_ends="both")
    assert area[0] == pytest.approx(np.pi * (dr + dc) * LG, rel=1e-12), "expected P(0) = pi (d_rod + d_tube)"
    assert v0 == pytest.approx(np.pi / 4 * (dc**2 - dr**2) * LG, rel=1e-12)
    # each part burns out on its own: past the rod's web (d_r - d_s)/2 only the tube burns
    R = np.array([(dr - ds) / 2 * 1.01, 0.02])
    got = rod_tube_burn_area(R, DG, dc, dr, LG, ds)
    np.testing.assert_allclose(got, bates_burn_area(R, DG, dc, LG), rtol=1e-12, err_msg="expected the tube alone")
    assert web[-1] == pytest.approx((DG - dc) / 2)
    w2, a2, v2 = rod_tube_curve(DG, dc, dr, LG, ds, n_points=2001)
    want = np.pi / 4 * (DG**2 - dc**2 + dr**2 - ds**2) * LG
    got = np.trapezoid(a2, w2)
    assert got == pytest.approx(want, rel=1e-5), f"expected propellant {want:.6g} m3, got {got:.6g}"


def test_rod_and_tube_against_the_map():
    # the same grain (no support) regressed on the map from its annular port
    dc, dr = 0.04, 0.02
    X, Y, _ = map_grid(MAP)
    r = np.hypot(X, Y)
    web, area, v0 = port_curve((r < dc / DG) & (r > dr / DG), DG, LG, n_points=150)
    want = rod_tube_burn_area(web, DG, dc, dr, LG)
    m = (web < 0.95 * web[-1]) & (np.abs(web - dr / 2) > 0.002)
    err = np.max(np.abs(area[m] / want[m] - 1))
    assert err < 0.02, f"expected the map within 2 % of the analytic rod and tube, worst {err:.2%}"


def test_conical_tends_to_bates():
    R = np.linspace(0.0, 0.029, 30)
    for ends in ("neither", "top", "both"):
        got = conical_burn_area(R, DG, 0.04, 0.04 * (1 + 1e-7), LG, ends)
        want = bates_burn_area(R, DG, 0.04, LG, inhibited_ends=ends)
        np.testing.assert_allclose(got, want, rtol=1e-5, err_msg=f"{ends}: expected the BATES of the same core")


@pytest.mark.parametrize("df, da", [(0.02, 0.05), (0.05, 0.02), (0.0, 0.06), (0.02, 0.098)])
@pytest.mark.parametrize("ends", ["neither", "top", "bottom", "both"])
def test_conical_burns_all_propellant(df, da, ends):
    web, area, v0 = conical_curve(DG, df, da, LG, ends, n_points=3001)
    r0, r1 = df / 2, da / 2
    frustum = np.pi * LG * (r0**2 + r0 * r1 + r1**2) / 3
    assert v0 == pytest.approx(frustum, rel=1e-12)
    want = np.pi / 4 * DG**2 * LG - frustum
    got = np.trapezoid(area, web)
    assert got == pytest.approx(want, rel=1e-5), f"expected propellant {want:.6g} m3, got {got:.6g}"


def test_conical_initial_area():
    df, da = 0.02, 0.05
    slant = np.hypot(LG, (da - df) / 2)
    lateral = np.pi * (df + da) / 2 * slant
    ends = np.pi / 4 * (2 * DG**2 - df**2 - da**2)
    for inh, k_f, k_a in [("neither", 1, 1), ("top", 0, 1), ("bottom", 1, 0), ("both", 0, 0)]:
        want = lateral + k_f * np.pi / 4 * (DG**2 - df**2) + k_a * np.pi / 4 * (DG**2 - da**2)
        got = float(conical_burn_area(0.0, DG, df, da, LG, inh))
        assert got == pytest.approx(want, rel=1e-12), f"{inh}: expected S_b(0) {want:.6g}, got {got:.6g}"
    assert ends > 0
    # swapping the ends (and which end is inhibited) gives the same curve
    R = np.linspace(0, 0.04, 9)
    np.testing.assert_allclose(conical_burn_area(R, DG, df, da, LG, "top"), conical_burn_area(R, DG, da, df, LG, "bottom"), rtol=1e-12)
