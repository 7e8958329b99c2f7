"""The evidence for a breach: a Bayesian change point against a smooth unknown baseline.

Algorithm C reads the hole against the design's S_b(R), and a real grain departs from its design
smoothly along the web (casting and machining tolerances, erosive burning early in the burn,
uneven regression near the web end). A hole is different in kind: it opens at one time and then
grows. This module weighs the two explanations of the reconstructed throat excess
x = s_h / s_t0 (docs/model.md, *Breach evidence*), on block means x_b at times t_b and web
fractions w_b = R_b / web:

    H0:  x_b = f(w_b) + e_b
    H1:  x_b = f(w_b) + [t_b >= t_c] (a_0 + sum_k a_k phi_k(tau_b)) + e_b,
         tau_b = (t_b - t_c) / (t_B - t_c)

with e_b ~ N(0, sigma^2) the block noise, t_B the last block [s], phi_k the growth columns of one
hole family (``HOLE_FAMILIES``: tau, tau^2, tau^3, or the hinges max(tau - k, 0) at k = 0, 0.1, ...,
0.9, a slope that may change at tenths of the time left; H1 averages over both), the hole coefficients a ~ N(0, s_h^2 I)
(``HOLE_SCALES``: s_h log-uniform over a grid, a fraction of the throat) and the baseline f a Gaussian process (Rasmussen &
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
hole columns of candidate c, one (family, onset) pair):

    log B_c = -1/2 log det(I + S Phi_c^T C0^-1 Phi_c) + 1/2 b_c^T (S^-1 + Phi_c^T C0^-1 Phi_c)^-1 b_c
              + sum_q log P(h_q >= 0 | x, c) - log P(h_1 ... h_Q >= 0),
    b_c = Phi_c^T C0^-1 x,

the last two terms restricting the hole to one that stays open: h_q, the hole at the fractions
``CHECK_TAU`` of the time from the onset to the end (tenths; for the hinge family that is
everywhere), all >= 0; the posterior probability of that region is approximated by the product of
its marginals, the prior's (about 0.3 for either family) is a fixed-seed Monte Carlo estimate.

With prior probability ``PRIOR_BREACH`` of a breach and its onset uniform over the candidates,
the posterior probability of a breach is P = pi B / (1 - pi + pi B), B the mean of B_c over the
candidates; the onset's posterior is proportional to B_c summed over the families (its median and 5-95 % quantiles are the onset and its
interval). The posterior mean of the baseline, E[f | x] = K_f C^-1 x (mixed over H0, H1 and the
onsets), is what the hole is read against; its posterior variance (plus the spread of the
mixture) is the model-error part of the hole band.

Computation: one Cholesky of C0 (B x B, B a few hundred blocks), one solve with all candidates'
columns at once, then NCOL x NCOL algebra stacked over the candidates; no loop over samples.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..motor import BURN_AREA_FLOOR

#: Prior probability that a firing has a breach [-]; the decision is P >= DECISION.
PRIOR_BREACH = 0.1
#: Posterior probability of a breach at which a CUSUM alarm is confirmed [-] (Bayes factor >= 9 at the prior).
DECISION = 0.5
#: Posterior probability at which the evidence alone declares a breach [-] (Bayes factor >= 891 at
#: the prior, beyond Jeffreys' 'decisive' 100).
DECISIVE = 0.99
#: Hole families [-]: after the onset a step, then a growth in tau (the time from the onset over the
#: time left to the end of the analysed burn): ("power", k) the columns tau^k (a smooth, accelerating
#: hole: a radius growing at a steady speed makes an area quadratic in time), ("hinge", k) the
#: columns max(tau - k, 0) (a slope that may change at each knot k: growth that stalls, resumes or
#: saturates, which a polynomial can only follow by letting the baseline take the hole). The evidence
#: averages over the families (Bayesian model averaging).
HOLE_FAMILIES = (("power", (1.0, 2.0, 3.0)), ("hinge", tuple(k / 10.0 for k in range(10))))
#: Prior weights of the hole families [-]: most holes grow smoothly, so the polynomial is favoured.
FAMILY_WEIGHTS = (0.8, 0.2)
#: Columns of the widest family (narrower ones are padded with zero columns, which change nothing).
NCOL = 1 + max(len(k) for _, k in HOLE_FAMILIES)
#: One-sigma of each hole coefficient (the step, each slope change), a fraction of the throat [-]: a
#: log-uniform prior over these scales, so a hole of 1 % of the throat pays no Occam factor sized for
#: one of 30 % (one fixed scale made every small hole improbable a priori, and the evidence against
#: a breach on a firing whose hole lies below its detection limit overconfident).
HOLE_SCALES = tuple(float(v) for v in np.geomspace(0.01, 0.4, 6))
#: Smallest one-sigma shape uncertainty of the design's S_b(R) relative to itself [-].
SHAPE_FLOOR = BURN_AREA_FLOOR
#: Correlation length of the design curve's shape error, as a fraction of the web [-].
LENGTH_SCALE = 0.2
#: Where a hole is held open (area >= 0), fractions of the time from its onset to the end of the
#: analysed burn [-]: the knots of the hinge family and the end, so a hinge hole is open everywhere.
CHECK_TAU = np.linspace(0.0, 1.0, 11)
#: One-sigma of the burn-rate scale the web calibration leaves (the web position's error) [-].
WEB_SCALE_SIGMA = 0.03
#: (size multiplier, correlation length) pairs of the shape error the data may choose among [-].
HYPER_GRID = ((1.0, LENGTH_SCALE), (2.0, LENGTH_SCALE), (4.0, LENGTH_SCALE), (2.0, 0.1), (4.0, 0.1), (4.0, 0.05))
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
    shape_scale: float = 1.0  # the size multiplier of the shape error the data chose [-]
    length_scale: float = LENGTH_SCALE  # its correlation length, fraction of the web [-]
    hole_bound: np.ndarray | None = None  # 95 % quantile of h | x, H1 at the blocks [-]: the hole not excluded
    hole_bound_lo: np.ndarray | None = None  # its 5 % quantile [-]

    def as_dict(self) -> dict:
        return {
            "name": "Bayesian change point against a Gaussian-process baseline (docs/model.md, Breach evidence)",
            "probability": self.probability,
            "log_bayes_factor": self.log_bayes_factor,
            "prior_probability": PRIOR_BREACH,
            "decision_probability": DECISION,
            "onset_interval_s": list(self.onset_interval_s) if self.onset_interval_s else None,
            "shape_error_scale": self.shape_scale,
            "shape_correlation_length_web": self.length_scale,
        }


def _se(w, length):
    d = (w[:, None] - w[None, :]) / length
    return np.exp(-0.5 * d * d)


def baseline_covariance(w, level_sigma: float, shape_sigma, end_sigma, end_length: float,
                        length: float = LENGTH_SCALE) -> np.ndarray:
    """K_f of the module docstring at block web fractions ``w`` [-]; sigmas relative to the throat [-]."""
    w = np.asarray(w, dtype=float)
    m = np.asarray(shape_sigma, dtype=float) * np.ones_like(w)
    # templates of unknown amplitude (one column each): uneven burnout, the web position's error
    e = np.asarray(end_sigma, dtype=float)
    e = (e * np.ones_like(w))[:, None] if e.ndim < 2 else e
    K = level_sigma**2 + m[:, None] * m[None, :] * _se(w, length)
    return K + e @ e.T


def web_template(wb, motor) -> np.ndarray:
    """R d ln S_b / dR at web fractions ``wb`` [-], clipped to +-20 (the design curve's own)."""
    w = motor.grain.web_thickness
    grid = np.linspace(0.0, w, 513)
    f = np.maximum(np.asarray(motor.grain.burn_area(grid), dtype=float), 1e-12 * np.max(motor.grain.burn_area(grid)))
    g = grid * np.gradient(np.log(f), grid)
    return np.clip(np.interp(np.asarray(wb) * w, grid, g), -20.0, 20.0)


def _hole_columns(tb: np.ndarray, onsets: np.ndarray, family=HOLE_FAMILIES[0]) -> np.ndarray:
    """Phi[b, c, k]: the hole columns of one ``family`` for every onset candidate c: the step
    [t >= t_c] and the family's growth columns (each 1 - k or 1 at the last block), zero-padded to
    NCOL (a zero column changes no Bayes factor)."""
    kind, ks = family
    tau = (tb[:, None] - onsets[None, :]) / np.maximum(tb[-1] - onsets[None, :], 1e-9)
    on = tau >= 0
    tau = np.where(on, tau, 0.0)
    k = np.asarray(ks, dtype=float)
    grow = tau[..., None] ** k if kind == "power" else np.maximum(tau[..., None] - k, 0.0)
    pad = np.zeros(tau.shape + (NCOL - 1 - k.size,))
    cols = np.concatenate((np.ones_like(tau)[..., None], grow, pad), axis=-1)
    return np.where(on[..., None], cols, 0.0)


@functools.lru_cache(maxsize=None)
def _open_region(family) -> tuple[np.ndarray, float]:
    """(columns at CHECK_TAU (Q, NCOL), log prior probability that the hole is >= 0 at all of them).

    The prior probability under a ~ N(0, s^2 I) does not depend on s; it is a Monte Carlo estimate
    (fixed seed, 2e5 draws: +-1 % relative for a probability of 0.1)."""
    cols = _hole_columns(CHECK_TAU, np.array([0.0]), family)[:, 0, :]
    draws = np.random.default_rng(20260421).standard_normal((200_000, NCOL)) @ cols.T
    return cols, float(np.log(np.mean(np.all(draws >= 0.0, axis=1))))


def _candidates(tb: np.ndarray, onsets: np.ndarray) -> np.ndarray:
    """Phi[b, c, k] for every (family, onset) candidate c, family-major (J onsets per family)."""
    return np.concatenate([_hole_columns(tb, onsets, fam) for fam in HOLE_FAMILIES], axis=1)


def breach_evidence(tb, xb, wb, *, noise_sigma: float, level_sigma: float, shape_sigma, end_sigma,
                    end_length: float, prior: float = PRIOR_BREACH, signs=None):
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

    signs : tuple of float, optional
        With ``(1, -1)``: the evidence for ``x`` and for ``-x`` (an excess and a deficit), a tuple,
        from one pass over the algebra both share (the baseline covariance does not depend on the
        sign, so the Cholesky factors and the whitened hole columns are computed once).

    Returns an Evidence (a tuple of them with ``signs``), or None when there are too few blocks to
    weigh anything.
    """
    tb = np.asarray(tb, dtype=float)
    xb = np.asarray(xb, dtype=float)
    wb = np.asarray(wb, dtype=float)
    n = xb.size
    if n < 2 * EDGE_BLOCKS + 4:
        return None
    onsets = tb[EDGE_BLOCKS: n - EDGE_BLOCKS]
    J = onsets.size
    Phi = _candidates(tb, onsets)  # (n, F J, NCOL), F families
    # the mean over the candidates weighs each family by its prior weight
    log_weight = np.repeat(np.log(len(HOLE_FAMILIES) * np.asarray(FAMILY_WEIGHTS)), J)
    regions = [_open_region(fam) for fam in HOLE_FAMILIES]
    opened = (np.concatenate([np.broadcast_to(c, (J,) + c.shape) for c, _ in regions]),
              np.repeat([lp for _, lp in regions], J))
    # empirical Bayes (type-II maximum likelihood, Rasmussen & Williams 2006, Sec. 5.4) over a small
    # grid of the shape error's size and correlation length, scored by the marginal likelihood of
    # the whole model (H0 and H1 mixed by the prior), so a real grain rougher than the design says
    # widens the baseline while a hole, which H1 explains, does not
    single = signs is None
    signs = (1.0,) if single else tuple(float(v) for v in signs)
    best: list = [None] * len(signs)
    for amp, length in HYPER_GRID:
        K = baseline_covariance(wb, level_sigma, amp * np.asarray(shape_sigma, dtype=float), end_sigma, end_length,
                                length)
        fits = _fit(K, max(float(noise_sigma), 1e-6), xb, Phi, prior, log_weight, opened, signs)
        for i, fit in enumerate(fits):
            if best[i] is None or fit["score"] > best[i]["score"]:
                best[i] = dict(fit, K=K, amp=amp, length=length)
    out = tuple(_posterior(sg * xb, b, tb, wb, onsets, Phi, prior, bounds=sg > 0) for sg, b in zip(signs, best))
    return out[0] if single else out


def _posterior(xb, best: dict, tb, wb, onsets, Phi, prior: float, bounds: bool = True) -> Evidence:
    """The Evidence of one sign from its chosen fit ``best`` of :func:`_fit` (``xb`` of that sign);
    ``bounds``: also the quantiles of the hole given a breach (the excess' band needs them)."""
    n, J = xb.size, onsets.size
    K, L, sigma = best["K"], best["L"], best["sigma"]
    M, a, log_bc, log_b, prob = (best[k] for k in ("M", "a", "log_bc", "log_b", "prob"))
    # C0^-1 Phi = L^-T W of the chosen covariance
    Z = _solve_nonzero(L.T, best["W"], lower=False)
    wts = np.exp(log_bc - float(np.max(log_bc)))
    wts /= wts.sum()
    # onset posterior (summed over the families): median and 5-95 % at block resolution
    cdf = np.cumsum(wts.reshape(-1, J).sum(axis=0))
    q = lambda f: float(onsets[min(int(np.searchsorted(cdf, f)), J - 1)])  # noqa: E731
    # the onset lies somewhere inside its block: the interval reaches one block out on each side
    step = float(np.median(np.diff(tb)))
    onset, interval = q(0.5), (q(0.05) - step, q(0.95) + step)
    # hole given a breach, mixed over the onsets; the baseline E[f|x] = K C^-1 x under each
    hole_j = np.sum(Phi * a[None], axis=-1)  # (n, J)
    hole1 = hole_j @ wts
    r0 = _cho_solve(L, xb)
    f0 = K @ r0
    # under onset j: K C0^-1 (x - Phi_j a_j); mixed over j this is K C0^-1 (x - hole1)
    f1 = K @ _cho_solve(L, xb - hole1)
    f = prob * f1 + (1.0 - prob) * f0
    # posterior variance of f: K - K C0^-1 K under H0; under H1,j add back K C0^-1 Phi M Phi^T C0^-1 K
    KC = K @ _cho_solve(L, np.eye(n))
    var0 = np.clip(np.diag(K) - np.einsum("ij,ji->i", KC, K), 0.0, None)
    U = (K @ Z.reshape(n, -1)).reshape(Z.shape)  # K C0^-1 Phi, (n, J, NCOL)
    Uj = U.transpose(1, 0, 2)
    add = np.sum(np.matmul(Uj, M) * Uj, axis=-1).T @ wts
    # spread of the mixture: f_j = f0 - K C0^-1 Phi_j a_j
    dev = np.sum(U * a[None], axis=-1)
    f1_j_var = (dev**2) @ wts - (dev @ wts) ** 2
    var1 = var0 + add + np.clip(f1_j_var, 0.0, None)
    var = prob * var1 + (1 - prob) * var0 + prob * (1 - prob) * (f1 - f0) ** 2
    limit = _detection_limit(tb, wb, L, prior)
    bound_lo, bound = _hole_quantiles(Phi, a, M, wts, hole_j) if bounds else (None, None)
    return Evidence(
        probability=prob, log_bayes_factor=log_b, onset_s=onset if prob > 0 else None,
        onset_interval_s=interval, block_time=tb, baseline=f, baseline_sd=np.sqrt(var),
        hole_given_breach=hole1, hole_bound=bound, hole_bound_lo=bound_lo, noise_sigma=sigma, detection_limit=limit,
        shape_scale=float(best["amp"]), length_scale=float(best["length"]),
    )


#: The quantiles of the hole given a breach that bound the hole the data do not exclude [-].
BOUND_QUANTILES = (0.05, 0.95)


def _hole_quantiles(Phi, a, M, wts, hole_j, qs=BOUND_QUANTILES) -> np.ndarray:
    """The quantiles ``qs`` of the hole h(t_b) given a breach, at every block, (len(qs), n) [-]
    (fractions of the throat; docs/model.md, Eq. 42a).

    Under H1 and candidate j (a family and an onset) the hole coefficients are N(a_j, M_j) (the
    baseline marginalised: M_j holds how much of a hole the baseline could take), so
    h(t_b) ~ N(Phi_bj a_j, Phi_bj M_j Phi_bj^T); over the candidates it is a mixture with the
    posterior weights. Its quantiles, found by bisection on the mixture's distribution function at
    all blocks at once; the 95 % one is the largest hole the data cannot exclude at that confidence:
    what a firing with no breach found may still hide (zero before every likely onset)."""
    from scipy.special import ndtr

    # the candidates holding all but 1e-9 of the weight (the rest cannot move a 5 or 95 % quantile)
    order = np.argsort(wts)[::-1]
    keep = order[: int(np.searchsorted(np.cumsum(wts[order]), 1.0 - 1e-9)) + 1]
    P, mu, w = Phi[:, keep, :], hole_j[:, keep], wts[keep] / np.sum(wts[keep])
    var = np.sum(np.matmul(P.transpose(1, 0, 2), M[keep]) * P.transpose(1, 0, 2), axis=-1).T  # (n, J)
    sd = np.sqrt(np.maximum(var, 0.0))
    q = np.asarray(qs, dtype=float)[:, None]
    lo = np.broadcast_to(np.minimum(np.min(mu - 8.0 * sd, axis=1), 0.0), (q.size, mu.shape[0])).copy()
    hi = np.broadcast_to(np.max(mu + 8.0 * sd, axis=1) + 1e-12, lo.shape).copy()
    point = sd <= 0.0
    for _ in range(36):  # bisection to 1e-11 of the bracket
        mid = 0.5 * (lo + hi)
        z = (mid[..., None] - mu) / np.maximum(sd, 1e-300)
        cdf = np.where(point, (mid[..., None] >= mu).astype(float), ndtr(z)) @ w
        below = cdf < q
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return hi


def _fit(K: np.ndarray, sigma: float, xb: np.ndarray, Phi: np.ndarray, prior: float, log_weight, opened,
         signs=(1.0,)) -> list[dict]:
    """The closed-form evidence of the module docstring for one baseline covariance ``K``, for each
    sign in ``signs`` (the data ``sign * xb``); ``log_weight`` the log of each candidate's prior
    weight relative to the uniform one; ``opened`` each candidate's (columns at CHECK_TAU, log prior
    probability of an open hole) of :func:`_open_region`. Everything but the data's sign is shared."""
    from scipy.linalg import solve_triangular

    n, J, _ = Phi.shape
    L = _chol(K, sigma)
    # the noise the evidence uses is at least the robust scatter of the data about the H0 baseline
    # (x - E[f | x] = sigma^2 C0^-1 x, the same for either sign): a trace rougher than the block
    # noise says (real grains, a sensor's wander) must not read as a change point
    resid = sigma**2 * _cho_solve(L, xb)
    rough = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    if rough > sigma:
        sigma = rough
        L = _chol(K, sigma)
    # whitened by L^-1 (C0 = L L^T): Phi^T C0^-1 Phi = W^T W, one triangular solve instead of two
    y1 = solve_triangular(L, xb, lower=True, check_finite=False)
    log_p0 = -0.5 * float(y1 @ y1) - float(np.sum(np.log(np.diag(L)))) - 0.5 * n * np.log(2 * np.pi)
    W = _solve_nonzero(L, Phi, lower=True)
    Wj = W.transpose(1, 0, 2)  # (J, n, NCOL): batched matrix products below, not einsum loops
    A = np.matmul(Wj.transpose(0, 2, 1), Wj)  # Phi^T C0^-1 Phi, (J, NCOL, NCOL)
    b1 = np.matmul(Wj.transpose(0, 2, 1), y1)  # Phi^T C0^-1 x, (J, NCOL)
    # a hole only opens: the prior is N(0, S) restricted to a hole >= 0 at CHECK_TAU, so the Bayes
    # factor takes the posterior probability of that region (the product of its marginals, an
    # approximation) over its prior probability
    checks, log_prior_open = opened
    per_scale = []  # (M, a1, log Bayes factor without the region term, h_q1, sd_q) per hole scale
    # one eigendecomposition A = V diag(lam) V^T serves every scale: (A + I/s^2)^-1 = V diag(1/(lam + 1/s^2)) V^T
    # and det(I + s^2 A) = prod(1 + s^2 lam)
    lam, V = np.linalg.eigh(A)
    lam = np.maximum(lam, 0.0)
    Vb = np.matmul(V.transpose(0, 2, 1), b1[..., None])[..., 0]  # V^T b, (J, NCOL)
    CV = np.matmul(checks, V)  # (J, Q, NCOL)
    for scale in HOLE_SCALES:
        s2 = scale**2
        d = 1.0 / (lam + 1.0 / s2)  # (J, NCOL)
        M_s = np.matmul(V * d[:, None, :], V.transpose(0, 2, 1))
        a_s = np.matmul(V, (d * Vb)[..., None])[..., 0]  # posterior hole coefficients per candidate
        logdet = np.sum(np.log1p(s2 * lam), axis=1)
        h_q1 = np.matmul(checks, a_s[..., None])[..., 0]
        sd_q = np.sqrt(np.maximum(np.sum(CV * CV * d[:, None, :], axis=-1), 1e-300))
        per_scale.append((M_s, a_s, -0.5 * logdet + 0.5 * np.sum(b1 * a_s, axis=1), h_q1, sd_q))  # quad: same for -x
    out = []
    for sg in signs:
        # each candidate's Bayes factor is the mean over the hole scales (a log-uniform prior on the
        # scale); its hole posterior the scales' mixture, moment-matched to one Gaussian
        logs = np.stack([base + np.sum(_log_ndtr(sg * hq / sd), axis=1) for _, _, base, hq, sd in per_scale])
        top = np.max(logs, axis=0)
        ws = np.exp(logs - top)
        norm = ws.sum(axis=0)
        ws /= norm
        log_bc = top + np.log(norm / len(HOLE_SCALES)) - log_prior_open + log_weight
        a = sg * sum(w[:, None] * a_s for w, (_, a_s, _, _, _) in zip(ws, per_scale))
        M = sum(w[:, None, None] * (M_s + sg * sg * a_s[:, :, None] * a_s[:, None, :])
                for w, (M_s, a_s, _, _, _) in zip(ws, per_scale)) - a[:, :, None] * a[:, None, :]
        c_max = float(np.max(log_bc))
        log_b = c_max + float(np.log(np.mean(np.exp(log_bc - c_max))))
        odds = np.log(prior / (1.0 - prior)) + log_b
        prob = float(1.0 / (1.0 + np.exp(-odds))) if odds > -700 else 0.0
        score = log_p0 + float(np.logaddexp(np.log1p(-prior), np.log(prior) + log_b))
        out.append(dict(L=L, sigma=sigma, W=W, M=M, a=a, log_bc=log_bc, log_b=log_b, prob=prob, score=score))
    return out


def _chol(K: np.ndarray, sigma: float) -> np.ndarray:
    """Lower Cholesky factor of C0 = K + sigma^2 I (with a relative jitter of 1e-12)."""
    n = K.shape[0]
    C0 = K + sigma**2 * np.eye(n)
    return np.linalg.cholesky(C0 + 1e-12 * np.trace(C0) / n * np.eye(n))


def _log_ndtr(z):
    from scipy.special import log_ndtr

    return log_ndtr(z)


def _solve_nonzero(T: np.ndarray, B: np.ndarray, lower: bool) -> np.ndarray:
    """T^-1 B for a triangular T and B (n, ...), solving only the columns of B that are not all zero
    (the narrower hole families' padding: a third of the columns)."""
    from scipy.linalg import solve_triangular

    flat = B.reshape(B.shape[0], -1)
    used = np.flatnonzero(np.any(flat != 0.0, axis=0))
    out = np.zeros_like(flat)
    out[:, used] = solve_triangular(T, flat[:, used], lower=lower, check_finite=False)
    return out.reshape(B.shape)


def _cho_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    from scipy.linalg import solve_triangular

    y = solve_triangular(L, B, lower=True, check_finite=False)
    return solve_triangular(L.T, y, lower=False, check_finite=False)


def _detection_limit(tb, wb, L, prior: float) -> dict[str, float]:
    """The smallest final hole [-] whose expected evidence reaches the decision, per onset web fraction.

    For a hole growing linearly from zero at the onset to A at the last block, x = A phi, the
    expected log Bayes factor at its true onset is -1/2 log det(I + S A_c) + 1/2 A^2 q_c with
    q_c = phi^T C0^-1 Phi_c M_c Phi_c^T C0^-1 phi (noise averaged out); A solves it equal to the
    log odds the decision needs. Over the hole scales the mean Bayes factor is at least its largest
    term over their number, so the limit is the smallest over the scales of the one that needs
    log(number of scales) more (conservative).
    """
    # the polynomial family's Bayes factor alone, diluted by the average over the families (conservative)
    need = (np.log(DECISION / (1 - DECISION)) - np.log(prior / (1 - prior)) - np.log(FAMILY_WEIGHTS[0])
            + np.log(len(HOLE_SCALES)))
    out: dict[str, float] = {}
    for frac in (0.5, 0.9):
        if not (wb[0] < frac < wb[-1]):
            continue
        i = int(np.searchsorted(wb, frac))
        if i >= wb.size - 2:
            continue
        t_c = tb[i]
        Phi = _hole_columns(tb, np.array([t_c]))[:, 0, :]
        phi = Phi[:, 1] / max(Phi[-1, 1], 1e-12)
        Z = _cho_solve(L, Phi)
        A = Phi.T @ Z
        g = Z.T @ phi
        sizes = []
        for scale in HOLE_SCALES:
            M = np.linalg.inv(A + np.eye(NCOL) / scale**2)
            q = float(g @ M @ g)
            _, logdet = np.linalg.slogdet(np.eye(NCOL) + scale**2 * A)
            sizes.append(np.sqrt(max(2.0 * need + logdet, 0.0) / max(q, 1e-300)))
        out[f"onset_at_{frac:.0%}_of_web"] = float(min(sizes))
    return out


@dataclass(frozen=True)
class HoleReading:
    """The hole read against the baseline extrapolated from before the onset, at every sample."""

    hole_area: np.ndarray  # [m2]
    lo: np.ndarray  # 5 % bound [m2]
    hi: np.ndarray  # 95 % bound [m2]


#: z of the two-sided 90 % interval of a normal distribution [-].
Z90 = 1.6448536269514722


def block_inputs(t, rec, motor, block_s: float, level_sigma: float, sign: float = 1.0, extra_shape: float = 0.0,
                 learned: bool = False, templates=None):
    """Block means of sign * s_h/s_t0, web fractions and the baseline sigmas of the module docstring.

    ``rec`` is a :class:`srbfdp.results.Reconstruction`; ``level_sigma`` the calibrated level's
    relative one-sigma [-]; ``extra_shape`` a further relative shape error of the throat the hole is
    read against (the load cell's, when the hole is read against the thrust-derived throat) [-];
    ``learned`` that the reconstruction was read against a learned baseline k(R); ``templates``
    further baseline shapes of unknown amplitude, samples x columns [-] (a throat step's size
    error, :func:`srbfdp.diagnose.throat_steps.step_columns`). Returns ``(tb, xb, wb, kwargs)`` for :func:`breach_evidence`, kwargs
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
    if learned:
        # a learned baseline k(R) (sister firings) already holds this grain's curve: its own spread
        # (the reconstruction's model sigma) is the shape error left, with no floor
        _, ms = block_means(t, np.broadcast_to(rec.model_sigma, t.shape), active, block_s)
        shape = np.sqrt(ms**2 + extra_shape**2) * eb
        end = np.zeros_like(eb)
    else:
        shape = np.sqrt(SHAPE_FLOOR**2 + unc.burn_area_shape**2 + extra_shape**2) * eb
        end = sign * burnout_spread_sigma(wb * w, motor, signed=True) * eb
    # the web the trace integrates is uncertain by a burn-rate scale delta: the design curve is read
    # at R (1 + delta), an excess of -delta R d ln f / dR where f changes steeply (fin burnout)
    end = np.column_stack((end, WEB_SCALE_SIGMA * web_template(wb, motor) * eb))
    if templates is not None and np.shape(templates)[1]:
        # further baseline shapes of unknown amplitude, as samples x columns [-] (a throat step's size)
        cols = [block_means(t, c, active, block_s)[1] * eb for c in np.asarray(templates, dtype=float).T]
        end = np.column_stack((end, *cols))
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
    K = baseline_covariance(wb, kw["level_sigma"], kw.get("shape_scale", 1.0) * np.asarray(kw["shape_sigma"]),
                            kw["end_sigma"], kw["end_length"], kw.get("length_scale", LENGTH_SCALE))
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
