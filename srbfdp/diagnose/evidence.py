"""The evidence for a breach: a Bayesian change point against a smooth unknown baseline.

Algorithm C reads the hole against the design's S_b(R), and a real grain departs from its design
smoothly along the web (casting and machining tolerances, erosive burning early in the burn,
uneven regression near the web end). A hole is different in kind: it opens at one time and then
grows. This module weighs the two explanations of the reconstructed throat excess
x = s_h / s_t0 (docs/model.md, *Breach evidence*), on block means x_b at times t_b and web
fractions w_b = R_b / web:

    H0:  x_b = f(w_b) + e_b
    H1:  x_b = f(w_b) + [t_b >= t_c] (a0 + a1 tau_b + a2 tau_b^2) + e_b,   tau_b = (t_b - t_c) / (t_B - t_c)

with e_b ~ N(0, sigma^2) the block noise, t_B the last block [s] (so a0 + a1 + a2 is the hole at
the end of the analysed burn whatever the onset), the hole coefficients a ~ N(0, s_h^2 I)
(``HOLE_SCALE``, a fraction of the throat) and the baseline f a Gaussian process (Rasmussen &
Williams 2006, Ch. 2):

    f ~ GP(0, s_c^2 + m(w) m(w') exp(-(w - w')^2 / (2 l^2)) + e(w) e(w'))

- s_c: the calibrated level's one-sigma (flow scale and throat, relative, [-]);
- m(w): the design curve's shape uncertainty, at least ``SHAPE_FLOOR`` (a cast grain's S_b(R) is
  rarely known to better than a few percent), smooth over ``LENGTH_SCALE`` of the web;
- e(w): the uneven-burnout departure near the web end (``uncertainty.web_spread``,
  :func:`srbfdp.diagnose.reconstruct.burnout_spread_sigma`) as a template of unknown amplitude:
  its shape along the web is the design curve's own, so it cannot take the shape of a hole.

Both hypotheses are linear-Gaussian, so for each onset candidate c the Bayes factor is closed
form (matrix determinant lemma and Woodbury identity, with C0 the H0 covariance and Phi_c the
three hole columns):

    log B_c = -1/2 log det(I + S Phi_c^T C0^-1 Phi_c) + 1/2 b_c^T (S^-1 + Phi_c^T C0^-1 Phi_c)^-1 b_c
              + log P(h_end >= 0 | x, c) - log P(h_end >= 0),
    b_c = Phi_c^T C0^-1 x,

the last two terms restricting the hole to one that ends open (h_end = a0 + a1 + a2 >= 0). The
interior of the hole is not held non-negative (a falling step can still be read as a hole that
dips and recovers; the CUSUM confirmation guards the usual path, see the analysis).

With prior probability ``PRIOR_BREACH`` of a breach and its onset uniform over the candidates,
the posterior probability of a breach is P = pi B / (1 - pi + pi B), B the mean of B_c; the
onset's posterior is proportional to B_c (its median and 5-95 % quantiles are the onset and its
interval). The posterior mean of the baseline, E[f | x] = K_f C^-1 x (mixed over H0, H1 and the
onsets), is what the hole is read against; its posterior variance (plus the spread of the
mixture) is the model-error part of the hole band.

Computation: one Cholesky of C0 (B x B, B a few hundred blocks), one solve with all candidates'
columns at once, then 3 x 3 algebra stacked over the candidates; no loop over samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Prior probability that a firing has a breach [-]; the decision is P >= DECISION.
PRIOR_BREACH = 0.1
#: Posterior probability of a breach at which a CUSUM alarm is confirmed [-] (Bayes factor >= 9 at the prior).
DECISION = 0.5
#: Posterior probability at which the evidence alone declares a breach [-] (Bayes factor >= 891 at
#: the prior, beyond Jeffreys' 'decisive' 100).
DECISIVE = 0.99
#: One-sigma of each hole coefficient a0, a1, a2, as a fraction of the throat area [-].
HOLE_SCALE = 0.3
#: Smallest one-sigma shape uncertainty of the design's S_b(R) relative to itself [-].
SHAPE_FLOOR = 0.05
#: Correlation length of the design curve's shape error, as a fraction of the web [-].
LENGTH_SCALE = 0.2
#: Prior probability of a final hole area above zero under N(0, s^2 I) [-].
PRIOR_REGION = 0.5
#: Onsets are not looked for in the first and last few blocks (no data to see a change) [blocks].
EDGE_BLOCKS = 3


@dataclass(frozen=True)
class Evidence:
    """The posterior of :mod:`srbfdp.diagnose.evidence` on one firing's block means."""

    probability: float  # posterior probability of a breach [-]
    log_bayes_factor: float  # log of the mean Bayes factor over the onsets [-]
    onset_s: float | None  # posterior median onset, given a breach [s]
    onset_interval_s: tuple[float, float] | None  # 5 and 95 % quantiles of the onset [s]
    block_time: np.ndarray  # t_b [s]
    baseline: np.ndarray  # E[f | x] at the blocks, fraction of the throat [-]
    baseline_sd: np.ndarray  # its posterior one-sigma including the mixture spread [-]
    hole_given_breach: np.ndarray  # E[h | x, H1] at the blocks [-]
    noise_sigma: float  # block noise [-]
    detection_limit: dict[str, float]  # smallest detectable final hole [-], by onset web fraction

    def as_dict(self) -> dict:
        return {
            "name": "Bayesian change point against a Gaussian-process baseline (docs/model.md, Breach evidence)",
            "probability": self.probability,
            "log_bayes_factor": self.log_bayes_factor,
            "prior_probability": PRIOR_BREACH,
            "decision_probability": DECISION,
            "onset_interval_s": list(self.onset_interval_s) if self.onset_interval_s else None,
        }


