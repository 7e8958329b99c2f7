"""RASP .eng out and in (srbfdp.io.eng, srbfdp export)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from srbfdp.cli import main
from srbfdp.io.eng import eng_curve, format_eng, parse_eng, read_eng, EngHeader

ROOT = Path(__file__).resolve().parents[1]
REALDATA = ROOT.parent / "shared" / "realdata"
needs_realdata = pytest.mark.skipif(not REALDATA.exists(), reason="shared/realdata is absent")


def trapz(y, t):
    y, t = np.asarray(y, float), np.asarray(t, float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def noisy_curve(seed=0):
    """A regressive thrust curve with 1 % logger noise at 1 kHz, idle before and after."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 4.0, 1e-3)
    shape = np.interp(t, [0.0, 0.5, 0.6, 2.5, 3.0, 4.0], [0.0, 0.0, 800.0, 600.0, 0.0, 0.0])
    return t, shape + 8.0 * rng.standard_normal(t.size) * (shape > 0)


def test_curve_keeps_impulse_ends_at_zero_and_fits_32_points():
    t, f = noisy_curve()
    pt, pf = eng_curve(t, f, max_points=32)
    assert pt.size <= 32
    assert pt[0] > 0 and np.all(np.diff(pt) > 0)
    assert pf[-1] == 0.0
    # the written curve (with the implied (0, 0) start) holds the impulse of the burn
    burn = f > 0
    ref = trapz(np.clip(f, 0, None), t)
    got = trapz(np.r_[0.0, pf], np.r_[0.0, pt])
    assert got == pytest.approx(ref, rel=0.01)
    # and its shape: the peak of the smooth curve (800 N) within 2 %
    assert pf.max() == pytest.approx(800.0, rel=0.02)
    assert burn.any()


def test_text_round_trip_reproduces_impulse_and_peak():
    t, f = noisy_curve(1)
    pt, pf = eng_curve(t, f)
    h = EngHeader("SRB-1", 54.0, 300.0, "0", 1.2, 2.0, "srbfdp")
    text = format_eng(h, pt, pf, ("a comment",))
    assert text.startswith("; a comment\nSRB-1 54 300 0 1.2 2 srbfdp\n")
    h2, t2, f2 = parse_eng(text)
    assert h2 == h
    assert t2[0] == 0.0 and f2[0] == 0.0  # the implied start
    assert trapz(f2, t2) == pytest.approx(trapz(np.clip(f, 0, None), t), rel=0.01)
    assert f2.max() == pytest.approx(pf.max(), rel=1e-3)
    # a second pass over the written curve changes nothing that matters
    p3, f3 = eng_curve(t2, f2)
    assert trapz(np.r_[0.0, f3], np.r_[0.0, p3]) == pytest.approx(trapz(f2, t2), rel=0.01)
    assert f3.max() == pytest.approx(f2.max(), rel=0.02)


@pytest.mark.parametrize(
    "text,what",
    [
        ("; only a comment\n", "no header"),
        ("M 54 300 0 1.2\n0.1 10\n0.2 0\n", "fields"),
        ("M 54 x 0 1.2 2 me\n0.1 10\n0.2 0\n", "numbers"),
        ("M 54 300 0 1.2 2 me\n0.2 10\n0.1 0\n", "increasing"),
        ("M 54 300 0 1.2 2 me\n0.1 ten\n0.2 0\n", "text"),
        ("M 54 300 0 1.2 2 me\n0.1 -5\n0.2 0\n", "negative"),
    ],
)
def test_bad_eng_text(text, what):
    from srbfdp.errors import FiringFileError

    with pytest.raises(FiringFileError, match=what):
        parse_eng(text, "x.eng")


def _firing_csv(path: Path) -> Path:
    t, f = noisy_curve(2)
    p = 101325.0 + 5e3 * np.clip(f, 0, None)
    import pandas as pd

    pd.DataFrame({"time_s": t, "pressure_Pa": p, "thrust_N": f}).to_csv(path, index=False)
    return path


