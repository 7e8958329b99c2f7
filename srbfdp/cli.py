"""The ``srbfdp`` command line: parse, call :mod:`srbfdp.commands.common`, print with rich.

Errors are mapped to exit codes in one place, :func:`main`: a domain error prints one line on
stderr and exits 2 (bad input or usage) or 1 (internal); ``--debug`` shows the traceback.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import __version__
from .errors import OptionError, SrbfdpError
from .units import MPA, PSI

app = typer.Typer(
    name="srbfdp",
    help="Post-test analysis of solid rocket motor firings: case-breach diagnosis and prognosis.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

_STATE = {"debug": False}

# ---- options shared by several commands (defined once) -------------------------------------
MotorOpt = Annotated[Optional[Path], typer.Option("--motor", "-m", help="Motor design (.yaml or openMotor .ric). Default: the design beside the firing.")]
OutDirOpt = Annotated[Optional[Path], typer.Option("--out", "-o", help="Report folder. Default: reports/<firing stem>/ (analyze), reports/<stem>-predict/, reports/<stem>-track/.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Replace an existing report, only one this command wrote (never a folder of yours).")]
TimeColOpt = Annotated[Optional[str], typer.Option("--time-col", help="Name of the time column.")]
PressureColOpt = Annotated[Optional[str], typer.Option("--pressure-col", help="Name of the pressure column.")]
ThrustColOpt = Annotated[Optional[str], typer.Option("--thrust-col", help="Name of the thrust column.")]
TimeUnitOpt = Annotated[Optional[str], typer.Option("--time-unit", help="Unit of the time column (s, ms ...).")]
PressureUnitOpt = Annotated[Optional[str], typer.Option("--pressure-unit", help="Unit of the pressure column (Pa, psi, bar, MPa ...).")]
ThrustUnitOpt = Annotated[Optional[str], typer.Option("--thrust-unit", help="Unit of the thrust column (N, lbf, kN ...).")]
GaugeOpt = Annotated[bool, typer.Option("--pressure-gauge", help="Pressure is gauge: add the ambient pressure.")]
ThrustFileOpt = Annotated[Optional[Path], typer.Option("--thrust-file", help="Thrust in a separate file (time, thrust).")]
DespikeOpt = Annotated[bool, typer.Option("--despike", help="Replace isolated DAQ spikes (Hampel filter).")]
SheetOpt = Annotated[Optional[str], typer.Option("--sheet", help="Sheet of an .xlsx workbook, by name or 0-based index (default the first).")]
RateOpt = Annotated[Optional[float], typer.Option("--rate", help="Sampling rate [Hz] of a file with no time column: t = i / rate.")]
PressureColumnsOpt = Annotated[Optional[str], typer.Option("--pressure-columns", help="Redundant pressure channels, comma-separated (P1,P2): cross-checked, the failed ones left out, the rest fused.")]
ThrustColumnsOpt = Annotated[Optional[str], typer.Option("--thrust-columns", help="Redundant load cells, comma-separated (LC1,LC2): cross-checked and fused like --pressure-columns.")]


def _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, gauge, thrust_file, despike,
            sheet=None, rate=None, pressure_columns=None, thrust_columns=None):
    from .commands.common import ReaderOptions

    return ReaderOptions(
        time_col=time_col, pressure_col=pressure_col, thrust_col=thrust_col, time_unit=time_unit,
        pressure_unit=pressure_unit, thrust_unit=thrust_unit, pressure_gauge=gauge,
        thrust_path=str(thrust_file) if thrust_file else None, despike=despike, sheet=sheet, rate=rate,
        pressure_columns=pressure_columns, thrust_columns=thrust_columns,
    )


def _parse_quantity(value: str | None, dimension: str, option: str) -> float | None:
    """A number (SI) or a string with a unit (``250ms``, ``2 in``, ``4mm/s``) in SI, for an option."""
    if value is None:
        return None
    from .units import to_si

    try:
        return to_si(value if not _is_number(value) else float(value), dimension, what=option)
    except SrbfdpError as exc:
        raise OptionError(exc.message.split(": ", 1)[-1], field=option) from None


def parse_time(value: str | None, option: str) -> float | None:
    """``8``, ``8s``, ``8 s``, ``250ms`` -> seconds (docs/cli.md, 'Times and lengths')."""
    return _parse_quantity(value, "time", option)


def parse_length(value: str | None, option: str) -> float | None:
    """``0.5mm``, ``2 in`` -> metres."""
    return _parse_quantity(value, "length", option)


def parse_speed(value: str | None, option: str) -> float | None:
    """``4mm/s``, ``0.16 in/s`` -> m/s."""
    return _parse_quantity(value, "speed", option)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except (TypeError, ValueError):
        return False
    return True


def _console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False)


def _version_callback(value: bool):
    if value:
        print(f"srbfdp {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.")] = False,
    version: Annotated[bool, typer.Option("--version", callback=_version_callback, is_eager=True, help="Print the version.")] = False,
):
    """srbfdp: analyse static-fire traces of solid rocket motors for case breaches.

    Example: srbfdp analyze sample_firings/forward_breach.csv
    """
    _STATE["debug"] = debug


@app.command()
def validate(motor: Annotated[Path, typer.Argument(help="Motor design file (.yaml or .ric).")]):
    """Check a design file and print what was understood, with units.

    Example: srbfdp validate configs/subscale-demo.yaml
    """
    from .io.describe import describe_design
    from .commands.common import load_motor

    m = load_motor(motor)
    print(describe_design(m))
    if motor.suffix.lower() == ".ric":  # every openMotor field and what was done with it
        from .io.ric import ric_field_report_file

        rows = ric_field_report_file(motor)
        width = max(len(f) for f, _, _ in rows)
        print("openMotor fields:")
        for f, v, what in rows:
            print(f"  {f:<{width}}  {v:<22}  {what}")


@app.command()
def simulate(
    motor: Annotated[Path, typer.Option("--motor", "-m", help="Motor design (.yaml or .ric).")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Firing to write (.csv or .parquet); <stem>.truth.csv beside it.")],
    duration: Annotated[Optional[str], typer.Option(help="Simulated span (e.g. 12, 12s). Default: burn + tail-off.")] = None,
    rate: Annotated[float, typer.Option(help="Sampling rate [Hz].")] = 1000.0,
    fault: Annotated[Optional[str], typer.Option(help="Fault site name from the design's fault_sites.")] = None,
    onset: Annotated[Optional[str], typer.Option(help="Breach onset time (e.g. 3, 3s).")] = None,
    initial_radius: Annotated[Optional[str], typer.Option(help="Hole radius at onset (e.g. 1mm). Default 1 mm.")] = None,
    delay: Annotated[Optional[str], typer.Option(help="Heating delay before the hole grows. Default: heat law.")] = None,
    erosion_rate: Annotated[Optional[str], typer.Option(help="Hole radius growth speed V [m/s] (e.g. 4mm/s). Default: heat law.")] = None,
    erosion_exponent: Annotated[float, typer.Option(help="Pressure exponent M of the growth speed.")] = 0.0,
    pressure_noise: Annotated[float, typer.Option(help="Pressure noise, fraction of the peak (e.g. 0.002).")] = 0.0,
    thrust_noise: Annotated[float, typer.Option(help="Thrust noise, fraction of the peak.")] = 0.0,
    process_noise: Annotated[float, typer.Option(help="Process noise of the SDE (relative); 0 = ODE.")] = 0.0,
    seed: Annotated[Optional[int], typer.Option(help="Random seed.")] = None,
    solver: Annotated[str, typer.Option(help="ode or self-consistent.")] = "ode",
    force: ForceOpt = False,
):
    """Simulate a firing with the LDPM (optionally with a case breach) and write it.

    Example: srbfdp simulate --motor configs/subscale-demo.yaml --out fw.csv --fault port_closure --onset 3 --delay 0.5 --erosion-rate 4mm/s
    """
    from .commands.simulate import simulate_to_file

    spec = None
    if fault is not None or any(v is not None for v in (onset, delay, erosion_rate, initial_radius)):
        spec = {  # checked (a site and an onset, their ranges) by simulate_to_file
            "site": fault, "onset": parse_time(onset, "--onset"),
            "initial_radius": parse_length(initial_radius, "--initial-radius") or 1e-3,
            "delay": parse_time(delay, "--delay"), "erosion_rate": parse_speed(erosion_rate, "--erosion-rate"),
            "erosion_exponent": erosion_exponent,
        }
    sim, m, truth = simulate_to_file(
        motor, out, duration=parse_time(duration, "--duration"), rate=rate, fault=spec,
        pressure_noise=pressure_noise, thrust_noise=thrust_noise, process_noise=process_noise, seed=seed,
        solver=solver, force=force,
    )
    c = _console()
    c.print(f"wrote {out} ({sim.time.size} samples, {sim.time[-1]:.2f} s) and {truth.name}")
    c.print(f"peak pressure {sim.pressure.max() / MPA:.3f} MPa ({sim.pressure.max() / PSI:.0f} psi), "
            f"burnout {sim.burnout_s if sim.burnout_s is None else round(sim.burnout_s, 3)} s, "
            f"max hole area {sim.hole_area.max() * 1e6:.1f} mm^2")
    from .diagnose.ballistics import ballistic_figures, format_ballistics, propellant_mass

    c.print(format_ballistics(ballistic_figures(
        sim.time, sim.pressure, sim.thrust, throat_area_m2=m.nozzle.throat_area,
        propellant_mass_kg=propellant_mass(m), ambient=m.ambient_pressure)), highlight=False)


@app.command()
def export(
    firing: Annotated[Path, typer.Argument(help="Firing file (.csv, .xlsx ...) or a .eng file to write again.")],
    eng: Annotated[Path, typer.Option("--eng", help="RASP .eng file to write.")],
    motor: MotorOpt = None,
    name: Annotated[Optional[str], typer.Option("--name", help="Motor name in the .eng header (one word). Default: the firing's stem.")] = None,
    delays: Annotated[str, typer.Option("--delays", help="Ejection delays in s, '-'-separated (0, 6-10) or P (plugged).")] = "0",
    max_points: Annotated[int, typer.Option("--max-points", help="Most curve points (32 is the classic limit of some simulators).")] = 32,
    propellant_mass: Annotated[Optional[str], typer.Option("--propellant-mass", help="Propellant mass (e.g. 0.353kg). Default: the design's.")] = None,
    total_mass: Annotated[Optional[str], typer.Option("--total-mass", help="Loaded motor mass (e.g. 1.2kg). Default: the propellant mass.")] = None,
    diameter: Annotated[Optional[str], typer.Option("--diameter", help="Motor diameter (e.g. 54mm). Default: the grain's outer diameter.")] = None,
    length: Annotated[Optional[str], typer.Option("--length", help="Motor length (e.g. 300mm). Default: the grain stack's length.")] = None,
    maker: Annotated[str, typer.Option("--maker", help="Maker in the .eng header (one word).")] = "srbfdp",
    force: Annotated[bool, typer.Option("--force", help="Replace a .eng file srbfdp wrote (never one of yours).")] = False,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    sheet: SheetOpt = None,
):
    """Write a firing's thrust curve as a RASP .eng file (measured thrust, or the modelled one without a load cell).

    Example: srbfdp export sample_firings/nominal.csv --eng nominal.eng --name SRB-1 --delays 0
    """
    from .commands.export import export_eng

    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, sheet, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    run = export_eng(
        firing, eng, motor_path=motor, name=name, delays=delays, max_points=max_points, force=force, reader=reader,
        propellant_mass=_parse_quantity(propellant_mass, "mass", "--propellant-mass"),
        total_mass=_parse_quantity(total_mass, "mass", "--total-mass"),
        diameter=parse_length(diameter, "--diameter"), length=parse_length(length, "--length"), maker=maker,
    )
    for note in run.notes:
        print(f"srbfdp: note: {note}", file=sys.stderr)
    print(f"wrote {run.out}: {run.time.size} points, {run.source} thrust, total impulse {run.impulse_written_Ns:.1f} N s "
          f"(trace {run.impulse_trace_Ns:.1f} N s), peak {run.thrust.max():.1f} N")
    if run.ballistics is not None:
        print(run.figures())


@app.command()
def analyze(
    firing: Annotated[Path, typer.Argument(help="Firing file (.csv or .parquet).")],
    motor: MotorOpt = None,
    out: OutDirOpt = None,
    force: ForceOpt = False,
    method: Annotated[Optional[str], typer.Option(help="dynamic or quasi-steady Algorithm C (default dynamic).")] = None,
    options: Annotated[Optional[Path], typer.Option("--options", help="YAML of analysis options (see configs/analysis-defaults.yaml).")] = None,
    calibrate_on: Annotated[Optional[list[Path]], typer.Option("--calibrate-on", help="Nominal firing(s) of the same motor to calibrate on.")] = None,
    calibrate_until: Annotated[Optional[str], typer.Option(help="Calibrate on this firing's own start, up to TIME.")] = None,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    sheet: SheetOpt = None,
    rate: RateOpt = None,
    propellant_mass: Annotated[Optional[str], typer.Option("--propellant-mass", help="Propellant mass for c* and I_sp (e.g. 1.2kg, 350g). Default: the design's.")] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Draw no figures (faster; for CI): tables, summary.json and index.html without images.")] = False,
):
    """Reconstruct the hole area (Algorithm C), find a breach, tell the fault mode, write a report.

    Example: srbfdp analyze sample_firings/forward_breach.csv
    """
    from .commands.analyze import analyze as run_analyze

    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, sheet, rate, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    from .commands.analyze import STAGES
    from .commands.display import StageStatus, analyze_stages

    # a transient status line on stderr, only on a terminal: piped output stays clean
    with StageStatus("analyze", STAGES, expected=analyze_stages(plots=not no_plots)) as stages:
        run = run_analyze(
            firing, motor_path=motor, out=out, force=force, method=method, calibrate_on=calibrate_on,
            calibrate_until=parse_time(calibrate_until, "--calibrate-until"), reader=reader, progress=stages,
            options_path=options, propellant_mass=_parse_quantity(propellant_mass, "mass", "--propellant-mass"),
            plots=not no_plots, plot_process=True,
        )
    from .commands.display import print_analysis

    print_analysis(run, _console())


@app.command()
def batch(
    directory: Annotated[Path, typer.Argument(help="Folder of firings (searched recursively), each with its design beside it.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Reports and batch_summary.csv/.json go here.")] = Path("reports"),
    motor: Annotated[Optional[Path], typer.Option("--motor", "-m", help="Design for every firing that has none beside it (a design beside a firing wins).")] = None,
    jobs: Annotated[Optional[int], typer.Option("--jobs", "-j", help="Parallel processes (or dask workers). Default: the cores.")] = None,
    fail_on: Annotated[str, typer.Option("--fail-on", help="breach: exit 3 on a breach (4 on a failed firing); error: exit 4 on a failed firing; never.")] = "never",
    force: Annotated[bool, typer.Option("--force", help="Analyse again even firings whose inputs did not change.")] = False,
    executor: Annotated[str, typer.Option(help="local (processes) or dask (needs the dask extra).")] = "local",
    scheduler: Annotated[Optional[str], typer.Option(help="dask.distributed scheduler address, e.g. tcp://host:8786 (implies --executor dask).")] = None,
    method: Annotated[Optional[str], typer.Option(help="dynamic or quasi-steady Algorithm C (default dynamic).")] = None,
    options: Annotated[Optional[Path], typer.Option("--options", help="YAML of analysis options (see configs/analysis-defaults.yaml).")] = None,
    calibrate_until: Annotated[Optional[str], typer.Option(help="Calibrate each firing on its own start, up to TIME.")] = None,
    timeout: Annotated[Optional[str], typer.Option("--timeout", help="Time limit of one firing (30s, 5min); a firing over it is stopped and fails. Default: none.")] = None,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Draw no figures (faster): each report without images.")] = False,
):
    """Analyse every firing under DIR in parallel; one report each, batch_summary.csv/.json, CI exit codes.

    Each firing runs in a worker process: one that crashes or is killed (out of memory) fails
    only its firing, after one retry; the others go on.

    Example: srbfdp batch campaign/ --jobs 4 --out reports --fail-on breach
    """
    from .commands.batch.display import BatchProgress, render_table, summary_line
    from .commands.batch.run import check_fail_on, exit_code, run_batch

    mode = check_fail_on(fail_on)
    limit = parse_time(timeout, "--timeout")
    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, None, despike, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    try:
        with BatchProgress() as shown:
            run = run_batch(
                directory, out=out, jobs=jobs, executor=executor, scheduler=scheduler, force=force, method=method,
                calibrate_until=parse_time(calibrate_until, "--calibrate-until"), reader=reader, options_path=options,
                on_start=shown.start, on_row=shown.row, timeout=limit, plots=not no_plots, motor=motor,
            )
    except KeyboardInterrupt:  # typer turns it into a silent Exit(130): say it here, once
        print("srbfdp: interrupted; the batch's workers were stopped", file=sys.stderr)
        raise typer.Exit(130) from None
    _console().print(render_table(run))
    print(summary_line(run))
    code = exit_code(run.rows, mode)
    if code:
        raise typer.Exit(code)


@app.command()
def track(
    firing: Annotated[Path, typer.Argument(help="Firing file (.csv or .parquet), uniformly sampled.")],
    motor: MotorOpt = None,
    window: Annotated[str, typer.Option(help="Window length (e.g. 0.1s, 100ms).")] = "0.1s",
    out: OutDirOpt = None,
    force: ForceOpt = False,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    sheet: SheetOpt = None,
    rate: RateOpt = None,
    resample: Annotated[bool, typer.Option("--resample", help="Interpolate an irregularly sampled trace onto its median step first.")] = False,
):
    """Follow the effective throat area and the noise intensity window by window; find abrupt changes.

    Example: srbfdp track sim.csv --motor configs/subscale-demo.yaml --window 0.1s --out reports/sim-track
    """
    import numpy as np

    from .commands.track import run_track

    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, sheet, rate, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    run = run_track(firing, motor_path=motor, out=out, window=parse_time(window, "--window"), force=force, reader=reader,
                    resample=resample)
    r = run.result
    ch = ", ".join(f"{t:.3f} s" for t in r.changes) or "none"
    _console().print(f"{r.time.size} windows of {r.window:g} s, step {r.step * 1e3:.3g} ms x{r.decimation}; "
                     f"median s_et {float(np.median(r.area)) * 1e6:.2f} mm^2; changes: {ch}; report {run.report}")


@app.command()
def calibrate(
    firings: Annotated[list[Path], typer.Argument(help="Nominal firing file(s) of the same motor.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Calibrated design to write (.yaml).")],
    motor: Annotated[Optional[Path], typer.Option("--motor", "-m", help="Motor design to calibrate (.yaml or .ric). Default: the design beside the first firing.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing design file.")] = False,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    allow_anomalous: Annotated[bool, typer.Option("--allow-anomalous", help="Use firings that show a breach or another anomaly (refused otherwise), with a warning.")] = False,
):
    """Learn c*, a_ref (and a_ref*c*), the nozzle ablation speed and the noise intensity from nominal firings.

    Example: srbfdp calibrate nominal1.csv nominal2.csv --motor configs/subscale-demo.yaml --out calibrated.yaml
    """
    from .commands.calibrate import run_calibrate

    import warnings

    from .diagnose.screen import AnomalousFiringWarning

    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AnomalousFiringWarning)
        run = run_calibrate(firings, motor_path=motor, out=out, force=force, reader=reader,
                            allow_anomalous=allow_anomalous)
    for w in caught:  # one loud line each on stderr; other warnings go on as Python shows them
        if issubclass(w.category, AnomalousFiringWarning):
            print(f"srbfdp: WARNING: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    print(run.text)
    print(f"wrote {run.out}")


@app.command()
def characterize(
    firings: Annotated[list[Path], typer.Argument(help="Firing file(s) of one grain (several throats for the web method).")],
    motor: MotorOpt = None,
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Design to write with the fitted law (.yaml); LAW.png beside it.")] = None,
    force: ForceOpt = False,
    method: Annotated[str, typer.Option(help="auto, web (w / t_b against mean p), mass-balance, single-firing.")] = "auto",
    cstar: Annotated[str, typer.Option("--cstar", help="c* of the mass balance: web (web constraint) or design.")] = "web",
    bins: Annotated[int, typer.Option(help="Pressure bins per firing for the mass-balance methods.")] = 8,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
):
    """Fit the burn-rate law r = a p^n from firings (web over burn time, or the mass balance) and write it into a design.

    Example: srbfdp characterize fire1.csv fire2.csv fire3.csv --motor grain.yaml --out law.yaml
    """
    from .commands.characterize import run_characterize
    from .commands.display import print_characterization

    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    run = run_characterize(firings, motor_path=motor, out=out, force=force, reader=reader, method=method,
                           cstar=cstar, bins=bins)
    print_characterization(run, _console())


@app.command()
def predict(
    firing: Annotated[Path, typer.Argument(help="Firing file (.csv or .parquet).")],
    motor: MotorOpt = None,
    at: Annotated[Optional[str], typer.Option(help="Use the data up to TIME only (default: all); a list 3,3.5,4 for a series.")] = None,
    horizon: Annotated[Optional[str], typer.Option(help="Predict DURATION past --at (e.g. 3s).")] = None,
    to: Annotated[Optional[str], typer.Option(help="Predict up to TIME on the firing's clock (e.g. 8s).")] = None,
    model: Annotated[str, typer.Option(help="auto, polynomial, disk_edge or circular.")] = "auto",
    samples: Annotated[int, typer.Option(help="Posterior samples carried forward.")] = 1000,
    replay: Annotated[Optional[str], typer.Option(help="Cut-offs every STEP from the onset (a series; e.g. 0.5s).")] = None,
    out: OutDirOpt = None,
    force: ForceOpt = False,
    time_col: TimeColOpt = None, pressure_col: PressureColOpt = None, thrust_col: ThrustColOpt = None,
    time_unit: TimeUnitOpt = None, pressure_unit: PressureUnitOpt = None, thrust_unit: ThrustUnitOpt = None,
    pressure_gauge: GaugeOpt = False, thrust_file: ThrustFileOpt = None, despike: DespikeOpt = False,
    pressure_columns: PressureColumnsOpt = None, thrust_columns: ThrustColumnsOpt = None,
    sheet: SheetOpt = None,
    rate: RateOpt = None,
):
    """Predict hole area, pressure and thrust from the data up to --at; score it where the data go on.

    Example: srbfdp predict sample_firings/forward_breach.csv --at 5s --to 8s
    """
    from .commands.predict import run_predict

    at_list = None
    at_s = None
    if at is not None and "," in at:
        at_list = [parse_time(a.strip(), "--at") for a in at.split(",") if a.strip()]
    else:
        at_s = parse_time(at, "--at")
    reader = _reader(time_col, pressure_col, thrust_col, time_unit, pressure_unit, thrust_unit, pressure_gauge, thrust_file, despike, sheet, rate, pressure_columns=pressure_columns, thrust_columns=thrust_columns)
    run = run_predict(firing, motor_path=motor, at=at_s, horizon=parse_time(horizon, "--horizon"), to=parse_time(to, "--to"),
                      model=model, samples=samples, out=out, force=force, reader=reader,
                      replay=parse_time(replay, "--replay"), at_list=at_list, side_process=True)
    from .commands.display import print_prediction

    print_prediction(run, _console())


class _Stages:
    """A rich status line that names the stage of a long analysis (only for big files)."""

    def __init__(self, path: Path):
        self.big = path.exists() and path.stat().st_size > 5_000_000 and sys.stderr.isatty()
        self.status = None

    def __enter__(self):
        if self.big:
            self.status = _console(stderr=True).status("starting")
            self.status.__enter__()
        return self

    def __call__(self, stage: str):
        if self.status is not None:
            self.status.update(stage)

    def __exit__(self, *exc):
        if self.status is not None:
            self.status.__exit__(*exc)
        return False


def _click_exceptions() -> tuple[tuple[type, ...], tuple[type, ...]]:
    """(usage errors, aborts) of click and of the copy of click that typer >= 0.2x vendors."""
    usage: list[type] = []
    aborts: list[type] = [typer.Abort]
    try:  # the public click, when installed (typer < 0.2x depends on it)
        import click
    except ImportError:
        pass
    else:
        usage.append(click.ClickException)
        aborts.append(click.exceptions.Abort)
    try:
        from typer._click import exceptions as vendored
    except ImportError:  # typer on the public click
        pass
    else:
        usage.append(vendored.ClickException)
        aborts.extend(c for c in (getattr(vendored, "Abort", None),) if c is not None)
    return tuple(usage), tuple(aborts)


class Terminated(BaseException):
    """SIGTERM, raised where the process is so that every writer's clean-up runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _install_sigterm() -> None:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)


