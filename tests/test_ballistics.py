"""Ballistic figures (srbfdp.diagnose.ballistics) against hand-computed numbers on synthetic traces."""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.diagnose.ballistics import G0, ballistic_figures, motor_class

# A trapezoidal pressure trace: 0 until 0.1 s, a linear rise to P at 0.2 s, flat to 2.0 s, a linear
# fall to 0 at 2.5 s, 0 to 3 s; thrust = k * pressure.
P, K = 5.0e6, 1.0e-3
KNOTS_T = [0.0, 0.1, 0.2, 2.0, 2.5, 3.0]
KNOTS_P = [0.0, 0.0, P, P, 0.0, 0.0]


@pytest.fixture(scope="module")
def trapezoid():
    t = np.linspace(0.0, 3.0, 3001)  # 1 ms steps: every knot is a sample, the trapezoid is exact
    p = np.interp(t, KNOTS_T, KNOTS_P)
    return t, p, K * p


def test_trapezoid_times(trapezoid):
    t, p, f = trapezoid
    b = ballistic_figures(t, p, f)
    # 10 % of P is reached 10 % of the way up the rise (0.1 + 0.01 s) and 90 % of the way down the
    # fall (2.0 + 0.45 s)
    assert b.ignition_delay_s == pytest.approx(0.11, abs=1e-9)
    assert b.action_start_s == pytest.approx(0.11, abs=1e-9)
    assert b.action_end_s == pytest.approx(2.45, abs=1e-9)
    assert b.action_time_s == pytest.approx(2.34, abs=1e-9)
    # a sharp corner at 2.0 s: the two tangents are the trace's own segments, they meet there and
    # the bisector meets the trace there (the 1 % smoothing of the slopes moves nothing)
    assert b.web_burnout_s == pytest.approx(2.0, abs=0.002)
    assert b.burn_time_s == pytest.approx(2.0 - 0.11, abs=0.002)


def test_trapezoid_impulse_and_averages(trapezoid):
    t, p, f = trapezoid
    At, mp = 1.0e-4, 1.0
    b = ballistic_figures(t, p, f, throat_area_m2=At, propellant_mass_kg=mp)
    # integral of p over the whole trace: the trapezoid's area P * (1.8 + 0.1/2 + 0.5/2)
    p_total = P * (1.8 + 0.05 + 0.25)
    # over the action time, the rise below 10 % (0.01 s: P/10 * 0.01/2) and the fall below 10 %
    # (0.05 s: P/10 * 0.05/2) are left out
    p_action = p_total - P / 10 * 0.01 / 2 - P / 10 * 0.05 / 2
    assert b.total_impulse_Ns == pytest.approx(K * p_total, rel=1e-12)
    assert b.action_impulse_Ns == pytest.approx(K * p_action, rel=1e-12)
    assert b.pressure_integral_Pa_s == pytest.approx(p_action, rel=1e-12)
    assert b.average_pressure_Pa == pytest.approx(p_action / 2.34, rel=1e-12)
    assert b.average_thrust_N == pytest.approx(K * p_action / 2.34, rel=1e-12)
    assert b.max_pressure_Pa == P and b.max_thrust_N == pytest.approx(K * P)
    assert b.delivered_cstar_m_s == pytest.approx(p_action * At / mp, rel=1e-12)
    assert b.delivered_cf == pytest.approx(K * p_total / (p_action * At), rel=1e-12)
    assert b.delivered_isp_s == pytest.approx(K * p_total / (mp * G0), rel=1e-12)
    # 10 500 N s lies in N (10 240 - 20 480 N s), 2.54 % over its bottom
    assert b.motor_class == "N"
    assert b.class_percent == pytest.approx(100 * (10500 / 10240 - 1))


