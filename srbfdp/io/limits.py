"""Every limit on the size of an input, in one place (docs/bad_inputs.md, 'Limits').

A limit keeps the work on any input bounded: a file, a YAML document, a header line, a count
in a design or an option that drives an allocation or a loop. Each is far above what a real
input needs (the reason is beside it); an input beyond one is a one-line
:class:`srbfdp.errors.InputError` (exit 2) that names the file or the field and the limit.
"""

from __future__ import annotations

import math
import os
import stat as _stat
from pathlib import Path

from ..errors import MAX_REPR_CHARS  # noqa: F401  (listed with the limits below: error messages)

MiB = 1 << 20
GiB = 1 << 30

# ---- files ------------------------------------------------------------------------------------
#: Largest design file (.yaml, .ric): real ones are 1-5 KiB, a calibrated one with a baseline
#: about 20 KiB; the pure-Python YAML reader takes about 0.3 s per MiB, and any design under the
#: limits must validate within a second. [bytes]
MAX_DESIGN_BYTES = 1 * MiB
#: Largest ``--options`` file: the built-in one has ten lines. [bytes]
MAX_OPTIONS_BYTES = 1 * MiB

# ---- YAML documents (designs, .ric, --options) ------------------------------------------------
#: Nodes of a YAML document with every alias expanded (a "billion laughs" alias bomb expands to
#: 10^9): a design holds about 100, a 2 000-point burn-area table 4 000; 20 000 read in 0.4 s.
MAX_YAML_NODES = 20_000
#: Aliases (``*name``) in a YAML document: designs and openMotor files use none.
MAX_YAML_ALIASES = 1_000
#: Nesting depth of a YAML document, aliases expanded: the design schema is 5 deep; deeper
#: documents would overflow the recursion of the reader and the checks.
MAX_YAML_DEPTH = 64
#: Digits of an integer in YAML: anything past 10^15 is outside every physical range already,
#: and Python refuses to convert integers of more than 4 300 digits.
MAX_YAML_INT_DIGITS = 100
#: Longest text value where a number (with a unit) belongs: ``"0.00012 m3/(s Pa^0.35)"`` is 22.
MAX_QUANTITY_CHARS = 100

# ---- firing files ---------------------------------------------------------------------------------
#: Columns in the header line of a CSV (or a Parquet file): a firing has 2-20 channels; 200 000
#: names made the reader take over 300 s.
MAX_COLUMNS = 1_000
#: Bytes of the file read to find the header line (comment lines included). [bytes]
MAX_HEADER_BYTES = 1 * MiB

# ---- counts in a design -------------------------------------------------------------------------
#: BATES (and finocyl) segments: a multiplier of the area, real motors have 1-10.
MAX_SEGMENTS = 1_000
#: Fins of a finocyl (one regression-map pass each): real grains have 3-12.
MAX_FINS = 100
#: Points of an openMotor star grain (one regression-map pass each).
MAX_STAR_POINTS = 100
#: Grains of an openMotor motor (one regression map each).
MAX_GRAINS = 100
#: Pixels of a regression map over the grain diameter (map_dim x map_dim floats): openMotor uses 750.
MIN_MAP_DIM = 50
MAX_MAP_DIM = 4_000

# ---- predict ------------------------------------------------------------------------------------
#: Posterior samples carried forward (``predict --samples``): the default 1 000 gives the
#: p05/p95 quantiles to about 1 %.
MAX_SAMPLES = 100_000
#: Longest forecast (``--horizon``, or ``--to`` past the cut-off): a motor burns for seconds to
#: minutes. [s]
MAX_HORIZON_S = 3600.0
#: Cut-offs of ``predict --replay STEP`` (a full prediction each): (data span) / STEP at most.
MAX_CUTOFFS = 1_000
#: Memory the forecast may ask for: samples x forecast points x 8 bytes x FORECAST_ARRAYS. [bytes]
PREDICT_MEMORY_BUDGET = 2 * GiB
#: (time x sample) float64 arrays the forecast keeps at its peak: hole area, pressure, throat
#: area, thrust and two temporaries of the thrust.
FORECAST_ARRAYS = 6

