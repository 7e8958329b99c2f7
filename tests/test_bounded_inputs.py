"""Bounded work on any input (issue "Never lose a user's files, never hang on a small input").

Small files that used to hang for minutes, grow to gigabytes or end in a traceback: YAML alias
bombs, deep nesting and huge integers in designs, ``.ric`` files and ``--options``; a CSV of
200 000 header names; a design or firing that is a link to /dev/zero or a FIFO; ``predict`` and
``track`` options that ask for hundreds of GiB or for infinity; counts in a design that drive
loops. Each goes through ``srbfdp.cli.main([...])`` (or a reader) and must give exit 2, one line
on stderr that names the file or the field, and finish in well under two seconds. The limits
are in :mod:`srbfdp.io.limits` and docs/bad_inputs.md ('Limits').
"""

from __future__ import annotations

import os
import signal
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from srbfdp.io import limits
from srbfdp.cli import main
from srbfdp.errors import DesignError, short_repr

REPO = Path(__file__).resolve().parents[1]
DEMO = (REPO / "configs" / "subscale-demo.yaml").read_text(encoding="utf-8")

#: What "fast" means here: every refusal below takes milliseconds once the modules are loaded.
FAST_S = 2.0

#: A minimal openMotor file (one BATES grain), as openMotor writes it.
RIC = """\
data:
  config: {ambPressure: 101325.0, mapDim: 750}
  grains:
  - properties: {coreDiameter: 0.0437, diameter: 0.1274, inhibitedEnds: Neither, length: 0.2096}
    type: BATES
  nozzle: {efficiency: 0.9, exit: 0.1016, throat: 0.0345}
  propellant:
    density: 1650.0
    name: Ocean Water
    tabs:
    - {a: 1.467e-05, k: 1.25, m: 23.67, maxPressure: 6895000.0, minPressure: 0.0, n: 0.382, t: 3500.0}
type: !!python/object/apply:uilib.fileIO.fileTypes [3]
"""


# ----------------------------------------------------------------------------- helpers


@pytest.fixture(scope="module", autouse=True)
def _warm():
    """Import what the commands import lazily, so that the time bounds measure the work only."""
    import srbfdp.commands.track  # noqa: F401
    import srbfdp.io.design  # noqa: F401
    import srbfdp.io.firing  # noqa: F401
    import srbfdp.io.options  # noqa: F401
    import srbfdp.io.ric  # noqa: F401
    import srbfdp.commands.common  # noqa: F401
    import srbfdp.commands.predict  # noqa: F401


@contextmanager
def within(seconds: float = FAST_S, hard: float = 30.0):
    """Fail (not hang) when the block takes longer than ``hard`` s; assert it took < ``seconds``."""

    def boom(*_):
        raise TimeoutError(f"still running after {hard:g} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.setitimer(signal.ITIMER_REAL, hard)
    t0 = time.perf_counter()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    took = time.perf_counter() - t0
    assert took < seconds, f"expected to finish in under {seconds:g} s, took {took:.2f} s"


def run(capsys, *args, seconds: float = FAST_S) -> tuple[int, str]:
    """``main(args)`` within the time bound -> (exit code, stderr)."""
    with within(seconds):
        rc = main([str(a) for a in args])
    return rc, capsys.readouterr().err


def one_line(rc: int, err: str, *words: str, max_len: int = 400) -> str:
    """Exit 2, one ``srbfdp: error:`` line of bounded length holding every word."""
    assert rc == 2, f"expected exit code 2, got {rc}; stderr: {err[:500]!r}"
    assert "Traceback" not in err, f"expected no traceback, got: {err[:2000]}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {err[:500]!r}"
    line = lines[0]
    assert line.startswith("srbfdp: error: "), f"expected 'srbfdp: error: ...', got {line[:300]!r}"
    assert len(line) <= max_len, f"expected a line of at most {max_len} characters, got {len(line)}: {line[:300]!r}..."
    for w in words:
        assert w in line, f"expected {w!r} in the error line, got {line!r}"
    return line


def bomb(levels: int = 9, width: int = 9) -> str:
    """A one-line YAML flow value whose last item expands to ``width ** levels`` strings ("billion laughs")."""
    items = ["&a0 [" + ", ".join(["lol"] * width) + "]"]
    items += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def design_with(tmp_path: Path, old: str, new: str, name: str = "m.yaml") -> Path:
    assert old in DEMO, f"expected {old!r} in the demo design"
    p = tmp_path / name
    p.write_text(DEMO.replace(old, new, 1), encoding="utf-8")
    return p


def _digits(n: int = 5001) -> str:
    return "9" * n


# ----------------------------------------------------------------------------- 1. YAML alias bombs, nesting


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("cstar: 1500 ", f"cstar: {bomb()} ", "cstar"),
        ("ambient_pressure: 101325", f"ambient_pressure: 101325\nuncertainty:\n  burn_area_shape: {bomb()}", "burn_area_shape"),
    ],
    ids=["propellant.cstar", "uncertainty.burn_area_shape"],
)
def test_alias_bomb_in_design_is_refused_fast(capsys, tmp_path, old, new, field):
    p = design_with(tmp_path, old, new)
    assert p.stat().st_size < 5_000, "the bomb itself is a small file"
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "alias", str(limits.MAX_YAML_NODES))