def _se(w, length):
    d = (w[:, None] - w[None, :]) / length
    return np.exp(-0.5 * d * d)


def baseline_covariance(w, level_sigma: float, shape_sigma, end_sigma, end_length: float) -> np.ndarray:
    """K_f of the module docstring at block web fractions ``w`` [-]; sigmas relative to the throat [-]."""
    w = np.asarray(w, dtype=float)
    m = np.asarray(shape_sigma, dtype=float) * np.ones_like(w)
    e = np.asarray(end_sigma, dtype=float) * np.ones_like(w)
    K = level_sigma**2 + m[:, None] * m[None, :] * _se(w, LENGTH_SCALE)
    if np.any(e > 0):
        K = K + e[:, None] * e[None, :]
    return K


def _hole_columns(tb: np.ndarray, onsets: np.ndarray, span: float) -> np.ndarray:
    """Phi[b, c, k]: the three hole columns for every onset candidate c ([t >= t_c] tau^k)."""
    tau = (tb[:, None] - onsets[None, :]) / np.maximum(tb[-1] - onsets[None, :], 1e-9)
    on = tau >= 0
    tau = np.where(on, tau, 0.0)
    return np.stack((on.astype(float), tau, tau * tau), axis=-1)


def breach_evidence(tb, xb, wb, *, noise_sigma: float, level_sigma: float, shape_sigma, end_sigma,
                    end_length: float, prior: float = PRIOR_BREACH) -> Evidence | None:
    """The posterior of the module docstring.

    Parameters
    ----------
    tb, xb, wb : array_like
        Block times [s], block means of s_h/s_t0 [-], block web fractions R/web [-].
    noise_sigma : float
        Block noise [-] (fraction of the throat).
    level_sigma : float
        One-sigma of the calibrated level [-].
    shape_sigma, end_sigma : float or array_like
        m(w) and e(w) at the blocks [-].
    end_length : float
        Correlation length of the web-end term, fraction of the web [-].

    Returns None when there are too few blocks to weigh anything.
    """
    tb = np.asarray(tb, dtype=float)
    xb = np.asarray(xb, dtype=float)
    wb = np.asarray(wb, dtype=float)
    n = xb.size
    if n < 2 * EDGE_BLOCKS + 4:
        return None
    sigma = max(float(noise_sigma), 1e-6)
    K = baseline_covariance(wb, level_sigma, shape_sigma, end_sigma, end_length)
    L = _chol(K, sigma)
    # the noise the evidence uses is at least the robust scatter of the data about the H0 baseline
    # (x - E[f | x] = sigma^2 C0^-1 x): a trace rougher than the block noise says (real grains, a
    # sensor's wander) must not read as a change point
    resid = sigma**2 * _cho_solve(L, xb)
    rough = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    if rough > sigma:
        sigma = rough
        L = _chol(K, sigma)
    onsets = tb[EDGE_BLOCKS: n - EDGE_BLOCKS]
    span = max(tb[-1] - tb[0], 1e-9)
    Phi = _hole_columns(tb, onsets, span)  # (n, J, 3)
    J = onsets.size
    Z = _cho_solve(L, Phi.reshape(n, 3 * J)).reshape(n, J, 3)  # C0^-1 Phi
    A = np.einsum("bjk,bjl->jkl", Phi, Z)  # Phi^T C0^-1 Phi, (J, 3, 3)
    b = np.einsum("bjk,b->jk", Z, xb)  # Phi^T C0^-1 x, (J, 3)
    s2 = HOLE_SCALE**2
    Minv = A + np.eye(3) / s2
    M = np.linalg.inv(Minv)
    a = np.einsum("jkl,jl->jk", M, b)  # posterior hole coefficients per onset
    _, logdet = np.linalg.slogdet(np.eye(3) + s2 * A)
    # a hole only opens: the prior is the half of N(0, S) with a final area above zero, so the
    # Bayes factor takes the posterior probability of that half over its prior probability (1/2)
    end = Phi[-1]  # (J, 3): the hole columns at the last block
    h_end = np.einsum("jk,jk->j", end, a)
    sd_end = np.sqrt(np.maximum(np.einsum("jk,jkl,jl->j", end, M, end), 1e-300))
    log_region = _log_ndtr(h_end / sd_end) - np.log(PRIOR_REGION)
    log_bc = -0.5 * logdet + 0.5 * np.einsum("jk,jk->j", b, a) + log_region
    c_max = float(np.max(log_bc))
    wts = np.exp(log_bc - c_max)
    log_b = c_max + float(np.log(np.mean(wts)))
    odds = np.log(prior / (1.0 - prior)) + log_b
    prob = float(1.0 / (1.0 + np.exp(-odds))) if odds > -700 else 0.0
    wts /= wts.sum()
    # onset posterior: median and 5-95 % of the (block-resolution) distribution
    cdf = np.cumsum(wts)
    q = lambda f: float(onsets[min(int(np.searchsorted(cdf, f)), J - 1)])  # noqa: E731
    # the onset lies somewhere inside its block: the interval reaches one block out on each side
    step = float(np.median(np.diff(tb)))
    onset, interval = q(0.5), (q(0.05) - step, q(0.95) + step)
    # hole given a breach, mixed over the onsets; the baseline E[f|x] = K C^-1 x under each
    hole_j = np.einsum("bjk,jk->bj", Phi, a)  # (n, J)
    hole1 = hole_j @ wts
    r0 = _cho_solve(L, xb)
    f0 = K @ r0
    # under onset j: K C0^-1 (x - Phi_j a_j); mixed over j this is K C0^-1 (x - hole1)
    f1 = K @ _cho_solve(L, xb - hole1)
    f = prob * f1 + (1.0 - prob) * f0
    # posterior variance of f: K - K C0^-1 K under H0; under H1,j add back K C0^-1 Phi M Phi^T C0^-1 K
    KC = K @ _cho_solve(L, np.eye(n))
    var0 = np.clip(np.diag(K) - np.einsum("ij,ji->i", KC, K), 0.0, None)
    U = np.einsum("bc,cjk->bjk", K, Z)  # K C0^-1 Phi, (n, J, 3)
    add = np.einsum("bjk,jkl,bjl->bj", U, M, U) @ wts
    # spread of the mixture: f_j = f0 - K C0^-1 Phi_j a_j
    dev = np.einsum("bjk,jk->bj", U, a)
    f1_j_var = (dev**2) @ wts - (dev @ wts) ** 2
    var1 = var0 + add + np.clip(f1_j_var, 0.0, None)
    var = prob * var1 + (1 - prob) * var0 + prob * (1 - prob) * (f1 - f0) ** 2
    limit = _detection_limit(tb, wb, L, span, prior)
    return Evidence(
        probability=prob, log_bayes_factor=log_b, onset_s=onset if prob > 0 else None,
        onset_interval_s=interval, block_time=tb, baseline=f, baseline_sd=np.sqrt(var),
        hole_given_breach=hole1, noise_sigma=sigma, detection_limit=limit,
    )