#: The flag of each quantity a domain error names, per command: the core and the commands layer
#: speak of quantities (``field="cut-off time"``), the user typed flags (``--at``). The one place
#: that maps one to the other; a field not listed here (a column, a design key, a flag the commands
#: layer names itself) is shown as it is (docs/cli.md, 'Errors and exit codes').
FLAGS: dict[str, dict[str, str]] = {
    "simulate": {
        "fault site": "--fault", "fault": "--fault", "onset": "--onset", "initial radius": "--initial-radius",
        "heating delay": "--delay", "erosion rate": "--erosion-rate", "erosion exponent": "--erosion-exponent",
        "sampling rate": "--rate", "duration": "--duration", "pressure noise": "--pressure-noise",
        "thrust noise": "--thrust-noise", "process noise": "--process-noise", "solver": "--solver",
    },
    "analyze": {"analysis method": "--method", "calibration end": "--calibrate-until"},
    "batch": {"analysis method": "--method", "calibration end": "--calibrate-until", "design": "--motor"},
    "track": {"window": "--window", "resample": "--resample"},
    "predict": {
        "cut-off time": "--at", "horizon": "--horizon", "forecast end": "--to", "growth model": "--model",
        "samples": "--samples", "replay step": "--replay",
    },
}


def error_line(exc: SrbfdpError, command: str | None) -> str:
    """The one line a domain error prints: its field as the flag of ``command`` (:data:`FLAGS`)."""
    flag = FLAGS.get(command or "", {}).get(exc.field or "")
    shown = exc if flag is None else SrbfdpError(exc.message, source=exc.source, field=flag)
    return " ".join(shown.one_line().splitlines())  # one line, whatever a file name or key holds


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app and map errors to exit codes (the one place that does).

    SIGINT and SIGTERM unwind like an exception, so temporary files and folders are removed and
    nothing half-written is left; the command ends with one line and exit 130 or 143.
    """
    _install_sigterm()
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    if debug:  # a root option, accepted anywhere on the line (``srbfdp analyze f.csv --debug``)
        args = ["--debug"] + [a for a in args if a != "--debug"]
    try:
        rv = app(args=args, prog_name="srbfdp", standalone_mode=False)
    except SrbfdpError as exc:
        if debug:
            raise
        command = next((a for a in args if not a.startswith("-")), None)  # root options take no value
        print(f"srbfdp: error: {error_line(exc, command)}", file=sys.stderr)
        return exc.exit_code
    except typer.Exit as exc:
        return exc.exit_code
    except SystemExit as exc:  # click may raise it for --help
        return int(exc.code or 0)
    except KeyboardInterrupt:
        print("srbfdp: interrupted; nothing half-written was left", file=sys.stderr)
        return 130
    except Terminated:
        print("srbfdp: terminated; nothing half-written was left", file=sys.stderr)
        return 143
    except PermissionError as exc:  # an output (or input) the user may not write or read: usage, not a bug
        if debug:
            raise
        print(f"srbfdp: error: {exc.filename or ''}: permission denied; choose another --out folder", file=sys.stderr)
        return 2
    except Exception as exc:  # click usage errors and the unexpected
        usage, aborts = _click_exceptions()
        if isinstance(exc, aborts):  # click turns Ctrl-C into an Abort
            print("srbfdp: interrupted; nothing half-written was left", file=sys.stderr)
            return 130
        if isinstance(exc, usage):
            if type(exc).__name__ == "NoArgsIsHelpError":  # plain ``srbfdp``: the help, as written
                print(exc.format_message(), file=sys.stderr)
                return int(getattr(exc, "exit_code", 2))
            if debug:
                raise
            msg = " ".join(exc.format_message().split())
            print(f"srbfdp: error: {msg}", file=sys.stderr)
            return int(getattr(exc, "exit_code", 2))
        if debug:
            raise
        print(f"srbfdp: internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)", file=sys.stderr)
        return 1
    # without standalone mode click returns what ``typer.Exit(code)`` carried (batch: 3, 4)
    return rv if isinstance(rv, int) and not isinstance(rv, bool) else 0


def _children_or_threads_left() -> bool:
    """True when a worker process or a non-daemon thread is still alive: then the interpreter's
    own shutdown must run (it joins them); a plain command has neither by the time it returns."""
    import threading

    mp = sys.modules.get("multiprocessing")
    if mp is not None and mp.active_children():
        return True
    return any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread())


def run() -> None:
    """Console entry point (``srbfdp``): :func:`main`, then a fast exit.

    Every file a command writes is closed and renamed into place before :func:`main` returns, so
    what is left is the interpreter's teardown of its modules and arrays: 0.5-0.7 s after an
    ``analyze`` with matplotlib, pandas and scipy loaded, a tenth of the whole run on a 1.2 M-row
    firing. The streams are flushed and the process ends with ``os._exit``; when a worker process
    or thread is still alive, or a profiler or tracer is attached, the normal exit runs instead.
    """
    code = main()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (``srbfdp ... | head``): nothing left to say
            pass
    if _children_or_threads_left() or sys.gettrace() is not None or sys.getprofile() is not None:
        sys.exit(code)  # a profiler, coverage or a debugger writes its results at a normal exit
    import os

    os._exit(code)


if __name__ == "__main__":
    run()