def test_alias_bomb_in_ric_propellant_name_is_refused_fast(capsys, tmp_path):
    p = tmp_path / "motor.ric"
    p.write_text(RIC.replace("name: Ocean Water", f"name: {bomb()}"), encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "motor.ric", "alias")


def test_alias_bomb_in_options_method_is_refused_fast(capsys, tmp_path, small_firing):
    opts = tmp_path / "opts.yaml"
    opts.write_text(f"method: {bomb()}\n", encoding="utf-8")
    out = tmp_path / "out"
    rc, err = run(capsys, "analyze", small_firing.csv, "--options", opts, "--out", out)
    one_line(rc, err, "opts.yaml", "alias")
    assert not out.exists()


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("cstar: 1500 ", f"cstar: {bomb(4)} ", "propellant.cstar"),
        ("ambient_pressure: 101325", f"ambient_pressure: 101325\nuncertainty:\n  burn_area_shape: {bomb(4)}",
         "uncertainty.burn_area_shape"),
        ("type: bates", f"type: {bomb(4)}", "grain.geometry"),
        ("  gamma: 1.18", "  gamma: 1.18\n  ? " + "k" * 200_000 + "\n  : 1", "propellant.'kkk"),
        ("cstar: 1500 ", "cstar: " + "x" * 200_000 + " ", "propellant.cstar"),
    ],
    ids=["cstar-list", "burn_area_shape-list", "geometry-type-list", "long-key", "long-text"],
)
def test_schema_errors_echo_a_bounded_value(capsys, tmp_path, old, new, field):
    """A value under the node limit (5 levels: 66 430 nodes) whose full repr is half a megabyte."""
    p = design_with(tmp_path, old, new)
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", field, max_len=300)


def test_options_errors_echo_a_bounded_value(capsys, tmp_path, small_firing):
    opts = tmp_path / "opts.yaml"
    opts.write_text(f"method: {bomb(4)}\n", encoding="utf-8")
    rc, err = run(capsys, "analyze", small_firing.csv, "--options", opts, "--out", tmp_path / "out")
    one_line(rc, err, "opts.yaml", "method", "dynamic or quasi-steady", max_len=300)


def test_ric_name_must_be_text(capsys, tmp_path):
    p = tmp_path / "motor.ric"
    p.write_text(RIC.replace("name: Ocean Water", f"name: {bomb(4)}"), encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "motor.ric", "data.propellant.name", max_len=300)


def test_deep_nesting_is_exit_2_not_a_recursion_error(capsys, tmp_path):
    p = design_with(tmp_path, "cstar: 1500 ", "cstar: " + "[" * 100_000 + "]" * 100_000 + " ")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", f"nested deeper than {limits.MAX_YAML_DEPTH}")


