"""Redundant channels (issue 14): two or more pressure transducers or load cells in one firing file,
found by name or named by option, each through the single-channel health checks, cross-checked,
the failed one left out and named, the healthy ones fused by inverse-variance weights.

The firings are the LDPM's (srbfdp.model.ldpm.simulate of configs/subscale-demo.yaml) with
independent transducer noise on each channel and the faults put in by hand."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import FiringFileError, OptionError
from srbfdp.io.firing import read_firing
from srbfdp.numerics.fusion import cross_check, fuse, noise_sigmas

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "configs" / "subscale-demo.yaml"
AMBIENT = 101325.0
NOISE = 0.002  # transducer noise, a fraction of the channel's peak [-]
DRIFT = 0.08  # gain drift over the burn of the drifting channel [-]


@pytest.fixture(scope="module")
def sim():
    from srbfdp.io.design import load_design
    from srbfdp.model.ldpm import simulate

    return simulate(load_design(DESIGN), rate=500)


def _idle_first(sim, idle_s=0.5):
    """(t, p, F) of the simulation with ``idle_s`` of rest before ignition (a logger started early)."""
    dt = sim.time[1] - sim.time[0]
    n = int(round(idle_s / dt))
    t = np.arange(n + sim.time.size) * dt
    return t, np.concatenate([np.full(n, AMBIENT), sim.pressure]), np.concatenate([np.zeros(n), sim.thrust]), n * dt


def _tau(t, t0, t1):
    """0 before ignition, 1 after burnout, linear between: how a gain drifts over the burn."""
    return np.clip((t - t0) / (t1 - t0), 0.0, 1.0)


def _noisy(x, seed):
    rng = np.random.default_rng(seed)
    return x + NOISE * np.max(np.abs(x)) * rng.standard_normal(x.size)


def _csv(tmp_path, frame, name="pair.csv"):
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


def _notes_of(fi):
    return list(fi.notes) + list(fi.quality.notes)


# ---------------------------------------------------------------- the math (numerics.fusion)


def test_inverse_variance_weights_and_fused_noise():
    rng = np.random.default_rng(0)
    n = 20000
    truth = 5e6 + 1e5 * np.sin(np.linspace(0, 3, n))
    x = np.vstack([truth + 1e3 * rng.standard_normal(n), truth + 2e3 * rng.standard_normal(n)])
    win = np.ones(n, bool)
    np.testing.assert_allclose(noise_sigmas(x), [1e3, 2e3], rtol=0.03)
    fz = fuse(x, win, AMBIENT)
    # w_k ~ 1/sigma_k^2: 1 : 1/4
    np.testing.assert_allclose(fz.weights, [0.8, 0.2], atol=0.02)
    assert fz.sigma == pytest.approx(1e3 / np.sqrt(1.25), rel=0.03)
    assert np.std(fz.value - truth) == pytest.approx(1e3 / np.sqrt(1.25), rel=0.03)


def test_cross_check_offset_and_drift():
    n = 5000
    tau = np.linspace(0, 1, n)
    truth = np.full(n, 5e6)
    rng = np.random.default_rng(1)
    x = np.vstack([truth, truth * 1.02, truth * (1 + 0.08 * tau)]) + 2e3 * rng.standard_normal((3, n))
    chk = cross_check(x, np.ones(n, bool), tau, 0.0)
    assert chk.reference == "median"
    np.testing.assert_array_equal(chk.drifting(), [False, False, True])
    np.testing.assert_array_equal(chk.offsets(), [False, False, False])  # 2 % is within the axial pressure drop
    assert chk.drift[2] == pytest.approx(0.08 - 0.02, abs=0.01)  # against the median, which is the 1.02 channel late


# ---------------------------------------------------------------- pressure pairs through the reader


@pytest.mark.parametrize("bad, sign", [("P2 (MPa)", 1.0), ("P1 (MPa)", -1.0)])
def test_drifting_transducer_named_and_left_out(tmp_path, sim, bad, sign):
    t, p, f = sim.time, sim.pressure, sim.thrust
    drifted = p * (1.0 + sign * DRIFT * _tau(t, 0.0, sim.burnout_s))
    good = "P1 (MPa)" if bad == "P2 (MPa)" else "P2 (MPa)"
    chans = {good: _noisy(p, 1), bad: _noisy(drifted, 2)}
    frame = pd.DataFrame({"time_s": t, "P1 (MPa)": chans["P1 (MPa)"] / 1e6, "P2 (MPa)": chans["P2 (MPa)"] / 1e6,
                          "thrust_N": _noisy(f, 3)})
    fi = read_firing(_csv(tmp_path, frame))
    red = fi.quality.redundant_set("pressure")
    found = {c.column: c for c in red.channels}
    assert found[bad].finding == "drift" and not found[bad].used
    assert found[good].finding == "ok" and found[good].used
    assert red.failed == (bad,) and red.witness == "thrust"
    assert found[bad].drift == pytest.approx(sign * DRIFT, rel=0.15)
    assert found[bad].drift_noise_sigmas > 10
    # the fused pressure is the healthy transducer, within its noise band of the truth
    sigma = NOISE * p.max()
    assert np.max(np.abs(fi.pressure - chans[good])) < 1e-6 * p.max()
    assert np.std(fi.pressure - p) == pytest.approx(sigma, rel=0.1)
    assert fi.columns["pressure"] == good
    assert any(bad in n and "drifts" in n for n in fi.notes)
    assert any(bad in n and "drifts" in n for n in fi.quality.notes)
    json.dumps(fi.quality.as_dict())


def test_three_transducers_median_and_inverse_variance(tmp_path, sim):
    t, p = sim.time, sim.pressure
    rng = np.random.default_rng(7)
    sig = np.array([1.0, 2.0, 1.0]) * NOISE * p.max()
    x = p + sig[:, None] * rng.standard_normal((3, t.size))
    x[2] = x[2] * (1.0 - DRIFT * _tau(t, 0.0, sim.burnout_s))
    frame = pd.DataFrame({"time_s": t, "pressure_1": x[0], "pressure_2": x[1], "pressure_3": x[2]})
    fi = read_firing(_csv(tmp_path, frame, "three.csv"))
    red = fi.quality.redundant_set("pressure")
    assert red.reference == "median" and red.failed == ("pressure_3",)
    w = {c.column: c.weight for c in red.channels}
    assert w["pressure_1"] == pytest.approx(0.8, abs=0.03) and w["pressure_3"] == 0.0
    # the fused noise (1/sigma^2 summed) is below either healthy channel's, and it holds the truth
    expect = 1.0 / np.sqrt(1 / sig[0] ** 2 + 1 / sig[1] ** 2)
    assert red.fused_sigma == pytest.approx(expect, rel=0.1)
    burn = (t > 0.5) & (t < sim.burnout_s)
    assert np.std((fi.pressure - p)[burn]) == pytest.approx(expect, rel=0.1)


def test_dead_transducer_left_out_and_named(tmp_path, sim):
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "P1 (MPa)": _noisy(p, 1) / 1e6, "P2 (MPa)": 0.0, "thrust_N": _noisy(sim.thrust, 3)})
    fi = read_firing(_csv(tmp_path, frame))
    red = fi.quality.redundant_set("pressure")
    found = {c.column: c for c in red.channels}
    assert found["P2 (MPa)"].finding == "dead" and found["P2 (MPa)"].health.status == "dead"
    assert red.used == ("P1 (MPa)",) and red.failed == ("P2 (MPa)",)
    np.testing.assert_allclose(fi.pressure, frame["P1 (MPa)"].to_numpy() * 1e6, rtol=1e-12)
    assert fi.quality.channel("pressure").status == "ok"
    assert any("'P2 (MPa)' is dead" in n and "left out" in n for n in fi.notes)


def test_head_and_aft_transducers_with_a_constant_ratio(tmp_path, sim):
    """A head-end transducer 2 % above the aft-end one (the axial pressure drop): no finding, both fused."""
    t, p = sim.time, sim.pressure
    head, aft = _noisy(p * 1.01, 1), _noisy(p / 1.01, 2)  # 2 % apart, the true pressure their middle
    frame = pd.DataFrame({"time_s": t, "p_head": head, "p_aft": aft, "thrust_N": _noisy(sim.thrust, 3)})
    fi = read_firing(_csv(tmp_path, frame, "headaft.csv"))
    red = fi.quality.redundant_set("pressure")
    assert [c.finding for c in red.channels] == ["ok", "ok"]
    assert red.used == ("p_head", "p_aft")
    assert not any("drifts" in n or "offset" in n or "disagree" in n for n in _notes_of(fi))
    assert fi.quality.channel("pressure").status == "ok"
    np.testing.assert_allclose([c.weight for c in red.channels], [0.5, 0.5], atol=0.05)
    np.testing.assert_allclose([c.scale for c in red.channels], [1.01, 1 / 1.01], rtol=2e-3)
    burn = (t > 0.5) & (t < sim.burnout_s)
    err = (fi.pressure - p)[burn]
    assert abs(np.mean(err)) < 1e-3 * p.max()  # the level is their middle
    assert np.std(err) < 0.8 * np.std((head - p * 1.01)[burn])  # two channels beat one


def test_a_large_constant_ratio_is_an_offset_finding(tmp_path, sim):
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "p_head": _noisy(p * 1.12, 1), "p_aft": _noisy(p, 2)})
    fi = read_firing(_csv(tmp_path, frame, "offset.csv"))
    red = fi.quality.redundant_set("pressure")
    assert {c.finding for c in red.channels} == {"offset"}
    assert red.used == ("p_head", "p_aft")  # a constant ratio is divided out, not a failure
    assert any("offset" in n and "'p_head'" in n for n in fi.notes)


def test_pair_without_witness_keeps_both(tmp_path, sim):
    """Pressure only and no idle data before ignition: the pair cannot say which one drifts."""
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "P1 (MPa)": _noisy(p, 1) / 1e6,
                          "P2 (MPa)": _noisy(p * (1 + DRIFT * _tau(t, 0.0, sim.burnout_s)), 2) / 1e6})
    fi = read_firing(_csv(tmp_path, frame))
    red = fi.quality.redundant_set("pressure")
    assert [c.finding for c in red.channels] == ["disagree", "disagree"]
    assert red.used == ("P1 (MPa)", "P2 (MPa)") and red.witness is None
    assert any("disagree" in n and "no witness" in n for n in fi.notes)


def test_idle_data_tell_the_drifting_one_without_thrust(tmp_path, sim):
    t, p, _, t_ign = _idle_first(sim)
    frame = pd.DataFrame({"time_s": t, "P1 (MPa)": _noisy(p, 1) / 1e6,
                          "P2 (MPa)": _noisy(p * (1 + DRIFT * _tau(t, t_ign, t_ign + sim.burnout_s)), 2) / 1e6})
    fi = read_firing(_csv(tmp_path, frame, "idle.csv"))
    red = fi.quality.redundant_set("pressure")
    assert red.failed == ("P2 (MPa)",) and red.witness == "idle data"
    assert any("'P2 (MPa)' drifts" in n and "rest level moved" in n for n in fi.notes)


def test_pressure_columns_option(tmp_path, sim):
    """Names no detection pairs up (both fit pressure by their unit alone): refused, unless named."""
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "chamber (MPa)": _noisy(p, 1) / 1e6, "backup (MPa)": _noisy(p, 2) / 1e6,
                          "thrust_N": _noisy(sim.thrust, 3)})
    path = _csv(tmp_path, frame, "named.csv")
    with pytest.raises(FiringFileError, match="--pressure-col"):
        read_firing(path)
    fi = read_firing(path, pressure_columns="chamber (MPa), backup (MPa)")
    red = fi.quality.redundant_set("pressure")
    assert red.used == ("chamber (MPa)", "backup (MPa)")
    assert fi.columns["pressure"] == "chamber (MPa) + backup (MPa)"
    assert fi.units["pressure"] == "MPa"
    with pytest.raises(OptionError, match="no column named 'gauge'"):
        read_firing(path, pressure_columns="chamber (MPa),gauge")
    with pytest.raises(OptionError, match="not both"):
        read_firing(path, pressure_columns="chamber (MPa),backup (MPa)", pressure_col="chamber (MPa)")
    with pytest.raises(OptionError, match="two or more"):
        read_firing(path, pressure_columns="chamber (MPa)")


def test_ambiguous_names_are_still_refused(tmp_path, sim):
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "pressure (Pa)": p, "pressure (psi)": p / 6894.757 * 1.03})
    with pytest.raises(FiringFileError, match="--pressure-col"):
        read_firing(_csv(tmp_path, frame, "amb.csv"))


# ---------------------------------------------------------------- load cells


def test_drifting_load_cell_named(tmp_path, sim):
    t, f = sim.time, sim.thrust
    frame = pd.DataFrame({"time_s": t, "pressure_Pa": _noisy(sim.pressure, 1), "LC1 (N)": _noisy(f, 2),
                          "LC2 (N)": _noisy(f * (1 + DRIFT * _tau(t, 0.0, sim.burnout_s)), 3)})
    fi = read_firing(_csv(tmp_path, frame, "cells.csv"))
    red = fi.quality.redundant_set("thrust")
    assert red.failed == ("LC2 (N)",) and red.witness == "pressure"
    assert fi.columns["thrust"] == "LC1 (N)"
    np.testing.assert_allclose(fi.thrust, frame["LC1 (N)"].to_numpy(), rtol=1e-12)
    assert fi.quality.redundant_set("pressure") is None
    assert any("'LC2 (N)' drifts" in n for n in fi.notes)


def test_two_healthy_load_cells_fused(tmp_path, sim):
    t, f = sim.time, sim.thrust
    frame = pd.DataFrame({"time_s": t, "pressure_Pa": _noisy(sim.pressure, 1), "thrust_a": _noisy(f, 2),
                          "thrust_b": _noisy(f, 3)})
    fi = read_firing(_csv(tmp_path, frame, "ab.csv"))
    red = fi.quality.redundant_set("thrust")
    assert red.used == ("thrust_a", "thrust_b") and [c.finding for c in red.channels] == ["ok", "ok"]
    burn = (t > 0.5) & (t < sim.burnout_s)
    assert np.std((fi.thrust - f)[burn]) == pytest.approx(NOISE * f.max() / np.sqrt(2), rel=0.1)


# ---------------------------------------------------------------- through the CLI


def _analyze(tmp_path, capsys, path, *extra):
    from srbfdp.cli import main

    out = tmp_path / "rep"
    rc = main(["analyze", str(path), "--motor", str(DESIGN), "--out", str(out), "--no-plots", *extra])
    assert rc in (0, None), capsys.readouterr().err
    return json.loads((out / "summary.json").read_text())


def test_cli_names_the_drifting_transducer(tmp_path, sim, capsys):
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "P1 (MPa)": _noisy(p, 1) / 1e6,
                          "P2 (MPa)": _noisy(p * (1 + DRIFT * _tau(t, 0.0, sim.burnout_s)), 2) / 1e6,
                          "thrust_N": _noisy(sim.thrust, 3)})
    summary = _analyze(tmp_path, capsys, _csv(tmp_path, frame))
    red = summary["data_quality"]["redundant"]["pressure"]
    assert red["failed"] == ["P2 (MPa)"] and red["used"] == ["P1 (MPa)"]
    assert any("'P2 (MPa)' drifts" in n for n in summary["data_quality"]["notes"])
    assert not summary["breach"]["detected"]


def test_cli_pressure_columns_option(tmp_path, sim, capsys):
    t, p = sim.time, sim.pressure
    frame = pd.DataFrame({"time_s": t, "chamber (MPa)": _noisy(p, 1) / 1e6, "backup (MPa)": 0.0,
                          "thrust_N": _noisy(sim.thrust, 3)})
    summary = _analyze(tmp_path, capsys, _csv(tmp_path, frame, "opt.csv"),
                       "--pressure-columns", "chamber (MPa),backup (MPa)")
    red = summary["data_quality"]["redundant"]["pressure"]
    assert red["failed"] == ["backup (MPa)"]
    assert summary["inputs"]["reader"]["pressure_columns"] == "chamber (MPa),backup (MPa)"
