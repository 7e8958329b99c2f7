"""Channel health before any physics (srbfdp.io.quality): simulated faults of the instrument, each
with its status asserted, and the reader's handling (dead channel, held values, --rate, datetime)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import OptionError
from srbfdp.io.firing import read_firing
from srbfdp.io.quality import assess, change_points, resample_on_changes
from srbfdp.report.quality_view import data_quality_view

AMBIENT = 101325.0
RATE = 1000.0  # Hz
PEAK = 5.0e6  # Pa, absolute chamber pressure on the plateau
K = 3.0e-4  # N/Pa: C_F A_t of the healthy pair, F = K (p - p_a)


def _firing(idle_s=0.3, burn_s=1.0, tail_s=0.3, seed=3, noise_p=3e3, noise_f=0.3):
    """Trapezoid burn (50 ms rise and fall) after ``idle_s`` of rest; F = K (p - p_a) + noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, idle_s + burn_s + tail_s, 1.0 / RATE)
    tb = t - idle_s
    shape = np.clip(np.minimum(tb / 0.05, (burn_s - tb) / 0.05), 0.0, 1.0)
    p_true = AMBIENT + (PEAK - AMBIENT) * shape
    p = p_true + rng.normal(0, noise_p, t.size)
    f = K * (p_true - AMBIENT) + rng.normal(0, noise_f, t.size)
    return t, p, f, p_true, shape


def _drifted(delta):
    """Pressure gain drifting linearly by ``delta`` from ignition to burnout, true thrust."""
    t, p, f, p_true, shape = _firing()
    tau = np.clip((t - 0.3) / 1.0, 0.0, 1.0)
    return t, p * (1.0 + delta * tau), f


def test_healthy_pair_is_ok_with_offsets_measured():
    t, p, f, _, _ = _firing()
    q = assess(t, p, f, ambient=AMBIENT)
    pq, fq = q.channel("pressure"), q.channel("thrust")
    assert pq.status == "ok" and fq.status == "ok"
    assert pq.row_rate_hz == pytest.approx(RATE, rel=1e-6)
    assert pq.effective_rate_hz == pytest.approx(RATE, rel=0.01)  # noise: every sample changes
    # idle samples: the 0.3 s of rest (300 samples) up to the 2 % level of the rise
    assert 290 <= pq.idle_samples <= 305
    assert abs(pq.zero_offset) < 5 * 3e3 / np.sqrt(290)
    assert abs(fq.zero_offset) < 5 * 0.3 / np.sqrt(290)
    assert abs(pq.drift) < 0.01 and not pq.gauge_suspect
    json.dumps(q.as_dict())  # JSON-safe for summary.json


def test_zero_offsets_of_both_channels():
    t, p, f, _, _ = _firing()
    q = assess(t, p + 20e3, f + 15.0, ambient=AMBIENT)
    assert q.channel("pressure").zero_offset == pytest.approx(20e3, abs=1e3)
    assert q.channel("thrust").zero_offset == pytest.approx(15.0, abs=0.2)


def test_no_idle_data_says_so():
    t, p, f, _, _ = _firing(idle_s=0.0)
    q = assess(t, p, f, ambient=AMBIENT)
    pq = q.channel("pressure")
    assert pq.zero_offset is None
    assert any("no idle data before ignition" in n for n in pq.notes)


def test_gauge_read_as_absolute_is_suspected():
    t, p, f, _, _ = _firing()
    q = assess(t, p - AMBIENT, f, ambient=AMBIENT)  # gauge numbers taken as absolute
    pq = q.channel("pressure")
    assert pq.gauge_suspect
    assert pq.zero_offset == pytest.approx(-AMBIENT, abs=1e3)
    assert any("--pressure-gauge" in n for n in pq.notes)


def test_clipping_at_the_range_limit():
    t, p, f, _, _ = _firing()
    limit = 0.9 * PEAK
    q = assess(t, np.minimum(p, limit), f, ambient=AMBIENT)
    pq = q.channel("pressure")
    assert pq.status == "clipped"
    assert pq.clip_level == pytest.approx(limit)
    # the plateau (0.9 s of 1 kHz samples) sits at the limit
    assert pq.clipped_samples > 800
    assert q.channel("thrust").status == "ok"


def test_clipped_thrust_at_a_negative_limit_in_the_burn():
    t, p, f, _, _ = _firing()
    burn = (t > 0.5) & (t < 0.52)
    f = np.where(burn, -50.0, f)  # a load cell pinned at its negative limit for 20 samples
    assert assess(t, p, f, ambient=AMBIENT).channel("thrust").status == "clipped"


