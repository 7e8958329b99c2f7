"""What kind of file a firing file is (by its first bytes), and the formats beyond plain CSV and Parquet.

- Compressed CSV (``.csv.gz``, ``.csv.bz2``, ``.csv.xz``) is decompressed to a temporary file and
  read by the same CSV reader (:mod:`.tables`), so column and unit detection are the same.
- Excel workbooks (``.xlsx``, ``.xlsm``) are read with pandas and openpyxl, the first sheet by
  default, header in the first row; the same column and unit detection follows.
- A file whose suffix does not match its bytes (gzip bytes in a ``.parquet``, a workbook named
  ``.csv``) is an error that says what the bytes look like: gzip ``1f 8b``, bzip2 ``BZh``,
  xz ``fd 37 7a 58 5a 00``, zip (xlsx) ``PK 03 04``, Parquet ``PAR1``, old Excel (OLE) ``d0 cf 11 e0``.
- A RASP ``.eng`` thrust curve (:mod:`.eng`) is a thrust file: read as ``time (s), thrust (N)`` where
  a thrust file is read (``--thrust-file``), and refused with one line saying what reads it
  (``export``) where a firing with its chamber pressure is needed.
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import re
import tempfile
import zlib
from pathlib import Path

from ..errors import FiringFileError, OptionError, SrbfdpError
from .eng import ENG_SUFFIXES, THRUST_ONLY, read_eng_table
from .tables import NUMBER_PATTERN, CSV_SUFFIXES, PARQUET_SUFFIXES, Columns, read_table, RawTable

__all__ = ["COMPRESSED_SUFFIXES", "EXCEL_SUFFIXES", "read_any_table", "sniff"]

#: compression suffix -> (kind of its bytes, opener)
_COMPRESSED = {".gz": ("gzip", gzip.open), ".bz2": ("bzip2", bz2.open), ".xz": ("xz", lzma.open)}
COMPRESSED_SUFFIXES = tuple(f".csv{s}" for s in _COMPRESSED)
#: Most bytes a compressed firing may decompress to: 10 channels at 100 kHz for a minute are about
#: 1 GiB of CSV; a decompression bomb (a few KiB of zeros that expand to terabytes) stops here.
MAX_DECOMPRESSED_BYTES = 4 << 30
EXCEL_SUFFIXES = (".xlsx", ".xlsm")

_MAGIC = (
    (b"\x1f\x8b", "gzip"),
    (b"BZh", "bzip2"),
    (b"\xfd7zXZ\x00", "xz"),
    (b"PK\x03\x04", "zip"),
    (b"PAR1", "parquet"),
    (b"\xd0\xcf\x11\xe0", "ole"),
)
#: kind -> (what it looks like, the name it should have)
_LOOKS = {
    "gzip": ("a gzip-compressed file (it starts with the bytes 1f 8b)", "a gzip-compressed CSV '<name>.csv.gz'"),
    "bzip2": ("a bzip2-compressed file (it starts with 'BZh')", "a bzip2-compressed CSV '<name>.csv.bz2'"),
    "xz": ("an xz-compressed file (it starts with fd 37 7a 58 5a)", "an xz-compressed CSV '<name>.csv.xz'"),
    "zip": ("a zip archive such as an Excel .xlsx workbook (it starts with 'PK')", "a workbook '<name>.xlsx'"),
    "parquet": ("a Parquet file (it starts with 'PAR1')", "a Parquet file '<name>.parquet'"),
    "ole": ("an old binary Excel .xls workbook or another OLE file (it starts with d0 cf 11 e0)",
            "no firing format: save the sheet as .xlsx or CSV"),
    "text": ("text (a CSV file?)", "a CSV file '<name>.csv'"),
}


def sniff(path: Path) -> str:
    """Kind of a regular file by its first bytes: gzip, bzip2, xz, zip, parquet, ole, text or binary."""
    with open(path, "rb") as fh:
        head = fh.read(4096)
    for magic, kind in _MAGIC:
        if head.startswith(magic):
            return kind
    if head[:2] in (b"\xff\xfe", b"\xfe\xff") or b"\x00" not in head:
        return "text"
    return "binary"


def _mismatch(src: str, named: str, kind: str) -> FiringFileError:
    looks, hint = _LOOKS[kind]
    return FiringFileError(
        f"the file is named {named} but its bytes look like {looks}; rename it ({hint}) or re-export it",
        source=src,
    )


def _suffix(path: Path) -> tuple[str, str]:
    """(last suffix, the one before it), lower case: ``f.csv.gz`` -> ``('.gz', '.csv')``."""
    s = [x.lower() for x in path.suffixes]
    return (s[-1] if s else ""), (s[-2] if len(s) > 1 else "")


def _read_any_table(path, what: str = "firing file", *, sheet=None, columns=None) -> tuple[RawTable, list[str]]:
    """The table of a firing file of any supported format, and notes on how it was read
    (:func:`read_any_table` then folds a units row into the header).

    Parameters
    ----------
    path : path
        CSV (``.csv``, ``.txt``, ``.dat``, ``.tsv``), compressed CSV (``.csv.gz``, ``.csv.bz2``,
        ``.csv.xz``), Parquet (``.parquet``, ``.pq``) or an Excel workbook (``.xlsx``, ``.xlsm``);
        a RASP ``.eng`` thrust curve when ``what`` is "thrust file" (else an error saying a .eng
        holds no pressure); other suffixes are read by what their bytes look like.
    sheet : str or int, optional
        Workbook sheet by name or 0-based index; default the first.
    columns : callable, optional
        Column projection for CSV and Parquet (see :func:`.tables.read_table`): takes the file's
        column names, returns those to read (None: all).

    Raises
    ------
    FiringFileError
        Unreadable, or the suffix does not match the bytes (the message says what they look like).
    OptionError
        ``sheet`` names no sheet of the workbook.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file() or path.stat().st_size == 0:
        return read_table(path, what), []  # missing, a folder, not a regular file, empty: its errors
    kind = sniff(path)
    last, before = _suffix(path)
    if last in ENG_SUFFIXES:  # a thrust curve: read as a thrust file, refused where the pressure is needed
        if what != "thrust file":
            raise FiringFileError(THRUST_ONLY, source=src)
        return read_eng_table(path)
    if last in _COMPRESSED:
        expected = _COMPRESSED[last][0]
        if kind == "binary":
            raise FiringFileError(
                f"the file is named '{last}' but it is not {expected}-compressed (its first bytes match no "
                "known format); it may be corrupt",
                source=src,
            )
        if kind != expected:
            raise _mismatch(src, f"'{last}'", kind)
        return _read_compressed(path, src, what, expected, before, columns)
    if last in EXCEL_SUFFIXES:
        if kind != "zip":
            if kind == "binary":
                raise FiringFileError("not a readable .xlsx workbook (it is not a zip archive); it may be "
                                      "truncated or not a workbook at all", source=src)
            raise _mismatch(src, f"'{last}'", kind)
        return _read_excel(path, src, sheet)
    if last in PARQUET_SUFFIXES:
        if kind not in ("parquet", "binary"):
            raise _mismatch(src, f"'{last}'", kind)
        return read_table(path, what, columns=columns), []
    if last in CSV_SUFFIXES:
        if kind not in ("text", "binary"):
            raise _mismatch(src, f"'{last}'", kind)
        return read_table(path, what, columns=columns), []
    # another suffix (or none): go by the bytes
    if kind in ("gzip", "bzip2", "xz"):
        return _read_compressed(path, src, what, kind, "", columns)
    if kind == "zip":
        return _read_excel(path, src, sheet)
    if kind == "ole":
        raise _mismatch(src, f"'{last or '(no suffix)'}'", kind)
    return read_table(path, what, columns=columns), []


