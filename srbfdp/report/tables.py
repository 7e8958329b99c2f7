"""Tables of an analysis with the column names of docs/cli.md, 'Report folder' (SI, unit in the name).

A :class:`Table` is named float64 columns of one length, nothing more: ``analyze`` builds and
writes its tables without importing pandas (0.4 s of start-up); ``to_pandas`` gives a DataFrame.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from ..results import AnalysisResult

__all__ = ["HOLE_AREA_COLUMNS", "THRUST_COLUMNS", "Table", "hole_area_table", "thrust_table", "analysis_tables"]


class Table:
    """Named columns of equal length, in order: ``table["time_s"]`` an array, ``table.columns``
    the names, ``len(table)`` the rows (as for a DataFrame)."""

    __slots__ = ("_data", "_rows")

    def __init__(self, data: Mapping[str, np.ndarray]):
        cols = {str(k): np.asarray(v) for k, v in data.items()}
        lengths = {v.shape for v in cols.values()}
        if len(lengths) > 1 or any(len(s) != 1 for s in lengths):
            raise ValueError(f"table columns must be 1-D of one length, got {sorted(lengths)}")
        self._data = cols
        self._rows = next(iter(lengths))[0] if lengths else 0

    @property
    def columns(self) -> list[str]:
        return list(self._data)

    def __len__(self) -> int:
        return self._rows

    def __getitem__(self, name: str) -> np.ndarray:
        return self._data[name]

    def __contains__(self, name: object) -> bool:
        return name in self._data

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def items(self):
        return self._data.items()

    def to_arrow(self):
        """A pyarrow Table sharing the columns' memory, NaN as null (an empty CSV cell, as pandas
        writes it). Float columns are wrapped as buffers: ``pa.array`` of a numpy array imports
        pandas to check for a Series (0.4 s)."""
        import pyarrow as pa

        arrays = []
        for v in self._data.values():
            if v.dtype != np.float64:
                arrays.append(pa.array(v))
                continue
            v = np.ascontiguousarray(v)
            nan = np.isnan(v)
            n_null = int(nan.sum())
            validity = pa.py_buffer(np.packbits(~nan, bitorder="little")) if n_null else None
            arrays.append(pa.Array.from_buffers(pa.float64(), len(v), [validity, pa.py_buffer(v)], null_count=n_null))
        return pa.Table.from_arrays(arrays, names=self.columns)

    def to_pandas(self):
        import pandas

        return pandas.DataFrame(self._data, copy=False)

    def __repr__(self) -> str:
        return f"Table({len(self)} rows: {', '.join(self.columns)})"

HOLE_AREA_COLUMNS = (
    "time_s",
    "pressure_Pa",
    "web_m",
    "burn_area_m2",
    "nozzle_throat_area_m2",
    "effective_throat_area_m2",
    "hole_area_m2",
    "hole_area_lo_m2",
    "hole_area_hi_m2",
)
THRUST_COLUMNS = ("time_s", "thrust_measured_N", "thrust_nozzle_N", "thrust_hole_N", "thrust_axial_model_N")


def _column(values, n: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"column {name}: expected {n} values, got shape {arr.shape}")
    return arr


def hole_area_table(result: AnalysisResult) -> Table:
    """Algorithm C reconstruction per analysed sample: ``hole_area.csv``."""
    rec = result.reconstruction
    n = np.asarray(rec.time).size
    sources = (
        rec.time,
        rec.pressure,
        rec.web,
        rec.burn_area,
        rec.nozzle_throat_area,
        rec.effective_throat_area,
        rec.hole_area,
        rec.hole_area_lo,
        rec.hole_area_hi,
    )
    return Table({name: _column(v, n, name) for name, v in zip(HOLE_AREA_COLUMNS, sources)})


def _measured_thrust(result: AnalysisResult) -> np.ndarray | None:
    th = result.thrust
    if th.measured is not None:
        return th.measured
    f = result.firing
    if f.thrust is not None and np.asarray(f.time).shape == np.asarray(th.time).shape:
        if np.array_equal(np.asarray(f.time), np.asarray(th.time)):
            return f.thrust
    return None


def thrust_table(result: AnalysisResult) -> Table:
    """Thrust decomposition per sample: ``thrust.csv``; ``thrust_measured_N`` only when measured."""
    th = result.thrust
    n = np.asarray(th.time).size
    cols: dict[str, np.ndarray] = {"time_s": _column(th.time, n, "time_s")}
    measured = _measured_thrust(result)
    if measured is not None:
        cols["thrust_measured_N"] = _column(measured, n, "thrust_measured_N")
    cols["thrust_nozzle_N"] = _column(th.nozzle, n, "thrust_nozzle_N")
    cols["thrust_hole_N"] = _column(th.hole, n, "thrust_hole_N")
    cols["thrust_axial_model_N"] = _column(th.axial_model, n, "thrust_axial_model_N")
    return Table(cols)


def analysis_tables(result: AnalysisResult) -> dict[str, Table]:
    """The tables ``analyze`` writes, keyed by file stem."""
    return {"hole_area": hole_area_table(result), "thrust": thrust_table(result)}
