"""What ``srbfdp validate`` prints about a design: its numbers in SI and psi/in, and quasi-steady estimates."""

from __future__ import annotations

import numpy as np

from .. import motor as m
from ..physics.burn import quasi_steady_pressure
from ..units import IN2, IN3, INCH, LB, MPA, PSI
from ..physics.gas import Gamma_of, rgt0_of


def design_quasi_steady_pressure(motor: m.Motor, web) -> np.ndarray:
    """Quasi-steady chamber pressure of the design along the web [Pa] (docs/model.md, quasi-steady limit).

    .. math:: p = \\left(\\frac{a \\rho_p c^* S_b}{s_t}\\right)^{1/(1-n)}, \\quad a = a_{ref} p_{ref}^{-n}

    :func:`srbfdp.physics.burn.quasi_steady_pressure` with S_b = f(R), the initial throat
    s_t0 and no hole (for a piecewise law: the lowest self-consistent tab's root, or the tab
    boundary where the balance changes sign).

    Parameters
    ----------
    motor : Motor
        The design (throat at its initial radius, no hole).
    web : array_like
        Burnt web R. [m]
    """
    pr = motor.propellant
    R = np.asarray(web, dtype=float)
    return quasi_steady_pressure(motor.grain.burn_area(R), motor.nozzle.throat_area, pr.burn_rate, pr.density,
                                 pr.cstar)


def burn_time_estimate(motor: m.Motor, n_points: int = 2000, cutoff: float = 0.1) -> float:
    r"""Quasi-steady burn time [s] until the pressure falls below ``cutoff`` of its maximum.

    .. math:: t_b = \int_0^{R_c} \frac{dR}{r_b(p(R))}

    R_c is the last web where the quasi-steady pressure is at least ``cutoff`` times its
    maximum: a sliver tail-off (finocyl) burns at a vanishing pressure and would otherwise count
    for seconds (openMotor likewise ends the burn at 10 % of the peak thrust).

    Parameters
    ----------
    motor : Motor
        The design.
    n_points : int
        Web points of the integration. [-]
    cutoff : float
        Fraction of the peak pressure that ends the burn. [-]
    """
    R = np.linspace(0.0, motor.grain.web_thickness, n_points)
    p = design_quasi_steady_pressure(motor, R)
    rb = motor.propellant.burn_rate.rate(p)
    inv = 1.0 / np.maximum(rb, 1e-12)
    t = np.concatenate(([0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * np.diff(R))))
    last = int(np.nonzero(p >= cutoff * np.max(p))[0][-1])
    return float(t[last])


def _p(x):
    return f"{x / MPA:.3f} MPa ({x / PSI:.0f} psi)"


def _len(x):
    return f"{x * 1e3:.2f} mm ({x / INCH:.3f} in)"


def _area(x):
    return f"{x:.5g} m2 ({x / IN2:.2f} in2)"