def _chol(K: np.ndarray, sigma: float) -> np.ndarray:
    """Lower Cholesky factor of C0 = K + sigma^2 I (with a relative jitter of 1e-12)."""
    n = K.shape[0]
    C0 = K + sigma**2 * np.eye(n)
    return np.linalg.cholesky(C0 + 1e-12 * np.trace(C0) / n * np.eye(n))


def _log_ndtr(z):
    from scipy.special import log_ndtr

    return log_ndtr(z)


def _cho_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    from scipy.linalg import solve_triangular

    y = solve_triangular(L, B, lower=True, check_finite=False)
    return solve_triangular(L.T, y, lower=False, check_finite=False)


def _detection_limit(tb, wb, L, span: float, prior: float) -> dict[str, float]:
    """The smallest final hole [-] whose expected evidence reaches the decision, per onset web fraction.

    For a hole growing linearly from zero at the onset to A at the last block, x = A phi, the
    expected log Bayes factor at its true onset is -1/2 log det(I + S A_c) + 1/2 A^2 q_c with
    q_c = phi^T C0^-1 Phi_c M_c Phi_c^T C0^-1 phi (noise averaged out); A solves it equal to the
    log odds the decision needs.
    """
    need = np.log(DECISION / (1 - DECISION)) - np.log(prior / (1 - prior))
    out: dict[str, float] = {}
    s2 = HOLE_SCALE**2
    for frac in (0.5, 0.9):
        if not (wb[0] < frac < wb[-1]):
            continue
        i = int(np.searchsorted(wb, frac))
        if i >= wb.size - 2:
            continue
        t_c = tb[i]
        Phi = _hole_columns(tb, np.array([t_c]), span)[:, 0, :]
        phi = Phi[:, 1] / max(Phi[-1, 1], 1e-12)
        Z = _cho_solve(L, Phi)
        A = Phi.T @ Z
        M = np.linalg.inv(A + np.eye(3) / s2)
        g = Z.T @ phi
        q = float(g @ M @ g)
        _, logdet = np.linalg.slogdet(np.eye(3) + s2 * A)
        out[f"onset_at_{frac:.0%}_of_web"] = float(np.sqrt(max(2.0 * need + logdet, 0.0) / max(q, 1e-300)))
    return out


