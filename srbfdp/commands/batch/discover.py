"""Discovery for ``srbfdp batch``: the firings under a folder, their designs and report folder names.

:func:`discover` walks a folder for firings (``.csv``, ``.csv.gz``/``.bz2``/``.xz``, ``.parquet``,
``.xlsx``; each sheet of a workbook with several sheets is a firing, ``book.xlsx::SHEET``, report
``<stem>__<sheet>``), pairs each with its
beside-design (:func:`srbfdp.commands.common.beside_design`) and gives each a report folder name that
cannot collide (:func:`report_names`); report folders, truth files and designs are not taken
for firings.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ...errors import DesignError, OptionError

__all__ = ["FIRING_SUFFIXES", "SHEET_SEP", "Task", "discover", "report_names", "split_sheet"]

#: suffixes of firing files, longest first (``.csv.gz`` before ``.csv``)
FIRING_SUFFIXES = (".csv.gz", ".csv.bz2", ".csv.xz", ".csv", ".parquet", ".xlsx")
#: stems of the files a report folder holds; never firings
NOT_FIRING_STEMS = frozenset({"batch_summary", "hole_area", "thrust", "prognosis", "track", "summary"})
#: folders that are report folders by name
REPORT_DIR_NAMES = frozenset({"reports"})
#: a folder holding one of these is a report folder (its whole subtree is skipped)
REPORT_MARKERS = ("summary.json", "batch_summary.json")


# ---- discovery -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Task:
    """One firing found by :func:`discover`.

    ``rel`` is its path relative to the batch folder (POSIX), ``name`` its report folder name
    under ``--out``; ``design`` is None when no design sits beside it, and ``design_error``
    then says why (the row becomes an error, not a guess).
    """

    path: Path
    rel: str
    name: str
    design: Path | None
    design_error: str | None = None


def firing_suffix(name: str) -> str:
    """The firing suffix ``name`` ends with (``.csv.gz``, ``.csv``, ...; case-insensitive), or ''."""
    low = name.lower()
    return next((s for s in FIRING_SUFFIXES if low.endswith(s) and len(low) > len(s)), "")


def _is_firing_name(name: str) -> bool:
    low = name.lower()
    if name.startswith("."):
        return False
    suffix = firing_suffix(low)
    if not suffix:
        return False
    stem = low[: -len(suffix)]
    if stem.endswith(".truth") or stem in NOT_FIRING_STEMS:
        return False
    return True


def _same(a: Path, b: Path | None) -> bool:
    if b is None:
        return False
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def discover(root: str | Path, out: str | Path | None = None, motor: str | Path | None = None) -> list[Task]:
    """Every firing under ``root`` (recursively), paired with its beside-design, sorted by path.

    Skipped: hidden files and folders, ``*.truth.csv``/``.parquet``, files named like report
    tables (``batch_summary.*``, ``hole_area.*``, ``thrust.*``, ``prognosis.*``, ``track.*``),
    designs (anything not a firing suffix, :data:`FIRING_SUFFIXES`), and everything inside a report folder: the
    ``out`` folder, a folder named ``reports``, or a folder (below ``root``) that holds
    ``summary.json`` or ``batch_summary.json``.

    Parameters
    ----------
    root : path
        The batch folder.
    out : path, optional
        The batch's output folder; when it lies inside ``root`` it is not searched.
    motor : path, optional
        The design of every firing that has none beside it (``--motor``); a design beside a
        firing still wins, so a mixed campaign keeps each motor's own.

    Raises
    ------
    OptionError
        ``root`` is not a folder.
    """
    root = Path(root)
    if not root.is_dir():
        what = "does not exist" if not root.exists() else "is not a folder"
        raise OptionError(f"{what}; give the folder that holds the firings", source=str(root), field="DIR")
    out_p = Path(out) if out is not None else None
    out_exists = out_p is not None and out_p.is_dir()
    found: list[tuple[Path, str]] = []
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        if here != root and (
            (out_exists and _same(here, out_p)) or any(m in filenames for m in REPORT_MARKERS)
        ):
            dirnames[:] = []
            continue
        dirnames[:] = sorted(
            d for d in dirnames if not d.startswith(".") and d.lower() not in REPORT_DIR_NAMES
        )
        for fn in sorted(filenames):
            if _is_firing_name(fn) and (here / fn).is_file():
                p = here / fn
                found.append((p, p.relative_to(root).as_posix()))
    found.sort(key=lambda t: t[1])
    found = _split_workbooks(found)
    names = report_names([_name_rel(rel) for _, rel in found])
    from ..common import beside_design

    tasks = []
    for (p, rel), name in zip(found, names):
        book, _ = split_sheet(p)
        if book != p:  # a sheet of a workbook: the workbook's design
            p_design = book
        else:
            p_design = p
        # f.csv.gz pairs with f.yaml as f.csv does (beside_design strips only the last suffix)
        suffix = firing_suffix(p_design.name)
        lookup = p_design.with_name(p_design.name[: -len(suffix)] + ".csv") if "." in suffix[1:] else p_design
        try:
            design, err = beside_design(lookup), None
        except DesignError as exc:
            if motor is not None:
                tasks.append(Task(path=p, rel=rel, name=name, design=Path(motor)))
                continue
            design, err = None, DesignError(exc.message.replace(lookup.name, p_design.name) if lookup != p_design else exc.message,
                                            source=str(p), field=exc.field).one_line()
        tasks.append(Task(path=p, rel=rel, name=name, design=design, design_error=err))
    return tasks


#: between a workbook's path and a sheet's name in a batch task's path: ``book.xlsx::FIRE1``
SHEET_SEP = "::"


def split_sheet(path: str | Path) -> tuple[Path, str | None]:
    """``book.xlsx::FIRE1`` -> (``book.xlsx``, ``FIRE1``); any other path -> (path, None)."""
    text = str(path)
    low = text.lower()
    for suffix in (".xlsx", ".xlsm"):
        i = low.rfind(suffix + SHEET_SEP)
        if i > 0:
            book = Path(text[: i + len(suffix)])
            if book.is_file():
                return book, text[i + len(suffix) + len(SHEET_SEP):]
    return Path(text), None


def _sheet_names(path: Path) -> list[str]:
    """Sheet names of a workbook (read-only open), [] when it does not open (its analysis says why)."""
    try:
        import openpyxl

        book = openpyxl.load_workbook(path, read_only=True)
        try:
            return list(book.sheetnames)
        finally:
            book.close()
    except Exception:  # noqa: BLE001 - not a readable workbook: one task, whose error names the file
        return []


def _split_workbooks(found: list[tuple[Path, str]]) -> list[tuple[Path, str]]:
    """Every sheet of a workbook with more than one sheet is a firing of its own:
    (``book.xlsx::SHEET``, ``rel::SHEET``)."""
    out: list[tuple[Path, str]] = []
    for p, rel in found:
        names = _sheet_names(p) if p.name.lower().endswith(".xlsx") else []
        if len(names) > 1:
            out += [(Path(f"{p}{SHEET_SEP}{n}"), f"{rel}{SHEET_SEP}{n}") for n in names]
        else:
            out.append((p, rel))
    return out


def _name_rel(rel: str) -> str:
    """The relative path a report name is made from: ``a/book.xlsx::FIRE 1`` -> ``a/book__FIRE_1.xlsx``."""
    if SHEET_SEP not in rel:
        return rel
    book, sheet = rel.rsplit(SHEET_SEP, 1)
    suffix = firing_suffix(book)
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in sheet).strip(".") or "sheet"
    return f"{book[: len(book) - len(suffix)]}__{safe}{suffix}"


def report_names(rels: Iterable[str]) -> list[str]:
    """Report folder names for firings given by their relative POSIX paths; never two alike.

    ``a/b/firing.csv`` -> ``a__b__firing``. Where two names would be equal (compared without
    case, for case-insensitive file systems), the members of that group get the file suffix
    (``a__b__firing_csv``, ``a__b__firing_parquet``), and where that is not enough, a short hash
    of the relative path (``a__b__firing-1f2e3d4c``).
    """
    rels = list(rels)

    def split(name: str) -> tuple[str, str]:
        suffix = firing_suffix(name) or os.path.splitext(name)[1]
        return name[: len(name) - len(suffix)], suffix

    def base(rel: str) -> str:
        parts = rel.split("/")
        stem, _ = split(parts[-1])
        return "__".join([*parts[:-1], stem])

    def with_suffix(rel: str) -> str:
        return base(rel) + "_" + split(rel.split("/")[-1])[1].lstrip(".").lower().replace(".", "_")

    def with_hash(rel: str) -> str:
        return base(rel) + "-" + hashlib.sha1(rel.encode()).hexdigest()[:8]

    names = [base(r) for r in rels]
    for fix in (with_suffix, with_hash):
        groups: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            groups.setdefault(n.casefold(), []).append(i)
        clash = [i for g in groups.values() if len(g) > 1 for i in g]
        if not clash:
            break
        for i in clash:
            names[i] = fix(rels[i])
    assert len({n.casefold() for n in names}) == len(names), "report names must be unique"
    return names
