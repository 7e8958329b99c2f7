"""``srbfdp export``: a firing's thrust curve as a RASP ``.eng`` file for flight simulators.

The measured thrust; without a load cell (no thrust column, or one that reads exactly 0), the
modelled axial thrust of the analysis (F_N + F_h, docs/model.md). A ``.eng`` input is read back as
a thrust-only firing and written again (a round trip). The written curve's ballistic figures
(total impulse and class, burn time by the tangent bisector on the thrust, action time, average
and peak thrust, I_sp on the header's propellant mass: :func:`srbfdp.diagnose.ballistics.ballistic_figures`
without a pressure) go into its comments and :attr:`ExportRun.ballistics`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FiringFileError, OptionError
from ..io.eng import DEFAULT_MAX_POINTS, EngHeader, eng_curve, format_eng, parse_eng, read_eng
from ..numerics.sampling import trapezoid
from .common import ReaderOptions, beside_design, firing_stem, load_motor, read

__all__ = ["ExportRun", "export_eng"]

@dataclass(frozen=True)
class ExportRun:
    out: Path
    header: EngHeader
    time: np.ndarray  # written points [s]
    thrust: np.ndarray  # [N]
    source: str  # measured | model | eng
    impulse_trace_Ns: float
    impulse_written_Ns: float
    notes: tuple[str, ...] = ()
    #: the ballistic figures of the written curve, a thrust-only firing (srbfdp.diagnose.ballistics)
    ballistics: object = None

    def figures(self) -> str:
        """One line with the curve's figures: impulse and class, burn and action time, thrust."""
        return _figures_line(self.ballistics)


def _figures_line(b) -> str:
    if b is None:
        return ""

    def num(v, fmt):
        return "n/a" if v is None else format(v, fmt)

    cls = "n/a" if b.motor_class is None else (
        b.motor_class if b.class_percent is None else f"{b.class_percent:.0f} % {b.motor_class}")
    return (f"total impulse {num(b.total_impulse_Ns, '.1f')} N s (class {cls}), burn time "
            f"{num(b.burn_time_s, '.3f')} s, action time {num(b.action_time_s, '.3f')} s, F avg/max "
            f"{num(b.average_thrust_N, '.4g')}/{num(b.max_thrust_N, '.4g')} N, Isp {num(b.delivered_isp_s, '.1f')} s")


def _positive(value, option: str) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise OptionError(f"must be a positive number, got {value!r}", field=option)
    return v


def export_eng(
    firing_path: str | Path,
    out: str | Path,
    *,
    motor_path: str | Path | None = None,
    name: str | None = None,
    delays: str = "0",
    max_points: int = DEFAULT_MAX_POINTS,
    force: bool = False,
    reader: ReaderOptions | None = None,
    propellant_mass: float | None = None,
    total_mass: float | None = None,
    diameter: float | None = None,
    length: float | None = None,
    maker: str = "srbfdp",
) -> ExportRun:
    """Write ``firing_path``'s thrust as a ``.eng`` file at ``out`` (lengths in m, masses in kg)."""
    from ..io.outputs import check_output_path, write_file_atomically

    fp = Path(firing_path)
    if not (fp.exists() or fp.is_symlink()):
        raise FiringFileError("firing file not found; check the path", source=str(fp))
    if max_points < 3:
        raise OptionError(f"must be at least 3, got {max_points}", field="--max-points")
    for v, opt in ((propellant_mass, "--propellant-mass"), (total_mass, "--total-mass"),
                   (diameter, "--diameter"), (length, "--length")):
        _positive(v, opt)
    outp = Path(out)
    if outp.suffix.lower() != ".eng":
        raise OptionError(f"--eng {out!s}: the file name must end in .eng", field="--eng")
    check_output_path(outp, inputs=[fp, motor_path], what="--eng", folder=False)
    notes: list[str] = []
    if fp.suffix.lower() == ".eng":
        h, t, f = read_eng(fp)
        src = "eng"
        base = h
    else:
        mpath = Path(motor_path) if motor_path else beside_design(fp)
        motor = load_motor(mpath)
        firing = read(fp, reader, motor.ambient_pressure)
        t = firing.time
        f = firing.thrust
        src = "measured"
        if f is None or not np.any(f != 0):
            from .analyze import analyze

            run = analyze(fp, motor_path=mpath, reader=reader, write=False)
            t, f = run.result.thrust.time, run.result.thrust.axial_model
            src = "model"
            notes.append("no load-cell thrust in the firing: the modelled axial thrust of the analysis "
                         "(F_N + F_h) is written")
        from ..diagnose.ballistics import grain_cylinders, propellant_mass as design_mass

        cyl = grain_cylinders(motor)  # the grains' outer diameter and length [m]
        dia = 1e3 * max(d for d, _ in cyl) if cyl else 0.0
        glen = 1e3 * sum(L for _, L in cyl) if cyl else 0.0
        if not cyl and not (diameter and length):
            notes.append("the design gives no grain outer diameter and length: give --diameter and --length")
        mp = design_mass(motor)
        base = EngHeader(re.sub(r"[^A-Za-z0-9_.\-+]", "_", firing_stem(fp)) or "motor", dia, glen, "0", mp, mp,
                         maker)
    mp = propellant_mass or base.propellant_mass_kg
    header = EngHeader(
        name=name or base.name,
        diameter_mm=diameter * 1e3 if diameter else base.diameter_mm,
        length_mm=length * 1e3 if length else base.length_mm,
        delays=str(delays),
        propellant_mass_kg=mp,
        total_mass_kg=total_mass or (base.total_mass_kg if src == "eng" else mp),
        maker=maker if src != "eng" or maker != "srbfdp" else base.maker,
    )
    if src != "eng" and not total_mass:
        notes.append("total mass taken as the propellant mass (the hardware mass is not in the design): "
                     "give --total-mass")
    pt, pf = eng_curve(t, f, max_points=max_points)
    trace_I = trapezoid(np.clip(np.asarray(f, float), 0, None), t)
    written_I = trapezoid(np.concatenate(([0.0], pf)), np.concatenate(([0.0], pt)))
    from ..diagnose.ballistics import ballistic_figures

    # the figures of the curve as a simulator reads it: a thrust-only firing from (0, 0), the
    # times on the thrust (no pressure), I_sp on the header's propellant mass; on the header and
    # points as written (to the format's precision), as a reader of the file gets them
    wh, wt, wf = parse_eng(format_eng(header, pt, pf), str(outp))
    figures = ballistic_figures(wt, None, wf, propellant_mass_kg=wh.propellant_mass_kg, thrust_source=src)
    comments = (f"{header.name}: thrust curve written by srbfdp export from {fp.name} ({src} thrust)",
                f"{pt.size} points; total impulse {written_I:.1f} N s; peak {pf.max():.1f} N",
                _figures_line(figures),
                *(notes if src != "eng" else ()))
    text = format_eng(header, pt, pf, comments)
    write_file_atomically(outp, lambda tmp: tmp.write_text(text, encoding="utf-8"), force=force,
                          command="export", what="--eng")
    return ExportRun(out=outp, header=header, time=pt, thrust=pf, source=src, impulse_trace_Ns=trace_I,
                     impulse_written_Ns=written_I, notes=tuple(notes), ballistics=figures)
