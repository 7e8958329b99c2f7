"""Heat transfer to a breach hole wall: heating delay and erosion speed (docs/model.md 'Hole growth',
paper Appendix Eq. 24-36).

Choices made here (docs/model.md asks to state them):

- Convective flux: Dittus-Boelter / Bartz form with Pr = 1 by default and no Bartz sigma
  (property-variation) factor; the mass flux is the throat value G = Gamma p / sqrt(R_g T0);
  the viscosity is Bartz's power law at the stagnation temperature T0; the length is the
  hole's hydraulic diameter (2 R_h for a circular hole).
- Adiabatic-wall (recovery) temperature: ``recovery="stagnation"`` (default) takes
  T_aw = T0, right for Pr ~ 1 (recovery factor Pr^(1/3) ~ 1); ``recovery="throat"`` takes the
  paper's T* = 2 T0/(gamma+1) (Eq. 32), which drives about 17 % less heat at T0 = 3400 K,
  T_mel = 1700 K.
- Radiation: Eq. 29 with the wall temperature T_s in place of the paper's T_m0, and the
  exponential kept (lambda p is not small at booster pressures).
- Heating delay: ``profile="integral"`` is the paper's integral (thermal-layer) profile,
  Eq. 26-28, t_d = [2 sqrt(C rho k) dT / Q]^2; ``profile="exact"`` is the exact
  constant-flux half-space solution, t_d = (pi/4) [sqrt(C rho k) dT / Q]^2, 16/pi ~ 5.09
  times shorter. The default is the paper's integral profile.
"""

from __future__ import annotations

import numpy as np

from ..motor import Material
from ..units import INCH, LB
from .gas import R_UNIVERSAL, vandenkerckhove

#: Stefan-Boltzmann constant (CODATA 2018). [W/(m2 K4)]
STEFAN_BOLTZMANN = 5.670374419e-8

#: Bartz viscosity coefficient in SI: 46.6e-10 lb/(in s) * (M [g/mol])^0.5 * (T [degR])^0.6
#: = 46.6e-10 * 17.85797 Pa s per lb/(in s) * 1.8^0.6 = 1.1841e-7 Pa s (M in g/mol, T in K).
BARTZ_VISCOSITY_SI = 46.6e-10 * (LB / INCH) * 1.8**0.6


def gas_viscosity(flame_temperature, molar_mass):
    """Dynamic viscosity of combustion gas, Bartz's power law.

    Bartz (1957): mu = 46.6e-10 M^0.5 T^0.6 lb/(in s) with M in lb/lbmol (= g/mol) and T in
    degrees Rankine. With 1 lb/(in s) = 0.45359237 kg / 0.0254 m / s = 17.858 Pa s and
    T_R = 1.8 T_K:

    .. math:: \\mu = 1.1841\\times10^{-7}\\, (M/\\mathrm{g\\,mol^{-1}})^{0.5}\\, (T/\\mathrm{K})^{0.6}
              \\ \\mathrm{Pa\\,s}

    Parameters
    ----------
    flame_temperature : array_like
        Gas (stagnation) temperature T0. [K]
    molar_mass : array_like
        Molar mass of the gas. [kg/mol] (the SI unit, as in :func:`gas.cstar_from_thermo`)

    Returns
    -------
    ndarray
        Viscosity. [Pa s]

    Raises
    ------
    ValueError
        If a molar mass exceeds 1 kg/mol (almost surely given in g/mol).
    """
    m = np.asarray(molar_mass, dtype=float)
    if np.any(m > 1.0):
        raise ValueError(f"molar mass {np.max(m):.6g} kg/mol is not a gas's; give it in kg/mol, not g/mol")
    return BARTZ_VISCOSITY_SI * np.sqrt(1e3 * m) * np.asarray(flame_temperature, dtype=float) ** 0.6


