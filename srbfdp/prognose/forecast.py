r"""Posterior predictive forward pass of Eq. 20 (docs/model.md 'Prognostics'; paper Sec. 7, Fig. 9).

N parameter sets drawn from the growth model's posterior are carried forward from the cut-off
``at`` to ``to`` together, as numpy arrays over the samples (a loop over time steps, never over
samples). The chamber is taken quasi-steady, which is exact to O(tau0/T) for the time step T
used here (tau0 ~ 10 ms against steps of 10 ms and changes over seconds): Eq. 20 with
dp/dt = 0,

.. math:: \\Gamma \\sqrt{R_g T_0}\\, p\\, (s_t + s_h) = S_b (\\rho_p R_g T_0 - p)\\, r_b(p)

(the form of p = (a rho_p c* S_b / s_et)^(1/(1-n)) that keeps the p/(rho_p R_g T0) term, solved
by Newton's method on ln p), with the first-order correction for the chamber's lag and the
gas's adiabatic cooling while the pressure changes (the same T/T0 = 1 + eps as in
:mod:`.posterior`): linearising Eq. 20 about p_qs,

.. math:: p = p_{qs} - \frac{\dot p_{qs}}{\lambda}\left[1 + \frac{\gamma - 1}{2}
          \frac{\Gamma\sqrt{R_g T_0}\, s_{et}\, p}{\rho_p R_g T_0 S_b r_b}\right],\qquad
          \lambda = \frac{\gamma}{V}\left[\Gamma\sqrt{R_g T_0}\, s_{et} + S_b r_b
          - (\rho_p R_g T_0 - p)\, n\, r_b / p\right]

(p_qs-dot from the previous step; ~0.3 % when the pressure falls at 10 %/s, which moves a
p^0.8 erosion speed by as much). Per step (explicit Euler, step dt):

- web ``R += r_b(p) dt``, S_b = f(R), burnout when R reaches the web thickness;
- nozzle throat ``r_t += v_n (p/p_ref)^(1-beta) (r_t/r_t0)^(-beta) dt`` (Eq. 9), the model's
  s_t = k pi r_t^2 with the calibration k (as in :func:`srbfdp.inference.pressure_sde.pressure_terms`);
- hole radius by the growth law (:class:`.growth.PhysicalGrowth`), capped at the site's limit;
  or, for the polynomial, s_h(t) from Eq. 22-23 clipped to [0, the largest site area]; with
  the model-error term of :mod:`.model_error` when given; never below its value a step before
  (a hole in the case does not close);
- the calibration's uncertainty (relative one-sigma of k) moves the split of s_et between the
  nominal throat and the hole, per sample, not s_et itself.

After a sample's burnout its pressure is the ambient pressure, its thrust 0 and its hole
frozen; the grid stops when every sample has burned out. Thrust: nozzle and hole jets of
:func:`srbfdp.model.ldpm.thrust_components` with the site's axial sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.ldpm import thrust_components
from ..motor import FaultSite, Motor
from .growth import PhysicalGrowth
from ..physics.gas import Gamma_of, rgt0_of

__all__ = ["StartState", "Forecast", "Group", "forecast", "forecast_mixture", "quantiles", "QUANTILES"]

#: The quantiles reported (p05, p50, p95).
QUANTILES = (0.05, 0.5, 0.95)


@dataclass(frozen=True)
class StartState:
    """The known state at the cut-off (from the measured pressure up to it)."""

    time: float  # [s]
    pressure: float  # [Pa]
    web: float  # R [m]
    throat_radius: float  # physical nozzle throat radius r_t [m]
    burn_rate_scale: float = 1.0  # [-]
    flow_scale: float = 1.0  # calibration k [-]
    flow_scale_sigma: float = 0.0  # relative one-sigma of k [-]
    thrust_scale: float = 1.0  # [-]
    baseline: object | None = None  # motor.Baseline: k(R) along the web instead of flow_scale


@dataclass(frozen=True)
class Forecast:
    """Quantiles over time and the samples at the horizon.

    ``hole_area``, ``pressure``, ``thrust`` are (3, T) arrays of the p05/p50/p95 quantiles;
    ``*_at_to`` hold the N samples at the last time; ``group`` (N,) the index of the growth
    model (``groups``) each sample came from (a model average carries several).
    """

    time: np.ndarray  # (T,) [s]
    hole_area: np.ndarray  # (3, T) [m2]
    pressure: np.ndarray  # (3, T) [Pa]
    thrust: np.ndarray  # (3, T) [N]
    hole_area_at_to: np.ndarray  # (N,) [m2]
    pressure_at_to: np.ndarray  # (N,) [Pa]
    burnout_s: np.ndarray  # (N,) [s], inf when not burned out by the last time
    n_samples: int
    model: str
    stopped_at_burnout: bool = False
    group: np.ndarray | None = None  # (N,) int
    groups: tuple[str, ...] = ()
    weights: tuple[float, ...] = ()  # the mixture weight of each group
    extra: dict | None = None  # label -> p05/p50/p95 at the last time of groups outside the mixture

    def at_to(self, group: str | None = None) -> dict[str, float]:
        x = self.hole_area_at_to
        if group is not None:
            x = x[self.group == self.groups.index(group)]
        q = np.quantile(x, QUANTILES)
        return {"p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2])}


@dataclass(frozen=True)
class Group:
    """One growth model's samples in a forward pass.

    ``discrepancy`` (N,) [1/s] is each sample's log-rate model error: the hole area after the
    cut-off is s_h,model(t) exp(d (t - t_cut)) (:mod:`.predict`, the model-error term), capped
    at the site's (or the polynomial's) largest area; zeros for none.
    """

    kind: str  # physical | polynomial | nominal
    model: object | None
    params: np.ndarray  # (N, P)
    label: str = ""
    site: FaultSite | None = None
    discrepancy: np.ndarray | None = None
    weight: float = 1.0
    in_mixture: bool = True  # False: carried along for its own quantiles only (``Forecast.extra``)


def quantiles(x, axis=0) -> np.ndarray:
    """p05, p50, p95 along ``axis`` (3, ...)."""
    return np.quantile(np.asarray(x, dtype=float), QUANTILES, axis=axis)


class _Constants:
    """What the forward pass's steps use of the design, computed once per pass: c1 = Gamma
    sqrt(R_g T0) [sqrt(J/kg)], rho_p R_g T0 [Pa], the burn-rate law's single tab (a_ref [m/s],
    p_ref [Pa], n [-]; None for a tabulated law) and the grain's free-volume table (web [m],
    S_b [m2], its cumulative integral [m3] and slopes [m])."""

    def __init__(self, motor: Motor):
        pr = motor.propellant
        rgt0 = rgt0_of(pr)
        self.c1 = Gamma_of(pr) * math.sqrt(rgt0)
        self.log_c1 = math.log(self.c1)
        self.rho_rgt0 = pr.density * rgt0
        law = pr.burn_rate
        self.tab = law.tabs[0] if law.is_single else None
        g = motor.grain
        self.web, self.area = np.asarray(g.web, dtype=float), np.asarray(g.area, dtype=float)
        self.cum = np.concatenate(([0.0], np.cumsum(0.5 * (self.area[1:] + self.area[:-1]) * np.diff(self.web))))
        self.slope = np.diff(self.area) / np.diff(self.web)
        self.v0 = float(g.initial_free_volume)

    def free_volume(self, R):
        """V(R) = V0 + int_0^R f(R') dR' [m3]: :meth:`srbfdp.motor.Grain.free_volume` with its
        table's cumulative integral and slopes computed once (the same arithmetic per sample)."""
        R = np.minimum(np.maximum(R, 0.0), self.web[-1])
        i = np.searchsorted(self.web, R, side="right") - 1
        np.minimum(np.maximum(i, 0, out=i), self.web.size - 2, out=i)  # (np.clip is slow on integers)
        dR = R - self.web[i]
        return self.v0 + self.cum[i] + self.area[i] * dR + 0.5 * self.slope[i] * dR**2


def _qs_pressure(motor: Motor, sb, s_et, p_guess, f_a, n_iter=6, const: _Constants | None = None):
    """Quasi-steady Eq. 20 (module docstring), Newton on ln p, vectorised. [Pa]

    Residual F(x) = ln c1 + ln s_et + x - ln S_b - ln(rho_p R_g T0 - p) - ln r_b(p), x = ln p;
    for a single-tab law ln r_b = ln(f_a a_ref) + n (x - ln p_ref) (no power per iteration)."""
    pr = motor.propellant
    k = const if const is not None else _Constants(motor)
    law = pr.burn_rate
    x = np.log(np.maximum(p_guess, motor.ambient_pressure))
    burning = sb > 0
    sb_ = np.where(burning, sb, 1.0)
    A = k.log_c1 + np.log(s_et) - np.log(sb_)  # the terms that do not depend on p
    if k.tab is not None:
        n = k.tab.n
        log_a = math.log(f_a * k.tab.a_ref) - n * math.log(k.tab.p_ref)
    for _ in range(n_iter):
        p = np.exp(x)
        gap = k.rho_rgt0 - p
        if k.tab is not None:
            F = A + x - np.log(gap) - (log_a + n * x)
        else:
            n = law.exponent(p)
            F = A + x - np.log(gap) - np.log(f_a * law.rate(p))
        dF = 1.0 + p / gap - n
        x = x - F / dF
    p = np.exp(x)
    return np.where(burning, np.maximum(p, motor.ambient_pressure), motor.ambient_pressure)


def _lag(motor: Motor, sb, s_et, p, R, f_a, const: _Constants | None = None):
    """[1 + (gamma-1)/2 ...]/lambda of the lag correction (module docstring). [s]"""
    pr = motor.propellant
    k = const if const is not None else _Constants(motor)
    rb = f_a * pr.burn_rate.rate(p)
    n = k.tab.n if k.tab is not None else pr.burn_rate.exponent(p)
    V = k.free_volume(np.minimum(R, motor.grain.web_thickness))
    gen = np.maximum(sb * rb, 1e-300)
    lam = pr.gamma / V * (k.c1 * s_et + sb * rb - sb * (k.rho_rgt0 - p) * n * rb / p)
    bracket = 1.0 + 0.5 * (pr.gamma - 1.0) * k.c1 * s_et * p / (k.rho_rgt0 * gen)
    return np.where(sb > 0, bracket / np.maximum(lam, 1e-9), 0.0)


def forecast(motor: Motor, start: StartState, to: float, kind: str, model, params: np.ndarray,
             *, data_t=None, data_p=None, site: FaultSite | None = None, rng=None, dt: float = 0.01,
             max_area: float | None = None, discrepancy=None) -> Forecast:
    """Carry N posterior samples of one growth model forward from ``start.time`` to ``to``
    (module docstring); :func:`forecast_mixture` with one :class:`Group`.

    Parameters
    ----------
    motor : Motor
        The design.
    start : StartState
        The state at the cut-off.
    to : float
        Horizon (absolute time). [s]
    kind : {"physical", "polynomial", "nominal"}
        Growth model kind; ``nominal`` carries s_h = 0.
    model : PhysicalGrowth or PolynomialGrowth or None
        The growth model.
    params : ndarray (N, P)
        Posterior samples of its parameters (N rows; for ``nominal`` only N is used).
    data_t, data_p : ndarray
        The (decimated) measured trace up to the cut-off, to put the physical hole at its
        radius at ``start.time`` for every sample. [s], [Pa]
    site : FaultSite, optional
        Site whose jet direction sets the thrust sign (the physical model's own by default).
    dt : float
        Largest time step. [s]
    max_area : float, optional
        Cap of the polynomial's area (default: the largest site area of the design). [m2]
    discrepancy : ndarray (N,), optional
        Log-rate model error of each sample [1/s] (:class:`Group`).
    """
    label = kind if model is None else (model.label if isinstance(model, PhysicalGrowth) else "polynomial")
    g = Group(kind=kind, model=model, params=np.asarray(params, dtype=float), label=label, site=site,
              discrepancy=discrepancy)
    return forecast_mixture(motor, start, to, [g], data_t=data_t, data_p=data_p, rng=rng, dt=dt, max_area=max_area)


class _GroupState:
    """Hole state of one group's samples (columns ``sl`` of the N samples) in the forward pass."""

    def __init__(self, g: Group, sl: slice, start: StartState, data_t, data_p, cap_poly: float):
        self.g, self.sl, self.t0 = g, sl, start.time
        n = g.params.shape[0]
        self.d = np.zeros(n) if g.discrepancy is None else np.asarray(g.discrepancy, dtype=float)
        self.site = g.site if g.site is not None else (g.model.site if isinstance(g.model, PhysicalGrowth) else None)
        if g.kind == "physical":
            m = g.model
            self.t_b, _, r0, self.v, self.M = m.unpack(g.params)
            self.t_e = self.t_b + np.exp(g.params[:, 1])
            Rh = m.radius(np.asarray(data_t), np.asarray(data_p), g.params, last_only=True)
            self.Rh = np.where(start.time >= self.t_b, np.maximum(Rh, r0), 0.0)
            self.cap = float(m.area(m.r_max))
        else:
            self.Rh = np.zeros(n)
            self.cap = cap_poly

    def area(self, t: float) -> np.ndarray:
        g = self.g
        if g.kind == "physical":
            sh = np.where(t >= self.t_b, g.model.area(self.Rh), 0.0)
        elif g.kind == "polynomial":
            sh = np.clip(g.model.hole_area(np.array([t]), g.params)[:, 0], 0.0, self.cap)
        else:
            return np.zeros(self.Rh.size)
        if g.discrepancy is not None:  # the model-error term, no error at the cut-off itself
            sh = np.minimum(sh * np.exp(self.d * (t - self.t0)), self.cap)
        return sh

    def grow(self, t: float, p: np.ndarray, burning: np.ndarray, h: float) -> None:
        if self.g.kind != "physical":
            return
        m = self.g.model
        grow = burning & (t >= self.t_e)
        self.Rh = np.minimum(np.where(grow, self.Rh + m.speed(p, self.Rh, self.v, self.M) * h, self.Rh), m.r_max)


def _merged(states: list) -> list:
    """The group states that share a growth model (a law's share of the average and its own
    ``alternatives`` forecast) as one state over their columns: the same arithmetic per sample,
    one set of array operations per model and step instead of one per group."""
    by_model: dict = {}
    for st in states:
        key = (st.g.kind, id(st.g.model), st.g.discrepancy is None)
        by_model.setdefault(key, []).append(st)
    out = []
    for parts in by_model.values():
        if len(parts) == 1:
            out.append(parts[0])
            continue
        m = object.__new__(_GroupState)
        g0 = parts[0].g
        m.g = Group(kind=g0.kind, model=g0.model, params=np.concatenate([q.g.params for q in parts]), label=g0.label,
                    site=g0.site, discrepancy=None if g0.discrepancy is None else np.concatenate([q.d for q in parts]))
        m.sl = np.concatenate([np.arange(q.sl.start, q.sl.stop) for q in parts])
        m.t0, m.site, m.cap = parts[0].t0, parts[0].site, parts[0].cap
        for name in ("d", "Rh", "t_b", "t_e", "v", "M"):
            if hasattr(parts[0], name):
                setattr(m, name, np.concatenate([getattr(q, name) for q in parts]))
        out.append(m)
    return out


def forecast_mixture(motor: Motor, start: StartState, to: float, groups, *, data_t=None, data_p=None, rng=None,
                     dt: float = 0.01, max_area: float | None = None) -> Forecast:
    """Carry the samples of one or more growth models (:class:`Group`) forward together from
    ``start.time`` to ``to`` (module docstring): one loop over time, numpy over all samples.
    The quantiles over time are those of the mixture, each group holding its samples' share."""
    rng = np.random.default_rng() if rng is None else rng
    groups = list(groups)
    sizes = [int(g.params.shape[0]) for g in groups]
    N = int(sum(sizes))
    t_end = float(to)
    span = max(t_end - start.time, 0.0)
    n_steps = max(1, int(math.ceil(span / dt))) if span > 0 else 1
    tgrid = start.time + np.linspace(0.0, span, n_steps + 1)
    h = span / n_steps if span > 0 else 0.0
    pr = motor.propellant
    abl = motor.nozzle.ablation
    rt0 = motor.nozzle.throat_radius
    web_max = motor.grain.web_thickness
    k_noise = 1.0 + start.flow_scale_sigma * rng.standard_normal(N)
    base = start.baseline

    k_flat = np.full(N, start.flow_scale)
    grain_web, grain_area = np.asarray(motor.grain.web, dtype=float), np.asarray(motor.grain.area, dtype=float)
    const = _Constants(motor)

    def k_nom(R):  # the nominal s_et/s_t: the learned baseline along the web, else the scalar calibration
        if base is None:
            return k_flat
        return np.interp(R, base.web, base.correction)

    cap_poly = max_area if max_area is not None else (max((s.max_area for s in motor.fault_sites), default=np.inf))
    states, i0 = [], 0
    for g, n in zip(groups, sizes):
        states.append(_GroupState(g, slice(i0, i0 + n), start, data_t, data_p, cap_poly))
        i0 += n
    stepping = _merged(states)
    mix = np.concatenate([np.full(n, g.in_mixture) for g, n in zip(groups, sizes)])
    caps = np.concatenate([np.full(n, st.cap) for st, n in zip(states, sizes)])
    R = np.full(N, start.web)
    rt = np.full(N, start.throat_radius)
    burn_t = np.full(N, np.inf)
    T = tgrid.size
    SH = np.empty((T, N))
    P = np.empty((T, N))
    ST = np.empty((T, N))
    p = np.full(N, start.pressure)
    p_qs = p
    p_qs_prev = p
    last = T
    sh = np.empty(N)
    sh_prev = np.zeros(N)
    for j, t in enumerate(tgrid):
        burning = R < web_max
        # S_b = f(R) of Grain.burn_area (R clipped to the web, so never past the table)
        sb = np.where(burning, np.interp(np.minimum(R, web_max), grain_web, grain_area), 0.0)
        for st in stepping:
            sh[st.sl] = st.area(t)
        # the calibration's uncertainty splits the measured s_et differently between the nominal
        # throat and the hole: a sample whose nominal throat is larger by dk k s_t has a hole
        # smaller by as much (the data fix their sum), so s_et, and the pressure, do not move
        kn = k_nom(R)
        if j > 0:  # a case hole never closes (nor does a burned-out sample's change)
            sh = np.where(burning, np.maximum(sh, sh_prev), sh_prev)
        sh_prev = sh.copy()
        st_nom = np.pi * rt * rt  # the physical throat [m2]
        s_et = kn * st_nom + sh
        shift = (k_noise - 1.0) * kn * st_nom
        sh_shown = np.where(sh > 0, np.minimum(np.maximum(sh - shift, 0.0), caps), 0.0)
        # Newton from the previous step's pressure: 3 iterations hold it to ~1e-9 (it moves < 1 %/step)
        p_qs = _qs_pressure(motor, sb, s_et, p_qs if j > 0 else p, start.burn_rate_scale, n_iter=3 if j > 1 else 8,
                            const=const)
        p = p_qs
        if j > 0 and h > 0:
            p = p_qs - _lag(motor, sb, s_et, p_qs, R, start.burn_rate_scale, const) * (p_qs - p_qs_prev) / h
            # a burned-out sample (or one burning out in this step) is at the ambient pressure
            p = np.where(burning, np.maximum(p, motor.ambient_pressure), motor.ambient_pressure)
        p_qs_prev = p_qs
        SH[j], P[j], ST[j] = sh_shown, p, st_nom
        if j == T - 1:
            break
        if not burning[mix].any():  # every sample of the mixture burned out (the extras stop with it)
            last = j + 1
            break
        rb = np.where(burning, start.burn_rate_scale * pr.burn_rate.rate(p), 0.0)
        R_new = R + rb * h
        just = burning & (R_new >= web_max)
        if just.any():
            burn_t = np.where(just, t + h * (web_max - R) / np.maximum(R_new - R, 1e-300), burn_t)
        R = R_new
        if abl.v_ref:
            rt = rt + np.where(burning, abl.v_ref * (p / abl.p_ref) ** (1.0 - abl.beta) * (rt / rt0) ** (-abl.beta), 0.0) * h
        for st in stepping:
            st.grow(t, p[st.sl], burning[st.sl], h)
    tgrid, SH, P, ST = tgrid[:last], SH[:last], P[:last], ST[:last]

    # thrust of the mixture's samples only: the groups outside it report their hole area alone
    f_noz, f_hole, _ = thrust_components(motor, P[:, mix], ST[:, mix], SH[:, mix], None)
    sign = np.concatenate([np.full(n, st.site.axial_sign if st.site is not None else 0.0) for st, n in zip(states, sizes)])
    F = f_noz + sign[None, mix] * f_hole
    F = np.where(P[:, mix] > motor.ambient_pressure * 1.0001, F * start.thrust_scale, 0.0)
    group = np.concatenate([np.full(n, k) for k, n in enumerate(sizes)])
    extra = {g.label: dict(zip(("p05", "p50", "p95"), map(float, quantiles(SH[-1, group == k]))))
             for k, g in enumerate(groups) if not g.in_mixture and sizes[k]}
    # the mixture's samples are allocated in proportion to the weights (:mod:`.predict`), so its
    # quantiles are the plain ones over them
    mixed = [g for g in groups if g.in_mixture]
    return Forecast(
        time=tgrid, hole_area=quantiles(SH[:, mix], axis=1), pressure=quantiles(P[:, mix], axis=1),
        thrust=quantiles(F, axis=1), hole_area_at_to=SH[-1, mix].copy(), pressure_at_to=P[-1, mix].copy(),
        burnout_s=burn_t[mix], n_samples=int(mix.sum()),
        model=mixed[0].label if len(mixed) == 1 else "model average",
        stopped_at_burnout=last < T, group=group[mix], groups=tuple(g.label for g in groups),
        weights=tuple(float(g.weight) for g in groups), extra=extra,
    )