def test_cli_export_round_trip(tmp_path, capsys):
    firing = _firing_csv(tmp_path / "f.csv")
    design = ROOT / "configs" / "subscale-demo.yaml"
    out = tmp_path / "f.eng"
    assert main(["export", str(firing), "--eng", str(out), "--motor", str(design), "--name", "T1",
                 "--delays", "6-10", "--total-mass", "2kg"]) == 0
    h, t, f = read_eng(out)
    assert h.name == "T1" and h.delays == "6-10" and h.total_mass_kg == pytest.approx(2.0)
    assert h.propellant_mass_kg > 0 and h.diameter_mm > 0
    assert t.size <= 33 and f[-1] == 0.0  # 32 written + the implied (0, 0)
    t0, f0 = noisy_curve(2)
    assert np.trapezoid(f, t) == pytest.approx(np.trapezoid(np.clip(f0, 0, None), t0), rel=0.01)
    assert f.max() == pytest.approx(800.0, rel=0.02)
    # the .eng read back as a thrust-only firing and written again
    again = tmp_path / "g.eng"
    assert main(["export", str(out), "--eng", str(again)]) == 0
    h2, t2, f2 = read_eng(again)
    assert h2.name == "T1" and h2.total_mass_kg == pytest.approx(2.0)
    assert np.trapezoid(f2, t2) == pytest.approx(np.trapezoid(f, t), rel=0.01)
    assert f2.max() == pytest.approx(f.max(), rel=0.02)
    # not replaced without --force; replaced with it (srbfdp wrote it)
    assert main(["export", str(out), "--eng", str(again)]) == 2
    assert main(["export", str(out), "--eng", str(again), "--force"]) == 0


def test_cli_export_never_overwrites_a_users_file(tmp_path):
    mine = tmp_path / "mine.eng"
    mine.write_text("M 54 300 0 1.2 2 me\n0.1 10\n0.2 0\n")
    src = tmp_path / "src.eng"
    src.write_text("M 54 300 0 1.2 2 me\n0.1 10\n0.5 12\n0.6 0\n")
    assert main(["export", str(src), "--eng", str(mine), "--force"]) == 2
    assert mine.read_text().startswith("M 54 300")


