"""srbfdp against openMotor's own equations on the real .ric motors (docs/model.md Eq. 37-39).

The reference here is written from openMotor's description (github.com/reilleya/openMotor,
``motorlib/motor.py``, ``nozzle.py``, ``grain.py``, ``grains/finocyl.py``), independently of the
package and vectorised:

- pressure: quasi-steady, p = (K_n rho a c*)^(1/(1-n)), K_n = S_b/A_t, c* from k, T, M;
- time: dR/dt = a p^n integrated over the web, t(R) = int dR/(a p^n) (the limit of openMotor's
  explicit steps); each grain stops with ``burnoutWebThres`` of web left (srbfdp burns it: its
  burnout drop comes burnoutWebThres / r_b later, inside the excluded window);
- throat erosion: openMotor's dD_t/dt = 2 c_e p gives, with dR/dt = a p^n and
  p^(1-n) = rho a c* S_b / A_t, the closed form r_t^3 = r_t0^3 + (3 c_e rho c*/pi) int S_b dR;
- thrust: the ideal C_F with p_e from the design expansion ratio, times openMotor's
  divergence, throat-length and skin factors and the efficiency;
- finocyl: openMotor's core map (np.linspace grid over the diameter, core and fins opened),
  the distance from the port pixels (openMotor's fast marching solves this Eikonal; here the
  exact Euclidean distance transform), the face area from pixel counts smoothed by a
  Savitzky-Golay filter (31, 5), the perimeter from the level contours less the points within
  3 pixels of the map's edge.

Comparison windows: from 0.1 s (the LDPM fills the chamber from ambient, openMotor starts at the
quasi-steady pressure) to 0.1 s before the last burnout, leaving out each grain's burnout drop:
from 0.1 s before its front first touches the casing to 0.2 s after openMotor's burnout of it
(for a BATES grain the two coincide; for a finocyl it is the sliver tail). The 0.2 s hold the
LDPM's own drop: it burns the burnoutWebThres openMotor leaves (burnoutWebThres/r_b, ~0.05 s
later) and then relaxes with the chamber's time constant.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml

REAL = Path(__file__).resolve().parents[1].parent / "shared" / "realdata" / "openmotor_real"
MOTORS = ("n2950", "o3100", "o3800", "p9100")
needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="shared/realdata/openmotor_real is absent")

R_UNIVERSAL = 8314.462618  # J/(kmol K), openMotor's gas constant


def ric_path(name: str) -> Path:
    return next((REAL / name).glob("*.ric"))


class _Loader(yaml.SafeLoader):
    """Plain YAML with openMotor's python tags read as data (independent of srbfdp's loader)."""


_Loader.add_multi_constructor(
    "tag:yaml.org,2002:python/",
    lambda loader, suffix, node: loader.construct_sequence(node) if isinstance(node, yaml.SequenceNode) else None,
)


def read_ric(name: str) -> dict:
    return yaml.load(ric_path(name).read_text(), Loader=_Loader)


# --- openMotor's algorithm -------------------------------------------------------------------


def om_bates(props):
    """openMotor's BATES: core pi (d_c + 2R) (L - 2R) plus two faces; web min(wall, L/2)."""
    D, dc, L = props["diameter"], props["coreDiameter"], props["length"]
    web = min((D - dc) / 2, L / 2)

    def sb(R):
        d = dc + 2 * R
        return np.pi * d * (L - 2 * R) + 2 * np.pi / 4 * (D**2 - d**2)

    return sb, web, web


def om_finocyl_map(props, map_dim, pixel_centres=True):
    """openMotor's finocyl core map and regression map (normalised: grain radius 1).

    openMotor measures the regression from the port's pixel centres, about half a pixel behind
    the port's boundary; ``pixel_centres=False`` measures from the boundary instead (for the
    tail, where that half pixel is the whole difference).
    """
    from scipy.ndimage import distance_transform_edt

    D, dc = props["diameter"], props["coreDiameter"]
    nf, fw, fl = int(props["numFins"]), props["finWidth"], props["finLength"]
    x = np.linspace(-1, 1, map_dim)
    X, Y = np.meshgrid(x, x)
    valid = X**2 + Y**2 <= 1
    rc = dc / D
    port = X**2 + Y**2 < rc**2
    th = 2 * np.pi * np.arange(nf) / nf
    a, b = np.cos(th)[:, None, None], np.sin(th)[:, None, None]
    along = b * X - a * Y
    port |= np.any((np.abs(a * X + b * Y) < fw / D) & (along > 0) & (along < 2 * fl / D + rc), axis=0)
    # openMotor: skfmm.distance(map, dx=1/mapDim) * 2, masked outside the casing
    dist = distance_transform_edt(~port)
    if not pixel_centres:
        dist = np.maximum(dist - 0.5, 0.0)
    reg = np.where(valid, dist * 2.0 / map_dim, 0.0)
    return X, Y, valid, reg


