"""The model state along a measured pressure trace (docs/model.md: Algorithm C steps 1-4; Eq. 21).

Every reader of a measured p(t) needs the same known functions of time: the burned web, the
burning area, the free volume, the nozzle throat from its ablation law, the burn rate and, for
Algorithm C, the effective throat of the mass balance. :func:`trace_state` computes them once:

    R(t)   = integral_{t_ign}^t r_b(p) dt'                          [m]    (Eq. 21; Algorithm C step 2)
    S_b(t) = f(R(t)),  V(t) = V0 + integral_0^R f dR                [m2], [m3]  (Algorithm C step 3)
    r_t^(1+beta) = r0^(1+beta) + (1+beta) v r0^beta integral (p/p_ref)^(1-beta) dt'
                                                           [m^(1+beta)]   (Eq. 21 form of Eq. 9/11)
    s_t(t) = pi r_t(t)^2                                            [m2]   (Algorithm C step 1)
    r_b(t) = a p^n (times the web calibration f_a)                  [m/s]  (Eq. 3)
    dp/dt  = Savitzky-Golay derivative of p                         [Pa/s]
    s_et   = c* rho_p S_b r_b / p                                   [m2]   (Algorithm C step 4, quasi-steady)
    s_et   = c* [(rho_p - rho) S_b r_b - V/(kappa R_g T0) dp/dt] / p        (Algorithm C step 4, dynamic)

The clipping rules, written once:

* **Burning only after ignition.** Samples before ``ignition`` burn no web and ablate no throat.
  How the integrals start is ``origin``: ``"record"`` integrates over the whole record with the
  pressure set to 0 before ignition (the trapezoid from the last sample before ignition to the
  first after it counts half of that sample's rate, as if ignition fell between them; r_t = r0
  at the first sample of the record); ``"ignition"`` starts both integrals at the first sample
  at or after ignition (R = 0 and r_t = r0 there). The two differ by half a step of burning.
* **Pressure >= 0 in the integrals.** A negative reading (a sensor offset) burns and ablates at
  rate 0. The mass balance divides by p and uses it in r_b(p): there the pressure is floored at
  :data:`PRESSURE_FLOOR` (1 Pa), on every sample (before ignition s_et is a formal value that
  Algorithm C does not read: the reconstruction is active only after the ignition transient).
* **Web clipped to the web thickness.** R is clipped at ``web_clip`` times the web thickness
  (None: not clipped, for the web calibration, which needs the raw integral). At 1.0 the
  design curve keeps its last area f(web) once the web is burned through (V is full); at
  :data:`PAST_WEB` (just past the table) S_b = 0 once R exceeds the web (burnt out) while V is
  full. ``zero_after_burnout`` sets S_b = 0 where the unclipped integral reached the web
  (R >= web), whatever the clip.

The callers' choices (each kept as it was):

==========================================  ==========  =========  ==================  ==========
caller                                      origin      web_clip   zero_after_burnout  ablation
==========================================  ==========  =========  ==================  ==========
Algorithm C (``reconstruct``)               record      PAST_WEB   no                  nozzle's
Eq. 20 terms (``pressure_terms``)           record      1.0        no                  nozzle's
``track``/``calibrate`` (``burn_terms``)    record      1.0        yes                 nozzle's
``calibrate`` ablation basis                record [1]  1.0        no                  basis law
``predict`` start state                     ignition    1.0        no                  nozzle's
web at the calibration window (analysis)    ignition    1.0        no                  nozzle's
web calibration f_a (calibration)           ignition    None       no                  nozzle's
==========================================  ==========  =========  ==================  ==========

[1] with the ignition at the first sample of the record, so the basis throat integrates the
pre-ignition pressure too (the design throat of ``burn_terms`` starts at the burn's ignition).

Pure: arrays and a :class:`~srbfdp.motor.Motor` in, a :class:`TraceState` out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..motor import Ablation, BurnRateLaw, Motor
from ..numerics.sampling import savgol_smooth, uniform_step
from ..physics import ablation as _ablation_law
from ..physics import burn
from ..physics.gas import rgt0_of

__all__ = ["TraceState", "trace_state", "PRESSURE_FLOOR", "PAST_WEB", "ORIGINS"]

#: Pressure floor of the mass balance (it divides by p). [Pa]
PRESSURE_FLOOR = 1.0
#: Web clip just past the web thickness: S_b = 0 once burnt through, V full. [-]
PAST_WEB = 1.0 + 1e-9
#: Where the web and throat integrals start (module docstring).
ORIGINS = ("record", "ignition")


@dataclass(frozen=True, eq=False)
class TraceState:
    """The model state along a measured trace (N samples), SI; see the module docstring.

    Attributes
    ----------
    time : ndarray (N,)
        t. [s]
    burning : ndarray (N,) of bool
        t >= ignition.
    web : ndarray (N,)
        R, clipped as asked. [m]
    burn_area : ndarray (N,)
        S_b = f(R). [m2]
    free_volume : ndarray (N,)
        V = V0 + integral_0^R f dR. [m3]
    throat_radius : ndarray (N,)
        r_t from the ablation law integrated with the measured p. [m]
    throat_area : ndarray (N,)
        s_t = pi r_t^2. [m2]
    burn_rate : ndarray (N,)
        r_b at max(p, 1 Pa), times ``burn_rate_scale``, on every sample. [m/s]
    burn_rate_law : BurnRateLaw
        The law the web was integrated with (the design's a_ref times ``burn_rate_scale``).
    burn_rate_scale : float
        f_a. [-]
    ignition : float
        Start of the burn. [s]
    pressure_rate : ndarray (N,) or None
        dp/dt of max(p, 1 Pa), Savitzky-Golay over ``dp_window``; when asked. [Pa/s]
    effective_throat_area : ndarray (N,) or None
        s_et of the mass balance; when a ``method`` was given. [m2]
    method : str or None
        ``"dynamic"`` or ``"quasi-steady"``.
    """

    time: np.ndarray
    burning: np.ndarray
    web: np.ndarray
    burn_area: np.ndarray
    free_volume: np.ndarray
    throat_radius: np.ndarray
    throat_area: np.ndarray
    burn_rate: np.ndarray
    burn_rate_law: BurnRateLaw
    burn_rate_scale: float
    ignition: float
    pressure_rate: np.ndarray | None = None
    effective_throat_area: np.ndarray | None = None
    method: str | None = None

    @property
    def volume_rate(self) -> np.ndarray:
        """S_b r_b [m3/s]: the gas generation of the mass balance (dV/dt = S_b r_b while burning)."""
        return self.burn_area * self.burn_rate


def trace_state(
    t, p, motor: Motor, *, ignition: float, burn_rate_scale: float = 1.0, origin: str = "record",
    web_clip: float | None = 1.0, zero_after_burnout: bool = False, ablation: Ablation | None = None,
    dp_window: float | None = None, method: str | None = None, kappa: float | None = None,
) -> TraceState:
    """The model state along a measured trace (module docstring: equations and clipping rules).

    Parameters
    ----------
    t, p : array_like
        Time [s], increasing, and absolute chamber pressure [Pa].
    motor : Motor
        The design: burn-rate law, grain S_b(R) and V0, nozzle throat and its ablation law,
        propellant c*, rho_p, gamma.
    ignition : float
        Start of the burn; no web burns and no throat ablates before it. [s]
    burn_rate_scale : float
        f_a, the factor on the design's a_ref (web calibration). [-]
    origin : str
        ``"record"`` or ``"ignition"``: where the integrals start (module docstring).
    web_clip : float or None
        R is clipped at this times the web thickness; None leaves it unclipped. [-]
    zero_after_burnout : bool
        S_b = 0 where the unclipped R reached the web thickness.
    ablation : Ablation, optional
        Throat ablation law to integrate instead of the nozzle's (a basis for its calibration).
    dp_window : float, optional
        Savitzky-Golay window of dp/dt [s]; default 7 samples when the dynamic mass balance
        needs it. dp/dt is computed when this is given or ``method="dynamic"``.
    method : str, optional
        ``"dynamic"`` or ``"quasi-steady"``: also compute s_et (Algorithm C step 4).
    kappa : float, optional
        Storage coefficient of the dynamic form, between 1 (isothermal) and gamma (adiabatic);
        default gamma, as in Eq. 20 (the LDPM's energy equation makes fast changes adiabatic). [-]

    Returns
    -------
    TraceState
    """
    if origin not in ORIGINS:
        raise ValueError(f"unknown origin {origin!r}; use one of {', '.join(ORIGINS)}")
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    pr = motor.propellant
    grain = motor.grain
    wt = grain.web_thickness
    law = pr.burn_rate.scaled(burn_rate_scale)
    abl = motor.nozzle.ablation if ablation is None else ablation
    r0 = motor.nozzle.throat_radius
    burning = t >= ignition
    if origin == "record":
        # pressure 0 before ignition, >= 0 after: the integrals run over the whole record
        p_burn = np.where(burning, np.maximum(p, 0.0), 0.0)
        burned = np.where(burning, burn.web_from_pressure(t, p_burn, law), 0.0)
        r_t = _ablation_law.radius_from_pressure(t, p_burn, r0, abl)
    else:
        # the integrals start at the first sample at or after ignition
        burned = np.zeros_like(t)
        r_t = np.full(t.shape, float(r0))
        if burning.any():
            p_burn = np.maximum(p[burning], 0.0)
            burned[burning] = burn.web_from_pressure(t[burning], p_burn, law)
            r_t[burning] = _ablation_law.radius_from_pressure(t[burning], p_burn, r0, abl)
    web = burned if web_clip is None else np.minimum(burned, wt * web_clip)
    s_b = grain.burn_area(web)
    if zero_after_burnout:
        s_b = np.where(burned >= wt, 0.0, s_b)
    vol = grain.free_volume(web)
    s_t = np.pi * r_t**2
    # the mass balance: p floored at 1 Pa, the design's rate times f_a
    pc = np.maximum(p, PRESSURE_FLOOR)
    rb = pr.burn_rate.rate(pc) * burn_rate_scale
    dpdt = None
    if dp_window is not None or method == "dynamic":
        h, _ = uniform_step(t)
        dpdt = savgol_smooth(t, pc, dp_window or 7 * h, deriv=1)
    s_et = None if method is None else _mass_balance(motor, pc, s_b, rb, vol, dpdt, method, kappa)
    return TraceState(
        time=t, burning=burning, web=web, burn_area=s_b, free_volume=vol, throat_radius=r_t, throat_area=s_t,
        burn_rate=rb, burn_rate_law=law, burn_rate_scale=burn_rate_scale, ignition=float(ignition),
        pressure_rate=dpdt, effective_throat_area=s_et, method=method,
    )


def _mass_balance(motor: Motor, p, burn_area, rb, free_volume, dpdt, method: str, kappa: float | None):
    """Effective discharge area s_et [m2] from the mass balance (Algorithm C step 4).

    quasi-steady: ``s_et = c* rho_p S_b r_b / p`` (= a rho_p c* S_b / p^(1-n), the paper);
    dynamic: ``s_et = c* [(rho_p - rho) S_b r_b - V/(kappa R_g T0) dp/dt] / p`` with
    rho = p/(R_g T0) [kg/m3], p [Pa] floored, r_b [m/s], V [m3], dp/dt [Pa/s].
    """
    pr = motor.propellant
    gen = burn_area * rb
    if method == "quasi-steady":
        return pr.cstar * pr.density * gen / p
    if method != "dynamic":
        raise ValueError(f"unknown method {method!r}")
    k = pr.gamma if kappa is None else kappa
    rho = p / rgt0_of(pr)
    return pr.cstar * ((pr.density - rho) * gen - free_volume / (k * rgt0_of(pr)) * dpdt) / p
