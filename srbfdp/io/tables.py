"""A firing file (CSV or Parquet) to a table, and a column of it to float64 in SI.

The CSV dialect (separator, decimal comma, comment lines, encoding) is sniffed from the head of
the file; a file that is not a table of numbers under a header line is a
:class:`~srbfdp.errors.FiringFileError`. :class:`RawTable` keeps the table with the file line of
its first data row, so that every later error can name the line.

The common case (a Parquet file, or a plain CSV read by pyarrow, whose columns read are numbers)
is held as :class:`Columns`, numpy arrays by name, and reaches the firing without pandas (its
import is a tenth of a run); the rest (text cells, dates, Excel, semicolons) is a pandas frame,
whose conversions give the row-naming errors.
"""

from __future__ import annotations

import csv
import io
import re
import warnings
from typing import TYPE_CHECKING
from dataclasses import dataclass
from pathlib import Path

import numpy as np

if TYPE_CHECKING:  # pandas is imported where a frame is built (start-up time)
    import pandas as pd

from ..errors import FiringFileError
from .limits import MAX_COLUMNS, MAX_HEADER_BYTES, check_regular_file, describe_bytes
from ..units import conversion
from ..units import ROLE_DIMENSION

CSV_SUFFIXES = {".csv", ".txt", ".dat", ".tsv"}
PARQUET_SUFFIXES = {".parquet", ".pq"}

NUMBER_PATTERN = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


class Columns:
    """Numeric columns by name, each a 1-D numpy array of one length: a table without pandas.

    Indexing by name gives the array itself (no copy); ``columns`` lists the names like a frame's.
    """

    __slots__ = ("_data", "nrows")

    def __init__(self, data: dict[str, np.ndarray], nrows: int | None = None):
        self._data = dict(data)
        lengths = {a.shape[0] for a in self._data.values()}
        if len(lengths) > 1:
            raise ValueError(f"columns of different lengths {sorted(lengths)}")
        self.nrows = int(nrows if nrows is not None else (lengths.pop() if lengths else 0))

    @property
    def columns(self) -> list[str]:
        return list(self._data)

    def __getitem__(self, name: str) -> np.ndarray:
        return self._data[name]

    def __contains__(self, name) -> bool:
        return name in self._data

    def __len__(self) -> int:  # rows, as len() of a frame
        return self.nrows

    def drop(self, name: str) -> None:
        """Forget a column (the caller took its array over): its memory goes with the last reference."""
        self._data.pop(name, None)

    def items(self):
        return self._data.items()

    def __iter__(self):
        return iter(self._data)

    def to_pandas(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame(self._data, copy=False)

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

    def __repr__(self) -> str:
        return f"Columns({len(self)} rows: {', '.join(self.columns)})"


@dataclass
class RawTable:
    #: the table: :class:`Columns` (numbers read by pyarrow) or a pandas DataFrame (anything else)
    data: Columns | pd.DataFrame
    source: str
    first_line: int | None  # file line of the first data row (CSV), None for Parquet
    #: every column name of the file (stripped) when ``data`` holds only the columns picked to be
    #: read (column projection); None: ``data`` holds them all
    names_in_file: list[str] | None = None

    @property
    def frame(self) -> pd.DataFrame:
        """The table as a pandas DataFrame (imports pandas; the reader itself uses ``data``)."""
        return self.data.to_pandas() if isinstance(self.data, Columns) else self.data

    @property
    def rows(self) -> int:
        return len(self.data)

    @property
    def read_names(self) -> list[str]:
        """The names of the columns read."""
        return [str(c) for c in self.data.columns]

    @property
    def names(self) -> list[str]:
        """The column names of the file, read or not."""
        return list(self.names_in_file) if self.names_in_file is not None else self.read_names

    def where(self, row: int) -> str:
        """Human-readable location of 0-based data row ``row``."""
        if self.first_line is None:
            return f"row {row + 1}"
        return f"data row {row + 1} (line {self.first_line + row} of the file)"


def _kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in PARQUET_SUFFIXES:
        return "parquet"
    if suffix in CSV_SUFFIXES:
        return "csv"
    with open(path, "rb") as fh:
        return "parquet" if fh.read(4) == b"PAR1" else "csv"


def _sniff_csv(path: Path, src: str) -> dict:
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    if not head.strip():
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src)
    if head[:2] in (b"\xff\xfe", b"\xfe\xff"):
        encoding = "utf-16"
        text = head.decode("utf-16", errors="replace")
    else:
        if b"\x00" in head:
            raise FiringFileError(
                "the file holds binary data, not CSV text (is it a Parquet file with a wrong "
                "suffix, or corrupt?)",
                source=src,
            )
        encoding = "utf-8-sig"
        try:
            text = head.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            if exc.start < len(head) - 4:
                encoding = "latin-1"
            text = head.decode(encoding, errors="replace")
    lines = text.splitlines()
    skip = 0
    while skip < len(lines) and (not lines[skip].strip() or lines[skip].lstrip().startswith("#")):
        skip += 1
    if skip >= len(lines):
        raise FiringFileError(
            "the file holds only comments or blank lines; expected a header line and data rows",
            source=src,
        )
    header = lines[skip]
    sample = [ln for ln in lines[skip + 1 : skip + 50] if ln.strip()]
    counts = {sep: header.count(sep) for sep in ("\t", ";", ",")}
    sep = max(counts, key=lambda s: counts[s])
    if counts[sep] == 0:
        width = len(header.split())
        whitespace = width > 1 and sample and all(len(ln.split()) == width for ln in sample[:20])
        sep = r"\s+" if whitespace else ","
    decimal = "."
    if sep != "," and any(re.search(r"\d,\d", ln) for ln in sample):
        decimal = ","
    _check_header_width(path, src, skip, sep, encoding)
    return {"sep": sep, "decimal": decimal, "skiprows": skip, "encoding": encoding}