def _read_compressed(path: Path, src: str, what: str, kind: str, inner: str,
                     columns=None) -> tuple[RawTable, list[str]]:
    opener = {v[0]: v[1] for v in _COMPRESSED.values()}[kind]
    inner_suffix = inner if inner in CSV_SUFFIXES | PARQUET_SUFFIXES else ".csv"
    with tempfile.TemporaryDirectory(prefix="srbfdp-") as tmp:
        out = Path(tmp) / f"firing{inner_suffix}"
        try:
            with opener(path, "rb") as fin, open(out, "wb") as fout:
                total = 0
                while block := fin.read(1 << 20):
                    total += len(block)
                    if total > MAX_DECOMPRESSED_BYTES:
                        raise FiringFileError(
                            f"the {kind}-compressed file expands past {MAX_DECOMPRESSED_BYTES >> 30} GiB, more than "
                            "any firing; is it a firing file?",
                            source=src,
                        )
                    fout.write(block)
        except (OSError, EOFError, lzma.LZMAError, zlib.error, ValueError) as exc:
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise FiringFileError(f"not a readable {kind} file ({msg}); it may be truncated", source=src) from None
        try:
            table = read_table(out, what, columns=columns)
        except SrbfdpError as exc:
            raise type(exc)(exc.message.replace(str(out), src), source=src, field=exc.field) from None
    table.source = src
    return table, [f"read as {kind}-compressed {inner_suffix.lstrip('.').upper()}"]