@dataclass(frozen=True)
class HoleReading:
    """The hole read against the baseline extrapolated from before the onset, at every sample."""

    hole_area: np.ndarray  # [m2]
    lo: np.ndarray  # 5 % bound [m2]
    hi: np.ndarray  # 95 % bound [m2]


#: z of the two-sided 90 % interval of a normal distribution [-].
Z90 = 1.6448536269514722


def block_inputs(t, rec, motor, block_s: float, level_sigma: float, sign: float = 1.0, extra_shape: float = 0.0):
    """Block means of sign * s_h/s_t0, web fractions and the baseline sigmas of the module docstring.

    ``rec`` is a :class:`srbfdp.results.Reconstruction`; ``level_sigma`` the calibrated level's
    relative one-sigma [-]; ``extra_shape`` a further relative shape error of the throat the hole is
    read against (the load cell's, when the hole is read against the thrust-derived throat) [-]. Returns ``(tb, xb, wb, kwargs)`` for :func:`breach_evidence`, kwargs
    holding the noise [-] (robust scatter of the first differences of the block means over sqrt 2,
    so a slow trend does not inflate it), the level, the shape and web-end sigmas [-].
    """
    from ..numerics.sampling import block_means, robust_sigma
    from .reconstruct import burnout_spread_sigma

    s_t0 = motor.nozzle.throat_area
    w = motor.grain.web_thickness
    unc = motor.uncertainty
    active = rec.active
    tb, xb = block_means(t, sign * rec.hole_area / s_t0, active, block_s)
    _, wb = block_means(t, rec.web / w, active, block_s)
    # the design curve's error scales the nominal flow: the nozzle throat's, not s_et (which holds the hole)
    _, eb = block_means(t, np.abs(rec.nozzle_throat_area) / s_t0, active, block_s)
    noise = robust_sigma(np.diff(xb)) / np.sqrt(2.0) if xb.size > 3 else 0.0
    shape = np.sqrt(SHAPE_FLOOR**2 + unc.burn_area_shape**2 + extra_shape**2) * eb
    end = burnout_spread_sigma(wb * w, motor) * eb
    level = float(np.hypot(level_sigma, 2.0 * unc.throat_radius))
    return tb, xb, wb, dict(noise_sigma=noise, level_sigma=level, shape_sigma=shape, end_sigma=end,
                            end_length=max(unc.web_spread, 0.02))


