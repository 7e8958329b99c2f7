"""openMotor .ric files: tags, grains, nozzle diameters, propellant tabs, real motors."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from srbfdp.errors import DesignError
from srbfdp.io.design import load_design, quasi_steady_pressure
from srbfdp.io.ric import RicLoader, load_ric

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "realdata" / "openmotor_real"

needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="shared/realdata is absent")

RIC = """data:
  config: {ambPressure: 101324.99674500001, mapDim: 750}
  grains:
  - properties: {coreDiameter: 0.03, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}
    type: BATES
  - properties: {coreDiameter: 0.04, diameter: 0.09, inhibitedEnds: Top, length: 0.05}
    type: BATES
  nozzle: {convAngle: 45.0, divAngle: 15.0, efficiency: 0.88, exit: 0.05, throat: 0.02, throatLength: 0}
  propellant:
    density: 1800.0
    name: KNSB-ish
    tabs:
    - {a: 1.0e-04, k: 1.13, m: 39.9, maxPressure: 8.07e5, minPressure: 0.0, n: 0.319, t: 1600.0}
    - {a: 2.0e-05, k: 1.13, m: 39.9, maxPressure: 1.0e+07, minPressure: 8.07e5, n: 0.45, t: 1600.0}
type: !!python/object/apply:uilib.fileIO.fileTypes [3]
version: !!python/tuple [0, 5, 0]
"""


def bates(R, D, dc, L, k):
    """BATES burning area written out here, independent of the package. [m2]"""
    d = dc + 2 * R
    s = np.pi * d * (L - k * R) + k * np.pi / 4 * (D**2 - d**2)
    r_max = min((D - dc) / 2, L / k if k else np.inf)
    return np.where(R > r_max, 0.0, s)


def openmotor_cstar(k, t, m):
    Gamma = math.sqrt(k) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    return math.sqrt(8314.462618 / m * t) / Gamma


def test_loader_tolerates_python_tags():
    data = yaml.load(RIC, Loader=RicLoader)
    assert data["version"] == [0, 5, 0] and data["type"] == [3]


def test_synthetic_ric(tmp_path):
    p = tmp_path / "knsb.ric"
    p.write_text(RIC)
    mo = load_design(p)
    assert mo.name == "knsb" and mo.propellant.name == "KNSB-ish"
    assert mo.nozzle.throat_radius == pytest.approx(0.01) and mo.nozzle.exit_radius == pytest.approx(0.025)
    assert mo.nozzle.efficiency == 0.88 and mo.ambient_pressure == 101324.99674500001
    # two grains of different webs (0.03 and 0.025): the sum, each burning out on its own
    assert mo.grain.web_thickness == pytest.approx(0.03, rel=1e-9)
    R = np.array([0.0, 0.01, 0.0249, 0.0252, 0.029])
    want = bates(R, 0.09, 0.03, 0.1, 2) + bates(R, 0.09, 0.04, 0.05, 1)
    np.testing.assert_allclose(mo.grain.burn_area(R), want, rtol=2e-3, err_msg=f"expected {want}")
    v0 = np.pi / 4 * (0.03**2 * 0.1 + 0.04**2 * 0.05)
    assert mo.grain.initial_free_volume == pytest.approx(v0, rel=1e-12)
    law = mo.propellant.burn_rate
    assert len(law.tabs) == 2
    for p_, a, n in [(5e5, 1.0e-4, 0.319), (3e6, 2.0e-5, 0.45)]:
        got = float(law.rate(p_))
        assert got == pytest.approx(a * p_**n, rel=1e-12), f"expected r_b {a * p_**n} at {p_} Pa, got {got}"
    assert mo.propellant.cstar == pytest.approx(openmotor_cstar(1.13, 1600, 39.9), rel=1e-12)
    assert mo.propellant.gamma == 1.13 and mo.propellant.flame_temperature == 1600


def test_unsupported_grain_type(tmp_path):
    p = tmp_path / "m.ric"
    p.write_text(RIC.replace("type: BATES\n  - properties: {coreDiameter: 0.04", "type: Star Grain\n  - properties: {coreDiameter: 0.04", 1))
    with pytest.raises(DesignError) as info:
        load_ric(p)
    msg = str(info.value)
    assert "grain 1: type 'Star Grain' is not supported yet; supported: BATES" in msg and "m.ric" in msg, msg


def test_not_a_motor(tmp_path):
    p = tmp_path / "m.ric"
    p.write_text("data: {foo: 1}\n")
    with pytest.raises(DesignError, match="no data.grains"):
        load_ric(p)


@needs_real
def test_o3100_bates_curve_and_pressure():
    path = REAL / "o3100" / "motor.ric"
    raw = yaml.load(path.read_text(), Loader=RicLoader)["data"]
    mo = load_design(path)
    assert mo.name == "o3100"
    props = [gr["properties"] for gr in raw["grains"]]
    # at the table's nodes exactly, between them within the linear interpolation of a quadratic
    for R, rtol in [(mo.grain.web, 1e-12), (np.linspace(0.0, mo.grain.web_thickness, 97), 1e-5)]:
        want = sum(bates(R, p["diameter"], p["coreDiameter"], p["length"], 2) for p in props)
        np.testing.assert_allclose(mo.grain.burn_area(R), want, rtol=rtol, err_msg="expected the 4 x BATES formula")
    # openMotor's quasi-steady model: p = (a rho c* S_b / A_t)^(1/(1-n)), c* = sqrt(R T/M)/Gamma, no nozzle efficiency
    tab = raw["propellant"]["tabs"][0]
    cstar = openmotor_cstar(tab["k"], tab["t"], tab["m"])
    At = np.pi * (raw["nozzle"]["throat"] / 2) ** 2
    p0 = (tab["a"] * raw["propellant"]["density"] * cstar * want[0] / At) ** (1 / (1 - tab["n"]))
    got = float(quasi_steady_pressure(mo, 0.0))
    assert got == pytest.approx(p0, rel=1e-9), f"expected p(R=0) {p0:.6g} Pa, got {got:.6g}"


@needs_real
@pytest.mark.parametrize(
    "folder, file, prop_mass",
    # openMotor 0.4.0's own regression results (test.yaml, data.regression.stats.propMass), kg
    [("o3100", "motor.ric", 15.545), ("o3800", "motor.ric", 15.545), ("n2950", "motor.ric", 5.585), ("p9100", "flight.ric", 33.435)],
)
def test_real_motors_propellant_mass(folder, file, prop_mass):
    mo = load_design(REAL / folder / file)
    mass = mo.grain.propellant_volume * mo.propellant.density
    assert mass == pytest.approx(prop_mass, rel=0.003), f"{folder}: expected {prop_mass} kg (openMotor), got {mass:.3f} kg"
    assert mo.name == folder


@needs_real
def test_n2950_finocyl_burn_time():
    from srbfdp.io.design import burn_time_estimate

    mo = load_design(REAL / "n2950" / "motor.ric")
    tb = burn_time_estimate(mo)
    # openMotor 0.4.0 regression: 3.81 s; the measured firing: 3.75 s
    assert 3.5 < tb < 4.1, f"expected about 3.8 s, got {tb:.2f} s"
