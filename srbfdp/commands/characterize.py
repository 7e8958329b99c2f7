"""``srbfdp characterize``: fit the burn-rate law r = a p^n from firings and write it into a design.

Methods (equations BR-1..BR-6 in :mod:`srbfdp.inference.burn_rate`):

* ``web`` (default for several firings): the classic method, several firings of one grain at
  different throats; per firing r = w / t_b (web over the burn time from the 10 %-of-peak
  ignition to the tangent-bisector web burnout) against the time-average absolute pressure over
  t_b.
* ``mass-balance``: per firing, r(t) from the measured p(t) through the quasi-steady mass
  balance rho_p S_b(R) dR/dt = p s_t / c* (docs/model.md, "Quasi-steady limit"), with c* fixed
  by the web constraint R(t_bo) = w (``--cstar web``, default; the throat cancels) or the
  design's (``--cstar design``; the throat of each design matters), binned in pressure inside
  the window from 10 % of the burn after ignition to the burnout knee, pooled over firings.
* ``single-firing`` (default for one firing, as static-fire-toolkit does): the mass-balance
  method on one firing's pressure range. Erosive burning and the ignition transient are excluded
  only by the window; a near-neutral grain gives a narrow pressure range and a wide n.

Each firing's design: ``--motor`` for all, else the design beside each firing (``<stem>.yaml``,
``motor.yaml`` ...). With ``--out LAW.yaml`` the first firing's design is written with the fitted
law as ``propellant.burn_rate`` (the piecewise tabs when the evidence keeps them; a learned
baseline is dropped, it belonged to the old law) and a ``calibration`` block with the method,
the points and the spreads; the plot of r against p per firing with the fit is written beside
it as ``LAW.png``. Both through :func:`srbfdp.io.outputs.write_file_atomically`: an existing
file is replaced only with ``--force`` and only when srbfdp wrote it.

The plot goes beside the YAML (not into a report folder): the law and its figure travel together.

Real data (README, "Burn-rate characterisation"): raider_ttu fire1-6, web method a = 5.33 +- 1.7
mm/s at MPa^n, n = 0.48 +- 0.21 (mass balance 4.99 +- 0.43, 0.53 +- 0.06), against the
publisher's 4.454, 0.241. (Before the burn-rate characterisation took the ballistic figures'
tangent bisector, :mod:`srbfdp.numerics.tangent_bisector`, its own construction put fire6's
burnout at 1.12 s instead of 1.34 s, and the web method gave 3.36 +- 1.5, 0.82 +- 0.31.) The
publisher's numbers follow from its definitions (reproduced in tests/test_characterize.py): the
whole trimmed record (2.69-3.03 s, a ~1 s tail-off included) as the burn time instead of the
tangent-bisector t_b (1.31-1.72 s), gauge pressure, the web the weighed mass burns (16.09
against 16.51 mm), least squares in r; the burn time is what flattens n. o3100 + o3800 (mass
balance): a = 3.29 +- 0.17, n = 0.42 +- 0.04 against the .ric's 2.874 (1.467e-5 m/s/Pa^n), 0.382:
18-23 % faster over 2.2-5.6 MPa, as openMotor's under-predicted
pressure of these motors suggests.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import OptionError
from .common import ReaderOptions, beside_design, load_motor, read

__all__ = ["CharacterizeRun", "run_characterize", "METHODS"]

METHODS = ("auto", "web", "mass-balance", "single-firing")


@dataclass
class CharacterizeRun:
    fit: object  # srbfdp.inference.burn_rate.BurnRateFit
    firings: list  # (path, design path)
    out: Path | None
    plot: Path | None


def run_characterize(firing_paths, *, motor_path=None, out=None, force: bool = False,
                     reader: ReaderOptions | None = None, method: str = "auto", cstar: str = "web",
                     bins: int = 8) -> CharacterizeRun:
    """Fit r = a p^n from ``firing_paths`` (see the module doc); write the law when ``out`` is given."""
    from ..inference import burn_rate as br

    paths = [Path(p) for p in firing_paths]
    if not paths:
        raise OptionError("give at least one firing", field="FIRING")
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r} (known: {', '.join(METHODS)})", field="--method")
    if cstar not in ("web", "design"):
        raise OptionError(f"unknown c* source {cstar!r} (web or design)", field="--cstar")
    if bins < 1:
        raise OptionError("must be at least 1", field="--bins")
    if method == "auto":
        method = "single-firing" if len(paths) == 1 else "web"
    if method == "web" and len(paths) < 2:
        raise OptionError("the web-over-burn-time method needs several firings of one grain at different "
                          "throats (one firing gives one point and no pressure range); "
                          "use --method single-firing for one firing's pressure range", field="--method")
    if method == "single-firing" and len(paths) != 1:
        raise OptionError("single-firing takes one firing; for several use --method mass-balance or web",
                          field="--method")
    for p in paths:
        if not p.is_file():
            from ..errors import FiringFileError

            raise FiringFileError("file not found", source=str(p))
    designs = [Path(motor_path) if motor_path is not None else beside_design(p) for p in paths]
    png = None
    if out is not None:
        out = Path(out)
        if out.suffix.lower() not in (".yaml", ".yml"):
            raise OptionError("the design with the fitted law must end in .yaml or .yml", field="--out")
        png = out.with_suffix(".png")
        from ..io.outputs import check_file_target, check_output_path

        for target in (out, png):
            check_output_path(target, inputs=[*designs, *paths], folder=False)
            check_file_target(target, force=force)
    cache = {}
    points = []
    for p, d in zip(paths, designs):
        if d not in cache:
            cache[d] = load_motor(d)
        motor = cache[d]
        f = read(p, reader, motor.ambient_pressure)
        src = p.name if len({q.name for q in paths}) == len(paths) else str(p)
        if method == "web":
            points.append(br.web_point(f.time, f.pressure, motor.grain.web_thickness,
                                       ambient_pressure=motor.ambient_pressure, source=src))
        else:
            prop = motor.propellant
            t, pr, r, _R, cs, bt = br.mass_balance_rate(
                f.time, f.pressure, motor.grain, prop.density, motor.nozzle.throat_area,
                None if cstar == "web" else prop.cstar, ambient_pressure=motor.ambient_pressure, source=src)
            points += br.binned_points(t, pr, r, bt, n_bins=bins, source=src, cstar=cs)
    from ..errors import InputError

    try:
        fit = br.characterize_points(points, method, cstar_source="-" if method == "web" else
                                     ("web-constraint" if cstar == "web" else "design"))
    except InputError as exc:
        if exc.source is None:
            raise InputError(exc.message, source=", ".join(q.name for q in paths)) from None
        raise
    run = CharacterizeRun(fit=fit, firings=list(zip(paths, designs)), out=None, plot=None)
    if out is not None:
        base = cache[designs[0]]
        _write(run, base, out, png, force=force, method=method)
    return run


def _provenance(run, method) -> dict:
    from .. import __version__
    from ..io.outputs import file_sha256

    fit = run.fit
    L = fit.law
    return {
        "method": f"srbfdp characterize --method {method}: weighted least squares of ln r = ln a + n ln p "
                  "(srbfdp.inference.burn_rate, BR-1..BR-6)",
        "cstar": fit.cstar_source,
        "software": f"srbfdp {__version__}",
        "firings": [{"path": str(p), "sha256": file_sha256(p), "design": str(d)} for p, d in run.firings],
        "a_mm_s_MPa_n": L.a_mpa, "a_mm_s_MPa_n_std": L.a_mpa_std,
        "n": L.n, "n_std": L.n_std, "corr_ln_a_n": L.corr_a_mpa_n,
        "a_ref": L.a_ref, "a_ref_std": L.a_ref_std, "p_ref": L.p_ref, "corr_ln_a_ref_n": L.corr,
        "pressure_range_Pa": list(fit.pressure_range),
        "points": [{"source": q.source, "pressure_Pa": q.pressure, "rate_m_s": q.rate, "weight": q.weight,
                    "burn_time_s": q.burn_time_s, "cstar_m_s": q.cstar} for q in fit.points],
        "piecewise": fit.piecewise_reason,
        "notes": list(fit.notes),
    }


def _write(run, base, out: Path, png: Path, *, force: bool, method: str) -> None:
    from ..io.design_save import save_design
    from ..io.outputs import write_file_atomically

    fit = run.fit
    motor = base.with_changes(propellant=replace(base.propellant, burn_rate=fit.burn_rate_law()), baseline=None)
    L = fit.law
    comments = (f"Burn-rate law fitted by srbfdp characterize ({method}) from {len(run.firings)} firing(s);\n"
                f"a = {L.a_mpa:.4g} +- {L.a_mpa_std:.2g} mm/s at MPa^n, n = {L.n:.4f} +- {L.n_std:.4f}, "
                f"corr {L.corr_a_mpa_n:+.3f}; the rest of the design is {run.firings[0][1].name}'s.")
    run.out = save_design(motor, out, comments=comments, extra={"calibration": _provenance(run, method)},
                          force=force, command="characterize")
    fig = law_figure(fit)
    try:
        run.plot = write_file_atomically(png, lambda tmp: fig.savefig(tmp, format="png", dpi=110),
                                         force=force, command="characterize")
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def law_figure(fit):
    """r against p (log-log) per firing, with the fitted law (and the piecewise one when kept)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7, 4.8))
    sources = list(dict.fromkeys(q.source for q in fit.points))
    for s in sources:
        pts = [q for q in fit.points if q.source == s]
        ax.plot([q.pressure / 1e6 for q in pts], [q.rate * 1e3 for q in pts], "o", label=s, ms=5)
    lo, hi = fit.pressure_range
    pp = np.geomspace(lo / 1.1, hi * 1.1, 100)
    L = fit.law
    ax.plot(pp / 1e6, L.a_ref * (pp / L.p_ref) ** L.n * 1e3, "k-",
            label=f"a = {L.a_mpa:.3g} mm/s/MPa^n, n = {L.n:.3f} +- {L.n_std:.3f}")
    for sgm in fit.segments:
        q = pp[(pp >= sgm.p_min) & (pp < sgm.p_max)]
        ax.plot(q / 1e6, sgm.a_ref * (q / sgm.p_ref) ** sgm.n * 1e3, "--",
                label=f"segment n = {sgm.n:.3f} +- {sgm.n_std:.3f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pressure (absolute) [MPa]")
    ax.set_ylabel("burn rate [mm/s]")
    ax.set_title(f"srbfdp characterize: {fit.method}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