def read_hole(t, rec, motor, tb, xb, wb, kw: dict, onset_s: float | None) -> HoleReading:
    """s_h minus the baseline [m2], with its 90 % band.

    The baseline is E[f | x_b before the onset] (the Gaussian-process conditional, Rasmussen &
    Williams 2006, Eq. 2.23-2.24), extrapolated past the onset with its growing one-sigma; without
    an onset it is E[f | all x_b]. The band is +-Z90 times the root sum of squares of that sigma and
    the noise (the larger of the block noise and the samples' robust scatter about the baseline
    before the onset). Outside the analysed blocks the baseline is held at its end values.
    """
    from scipy.linalg import cho_factor, cho_solve

    s_t0 = motor.nozzle.throat_area
    K = baseline_covariance(wb, kw["level_sigma"], kw["shape_sigma"], kw["end_sigma"], kw["end_length"])
    sig2 = max(kw["noise_sigma"], 1e-6) ** 2
    use = tb < onset_s if onset_s is not None else np.ones(tb.size, dtype=bool)
    if use.sum() < 2:
        f = np.zeros_like(xb)
        var = np.diag(K).copy()
    else:
        Kuu = K[np.ix_(use, use)] + sig2 * np.eye(int(use.sum()))
        cf = cho_factor(Kuu, lower=True, check_finite=False)
        Kbu = K[:, use]
        f = Kbu @ cho_solve(cf, xb[use], check_finite=False)
        var = np.clip(np.diag(K) - np.einsum("ij,ji->i", Kbu, cho_solve(cf, Kbu.T, check_finite=False)), 0.0, None)
    f_t = np.interp(t, tb, f) * s_t0
    hole = rec.hole_area - f_t
    # the samples scatter about the block baseline more than the block means do
    quiet = rec.active & (t < onset_s) if onset_s is not None else rec.active
    s_n = 1.4826 * float(np.median(np.abs(hole[quiet] - np.median(hole[quiet])))) / s_t0 if quiet.sum() > 10 else 0.0
    sd = np.sqrt(var + max(sig2, s_n**2))
    sd_t = np.interp(t, tb, sd) * s_t0
    return HoleReading(hole_area=hole, lo=hole - Z90 * sd_t, hi=hole + Z90 * sd_t)