def _check_header_width(path: Path, src: str, skip: int, sep: str, encoding: str) -> None:
    """Refuse a header line of more than MAX_COLUMNS names (or longer than MAX_HEADER_BYTES) before
    the table is parsed: only the head of the file is read."""
    with open(path, "rb") as fh:
        head = fh.read(MAX_HEADER_BYTES + 1)
    full = len(head) > MAX_HEADER_BYTES
    lines = head[:MAX_HEADER_BYTES].decode(encoding, errors="replace").splitlines(keepends=True)
    if skip >= len(lines):
        return
    line = lines[skip]
    cut = full and skip == len(lines) - 1 and not line.endswith(("\n", "\r"))
    if cut and (line.count(sep) if sep != r"\s+" else len(line.split())) < MAX_COLUMNS:
        raise FiringFileError(
            f"the header line runs past the first {describe_bytes(MAX_HEADER_BYTES)} of the file; "
            f"a firing file has a header of at most {MAX_COLUMNS} column names",
            source=src,
        )
    if sep == r"\s+":
        width = len(line.split())
    else:
        try:  # quoted names may hold the separator
            width = len(next(csv.reader(io.StringIO(line.rstrip("\r\n")), delimiter=sep), []))
        except csv.Error:  # a field past csv's size limit, a NUL
            width = line.count(sep) + 1
    if width > MAX_COLUMNS:
        raise FiringFileError(
            f"the header line has {'at least ' if cut else ''}{width} column names, more than the limit of {MAX_COLUMNS}; "
            "is it a firing file (time, pressure, thrust columns)?",
            source=src,
        )


def _pick(names: list[str], columns) -> list[str] | None:
    """The names ``columns(names)`` picks to read, in file order; None: read them all."""
    if columns is None or len(set(names)) != len(names):
        return None
    want = columns(list(names))
    if want is None:
        return None
    want = set(want)
    picked = [n for n in names if n in want]
    return picked if len(picked) < len(names) else None


def _header_names(path: Path, opts: dict) -> list[str] | None:
    """The header line's names (unstripped) by the csv module, or None when it does not parse."""
    try:
        with open(path, encoding=opts["encoding"], errors="replace", newline="") as fh:
            for _ in range(opts["skiprows"]):
                fh.readline()
            line = fh.readline(MAX_HEADER_BYTES)
        return next(csv.reader(io.StringIO(line.rstrip("\r\n")), delimiter=opts["sep"]), None)
    except (OSError, csv.Error, UnicodeError):
        return None