def test_held_values_effective_rate():
    t, p, f, _, _ = _firing()
    hold = 10
    idx = (np.arange(t.size) // hold) * hold  # the logger repeats each sample 10 times
    q = assess(t, p[idx], f, ambient=AMBIENT)
    pq = q.channel("pressure")
    assert pq.status == "held"
    assert pq.effective_rate_hz == pytest.approx(RATE / hold, rel=0.05)
    assert pq.held_ratio == pytest.approx(1.0 / hold, rel=0.05)
    tn, pn, fn, j = resample_on_changes(t, p[idx], f)
    assert np.all(np.diff(tn) == pytest.approx(hold / RATE))
    np.testing.assert_array_equal(pn, p[idx][j])
    assert fn.shape == tn.shape


def test_dead_channel():
    t, p, f, _, _ = _firing()
    q = assess(t, p, np.zeros_like(f), ambient=AMBIENT)
    assert q.channel("thrust").status == "dead"
    assert q.channel("pressure").status == "ok"
    assert q.channel("pressure").drift is None  # no partner to check the drift against


@pytest.mark.parametrize("delta, status", [(0.03, "ok"), (0.06, "drifting"), (-0.06, "drifting")])
def test_pressure_drift_against_true_thrust(delta, status):
    t, p, f = _drifted(delta)
    pq = assess(t, p, f, ambient=AMBIENT).channel("pressure")
    assert pq.status == status
    # the fit window is the plateau (50 % of the rise): 0.95 of the burn, so ~0.95 delta shows
    assert pq.drift == pytest.approx(0.95 * delta, abs=0.15 * abs(delta))


def test_change_points():
    np.testing.assert_array_equal(change_points(np.array([1, 1, 2, 2, 2, 3, 1])), [0, 2, 5, 6])


# ---------------------------------------------------------------- through the reader (files)


def _write(tmp_path, frame, name="f.csv", **kw):
    path = tmp_path / name
    frame.to_csv(path, index=False, **kw)
    return path


def test_reader_counts_spikes_and_dropouts(tmp_path):
    t, p, f, _, _ = _firing()
    p = p.copy()
    spikes_at = [500, 700, 900]
    p[spikes_at] += 2.0e6  # isolated spikes, far beyond the noise
    p[[600, 800]] = np.nan  # two dropouts, bridged by the reader
    path = _write(tmp_path, pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f}))
    fi = read_firing(path)
    pq = fi.quality.channel("pressure")
    assert pq.spikes == 3 and pq.dropouts == 2 and pq.status == "ok"
    assert fi.quality.channel("thrust").spikes == 0


def test_reader_dead_load_cell_is_not_measured(tmp_path):
    t, p, f, _, _ = _firing()
    path = _write(tmp_path, pd.DataFrame({"time_s": t, "pressure_Pa": p, "LC (lbf)": 0.0}))
    fi = read_firing(path)
    assert fi.thrust is None
    assert fi.quality.channel("thrust").status == "dead"
    assert any("thrust channel 'LC (lbf)' reads 0 N throughout the burn: treated as not measured" in n
               for n in fi.notes)


