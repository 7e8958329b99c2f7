"""``srbfdp characterize``: r = a p^n from firings (srbfdp.inference.burn_rate, BR-1..BR-6).

Simulated firings: the LDPM (Eq. 9) with a known law (configs/subscale-demo.yaml: a_ref 4.0 mm/s
at 1000 psi, n 0.35), throat ablation off (the classic method assumes a fixed throat), at three
throats, with white pressure noise of 0.5 % of the peak per sample at 200 Hz.

Tolerances: k = 4 standard errors of the fit itself (which scale with the noise through the
residual scatter) plus a stated floor for the method's own bias on a noise-free LDPM trace:
- web over burn time: the tangent-bisector burnout of a sampled ODE trace falls ~1 % before the
  model's burnout (the knee is rounded by the chamber filling and emptying), so r is ~1 % high:
  floor 2 % on the rate at p_ref, 0.01 on n;
- mass balance (BR-3..BR-6): the quasi-steady balance drops the gas-storage term V dp/dt of
  Eq. 9, which tilts r(t) along a burn whose pressure drifts: floor 3 % on the rate, 0.04 on n
  for one firing (its pressure range is only ~10 %), 0.01 for three firings pooled.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from srbfdp.cli import main
from srbfdp.commands.common import load_motor
from srbfdp.inference import burn_rate as br
from srbfdp.io.design_save import save_design
from srbfdp.model.ldpm import simulate

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")

NOISE = 0.005  # of the peak, per sample
RATE = 200.0  # Hz
THROATS = (0.0110, 0.0122, 0.0136)  # m


@pytest.fixture(scope="module")
def demo():
    m = load_motor(ROOT / "configs" / "subscale-demo.yaml")
    return m.with_changes(nozzle=replace(m.nozzle, ablation=replace(m.nozzle.ablation, v_ref=0.0)), fault_sites=())


def _true_rate(motor, p):
    return float(motor.propellant.burn_rate.rate(p))


@pytest.fixture(scope="module")
def firings(demo):
    rng = np.random.default_rng(20261215)
    out = []
    for rt in THROATS:
        m = demo.with_changes(nozzle=replace(demo.nozzle, throat_radius=rt))
        s = simulate(m, rate=RATE)
        p = s.pressure + rng.normal(0.0, NOISE * s.pressure.max(), s.pressure.size)
        out.append((m, s.time, p, s.burnout_s))
    return out


def _check(fit, motor, rate_floor, n_floor, k=4.0):
    L = fit.law
    truth = _true_rate(motor, L.p_ref)
    rel = abs(L.a_ref / truth - 1.0)
    assert rel < k * L.a_ref_std / L.a_ref + rate_floor, (L.a_ref, truth)
    assert abs(L.n - 0.35) < k * L.n_std + n_floor, (L.n, L.n_std)
    assert np.isfinite(L.corr_a_mpa_n)


def test_burn_times_tangent_bisector(firings):
    for m, t, p, burnout in firings:
        bt = br.burn_times(t, p, m.ambient_pressure)
        assert bt.ignition_s < 0.05
        assert abs(bt.burnout_s / burnout - 1.0) < 0.02  # the ~1 % early burnout of the docstring
        assert bt.knee_s <= bt.burnout_s < bt.action_end_s


def test_web_method_recovers_law(firings, demo):
    pts = [br.web_point(t, p, m.grain.web_thickness, ambient_pressure=m.ambient_pressure, source=str(i))
           for i, (m, t, p, _) in enumerate(firings)]
    fit = br.characterize_points(pts, "web")
    _check(fit, demo, 0.02, 0.01)
    assert fit.law.dof == 1 and fit.segments == ()
    assert "3 points" in fit.piecewise_reason


def test_mass_balance_pooled_recovers_law_and_cstar(firings, demo):
    pts = []
    for i, (m, t, p, _) in enumerate(firings):
        tt, pp, r, R, cs, bt = br.mass_balance_rate(t, p, m.grain, m.propellant.density, m.nozzle.throat_area)
        assert abs(cs / m.propellant.cstar - 1.0) < 0.03  # (BR-6) against the design c*
        assert abs(R[-1] - m.grain.web_thickness) < 1e-9  # the web constraint holds at burnout
        pts += br.binned_points(tt, pp, r, bt, source=str(i), cstar=cs)
    fit = br.characterize_points(pts, "mass-balance", "web-constraint")
    _check(fit, demo, 0.03, 0.01)
    assert fit.segments == ()  # one law made the data: the evidence keeps no split


def test_single_firing_recovers_law(firings, demo):
    m, t, p, _ = firings[1]
    tt, pp, r, R, cs, bt = br.mass_balance_rate(t, p, m.grain, m.propellant.density, m.nozzle.throat_area)
    fit = br.characterize_points(br.binned_points(tt, pp, r, bt), "single-firing")
    _check(fit, demo, 0.03, 0.04)


def test_piecewise_kept_when_data_have_two_laws():
    # points on two exact laws (n 0.3 below 5 MPa, 0.6 above) with 1 % scatter
    rng = np.random.default_rng(3)
    p = np.geomspace(2e6, 10e6, 16)
    r = np.where(p < 5e6, 5e-3 * (p / 5e6) ** 0.3, 5e-3 * (p / 5e6) ** 0.6) * np.exp(rng.normal(0, 0.01, p.size))
    fit = br.characterize_points([br.RatePoint("x", a, b) for a, b in zip(p, r)], "web")
    assert len(fit.segments) == 2 and fit.piecewise_reason.startswith("kept")
    lo, hi = fit.segments
    assert abs(lo.n - 0.3) < 4 * lo.n_std + 0.02 and abs(hi.n - 0.6) < 4 * hi.n_std + 0.02
    law = fit.burn_rate_law()
    assert len(law.tabs) == 2 and law.tabs[1].p_min == hi.p_min


def _write_firing(path: Path, t, p):
    np.savetxt(path, np.column_stack((t, p)), delimiter=",", header="time (s),pressure (Pa)", comments="")


def test_cli_writes_law_and_plot(firings, tmp_path, capsys):
    paths = []
    for i, (m, t, p, _) in enumerate(firings):
        f = tmp_path / f"sim{i}.csv"
        _write_firing(f, t, p)
        save_design(m, tmp_path / f"sim{i}.yaml", command="characterize")  # the beside design
        paths.append(str(f))
    out = tmp_path / "law.yaml"
    assert main(["characterize", *paths, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "n" in text and "+-" in text
    law = load_motor(out).propellant.burn_rate
    assert law.is_single and abs(law.tabs[0].n - 0.35) < 0.02
    assert (tmp_path / "law.png").stat().st_size > 1000
    assert main(["characterize", *paths, "--out", str(out)]) == 2  # exists: refused without --force
    assert main(["characterize", *paths, "--out", str(out), "--force"]) == 0
    foreign = tmp_path / "mine.yaml"
    foreign.write_text("not srbfdp's\n")
    assert main(["characterize", *paths, "--out", str(foreign), "--force"]) == 2  # never a user's file
    assert foreign.read_text() == "not srbfdp's\n"


def test_cli_bad_input(firings, tmp_path, demo, capsys):
    m, t, p, burnout = firings[0]
    f = tmp_path / "one.csv"
    _write_firing(f, t, p)
    design = tmp_path / "motor.yaml"
    save_design(demo, design, command="characterize")
    capsys.readouterr()
    # one firing for the multi-firing method: one point, no pressure range
    assert main(["characterize", str(f), "--method", "web"]) == 2
    err = capsys.readouterr().err
    assert "several firings" in err and len(err.strip().splitlines()) == 1
    # a firing with no burnout: the record stops at half the burn
    cut = t < 0.5 * burnout
    g = tmp_path / "cut.csv"
    _write_firing(g, t[cut], p[cut])
    assert main(["characterize", str(g)]) == 2
    err = capsys.readouterr().err
    assert "cut.csv" in err and "no web burnout" in err
    assert main(["characterize", str(f), str(g), "--method", "web"]) == 2
    assert main(["characterize", str(tmp_path / "nope.csv")]) == 2


# ---- real firings ----------------------------------------------------------------------------

RAIDER_DESIGN = """\
# test design from the realdata README: 2 x BATES, 3.05 in long, 0.5 in core, 1.8 in OD,
# 0.0556 lb/in^3 = 1539 kg/m3; c*, gamma and the nozzle exit are assumptions (unused by the web method and
# by the web-constraint mass balance, where the throat and c* cancel)
name: raider-test
propellant: {density: 1539, burn_rate: {a_ref: 4.454e-3, p_ref: 1.0e6, n: 0.241}, cstar: 916, gamma: 1.1361}
grain:
  geometry: {type: bates, segments: 2, outer_diameter: 1.8 in, core_diameter: 0.5 in, length: 3.05 in}
