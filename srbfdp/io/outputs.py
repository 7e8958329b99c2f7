"""What the tool may write and replace: output checks, ownership markers, atomic file writes.

The one promise of a tool that writes folders: nothing a user has is ever removed or changed.

- A **report folder** holds a marker, :data:`REPORT_MARKER` (``.srbfdp-report``), written last
  into the temporary folder: the command that wrote it, the srbfdp version and the sha256 of every
  file in it. ``--force`` replaces a folder only when the marker is there, names the same command,
  and the folder holds exactly the files the marker lists, unchanged. Anything else is exit 2
  naming the folder and what is in the way.
- A **single file** the tool writes (a simulated firing and its truth file, a calibrated design,
  a batch summary) is recorded in :data:`FILES_MANIFEST` (``.srbfdp-files.json``) of its folder
  with its sha256. ``--force`` replaces it only while it is listed there unchanged.
- ``--out`` may not be empty, the working folder or one of its ancestors, an input, or a folder
  that holds an input (:func:`check_output_path`).
- Every file appears whole or not at all: it is written under a temporary name beside the target
  (same folder, so the final move is a rename) and renamed into place. Temporary names carry the
  writer's process id; leftovers of a process that no longer runs are cleaned by the next write
  to the same target (:func:`clean_stale`).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path

from ..errors import InputError, ReportExistsError

__all__ = [
    "REPORT_MARKER",
    "FILES_MANIFEST",
    "PARTIAL_MARKER",
    "OutputError",
    "check_output_path",
    "check_report_target",
    "report_marker",
    "replace_report_dir",
    "write_file_atomically",
    "check_file_target",
    "clean_stale",
    "file_sha256",
]

REPORT_MARKER = ".srbfdp-report"
FILES_MANIFEST = ".srbfdp-files.json"
PARTIAL_MARKER = ".srbfdp-partial"  # inside a temporary folder from its first moment
MARKER_SCHEMA = "srbfdp.report-marker/1"
MANIFEST_SCHEMA = "srbfdp.files/1"
_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<kind>tmp|old)-(?P<pid>\d+)-[0-9a-f]{8}$")


class OutputError(InputError):
    """An output the tool may not write or replace (not its own, or in the way of an input)."""


# ---- where an output may go ------------------------------------------------------------------
def _real(p: str | os.PathLike) -> Path:
    return Path(os.path.realpath(os.path.abspath(os.fspath(p))))


def _is_within(inner: Path, outer: Path) -> bool:
    return inner == outer or outer in inner.parents


def check_output_path(
    out: str | os.PathLike,
    *,
    inputs: Iterable[str | os.PathLike | None] = (),
    what: str = "--out",
    folder: bool = True,
) -> Path:
    """Refuse an output path that could hold or hide the user's own files.

    Refused (exit 2, naming ``what``): an empty path; the working folder, the root, the home
    folder or any ancestor of the working folder; an input itself; for a folder output
    (``folder``), a folder that holds an input. Returns the path as given.
    """
    raw = os.fspath(out)
    if not raw.strip() or raw.strip() in (".", "./"):
        raise OutputError(f"{'the path is empty' if not raw.strip() else f'{raw} is the working folder'}; "
                          "name a folder of its own, e.g. reports/<firing>", field=what)
    target = _real(raw)
    cwd = _real(os.getcwd())
    home = _real(os.path.expanduser("~"))
    if _is_within(cwd, target) or target == home or target == target.parent:
        raise OutputError(f"{raw!s} is the working folder, the home folder or one of their ancestors; "
                          "name a folder of its own, e.g. reports/<firing>", field=what)
    for parent in Path(os.path.abspath(raw)).parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"{parent} is a file, not a folder; {raw!s} cannot be made under it", field=what)
            break
    for item in inputs:
        if item is None:
            continue
        inp = _real(item)
        if inp == target:
            raise OutputError(f"{raw!s} is an input of this command; it is never overwritten. "
                              "Choose another output", field=what)
        if folder and _is_within(inp, target):
            raise OutputError(f"{raw!s} holds the input {os.fspath(item)}; name a folder of its own "
                              "for the report", field=what)
    return Path(raw)


# ---- report folders --------------------------------------------------------------------------
def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _tree(folder: Path) -> tuple[dict[str, Path], list[str]]:
    """Regular files under ``folder`` by relative POSIX path, and anything that is not one."""
    files: dict[str, Path] = {}
    other: list[str] = []
    for root, dirs, names in os.walk(folder, followlinks=False):
        base = Path(root)
        for d in list(dirs):
            if (base / d).is_symlink():
                other.append((base / d).relative_to(folder).as_posix())
                dirs.remove(d)
        for n in names:
            p = base / n
            rel = p.relative_to(folder).as_posix()
            if p.is_symlink() or not p.is_file():
                other.append(rel)
            else:
                files[rel] = p
    return files, other


def report_marker(folder: str | os.PathLike, command: str, version: str) -> dict:
    """Write the ownership marker of a finished temporary report folder; return its content."""
    folder = Path(folder)
    files, _ = _tree(folder)
    files.pop(PARTIAL_MARKER, None)
    marker = {
        "schema": MARKER_SCHEMA,
        "command": command,
        "version": version,
        "written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "files": {rel: file_sha256(p) for rel, p in sorted(files.items())},
    }
    (folder / REPORT_MARKER).write_text(json.dumps(marker, indent=1) + "\n", encoding="utf-8")
    return marker


def _read_marker(folder: Path) -> dict | None:
    try:
        with open(folder / REPORT_MARKER, encoding="utf-8") as f:
            m = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(m, dict) or m.get("schema") != MARKER_SCHEMA or not isinstance(m.get("files"), dict):
        return None
    return m


def _foreign(folder: Path, marker: dict) -> list[str]:
    """Files in a report folder that its marker does not account for (added, changed, links)."""
    files, other = _tree(folder)
    listed = marker["files"]
    bad = list(other)
    for rel, p in files.items():
        if rel == REPORT_MARKER:
            continue
        want = listed.get(rel)
        if want is None or file_sha256(p) != want:
            bad.append(rel)
    return sorted(bad)


def _listing(names: list[str]) -> str:
    shown = ", ".join(names[:3])
    return shown + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def check_report_target(out: str | os.PathLike, *, force: bool, command: str) -> None:
    """Fail (exit 2) unless ``out`` is absent, or ``force`` and ``out`` is this command's own report.

    Called before any work, and again just before the final move.
    """
    path = Path(out)
    if not (path.exists() or path.is_symlink()):
        return
    if not force:
        raise ReportExistsError("the report folder exists already; use --force to replace it", source=str(out))
    if path.is_symlink() or not path.is_dir():
        kind = "a symbolic link" if path.is_symlink() else "a file"
        raise OutputError(f"is {kind}, not a report folder srbfdp wrote; --force replaces only its own reports",
                          source=str(out))
    marker = _read_marker(path)
    if marker is None:
        raise OutputError(f"was not written by srbfdp (no {REPORT_MARKER} marker); --force replaces only its own "
                          "reports: choose another --out or move the folder yourself", source=str(out))
    if marker.get("command") != command:
        raise OutputError(f"holds a report of `srbfdp {marker.get('command')}`; `srbfdp {command} --force` does not "
                          "replace it: choose another --out", source=str(out))
    foreign = _foreign(path, marker)
    if foreign:
        raise OutputError(f"holds files srbfdp did not write or that changed since ({_listing(foreign)}); --force "
                          "replaces only an untouched report: move them or choose another --out", source=str(out))


def new_temp_name(target: Path) -> Path:
    """``.<name>.tmp-<pid>-<hex>`` beside ``target``: a name :func:`clean_stale` can judge later."""
    return target.with_name(f".{target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}")


def make_temp_report_dir(target: Path) -> Path:
    """A new temporary folder beside ``target``, marked partial from its first moment."""
    target.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(target)
    tmp = new_temp_name(target)
    tmp.mkdir(mode=0o777)  # the umask applies, as for any ordinary folder
    (tmp / PARTIAL_MARKER).write_text(f"{os.getpid()}\n", encoding="utf-8")
    return tmp


def replace_report_dir(tmp: Path, target: Path, *, force: bool, command: str) -> None:
    """Move a finished temporary report folder into place (its marker must be written)."""
    (tmp / PARTIAL_MARKER).unlink(missing_ok=True)
    check_report_target(target, force=force, command=command)
    if not (target.exists() or target.is_symlink()):
        try:
            os.rename(tmp, target)  # not replace: a folder that appeared meanwhile is never overwritten
        except OSError:
            if target.exists():
                raise ReportExistsError("the report folder appeared while srbfdp was writing; "
                                        "nothing was replaced", source=str(target)) from None
            raise
        return
    old = target.with_name(f".{target.name}.old-{os.getpid()}-{secrets.token_hex(4)}")
    os.rename(target, old)
    marker = _read_marker(old)
    if marker is None or marker.get("command") != command or _foreign(old, marker):
        os.rename(old, target)  # changed between the check and the move: leave it as it is
        raise OutputError("changed while srbfdp was writing; nothing was replaced", source=str(target))
    try:
        os.rename(tmp, target)
    except BaseException:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


# ---- single files ----------------------------------------------------------------------------
def _manifest_path(target: Path) -> Path:
    return target.parent / FILES_MANIFEST


def _read_manifest(target: Path) -> dict:
    try:
        with open(_manifest_path(target), encoding="utf-8") as f:
            m = json.load(f)
    except (OSError, ValueError):
        return {}
    if not isinstance(m, dict) or m.get("schema") != MANIFEST_SCHEMA or not isinstance(m.get("files"), dict):
        return {}
    return m["files"]


def _record(target: Path, command: str, digest: str) -> None:
    files = _read_manifest(target)
    files[target.name] = {"sha256": digest, "command": command,
                          "written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    text = json.dumps({"schema": MANIFEST_SCHEMA, "files": files}, indent=1) + "\n"
    manifest = _manifest_path(target)
    tmp = new_temp_name(manifest)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, manifest)
    finally:
        tmp.unlink(missing_ok=True)


def check_file_target(target: str | os.PathLike, *, force: bool, what: str = "--out") -> None:
    """Fail (exit 2) unless ``target`` is absent, or ``force`` and srbfdp wrote it and nobody changed it."""
    path = Path(target)
    if not (path.exists() or path.is_symlink()):
        return
    if not force:
        raise ReportExistsError("exists already; use --force to replace it", source=str(target))
    if path.is_symlink() or not path.is_file():
        raise OutputError("is not a regular file srbfdp wrote; --force replaces only its own files",
                          source=str(target))
    entry = _read_manifest(path).get(path.name)
    if not isinstance(entry, dict) or entry.get("sha256") != file_sha256(path):
        why = "was not written by srbfdp" if not isinstance(entry, dict) else "was changed after srbfdp wrote it"
        raise OutputError(f"{why}; --force replaces only its own, unchanged files: choose another {what} "
                          "or move it yourself", source=str(target))


def write_file_atomically(
    target: str | os.PathLike,
    write: Callable[[Path], None],
    *,
    force: bool,
    command: str,
    what: str = "--out",
) -> Path:
    """Write one file whole or not at all: ``write(tmp)`` fills a temporary file beside ``target``.

    The file is recorded in its folder's :data:`FILES_MANIFEST` so a later ``--force`` may
    replace it. Returns ``target`` as a :class:`~pathlib.Path`.
    """
    path = Path(target)
    check_file_target(path, force=force, what=what)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(path)
    tmp = new_temp_name(path)
    try:
        write(tmp)
        digest = file_sha256(tmp)
        check_file_target(path, force=force, what=what)  # nothing appeared meanwhile
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    _record(path, command, digest)
    return path


# ---- leftovers of killed runs ----------------------------------------------------------------
def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def clean_stale(target: str | os.PathLike) -> list[Path]:
    """Remove what killed runs left beside ``target``; return what was removed or put back.

    Only names of the form ``.<name>.tmp-<pid>-<hex>`` and ``.<name>.old-<pid>-<hex>`` of a
    process that no longer runs are touched: a temporary folder only if it still holds its
    partial marker; an old report folder is put back when the report is missing (the run died
    between its two renames), else removed when it holds its marker; a temporary file is removed.
    """
    target = Path(target)
    parent = target.parent
    done: list[Path] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return done
    for e in entries:
        m = _TMP.match(e.name)
        if m is None or m["name"] != target.name or _alive(int(m["pid"])):
            continue
        p = Path(e.path)
        if e.is_symlink():
            continue
        if e.is_dir():
            if m["kind"] == "tmp" and (p / PARTIAL_MARKER).is_file():
                shutil.rmtree(p, ignore_errors=True)
                done.append(p)
            elif m["kind"] == "old" and _read_marker(p) is not None:
                if not (target.exists() or target.is_symlink()):
                    os.rename(p, target)
                else:
                    shutil.rmtree(p, ignore_errors=True)
                done.append(p)
        elif e.is_file() and m["kind"] == "tmp":
            p.unlink(missing_ok=True)
            done.append(p)
    return done
