"""The validation chamber: its own fixed-step RK4 integrator of the conservative balances.

State y = (m, E, R, r_t, r_h, m_out): gas mass [kg], gas internal energy E = p V/(gamma-1) [J],
web burned [m], throat radius [m], hole radius [m], mass expelled [kg]. With V = V_true(R):

    dm/dt     = rho_p S_b r_b - mdot_n - mdot_h                         [kg/s]  (docs/model.md Eq. 9, mass, as d(rho V)/dt)
    dE/dt     = c_p T0 rho_p S_b r_b - c_p T (mdot_n + mdot_h) - p S_b r_b   [W]  (docs/model.md, *The corrected energy equation*)
    dR/dt     = r_b                                                    [m/s]
    dr_t/dt, dr_h/dt                                                   from :mod:`.growth`
    dm_out/dt = mdot_n + mdot_h                                        [kg/s]

with p = (gamma-1) E/V and R_g T = p V/m. What differs from the LDPM on purpose:

* **Axial pressure drop** (unnumbered; the momentum balance of a port with mass addition): the
  state's p is the port-mean stagnation pressure; the aft end, which feeds the nozzle, sits at
  ``p_aft = p (1 - delta/2)`` and the head end, where the transducer is, at
  ``p_head = p (1 + delta/2)``, ``delta = k_ax gamma M_p^2 / 2`` [-] with M_p the port-exit Mach
  number from the low-Mach area rule ``M_p = (2/(gamma+1))^((gamma+1)/(2(gamma-1))) A_t/A_port``.
  (Head-end stagnation over aft static pressure is 1 + gamma M_p^2 in a port with mass addition;
  the aft stagnation pressure is the static times 1 + gamma M_p^2/2, so the stagnation drop is
  about gamma M_p^2/2 at low M_p; k_ax ~ 1 carries the model error of that estimate.)
  ``A_port(R) = A_port0 V(R)/V0`` (a port of constant length), ``A_port0 = A_t0 / J0``.
* **Erosive burning**, Lenoir-Robillard form:
  ``r_b = f_T a(p) + alpha G^0.8 D^-0.2 exp(-beta_LR rho_p f_T a(p) / G)`` [m/s] with
  G = (mdot_n + mdot_h)/(2 A_port) the port-mean mass flux [kg/(m2 s)], D = sqrt(4 A_port/pi)
  [m], beta_LR = 53; alpha is set so that erosion adds the fraction e0 at the design's initial
  quasi-steady point (the exponent uses the base rate, not the total, to stay explicit).
* **Temperature sensitivity**: ``f_T = exp(sigma_p (T_grain - T_ref))`` [-].
* **Flow** through each throat A at stagnation p and T:
  ``mdot = A p psi(p_a/p) / sqrt(R_g T)`` [kg/s], psi = Gamma when choked, else the subsonic
  orifice function sqrt(2 gamma/(gamma-1) (x^(2/gamma) - x^((gamma+1)/gamma))).
* **Thrust** (:func:`load_cell`): C_F,eff p_aft A_t plus the hole jet, C_F,eff = eta C_F or, for a
  ``.ric`` design, openMotor's losses restated here (:class:`NozzleLosses`, docs/model.md Eq. 37).
* **Integrator**: classic RK4 with a fixed step dt = tau0/10 (tau0 the emptying time of the
  design at ignition, docs/model.md *Time scales*), clipped to [2e-5, 1e-3] s; the onset of the
  hole is an event between steps (r_h jumps from 0 to r_h0 on the step where R crosses R_on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .grain import TrueGrain
from .growth import HoleLaw, ThroatLaw

BETA_LR = 53.0  # Lenoir-Robillard exponent constant [-]


def vdk(gamma: float) -> float:
    """Gamma(gamma) = sqrt(gamma) (2/(gamma+1))^((gamma+1)/(2(gamma-1))) [-]."""
    return math.sqrt(gamma) * (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))


def flow_function(gamma: float, x: float) -> float:
    """psi(x), x = p_a/p: Gamma when choked, else the subsonic orifice function [-]."""
    xc = (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    if x <= xc:
        return vdk(gamma)
    if x >= 1.0:
        return 0.0
    return math.sqrt(2.0 * gamma / (gamma - 1.0) * (x ** (2.0 / gamma) - x ** ((gamma + 1.0) / gamma)))


@dataclass(frozen=True)
class Chamber:
    """Everything the right-hand side needs (SI)."""

    grain: TrueGrain
    rho_p: float  # [kg/m3]
    cstar: float  # true c* [m/s]
    gamma: float  # [-]
    burn_rate: object  # the design's BurnRateLaw (rate(p) [m/s])
    f_T: float  # temperature factor [-]
    alpha: float  # erosive coefficient [SI]
    k_ax: float  # axial drop factor [-]
    A_port0: float  # [m2]
    p_a: float  # [Pa]
    throat: ThroatLaw
    hole: HoleLaw
    R_onset: float = math.inf  # web at the onset [m]

    def __post_init__(self):
        g = self.gamma
        object.__setattr__(self, "_Gamma", vdk(g))
        object.__setattr__(self, "_xc", (2.0 / (g + 1.0)) ** (g / (g - 1.0)))
        object.__setattr__(self, "_mach_k", (2.0 / (g + 1.0)) ** ((g + 1.0) / (2.0 * (g - 1.0))))

    @property
    def rgt0(self) -> float:
        """R_g T0 = (c* Gamma)^2 [J/kg]."""
        return (self.cstar * self._Gamma) ** 2

    def psi(self, x: float) -> float:
        """:func:`flow_function` with the constants of this gas."""
        return self._Gamma if x <= self._xc else flow_function(self.gamma, x)

    def port_area(self, R: float) -> float:
        return self.A_port0 * self.grain.free_volume(R) / self.grain.volume[0]

    def delta(self, A_port: float, A_t: float) -> float:
        """Head-to-aft relative pressure drop delta [-] for a port of area A_port [m2]."""
        g = self.gamma
        M = self._mach_k * A_t / A_port
        return 0.5 * self.k_ax * g * min(M, 0.6) ** 2

    def base_rate(self, p: float) -> float:
        if self.burn_rate.is_single:  # scalar fast path of the design's law r_b = a_ref (p/p_ref)^n
            tab = self.burn_rate.tabs[0]
            return self.f_T * tab.a_ref * (max(p, 0.0) / tab.p_ref) ** tab.n
        return self.f_T * float(self.burn_rate.rate(p))

    def erosive(self, r0: float, G: float, A_port: float) -> float:
        if self.alpha <= 0 or G <= 0:
            return 0.0
        D = math.sqrt(4.0 * A_port / math.pi)
        return self.alpha * G**0.8 * D**-0.2 * math.exp(-BETA_LR * self.rho_p * r0 / G)

    def rhs(self, t: float, y: np.ndarray, t_onset: float) -> tuple[np.ndarray, dict]:
        m, E, R, rt, rh, _ = y
        g = self.gamma
        V = self.grain.free_volume(R)
        p = max((g - 1.0) * E / V, 1.0)
        rgt = max(p * V / max(m, 1e-12), 1.0)
        A_t = math.pi * rt * rt
        A_h = self.hole.area(rh) if t >= t_onset else 0.0
        Ap = self.A_port0 * V / self.grain.volume[0]
        d = self.delta(Ap, A_t)
        p_aft = p * (1.0 - 0.5 * d)
        sq = math.sqrt(rgt)
        mdot_n = A_t * p_aft * self.psi(self.p_a / p_aft) / sq
        mdot_h = A_h * p * self.psi(self.p_a / p) / sq
        mdot = mdot_n + mdot_h
        Sb = self.grain.burn_area(R)
        r0 = self.base_rate(p)
        rb = r0 + self.erosive(r0, mdot / (2.0 * Ap), Ap) if Sb > 0 else 0.0
        gen = self.rho_p * Sb * rb
        cp = g / (g - 1.0)  # times R_g: c_p T = cp * R_g T
        rgt0 = (self.cstar * self._Gamma) ** 2
        dm = gen - mdot
        dE = cp * rgt0 * gen - cp * rgt * mdot - p * Sb * rb
        drt = self.throat.rate(t, p_aft, rt)
        drh = self.hole.rate(t - t_onset, p, rh) if t >= t_onset else 0.0
        aux = {"p": p, "p_aft": p_aft, "p_head": p * (1.0 + 0.5 * d), "A_t": A_t, "A_h": A_h, "mdot_n": mdot_n, "mdot_h": mdot_h, "rb": rb, "Sb": Sb}
        return np.array([dm, dE, rb, drt, drh, mdot]), aux


def time_step(ch: Chamber) -> float:
    """dt = tau0/10 [s], tau0 = V0/(Gamma A_t0 sqrt(R_g T0)), clipped to [2e-5, 1e-3] s."""
    tau0 = ch.grain.volume[0] / (vdk(ch.gamma) * math.pi * ch.throat.r0**2 * math.sqrt(ch.rgt0))
    return float(min(max(tau0 / 10.0, 2e-5), 1e-3))


def integrate(ch: Chamber, t_end_max: float = 120.0, dt: float | None = None) -> dict[str, np.ndarray]:
    """Integrate from ignition (gas at p_a and T0 in V0) through burnout to the end of tail-off.

    Stops after burnout once p_aft < 1.02 p_a (or at ``t_end_max``). Returns arrays on the
    integrator grid: t, the state columns and the auxiliaries (p, p_aft, p_head, A_t, A_h, ...),
    plus ``t_onset`` [s] (nan without a hole) as a 0-d array.
    """
    dt = time_step(ch) if dt is None else dt
    g = ch.gamma
    V0 = ch.grain.volume[0]
    y = np.array([ch.p_a * V0 / ch.rgt0, ch.p_a * V0 / (g - 1.0), 0.0, ch.throat.r0, 0.0, 0.0])
    nmax = int(t_end_max / dt) + 2
    ys = np.empty((nmax, 6))
    auxs: list[dict] = []
    t_on = math.inf
    w = ch.grain.web_thickness
    t = 0.0
    k = 0
    while k < nmax:
        if t_on == math.inf and y[2] >= ch.R_onset:
            t_on = t
            y[4] = ch.hole.r0
        f1, aux = ch.rhs(t, y, t_on)
        ys[k] = y
        auxs.append(aux)
        if y[2] >= w and aux["p_aft"] < 1.02 * ch.p_a and t > 0.05:
            break
        f2, _ = ch.rhs(t + dt / 2, y + dt / 2 * f1, t_on)
        f3, _ = ch.rhs(t + dt / 2, y + dt / 2 * f2, t_on)
        f4, _ = ch.rhs(t + dt, y + dt * f3, t_on)
        y = y + dt / 6.0 * (f1 + 2 * f2 + 2 * f3 + f4)
        t += dt
        k += 1
    n = len(auxs)
    out = {"t": np.arange(n) * dt}
    for i, name in enumerate(("m", "E", "R", "r_t", "r_h", "m_out")):
        out[name] = ys[:n, i].copy()
    for key in auxs[0]:
        out[key] = np.array([a[key] for a in auxs])
    out["t_onset"] = np.array(t_on if math.isfinite(t_on) else math.nan)
    out["dt"] = np.array(dt)
    return out


def erosive_alpha(ch_kw: dict, e0: float) -> float:
    """alpha [SI] so that erosion adds the fraction e0 of the base rate at the design's initial
    quasi-steady point p0 = (a rho_p c* S_b0 / A_t0)^(1/(1-n)) (docs/model.md, *Quasi-steady limit*)."""
    if e0 <= 0:
        return 0.0
    grain, law = ch_kw["grain"], ch_kw["burn_rate"]
    rho_p, cstar, At = ch_kw["rho_p"], ch_kw["cstar"], math.pi * ch_kw["throat"].r0 ** 2
    Sb0 = grain.area[0]
    p = 5e6
    for _ in range(60):  # fixed point on p = rho_p S_b r_b(p) c*/A_t, contraction rate n < 1
        p = rho_p * Sb0 * ch_kw["f_T"] * float(law.rate(p)) * cstar / At
    r0 = ch_kw["f_T"] * float(law.rate(p))
    Ap = ch_kw["A_port0"]
    G = rho_p * Sb0 * r0 / (2.0 * Ap)
    D = math.sqrt(4.0 * Ap / math.pi)
    return e0 * r0 / (G**0.8 * D**-0.2 * math.exp(-BETA_LR * rho_p * r0 / G))


def exit_pressure_ratio(gamma: float, eps: np.ndarray) -> np.ndarray:
    """p_e/p from the supersonic root of A/A* = eps (Newton on M, vectorised) [-]."""
    eps = np.maximum(np.asarray(eps, float), 1.0)
    g = gamma
    e = (g + 1.0) / (2.0 * (g - 1.0))
    M = 1.0 + 2.0 * np.sqrt(np.maximum(eps - 1.0, 0.0)) + 1e-6
    for _ in range(50):
        u = (2.0 / (g + 1.0)) * (1.0 + 0.5 * (g - 1.0) * M**2)
        f = u**e / M - eps
        dfdM = u**e * (-1.0 / M**2) + (1.0 / M) * e * u ** (e - 1.0) * (2.0 / (g + 1.0)) * (g - 1.0) * M
        M = np.maximum(M - f / dfdM, 1.0 + 1e-9)
    return (1.0 + 0.5 * (g - 1.0) * M**2) ** (-g / (g - 1.0))


def thrust_coefficient(gamma: float, eps, p, p_a: float) -> np.ndarray:
    """C_F = Gamma sqrt(2 gamma/(gamma-1) (1 - (p_e/p)^((gamma-1)/gamma))) + eps (p_e - p_a)/p,
    clipped at 0 (docs/model.md, *Thrust*) [-]."""
    p = np.maximum(np.asarray(p, float), 1.0)
    pe = exit_pressure_ratio(gamma, eps)
    cf = vdk(gamma) * np.sqrt(2.0 * gamma / (gamma - 1.0) * (1.0 - pe ** ((gamma - 1.0) / gamma))) + np.asarray(eps) * (pe - p_a / p)
    return np.maximum(cf, 0.0)


#: openMotor's skin-friction factor lambda_s [-] (its constant; docs/model.md Eq. 37).
SKIN_FACTOR = 0.99


@dataclass(frozen=True)
class NozzleLosses:
    """openMotor's nozzle losses (docs/model.md Eq. 37), restated here so that the validation
    chamber stays independent of the package's physics (a test of it, not a copy of it):

        C_F,adj = lambda_d lambda_t eta (lambda_s C_F + 1 - lambda_s)                  [-]
        lambda_d = (1 + cos a)/2, a the divergent half-angle                          [-]
        lambda_t = 0.99 - 0.0333 L_t/D_t for L_t/D_t <= 0.45, else 0.95                [-]
        lambda_s = 0.99                                                               [-]

    with D_t = 2 sqrt(A_t/pi) the current throat diameter [m]."""

    half_angle_deg: float  # a [deg]
    throat_length: float  # L_t [m]

    def thrust_coefficient(self, cf_ideal, eta: float, A_t) -> np.ndarray:
        """C_F,adj [-] from the ideal C_F [-], the efficiency eta [-] and the throat area A_t [m2]."""
        lam_d = 0.5 * (1.0 + math.cos(math.radians(self.half_angle_deg)))
        aspect = self.throat_length / (2.0 * np.sqrt(np.maximum(np.asarray(A_t, float), 1e-300) / math.pi))
        lam_t = np.where(aspect > 0.45, 0.95, 0.99 - 0.0333 * aspect)
        return lam_d * lam_t * eta * (SKIN_FACTOR * np.asarray(cf_ideal, float) + (1.0 - SKIN_FACTOR))


def nozzle_losses(nozzle) -> NozzleLosses | None:
    """The losses of a design's nozzle from its own fields: openMotor's for ``loss_model``
    "openmotor" (a ``.ric`` design), None for C_F,eff = eta C_F (the YAML default)."""
    if getattr(nozzle, "loss_model", "efficiency") != "openmotor":
        return None
    return NozzleLosses(half_angle_deg=float(nozzle.divergence_half_angle), throat_length=float(nozzle.throat_length))


def load_cell(gamma: float, eta: float, A_e: float, p_aft, p, A_t, A_h, sign: float, p_a: float,
              losses: NozzleLosses | None = None) -> np.ndarray:
    """F = C_F,eff(A_e/A_t) p_aft A_t + sign C_F(1) p A_h [N] (docs/model.md, *Thrust*), with
    C_F,eff = eta C_F, or openMotor's C_F,adj (:class:`NozzleLosses`, Eq. 37) when ``losses``."""
    A_t = np.asarray(A_t, float)
    cf = thrust_coefficient(gamma, A_e / A_t, p_aft, p_a)
    cf_eff = eta * cf if losses is None else losses.thrust_coefficient(cf, eta, A_t)
    F = cf_eff * p_aft * A_t
    if sign != 0.0:
        F = F + sign * thrust_coefficient(gamma, np.ones_like(A_t), p, p_a) * p * np.asarray(A_h, float)
    return np.where(np.asarray(p_aft) > p_a * 1.0001, F, 0.0)
