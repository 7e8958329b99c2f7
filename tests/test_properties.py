"""Property tests (issue 5): a clean result or a clean input error, never anything else.

- the unit parser: any string gives a float or a UnitError; known units convert by their
  textbook factors;
- the design parser: random mutations of the demo design (a key deleted, a number made negative,
  zero, text, None ..., an unknown key inserted) give a Motor or a DesignError of one line;
- the firing reader: random CSV *texts* (separators, decimal commas, ragged rows, odd cells,
  comments, BOM, CRLF) give a sane Firing or an InputError (random bytes and well-formed random
  frames are covered in test_io_firing.py);
- a fuzz round of random bytes written as .csv, .parquet and .yaml through ``main([...])``:
  exit 0 or 2, never 1, one error line, and never a report folder left behind.

Bounded for CI: 50-80 examples each, no deadline.
"""

from __future__ import annotations

import copy
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from srbfdp.cli import main
from srbfdp.errors import DesignError, InputError, UnitError
from srbfdp.io.design_yaml import DesignLoader
from srbfdp.io.describe import describe_design
from srbfdp.io.design import parse_design
from srbfdp.io.firing import read_firing
from srbfdp.motor import Motor
from srbfdp.units import SI_UNITS, conversion, to_si

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# ----------------------------------------------------------------------------- unit parser

UNIT_WORDS = [
    "psi", "psia", "psig", "bar", "barg", "MPa", "kPa", "Pa", "atm", "s", "ms", "us", "sec", "min", "m", "mm",
    "in", "inch", "ft", "N", "kN", "lbf", "kgf", "K", "degC", "degF", "kg", "g", "m/s", "mm/s", "in/s", "m^2",
    "in2", "mm**2", "m**3", "kg/m3", "J/(kg*K)", "W/(m*K)", "J/kg", "%", "foo", "m/", "(", "**", "1/s", "", "PSI",
]
NUMBERS = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["1e5", "4e-05", ".5", "-2E+3", "1e999", "nan", "inf", "--1", "1.2.3", "0x10", "1_000", "1,5"]),
)
UNIT_STRINGS = st.one_of(
    st.text(max_size=24),
    st.builds(lambda n, sp, u: f"{n}{sp}{u}", NUMBERS, st.sampled_from(["", " ", "  ", "\t"]), st.sampled_from(UNIT_WORDS)),
    st.builds(lambda n, u, junk: f"{n} {u}{junk}", NUMBERS, st.sampled_from(UNIT_WORDS), st.text(max_size=6)),
)


@settings(max_examples=100, **SETTINGS)
@given(s=UNIT_STRINGS, dimension=st.sampled_from(sorted(SI_UNITS)))
def test_unit_parser_float_or_unit_error(s, dimension):
    try:
        v = to_si(s, dimension, what="x")
    except UnitError as exc:
        assert "\n" not in str(exc), f"expected a one-line UnitError, got {str(exc)!r}"
        return
    assert isinstance(v, float), f"to_si({s!r}, {dimension!r}) should give a float, got {type(v).__name__}"
    try:
        plain = float(s)
    except ValueError:
        return
    assert v == plain or (math.isnan(v) and math.isnan(plain)), f"a plain number {s!r} is SI already: expected {plain}, got {v}"


@settings(max_examples=80, **SETTINGS)
@given(unit=st.one_of(st.text(max_size=16), st.sampled_from(UNIT_WORDS)), dimension=st.sampled_from(sorted(SI_UNITS)))
def test_conversion_pair_or_unit_error(unit, dimension):
    try:
        scale, offset = conversion(unit, dimension)
    except UnitError:
        return
    assert isinstance(scale, float) and isinstance(offset, float), f"expected two floats for {unit!r}, got {scale!r}, {offset!r}"


# Exact factors by definition (NIST SP 811): 1 lbf = 4.4482216152605 N, 1 in = 0.0254 m,
# 1 psi = 1 lbf / in^2, 1 bar = 1e5 Pa, 1 atm = 101325 Pa, degC = K - 273.15, degF = 5/9 (F + 459.67).
_PSI = 4.4482216152605 / 0.0254**2
KNOWN = [
    ("psi", "pressure", _PSI, 0.0), ("psia", "pressure", _PSI, 0.0), ("bar", "pressure", 1e5, 0.0),
    ("MPa", "pressure", 1e6, 0.0), ("atm", "pressure", 101325.0, 0.0), ("lbf", "force", 4.4482216152605, 0.0),
    ("kN", "force", 1e3, 0.0), ("in", "length", 0.0254, 0.0), ("mm", "length", 1e-3, 0.0),
    ("ms", "time", 1e-3, 0.0), ("in^2", "area", 0.0254**2, 0.0), ("in/s", "speed", 0.0254, 0.0),
    ("degC", "temperature", 1.0, 273.15), ("degF", "temperature", 5 / 9, 459.67 * 5 / 9),
]


