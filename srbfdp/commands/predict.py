"""``srbfdp predict``: read a firing and its design, predict from the data up to each cut-off,
score the prediction where the data go on, and write the report (docs/cli.md, 'predict').

The prediction itself is :func:`srbfdp.prognose.predict.predict_series` (pure); this module
checks the options against the limits, reads and writes.
"""

from __future__ import annotations

import math
import time as _time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OptionError
from ..io.limits import (
    MAX_CUTOFFS,
    MAX_HORIZON_S,
    MAX_SAMPLES,
    check_count,
    check_forecast_budget,
)
from ..prognose.forecast import forecast
from ..prognose.predict import (
    PredictionSeries,
    check_request,
    predict_series,
    replay_cutoffs,
)
from ..report.prognosis import write_prediction_report
from .common import beside_design, check_target, default_report_dir, load_motor, read

__all__ = ["PredictRun", "run_predict"]


@dataclass(frozen=True)
class PredictRun:
    """What ``srbfdp predict`` did: the predictions, where the report went and how long it took."""

    series: PredictionSeries
    report: Path | None = None
    timings: dict[str, float] = field(default_factory=dict)
    side_analyses: int = 0  # the cut-offs whose data the side process analysed


def run_predict(firing_path, motor_path=None, at=None, horizon=None, to=None, model="auto", samples=1000, out=None,
                force=False, reader=None, replay=None, at_list=None, *, write: bool = True, seed: int | None = 0,
                compare: bool = True, side_process: bool = False) -> PredictRun:
    """``srbfdp predict``: read, predict from the data up to ``at`` (or each of ``at_list``, or
    every ``replay`` seconds), score where the data continue, write the report folder.

    ``side_process`` (the CLI's choice on two cores or more): with several cut-offs, a second
    process (:mod:`srbfdp.numerics.side_process`), started before the firing is read, analyses every
    cut-off's data but the first's while this one fits and forecasts; the predictions are the same either way."""
    tt = _time.perf_counter()
    out_dir = Path(out) if out is not None else default_report_dir(firing_path, "predict")
    check_request(model=model, horizon=horizon, to=to)  # the prediction's own rules, before any reading
    if replay is not None and (at is not None or at_list):
        raise OptionError("give either a replay step or cut-off times, not both", field="replay step")
    # bounded work: the limits of srbfdp.io.limits, checked before anything is read or allocated
    samples = check_count(samples, field="samples", lo=10, hi=MAX_SAMPLES, error=OptionError)
    for what, value in (("horizon", horizon), ("forecast end", to), ("replay step", replay)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise OptionError(f"must be a finite time, got {value!r}", field=what)
    for what, value in (("horizon", horizon), ("replay step", replay)):
        if value is not None and not value > 0:
            raise OptionError(f"must be positive, got {value!r}", field=what)
    step = forecast.__kwdefaults__["dt"]  # the forecast's time step [s]
    if horizon is not None:
        if horizon > MAX_HORIZON_S:
            raise OptionError(f"{horizon:g} s is longer than the limit of {MAX_HORIZON_S:g} s", field="horizon")
        check_forecast_budget(samples, horizon, step, field="samples", error=OptionError)
    mpath = Path(motor_path) if motor_path else beside_design(firing_path)
    if write:
        check_target(out_dir, force, "predict", inputs=[firing_path, mpath, getattr(reader, "thrust_path", None)])
    several = replay is not None or len(at_list or ()) > 1
    from ..numerics.side_process import SideProcess, on_second_core

    with on_second_core(side_process and several, lambda: SideProcess(preload=("srbfdp.diagnose.analysis",))) as side:
        motor = load_motor(mpath)
        firing = read(firing_path, reader, motor.ambient_pressure)
        if to is not None:  # the span past the earliest cut-off, now that the data's clock is known
            first = (float(firing.time[0]) if replay is not None else min(at_list) if at_list
                     else float(firing.time[-1]) if at is None else float(at))
            if to - first > MAX_HORIZON_S:
                raise OptionError(f"{to:g} s is {to - first:g} s past the cut-off ({first:g} s), longer than the limit "
                                  f"of {MAX_HORIZON_S:g} s", field="forecast end")
            if to > first:
                check_forecast_budget(samples, to - first, step, field="samples", error=OptionError)
        if replay is not None:
            span = (float(firing.time[-1]) if to is None else min(float(to), float(firing.time[-1]))) - float(firing.time[0])
            if span / replay > MAX_CUTOFFS:
                raise OptionError(f"steps of {replay:g} s over {span:g} s of data give more than {MAX_CUTOFFS} cut-offs; "
                                  "choose a longer step", field="replay step")
        timings = {"read_s": _time.perf_counter() - tt}
        full = None
        need_full = replay is not None or (at is not None and at < firing.time[-1] - 1e-9) or bool(at_list)
        if need_full:
            from ..diagnose.analysis import analyze_firing

            full = analyze_firing(firing, motor)
        cuts: list[float | None]
        if replay is not None:
            cuts = replay_cutoffs(firing, full, float(replay), to)
        elif at_list:
            cuts = sorted(float(a) for a in at_list)
        else:
            cuts = [at]
        with _progress_bar(len(cuts) if len(cuts) > 1 else 0) as advance:
            series = predict_series(firing, motor, cuts, to=to, horizon=horizon, model=model, samples=samples, seed=seed,
                                    compare=compare, full=full, progress=advance,
                                    analyse_elsewhere=None if side is None else _elsewhere(side))
        timings["predict_s"] = _time.perf_counter() - tt - timings["read_s"]
        report = None
        if write:
            report = write_prediction_report(series, out_dir, force=force, timings=timings,
                                             inputs={"firing": str(firing_path), "motor": str(mpath), "at_s": at,
                                                     "at_list_s": at_list, "replay_s": replay, "horizon_s": horizon,
                                                     "to_s": to, "model": model, "samples": samples,
                                                     "reader": reader.as_dict() if reader is not None else {}})
        return PredictRun(series=series, report=report, timings=timings, side_analyses=0 if side is None else side.ran)


def _elsewhere(side):
    """The ``analyse_elsewhere`` hook of :func:`~srbfdp.prognose.predict.predict_series`."""
    from ..diagnose.analysis import analyze_firing

    return lambda cut, motor, options: side.submit(analyze_firing, cut, motor, options)


@contextmanager
def _progress_bar(n: int):
    """A rich progress bar on stderr over ``n`` cut-offs (none for one cut-off); yields the
    ``progress(i, n)`` callback of :func:`srbfdp.prognose.predict.predict_series`."""
    if n < 2:
        yield None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    with Progress(TextColumn("predict: cut-offs"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("cut-offs", total=n)
        yield lambda i, total: bar.update(task, completed=i)
