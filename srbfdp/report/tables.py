"""Tables of an analysis with the column names of docs/cli.md, 'Report folder' (SI, unit in the name).

A table is :class:`~srbfdp.io.tables.Columns` (named float64 arrays of one length, the readers'
pandas-free table; ``Table`` here): ``analyze`` builds and writes its tables without importing
pandas (0.4 s of start-up); ``to_pandas`` gives a DataFrame, ``to_arrow`` a pyarrow Table.
"""

from __future__ import annotations

import numpy as np

from ..io.tables import Columns as Table
from ..results import AnalysisResult

__all__ = ["HOLE_AREA_COLUMNS", "THRUST_COLUMNS", "Table", "hole_area_table", "thrust_table", "analysis_tables"]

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