def test_nesting_through_aliases_is_bounded(capsys, tmp_path):
    # each anchor nests the previous one: 200 levels once expanded, 2 levels in the text
    chain = ", ".join(["&b0 [1]"] + [f"&b{i} [*b{i - 1}]" for i in range(1, 200)])
    p = design_with(tmp_path, "cstar: 1500 ", f"cstar: [{chain}] ")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "nested deeper")


def test_recursive_alias_is_refused(capsys, tmp_path):
    p = design_with(tmp_path, "cstar: 1500 ", "cstar: &r [1, *r] ")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "recursive")


def test_too_many_aliases_are_refused(capsys, tmp_path):
    refs = ", ".join(["*one"] * (limits.MAX_YAML_ALIASES + 1))
    p = design_with(tmp_path, "cstar: 1500 ", f"cstar: [&one 1, {refs}] ")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "aliases")


def test_the_design_loader_composes_in_python_with_the_limits():
    """The limits are counted in the Python composer; libyaml's C composer would bypass them (its C
    event parser is used when PyYAML has it)."""
    from srbfdp.io.design_yaml import DesignLoader
    from srbfdp.io.ric import RicLoader

    for loader in (DesignLoader, RicLoader):
        assert issubclass(loader, DesignLoader) and yaml.composer.Composer in loader.__mro__
        assert issubclass(loader, yaml.constructor.SafeConstructor)
        assert loader.get_single_node is DesignLoader.get_single_node  # not CParser's
        assert loader.compose_node is not getattr(yaml.cyaml.CParser, "compose_node", None)
        with pytest.raises(DesignError, match="alias"):
            from srbfdp.io.design_yaml import read_yaml

            read_yaml(f"a: {bomb()}\n", source="x.yaml", loader=loader)


def test_ordinary_documents_still_load():
    from srbfdp.io.design_yaml import read_yaml

    big = {"web": [float(x) for x in np.linspace(0, 0.03, 5000)], "area": [0.1] * 5000}
    data = read_yaml(yaml.safe_dump({"grain": {"burn_area_curve": big}}), source="x.yaml")
    assert len(data["grain"]["burn_area_curve"]["web"]) == 5000
    data = read_yaml("a: &x {b: 1}\nc: *x\nd: 12345678901234567890\n", source="x.yaml")
    assert data == {"a": {"b": 1}, "c": {"b": 1}, "d": 12345678901234567890}


def test_design_file_size_is_bounded(capsys, tmp_path):
    p = tmp_path / "big.yaml"
    p.write_text(DEMO + "# " + "x" * limits.MAX_DESIGN_BYTES + "\n", encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "big.yaml", "larger than the limit", f"{limits.MAX_DESIGN_BYTES >> 20} MiB")


def test_short_repr_is_bounded():
    a = ["lol"] * 9
    for _ in range(8):
        a = [a] * 9  # 9^9 strings, shared
    with within(0.5):
        texts = [short_repr(a), short_repr(10 ** 5000), short_repr("x" * 10 ** 6), short_repr({i: i for i in range(10 ** 5)})]
    assert all(len(t) <= limits.MAX_REPR_CHARS for t in texts), texts
    assert "5001 digits" in texts[1]
    assert short_repr("dynamc") == "'dynamc'" and short_repr(1.5) == "1.5"


# ----------------------------------------------------------------------------- 2. header width


def test_csv_with_200000_header_names_is_refused_fast(capsys, tmp_path):
    p = tmp_path / "wide.csv"
    n = 200_000
    p.write_text(",".join(["t"] * n) + "\n" + "\n".join(",".join(["1"] * 3) for _ in range(12)) + "\n", encoding="utf-8")
    assert p.stat().st_size < 500_000
    rc, err = run(capsys, "analyze", p, "--motor", REPO / "configs" / "subscale-demo.yaml", "--out", tmp_path / "out")
    one_line(rc, err, "wide.csv", "200000 column names", str(limits.MAX_COLUMNS))


