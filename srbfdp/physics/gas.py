"""Ideal-gas nozzle flow (docs/model.md, 'Gas flow in the hole and nozzle', Eq. 8), thrust, choked flow.

Conventions (docs/model.md): ``M`` is the *local* Mach number (not the paper's u/c0), ratios are
static over stagnation, and the Vandenkerckhove function uses (2/(gamma+1)), as in Eq. 9.
All functions take numpy arrays and broadcast; nothing loops over samples in Python.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Universal gas constant (CODATA 2018, exact). [J/(mol K)]
R_UNIVERSAL = 8.314462618


def vandenkerckhove(gamma):
    """Vandenkerckhove function Gamma(gamma) [-].

    .. math:: \\Gamma = \\sqrt{\\gamma} \\left(\\frac{2}{\\gamma+1}\\right)^{\\frac{\\gamma+1}{2(\\gamma-1)}}

    Parameters
    ----------
    gamma : array_like
        Ratio of specific heats. [-]
    """
    g = np.asarray(gamma, dtype=float)
    return np.sqrt(g) * (2.0 / (g + 1.0)) ** ((g + 1.0) / (2.0 * (g - 1.0)))


# --------------------------------------------------------------------------------------------
# characteristic velocity and R_g T0
# --------------------------------------------------------------------------------------------
def rgt0_from_cstar(cstar, gamma):
    """Product R_g T0 from the characteristic velocity (docs/model.md, symbols).

    .. math:: R_g T_0 = (c^* \\Gamma)^2

    Parameters
    ----------
    cstar : array_like
        Characteristic velocity c*. [m/s]
    gamma : array_like
        Ratio of specific heats. [-]

    Returns
    -------
    ndarray
        R_g T0. [J/kg]
    """
    return (np.asarray(cstar, dtype=float) * vandenkerckhove(gamma)) ** 2


def cstar_from_rgt0(rgt0, gamma):
    """Characteristic velocity from R_g T0: c* = sqrt(R_g T0) / Gamma (docs/model.md, symbols).

    Parameters
    ----------
    rgt0 : array_like
        Product of the gas constant and the flame temperature. [J/kg]
    gamma : array_like
        Ratio of specific heats. [-]

    Returns
    -------
    ndarray
        c*. [m/s]
    """
    return np.sqrt(np.asarray(rgt0, dtype=float)) / vandenkerckhove(gamma)


def cstar_from_thermo(gamma, flame_temperature, molar_mass):
    """Ideal characteristic velocity from thermochemistry: c* = sqrt(R_g T0)/Gamma, R_g = R_u/M.

    Parameters
    ----------
    gamma : array_like
        Ratio of specific heats. [-]
    flame_temperature : array_like
        Adiabatic flame (stagnation) temperature T0. [K]
    molar_mass : array_like
        Molar mass of the combustion products. [kg/mol] (e.g. 0.0286, not 28.6)

    Returns
    -------
    ndarray
        c*. [m/s]
    """
    rg = R_UNIVERSAL / np.asarray(molar_mass, dtype=float)
    return cstar_from_rgt0(rg * np.asarray(flame_temperature, dtype=float), gamma)


# --------------------------------------------------------------------------------------------
# isentropic relations
# --------------------------------------------------------------------------------------------
def temperature_ratio(mach, gamma):
    """Static over stagnation temperature (docs/model.md, Eq. 8 section).

    .. math:: T/T_0 = \\left(1 + \\frac{\\gamma-1}{2} M^2\\right)^{-1}

    Parameters
    ----------
    mach : array_like
        Local Mach number. [-]
    gamma : array_like
        Ratio of specific heats. [-]
    """
    m = np.asarray(mach, dtype=float)
    g = np.asarray(gamma, dtype=float)
    return 1.0 / (1.0 + 0.5 * (g - 1.0) * m * m)


def pressure_ratio(mach, gamma):
    """Static over stagnation pressure, p/p0 = (T/T0)^(gamma/(gamma-1)).

    Parameters
    ----------
    mach : array_like
        Local Mach number. [-]
    gamma : array_like
        Ratio of specific heats. [-]
    """
    g = np.asarray(gamma, dtype=float)
    return temperature_ratio(mach, g) ** (g / (g - 1.0))


def density_ratio(mach, gamma):
    """Static over stagnation density, rho/rho0 = (T/T0)^(1/(gamma-1)).

    Parameters
    ----------
    mach : array_like
        Local Mach number. [-]
    gamma : array_like
        Ratio of specific heats. [-]
    """
    g = np.asarray(gamma, dtype=float)
    return temperature_ratio(mach, g) ** (1.0 / (g - 1.0))


def area_ratio(mach, gamma):
    """Isentropic area ratio A/A* at local Mach number M (docs/model.md, Eq. 8 section).

    .. math:: \\frac{A}{A^*} = \\frac{1}{M}\\left[\\frac{2}{\\gamma+1}
              \\left(1+\\frac{\\gamma-1}{2}M^2\\right)\\right]^{\\frac{\\gamma+1}{2(\\gamma-1)}}

    Parameters
    ----------
    mach : array_like
        Local Mach number, > 0. [-]
    gamma : array_like
        Ratio of specific heats. [-]
    """
    m = np.asarray(mach, dtype=float)
    g = np.asarray(gamma, dtype=float)
    k = (g + 1.0) / (2.0 * (g - 1.0))
    return (2.0 / (g + 1.0) * (1.0 + 0.5 * (g - 1.0) * m * m)) ** k / m


def _log_area_ratio(u, g, k):
    """h = ln(A/A*) and dh/du at u = ln M, written without cancellation near M = 1.

    2/(g+1) (1 + (g-1)/2 M^2) = 1 + (g-1)/(g+1) (M^2 - 1), so h = k log1p(c expm1(2u)) - u.
    h is convex in u on both branches: d2h/du2 = 2 M^2 (1+b)/(1+b M^2)^2 > 0, b = (g-1)/2.
    """
    em1 = np.expm1(2.0 * u)  # M^2 - 1
    c = (g - 1.0) / (g + 1.0)
    h = k * np.log1p(c * em1) - u
    dh = em1 / (1.0 + 0.5 * (g - 1.0) * (em1 + 1.0))
    return h, dh


_TABLE_S_MAX = np.sqrt(np.log(1e12))  # tables cover 1 <= eps <= 1e12
_TABLE_NODES = 20001


@lru_cache(maxsize=32)
def _inverse_table(gamma: float):
    """Nodes (s, u) of u = ln M against s = sign(u) sqrt(ln A/A*), both branches, one gamma.

    u(s) is analytic through s = 0 (du/ds = sqrt((gamma+1)/2) there), so linear
    interpolation on a uniform grid is accurate to ~1e-8 and needs one Newton step.
    """
    g = float(gamma)
    k = (g + 1.0) / (2.0 * (g - 1.0))
    # u range: supersonic up to eps = 1e12 (asymptote, plus margin), subsonic down likewise
    u_hi = 0.5 * (g - 1.0) * (np.log(1e12) + k * np.log((g + 1.0) / (g - 1.0))) + 0.5
    u_lo = k * np.log(2.0 / (g + 1.0)) - np.log(1e12) - 0.5
    # grid uniform in s: invert s(u) coarsely on a dense u grid first, then refine by interp
    uu = np.concatenate((np.linspace(u_lo, 0.0, 200001)[:-1], np.linspace(0.0, u_hi, 200001)))
    h, _ = _log_area_ratio(uu, g, k)
    ss = np.sign(uu) * np.sqrt(np.maximum(h, 0.0))
    s_nodes = np.linspace(-_TABLE_S_MAX, _TABLE_S_MAX, _TABLE_NODES)
    u_nodes = np.interp(s_nodes, ss, uu)
    # polish the nodes with Newton steps in s so the table itself is exact to rounding
    for _ in range(3):
        u_nodes = _newton_s_step(u_nodes, s_nodes, g, k)
    u_nodes[_TABLE_NODES // 2] = 0.0
    return s_nodes, u_nodes


def _newton_s_step(u, s, g, k):
    """One Newton step on phi(u) = sign(u) sqrt(h(u)) = s (phi is ~linear through u = 0).

    dphi/du = h'/(2 phi), whose limit at u = 0 is sqrt(2/(g+1)).
    """
    h, dh = _log_area_ratio(u, g, k)
    phi = np.sign(u) * np.sqrt(np.maximum(h, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        dphi = np.where(phi != 0.0, dh / (2.0 * phi), np.sqrt(2.0 / (g + 1.0)))
    return u - (phi - s) / dphi


def _mach_newton_general(le, g, supersonic):
    """Fallback: safeguarded Newton on h(u) = ln eps (any gamma array, any eps > 1)."""
    k = (g + 1.0) / (2.0 * (g - 1.0))
    s = np.sqrt(0.5 * (g + 1.0) * le)
    if supersonic:
        # asymptote M >> 1: A/A* -> M^(2/(g-1)) ((g-1)/(g+1))^k < A/A*, so its root bounds M from above
        u_far = ((g - 1.0) / 2.0) * (le + k * np.log((g + 1.0) / (g - 1.0)))
        u = np.maximum(np.minimum(u_far, s), 1e-300)
    else:
        # asymptote M << 1: A/A* -> (1/M) (2/(g+1))^k, which bounds the root from below
        u_far = k * np.log(2.0 / (g + 1.0)) - le
        u = np.minimum(np.maximum(u_far, -s), -1e-300)
    out = np.empty_like(le)
    todo = np.arange(le.size)
    for _ in range(100):
        if todo.size == 0:
            break
        h, dh = _log_area_ratio(u, g, k)
        step = (h - le) / dh
        new = u - step
        new = np.where(new * u > 0.0, new, 0.5 * u)  # never cross onto the other branch
        # quadratic convergence: the error left after a relative step d is ~ d^2/2;
        # the residual floor is the rounding of h, ~ 1e-16 |u|
        done = (np.abs(step) <= 1e-9 * np.abs(new)) | (np.abs(h - le) <= 2e-15 * np.abs(u))
        out[todo[done]] = new[done]
        keep = ~done
        todo, u, g, k, le = todo[keep], new[keep], g[keep], k[keep], le[keep]
    if todo.size:
        out[todo] = u
    return out


def mach_from_area_ratio(eps, gamma, supersonic=True):
    """Mach number for an isentropic area ratio A/A* (inverse of :func:`area_ratio`).

    Method: in the variable s = +-sqrt(ln eps) (+ supersonic, - subsonic) the inverse
    u(s) = ln M is analytic through the sonic point, so for a scalar gamma a uniform table
    of u(s) (20001 nodes, 1 <= eps <= 1e12, cached per gamma) gives a start good to ~1e-8 and
    one Newton step on sign(u) sqrt(ln A/A*(u)) = s brings it to rounding. ln(A/A*) is
    evaluated with log1p/expm1 so that it has no cancellation near M = 1. Array gammas and
    eps > 1e12 use a safeguarded Newton on ln(A/A*)(ln M) = ln eps, which is convex in ln M
    on both branches and so converges from the asymptotic starts. eps == 1 returns exactly 1.
    Near eps = 1 the problem itself is ill-conditioned (M - 1 ~ sqrt(eps - 1)): a rounding
    error of 1e-16 in eps moves M by ~1e-8.

    Parameters
    ----------
    eps : array_like
        Area ratio A/A*, >= 1. [-]
    gamma : float or array_like
        Ratio of specific heats (broadcasts with eps). [-]
    supersonic : bool
        Supersonic root (the exit of a nozzle, "maximum root") or subsonic root.

    Returns
    -------
    ndarray
        Local Mach number. [-]

    Raises
    ------
    ValueError
        If any eps < 1 (no isentropic solution).
    """
    e = np.asarray(eps, dtype=float)
    shape = np.broadcast(e, np.asarray(gamma)).shape
    if np.any(e < 1.0):
        bad = e[e < 1.0]
        raise ValueError(f"area ratio A/A* must be >= 1, got {bad.min():.6g} ({bad.size} values below 1)")
    e = np.broadcast_to(e, shape).ravel()
    le = np.log(e)
    out = np.full(e.shape, np.nan)
    sign = 1.0 if supersonic else -1.0
    if np.ndim(gamma) == 0 or np.all(np.asarray(gamma) == np.asarray(gamma).ravel()[0]):
        g = float(np.asarray(gamma).ravel()[0])
        k = (g + 1.0) / (2.0 * (g - 1.0))
        s = sign * np.sqrt(le)
        inside = np.abs(s) <= _TABLE_S_MAX
        all_inside = bool(inside.all())
        s_nodes, u_nodes = _inverse_table(g)
        si = s if all_inside else s[inside]
        # uniform grid: index arithmetic instead of np.interp's binary search (5x faster)
        ds = s_nodes[1] - s_nodes[0]
        x = (si - s_nodes[0]) / ds
        i = np.minimum(x.astype(np.intp), _TABLE_NODES - 2)
        w = x - i
        u0 = u_nodes[i] * (1.0 - w) + u_nodes[i + 1] * w
        u1 = _newton_s_step(u0, si, g, k)
        if all_inside:
            out = u1
        else:
            out[inside] = u1
            far = np.flatnonzero(~inside & np.isfinite(le))
            if far.size:
                out[far] = _mach_newton_general(le[far], np.full(far.size, g), supersonic)
    else:
        gg = np.broadcast_to(np.asarray(gamma, dtype=float), shape).ravel()
        ok = np.flatnonzero(np.isfinite(le) & (le > 0.0))
        out[ok] = _mach_newton_general(le[ok], gg[ok].copy(), supersonic)
    m = np.exp(out)
    m[le == 0.0] = 1.0
    m[np.isposinf(le)] = np.inf if supersonic else 0.0
    return m.reshape(shape)


def exit_pressure_ratio(eps, gamma):
    """Exit over chamber stagnation pressure p_e/p0 of a nozzle with expansion ratio eps.

    p_e/p0 = pressure_ratio(M_e), M_e the supersonic root of A/A*(M_e) = eps (Algorithm B step 3).

    Parameters
    ----------
    eps : array_like
        Expansion ratio A_e/A*, >= 1. [-]
    gamma : array_like
        Ratio of specific heats. [-]
    """
    return pressure_ratio(mach_from_area_ratio(eps, gamma, supersonic=True), gamma)


# --------------------------------------------------------------------------------------------
# thrust and mass flow
# --------------------------------------------------------------------------------------------
def _exit_pressure_ratio_many(e, g):
    """p_e/p0 for many expansion ratios: through a 513-point table over their range when the
    array is long and gamma scalar (a throat that ablates sweeps a narrow range of eps; the
    table's linear interpolation is within 1e-8 there), else directly."""
    if e.size < 20000 or g.ndim != 0:
        return exit_pressure_ratio(e, g)
    lo, hi = float(np.min(e)), float(np.max(e))
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi > 1.5 * lo or hi == lo:
        return exit_pressure_ratio(e, g)
    grid = np.linspace(lo, hi, 513)
    return np.interp(e, grid, exit_pressure_ratio(grid, g))


def thrust_coefficient(gamma, eps, chamber_pressure, ambient_pressure=101325.0):
    """Thrust coefficient of a choked, ideally expanding nozzle (docs/model.md, thrust).

    .. math:: C_F = \\Gamma\\sqrt{\\frac{2\\gamma}{\\gamma-1}\\left(1-(p_e/p)^{(\\gamma-1)/\\gamma}\\right)}
              + \\epsilon\\,\\frac{p_e - p_a}{p}

    Vectorised in ``eps`` (it changes as the throat ablates) and in both pressures. No flow
    separation model: a strongly over-expanded nozzle gets the (negative) pressure term as is.
    Where ``chamber_pressure <= 0`` there is no flow and 0 is returned (not NaN, so that a
    thrust trace built from a measured pressure with a few non-positive samples stays finite).

    Parameters
    ----------
    gamma : float or array_like
        Ratio of specific heats. [-]
    eps : array_like
        Expansion ratio A_e/A*, >= 1 (1: sonic exit). [-]
    chamber_pressure : array_like
        Chamber stagnation pressure p. [Pa]
    ambient_pressure : array_like
        Ambient pressure p_a. [Pa]

    Returns
    -------
    ndarray
        C_F. [-]
    """
    g = np.asarray(gamma, dtype=float)
    e = np.asarray(eps, dtype=float)
    p = np.asarray(chamber_pressure, dtype=float)
    pa = np.asarray(ambient_pressure, dtype=float)
    pe_p = _exit_pressure_ratio_many(e, g)
    mom = vandenkerckhove(g) * np.sqrt(2.0 * g / (g - 1.0) * (1.0 - pe_p ** ((g - 1.0) / g)))
    with np.errstate(divide="ignore", invalid="ignore"):
        cf = mom + e * (pe_p - pa / p)
    return np.where(p > 0.0, cf, 0.0)


def thrust(chamber_pressure, throat_area, exit_area, gamma, efficiency=1.0, ambient_pressure=101325.0):
    """Thrust of a choked nozzle, F = eta C_F p A* (docs/model.md, thrust).

    ``exit_area`` None means a sonic exit (eps = 1). An exit smaller than the (ablated) throat
    is treated as eps = 1: the exit is then the throat. Where ``chamber_pressure <= 0`` the
    thrust is 0 (no flow).

    Parameters
    ----------
    chamber_pressure : array_like
        Chamber stagnation pressure p. [Pa]
    throat_area : array_like
        Throat area A*. [m2]
    exit_area : array_like or None
        Exit area A_e. [m2]
    gamma : float or array_like
        Ratio of specific heats. [-]
    efficiency : float or array_like
        Thrust efficiency eta. [-]
    ambient_pressure : float or array_like
        Ambient pressure p_a. [Pa]

    Returns
    -------
    ndarray
        Thrust. [N]
    """
    p = np.asarray(chamber_pressure, dtype=float)
    at = np.asarray(throat_area, dtype=float)
    if exit_area is None:
        eps = np.ones(np.broadcast(p, at).shape)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            eps = np.asarray(exit_area, dtype=float) / at
        eps = np.where(np.isfinite(eps), np.maximum(eps, 1.0), 1.0)
    cf = thrust_coefficient(gamma, eps, p, ambient_pressure)
    f = np.asarray(efficiency, dtype=float) * cf * p * at
    return np.where(p > 0.0, f, 0.0)


def choked_mass_flow(chamber_pressure, throat_area, cstar):
    """Choked mass flow through a throat, mdot = p A* / c*.

    Parameters
    ----------
    chamber_pressure : array_like
        Chamber stagnation pressure p. [Pa]
    throat_area : array_like
        Throat area A*. [m2]
    cstar : array_like
        Characteristic velocity c*. [m/s]

    Returns
    -------
    ndarray
        Mass flow. [kg/s]
    """
    p = np.asarray(chamber_pressure, dtype=float)
    return p * np.asarray(throat_area, dtype=float) / np.asarray(cstar, dtype=float)


def mass_flow_from_density(pressure, density, area, gamma):
    """Choked discharge in the LDPM form, mdot = Gamma A sqrt(p rho) (docs/model.md, LDPM, Eq. 9).

    Equal to p A / c* when rho = p / (R_g T0). Negative p or rho are clipped to 0.

    Parameters
    ----------
    pressure : array_like
        Chamber stagnation pressure p. [Pa]
    density : array_like
        Chamber gas density rho. [kg/m3]
    area : array_like
        Discharge (throat) area, e.g. s_et. [m2]
    gamma : float or array_like
        Ratio of specific heats. [-]

    Returns
    -------
    ndarray
        Mass flow. [kg/s]
    """
    p = np.maximum(np.asarray(pressure, dtype=float), 0.0)
    rho = np.maximum(np.asarray(density, dtype=float), 0.0)
    return vandenkerckhove(gamma) * np.asarray(area, dtype=float) * np.sqrt(p * rho)


def Gamma_of(propellant) -> float:
    """Vandenkerckhove function of a propellant's gamma, Gamma(gamma) [-] (docs/model.md, symbols)."""
    return float(vandenkerckhove(propellant.gamma))


def rgt0_of(propellant) -> float:
    """R_g T0 = (c* Gamma)^2 of a propellant [J/kg] (docs/model.md, symbols)."""
    return (propellant.cstar * Gamma_of(propellant)) ** 2
