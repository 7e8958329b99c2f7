"""The numpy read path: a Parquet (or plain CSV) firing of numbers reaches the Firing as numpy arrays,
without importing pandas or scipy, holding about one array per channel; the numpy rolling median
and the block-by-block Hampel filter give the numbers of ``scipy.ndimage.median_filter``.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import tracemalloc

import numpy as np
import pandas as pd
import pytest
from reader_helpers import assert_same_firing, full_read
from scipy import ndimage

import srbfdp.io.tables as tables_mod
from srbfdp.io.firing import read_firing
from srbfdp.numerics import hampel


def _trace(n, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-4
    burn = np.clip(np.sin(np.pi * (t - 0.1 * t[-1]) / (0.7 * t[-1])), 0, None) * (t > 0.1 * t[-1])
    p = 101325.0 + 5e6 * burn + 2e3 * rng.standard_normal(n)
    f = 800.0 * burn + 1.5 * rng.standard_normal(n)
    return t, p, f, rng


IMPORTS = textwrap.dedent("""
    import sys
    from srbfdp.io.firing import read_firing
    f = read_firing(sys.argv[1])
    assert f.time.size > 1000, f.time.size
    print(",".join(m for m in ("pandas", "scipy.ndimage", "scipy") if m in sys.modules) or "none")
""")


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_reading_a_firing_of_numbers_imports_neither_pandas_nor_scipy(tmp_path, suffix):
    t, p, f, rng = _trace(5000)
    p[rng.integers(100, 4900, 5)] += 2e6  # spikes: the Hampel filter has something to find
    path = tmp_path / f"firing{suffix}"
    frame = pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f, "aux_V": rng.standard_normal(t.size)})
    if suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_csv(path, index=False)
    # a fresh process: other tests' imports do not count
    out = subprocess.run([sys.executable, "-c", IMPORTS, str(path)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "none", out.stdout + out.stderr


@pytest.mark.parametrize("case", ["plain", "float32_and_ints", "units_and_gauge", "nulls", "duplicates"])
def test_numpy_read_equals_the_pandas_read(tmp_path, monkeypatch, case):
    t, p, f, rng = _trace(20000, seed=11)
    p[rng.integers(100, 19000, 7)] += 3e6
    cols = {"time_s": t, "pressure_Pa": p, "thrust_N": f}
    if case == "float32_and_ints":
        cols = {"time (us)": np.round(t * 1e6).astype(np.int64), "pressure_Pa": p.astype(np.float32),
                "thrust_N": np.round(f).astype(np.int32)}
    elif case == "units_and_gauge":
        cols = {"Time (ms)": t * 1e3, "Chamber Pressure (psig)": (p - 101325.0) / 6894.757293168361,
                "Thrust (lbf)": f / 4.4482216152605}
    elif case == "nulls":
        p = p.copy()
        p[[50, 51, 3000]] = np.nan
        cols["pressure_Pa"] = p
    elif case == "duplicates":
        idx = np.r_[np.arange(1000), 999, np.arange(1000, t.size)]
        cols = {k: v[idx] for k, v in cols.items()}
    path = tmp_path / "f.parquet"
    pd.DataFrame(cols).to_parquet(path, index=False)
    got = read_firing(path)
    assert isinstance(got.pressure, np.ndarray)
    assert_same_firing(got, full_read(monkeypatch, path))
    for kw in ({"despike": True}, {"pressure_gauge": True}):
        assert_same_firing(read_firing(path, **kw), full_read(monkeypatch, path, **kw))
    csv = tmp_path / "f.csv"  # the pyarrow CSV reader: the same numpy path
    pd.DataFrame(cols).to_csv(csv, index=False)
    assert_same_firing(read_firing(csv), full_read(monkeypatch, csv))


def test_integer_column_with_nulls_in_a_later_row_group_reads_as_pandas_does(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 3000
    vals = [None if i in (2500, 2777) else i for i in range(n)]
    path = tmp_path / "g.parquet"
    pq.write_table(pa.table({"time_s": np.arange(n) / 1e3, "count": pa.array(vals, pa.int64())}), path,
                   row_group_size=1000)
    got = tables_mod.read_table(path, columns=lambda names: names).frame
    assert got.equals(pd.read_parquet(path))


def test_one_column_for_two_roles_is_not_converted_twice(tmp_path, monkeypatch):
    """A column read by two channels stays the table's: the in-place unit conversion of one must not
    reach the other."""
    t, p, f, _ = _trace(3000)
    path = tmp_path / "same.parquet"
    pd.DataFrame({"t (ms)": t * 1e3, "P (psi)": p / 6894.757293168361}).to_parquet(path, index=False)
    kw = {"pressure_col": "P (psi)", "thrust_col": "P (psi)", "thrust_unit": "lbf"}
    got = read_firing(path, **kw)
    assert_same_firing(got, full_read(monkeypatch, path, **kw))
    np.testing.assert_allclose(got.pressure, p, rtol=1e-12)


def test_read_holds_about_one_array_per_channel(tmp_path):
    """numpy allocations while reading a 3-channel firing: the channels' own size plus one
    full-length temporary at a time (a percentile's copy), not a frame and its copies."""
    n = 600_000
    t, p, f, _ = _trace(n)
    path = tmp_path / "big.parquet"
    pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f}).to_parquet(path, index=False)
    read_firing(path)  # imports and caches first
    tracemalloc.start()
    try:
        fi = read_firing(path)
        held, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    used, one = 3 * n * 8, n * 8
    assert held < 1.15 * used, held / used  # the firing: its three arrays and the flags
    # plus one full-length temporary, the flags, and the drift fit's blocks (a fixed ~30 MB)
    assert peak < used + 1.5 * one + 32e6, (peak - used) / one
    assert fi.time.size == n


