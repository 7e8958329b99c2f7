"""The LDPM forward simulator against analytic limits and conservation laws."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, discharge_factor, simulate, thrust_components
from srbfdp.motor import Ablation
from srbfdp.physics.gas import vandenkerckhove
from srbfdp.physics.gas import rgt0_of

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"


@pytest.fixture(scope="module")
def motor():
    return load_design(ROOT / "configs" / "subscale-demo.yaml")


@pytest.fixture(scope="module")
def nominal(motor):
    return simulate(motor, rate=1000)


def _qs_pressure_closed_form(motor, s_b, s_t, rho_gas=0.0):
    """p = (a rho_p c* S_b / s_t)^(1/(1-n)), with (rho_p - rho) when rho_gas is given, single tab."""
    tab = motor.propellant.burn_rate.tabs[0]
    a = tab.a_ref / tab.p_ref**tab.n
    rho = motor.propellant.density - rho_gas
    return (a * rho * motor.propellant.cstar * s_b / s_t) ** (1.0 / (1.0 - tab.n))


def test_quasi_steady_limit_at_mid_burn(motor, nominal):
    """The simulated mid-burn pressure against the quasi-steady limit.

    The textbook form (a rho_p c* S_b/s_t)^(1/(1-n)) neglects the gas density against rho_p;
    the gap is rho/rho_p/(1-n), 0.4 % at 4 MPa and 0.55 % at the demo's 6.2 MPa. So: the textbook
    form within 0.5 % on a 4 MPa variant of the demo motor, and the form with (rho_p - rho)
    within 0.05 % on both.
    """
    low = motor.with_changes(propellant=dataclasses.replace(
        motor.propellant, burn_rate=motor.propellant.burn_rate.scaled(0.8)))
    for m, s, textbook in ((low, simulate(low, rate=1000), True), (motor, nominal, False)):
        i = np.searchsorted(s.time, 0.5 * s.burnout_s)
        rho = s.pressure[i] / rgt0_of(m.propellant)
        p_exact = _qs_pressure_closed_form(m, s.burn_area[i], s.throat_area[i], rho_gas=rho)
        err = s.pressure[i] / p_exact - 1.0
        assert abs(err) < 5e-4, f"with (rho_p - rho): expected < 0.05 %, got {err:.3%}"
        if textbook:
            p_qs = _qs_pressure_closed_form(m, s.burn_area[i], s.throat_area[i])
            err = s.pressure[i] / p_qs - 1.0
            assert abs(err) < 5e-3, f"(a rho_p c* S_b/s_t)^(1/(1-n)) at {p_qs/1e6:.2f} MPa: expected < 0.5 %, got {err:.3%}"


def test_mass_balance_closes(motor, nominal):
    mb = nominal.mass_balance(motor)
    assert abs(mb["relative_error"]) < 1e-3, mb
    # all the propellant burned by the end
    assert mb["burned_kg"] == pytest.approx(motor.propellant.density * motor.grain.propellant_volume, rel=1e-6)


def test_mass_balance_with_breach(motor):
    f = FaultSpec(motor.site("side_wall"), onset=3.0, initial_radius=2e-3, delay=0.3, erosion_rate=2e-3)
    s = simulate(motor, rate=500, fault=f)
    assert abs(s.mass_balance(motor)["relative_error"]) < 1e-3
    assert s.burnout_s is not None and s.time[-1] > s.burnout_s


def test_steady_temperature_is_flame_temperature(motor, nominal):
    s = nominal
    i = np.searchsorted(s.time, 0.5 * s.burnout_s)
    rgt = s.pressure[i] / s.density[i]
    assert rgt == pytest.approx(rgt0_of(motor.propellant), rel=2e-3)


def test_blowdown_to_ambient(motor, nominal):
    assert nominal.pressure[-1] < 1.2 * motor.ambient_pressure
    assert nominal.pressure[-1] >= 0.99 * motor.ambient_pressure


def test_discharge_factor_continuous_at_critical_ratio():
    g = 1.2
    crit = (2 / (g + 1)) ** (g / (g - 1))
    pa = 1e5
    below = discharge_factor(pa / (crit * (1 - 1e-9)), pa, g)
    above = discharge_factor(pa / (crit * (1 + 1e-9)), pa, g)
    assert below == pytest.approx(float(vandenkerckhove(g)), rel=1e-6)
    assert above == pytest.approx(below, rel=1e-5)
    assert discharge_factor(pa, pa, g) == 0.0


def test_hole_delay_and_growth(motor):
    f = FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=1e-3, delay=0.5, erosion_rate=3e-3)
    s = simulate(motor, rate=1000, fault=f)
    r = s.hole_radius
    assert np.all(r[s.time < 2.0] == 0)
    during = (s.time > 2.01) & (s.time < 2.49)
    assert np.allclose(r[during], 1e-3)
    later = (s.time > 2.6) & (s.time < 3.5)
    slope = np.polyfit(s.time[later], r[later], 1)[0]
    assert slope == pytest.approx(3e-3, rel=1e-3)
    assert np.all(np.diff(s.hole_area) >= -1e-15)


def test_disk_edge_saturates(motor):
    site = motor.site("port_closure")
    f = FaultSpec(site, onset=1.0, initial_radius=1e-3, delay=0.0, erosion_rate=2e-2)
    s = simulate(motor, rate=500, fault=f)
    assert s.hole_area.max() == pytest.approx(np.pi * site.disk_radius**2, rel=1e-9)


def test_heat_law_growth_slows_as_hole_grows(motor):
    f = FaultSpec(motor.site("side_wall"), onset=1.0, initial_radius=2e-3)
    s = simulate(motor, rate=500, fault=f)
    assert s.melt_s is not None and s.melt_s > 1.0
    grow = (s.time > s.melt_s + 0.05) & (s.time < s.burnout_s - 0.2)
    speed = np.gradient(s.hole_radius[grow], s.time[grow])
    # Q_c ~ R_h^-0.2 and p falls as the hole grows: the erosion speed falls
    assert speed[-1] < speed[0]


def test_forward_jet_opposes_nozzle_thrust_side_jet_does_not(motor):
    p = np.full(3, 5e6)
    s_t = np.full(3, motor.nozzle.throat_area)
    s_h = np.array([0.0, 1e-5, 5e-5])
    fwd = motor.site("port_closure")
    side = motor.site("side_wall")
    fn, fh, cell_fwd = thrust_components(motor, p, s_t, s_h, fwd)
    _, _, cell_side = thrust_components(motor, p, s_t, s_h, side)
    assert np.allclose(cell_fwd, fn - fh)
    assert np.allclose(cell_side, fn)
    assert fh[0] == 0 and fh[2] > fh[1] > 0


def test_process_noise_is_seeded_and_unbiased(motor):
    a = simulate(motor, rate=500, duration=3.0, process_noise=0.01, seed=4)
    b = simulate(motor, rate=500, duration=3.0, process_noise=0.01, seed=4)
    c = simulate(motor, rate=500, duration=3.0)
    assert np.array_equal(a.pressure, b.pressure)
    sel = (a.time > 1.0) & (a.time < 3.0)
    # stationary relative spread ~ 0.01 / sqrt(2 (1 - n)) = 0.88 %; the mean over seeds near 0
    means, stds = [], []
    for seed in range(4):
        r = simulate(motor, rate=500, duration=3.0, process_noise=0.01, seed=seed).pressure[sel] / c.pressure[sel] - 1
        means.append(r.mean())
        stds.append(r.std())
    assert abs(np.mean(means)) < 3e-3
    assert 0.004 < np.mean(stds) < 0.02


def test_ablating_throat_follows_integral_form(motor):
    """dr/dt = v (p/p_ref)^(1-beta) (r/r0)^-beta integrates to the closed form of docs/model.md."""
    from srbfdp.physics.ablation import radius_from_pressure

    m = motor.with_changes(nozzle=dataclasses.replace(motor.nozzle, ablation=Ablation(v_ref=1e-4, beta=0.2)))
    s = simulate(m, rate=1000)
    r = radius_from_pressure(s.time, s.pressure, m.nozzle.throat_radius, m.nozzle.ablation)
    live = s.pressure > 1.01 * m.ambient_pressure  # the simulator holds its state once blown down
    assert np.allclose(r[live], s.throat_radius[live], rtol=2e-5)


@pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")
def test_ric_bates_motor_follows_openmotor_quasi_steady_model():
    """o3100: the simulated mid-burn pressure against openMotor's model derived here from the raw .ric."""
    ric = REALDATA / "openmotor_real" / "o3100" / "motor.ric"

    class L(yaml.SafeLoader):
        pass

    L.add_multi_constructor("tag:yaml.org,2002:python/", lambda loader, suffix, node: None)
    raw = yaml.load(ric.read_text(), Loader=L)["data"]
    tab = raw["propellant"]["tabs"][0]
    g = raw["grains"][0]["properties"]
    n_grains = len(raw["grains"])
    k, T, M = tab["k"], tab["t"], tab["m"]
    gam = np.sqrt(k) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    cstar = np.sqrt(8314.462618 / M * T) / gam  # openMotor's c*
    a, n, rho = tab["a"], tab["n"], raw["propellant"]["density"]
    A_t = np.pi * (raw["nozzle"]["throat"] / 2) ** 2

    motor = load_design(ric)
    s = simulate(motor, rate=200)
    for frac in (0.3, 0.5, 0.7):
        i = np.searchsorted(s.time, frac * s.burnout_s)
        R = s.web[i]
        D, d, L_ = g["diameter"], g["coreDiameter"], g["length"]
        s_b = n_grains * (np.pi * (d + 2 * R) * (L_ - 2 * R) + 2 * np.pi / 4 * (D**2 - (d + 2 * R) ** 2))
        p_om = (a * rho * cstar * s_b / A_t) ** (1 / (1 - n))
        rho_gas = s.pressure[i] / (cstar * gam) ** 2
        p_om_dense = (a * (rho - rho_gas) * cstar * s_b / A_t) ** (1 / (1 - n))
        assert s.pressure[i] == pytest.approx(p_om, rel=5e-3), f"at {frac:.0%} of the burn"
        assert s.pressure[i] == pytest.approx(p_om_dense, rel=1e-3), f"at {frac:.0%} of the burn"