def om_finocyl(props, map_dim, n_levels=160, pixel_centres=True):
    """openMotor's finocyl S_b(R) [m2], its web and the web at which the front meets the casing [m]."""
    import contourpy
    from scipy.signal import savgol_filter

    D, L = props["diameter"], props["length"]
    X, Y, valid, reg = om_finocyl_map(props, map_dim, pixel_centres)
    top = reg.max()
    polled = np.arange(int(top * map_dim) + 2) / map_dim
    flat = np.sort(reg[valid])
    face = savgol_filter((flat.size - np.searchsorted(flat, polled, side="right")) * D**2 / map_dim**2, 31, 5)
    gen = contourpy.contour_generator(np.arange(map_dim), np.arange(map_dim), reg, name="serial")
    c = map_dim / 2
    levels = np.linspace(0, top, n_levels)
    perimeter = np.zeros(levels.size)
    for i, level in enumerate(levels):  # loop over contour levels
        for line in gen.lines(level):
            seg = np.hypot(*(line - np.roll(line, 1, axis=0)).T)
            kept = np.hypot(line[:, 0] - c, line[:, 1] - c) < c - 3  # openMotor's geometry.length
            perimeter[i] += seg[1:][kept[1:]].sum() * D / map_dim

    def sb(R):
        Rn = 2 * np.asarray(R, dtype=float) / D
        return np.interp(Rn, levels, perimeter) * (L - 2 * np.asarray(R)) + 2 * np.interp(Rn, polled, face)

    ring = valid & (X**2 + Y**2 > (1 - 4.0 / map_dim) ** 2)
    return sb, top * D / 2, reg[ring].min() * D / 2


@cache
def _grain_model(name: str, index: int, pixel_centres: bool = True):
    data = read_ric(name)["data"]
    g = data["grains"][index]
    if g["type"] == "BATES":
        return om_bates(g["properties"])
    return om_finocyl(g["properties"], int(data["config"]["mapDim"]), pixel_centres=pixel_centres)


def om_reference(name: str, erosion: float | None = None, n: int = 4000) -> dict:
    """openMotor's simulation of a real motor, vectorised over the web (see the module docstring)."""
    data = read_ric(name)["data"]
    cfg, noz, prop = data["config"], data["nozzle"], data["propellant"]
    grains = [_grain_model(name, i) for i in range(len(data["grains"]))]
    cut = cfg["burnoutWebThres"]
    R = np.linspace(0, max(w for _, w, _ in grains) - cut, n)
    S = sum(np.where(R <= w - cut, f(np.minimum(R, w)), 0.0) for f, w, _ in grains)
    (tab,) = prop["tabs"]
    a, nn, k = tab["a"], tab["n"], tab["k"]
    rho = prop["density"]
    cstar = 1 / math.sqrt(k / (R_UNIVERSAL / tab["m"] * tab["t"]) * (2 / (k + 1)) ** ((k + 1) / (k - 1)))
    c_e = noz.get("erosionCoeff", 0.0) if erosion is None else erosion
    int_s = np.concatenate([[0], np.cumsum(0.5 * (S[1:] + S[:-1]) * np.diff(R))])
    r_t = ((noz["throat"] / 2) ** 3 + 3 * c_e * rho * cstar / np.pi * int_s) ** (1 / 3)
    A_t = np.pi * r_t**2
    p = (S / A_t * rho * a * cstar) ** (1 / (1 - nn))
    inv_rate = 1 / (a * p**nn)
    t = np.concatenate([[0], np.cumsum(0.5 * (inv_rate[1:] + inv_rate[:-1]) * np.diff(R))])
    from scipy.optimize import brentq

    eps = (noz["exit"] / noz["throat"]) ** 2  # openMotor: the design expansion, also when eroded

    def area_ratio_inverse(pr):
        return ((k + 1) / 2) ** (1 / (k - 1)) * pr ** (1 / k) * ((k + 1) / (k - 1) * (1 - pr ** ((k - 1) / k))) ** 0.5

    pe_p = brentq(lambda x: area_ratio_inverse(x) - 1 / eps, 1e-12, (2 / (k + 1)) ** (k / (k - 1)) * (1 - 1e-9))
    momentum = math.sqrt(2 * k**2 / (k - 1) * (2 / (k + 1)) ** ((k + 1) / (k - 1)) * (1 - pe_p ** ((k - 1) / k)))
    cf = momentum + (pe_p * p - cfg["ambPressure"]) * (np.pi * noz["exit"] ** 2 / 4) / (A_t * p)
    divergence = (1 + math.cos(math.radians(noz["divAngle"]))) / 2
    aspect = noz["throatLength"] / (2 * r_t)
    throat = np.where(aspect > 0.45, 0.95, 0.99 - 0.0333 * aspect)
    F = np.maximum(divergence * throat * noz["efficiency"] * (0.99 * cf + 0.01) * A_t * p, 0.0)
    drops = [(np.interp(min(c, w - cut), R, t), np.interp(w - cut, R, t)) for _, w, c in grains]
    return {"t": t, "R": R, "p": p, "F": F, "r_t": r_t, "drops": drops}