def convective_flux(pressure, wall_temperature, hydraulic_diameter, gamma, rgt0, flame_temperature,
                    recovery="stagnation", prandtl=1.0, roughness=1.0):
    """Convective heat flux from the hole gas to its wall (docs/model.md 'Hole growth', Eq. 30-32).

    Dittus-Boelter / Bartz: with the throat mass flux G = Gamma p / sqrt(R_g T0),

    .. math:: h_g = 0.023\\, \\eta_r\\, C_p\\, G^{0.8} D^{-0.2} \\mu^{0.2} \\mathrm{Pr}^{-0.6},
              \\qquad Q_c = h_g (T_{aw} - T_s)

    (from Nu = 0.023 Re^0.8 Pr^0.4 with k = mu C_p / Pr). C_p = gamma/(gamma-1) R_g with
    R_g = rgt0/T0, mu = :func:`gas_viscosity` at T0 with M = R_u T0 / rgt0. The flux is
    negative when the wall is hotter than T_aw. Q_c scales as p^0.8 D^-0.2.

    Parameters
    ----------
    pressure : array_like
        Chamber stagnation pressure p; negative values are clipped to 0. [Pa]
    wall_temperature : array_like
        Wall surface temperature T_s. [K]
    hydraulic_diameter : array_like
        Hole hydraulic diameter D (2 R_h for a circular hole), > 0. [m]
    gamma : float
        Ratio of specific heats. [-]
    rgt0 : float
        R_g T0. [J/kg]
    flame_temperature : float
        Stagnation temperature T0. [K]
    recovery : {"stagnation", "throat"}
        T_aw = T0 (default, Pr ~ 1) or the paper's T* = 2 T0/(gamma+1) (Eq. 32).
    prandtl : float
        Prandtl number. [-]
    roughness : float
        Roughness factor eta_r (Eq. 30). [-]

    Returns
    -------
    ndarray
        Q_c. [W/m2]
    """
    g = float(gamma)
    t0 = float(flame_temperature)
    rg = float(rgt0) / t0
    cp = g / (g - 1.0) * rg
    mu = gas_viscosity(t0, R_UNIVERSAL / rg)
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
    G = vandenkerckhove(g) * p / np.sqrt(rgt0)
    d = np.asarray(hydraulic_diameter, dtype=float)
    with np.errstate(divide="ignore"):
        h = 0.023 * roughness * cp * G**0.8 * d**-0.2 * mu**0.2 * prandtl**-0.6
    if recovery == "stagnation":
        t_aw = t0
    elif recovery == "throat":
        t_aw = 2.0 * t0 / (g + 1.0)
    else:
        raise ValueError(f"recovery must be 'stagnation' or 'throat', got {recovery!r}")
    return h * (t_aw - np.asarray(wall_temperature, dtype=float))


def radiative_flux(pressure, gas_temperature, wall_temperature, aluminum_fraction):
    """Radiative heat flux from the gas to the wall (Eq. 29, with T_s for the paper's T_m0).

    .. math:: Q_R = \\sigma \\left(1 - e^{-\\lambda p}\\right) (T^4 - T_s^4), \\qquad
              \\lambda = (0.001 + 4\\times10^{-4}\\,\\%\\mathrm{Al}) / 101325\\ \\mathrm{Pa^{-1}}

    (the paper's lambda is per atmosphere, "/14.69 psi"; the exponential is kept).

    Parameters
    ----------
    pressure : array_like
        Chamber pressure p; negative values are clipped to 0. [Pa]
    gas_temperature : array_like
        Gas temperature T. [K]
    wall_temperature : array_like
        Wall surface temperature T_s. [K]
    aluminum_fraction : float
        Aluminium in the propellant. [% by mass, e.g. 16 for 16 %]

    Returns
    -------
    ndarray
        Q_R. [W/m2]
    """
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
    lam = (0.001 + 4e-4 * float(aluminum_fraction)) / 101325.0
    t = np.asarray(gas_temperature, dtype=float)
    ts = np.asarray(wall_temperature, dtype=float)
    return STEFAN_BOLTZMANN * -np.expm1(-lam * p) * (t**4 - ts**4)


def _effusivity(material: Material) -> float:
    """Thermal effusivity sqrt(C rho k). [J/(m2 K s^0.5)]"""
    return float(np.sqrt(material.specific_heat * material.density * material.conductivity))