def test_reader_resamples_held_pressure(tmp_path):
    t, p, f, _, _ = _firing()
    idx = (np.arange(t.size) // 10) * 10
    path = _write(tmp_path, pd.DataFrame({"time_s": t, "pressure_Pa": p[idx], "thrust_N": f}))
    fi = read_firing(path)
    assert fi.n_samples == pytest.approx(t.size / 10, abs=2)
    np.testing.assert_allclose(np.median(np.diff(fi.time)), 10 / RATE, rtol=1e-9)
    assert any("resampled onto its" in n for n in fi.notes)


def test_rate_builds_time_for_a_single_column(tmp_path):
    _, p, _, _, _ = _firing()
    path = _write(tmp_path, pd.DataFrame({"pressure_Pa": p}))
    fi = read_firing(path, rate=250.0)
    np.testing.assert_allclose(fi.time, np.arange(p.size) / 250.0)
    assert any("--rate 250 Hz" in n for n in fi.notes)
    with pytest.raises(OptionError):
        read_firing(path, rate=-1.0)


@pytest.mark.parametrize("fmt, start", [("%Y-%m-%d %H:%M:%S.%f", "2025-01-18 19:33:06.564"),
                                        ("%Y-%m-%dT%H:%M:%S.%f", "2025-01-18 19:33:06.564"),
                                        ("%H:%M:%S.%f", "2025-01-18 23:59:59.500")])
def test_datetime_time_column(tmp_path, fmt, start):
    t, p, f, _, _ = _firing()
    stamps = (pd.Timestamp(start) + pd.to_timedelta(t, unit="s")).strftime(fmt)
    frame = pd.DataFrame({"Datetime": stamps, "Battery Level (%)": 100, "Pressure (Pa)": p})
    path = _write(tmp_path, frame, sep=";")
    fi = read_firing(path)
    # strftime %f writes microseconds: the times are exact to 1 us; across midnight too
    np.testing.assert_allclose(fi.time, t - t[0], atol=2e-6)


def test_summary_view_of_the_block():
    t, p, f, _, _ = _firing()
    dq = json.loads(json.dumps(assess(t, p, np.zeros_like(f), ambient=AMBIENT).as_dict()))
    view = data_quality_view(dq)
    assert [r["role"] for r in view["rows"]] == ["pressure", "thrust"]
    assert view["rows"][1]["cells"][0] == "dead"
    assert data_quality_view(None) is None


# ---------------------------------------------------------------- sensor_anomaly (fault mode)


@pytest.fixture(scope="module")
def demo_sim():
    from pathlib import Path

    from srbfdp.io.design import load_design
    from srbfdp.model.ldpm import simulate

    motor = load_design(Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml")
    return motor, simulate(motor, rate=500)


def _measured(sim, delta, seed=5):
    """The simulated firing with noise and a pressure gain falling linearly by ``delta`` over the
    burn (ignition to burnout); the thrust is the true one."""
    from srbfdp.results import Firing

    rng = np.random.default_rng(seed)
    t = sim.time
    tau = np.clip(t / sim.burnout_s, 0.0, 1.0)
    p = sim.pressure * (1.0 - delta * tau) + 0.002 * sim.pressure.max() * rng.standard_normal(t.size)
    f = sim.thrust + 0.002 * np.abs(sim.thrust).max() * rng.standard_normal(t.size)
    return Firing(time=t, pressure=p, thrust=f, source="simulated", columns={"pressure": "P1 (Pa)"})


@pytest.mark.parametrize("delta", [0.0, 0.03])
def test_small_pressure_drift_is_no_breach(demo_sim, delta):
    from srbfdp.diagnose.analysis import analyze_firing

    motor, sim = demo_sim
    res = analyze_firing(_measured(sim, delta), motor)
    assert not res.breach.detected
    assert res.fault_mode == "nominal"


@pytest.mark.parametrize("delta", [0.06, -0.06])
def test_pressure_drift_is_a_sensor_anomaly(demo_sim, delta):
    from srbfdp.diagnose.analysis import analyze_firing

    motor, sim = demo_sim
    res = analyze_firing(_measured(sim, delta), motor)
    assert not res.breach.detected
    assert res.fault_mode == "sensor_anomaly"
    assert "'P1 (Pa)'" in res.fault_mode_reason


def test_breach_stays_a_breach(demo_sim):
    from srbfdp.diagnose.analysis import analyze_firing
    from srbfdp.model.ldpm import FaultSpec, simulate

    motor, _ = demo_sim
    fault = FaultSpec(site=motor.site("side_wall"), onset=2.5, initial_radius=1e-3, delay=0.4, erosion_rate=1.5e-3)
    sim = simulate(motor, rate=500, fault=fault)
    res = analyze_firing(_measured(sim, 0.0), motor)
    assert res.breach.detected and res.fault_mode == "case_breach"


def test_cli_rate_for_a_pressure_only_file(tmp_path, demo_sim, capsys):
    """`analyze --rate HZ` on one column of samples: exit 0, the data_quality block in summary.json."""
    from pathlib import Path

    from srbfdp.cli import main

    motor, sim = demo_sim
    path = _write(tmp_path, pd.DataFrame({"pressure_Pa": sim.pressure}), name="p_only.csv")
    design = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
    out = tmp_path / "rep"
    rc = main(["analyze", str(path), "--motor", str(design), "--rate", "500", "--out", str(out)])
    assert rc in (0, None), capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    dq = summary["data_quality"]["channels"]["pressure"]
    assert dq["row_rate_hz"] == pytest.approx(500.0, rel=1e-9)
    assert summary["inputs"]["reader"]["rate"] == 500.0
    assert "Data quality" in next(out.glob("*.html")).read_text()


def test_spreadsheet_export_index_column_and_spaces(tmp_path):
    t, p, f, _, _ = _firing()
    lines = [",Time (s), Pressure (Pa), Force (N)"]
    lines += [f"{i}, {float(a)!r}, {float(b)!r}, {float(c)!r}" for i, (a, b, c) in enumerate(zip(t, p, f))]
    path = tmp_path / "export.csv"
    path.write_text("\n".join(lines) + "\n")
    fi = read_firing(path)
    np.testing.assert_allclose(fi.time, t, rtol=1e-15)
    np.testing.assert_allclose(fi.pressure, p, rtol=1e-15)
    assert fi.columns["pressure"] == "Pressure (Pa)"


# ---------------------------------------------------------------- drift: idle data, not the burn's shape


def test_zero_that_moved_is_a_drift():
    """A pressure zero 5 % of the rise higher after burnout than before ignition: drifting."""
    t, p, f, _, _ = _firing()
    after = t > 1.35  # the idle data after the burn (it ends at 1.3 s)
    shifted = p + np.where(after, 0.05 * (PEAK - AMBIENT), 0.0)
    pq = assess(t, shifted, f, ambient=AMBIENT).channel("pressure")
    assert pq.status == "drifting"
    assert pq.zero_shift == pytest.approx(0.05 * (PEAK - AMBIENT), rel=0.05)
    assert any("zero moved" in n and "a transducer drift" in n for n in pq.notes)
    healthy = assess(t, p, f, ambient=AMBIENT).channel("pressure")
    assert healthy.status == "ok" and abs(healthy.zero_shift) < 4 * healthy.zero_shift_sigma


def test_load_cell_zero_shift_is_reported_not_flagged():
    t, p, f, _, _ = _firing()
    fq = assess(t, p, f + np.where(t > 1.35, 30.0, 0.0), ambient=AMBIENT).channel("thrust")
    assert fq.status == "ok" and fq.zero_shift == pytest.approx(30.0, abs=1.0)
    assert any("not flagged" in n for n in fq.notes)


@pytest.mark.parametrize("growth", [0.08, -0.08])
def test_throat_like_F_over_p_trend_is_not_a_drift(growth):
    """F/p changing by 8 % over the burn with the pressure's rest levels unmoved (a throat that erodes
    or narrows): the trend is measured and noted, not called a drift."""
    t, p, _, p_true, _ = _firing()
    tau = np.clip((t - 0.3) / 1.0, 0.0, 1.0)
    f = K * (p_true - AMBIENT) * (1.0 + growth * tau) + np.random.default_rng(9).normal(0, 0.3, t.size)
    pq = assess(t, p, f, ambient=AMBIENT).channel("pressure")
    assert pq.status == "ok" and pq.drift_confirmed is False
    assert pq.drift == pytest.approx(-0.95 * growth, abs=0.15 * abs(growth))
    assert any("not called a drift" in n for n in pq.notes)


@pytest.mark.parametrize("delta", [0.06, -0.06])
def test_gain_drift_is_confirmed_by_the_rest_level(delta):
    t, p, f = _drifted(delta)
    pq = assess(t, p, f, ambient=AMBIENT).channel("pressure")
    assert pq.drift_confirmed is True
    assert pq.zero_shift == pytest.approx(delta * AMBIENT, rel=0.15)


def _real_firings():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "shared" / "realdata"
    files = [root / "olympus_knsb" / "test_data.csv", root / "hanaro_knsb" / "KNSB_250220_pressure_raw.csv"]
    files += sorted((root / "raider_ttu").glob("fire*.csv")) + sorted((root / "openmotor_real").glob("*/*.csv"))
    return [f for f in files if f.is_file()]


@pytest.mark.skipif(not _real_firings(), reason="real firings not present")
@pytest.mark.parametrize("path", _real_firings(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_real_nominal_firings_are_not_drifting(path):
    """The real firings (shared/realdata, all nominal): their F/p changes by up to ~25 % over the burn
    (olympus: an eroding throat), which is the motor, not the transducer."""
    fi = read_firing(path)
    assert fi.quality.channel("pressure").status != "drifting"


# ---------------------------------------------------------------- the drift fit without a design matrix


def _reference_trend(t, p, f, i0, i1, rest):
    """F = a p + b + c p tau on the full design matrix, its covariance from the QR factor (no normal
    equations: their conditioning, ~1e15 for p in Pa, is what a pseudo-inverse truncates)."""
    from srbfdp.io.quality import DRIFT_WINDOW_FRACTION

    pp, ff, tt = p[i0:i1], f[i0:i1], t[i0:i1]
    keep = pp > rest + DRIFT_WINDOW_FRACTION * (pp.max() - rest)
    pp, ff, tt = pp[keep], ff[keep], tt[keep]
    tau = (tt - tt[0]) / (tt[-1] - tt[0])
    A = np.column_stack([pp, np.ones_like(pp), pp * tau])
    coef = np.linalg.lstsq(A, ff, rcond=None)[0]
    s2 = np.sum((ff - A @ coef) ** 2) / (pp.size - 3)
    r_inv = np.linalg.inv(np.linalg.qr(A, mode="r"))
    cov = s2 * r_inv @ r_inv.T
    a, c = coef[0], coef[2]
    g = np.array([c / a**2, 0.0, -1.0 / a])
    return -c / a, float(np.sqrt(g @ cov @ g))


@pytest.mark.parametrize("block", [1 << 18, 97])  # one block; many, none aligned with the kept samples
def test_gain_trend_block_sums_equal_the_full_least_squares(monkeypatch, block):
    from srbfdp.io import quality

    monkeypatch.setattr(quality, "TREND_BLOCK", block)
    t, p, f = _drifted(0.04)
    p = p.copy()
    p[600:640] = AMBIENT + 0.3 * (PEAK - AMBIENT)  # a dip below the fit window inside the burn
    i0, i1, _, rest = quality.burn_window(t, p)
    delta, sigma = quality.gain_trend(t, p, f, i0, i1, rest)
    want_delta, want_sigma = _reference_trend(t, p, f, i0, i1, rest)
    assert delta == pytest.approx(want_delta, rel=1e-9)
    assert sigma == pytest.approx(want_sigma, rel=1e-6)


def test_gain_trend_sigma_is_the_spread_of_delta_over_noise():
    """The delta-method sigma against the spread of delta over 300 noise draws of one regressive
    firing (the pressure falls to 60 % of its start over the burn): the covariance from the normal
    equations of Pa-scaled columns through a pseudo-inverse was 2.4 times too small on it (1.3-2.6
    times on real and simulated firings)."""
    from srbfdp.io.quality import burn_window, gain_trend

    t = np.arange(0.0, 1.6, 1.0 / RATE)
    tb = t - 0.3
    shape = np.clip(np.minimum(tb / 0.05, (1.0 - tb) / 0.05), 0.0, 1.0) * (1.0 - 0.4 * np.clip(tb, 0.0, 1.0))
    p_true = AMBIENT + (PEAK - AMBIENT) * shape
    deltas, sigmas = [], []
    for seed in range(300):
        rng = np.random.default_rng(seed)
        p = p_true + rng.normal(0, 3e3, t.size)
        f = K * (p_true - AMBIENT) + rng.normal(0, 3.0, t.size)
        i0, i1, _, rest = burn_window(t, p)
        d, s = gain_trend(t, p, f, i0, i1, rest)
        deltas.append(d)
        sigmas.append(s)
    spread = np.std(deltas, ddof=1)
    # 300 draws: the sample std is within ~4 % (1 sigma) of the true one
    assert np.median(sigmas) == pytest.approx(spread, rel=0.15)
    assert abs(np.mean(deltas)) < 4 * spread / np.sqrt(300)  # no drift in, none out


def test_gain_trend_without_a_fit_window():
    from srbfdp.io.quality import gain_trend

    t = np.arange(100) / RATE
    p = np.full(100, 2e6)
    assert gain_trend(t, p, p * K, 0, 100, AMBIENT) == (None, None)  # a flat p: no p column apart from 1
    assert gain_trend(t, p, p * K, 0, 10, AMBIENT) == (None, None)  # too few samples


def test_reader_takes_the_pressure_peak_once(tmp_path, monkeypatch):
    """robust_peak of the full pressure record: once per read (the magnitude check's), reused by the
    burn window and the idle data after burnout."""
    from srbfdp.io import firing as firing_mod
    from srbfdp.io import quality as quality_mod
    from srbfdp.numerics import sampling

    t, p, f, _, _ = _firing()
    path = tmp_path / "f.csv"
    pd.DataFrame({"time (s)": t, "pressure (Pa)": p, "thrust (N)": f}).to_csv(path, index=False)
    sizes = []

    def counting(x):
        sizes.append(np.asarray(x).size)
        return sampling.robust_peak(x)

    monkeypatch.setattr(firing_mod, "robust_peak", counting)
    monkeypatch.setattr(quality_mod, "robust_peak", counting)
    fi = read_firing(path)
    full = sizes.count(t.size)
    assert full == 2, sizes  # the pressure's and the thrust's magnitude checks; nothing again
    monkeypatch.undo()
    got, again = fi.quality.channel("pressure"), assess(fi.time, fi.pressure, fi.thrust).channel("pressure")
    for key in ("status", "idle_samples", "idle_after_samples", "zero_shift", "drift", "drift_sigma"):
        assert getattr(got, key) == getattr(again, key), key  # the reused peak changes nothing
    assert fi.quality.burn_s == assess(fi.time, fi.pressure, fi.thrust).burn_s
