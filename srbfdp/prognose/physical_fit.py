"""Posterior of the physical growth models: Laplace approximation, importance sampling, a check grid.

The physical models (:class:`.growth.PhysicalGrowth`) are nonlinear in (t_b, t_d, R0, v, M).
Laplace approximation: the maximum of the log posterior (multi-start from a coarse grid, then
L-BFGS-B with vectorised finite-difference gradients), a finite-difference Hessian there, the
Gaussian N(theta*, H^-1), refined by adaptive importance sampling (:func:`importance_correct`).
Checked against a brute-force grid (:func:`grid_posterior`) in the tests. The likelihood is
that of :func:`srbfdp.inference.pressure_sde.increment_log_likelihood`, evaluated here for many
parameter sets at once (the tests check they agree).

Priors of the physical models (:func:`physical_prior`), all stated in the report:
  t_b ~ uniform on the fit window; ln t_d ~ N(ln t_d0, ln 3^2) with t_d0 the heating delay of
  Eq. 28 (integral profile) for the design's case metal at the pressure at the onset (0.5 s
  when the design has no case metal); ln R0 ~ N(ln R0m, 1.15^2), R0m the radius of a hole of
  0.5 % of the throat area (one sigma a factor 10 in area); ln v ~ N(ln v0, ln 10^2) with v0
  the erosion speed of Eq. 35 for the design's metal at p_ref and D_h(r_t0) (1 mm/s without
  case metal); M ~ N(0.4, 0.4^2) (between a constant speed, 0, and the convective 0.8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize
from scipy.special import gammaln

from ..motor import Motor
from .fit_data import FitData, batch_log_likelihood
from .growth import PhysicalGrowth
from .growth_posterior import GrowthPosterior, chol_psd
from ..physics import heat, hole as hole_geom
from ..physics.gas import rgt0_of

__all__ = ["PhysicalPrior", "physical_prior", "hole_area_on_data", "log_posterior", "LogPosterior",
           "maximize_physical", "fit_physical", "importance_correct", "grid_posterior"]


@dataclass(frozen=True)
class PhysicalPrior:
    """Independent priors of theta (module docstring): uniform t_b, Gaussian on the rest."""

    t_b_range: tuple[float, float]
    mean: np.ndarray  # of (ln_td, ln_R0, ln_v[, M])
    sd: np.ndarray

    def log_density(self, theta) -> np.ndarray:
        th = np.atleast_2d(theta)
        lo, hi = self.t_b_range
        z = (th[:, 1:] - self.mean[None, :]) / self.sd[None, :]
        lp = -0.5 * np.sum(z * z, axis=1) - np.sum(np.log(self.sd)) - 0.5 * z.shape[1] * math.log(2 * math.pi)
        lp = lp - math.log(hi - lo)
        # outside the window: a steep quadratic wall (keeps the optimiser's objective smooth)
        out = np.maximum(lo - th[:, 0], 0.0) + np.maximum(th[:, 0] - hi, 0.0)
        return lp - 0.5 * (out / 1e-3) ** 2

    def describe(self, names) -> dict[str, str]:
        d = {"t_b": f"uniform on [{self.t_b_range[0]:.3f}, {self.t_b_range[1]:.3f}] s"}
        for n, m, s in zip(names[1:], self.mean, self.sd):
            d[n] = f"N({m:.4g}, {s:.3g}^2)"
        return d

    def sample(self, n, rng) -> np.ndarray:
        lo, hi = self.t_b_range
        return np.column_stack([rng.uniform(lo, hi, n), self.mean[None, :] + self.sd[None, :] * rng.standard_normal((n, self.mean.size))])


def physical_prior(motor: Motor, model: PhysicalGrowth, window: tuple[float, float],
                   onset_pressure: float) -> PhysicalPrior:
    """The stated priors (module docstring) for a physical model on a fit window."""
    s_t0 = motor.nozzle.throat_area
    r0m = math.sqrt(0.005 * s_t0 / math.pi)
    metal = motor.case.metal
    pr = motor.propellant
    td0, v0 = 0.5, 1.0e-3
    if metal is not None and pr.flame_temperature:
        def flux(p, t_wall, r):
            dh = float(hole_geom.hydraulic_diameter(model.site, r))
            return float(heat.convective_flux(p, t_wall, dh, pr.gamma, rgt0_of(pr), pr.flame_temperature)
                         + heat.radiative_flux(p, pr.flame_temperature, t_wall, pr.aluminum_fraction))

        q_d = flux(onset_pressure, 0.5 * (metal.initial_temperature + metal.melting_point), r0m)
        td0 = float(heat.heating_delay(q_d, metal))
        v0 = float(heat.erosion_speed(flux(model.p_ref, metal.melting_point, model.r_ref), metal))
        if not (np.isfinite(td0) and td0 > 0):
            td0 = 0.5
        if not (np.isfinite(v0) and v0 > 0):
            v0 = 1.0e-3
    mean = [math.log(td0), math.log(r0m), math.log(v0)]
    sd = [math.log(3.0), 1.15, math.log(10.0)]
    if model.fixed_M is None:
        mean.append(0.4)
        sd.append(0.4)
    return PhysicalPrior(t_b_range=(float(window[0]), float(window[1])), mean=np.array(mean), sd=np.array(sd))


def _open_fraction(model: PhysicalGrowth, data: FitData, theta):
    """Smooth opening at t_b over one step (keeps the likelihood continuous in t_b)."""
    t_b = np.atleast_2d(theta)[:, 0][:, None]
    return np.clip((data.tm[None, :] - t_b) / data.h + 0.5, 0.0, 1.0)


def hole_area_on_data(model: PhysicalGrowth, data: FitData, theta) -> np.ndarray:
    """s_h at the midpoints for parameter sets theta (N, P) -> (N, K) [m2]."""
    th = np.atleast_2d(theta)
    th_open = th.copy()
    th_open[:, 0] = data.tm[0] - 1.0  # radius as if open; the opening ramp is applied below
    t_b = th[:, 0]
    # keep the erosion start at t_b + t_d: shift the delay to compensate the moved t_b
    td = np.exp(th[:, 1])
    th_open[:, 1] = np.log(np.maximum(t_b + td - th_open[:, 0], 1e-9))
    R = model.radius(data.tm, data.pm, th_open)
    return model.area(R) * _open_fraction(model, data, th)


def log_posterior(model: PhysicalGrowth, data: FitData, prior: PhysicalPrior, theta) -> np.ndarray:
    """ln L + ln prior for parameter sets theta (N, P) -> (N,)."""
    th = np.atleast_2d(theta)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        ll, _ = batch_log_likelihood(data, hole_area_on_data(model, data, th))
    out = ll + prior.log_density(th)
    return np.where(np.isfinite(out), out, -np.inf)


class LogPosterior:
    """:func:`log_posterior` of one model on one fit window, with what does not depend on theta
    computed once: ln L + ln prior for parameter sets theta (N, P) -> (N,).

    The same equations as :func:`hole_area_on_data`, :func:`.fit_data.batch_log_likelihood`
    and :meth:`PhysicalPrior.log_density` (the tests check they agree to rounding), arranged
    for the optimiser's small batches, where numpy's per-call overhead, not the arithmetic,
    is the cost:

    * the hole is taken open from before the window (as :func:`hole_area_on_data` does), so
      R_h(t) = Phi^-1(Phi(R0) + v J(t)), J(t) = int_{t_e}^t (p/p_ref)^M dt' for t > t_e, 0
      before, t_e = t_b + t_d [s]; for a fixed M the integral of (p/p_ref)^M is one table;
    * the residual of Eq. 20 is linear in s_h: r = pdot - B + G p (s_t + s_h) = r_0 + G p s_h
      [Pa/s], and sum v = sum (dB/dp - G s_t) - sum G s_h [1/s], so D = h mean r^2 (Eq. 13)
      costs one product per parameter set.
    """

    def __init__(self, model: PhysicalGrowth, data: FitData, prior: PhysicalPrior):
        self.model, self.data, self.prior = model, data, prior
        tm = data.tm
        self.tm = tm
        self.t_open = float(tm[0]) - 1.0  # the hole_area_on_data convention: open before the window
        self.dt_half = 0.5 * np.diff(tm)
        self.dtm = np.diff(tm)
        pm = np.maximum(data.pm, 0.0)
        if model.fixed_M is not None:
            w1 = (pm / model.p_ref) ** model.fixed_M
            self.C1 = np.concatenate(([0.0], np.cumsum(0.5 * (w1[1:] + w1[:-1]) * np.diff(tm))))
        else:
            self.lp = np.log(np.maximum(pm, 1e-300) / model.p_ref)
        self.r0 = data.pdot - (data.source - data.gain * data.pm * data.throat)  # residual at s_h = 0 [Pa/s]
        self.a = data.gain * data.pm  # d residual / d s_h [1/(m2 s)]
        self.gain = data.gain
        self.sumv0 = float(np.sum(data.source_dp - data.gain * data.throat))  # [1/s]
        self.K, self.h = data.K, data.h
        self.tm_h = tm / data.h
        self.log_2pi_h = math.log(2.0 * math.pi * data.h)
        self.disk = model.site.geometry == "disk_edge"
        if self.disk:
            # the area table s_h/R^2 of PhysicalGrowth.area is on a uniform grid of radii: its
            # cell is found by one division instead of np.interp's search (same interpolant)
            grid, ratio = model._area_table
            self.area_inv_dr = (grid.size - 1) / float(grid[-1])
            self.area_ratio, self.area_slope, self.area_last = ratio[:-1], np.diff(ratio), grid.size - 2
        self.lp_const = (-float(np.sum(np.log(prior.sd))) - 0.5 * prior.mean.size * math.log(2 * math.pi)
                         - math.log(prior.t_b_range[1] - prior.t_b_range[0]))
        # results of the deterministic steps of :func:`maximize_physical` on this posterior, by
        # their input: a refit on the same data (:mod:`.predict`) repeats none of them
        self.grid_starts: dict[int, list] = {}
        self.minimized: dict[bytes, tuple] = {}

    def hole_area(self, th: np.ndarray) -> np.ndarray:
        """s_h at the midpoints (N, K) [m2], as :func:`hole_area_on_data`."""
        m, tm = self.model, self.tm
        t_b = th[:, 0]
        e = np.exp(th[:, 1:4])  # t_d, R0, v
        t_e = self.t_open + np.maximum(t_b + e[:, 0] - self.t_open, 1e-9)
        r0 = np.minimum(e[:, 1], m.r_max)
        v = e[:, 2]
        if m.fixed_M is not None:
            C_e = np.interp(t_e, tm, self.C1)
            J = np.where(tm[None, :] > t_e[:, None], self.C1[None, :] - C_e[:, None], 0.0)
        else:
            w = np.exp(th[:, 4:5] * self.lp[None, :])  # (p/p_ref)^M
            C = np.empty_like(w)
            C[:, 0] = 0.0
            wm = w[:, 1:] + w[:, :-1]
            wm *= self.dt_half
            np.cumsum(wm, axis=1, out=C[:, 1:])
            i = np.searchsorted(tm, t_e) - 1
            np.minimum(np.maximum(i, 0, out=i), tm.size - 2, out=i)  # (np.clip is slow on integers)
            frac = (t_e - tm[i]) / self.dtm[i]
            np.minimum(np.maximum(frac, 0.0, out=frac), 1.0, out=frac)
            rows = np.arange(th.shape[0])
            Ci = C[rows, i]
            C_e = Ci + (C[rows, i + 1] - Ci) * frac
            C -= C_e[:, None]
            J = np.where(tm[None, :] > t_e[:, None], C, 0.0)
        if m.k == 0.0:  # Phi(R) = R
            J *= v[:, None]
            J += r0[:, None]
            R = np.minimum(np.maximum(J, 0.0, out=J), m.r_max, out=J)
        else:
            R = m.phi_inverse(m.phi(r0)[:, None] + v[:, None] * J)
        if self.disk:  # R is in [0, r_max] already (or NaN): no clip
            u = R * self.area_inv_dr
            i = u.astype(np.intp)
            np.minimum(i, self.area_last, out=i)
            u -= i
            # a NaN radius (overflowed speed) casts to a negative index: 'clip' keeps the gather
            # in the table and u, hence the area, NaN
            area = self.area_slope.take(i, mode="clip")
            area *= u
            area += self.area_ratio.take(i, mode="clip")
            area *= R
            area *= R
        else:
            area = m.area(R)
        # the opening ramp (t - t_b)/h + 1/2, clipped to [0, 1]
        opening = self.tm_h[None, :] - (t_b / self.h - 0.5)[:, None]
        np.minimum(np.maximum(opening, 0.0, out=opening), 1.0, out=opening)
        area *= opening
        return area

    #: Rows per batch: the (rows, K) temporaries of a larger batch fall out of the cache.
    CHUNK = 500

    def __call__(self, theta) -> np.ndarray:
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        if th.shape[0] > self.CHUNK:
            return np.concatenate([self(th[i:i + self.CHUNK]) for i in range(0, th.shape[0], self.CHUNK)])
        pr = self.prior
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            sh = self.hole_area(th)
            r = self.a * sh
            r += self.r0
            D = np.einsum("ij,ij->i", r, r)
            D *= self.h / self.K
            ll = -0.5 * self.K * (self.log_2pi_h + np.log(D)) - 0.5 * self.h * (self.sumv0 - sh @ self.gain) - 0.5 * self.K
            z = (th[:, 1:] - pr.mean) / pr.sd
            lo, hi = pr.t_b_range
            t_b = th[:, 0]
            out = np.maximum(lo - t_b, 0.0) + np.maximum(t_b - hi, 0.0)  # outside the window: the steep wall
            out *= 1e3
            lpost = ll + (-0.5 * (np.einsum("ij,ij->i", z, z) + out * out) + self.lp_const)
        lpost[~np.isfinite(lpost)] = -np.inf
        return lpost


def _fd_steps(n):
    return np.array([0.01] + [0.01] * (n - 1))


def _hessian(f, x, eps):
    """Central-difference Hessian of f (vectorised over points) at x with steps eps."""
    n = x.size
    pts = [x]
    idx = {}
    for i in range(n):
        for s in (1, -1):
            idx[(i, s)] = len(pts)
            pts.append(x + s * eps[i] * np.eye(n)[i])
    for i in range(n):
        for j in range(i + 1, n):
            for si in (1, -1):
                for sj in (1, -1):
                    idx[(i, j, si, sj)] = len(pts)
                    pts.append(x + si * eps[i] * np.eye(n)[i] + sj * eps[j] * np.eye(n)[j])
    v = f(np.array(pts))
    H = np.empty((n, n))
    for i in range(n):
        H[i, i] = (v[idx[(i, 1)]] - 2 * v[0] + v[idx[(i, -1)]]) / eps[i] ** 2
        for j in range(i + 1, n):
            H[i, j] = H[j, i] = (v[idx[(i, j, 1, 1)]] - v[idx[(i, j, 1, -1)]] - v[idx[(i, j, -1, 1)]]
                                 + v[idx[(i, j, -1, -1)]]) / (4 * eps[i] * eps[j])
    return H


def _precision_from_hessian(H, prior: PhysicalPrior):
    """-H made positive definite: eigenvalues floored at the prior's weakest precision."""
    A = -0.5 * (H + H.T)
    w, V = np.linalg.eigh(A)
    floor = 1.0 / float(np.max(np.concatenate(([(prior.t_b_range[1] - prior.t_b_range[0]) ** 2 / 12.0], prior.sd**2))))
    ok = bool(np.all(w > 0))
    w = np.maximum(w, floor)
    return (V * w) @ V.T, ok


