"""analyze's progress: the stages its hook is called with, in order, and the CLI's status line
(only on a terminal; piped output stays clean); and the faster paths of issue 16 against the
reference computations they replace (the same numbers, bit for bit)."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from srbfdp.cli import main
from srbfdp.commands.analyze import STAGES, analyze
from srbfdp.commands.display import StageStatus, analyze_stages

ROOT = Path(__file__).resolve().parents[1]
FIRING = ROOT / "sample_firings" / "nominal.csv"
MOTOR = ROOT / "sample_firings" / "motor.yaml"


def test_hook_sees_every_stage_in_order_and_timings_cover_them(tmp_path):
    seen: list[str] = []
    run = analyze(FIRING, motor_path=MOTOR, out=tmp_path / "r", progress=seen.append, plots=False)
    assert seen == ["reading", "analysis", "tables", "page", "writing"]
    assert seen == analyze_stages(plots=False)
    assert all(s in STAGES for s in seen)
    for key in ("read_s", "analyze_s", "write_s", "tables_s", "page_s", "files_s"):
        assert run.timings[key] >= 0.0, key
    assert "plots_s" not in run.timings  # no plot drawn, no plot stage
    parts = run.timings["tables_s"] + run.timings["page_s"] + run.timings["files_s"]
    assert parts <= run.timings["write_s"]
    assert (tmp_path / "r" / "summary.json").is_file()


def test_hook_without_writing_stops_after_the_analysis():
    seen: list[str] = []
    analyze(FIRING, motor_path=MOTOR, write=False, progress=seen.append)
    assert seen == ["reading", "analysis"] == analyze_stages(write=False)


def test_plot_stage_sits_between_tables_and_page():
    assert analyze_stages() == ["reading", "analysis", "tables", "plots", "page", "writing"]
    assert list(STAGES) == analyze_stages()


class _Terminal(io.StringIO):
    """A stream that says it is a terminal (what rich draws its status line on)."""

    def isatty(self) -> bool:
        return True


def test_status_line_on_a_terminal_names_each_stage_in_order():
    stream = _Terminal()
    with StageStatus("analyze", STAGES, expected=analyze_stages(), stream=stream) as status:
        assert status.enabled
        for stage in analyze_stages():
            status(stage)
    text = stream.getvalue()
    shown = [m.group(1) for m in re.finditer(r"analyze (\d)/6: ", text)]
    assert sorted(set(shown), key=int) == [str(k) for k in range(1, 7)]
    positions = [text.index(STAGES[s]) for s in analyze_stages()]
    assert positions == sorted(positions)  # in order
    assert status.seen == analyze_stages()


def test_status_line_is_silent_when_stderr_is_not_a_terminal():
    stream = io.StringIO()  # isatty() is False
    with StageStatus("analyze", STAGES, stream=stream) as status:
        assert not status.enabled
        status("reading")
        status("analysis")
    assert stream.getvalue() == ""
    assert status.seen == ["reading", "analysis"]


def test_cli_output_stays_clean_when_piped(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["analyze", str(FIRING), "--motor", str(MOTOR), "--out", str(out), "--no-plots"]) == 0
    got = capsys.readouterr()
    assert got.err == ""  # no status line, no spinner, no escape codes
    assert "\x1b[" not in got.out
    assert not any(label in got.out for label in STAGES.values())
    assert "srbfdp analyze: nominal.csv" in got.out
    assert json.loads((out / "summary.json").read_text())["breach"]["detected"] is False


@pytest.mark.parametrize("bad", ["missing.csv"])
def test_cli_failed_input_prints_one_error_line_and_no_status(tmp_path, capsys, bad):
    assert main(["analyze", str(tmp_path / bad), "--motor", str(MOTOR)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("srbfdp: error:")


# ---- the faster paths give the numbers of the computations they replace ---------------------


def _series(rng, n):
    x = np.cumsum(rng.standard_normal(n)) * 0.1 + np.sin(np.arange(n) / 40.0) * rng.uniform(0, 10)
    k = int(rng.integers(0, 12))
    x[rng.integers(0, n, k)] += rng.standard_normal(k) * rng.uniform(0, 30)  # a few spikes
    return np.round(x, int(rng.integers(0, 4)))  # ties, as quantised ADC readings have


def test_savgol_filter_is_scipy_signal_to_rounding():
    signal = pytest.importorskip("scipy.signal")
    from srbfdp.numerics.sampling import savgol_filter

    rng = np.random.default_rng(16)
    for _ in range(150):
        n = int(rng.integers(8, 3000))
        order = int(rng.integers(0, 5))
        window = int(rng.integers(order + 1, min(n, 301) + 1)) | 1
        if window > n:
            window -= 2
        if window <= order:
            continue
        deriv = int(rng.integers(0, 3))
        delta = float(rng.uniform(1e-5, 1.0))
        x = _series(rng, n)
        want = signal.savgol_filter(x, window, order, deriv=deriv, delta=delta, mode="interp")
        got = savgol_filter(x, window, order, deriv=deriv, delta=delta)
        half = window // 2  # the ends are the same polynomial fits, bit for bit
        assert np.array_equal(got[:half], want[:half]) and np.array_equal(got[n - half:], want[n - half:])
        # the interior sums the same products in another order (np.convolve, not ndimage)
        scale = np.max(np.abs(x)) * np.sum(np.abs(signal.savgol_coeffs(window, order, deriv, delta)))
        assert np.max(np.abs(got - want)) <= 1e-13 * scale


def test_gaussian_blur_is_scipy_ndimage_nearest():
    from scipy import ndimage

    from srbfdp.numerics.sampling import gaussian_blur

    rng = np.random.default_rng(7)
    for _ in range(60):
        n = int(rng.integers(1, 2000))
        sigma = float(rng.uniform(0.05, 3.0) * 10 ** rng.uniform(0, 2.5))  # kernels wider than x too
        x = _series(rng, n) if n >= 8 else rng.standard_normal(n)
        want = ndimage.gaussian_filter1d(x, sigma, mode="nearest")
        got = gaussian_blur(x, sigma)
        assert got.shape == want.shape
        assert np.max(np.abs(got - want)) <= 1e-12 * max(np.max(np.abs(x)), 1.0)


def test_robust_peak_is_the_max_of_the_5_sample_running_median():
    from scipy import ndimage

    from srbfdp.numerics.sampling import robust_peak

    rng = np.random.default_rng(5)
    cases = [np.full(50, 3.0), np.r_[np.zeros(20), 9.0, np.zeros(20)], np.r_[1.0, 1, 1, 0, 0, 0, 9, 9],
             np.r_[0.0, 5, 0, 5, 0, 5, 0], np.r_[np.zeros(10), np.inf, np.inf, np.inf, np.zeros(10)],
             np.r_[np.zeros(10), np.nan, 4.0, 4.0, 4.0, np.zeros(10)]]
    cases += [_series(rng, int(rng.integers(5, 400))) for _ in range(300)]
    for x in cases:
        want = float(np.nanmax(ndimage.median_filter(x, size=5, mode="nearest")))
        assert robust_peak(x) == want or (np.isnan(want) and np.isnan(robust_peak(x)))


def test_hampel_with_the_local_mad_only_where_needed_finds_the_same_spikes():
    from scipy import ndimage

    from srbfdp.numerics import hampel as c

    def reference(x):  # both rolling medians in full, as before
        med = ndimage.median_filter(x, size=c.HAMPEL_WINDOW, mode="nearest")
        dev = np.abs(x - med)
        mad = ndimage.median_filter(dev, size=c.HAMPEL_WINDOW, mode="nearest")
        lo, hi = np.percentile(x, [0.5, 99.5])
        noise = 1.4826 * np.median(np.abs(np.diff(x))) / np.sqrt(2.0)
        return dev > np.maximum(c.HAMPEL_K * 1.4826 * mad, max(c.HAMPEL_K_GLOBAL * noise, c.HAMPEL_FLOOR * (hi - lo)))

    rng = np.random.default_rng(7)
    seen = 0
    for k in range(300):
        x = _series(rng, int(rng.integers(c.HAMPEL_WINDOW, 2000)))
        if k % 25 == 0:  # mostly outliers: the full-filter branch
            x = rng.standard_normal(x.size) * (rng.uniform(size=x.size) < 0.3) * 100
        raw = reference(x)
        spikes, med = c.hampel_spikes(x)
        assert np.array_equal(med, ndimage.median_filter(x, size=c.HAMPEL_WINDOW, mode="nearest"))
        assert not (spikes & ~raw).any()  # a spike is a reference outlier (long runs are then dropped)
        starts, lengths = c.true_runs(raw)
        lone = np.zeros(x.size, bool)
        lone[starts[lengths <= c.HAMPEL_MAX_RUN]] = True
        assert np.array_equal(spikes, lone)
        seen += int(spikes.sum())
    assert seen > 100  # the cases do hold spikes


def test_parquet_float_columns_read_by_row_group_equal_pandas(tmp_path):
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from srbfdp.io.tables import read_table

    n = 5003
    rng = np.random.default_rng(3)
    table = pa.table({
        "time_s": np.arange(n) / 1e3,
        "p": pa.array(np.r_[np.nan, rng.random(n - 1)]).cast(pa.float32()),
        "f": pa.array([None if i % 97 == 0 else float(i) for i in range(n)], pa.float64()),
        "count": np.arange(n),
    })
    path = tmp_path / "f.parquet"
    pq.write_table(table, path, row_group_size=700)
    for pick in (["time_s", "p", "f"], ["time_s", "count"]):
        got = read_table(path, columns=lambda names, pick=pick: pick).frame
        assert list(got.columns) == pick
        assert got.equals(pd.read_parquet(path)[pick])