@pytest.mark.parametrize(
    "args",
    [
        ["missing.csv", "--eng", "x.eng"],
        ["{bad}", "--eng", "x.eng"],
        ["{good}", "--eng", "x.txt"],
        ["{good}", "--eng", "x.eng", "--max-points", "2"],
        ["{good}", "--eng", "x.eng", "--delays", "six"],
        ["{good}", "--eng", "x.eng", "--name", "two words"],
    ],
)
def test_cli_export_bad_input_exits_2(tmp_path, monkeypatch, capsys, args):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.eng").write_text("M 54 300 0 1.2 2 me\n0.1 ten\n")
    (tmp_path / "good.eng").write_text("M 54 300 0 1.2 2 me\n0.1 10\n0.5 12\n0.6 0\n")
    args = [a.replace("{bad}", "bad.eng").replace("{good}", "good.eng") for a in args]
    assert main(["export", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("srbfdp: error:")
    assert not (tmp_path / "x.eng").exists()


@needs_realdata
def test_export_real_firing_fire3(tmp_path):
    """raider_ttu fire3 (175 Hz, noisy load cell): impulse within 1 % of the trapezoid of the trace."""
    import pandas as pd

    src = REALDATA / "raider_ttu" / "fire3.csv"
    out = tmp_path / "fire3.eng"
    assert main(["export", str(src), "--eng", str(out), "--motor", str(ROOT / "configs" / "raider_ttu.yaml")]) == 0
    raw = pd.read_csv(src)
    t0 = raw["Time"].to_numpy()
    f0 = np.clip(raw["LC (lbf)"].to_numpy() * 4.4482216152605, 0, None)
    h, t, f = read_eng(out)
    assert np.trapezoid(f, t) == pytest.approx(np.trapezoid(f0, t0), rel=0.01)
    assert f[-1] == 0.0 and t.size <= 33
    assert h.diameter_mm == pytest.approx(1.8 * 25.4, abs=0.1)


@needs_realdata
def test_export_without_load_cell_writes_the_model_thrust(tmp_path, capsys):
    """raider_ttu fire1: the load cell reads exactly 0; the modelled thrust is written and said."""
    out = tmp_path / "fire1.eng"
    assert main(["export", str(REALDATA / "raider_ttu" / "fire1.csv"), "--eng", str(out), "--motor",
                 str(ROOT / "configs" / "raider_ttu.yaml")]) == 0
    assert "model" in capsys.readouterr().out
    text = out.read_text()
    assert "modelled axial thrust" in text
    h, t, f = read_eng(out)
    assert f.max() > 0 and f[-1] == 0.0


# ---- a .eng read as a thrust-only firing ----------------------------------------------------------

@needs_realdata
def test_real_firing_round_trip_through_eng(tmp_path, capsys):
    """openMotor o3100 (223.csv with its motor.ric) to .eng and back: the points read are the points
    written to the format's precision (4 decimals of s, 3 of N), the impulse is the trace's within
    0.5 %, and writing the .eng again reproduces it."""
    import pandas as pd

    from srbfdp.commands.export import export_eng
    from srbfdp.diagnose.ballistics import ballistic_figures

    folder = REALDATA / "openmotor_real" / "o3100"
    out = tmp_path / "o3100.eng"
    run = export_eng(folder / "223.csv", out, motor_path=folder / "motor.ric")
    h, t, f = read_eng(out)
    np.testing.assert_allclose(t[1:], run.time, atol=0.5e-4, rtol=0)
    np.testing.assert_allclose(f[1:], run.thrust, atol=0.5e-3, rtol=0)
    raw = pd.read_csv(folder / "223.csv")
    ref = trapz(np.clip(raw["force (n)"].to_numpy(float), 0, None), raw["time (s)"].to_numpy(float))
    assert trapz(f, t) == pytest.approx(ref, rel=0.005)
    # the header from the .ric: 4 grains of 127.4 mm x 209.6 mm, openMotor's 15.545 kg loaded
    assert h.diameter_mm == pytest.approx(127.4) and h.length_mm == pytest.approx(4 * 209.6)
    assert h.propellant_mass_kg == pytest.approx(15.545, rel=0.003)
    # the figures of the written curve, a thrust-only firing
    b = run.ballistics
    assert b.total_impulse_Ns == pytest.approx(trapz(f, t), rel=1e-4)
    assert b.motor_class == "O" and b.max_pressure_Pa is None and b.delivered_cstar_m_s is None
    assert b.delivered_isp_s == pytest.approx(b.total_impulse_Ns / (h.propellant_mass_kg * 9.80665))
    assert b == ballistic_figures(t, None, f, propellant_mass_kg=h.propellant_mass_kg)
    assert 0 < b.burn_time_s <= b.action_time_s < t[-1]
    # round trip: the .eng written again is the same curve
    again = tmp_path / "again.eng"
    assert main(["export", str(out), "--eng", str(again)]) == 0
    assert "class" in capsys.readouterr().out and "burn time" in again.read_text()
    h2, t2, f2 = read_eng(again)
    assert h2 == h
    np.testing.assert_allclose(t2, t, atol=1e-4, rtol=0)
    np.testing.assert_allclose(f2, f, atol=1e-3, rtol=0)


@pytest.mark.parametrize(
    "text,line,what",
    [
        ("; a comment\n\n; another\n", "header", "no header"),
        ("; maker's note\nM 54 300 0 1.2 2 me\n0.1 10\n; mid-curve comment\n0.2 1O\n0.3 0\n", "line 5", "text"),
        ("M 54 300 0 1.2 2 me\n0.1 10\n0.3 12\n0.3 11\n0.4 0\n", "line 4", "increasing"),
        ("M 54 300 0 1.2 2 me\n0.1 10\n\n0.3 12\n0.2 0\n", "line 5", "not after 0.3 s on line 4"),
        ("; c\nM 54 x 0 1.2 2 me\n0.1 10\n0.2 0\n", "line 2", "numbers"),
    ],
)
def test_cli_bad_eng_names_the_line(tmp_path, capsys, text, line, what):
    """A bad .eng: exit 2, one line naming the file and its line (comments and blank lines counted)."""
    bad = tmp_path / "bad.eng"
    bad.write_text(text)
    assert main(["export", str(bad), "--eng", str(tmp_path / "out.eng")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.eng" in err[0] and f": {line}: " in err[0] and what in err[0], err
    assert not (tmp_path / "out.eng").exists()


@pytest.mark.parametrize("command", [["analyze"], ["characterize"], ["track"], ["predict", "--horizon", "1s"]])
def test_commands_that_need_pressure_refuse_a_eng_in_one_line(tmp_path, capsys, command):
    eng = tmp_path / "m.eng"
    eng.write_text("M 54 300 0 1.2 2 me\n0.1 10\n0.5 12\n0.6 0\n")
    design = ROOT / "configs" / "subscale-demo.yaml"
    assert main([command[0], str(eng), "--motor", str(design), *command[1:]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "m.eng" in err[0] and "thrust curve only" in err[0] and "srbfdp export" in err[0], err


def test_eng_as_the_thrust_file_of_a_pressure_record(tmp_path):
    """--thrust-file takes a .eng: its curve interpolated onto the pressure clock."""
    import pandas as pd

    from srbfdp.io.firing import read_firing

    t = np.arange(0.0, 1.0, 1e-3)
    pd.DataFrame({"time_s": t, "pressure_Pa": 101325.0 + 4e6 * np.sin(np.pi * t) ** 2}).to_csv(tmp_path / "p.csv",
                                                                                            index=False)
    eng = tmp_path / "f.eng"
    eng.write_text("; curve\nM 54 300 0 1.2 2 me\n0.1 300\n0.5 420\n0.9 0\n")
    fir = read_firing(tmp_path / "p.csv", thrust_path=eng)
    np.testing.assert_allclose(fir.thrust, np.interp(fir.time, [0.0, 0.1, 0.5, 0.9], [0.0, 300.0, 420.0, 0.0]),
                               atol=1e-9)
    assert any(".eng thrust curve" in n for n in fir.notes)