def _read_csv_arrow(path: Path, src: str, opts: dict, columns) -> RawTable | None:
    """The table by pyarrow's multi-threaded CSV reader, only the picked columns parsed; None when
    the file is anything but a plain table of numbers (another separator or decimal comma, a repeated
    or unparsable header, text, dates or booleans in a column read, rows of the wrong width): the
    pandas reader then reads it and says what is wrong, naming the row and the column."""
    if opts["sep"] not in (",", "\t", ";") or opts["decimal"] != "." or opts["encoding"] != "utf-8-sig":
        return None
    raw = _header_names(path, opts)
    if not raw:
        return None
    names = [n.strip() for n in raw]
    if len(set(names)) != len(names) or len(set(raw)) != len(raw):
        return None
    picked = _pick(names, columns)
    read = raw if picked is None else [raw[names.index(n)] for n in picked]
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv

        # float64 throughout: a column of integers for its first block and decimals later (a load
        # cell writing "0" before ignition) is one type; text or dates fail here, and pandas reads
        table = pacsv.read_csv(
            path,
            read_options=pacsv.ReadOptions(skip_rows=opts["skiprows"], use_threads=True),
            parse_options=pacsv.ParseOptions(delimiter=opts["sep"]),
            convert_options=pacsv.ConvertOptions(
                include_columns=None if picked is None else read,
                column_types={n: pa.float64() for n in read},
                strings_can_be_null=True,
            ),
        )
        if [c.strip() for c in table.column_names] != (picked or names):
            return None
        for field in table.schema:
            if not (pa.types.is_floating(field.type) or pa.types.is_integer(field.type)
                    or pa.types.is_null(field.type)):
                return None
        data = _arrow_columns(table)
    except Exception:  # ArrowInvalid for ragged rows, bad UTF-8, ...: the pandas path says why
        return None
    return RawTable(data, src, first_line=opts["skiprows"] + 2, names_in_file=None if picked is None else names)


def _arrow_columns(table) -> Columns:
    """A pyarrow table of numbers as :class:`Columns`, one column at a time: each is copied out of
    its chunks and its buffers dropped before the next (a whole ``to_numpy`` of the table holds it
    twice). Nulls read as NaN, as ``to_pandas`` reads them; a column of nulls only is all NaN."""
    import pyarrow as pa

    n = table.num_rows
    out = {}
    for name in list(table.column_names):
        col = table.column(name)
        if pa.types.is_null(col.type):
            arr = np.full(n, np.nan)
        else:
            arr = np.empty(n, dtype=np.float64 if col.null_count else col.type.to_pandas_dtype())
            at = 0
            for chunk in col.chunks:
                _fill(arr[at:at + len(chunk)], chunk)
                at += len(chunk)
        out[str(name).strip()] = arr
        del col
        table = table.drop_columns([name])  # this column's buffers go now, not at the end
    pa.default_memory_pool().release_unused()
    return Columns(out, n)