def window(time, ref) -> np.ndarray:
    w = (time >= 0.1) & (time <= ref["t"][-1] - 0.1)
    for start, end in ref["drops"]:
        w &= ~((time > start - 0.1) & (time < end + 0.2))
    return w


def rms_percent(got, want) -> float:
    return float(np.sqrt(np.mean((got - want) ** 2)) / np.mean(want) * 100)


@cache
def _simulated(name: str):
    from srbfdp.io.ric import load_ric
    from srbfdp.model.ldpm import simulate

    return simulate(load_ric(ric_path(name)), rate=400.0)


# --- tests -----------------------------------------------------------------------------------


def test_loss_factors_of_eq37():
    from srbfdp.physics.nozzle_losses import adjusted_thrust_coefficient, divergence_factor, throat_length_factor

    assert float(divergence_factor(0.0)) == 1.0
    assert float(divergence_factor(15.0)) == pytest.approx(0.5 * (1 + math.cos(math.pi / 12)), rel=1e-12)
    np.testing.assert_allclose(throat_length_factor(0.01, np.array([0.1, 0.025, 0.02])), [0.99 - 0.00333, 0.99 - 0.01332, 0.95])
    # efficiency and the factors multiply; the skin factor acts on C_F with a 1 % floor
    got = adjusted_thrust_coefficient(np.array([0.0, 1.5]), 0.9, 0.0, 0.0, 0.02)
    np.testing.assert_allclose(got, [0.99 * 0.9 * 0.01, 0.99 * 0.9 * (0.99 * 1.5 + 0.01)], rtol=1e-12)