# ----------------------------------------------------------------------------- the rolling median


def _spiky_series(rng, n):
    x = np.cumsum(rng.standard_normal(n)) + 5 * rng.standard_normal(n)
    k = max(n // 50, 1)
    x[rng.integers(0, n, k)] += rng.choice([-1, 1], k) * 200
    if n > 20 and rng.uniform() < 0.3:  # held steps and ties
        x[: n // 3] = np.round(x[: n // 3])
    return x


@pytest.mark.parametrize("block", [hampel.MEDIAN_BLOCK, 64, 10])
def test_rolling_median_equals_ndimage(monkeypatch, block):
    monkeypatch.setattr(hampel, "MEDIAN_BLOCK", block)
    rng = np.random.default_rng(21)
    sizes = [1, 2, 3, 6, 7, 8, 13, 64, 65, 70, 129, 1000, 5003]
    for n in sizes + [int(rng.integers(1, 3000)) for _ in range(40)]:
        x = _spiky_series(rng, n)
        want = ndimage.median_filter(x, size=7, mode="nearest")
        np.testing.assert_array_equal(hampel.rolling_median(x), want, err_msg=f"n={n}")
    x = _spiky_series(rng, 500)  # infinities are ordered like numbers; NaN takes the scipy filter
    x[[0, 3, 250, 499]] = [np.inf, -np.inf, np.inf, -np.inf]
    np.testing.assert_array_equal(hampel.rolling_median(x), ndimage.median_filter(x, 7, mode="nearest"))
    x[100] = np.nan
    np.testing.assert_array_equal(hampel.rolling_median(x), ndimage.median_filter(x, 7, mode="nearest"))


def test_rolling_median_long_record_equals_ndimage():
    rng = np.random.default_rng(5)
    x = _spiky_series(rng, 300_001)
    np.testing.assert_array_equal(hampel.rolling_median(x), ndimage.median_filter(x, 7, mode="nearest"))


@pytest.mark.parametrize("block", [hampel.MEDIAN_BLOCK, 50, 9])
def test_block_hampel_equals_the_whole_record_filter(monkeypatch, block):
    """The block-by-block Hampel filter (halos for the median and the local MAD) finds the spikes
    and gives the median of the scipy filter over the whole record, at the record's ends too."""
    monkeypatch.setattr(hampel, "MEDIAN_BLOCK", block)
    rng = np.random.default_rng(8)
    seen = 0
    for k in range(120):
        n = int(rng.integers(7, 1500))
        x = _spiky_series(rng, n)
        x[0] += 300 * (k % 2)  # a spike at an end
        if k % 20 == 0:  # mostly outliers: the full local MAD of a block
            x = rng.standard_normal(n) * (rng.uniform(size=n) < 0.3) * 100
        spikes, med = hampel.hampel_spikes(x)
        want, want_med = hampel._hampel_full(x)
        np.testing.assert_array_equal(med, want_med)
        np.testing.assert_array_equal(med, ndimage.median_filter(x, 7, mode="nearest"))
        np.testing.assert_array_equal(spikes, want, err_msg=f"case {k}, n={n}")
        assert hampel.hampel_spikes(x, median=False)[1] is None
        np.testing.assert_array_equal(hampel.hampel_spikes(x, median=False)[0], want)
        seen += int(spikes.sum())
    assert seen > 50