def _read_csv(path: Path, src: str, columns=None) -> RawTable:
    opts = _sniff_csv(path, src)
    fast = _read_csv_arrow(path, src, opts, columns)
    if fast is not None:
        return fast
    import pandas as pd

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pd.errors.DtypeWarning)  # mixed columns are checked below
            frame = pd.read_csv(
                path,
                sep=opts["sep"],
                decimal=opts["decimal"],
                skiprows=opts["skiprows"],
                encoding=opts["encoding"],
                encoding_errors="replace",
                engine="c",
                skipinitialspace=True,
            )
    except pd.errors.EmptyDataError:
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src) from None
    except (pd.errors.ParserError, ValueError, UnicodeError, OverflowError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FiringFileError(
            f"cannot read the file as CSV ({msg}); check that every row has the same number "
            f"of fields and that the file is not truncated or binary",
            source=src,
        ) from None
    frame.columns = [str(c).strip() for c in frame.columns]
    return RawTable(frame, src, first_line=opts["skiprows"] + 2)


def _parquet_width(path: Path) -> int | None:
    """Columns of a Parquet file from its footer, or None when the footer does not read."""
    try:
        import pyarrow.parquet as pq

        return len(pq.read_schema(path).names)
    except Exception:  # not readable: pd.read_parquet says why below
        return None


def _parquet_projected(path: Path, src: str, columns) -> RawTable | None:
    """Only the picked columns of a Parquet file, by pyarrow (the others are never decoded); None
    when no projection is asked, the footer does not read, names repeat or a column holds text
    (pandas then reads the whole file and says what is wrong)."""
    if columns is None:
        return None
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        # one file by ParquetFile, not pq.read_table: that goes through pyarrow.dataset (an import
        # and a scanner set-up of about a second on a first call) and returns the columns in
        # batches, which to_pandas then copies into one array; this reads each column whole
        pf = pq.ParquetFile(path)
    except Exception:  # not readable: pd.read_parquet says why
        return None
    with pf:
        try:
            schema = pf.schema_arrow
            meta = schema.pandas_metadata or {}
            index = {c for c in meta.get("index_columns", []) if isinstance(c, str)}
            raw = [n for n in schema.names if n not in index]
            if any(pa.types.is_string(f.type) or pa.types.is_large_string(f.type) for f in schema):
                return None  # text columns (a units row under the header?): the whole table is read
        except Exception:  # not readable: pd.read_parquet says why
            return None
        names = [str(n).strip() for n in raw]
        if len(set(raw)) != len(raw) or len(set(names)) != len(names):
            return None
        picked = _pick(names, columns) or names  # all of them: still by pyarrow directly, no pandas pass
        read = [raw[names.index(n)] for n in picked]
        try:
            if all(pa.types.is_floating(schema.field(c).type) or pa.types.is_integer(schema.field(c).type)
                   for c in read):
                return RawTable(_float_columns(pf, read), src, first_line=None, names_in_file=names)
            # times, booleans, decimals: as pandas converts them
            frame = pf.read(columns=read, use_pandas_metadata=False).to_pandas(split_blocks=True, self_destruct=True)
        except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ... for broken files
            raise _unreadable_parquet(exc, src) from None
    return _parquet_table(frame, src, names)


def _fill(out: np.ndarray, chunk) -> None:
    """Copy a pyarrow array of numbers into ``out``, NaN where null (as ``to_pandas`` reads them),
    from its buffers: pyarrow's own ``to_numpy`` imports pandas."""
    k = len(chunk)
    if k == 0:
        return
    validity, data = chunk.buffers()[:2]
    dtype = np.dtype(chunk.type.to_pandas_dtype())
    out[:] = np.frombuffer(data, dtype=dtype, count=k, offset=chunk.offset * dtype.itemsize)
    if chunk.null_count:
        bits = np.unpackbits(np.frombuffer(validity, np.uint8), count=chunk.offset + k, bitorder="little")
        out[bits[chunk.offset:] == 0] = np.nan


def _float_columns(pf, read: list[str]) -> Columns:
    """Number columns of a Parquet file as numpy arrays filled one row group at a time: the
    columns' own size in memory plus one row group (reading the whole table first holds it twice,
    the decoded row groups and their concatenation). Nulls read as NaN and an integer column with
    nulls as float64, like ``to_pandas``; the names are stripped."""
    import pyarrow as pa

    n = pf.metadata.num_rows
    schema = pf.schema_arrow
    out = {c: np.empty(n, dtype=schema.field(c).type.to_pandas_dtype()) for c in read}
    at = 0
    for i in range(pf.metadata.num_row_groups):
        group = pf.read_row_group(i, columns=read, use_pandas_metadata=False)
        k = group.num_rows
        for c in read:
            col = group.column(c)
            if col.null_count and out[c].dtype.kind in "iu":  # NaN needs floats: as pandas does
                out[c] = out[c].astype(np.float64)
            j = at
            for chunk in col.chunks:
                _fill(out[c][j:j + len(chunk)], chunk)
                j += len(chunk)
            del col
        at += k
        del group
    if at != n:
        raise ValueError(f"the row groups hold {at} rows, the footer says {n}")
    pa.default_memory_pool().release_unused()  # the row groups' buffers back to the system
    return Columns({str(c).strip(): a for c, a in out.items()}, n)


def _read_parquet(path: Path, src: str, columns=None) -> RawTable:
    width = _parquet_width(path)
    if width is not None and width > MAX_COLUMNS:
        raise FiringFileError(f"the file has {width} columns, more than the limit of {MAX_COLUMNS}; "
                              "is it a firing file (time, pressure, thrust columns)?", source=src)
    projected = _parquet_projected(path, src, columns)
    if projected is not None:
        return projected
    import pandas as pd

    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError, ... for broken files
        raise _unreadable_parquet(exc, src) from None
    return _parquet_table(frame, src, None)


def _unreadable_parquet(exc: Exception, src: str) -> FiringFileError:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return FiringFileError(f"not a readable Parquet file ({msg}); it may be truncated or not Parquet at all",
                           source=src)


def _parquet_table(frame, src: str, names) -> RawTable:
    frame = frame.reset_index(drop=True)
    frame.columns = [str(c).strip() for c in frame.columns]
    return RawTable(frame, src, first_line=None, names_in_file=names)


def read_table(path, what: str = "firing file", *, columns=None) -> RawTable:
    """The table of a CSV or Parquet firing file.

    ``columns``, optional, is a callable that takes the file's column names (stripped) and returns
    the names to read, or None for all: the others are never parsed (``RawTable.names`` still lists
    them all). A plain CSV of numbers is read by pyarrow's multi-threaded reader, anything else
    (semicolons with decimal commas, whitespace, text cells) by pandas.
    """
    path = Path(path)
    src = str(path)
    st = check_regular_file(path, FiringFileError, what=what)  # missing, a folder, a device or a FIFO
    if st.st_size == 0:
        raise FiringFileError("the file is empty; expected a header line and data rows", source=src)
    table = _read_parquet(path, src, columns) if _kind(path) == "parquet" else _read_csv(path, src, columns)
    names = table.names
    if names and all(NUMBER_PATTERN.match(re.sub(r"\.\d+$", "", n)) for n in names):
        raise FiringFileError(
            f"the first line holds numbers ({', '.join(names[:3])}), not column names; add a "
            "header line such as 'time_s,pressure_Pa,thrust_N'",
            source=src,
        )
    if table.rows == 0:
        raise FiringFileError(
            f"the file has only a header ({names}) and no data rows", source=src
        )
    return table


def numeric_column(table: RawTable, col: str, *, time: bool = False) -> tuple[np.ndarray, str | None]:
    """Column as float64 (NaN where empty); text cells are an error naming the row.

    A column of :class:`Columns` in float64 comes back as the table's own array (no copy): a
    caller that changes it in place owns it only once it has dropped it from the table."""
    if isinstance(table.data, Columns):
        return np.asarray(table.data[col], dtype=np.float64), None
    import pandas as pd

    s = table.data[col]
    if isinstance(s, pd.DataFrame):  # duplicate header
        s = s.iloc[:, 0]
    if time and pd.api.types.is_datetime64_any_dtype(s):
        secs = (s - s.iloc[0]).dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan)
        return secs, "datetime (seconds from the first sample)"
    if time and pd.api.types.is_timedelta64_dtype(s):
        return s.dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan), "timedelta"
    if pd.api.types.is_bool_dtype(s):
        raise FiringFileError(
            f"holds true/false values, not numbers ({table.where(0)}: {s.iloc[0]!r})",
            source=table.source,
            field=col,
        )
    if pd.api.types.is_numeric_dtype(s):
        return s.to_numpy(dtype=np.float64, na_value=np.nan), None
    if time:
        clock = _clock_seconds(s)
        if clock is not None:
            return clock, "datetime (seconds from the first sample)"
    coerced = pd.to_numeric(s, errors="coerce")
    bad = coerced.isna().to_numpy() & s.notna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FiringFileError(
            f"text {str(s.iloc[i])!r} in a numeric column at {table.where(i)} "
            f"({int(bad.sum())} non-numeric cell(s) in this column); fix or delete them",
            source=table.source,
            field=col,
        )
    return coerced.to_numpy(dtype=np.float64, na_value=np.nan), None