def heating_delay(flux, material: Material, profile="integral"):
    """Time for a wall under a constant flux Q to reach its melting point (Eq. 28).

    ``profile="integral"`` (the paper's thermal-layer profile, Eq. 26-28; integrating
    d[(T_s - T_m0) sqrt(t)]/dt = Q/(2 sqrt(C rho k)) at constant Q):

    .. math:: t_d = \\left[\\frac{2\\sqrt{C\\rho\\kappa}\\,(T_{mel} - T_{m0})}{Q}\\right]^2

    ``profile="exact"`` (exact half-space solution T_s - T_m0 = 2 Q sqrt(t/pi)/sqrt(k rho C)):

    .. math:: t_d = \\frac{\\pi}{4}\\left[\\frac{\\sqrt{C\\rho\\kappa}\\,(T_{mel} - T_{m0})}{Q}\\right]^2

    The ratio integral/exact is 16/pi. Q <= 0 never melts the wall: t_d = inf.

    Parameters
    ----------
    flux : array_like
        Constant heat flux into the wall Q = Q_c + Q_R. [W/m2]
    material : Material
        C [J/(kg K)], rho [kg/m3], k [W/(m K)], T_mel [K], T_m0 [K].
    profile : {"integral", "exact"}
        Temperature-profile model.

    Returns
    -------
    ndarray
        Delay t_d. [s]
    """
    q = np.asarray(flux, dtype=float)
    e = _effusivity(material)
    dT = material.melting_point - material.initial_temperature
    if profile == "integral":
        factor = 4.0
    elif profile == "exact":
        factor = np.pi / 4.0
    else:
        raise ValueError(f"profile must be 'integral' or 'exact', got {profile!r}")
    with np.errstate(divide="ignore"):
        td = factor * (e * dT / q) ** 2
    return np.where(q > 0.0, td, np.inf)


def erosion_speed(flux, material: Material):
    """Speed of the melting/burning front after the delay (Eq. 35).

    .. math:: \\dot R_h = \\frac{Q_c + Q_R}{\\rho_m [q_m + C_m (T_{mel} - T_{m0})]} + v_{fb}

    A negative flux (wall hotter than the gas) melts nothing: the heat term is clipped at 0
    and only the burning velocity v_fb remains.

    Parameters
    ----------
    flux : array_like
        Heat flux into the wall Q_c + Q_R with T_s = T_mel. [W/m2]
    material : Material
        rho_m [kg/m3], q_m [J/kg], C_m [J/(kg K)], T_mel [K], T_m0 [K], v_fb [m/s].

    Returns
    -------
    ndarray
        dR_h/dt. [m/s]
    """
    q = np.maximum(np.asarray(flux, dtype=float), 0.0)
    heat = material.density * (material.latent_heat
                               + material.specific_heat * (material.melting_point - material.initial_temperature))
    return q / heat + material.burning_velocity


def wall_heating_rate(flux, material: Material):
    """Rate of theta = (T_s - T_m0) sqrt(t), the regular form of Eq. 28 for an ODE solver.

    Eq. 28, dT_s/dt + (T_s - T_m0)/(2t) = Q/(2 sqrt(C rho k t)), is singular at t = 0; with
    theta = (T_s - T_m0) sqrt(t) it becomes

    .. math:: \\frac{d\\theta}{dt} = \\frac{Q(T_s)}{2\\sqrt{C\\rho\\kappa}}

    and T_s = T_m0 + theta / sqrt(t) (:func:`wall_temperature_from_theta`).

    Parameters
    ----------
    flux : array_like
        Heat flux into the wall Q at the current T_s. [W/m2]
    material : Material
        C [J/(kg K)], rho [kg/m3], k [W/(m K)].

    Returns
    -------
    ndarray
        dtheta/dt. [K s^-0.5]
    """
    return np.asarray(flux, dtype=float) / (2.0 * _effusivity(material))


#: Alias: dtheta/dt of the theta-form of Eq. 28.
dtheta_dt = wall_heating_rate


def wall_temperature_from_theta(theta, time_since_breach, material: Material):
    """Wall temperature T_s = T_m0 + theta / sqrt(t) from the theta-form of Eq. 28.

    Parameters
    ----------
    theta : array_like
        theta = (T_s - T_m0) sqrt(t). [K s^0.5]
    time_since_breach : array_like
        Time since the breach t, > 0. [s]
    material : Material
        T_m0 [K].

    Returns
    -------
    ndarray
        T_s. [K]
    """
    t = np.asarray(time_since_breach, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = material.initial_temperature + np.asarray(theta, dtype=float) / np.sqrt(t)
    return np.where(t > 0.0, ts, material.initial_temperature)
