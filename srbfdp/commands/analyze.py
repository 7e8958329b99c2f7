"""``srbfdp analyze``: read a firing and its design, run Algorithm C and the diagnosis, write the report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import FiringFileError
from ..motor import Motor
from ..results import AnalysisResult
from .common import ReaderOptions, beside_design, check_target, default_report_dir, load_motor, read


@dataclass
class AnalyzeRun:
    result: AnalysisResult
    motor: Motor
    report: Path | None = None
    timings: dict[str, float] = field(default_factory=dict)


def analyze(
    firing_path: str | Path,
    *,
    motor_path: str | Path | None = None,
    out: str | Path | None = None,
    force: bool = False,
    method: str | None = None,
    calibrate_on: list[str | Path] | None = None,
    calibrate_until: float | None = None,
    reader: ReaderOptions | None = None,
    write: bool = True,
    progress=None,
    options_path: str | Path | None = None,
) -> AnalyzeRun:
    """Read a firing and its design, analyse it and write its report folder.

    ``progress`` is an optional callable ``progress(stage: str)`` the CLI uses for its display;
    ``options_path`` a YAML of analysis options (``configs/analysis-defaults.yaml`` holds the
    defaults); ``method`` and ``calibrate_until`` given here win over it.
    """
    import time as _time

    from ..diagnose.analysis import AnalyzeOptions, analyze_firing

    tick = progress or (lambda stage: None)
    if not (Path(firing_path).exists() or Path(firing_path).is_symlink()):
        raise FiringFileError("firing file not found; check the path", source=str(firing_path))
    if Path(firing_path).is_dir():
        raise FiringFileError("is a folder, not a firing file; use `srbfdp batch` for a folder of firings",
                              source=str(firing_path))
    timings: dict[str, float] = {}
    t0 = _time.perf_counter()
    out_dir = Path(out) if out is not None else default_report_dir(firing_path)
    mpath = Path(motor_path) if motor_path else beside_design(firing_path)
    if write:
        check_target(out_dir, force, "analyze",
                     inputs=[firing_path, mpath, (reader or ReaderOptions()).thrust_path, options_path, *(calibrate_on or [])])
    tick("reading the design")
    motor = load_motor(mpath)
    tick("reading the firing")
    firing = read(firing_path, reader, motor.ambient_pressure)
    nominal = [read(p, reader, motor.ambient_pressure) for p in (calibrate_on or [])]
    timings["read_s"] = _time.perf_counter() - t0
    tick("reconstructing the hole area")
    t1 = _time.perf_counter()
    settings = {}
    if options_path is not None:
        from ..io.options import load_analysis_options

        settings = load_analysis_options(options_path)
    # the command line wins over the options file, which wins over the built-in defaults
    if method is not None:
        settings["method"] = method
    if calibrate_until is not None:
        settings["calibrate_until"] = calibrate_until
    options = AnalyzeOptions(**settings)
    result = analyze_firing(firing, motor, options, nominal=nominal or None)
    result.inputs.update({
        "firing": str(firing_path), "motor": str(mpath), "reader": (reader or ReaderOptions()).as_dict(),
    })
    timings["analyze_s"] = _time.perf_counter() - t1
    report = None
    if write:
        tick("writing the report")
        t2 = _time.perf_counter()
        from ..report.writer import write_analysis_report

        report = write_analysis_report(result, out_dir, force=force)
        timings["write_s"] = _time.perf_counter() - t2
    return AnalyzeRun(result=result, motor=motor, report=report, timings=timings)
