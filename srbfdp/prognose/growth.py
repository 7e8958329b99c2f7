r"""Growth models of the case-breach hole area s_h(t) for the prognosis (docs/model.md 'Prognostics',
'Hole growth'; paper Sec. 7, Eq. 18, 22-23, 28, 35).

Two kinds of model:

- :class:`PolynomialGrowth`, the paper's Eq. 22-23: ``s_h(t) = s_t0 sum_m a_m tau^m`` with
  ``tau = (t - t0)/T_scale`` and s_h = 0 before the detected onset t0. Basis: the six terms
  ``{1, tau, ..., tau^5}`` of Eq. 23. The constant is kept (Eq. 22 drops it) because the onset
  the detector dates lags the true breach, so the hole is not zero at t0. Linear in a_m.
- :class:`PhysicalGrowth`, the physical laws of docs/model.md on a known site geometry
  (``circular`` or ``disk_edge``, Eq. 18): the case is breached at ``t_b`` with a hole of radius
  ``R0``; after the heating delay ``t_d`` its radius grows at

  .. math:: \\dot R_h = v\\, (p/p_{ref})^M\\, \\left(D_h(R_h)/D_h(r_{t0})\\right)^{-k}

  and the area is ``s_h = A_site(R_h)``, saturating at the site's limit (pi R_d^2 for
  disk_edge, pi max_radius^2 for a capped circular hole). Two laws:

  * ``erosion`` (k = 0, M inferred): the constant-speed-with-pressure-exponent law of
    ``simulate --erosion-rate V --erosion-exponent M`` (docs/cli.md, 'simulate');
  * ``heat`` (k = 0.2, M = 0.8): the shape of the heat-transfer law, Eq. 29-35, with the
    design's propellant and case metal: Q_c ~ G^0.8 D_h^-0.2 with the throat mass flux G ~ p
    (so the speed follows p^0.8 and falls as the hole grows) plus the radiative flux Q_R,
    which does not depend on the hole size. With beta = Q_R/Q_c at p_ref and D_h(r_t0)
    (wall at the melting point, T_aw = T0), the speed is

    .. math:: \dot R_h = v\, (p/p_{ref})^{0.8}\, \frac{(D_h/D_h(r_{t0}))^{-0.2} + \beta}{1 + \beta}

    (Q_R ~ 1 - exp(-lambda p) is taken to scale with p^0.8 too, within ~p^0.2, a few per
    cent of a few per cent). The scale v (the absolute level of the heat law, on which the
    paper's own numbers disagree by a factor 2) is inferred from the data; beta = 0 without
    case metal or flame temperature in the design. The metal's burning velocity v_fb is not
    modelled.

  p_ref is the burn-rate reference pressure, D_h the hydraulic diameter of the site's hole
  (:func:`srbfdp.physics.hole.hydraulic_diameter`), r_t0 the nominal throat radius (the
  reference size of v).

The radius history has a closed form on a pressure trace: with
``Phi(R) = int_0^R (D_h(R')/D_h(r_t0))^k dR'`` (tabulated; Phi(R) = R for k = 0),

.. math:: \\Phi(R_h(t)) = \\Phi(R_0) + v \\int_{t_b + t_d}^{t} (p/p_{ref})^M dt'

so a likelihood evaluation costs one cumulative sum and two interpolations, vectorised over
any number of parameter sets.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..motor import FaultSite, Motor
from ..physics import heat, hole as hole_geom
from ..physics.gas import rgt0_of

__all__ = [
    "POLYNOMIAL_ORDERS",
    "PolynomialGrowth",
    "PhysicalGrowth",
    "LAWS",
    "site_radius_limit",
    "physical_models_for",
]

#: Basis of the polynomial model, Eq. 23: {1, tau, ..., tau^5}.
POLYNOMIAL_ORDERS = (0, 1, 2, 3, 4, 5)

#: Growth laws of the physical models: name -> (k, M or None when M is inferred).
LAWS = {"erosion": (0.0, None), "heat": (0.2, 0.8)}


def site_radius_limit(site: FaultSite, motor: Motor) -> float:
    """Largest hole radius the site allows [m]: 2 R_d (disk_edge, Eq. 18) or max_radius.

    An uncapped circular site is limited at a hole three times the nozzle throat area (a
    bound for the forward pass only, stated in the report; such a hole ends the firing).
    """
    if site.geometry == "disk_edge":
        return 2.0 * float(site.disk_radius)
    if site.max_radius:
        return float(site.max_radius)
    return float(np.sqrt(3.0) * motor.nozzle.throat_radius)


@dataclass(frozen=True)
class PolynomialGrowth:
    """Eq. 22-23: ``s_h = s_t0 sum_m a_m tau^m`` for t >= t0, 0 before; tau = (t - t0)/t_scale.

    Attributes
    ----------
    t0 : float
        Onset (the detector's) where the polynomial starts. [s]
    t_scale : float
        Time unit of tau (the data span after t0, for conditioning). [s]
    throat_area0 : float
        s_t0, the unit of the coefficients. [m2]
    max_area : float
        Cap of the forward pass (largest geometric limit of the candidate sites). [m2]
    orders : tuple of int
        Powers m of the basis.
    """

    t0: float
    t_scale: float
    throat_area0: float
    max_area: float
    orders: tuple[int, ...] = POLYNOMIAL_ORDERS
    name: str = "polynomial"

    def basis(self, t) -> np.ndarray:
        """tau^m for t >= t0, 0 before: shape t.shape + (M,). [-]"""
        t = np.asarray(t, dtype=float)
        tau = (t - self.t0) / self.t_scale
        m = np.asarray(self.orders)
        out = np.where((t >= self.t0)[..., None], np.power.outer(np.maximum(tau, 0.0), m), 0.0)
        return out

    def hole_area(self, t, coef) -> np.ndarray:
        """s_h(t) [m2] for coefficients ``coef`` (M,) or (N, M); t of shape (K,) -> (K,) or (N, K).

        The forward pass clips it to [0, max_area].
        """
        c = np.asarray(coef, dtype=float)
        b = self.basis(t)
        return self.throat_area0 * (c @ b.T if c.ndim > 1 else b @ c)

    def describe(self) -> str:
        return ("Eq. 22-23: s_h = s_t0 sum_m a_m tau^m, m = " + ", ".join(map(str, self.orders))
                + f", tau = (t - {self.t0:.3f} s)/{self.t_scale:.3f} s, s_h = 0 before")


@dataclass(frozen=True)
class PhysicalGrowth:
    """A physical growth law on a fault site (module docstring).

    Parameters (the vector ``theta``, in this order): ``t_b`` breach time [s], ``ln_td`` log
    heating delay [ln s], ``ln_R0`` log initial radius [ln m], ``ln_v`` log erosion speed at
    p_ref and D_h(r_t0) [ln (m/s)], and for the ``erosion`` law ``M``, the pressure exponent [-].

    Attributes
    ----------
    site : FaultSite
        Geometry of the hole.
    law : str
        ``erosion`` or ``heat`` (:data:`LAWS`).
    p_ref : float
        Reference pressure of the speed. [Pa]
    r_ref : float
        Reference radius of the size factor (the nominal throat radius). [m]
    r_max : float
        Radius at which the area saturates (:func:`site_radius_limit`). [m]
    """

    site: FaultSite
    law: str
    p_ref: float
    r_ref: float
    r_max: float
    beta: float = 0.0  # radiative share Q_R/Q_c at p_ref, D_h(r_ref) (heat law) [-]

    @property
    def name(self) -> str:
        return self.site.geometry

    @property
    def k(self) -> float:
        return LAWS[self.law][0]

    @property
    def fixed_M(self) -> float | None:
        return LAWS[self.law][1]

    @property
    def param_names(self) -> tuple[str, ...]:
        base = ("t_b", "ln_td", "ln_R0", "ln_v")
        return base + (("M",) if self.fixed_M is None else ())

    @property
    def label(self) -> str:
        return f"{self.site.geometry}/{self.site.name}/{self.law}"

    @cached_property
    def _phi_table(self):
        """Phi(R) = int_0^R dR'/g(R') on a grid to r_max (trapezoid)."""
        r = np.linspace(0.0, self.r_max, 4001)
        if self.k == 0.0:
            return r, r.copy()
        inv = 1.0 / self._size_factor_exact(np.maximum(r, 1e-9))
        phi = np.concatenate(([0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(r))))
        return r, phi

    @cached_property
    def _area_table(self):
        """(R grid, s_h/R^2) of a disk_edge site on [0, r_max] (smooth, ~pi/2 at R -> 0), so that
        :meth:`area` costs one interpolation instead of Eq. 18's trigonometry."""
        r = np.linspace(0.0, self.r_max, 2001)
        rr = np.maximum(r, 1e-12)
        return r, hole_geom.hole_area(self.site, rr) / (rr * rr)

    def area(self, radius) -> np.ndarray:
        """s_h = A_site(R_h) [m2]: Eq. 18 for disk_edge (tabulated as s_h/R^2, relative error
        ~1e-7), pi R_h^2 capped at the site's radius for circular."""
        r = np.clip(np.asarray(radius, dtype=float), 0.0, self.r_max)
        if self.site.geometry == "disk_edge":
            grid, ratio = self._area_table
            return np.interp(r, grid, ratio) * r * r
        return hole_geom.hole_area(self.site, r)

    @cached_property
    def _g_table(self):
        """(R grid, g(R)) on [0, r_max] for the forward pass (g is smooth away from R = 0)."""
        r = np.linspace(0.0, self.r_max, 4001)
        return r, self._size_factor_exact(np.maximum(r, 1e-9))

    def size_factor(self, radius, exact: bool = False) -> np.ndarray:
        """g(R) = ((D_h(R)/D_h(r_ref))^(-k) + beta)/(1 + beta): how the speed falls as the hole
        grows (1 for the erosion law), tabulated on 4001 radii unless ``exact``. [-]"""
        if self.k == 0.0:
            return np.ones(np.shape(radius))
        if exact:
            return self._size_factor_exact(radius)
        r, g = self._g_table
        rr = np.asarray(radius, dtype=float)
        out = np.interp(rr, r, g)
        # below the first grid radius g ~ R^-k: use the exact form there (evaluated only there)
        low = rr < r[1]
        if np.ndim(out) == 0:
            return self._size_factor_exact(max(float(rr), 1e-9)) if low else out
        if low.any():
            out[low] = self._size_factor_exact(np.maximum(rr[low], 1e-9))
        return out

    def _size_factor_exact(self, radius) -> np.ndarray:
        r = np.clip(np.asarray(radius, dtype=float), 1e-9, self.r_max)
        if self.site.geometry == "circular":
            ratio = r / self.r_ref
        else:
            dref = float(hole_geom.hydraulic_diameter(self.site, self.r_ref))
            ratio = hole_geom.hydraulic_diameter(self.site, r) / dref
        return (ratio ** (-self.k) + self.beta) / (1.0 + self.beta)

    def phi(self, radius) -> np.ndarray:
        if self.k == 0.0:  # Phi(R) = R
            r = np.asarray(radius, dtype=float)
            return np.where(r > self.r_max, np.inf, r)
        r, ph = self._phi_table
        return np.interp(radius, r, ph, right=np.inf)

    def phi_inverse(self, value) -> np.ndarray:
        if self.k == 0.0:
            return np.clip(value, 0.0, self.r_max)
        r, ph = self._phi_table
        return np.interp(value, ph, r, right=self.r_max)

    def unpack(self, theta):
        """theta (..., P) -> t_b, t_d, R0, v, M arrays of shape (...)."""
        th = np.asarray(theta, dtype=float)
        t_b = th[..., 0]
        t_d = np.exp(th[..., 1])
        r0 = np.minimum(np.exp(th[..., 2]), self.r_max)
        v = np.exp(th[..., 3])
        M = th[..., 4] if self.fixed_M is None else np.full(t_b.shape, self.fixed_M)
        return t_b, t_d, r0, v, M

    def radius(self, t, p, theta, *, last_only: bool = False) -> np.ndarray:
        """Hole radius R_h(t) [m] on a pressure trace, for one or many parameter sets
        (``last_only``: at the last time only, shape (N,) or scalar; the same arithmetic).

        Parameters
        ----------
        t : array_like (K,)
            Times, increasing. [s]
        p : array_like (K,)
            Chamber pressure at those times. [Pa]
        theta : array_like (P,) or (N, P)
            Parameter sets (class docstring).

        Returns
        -------
        ndarray (K,) or (N, K)
            R_h; 0 before t_b, R0 during the delay. [m]
        """
        t = np.asarray(t, dtype=float)
        p = np.maximum(np.asarray(p, dtype=float), 0.0)
        t_b, t_d, r0, v, M = self.unpack(theta)
        t_b, t_d, r0, v, M = (np.atleast_1d(x)[:, None] for x in (t_b, t_d, r0, v, M))
        t_e = t_b + t_d
        if self.fixed_M is not None:  # the same (p/p_ref)^M for every row: one cumulative integral
            w1 = (p / self.p_ref) ** self.fixed_M
            C1 = np.concatenate(([0.0], np.cumsum(0.5 * (w1[1:] + w1[:-1]) * np.diff(t))))
            C = np.broadcast_to(C1, (t_b.shape[0], t.size))
        else:
            lp = np.log(np.maximum(p, 1e-300) / self.p_ref)
            w = np.exp(M * lp[None, :])                              # (N, K), (p/p_ref)^M
            C = np.concatenate((np.zeros((w.shape[0], 1)), np.cumsum(0.5 * (w[:, 1:] + w[:, :-1]) * np.diff(t), axis=1)),
                               axis=1)
        # C at t_e, by linear interpolation in each row
        i = np.clip(np.searchsorted(t, t_e[:, 0]) - 1, 0, t.size - 2)
        rows = np.arange(C.shape[0])
        frac = np.clip((t_e[:, 0] - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
        C_e = (C[rows, i] * (1.0 - frac) + C[rows, i + 1] * frac)[:, None]
        if last_only:  # the forward pass's start needs R_h at the cut-off only
            t, C = t[-1:], C[:, -1:]
        J = np.where(t[None, :] > t_e, C - C_e, 0.0)
        R = self.phi_inverse(self.phi(r0) + v * J)
        R = np.where(t[None, :] >= t_b, R, 0.0)
        if last_only:
            R = R[:, 0]
        return R[0] if np.ndim(theta) == 1 else R

    def hole_area(self, t, p, theta) -> np.ndarray:
        """s_h(t) = A_site(R_h(t)) [m2] (Eq. 18 for disk_edge), same shapes as :meth:`radius`."""
        return self.area(self.radius(t, p, theta))

    def speed(self, p, radius, v, M) -> np.ndarray:
        """dR_h/dt [m/s] once the hole erodes; 0 at the site's limit (forward pass)."""
        p = np.maximum(np.asarray(p, dtype=float), 0.0)
        s = v * (p / self.p_ref) ** M * self.size_factor(radius)
        return np.where(np.asarray(radius) >= self.r_max, 0.0, s)

    def describe(self) -> str:
        k, M = LAWS[self.law]
        mtxt = "M inferred" if M is None else f"M = {M}"
        size = "" if k == 0 else f" ((D_h/D_h(r_t0))^-{k:g} + {self.beta:.3f})/(1 + {self.beta:.3f})"
        return (f"{self.site.geometry} hole at site {self.site.name}: dR_h/dt = v (p/p_ref)^M{size} "
                f"after t_b + t_d ({self.law} law, {mtxt}); saturates at R_h = {self.r_max * 1e3:.1f} mm")


def physical_models_for(motor: Motor, geometry: str | None = None, sites=None) -> list[PhysicalGrowth]:
    """The physical models the design allows: every fault site (of ``geometry`` if given,
    among ``sites`` names if given) with each growth law of :data:`LAWS`."""
    p_ref = motor.propellant.burn_rate.tabs[0].p_ref
    out = []
    for s in motor.fault_sites:
        if geometry is not None and s.geometry != geometry:
            continue
        if sites is not None and s.name not in sites:
            continue
        for law in LAWS:
            beta = radiative_share(motor, s, p_ref) if law == "heat" else 0.0
            out.append(PhysicalGrowth(site=s, law=law, p_ref=p_ref, r_ref=motor.nozzle.throat_radius,
                                      r_max=site_radius_limit(s, motor), beta=beta))
    return out


def radiative_share(motor: Motor, site: FaultSite, pressure: float) -> float:
    """beta = Q_R / Q_c on a wall at the melting point, at ``pressure`` and D_h(r_t0) (Eq. 29-32). [-]

    0 when the design has no case metal or no flame temperature.
    """
    pr = motor.propellant
    metal = motor.case.metal
    if metal is None or not pr.flame_temperature:
        return 0.0
    r = motor.nozzle.throat_radius
    dh = 2.0 * r if site.geometry == "circular" else float(hole_geom.hydraulic_diameter(site, r))
    qc = float(heat.convective_flux(pressure, metal.melting_point, dh, pr.gamma, rgt0_of(pr), pr.flame_temperature))
    qr = float(heat.radiative_flux(pressure, pr.flame_temperature, metal.melting_point, pr.aluminum_fraction))
    return max(qr / qc, 0.0) if qc > 0 else 0.0