def _read_excel(path: Path, src: str, sheet) -> tuple[RawTable, list[str]]:
    import pandas as pd

    try:
        import openpyxl  # noqa: F401
    except ImportError:  # pragma: no cover - a dependency of the package
        raise FiringFileError("reading a workbook needs openpyxl (pip install openpyxl)", source=src) from None
    try:
        book = pd.ExcelFile(path, engine="openpyxl")
        names = list(book.sheet_names)
    except Exception as exc:  # openpyxl raises zipfile.BadZipFile, KeyError, InvalidFileException ...
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FiringFileError(f"not a readable .xlsx workbook ({msg}); it may be truncated or not a workbook",
                              source=src) from None
    if not names:
        raise FiringFileError("the workbook has no sheets", source=src)
    if sheet is None:
        pick = names[0]
    elif isinstance(sheet, int) or (isinstance(sheet, str) and re.fullmatch(r"\d+", sheet.strip())
                                    and sheet.strip() not in names):
        i = int(sheet)
        if not 0 <= i < len(names):
            raise OptionError(f"the workbook has {len(names)} sheet(s) {names}; sheet index {i} is not one of "
                              f"0..{len(names) - 1}", source=src, field="--sheet")
        pick = names[i]
    elif str(sheet) in names:
        pick = str(sheet)
    else:
        raise OptionError(f"no sheet named {sheet!r}; the sheets are {names}", source=src, field="--sheet")
    try:
        frame = pd.read_excel(book, sheet_name=pick)
    except Exception as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FiringFileError(f"cannot read sheet {pick!r} of the workbook ({msg})", source=src) from None
    # empty columns and trailing empty rows are the sheet's formatting, not data
    frame = frame.dropna(axis=1, how="all")
    filled = frame.notna().any(axis=1).to_numpy()
    frame = frame.iloc[: (int(filled.nonzero()[0][-1]) + 1 if filled.any() else 0)].reset_index(drop=True)
    frame.columns = [str(c).strip() for c in frame.columns]
    where = f"sheet {pick!r}"
    cols = list(frame.columns)
    if not cols:
        raise FiringFileError(f"{where} of the workbook is empty; expected a header row and data rows", source=src)
    if all(NUMBER_PATTERN.match(re.sub(r"\.\d+$", "", c)) for c in cols):
        raise FiringFileError(
            f"the first row of {where} holds numbers ({', '.join(cols[:3])}), not column names; add a header "
            "row such as 'time_s, pressure_Pa, thrust_N'",
            source=src,
        )
    if len(frame) == 0:
        raise FiringFileError(f"{where} has only a header ({cols}) and no data rows", source=src)
    note = f"read {where} of the workbook"
    if len(names) > 1:
        note += f" ({'the first ' if sheet is None else ''}of {len(names)}: {names}; the others are not read)"
    return RawTable(frame, src, first_line=None), [note]


def read_any_table(path, what: str = "firing file", *, sheet=None, columns=None) -> tuple[RawTable, list[str]]:
    """The table of a firing file of any supported format (:func:`_read_any_table`, same
    parameters and errors), with a units row under the header (``Time, PT, LC`` then
    ``s, psig, lbf``: :func:`.columns.units_row`) folded into the header names (``PT (psig)``)
    and dropped from the data; a header that names its own unit keeps it."""
    table, notes = _read_any_table(path, what, sheet=sheet, columns=columns)
    if table.rows < 2 or isinstance(table.data, Columns):  # numbers only: no units row (no pandas)
        return table, notes
    frame = table.frame
    from .columns import split_header, units_row

    names = [str(c) for c in frame.columns]
    units = units_row(names, list(frame.iloc[0]))
    if units is None:
        return table, notes
    import pandas as pd

    rename = {n: f"{n} ({u})" for n, u in zip(names, units) if u is not None and split_header(n)[1] is None}
    body = frame.iloc[1:].reset_index(drop=True).rename(columns=rename)
    for c in body.columns:
        if body[c].dtype == object:
            try:
                body[c] = pd.to_numeric(body[c])
            except (ValueError, TypeError):  # text cells: the reader names the row later
                pass
    first = None if table.first_line is None else table.first_line + 1
    in_file = getattr(table, "names_in_file", None)
    extra = {} if in_file is None else {"names_in_file": [rename.get(n, n) for n in in_file]}
    shown = ", ".join(f"{n!r} in {u}" for n, u in zip(names, units) if u is not None)
    return (RawTable(body, table.source, first_line=first, **extra),
            notes + [f"units row under the header: {shown}"])
