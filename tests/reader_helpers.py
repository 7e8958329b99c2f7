"""Shared by the reader tests: the reference read (pandas all the way) and the equality of two firings.

Imported by tests/test_io_fast_read.py and tests/test_io_memory.py, which check the fast paths
(column projection, pyarrow's CSV reader, the numpy arrays) against the pandas read.
"""

from __future__ import annotations

import numpy as np

import srbfdp.io.firing as firing_mod
import srbfdp.io.tables as tables_mod
from srbfdp.io.firing import read_firing


def full_read(monkeypatch, path, **kw):
    """The reference: the full pandas read (no projection, no pyarrow CSV reader)."""
    with monkeypatch.context() as m:
        m.setattr(tables_mod, "_read_csv_arrow", lambda *a, **k: None)
        m.setattr(firing_mod, "_projection", lambda *a, **k: None)
        return read_firing(path, **kw)


def assert_same_firing(a, b):
    """Time, channels, flags, columns, units and notes equal, bit for bit."""
    np.testing.assert_array_equal(a.time, b.time, err_msg="time")
    np.testing.assert_array_equal(a.pressure, b.pressure, err_msg="pressure")
    if a.thrust is None or b.thrust is None:
        assert a.thrust is None and b.thrust is None
    else:
        np.testing.assert_array_equal(a.thrust, b.thrust, err_msg="thrust")
    assert a.columns == b.columns and a.units == b.units, f"{a.columns} {a.units} vs {b.columns} {b.units}"
    assert a.notes == b.notes, f"notes differ:\n{a.notes}\n{b.notes}"
    assert (a.flags is None) == (b.flags is None)
    if a.flags is not None:
        np.testing.assert_array_equal(a.flags, b.flags, err_msg="flags")
