"""The self-consistent iteration of the paper's Example I (Sec. 5, Eq. 17; Algorithms A and B).

In the quasi-adiabatic limit the chamber follows the geometry, so the LDPM reduces to the
integral forms of Eq. 17 that are solved by iteration instead of integrating the stiff ODEs
(docs/model.md, 'Algorithms A and B'):

    p(t)   = p_N(t) [ S_b(t) s_tN(t) / (S_bN(t) s_et(t)) ]^(1/(1-n))             (Eq. 17)
    R(t)   = integral a p^n dt,   S_b(t) = f(R(t))                               (Eq. 21)
    r^(1+beta) = r0^(1+beta) + (1+beta) v r0^beta integral (p/p_ref)^(1-beta) dt  (ablation, Eq. 21)
    r_h(t) = R0 + integral v_h (p/p_ref)^M dt  after the onset and its delay      (hole growth)
    s_et   = pi r_t^2 + s_h(r_h)

The first line is the quasi-steady pressure (a rho_p c* S_b / s_et)^(1/(1-n)) written relative to
the nominal course; the code evaluates it in that direct form, which also holds for piecewise
burn-rate laws. Each sweep recomputes every trace from the previous sweep's pressure (a Picard
iteration of a causal, Volterra-type map, so it converges); the residual of each sweep (the
largest relative change of p) is kept, and :class:`~srbfdp.errors.ConvergenceError` is raised
when it does not fall below the tolerance.

With the heat-transfer law (no fixed delay or speed) the wall heating of Eq. 28 is integrated
in the theta form with the previous sweep's pressure, the erosion speed of Eq. 35 likewise.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, OptionError
from ..motor import Motor
from ..physics import ablation, burn
from ..physics.burn import cumtrapz
from ..physics import hole as hole_geom
from .ldpm import FaultSpec, SimulationResult, estimate_burn_time, thrust_components
from ..physics.gas import rgt0_of


def _hole_radius(t, p, fault: FaultSpec, motor: Motor, r_prev):
    """Hole radius along t from the previous sweep's pressure (and radius, for the heat law) [m]."""
    site = fault.site
    r_max = 2.0 * site.disk_radius if site.geometry == "disk_edge" else (site.max_radius or np.inf)
    p_ref = motor.propellant.burn_rate.tabs[0].p_ref
    open_ = t >= fault.onset
    r = np.where(open_, fault.initial_radius, 0.0)
    if fault.delay is not None:
        t_grow = fault.onset + fault.delay
        melt = None
    else:
        from ..physics import heat

        metal = motor.case.metal
        pr = motor.propellant
        if metal is None or pr.flame_temperature is None:
            raise OptionError("the heat-transfer growth law needs case.metal and propellant.flame_temperature",
                              field="fault")
        # theta = (T_s - T_m0) sqrt(t - t0); dtheta/dt = Q(T_s)/(2 sqrt(C rho k)) (Eq. 28, theta form)
        dt_since = np.maximum(t - fault.onset, 1e-9)
        theta = np.zeros_like(t)
        t_s = np.full_like(t, metal.initial_temperature)
        for _ in range(3):  # the wall temperature enters the flux: a short inner fixed point
            d_h = hole_geom.hydraulic_diameter(site, np.maximum(r_prev, fault.initial_radius))
            q = heat.convective_flux(p, t_s, d_h, pr.gamma, rgt0_of(pr), pr.flame_temperature, recovery=fault.recovery)
            q = q + heat.radiative_flux(p, pr.flame_temperature, t_s, pr.aluminum_fraction)
            rate = heat.wall_heating_rate(q, metal)
            theta = np.zeros_like(t)
            i0 = int(np.argmax(open_)) if open_.any() else t.size
            theta[i0:] = cumtrapz(rate[i0:], t[i0:])  # theta(t0) = 0: the wall starts cold
            t_s = np.where(t > fault.onset, metal.initial_temperature + theta / np.sqrt(dt_since), metal.initial_temperature)
            t_s = np.minimum(t_s, metal.melting_point)
        molten = np.flatnonzero(open_ & (t_s >= metal.melting_point))
        t_grow = float(t[molten[0]]) if molten.size else np.inf
        melt = t_grow
    # no hot gas once the chamber has blown down: the hole stops growing (as in the ODE's hold)
    grow = (t >= t_grow) & (p > 1.005 * motor.ambient_pressure)
    if fault.erosion_rate is not None:
        speed = fault.erosion_rate * (np.maximum(p, 0.0) / p_ref) ** fault.erosion_exponent
    else:
        from ..physics import heat

        metal = motor.case.metal
        pr = motor.propellant
        d_h = hole_geom.hydraulic_diameter(site, np.maximum(r_prev, fault.initial_radius))
        q = heat.convective_flux(p, metal.melting_point, d_h, pr.gamma, rgt0_of(pr), pr.flame_temperature,
                                 recovery=fault.recovery)
        q = q + heat.radiative_flux(p, pr.flame_temperature, metal.melting_point, pr.aluminum_fraction)
        speed = heat.erosion_speed(q, metal)
    r = r + cumtrapz(np.where(grow, speed, 0.0), t)
    return np.minimum(np.where(open_, r, 0.0), r_max), melt


