"""Bad input through the command line (issue 5): every kind gets exit 2, one line, nothing written.

Each bad input goes through ``srbfdp.cli.main([...])``, the one place that maps errors to exit
codes. For every kind: exit code 2, exactly one line on stderr starting with
``srbfdp: error:`` that names the file and the column or field, no traceback, and no report
folder or temporary folder left behind. The repairs the reader makes honestly (short gaps,
semicolon exports with decimal commas, gauge pressure, spikes) must work: exit 0 and a note in
``summary.json``. The reader's own error messages are tested in test_io_firing_bad.py and the
design parser's in test_io_design.py; here the subject is the whole command.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from srbfdp.cli import main
from srbfdp.errors import DesignError, FiringFileError
from srbfdp.io.design_yaml import DesignLoader

# ----------------------------------------------------------------------------- helpers


def run(capsys, *args) -> tuple[int, str, str]:
    """``main(args)`` -> (exit code, stdout, stderr)."""
    rc = main([str(a) for a in args])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def leftovers(root: Path) -> list[str]:
    """Report folders and temporary or aside folders/files anywhere under ``root``."""
    found = []
    for p in root.rglob("*"):
        name = p.name
        if name == "reports" or ".tmp" in name or ".old-" in name:
            found.append(str(p.relative_to(root)))
    return sorted(found)


def assert_one_line_error(rc: int, err: str, *words: str) -> str:
    """Exit 2, one ``srbfdp: error:`` line on stderr, no traceback, with every word in it."""
    assert rc == 2, f"expected exit code 2, got {rc}; stderr: {err!r}"
    assert "Traceback" not in err, f"expected no traceback, got: {err}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected exactly one line on stderr, got {len(lines)}: {err!r}"
    line = lines[0]
    assert line.startswith("srbfdp: error: "), f"expected 'srbfdp: error: ...', got {line!r}"
    for w in words:
        assert w in line, f"expected {w!r} in the error line, got {line!r}"
    return line


def assert_nothing_written(root: Path, out: Path | None = None) -> None:
    left = leftovers(root)
    assert left == [], f"expected no report or temporary folder under {root}, found {left}"
    if out is not None:
        assert not out.exists(), f"expected no report folder at {out}"


def summary_of(report: Path) -> dict:
    path = report / "summary.json"
    assert path.is_file(), f"expected {path} to be written"
    return json.loads(path.read_text(encoding="utf-8"))


@pytest.fixture
def work(tmp_path, monkeypatch):
    """Run in an empty folder, so the default ``reports/<stem>/`` would land here."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


# ----------------------------------------------------------------------------- bad firing files


def _write_csv(frame: pd.DataFrame, path: Path) -> Path:
    frame.to_csv(path, index=False)
    return path


def _text_in_number(f, d):
    g = f.astype({"pressure_Pa": object})
    g.loc[321, "pressure_Pa"] = "ERR"
    return _write_csv(g, d / "text.csv")


def _long_gap(f, d):
    g = f.copy()
    g.loc[600:640, "pressure_Pa"] = np.nan  # 41 samples = 0.2 s at 200 Hz
    return _write_csv(g, d / "gap.csv")


def _all_nan(f, d):
    g = f.copy()
    g["thrust_N"] = np.nan
    return _write_csv(g, d / "allnan.csv")


def _backwards(f, d):
    g = f.copy()
    g.loc[400, "time_s"] = 0.5
    return _write_csv(g, d / "back.csv")


def _repeated(f, d):
    g = f.copy()
    g.loc[400, "time_s"] = g.loc[399, "time_s"]  # same stamp, different pressure
    return _write_csv(g, d / "repeat.csv")


def _no_pressure(f, d):
    return _write_csv(f.rename(columns={"pressure_Pa": "voltage_V"}), d / "nopress.csv")


def _truncated_parquet(f, d):
    path = d / "trunc.parquet"
    f.to_parquet(path, index=False)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path


def _random_bytes(name):
    def build(f, d):
        path = d / name
        path.write_bytes(np.random.default_rng(5).bytes(8192))
        return path

    return build