def maximize_physical(data: FitData, model: PhysicalGrowth, prior: PhysicalPrior, *, n_starts: int = 3,
                      extra_starts=(), use_grid: bool = True, f=None):
    """The maximum of the log posterior (module docstring): (theta*, ln L + ln prior there,
    whether L-BFGS-B converged). ``f`` the log posterior (:class:`LogPosterior` by default).
    What :func:`fit_physical` starts from; enough alone where only the maximum is used (the
    truncated fits of :mod:`.model_error`, the sister-start probe of :mod:`.predict`)."""
    P = len(model.param_names)
    lo, hi = prior.t_b_range
    if f is None or f.model is not model or f.data is not data or f.prior is not prior:
        f = LogPosterior(model, data, prior)

    starts = []
    if use_grid and n_starts in f.grid_starts:
        starts = [q.copy() for q in f.grid_starts[n_starts]]
    elif use_grid:
        # starts: (1) a coarse grid over the erosion start t_e and the speed, t_b = t_e - the prior
        # delay; (2) for the best few, a grid over the breach time t_b (<= t_e) and R0
        te = np.linspace(lo, hi, 30)
        lv = prior.mean[2] + np.linspace(-2.5, 2.5, 21) * prior.sd[2]
        TE, LV = np.meshgrid(te, lv, indexing="ij")
        base = np.concatenate(([0.0], prior.mean))
        grid = np.tile(base, (TE.size, 1))
        td0 = math.exp(prior.mean[0])
        grid[:, 0] = np.clip(TE.ravel() - td0, lo, hi)
        grid[:, 1] = np.log(np.maximum(TE.ravel() - grid[:, 0], 1e-3))
        grid[:, 3] = LV.ravel()
        vals = f(grid)
        order = np.argsort(vals)[::-1]
        picked = [grid[order[0]]]
        for k in order[1:]:
            if len(picked) >= n_starts:
                break
            if all(abs((grid[k, 0] + math.exp(grid[k, 1])) - (q[0] + math.exp(q[1]))) > 0.1 * (hi - lo) for q in picked):
                picked.append(grid[k])
        # the second grids of the picked starts, evaluated as one batch
        g2s = []
        for q in picked:
            t_e = q[0] + math.exp(q[1])
            tb = np.linspace(lo, t_e - 1e-3, 25)
            lr = prior.mean[1] + np.array([-2.0, -1.0, 0.0, 1.0]) * prior.sd[1]
            TB, LR = np.meshgrid(tb, lr, indexing="ij")
            g2 = np.tile(q, (TB.size, 1))
            g2[:, 0] = TB.ravel()
            g2[:, 1] = np.log(np.maximum(t_e - TB.ravel(), 1e-3))
            g2[:, 2] = LR.ravel()
            g2s.append(g2)
        v2 = f(np.vstack(g2s)).reshape(len(g2s), -1)
        starts = [g2[int(np.argmax(v))] for g2, v in zip(g2s, v2)]
        f.grid_starts[n_starts] = [q.copy() for q in starts]
    for e in extra_starts:  # e.g. the maximum of a sister model on the same site (first 4 parameters shared)
        e = np.asarray(e, dtype=float)[:4]
        starts.append(np.concatenate((e, prior.mean[3:])) if P > 4 else e[:P])
    # optimise in scaled coordinates z = (theta - start)/scale (scale: the prior widths, 50 ms
    # for t_b), central-difference gradients evaluated as one vectorised batch
    scale = np.concatenate(([0.05], np.minimum(prior.sd, 1.0)))
    dz = 1e-5
    E = np.eye(P) * dz
    steps = np.vstack([np.zeros(P), E, -E])  # the centre and the central-difference neighbours

    def obj(z, x0):
        pts = x0 + (z + steps) * scale
        v = -f(pts)
        fwd, bwd = v[1:P + 1], v[P + 1:]
        # at the edge of the prior's support one neighbour is infinite: take the one-sided difference
        with np.errstate(invalid="ignore"):
            g = (fwd - bwd) / (2 * dz)
            if not math.isfinite(float(g.sum())):
                g = np.where(np.isfinite(g), g, np.where(np.isfinite(fwd), (fwd - v[0]) / dz,
                                                         np.where(np.isfinite(bwd), (v[0] - bwd) / dz, 0.0)))
        return float(v[0]), g

    best_x, best_f, success = None, np.inf, False
    for s in starts:
        x0 = np.asarray(s, dtype=float)
        for _ in range(3):  # restarts refresh L-BFGS's curvature memory on this sharp surface
            key = x0.tobytes()
            if key not in f.minimized:
                res = optimize.minimize(obj, np.zeros(P), args=(x0,), jac=True, method="L-BFGS-B",
                                        options={"maxiter": 500, "ftol": 1e-13, "gtol": 1e-7})
                f.minimized[key] = (x0 + res.x * scale, float(res.fun), bool(res.success))
            x_new, fun, ok = f.minimized[key]
            x_new = x_new.copy()
            improved = fun < best_f - 1e-6
            if fun < best_f:
                best_x, best_f, success = x_new, fun, ok
            if not improved:
                break
            x0 = x_new
    return best_x, float(-best_f), success