# ---- error messages -------------------------------------------------------------------------------
# MAX_REPR_CHARS (imported above): characters of an offending value that an error message shows;
# defined beside srbfdp.errors.short_repr, at the bottom layer, which may import nothing above it.


def describe_bytes(n: float) -> str:
    """``4 MiB``, ``2 GiB``, ``512 KiB``: a size for a message."""
    for unit, size in (("GiB", GiB), ("MiB", MiB), ("KiB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


_KINDS = (
    (_stat.S_ISCHR, "a character device"),
    (_stat.S_ISBLK, "a block device"),
    (_stat.S_ISFIFO, "a FIFO (named pipe)"),
    (_stat.S_ISSOCK, "a socket"),
)


def check_regular_file(path, error, *, what: str = "file") -> os.stat_result:
    """The ``stat`` of ``path`` (symlinks followed), or ``error(message, source=path)`` when it is
    missing, a folder or not a regular file (a device such as /dev/zero, a FIFO, a socket), which
    would read forever or block. Checked without opening the file."""
    path = Path(path)
    src = str(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} not found; check the path", source=src) from None
    except OSError as exc:
        raise error(f"cannot read the {what}: {exc.strerror or exc}", source=src) from None
    if _stat.S_ISDIR(st.st_mode):
        raise error(f"{what} is a folder, not a file", source=src)
    if not _stat.S_ISREG(st.st_mode):
        kind = next((name for test, name in _KINDS if test(st.st_mode)), "a special file")
        target = ""
        if path.is_symlink():
            try:
                target = f" (a link to {os.path.realpath(path)})"
            except OSError:
                target = " (a link)"
        raise error(f"{what} is not a regular file: it is {kind}{target}; give a file", source=src)
    return st


def read_bounded_bytes(path, error, *, limit: int, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, else ``error(message, source=path)``."""
    st = check_regular_file(path, error, what=what)
    src = str(path)
    if st.st_size > limit:
        raise error(f"the {what} is {st.st_size:,} bytes, larger than the limit of {describe_bytes(limit)}",
                    source=src)
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read the {what}: {exc.strerror or exc}", source=src) from None
    if len(data) > limit:  # it grew since the stat
        raise error(f"the {what} is larger than the limit of {describe_bytes(limit)}", source=src)
    return data


def check_count(value, *, field: str, lo: int, hi: int, error, source: str | None = None) -> int:
    """``value`` as an int in [lo, hi] (an integral float such as ``1e3`` is accepted), else
    ``error(message, source=..., field=...)``."""
    from ..errors import short_repr

    if isinstance(value, bool) or not isinstance(value, (int, float)):
        ok = False
        if isinstance(value, str) and len(value) <= MAX_QUANTITY_CHARS:
            try:
                value = float(value)
                ok = True
            except ValueError:
                pass
        if not ok:
            raise error(f"expected a whole number, got {short_repr(value)}", source=source, field=field)
    if isinstance(value, float):
        if not math.isfinite(value) or value != int(value):
            raise error(f"expected a whole number, got {short_repr(value)}", source=source, field=field)
    if not lo <= value <= hi:
        raise error(f"must be a whole number from {lo} to {hi}, got {short_repr(value)}", source=source, field=field)
    return int(value)


def check_forecast_budget(samples: int, span_s: float, step_s: float, *, field: str, error) -> None:
    """Refuse a forecast of ``samples`` over ``span_s`` seconds in steps of ``step_s`` whose arrays
    would need more than :data:`PREDICT_MEMORY_BUDGET`."""
    points = math.ceil(span_s / step_s) + 1
    need = float(samples) * points * 8 * FORECAST_ARRAYS
    if need > PREDICT_MEMORY_BUDGET:
        raise error(
            f"{samples} samples over {span_s:g} s ({points} forecast points of {step_s:g} s) need about "
            f"{describe_bytes(need)}, more than the budget of {describe_bytes(PREDICT_MEMORY_BUDGET)}; "
            "use fewer samples or a shorter horizon",
            field=field,
        )