def _text(name, text):
    def build(f, d):
        path = d / name
        path.write_text(text)
        return path

    return build


def _no_ignition(f, d):
    g = f.copy()
    rng = np.random.default_rng(3)
    g["pressure_Pa"] = 101325.0 + 300.0 * rng.standard_normal(len(g))  # the transducer sees ambient only
    g["thrust_N"] = 2.0 * rng.standard_normal(len(g))
    return _write_csv(g, d / "noign.csv")


BAD_FIRINGS = [
    # id, builder(frame, folder) -> path, words the one line must hold
    ("missing", lambda f, d: d / "absent.csv", ["absent.csv", "not found"]),
    ("empty", _text("empty.csv", ""), ["empty.csv", "empty"]),
    ("header-only", _text("header.csv", "time_s,pressure_Pa,thrust_N\n"), ["header.csv", "only a header"]),
    ("no-pressure-column", _no_pressure, ["nopress.csv", "pressure", "voltage_V", "--pressure-col"]),
    ("text-in-number", _text_in_number, ["text.csv", "pressure_Pa", "'ERR'", "data row 322"]),
    ("long-nan-gap", _long_gap, ["gap.csv", "pressure_Pa", "41 samples", "gap"]),
    ("all-nan-channel", _all_nan, ["allnan.csv", "thrust_N", "no numbers"]),
    ("time-backwards", _backwards, ["back.csv", "time_s", "backwards", "data row 401"]),
    ("repeated-time", _repeated, ["repeat.csv", "time_s", "repeated time stamp", "data row 401"]),
    ("truncated-parquet", _truncated_parquet, ["trunc.parquet", "Parquet"]),
    ("random-bytes-csv", _random_bytes("junk.csv"), ["junk.csv"]),
    ("random-bytes-parquet", _random_bytes("junk.parquet"), ["junk.parquet", "Parquet"]),
    ("no-ignition", _no_ignition, ["noign.csv", "pressure_Pa", "no ignition"]),
]


@pytest.mark.parametrize("builder, words", [b[1:] for b in BAD_FIRINGS], ids=[b[0] for b in BAD_FIRINGS])
def test_bad_firing_file(capsys, work, small_firing, demo_design, builder, words):
    path = builder(small_firing.frame, work)
    rc, _, err = run(capsys, "analyze", path, "--motor", demo_design)
    assert_one_line_error(rc, err, *words)
    assert_nothing_written(work)


def test_pressure_unit_that_does_not_convert(capsys, work, copy_firing):
    path = copy_firing("firing.csv")
    rc, _, err = run(capsys, "analyze", path, "--pressure-unit", "kg")
    assert_one_line_error(rc, err, "firing.csv", "--pressure-unit", "'kg'", "pressure unit")
    assert_nothing_written(work)


def test_no_design_beside_the_firing(capsys, work, small_firing):
    path = _write_csv(small_firing.frame, work / "lonely.csv")
    rc, _, err = run(capsys, "analyze", path)
    assert_one_line_error(rc, err, "lonely.csv", "no design found", "--motor")
    assert_nothing_written(work)


def test_bad_design_through_analyze(capsys, work, copy_firing):
    path = copy_firing("firing.csv")
    bad = work / "typo.yaml"
    bad.write_text(Path(path.with_suffix(".yaml")).read_text().replace("throat_radius", "throat_radus"))
    rc, _, err = run(capsys, "analyze", path, "--motor", bad)
    assert_one_line_error(rc, err, "typo.yaml", "nozzle.throat_radus", "did you mean 'throat_radius'")
    assert_nothing_written(work)


# ----------------------------------------------------------------------------- repaired, not refused


def test_short_nan_dropouts_bridged_and_noted(capsys, work, small_firing):
    f = small_firing.frame.copy()
    f.loc[[700, 701, 1500], "pressure_Pa"] = np.nan  # a 2-sample and a 1-sample dropout
    path = _write_csv(f, work / "dropouts.csv")
    rc, _, err = run(capsys, "analyze", path, "--motor", small_firing.design)
    assert rc == 0, f"expected exit 0 for short dropouts, got {rc}: {err}"
    s = summary_of(work / "reports" / "dropouts")
    assert any("bridged 3 missing value(s) in 2 gap(s)" in n for n in s["notes"]), f"expected a bridging note, got {s['notes']}"
    assert s["n_samples"] == len(f), f"expected {len(f)} samples kept, got {s['n_samples']}"