def test_header_longer_than_the_header_budget_is_refused(capsys, tmp_path):
    p = tmp_path / "long.csv"
    p.write_text("time_s,pressure_" + "P" * (limits.MAX_HEADER_BYTES + 10) + "\n1,2\n", encoding="utf-8")
    rc, err = run(capsys, "analyze", p, "--motor", REPO / "configs" / "subscale-demo.yaml", "--out", tmp_path / "out")
    one_line(rc, err, "long.csv", "header line")


def test_parquet_with_too_many_columns_is_refused(capsys, tmp_path):
    p = tmp_path / "wide.parquet"
    pd.DataFrame(np.zeros((12, limits.MAX_COLUMNS + 1)), columns=[f"c{i}" for i in range(limits.MAX_COLUMNS + 1)]).to_parquet(p)
    rc, err = run(capsys, "analyze", p, "--motor", REPO / "configs" / "subscale-demo.yaml", "--out", tmp_path / "out")
    one_line(rc, err, "wide.parquet", f"{limits.MAX_COLUMNS + 1} columns")


# ----------------------------------------------------------------------------- 3. regular files only


@pytest.fixture
def zero(tmp_path):
    """A name for a link to /dev/zero (which reads forever)."""
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero here")

    def link(name: str) -> Path:
        p = tmp_path / name
        p.symlink_to("/dev/zero")
        return p

    return link


def test_design_linked_to_dev_zero(capsys, zero):
    rc, err = run(capsys, "validate", zero("m.yaml"))
    one_line(rc, err, "m.yaml", "is not a regular file", "character device")


def test_ric_linked_to_dev_zero(capsys, zero):
    rc, err = run(capsys, "validate", zero("m.ric"))
    one_line(rc, err, "m.ric", "is not a regular file")


def test_firing_linked_to_dev_zero(capsys, zero, tmp_path):
    rc, err = run(capsys, "analyze", zero("f.csv"), "--motor", REPO / "configs" / "subscale-demo.yaml",
                  "--out", tmp_path / "out")
    one_line(rc, err, "f.csv", "is not a regular file")


def test_parquet_linked_to_dev_zero(capsys, zero, tmp_path):
    rc, err = run(capsys, "analyze", zero("f.parquet"), "--motor", REPO / "configs" / "subscale-demo.yaml",
                  "--out", tmp_path / "out")
    one_line(rc, err, "f.parquet", "is not a regular file")


def test_thrust_file_linked_to_dev_zero(capsys, zero, small_firing, tmp_path):
    rc, err = run(capsys, "analyze", small_firing.csv, "--thrust-file", zero("thrust.csv"), "--out", tmp_path / "out")
    one_line(rc, err, "thrust.csv", "is not a regular file")


def test_options_linked_to_dev_zero(capsys, zero, small_firing, tmp_path):
    rc, err = run(capsys, "analyze", small_firing.csv, "--options", zero("opts.yaml"), "--out", tmp_path / "out")
    one_line(rc, err, "opts.yaml", "is not a regular file")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
@pytest.mark.parametrize("name", ["f.csv", "m.yaml"])
def test_fifo_is_refused_without_blocking(capsys, tmp_path, name):
    p = tmp_path / name
    os.mkfifo(p)  # opening it for reading would block until a writer comes
    if name.endswith(".csv"):
        args = ["analyze", p, "--motor", REPO / "configs" / "subscale-demo.yaml", "--out", tmp_path / "out"]
    else:
        args = ["validate", p]
    rc, err = run(capsys, *args)
    one_line(rc, err, name, "is not a regular file", "FIFO")


# ----------------------------------------------------------------------------- 4. predict and track budgets


def _predict(capsys, small_firing, tmp_path, *extra):
    return run(capsys, "predict", small_firing.csv, "--out", tmp_path / "out", *extra)


def test_predict_samples_over_the_limit(capsys, small_firing, tmp_path):
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", "--horizon", "3s", "--samples", "10000000")
    one_line(rc, err, "--samples", str(limits.MAX_SAMPLES))


