"""The nominal baseline learned from sister firings: the design's effective throat corrected along the web.

Real designs miss real motors by more than a constant (erosive burning, the real grain's
regression, the burn-rate law's range), and the miss changes along the burn. From nominal
firings of the same motor this module learns the correction k(R) of the design's product
S_b(R) a c* (with the nozzle ablation): on a nominal firing the mass balance gives
s_et,design(t) / s_t(t) = k(R(t)), so k is that ratio as a function of the web.

- Each sister is reconstructed with Algorithm C (its own web calibration of the burn rate, so
  every firing's web runs from 0 to the design web at its burnout), the ratio s_et/s_t is
  block-averaged over the hole smoothing window (so successive points are nearly independent)
  and fitted against the web with a cubic smoothing spline whose penalty is chosen by
  generalised cross-validation (scipy's ``make_smoothing_spline``, Craven and Wahba 1979).
- With several sisters, k is the mean of their fits and its spread the standard deviation
  between them (ddof 1) in quadrature with the fit error; with one sister, the fit error alone.
  The fit error is local: over each tenth of the web, the squared mean residual of the block
  means about the spline (its bias where it cannot follow the data, e.g. the early-burn
  transient) plus their variance over their number.

When the sisters measured thrust, the nominal ratio of the load cell's throat F/(eta C_F p) to
the ablation law's is learned the same way (``thrust_correction``): a real nozzle erodes unlike
its law, and the fault mode compares throats relative to that nominal course.

The spread also holds the sisters' web-calibration uncertainty (the level of k follows their
burn-rate scale, known to half their tail-off spread over the burn time). It is one sigma,
relative to k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..motor import Baseline, Motor
from ..numerics.sampling import block_means, uniform_step
from ..results import Firing
from . import reconstruct as rc
from .calibration import web_burn_rate_scale, web_scale_sigma

#: Points of the stored web grid.
GRID_POINTS = 101


@dataclass(frozen=True)
class SisterFit:
    source: str
    web: np.ndarray  # block-mean web [m]
    ratio: np.ndarray  # block-mean s_et/s_t [-]
    fit: np.ndarray  # spline at the block webs [-]
    thrust_ratio: np.ndarray | None  # block-mean F/(eta C_F p) / s_t,law [-], when thrust was measured
    burn_rate_scale: float
    web_range: tuple[float, float]
    level_sigma: float = 0.0  # relative one-sigma of the sister's web calibration


def sister_ratio(firing: Firing, motor: Motor, method: str = "dynamic") -> SisterFit:
    """Block means of s_et/s_t against the web for one nominal firing, and their spline fit."""
    from scipy.interpolate import make_smoothing_spline  # here: analyze does not fit a baseline

    t, p = firing.time, firing.pressure
    window = rc.find_burn_window(t, p, motor.ambient_pressure)
    f_a, _ = web_burn_rate_scale(t, p, motor, window)
    rec = rc.reconstruct(t, p, motor, window, method=method, burn_rate_scale=f_a)
    ratio = rec.effective_throat_area / rec.nozzle_throat_area
    h, _ = uniform_step(t)
    block = max(rc.hole_smoothing_window(h, window.burnout - window.ignition), 3 * h)
    mask = rec.active & np.isfinite(ratio)
    _, wb = block_means(t, rec.web, mask, block)
    _, rb = block_means(t, ratio, mask, block)
    keep = np.r_[True, np.diff(wb) > 0]  # strictly increasing web for the spline
    wb, rb = wb[keep], rb[keep]
    tb = None
    if firing.thrust is not None:
        from .calibration import thrust_throat

        r_f = thrust_throat(t, p, firing.thrust, motor) / rec.nozzle_throat_area
        tb = block_means(t, np.where(np.isfinite(r_f), r_f, 1.0), mask, block)[1][keep]
    if wb.size < 8:
        from ..errors import FiringFileError

        raise FiringFileError("too short a burn to learn a baseline from (fewer than 8 blocks)", source=firing.source)
    spl = make_smoothing_spline(wb, rb)
    return SisterFit(firing.source, wb, rb, spl(wb), tb, f_a, (float(wb[0]), float(wb[-1])), web_scale_sigma(t, window))


def _local_fit_variance(fit: SisterFit, grid, web_thickness: float, width: float = 0.1):
    """Fit error variance along the web: within +-width/2 of the web thickness around each grid
    point, the squared mean residual (the spline's local bias where it cannot follow the data)
    plus the residual variance over the number of blocks there (the noise of the local mean)."""
    res = fit.ratio - fit.fit
    half = 0.5 * width * web_thickness
    lo = np.searchsorted(fit.web, grid - half)
    hi = np.searchsorted(fit.web, grid + half)
    c1 = np.concatenate(([0.0], np.cumsum(res)))
    c2 = np.concatenate(([0.0], np.cumsum(res**2)))
    n = np.maximum(hi - lo, 1)
    mean = (c1[hi] - c1[lo]) / n
    var = np.maximum((c2[hi] - c2[lo]) / n - mean**2, 0.0)
    return mean**2 + var / n


def learn_baseline(firings: list[Firing], motor: Motor, *, method: str = "dynamic",
                   sources: list[str] | None = None) -> Baseline:
    """k(R) and its spread from nominal sister firings (module docstring).

    Parameters
    ----------
    firings : list of Firing
        Nominal firings of the motor (SI).
    motor : Motor
        The design (without a baseline).
    sources : list of str, optional
        How to name the firings in the baseline (e.g. with their content hashes).
    """
    from scipy.interpolate import make_smoothing_spline

    fits = [sister_ratio(f, motor, method) for f in firings]
    lo = max(f.web_range[0] for f in fits)
    hi = min(f.web_range[1] for f in fits)
    grid = np.linspace(lo, hi, GRID_POINTS)
    curves = []
    fit_var = []
    for f in fits:
        spl = make_smoothing_spline(f.web, f.ratio)
        curves.append(spl(grid))
        fit_var.append(_local_fit_variance(f, grid, motor.grain.web_thickness))
    curves = np.array(curves)
    k = curves.mean(axis=0)
    fit_err = np.sqrt(np.mean(fit_var, axis=0) / len(fits))
    between = curves.std(axis=0, ddof=1) if len(fits) > 1 else np.zeros_like(k)
    # the sisters' web calibrations set k's level: their uncertainty is a common offset
    level = np.sqrt(np.mean([f.level_sigma**2 for f in fits]) / len(fits))
    spread = np.sqrt(between**2 + fit_err**2 + (level * k) ** 2) / k
    names = tuple(sources) if sources is not None else tuple(f.source for f in fits)
    thrust = None
    if all(f.thrust_ratio is not None for f in fits):
        thrust = np.mean([make_smoothing_spline(f.web, f.thrust_ratio)(grid) for f in fits], axis=0)
    return Baseline(web=grid, correction=k, spread=spread, sources=names, thrust_correction=thrust)
