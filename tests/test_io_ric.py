"""openMotor .ric files: tags, grains, nozzle diameters, propellant tabs, real motors."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from srbfdp.errors import DesignError
from srbfdp.io.design import load_design
from srbfdp.io.describe import design_quasi_steady_pressure
from srbfdp.io.ric import RicLoader, load_ric
from srbfdp.physics.grain_analytic import rod_tube_burn_area
from srbfdp.physics.grain_ports import star_curve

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
    p.write_text(RIC.replace("type: BATES\n  - properties: {coreDiameter: 0.04", "type: Custom Grain\n  - properties: {coreDiameter: 0.04", 1))
    with pytest.raises(DesignError) as info:
        load_ric(p)
    msg = str(info.value)
    assert "grain 1: type 'Custom Grain' (a DXF core) is not supported yet; supported: BATES, Finocyl, Star Grain" in msg, msg
    assert "m.ric" in msg, msg


def _ric_with(grains: str) -> str:
    """RIC above with its grains replaced (each '- properties: {...}\n    type: ...')."""
    head, rest = RIC.split("  grains:\n")
    tail = rest[rest.index("  nozzle:") :]
    return head.replace("mapDim: 750", "mapDim: 400") + "  grains:\n" + grains + tail


# each type as openMotor writes it (lengths in m), and its initial port area from plane geometry [m2]
_W, _S = 0.01, -0.005
_XE = math.sqrt(0.045**2 - (_W / 2) ** 2)
_E = 0.01 / 0.045
GRAINS = {
    "Star Grain": ("{diameter: 0.09, inhibitedEnds: Neither, length: 0.1, numPoints: 5, pointLength: 0.025, pointWidth: 0.012}", None),
    "X Core": ("{diameter: 0.09, inhibitedEnds: Neither, length: 0.1, slotLength: 0.025, slotWidth: 0.006}", 4 * 0.025 * 0.006 - 0.006**2),
    "C Grain": (
        f"{{diameter: 0.09, inhibitedEnds: Top, length: 0.1, slotOffset: {_S}, slotWidth: {_W}}}",
        (_W / 2) * _XE + 0.045**2 * math.asin(_W / 0.09) - _S * _W,
    ),
    "D Grain": ("{diameter: 0.09, inhibitedEnds: Neither, length: 0.1, slotOffset: 0.01}", 0.045**2 * (math.acos(_E) - _E * math.sqrt(1 - _E**2))),
    "Moon Burner": ("{coreDiameter: 0.03, coreOffset: 0.01, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}", math.pi / 4 * 0.03**2),
    "Rod and Tube": (
        "{coreDiameter: 0.04, diameter: 0.09, inhibitedEnds: Neither, length: 0.1, rodDiameter: 0.02, supportDiameter: 0.005}",
        math.pi / 4 * (0.04**2 - 0.02**2),
    ),
    "Conical": (
        "{aftCoreDiameter: 0.04, diameter: 0.09, forwardCoreDiameter: 0.02, inhibitedEnds: Neither, length: 0.1}",
        math.pi / 12 * (0.02**2 + 0.02 * 0.04 + 0.04**2),  # frustum volume / L
    ),
}


@pytest.mark.parametrize("kind", list(GRAINS))
def test_each_grain_type_loads(tmp_path, kind):
    props, a_port = GRAINS[kind]
    p = tmp_path / "g.ric"
    p.write_text(_ric_with(f"  - properties: {props}\n    type: {kind}\n"))
    mo = load_design(p)
    gr = mo.grain
    assert kind in gr.description, gr.description
    if a_port is not None:
        assert gr.initial_free_volume == pytest.approx(a_port * 0.1, rel=0.005), f"{kind}: expected V0 {a_port * 0.1:.6g}"
    want = np.pi / 4 * 0.09**2 * 0.1 - gr.initial_free_volume
    got = gr.propellant_volume
    # Rod and Tube: the inert support is not propellant
    if kind == "Rod and Tube":
        want -= np.pi / 4 * 0.005**2 * 0.1
    assert got == pytest.approx(want, rel=0.01), f"{kind}: expected propellant {want:.6g} m3, got {got:.6g}"
    assert np.all(gr.area >= 0) and gr.area[0] > 0


def test_mixed_motor_combines(tmp_path):
    grains = (
        "  - properties: {diameter: 0.09, length: 0.05}\n    type: End Burner\n"
        f"  - properties: {GRAINS['Star Grain'][0]}\n    type: Star Grain\n"
        f"  - properties: {GRAINS['Rod and Tube'][0]}\n    type: Rod and Tube\n"
        "  - properties: {coreDiameter: 0.03, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}\n    type: BATES\n"
    )
    p = tmp_path / "mix.ric"
    p.write_text(_ric_with(grains))
    mo = load_design(p)
    gr = mo.grain
    # the end burner's web (its length, 0.05 m) is the longest; the others burn out before
    assert gr.web_thickness == pytest.approx(0.05, rel=1e-9)
    R = np.array([0.0, 0.004, 0.012, 0.02, 0.027, 0.031, 0.045])
    end = np.pi / 4 * 0.09**2
    sw, sa, _ = star_curve(0.09, 0.1, 5, 0.025, 0.012, map_dim=400)
    tube = rod_tube_burn_area(R, 0.09, 0.04, 0.02, 0.1, 0.005)
    want = end + np.where(R > sw[-1], 0.0, np.interp(R, sw, sa)) + tube + bates(R, 0.09, 0.03, 0.1, 2)
    np.testing.assert_allclose(gr.burn_area(R), want, rtol=2e-3, err_msg=f"expected the sum of the four grains {want}")
    assert gr.burn_area(0.045) == pytest.approx(end, rel=1e-9), "expected the end face alone at R = 45 mm"
    prop = np.pi / 4 * 0.09**2 * (0.05 + 0.1 * 3) - gr.initial_free_volume - np.pi / 4 * 0.005**2 * 0.1
    assert gr.propellant_volume == pytest.approx(prop, rel=0.01), f"expected {prop:.6g} m3, got {gr.propellant_volume:.6g}"


def test_end_burner_alone_is_refused(tmp_path):
    p = tmp_path / "eb.ric"
    p.write_text(_ric_with("  - properties: {diameter: 0.09, length: 0.2}\n    type: End Burner\n"))
    with pytest.raises(DesignError, match="no free volume at ignition"):
        load_ric(p)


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
    got = float(design_quasi_steady_pressure(mo, 0.0))
    assert got == pytest.approx(p0, rel=1e-9), f"expected p(R=0) {p0:.6g} Pa, got {got:.6g}"


@needs_real
@pytest.mark.parametrize(
    "folder, file, prop_mass",
    # openMotor 0.4.0's own regression results (test.yaml, data.regression.stats.propMass), kg
    [("o3100", "motor.ric", 15.545), ("o3800", "motor.ric", 15.545), ("n2950", "motor.ric", 5.585), ("p9100", "flight.ric", 33.435)],
)
def test_real_motors_propellant_mass(folder, file, prop_mass):
    path = REAL / folder / file
    mo = load_design(path)
    raw = yaml.load(path.read_text(), Loader=RicLoader)["data"]
    # openMotor's propMass is the loaded mass: the grains' cylinders less the ports
    cylinders = sum(np.pi / 4 * g["properties"]["diameter"] ** 2 * g["properties"]["length"] for g in raw["grains"])
    loaded = (cylinders - mo.grain.initial_free_volume) * mo.propellant.density
    assert loaded == pytest.approx(prop_mass, rel=0.003), f"{folder}: expected {prop_mass} kg (openMotor), got {loaded:.3f} kg"
    # all of it burns, except that a finocyl's contour next to the casing does not (openMotor's
    # casting-tube margin, model Eq. 39): what the sliver phase leaves is 1-2 % of the grain
    burned = mo.grain.propellant_volume * mo.propellant.density
    if any(g["type"] == "Finocyl" for g in raw["grains"]):
        assert 0 < loaded - burned < 0.02 * loaded, f"{folder}: burned {burned:.3f} of {loaded:.3f} kg"
    else:
        assert burned == pytest.approx(loaded, rel=1e-4)
    assert mo.name == folder


@needs_real
def test_n2950_finocyl_burn_time():
    from srbfdp.io.describe import burn_time_estimate

    mo = load_design(REAL / "n2950" / "motor.ric")
    tb = burn_time_estimate(mo)
    # openMotor 0.4.0 regression: 3.81 s; the measured firing: 3.75 s
    assert 3.5 < tb < 4.1, f"expected about 3.8 s, got {tb:.2f} s"


def test_missing_grain_property_names_the_grain(tmp_path):
    p = tmp_path / "m.ric"
    p.write_text(_ric_with("  - properties: {coreDiameter: 0.03, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}\n    type: Star Grain\n"))
    with pytest.raises(DesignError, match=r"grain 1 \(Star Grain\): missing 'numPoints'"):
        load_ric(p)