nozzle: {throat_radius: 0.172 in, exit_radius: 0.344 in, efficiency: 0.85}
"""


def _raider(tmp_path):
    d = tmp_path / "raider.yaml"
    d.write_text(RAIDER_DESIGN)
    return [str(REALDATA / "raider_ttu" / f"fire{i}.csv") for i in range(1, 7)], str(d)


@needs_realdata
@pytest.mark.parametrize("method", ["web", "mass-balance"])
def test_raider_ttu(tmp_path, method):
    from srbfdp.commands.characterize import run_characterize

    files, design = _raider(tmp_path)
    run = run_characterize(files, motor_path=design, method=method, out=tmp_path / f"{method}.yaml")
    L = run.fit.law
    assert 1.0 < L.a_mpa < 20.0 and 0.0 < L.n < 1.0
    assert np.isfinite(L.a_mpa_std) and 0 < L.n_std < 0.5 and L.dof >= 4
    assert run.plot.exists()


@needs_realdata
def test_raider_ttu_publisher_fit_reproduced():
    """The publisher's 4.454 mm/s at MPa^n, n 0.241 follows from its definitions: gauge pressure,
    the whole trimmed record as the burn time, the mass-based web, a least-squares fit in r."""
    from srbfdp.commands.common import read

    w_geo = 0.65 * 0.0254
    # web burnt by the weighed 0.7782 lb at 0.0556 lb/in^3: V_b(s) = 2 pi [(D^2-(d+2s)^2)/2 + (L-2s)(d+2s)] integrated
    D, d0, L0 = 1.8 * 0.0254, 0.5 * 0.0254, 3.05 * 0.0254
    s = np.linspace(0, w_geo, 20001)
    ab = 2 * np.pi * (0.5 * (D**2 - (d0 + 2 * s) ** 2) + (L0 - 2 * s) * (d0 + 2 * s))
    vb = np.concatenate(([0.0], np.cumsum(0.5 * (ab[1:] + ab[:-1]) * np.diff(s))))
    s_mass = np.interp(0.7782 * 0.45359237 / (0.0556 * 27679.9), vb, s)
    P, R = [], []
    for i in range(1, 7):
        f = read(REALDATA / "raider_ttu" / f"fire{i}.csv")
        T = f.time[-1] - f.time[0]
        P.append(np.trapezoid(f.pressure - 101325.0, f.time) / T / 1e6)
        R.append(s_mass / T * 1e3)
    from scipy.optimize import curve_fit

    (a, n), _ = curve_fit(lambda x, a, n: a * x**n, np.array(P), np.array(R), p0=(4.0, 0.3))
    assert abs(a - 4.454) < 0.01 and abs(n - 0.241) < 0.002


@needs_realdata
@pytest.mark.parametrize("method", ["web", "mass-balance"])
def test_o3100_o3800(tmp_path, method):
    from srbfdp.commands.characterize import run_characterize

    base = REALDATA / "openmotor_real"
    files = [base / "o3100" / "223.csv", base / "o3800" / "225.csv"]  # beside motor.ric each
    run = run_characterize(files, method=method)
    L = run.fit.law
    assert 1.0 < L.a_mpa < 10.0 and 0.1 < L.n < 0.8
    if method == "web":
        assert L.dof == 0 and not np.isfinite(L.n_std) and run.fit.notes  # two points: said, not invented
    else:
        assert L.dof > 4 and 0 < L.n_std < 0.2 and np.isfinite(L.a_mpa_std)
        ric = load_motor(base / "o3100" / "motor.ric").propellant.burn_rate.tabs[0]
        # the measured rate is above the .ric's (openMotor under-predicts these motors' pressure)
        assert L.a_ref > float(ric.a_ref * (L.p_ref / ric.p_ref) ** ric.n)


@needs_realdata
def test_raider_fire6_one_tangent_bisector_burn_time():
    """raider_ttu fire6 (a rounded, progressive-then-regressive trace, where the two former
    implementations gave 1.12 and 1.34 s): the ballistic figures and the characterisation take one
    burnout, and it is where the bisector of the two tangents meets the trace."""
    from srbfdp.commands.common import read
    from srbfdp.diagnose.ballistics import ballistic_figures
    from srbfdp.numerics.tangent_bisector import action_bounds, tangent_bisector

    motor = load_motor(ROOT / "configs" / "raider_ttu.yaml")
    f = read(REALDATA / "raider_ttu" / "fire6.csv")
    pa = motor.ambient_pressure
    bt = br.burn_times(f.time, f.pressure, pa)
    b = ballistic_figures(f.time, f.pressure, f.thrust, ambient=pa)
    assert bt.burnout_s == b.web_burnout_s and bt.ignition_s == b.action_start_s
    assert bt.burn_time_s == pytest.approx(b.burn_time_s, abs=1e-12)
    # the construction itself: the burnout point lies on the bisector of the tangents' angle (in the
    # axes scaled by the action time and the peak), between the peak and the steepest fall
    g = f.pressure - pa
    t_on, t_off = action_bounds(f.time, g)
    c = tangent_bisector(f.time, g, t_on, t_off)
    ts, xs = t_off - t_on, float(g.max())
    du = (c.burnout_s - c.corner_s) / ts
    dv = (float(np.interp(c.burnout_s, f.time, g)) - c.corner_level) / xs
    back = np.array([-1.0, -c.plateau_slope * ts / xs])
    fwd = np.array([1.0, c.tail_slope * ts / xs])
    r = np.array([du, dv]) / np.hypot(du, dv)
    cos1, cos2 = r @ back / np.linalg.norm(back), r @ fwd / np.linalg.norm(fwd)
    assert cos1 == pytest.approx(cos2, abs=1e-6)  # equal angles to both tangents
    assert f.time[np.argmax(g)] < c.burnout_s < c.steepest_s
    # the web over this burn time is in line with the other five firings' rates at their pressures
    # (1.12 s gave 15.1 mm/s at 5.5 MPa, an n of 0.82 for the six)
    assert 1.2 < bt.burn_time_s < 1.45