def test_ambient_is_subtracted(trapezoid):
    t, p, f = trapezoid
    a = ballistic_figures(t, p, f)
    b = ballistic_figures(t, p + 101325.0, f, ambient=101325.0, throat_area_m2=1e-4, propellant_mass_kg=1.0)
    # the 10 % level is of the rise above ambient: the same times
    assert b.action_time_s == pytest.approx(a.action_time_s)
    assert b.ignition_delay_s == pytest.approx(a.ignition_delay_s)
    # the pressure figures are absolute: ambient over the action time is added
    assert b.max_pressure_Pa == pytest.approx(P + 101325.0)
    assert b.pressure_integral_Pa_s == pytest.approx(a.pressure_integral_Pa_s + 101325.0 * 2.34)


def test_dead_load_cell_gives_no_impulse(trapezoid):
    t, p, _ = trapezoid
    b = ballistic_figures(t, p, np.zeros_like(t), propellant_mass_kg=1.0)
    assert b.total_impulse_Ns is None and b.motor_class is None and b.delivered_isp_s is None
    assert b.thrust_source == "none"
    assert any("exactly 0" in n for n in b.notes)
    assert b.action_time_s == pytest.approx(2.34)


@pytest.mark.parametrize(
    "impulse,letter",
    [
        (0.3125, "1/8A"), (0.3126, "1/4A"), (0.625, "1/4A"), (0.626, "1/2A"), (1.25, "1/2A"),
        (1.26, "A"), (2.5, "A"), (2.51, "B"), (5.0, "B"), (5.01, "C"), (10.0, "C"), (10.01, "D"),
        (20.0, "D"), (40.0, "E"), (80.0, "F"), (160.0, "G"), (320.0, "H"), (640.0, "I"), (1280.0, "J"),
        (1280.1, "K"), (2560.0, "K"), (5120.0, "L"), (10240.0, "M"), (20480.0, "N"), (40960.0, "O"),
        (40961.0, "P"),
    ],
)
def test_motor_class_boundaries(impulse, letter):
    # NAR/TRA: A = 1.26-2.50 N s, each letter doubling the upper bound 2.5 * 2^k
    assert motor_class(impulse)[0] == letter


def test_motor_class_percent_and_nonsense():
    assert motor_class(1920.0) == ("K", pytest.approx(50.0))  # 1.5 x the 1280 N s bottom of K
    assert motor_class(None) == (None, None)
    assert motor_class(0.0) == (None, None)
    assert motor_class(float("nan")) == (None, None)


def test_no_tail_off_gives_no_burn_time():
    t = np.linspace(0, 1, 200)
    p = np.full_like(t, 2e6)  # lit all through the record
    b = ballistic_figures(t, p)
    assert b.action_time_s == pytest.approx(1.0)
    assert b.burn_time_s is None


@pytest.mark.parametrize(
    "knots_p,corner",
    [
        ([0.0, 0.0, 6e6, 6e6, 4.5e6, 4.5e6, 0.0, 0.0], 6.0),  # boost-sustain: the web runs out at 6.0 s
        ([0.0, 0.0, 6e6, 5e6, 4.8e6, 3e6, 0.0, 0.0], 6.0),  # regressive down to 50 % of the peak
    ],
)
def test_burnout_at_the_corner_of_a_two_level_or_regressive_trace(knots_p, corner):
    """The tangents of a piecewise-linear trace are its own segments: their corner lies on the
    trace, so the bisector meets the trace there, at the last knee before the tail-off."""
    t = np.linspace(0.0, 7.0, 7001)
    p = np.interp(t, [0.0, 0.1, 0.2, 3.0, 3.2, 6.0, 6.5, 7.0], knots_p)
    b = ballistic_figures(t, p)
    assert b.web_burnout_s == pytest.approx(corner, abs=0.005)
    assert b.burn_time_s == pytest.approx(corner - b.action_start_s, abs=0.005)


