"""Firing readers and writers: unit handling, column detection, round trips, real data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srbfdp.errors import InputError, UnitError
from srbfdp.io.columns import find_columns, split_header
from srbfdp.io.firing import read_firing, write_firing
from srbfdp.results import Firing

# Independent definitions (NIST SP 811): 1 lbf = 0.45359237 kg * 9.80665 m/s2;
# 1 psi = 1 lbf / (0.0254 m)^2; 1 bar = 1e5 Pa.
LBF = 0.45359237 * 9.80665
PSI = LBF / 0.0254**2
BAR = 1.0e5
AMBIENT = 101325.0

REALDATA = Path(__file__).resolve().parents[1].parent / "shared" / "realdata"


def _si_firing(n=400, seed=1):
    """Irregular sampling with pre-ignition and post-burnout samples; SI."""
    rng = np.random.default_rng(seed)
    t = -0.2 + np.cumsum(rng.uniform(0.5e-3, 1.5e-3, n))
    burn = (t > 0) & (t < 0.25)
    p = AMBIENT + np.where(burn, 4.0e6 * np.sin(np.pi * np.clip(t, 0, 0.25) / 0.25) ** 0.3, 0.0)
    p = p + rng.normal(0, 2e3, n)
    f = np.where(burn, 1.5e3 * (p - AMBIENT) / 4.0e6, 0.0) + rng.normal(0, 1.0, n)
    return t, p, f


def _check_same(fi: Firing, t, p, f, rtol=1e-12):
    np.testing.assert_allclose(fi.time, t, rtol=rtol, atol=0, err_msg="time [s]")
    np.testing.assert_allclose(fi.pressure, p, rtol=rtol, atol=0, err_msg="pressure [Pa]")
    assert fi.thrust is not None, "expected a thrust channel, got None"
    np.testing.assert_allclose(fi.thrust, f, rtol=rtol, atol=1e-9, err_msg="thrust [N]")
    for a in (fi.time, fi.pressure, fi.thrust):
        assert a.dtype == np.float64, f"expected float64 arrays, got {a.dtype}"


# ----------------------------------------------------------------------------- unit variants


def _write_variant(tmp_path, kind, t, p, f):
    if kind == "daq_psig_lbf":
        df = pd.DataFrame({"Time (ms)": t * 1e3, "Chamber Pressure (psig)": (p - AMBIENT) / PSI,
                           "Thrust (lbf)": f / LBF})
        path = tmp_path / "daq.csv"
        path.write_text("# DAQ export\n# rate: irregular\n" + df.to_csv(index=False))
    elif kind == "semicolon_bar_kN":
        df = pd.DataFrame({"time [ms]": t * 1e3, "pressure [bar]": p / BAR, "force [kN]": f / 1e3})
        path = tmp_path / "export.txt"
        df.to_csv(path, sep=";", decimal=",", index=False)
    elif kind == "tab_psia_sec":
        df = pd.DataFrame({"Time(sec)": t, "Pc_psia": p / PSI, "F": f})
        path = tmp_path / "run.dat"
        df.to_csv(path, sep="\t", index=False)
    elif kind == "mpa_underscore":
        df = pd.DataFrame({"t": t, "p_MPa": p / 1e6, "thrust_N": f})
        path = tmp_path / "run.csv"
        df.to_csv(path, index=False)
    elif kind == "lowercase_units_noext":
        df = pd.DataFrame({"time (s)": t, "pressure (pa)": p, "force (n)": f})
        path = tmp_path / "run_without_suffix"
        df.to_csv(path, index=False)
    else:  # pragma: no cover
        raise AssertionError(kind)
    return path


VARIANTS = ["daq_psig_lbf", "semicolon_bar_kN", "tab_psia_sec", "mpa_underscore",
            "lowercase_units_noext"]


@pytest.mark.parametrize("kind", VARIANTS)
def test_unit_variants_equal_si_parquet(tmp_path, kind):
    t, p, f = _si_firing()
    si = tmp_path / "si.parquet"
    pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f}).to_parquet(si)
    ref = read_firing(si)
    _check_same(ref, t, p, f)
    got = read_firing(_write_variant(tmp_path, kind, t, p, f))
    _check_same(got, ref.time, ref.pressure, ref.thrust)


def test_psig_header_is_gauge_and_noted(tmp_path):
    t, p, f = _si_firing()
    fi = read_firing(_write_variant(tmp_path, "daq_psig_lbf", t, p, f))
    assert fi.units == {"time": "ms", "pressure": "psig", "thrust": "lbf"}, f"got {fi.units}"
    assert fi.columns["pressure"] == "Chamber Pressure (psig)", f"got {fi.columns}"
    assert any("gauge" in n for n in fi.notes), f"expected a gauge note, got {fi.notes}"


def test_pressure_gauge_option_adds_ambient(tmp_path):
    t, p, f = _si_firing()
    path = tmp_path / "g.csv"
    pd.DataFrame({"time_s": t, "pressure_Pa": p - 9.0e4}).to_csv(path, index=False)
    fi = read_firing(path, pressure_gauge=True, ambient_pressure=9.0e4)
    np.testing.assert_allclose(fi.pressure, p, rtol=1e-12, err_msg="gauge + ambient")
    assert fi.thrust is None, "no thrust column: expected thrust None"


def test_unitless_columns_are_si_with_a_note(tmp_path):
    t, p, f = _si_firing()
    path = tmp_path / "plain.csv"
    pd.DataFrame({"time": t, "pressure": p, "thrust": f}).to_csv(path, index=False)
    fi = read_firing(path)
    _check_same(fi, t, p, f)
    assert sum("no unit" in n for n in fi.notes) == 3, f"expected 3 'no unit' notes, got {fi.notes}"


def test_overrides_pick_columns_and_units(tmp_path):
    t, p, f = _si_firing()
    path = tmp_path / "o.csv"
    pd.DataFrame({"clock": t * 1e3, "PT-101": p / BAR, "PT-102": p, "LC1": f / LBF}).to_csv(path, index=False)
    fi = read_firing(path, time_col="CLOCK", time_unit="ms", pressure_col="pt-101",
                     pressure_unit="bar", thrust_col="lc1", thrust_unit="lbf")
    _check_same(fi, t, p, f)
    assert fi.columns == {"time": "clock", "pressure": "PT-101", "thrust": "LC1"}, f"got {fi.columns}"


def test_unit_override_beats_header(tmp_path):
    t, p, f = _si_firing()
    path = tmp_path / "o.csv"
    pd.DataFrame({"time_s": t, "pressure (psi)": p / BAR}).to_csv(path, index=False)
    fi = read_firing(path, pressure_unit="bar")
    np.testing.assert_allclose(fi.pressure, p, rtol=1e-12, err_msg="--pressure-unit bar wins")
    assert any("overrides" in n for n in fi.notes), f"got {fi.notes}"


# ----------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("with_thrust", [True, False])
def test_write_read_round_trip(tmp_path, suffix, with_thrust):
    t, p, f = _si_firing(seed=3)
    fi = Firing(time=t, pressure=p, thrust=f if with_thrust else None)
    path = tmp_path / f"out{suffix}"
    write_firing(fi, path)
    back = read_firing(path)
    np.testing.assert_allclose(back.time, t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(back.pressure, p, rtol=1e-15, atol=0)
    if with_thrust:
        np.testing.assert_allclose(back.thrust, f, rtol=1e-15, atol=0)
    else:
        assert back.thrust is None
    expected = ["time_s", "pressure_Pa"] + (["thrust_N"] if with_thrust else [])
    cols = list(pd.read_parquet(path).columns if suffix == ".parquet" else pd.read_csv(path).columns)
    assert cols == expected, f"expected columns {expected}, got {cols}"
    assert not any("no unit" in n for n in back.notes), f"written headers carry units: {back.notes}"


# ----------------------------------------------------------------------------- repairs


def test_short_nan_gap_bridged_and_flagged(tmp_path):
    t, p, f = _si_firing(n=1000)
    praw = p.copy()
    praw[500:503] = np.nan  # 3 samples, 0.3 % in total
    path = tmp_path / "gap.csv"
    pd.DataFrame({"time_s": t, "pressure_Pa": praw, "thrust_N": f}).to_csv(path, index=False)
    fi = read_firing(path)
    expect = np.interp(t[500:503], t[[499, 503]], p[[499, 503]])
    np.testing.assert_allclose(fi.pressure[500:503], expect, rtol=1e-12, err_msg="linear bridge")
    assert fi.flags is not None and np.flatnonzero(fi.flags).tolist() == [500, 501, 502], \
        f"expected flags at 500..502, got {None if fi.flags is None else np.flatnonzero(fi.flags)}"
    assert any("bridged 3" in n for n in fi.notes), f"got {fi.notes}"


def test_exact_duplicate_rows_dropped(tmp_path):
    t, p, f = _si_firing(n=100)
    df = pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f})
    df = pd.concat([df.iloc[:50], df.iloc[49:50], df.iloc[50:]], ignore_index=True)
    path = tmp_path / "dup.csv"
    df.to_csv(path, index=False)
    fi = read_firing(path)
    _check_same(fi, t, p, f)
    assert any("duplicate" in n for n in fi.notes), f"got {fi.notes}"


def _spiky(tmp_path):
    rng = np.random.default_rng(7)
    n = 3000
    t = np.arange(n) * 1e-3
    p = 3e6 + 1e6 * np.sin(2 * np.pi * t / 3.0) + rng.normal(0, 5e3, n)
    where = np.array([300, 901, 1500, 2222, 2700])
    spiked = p.copy()
    spiked[where] += np.array([4e5, -3e5, 5e5, 3e5, -4e5])
    path = tmp_path / "spikes.csv"
    pd.DataFrame({"time_s": t, "pressure_Pa": spiked}).to_csv(path, index=False)
    return path, p, where


def test_spikes_counted_without_despike(tmp_path):
    path, p, where = _spiky(tmp_path)
    fi = read_firing(path)
    assert fi.flags is None, "without --despike nothing is repaired"
    assert any("5 isolated spike" in n for n in fi.notes), f"expected a 5-spike note, got {fi.notes}"


def test_despike_replaces_only_the_spikes(tmp_path):
    path, p, where = _spiky(tmp_path)
    fi = read_firing(path, despike=True)
    got = np.flatnonzero(fi.flags) if fi.flags is not None else np.array([])
    assert got.tolist() == where.tolist(), f"expected spikes at {where.tolist()}, got {got.tolist()}"
    err = np.abs(fi.pressure[where] - p[where]).max()
    assert err < 3e4, f"replaced values within 30 kPa of the clean signal expected, got {err:.3g} Pa"
    assert any("replaced 5" in n for n in fi.notes), f"got {fi.notes}"


# ----------------------------------------------------------------------------- column matcher


@pytest.mark.parametrize(
    "header, base, unit",
    [
        ("time", "time", None), ("t", "t", None), ("time_s", "time", "s"), ("Time (s)", "time", "s"),
        ("time [ms]", "time", "ms"), ("Time(sec)", "time", "sec"),
        ("Chamber Pressure (psi)", "chamber pressure", "psi"), ("p_MPa", "p", "MPa"),
        ("pressure [bar]", "pressure", "bar"), ("pressure_pa", "pressure", "pa"),
        ("chamber_pressure", "chamber pressure", None), ("Thrust (lbf)", "thrust", "lbf"),
        ("force (n)", "force", "n"), ("[kN]", "", "kN"), ("thrust_N", "thrust", "N"),
    ],
)
def test_split_header(header, base, unit):
    assert split_header(header) == (base, unit), f"{header!r}: expected {(base, unit)}, got {split_header(header)}"


@pytest.mark.parametrize(
    "names, expected",
    [
        (["time (s)", "force (n)", "pressure (pa)"],
         {"time": ("time (s)", "s"), "pressure": ("pressure (pa)", "pa"), "thrust": ("force (n)", "n")}),
        (["Time (ms)", "Chamber Pressure (psig)", "Thrust (lbf)"],
         {"time": ("Time (ms)", "ms"), "pressure": ("Chamber Pressure (psig)", "psig"),
          "thrust": ("Thrust (lbf)", "lbf")}),
        (["T", "PC", "F"], {"time": ("T", None), "pressure": ("PC", None), "thrust": ("F", None)}),
        (["time", "pressure"], {"time": ("time", None), "pressure": ("pressure", None)}),
        (["Time", "Ch 1 (psi)", "[kN]"],
         {"time": ("Time", None), "pressure": ("Ch 1 (psi)", "psi"), "thrust": ("[kN]", "kN")}),
        (["index", "time_s", "motor chamber pressure 1 [MPa]"],
         {"time": ("time_s", "s"), "pressure": ("motor chamber pressure 1 [MPa]", "MPa")}),
    ],
)
def test_find_columns(names, expected):
    got = find_columns(names, {})
    assert got == expected, f"{names}: expected {expected}, got {got}"


def test_find_columns_bad_header_unit():
    with pytest.raises(UnitError, match="pressure"):
        find_columns(["time", "pressure (s)"], {})


# ----------------------------------------------------------------------------- real data


def _need_realdata():
    if not REALDATA.is_dir():
        pytest.skip(f"{REALDATA} not present")


# peak chamber pressure [MPa] bounds, from the files (README: p9100 6.50 MPa measured)
OPENMOTOR = {"n2950": (4.5, 5.5), "o3100": (2.0, 6.0), "o3800": (5.0, 6.5), "p9100": (6.0, 7.0)}


@pytest.mark.realdata
@pytest.mark.parametrize("motor", sorted(OPENMOTOR))
def test_openmotor_real_files_read(motor):
    _need_realdata()
    files = sorted((REALDATA / "openmotor_real" / motor).glob("*.csv"))
    assert files, f"expected a CSV in openmotor_real/{motor}"
    for path in files:
        fi = read_firing(path)
        assert fi.units == {"time": "s", "pressure": "pa", "thrust": "n"}, f"got {fi.units}"
        assert fi.n_samples > 100, f"expected > 100 samples, got {fi.n_samples}"
        assert np.all(np.diff(fi.time) > 0), "time strictly increasing"
        lo, hi = OPENMOTOR[motor]
        peak = fi.pressure.max() / 1e6
        assert lo < peak < hi, f"{motor}: expected peak in {lo}..{hi} MPa, got {peak:.3f}"
        assert 1.0 < fi.time[-1] - fi.time[0] < 15.0, f"burn record 1..15 s, got {fi.time[-1]:.2f}"
        assert 1e3 < fi.thrust.max() < 2e4, f"peak thrust 1..20 kN, got {fi.thrust.max():.0f} N"
        assert fi.pressure.min() > 0, "absolute pressure must be positive"


@pytest.mark.realdata
def test_hanaro_two_files():
    _need_realdata()
    d = REALDATA / "hanaro_knsb"
    fi = read_firing(d / "KNSB_250220_pressure.csv", pressure_unit="bar",
                     thrust_path=d / "KNSB_250220_thrust.csv")
    assert fi.has_thrust and fi.thrust.shape == fi.time.shape
    assert 1.0e5 < fi.pressure[0] < 1.6e5, f"about 1.3 bar absolute at rest, got {fi.pressure[0]:.4g} Pa"
    assert 3.0e6 < fi.pressure.max() < 6.0e6, f"peak 3..6 MPa expected, got {fi.pressure.max():.4g}"
    assert 1.0e3 < fi.thrust.max() < 4.0e3, f"peak thrust 1..4 kN expected, got {fi.thrust.max():.4g}"
    assert 4.0 < fi.time[-1] - fi.time[0] < 5.0, "about 4.35 s of record"
    assert any("interpolated" in n for n in fi.notes), f"expected an interpolation note, got {fi.notes}"
    raw = pd.read_csv(d / "KNSB_250220_thrust.csv")
    # time bases differ by rounding only: interpolated thrust equals the raw samples closely
    np.testing.assert_allclose(fi.thrust, np.interp(fi.time, raw["time"], raw["thrust"]), rtol=1e-12)


# ----------------------------------------------------------------------------- properties

NAME_POOL = ["time", "t", "Time (ms)", "time_s", "pressure", "p", "Pc (psi)", "pressure [bar]",
             "pressure (s)", "thrust", "F", "force (n)", "x", "comment", "[kN]", "p_MPa"]

cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-1e3, max_value=1e7),
    st.text(max_size=6),
    st.none(),
)


TIME_POOL = ["time", "t", "Time (ms)", "time_s"]
PRESSURE_POOL = ["pressure", "p", "Pc (psi)", "pressure [bar]", "p_MPa"]


@st.composite
def frames(draw):
    """Mostly plausible firings (a time and a pressure column) with random damage."""
    names = draw(st.lists(st.sampled_from(NAME_POOL), min_size=1, max_size=4, unique=True))
    if draw(st.booleans()):
        names = [draw(st.sampled_from(TIME_POOL)), draw(st.sampled_from(PRESSURE_POOL))] + names
        names = list(dict.fromkeys(names))
    n = draw(st.integers(min_value=0, max_value=40))
    data = {}
    for name in names:
        kind = draw(st.sampled_from(["increasing", "numeric", "random"]))
        if kind == "increasing":
            steps = draw(st.lists(st.floats(min_value=1e-3, max_value=1.0), min_size=n, max_size=n))
            col = list(draw(st.floats(-10, 10)) + np.cumsum(steps)) if n else []
        elif kind == "numeric":
            col = draw(st.lists(st.floats(min_value=-1e3, max_value=1e7), min_size=n, max_size=n))
        else:
            col = draw(st.lists(cell, min_size=n, max_size=n))
        for _ in range(draw(st.integers(min_value=0, max_value=2)) if n and kind != "random" else 0):
            col[draw(st.integers(0, n - 1))] = draw(cell)
        data[name] = col
    return pd.DataFrame(data)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(df=frames())
def test_property_random_frames(tmp_path, df):
    path = tmp_path / "random.csv"
    df.to_csv(path, index=False)
    try:
        fi = read_firing(path)
    except InputError:
        return
    assert fi.time.size >= 10
    assert np.all(np.isfinite(fi.time)) and np.all(np.diff(fi.time) > 0), "time strictly increasing"
    assert np.all(np.isfinite(fi.pressure)), "pressure finite"
    if fi.thrust is not None:
        assert np.all(np.isfinite(fi.thrust)), "thrust finite"


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(blob=st.binary(max_size=2000), suffix=st.sampled_from([".csv", ".parquet", ".bin"]),
       magic=st.booleans())
def test_property_random_bytes(tmp_path, blob, suffix, magic):
    path = tmp_path / f"blob{suffix}"
    path.write_bytes((b"PAR1" if magic else b"") + blob)
    with pytest.raises(InputError):
        read_firing(path)


def test_semicolon_with_decimal_points(tmp_path):
    t, p, f = _si_firing()
    path = tmp_path / "semi.csv"
    pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f}).to_csv(path, sep=";", index=False)
    _check_same(read_firing(path), t, p, f)


def test_parquet_datetime_time_column(tmp_path):
    stamps = pd.date_range("2025-02-20 10:00", periods=50, freq="10ms")
    path = tmp_path / "dt.parquet"
    pd.DataFrame({"timestamp": stamps, "pressure_Pa": np.linspace(1e5, 2e5, 50)}).to_parquet(path)
    fi = read_firing(path)
    np.testing.assert_allclose(fi.time, np.arange(50) * 0.01, rtol=0, atol=1e-12,
                               err_msg="seconds from the first stamp")
