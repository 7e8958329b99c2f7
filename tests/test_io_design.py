"""YAML motor designs: schema, units, errors, round trip, the shipped subscale demo."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from srbfdp.errors import DesignError
from srbfdp.io.design_yaml import DesignLoader
from srbfdp.io.describe import burn_time_estimate, describe_design, design_quasi_steady_pressure
from srbfdp.io.design_save import design_to_dict, save_design
from srbfdp.io.design import load_design, parse_design

REPO = Path(__file__).resolve().parents[1]
DEMO = REPO / "configs" / "subscale-demo.yaml"

BASE = {
    "name": "t",
    "propellant": {"density": 1760, "burn_rate": {"a_ref": 7.0e-3, "p_ref": 6.895e6, "n": 0.35}, "cstar": 1550, "gamma": 1.18},
    "grain": {"burn_area_curve": {"web": [0.0, 0.01, 0.02], "area": [0.32, 0.34, 0.30]}, "initial_free_volume": 0.0029},
    "nozzle": {"throat_radius": 0.019, "exit_radius": 0.047, "efficiency": 0.98},
}


def design(**changes):
    """BASE with dotted-path changes; value None deletes the key."""
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        keys = path.split("__")
        node = d
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        if value is None:
            node.pop(keys[-1], None)
        else:
            node[keys[-1]] = value
    return d


def error_of(mapping, source="m.yaml") -> str:
    with pytest.raises(DesignError) as info:
        parse_design(mapping, source=source)
    return str(info.value)


# --- YAML reading -----------------------------------------------------------------------------


def test_loader_reads_exponent_floats():
    data = yaml.load("a: 4e-05\nb: 1e5\nc: 7.0e-3\nd: 12\ne: .5\nf: -2E+3\ng: name", Loader=DesignLoader)
    assert data == {"a": 4e-05, "b": 1e5, "c": 7.0e-3, "d": 12, "e": 0.5, "f": -2000.0, "g": "name"}, f"got {data}"
    assert all(isinstance(data[k], float) for k in "abcef"), f"expected floats, got {[type(v) for v in data.values()]}"


def test_not_yaml_empty_and_not_mapping(tmp_path):
    for text, words in [("a: [1, 2\nb: 3", "not a valid YAML"), ("", "empty"), ("# only a comment\n", "empty"), ("- 1\n- 2\n", "mapping")]:
        p = tmp_path / "bad.yaml"
        p.write_text(text)
        with pytest.raises(DesignError) as info:
            load_design(p)
        assert words in str(info.value) and "bad.yaml" in str(info.value), f"expected '{words}', got {info.value}"


def test_missing_file_and_suffix(tmp_path):
    with pytest.raises(DesignError, match="not found"):
        load_design(tmp_path / "nope.yaml")
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(DesignError, match="unknown design file type"):
        load_design(tmp_path / "x.json")


# --- schema -----------------------------------------------------------------------------------


def test_minimal_table_design():
    mo = parse_design(design(), source="dir/m.yaml")
    assert mo.name == "t" and mo.source == "dir/m.yaml"
    assert mo.grain.initial_free_volume == 0.0029
    np.testing.assert_array_equal(mo.grain.web, [0.0, 0.01, 0.02])
    assert mo.nozzle.throat_radius == 0.019 and mo.ambient_pressure == 101325.0
    assert mo.propellant.burn_rate.tabs[0].a_ref == 7.0e-3


def test_unit_strings_converted_per_field():
    d = design(
        propellant__density="1.76 g/cm^3",
        nozzle__throat_radius="0.75 in",
        nozzle__exit_radius="45 mm",
        ambient_pressure="14.7 psi",
        propellant__burn_rate={"a_ref": "0.28 in/s", "p_ref": "1000 psi", "n": 0.35},
        grain__burn_area_curve={"web": ["0 in", "0.5 in", "1 in"], "area": ["400 in^2", "420 in^2", "380 in^2"]},
        grain__initial_free_volume="180 in^3",
    )
    mo = parse_design(d)
    inch = 0.0254
    checks = {
        "density": (mo.propellant.density, 1760.0),
        "throat_radius": (mo.nozzle.throat_radius, 0.75 * inch),
        "exit_radius": (mo.nozzle.exit_radius, 0.045),
        "ambient": (mo.ambient_pressure, 14.7 * 6894.757293168),
        "a_ref": (mo.propellant.burn_rate.tabs[0].a_ref, 0.28 * inch),
        "p_ref": (mo.propellant.burn_rate.tabs[0].p_ref, 6894757.293168),
        "web": (mo.grain.web[1], 0.5 * inch),
        "area": (mo.grain.area[2], 380 * inch**2),
        "V0": (mo.grain.initial_free_volume, 180 * inch**3),
    }
    for what, (got, want) in checks.items():
        assert got == pytest.approx(want, rel=1e-9), f"{what}: expected {want}, got {got}"


def test_wrong_dimension_names_field():
    msg = error_of(design(nozzle__throat_radius="3 psi"))
    assert msg.startswith("m.yaml: nozzle.throat_radius:") and "length" in msg, msg


def test_burn_rate_a_si_and_default_p_ref():
    mo = parse_design(design(propellant__burn_rate={"a": 3.5e-5, "n": 0.33}))
    t = mo.propellant.burn_rate.tabs[0]
    assert t.p_ref == pytest.approx(6.894757e6, rel=1e-12)
    want = 3.5e-5 * 6.894757e6**0.33
    assert t.a_ref == pytest.approx(want, rel=1e-12), f"expected a_ref {want}, got {t.a_ref}"
    # rate at any pressure is a p^n
    assert float(mo.propellant.burn_rate.rate(3e6)) == pytest.approx(3.5e-5 * 3e6**0.33, rel=1e-12)
    assert "exactly one of a_ref" in error_of(design(propellant__burn_rate={"a": 3.5e-5, "a_ref": 7e-3, "n": 0.33}))


def test_piecewise_tabs():
    tabs = [
        {"a_ref": 5e-3, "n": 0.6, "p_min": 0, "p_max": "0.807 MPa"},
        {"a_ref": 8e-3, "n": 0.1, "p_min": "0.807 MPa", "p_max": 1.503e6},
        {"a_ref": 9e-3, "n": 0.3, "p_min": 1.503e6},
    ]
    mo = parse_design(design(propellant__burn_rate=tabs))
    law = mo.propellant.burn_rate
    assert len(law.tabs) == 3 and law.tabs[2].p_max == math.inf
    assert float(law.exponent(1.0e6)) == 0.1, "expected tab 1 at 1 MPa"
    gap = copy.deepcopy(tabs)
    gap[1]["p_min"] = 0.9e6
    msg = error_of(design(propellant__burn_rate=gap))
    assert "propellant.burn_rate" in msg and "contiguous" in msg, msg
    bad = copy.deepcopy(tabs)
    bad[0]["n"] = 1.2
    assert "propellant.burn_rate[0].n" in error_of(design(propellant__burn_rate=bad))


def test_cstar_from_flame_temperature_and_molar_mass():
    mo = parse_design(design(propellant__cstar=None, propellant__flame_temperature=3500, propellant__molar_mass=23.67, propellant__gamma=1.25))
    g = 1.25
    Gamma = math.sqrt(g) * (2 / (g + 1)) ** ((g + 1) / (2 * (g - 1)))
    want = math.sqrt(8314.462618 / 23.67 * 3500) / Gamma
    assert mo.propellant.cstar == pytest.approx(want, rel=1e-12), f"expected c* {want}, got {mo.propellant.cstar}"
    assert "propellant.cstar" in error_of(design(propellant__cstar=None))


def test_bates_geometry_grain():
    geo = {"type": "BATES", "segments": 4, "outer_diameter": 0.127, "core_diameter": 0.044, "length": 0.21, "inhibited_ends": "Neither"}
    mo = parse_design(design(grain={"geometry": geo}))
    r0 = mo.grain.burn_area(0.0)
    want = 4 * (np.pi * 0.044 * 0.21 + 2 * np.pi / 4 * (0.127**2 - 0.044**2))
    assert float(r0) == pytest.approx(want, rel=1e-12), f"expected S_b(0) {want}, got {r0}"
    v0 = 4 * np.pi / 4 * 0.044**2 * 0.21
    assert mo.grain.initial_free_volume == pytest.approx(v0, rel=1e-12)
    assert mo.grain.web_thickness == pytest.approx((0.127 - 0.044) / 2, rel=1e-12)


def test_finocyl_geometry_grain():
    geo = {"type": "finocyl", "outer_diameter": 0.086, "core_diameter": 0.0246, "length": 0.7, "fin_count": 0}
    mo = parse_design(design(grain={"geometry": geo}))
    want = np.pi * 0.0246 * 0.7 + 2 * np.pi / 4 * (0.086**2 - 0.0246**2)
    assert float(mo.grain.burn_area(0.0)) == pytest.approx(want, rel=0.01)


@pytest.mark.parametrize(
    "changes, field, words",
    [
        ({"grain__burn_area_curv": {"web": [0, 1], "area": [1, 1]}}, "grain.burn_area_curv", "did you mean 'burn_area_curve'"),
        ({"nozzle__throat_radus": 0.02}, "nozzle.throat_radus", "did you mean 'throat_radius'"),
        ({"propellant__burn_rate__nn": 0.3}, "propellant.burn_rate.nn", "did you mean 'n'"),
        ({"propellant__density": 0}, "propellant.density", "> 0"),
        ({"propellant__density": -5}, "propellant.density", "> 0"),
        ({"propellant__gamma": 1.0}, "propellant.gamma", "> 1"),
        ({"propellant__burn_rate__n": 1.0}, "propellant.burn_rate.n", "n >= 1 makes the quasi-steady pressure undefined"),
        ({"propellant__burn_rate__n": -1.5}, "propellant.burn_rate.n", "> -1"),
        ({"propellant__cstar": 0}, "propellant.cstar", "> 0"),
        ({"nozzle__throat_radius": 0}, "nozzle.throat_radius", "> 0"),
        ({"nozzle__exit_radius": 0.01}, "nozzle.exit_radius", "smaller than throat_radius"),
        ({"nozzle__efficiency": 1.2}, "nozzle.efficiency", "(0, 1]"),
        ({"nozzle__efficiency": 0}, "nozzle.efficiency", "(0, 1]"),
        ({"grain__burn_area_curve__web": [0.001, 0.01, 0.02]}, "grain.burn_area_curve.web", "start at 0"),
        ({"grain__burn_area_curve__web": [0.0, 0.02, 0.02]}, "grain.burn_area_curve.web", "strictly increasing"),
        ({"grain__burn_area_curve__area": [0.3, 0.3]}, "grain.burn_area_curve", "must match"),
        ({"grain__burn_area_curve": {"web": [0.0], "area": [0.3]}}, "grain.burn_area_curve.web", "at least 2"),
        ({"grain__burn_area_curve__area": [0.3, -0.1, 0.2]}, "grain.burn_area_curve.area", ">= 0"),
        ({"grain__initial_free_volume": 0}, "grain.initial_free_volume", "> 0"),
        ({"grain__initial_free_volume": None}, "grain.initial_free_volume", "required"),
        ({"grain__geometry": {"type": "star", "outer_diameter": 0.1}}, "grain.geometry", "unknown type 'star'"),
        ({"nozzle": None}, "nozzle", "missing"),
        ({"fault_sites": [{"name": "a", "geometry": "disk_edge"}]}, "fault_sites[0].disk_radius", "needs disk_radius"),
        ({"fault_sites": [{"name": "a", "geometry": "square"}]}, "fault_sites[0].geometry", "circular"),
        ({"fault_sites": [{"name": "a", "geometry": "circular", "jet_direction": "up"}]}, "fault_sites[0].jet_direction", "forward"),
        (
            {"fault_sites": [{"name": "a", "geometry": "circular"}, {"name": "a", "geometry": "circular"}]},
            "fault_sites[1].name",
            "duplicate",
        ),
        ({"propellant__burn_rate__a_ref": "lots"}, "propellant.burn_rate.a_ref", "lots"),
    ],
)
def test_impossible_values_name_the_field(changes, field, words):
    msg = error_of(design(**changes))
    assert msg.startswith(f"m.yaml: {field}: "), f"expected 'm.yaml: {field}: ...', got {msg!r}"
    assert words in msg, f"expected {words!r} in {msg!r}"
    assert "\n" not in msg, f"expected one line, got {msg!r}"


def test_geometry_with_both_curve_and_geometry():
    d = design(grain__geometry={"type": "bates", "outer_diameter": 0.1, "core_diameter": 0.03, "length": 0.1})
    assert "exactly one of burn_area_curve or geometry" in error_of(d)


def test_error_counts_further_problems():
    msg = error_of(design(propellant__density=-1, propellant__gamma=0.5, nozzle__throat_radius=-1))
    assert "(and 2 more errors)" in msg, msg


def test_optional_blocks_accepted():
    d = design(
        calibration={"from": ["a.csv"], "a_ref_factor": 1.02, "nested": {"x": [1, 2]}},
        uncertainty={"a_ref": 0.02, "cstar": 0.01},
        baseline={"web": [0.0, 0.01], "correction": [1.0, 1.01], "spread": [0.01, 0.02], "sources": ["a.csv"]},
        case={"metal": {"density": 7850, "specific_heat": 477, "conductivity": 42.7, "melting_point": "1426.85 degC"}},
    )
    mo = parse_design(d)
    assert mo.uncertainty.a_ref == 0.02 and mo.uncertainty.burn_area == 0.0
    assert mo.baseline.sources == ("a.csv",) and float(mo.baseline.correction[1]) == 1.01
    assert mo.case.metal.melting_point == pytest.approx(1700.0, rel=1e-9)
    assert "baseline" in error_of(design(baseline={"web": [0.0, 0.01], "correction": [1.0], "spread": [0.0, 0.0]}))


# --- round trip -------------------------------------------------------------------------------


def _assert_same(a, b):
    assert a.name == b.name
    assert a.propellant == b.propellant
    for f in ("web", "area"):
        np.testing.assert_array_equal(getattr(a.grain, f), getattr(b.grain, f))
    assert a.grain.initial_free_volume == b.grain.initial_free_volume
    assert a.grain.description == b.grain.description
    assert a.nozzle == b.nozzle and a.case == b.case and a.fault_sites == b.fault_sites
    assert a.ambient_pressure == b.ambient_pressure and a.uncertainty == b.uncertainty
    if a.baseline is None:
        assert b.baseline is None
    else:
        for f in ("web", "correction", "spread"):
            np.testing.assert_array_equal(getattr(a.baseline, f), getattr(b.baseline, f))
        assert a.baseline.sources == b.baseline.sources


def test_round_trip_demo(tmp_path):
    a = load_design(DEMO)
    out = save_design(a, tmp_path / "copy.yaml", comments="calibrated copy\nsecond line", extra={"calibration": {"factor": np.float64(1.03)}})
    text = out.read_text()
    assert text.startswith("# calibrated copy\n# second line\n") and "calibration:" in text
    assert "!!" not in text, "expected plain YAML without Python tags"
    b = load_design(out)
    _assert_same(a, b)


def test_round_trip_tabs_baseline_uncertainty(tmp_path):
    tabs = [{"a_ref": 5e-3, "n": 0.6, "p_max": 0.807e6}, {"a_ref": 8e-3, "n": 0.1, "p_min": 0.807e6}]
    d = design(
        propellant__burn_rate=tabs,
        propellant__flame_temperature=1600,
        uncertainty={"a_ref": 0.02},
        baseline={"web": [0.0, 0.01], "correction": [1.0, 1.01], "spread": [0.01, 0.02]},
        fault_sites=[{"name": "s", "geometry": "circular", "max_radius": 0.02}],
    )
    a = parse_design(d)
    b = load_design(save_design(a, tmp_path / "t.yaml"))
    _assert_same(a, b)
    assert design_to_dict(b) == design_to_dict(a)


def test_save_refuses_unknown_extra(tmp_path):
    with pytest.raises(DesignError):
        save_design(parse_design(design()), tmp_path / "x.yaml", extra={"bogus": 1})


# --- the shipped demo -------------------------------------------------------------------------


def test_subscale_demo_pressure_and_burn_time():
    mo = load_design(DEMO)
    # independent quasi-steady pressure p = (a rho_p c* S_b / A_t)^(1/(1-n)), a = a_ref / p_ref^n
    t = mo.propellant.burn_rate.tabs[0]
    a = t.a_ref / t.p_ref**t.n
    R = np.linspace(0.0, mo.grain.web_thickness, 500)
    sb = mo.grain.burn_area(R)
    At = np.pi * mo.nozzle.throat_radius**2
    p = (a * mo.propellant.density * mo.propellant.cstar * sb / At) ** (1 / (1 - t.n))
    assert 4.5e6 <= p.min() and p.max() <= 7.5e6, f"expected 4.5-7.5 MPa, got {p.min() / 1e6:.2f}-{p.max() / 1e6:.2f} MPa"
    tb = mo.grain.web_thickness / np.mean(a * p**t.n)
    assert 8.0 <= tb <= 12.0, f"expected a burn time of 8-12 s, got {tb:.2f} s"
    np.testing.assert_allclose(design_quasi_steady_pressure(mo, R), p, rtol=1e-12)
    assert burn_time_estimate(mo) == pytest.approx(tb, rel=0.02), f"expected about {tb:.2f} s, got {burn_time_estimate(mo):.2f}"
    sites = {s.name: s for s in mo.fault_sites}
    assert sites["port_closure"].geometry == "disk_edge" and sites["port_closure"].disk_radius == 0.010
    assert sites["side_wall"].max_radius == 0.02 and mo.case.metal.density == 7850
    assert mo.nozzle.ablation.v_ref == 2.0e-5


def test_describe_design_shows_units():
    text = describe_design(load_design(DEMO))
    for words in ("psi", " in)", "MPa", "mid-web", "burn time", "port_closure", "kg/m3", "m/s"):
        assert words in text, f"expected {words!r} in the description"
    assert len(text.splitlines()) > 15


def test_analysis_defaults_file_holds_the_built_in_defaults():
    from srbfdp.diagnose.analysis import AnalyzeOptions
    from srbfdp.io.options import load_analysis_options

    assert AnalyzeOptions(**load_analysis_options(REPO / "configs" / "analysis-defaults.yaml")) == AnalyzeOptions()


def test_analysis_options_file_is_checked(tmp_path):
    from srbfdp.errors import OptionError
    from srbfdp.io.options import load_analysis_options

    f = tmp_path / "opt.yaml"
    f.write_text("method: quasi-steady\ncalibrate_until: 2500 ms\ndetector: {threshold_sigma: 8}\n")
    assert load_analysis_options(f) == {"method": "quasi-steady", "calibrate_until": 2.5, "threshold": 8.0}
    f.write_text("metod: dynamic\n")
    with pytest.raises(OptionError, match="did you mean 'method'"):
        load_analysis_options(f)
    f.write_text("detector: {threshold_sigma: -1}\n")
    with pytest.raises(OptionError, match="detector.threshold_sigma"):
        load_analysis_options(f)


def test_misspelling_reported_before_the_missing_field():
    geo = {"type": "finocyl", "fin_cout": 2, "outer_diameter": 0.1, "core_diameter": 0.03, "length": 0.1}
    msg = error_of(design(grain={"geometry": geo}))
    assert msg.startswith("m.yaml: grain.geometry.fin_cout: unknown field; did you mean 'fin_count'?"), msg
    assert "(and 1 more error)" in msg, msg
    msg = error_of(design(propellant__burn_rate=[{"a_rf": 1e-3, "n": 0.3}]))
    assert msg.startswith("m.yaml: propellant.burn_rate[0].a_rf: unknown field; did you mean 'a_ref'?"), msg