def test_delivered_cstar_of_a_simulated_firing_is_the_design_cstar():
    """Mass balance (docs/model.md: m_dot = p A_t / c*): integral p dt A_t / m_p returns the
    design's c* for a simulated firing with a fixed throat, up to the gas left in the chamber
    and the propellant burned outside the action time (< 1 %)."""
    import dataclasses
    from pathlib import Path

    from srbfdp.diagnose.ballistics import propellant_mass
    from srbfdp.io.design import load_design
    from srbfdp.model.ldpm import simulate
    from srbfdp.motor import Ablation

    root = Path(__file__).resolve().parents[1]
    m = load_design(root / "configs" / "subscale-demo.yaml")
    m = m.with_changes(nozzle=dataclasses.replace(m.nozzle, ablation=Ablation()))
    sim = simulate(m, rate=1000)
    b = ballistic_figures(sim.time, sim.pressure, sim.thrust, throat_area_m2=m.nozzle.throat_area,
                          propellant_mass_kg=propellant_mass(m), ambient=m.ambient_pressure)
    assert b.delivered_cstar_m_s == pytest.approx(m.propellant.cstar, rel=0.01)
    assert b.delivered_isp_s == pytest.approx(b.total_impulse_Ns / (propellant_mass(m) * G0))
    assert b.total_impulse_Ns == pytest.approx(float(np.trapezoid(sim.thrust, sim.time)), rel=1e-12)


