"""The load cell's throat growth against the ablation law (srbfdp/diagnose/throat_growth.py;
docs/model.md, *Throat growth*) on throats whose growth is known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from srbfdp.diagnose.throat_growth import (
    ABLATION_TOLERANCE,
    HEAD_END_DROP,
    PAIR_DRIFT,
    throat_growth,
)

T = np.linspace(0.0, 10.0, 5001)
ACTIVE = (T >= 1.0) & (T <= 9.0)  # the analysed burn: spans 3.4-5.0 s and 7.4-9.0 s
LAW = 2e-4 * (1.0 + 0.04 * T / 10.0)  # the ablation law: +4 % of the area over the burn
#: the instruments' part of the tolerance: the pair's drift over the 4 s between the spans' centres
#: of an 8 s analysed burn, and the head-end drop
INSTRUMENTS = np.hypot(PAIR_DRIFT * 4.0 / 8.0, HEAD_END_DROP)


def _expected(load_cell):
    start = ACTIVE & (T >= 3.4) & (T <= 5.0)
    end = ACTIVE & (T >= 7.4)
    r = load_cell / LAW - 1.0
    return np.median(r[end]) - np.median(r[start]), np.median(LAW[end]) / np.median(LAW[start]) - 1.0


def test_a_throat_that_follows_its_law_is_not_anomalous():
    g = throat_growth(T, LAW * 1.003, LAW, ACTIVE)  # a constant calibration offset is no growth
    assert abs(g.departure) < 1e-12 and not g.anomalous
    assert g.law_growth == pytest.approx(_expected(LAW)[1], rel=1e-12)
    assert g.tolerance == pytest.approx(np.hypot(ABLATION_TOLERANCE * g.law_growth, INSTRUMENTS))


def test_a_throat_eroding_three_times_faster_is_named():
    fast = 2e-4 * (1.0 + 0.16 * T / 10.0)  # 4x the law's growth
    g = throat_growth(T, fast, LAW, ACTIVE)
    d, law_growth = _expected(fast)
    assert g.departure == pytest.approx(d, rel=1e-12) and g.law_growth == pytest.approx(law_growth, rel=1e-12)
    assert g.departure > 0.04 and g.anomalous
    assert g.span_s == pytest.approx((4.2, 8.2), abs=0.01)


def test_a_drift_within_the_instruments_tolerance_is_not_named_and_a_larger_one_is():
    drift = LAW * (1.0 + 0.8 * INSTRUMENTS * (T - 4.2) / 4.0)  # F/p drifting this much between the spans
    assert not throat_growth(T, drift, LAW, ACTIVE).anomalous
    shrink = LAW * (1.0 - 3 * INSTRUMENTS * (T - 4.2) / 4.0)  # a deposit: the throat closes
    g = throat_growth(T, shrink, LAW, ACTIVE)
    assert g.anomalous and g.departure < 0


def test_the_tolerance_is_the_readers_healthy_pair_drift():
    """The channel health of the reader and this test allow a healthy pair the same drift."""
    from srbfdp.io.quality import DRIFT_TOLERANCE

    assert PAIR_DRIFT == DRIFT_TOLERANCE


def test_too_short_a_burn_gives_no_verdict():
    assert throat_growth(T, LAW, LAW, np.zeros_like(T, dtype=bool)) is None
