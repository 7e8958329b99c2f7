"""What the commands print on the screen (rich): the CLI calls these after a command returns."""

from __future__ import annotations

from pathlib import Path

from ..units import IN2, LBF, MPA  # numpy only where a table needs it: the CLI imports this module early


class StageStatus:
    """A transient rich status line on stderr naming the stage a long command is in, with the
    time it started: ``analyze 2/6: analysing: hole area, breach, fault mode (from 1.8 s)``.

    Used as the ``progress(stage)`` hook of :func:`srbfdp.commands.analyze.analyze` (``labels``
    maps its stage keys to the text shown; an unknown key is shown as it is). Shown only when
    stderr is a terminal (``enabled`` None) or ``enabled`` is True: piped or redirected output gets
    nothing, so logs and machine-read output stay clean; the line is erased when the command ends.
    """

    def __init__(self, command: str, labels: dict[str, str], *, expected: list[str] | None = None,
                 enabled: bool | None = None, stream=None):
        import sys

        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else enabled
        self.command = command
        self.labels = labels
        self.expected = list(expected if expected is not None else labels)
        self.seen: list[str] = []
        self._status = None
        self._spinner = None
        self._t0 = 0.0

    def __enter__(self):
        import time

        self._t0 = time.perf_counter()
        if self.enabled:
            from rich.console import Console
            from rich.live import Live
            from rich.spinner import Spinner

            console = Console(file=self.stream, highlight=False)
            self._spinner = Spinner("dots", text=f"{self.command}: starting")
            self._status = Live(self._spinner, console=console, transient=True, refresh_per_second=8)
            self._status.__enter__()
        return self

    def __call__(self, stage: str) -> None:
        import time

        self.seen.append(stage)
        if self._status is None:
            return
        k = self.expected.index(stage) + 1 if stage in self.expected else len(self.seen)
        n = max(len(self.expected), k)
        at = time.perf_counter() - self._t0
        self._spinner.update(text=f"{self.command} {k}/{n}: {self.labels.get(stage, stage)} (from {at:.1f} s)")
        self._status.refresh()  # now, not at the next tick of the spinner

    def __exit__(self, *exc):
        if self._status is not None:
            self._status.__exit__(*exc)
            self._status = None
        return False


def analyze_stages(*, plots: bool = True, write: bool = True) -> list[str]:
    """The stage keys :func:`srbfdp.commands.analyze.analyze` reports, in order, for these options."""
    from .analyze import STAGES

    keys = list(STAGES)
    if not plots:
        keys.remove("plots")
    if not write:
        keys = keys[:2]
    return keys


def print_prediction(run, console) -> None:
    """The screen summary of ``predict`` (rich table), notes first-class; ``run`` a
    :class:`~srbfdp.commands.predict.PredictRun`."""
    import numpy as np

    series = run.series
    from rich.table import Table

    t = Table(title=f"srbfdp predict: {Path(series.firing.source).name}", show_header=True)
    for col in ("data to", "horizon", "model", "hole area p05 / p50 / p95 [mm^2]", "pressure p50 [MPa]", "scored"):
        t.add_column(col)
    for p in series.predictions:
        q = p.forecast.at_to()
        ev = p.evaluation or {}
        if ev.get("available"):
            rel = ev.get("relative_error")
            scored = (f"truth {ev['hole_area_truth_m2'] * 1e6:.1f} mm^2, "
                      + (f"error {rel:+.1%}, " if rel is not None else "")
                      + ("inside" if ev["covered_5_95"] else "outside") + " the band")
        else:
            scored = ev.get("reason", "-")
        t.add_row(f"{p.at_s:.3f} s", f"{p.to_s:.3f} s", p.chosen.label if p.chosen is not None else "nominal",
                  f"{q['p05'] * 1e6:.1f} / {q['p50'] * 1e6:.1f} / {q['p95'] * 1e6:.1f}",
                  f"{np.median(p.forecast.pressure_at_to) / MPA:.3f}", scored)
    console.print(t)
    for p in series.predictions:
        for n in p.notes:
            console.print(f"note (cut-off {p.at_s:g} s): {n}")
    m = series.series_metrics
    if m:
        al = m["alpha_lambda"]
        ph = m["prognostic_horizon_s"]
        console.print(f"prognostic metrics (Saxena et al.): alpha-lambda ({al['alpha']:g}, {al['lambda']:g}) "
                      f"{'met' if al['accurate'] else 'not met'}, RA {m['relative_accuracy_at_lambda']:.3f}, "
                      f"PH {'none' if ph is None else f'{ph:.2f} s'}, convergence {m['convergence_s']}")
    if run.report is not None:
        console.print(f"report {run.report}")


