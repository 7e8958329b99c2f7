"""Heat transfer to the hole wall: viscosity, fluxes, heating delay, erosion (Eq. 24-36)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from srbfdp.motor import Material
from srbfdp.physics import heat

# a carbon-steel-like wall
STEEL = Material(density=7850.0, specific_heat=600.0, conductivity=40.0, melting_point=1700.0,
                 latent_heat=2.7e5, initial_temperature=300.0, burning_velocity=7.6e-3)


def test_heating_delay_profile_ratio_is_16_over_pi():
    q = np.array([1e6, 5e6, 2e7])
    ratio = heat.heating_delay(q, STEEL, "integral") / heat.heating_delay(q, STEEL, "exact")
    assert np.allclose(ratio, 16 / np.pi, rtol=1e-14, atol=0), f"expected 16/pi = {16 / np.pi:.6f}, got {ratio}"
    assert np.all(np.isinf(heat.heating_delay(np.array([0.0, -1.0]), STEEL))), "no heat, no melting"


def test_exact_delay_matches_half_space_solution():
    # semi-infinite solid under a constant surface flux: T_s - T_i = (2 Q / k) sqrt(alpha t / pi),
    # alpha = k/(rho C) (Carslaw & Jaeger 2.9); solve it for T_s = T_mel
    q = 8e6
    alpha = STEEL.conductivity / (STEEL.density * STEEL.specific_heat)
    dT = STEEL.melting_point - STEEL.initial_temperature
    expected = np.pi / alpha * (dT * STEEL.conductivity / (2 * q)) ** 2
    got = float(heat.heating_delay(q, STEEL, "exact"))
    assert got == pytest.approx(expected, rel=1e-13), f"expected {expected} s, got {got}"


def test_integral_delay_matches_theta_ode():
    # integrate the theta form of Eq. 28 at constant Q and find when T_s reaches T_mel
    q = 6e6
    td = float(heat.heating_delay(q, STEEL, "integral"))

    def hit(t, y):
        return float(heat.wall_temperature_from_theta(y[0], t, STEEL)) - STEEL.melting_point

    hit.terminal = True
    sol = solve_ivp(lambda t, y: [float(heat.dtheta_dt(q, STEEL))], (1e-9, 10 * td), [0.0], events=hit,
                    rtol=1e-12, atol=1e-12)
    t_event = sol.t_events[0][0]
    assert t_event == pytest.approx(td, rel=1e-6), f"expected delay {td} s, ODE gives {t_event}"
    assert heat.wall_heating_rate is heat.dtheta_dt


def test_gas_viscosity_is_bartz_in_si():
    t, m = 3400.0, 0.0255
    imperial = 46.6e-10 * (25.5) ** 0.5 * (1.8 * t) ** 0.6  # lb/(in s), M in lb/lbmol, T in degR
    expected = imperial * 0.45359237 / 0.0254  # kg/(m s)
    got = float(heat.gas_viscosity(t, m))
    assert got == pytest.approx(expected, rel=1e-13), f"expected {expected} Pa s, got {got}"
    assert heat.BARTZ_VISCOSITY_SI == pytest.approx(1.184e-7, rel=5e-4)
    with pytest.raises(ValueError):
        heat.gas_viscosity(t, 25.5)  # g/mol by mistake


def test_convective_flux_is_dittus_boelter():
    gamma, t0, rgt0 = 1.2, 3400.0, 3400.0 * 8.314462618 / 0.0255
    p, d, ts, pr = 6e6, 0.01, 1700.0, 0.8
    got = float(heat.convective_flux(p, ts, d, gamma, rgt0, t0, prandtl=pr))
    # independent: Nu = 0.023 Re^0.8 Pr^0.4, h = Nu k / D, k = mu C_p / Pr
    rg = rgt0 / t0
    cp = gamma / (gamma - 1) * rg
    mu = heat.gas_viscosity(t0, 0.0255)
    G = np.sqrt(gamma) * (2 / (gamma + 1)) ** ((gamma + 1) / (2 * (gamma - 1))) * p / np.sqrt(rgt0)
    re = G * d / mu
    h = 0.023 * re**0.8 * pr**0.4 * (mu * cp / pr) / d
    expected = h * (t0 - ts)
    assert got == pytest.approx(expected, rel=1e-12), f"expected {expected} W/m2, got {got}"
    # scaling p^0.8 D^-0.2, and the paper's T* recovery
    q2 = float(heat.convective_flux(2 * p, ts, 2 * d, gamma, rgt0, t0, prandtl=pr))
    assert q2 / got == pytest.approx(2**0.8 * 2**-0.2, rel=1e-13)
    qt = float(heat.convective_flux(p, ts, d, gamma, rgt0, t0, recovery="throat", prandtl=pr))
    tstar = 2 * t0 / (gamma + 1)
    assert qt / got == pytest.approx((tstar - ts) / (t0 - ts), rel=1e-13)
    with pytest.raises(ValueError):
        heat.convective_flux(p, ts, d, gamma, rgt0, t0, recovery="wall")


def test_radiative_flux():
    t, ts, al = 3400.0, 1700.0, 16.0
    lam = (0.001 + 4e-4 * al) / 101325.0
    for p in (1e5, 7e6):
        expected = 5.670374419e-8 * (1 - np.exp(-lam * p)) * (t**4 - ts**4)
        got = float(heat.radiative_flux(p, t, ts, al))
        assert got == pytest.approx(expected, rel=1e-13), f"p={p}: expected {expected}, got {got}"
    # lambda p is not small at booster pressure: the exponential matters (7 MPa: lambda p ~ 0.51)
    assert lam * 7e6 > 0.5
    assert float(heat.radiative_flux(-1.0, t, ts, al)) == 0.0


def test_erosion_speed_eq35():
    q = 2e7
    expected = q / (7850.0 * (2.7e5 + 600.0 * 1400.0)) + 7.6e-3
    got = float(heat.erosion_speed(q, STEEL))
    assert got == pytest.approx(expected, rel=1e-14), f"expected {expected} m/s, got {got}"
    assert float(heat.erosion_speed(-1e6, STEEL)) == pytest.approx(7.6e-3, rel=1e-15), "negative flux: v_fb only"
