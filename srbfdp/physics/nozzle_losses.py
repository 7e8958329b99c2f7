"""openMotor's nozzle losses and throat laws (docs/model.md, 'openMotor nozzle', Eq. 37-39).

openMotor (the ``.ric`` designs) does not scale the ideal thrust coefficient by one efficiency
alone: it multiplies the ideal C_F by a divergence factor, a throat-length factor and a skin
factor, and its throat diameter changes during the burn by erosion and slag deposition. These
are its equations restated (units SI, angles in degrees as openMotor stores them); a design read
from a ``.ric`` carries ``loss_model="openmotor"`` and uses them, a YAML design keeps
``C_F,eff = eta C_F`` unless it sets the same fields. Pure, vectorised.
"""

from __future__ import annotations

import numpy as np

#: openMotor's skin-friction factor: a constant 0.99 (its own choice; not a design value). [-]
SKIN_FACTOR = 0.99

#: Throat aspect L_t/D_t above which openMotor's throat-length factor stops falling. [-]
THROAT_ASPECT_LIMIT = 0.45

#: Loss models of a nozzle: ``efficiency`` (C_F,eff = eta C_F) or ``openmotor`` (Eq. 37).
LOSS_MODELS = ("efficiency", "openmotor")


def divergence_factor(half_angle_deg):
    """Divergence loss lambda_d = (1 + cos a)/2 of a conical nozzle (Eq. 37a) [-].

    Parameters
    ----------
    half_angle_deg : float or array_like
        Divergent half-angle a. [deg]
    """
    return 0.5 * (1.0 + np.cos(np.radians(np.asarray(half_angle_deg, dtype=float))))


def throat_length_factor(throat_length, throat_diameter):
    """Throat-length loss lambda_t of openMotor (Eq. 37b) [-].

    .. math:: \\lambda_t = 0.99 - 0.0333\\,L_t/D_t \\;(L_t/D_t \\le 0.45), \\quad 0.95 \\text{ above}

    D_t is the current throat diameter (it changes with erosion and slag, as in openMotor).

    Parameters
    ----------
    throat_length : float
        Length of the cylindrical throat L_t. [m]
    throat_diameter : float or array_like
        Current throat diameter D_t, > 0. [m]
    """
    aspect = float(throat_length) / np.asarray(throat_diameter, dtype=float)
    return np.where(aspect > THROAT_ASPECT_LIMIT, 0.95, 0.99 - 0.0333 * aspect)


def adjusted_thrust_coefficient(cf_ideal, efficiency, half_angle_deg, throat_length, throat_diameter):
    """openMotor's adjusted thrust coefficient (Eq. 37) [-].

    .. math:: C_{F,adj} = \\lambda_d\\,\\lambda_t\\,\\eta\\,\\left(\\lambda_s C_F + (1 - \\lambda_s)\\right)

    with lambda_s = :data:`SKIN_FACTOR`. The design's ``efficiency`` eta multiplies the three
    geometric factors (openMotor combines them so; they are not alternatives).

    Parameters
    ----------
    cf_ideal : array_like
        Ideal thrust coefficient C_F (docs/model.md, thrust). [-]
    efficiency : float
        The design's efficiency eta. [-]
    half_angle_deg : float
        Divergent half-angle. [deg]
    throat_length : float
        Throat length. [m]
    throat_diameter : array_like
        Current throat diameter. [m]
    """
    cf = np.asarray(cf_ideal, dtype=float)
    lam = divergence_factor(half_angle_deg) * throat_length_factor(throat_length, throat_diameter)
    return lam * float(efficiency) * (SKIN_FACTOR * cf + (1.0 - SKIN_FACTOR))


def throat_change_rate(pressure, erosion_coefficient, slag_coefficient):
    """Rate of change of the throat radius by openMotor's erosion and slag laws (Eq. 38) [m/s].

    .. math:: \\frac{dr_t}{dt} = c_e\\,p - \\frac{c_s}{p}

    openMotor writes it for the diameter (twice this). No flow (p <= 0): no change.

    Parameters
    ----------
    pressure : float or array_like
        Chamber pressure p. [Pa]
    erosion_coefficient : float
        c_e, openMotor's ``erosionCoeff``. [m/(s Pa)]
    slag_coefficient : float
        c_s, openMotor's ``slagCoeff``. [m Pa/s]
    """
    p = np.asarray(pressure, dtype=float)
    with np.errstate(divide="ignore"):
        rate = erosion_coefficient * p - np.where(p > 0.0, slag_coefficient / np.where(p > 0.0, p, 1.0), 0.0)
    return np.where(p > 0.0, rate, 0.0)


def delivered_thrust_coefficient(nozzle, gamma, pressure, throat_area, ambient_pressure):
    """The delivered thrust coefficient C_F,eff of a design's nozzle [-]: the one definition that
    the forward model, the load-cell throat, the plausibility check and the thrust decomposition use.

    .. math:: C_{F,eff} = \\eta\\,C_F(\\epsilon) \\quad \\text{(loss model "efficiency": YAML designs)}

    .. math:: C_{F,eff} = C_{F,adj} = \\lambda_d\\,\\lambda_t\\,\\eta\\,(\\lambda_s C_F(\\epsilon) + 1 - \\lambda_s)
       \\quad \\text{(loss model "openmotor": ``.ric`` designs, Eq. 37)}

    with C_F the ideal coefficient (docs/model.md, thrust) at the expansion ratio
    eps = max(A_e / s_t, 1) of the current throat s_t, and lambda_t at the current throat
    diameter D_t = 2 sqrt(s_t / pi). The nozzle thrust is F_N = C_F,eff p s_t [N].

    Parameters
    ----------
    nozzle : srbfdp.motor.Nozzle
        ``efficiency``, ``exit_area``, ``loss_model``, ``divergence_half_angle`` [deg],
        ``throat_length`` [m], ``throat_area`` [m2] (the floor of the throat-length factor's
        diameter: a non-positive reconstructed area keeps the factor finite).
    gamma : float
        Ratio of specific heats. [-]
    pressure : array_like
        Chamber pressure p. [Pa]
    throat_area : array_like
        Current nozzle throat area s_t, > 0. [m2]
    ambient_pressure : float
        p_a. [Pa]
    """
    from .gas import thrust_coefficient

    s_t = np.asarray(throat_area, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = np.maximum(nozzle.exit_area / s_t, 1.0)
    cf = thrust_coefficient(gamma, eps, pressure, ambient_pressure)
    if nozzle.loss_model == "openmotor":
        d_t = 2.0 * np.sqrt(np.maximum(s_t, 1e-12 * nozzle.throat_area) / np.pi)
        return adjusted_thrust_coefficient(cf, nozzle.efficiency, nozzle.divergence_half_angle, nozzle.throat_length, d_t)
    return nozzle.efficiency * cf