def test_semicolon_export_with_decimal_commas(capsys, work, small_firing):
    f = small_firing.frame
    path = work / "export.csv"
    f.to_csv(path, sep=";", decimal=",", index=False)
    assert "," in path.read_text().splitlines()[1], "the export should hold decimal commas"
    rc, _, err = run(capsys, "analyze", path, "--motor", small_firing.design, "--out", work / "rep")
    assert rc == 0, f"expected exit 0 for a semicolon export, got {rc}: {err}"
    s = summary_of(work / "rep")
    want = float(f["pressure_Pa"].max())
    assert s["n_samples"] == len(f), f"expected {len(f)} samples, got {s['n_samples']}"
    assert s["peak_pressure_Pa"] == pytest.approx(want, rel=1e-12), f"expected peak {want} Pa, got {s['peak_pressure_Pa']}"


def test_gauge_pressure_option(capsys, work, small_firing):
    f = small_firing.frame.copy()
    f["pressure_Pa"] = f["pressure_Pa"] - 101325.0  # what a gauge transducer reads
    path = _write_csv(f, work / "gauge.csv")
    rc, _, err = run(capsys, "analyze", path, "--motor", small_firing.design, "--pressure-gauge", "--out", work / "rep")
    assert rc == 0, f"expected exit 0 with --pressure-gauge, got {rc}: {err}"
    s = summary_of(work / "rep")
    want = float(small_firing.frame["pressure_Pa"].max())  # absolute again: + ambient of the design
    assert s["peak_pressure_Pa"] == pytest.approx(want, rel=1e-12), f"expected absolute peak {want} Pa, got {s['peak_pressure_Pa']}"
    assert any("--pressure-gauge" in n and "101325" in n for n in s["notes"]), f"expected a gauge note, got {s['notes']}"


@pytest.fixture
def spiked(small_firing, work):
    """The small firing with one DAQ glitch: one sample at 5 s read 30 % high."""
    f = small_firing.frame.copy()
    i = int(np.searchsorted(f["time_s"].to_numpy(), 5.0))
    f.loc[i, "pressure_Pa"] *= 1.3
    return _write_csv(f, work / "spike.csv"), float(f.loc[i, "pressure_Pa"])


def test_daq_spike_flagged(capsys, work, small_firing, spiked):
    path, spike = spiked
    rc, _, err = run(capsys, "analyze", path, "--motor", small_firing.design, "--out", work / "rep")
    assert rc == 0, f"expected exit 0 with a spike, got {rc}: {err}"
    s = summary_of(work / "rep")
    assert any("1 isolated spike(s)" in n and "--despike" in n for n in s["notes"]), f"expected a spike note, got {s['notes']}"
    assert s["peak_pressure_Pa"] == pytest.approx(spike, rel=1e-12), f"expected the spike {spike} Pa left as measured, got {s['peak_pressure_Pa']}"


def test_daq_spike_removed_with_despike(capsys, work, small_firing, spiked):
    path, spike = spiked
    rc, _, err = run(capsys, "analyze", path, "--motor", small_firing.design, "--despike", "--out", work / "rep")
    assert rc == 0, f"expected exit 0 with --despike, got {rc}: {err}"
    s = summary_of(work / "rep")
    assert any("replaced 1 isolated spike(s)" in n for n in s["notes"]), f"expected a despike note, got {s['notes']}"
    want = float(small_firing.frame["pressure_Pa"].max())  # the true peak is elsewhere
    assert s["peak_pressure_Pa"] == pytest.approx(want, rel=1e-3), f"expected peak {want} Pa after despiking (spike {spike}), got {s['peak_pressure_Pa']}"


# ----------------------------------------------------------------------------- bad design files


def _demo_dict(demo_design) -> dict:
    return yaml.load(Path(demo_design).read_text(), Loader=DesignLoader)