def test_predict_horizon_over_the_limit(capsys, small_firing, tmp_path):
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", "--horizon", "1e6s")
    one_line(rc, err, "--horizon", "3600 s")


def test_predict_to_over_the_limit(capsys, small_firing, tmp_path):
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", "--to", "1e6s")
    one_line(rc, err, "--to", "3600 s")


def test_predict_memory_budget(capsys, small_firing, tmp_path):
    """1 000 samples x 300 001 points x 8 bytes x 6 arrays: 13 GiB asked for before any work."""
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", "--horizon", "3000s")
    one_line(rc, err, "--samples", "GiB", "budget")


@pytest.mark.parametrize("flag", ["--horizon", "--to"])
@pytest.mark.parametrize("value", ["inf", "-inf", "nan"])
def test_predict_non_finite_time(capsys, small_firing, tmp_path, flag, value):
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", flag, value)
    one_line(rc, err, flag, "finite")


@pytest.mark.parametrize("value", ["0", "-1"])
def test_predict_horizon_not_positive(capsys, small_firing, tmp_path, value):
    rc, err = _predict(capsys, small_firing, tmp_path, "--at", "5", "--horizon", value)
    one_line(rc, err, "--horizon")


@pytest.mark.parametrize("value", ["inf", "nan", "1e-6"])
def test_predict_replay_bounded(capsys, small_firing, tmp_path, value):
    rc, err = _predict(capsys, small_firing, tmp_path, "--replay", value, "--to", "8")
    one_line(rc, err, "--replay")


@pytest.mark.parametrize("value", ["inf", "nan", "-1", "0", "-inf"])
def test_track_window_must_be_finite_and_positive(capsys, small_firing, tmp_path, value):
    rc, err = run(capsys, "track", small_firing.csv, "--window", value, "--out", tmp_path / "out")
    one_line(rc, err, "--window")


def test_library_predict_checks_samples_type(small_firing, tmp_path):
    from srbfdp.errors import OptionError
    from srbfdp.commands.predict import run_predict

    with within(), pytest.raises(OptionError, match="whole number"):
        run_predict(small_firing.csv, at=5.0, horizon=2.0, samples=1e7 + 0.5, write=False)


# ----------------------------------------------------------------------------- 5. huge integers


def test_huge_integer_in_a_design(capsys, tmp_path):
    p = design_with(tmp_path, "cstar: 1500 ", f"cstar: {_digits()} ")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "5001 digits", "line 12")


def test_huge_integer_in_a_ric(capsys, tmp_path):
    p = tmp_path / "motor.ric"
    p.write_text(RIC.replace("density: 1650.0", f"density: {_digits()}"), encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "motor.ric", "5001 digits")


def test_huge_integer_in_options(capsys, tmp_path, small_firing):
    opts = tmp_path / "opts.yaml"
    opts.write_text(f"storage_coefficient: {_digits()}\n", encoding="utf-8")
    rc, err = run(capsys, "analyze", small_firing.csv, "--options", opts, "--out", tmp_path / "out")
    one_line(rc, err, "opts.yaml", "5001 digits")


def test_huge_quoted_integer_in_a_count(capsys, tmp_path):
    p = design_with(tmp_path, "segments: 3", f'segments: "{_digits()}"')
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", "segments", max_len=300)


@pytest.mark.parametrize("command", ["predict", "simulate"])
def test_huge_integer_in_a_cli_option(capsys, tmp_path, small_firing, command):
    if command == "predict":
        args = ["predict", small_firing.csv, "--to", "8", "--samples", _digits(), "--out", tmp_path / "out"]
    else:
        args = ["simulate", "--motor", small_firing.design, "--out", tmp_path / "sim.csv", "--seed", _digits()]
    rc, err = run(capsys, *args)
    one_line(rc, err, "--samples" if command == "predict" else "--seed", max_len=300)


