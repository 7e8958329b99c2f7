"""``srbfdp calibrate``: the nominal parameters (c*, a_ref, the nozzle ablation speed, the noise
intensity) and the baseline k(R) from nominal firings, written as a calibrated design.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import OptionError
from ..io.outputs import file_sha256
from .common import ReaderOptions, load_motor, read

__all__ = ["CalibrateRun", "run_calibrate", "calibration_text"]


@dataclass(frozen=True)
class CalibrateRun:
    posterior: object  # srbfdp.inference.calibrate.CalibrationPosterior
    out: Path | None
    text: str


def calibration_text(post) -> str:
    """Posterior mean and spread, identifiable combinations and correlations, as printed."""
    d = post.design.propellant
    c = post.motor.propellant
    lines = [
        f"c*        {d.cstar:9.2f} -> {c.cstar:9.2f} m/s   (+- {post.cstar_rel_std:.2%})",
        "a_ref     " + ", ".join(f"{a.a_ref * 1e3:.4g} -> {b.a_ref * 1e3:.4g} mm/s" for a, b in zip(d.burn_rate.tabs, c.burn_rate.tabs))
        + f"   (x{post.a_scale:.4f}, +- {post.a_rel_std:.2%})",
        f"a_ref*c*  x{post.a_cstar_scale:.4f}   (+- {post.a_cstar_rel_std:.2%})",
        f"corr(ln c*, ln a_ref) = {post.correlation:+.3f}",
    ]
    if post.ablation_scale is not None:
        lines.append(f"nozzle ablation speed scale {post.ablation_scale:.3g} +- {post.ablation_scale_std:.2g}"
                     + (f" -> v_ref {post.ablation_speed:.3g} m/s" if post.ablation_identified else " (not identified; design kept)"))
    for f, D in zip(post.firings, post.D):
        extra = f", D = {D:.3g} Pa^2/s" if D is not None else ""
        if f.level is not None:
            extra += (f", quasi-steady level x{f.level:.4f} +- {f.level_se / f.level:.2%} (white-noise "
                      f"{f.level_se_white / f.level:.2%}; scatter along the burn {f.level_scatter:.1%}, drift "
                      f"{f.level_trend:+.1%}, block-mean discrepancy {f.level_discrepancy:.2%})")
        lines.append(f"  {Path(f.source).name}: {f.regime}, step {f.step * 1e3:.3g} ms x{f.decimation}, "
                     f"web scale {f.web_scale:.4f} +- {f.web_scale_sigma:.1%}{extra}")
    lines.append("identifiable:")
    lines += [f"  - {s}" for s in post.identifiable]
    return "\n".join(lines)


def run_calibrate(firing_paths, *, motor_path=None, out=None, force: bool = False,
                  reader: ReaderOptions | None = None, allow_anomalous: bool = False) -> CalibrateRun:
    """``srbfdp calibrate``: posterior of the nominal parameters; writes the calibrated design YAML.

    Parameters
    ----------
    firing_paths : list of path
        Nominal firings of the same motor design.
    motor_path : path, optional
        The design to calibrate (.yaml or .ric); default the one beside the first firing.
    out : path, optional
        Calibrated design (.yaml); nothing is written without it.
    allow_anomalous : bool
        Use firings that show a breach or another anomaly (refused otherwise), with a warning.
    """
    from .. import __version__
    from ..inference.calibrate import PRIOR_STD, SPREAD_METHOD, WEB_SIGMA, calibrate_firings
    from ..io.design_save import save_design

    paths = [Path(p) for p in firing_paths]
    if not paths:
        raise OptionError("give at least one nominal firing", field="FIRING")
    if motor_path is None:
        from .common import beside_design

        motor_path = beside_design(paths[0])
    if out is not None:
        out = Path(out)
        if out.suffix.lower() not in (".yaml", ".yml"):
            raise OptionError("the calibrated design must end in .yaml or .yml", field="--out")
        from ..io.outputs import check_file_target, check_output_path

        check_output_path(out, inputs=[motor_path, *paths], folder=False)
        check_file_target(out, force=force)
    motor = load_motor(motor_path)
    data = []
    firings = []
    for p in paths:
        f = read(p, reader, motor.ambient_pressure)
        firings.append(f)
        data.append((f.time, f.pressure, str(p)))
    from ..diagnose.screen import screen_calibration_firings  # a breached firing must not set c*

    screen_calibration_firings(firings, motor, allow_anomalous=allow_anomalous)
    post = calibrate_firings(data, motor)
    text = calibration_text(post)
    # the baseline k(R) along the web, learned on the calibrated design (issue: sister baseline)
    from ..diagnose.baseline import learn_baseline
    from ..errors import InputError

    calibrated = post.motor
    baseline_note = None
    try:
        base = learn_baseline(firings, post.motor, sources=[f"{Path(p).name} sha256:{file_sha256(p)}" for p in paths])
        calibrated = post.motor.with_changes(baseline=base)
        text += (f"\nbaseline k(R) over web {base.web[0] * 1e3:.2f}-{base.web[-1] * 1e3:.2f} mm: "
                 f"{base.correction.min():.4f}-{base.correction.max():.4f}, spread up to {base.spread.max():.2%}"
                 " (cubic smoothing spline, penalty by generalised cross-validation)")
    except InputError as exc:
        baseline_note = f"no baseline learned: {exc.one_line()}"
        text += "\n" + baseline_note
    if out is not None:
        s = post.summary()
        provenance = {
            "method": "srbfdp calibrate: Eq. 20 linear in (c*, a c*^2, a) by dynamical inference (Eq. 13-16) "
                      "where the sampling resolves the chamber, the quasi-steady level where it does not, "
                      "and the web burn time; Gaussian in (ln c*, ln a_ref)",
            "software": f"srbfdp {__version__}",
            "design": str(motor_path),
            "firings": [{"path": str(p), "sha256": file_sha256(p)} for p in paths],
            "reader": (reader or ReaderOptions()).as_dict(),
            "spread_method": SPREAD_METHOD,
            "prior_relative_std": PRIOR_STD,
            "web_sigma": WEB_SIGMA,
            "design_values": {"cstar": motor.propellant.cstar, "a_ref": [t.a_ref for t in motor.propellant.burn_rate.tabs],
                              "ablation_v_ref": motor.nozzle.ablation.v_ref},
            "a_ref_x_cstar": s["a_ref_x_cstar"],
            "correlation_ln_cstar_ln_a_ref": post.correlation,
            "nozzle_ablation": s["nozzle_ablation"],
            "noise_intensity_Pa2_s": {Path(f.source).name: D for f, D in zip(post.firings, post.D)},
            "identifiable": post.identifiable,
            "per_firing": s["firings"],
            "uncertainty_note": "uncertainty.cstar and uncertainty.a_ref are the marginal relative spreads; "
                                "they are strongly anti-correlated (see correlation), the product's spread is "
                                "a_ref_x_cstar.rel_std",
        }
        comments = (f"Calibrated by srbfdp calibrate from {len(paths)} nominal firing(s) of {motor.name}.\n"
                    + text)
        if baseline_note:
            provenance["baseline"] = baseline_note
        save_design(calibrated, out, comments=comments, extra={"calibration": provenance}, force=force)
    return CalibrateRun(posterior=post, out=out, text=text)
