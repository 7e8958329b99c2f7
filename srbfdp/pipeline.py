"""Library entry points of the commands: read at the edge, call the core, return result objects.

The CLI is a thin shell over these; batch runs call them too, in worker processes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DesignError, FiringFileError, OptionError
from .motor import Motor
from .results import AnalysisResult, Firing

DESIGN_SUFFIXES = (".yaml", ".yml", ".ric")


@dataclass(frozen=True)
class ReaderOptions:
    """How to read a firing file (CONTRACT.md overrides)."""

    time_col: str | None = None
    pressure_col: str | None = None
    thrust_col: str | None = None
    time_unit: str | None = None
    pressure_unit: str | None = None
    thrust_unit: str | None = None
    pressure_gauge: bool = False
    thrust_path: str | None = None
    despike: bool = False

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
    (or motor.yml, motor.ric) in the same folder (CONTRACT.md)."""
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
    from .io.design import load_design

    return load_design(path)


def read(path: str | Path, reader: ReaderOptions | None = None, ambient_pressure: float = 101325.0) -> Firing:
    from .io.firing import read_firing

    r = reader or ReaderOptions()
    return read_firing(
        path, time_col=r.time_col, pressure_col=r.pressure_col, thrust_col=r.thrust_col, time_unit=r.time_unit,
        pressure_unit=r.pressure_unit, thrust_unit=r.thrust_unit, pressure_gauge=r.pressure_gauge,
        ambient_pressure=ambient_pressure, thrust_path=r.thrust_path, despike=r.despike,
    )


REPORT_SUFFIX = {"analyze": "", "predict": "-predict", "track": "-track"}


def default_report_dir(firing_path: str | Path, command: str = "analyze") -> Path:
    """Each command's own report folder under the working folder: ``reports/<stem>/`` for analyze,
    ``reports/<stem>-predict/`` and ``reports/<stem>-track/`` for predict and track (CONTRACT.md),
    so no command's ``--force`` meets another's report."""
    return Path("reports") / f"{firing_stem(firing_path)}{REPORT_SUFFIX[command]}"


def check_target(out: Path, force: bool, command: str, inputs=()) -> None:
    """Fail before any work when ``out`` may not be written: it holds or is an input, or it exists
    and is not this command's own report to replace with ``--force`` (:mod:`srbfdp.io.outputs`)."""
    from .io.outputs import check_output_path, check_report_target

    check_output_path(out, inputs=inputs)
    check_report_target(out, force=force, command=command)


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

    from .diagnose.analysis import AnalyzeOptions, analyze_firing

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
        from .io.options import load_analysis_options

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
        from .report.writer import write_analysis_report

        report = write_analysis_report(result, out_dir, force=force)
        timings["write_s"] = _time.perf_counter() - t2
    return AnalyzeRun(result=result, motor=motor, report=report, timings=timings)


def simulate_to_file(
    motor_path: str | Path,
    out: str | Path,
    *,
    duration: float | None = None,
    rate: float = 1000.0,
    fault: dict[str, Any] | None = None,
    pressure_noise: float = 0.0,
    thrust_noise: float = 0.0,
    process_noise: float = 0.0,
    seed: int | None = None,
    solver: str = "ode",
    force: bool = False,
):
    """``srbfdp simulate``: write a firing and ``<stem>.truth.csv`` beside it; returns the simulation."""
    import pandas as pd

    from .io.firing import write_firing
    from .model.ldpm import FaultSpec, simulate

    out = Path(out)
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise OptionError("the firing must end in .csv or .parquet", field="--out")
    truth_path = out.with_name(out.stem + ".truth.csv")
    from .io.outputs import check_file_target, check_output_path

    for p in (out, truth_path):
        check_output_path(p, inputs=[motor_path], folder=False)
        check_file_target(p, force=force)
    for name, v in (("--pressure-noise", pressure_noise), ("--thrust-noise", thrust_noise), ("--process-noise", process_noise)):
        if not (0.0 <= v < 0.5):
            raise OptionError(f"must be a fraction between 0 and 0.5, got {v}", field=name)
    if not (np.isfinite(rate) and 0.0 < rate <= 2.0e6):
        raise OptionError(f"must be a positive sampling rate up to 2 MHz, got {rate}", field="--rate")
    if duration is not None and not (np.isfinite(duration) and 0.0 < duration <= 3600.0):
        raise OptionError(f"must be between 0 and 3600 s, got {duration}", field="--duration")
    if duration is not None and duration * rate > 5.0e7:
        raise OptionError(f"{duration:g} s at {rate:g} Hz is {duration * rate:.3g} samples; keep it under 5e7",
                          field="--rate")
    if fault is not None:
        checks = (("--onset", fault.get("onset"), 0.0, False), ("--initial-radius", fault.get("initial_radius"), 0.0, True),
                  ("--delay", fault.get("delay"), 0.0, False), ("--erosion-rate", fault.get("erosion_rate"), 0.0, False))
        for name, v, lo, strict in checks:
            if v is None:
                continue
            if not np.isfinite(v) or v < lo or (strict and v == lo):
                raise OptionError(f"must be {'positive' if strict else 'zero or positive'}, got {v}", field=name)
        m_exp = fault.get("erosion_exponent", 0.0)
        if not (np.isfinite(m_exp) and -5.0 <= m_exp <= 5.0):
            raise OptionError(f"must be a number between -5 and 5, got {m_exp}", field="--erosion-exponent")
    motor = load_motor(motor_path)
    spec = None
    if fault is not None:
        site = motor.site(fault["site"])
        spec = FaultSpec(
            site=site, onset=fault["onset"], initial_radius=fault.get("initial_radius", 1e-3),
            delay=fault.get("delay"), erosion_rate=fault.get("erosion_rate"),
            erosion_exponent=fault.get("erosion_exponent", 0.0),
        )
    if solver == "ode":
        sim = simulate(motor, duration=duration, rate=rate, fault=spec, process_noise=process_noise, seed=seed)
    elif solver == "self-consistent":
        from .model.selfconsistent import simulate_self_consistent

        if process_noise:
            raise OptionError("process noise needs the ode solver", field="--process-noise")
        sim = simulate_self_consistent(motor, duration=duration, rate=rate, fault=spec)
    else:
        raise OptionError(f"unknown solver {solver!r}; use ode or self-consistent", field="--solver")
    rng = np.random.default_rng(None if seed is None else seed + 1)
    p_meas = sim.pressure + pressure_noise * float(np.max(sim.pressure)) * rng.standard_normal(sim.time.size)
    f_meas = sim.thrust + thrust_noise * float(np.max(np.abs(sim.thrust))) * rng.standard_normal(sim.time.size)
    firing = Firing(time=sim.time, pressure=p_meas, thrust=f_meas, source=str(out))
    truth = pd.DataFrame({
        "time_s": sim.time, "hole_area_m2": sim.hole_area, "throat_area_m2": sim.throat_area,
        "pressure_Pa": sim.pressure, "thrust_N": sim.thrust, "thrust_nozzle_N": sim.thrust_nozzle,
        "thrust_hole_N": sim.thrust_hole, "web_m": sim.web,
    })
    from .io.outputs import write_file_atomically

    # the truth first: a firing on disk always has its whole truth file beside it
    write_file_atomically(truth_path, lambda tmp: truth.to_csv(tmp, index=False), force=force, command="simulate")
    write_file_atomically(out, lambda tmp: write_firing(firing, tmp, suffix=out.suffix), force=force,
                          command="simulate")
    return sim, motor, truth_path