def to_si_values(raw: np.ndarray, unit: str | None, role: str, *, inplace: bool = False) -> np.ndarray:
    """Values of a ``role`` column in ``unit`` to SI: ``x_SI = scale x + offset`` (``unit`` None or
    an SI unit: ``raw`` itself). ``inplace``: ``raw`` is the caller's to overwrite (a float64
    array): no second copy of the column; the same numbers either way."""
    if unit is None:
        return raw
    scale, offset = conversion(unit, ROLE_DIMENSION[role])
    if scale == 1.0 and not offset:  # x * 1.0 is x, bit for bit: no copy of an SI column
        return raw
    if inplace and raw.dtype == np.float64 and raw.flags.writeable:
        np.multiply(raw, scale, out=raw)
        if offset:
            np.add(raw, offset, out=raw)
        return raw
    return raw * scale + offset if offset else raw * scale


#: an ISO date-time or time of day: ``2025-01-18 19:33:06.564``, ``2025-01-18T19:33:06``, ``19:33:06.564``
_CLOCK = re.compile(r"^\s*(\d{4}-\d{2}-\d{2}[ T])?\d{1,2}:\d{2}(:\d{2}([.,]\d+)?)?\s*$")


def _clock_seconds(s: pd.Series) -> np.ndarray | None:
    """Seconds from the first sample of a column of ISO date-times or times of day (vectorised
    ``pandas.to_datetime``); None when the column is not such text. A time of day without a date
    that runs past midnight is counted on into the next day."""
    import pandas as pd

    text = s.dropna().astype(str)
    if text.empty or not text.head(20).str.match(_CLOCK).all():
        return None
    dated = bool(text.head(1).str.match(r"^\s*\d{4}-").all())
    vals = s.astype(str).str.strip().str.replace(",", ".", regex=False)
    if not dated:
        vals = "1970-01-01 " + vals
    stamp = pd.to_datetime(vals.where(s.notna()), errors="coerce", format="ISO8601")
    secs = (stamp - stamp.dropna().iloc[0]).dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan)
    if not dated:  # a clock that wraps at midnight: add a day at each backward jump of over 12 h
        jump = np.diff(secs, prepend=secs[0]) < -43200.0
        secs = secs + 86400.0 * np.cumsum(jump)
    return secs