def fit_physical(data: FitData, model: PhysicalGrowth, prior: PhysicalPrior, *, n_starts: int = 3,
                 importance: int = 4000, seed: int = 0, extra_starts=(), use_grid: bool = True,
                 f: LogPosterior | None = None) -> GrowthPosterior:
    """Laplace approximation of the posterior of a physical growth model (module docstring).
    ``f``: the :class:`LogPosterior` of this model, data and prior, to share its remembered
    optimiser runs with other fits on the same data."""
    P = len(model.param_names)
    if f is None or f.model is not model or f.data is not data or f.prior is not prior:
        f = LogPosterior(model, data, prior)
    x, _, success = maximize_physical(data, model, prior, n_starts=n_starts, extra_starts=extra_starts,
                                      use_grid=use_grid, f=f)
    eps = _fd_steps(P)
    H = _hessian(f, x, eps)
    A, ok = _precision_from_hessian(H, prior)
    # two more passes in whitened coordinates x = x* + L z (L L^T the current covariance), steps
    # of 0.3 in z: the posterior's ridges (v against M, t_b against t_d) are then resolved
    for _ in range(2):
        w, V = np.linalg.eigh(np.linalg.inv(A))
        L = V * np.sqrt(np.maximum(w, 1e-300))
        Hz = _hessian(lambda z: f(x + z @ L.T), np.zeros(P), np.full(P, 0.3))
        Linv = np.linalg.inv(L)
        A, ok = _precision_from_hessian(Linv.T @ Hz @ Linv, prior)
    cov = np.linalg.inv(A)
    cov = 0.5 * (cov + cov.T)
    laplace_cov = cov
    lp_max = float(f(x[None, :])[0])
    ll, D = batch_log_likelihood(data, hole_area_on_data(model, data, x[None, :])[0])
    _, logdet = np.linalg.slogdet(A)
    log_ev_laplace = lp_max + 0.5 * P * math.log(2 * math.pi) - 0.5 * logdet
    notes = [] if ok else ["the Hessian at the maximum was not negative definite; flat directions were given the prior's width"]
    info = {"method": "laplace", "log_evidence_laplace": float(log_ev_laplace)}
    mean, particles, weights, log_ev = x, None, None, log_ev_laplace
    if importance:
        rng = np.random.default_rng(seed)
        res = importance_correct(f, x, cov, rng, n=importance)
        if res is not None:
            mean, cov, particles, weights, log_ev, ess = res
            info.update({"method": "laplace + adaptive importance sampling", "ess": ess,
                         "log_evidence_importance": float(log_ev)})
            if ess < 100:
                notes.append(f"importance sampling kept only {ess:.0f} effective samples; the posterior is rough")
    return GrowthPosterior(
        model=model, kind="physical", names=model.param_names, mean=mean, cov=cov, D=float(D),
        log_likelihood=float(ll), log_prior=float(lp_max - ll), log_evidence=float(log_ev),
        bic=float(-2 * ll + P * math.log(data.K)), K=data.K, prior=prior.describe(model.param_names),
        converged=success and ok, notes=tuple(notes), map=x, laplace_cov=laplace_cov, particles=particles,
        weights=weights, method=info,
    )