def _curve(d, web, area):
    d["grain"] = {"burn_area_curve": {"web": web, "area": area}, "initial_free_volume": 0.0035}


def _set(path, value):
    def mutate(d):
        *head, last = path.split(".")
        node = d
        for k in head:
            node = node[k]
        if value is _DELETE:
            del node[last]
        else:
            node[last] = value

    return mutate


_DELETE = object()


def _rename(path, new):
    def mutate(d):
        *head, last = path.split(".")
        node = d
        for k in head:
            node = node[k]
        node[new] = node.pop(last)

    return mutate


BAD_DESIGNS = [
    ("unknown-key", _rename("nozzle.throat_radius", "throat_radus"), ["nozzle.throat_radus", "did you mean 'throat_radius'"]),
    ("unknown-top-key", _rename("fault_sites", "fault_site"), ["fault_site", "did you mean 'fault_sites'"]),
    ("missing-field", _set("propellant.density", _DELETE), ["propellant.density", "required field is missing"]),
    ("negative-density", _set("propellant.density", -1760), ["propellant.density", "> 0"]),
    ("zero-throat", _set("nozzle.throat_radius", 0), ["nozzle.throat_radius", "> 0"]),
    ("zero-length", _set("grain.geometry.length", 0.0), ["grain.geometry.length", "> 0"]),
    ("negative-cstar", _set("propellant.cstar", "-1500 m/s"), ["propellant.cstar", "> 0"]),
    ("n-is-one", _set("propellant.burn_rate.n", 1.0), ["propellant.burn_rate.n", "n >= 1"]),
    ("n-above-one", _set("propellant.burn_rate.n", 1.3), ["propellant.burn_rate.n", "n >= 1"]),
    ("lengths-differ", lambda d: _curve(d, [0.0, 0.01, 0.02, 0.03], [0.26, 0.27, 0.28]), ["grain.burn_area_curve", "4 points", "3", "must match"]),
    ("web-not-increasing", lambda d: _curve(d, [0.0, 0.02, 0.01], [0.26, 0.27, 0.28]), ["grain.burn_area_curve.web", "strictly increasing"]),
    ("mass-as-length", _set("nozzle.throat_radius", "3 kg"), ["nozzle.throat_radius", "'kg'", "length"]),
    ("infinite-value", _set("propellant.density", float("inf")), ["propellant.density", "finite"]),
    ("absurd-value", _set("propellant.cstar", 1e308), ["propellant.cstar", "physical range"]),
    ("text-as-number", _set("nozzle.exit_radius", "wide"), ["nozzle.exit_radius", "'wide'"]),
]


@pytest.mark.parametrize("mutate, words", [b[1:] for b in BAD_DESIGNS], ids=[b[0] for b in BAD_DESIGNS])
def test_bad_design(capsys, work, demo_design, mutate, words):
    d = _demo_dict(demo_design)
    mutate(d)
    path = work / "bad.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    rc, out, err = run(capsys, "validate", path)
    assert_one_line_error(rc, err, "bad.yaml", *words)
    assert out == "", f"expected nothing on stdout for a bad design, got {out!r}"
    assert_nothing_written(work)


@pytest.mark.parametrize(
    "text, words",
    [
        ("name: [1, 2\npropellant: {density: 1760\n", ["not a valid YAML", "line"]),
        ("just a sentence, not a mapping\n", ["must be a YAML mapping"]),
        ("", ["empty"]),
        ("\x00\x01\x02binary", ["not a valid YAML"]),
    ],
    ids=["broken-yaml", "scalar", "empty", "binary"],
)
def test_design_not_yaml(capsys, work, text, words):
    path = work / "bad.yaml"
    path.write_text(text)
    rc, _, err = run(capsys, "validate", path)
    assert_one_line_error(rc, err, "bad.yaml", *words)