# ----------------------------------------------------------------------------- 6. counts in a design


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("segments: 3", "segments: 1e9", "grain.geometry.segments"),
        ("segments: 3", "segments: 1000000000", "grain.geometry.segments"),
        ("segments: 3", "segments: 0", "grain.geometry.segments"),
        ("segments: 3", "segments: 2.5", "grain.geometry.segments"),
        ("type: bates", "type: finocyl\n    fin_count: 1000000000\n    fin_width: 0.005\n    fin_length: 0.01",
         "grain.geometry.fin_count"),
        ("type: bates", "type: finocyl\n    fin_count: 4\n    fin_width: 0.005\n    fin_length: 0.01\n    map_dim: 100000",
         "grain.geometry.map_dim"),
    ],
    ids=["segments-1e9", "segments-int", "segments-0", "segments-frac", "fin_count", "map_dim"],
)
def test_design_counts_are_bounded(capsys, tmp_path, old, new, field):
    p = design_with(tmp_path, old, new)
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "m.yaml", field)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("mapDim: 750", "mapDim: 1000000000", "data.config.mapDim"),
        ("mapDim: 750", "mapDim: .inf", "data.config.mapDim"),
        ("inhibitedEnds: Neither", "inhibitedEnds: [1, 2]", "inhibitedEnds"),
        ("type: BATES", "type: Finocyl", "coreDiameter"),  # placeholder replaced below
    ],
    ids=["mapDim", "mapDim-inf", "inhibitedEnds-list", "numFins"],
)
def test_ric_counts_are_bounded(capsys, tmp_path, old, new, field):
    text = RIC.replace(old, new)
    if field == "coreDiameter":  # a finocyl with a billion fins
        text = RIC.replace("type: BATES", "type: Finocyl").replace(
            "length: 0.2096}", "length: 0.2096, numFins: 1000000000, finWidth: 0.005, finLength: 0.01}")
        field = "numFins"
    p = tmp_path / "motor.ric"
    p.write_text(text, encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "motor.ric", field)


def test_ric_star_points_and_grain_count_are_bounded(capsys, tmp_path):
    star = RIC.replace("type: BATES", "type: Star Grain").replace(
        "{coreDiameter: 0.0437, ", "{numPoints: 1e9, pointLength: 0.02, pointWidth: 0.01, ")
    p = tmp_path / "star.ric"
    p.write_text(star, encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "star.ric", "numPoints")

    grain = "  - properties: {coreDiameter: 0.0437, diameter: 0.1274, inhibitedEnds: Neither, length: 0.2096}\n    type: BATES\n"
    head, tail = RIC.split("  nozzle:")
    many = head + grain * limits.MAX_GRAINS + "  nozzle:" + tail
    p = tmp_path / "many.ric"
    p.write_text(many, encoding="utf-8")
    rc, err = run(capsys, "validate", p)
    one_line(rc, err, "many.ric", "data.grains", str(limits.MAX_GRAINS))


def test_real_sized_designs_still_validate(capsys, tmp_path):
    p = tmp_path / "motor.ric"
    p.write_text(RIC, encoding="utf-8")
    with within():
        assert main(["validate", str(p)]) == 0
    with within():
        assert main(["validate", str(REPO / "configs" / "subscale-demo.yaml")]) == 0
    capsys.readouterr()


# ----------------------------------------------------------------------------- property: any YAML ends fast
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_KEYS = ["name", "propellant", "cstar", "density", "burn_rate", "grain", "geometry", "type", "segments",
         "nozzle", "throat_diameter", "uncertainty", "burn_area_shape", "fault_sites", "case", "a", "n", "x"]
_SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(), st.none(),
    st.text(max_size=30), st.sampled_from(["1500 m/s", "2 in", "1e9", "9" * 300, "-0", "1e400", "nan psi"]),
)


def _shared_bomb(width: int, depth: int):
    """A Python tree whose levels share one list: yaml.safe_dump writes it with anchors and aliases."""
    node: object = ["lol"]
    for _ in range(depth):
        node = [node] * width
    return node