def describe_design(motor: m.Motor) -> str:
    """Multi-line text of what the design says, SI with psi/in for pressures and lengths."""
    p, gr, nz = motor.propellant, motor.grain, motor.nozzle
    L = [f"Motor {motor.name!r}" + (f"  (from {motor.source})" if motor.source else "")]
    L.append(f"Propellant {p.name or ''}".rstrip())
    L.append(f"  density           {p.density:.1f} kg/m3")
    for i, t in enumerate(p.burn_rate.tabs):
        rng = "" if p.burn_rate.is_single else f"  for {t.p_min / MPA:.3g}-{t.p_max / MPA:.3g} MPa"
        L.append(
            f"  burn rate{'' if p.burn_rate.is_single else f' tab {i}'}       r_b = {t.a_ref * 1e3:.4g} mm/s "
            f"({t.a_ref / INCH:.4g} in/s) x (p / {_p(t.p_ref)})^{t.n:.4g}{rng}"
        )
    L.append(f"  c*                {p.cstar:.1f} m/s ({p.cstar / 0.3048:.0f} ft/s)")
    L.append(f"  gamma             {p.gamma:.4g}   (Gamma = {Gamma_of(p):.4f}, R_g T0 = {rgt0_of(p):.4g} J/kg)")
    if p.flame_temperature is not None:
        L.append(f"  flame temperature {p.flame_temperature:.0f} K")
    if p.aluminum_fraction:
        L.append(f"  aluminum          {p.aluminum_fraction:.3g} % by mass")
    L.append("Grain " + gr.description)
    L.append(f"  web thickness     {_len(gr.web_thickness)}   ({len(gr.web)} points)")
    L.append(
        f"  burn area S_b     {_area(gr.area[0])} at R = 0; min {gr.area.min():.5g}, max {gr.area.max():.5g} m2"
    )
    L.append(f"  free volume V0    {gr.initial_free_volume:.5g} m3 ({gr.initial_free_volume / IN3:.1f} in3)")
    mass = gr.propellant_volume * p.density
    L.append(f"  propellant        {gr.propellant_volume:.5g} m3, {mass:.3f} kg ({mass / LB:.2f} lb)")
    L.append("Nozzle")
    L.append(f"  throat radius     {_len(nz.throat_radius)}   (A_t = {_area(nz.throat_area)})")
    L.append(f"  exit radius       {_len(nz.exit_radius)}   (expansion ratio {nz.exit_area / nz.throat_area:.3f})")
    L.append(f"  efficiency        {nz.efficiency:.3g}")
    ab = nz.ablation
    L.append(
        f"  ablation          v_ref = {ab.v_ref:.3g} m/s ({ab.v_ref / INCH:.3g} in/s) at {_p(ab.p_ref)}, beta = {ab.beta:.3g}"
    )
    for role in ("metal", "insulator"):
        mat = getattr(motor.case, role)
        if mat is not None:
            L.append(
                f"Case {role:9s} rho {mat.density:.0f} kg/m3, c {mat.specific_heat:.0f} J/(kg K), k {mat.conductivity:.3g} W/(m K), "
                f"T_mel {mat.melting_point:.0f} K, q_m {mat.latent_heat:.3g} J/kg, T_0 {mat.initial_temperature:.1f} K"
                + (f", thickness {_len(mat.thickness)}" if mat.thickness else "")
            )
    if motor.fault_sites:
        L.append("Fault sites")
        for s in motor.fault_sites:
            extra = ""
            if s.disk_radius is not None:
                extra += f", disk radius {_len(s.disk_radius)}"
            if s.max_radius is not None:
                extra += f", max radius {_len(s.max_radius)}"
            L.append(f"  {s.name}: {s.geometry}, jet {s.jet_direction} (axial sign {s.axial_sign:+.0f}){extra}")
    L.append(f"Ambient pressure    {motor.ambient_pressure:.0f} Pa ({motor.ambient_pressure / PSI:.2f} psi)")
    R = np.linspace(0.0, gr.web_thickness, 400)
    pq = design_quasi_steady_pressure(motor, R)
    mid = float(design_quasi_steady_pressure(motor, 0.5 * gr.web_thickness))
    L.append("Quasi-steady estimate (initial throat, no hole)")
    L.append(f"  Kn = S_b/A_t      {gr.area[0] / nz.throat_area:.1f} at R = 0, max {gr.area.max() / nz.throat_area:.1f}")
    L.append(f"  pressure          {_p(pq[0])} at R = 0, {_p(mid)} at mid-web, max {_p(float(np.max(pq)))}")
    L.append(f"  burn time         {burn_time_estimate(motor):.2f} s (until p < 10 % of its maximum)")
    if motor.baseline is not None:
        b = motor.baseline
        L.append(
            f"Baseline k(R)       {len(b.web)} points, k in [{b.correction.min():.4f}, {b.correction.max():.4f}]"
            + (f", from {', '.join(b.sources)}" if b.sources else "")
        )
    unc = {k: v for k, v in motor.uncertainty.__dict__.items() if v}
    if unc:
        L.append("Uncertainty (1 sigma) " + ", ".join(f"{k} {v:.2%}" for k, v in unc.items()))
    return "\n".join(L)