RIC_STAR = """data:
  config: {ambPressure: 101325.0, mapDim: 750}
  grains:
  - properties: {coreDiameter: 0.03, diameter: 0.09, inhibitedEnds: Neither, length: 0.1}
    type: Custom Grain
  nozzle: {convAngle: 45.0, divAngle: 15.0, efficiency: 0.88, exit: 0.05, throat: 0.02, throatLength: 0}
  propellant:
    density: 1800.0
    name: KNSB-ish
    tabs:
    - {a: 1.0e-04, k: 1.13, m: 39.9, maxPressure: 1.0e+07, minPressure: 0.0, n: 0.319, t: 1600.0}
type: !!python/object/apply:uilib.fileIO.fileTypes [3]
version: !!python/tuple [0, 5, 0]
"""


def test_ric_unsupported_grain_type(capsys, work, copy_firing):
    ric = work / "star.ric"
    ric.write_text(RIC_STAR)
    rc, _, err = run(capsys, "validate", ric)
    assert_one_line_error(rc, err, "star.ric", "'Custom Grain'", "not supported")
    firing = copy_firing("firing.csv")
    rc, _, err = run(capsys, "analyze", firing, "--motor", ric)
    assert_one_line_error(rc, err, "star.ric", "'Custom Grain'")
    assert_nothing_written(work)


# ----------------------------------------------------------------------------- bad options


def test_calibrate_until_outside_the_burn(capsys, work, copy_firing, small_firing):
    firing = copy_firing("firing.csv")
    rc, _, err = run(capsys, "analyze", firing, "--calibrate-until", f"{small_firing.frame['time_s'].iloc[-1] + 5:.1f}s")
    assert_one_line_error(rc, err, "--calibrate-until", "outside the burn")
    assert_nothing_written(work)


def test_calibrate_until_not_a_time(capsys, work, copy_firing):
    rc, _, err = run(capsys, "analyze", copy_firing("firing.csv"), "--calibrate-until", "3 kg")
    assert_one_line_error(rc, err, "--calibrate-until", "'kg'", "time")
    assert_nothing_written(work)


def test_unknown_method(capsys, work, copy_firing):
    rc, _, err = run(capsys, "analyze", copy_firing("firing.csv"), "--method", "magic")
    assert_one_line_error(rc, err, "--method", "'magic'", "dynamic", "quasi-steady")
    assert_nothing_written(work)


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--fault", "nozzle_bolt", "--onset", "3"], ["--fault", "'nozzle_bolt'", "port_closure"]),
        (["--fault", "port_closure"], ["--onset"]),
        (["--onset", "3"], ["--fault"]),
        (["--rate", "-200"], ["--rate", "positive"]),
        (["--pressure-noise", "2"], ["--pressure-noise", "fraction"]),
    ],
    ids=["unknown-site", "onset-missing", "onset-without-fault", "negative-rate", "noise-not-a-fraction"],
)
def test_simulate_bad_options(capsys, work, demo_design, extra, words):
    out = work / "sim.csv"
    rc, _, err = run(capsys, "simulate", "--motor", demo_design, "--out", out, *extra)
    assert_one_line_error(rc, err, *words)
    assert not out.exists() and not (work / "sim.truth.csv").exists(), "expected no firing written"
    assert_nothing_written(work)


def test_usage_errors_are_exit_2_one_line(capsys, work, copy_firing):
    firing = copy_firing("firing.csv")
    for args, word in [(["analyze", firing, "--no-such-flag"], "--no-such-flag"), (["anlyze", firing], "anlyze"), (["analyze"], "firing")]:
        rc, _, err = run(capsys, *args)
        assert_one_line_error(rc, err, word)
    assert_nothing_written(work)


# ----------------------------------------------------------------------------- file safety