def test_yaml_design_keeps_efficiency_thrust():
    """A nozzle without openMotor's loss model: F = eta C_F p A_t, as before."""
    from srbfdp.io.design import load_design
    from srbfdp.model.ldpm import thrust_components
    from srbfdp.physics.gas import thrust_coefficient

    mo = load_design(Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml")
    assert mo.nozzle.loss_model == "efficiency"
    p = np.array([2e6, 5e6])
    s_t = np.full(2, mo.nozzle.throat_area)
    f, _, _ = thrust_components(mo, p, s_t, np.zeros(2), None)
    cf = thrust_coefficient(mo.propellant.gamma, mo.nozzle.exit_area / s_t, p, mo.ambient_pressure)
    np.testing.assert_allclose(f, mo.nozzle.efficiency * cf * p * s_t, rtol=1e-12)
    lossy = dataclasses.replace(mo, nozzle=dataclasses.replace(mo.nozzle, loss_model="openmotor", divergence_half_angle=15.0))
    f2, _, _ = thrust_components(lossy, p, s_t, np.zeros(2), None)
    assert np.all(f2 < 0.98 * f)


@needs_real
@pytest.mark.parametrize("name", MOTORS)
def test_simulate_matches_openmotor(name):
    ref = om_reference(name)
    sim = _simulated(name)
    w = window(sim.time, ref)
    assert w.mean() > 0.4, "the comparison window covers too little of the burn"
    p_ref = np.interp(sim.time[w], ref["t"], ref["p"])
    f_ref = np.interp(sim.time[w], ref["t"], ref["F"])
    dp, df = rms_percent(sim.pressure[w], p_ref), rms_percent(sim.thrust[w], f_ref)
    impulse = np.trapezoid(sim.thrust, sim.time) / np.trapezoid(ref["F"], ref["t"]) - 1
    print(f"{name}: pressure {dp:.2f} % RMS, thrust {df:.2f} % RMS, impulse {100 * impulse:+.2f} %")
    assert dp < 1.0, f"{name}: pressure {dp:.2f} % RMS from openMotor's"
    assert df < 1.0, f"{name}: thrust {df:.2f} % RMS from openMotor's"
    assert abs(impulse) < 0.01, f"{name}: impulse {100 * impulse:+.2f} % from openMotor's"


@needs_real
@pytest.mark.parametrize("name, index", [("n2950", 0), ("p9100", 2)])
def test_finocyl_burn_area_matches_openmotor(name, index):
    """S_b(R) within 1 % of openMotor's until the front meets the casing; the sliver tail after it.

    From 4 pixels (below, openMotor's contour follows its map's pixel staircase) to 2 pixels
    before the contact: within 1 % at every R. The tail (the last ~20 % of the web, 5-7 % of the
    propellant) is a step at the contact and then slivers; there srbfdp runs 3-5 % below openMotor
    in swept volume (before openMotor's casting-tube margin, Eq. 39, it ran 18-23 % above): openMotor
    measures the regression from its port's pixel centres, half a pixel behind the front, which
    on the steep tail is worth a few per cent.
    """
    from srbfdp.io.ric import parse_ric

    raw = read_ric(name)
    one = copy.deepcopy(raw)
    one["data"]["grains"] = [raw["data"]["grains"][index]]
    grain = parse_ric(one, source=f"{name}.ric").grain
    sb_om, web, contact = _grain_model(name, index)
    # burned out when its whole contour lies in the margin: the last few per cent of the web
    assert 0.97 * web < grain.web_thickness <= web * 1.002
    pixel = raw["data"]["grains"][index]["properties"]["diameter"] / raw["data"]["config"]["mapDim"]
    R = np.linspace(4 * pixel, contact - 2 * pixel, 400)
    got, want = grain.burn_area(R), sb_om(R)
    rel = np.abs(got / want - 1)
    assert rel.max() < 0.01, f"{name}: S_b {100 * rel.max():.2f} % from openMotor's at R = {R[rel.argmax()] * 1e3:.2f} mm"
    whole = np.linspace(0.0, web, 4000)
    volume = np.trapezoid(grain.burn_area(whole), whole) / np.trapezoid(sb_om(whole), whole) - 1
    assert abs(volume) < 0.01, f"{name}: swept volume {100 * volume:+.2f} % from openMotor's"
    tail = np.linspace(contact, web, 2000)
    tail_volume = np.trapezoid(grain.burn_area(tail), tail) / np.trapezoid(sb_om(tail), tail) - 1
    assert abs(tail_volume) < 0.06, f"{name}: tail volume {100 * tail_volume:+.2f} % from openMotor's"


@needs_real
def test_throat_erosion_matches_openmotor():
    """erosionCoeff 1e-10 m/(s Pa) on the 4 x BATES o3800: the pressure openMotor's equations give."""
    from srbfdp.io.ric import parse_ric
    from srbfdp.model.ldpm import simulate

    raw = read_ric("o3800")
    raw["data"]["nozzle"]["erosionCoeff"] = 1.0e-10
    mo = parse_ric(raw, source="o3800.ric")
    assert mo.nozzle.erosion_coefficient == 1.0e-10
    sim = simulate(mo, rate=200.0)
    ref = om_reference("o3800", erosion=1.0e-10)
    w = window(sim.time, ref)
    p_ref = np.interp(sim.time[w], ref["t"], ref["p"])
    assert rms_percent(sim.pressure[w], p_ref) < 1.0
    assert rms_percent(sim.thrust[w], np.interp(sim.time[w], ref["t"], ref["F"])) < 1.0
    i = np.searchsorted(sim.time, 3.0)
    assert sim.throat_radius[i] == pytest.approx(np.interp(3.0, ref["t"], ref["r_t"]), rel=2e-3)
    # and erosion matters: without it the pressure at 3 s is far higher
    plain = om_reference("o3800", erosion=0.0)
    assert np.interp(3.0, plain["t"], plain["p"]) > 1.2 * sim.pressure[i]


@needs_real
def test_throat_law_eq38_along_the_simulated_pressure():
    """Erosion and slag together: r_t(t) = r_t0 + int (c_e p - c_s/p) dt while burning."""
    from srbfdp.io.ric import parse_ric
    from srbfdp.model.ldpm import simulate

    raw = read_ric("o3100")
    raw["data"]["nozzle"].update(erosionCoeff=2.0e-11, slagCoeff=100.0)
    sim = simulate(parse_ric(raw, source="o3100.ric"), rate=500.0)
    burn = sim.time <= sim.burnout_s
    t, p = sim.time[burn], sim.pressure[burn]
    rate = 2.0e-11 * p - 100.0 / p
    want = sim.throat_radius[0] + np.concatenate([[0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    change = want - want[0]
    assert np.max(np.abs(change)) > 1e-4  # the law moves the throat by more than 0.1 mm
    np.testing.assert_allclose(sim.throat_radius[burn] - want[0], change, atol=0.01 * np.max(np.abs(change)))
    assert sim.throat_radius[-1] == pytest.approx(sim.throat_radius[burn][-1], rel=1e-6)  # frozen after burnout
    assert any("Eq. 38" in note for note in sim.notes)


def _leaves(node, path=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list) and path.endswith(("grains", "tabs")):
        for i, v in enumerate(node):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path


@needs_real
@pytest.mark.parametrize("name", MOTORS)
def test_validate_lists_every_ric_field(name, capsys):
    from srbfdp.cli import main

    assert main(["validate", str(ric_path(name))]) == 0
    out = capsys.readouterr().out
    listed = {line.split()[0]: line for line in out.split("openMotor fields:")[1].splitlines() if line.strip()}
    for leaf in _leaves(read_ric(name)):
        assert leaf in listed, f"validate does not list {leaf}"
        assert any(word in listed[leaf] for word in ("used:", "ignored:")), listed[leaf]
    assert "not read" not in out
    assert "divergence loss" in listed["data.nozzle.divAngle"]


def test_unknown_and_bad_nozzle_fields(tmp_path):
    from srbfdp.errors import DesignError
    from srbfdp.io.ric import load_ric, ric_field_report

    text = """data:
  config: {ambPressure: 101325.0, mapDim: 250}
  grains:
  - properties: {coreDiameter: 0.03, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}
    type: BATES
  nozzle: {divAngle: 95.0, efficiency: 0.9, exit: 0.05, throat: 0.02, throatLength: 0, swirl: 3}
  propellant:
    density: 1800.0
    name: x
    tabs:
    - {a: 1.0e-04, k: 1.13, m: 39.9, maxPressure: 1.0e+7, minPressure: 0.0, n: 0.319, t: 1600.0}
"""
    p = tmp_path / "bad.ric"
    p.write_text(text)
    with pytest.raises(DesignError, match="divAngle") as err:
        load_ric(p)
    assert "data.nozzle.divAngle" in str(err.value)
    rows = {f: what for f, _, what in ric_field_report(yaml.safe_load(text))}
    assert rows["data.nozzle.swirl"].startswith("not read")


@needs_real
def test_self_consistent_solver_refuses_throat_laws(tmp_path):
    from srbfdp.commands.simulate import simulate_to_file
    from srbfdp.errors import OptionError

    raw = read_ric("o3100")
    raw["data"]["nozzle"]["slagCoeff"] = 50.0
    p = tmp_path / "slag.ric"
    p.write_text(yaml.safe_dump(raw))
    with pytest.raises(OptionError, match="ode solver"):
        simulate_to_file(p, tmp_path / "x.csv", solver="self-consistent", rate=100.0)


@needs_real
def test_losses_survive_a_yaml_round_trip(tmp_path):
    from srbfdp.io.design import load_design
    from srbfdp.io.design_save import save_design

    raw = read_ric("o3100")
    raw["data"]["nozzle"].update(erosionCoeff=1.0e-11, slagCoeff=10.0)
    from srbfdp.io.ric import parse_ric

    mo = parse_ric(raw, source="o3100.ric")
    assert mo.nozzle.loss_model == "openmotor" and mo.nozzle.throat_length > 0
    save_design(mo, tmp_path / "o.yaml")
    assert load_design(tmp_path / "o.yaml").nozzle == mo.nozzle
