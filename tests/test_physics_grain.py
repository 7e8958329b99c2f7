"""Grain geometry: BATES analytic formula and the map-based (finocyl) regression."""

import numpy as np
import pytest

from srbfdp.physics import grain as g

# o3100 grain (openMotor .ric), m
D, DC, L = 0.12735585471170943, 0.04368808737617476, 0.20955041910083821


def test_bates_area_hand_formula():
    R = np.array([0.0, 0.01, 0.03])
    got = g.bates_burn_area(R, D, DC, L, segments=4)
    d = DC + 2 * R
    want = 4 * (np.pi * d * (L - 2 * R) + 2 * np.pi / 4 * (D**2 - d**2))
    np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=f"expected {want}, got {got}")


def test_bates_inhibited_ends_and_burnout():
    R = 0.01
    got = float(g.bates_burn_area(R, D, DC, L, inhibited_ends="both"))
    want = np.pi * (DC + 2 * R) * L
    assert got == pytest.approx(want, rel=1e-12), f"expected {want}, got {got}"
    top = float(g.bates_burn_area(R, D, DC, L, inhibited_ends="top"))
    want_top = np.pi * (DC + 2 * R) * (L - R) + np.pi / 4 * (D**2 - (DC + 2 * R) ** 2)
    assert top == pytest.approx(want_top, rel=1e-12), f"expected {want_top}, got {top}"
    r_max = (D - DC) / 2
    assert float(g.bates_burn_area(r_max * 1.0001, D, DC, L)) == 0.0, "expected 0 past the web"


@pytest.mark.parametrize(
    "length, ends, expected",
    [(0.05, "neither", 0.025), (0.05, "top", 0.04), (0.05, "both", 0.04), (0.07, "neither", 0.035), (0.07, "bottom", 0.04)],
)
def test_bates_which_runs_out_first(length, ends, expected):
    # D = 0.10, d_c = 0.02: radial web 0.04; axial web L/k
    got = g.bates_web_max(0.10, 0.02, length, ends)
    assert got == pytest.approx(expected, rel=1e-12), f"expected R_max {expected}, got {got}"


@pytest.mark.parametrize("length, ends", [(0.20955, "neither"), (0.05, "neither"), (0.05, "top"), (0.3, "both")])
def test_bates_curve_burns_all_propellant(length, ends):
    # whichever runs out first, at burnout all of the grain has burnt: int S_b dR = pi/4 (D^2 - d_c^2) L N
    web, area = g.bates_curve(D, DC, length, segments=3, inhibited_ends=ends, n_points=2001)
    vol = np.trapezoid(area, web)
    want = 3 * np.pi / 4 * (D**2 - DC**2) * length
    assert vol == pytest.approx(want, rel=1e-5), f"expected propellant volume {want:.6g} m3, got {vol:.6g}"
    assert web[0] == 0 and np.all(np.diff(web) > 0)


def test_free_volume():
    assert g.bates_free_volume(0.04, 0.2, 3) == pytest.approx(3 * np.pi / 4 * 0.04**2 * 0.2, rel=1e-12)


def test_finocyl_without_fins_is_bates():
    web, area, v0 = g.finocyl_curve(D, DC, L, fin_count=0, n_points=80)
    r_max = (D - DC) / 2
    assert web[-1] == pytest.approx(r_max, rel=1e-3), f"expected web {r_max}, got {web[-1]}"
    want = g.bates_burn_area(np.minimum(web, r_max), D, DC, L)
    err = np.max(np.abs(area / want - 1))
    assert err < 0.01, f"expected < 1 % from the analytic BATES, got {err:.3%}"
    v_want = np.pi / 4 * DC**2 * L
    assert v0 == pytest.approx(v_want, rel=0.005), f"expected V0 {v_want}, got {v0}"


def test_map_of_circle_mask_is_bates():
    # the general path: a rasterised port mask, regressed with the Euclidean distance transform
    X, Y, _ = g.map_grid(750)
    mask = g.finocyl_port_mask(X, Y, DC / D)
    web, area, v0 = g.port_curve(mask, D, L, n_points=60)
    want = g.bates_burn_area(np.minimum(web, (D - DC) / 2), D, DC, L)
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
    web, area, v0 = g.finocyl_curve(Dg, dc, Lg, n, w, fl, n_points=300)
    a_port, perim = _finocyl_hand(Dg, dc, n, w, fl)
    sb0 = perim * Lg + 2 * (np.pi / 4 * Dg**2 - a_port)
    assert area[0] == pytest.approx(sb0, rel=0.01), f"expected S_b(0) {sb0:.5g} m2, got {area[0]:.5g}"
    assert v0 == pytest.approx(a_port * Lg, rel=0.01), f"expected V0 {a_port * Lg:.5g} m3, got {v0:.5g}"
    burnt = np.trapezoid(area, web)
    want = (np.pi / 4 * Dg**2 - a_port) * Lg
    assert burnt == pytest.approx(want, rel=0.01), f"expected propellant volume {want:.5g} m3, got {burnt:.5g}"


def test_combine_curves_each_grain_burns_out():
    w1, a1 = g.bates_curve(0.1, 0.02, 0.2)  # web 0.04
    w2, a2 = g.bates_curve(0.1, 0.05, 0.2)  # web 0.025
    web, area = g.combine_curves([(w1, a1), (w2, a2)])
    assert web[-1] == pytest.approx(0.04) and np.all(np.diff(web) > 0)
    R = np.array([0.0, 0.01, 0.0249, 0.026, 0.039])
    want = g.bates_burn_area(R, 0.1, 0.02, 0.2) + g.bates_burn_area(R, 0.1, 0.05, 0.2)
    got = np.interp(R, web, area)
    np.testing.assert_allclose(got, want, rtol=1e-3, err_msg=f"expected {want}, got {got}")