def simulate_self_consistent(
    motor: Motor, *, duration: float | None = None, rate: float = 1000.0, fault: FaultSpec | None = None,
    tol: float = 1e-9, max_sweeps: int = 200,
) -> SimulationResult:
    """Quasi-steady firing by the self-consistent iteration (Algorithms A and B; module docstring).

    Parameters
    ----------
    motor : Motor
        The design.
    duration : float, optional
        End time [s]; default 1.5 times the nominal burn time.
    rate : float
        Sampling rate of the time grid. [Hz]
    fault : FaultSpec, optional
        The breach.
    tol : float
        Largest relative change of p between sweeps at convergence. [-]
    max_sweeps : int
        Sweeps before :class:`ConvergenceError`.

    Returns
    -------
    SimulationResult
        ``notes`` holds the residual of every sweep; ``solver`` is "self-consistent".
    """
    pr = motor.propellant
    if duration is None:
        duration = 1.5 * estimate_burn_time(motor) + 0.2
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    law = pr.burn_rate
    pa = motor.ambient_pressure
    web_max = motor.grain.web_thickness
    s_b0 = float(motor.grain.burn_area(0.0))
    p = np.full_like(t, float(burn.quasi_steady_pressure(s_b0, motor.nozzle.throat_area, law, pr.density, pr.cstar)))
    r_h = np.zeros_like(t)
    residuals: list[float] = []
    melt = None
    was_burning = np.ones(t.size, dtype=bool)
    t_bo_prev = -1.0
    for sweep in range(max_sweeps):
        R = cumtrapz(law.rate(p), t)
        burning = R < web_max
        R = np.minimum(R, web_max)
        s_b = np.where(burning, motor.grain.burn_area(R), 0.0)
        r_t = ablation.radius_from_pressure(t, np.where(burning, p, 0.0), motor.nozzle.throat_radius, motor.nozzle.ablation)
        s_t = np.pi * r_t**2
        if fault is not None:
            r_h, melt = _hole_radius(t, p, fault, motor, r_h)
            s_h = hole_geom.hole_area(fault.site, r_h)
        else:
            s_h = np.zeros_like(t)
        p_new = burn.quasi_steady_pressure(s_b, s_t + s_h, law, pr.density, pr.cstar)
        p_new = np.where(burning, np.maximum(p_new, pa), pa)
        # the residual over the samples that burn in both sweeps; the burnout itself may move by
        # one sample between sweeps (a step on the grid), which counts as converged
        both = burning & was_burning if sweep else burning
        res = float(np.max(np.abs(p_new - p)[both]) / np.max(p_new)) if both.any() else 0.0
        t_bo = float(np.interp(web_max, R, t)) if R[-1] >= web_max else np.inf
        moved = abs(t_bo - t_bo_prev) if np.isfinite(t_bo) or np.isfinite(t_bo_prev) else 0.0
        residuals.append(res)
        p = p_new
        was_burning, t_bo_prev = burning, t_bo
        if res < tol and (moved < 1e-6 * duration or moved == 0.0):
            break
    else:
        raise ConvergenceError(
            f"the self-consistent iteration did not converge in {max_sweeps} sweeps (residual {residuals[-1]:.2e},"
            f" tolerance {tol:.0e})"
        )
    burnout_idx = np.flatnonzero(~burning)
    burnout = float(t[burnout_idx[0]]) if burnout_idx.size else None
    rho = p / rgt0_of(pr)
    s_et = s_t + s_h
    mdot = np.where(burning, p * s_et / pr.cstar, 0.0)
    f_noz, f_hole, f_cell = thrust_components(motor, p, s_t, s_h, fault.site if fault else None)
    f_noz = np.where(burning, f_noz, 0.0)
    f_hole = np.where(burning, f_hole, 0.0)
    f_cell = np.where(burning, f_cell, 0.0)
    return SimulationResult(
        time=t, pressure=p, density=rho, web=R, free_volume=motor.grain.free_volume(R), burn_area=s_b,
        throat_radius=r_t, throat_area=s_t, hole_radius=r_h, hole_area=s_h, thrust_nozzle=f_noz,
        thrust_hole=f_hole, thrust=f_cell, mass_expelled=cumtrapz(mdot, t), burnout_s=burnout, melt_s=melt,
        fault=fault, solver="self-consistent", n_rhs=len(residuals),
        notes=tuple(f"sweep {i + 1}: residual {r:.3e}" for i, r in enumerate(residuals)),
    )
