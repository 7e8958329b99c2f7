"""Gas dynamics: isentropic ratios, the area-Mach inverse, thrust coefficient, mass flow."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.optimize import brentq

from srbfdp.physics import gas

# NACA Report 1135 (Ames Research Staff, "Equations, tables, and charts for compressible flow",
# 1953), Table I, gamma = 1.4, values as printed to 4 significant figures (quoted in the
# project brief; the same digits appear in every standard isentropic table). Each entry is
# (M, quantity, printed value, number of printed decimals). The comparison tolerance is
# 0.55 units of the last printed decimal: a bit over the 0.5-unit rounding of the table.
NACA_1135 = [
    (0.5, "T", 0.9524, 4), (0.5, "p", 0.8430, 4), (0.5, "rho", 0.8852, 4), (0.5, "A", 1.3398, 4),
    (1.5, "T", 0.6897, 4), (1.5, "p", 0.2724, 4), (1.5, "rho", 0.3950, 4), (1.5, "A", 1.1762, 4),
    (2.0, "T", 0.5556, 4), (2.0, "p", 0.1278, 4), (2.0, "rho", 0.2300, 4), (2.0, "A", 1.6875, 4),
    (3.0, "T", 0.3571, 4), (3.0, "p", 0.02722, 5), (3.0, "rho", 0.07623, 5), (3.0, "A", 4.2346, 4),
]
FUNCS = {"T": gas.temperature_ratio, "p": gas.pressure_ratio, "rho": gas.density_ratio, "A": gas.area_ratio}


@pytest.mark.parametrize("mach,quantity,value,decimals", NACA_1135)
def test_isentropic_ratios_against_naca_1135(mach, quantity, value, decimals):
    got = float(FUNCS[quantity](mach, 1.4))
    atol = 0.55 * 10.0**-decimals
    assert abs(got - value) <= atol, f"{quantity} at M={mach}: expected {value} (NACA 1135, +-{atol:g}), got {got:.7f}"


def test_vandenkerckhove_known_values():
    # Gamma(1.4) = sqrt(1.4) (1/1.2)^3 = 0.684731..., Gamma(1.2) = sqrt(1.2) (1/1.1)^5.5
    for g, expected in ((1.4, np.sqrt(1.4) / 1.2**3), (1.2, np.sqrt(1.2) * (1 / 1.1) ** 5.5)):
        got = float(gas.vandenkerckhove(g))
        assert got == pytest.approx(expected, rel=1e-14), f"Gamma({g}): expected {expected}, got {got}"
    assert float(gas.vandenkerckhove(1.4)) == pytest.approx(0.6847, abs=5.5e-5)


@pytest.mark.parametrize("gamma", [1.14, 1.2, 1.4, 1.67])
@pytest.mark.parametrize("supersonic", [True, False])
def test_mach_round_trip(gamma, supersonic):
    if supersonic:
        m = np.concatenate((np.geomspace(1.001, 20.0, 20001), [1.5, 2.0, 3.0, 20.0]))
    else:
        m = np.concatenate((np.geomspace(0.01, 0.999, 20001), [0.01, 0.5]))
    got = gas.mach_from_area_ratio(gas.area_ratio(m, gamma), gamma, supersonic=supersonic)
    err = np.max(np.abs(got / m - 1.0))
    # |M - 1| >= 1e-3: the inverse is conditioned to a few 1e-13 at worst there
    assert err < 1e-11, f"gamma={gamma} supersonic={supersonic}: expected round trip < 1e-11, got {err:.3g}"


@pytest.mark.parametrize("gamma", [1.14, 1.2, 1.4])
@pytest.mark.parametrize("supersonic", [True, False])
def test_mach_near_sonic_is_consistent_in_eps(gamma, supersonic):
    # near M = 1, M - 1 ~ sqrt(eps - 1): test the round trip in eps, which is well conditioned
    eps = 1.0 + np.geomspace(1e-15, 1e-2, 5000)
    m = gas.mach_from_area_ratio(eps, gamma, supersonic=supersonic)
    assert np.all(m > 1.0) if supersonic else np.all(m < 1.0), "root on the wrong branch"
    err = np.max(np.abs(gas.area_ratio(m, gamma) / eps - 1.0))
    assert err < 1e-14, f"expected eps round trip < 1e-14, got {err:.3g}"


def test_mach_at_eps_one_is_exactly_one():
    for sup in (True, False):
        got = gas.mach_from_area_ratio(np.array([1.0, 1.0]), 1.25, supersonic=sup)
        assert np.all(got == 1.0), f"expected exactly 1 at eps = 1, got {got}"
    assert float(gas.mach_from_area_ratio(1.0, 1.4)) == 1.0


def test_mach_rejects_eps_below_one():
    with pytest.raises(ValueError):
        gas.mach_from_area_ratio(np.array([2.0, 0.999]), 1.4)


def test_mach_large_eps_and_array_gamma():
    eps = np.array([1e3, 1e4, 1e8, 1e14])
    for g in (1.2, 1.4):
        m = gas.mach_from_area_ratio(eps, g)
        err = np.max(np.abs(gas.area_ratio(m, g) / eps - 1.0))
        assert err < 1e-13, f"gamma={g}: expected eps round trip < 1e-13 up to 1e14, got {err:.3g}"
        ms = gas.mach_from_area_ratio(eps, g, supersonic=False)
        err = np.max(np.abs(gas.area_ratio(ms, g) / eps - 1.0))
        assert err < 1e-13, f"gamma={g} subsonic: expected < 1e-13, got {err:.3g}"
    # a per-sample gamma takes the general path; it must agree with the scalar path
    g = np.array([1.2, 1.3, 1.4, 1.25])
    e = np.array([3.0, 10.0, 1.0, 1.0 + 1e-9])
    vec = gas.mach_from_area_ratio(e, g)
    one = np.array([float(gas.mach_from_area_ratio(ei, gi)) for ei, gi in zip(e, g)])
    assert np.allclose(vec, one, rtol=1e-12, atol=0), f"expected array gamma == scalar gamma, got {vec} vs {one}"


def test_mach_vectorised_speed():
    eps = np.random.default_rng(1).uniform(1.0, 1e4, 1_000_000)
    gas.mach_from_area_ratio(eps[:10], 1.2)  # build the cached table
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        gas.mach_from_area_ratio(eps, 1.2)
        best = min(best, time.perf_counter() - t)
    # measured ~0.05 s on a loaded 2-core machine; the bound only guards against a Python loop
    assert best < 0.5, f"expected 1e6 inversions well under a second, got {best:.3f} s"


def _independent_cf(g, eps, p, pa):
    """C_F by momentum, F = mdot u_e + (p_e - p_a) A_e, with M_e from brentq (no srbfdp code)."""
    k = (g + 1) / (2 * (g - 1))
    a_of_m = lambda m: (2 / (g + 1) * (1 + (g - 1) / 2 * m * m)) ** k / m  # noqa: E731
    me = brentq(lambda m: a_of_m(m) - eps, 1.0 + 1e-12, 100.0, xtol=1e-15, rtol=1e-15) if eps > 1 else 1.0
    te = 1 / (1 + (g - 1) / 2 * me * me)  # T_e/T0
    pe = te ** (g / (g - 1))
    big_gamma = np.sqrt(g) * (2 / (g + 1)) ** k
    # mdot/(p A*) = Gamma/sqrt(R T0); u_e = M_e sqrt(g R T_e)  ->  mdot u_e/(p A*) = Gamma M_e sqrt(g T_e/T0)
    return big_gamma * me * np.sqrt(g * te) + eps * (pe - pa / p), pe


def test_thrust_coefficient_vacuum_against_independent_momentum():
    for g, eps in ((1.2, 10.0), (1.2, 40.0), (1.25, 4.0), (1.4, 2.0)):
        expected, _ = _independent_cf(g, eps, 7e6, 0.0)
        got = float(gas.thrust_coefficient(g, eps, 7e6, 0.0))
        assert got == pytest.approx(expected, rel=1e-12), f"gamma={g} eps={eps}: expected C_F {expected}, got {got}"


def test_thrust_coefficient_optimum_expansion():
    g, eps, p = 1.2, 10.0, 7e6
    pe_p = float(gas.exit_pressure_ratio(eps, g))
    _, pe_indep = _independent_cf(g, eps, p, 0.0)
    assert pe_p == pytest.approx(pe_indep, rel=1e-12), f"expected p_e/p {pe_indep}, got {pe_p}"
    pa = pe_p * p  # ambient equal to the exit pressure: optimum expansion, no pressure term
    ideal = float(gas.vandenkerckhove(g)) * np.sqrt(2 * g / (g - 1) * (1 - pe_p ** ((g - 1) / g)))
    got = float(gas.thrust_coefficient(g, eps, p, pa))
    assert got == pytest.approx(ideal, rel=1e-13), f"expected C_F {ideal} at p_e = p_a, got {got}"
    # and C_F is stationary (a maximum) in eps there
    near = gas.thrust_coefficient(g, np.array([eps * 0.98, eps * 1.02]), p, pa)
    assert np.all(near < got), f"expected C_F maximum at optimum expansion, got {near} around {got}"


def test_thrust_coefficient_sonic_exit_closed_form():
    # eps = 1: momentum part Gamma sqrt(2g/(g+1)) = g (2/(g+1))^(g/(g-1)), so in vacuum
    # C_F = (g+1) (2/(g+1))^(g/(g-1)); for g = 1.4 that is 2.4 * 0.528282 = 1.26788
    for g in (1.2, 1.4):
        pstar = (2 / (g + 1)) ** (g / (g - 1))
        got = float(gas.thrust_coefficient(g, 1.0, 5e6, 0.0))
        assert got == pytest.approx((g + 1) * pstar, rel=1e-13), f"gamma={g}: expected {(g + 1) * pstar}, got {got}"
    got = float(gas.thrust_coefficient(1.4, 1.0, 5e6, 101325.0))
    expected = 1.4 * (1 / 1.2) ** 3.5 + (1 / 1.2) ** 3.5 - 101325.0 / 5e6
    assert got == pytest.approx(expected, rel=1e-13), f"expected {expected}, got {got}"
    assert 2.4 * (1 / 1.2) ** 3.5 == pytest.approx(1.26788, abs=6e-6)


def test_thrust_vectorised_and_sonic_exit():
    p = np.array([0.0, 1e6, 5e6, 7e6])
    at = np.array([1e-3, 1e-3, 1.1e-3, 1.2e-3])
    ae = 1e-2
    f = gas.thrust(p, at, ae, 1.2, efficiency=0.95, ambient_pressure=101325.0)
    expected = np.array([0.0] + [0.95 * _independent_cf(1.2, ae / a, pp, 101325.0)[0] * pp * a
                                 for pp, a in zip(p[1:], at[1:])])
    assert np.allclose(f, expected, rtol=1e-12, atol=0), f"expected {expected}, got {f}"
    cf0 = gas.thrust_coefficient(1.2, np.array([10.0, 1.0]), np.array([0.0, -5.0]), 101325.0)
    assert np.all(cf0 == 0.0), f"expected C_F = 0 (no flow) at p <= 0, got {cf0}"
    f1 = gas.thrust(5e6, 1e-3, None, 1.4, ambient_pressure=0.0)
    assert float(f1) == pytest.approx(2.4 * (1 / 1.2) ** 3.5 * 5e6 * 1e-3, rel=1e-13), f"sonic thrust, got {f1}"


def test_mass_flows_agree_and_cstar_relations():
    cstar, g, p, a = 1540.0, 1.2, 6e6, 2e-3
    rgt0 = float(gas.rgt0_from_cstar(cstar, g))
    assert rgt0 == pytest.approx((cstar * np.sqrt(1.2) * (1 / 1.1) ** 5.5) ** 2, rel=1e-14)
    assert float(gas.cstar_from_rgt0(rgt0, g)) == pytest.approx(cstar, rel=1e-14)
    m1 = float(gas.choked_mass_flow(p, a, cstar))
    m2 = float(gas.mass_flow_from_density(p, p / rgt0, a, g))
    assert m1 == pytest.approx(p * a / cstar, rel=1e-15)
    assert m2 == pytest.approx(m1, rel=1e-13), f"expected Gamma A sqrt(p rho) = p A/c* = {m1}, got {m2}"
    # thermochemistry: R_g = 8.314462618/0.025 = 332.5785 J/(kg K), T0 = 3000 K
    got = float(gas.cstar_from_thermo(1.2, 3000.0, 0.025))
    expected = np.sqrt(8.314462618 / 0.025 * 3000.0) / (np.sqrt(1.2) * (1 / 1.1) ** 5.5)
    assert got == pytest.approx(expected, rel=1e-14), f"expected c* {expected}, got {got}"