@settings(max_examples=60, **SETTINGS)
@given(known=st.sampled_from(KNOWN), x=st.floats(-1e6, 1e6, allow_nan=False), space=st.sampled_from(["", " "]))
def test_known_units_convert_by_their_definitions(known, x, space):
    unit, dim, scale, offset = known
    got = to_si(f"{x!r}{space}{unit}", dim)
    want = x * scale + offset
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9), f"{x!r} {unit} in SI: expected {want}, got {got}"


# ----------------------------------------------------------------------------- design parser

DEMO = Path(__file__).resolve().parents[1] / "configs" / "subscale-demo.yaml"
DEMO_DICT = yaml.load(DEMO.read_text(), Loader=DesignLoader)
CURVE_DICT = copy.deepcopy(DEMO_DICT)
CURVE_DICT["grain"] = {
    "burn_area_curve": {"web": [0.0, 0.01, 0.02, 0.038], "area": [0.264, 0.272, 0.28, 0.286]},
    "initial_free_volume": 0.0035,
}
BAD_VALUES = [
    -1.0, -0.35, 0, 0.0, "abc", None, "3 kg", "", True, [], {}, [1, "x"], float("nan"), float("inf"), -float("inf"),
    1e300, 1e-300, -1e-300, "1e5 psi", "2 in", "-5 mm", 1.0, 2, "none", 10**30,
]


