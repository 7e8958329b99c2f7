"""``srbfdp analyze``: read a firing and its design, run Algorithm C and the diagnosis, write the report.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import FiringFileError, OptionError

if TYPE_CHECKING:  # annotations only: a bad input exits before numpy and pydantic load
    from ..motor import Motor
    from ..results import AnalysisResult
from .common import ReaderOptions, beside_design, check_target, default_report_dir, load_motor, read

#: The stages ``analyze`` reports to its ``progress`` hook, in this order, and what the CLI shows for
#: each. Reading includes the reader's cleaning and channel health (:mod:`srbfdp.io.quality`);
#: ``plots`` is left out with ``plots=False``, the last four without ``write``.
STAGES: dict[str, str] = {
    "reading": "reading the firing (cleaning, channel health)",
    "analysis": "analysing: hole area, breach, fault mode",
    "tables": "building the tables",
    "plots": "drawing the plots",
    "page": "rendering index.html",
    "writing": "writing the report folder",
}


@dataclass(frozen=True)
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
    inputs: Mapping[str, Any] | None = None,
    propellant_mass: float | None = None,
    plots: bool = True,
    plot_process: bool = False,
) -> AnalyzeRun:
    """Read a firing and its design, analyse it and write its report folder.

    ``progress`` is an optional callable ``progress(stage: str)`` the CLI uses for its display,
    called as each stage of :data:`STAGES` starts (by its key); ``AnalyzeRun.timings`` holds the
    seconds of each (``read_s``, ``analyze_s``, ``write_s`` the whole report, within it ``tables_s``,
    ``plots_s``, ``page_s``, ``files_s``);
    ``options_path`` a YAML of analysis options (``configs/analysis-defaults.yaml`` holds the
    defaults); ``method`` and ``calibrate_until`` given here win over it. ``inputs`` are more
    entries for the result's (and so ``summary.json``'s) ``inputs`` record, after the paths and
    the reader options (``srbfdp batch`` adds its input hash). ``plot_process`` draws the figures in
    a worker process started before the firing is read (:mod:`srbfdp.report.plot_worker`; the
    CLI's choice on a machine with two cores or more); the report is the same either way.
    """
    import time as _time

    tick = progress or (lambda stage: None)
    if calibrate_on and calibrate_until is not None:
        raise OptionError("calibrate either on nominal firings or up to a time of this one, not both",
                          field="calibration end")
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
    from ..numerics.side_process import on_second_core
    from ..report.plot_worker import PlotWorker  # the figure code itself loads only in the worker

    # the figures' worker starts first: it imports matplotlib while this process reads and analyses
    with on_second_core(write and plots and plot_process, PlotWorker) as worker:
        tick("reading")
        motor = load_motor(mpath)
        ballistic_inputs = _ballistic_inputs(motor, propellant_mass)
        firing = read(firing_path, reader, motor.ambient_pressure)
        nominal = [read(p, reader, motor.ambient_pressure) for p in (calibrate_on or [])]
        timings["read_s"] = _time.perf_counter() - t0
        tick("analysis")
        t1 = _time.perf_counter()
        from ..diagnose.analysis import AnalyzeOptions, analyze_firing  # after the input checks: a bad input exits fast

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
        result = replace(result, inputs={
            **result.inputs, "firing": str(firing_path), "motor": str(mpath), "reader": (reader or ReaderOptions()).as_dict(),
            **ballistic_inputs,
            **(inputs or {}),
        })
        timings["analyze_s"] = _time.perf_counter() - t1
        report = None
        if write:
            t2 = _time.perf_counter()
            from ..report.writer import write_analysis_report

            report = write_analysis_report(result, out_dir, force=force, plots=plots, progress=tick, timings=timings,
                                           draw=worker.draw if worker is not None else None)
            timings["write_s"] = _time.perf_counter() - t2
        return AnalyzeRun(result=result, motor=motor, report=report, timings=timings)


def _ballistic_inputs(motor: Motor, propellant_mass: float | None) -> dict[str, Any]:
    """What the summary's ``ballistics`` block needs of the design: propellant mass [kg] (from
    ``--propellant-mass`` or the grain's burned volume times density), throat area [m^2] and
    ambient pressure [Pa]."""
    from ..diagnose.ballistics import propellant_mass as design_mass
    from ..errors import OptionError

    if propellant_mass is not None and not (float(propellant_mass) > 0 and float(propellant_mass) < 1e7):
        raise OptionError(f"must be a positive mass in kg, got {propellant_mass!r}",
                          field="--propellant-mass")
    return {
        "propellant_mass_kg": float(propellant_mass) if propellant_mass else design_mass(motor),
        "propellant_mass_from": "--propellant-mass" if propellant_mass else "design",
        "throat_area_m2": motor.nozzle.throat_area,
        "ambient_pressure_Pa": motor.ambient_pressure,
    }
