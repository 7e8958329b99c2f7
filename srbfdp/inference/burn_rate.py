"""Burn-rate characterisation: fit r = a p^n from firings (pure numpy, no I/O).

Two ways to get burn-rate points (r, p), then one weighted least-squares fit of

    ln r = ln a + n ln p                                                        (BR-1)

Definitions (docs/model.md symbols; SI throughout, p absolute):

* **ignition** t_ig: the first time the gauge pressure p - p_a reaches 10 % of its peak (linear
  between samples), the start of the action time; its end is the last such time.
* **web burnout** t_bo, by the tangent-bisector construction of the ballistic figures
  (:mod:`srbfdp.numerics.tangent_bisector`, one implementation): the tail-off tangent is the
  least-squares line through the run of samples around the steepest descent after the peak whose
  slope is at least half the steepest, the run's first sample is the knee t_k; the plateau
  tangent is the least-squares line through the pressure over the 10 % of the action time before
  the knee; in axes scaled by the action time and the peak gauge pressure, the bisector of the
  angle the two tangents make at their intersection meets the curve at t_bo. A trace whose
  pressure never falls below half its peak after the peak has no burnout
  (:class:`~srbfdp.errors.InputError`).
* **burn time** t_b = t_bo - t_ig.

Classic method (several firings of one grain at different throats, "web over burn time"):

    r_i = w / t_b,i ,   p_i = (1/t_b,i) integral_{t_ig}^{t_bo} p dt                  (BR-2)

with w the design web thickness (``Grain.web_thickness``).

Mass-balance method (each firing's r(t) along the burn; docs/model.md, "Quasi-steady limit"
of Eq. 9, rho << rho_p, no gas storage term):

    rho_p S_b(R) dR/dt = p s_t / c*                                               (BR-3)

Separating variables, with V_b(R) = V(R) - V0 = integral_0^R f(R') dR' the propellant volume
burnt (docs/model.md, "Burning area and free volume"),

    V_b(R(t)) = (s_t / (c* rho_p)) integral_{t_ig}^{t} p dt'                      (BR-4)

which is inverted on the monotone table V_b(R) (no time stepping), and

    r(t) = p(t) s_t / (c* rho_p S_b(R(t))).                                       (BR-5)

c* is either the design's, or fixed by the web constraint R(t_bo) = w (the "mass-balance / web
constraint" method):

    c* = s_t integral_{t_ig}^{t_bo} p dt / (rho_p V_b(w))                         (BR-6)

With (BR-6) the throat area cancels from (BR-5): r(t) = p(t) V_b(w) / (S_b(R) int p dt), so
the throat of each firing does not matter; with the design c* it does. The r(t) samples inside
the window [t_ig + 0.1 t_b, t_k] (after the ignition transient has settled, before the knee
where the sliver and the tail-off break the quasi-steady balance; erosive burning near ignition
is excluded by the same window) are binned in ln p (equal widths) and each bin gives a point
(mean ln p, mean ln r) weighted by its sample count.

Fit: weighted least squares on (BR-1); the covariance is s^2 (X^T W X)^-1 with the residual
variance s^2 = sum w e^2 / (N - 2) (Birge ratio scaling); with no residual degree of freedom
(two points) the spreads are NaN and ``notes`` says so. The law is reported as a_ref at p_ref, p_ref the weighted geometric mean pressure of
the points (where ln a_ref and n are uncorrelated), and as a in mm/s at MPa^n.

Piecewise law: two segments split at one pressure, each with its own (a, n), tried only when
each side has more points than its 2 parameters (>= 3); it is kept only when the Schwarz
criterion (BIC, an approximation to the log evidence; the split pressure counted as a fifth
parameter) improves by more than 2 over the single law; when several firings are pooled each
segment must hold points of at least two firings (else it fits one firing's own offset), and
each segment's n must lie in [0, 1) like any design tab; otherwise ``piecewise_reason`` says why
not.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..motor import BurnRateLaw, BurnRateTab, Grain
from ..numerics.sampling import window_integral, window_samples
from ..numerics.tangent_bisector import REFERENCE_FRACTION, action_bounds, tangent_bisector

__all__ = [
    "BurnTimes", "RatePoint", "PowerLawSegment", "BurnRateFit", "burn_times", "web_point",
    "mass_balance_rate", "binned_points", "fit_power_law", "characterize_points",
]

MPA = 1.0e6


@dataclass(frozen=True)
class BurnTimes:
    """Ballistic times of one firing [s] and the pressures they are defined with [Pa]."""

    ignition_s: float
    knee_s: float
    burnout_s: float
    action_end_s: float
    peak_gauge_pa: float

    @property
    def burn_time_s(self) -> float:
        return self.burnout_s - self.ignition_s


@dataclass(frozen=True)
class RatePoint:
    """One burn-rate point: r [m/s] at p [Pa] from firing ``source``, with its fit weight."""

    source: str
    pressure: float
    rate: float
    weight: float = 1.0
    burn_time_s: float | None = None
    cstar: float | None = None  # [m/s] the c* used by the mass balance (BR-6 or the design's)


@dataclass(frozen=True)
class PowerLawSegment:
    """r = a_ref (p/p_ref)^n on [p_min, p_max) with its 1-sigma spreads."""

    a_ref: float  # [m/s]
    p_ref: float  # [Pa]
    n: float
    a_ref_std: float  # [m/s]
    n_std: float
    corr: float  # correlation of (ln a_ref, n) -- ~0 at the weighted geometric-mean p_ref
    p_min: float
    p_max: float
    n_points: int
    rss: float  # weighted residual sum of squares in ln r
    dof: int

    @property
    def a_mpa(self) -> float:
        """a in mm/s at MPa^n: r [mm/s] = a_mpa * (p [MPa])^n."""
        return self.a_ref * 1e3 / (self.p_ref / MPA) ** self.n

    @property
    def a_mpa_std(self) -> float:
        """1-sigma of a_mpa, propagated from (ln a_ref, n) with their covariance."""
        L = np.log(MPA / self.p_ref)  # ln a_mpa = ln a_ref + n ln(1 MPa / p_ref) + const
        sl = self.a_ref_std / self.a_ref
        var = sl**2 + (L * self.n_std) ** 2 + 2 * L * self.corr * sl * self.n_std
        return float(self.a_mpa * np.sqrt(max(var, 0.0)))

    @property
    def corr_a_mpa_n(self) -> float:
        """Correlation of (ln a_mpa, n)."""
        L = np.log(MPA / self.p_ref)
        sl = self.a_ref_std / self.a_ref
        cov = self.corr * sl * self.n_std + L * self.n_std**2
        sd = np.sqrt(max(sl**2 + (L * self.n_std) ** 2 + 2 * L * self.corr * sl * self.n_std, 0.0))
        return float(cov / (sd * self.n_std)) if sd > 0 and self.n_std > 0 else float("nan")


@dataclass(frozen=True)
class BurnRateFit:
    """The fitted burn-rate law: the single law, the points, and a piecewise law if kept."""

    law: PowerLawSegment
    points: tuple[RatePoint, ...]
    method: str  # "web" (BR-2) | "mass-balance" (BR-3..6) | "single-firing"
    cstar_source: str  # "web-constraint" | "design" | "-"
    pressure_range: tuple[float, float]  # [Pa]
    segments: tuple[PowerLawSegment, ...] = ()
    piecewise_reason: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def a_ref(self) -> float:
        return self.law.a_ref

    @property
    def n(self) -> float:
        return self.law.n

    def burn_rate_law(self) -> BurnRateLaw:
        """The fitted law as design tabs: the piecewise law when kept, else the single one."""
        if not self.segments:
            return BurnRateLaw.single(self.law.a_ref, self.law.n, self.law.p_ref)
        tabs = []
        for i, s in enumerate(self.segments):
            tabs.append(BurnRateTab(a_ref=s.a_ref, n=s.n, p_ref=s.p_ref,
                                    p_min=0.0 if i == 0 else s.p_min,
                                    p_max=float("inf") if i == len(self.segments) - 1 else s.p_max))
        return BurnRateLaw(tuple(tabs))


# ---- ballistic times -------------------------------------------------------------------------

def burn_times(time, pressure, ambient_pressure: float = 101325.0, source: str = "") -> BurnTimes:
    """Ignition (10 % of peak), knee, web burnout (tangent bisector) and action end; see the module doc.

    The action time and the tangent-bisector construction are those of the ballistic figures
    (:func:`srbfdp.numerics.tangent_bisector.action_bounds` and
    :func:`~srbfdp.numerics.tangent_bisector.tangent_bisector`, one implementation), on the
    gauge pressure p - p_a.

    Parameters
    ----------
    time, pressure : array_like
        Samples [s], absolute chamber pressure [Pa].
    ambient_pressure : float
        p_a [Pa]; the 10 % thresholds apply to the gauge pressure p - p_a.

    Raises
    ------
    InputError
        Too few samples, no rise above ambient, a record that ends during the burn (the
        pressure never falls below half its peak after the peak) or no tangent-bisector
        construction.
    """
    t = np.asarray(time, dtype=float)
    pg = np.asarray(pressure, dtype=float) - ambient_pressure
    if t.size < 10:
        raise InputError("too few samples to find the burn", source=source)
    i_pk = int(np.argmax(pg))
    pk = float(pg[i_pk])
    if not pk > 0:
        raise InputError("the pressure never rises above ambient", source=source)
    if np.min(pg[i_pk:]) > 0.5 * pk:
        raise InputError("no web burnout in the trace: the pressure never falls below half its peak "
                         "after the peak (the record ends during the burn)", source=source)
    t_on, t_off = action_bounds(t, pg, REFERENCE_FRACTION)
    tb = tangent_bisector(t, pg, t_on, t_off) if t_on is not None else None
    if tb is None:
        raise InputError("no tail-off descent found for the tangent-bisector web burnout", source=source)
    return BurnTimes(ignition_s=t_on, knee_s=min(tb.knee_s, tb.burnout_s), burnout_s=tb.burnout_s,
                     action_end_s=t_off, peak_gauge_pa=pk)


def web_point(time, pressure, web: float, *, ambient_pressure=101325.0, source="") -> RatePoint:
    """The classic point of one firing (BR-2): r = w / t_b against the time-average pressure over t_b."""
    t = np.asarray(time, dtype=float)
    p = np.asarray(pressure, dtype=float)
    bt = burn_times(t, p, ambient_pressure, source)
    tb = bt.burn_time_s
    pbar = window_integral(t, p, bt.ignition_s, bt.burnout_s) / tb
    return RatePoint(source=source, pressure=pbar, rate=web / tb, weight=1.0, burn_time_s=tb)


# ---- mass balance ----------------------------------------------------------------------------

def mass_balance_rate(time, pressure, grain: Grain, density: float, throat_area: float,
                      cstar: float | None = None, *, ambient_pressure=101325.0, source=""):
    """r(t) along the burn from the measured p(t) (BR-3..BR-6).

    Returns ``(t, p, r, R, cstar, times)``: the samples between ignition and burnout (both
    interpolated onto the ends), the burn
    rate [m/s], the web R(t) [m], the c* used [m/s] (BR-6 when ``cstar`` is None) and the
    :class:`BurnTimes`.
    """
    t = np.asarray(time, dtype=float)
    p = np.asarray(pressure, dtype=float)
    bt = burn_times(t, p, ambient_pressure, source)
    w = grain.web_thickness
    web_tab = np.linspace(0.0, w, 2001)
    vb_tab = grain.free_volume(web_tab) - grain.initial_free_volume  # V_b(R), increasing
    # the samples of the burn with its ends interpolated, so the running integral reaches the
    # whole (BR-6) integral at burnout and R(t_bo) = w holds
    ti, pi = window_samples(t, p, bt.ignition_s, bt.burnout_s)
    from ..physics.burn import cumtrapz

    I = cumtrapz(pi, ti) + 0.0
    I_total = window_integral(t, p, bt.ignition_s, bt.burnout_s)
    if cstar is None:
        cstar = throat_area * I_total / (density * vb_tab[-1])  # (BR-6)
    vb = throat_area * I / (cstar * density)  # (BR-4)
    R = np.interp(vb, vb_tab, web_tab)
    sb = grain.burn_area(R)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(sb > 0, pi * throat_area / (cstar * density * sb), np.nan)  # (BR-5)
    return ti, pi, r, R, float(cstar), bt


def binned_points(t, p, r, times: BurnTimes, *, n_bins: int = 8, source="", cstar=None,
                  start_fraction: float = 0.1) -> list[RatePoint]:
    """Bin the r(t) samples of the window [t_ig + start_fraction t_b, t_knee] in ln p (module doc)."""
    t0 = times.ignition_s + start_fraction * times.burn_time_s
    keep = (t >= t0) & (t <= times.knee_s) & np.isfinite(r) & (r > 0) & (p > 0)
    if keep.sum() < 3:
        raise InputError("too few samples between the settled pressure and the burnout knee "
                         "for a burn-rate fit", source=source)
    lp, lr = np.log(p[keep]), np.log(r[keep])
    lo, hi = lp.min(), lp.max()
    if hi - lo < 1e-9:
        edges = np.array([lo - 1e-9, hi + 1e-9])
    else:
        edges = np.linspace(lo, hi, n_bins + 1)
    idx = np.clip(np.searchsorted(edges, lp, side="right") - 1, 0, len(edges) - 2)
    cnt = np.bincount(idx, minlength=len(edges) - 1)
    slp = np.bincount(idx, lp, minlength=len(edges) - 1)
    slr = np.bincount(idx, lr, minlength=len(edges) - 1)
    ok = cnt >= 1
    mp, mr = slp[ok] / cnt[ok], slr[ok] / cnt[ok]
    return [RatePoint(source=source, pressure=float(np.exp(a)), rate=float(np.exp(b)), weight=float(c),
                      burn_time_s=times.burn_time_s, cstar=cstar) for a, b, c in zip(mp, mr, cnt[ok])]


# ---- fit -------------------------------------------------------------------------------------

def fit_power_law(pressure, rate, weight=None) -> PowerLawSegment:
    """Weighted least squares of ln r = ln a_ref + n ln(p/p_ref) (BR-1), p_ref the weighted geometric mean."""
    p = np.asarray(pressure, dtype=float)
    r = np.asarray(rate, dtype=float)
    w = np.ones_like(p) if weight is None else np.asarray(weight, dtype=float)
    if p.size < 2:
        raise InputError("a power-law fit needs at least two points")
    x = np.log(p)
    y = np.log(r)
    xm = float(np.sum(w * x) / np.sum(w))
    p_ref = float(np.exp(xm))
    X = np.column_stack((np.ones_like(x), x - xm))
    XtW = X.T * w
    A = XtW @ X
    if np.linalg.cond(A) > 1e12:
        raise InputError("the points span no pressure range: n cannot be fitted "
                         "(give firings at different throats, or one firing with a pressure range)")
    beta = np.linalg.solve(A, XtW @ y)
    e = y - X @ beta
    rss = float(np.sum(w * e**2))
    dof = int(p.size - 2)
    # weights are relative (sample counts or 1): the scale comes from the residual scatter
    s2 = rss / dof if dof > 0 else np.nan  # NaN spreads with no residual degree of freedom
    cov = np.linalg.inv(A) * s2
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None)) if dof > 0 else np.full(2, np.nan)
    corr = float(cov[0, 1] / (sd[0] * sd[1])) if dof > 0 and sd[0] > 0 and sd[1] > 0 else float("nan")
    a_ref = float(np.exp(beta[0]))
    return PowerLawSegment(a_ref=a_ref, p_ref=p_ref, n=float(beta[1]), a_ref_std=float(a_ref * sd[0]),
                           n_std=float(sd[1]), corr=corr, p_min=float(p.min()), p_max=float(p.max()),
                           n_points=int(p.size), rss=rss, dof=dof)


def _bic(rss, n_pts, k):
    return n_pts * np.log(max(rss, 1e-300) / n_pts) + k * np.log(n_pts)


def _piecewise(p, r, w, single: PowerLawSegment, src=None):
    """The best two-segment law and why it is (not) kept; see the module doc."""
    order = np.argsort(p)
    p, r, w = p[order], r[order], w[order]
    src = np.zeros(p.size, dtype=int) if src is None else np.asarray(src)[order]
    several = np.unique(src).size > 1
    N = p.size
    if N < 6:
        return (), f"not tried: {N} points, a two-segment law needs at least 3 per segment (more than its 2 parameters)"
    best = None
    unphysical = 0
    for k in range(3, N - 2):  # small N: a loop over split positions, not over samples
        if p[k - 1] == p[k]:
            continue
        if several and (np.unique(src[:k]).size < 2 or np.unique(src[k:]).size < 2):
            continue  # pooled firings: a segment must rest on two firings, not one firing's offset
        s1 = fit_power_law(p[:k], r[:k], w[:k])
        s2 = fit_power_law(p[k:], r[k:], w[k:])
        if not (0.0 <= s1.n < 1.0 and 0.0 <= s2.n < 1.0):
            unphysical += 1
            continue  # a design tab needs 0 <= n < 1 (docs/model.md symbols)
        rss = s1.rss + s2.rss
        if best is None or rss < best[0]:
            best = (rss, k, s1, s2)
    if best is None and unphysical:
        return (), f"not kept: every admissible split gives a segment with n outside [0, 1) ({unphysical} tried)"
    if best is None:
        return (), ("not tried: no split leaves 3 points and two firings on each side" if several
                    else "not tried: no pressure gap to split at")
    rss2, k, s1, s2 = best
    # BIC on the weighted residuals (weights normalised to mean 1 so that N counts the points)
    wn = w.mean()
    b1 = _bic(single.rss / wn, N, 2)
    b2 = _bic(rss2 / wn, N, 5)
    split = float(np.sqrt(p[k - 1] * p[k]))
    if b2 < b1 - 2.0:
        s1 = PowerLawSegment(**{**s1.__dict__, "p_min": 0.0, "p_max": split})
        s2 = PowerLawSegment(**{**s2.__dict__, "p_min": split, "p_max": float("inf")})
        return (s1, s2), f"kept: BIC {b2:.1f} against {b1:.1f} for one law (split at {split / MPA:.3f} MPa)"
    return (), (f"not kept: the best split at {split / MPA:.3f} MPa gives BIC {b2:.1f} against {b1:.1f} "
                "for one law (an improvement of more than 2 is required)")


def characterize_points(points, method: str, cstar_source: str = "-", notes=()) -> BurnRateFit:
    """Fit (BR-1) to the points, single law plus the piecewise test."""
    pts = tuple(points)
    p = np.array([q.pressure for q in pts])
    r = np.array([q.rate for q in pts])
    w = np.array([q.weight for q in pts])
    if p.size < 2:
        raise InputError("one burn-rate point gives no pressure exponent: give several firings at "
                         "different throats, or use --method single-firing")
    if np.log(p.max() / p.min()) < 0.02:
        raise InputError(f"the points span only {p.min() / MPA:.3f}-{p.max() / MPA:.3f} MPa: "
                         "no pressure range to fit n on")
    law = fit_power_law(p, r, w)
    notes = list(notes)
    if law.dof == 0:
        notes.append("two points and two parameters: no residual scatter, so no uncertainty "
                     "(use --method mass-balance for binned points along each burn)")
    _, src = np.unique([q.source for q in pts], return_inverse=True)
    segs, why = _piecewise(p, r, w, law, src)
    return BurnRateFit(law=law, points=pts, method=method, cstar_source=cstar_source,
                       pressure_range=(float(p.min()), float(p.max())), segments=segs,
                       piecewise_reason=why, notes=tuple(notes))
