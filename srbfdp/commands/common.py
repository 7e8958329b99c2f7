"""Library entry points of the commands: read at the edge, call the core, return result objects.

The CLI is a thin shell over these; batch runs call them too, in worker processes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any


from ..errors import DesignError
if TYPE_CHECKING:  # annotations only: a bad input exits before numpy and pydantic load
    from ..motor import Motor
    from ..results import Firing

DESIGN_SUFFIXES = (".yaml", ".yml", ".ric")


@dataclass(frozen=True)
class ReaderOptions:
    """How to read a firing file (docs/cli.md, 'Reader options')."""

    time_col: str | None = None
    pressure_col: str | None = None
    thrust_col: str | None = None
    time_unit: str | None = None
    pressure_unit: str | None = None
    thrust_unit: str | None = None
    pressure_gauge: bool = False
    thrust_path: str | None = None
    despike: bool = False
    sheet: str | int | None = None  # the sheet of a workbook, by name or 0-based index
    rate: float | None = None  # [Hz] sampling rate of a file with no time column (t = i / rate)
    pressure_columns: str | None = None  # a redundant set of pressure channels, comma-separated ("P1,P2")
    thrust_columns: str | None = None  # a redundant set of load cells, comma-separated

    def as_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v not in (None, False)}


def firing_stem(firing_path: str | Path) -> str:
    """The firing's name without its suffixes: ``f`` for ``f.csv``, ``f.csv.gz`` and ``f.xlsx``."""
    name = Path(firing_path).name
    for comp in (".gz", ".bz2", ".xz"):
        if name.lower().endswith(comp):
            name = name[: -len(comp)]
            break
    return Path(name).stem or name


def beside_design(firing_path: str | Path) -> Path:
    """The design that sits beside a firing: ``<firing>.yaml`` (or .yml, .ric), else ``motor.yaml``
    (or motor.yml, motor.ric) in the same folder (docs/cli.md, 'Motor design')."""
    fp = Path(firing_path)
    stem = firing_stem(fp)
    candidates = [fp.with_name(stem + s) for s in DESIGN_SUFFIXES] + [fp.parent / f"motor{s}" for s in DESIGN_SUFFIXES]
    for c in candidates:
        if c.is_file() and c != fp:
            return c
    raise DesignError(
        "no design found beside the firing (looked for "
        f"{stem}.yaml, {stem}.ric and motor.yaml in its folder); give one with --motor",
        source=str(fp),
    )


def load_motor(path: str | Path) -> Motor:
    from ..io.design import load_design

    return load_design(path)


def read(path: str | Path, reader: ReaderOptions | None = None, ambient_pressure: float = 101325.0) -> Firing:
    from ..io.firing import read_firing

    r = reader or ReaderOptions()
    return read_firing(
        path, time_col=r.time_col, pressure_col=r.pressure_col, thrust_col=r.thrust_col, time_unit=r.time_unit,
        pressure_unit=r.pressure_unit, thrust_unit=r.thrust_unit, pressure_gauge=r.pressure_gauge,
        ambient_pressure=ambient_pressure, thrust_path=r.thrust_path, despike=r.despike, sheet=r.sheet, rate=r.rate,
        pressure_columns=r.pressure_columns, thrust_columns=r.thrust_columns,
    )


REPORT_SUFFIX = {"analyze": "", "predict": "-predict", "track": "-track"}


def default_report_dir(firing_path: str | Path, command: str = "analyze") -> Path:
    """Each command's own report folder under the working folder: ``reports/<stem>/`` for analyze,
    ``reports/<stem>-predict/`` and ``reports/<stem>-track/`` for predict and track (docs/cli.md, 'Report folder'),
    so no command's ``--force`` meets another's report."""
    return Path("reports") / f"{firing_stem(firing_path)}{REPORT_SUFFIX[command]}"


def check_target(out: Path, force: bool, command: str, inputs=()) -> None:
    """Fail before any work when ``out`` may not be written: it holds or is an input, or it exists
    and is not this command's own report to replace with ``--force`` (:mod:`srbfdp.io.outputs`)."""
    from ..io.outputs import check_output_path, check_report_target

    check_output_path(out, inputs=inputs)
    check_report_target(out, force=force, command=command)


