"""Results are typed and frozen end to end: no assignment after construction, the inputs record
complete at construction, the calibration a typed object turned into the summary dict only by
the report."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from srbfdp.commands.analyze import AnalyzeRun
from srbfdp.commands.batch.run import BatchRun
from srbfdp.commands.calibrate import CalibrateRun
from srbfdp.commands.common import ReaderOptions
from srbfdp.commands.predict import PredictRun
from srbfdp.commands.track import TrackRun
from srbfdp.inference.calibrate import CalibrationPosterior, FiringEvidence
from srbfdp.inference.track import TrackResult
from srbfdp.prognose.forecast import Forecast, StartState
from srbfdp.prognose.predict import Prediction, PredictionSeries
from srbfdp.report.summary import CALIBRATION_MEANING, calibration_summary
from srbfdp.results import (
    AnalysisResult, BaselineInfo, Breach, Calibration, Firing, Reconstruction, ThrustDecomposition,
)

RESULT_TYPES = [
    Firing, Reconstruction, ThrustDecomposition, Breach, BaselineInfo, Calibration, AnalysisResult,
    AnalyzeRun, TrackRun, CalibrateRun, PredictRun, BatchRun, Prediction, PredictionSeries, Forecast, StartState,
    TrackResult, CalibrationPosterior, FiringEvidence,
]

#: The keys of the calibration block as ``Calibration.as_dict()`` wrote them before the redesign.
OLD_KEYS = ["source", "window_s", "burn_rate_scale", "flow_scale", "flow_scale_sigma", "thrust_scale", "meaning", "notes"]
OLD_MEANING = {
    "burn_rate_scale": "factor applied to the design's a_ref (from web / integral of r_b dt)",
    "flow_scale": "nominal s_et/s_t; the design's a*rho_p*c*/s_t product is off by this factor",
    "thrust_scale": "nominal F/(eta C_F p s_t); eta*s_t from thrust vs the design's",
}
OLD_BASELINE_KEYS = ["sources", "web_m", "correction_range", "spread_max", "smoother"]


@pytest.mark.parametrize("cls", RESULT_TYPES, ids=lambda c: c.__name__)
def test_result_type_is_frozen(cls):
    assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen, f"{cls.__name__} must be frozen"
    obj = object.__new__(cls)  # assignment is refused whatever the field values
    for f in dataclasses.fields(cls):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, f.name, None)


def test_calibration_assignment_raises():
    cal = Calibration(source="self", flow_scale=1.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.flow_scale = 2.0  # type: ignore[misc]


@pytest.fixture(scope="module")
def analyzed(small_firing):
    from srbfdp.commands.analyze import analyze

    return analyze(small_firing.csv, write=False, reader=ReaderOptions(despike=True))


def test_analyze_inputs_complete_without_mutation(small_firing, monkeypatch):
    """The core's result is not changed: the command builds a new one with the paths and reader."""
    import srbfdp.diagnose.analysis as analysis
    from srbfdp.commands.analyze import analyze

    seen = []
    core = analysis.analyze_firing

    def spy(*args, **kwargs):
        res = core(*args, **kwargs)
        seen.append((res, dict(res.inputs)))
        return res

    monkeypatch.setattr(analysis, "analyze_firing", spy)
    run = analyze(small_firing.csv, write=False, reader=ReaderOptions(despike=True), inputs={"extra": 1})
    (core_result, core_inputs), = seen
    assert core_result.inputs == core_inputs, "the core's result must not be updated after construction"
    assert run.result is not core_result
    ins = run.result.inputs
    for key in ("method", "calibrate_until_s", "detector_delta", "detector_threshold", "calibrate_on"):
        assert ins[key] == core_inputs[key], key
    assert ins["firing"] == str(small_firing.csv) and ins["motor"] == str(small_firing.design)
    assert ins["reader"] == {"despike": True}, f"got {ins['reader']}"
    assert ins["extra"] == 1 and list(ins)[-1] == "extra", "the caller's entries come last"
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.result.inputs = {}  # type: ignore[misc]


def test_calibration_is_typed_and_its_summary_has_the_old_keys(analyzed):
    cal = analyzed.result.calibration
    assert isinstance(cal, Calibration)
    for name in ("burn_rate_scale", "flow_scale", "flow_scale_sigma", "thrust_scale"):
        assert type(getattr(cal, name)) is float, f"{name} must be a float, got {type(getattr(cal, name))}"
    assert isinstance(cal.source, str) and isinstance(cal.notes, tuple)
    assert isinstance(cal.window_s, tuple) and all(type(x) is float for x in cal.window_s)
    d = calibration_summary(cal)
    assert list(d) == OLD_KEYS, f"got {list(d)}"
    assert d["meaning"] == OLD_MEANING == CALIBRATION_MEANING
    assert d["window_s"] == list(cal.window_s) and d["notes"] == list(cal.notes)
    assert d["flow_scale"] == cal.flow_scale and d["source"] == cal.source
    json.dumps(d, allow_nan=False)


def test_calibration_summary_with_sisters_and_baseline(small_firing):
    """--calibrate-on: the per-firing blocks and the learned baseline follow, as they did."""
    from srbfdp.commands.common import load_motor, read
    from srbfdp.diagnose.analysis import analyze_firing

    motor = load_motor(small_firing.design)
    firing = read(small_firing.csv, None, motor.ambient_pressure)
    res = analyze_firing(firing, motor, nominal=[firing])
    cal = res.calibration
    assert len(cal.per_firing) == 1 and isinstance(cal.per_firing[0], Calibration)
    assert isinstance(cal.baseline, BaselineInfo)
    assert all(type(x) is float for x in (*cal.baseline.web_m, *cal.baseline.correction_range, cal.baseline.spread_max))
    d = calibration_summary(cal)
    assert list(d) == OLD_KEYS + ["per_firing", "baseline"], f"got {list(d)}"
    assert d["window_s"] is None
    assert list(d["per_firing"][0]) == OLD_KEYS
    assert list(d["baseline"]) == OLD_BASELINE_KEYS
    assert d["baseline"]["smoother"] == "cubic smoothing spline, penalty by generalised cross-validation"
    assert d["baseline"]["sources"] == [firing.source]


def test_batch_options_keep_the_reader_frozen(tmp_path, small_firing):
    """The batch passes the ReaderOptions itself; its dict is made only where it is written."""
    from srbfdp.commands.batch.firing import input_hash, options_record

    opts = {"method": None, "calibrate_until": None, "reader": ReaderOptions(despike=True)}
    rec = options_record(opts)
    assert rec == {"method": None, "calibrate_until": None, "reader": {"despike": True}}
    assert opts["reader"] == ReaderOptions(despike=True), "the options must not be changed"
    assert input_hash(small_firing.csv, small_firing.design, opts) == input_hash(small_firing.csv, small_firing.design, rec)


def test_batch_report_inputs(tmp_path, small_firing):
    from srbfdp.commands.batch.firing import analyze_one

    opts = {"method": None, "calibrate_until": None, "reader": ReaderOptions(despike=True)}
    row = analyze_one(str(small_firing.csv), str(small_firing.design), str(tmp_path / "r"), opts)
    assert row["status"] == "ok", row
    s = json.loads((Path(row["report"]) / "summary.json").read_text())
    assert s["inputs"]["reader"] == {"despike": True}
    assert s["inputs"]["input_hash"] == row["input_hash"]
    assert s["inputs"]["batch_options"] == {"method": None, "calibrate_until": None, "reader": {"despike": True}}