def _paths(node, prefix=()):
    """Every key path into dicts and lists of ``node`` (the leaves and the blocks)."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


def _dict_paths(node, prefix=()):
    if isinstance(node, dict):
        yield prefix
        for k, v in node.items():
            yield from _dict_paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _dict_paths(v, prefix + (i,))


def _get(d, path):
    for k in path:
        d = d[k]
    return d


@st.composite
def mutated_designs(draw):
    d = copy.deepcopy(draw(st.sampled_from([DEMO_DICT, CURVE_DICT])))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "replace", "replace", "insert", "scale"]))
        paths = list(_paths(d))
        if op == "insert":
            node = _get(d, draw(st.sampled_from(list(_dict_paths(d)))))
            key = draw(st.one_of(st.text(min_size=1, max_size=12), st.sampled_from(["throat_radus", "densty", "typ", "n_"])))
            node[key] = copy.deepcopy(draw(st.sampled_from(BAD_VALUES)))
            continue
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _get(d, path[:-1])
        if op == "delete":
            del parent[path[-1]]
        elif op == "replace":
            parent[path[-1]] = copy.deepcopy(draw(st.sampled_from(BAD_VALUES)))
        else:  # scale a number: sign flips, zero, huge
            v = parent[path[-1]]
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                parent[path[-1]] = v * draw(st.sampled_from([-1, 0, 1e-9, 1e9, 1.0000001]))
    return d


@settings(max_examples=100, **SETTINGS)
@given(d=mutated_designs())
def test_design_parser_motor_or_design_error(d):
    try:
        motor = parse_design(d, source="fuzz.yaml")
    except DesignError as exc:
        event("DesignError")
        msg = str(exc)
        assert msg.startswith("fuzz.yaml"), f"expected the message to name the file, got {msg!r}"
        assert "\n" not in msg, f"expected one line, got {msg!r}"
        return
    event("Motor")
    assert isinstance(motor, Motor), f"expected a Motor, got {type(motor).__name__}"
    text = describe_design(motor)  # what `srbfdp validate` prints must not fail on a valid design
    assert text.startswith("Motor "), f"expected a description, got {text[:40]!r}"


def test_design_mutation_sanity():
    """The unmutated bases parse: the property above is not vacuous."""
    for base in (DEMO_DICT, CURVE_DICT):
        assert isinstance(parse_design(copy.deepcopy(base), source="base.yaml"), Motor)


# ----------------------------------------------------------------------------- firing reader: CSV texts

TIME_HEADERS = ["time_s", "time (ms)", "t", "Time [s]", "TIME (S)"]
PRESSURE_HEADERS = ["pressure_Pa", "pc (psi)", "p [bar]", "Pressure", "chamber pressure (MPa)", "pressure (kg)"]
OTHER_HEADERS = ["thrust_N", "force (lbf)", "F", "voltage", "", "time_s", "pressure_Pa"]
ODD_CELLS = ["", "nan", "NaN", "inf", "-inf", "ERR", "1e999", '"1.5"', "1,5", "2025-01-01 10:00:00", "--", " "]


def _number(decimal):
    return st.floats(-1e7, 1e7, allow_nan=False).map(lambda x: repr(x).replace(".", decimal))


def _cell(decimal):
    num = _number(decimal)
    return st.one_of(
        num, num, num,
        st.integers(-1000, 10**7).map(str),
        st.sampled_from(ODD_CELLS),
        st.text(alphabet="0123456789.,;-e \"'\t", max_size=6),
    )


@st.composite
def csv_texts(draw):
    """CSV text as a DAQ or a spreadsheet writes it, plausible (a time and a pressure column of
    numbers with a few damaged cells) or not (random headers and cells, ragged rows)."""
    sep = draw(st.sampled_from([",", ";", "\t", " "]))
    decimal = "," if sep != "," and draw(st.booleans()) else "."
    plausible = draw(st.booleans())
    if plausible:
        names = [draw(st.sampled_from(TIME_HEADERS)), draw(st.sampled_from(PRESSURE_HEADERS))]
        names += draw(st.lists(st.sampled_from(OTHER_HEADERS), max_size=2))
    else:
        names = draw(st.lists(st.sampled_from(TIME_HEADERS + PRESSURE_HEADERS + OTHER_HEADERS), min_size=1, max_size=4))
    if sep == " ":
        names = [n.replace(" ", "_") or "x" for n in names]
    n = draw(st.integers(0, 40))
    base = draw(st.floats(0.0, 1e6, allow_nan=False))
    rows = []
    for i in range(n):
        if plausible:
            cells = [repr(0.01 * i).replace(".", decimal)] + [draw(_number(decimal)) for _ in names[1:]]
            cells[1] = repr(base + 1e5 * (i % 7)).replace(".", decimal)
            if draw(st.integers(0, 19)) == 0:  # a damaged cell now and then
                cells[draw(st.integers(0, len(cells) - 1))] = draw(st.sampled_from(ODD_CELLS))
        else:
            cells = [draw(_cell(decimal)) for _ in names]
            if draw(st.integers(0, 9)) == 0:  # ragged rows
                cells = cells[: draw(st.integers(0, len(cells)))] + [draw(_cell(decimal))] * draw(st.integers(0, 2))
        rows.append(sep.join(cells))
    eol = draw(st.sampled_from(["\n", "\r\n"]))
    lead = draw(st.sampled_from(["", "\ufeff", "# exported by a DAQ\n", "\n\n"]))
    return lead + eol.join([sep.join(names)] + rows) + draw(st.sampled_from(["", eol]))


@settings(max_examples=100, **SETTINGS)
@given(text=csv_texts())
def test_firing_reader_random_csv_texts(tmp_path, text):
    path = tmp_path / "random.csv"
    path.write_text(text, encoding="utf-8")
    try:
        fi = read_firing(path)
    except InputError as exc:
        event(type(exc).__name__)
        msg = str(exc)
        assert "\n" not in msg, f"expected a one-line error, got {msg!r}"
        return
    event("Firing")
    assert fi.time.size >= 10, f"expected >= 10 samples, got {fi.time.size}"
    assert np.all(np.isfinite(fi.time)) and np.all(np.diff(fi.time) > 0), "expected a finite, strictly increasing time"
    assert np.all(np.isfinite(fi.pressure)), "expected finite pressure"
    assert fi.thrust is None or np.all(np.isfinite(fi.thrust)), "expected finite thrust"


# ----------------------------------------------------------------------------- fuzz round through main()

PREFIXES = {
    ".csv": [b"", b"time_s,pressure_Pa,thrust_N\n", b"time_s;pressure_Pa\n0;1\n"],
    ".parquet": [b"", b"PAR1"],
    ".yaml": [b"", b"name: fuzz\npropellant:\n  density: ", b"grain:\n  geometry: {type: bates, "],
}


def _one_error_line(rc, err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("srbfdp: error: "), f"exit {rc}: expected one 'srbfdp: error:' line, got {err!r}"
    assert "Traceback" not in err, f"expected no traceback, got {err}"


@settings(max_examples=80, **SETTINGS)
@given(
    suffix=st.sampled_from(sorted(PREFIXES)),
    prefix_index=st.integers(0, 2),
    blob=st.binary(max_size=1500),
)
def test_fuzz_random_bytes_through_main(capsys, tmp_path, small_firing, demo_design, suffix, prefix_index, blob):
    prefixes = PREFIXES[suffix]
    data = prefixes[prefix_index % len(prefixes)] + blob
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(data)
    out = tmp_path / "fuzz_report"
    if suffix == ".yaml":
        calls = [["validate", path], ["analyze", small_firing.csv, "--motor", path, "--out", out]]
    else:
        calls = [["analyze", path, "--motor", demo_design, "--out", out]]
    for args in calls:
        rc = main([str(a) for a in args])
        err = capsys.readouterr().err
        event(f"{args[0]} {suffix}: exit {rc}")
        assert rc in (0, 2), f"{args[0]} on random bytes {data[:40]!r}: expected exit 0 or 2, got {rc}: {err}"
        if rc == 2:
            _one_error_line(rc, err)
            assert not out.exists(), f"expected no report after exit 2, found {out}"
        elif out.exists():  # a valid random input is fine (and rare): clear its report for the next example
            shutil.rmtree(out)
        left = [p.name for p in tmp_path.iterdir() if ".tmp" in p.name or ".old-" in p.name]
        assert left == [], f"expected no temporary folder, found {left}"


# ----------------------------------------------------------------------------- firing reader: Parquet dtypes


def _parquet_column(kind, n, rng):
    import pandas as pd

    t = np.cumsum(rng.uniform(1e-3, 1e-2, n))
    if kind == "float64":
        return t
    if kind == "float32":
        return t.astype(np.float32)
    if kind == "int64":
        return np.arange(n, dtype=np.int64) * 10
    if kind == "uint8":
        return (np.arange(n) % 256).astype(np.uint8)
    if kind == "bool":
        return np.arange(n) % 2 == 0
    if kind == "string":
        return pd.array([f"{x:.4f}" for x in t], dtype="string")
    if kind == "text":
        return np.array(["ERR" if i % 5 == 0 else repr(float(x)) for i, x in enumerate(t)], dtype=object)
    if kind == "nullable-int":
        return pd.array([None if i % 7 == 3 else i for i in range(n)], dtype="Int64")
    if kind == "datetime":
        return pd.date_range("2025-02-20 10:00", periods=n, freq="10ms")
    if kind == "datetime-tz":
        return pd.date_range("2025-02-20 10:00", periods=n, freq="10ms", tz="Europe/Berlin")
    if kind == "timedelta":
        return pd.to_timedelta(t, unit="s")
    if kind == "category":
        return pd.Categorical([str(i % 3) for i in range(n)])
    if kind == "all-null":
        return np.full(n, np.nan)
    if kind == "with-inf":
        x = t.copy()
        x[n // 2 :: 4] = np.inf
        return x
    if kind == "lists":
        return pd.Series([[float(x), 1.0] for x in t], dtype=object)
    raise AssertionError(kind)


PARQUET_KINDS = ["float64", "float32", "int64", "uint8", "bool", "string", "text", "nullable-int", "datetime",
                 "datetime-tz", "timedelta", "category", "all-null", "with-inf", "lists"]


@settings(max_examples=60, **SETTINGS)
@given(
    names=st.lists(st.sampled_from(TIME_HEADERS + PRESSURE_HEADERS + ["thrust_N", "force (lbf)", "voltage", "timestamp"]),
                   min_size=1, max_size=4, unique=True),
    kinds=st.lists(st.sampled_from(PARQUET_KINDS), min_size=4, max_size=4),
    n=st.integers(0, 60),
    seed=st.integers(0, 2**16),
)
def test_firing_reader_parquet_dtypes(tmp_path, names, kinds, n, seed):
    import pandas as pd

    rng = np.random.default_rng(seed)
    frame = pd.DataFrame({name: _parquet_column(kind, n, rng) for name, kind in zip(names, kinds)})
    path = tmp_path / "dtypes.parquet"
    try:
        frame.to_parquet(path, index=False)
    except Exception:  # pyarrow cannot store this mix; not the reader's business
        return
    try:
        fi = read_firing(path)
    except InputError as exc:
        event(type(exc).__name__)
        assert str(path) in str(exc) and "\n" not in str(exc), f"expected one line naming the file, got {str(exc)!r}"
        return
    event("Firing")
    assert fi.time.size >= 10 and np.all(np.diff(fi.time) > 0), "expected a strictly increasing time of >= 10 samples"
    assert np.all(np.isfinite(fi.time)) and np.all(np.isfinite(fi.pressure)), "expected finite time and pressure"
    assert fi.thrust is None or np.all(np.isfinite(fi.thrust)), "expected finite thrust"