def _mvt_draw(mean, cov, n, nu, rng):
    L = chol_psd(cov)
    z = rng.standard_normal((n, mean.size)) @ L.T
    g = rng.chisquare(nu, n) / nu
    return mean + z / np.sqrt(g)[:, None]


def _mvt_logpdf(x, mean, cov, nu):
    P = mean.size
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    w = np.maximum(w, 1e-300)
    d = (x - mean) @ V / np.sqrt(w)
    q = np.sum(d * d, axis=1)
    return (gammaln(0.5 * (nu + P)) - gammaln(0.5 * nu) - 0.5 * P * math.log(nu * math.pi)
            - 0.5 * np.sum(np.log(w)) - 0.5 * (nu + P) * np.log1p(q / nu))


def importance_correct(f, x, cov, rng, n=4000, rounds=3, nu=5.0, inflate=2.0):
    """Adaptive importance sampling from a Student-t around the Laplace approximation.

    The Laplace curvature is local; on the rough likelihood surface of the delay and breach
    time (block noise moves the kink of R_h(t) from step to step) it is too narrow. Round 1
    draws from t_nu(x, inflate^2 cov); each next round from t_nu(weighted mean, weighted cov
    x 1.5). Returns (mean, cov, particles, normalised weights, log evidence, ESS) of the last
    round, or None when every weight is zero. The evidence is the mean importance weight.
    """
    m, C = np.asarray(x, dtype=float), np.asarray(cov, dtype=float) * inflate**2
    out = None
    for _ in range(rounds):
        th = _mvt_draw(m, C, n, nu, rng)
        lt = np.concatenate([f(th[i:i + 2000]) for i in range(0, n, 2000)])
        lq = _mvt_logpdf(th, m, C, nu)
        lw = lt - lq
        if not np.any(np.isfinite(lw)):
            return out
        lw = np.where(np.isfinite(lw), lw, -np.inf)
        top = float(np.max(lw))
        w = np.exp(lw - top)
        log_ev = top + math.log(float(np.mean(w)))
        w = w / w.sum()
        ess = float(1.0 / np.sum(w * w))
        mean = w @ th
        dev = th - mean
        cov_w = (dev * w[:, None]).T @ dev
        out = (mean, 0.5 * (cov_w + cov_w.T), th, w, log_ev, ess)
        m, C = mean, out[1] * 1.5
    return out


def grid_posterior(model: PhysicalGrowth, data: FitData, prior: PhysicalPrior, theta0, axes: dict[int, np.ndarray]):
    """Brute-force posterior on a grid over some parameters, the others held at ``theta0``.

    Returns (grid points (G, P), normalised weights (G,)) for checking the Laplace approximation.
    """
    idx = sorted(axes)
    mesh = np.meshgrid(*[axes[i] for i in idx], indexing="ij")
    pts = np.tile(np.asarray(theta0, dtype=float), (mesh[0].size, 1))
    for i, m in zip(idx, mesh):
        pts[:, i] = m.ravel()
    lp = log_posterior(model, data, prior, pts)
    w = np.exp(lp - lp.max())
    return pts, w / w.sum()