def test_existing_report_kept_without_force_replaced_with_force(capsys, work, copy_firing):
    firing = copy_firing("firing.csv")
    report = work / "reports" / "firing"
    report.mkdir(parents=True)
    (report / "keep.txt").write_text("an engineer's notes")
    rc, _, err = run(capsys, "analyze", firing)
    assert_one_line_error(rc, err, str(Path("reports") / "firing"), "--force")
    assert (report / "keep.txt").read_text() == "an engineer's notes", "the old report must be intact"
    assert sorted(p.name for p in report.iterdir()) == ["keep.txt"], "nothing may be added to the old report"
    assert sorted(p.name for p in (work / "reports").iterdir()) == ["firing"], "no temporary folder beside it"

    # --force replaces only a report srbfdp wrote: a folder of the user's is never touched
    rc, _, err = run(capsys, "analyze", firing, "--force")
    assert_one_line_error(rc, err, str(Path("reports") / "firing"), "was not written by srbfdp")
    assert sorted(p.name for p in report.iterdir()) == ["keep.txt"], "the user's folder must be intact"

    (report / "keep.txt").unlink()
    report.rmdir()
    rc, _, err = run(capsys, "analyze", firing)
    assert rc == 0, err
    first = (report / "summary.json").read_text()
    rc, _, err = run(capsys, "analyze", firing, "--force")
    assert rc == 0, f"expected exit 0 with --force on its own report, got {rc}: {err}"
    assert summary_of(report)["schema"] == "srbfdp.summary/1" and (report / ".srbfdp-report").is_file()
    assert json.loads(first)["schema"] == "srbfdp.summary/1"
    assert sorted(p.name for p in (work / "reports").iterdir()) == ["firing"], "no temporary or old folder left"


def test_simulate_does_not_overwrite_without_force(capsys, work, demo_design):
    out = work / "mine.csv"
    out.write_text("time_s,pressure_Pa\n0,1\n")
    rc, _, err = run(capsys, "simulate", "--motor", demo_design, "--out", out, "--rate", "50")
    assert_one_line_error(rc, err, "mine.csv", "--force")
    assert out.read_text() == "time_s,pressure_Pa\n0,1\n", "the existing firing must be intact"
    assert not (work / "mine.truth.csv").exists()

    # the file is the user's: --force does not replace it either
    rc, _, err = run(capsys, "simulate", "--motor", demo_design, "--out", out, "--rate", "50", "--force")
    assert_one_line_error(rc, err, "mine.csv", "was not written by srbfdp")
    assert out.read_text() == "time_s,pressure_Pa\n0,1\n", "the existing firing must be intact"

    out = work / "sim.csv"
    rc, _, err = run(capsys, "simulate", "--motor", demo_design, "--out", out, "--rate", "40")
    assert rc == 0, err
    rc, _, err = run(capsys, "simulate", "--motor", demo_design, "--out", out, "--rate", "50", "--force")
    assert rc == 0, f"expected exit 0 with --force, got {rc}: {err}"
    from srbfdp.io.firing import read_firing

    fi = read_firing(out)
    dt = np.diff(fi.time)
    np.testing.assert_allclose(dt, 1 / 50, rtol=1e-9, atol=1e-12, err_msg="expected the new 50 Hz firing")
    assert [p.name for p in work.iterdir() if p.name.startswith(".")] == [".srbfdp-files.json"], \
        "no temporary file left, only the manifest of what srbfdp wrote"


# ----------------------------------------------------------------------------- --debug


def test_debug_shows_the_exception(capsys, work, demo_design, small_firing):
    bad = work / "bad.yaml"
    bad.write_text(Path(demo_design).read_text().replace("throat_radius", "throat_radus"))
    with pytest.raises(DesignError, match="throat_radus"):
        main(["--debug", "validate", str(bad)])
    path = _write_csv(small_firing.frame.rename(columns={"pressure_Pa": "voltage_V"}), work / "nopress.csv")
    with pytest.raises(FiringFileError, match="no pressure column"):
        main(["analyze", str(path), "--motor", str(demo_design), "--debug"])  # --debug after the command too
    assert_nothing_written(work)


def test_exit_code_of_typer_exit_is_returned(capsys, monkeypatch):
    """A command that ends with ``typer.Exit(3)`` (batch's --fail-on breach) must exit 3, not 0."""
    import typer

    from srbfdp import cli

    def fails():
        raise typer.Exit(3)

    n = len(cli.app.registered_commands)
    cli.app.command("zz-exit-three")(fails)
    try:
        assert main(["zz-exit-three"]) == 3, "expected the exit code typer.Exit carried"
    finally:
        del cli.app.registered_commands[n:]
