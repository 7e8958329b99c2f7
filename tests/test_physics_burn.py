"""Quasi-steady pressure, burned web, ablation integral (burn.py, ablation.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from srbfdp.motor import Ablation, BurnRateLaw, BurnRateTab
from srbfdp.physics.ablation import ablation_rate, radius_from_pressure
from srbfdp.physics.burn import quasi_steady_pressure, web_from_pressure

RHO, CSTAR = 1800.0, 1500.0


def _balance(p, sb, st, law):
    """Mass generated minus discharged, rho_p S_b r_b(p) - p s_t/c*, relative to the discharge."""
    return (RHO * sb * law.rate(p) - p * st / CSTAR) / (p * st / CSTAR)


def test_single_tab_closed_form():
    # a_ref = 10 mm/s at p_ref = 6.894757 MPa, n = 0.35, S_b = 1.2 m2, s_t = 0.01 m2
    law = BurnRateLaw.single(0.010, 0.35)
    p = float(quasi_steady_pressure(1.2, 0.01, law, RHO, CSTAR))
    a = 0.010 / 6.894757e6**0.35
    expected = (a * RHO * CSTAR * 1.2 / 0.01) ** (1 / 0.65)
    assert p == pytest.approx(expected, rel=1e-13), f"expected {expected} Pa, got {p}"
    assert abs(float(_balance(p, 1.2, 0.01, law))) < 1e-12, "the quasi-steady pressure must balance the mass flows"


def test_zero_burn_area_gives_zero_and_vectorised():
    law = BurnRateLaw.single(0.010, 0.35)
    sb = np.array([0.0, 0.5, 1.0, -1.0])
    st = np.array([0.01, 0.01, 0.012, 0.01])
    p = quasi_steady_pressure(sb, st, law, RHO, CSTAR)
    assert p[0] == 0.0 and p[3] == 0.0, f"expected 0 Pa for no burning area, got {p}"
    assert np.all(np.abs(_balance(p[1:3], sb[1:3], st[1:3], law)) < 1e-12)


def _continuous_law():
    # three tabs whose rates meet at the boundaries 3 MPa and 8 MPa
    n = (0.6, 0.1, 0.45)
    edges = (3e6, 8e6)
    a0 = 0.006
    r_at = lambda a, nn, p: a * (p / 6.894757e6) ** nn  # noqa: E731
    a1 = r_at(a0, n[0], edges[0]) / (edges[0] / 6.894757e6) ** n[1]
    a2 = r_at(a1, n[1], edges[1]) / (edges[1] / 6.894757e6) ** n[2]
    return BurnRateLaw((BurnRateTab(a0, n[0], p_max=edges[0]), BurnRateTab(a1, n[1], p_min=edges[0], p_max=edges[1]),
                        BurnRateTab(a2, n[2], p_min=edges[1])))


def test_piecewise_continuous_law_is_continuous_and_self_consistent():
    law = _continuous_law()
    sb = np.linspace(0.05, 3.0, 20001)
    p = quasi_steady_pressure(sb, 0.002, law, RHO, CSTAR)
    assert p.min() < 3e6 and p.max() > 8e6, "the sweep must cross both tab boundaries"
    bal = np.max(np.abs(_balance(p, sb, 0.002, law)))
    assert bal < 1e-12, f"expected every sample to balance its own tab, worst {bal:.3g}"
    assert np.all(np.diff(p) > 0), "pressure must rise with burning area"
    # continuity: p ~ S_b^(1/(1-n)), so a step dS/S gives dp/p <= dS/S / (1 - n_max) (n_max = 0.6)
    jump = np.max(np.diff(np.log(p)) / np.diff(np.log(sb)))
    assert jump < 1 / (1 - 0.6) * 1.001, f"expected no jump at the tab boundaries, max dlnp/dlnS = {jump:.4f}"


def test_piecewise_discontinuous_law_captures_boundary():
    # the rate drops by 30 % above 5 MPa: for a band of S_b no tab is self-consistent and the
    # balance changes sign at the boundary, so the chamber sits at 5 MPa
    pb = 5e6
    law = BurnRateLaw((BurnRateTab(0.008, 0.4, p_max=pb), BurnRateTab(0.008 * 0.7, 0.4, p_min=pb)))
    sb = np.linspace(0.2, 2.0, 2001)
    p = quasi_steady_pressure(sb, 0.002, law, RHO, CSTAR)
    at_edge = p == pb
    assert at_edge.any(), "expected the boundary to capture some samples"
    below = RHO * sb * law.tabs[0].a_ref * (pb / 6.894757e6) ** 0.4 - pb * 0.002 / CSTAR  # lower tab at pb
    above = RHO * sb * law.tabs[1].a_ref * (pb / 6.894757e6) ** 0.4 - pb * 0.002 / CSTAR
    assert np.all((below[at_edge] >= 0) & (above[at_edge] < 0)), "captured samples must bracket the boundary"
    ok = ~at_edge
    assert np.max(np.abs(_balance(p[ok], sb[ok], 0.002, law))) < 1e-12
    assert np.all(np.diff(p) >= 0), "pressure must not fall as burning area rises"


def test_piecewise_multiple_roots_picks_lowest():
    # the rate jumps up by 50 % above 5 MPa: for a band of S_b both tabs are self-consistent;
    # the chamber reaches the lower root first from ignition
    pb = 5e6
    law = BurnRateLaw((BurnRateTab(0.008, 0.4, p_max=pb), BurnRateTab(0.012, 0.4, p_min=pb)))
    sb = np.linspace(0.2, 2.0, 2001)
    p = quasi_steady_pressure(sb, 0.002, law, RHO, CSTAR)
    k = RHO * CSTAR * sb / 0.002
    low = (0.008 / 6.894757e6**0.4 * k) ** (1 / 0.6)
    high = (0.012 / 6.894757e6**0.4 * k) ** (1 / 0.6)
    both = (low < pb) & (high >= pb)
    assert both.sum() > 10, "the sweep must contain samples with two self-consistent roots"
    expected = np.where(low < pb, low, high)
    assert np.allclose(p, expected, rtol=1e-13, atol=0), "expected the lowest self-consistent root"


def test_web_from_pressure_exact_cases():
    law = BurnRateLaw.single(0.007, 0.5, p_ref=4e6)
    t = np.linspace(0.0, 3.0, 301)
    R = web_from_pressure(t, np.full(t.size, 4e6), law)
    assert R[0] == 0.0
    assert np.allclose(R, 0.007 * t, rtol=1e-13, atol=0), "constant pressure burns at a_ref"
    # p = 4e6 (t/1 s)^2 -> r_b = 0.007 t, linear: the trapezoid rule is exact, R = 0.0035 t^2
    R = web_from_pressure(t, 4e6 * t**2, law)
    assert np.allclose(R, 0.0035 * t**2, rtol=1e-12, atol=1e-18), "expected R = 0.0035 t^2"
    R = web_from_pressure(t, np.full(t.size, -1.0), law)
    assert np.all(R == 0.0), "negative pressures must not burn"


ABL = Ablation(v_ref=2e-4, p_ref=6.894757e6, beta=0.2)


def _ivp(t, p_of_t, r0, abl):
    sol = solve_ivp(lambda tt, r: ablation_rate(r, p_of_t(tt), r0, abl), (t[0], t[-1]), [r0],
                    t_eval=t, rtol=1e-11, atol=1e-14, method="DOP853")
    return sol.y[0]


def test_radius_constant_pressure_matches_ode():
    t = np.linspace(0.0, 20.0, 201)
    r0 = 0.05
    p = 8e6
    r = radius_from_pressure(t, np.full(t.size, p), r0, ABL)
    ref = _ivp(t, lambda tt: p, r0, ABL)
    assert np.allclose(r, ref, rtol=1e-9, atol=0), f"expected ODE radius, worst {np.max(np.abs(r / ref - 1)):.3g}"
    assert r[-1] > r0 * 1.05, "the throat must have grown noticeably for the check to mean anything"


def test_radius_varying_pressure_matches_ode():
    t = np.linspace(0.0, 10.0, 20001)
    r0 = 0.01
    p_of_t = lambda tt: 6e6 * (1 + 0.5 * np.sin(1.3 * tt)) * np.minimum(tt / 0.2, 1.0)  # noqa: E731
    r = radius_from_pressure(t, p_of_t(t), r0, Ablation(v_ref=1e-4, beta=0.2))
    ref = _ivp(t, p_of_t, r0, Ablation(v_ref=1e-4, beta=0.2))
    # trapezoid error on dt = 5e-4 s of a smooth integrand: far below 1e-6 relative
    err = np.max(np.abs(r / ref - 1))
    assert err < 1e-6, f"expected radius within 1e-6 of the ODE, got {err:.3g}"
    assert r[-1] > 1.05 * r0


def test_radius_edge_cases():
    t = np.linspace(0.0, 1.0, 11)
    assert np.all(radius_from_pressure(t, np.full(11, 5e6), 0.02, Ablation(v_ref=0.0)) == 0.02)
    r = radius_from_pressure(t, np.full(11, -5e6), 0.02, ABL)
    assert np.all(r == pytest.approx(0.02, rel=1e-15)), "negative pressure must not ablate"
    rate = float(ablation_rate(0.04, ABL.p_ref, 0.02, ABL))
    assert rate == pytest.approx(2e-4 * 2.0**-0.2, rel=1e-14), f"expected v_ref (r/r0)^-beta, got {rate}"
