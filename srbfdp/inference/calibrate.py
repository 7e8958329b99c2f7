"""Posterior of the identifiable nominal parameters from nominal firings (paper Sec. 4 and 7). Writes nothing.

Eq. 20 (docs/model.md 'Prognostics'), with ``sqrt(R_g T0) = c* Gamma`` and ``r_b = a rbar(p)``:

.. math::

    \\dot p = c^* \\Big[-\\frac{\\gamma \\Gamma^2 s_t p}{V}\\Big]
            + (a c^{*2}) \\Big[\\frac{\\gamma S_b \\rho_p \\Gamma^2 \\bar r(p)}{V}\\Big]
            - a \\Big[\\frac{\\gamma S_b p \\bar r(p)}{V}\\Big] + \\sqrt{D}\\,\\xi

since ``gamma Gamma sqrt(R_g T0) s_t p / V = gamma Gamma^2 c* s_t p / V`` and
``(gamma S_b/V)(rho_p R_g T0 - p) a rbar = a c*^2 gamma S_b rho_p Gamma^2 rbar/V - a gamma S_b p rbar/V``.
So theta = (c*, a c*^2, a) enter linearly. In units of the design (u1 = c*/c*_d,
u2 = (a/abar) u1^2, u3 = a/abar; abar = the design's a times the web scale below) the basis is
X1 = -gamma Gamma^2 c*_d s_t p/V, X2 = gamma S_b rho_p Gamma^2 c*_d^2 rbar/V, X3 = -gamma S_b p rbar/V.
Two additions, both linear: the nozzle throat ``s_t = s_t0 + w Delta s_t(t)`` (Delta s_t from the
design's ablation law, or one with v_ref = 1e-5 m/s when the design has none) gives the coefficient
u1 w, so the ablation speed scale w = v/v_ref follows from the slow drift; and after web burnout
the gas cools in the isentropic blow-down, ``sqrt(T/T0) = (p/p_bo)^((gamma-1)/(2 gamma))``, which
multiplies X1 (Eq. 20's T = T0 would bias c* by 5-15 % in the tail-off).

What the data identify:

* **a c*** (u2/u1): the quasi-steady level, ``p^(1-n) = a rho_p c* S_b / s_t``; every burning
  sample measures it. The posterior correlation of u1 and u2 is 0.99+.
* **c*** alone (u1): only where p is away from equilibrium. Used: the tail-off blow-down (S_b = 0
  after web burnout, ``dp/dt = -c* gamma Gamma^2 s_t p sqrt(T/T0) / V``), whose rate is the
  chamber's emptying time ``V/(Gamma s_t sqrt(R_g T0))``, down to :data:`TAIL_PRESSURE_RATIO`
  times the ambient pressure (choked). Not used: the ignition rise (it fills a cold chamber
  whose gas is not at T0; with it c* came out 6 % high in simulation), and the burn's pressure
  fluctuations, which tie the throat coefficient to a relaxation rate the two-state chamber does
  not have exactly (its slow mode is isothermal): the burn gets its own throat coefficient
  u1b, so the burn identifies the level u2/u1b only.
* **a** alone: from the burn time. The web burned between ignition and web burnout is the
  design's web thickness, so ``f_w = web / integral rbar dt`` (:func:`.calibration.web_burn_rate_scale`)
  measures a/a_d, with a stated one-sigma :data:`WEB_SIGMA` (1 %: web tolerance, the burnout's
  dating on the trace) plus the step over the burn time. With a c* from the level this gives c*
  too, usually better than the transients.
* u3 (the small -a p term, 1e-3 of the a c*^2 term) is not identified: its posterior is its prior.
* **D**, the process-noise intensity, per firing (after the sensor-noise correction of
  :mod:`.track`).

The combination is Gaussian in l = (ln c*/c*_d, ln a/a_d): the prior N(0, :data:`PRIOR_STD`^2)
each; the tail-off c* of the resolved firings, l_c = ln u1 (pooled fit: one coefficient vector,
one D per firing, Eq. 13-16 iterated); the web measurement l_a = ln f_w of each firing;
and for every firing the quasi-steady level l_c + l_a = ln(f L), L the level of
``y = (pdot - X1 - X3)/X2`` over the burn (spread below).

Spreads (issue 13): the white-noise posterior of Eq. 16 treats the samples as independent draws
about the model; the model error is correlated along the burn, and it gave a_ref*c* x0.9961 +-
0.01 % on an exact-design LDPM firing. So the level (a c*) and the ablation drift w come from the
regression of y on (1, throat drift) over the burn, for resolved firings too (their u2/u1b is
kept in ``dynamic_coefficients`` but not used), and c* alone from u1 of the tail-off; their spreads
are cluster-robust sandwiches over :data:`LEVEL_BLOCKS` equal-time blocks plus a discrepancy
from the block means of the residual (:func:`_quasi_steady_level`, :data:`SPREAD_METHOD`).
Measured by ``benchmarks/calibrate_coverage.py``.

Sensor noise: block means (:func:`.track.choose_decimation`, ``lambda n h <= 0.1``), the block
variance factor passed to the D estimate, and D corrected for ``2 sigma^2/(n^2 h)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, InputError
from ..motor import BURN_AREA_FLOOR, Ablation, Motor
from .models import LinearDriftModel
from .bayes import chol_solve, sufficient_stats, increments
from ..model.trace import trace_state
from ..numerics.sampling import block_average_variance_factor, decimate, savgol_smooth, uniform_step
from .track import burn_terms, choose_decimation, relaxation_rate, sensor_noise_variance
from ..numerics.threads import one_blas_thread
from ..physics.gas import Gamma_of

__all__ = ["FiringEvidence", "CalibrationPosterior", "calibrate_firings", "eq20_parameter_model",
           "PRIOR_STD", "WEB_SIGMA", "ABLATION_BASIS_SPEED"]

#: Prior one-sigma of ln(c*/c*_d) and ln(a/a_d) (and of u3): 30 % [-].
PRIOR_STD = 0.3
#: One-sigma of the web burn-rate scale as a measurement of a/a_d [-].
WEB_SIGMA = 0.01
#: Ablation speed of the basis when the design has none [m/s].
ABLATION_BASIS_SPEED = 1.0e-5
#: The ablation speed is called identified when its scale's posterior sd is below this [-].
ABLATION_IDENTIFIED_SD = 0.3
#: The dynamic path needs lambda h at most this (midpoint bias (lambda h)^2/12 <= 0.75 %) [-].
DYNAMIC_MAX_LAMBDA_H = 0.3
#: Tail-off data are used while p exceeds this multiple of the ambient pressure (choked flow) [-].
TAIL_PRESSURE_RATIO = 3.0
#: Equal-time blocks of the burn (and of the tail-off) for the block sandwich and the
#: discrepancy of the spreads (10-30 batches: Schmeiser, Oper. Res. 30, 556, 1982) [-].
LEVEL_BLOCKS = 10
#: How the spreads are made (recorded in the summary and the calibrated design).
SPREAD_METHOD = (
    "a_ref*c* and the nozzle ablation scale from the regression of the quasi-steady level y(t) on "
    "(1, throat drift) over the burn, c* alone from the tail-off blow-down (Eq. 13-16), a_ref from the "
    "burn time; spreads: cluster-robust sandwich over 10 equal-time blocks of the burn and of the "
    "tail-off (Liang & Zeger 1986; batch-means long-run variance, Newey & West 1987) instead of the "
    "white-noise posterior, plus for the level a model discrepancy equal to the block means of its "
    "residual, counted as one effective sample (Kennedy & O'Hagan 2001; Brynjarsdottir & O'Hagan 2014), "
    "and the design's rho_p S_b / s_t level uncertainty (burning area at least 5 %, density, throat) as one "
    "bias shared by every firing, marginalised")


@dataclass(frozen=True)
class FiringEvidence:
    """What one firing says (module docstring). SI; coefficients in design units."""

    source: str
    regime: str  # "dynamic" or "quasi-steady"
    step: float  # raw step [s]
    decimation: int
    relaxation_rate: float  # lambda [1/s]
    web_scale: float  # f_w [-]
    web_scale_sigma: float  # [-]
    span: tuple[float, float]  # [s]
    burnout: float  # [s]
    D: float | None = None  # process-noise intensity [Pa^2/s]
    sensor_noise_std: float | None = None  # [Pa]
    level: float | None = None  # quasi-steady y (a c* / (abar c*_d)) [-]
    level_se: float | None = None
    level_scatter: float | None = None  # relative std of y along the burn [-]
    level_trend: float | None = None  # relative change of y over the burn (linear fit) [-]
    level_discrepancy: float | None = None  # relative std of the level's block-mean residual [-]
    level_se_white: float | None = None  # the level's white-noise one-sigma, for comparison [-]
    dynamic_mean: np.ndarray | None = None  # this firing alone: (u1, u1 w, u2, u3)
    dynamic_std: np.ndarray | None = None
    notes: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("source", "regime", "step", "decimation", "relaxation_rate",
                                           "web_scale", "web_scale_sigma", "burnout", "D", "sensor_noise_std",
                                           "level", "level_se", "level_scatter", "level_trend",
                                           "level_discrepancy", "level_se_white")}
        d["span_s"] = list(self.span)
        if self.dynamic_mean is not None:
            d["dynamic_alone"] = {"names": list(COEF_NAMES), "mean": self.dynamic_mean.tolist(),
                                  "std": self.dynamic_std.tolist()}
        d["notes"] = list(self.notes)
        return d


COEF_NAMES = ("u_cstar_transient", "u_cstar_burn", "u_cstar_burn_x_w_ablation", "u_a_cstar2", "u_a")


@dataclass(frozen=True)
class CalibrationPosterior:
    """Posterior of the identifiable parameters and the calibrated design.

    ``log_mean``/``log_cov`` are over l = (ln c*/c*_d, ln a/a_d). Relative spreads are the
    standard deviations of the logs.
    """

    motor: Motor  # calibrated design
    design: Motor
    log_mean: np.ndarray
    log_cov: np.ndarray
    cstar: float  # [m/s]
    cstar_rel_std: float
    a_scale: float  # a/a_d [-] (every tab)
    a_rel_std: float
    a_cstar_scale: float  # (a c*)/(a_d c*_d) [-]
    a_cstar_rel_std: float
    correlation: float  # of ln c* and ln a
    ablation_scale: float | None  # v/v_ref of the basis
    ablation_scale_std: float | None
    ablation_speed: float | None  # calibrated v_ref [m/s] when identified
    ablation_identified: bool
    D: list[float | None]
    firings: list[FiringEvidence]
    dynamic_coefficients: dict | None
    identifiable: list[str]
    notes: tuple[str, ...] = field(default_factory=tuple)

    def summary(self) -> dict:
        pr, pd_ = self.motor.propellant, self.design.propellant
        return {
            "cstar_m_s": {"design": pd_.cstar, "mean": self.cstar, "rel_std": self.cstar_rel_std},
            "a_ref_m_s": {"design": [t.a_ref for t in pd_.burn_rate.tabs], "mean": [t.a_ref for t in pr.burn_rate.tabs],
                          "scale": self.a_scale, "rel_std": self.a_rel_std},
            "a_ref_x_cstar": {"scale": self.a_cstar_scale, "rel_std": self.a_cstar_rel_std},
            "correlation_ln_cstar_ln_a": self.correlation,
            "nozzle_ablation": {"scale": self.ablation_scale, "scale_std": self.ablation_scale_std,
                                "identified": self.ablation_identified, "v_ref_m_s": self.ablation_speed},
            "noise_intensity_Pa2_s": self.D,
            "identifiable": self.identifiable,
            "firings": [f.as_dict() for f in self.firings],
            "dynamic_coefficients": self.dynamic_coefficients,
            "spread_method": SPREAD_METHOD,
            "notes": list(self.notes),
        }


def _ablation_basis(motor: Motor) -> Ablation:
    abl = motor.nozzle.ablation
    return abl if abl.v_ref > 0 else dataclasses.replace(abl, v_ref=ABLATION_BASIS_SPEED)


def eq20_parameter_model(terms, motor: Motor, t, p, *, rate_scale: float, burnout: float,
                         p_burnout: float, burn_span: tuple[float, float] | None = None) -> LinearDriftModel:
    """Eq. 20 linear in (u1, u1b, u1b w, u2, u3) (module docstring), for :func:`.bayes.infer`.

    Inside ``burn_span`` (the quasi-steady burn) the throat term has its own coefficient u1b
    (with the ablation drift u1b w); outside it (ignition, tail-off) u1 with the design's
    ablation. The burn's pressure fluctuations tie the throat coefficient to a relaxation rate
    the two-state chamber does not have exactly (its slow mode is isothermal, Eq. 20's is
    adiabatic); a separate u1b keeps that model error out of c*, while the level u2/u1b is
    unaffected. Without ``burn_span`` every sample counts as burn.

    Parameters
    ----------
    terms : PressureTerms
        Known functions (S_b, V from the web; :func:`.track.burn_terms`).
    motor : Motor
        The design (c*_d, gamma, rho_p, rbar = the design's law).
    t, p : array_like
        The trace the terms came from (for the ablation basis Delta s_t(t)). [s], [Pa]
    rate_scale : float
        abar/a_d, the common factor on the design's burn rate in X2, X3. [-]
    burnout : float
        Web burnout [s]; after it X1 carries the isentropic cooling factor.
    p_burnout : float
        Pressure at burnout. [Pa]
    """
    pr = motor.propellant
    g, G2, cs, rho = pr.gamma, Gamma_of(pr) ** 2, pr.cstar, pr.density
    law = pr.burn_rate
    t = np.asarray(t, dtype=float)
    # the basis throat from the start of the terms' record (their first sample), not the burn's
    # ignition: the pre-ignition pressure ablates it too
    basis = trace_state(t, p, motor, ignition=terms.t[0], ablation=_ablation_basis(motor))
    ds = basis.throat_area - motor.nozzle.throat_area
    s0 = motor.nozzle.throat_area
    k = (g - 1.0) / (2.0 * g)

    def parts(x, tt):
        pp = np.maximum(x[:, 0], 1.0)
        sb = terms.at("burn_area", tt)
        V = terms.at("free_volume", tt)
        dsi = np.interp(tt, t, ds)
        r = law.rate(pp) * rate_scale
        n = law.exponent(pp)
        after = tt > burnout
        th = np.where(after, (pp / p_burnout) ** k, 1.0)
        e = np.where(after, k, 0.0)
        base = -g * G2 * cs * pp * th / V
        inb = np.ones_like(pp, dtype=bool) if burn_span is None else (tt >= burn_span[0]) & (tt <= burn_span[1])
        X1t = np.where(inb, 0.0, base * (s0 + dsi))
        X1a = np.where(inb, base * s0, 0.0)
        X1b = np.where(inb, base * dsi, 0.0)
        X2 = g * sb * rho * G2 * cs ** 2 * r / V
        X3 = -g * sb * pp * r / V
        U = np.stack([X1t, X1a, X1b, X2, X3], axis=-1)
        q = (1 + e) / pp
        v = np.stack([X1t * q, X1a * q, X1b * q, X2 * n / pp, X3 * (1 + n) / pp], axis=-1)
        return U, v

    return LinearDriftModel(lambda x, tt: parts(x, tt)[0][:, None, :], lambda x, tt: parts(x, tt)[1],
                            5, 1, COEF_NAMES, None, "Eq. 20 linear in (c*, c*_burn, c*_burn w, a c*^2, a), design units")


def _prepare(t, p, motor: Motor, max_lambda_h: float):
    """Burn window, web scale, terms, relaxation rate and the regime of one firing."""
    from ..diagnose import calibration as cal
    from ..diagnose.reconstruct import find_burn_window

    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    bw = find_burn_window(t, p, motor.ambient_pressure)
    f_w, note = cal.web_burn_rate_scale(t, p, motor, bw)
    notes = [note] if note else []
    h, uniform = uniform_step(t)
    burn_time = max(bw.burnout - bw.ignition, h)
    web_sigma = float(np.hypot(WEB_SIGMA, h / burn_time))
    terms = burn_terms(t, p, motor, bw.ignition, f_w)
    inside = (t >= bw.settled) & (t <= bw.burnout)
    lam = float(np.percentile(relaxation_rate(terms, t[inside], p[inside]), 95)) if inside.any() else np.inf
    regime = "dynamic" if (uniform and lam * h <= max_lambda_h) else "quasi-steady"
    if regime == "quasi-steady":
        notes.append(f"step {h * 1e3:.3g} ms against a chamber relaxation time {1e3 / lam:.3g} ms "
                     f"(lambda h = {lam * h:.2g}, dynamics used up to {max(max_lambda_h, 0):g}{'' if uniform else ', irregular sampling'}): the "
                     "chamber dynamics are not resolved; only the quasi-steady level (a c*) and the burn time (a) "
                     "are used")
    return bw, f_w, web_sigma, terms, lam, h, regime, notes


def _dynamic_increments(t, p, motor, bw, terms, lam, h, rate_scale):
    """Decimated increments over ignition .. last choked tail-off sample, and their bookkeeping."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    # the tail-off raises lambda (no (1-n) factor): take the larger
    lam_all = max(lam, float(np.percentile(relaxation_rate(terms, t, p)[t >= bw.ignition], 95)))
    choked = np.flatnonzero(p > TAIL_PRESSURE_RATIO * motor.ambient_pressure)
    t_b = t[choked[-1]] if choked.size else bw.action_end
    burn_time = bw.burnout - bw.ignition
    # burn block: end of the ignition transient .. web burnout; tail block: after web burnout
    span_b = (min(bw.settled + 5.0 / lam, bw.ignition + 0.5 * burn_time), bw.burnout)
    # the ignition rise is left out: it fills a cold chamber whose gas is not at T0, which
    # Eq. 20 does not describe (in simulation it biased c* by +6 %)
    sel = (t >= span_b[0]) & (t <= t_b)
    n_dec = choose_decimation(lam_all, h, float(t_b - span_b[0]))
    td, pd_ = decimate(t[sel], p[sel], n_dec)
    p_bo = float(np.interp(bw.burnout, t, p))
    model = eq20_parameter_model(terms, motor, t, p, rate_scale=rate_scale, burnout=bw.burnout, p_burnout=p_bo,
                                 burn_span=span_b)
    inc = increments(pd_, td, model)
    sigma2 = sensor_noise_variance(p[(t >= bw.settled) & (t <= bw.burnout)], lam, h, 0.0)
    return inc, n_dec, (float(td[0]), float(td[-1])), sigma2


def _pooled_fit(incs, vfs, m0, P0, max_iter=100, tol=1e-10):
    """One coefficient vector, one D per firing: Eq. 13-16 iterated to a fixed point."""
    M = m0.size
    prec0 = np.linalg.inv(P0)
    stats = [sufficient_stats(inc) for inc in incs]

    def scatter(inc, c):
        res = inc.r[:, 0] - inc.U[:, 0, :] @ c
        return float(res @ res)

    # start: each firing's D from a data-only-ish fit with D = 1 pooled
    Ds = [1.0] * len(incs)
    c = m0.copy()
    for it in range(max_iter):
        A = prec0.copy()
        w = prec0 @ m0
        for st, inc, D in zip(stats, incs, Ds):
            Ad, wd = st.normal(np.array([[1.0 / D]]), inc.h, True)
            A += Ad
            w += wd
        _, c_new = chol_solve(0.5 * (A + A.T), w)
        Ds_new = [inc.h / inc.K * scatter(inc, c_new) / vf for inc, vf in zip(incs, vfs)]
        done = it > 0 and np.max(np.abs(c_new - c)) < tol * (1 + np.max(np.abs(c))) and \
            max(abs(a - b) / b for a, b in zip(Ds_new, Ds)) < 1e-8
        c, Ds = c_new, Ds_new
        if done:
            break
    cov = np.linalg.inv(0.5 * (A + A.T))
    return c, 0.5 * (cov + cov.T), Ds


def _pooled_sandwich(incs, Ds, c, cov, burnouts):
    """:func:`block_sandwich` of the pooled fit: the scores ``(h/D_f) U_k e_k`` summed over
    :data:`LEVEL_BLOCKS` equal-time blocks of each firing's burn and of its tail-off (after
    ``burnouts``), the posterior covariance ``cov`` (prior included) as the bread."""
    Xs, es, labels, off = [], [], [], 0
    for inc, D, t_bo in zip(incs, Ds, burnouts):
        U = inc.U[:, 0, :]
        es.append(inc.r[:, 0] - U @ c)
        Xs.append(U * (inc.h / D))
        tail = inc.t_mid > t_bo
        lab = np.empty(inc.K, dtype=int)
        for k, part in enumerate((~tail, tail)):
            if part.any():
                lab[part] = time_blocks(inc.t_mid[part], LEVEL_BLOCKS) + k * LEVEL_BLOCKS
        labels.append(lab + off)
        off += 2 * LEVEL_BLOCKS
    return block_sandwich(np.concatenate(Xs), np.concatenate(es), np.concatenate(labels), bread=cov)


def _tail_discrepancy_var(incs, c, burnouts):
    """Variance of u1 from the tail-off's model discrepancy, as for the level (:func:`_quasi_steady_level`).

    In the tail-off only the throat column X1 of u1 is non-zero, so a discrepancy with the
    block-mean residual ``sigma_d^2 = mean_b ebar_b^2`` of each firing, counted as one
    effective sample, gives ``var u1 = 1 / sum_f (mean_b Xbar_fb^2 / sigma_d,f^2)`` [-].
    """
    info = 0.0
    for inc, t_bo in zip(incs, burnouts):
        tail = inc.t_mid > t_bo
        if tail.sum() < 2 * LEVEL_BLOCKS:
            continue
        U = inc.U[tail, 0, :]
        e = inc.r[tail, 0] - U @ c
        b = time_blocks(inc.t_mid[tail], LEVEL_BLOCKS)
        nb = np.bincount(b, minlength=LEVEL_BLOCKS).astype(float)
        ok = nb > 0
        ebar = (np.bincount(b, e, minlength=LEVEL_BLOCKS) / np.maximum(nb, 1))[ok]
        xbar = (np.bincount(b, U[:, 0], minlength=LEVEL_BLOCKS) / np.maximum(nb, 1))[ok]
        sig2 = float(np.mean(ebar ** 2))
        if sig2 > 0:
            info += float(np.mean(xbar ** 2)) / sig2
    return 1.0 / info if info > 0 else 0.0


def block_sandwich(X, e, blocks, bread=None):
    """Cluster-robust covariance of a least-squares fit over contiguous blocks [units of coef^2].

    ``cov = B/(B-M) (X^T X)^-1 [sum_b (X_b^T e_b)(X_b^T e_b)^T] (X^T X)^-1`` (Liang & Zeger 1986;
    for contiguous blocks of a series the batch-means / block form of the Newey-West long-run
    variance, Newey & West 1987): residuals correlated within a block, as the model error is,
    count once per block instead of once per sample. ``bread`` replaces ``(X^T X)^-1`` (a
    weighted or prior-regularised fit). X (K, M), e (K,), blocks (K,) integer block labels.
    """
    X = np.asarray(X, dtype=float)
    e = np.asarray(e, dtype=float)
    _, b = np.unique(blocks, return_inverse=True)
    B, M = int(b.max()) + 1, X.shape[1]
    s = np.zeros((B, M))
    np.add.at(s, b, X * e[:, None])
    Ai = np.linalg.inv(X.T @ X) if bread is None else bread
    cov = Ai @ (s.T @ s) @ Ai * (B / max(B - M, 1))
    return 0.5 * (cov + cov.T)


def time_blocks(t, n_blocks: int):
    """Labels 0..n_blocks-1 of ``n_blocks`` equal-time contiguous blocks of the sorted times ``t``."""
    t = np.asarray(t, dtype=float)
    span = max(float(t[-1] - t[0]), 1e-300)
    return np.minimum(((t - t[0]) / span * n_blocks).astype(int), n_blocks - 1)


@dataclass(frozen=True)
class LevelFit:
    """The quasi-steady level regression of one firing (:func:`_quasi_steady_level`)."""

    level: float  # L = (a c*)/(abar c*_d) at the start of the burn [-]
    level_sd: float  # its one-sigma, sandwich and discrepancy [-]
    level_sd_white: float  # the white-noise (independent samples) one-sigma, for comparison [-]
    ablation_scale: float | None  # w = v/v_ref of the basis (with_ablation) [-]
    ablation_sd: float | None
    scatter: float  # relative std of y along the burn [-]
    trend: float  # relative change of y over the burn (linear fit) [-]
    discrepancy: float  # relative std of the block-mean residual (the low-frequency model error) [-]


def _quasi_steady_level(t, p, motor, bw, terms, rate_scale, with_ablation=False, n_blocks=None) -> LevelFit:
    """The level y = (pdot - X1 - X3)/X2 over the burn, regressed on 1 (and the throat drift).

    With the throat ``s_t = s_t0 + w Delta s_t`` (Delta s_t of the basis law) Eq. 20 gives
    ``y_k = L + (w - 1) q_k + e_k``, ``q_k = X1b_k/X2_k`` (the ablation column over the
    generation column; dimensionless), L the level (a c*)/(abar c*_d). Least squares in (L, w).
    Its spread (issue 13) carries the model error, which is correlated along the burn:

    * the cluster-robust sandwich :func:`block_sandwich` over :data:`LEVEL_BLOCKS` equal-time
      blocks (correlation shorter than a block);
    * plus a discrepancy: the block means of the residual, ``sigma_d^2 = mean_b ebar_b^2``, taken
      as a model error that does not average out over the record (n_eff = 1 at the block scale;
      Kennedy & O'Hagan, J. R. Stat. Soc. B 63, 425, 2001; Brynjarsdottir & O'Hagan, Inverse
      Problems 30, 114007, 2014): ``cov += sigma_d^2 (Xbar^T Xbar / B)^-1`` with Xbar the block
      means of (1, q). A grain whose S_b departs from the design's along the web, erosive
      burning, a head-end gauge or a drifting sensor shows here; a constant S_b or gauge
      offset cannot show anywhere and is not covered.
    """
    from ..diagnose.reconstruct import derivative_window

    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    h, _ = uniform_step(t)
    burn_time = max(bw.burnout - bw.ignition, h)
    dpdt = savgol_smooth(t, p, derivative_window(motor, h, burn_time), deriv=1)
    p_bo = float(np.interp(bw.burnout, t, p))
    model = eq20_parameter_model(terms, motor, t, p, rate_scale=rate_scale, burnout=bw.burnout, p_burnout=p_bo)
    t_end = bw.burnout - max(0.01 * burn_time, 3 * h)
    sel = (t >= bw.settled) & (t <= t_end) & (terms.burn_area > 0)
    n_blocks = LEVEL_BLOCKS if n_blocks is None else n_blocks
    if sel.sum() < max(5, 3 * n_blocks):
        raise InputError(f"fewer than {max(5, 3 * n_blocks)} burning samples for the quasi-steady level",
                         source=None, field="pressure")
    U = model.basis(p[sel][:, None], t[sel])[:, 0, :]
    y = (dpdt[sel] - U[:, 1] - U[:, 2] - U[:, 4]) / U[:, 3]
    ts = t[sel]
    q = U[:, 2] / U[:, 3]
    X = np.stack([np.ones_like(y), q], axis=1) if with_ablation and np.ptp(q) > 0 else np.ones((y.size, 1))
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    e = y - X @ coef
    blocks = time_blocks(ts, n_blocks)
    cov = block_sandwich(X, e, blocks)
    # the low-frequency part of the residual: its block means
    nb = np.bincount(blocks, minlength=n_blocks).astype(float)
    ebar = np.bincount(blocks, e, minlength=n_blocks) / nb
    Xbar = np.stack([np.bincount(blocks, X[:, j], minlength=n_blocks) / nb for j in range(X.shape[1])], axis=1)
    sig_d2 = float(np.mean(ebar ** 2))
    cov = cov + sig_d2 * np.linalg.inv(Xbar.T @ Xbar / n_blocks)
    white = float(np.sqrt(np.sum(e * e) / max(y.size - X.shape[1], 1) * np.linalg.inv(X.T @ X)[0, 0]))
    mean = float(coef[0])
    slope = np.polyfit(ts - ts[0], y, 1)[0]
    w = w_sd = None
    if X.shape[1] == 2:
        w, w_sd = float(1.0 + coef[1]), float(np.sqrt(cov[1, 1]))
    return LevelFit(mean, float(np.sqrt(cov[0, 0])), white, w, w_sd, float(np.std(y) / mean),
                    float(slope * (ts[-1] - ts[0]) / mean), float(np.sqrt(sig_d2)) / mean)


def design_level_sigma(motor: Motor) -> float:
    """Relative one-sigma of rho_p S_b / s_t of the design [-], a bias shared by every firing of it.

    The quasi-steady level p^(1-n) = a rho_p c* S_b / s_t measures a c* only up to the design's
    rho_p S_b / s_t: its burning area (``uncertainty.burn_area``, at least
    :data:`srbfdp.motor.BURN_AREA_FLOOR`), density and throat area (twice the radius' relative one-sigma)
    in quadrature."""
    u = motor.uncertainty
    return float(np.sqrt(max(u.burn_area, BURN_AREA_FLOOR) ** 2 + u.density**2 + (2.0 * u.throat_radius) ** 2))


def _add_level(Lam, eta, lv: LevelFit, rate_scale):
    """The level measures l_c + l_a + b = ln(rate_scale L) with relative one-sigma level_sd/L, b the
    design's shared level bias (the third parameter, marginalised at the end)."""
    sig = lv.level_sd / lv.level
    H = np.array([1.0, 1.0, 1.0])
    Lam += np.outer(H, H) / sig ** 2
    eta += H * np.log(rate_scale * lv.level) / sig ** 2


@one_blas_thread
def calibrate_firings(firings, motor: Motor, *, prior_std: float = PRIOR_STD,
                      web_sigma: float | None = None, quasi_steady_only: bool = False) -> CalibrationPosterior:
    """Posterior of c*, a (and a c*), the nozzle ablation scale and D from nominal firings.

    Parameters
    ----------
    firings : sequence of (t, p, source)
        Time [s], absolute chamber pressure [Pa] and a name, one per nominal firing.
    motor : Motor
        The design to calibrate.
    prior_std : float
        Prior one-sigma of ln(c*/c*_d) and ln(a/a_d). [-]
    web_sigma : float, optional
        One-sigma of the web burn-rate scale as a measurement of a/a_d; default
        :data:`WEB_SIGMA` with the step over the burn time in quadrature. [-]
    quasi_steady_only : bool
        Use every firing through its quasi-steady level and burn time only (also the fallback
        when the dynamic fit gives a non-positive coefficient).

    Returns
    -------
    CalibrationPosterior
    """
    firings = list(firings)
    if not firings:
        raise InputError("no firing to calibrate on", field="FIRING")
    prep = []
    for t, p, src in firings:
        try:
            prep.append((t, p, src, *_prepare(t, p, motor, -1.0 if quasi_steady_only else DYNAMIC_MAX_LAMBDA_H)))
        except InputError as exc:
            raise type(exc)(exc.message, source=exc.source or src, field=exc.field) from None
    f_ws = np.array([x[4] for x in prep])
    rate_scale = float(np.exp(np.mean(np.log(f_ws))))  # abar/a_d, common to all firings
    notes: list[str] = []

    # information form over l = (ln c*/c*_d, ln a/a_d) and b, the design's level bias (rho_p S_b / s_t
    # off its design value, the same for every firing): b adds to every level measurement, and
    # marginalising it puts its variance once into a_ref*c*, however many firings are pooled
    Lam = np.diag([prior_std ** -2, prior_std ** -2, design_level_sigma(motor) ** -2])
    eta = np.zeros(3)
    evidence: list[FiringEvidence] = []
    dyn_incs, dyn_vf, dyn_info = [], [], []
    for t, p, src, bw, f_w, w_sig, terms, lam, h, regime, fnotes in prep:
        w_sig = w_sig if web_sigma is None else float(web_sigma)
        # web: l_a = ln f_w +- w_sig
        Lam[1, 1] += 1.0 / w_sig ** 2
        eta[1] += np.log(f_w) / w_sig ** 2
        if regime == "dynamic":
            inc, n_dec, span, sigma2 = _dynamic_increments(t, p, motor, bw, terms, lam, h, rate_scale)
            dyn_incs.append(inc)
            dyn_vf.append(block_average_variance_factor(n_dec))
            # the level and the ablation drift from the burn's level regression (its spread
            # carries the model error; the burn's dynamic u2/u1b ties the level to a relaxation
            # rate an unexcited chamber does not identify)
            lv = _quasi_steady_level(t, p, motor, bw, terms, rate_scale, with_ablation=True)
            dyn_info.append((src, bw, f_w, w_sig, lam, h, n_dec, span, sigma2, fnotes, lv))
        else:
            lv = _quasi_steady_level(t, p, motor, bw, terms, rate_scale)
            _add_level(Lam, eta, lv, rate_scale)
            evidence.append(FiringEvidence(
                source=src, regime=regime, step=h, decimation=1, relaxation_rate=lam, web_scale=f_w,
                web_scale_sigma=w_sig, span=(bw.settled, bw.burnout), burnout=bw.burnout, level=lv.level,
                level_se=lv.level_sd, level_scatter=lv.scatter, level_trend=lv.trend,
                level_discrepancy=lv.discrepancy, level_se_white=lv.level_sd_white, notes=tuple(fnotes)))

    dynamic_coefficients = None
    abl_scale = abl_std = None
    D_list: dict[str, float | None] = {e.source: None for e in evidence}
    if dyn_incs:
        m0 = np.ones(5)
        P0 = np.diag([10.0, 10.0, 10.0, 10.0, prior_std]) ** 2  # u1, u1b, u1b w, u2 ~flat; u3 has the prior
        try:
            c, cov, Ds = _pooled_fit(dyn_incs, dyn_vf, m0, P0)
        except ConvergenceError as exc:
            raise ConvergenceError(f"calibration: {exc}") from None
        u1, u1b, u1w, u2 = c[0], c[1], c[2], c[3]
        if u1 <= 0:  # only u1 (the tail-off c*) is used
            notes.append(f"dynamic fit gave a non-physical tail-off coefficient (u = {np.round(c, 4).tolist()}): the "
                         "resolved firings were used through their quasi-steady level instead")
            post = calibrate_firings(firings, motor, prior_std=prior_std, web_sigma=web_sigma, quasi_steady_only=True)
            return dataclasses.replace(post, notes=tuple(notes) + post.notes)
        # c* alone from the tail-off: l_c = ln u1, its spread from the block sandwich
        cov_s = _pooled_sandwich(dyn_incs, Ds, c, cov, [info[1].burnout for info in dyn_info])
        burnouts = [info[1].burnout for info in dyn_info]
        var_c = (float(cov_s[0, 0]) + _tail_discrepancy_var(dyn_incs, c, burnouts)) / u1 ** 2
        Lam[0, 0] += 1.0 / var_c
        eta[0] += np.log(u1) / var_c
        # the level of every resolved firing, and the ablation scale w: inverse-variance mean of
        # the firings' level regressions (one nozzle law)
        ws = []
        for info in dyn_info:
            lv = info[-1]
            _add_level(Lam, eta, lv, rate_scale)
            if lv.ablation_scale is not None and lv.ablation_sd > 0:
                ws.append((lv.ablation_scale, lv.ablation_sd))
        if ws:
            wv = np.array([1.0 / s ** 2 for _, s in ws])
            abl_scale = float(np.sum(wv * np.array([w for w, _ in ws])) / np.sum(wv))
            abl_std = float(1.0 / np.sqrt(np.sum(wv)))
        sd = np.sqrt(np.diag(cov))
        dynamic_coefficients = {
            "names": list(COEF_NAMES), "mean": c.tolist(), "std": sd.tolist(),
            "correlation": (cov / np.outer(sd, sd)).tolist(), "rate_scale_abar_over_a_design": rate_scale,
            "std_white_noise": sd.tolist(), "std_block_sandwich": np.sqrt(np.diag(cov_s)).tolist(),
            "used": "u_cstar_transient (c* from the tail-off) only; the level and the ablation come from the "
                    "level regression",
            "u_a_note": "u_a (the -a p term) is not identified: its posterior is its prior"
            if sd[4] > 0.9 * prior_std else "u_a informed by the data",
        }
        for inc, vf, D_est, (src, bw, f_w, w_sig, lam, h, n_dec, span, sigma2, fnotes, lv) in zip(
                dyn_incs, dyn_vf, Ds, dyn_info):
            D_proc = max(D_est * vf - 2.0 * sigma2 / (n_dec * n_dec * h), 0.0) / vf
            D_list[src] = D_proc
            evidence.append(FiringEvidence(
                source=src, regime="dynamic", step=h, decimation=n_dec, relaxation_rate=lam, web_scale=f_w,
                web_scale_sigma=w_sig, span=span, burnout=bw.burnout, D=D_proc,
                sensor_noise_std=float(np.sqrt(sigma2)), level=lv.level, level_se=lv.level_sd,
                level_scatter=lv.scatter, level_trend=lv.trend, level_discrepancy=lv.discrepancy,
                level_se_white=lv.level_sd_white, notes=tuple(fnotes)))
    order = {src: i for i, (_, _, src, *_) in enumerate(prep)}
    evidence.sort(key=lambda e: order[e.source])

    cov_all = np.linalg.inv(Lam)
    cov_all = 0.5 * (cov_all + cov_all.T)
    mean_l = (cov_all @ eta)[:2]
    cov_l = cov_all[:2, :2]  # the level bias b marginalised
    sd_l = np.sqrt(np.diag(cov_l))
    corr = float(cov_l[0, 1] / (sd_l[0] * sd_l[1]))
    H = np.array([1.0, 1.0])
    prod_sd = float(np.sqrt(H @ cov_l @ H))
    pr = motor.propellant
    c_scale, a_scale = float(np.exp(mean_l[0])), float(np.exp(mean_l[1]))
    abl_ok = abl_std is not None and abl_std < ABLATION_IDENTIFIED_SD and abl_scale > 0
    nozzle = motor.nozzle
    abl_speed = None
    if abl_ok:
        abl_speed = float(_ablation_basis(motor).v_ref * abl_scale)
        nozzle = dataclasses.replace(nozzle, ablation=dataclasses.replace(nozzle.ablation, v_ref=abl_speed))
    unc = dataclasses.replace(motor.uncertainty, cstar=float(sd_l[0]), a_ref=float(sd_l[1]))
    calibrated = motor.with_changes(
        propellant=dataclasses.replace(pr, cstar=pr.cstar * c_scale, burn_rate=pr.burn_rate.scaled(a_scale)),
        nozzle=nozzle, uncertainty=unc)
    identifiable = [
        f"a_ref*c*: from the quasi-steady level, relative spread {prod_sd:.2%}",
        f"a_ref: from the burn time (web / integral of r_b dt){' and the transients' if dyn_incs else ''}, "
        f"relative spread {sd_l[1]:.2%}",
        f"c*: {'from the tail-off blow-down and, through a_ref*c*, the burn time' if dyn_incs else 'only through a_ref*c* and the burn time (no resolved transients)'}"
        f", relative spread {sd_l[0]:.2%}",
        f"correlation of ln c* and ln a_ref: {corr:+.3f}",
    ]
    if abl_std is None:
        identifiable.append("nozzle ablation speed: not estimated (no resolved dynamics; the drift of the "
                            "quasi-steady level is confounded with the design curve's shape error)")
    else:
        identifiable.append(
            f"nozzle ablation speed scale: {abl_scale:.3g} +- {abl_std:.2g} "
            + ("(identified)" if abl_ok else f"(not identified: spread above {ABLATION_IDENTIFIED_SD:g}; design value kept)"))
    if dyn_incs:
        identifiable.append("a alone from the -a p term of Eq. 20: not identified (posterior = prior)")
    return CalibrationPosterior(
        motor=calibrated, design=motor, log_mean=mean_l, log_cov=cov_l, cstar=pr.cstar * c_scale,
        cstar_rel_std=float(sd_l[0]), a_scale=a_scale, a_rel_std=float(sd_l[1]),
        a_cstar_scale=float(np.exp(mean_l.sum())), a_cstar_rel_std=prod_sd, correlation=corr,
        ablation_scale=abl_scale, ablation_scale_std=abl_std, ablation_speed=abl_speed,
        ablation_identified=bool(abl_ok), D=[D_list.get(e.source) for e in evidence], firings=evidence,
        dynamic_coefficients=dynamic_coefficients, identifiable=identifiable, notes=tuple(notes))
