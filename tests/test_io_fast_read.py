"""The fast readers: Parquet column projection, pyarrow's CSV reader, and the exact unit factors.

Each fast path must give the same firing as the full pandas read (the reference, forced by
turning the fast paths off), read only the columns the analysis uses, and fall back to pandas
for what it does not handle (semicolons with decimal commas, text cells, repeated headers), whose
errors name the row and the column.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from reader_helpers import assert_same_firing, full_read

import srbfdp.io.firing as firing_mod
import srbfdp.io.tables as tables_mod
from srbfdp.errors import FiringFileError, UnitError
from srbfdp.io.firing import read_firing
from srbfdp.io.tables import read_table


def _trace(n=2000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    burn = np.clip(np.sin(np.pi * t / t[-1]), 0, None)
    p = 101325.0 + 5e6 * burn + 2e3 * rng.standard_normal(n)
    f = 800.0 * burn + 1.5 * rng.standard_normal(n)
    return t, p, f, rng


def test_parquet_reads_only_the_used_columns(tmp_path, monkeypatch):
    t, p, f, rng = _trace()
    cols = {"aux01_V": rng.standard_normal(t.size), "time_s": t, "pressure_Pa": p}
    cols.update({f"aux{k:02d}_V": rng.standard_normal(t.size) for k in range(2, 18)})
    cols["thrust_N"] = f
    path = tmp_path / "wide.parquet"
    pd.DataFrame(cols).to_parquet(path)
    table = read_table(path, columns=firing_mod._projection({}))
    assert list(table.frame.columns) == ["time_s", "pressure_Pa", "thrust_N"], list(table.frame.columns)
    assert table.names == list(cols), "names must list every column of the file"
    got = read_firing(path)
    assert_same_firing(got, full_read(monkeypatch, path))
    np.testing.assert_array_equal(got.pressure, p)


def test_parquet_projection_keeps_equal_candidates_for_the_value_check(tmp_path, monkeypatch):
    """Two pressure columns (one channel in psi and in Pa): the names cannot decide, the values do."""
    t, p, f, rng = _trace()
    path = tmp_path / "twice.parquet"
    pd.DataFrame({"time_s": t, "pressure (Pa)": p, "pressure (psi)": p / 6894.757293168361, "thrust_N": f,
                  "aux_V": rng.standard_normal(t.size)}).to_parquet(path)
    got = read_firing(path)
    assert_same_firing(got, full_read(monkeypatch, path))
    assert any("hold the same channel" in n for n in got.notes), got.notes


def test_csv_by_pyarrow_equals_the_numbers_written(tmp_path, monkeypatch):
    t, p, f, rng = _trace()
    path = tmp_path / "run.csv"
    aux = rng.standard_normal(t.size)
    lines = ["# logger export", "Time (ms), Chamber Pressure (psi),Thrust (lbf),aux (V)"]
    lines += [f"{a!r}, {b!r},{c!r},{d!r}" for a, b, c, d in zip((t * 1e3).tolist(), (p / 6894.757293168361).tolist(), f.tolist(), aux.tolist())]
    path.write_text("\n".join(lines) + "\n")
    called = []
    real = tables_mod._read_csv_arrow
    monkeypatch.setattr(tables_mod, "_read_csv_arrow", lambda *a, **k: called.append(1) or real(*a, **k))
    table = read_table(path, columns=firing_mod._projection({}))
    assert called and table.first_line == 3, "expected the pyarrow path, data from line 3"
    assert list(table.frame.columns) == ["Time (ms)", "Chamber Pressure (psi)", "Thrust (lbf)"]
    # the numbers as Python parses their text (correctly rounded)
    np.testing.assert_array_equal(table.frame["Time (ms)"].to_numpy(), np.array([float(repr(x)) for x in (t * 1e3).tolist()]))
    monkeypatch.setattr(tables_mod, "_read_csv_arrow", real)
    got = read_firing(path)
    ref = full_read(monkeypatch, path)
    np.testing.assert_allclose(got.pressure, ref.pressure, rtol=1e-15, atol=0)
    np.testing.assert_allclose(got.time, ref.time, rtol=1e-15, atol=0)
    assert got.columns == ref.columns and got.units == ref.units


def test_semicolon_decimal_comma_still_read(tmp_path):
    t, p, f, _ = _trace(200)
    path = tmp_path / "eu.csv"
    pd.DataFrame({"time [s]": t, "pressure [bar]": p / 1e5, "force [N]": f}).to_csv(
        path, sep=";", decimal=",", index=False)
    got = read_firing(path)
    np.testing.assert_allclose(got.pressure, p, rtol=1e-12)


def test_text_in_numbers_falls_back_and_names_row_and_column(tmp_path):
    t, p, f, _ = _trace(200)
    rows = [f"{a!r},{b!r},{c!r}" for a, b, c in zip(t.tolist(), p.tolist(), f.tolist())]
    rows[41] = f"{float(t[41])!r},oops,{float(f[41])!r}"
    path = tmp_path / "bad.csv"
    path.write_text("time_s,pressure_Pa,thrust_N\n" + "\n".join(rows) + "\n")
    with pytest.raises(FiringFileError) as err:
        read_firing(path)
    msg = str(err.value)
    assert "oops" in msg and "data row 42" in msg and "line 43" in msg, msg
    assert err.value.field == "pressure_Pa", err.value.field


def test_repeated_header_falls_back_to_pandas_names(tmp_path):
    t, p, f, _ = _trace(200)
    path = tmp_path / "rep.csv"
    path.write_text("time_s,pressure_Pa,pressure_Pa,thrust_N\n"
                    + "\n".join(f"{a!r},{b!r},{b!r},{c!r}" for a, b, c in zip(t.tolist(), p.tolist(), f.tolist())) + "\n")
    table = read_table(path, columns=firing_mod._projection({}))
    assert list(table.frame.columns) == ["time_s", "pressure_Pa", "pressure_Pa.1", "thrust_N"]
    np.testing.assert_array_equal(read_firing(path).pressure, p)


def test_exact_unit_factors_equal_pint():
    import srbfdp.units as units

    ureg = units._registry()
    for name, (dim, scale) in units._EXACT.items():
        expect = ureg.Quantity(1.0, name).to(units.SI_UNITS[dim]).magnitude
        assert scale == pytest.approx(expect, rel=1e-15), name
        for other in ("time", "pressure", "force"):
            if other != dim:
                with pytest.raises(UnitError):
                    units.conversion(name, other)
    for name in units._OTHER:
        for dim in ("time", "pressure", "force"):
            assert not ureg.Quantity(1.0, units._normalise(name)).check(units.SI_UNITS[dim]), name
            assert not units.is_unit_of(name, dim)


def test_csv_integers_then_decimals_in_one_column(tmp_path):
    """A load cell that writes '0' for its first megabytes and decimals later: one float64 column,
    by the pyarrow path (its blocks must not infer int64 first)."""
    n = 200_000
    t = np.arange(n) * 1e-4
    f = np.where(t < 15.0, 0.0, 100.5)
    p = 2e5 + t * 1e3
    path = tmp_path / "ints.csv"
    body = "\n".join(f"{a!r},{b!r},{'0' if c == 0 else repr(c)}" for a, b, c in zip(t.tolist(), p.tolist(), f.tolist()))
    path.write_text("time_s,pressure_Pa,thrust_N\n" + body + "\n")
    opts = tables_mod._sniff_csv(path, str(path))
    table = tables_mod._read_csv_arrow(path, str(path), opts, None)
    assert table is not None, "expected the pyarrow path"
    np.testing.assert_array_equal(table.frame["thrust_N"].to_numpy(), f)
    np.testing.assert_array_equal(table.frame["pressure_Pa"].to_numpy(), p)
