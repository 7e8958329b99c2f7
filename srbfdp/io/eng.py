"""RASP ``.eng`` thrust curves out and in (the format of RASP, OpenRocket, RockSim's engine files).

Format: comment lines start with ``;``; the first other line is the header
``NAME DIAMETER_mm LENGTH_mm DELAYS PROP_MASS_kg TOTAL_MASS_kg MAKER`` (delays a ``-``-separated
list such as ``6-10-14``, ``0`` or ``P`` for a plugged motor); then one ``time thrust`` pair per
line [s, N], times strictly increasing from after t = 0, the last point at exactly zero thrust.
Some simulators accept at most 32 points, so :func:`eng_curve` decimates (Ramer-Douglas-Peucker
on the curve scaled to unit time and thrust) and rescales the thrust so the trapezoid impulse
of the written points equals the measured one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FiringFileError, OptionError
from ..numerics.sampling import trapezoid

__all__ = ["EngHeader", "eng_curve", "format_eng", "parse_eng", "read_eng", "read_eng_table", "ENG_SUFFIXES",
           "THRUST_ONLY", "DEFAULT_MAX_POINTS"]

DEFAULT_MAX_POINTS = 32
ENG_SUFFIXES = (".eng",)
#: Why a command that needs the chamber pressure refuses a ``.eng`` file, and what reads one.
THRUST_ONLY = ("a RASP .eng file holds a thrust curve only (no chamber pressure), and this command needs the "
               "pressure trace; a .eng is read by 'srbfdp export FILE.eng --eng OUT.eng' (written again, with its "
               "impulse, class and burn time) and as '--thrust-file FILE.eng' beside a pressure file")
_NAME = re.compile(r"^[A-Za-z0-9_.\-+]+$")


@dataclass(frozen=True)
class EngHeader:
    name: str
    diameter_mm: float
    length_mm: float
    delays: str
    propellant_mass_kg: float
    total_mass_kg: float
    maker: str

    def line(self) -> str:
        return (f"{self.name} {self.diameter_mm:.6g} {self.length_mm:.6g} {self.delays} "
                f"{self.propellant_mass_kg:.6g} {self.total_mass_kg:.6g} {self.maker}")


def _rdp_keep(x: np.ndarray, y: np.ndarray, eps: float) -> np.ndarray:
    """Mask of the points Ramer-Douglas-Peucker keeps at tolerance ``eps`` (iterative, a stack of
    segments; each step is vectorised over the segment's samples)."""
    keep = np.zeros(x.size, bool)
    keep[0] = keep[-1] = True
    stack = [(0, x.size - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        dx, dy = x[b] - x[a], y[b] - y[a]
        norm = math.hypot(dx, dy) or 1.0
        d = np.abs(dy * (x[a + 1 : b] - x[a]) - dx * (y[a + 1 : b] - y[a])) / norm
        i = int(np.argmax(d))
        if d[i] > eps:
            k = a + 1 + i
            keep[k] = True
            stack += [(a, k), (k, b)]
    return keep


def eng_curve(time, thrust, *, max_points: int = DEFAULT_MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """The (time, thrust) points of a ``.eng`` curve from a thrust trace [s, N].

    The burn is the span from the first to the last sample above 1 % of the peak (the record's
    idle parts dropped); time is shifted to start at the sample before it (t = 0 is not written);
    a trace of more than 6 samples per output point is smoothed by a centred moving average over
    half the output spacing (so decimation keeps the curve, not the logger noise) and taken on
    a uniform grid of 16 points per output point;
    the curve ends at exactly zero thrust; Ramer-Douglas-Peucker with a bisected tolerance keeps
    at most ``max_points`` points; the thrust is then scaled so the trapezoid impulse of the
    points equals that of the trace over the burn.
    """
    if max_points < 3:
        raise OptionError(f"must be at least 3, got {max_points}", field="--max-points")
    t = np.asarray(time, np.float64)
    f = np.asarray(thrust, np.float64)
    ok = np.isfinite(t) & np.isfinite(f)
    t, f = t[ok], np.clip(f[ok], 0.0, None)
    if t.size < 3 or not np.any(f > 0):
        raise FiringFileError("the thrust trace has no positive thrust to write as a .eng curve")
    peak = float(f.max())
    on = np.flatnonzero(f > 0.01 * peak)
    i0, i1 = max(int(on[0]) - 1, 0), min(int(on[-1]) + 1, t.size - 1)
    tt, ff = t[i0 : i1 + 1] - t[i0], f[i0 : i1 + 1].copy()
    impulse = trapezoid(ff, tt)
    # logger noise would make Ramer-Douglas-Peucker keep its spikes: smooth first with a centred
    # moving average over half the spacing of max_points points (the impulse is restored below)
    n = int(round(tt.size / (2 * max_points)))
    if n >= 3:  # by cumulative sums (O(N) whatever the window); the edges average fewer samples
        c = np.concatenate(([0.0], np.cumsum(ff)))
        i = np.arange(ff.size)
        lo_i = np.clip(i - n // 2, 0, ff.size)
        hi_i = np.clip(i - n // 2 + n, 0, ff.size)
        ff = (c[hi_i] - c[lo_i]) / (hi_i - lo_i)
    # first point after t = 0, last at zero thrust
    tt, ff = tt[1:], ff[1:]
    ff[-1] = 0.0
    if tt.size > 16 * max_points:  # the smoothed trace on 16 points per output point bounds the work
        grid = np.linspace(tt[0], tt[-1], 16 * max_points)
        tt, ff = grid, np.interp(grid, tt, ff)
        ff[-1] = 0.0
    x, y = tt / tt[-1], ff / peak
    lo, hi = 0.0, 1.0
    keep = np.ones(x.size, bool)
    if keep.sum() > max_points:
        for _ in range(50):  # bisect the tolerance for the most points that fit
            mid = 0.5 * (lo + hi)
            k = _rdp_keep(x, y, mid)
            if k.sum() > max_points:
                lo = mid
            else:
                hi, keep = mid, k
    pt, pf = tt[keep], ff[keep]
    # the trapezoid of the points includes the segment from (0, 0) to the first point
    got = trapezoid(np.concatenate(([0.0], pf)), np.concatenate(([0.0], pt)))
    if got > 0:
        pf = pf * (impulse / got)
    return pt, pf


def format_eng(header: EngHeader, t: np.ndarray, f: np.ndarray, comments: tuple[str, ...] = ()) -> str:
    """The text of a ``.eng`` file."""
    if not _NAME.match(header.name):
        raise OptionError(f"{header.name!r}: a .eng motor name is one word (letters, digits, _ - . +)",
                          field="--name")
    if not _NAME.match(header.maker):
        raise OptionError(f"{header.maker!r}: the maker in a .eng header is one word", field="--maker")
    if not re.fullmatch(r"P|\d+(-\d+)*", header.delays):
        raise OptionError(f"{header.delays!r}: give delays in s separated by '-' (e.g. 0, 6-10) or P",
                          field="--delays")
    lines = [f"; {c}" for c in comments] + [header.line()]
    lines += [f"   {a:.4f} {b:.3f}" for a, b in zip(t, f)]
    return "\n".join(lines) + "\n"


def parse_eng(text: str, source: str = "") -> tuple[EngHeader, np.ndarray, np.ndarray]:
    """Header and (time [s], thrust [N]) of a ``.eng`` file's text; the first motor of a file
    that holds several. A (0, 0) point is prepended when the curve starts after 0.

    Raises
    ------
    FiringFileError
        With ``field`` the line (numbered as in the file, comments and blank lines counted):
        no header, a header of too few fields or with text for a number, a data line that is not
        a ``time thrust`` pair of numbers, a time not after the one before, a negative thrust.
    """
    rows = [(n, ln.strip()) for n, ln in enumerate(text.splitlines(), start=1)]
    rows = [(n, ln) for n, ln in rows if ln and not ln.startswith(";")]
    if not rows:
        raise FiringFileError("no header line in the .eng file (only comments or blank lines); expected "
                              "NAME DIAMETER_mm LENGTH_mm DELAYS PROP_MASS_kg TOTAL_MASS_kg MAKER", source=source,
                              field="header")
    hn, head = rows[0]
    parts = head.split()
    if len(parts) < 7:
        raise FiringFileError(
            f"the .eng header {head[:80]!r} has {len(parts)} fields; expected NAME DIAMETER_mm LENGTH_mm "
            "DELAYS PROP_MASS_kg TOTAL_MASS_kg MAKER", source=source, field=f"line {hn}")
    try:
        header = EngHeader(parts[0], float(parts[1]), float(parts[2]), parts[3], float(parts[4]),
                           float(parts[5]), " ".join(parts[6:]))
    except ValueError:
        raise FiringFileError(f"the .eng header {head[:80]!r}: diameter, length and masses must be "
                              "numbers", source=source, field=f"line {hn}") from None
    lines, ts, fs = [], [], []
    for n, ln in rows[1:]:
        p = ln.split()
        if len(p) != 2:
            if ts and len(p) >= 7:  # the next motor of a multi-motor file
                break
            raise FiringFileError(f"{ln[:60]!r} is not a 'time thrust' pair", source=source,
                                  field=f"line {n}")
        try:
            a, b = float(p[0]), float(p[1])
        except ValueError:
            raise FiringFileError(f"{ln[:60]!r} holds text, not numbers", source=source,
                                  field=f"line {n}") from None
        lines.append(n)
        ts.append(a)
        fs.append(b)
    t, f = np.array(ts), np.array(fs)
    if t.size < 2:
        raise FiringFileError(f"the .eng curve has {t.size} point(s); at least 2 are needed", source=source)
    bad = ~(np.isfinite(t) & np.isfinite(f))
    if bad.any():
        n = lines[int(np.argmax(bad))]
        raise FiringFileError(f"the .eng time and thrust must be finite numbers", source=source,
                              field=f"line {n}")
    if t[0] < 0:
        raise FiringFileError(f"the .eng times start at {t[0]:g} s; they must be >= 0",
                              source=source, field=f"line {lines[0]}")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise FiringFileError(f"time {t[i]:g} s is not after {t[i - 1]:g} s on line {lines[i - 1]}: "
                              "the .eng times must be strictly increasing", source=source, field=f"line {lines[i]}")
    if np.any(f < 0):
        n = lines[int(np.argmax(f < 0))]
        raise FiringFileError("the .eng curve has a negative thrust", source=source, field=f"line {n}")
    if t[0] > 0:
        t, f = np.concatenate(([0.0], t)), np.concatenate(([0.0], f))
    return header, t, f


def read_eng(path) -> tuple[EngHeader, np.ndarray, np.ndarray]:
    """A ``.eng`` file as a thrust-only firing: (header, time [s], thrust [N])."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise FiringFileError("file not found or not a regular file", source=src)
    if path.stat().st_size > 1 << 20:
        raise FiringFileError("larger than 1 MiB: not a .eng file", source=src)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        raise FiringFileError("not a text file (a .eng file is text)", source=src) from None
    return parse_eng(text, src)


def read_eng_table(path):
    """A ``.eng`` file as a table of ``time (s)`` and ``thrust (N)`` (with the implied (0, 0) start),
    for the readers of a thrust file (``--thrust-file``): the same column and unit detection follows.
    Returns (table, notes)."""
    import pandas as pd

    from .tables import RawTable

    h, t, f = read_eng(path)
    frame = pd.DataFrame({"time (s)": t, "thrust (N)": f})
    return RawTable(frame, str(path), first_line=None), [f"read as a RASP .eng thrust curve (motor {h.name}, {t.size} points)"]
