"""Isolated DAQ spikes the reader leaves in the record are bridged for the analysis
(srbfdp.diagnose.analysis.bridge_spikes): a one-sample glitch is not a change of the flow.

In the validation campaign every nominal firing reported as a breach had spikes; here a nominal
LDPM firing at 200 Hz with four 25-30 % one-sample glitches must read as the same firing without
them, and (the check that the test can fail) as a breach when the bridging is switched off.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srbfdp.commands.common import load_motor
from srbfdp.diagnose import analysis
from srbfdp.io.firing import read_firing
from srbfdp.model.ldpm import simulate

DESIGN = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
GLITCHES = ((3.0, 1.25), (4.4, 0.75), (6.1, 1.3), (7.7, 1.25))  # (time [s], factor on that one sample)


@pytest.fixture(scope="module")
def firings(tmp_path_factory):
    motor = load_motor(DESIGN)
    sim = simulate(motor, rate=200.0)
    rng = np.random.default_rng(3)
    t = sim.time
    p = sim.pressure * (1 + 0.003 * rng.standard_normal(t.size))
    f = sim.thrust * (1 + 0.003 * rng.standard_normal(t.size))
    d = tmp_path_factory.mktemp("spikes")
    out = {}
    for name, glitches in (("clean", ()), ("spiky", GLITCHES)):
        pp = p.copy()
        for ts, k in glitches:
            pp[np.searchsorted(t, ts)] *= k
        path = d / f"{name}.csv"
        pd.DataFrame({"time_s": t, "pressure_Pa": pp, "thrust_N": f}).to_csv(path, index=False)
        out[name] = read_firing(path)
    return motor, out, float(np.max(pp))


def test_spikes_left_in_the_record_do_not_read_as_a_breach(firings):
    motor, fi, spiky_peak = firings
    clean = analysis.analyze_firing(fi["clean"], motor)
    spiky = analysis.analyze_firing(fi["spiky"], motor)
    assert not clean.breach.detected and not spiky.breach.detected, (clean.breach.probability, spiky.breach.probability)
    s_t0 = motor.nozzle.throat_area
    diff = np.max(np.abs(spiky.reconstruction.hole_area - clean.reconstruction.hole_area)) / s_t0
    assert diff < 0.005, f"the bridged firing must read as the clean one: hole areas differ by {diff:.2%} of the throat"
    assert any("4 isolated spike(s) left in the trace as bridged" in n for n in spiky.notes), spiky.notes
    assert not any("as bridged" in n for n in clean.notes), "nothing to bridge on a clean firing"
    # the record keeps what was measured: the glitch is still the peak of the result's trace
    assert float(np.max(spiky.firing.pressure)) == pytest.approx(spiky_peak, rel=1e-12)


def test_without_the_bridging_the_same_spikes_read_as_a_breach(firings, monkeypatch):
    motor, fi, _ = firings
    monkeypatch.setattr(analysis, "bridge_spikes", lambda f: (f, []))
    raw = analysis.analyze_firing(fi["spiky"], motor)
    assert raw.breach.detected, "the glitches alone must be able to fake a breach, or this test checks nothing"


def test_despiked_firings_are_left_alone(firings):
    # a despiked reading has no outliers left: bridge_spikes returns the very same firing
    despiked = read_firing(firings[1]["spiky"].source, despike=True)
    assert despiked.quality.channel("pressure").spikes == len(GLITCHES)
    same, notes = analysis.bridge_spikes(despiked)
    assert same is despiked and notes == []