def test_simulate_prints_the_ballistic_figures(tmp_path, capsys):
    from pathlib import Path

    from srbfdp.cli import main

    root = Path(__file__).resolve().parents[1]
    assert main(["simulate", "--motor", str(root / "configs" / "subscale-demo.yaml"), "--out",
                 str(tmp_path / "s.csv"), "--rate", "200"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    for word in ("ignition delay", "action time", "burn time", "total impulse", "class", "delivered c*", "Isp"):
        assert word in out


def test_cli_propellant_mass(tmp_path, capsys):
    import json
    from pathlib import Path

    from srbfdp.cli import main

    root = Path(__file__).resolve().parents[1]
    firing = root / "sample_firings" / "nominal.csv"
    assert main(["analyze", str(firing), "--out", str(tmp_path / "r"), "--propellant-mass", "2.5kg"]) == 0
    b = json.loads((tmp_path / "r" / "summary.json").read_text())["ballistics"]
    assert b["propellant_mass_kg"] == pytest.approx(2.5)
    assert b["delivered_isp_s"] == pytest.approx(b["total_impulse_Ns"] / (2.5 * G0))
    capsys.readouterr()
    assert main(["analyze", str(firing), "--out", str(tmp_path / "r2"), "--propellant-mass=-1kg"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--propellant-mass" in err[0] and "positive" in err[0]
    assert not (tmp_path / "r2").exists()


# ---- the one tangent-bisector construction (srbfdp.numerics.tangent_bisector) ------------------

def _fillet_trace(radius, m1=-0.15, m2=-5.0, uc=0.8, n=20001):
    """A regressive plateau v = 1 + m1 u and a straight tail-off of slope m2 meeting at u = uc, the
    corner rounded by a circular arc of ``radius`` tangent to both, in the construction's own scaled
    axes (u = t / action time, v = level / peak: the trace starts at its peak, above the 10 % level,
    and the tail reaches 10 % of the peak at u = 1). Returns (u, v, the arc's point on the bisector)."""
    import math

    vc = 1 + m1 * uc
    u_end = uc + (0.1 - vc) / m2
    d1 = np.array([-1.0, -m1]) / math.hypot(1, m1)  # back along the plateau
    d2 = np.array([1.0, m2]) / math.hypot(1, m2)  # forward along the tail
    half = 0.5 * math.acos(float(d1 @ d2))
    bis = (d1 + d2) / np.linalg.norm(d1 + d2)
    corner = np.array([uc, vc])
    centre = corner + radius / math.sin(half) * bis
    a1, a2 = corner + radius / math.tan(half) * d1, corner + radius / math.tan(half) * d2
    target = corner + (radius / math.sin(half) - radius) * bis  # where the bisector meets the arc
    u = np.linspace(0.0, 1.2 * u_end, n)
    v = np.where(u < uc, 1 + m1 * u, vc + m2 * (u - uc))
    arc = (u > a1[0]) & (u < a2[0])
    v[arc] = centre[1] + np.sqrt(radius**2 - (u[arc] - centre[0]) ** 2)
    return u / u_end, np.clip(v, 0.0, None), target[0] / u_end


@pytest.mark.parametrize("radius,tol", [(0.0, 1e-5), (0.02, 2e-3)])
def test_tangent_bisector_known_answer(radius, tol):
    """Sharp corner: the tangents are the trace's own segments and the bisector meets the trace at
    the corner. Rounded corner: the bisector meets the arc at (R / sin(phi/2) - R) from the corner
    (phi the angle of the tangents); the least-squares tangents take in the arc's ends, a bias of
    < 0.2 % of the action time for an arc of 2 % of it."""
    from srbfdp.numerics.tangent_bisector import action_bounds, tangent_bisector

    u, v, u_bo = _fillet_trace(radius)
    t, x = 3.0 * u, 4.0e6 * v  # 3 s of action time, 4 MPa peak: the answer scales with them
    t_on, t_off = action_bounds(t, x)
    assert t_on == 0.0 and t_off == pytest.approx(3.0, abs=1e-3)
    b = tangent_bisector(t, x, t_on, t_off)
    assert b.burnout_s == pytest.approx(3.0 * u_bo, abs=tol * 3.0)
    assert b.burnout_s < b.steepest_s  # before the steepest fall (a round corner: even before the knee)
    if radius == 0.0:  # the tangents are the segments: slopes and corner exact
        u_end = 0.8 + (0.1 - 0.88) / -5.0  # where the tail reaches 10 %, in the unscaled u
        assert b.corner_s == pytest.approx(3.0 * 0.8 / u_end, abs=1e-4)
        assert b.plateau_slope == pytest.approx(-0.15 * u_end * 4e6 / 3.0, rel=1e-3)
        assert b.tail_slope == pytest.approx(-5.0 * u_end * 4e6 / 3.0, rel=1e-3)


def test_thrust_only_figures_are_those_of_the_thrust_trace(trapezoid):
    """A thrust-only firing (a .eng curve): the times on the thrust trace, which here is K p, so
    the same as on the pressure; impulse, class and I_sp as before; no pressure, c* or C_F."""
    t, p, f = trapezoid
    a = ballistic_figures(t, p, f, throat_area_m2=1e-4, propellant_mass_kg=1.0)
    b = ballistic_figures(t, None, f, throat_area_m2=1e-4, propellant_mass_kg=1.0)
    for key in ("ignition_delay_s", "action_time_s", "burn_time_s", "total_impulse_Ns", "average_thrust_N",
                "max_thrust_N", "delivered_isp_s", "class_percent"):
        assert getattr(b, key) == pytest.approx(getattr(a, key), rel=1e-9), key
    assert b.motor_class == a.motor_class == "N"
    assert b.max_pressure_Pa is None and b.delivered_cstar_m_s is None and b.delivered_cf is None
    assert b.throat_area_m2 is None and any("thrust only" in n for n in b.notes)


REALDATA = __import__("pathlib").Path(__file__).resolve().parents[2] / "shared" / "realdata"


@pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")
@pytest.mark.parametrize("folder,file,prop_mass", [("o3100", "motor.ric", 15.545), ("n2950", "motor.ric", 5.585),
                                                    ("p9100", "flight.ric", 33.435)])
def test_loaded_propellant_mass_of_ric_designs(folder, file, prop_mass):
    """c* and I_sp take the loaded mass: openMotor's propMass (its regression results), which for
    a finocyl holds the sliver the design curve does not burn (n2950: 1.5 %); the grain sizes come
    from the design's description (0.1 mm), hence 0.3 %."""
    from srbfdp.diagnose.ballistics import burned_propellant_mass, propellant_mass
    from srbfdp.io.design import load_design

    m = load_design(REALDATA / "openmotor_real" / folder / file)
    assert propellant_mass(m) == pytest.approx(prop_mass, rel=0.003)
    burned = burned_propellant_mass(m)
    if folder == "o3100":  # BATES: everything burns, the two are one number
        assert propellant_mass(m) == burned
    else:
        assert propellant_mass(m) > burned * 1.002


def test_loaded_mass_of_a_yaml_design_is_the_burned_mass():
    from pathlib import Path

    from srbfdp.diagnose.ballistics import burned_propellant_mass, propellant_mass
    from srbfdp.io.design import load_design

    m = load_design(Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml")
    assert propellant_mass(m) == burned_propellant_mass(m)


# ---- one delivered thrust coefficient (srbfdp.physics.nozzle_losses) -----------------------------

def _lossy_demo():
    """subscale-demo with openMotor's nozzle losses (as a .ric design has them) and its ablating throat."""
    import dataclasses
    from pathlib import Path

    from srbfdp.io.design import load_design

    m = load_design(Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml")
    return m.with_changes(nozzle=dataclasses.replace(m.nozzle, loss_model="openmotor", divergence_half_angle=15.0,
                                                     throat_length=0.6 * m.nozzle.throat_radius), fault_sites=())


@pytest.mark.parametrize("design", ["demo-openmotor", "o3100"])
def test_load_cell_throat_of_a_ric_design_is_the_simulated_throat(design):
    """F/(C_F,eff p) with the design's own losses (Eq. 37) returns the throat the simulation burned
    (eta C_F alone put a .ric design's throat 3.5-4.5 % off)."""
    from srbfdp.diagnose.calibration import thrust_throat
    from srbfdp.model.ldpm import simulate

    if design == "o3100":
        if not REALDATA.exists():
            pytest.skip("shared/realdata is absent")
        from srbfdp.io.design import load_design

        m = load_design(REALDATA / "openmotor_real" / "o3100" / "motor.ric")
    else:
        m = _lossy_demo()
    assert m.nozzle.loss_model == "openmotor" and m.nozzle.throat_length > 0
    sim = simulate(m, rate=200.0)
    burn = sim.pressure > m.ambient_pressure + 0.3 * (sim.pressure.max() - m.ambient_pressure)
    s_t = thrust_throat(sim.time[burn], sim.pressure[burn], sim.thrust[burn], m)
    np.testing.assert_allclose(s_t, sim.throat_area[burn], rtol=0.005)
    if design == "demo-openmotor":  # the throat ablates: the fixed point follows it
        assert sim.throat_area[burn][-1] > 1.01 * sim.throat_area[burn][0]


def test_validation_thrust_restates_the_same_losses():
    """The validation chamber's own restatement of Eq. 37 (it may not import the package's physics)
    gives the thrust coefficient of srbfdp.physics.nozzle_losses; a YAML nozzle stays eta C_F."""
    from srbfdp.physics.nozzle_losses import delivered_thrust_coefficient
    from srbfdp.validation.ballistics import load_cell, nozzle_losses, thrust_coefficient

    m = _lossy_demo()
    noz, g, pa = m.nozzle, m.propellant.gamma, m.ambient_pressure
    p = np.linspace(1e6, 8e6, 5)
    A_t = noz.throat_area * np.linspace(1.0, 1.3, 5)
    F = load_cell(g, noz.efficiency, noz.exit_area, p, p, A_t, np.zeros(5), 0.0, pa, losses=nozzle_losses(noz))
    np.testing.assert_allclose(F, delivered_thrust_coefficient(noz, g, p, A_t, pa) * p * A_t, rtol=1e-9)
    import dataclasses

    plain = dataclasses.replace(noz, loss_model="efficiency")
    assert nozzle_losses(plain) is None
    np.testing.assert_allclose(delivered_thrust_coefficient(plain, g, p, A_t, pa),
                               noz.efficiency * thrust_coefficient(g, noz.exit_area / A_t, p, pa), rtol=1e-9)
