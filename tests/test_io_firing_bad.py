"""Bad firing files: one clear error each, naming the file and the column or row."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from srbfdp.errors import FiringFileError, InputError, OptionError, UnitError
from srbfdp.io.firing import read_firing


def _good(n=50):
    t = np.linspace(0.0, 1.0, n)
    return pd.DataFrame({"time_s": t, "pressure_Pa": 1e5 + 4e6 * t * (1 - t), "thrust_N": 500 * t})


def _csv(tmp_path, df, name="bad.csv"):
    path = tmp_path / name
    df.to_csv(path, index=False)
    return path


def _raises(exc_type, path, *must_contain, **kwargs):
    with pytest.raises(exc_type) as info:
        read_firing(path, **kwargs)
    msg = str(info.value)
    assert str(path) in msg, f"message should name the file {path}, got: {msg}"
    for part in must_contain:
        assert part in msg, f"message should contain {part!r}, got: {msg}"
    assert isinstance(info.value, InputError), f"expected an InputError, got {type(info.value)}"
    return info.value


def test_missing_file(tmp_path):
    _raises(FiringFileError, tmp_path / "nope.csv", "not found")


def test_empty_file(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_bytes(b"")
    _raises(FiringFileError, path, "empty")


def test_blank_and_comment_only_file(tmp_path):
    path = tmp_path / "comments.csv"
    path.write_text("# exported\n\n# nothing else\n")
    _raises(FiringFileError, path, "only comments")


def test_only_header(tmp_path):
    path = tmp_path / "header.csv"
    path.write_text("time_s,pressure_Pa\n")
    _raises(FiringFileError, path, "only a header")


def test_no_header_numbers_first(tmp_path):
    path = tmp_path / "noheader.csv"
    path.write_text("\n".join(f"{i * 0.1},{1e5 + i}" for i in range(20)))
    _raises(FiringFileError, path, "not column names")


def test_no_pressure_column(tmp_path):
    df = _good().rename(columns={"pressure_Pa": "voltage_V"})
    err = _raises(FiringFileError, _csv(tmp_path, df), "--pressure-col", "voltage_V", "time_s")
    assert err.field == "pressure", f"field should be the role, got {err.field}"


def test_pressure_col_not_found(tmp_path):
    err = _raises(OptionError, _csv(tmp_path, _good()), "chamber", "pressure_Pa",
                  pressure_col="chamber")
    assert err.field == "--pressure-col", f"got {err.field}"


def test_text_in_numeric_column(tmp_path):
    df = _good().astype({"pressure_Pa": object})
    df.loc[17, "pressure_Pa"] = "ERR"
    err = _raises(FiringFileError, _csv(tmp_path, df), "'ERR'", "data row 18", "line 19",
                  "pressure_Pa")
    assert err.field == "pressure_Pa"


def test_text_in_numeric_column_parquet_row(tmp_path):
    df = _good().astype({"thrust_N": object})
    df.loc[3, "thrust_N"] = "overload"
    df["thrust_N"] = df["thrust_N"].astype(str)
    path = tmp_path / "bad.parquet"
    df.to_parquet(path)
    _raises(FiringFileError, path, "'overload'", "row 4", "thrust_N")


def test_all_nan_channel(tmp_path):
    df = _good()
    df["thrust_N"] = np.nan
    _raises(FiringFileError, _csv(tmp_path, df), "no numbers", "thrust_N")


def test_long_nan_gap(tmp_path):
    df = _good(n=1000)
    df.loc[400:405, "pressure_Pa"] = np.nan  # 6 samples
    _raises(FiringFileError, _csv(tmp_path, df), "6 samples", "data row 401", "pressure_Pa")


def test_too_many_short_gaps(tmp_path):
    df = _good(n=1000)
    df.loc[np.arange(100, 900, 50), "pressure_Pa"] = np.nan  # 16 single gaps: 1.6 %
    _raises(FiringFileError, _csv(tmp_path, df), "16 missing", "pressure_Pa")


def test_nan_in_time(tmp_path):
    df = _good()
    df.loc[9, "time_s"] = np.nan
    _raises(FiringFileError, _csv(tmp_path, df), "data row 10", "time_s")


def test_text_in_time(tmp_path):
    df = _good().astype({"time_s": object})
    df.loc[30, "time_s"] = "12:00:01"
    _raises(FiringFileError, _csv(tmp_path, df), "'12:00:01'", "data row 31", "time_s")


def test_time_backwards(tmp_path):
    df = _good()
    df.loc[20, "time_s"] = 0.1
    _raises(FiringFileError, _csv(tmp_path, df), "backwards", "data row 21", "time_s")


def test_repeated_time_different_values(tmp_path):
    df = _good()
    df.loc[25, "time_s"] = df.loc[24, "time_s"]
    _raises(FiringFileError, _csv(tmp_path, df), "repeated time stamp", "data row 26", "time_s")


def test_truncated_parquet(tmp_path):
    path = tmp_path / "trunc.parquet"
    _good(2000).to_parquet(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _raises(FiringFileError, path, "Parquet")


def test_random_bytes_parquet(tmp_path):
    path = tmp_path / "junk.pq"
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    _raises(FiringFileError, path, "Parquet")


def test_random_bytes_csv(tmp_path):
    path = tmp_path / "junk.csv"
    path.write_bytes(np.random.default_rng(1).bytes(4096))
    _raises(FiringFileError, path)


def test_truncated_csv_mid_row(tmp_path):
    path = _csv(tmp_path, _good(200))
    text = path.read_text()
    path.write_text(text[: len(text) // 2].rsplit(",", 1)[0])  # last row cut after a comma
    fi = None
    try:
        fi = read_firing(path)
    except InputError as exc:
        assert str(path) in str(exc)
    if fi is not None:  # a cut row ends in a NaN cell: bridged or read, never garbage
        assert np.all(np.isfinite(fi.pressure)) and np.all(np.diff(fi.time) > 0)


def test_header_unit_not_pressure(tmp_path):
    df = _good().rename(columns={"pressure_Pa": "pressure (s)"})
    err = _raises(UnitError, _csv(tmp_path, df), "'s'", "pressure", "--pressure-unit")
    assert err.field == "pressure (s)", f"got {err.field}"


def test_unit_override_not_force(tmp_path):
    err = _raises(UnitError, _csv(tmp_path, _good()), "'bar'", thrust_unit="bar")
    assert err.field == "--thrust-unit", f"got {err.field}"


def test_fewer_than_ten_samples(tmp_path):
    _raises(FiringFileError, _csv(tmp_path, _good(n=9)), "9 data rows", "10")


def test_fewer_than_ten_after_duplicates(tmp_path):
    df = _good(n=9)
    df = pd.concat([df, df.iloc[[8, 8]]], ignore_index=True)  # 11 rows, 2 exact duplicates
    _raises(FiringFileError, _csv(tmp_path, df), "only 9 usable samples", "time_s")


def test_thrust_file_does_not_overlap(tmp_path):
    p = _csv(tmp_path, _good()[["time_s", "pressure_Pa"]], "p.csv")
    f = _good()[["time_s", "thrust_N"]]
    f["time_s"] += 10.0
    fpath = _csv(tmp_path, f, "f.csv")
    with pytest.raises(FiringFileError) as info:
        read_firing(p, thrust_path=fpath)
    assert str(fpath) in str(info.value) and "overlap" in str(info.value), str(info.value)


def test_thrust_file_missing(tmp_path):
    p = _csv(tmp_path, _good()[["time_s", "pressure_Pa"]], "p.csv")
    with pytest.raises(FiringFileError) as info:
        read_firing(p, thrust_path=tmp_path / "nothrust.csv")
    assert "nothrust.csv" in str(info.value) and "thrust file" in str(info.value), str(info.value)


def test_bad_ambient_pressure(tmp_path):
    with pytest.raises(OptionError, match="ambient"):
        read_firing(_csv(tmp_path, _good()), pressure_gauge=True, ambient_pressure=float("nan"))