def print_analysis(run, c) -> None:
    """The screen summary of ``analyze`` (rich table)."""
    from rich.table import Table

    r = run.result
    b = r.breach
    t = Table(title=f"srbfdp analyze: {Path(r.firing.source).name}", show_header=False)
    t.add_row("motor", f"{r.motor_name}")
    t.add_row("burn", f"ignition {r.ignition_s:.3f} s, web burnout {r.burnout_s:.3f} s")
    if b.detected:
        t.add_row("verdict", f"CASE BREACH at {b.onset_s:.3f} s" + (f" ({b.site})" if b.site else ""))
        t.add_row("max hole area", f"{b.max_hole_area_m2 * 1e6:.1f} mm^2 ({b.max_hole_area_m2 / IN2:.4f} in^2) at {b.time_of_max_s:.2f} s")
    else:
        t.add_row("verdict", "no breach detected")
    t.add_row("fault mode", f"{r.fault_mode}: {r.fault_mode_reason}")
    if r.total_impulse_Ns is not None:
        t.add_row("total impulse", f"{r.total_impulse_Ns:.0f} N s ({r.total_impulse_Ns / LBF:.0f} lbf s)")
    cal = r.calibration
    t.add_row("calibration", f"{cal.source}: burn-rate x{cal.burn_rate_scale:.4f}, flow x{cal.flow_scale:.4f}")
    if cal.baseline is not None:
        b = cal.baseline
        t.add_row("baseline", f"k(R) {b.correction_range[0]:.4f}-{b.correction_range[1]:.4f} over web "
                              f"{b.web_m[0] * 1e3:.1f}-{b.web_m[1] * 1e3:.1f} mm, spread up to {b.spread_max:.2%}")
    if run.report is not None:
        t.add_row("report", str(run.report))
    c.print(t)


def print_characterization(run, console) -> None:
    """The screen summary of ``characterize`` (rich table): a, n with spreads, the points, the piecewise test;
    ``run`` a :class:`~srbfdp.commands.characterize.CharacterizeRun`."""
    from rich.table import Table

    fit = run.fit
    L = fit.law
    t = Table(title=f"srbfdp characterize: {fit.method}" + (f", c* {fit.cstar_source}" if fit.cstar_source != "-" else ""),
              show_header=False)
    t.add_row("a", f"{L.a_mpa:.4g} +- {L.a_mpa_std:.2g} mm/s at MPa^n  (a_ref {L.a_ref * 1e3:.4g} +- "
                   f"{L.a_ref_std * 1e3:.2g} mm/s at {L.p_ref / 1e6:.3f} MPa)")
    t.add_row("n", f"{L.n:.4f} +- {L.n_std:.4f}")
    t.add_row("correlation", f"ln a, n: {L.corr_a_mpa_n:+.3f}  (ln a_ref, n: {L.corr:+.3f})")
    t.add_row("pressure range", f"{fit.pressure_range[0] / 1e6:.3f}-{fit.pressure_range[1] / 1e6:.3f} MPa (absolute), "
                                f"{L.n_points} points, {L.dof} degrees of freedom")
    t.add_row("piecewise", fit.piecewise_reason)
    for s in fit.segments:
        t.add_row("  segment", f"{s.p_min / 1e6:.3f}-{s.p_max / 1e6:.3f} MPa: a {s.a_mpa:.4g} mm/s at MPa^n, "
                               f"n {s.n:.4f} +- {s.n_std:.4f}")
    if run.out is not None:
        t.add_row("design", str(run.out))
    if run.plot is not None:
        t.add_row("plot", str(run.plot))
    console.print(t)
    p = Table(show_header=True, title="points")
    for col in ("firing", "p [MPa]", "r [mm/s]", "weight", "t_b [s]", "c* [m/s]"):
        p.add_column(col)
    for q in fit.points:
        p.add_row(q.source, f"{q.pressure / 1e6:.4f}", f"{q.rate * 1e3:.4f}", f"{q.weight:g}",
                  "-" if q.burn_time_s is None else f"{q.burn_time_s:.3f}", "-" if q.cstar is None else f"{q.cstar:.1f}")
    console.print(p)
    for n in fit.notes:
        console.print(f"note: {n}")
