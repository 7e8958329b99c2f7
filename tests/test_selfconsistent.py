"""The self-consistent iteration (Example I, Algorithms A and B) against the LDPM ODE."""

from pathlib import Path

import numpy as np
import pytest

from srbfdp.cli import main
from srbfdp.errors import ConvergenceError
from srbfdp.io.design import load_design
from srbfdp.model.ldpm import FaultSpec, simulate
from srbfdp.model.selfconsistent import simulate_self_consistent

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def motor():
    return load_design(ROOT / "configs" / "subscale-demo.yaml")


def _compare(motor, fault):
    sc = simulate_self_consistent(motor, rate=500, fault=fault, duration=14.0)
    od = simulate(motor, rate=500, fault=fault, duration=14.0)
    sel = (od.time > 0.5) & (od.time < min(sc.burnout_s, od.burnout_s) - 0.2)
    if fault is not None:  # the chamber's own transient when the hole opens is not quasi-steady
        sel &= np.abs(od.time - fault.onset) > 0.1
    return sc, od, sel


def test_nominal_matches_the_ode(motor):
    sc, od, sel = _compare(motor, None)
    # the quasi-steady limit neglects rho against rho_p: ~0.6 % at 6 MPa
    assert np.abs(sc.pressure[sel] / od.pressure[sel] - 1).max() < 0.01
    assert sc.burnout_s == pytest.approx(od.burnout_s, rel=5e-3)


@pytest.mark.parametrize("r0", [0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3])  # the paper's Fig. 4 sweep
def test_breach_sweep_of_initial_radius(motor, r0):
    fault = FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=r0, delay=0.3, erosion_rate=1.5e-3)
    sc, od, sel = _compare(motor, fault)
    assert np.abs(sc.pressure[sel] / od.pressure[sel] - 1).max() < 0.02
    assert sc.hole_area.max() == pytest.approx(od.hole_area.max(), rel=0.02)
    res = [float(n.split()[-1]) for n in sc.notes]
    assert res[-1] < 1e-9 and res[-1] < res[0]


def test_heat_law_breach_is_close_to_the_ode(motor):
    fault = FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=2e-3)
    sc, od, sel = _compare(motor, fault)
    assert abs(sc.melt_s - od.melt_s) < 0.25
    assert sc.hole_area.max() == pytest.approx(od.hole_area.max(), rel=0.05)


def test_no_convergence_fails_loudly(motor):
    fault = FaultSpec(motor.site("side_wall"), onset=2.0, initial_radius=2e-3, delay=0.3, erosion_rate=1.5e-3)
    with pytest.raises(ConvergenceError, match="did not converge"):
        simulate_self_consistent(motor, rate=200, fault=fault, max_sweeps=2)


def test_cli_simulate_self_consistent(tmp_path):
    out = tmp_path / "sc.csv"
    rc = main(["simulate", "--motor", str(ROOT / "configs" / "subscale-demo.yaml"), "--out", str(out),
               "--solver", "self-consistent", "--rate", "200", "--fault", "side_wall", "--onset", "3",
               "--delay", "0.5", "--erosion-rate", "2mm/s"])
    assert rc == 0
    assert out.is_file() and out.with_name("sc.truth.csv").is_file()
