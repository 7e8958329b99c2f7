"""The load-cell throat step test (srbfdp/diagnose/throat_steps.py; docs/model.md, *Throat steps*)
on series whose answer is known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.diagnose.throat_steps import (
    find_throat_steps,
    level_jumps,
    step_columns,
    stepped_throat,
)

T = np.arange(0.0, 6.0, 1e-3)
BLOCK = 0.05
ACTIVE = (T > 0.3) & (T < 5.7)


def _noisy(x, sigma=2e-3, seed=0):
    return x + np.random.default_rng(seed).normal(0.0, sigma, x.size)


def test_level_jumps_of_a_clean_step_and_a_clean_ramp():
    """Lines fitted either side: a step of 0.05 between blocks 19 and 20 reads 0.05 there, a ramp
    reads 0 everywhere (its slopes continue across every boundary)."""
    step = np.where(np.arange(40) >= 20, 0.05, 0.0)
    jump, factor = level_jumps(step, 8)
    assert jump.size == 40 - 16 + 1
    assert jump[20 - 8] == pytest.approx(0.05, abs=1e-12)
    assert np.max(np.abs(np.delete(jump, 20 - 8))) < 0.05
    ramp = 0.002 * np.arange(40)
    assert np.max(np.abs(level_jumps(ramp, 8)[0])) < 1e-12
    # the one-sigma factor against the Monte Carlo spread of the jump of white noise
    rng = np.random.default_rng(1)
    sims = np.array([level_jumps(rng.normal(size=40), 8)[0][5] for _ in range(4000)])
    assert np.std(sims) == pytest.approx(float(factor), rel=0.05)


def test_a_step_seen_under_every_jet_direction_is_found_with_its_size_and_time():
    step = 0.06 * (T >= 2.5)
    ratios = {"radial": _noisy(step, seed=1), "forward": _noisy(step, seed=2)}
    (s,) = find_throat_steps(T, ratios, ACTIVE, BLOCK)
    assert s.time_s == pytest.approx(2.5, abs=0.005)
    assert s.fraction == pytest.approx(0.06, abs=0.002)
    assert 0 < s.sigma < 0.02 and s.z > 8


def test_a_drift_and_a_smooth_erosion_are_not_steps():
    """A load cell drifting by 3 % over the burn and a throat eroding by 8 % smoothly."""
    drift = 0.03 * T / T[-1]
    erosion = 0.08 * (T / T[-1]) ** 2
    for x in (drift, erosion):
        assert find_throat_steps(T, {"radial": _noisy(x, seed=3), "forward": _noisy(x, seed=4)}, ACTIVE, BLOCK) == ()


def test_a_step_under_one_jet_hypothesis_only_is_not_the_throat():
    """A hole that opens at once moves the load cell's throat under the wrong jet hypothesis and not
    under the right one: not a throat step."""
    ratios = {"radial": _noisy(0.05 * (T >= 3.0), seed=5), "forward": _noisy(np.zeros_like(T), seed=6)}
    assert find_throat_steps(T, ratios, ACTIVE, BLOCK) == ()


def test_a_step_below_the_smallest_of_interest_is_not_reported():
    ratios = {"radial": _noisy(0.006 * (T >= 3.0), sigma=2e-4, seed=7)}
    assert find_throat_steps(T, ratios, ACTIVE, BLOCK) == ()
    assert len(find_throat_steps(T, ratios, ACTIVE, BLOCK, min_fraction=0.005)) == 1


def test_two_steps_apart_are_both_found():
    x = 0.04 * (T >= 1.5) - 0.03 * (T >= 4.0)  # an opening, then a partial blocking
    steps = find_throat_steps(T, {"radial": _noisy(x, seed=8)}, ACTIVE, BLOCK)
    assert [round(s.time_s, 1) for s in steps] == [1.5, 4.0]
    assert [round(s.fraction, 2) for s in steps] == [0.04, -0.03]


def test_stepped_throat_and_its_template():
    law = np.full_like(T, 2e-4)
    (s,) = find_throat_steps(T, {"radial": _noisy(0.05 * (T >= 2.0), seed=9)}, ACTIVE, BLOCK)
    thr = stepped_throat(T, law, (s,))
    assert thr[T < 1.9] == pytest.approx(2e-4)
    assert thr[T > 2.1] == pytest.approx(2e-4 * (1 + s.fraction))
    # a gain scales the step as the mass balance sees it
    assert stepped_throat(T, law, (s,), gains=[1.2])[-1] == pytest.approx(2e-4 * (1 + 1.2 * s.fraction))
    col = step_columns(T, (s,))
    assert col.shape == (T.size, 1) and col[-1, 0] == pytest.approx(s.sigma) and col[0, 0] == 0.0
    assert step_columns(T, ()).shape == (T.size, 0)
