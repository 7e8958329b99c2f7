"""The low-dimensional performance model (LDPM) as a forward simulator (docs/model.md Eq. 9, 11).

State ``y = [rho, p, R, V, r_t, R_h, theta, m_out]``:

- ``rho`` gas density [kg/m3], ``p`` chamber pressure [Pa] (Eq. 9, mass and energy);
- ``R`` web burned [m], ``V`` free volume [m3] (dR/dt = r_b, dV/dt = S_b r_b);
- ``r_t`` nozzle throat radius [m] (Eq. 9, throat ablation);
- ``R_h`` case-breach hole radius [m] and ``theta`` the wall-heating variable
  ``(T_s - T_m0) sqrt(t - t0)`` [K s^0.5] of Eq. 28 (docs/model.md 'Hole growth');
- ``m_out`` gas expelled so far [kg] (bookkeeping for the mass balance).

The model is stiff against a 10 s burn (the chamber relaxes in milliseconds), so the
deterministic path uses an implicit/adaptive solver (LSODA) in segments split at the events
that change the right-hand side: breach onset, end of the heating delay (melting) and burnout.
With process noise (Eq. 1, 9, 12: white noise on the p and rho equations) the model is an SDE,
integrated with the stochastic Heun (midpoint) scheme at a step well below the chamber time.

Two additions to the paper, both stated here: the nozzle and hole flows use the isentropic
orifice law when the chamber falls below the critical pressure ratio (the chamber then blows
down to ambient instead of below it), and the energy equation is docs/model.md's corrected form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, OptionError
from ..motor import FaultSite, Motor
from ..physics import gas, hole as hole_geom
from ..physics.gas import Gamma_of, rgt0_of

_STATE = ("rho", "p", "R", "V", "r_t", "R_h", "theta", "m_out")
IRHO, IP, IR, IV, IRT, IRH, ITH, IMO = range(8)


@dataclass(frozen=True)
class FaultSpec:
    """A case breach to simulate (docs/cli.md, 'simulate').

    After ``onset`` the hole has ``initial_radius``; after the further ``delay`` its radius grows at
    ``erosion_rate * (p/p_ref)^erosion_exponent`` (p_ref: the burn-rate reference pressure).
    ``delay=None`` takes the heating delay from the wall-heating law (Eq. 28) and
    ``erosion_rate=None`` the erosion speed from the heat-transfer law (Eq. 35) of the case metal.
    """

    site: FaultSite
    onset: float  # [s]
    initial_radius: float = 1.0e-3  # [m]
    delay: float | None = None  # [s]
    erosion_rate: float | None = None  # [m/s]
    erosion_exponent: float = 0.0  # [-]
    recovery: str = "stagnation"  # adiabatic-wall temperature choice for the heat law


@dataclass(frozen=True)
class SimulationResult:
    """Sampled output of :func:`simulate`. Arrays share ``time``; SI units."""

    time: np.ndarray
    pressure: np.ndarray
    density: np.ndarray
    web: np.ndarray
    free_volume: np.ndarray
    burn_area: np.ndarray
    throat_radius: np.ndarray
    throat_area: np.ndarray
    hole_radius: np.ndarray
    hole_area: np.ndarray
    thrust_nozzle: np.ndarray
    thrust_hole: np.ndarray
    thrust: np.ndarray  # load cell: nozzle + axial part of the hole jet
    mass_expelled: np.ndarray
    burnout_s: float | None
    melt_s: float | None
    fault: FaultSpec | None
    solver: str
    n_rhs: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)

    def mass_balance(self, motor: Motor) -> dict[str, float]:
        """Propellant burned vs gas expelled + gas stored at the last sample [kg]."""
        rho_p = motor.propellant.density
        burned = rho_p * (self.free_volume[-1] - self.free_volume[0])
        stored = self.density[-1] * self.free_volume[-1] - self.density[0] * self.free_volume[0]
        expelled = self.mass_expelled[-1] - self.mass_expelled[0]
        return {
            "burned_kg": float(burned),
            "expelled_kg": float(expelled),
            "stored_kg": float(stored),
            "relative_error": float((burned - expelled - stored) / burned) if burned > 0 else 0.0,
        }


def discharge_factor(pressure, ambient_pressure, gamma):
    """Mass-flow factor phi with mdot = phi * s * sqrt(p rho) [-] (Eq. 8 and the orifice law).

    Choked (p_a/p below the critical ratio): phi = Gamma (the LDPM form of Eq. 9). Below it,
    the isentropic orifice law
    phi = sqrt( 2 gamma/(gamma-1) [ (p_a/p)^(2/gamma) - (p_a/p)^((gamma+1)/gamma) ] ),
    which meets Gamma at the critical ratio; 0 when p <= p_a (no back-flow).

    Parameters
    ----------
    pressure : array_like
        Chamber pressure. [Pa]
    ambient_pressure : float
        Ambient pressure. [Pa]
    gamma : float
        Ratio of specific heats. [-]
    """
    p = np.maximum(np.asarray(pressure, dtype=float), 1e-9)
    g = gamma
    ratio = np.clip(ambient_pressure / p, 0.0, 1.0)
    crit = (2.0 / (g + 1.0)) ** (g / (g - 1.0))
    sub = np.sqrt(np.maximum(2.0 * g / (g - 1.0) * (ratio ** (2.0 / g) - ratio ** ((g + 1.0) / g)), 0.0))
    return np.where(ratio <= crit, float(gas.vandenkerckhove(g)), sub)


class _Rhs:
    """Right-hand side of the LDPM with scalar math (called ~1e4 times per solve)."""

    def __init__(self, motor: Motor, fault: FaultSpec | None):
        self.m = motor
        pr = motor.propellant
        self.gamma = pr.gamma
        self.Gamma = Gamma_of(pr)
        self.rgt0 = rgt0_of(pr)
        self.rho_p = pr.density
        self.tabs = [(t.a_ref, t.p_ref, t.n, t.p_min) for t in pr.burn_rate.tabs]
        self.web = np.asarray(motor.grain.web, dtype=float)
        self.area = np.asarray(motor.grain.area, dtype=float)
        self.web_max = float(self.web[-1])
        self.pa = motor.ambient_pressure
        self.crit = (2.0 / (self.gamma + 1.0)) ** (self.gamma / (self.gamma - 1.0))
        abl = motor.nozzle.ablation
        self.vn, self.pn_ref, self.beta = abl.v_ref, abl.p_ref, abl.beta
        self.rt0 = motor.nozzle.throat_radius
        # openMotor's throat laws (Eq. 38): erosion c_e p and slag deposition c_s / p [m/s]
        self.c_ero = motor.nozzle.erosion_coefficient
        self.c_slag = motor.nozzle.slag_coefficient
        self.fault = fault
        self.p_ref_burn = pr.burn_rate.tabs[0].p_ref
        # phase flags, switched between solver segments
        self.burning = True
        self.hole_open = False
        self.heating = False
        self.eroding = False
        self.t_onset = 0.0
        self.n_calls = 0
        if fault is not None:
            site = fault.site
            self.r_h_max = 2.0 * site.disk_radius if site.geometry == "disk_edge" else (site.max_radius or math.inf)
            metal = motor.case.metal
            needs_heat = fault.delay is None or fault.erosion_rate is None
            if needs_heat:
                if metal is None:
                    raise OptionError(
                        "the heat-transfer growth law needs the design's case.metal; give the heating delay"
                        " and the erosion rate, or add case.metal to the design",
                        field="fault",
                    )
                if pr.flame_temperature is None:
                    raise OptionError(
                        "the heat-transfer growth law needs propellant.flame_temperature in the design",
                        field="fault",
                    )
            self.metal = metal

    def rate(self, p: float) -> float:
        """Burn rate r_b = a_ref (p/p_ref)^n [m/s] of the tab that holds p."""
        p = max(p, 0.0)
        tab = self.tabs[0]
        for t in self.tabs[1:]:
            if p >= t[3]:
                tab = t
        return tab[0] * (p / tab[1]) ** tab[2]

    def phi(self, p: float) -> float:
        ratio = self.pa / p if p > 0 else 1.0
        if ratio <= self.crit:
            return self.Gamma
        if ratio >= 1.0:
            return 0.0
        g = self.gamma
        return math.sqrt(max(2.0 * g / (g - 1.0) * (ratio ** (2.0 / g) - ratio ** ((g + 1.0) / g)), 0.0))

    def hole_area(self, r_h: float) -> float:
        if not self.hole_open:
            return 0.0
        return float(hole_geom.hole_area(self.fault.site, r_h))

    def wall_flux(self, p: float, t_wall: float, r_h: float) -> float:
        """Q = Q_c + Q_R into the hole wall [W/m2] (docs/model.md, Eq. 29-32)."""
        from ..physics import heat

        pr = self.m.propellant
        d_h = float(hole_geom.hydraulic_diameter(self.fault.site, max(r_h, 1e-6)))
        qc = heat.convective_flux(
            p, t_wall, d_h, self.gamma, self.rgt0, pr.flame_temperature, recovery=self.fault.recovery
        )
        qr = heat.radiative_flux(p, pr.flame_temperature, t_wall, pr.aluminum_fraction)
        return float(qc + qr)

    def growth_speed(self, p: float, r_h: float) -> float:
        """dR_h/dt [m/s] once the hole erodes: the given law or the heat law (Eq. 35)."""
        f = self.fault
        if r_h >= self.r_h_max:
            return 0.0
        if f.erosion_rate is not None:
            return f.erosion_rate * (max(p, 0.0) / self.p_ref_burn) ** f.erosion_exponent
        from ..physics import heat

        q = self.wall_flux(p, self.metal.melting_point, r_h)
        return float(heat.erosion_speed(q, self.metal))

    def wall_temperature(self, t: float, theta: float) -> float:
        dt = max(t - self.t_onset, 1e-12)
        return self.metal.initial_temperature + theta / math.sqrt(dt)

    def __call__(self, t, y):
        self.n_calls += 1
        rho = max(y[IRHO], 1e-9)
        p = max(y[IP], 1e-3)
        R, V, rt, rh, theta = y[IR], y[IV], y[IRT], y[IRH], y[ITH]
        g = self.gamma
        if self.burning:
            sb = float(np.interp(R, self.web, self.area))
            rb = self.rate(p)
        else:
            sb = 0.0
            rb = 0.0
        s_t = math.pi * rt * rt
        s_h = self.hole_area(rh)
        mdot = self.phi(p) * (s_t + s_h) * math.sqrt(p * rho)
        gen = sb * rb
        drho = ((self.rho_p - rho) * gen - mdot) / V  # Eq. 9, mass
        dp = (g * (self.rho_p * self.rgt0 - p) * gen - g * (p / rho) * mdot) / V  # Eq. 9, energy (docs/model.md form)
        drt = self.vn * (p / self.pn_ref) ** (1.0 - self.beta) * (rt / self.rt0) ** (-self.beta) if self.vn else 0.0
        if self.burning and (self.c_ero or self.c_slag):
            # Eq. 38 while the grain burns (openMotor's simulation ends at burnout); deposition
            # stops at 5 % of the initial radius rather than closing the throat
            d = self.c_ero * p - self.c_slag / p
            drt += d if (d > 0.0 or rt > 0.05 * self.rt0) else 0.0
        drh = 0.0
        dth = 0.0
        if self.hole_open:
            if self.eroding:
                drh = self.growth_speed(p, rh)
            elif self.heating:
                from ..physics import heat

                t_s = self.wall_temperature(t, theta)
                dth = float(heat.wall_heating_rate(self.wall_flux(p, t_s, rh), self.metal))
        return [drho, dp, rb, gen, drt, drh, dth, mdot]


def _initial_state(motor: Motor) -> np.ndarray:
    """Chamber full of gas at ambient pressure and 293 K-equivalent density (R_g of the products)."""
    pa = motor.ambient_pressure
    r_g_t_amb = rgt0_of(motor.propellant) * 293.15 / (motor.propellant.flame_temperature or 3000.0)
    y = np.zeros(len(_STATE))
    y[IRHO] = pa / r_g_t_amb
    y[IP] = pa
    y[IV] = motor.grain.initial_free_volume
    y[IRT] = motor.nozzle.throat_radius
    return y


def chamber_time_constant(motor: Motor, pressure: float | None = None) -> float:
    """Emptying time tau0 = V / (Gamma s_et sqrt(R_g T0)) [s] (docs/model.md, LDPM)."""
    pr = motor.propellant
    return motor.grain.initial_free_volume / (Gamma_of(pr) * motor.nozzle.throat_area * math.sqrt(rgt0_of(pr)))


def estimate_burn_time(motor: Motor) -> float:
    """Web over the burn rate at the quasi-steady pressure of mid-web [s] (for default durations)."""
    from ..physics.burn import quasi_steady_pressure

    g = motor.grain
    R = np.linspace(0.0, g.web_thickness, 64)
    p = quasi_steady_pressure(
        g.burn_area(R), motor.nozzle.throat_area, motor.propellant.burn_rate, motor.propellant.density, motor.propellant.cstar
    )
    rb = motor.propellant.burn_rate.rate(np.maximum(p, motor.ambient_pressure))
    return float(np.trapezoid(1.0 / np.maximum(rb, 1e-9), R))


def simulate(
    motor: Motor,
    *,
    duration: float | None = None,
    rate: float = 1000.0,
    fault: FaultSpec | None = None,
    process_noise: float = 0.0,
    seed: int | None = None,
    rtol: float = 1e-7,
) -> SimulationResult:
    """Integrate the LDPM (Eq. 9, 11) from ignition to ``duration`` and sample it at ``rate``.

    Parameters
    ----------
    motor : Motor
        The design.
    duration : float, optional
        End time [s]; default: the burnout (found by a coarse pass) plus 12 % and 0.2 s for the tail-off.
    rate : float
        Output sampling rate [Hz].
    fault : FaultSpec, optional
        A case breach to put in.
    process_noise : float
        Relative intensity of the white process noise on the pressure equation: the noise
        amplitude is ``process_noise * p_qs / sqrt(tau0)`` so that the stationary pressure
        fluctuation is about ``process_noise * p_qs / sqrt(2/(1-n))`` [-]. 0 gives the ODE.
    seed : int, optional
        Seed of the process-noise generator.
    """
    if rate <= 0:
        raise OptionError("must be positive", field="sampling rate")
    if duration is None:
        # a breach lowers the pressure and so lengthens the burn: find the burnout with a coarse
        # deterministic pass, then cover it and the tail-off
        probe = simulate(motor, duration=3.0 * estimate_burn_time(motor) + 1.0, rate=50.0, fault=fault, rtol=1e-5)
        burnout = probe.burnout_s if probe.burnout_s is not None else probe.time[-1]
        duration = 1.12 * burnout + 0.2
    if duration <= 0:
        raise OptionError("must be positive", field="duration")
    if fault is not None and not (0.0 <= fault.onset < duration):
        raise OptionError(f"onset {fault.onset} s is outside the simulated span 0-{duration:g} s", field="onset")
    t_out = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    t_out = t_out[t_out <= duration + 1e-12]
    rhs = _Rhs(motor, fault)
    if process_noise > 0:
        y_out, events = _integrate_sde(rhs, motor, t_out, process_noise, seed)
        solver = "sde-heun"
    else:
        y_out, events = _integrate_ode(rhs, motor, t_out, rtol)
        solver = "lsoda"
    return _assemble(motor, rhs, t_out, y_out, events, fault, solver)


def _breakpoints(fault: FaultSpec | None) -> list[tuple[float, str]]:
    if fault is None:
        return []
    bps = [(fault.onset, "onset")]
    if fault.delay is not None:
        bps.append((fault.onset + fault.delay, "erode"))
    return bps


def _apply(rhs: _Rhs, what: str, y: np.ndarray, t: float) -> None:
    f = rhs.fault
    if what == "onset":
        rhs.hole_open = True
        rhs.t_onset = t
        y[IRH] = f.initial_radius
        if f.delay is None:
            rhs.heating = True
        elif f.delay == 0:
            rhs.eroding = True
    elif what == "erode":
        rhs.heating = False
        rhs.eroding = True
    elif what == "burnout":
        rhs.burning = False


def _integrate_ode(rhs: _Rhs, motor: Motor, t_out: np.ndarray, rtol: float):
    from scipy.integrate import solve_ivp  # here: analyze needs only chamber_time_constant of this module

    y = _initial_state(motor)
    scale = np.array([1.0, motor.ambient_pressure, motor.grain.web_thickness, motor.grain.initial_free_volume,
                      motor.nozzle.throat_radius, motor.nozzle.throat_radius, 100.0, 1.0])
    atol = scale * 1e-9
    tau = chamber_time_constant(motor)
    t_end = float(t_out[-1])
    out = np.empty((t_out.size, y.size))
    filled = np.zeros(t_out.size, dtype=bool)
    pending = sorted(_breakpoints(rhs.fault))
    events_seen: dict[str, float] = {}
    t = 0.0

    def burnout_event(tt, yy):
        return yy[IR] - rhs.web_max

    burnout_event.terminal = True
    burnout_event.direction = 1

    def melt_event(tt, yy):
        return rhs.wall_temperature(tt, yy[ITH]) - rhs.metal.melting_point

    melt_event.terminal = True
    melt_event.direction = 1

    def exhausted_event(tt, yy):  # blown down to ambient after burnout: nothing left to integrate
        return yy[IP] - 1.005 * rhs.pa

    exhausted_event.terminal = True
    exhausted_event.direction = -1

    def full_event(tt, yy):  # the hole reaches the site's geometric limit
        return yy[IRH] - rhs.r_h_max

    full_event.terminal = True
    full_event.direction = 1

    while t < t_end:
        t_stop = t_end
        nxt = None
        if pending and pending[0][0] <= t_end:
            t_stop, nxt = pending[0]
        events = []
        if rhs.burning:
            events.append(burnout_event)
        if rhs.heating:
            events.append(melt_event)
        if rhs.eroding and math.isfinite(rhs.r_h_max):
            events.append(full_event)
        if not rhs.burning:
            # near ambient the orifice law's square root makes the right-hand side non-Lipschitz
            # and the solver crawls: stop at 0.5 % above ambient and hold that state
            events.append(exhausted_event)
        if t_stop > t:
            sol = solve_ivp(rhs, (t, t_stop), y, method="LSODA", rtol=rtol, atol=atol, dense_output=True,
                            events=events or None, max_step=max(10 * tau, (t_stop - t) / 50))
            if sol.status < 0:
                raise ConvergenceError(f"the LDPM solver failed at t = {sol.t[-1]:.4g} s: {sol.message}")
            t_reached = float(sol.t[-1])
            sel = (t_out >= t) & (t_out <= t_reached) & ~filled
            if sel.any():
                out[sel] = sol.sol(t_out[sel]).T
                filled |= sel
            y = sol.y[:, -1].copy()
            if sol.status == 1:  # an event ended the segment
                fired = [ev for ev, te in zip(events, sol.t_events) if te.size]
                t = t_reached
                for ev in fired:
                    if ev is burnout_event:
                        events_seen["burnout"] = t
                        _apply(rhs, "burnout", y, t)
                        y[IR] = rhs.web_max
                    elif ev is full_event:
                        events_seen["full"] = t
                        rhs.eroding = False
                        y[IRH] = rhs.r_h_max
                    elif ev is exhausted_event:
                        events_seen["exhausted"] = t
                    else:
                        events_seen["melt"] = t
                        _apply(rhs, "erode", y, t)
                if "exhausted" in events_seen:
                    break
                continue
            t = t_reached
        if nxt is not None:
            events_seen[nxt] = t_stop
            _apply(rhs, nxt, y, t_stop)
            pending.pop(0)
            t = t_stop
    if not filled.all():
        out[~filled] = y
    return out, events_seen


def _integrate_sde(rhs: _Rhs, motor: Motor, t_out: np.ndarray, noise: float, seed: int | None):
    """Stochastic Heun scheme for the additive-noise LDPM (Eq. 12 form), fixed step h."""
    rng = np.random.default_rng(seed)
    tau = chamber_time_constant(motor)
    dt_out = float(t_out[1] - t_out[0]) if t_out.size > 1 else 1e-3
    sub = max(1, int(math.ceil(dt_out / (tau / 8.0))))
    h = dt_out / sub
    from ..physics.burn import quasi_steady_pressure

    p_qs = float(np.max(quasi_steady_pressure(
        motor.grain.area, motor.nozzle.throat_area, motor.propellant.burn_rate, motor.propellant.density,
        motor.propellant.cstar)))
    sigma_p = noise * p_qs / math.sqrt(tau)  # [Pa / s^0.5]
    sigma_rho = sigma_p / rgt0_of(motor.propellant)
    y = _initial_state(motor)
    out = np.empty((t_out.size, y.size))
    out[0] = y
    pending = sorted(_breakpoints(rhs.fault))
    events_seen: dict[str, float] = {}
    t = 0.0
    for k in range(1, t_out.size):
        dw = rng.standard_normal((sub, 2)) * math.sqrt(h)
        for j in range(sub):
            while pending and pending[0][0] <= t + 1e-15:
                events_seen[pending[0][1]] = t
                _apply(rhs, pending[0][1], y, t)
                pending.pop(0)
            f0 = np.asarray(rhs(t, y))
            kick = np.zeros_like(y)
            kick[IRHO] = sigma_rho * dw[j, 0]
            kick[IP] = sigma_p * dw[j, 0]
            y_pred = y + h * f0 + kick
            y_pred[IP] = max(y_pred[IP], 1.0)
            y_pred[IRHO] = max(y_pred[IRHO], 1e-6)
            f1 = np.asarray(rhs(t + h, y_pred))
            y = y + 0.5 * h * (f0 + f1) + kick
            y[IP] = max(y[IP], 1.0)
            y[IRHO] = max(y[IRHO], 1e-6)
            t += h
            if rhs.burning and y[IR] >= rhs.web_max:
                y[IR] = rhs.web_max
                events_seen["burnout"] = t
                _apply(rhs, "burnout", y, t)
            if rhs.eroding and y[IRH] >= rhs.r_h_max:
                y[IRH] = rhs.r_h_max
                rhs.eroding = False
            if rhs.heating and rhs.wall_temperature(t, y[ITH]) >= rhs.metal.melting_point:
                events_seen["melt"] = t
                _apply(rhs, "erode", y, t)
        out[k] = y
    return out, events_seen


def _assemble(motor, rhs, t, y, events, fault, solver) -> SimulationResult:
    pr = motor.propellant
    p = y[:, IP]
    R = y[:, IR]
    r_t = y[:, IRT]
    s_t = np.pi * r_t**2
    if fault is not None:
        open_ = t >= fault.onset
        r_h = np.where(open_, y[:, IRH], 0.0)
        s_h = np.where(open_, hole_geom.hole_area(fault.site, r_h), 0.0)
    else:
        r_h = np.zeros_like(t)
        s_h = np.zeros_like(t)
    burnout = events.get("burnout")
    sb = motor.grain.burn_area(R)
    if burnout is not None:
        sb = np.where(t >= burnout, 0.0, sb)
    f_noz, f_hole, f_cell = thrust_components(motor, p, s_t, s_h, fault.site if fault else None)
    return SimulationResult(
        time=t, pressure=p, density=y[:, IRHO], web=R, free_volume=y[:, IV], burn_area=sb,
        throat_radius=r_t, throat_area=s_t, hole_radius=r_h, hole_area=s_h,
        thrust_nozzle=f_noz, thrust_hole=f_hole, thrust=f_cell, mass_expelled=y[:, IMO],
        burnout_s=burnout, melt_s=events.get("melt", (fault.onset + fault.delay) if fault and fault.delay is not None else None),
        fault=fault, solver=solver, n_rhs=rhs.n_calls, notes=_nozzle_notes(motor),
    )


def _nozzle_notes(motor: Motor) -> tuple[str, ...]:
    """What the nozzle model applied beyond eta C_F (openMotor's losses, Eq. 37; throat laws, Eq. 38)."""
    noz = motor.nozzle
    notes = []
    if noz.loss_model == "openmotor":
        from ..physics.nozzle_losses import SKIN_FACTOR, divergence_factor, throat_length_factor

        notes.append(
            f"openMotor nozzle losses (Eq. 37): divergence {float(divergence_factor(noz.divergence_half_angle)):.4f}, "
            f"throat length {float(throat_length_factor(noz.throat_length, 2.0 * noz.throat_radius)):.4f} at the "
            f"initial throat, skin {SKIN_FACTOR}, efficiency {noz.efficiency:g}")
    if noz.erosion_coefficient or noz.slag_coefficient:
        notes.append(f"throat law dr_t/dt = c_e p - c_s/p while burning (Eq. 38): c_e = {noz.erosion_coefficient:g} m/(s Pa), "
                     f"c_s = {noz.slag_coefficient:g} m Pa/s")
    return tuple(notes)


def thrust_components(motor: Motor, pressure, throat_area, hole_area, site: FaultSite | None):
    """Nozzle thrust, hole thrust and the load-cell thrust [N] (docs/model.md 'thrust'; Algorithm B step 7).

    F_N = eta C_F(eps = A_e/s_t) p s_t with the ablating throat (a nozzle with ``loss_model``
    "openmotor", e.g. from a ``.ric``: F_N = C_F,adj p s_t with openMotor's divergence,
    throat-length and skin factors, docs/model.md Eq. 37, :mod:`srbfdp.physics.nozzle_losses`;
    the throat-length factor follows the current throat diameter); F_h = C_F(eps = 1) p s_h, a sonic
    hole whose exit is the metal hole itself; the load cell reads F_N + sign * F_h with the sign of
    the site's jet direction (forward: -1, aft: +1, radial: 0). Thrust is clipped at 0 where the
    over-expanded formula goes negative at the end of the tail-off.

    Parameters
    ----------
    pressure : array_like
        Chamber pressure. [Pa]
    throat_area, hole_area : array_like
        Nozzle throat and hole throat areas. [m2]
    """
    pr = motor.propellant
    p = np.maximum(np.asarray(pressure, dtype=float), 1.0)
    s_t = np.asarray(throat_area, dtype=float)
    s_h = np.asarray(hole_area, dtype=float)
    from ..physics.nozzle_losses import delivered_thrust_coefficient

    # eta C_F, or openMotor's C_F,adj (Eq. 37) at the current throat: the one definition
    cf_eff = delivered_thrust_coefficient(motor.nozzle, pr.gamma, p, s_t, motor.ambient_pressure)
    f_noz = np.maximum(cf_eff * p * s_t, 0.0)
    cf_h = gas.thrust_coefficient(pr.gamma, np.ones_like(p), p, motor.ambient_pressure)
    f_hole = np.where(s_h > 0, np.maximum(cf_h * p * s_h, 0.0), 0.0)
    sign = site.axial_sign if site is not None else 0.0
    return f_noz, f_hole, f_noz + sign * f_hole