@st.composite
def yaml_documents(draw):
    """A YAML text: the demo design with a subtree replaced, a random tree, or an alias bomb."""
    kind = draw(st.sampled_from(["demo", "tree", "bomb", "text"]))
    if kind == "text":
        return draw(st.text(max_size=2000))
    tree = st.recursive(_SCALARS, lambda ch: st.one_of(st.lists(ch, max_size=6),
                                                       st.dictionaries(st.sampled_from(_KEYS), ch, max_size=6)),
                        max_leaves=60)
    if kind == "bomb":
        value = _shared_bomb(draw(st.integers(2, 12)), draw(st.integers(1, 12)))
    else:
        value = draw(tree)
    if kind == "tree":
        doc = value
    else:
        doc = yaml.safe_load(DEMO)
        section = draw(st.sampled_from(sorted(doc)))
        if isinstance(doc[section], dict) and doc[section] and draw(st.booleans()):
            doc[section][draw(st.sampled_from(sorted(doc[section])))] = value
        else:
            doc[section] = value
    try:
        return yaml.safe_dump(doc, default_flow_style=draw(st.booleans()), width=10_000)
    except (yaml.YAMLError, RecursionError, ValueError):
        return "name: [unterminated\n"


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(text=yaml_documents())
def test_validate_of_any_yaml_under_the_limits_ends_within_a_second(tmp_path_factory, text):
    """Invariant: any YAML under the size limit is validated (accepted or refused with one domain
    error) within a second; nothing else is raised."""
    from srbfdp.errors import InputError
    from srbfdp.io.design import load_design

    data = text.encode("utf-8", "surrogatepass")
    if len(data) > limits.MAX_DESIGN_BYTES:
        return
    path = tmp_path_factory.mktemp("yaml") / "m.yaml"
    path.write_bytes(data)
    t0 = time.process_time()  # CPU time: the bound is on the work, not on a loaded machine
    try:
        load_design(path)
    except InputError:
        pass
    elapsed = time.process_time() - t0
    assert elapsed < 1.0, f"validate took {elapsed:.2f} s on a {len(data)}-byte document"


@pytest.mark.parametrize("shape", ["nodes", "string", "aliases"])
def test_the_slowest_yaml_under_the_limits_still_ends_within_a_second(tmp_path, shape):
    """The corners of the limits themselves: as many values as allowed, one text as long as allowed,
    as many aliases as allowed, each within the byte limit."""
    from srbfdp.errors import InputError
    from srbfdp.io.design import load_design

    n = limits.MAX_YAML_NODES - 10
    if shape == "nodes":
        text = "name: [" + ",".join(["'" + "y" * 30 + "'"] * n) + "]\n"
    elif shape == "string":
        text = "name: '" + "x" * (limits.MAX_DESIGN_BYTES - 100) + "'\n"
    else:
        text = "a: &a [1, 2, 3]\nb: [" + ",".join(["*a"] * (limits.MAX_YAML_ALIASES - 1)) + "]\n"
    assert len(text.encode()) <= limits.MAX_DESIGN_BYTES
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    t0 = time.process_time()  # CPU time: the bound is on the work, not on a loaded machine
    with pytest.raises(InputError):
        load_design(path)
    elapsed = time.process_time() - t0
    allowed = max(1.0, 8.0 * libyaml_parse_cpu(text))
    assert elapsed < allowed, f"{shape}: validate took {elapsed:.2f} s (allowed {allowed:.2f} s)"


def libyaml_parse_cpu(text: str) -> float:
    """The yardstick of the corner tests: CPU seconds libyaml's own C loader takes on the same text
    (best of two). The largest document the limits allow takes 0.4 s of CPU to validate here against
    0.2 s for libyaml, and 1.07 s once on a CI machine about 2.5x slower, so an absolute second alone
    measures the machine; a bomb that escaped the limits would take minutes, far past either bound."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    best = np.inf
    for _ in range(2):
        t0 = time.process_time()
        yaml.load(text, Loader=loader)  # a SafeLoader: CSafeLoader, or SafeLoader without libyaml
        best = min(best, time.process_time() - t0)
    return best
