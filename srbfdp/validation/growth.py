"""Nozzle-throat and case-hole laws of the validation truth, outside the analysis' families.

All rates are radii speeds [m/s], functions of the time t [s], the chamber pressure p [Pa] and
the current radius r [m]; they are integrated by :mod:`.ballistics` with the chamber state.

Throat laws (r_t, ignition radius r_t0; v_d(p, r) is the design's ablation speed of
docs/model.md, Eq. 9 throat line, v_d = v_ref (p/p_ref)^(1-beta) (r/r_t0)^(-beta)):

- ``design``       dr_t/dt = f_v v_d(p, r)                        f_v in [0.8, 1.2] (nominal)
- ``fast``         dr_t/dt = k v_d(p, r)                          k in [2, 4]
- ``accelerating`` dr_t/dt = v_d(p, r) + v_a (t/tau)^2            v_a, tau drawn (a throat insert failing)
- ``step``         dr_t/dt = v_d(p, r) + dr sigma'((t - t_s)/w)/w  a smooth step of dr in w = 20 ms
                   (sigma the logistic function: an insert piece leaving)

Hole laws (radius r_h, starting at r_h0 at the onset t_on, tau = t - t_on):

- ``accelerating`` dr_h/dt = v0 (1 + tau/tau_a)
- ``heat``         dr_h/dt = v0 (p/p_ref)^0.8 (r_h/r_h0)^(-0.2) for tau > t_d, else 0
                   (the Bartz scaling Q_c ~ p^0.8 D^-0.2 of docs/model.md, Eq. 30-32, after a delay)
- ``stalled``      dr_h/dt = v0 for tau < tau_1, 0 for tau_1 <= tau < tau_1 + tau_s, v2 after
- ``saturating``   dr_h/dt = (r_max - r_h)/tau_s

Hole area from the radius: ``circular`` s_h = pi r_h^2 capped at the site's max_radius;
``disk_edge`` the lens of docs/model.md, Eq. 18 (re-implemented here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

THROAT_LAWS = ("design", "fast", "accelerating", "step")
HOLE_LAWS = ("accelerating", "heat", "stalled", "saturating")


@dataclass(frozen=True)
class ThroatLaw:
    family: str = "design"
    r0: float = 0.01  # r_t0 [m]
    v_ref: float = 0.0  # design ablation speed at p_ref [m/s]
    p_ref: float = 6.894757e6  # [Pa]
    beta: float = 0.2  # [-]
    factor: float = 1.0  # f_v (design) or k (fast) [-]
    v_acc: float = 0.0  # v_a [m/s]
    tau: float = 1.0  # [s]
    step: float = 0.0  # dr [m]
    t_step: float = 0.0  # t_s [s]
    width: float = 0.02  # w [s]

    def rate(self, t: float, p: float, r: float) -> float:
        """dr_t/dt [m/s]."""
        pp = max(p, 0.0) / self.p_ref
        vd = self.v_ref * pp ** (1.0 - self.beta) * (r / self.r0) ** (-self.beta)
        if self.family in ("design", "fast"):
            return self.factor * vd
        if self.family == "accelerating":
            return vd + self.v_acc * (t / self.tau) ** 2
        if self.family == "step":
            z = (t - self.t_step) / self.width
            if abs(z) > 40:
                return vd
            e = math.exp(-z)
            return vd + self.step * e / (1.0 + e) ** 2 / self.width
        raise ValueError(f"unknown throat law {self.family!r}")


@dataclass(frozen=True)
class HoleLaw:
    family: str = "none"
    geometry: str = "circular"  # site geometry
    r0: float = 1e-3  # r_h0 [m]
    v0: float = 0.0  # [m/s]
    tau_a: float = 1.0  # accelerating [s]
    delay: float = 0.0  # heat: t_d [s]
    p_ref: float = 6.894757e6  # heat [Pa]
    tau_1: float = 0.5  # stalled: first growth [s]
    tau_s: float = 0.5  # stalled: stall; saturating: time constant [s]
    v2: float = 0.0  # stalled: resumed speed [m/s]
    r_max: float = 0.01  # saturating asymptote [m]
    cap: float = math.inf  # circular max_radius [m]
    disk_radius: float = 0.0  # disk_edge R_d [m]
    extra: dict = field(default_factory=dict)

    def rate(self, tau: float, p: float, r: float) -> float:
        """dr_h/dt [m/s] at time tau [s] since the onset."""
        if self.family == "none" or tau < 0:
            return 0.0
        if self.family == "accelerating":
            v = self.v0 * (1.0 + tau / self.tau_a)
        elif self.family == "heat":
            v = 0.0 if tau < self.delay else self.v0 * (max(p, 0.0) / self.p_ref) ** 0.8 * (max(r, 1e-6) / self.r0) ** (-0.2)
        elif self.family == "stalled":
            v = self.v0 if tau < self.tau_1 else (0.0 if tau < self.tau_1 + self.tau_s else self.v2)
        elif self.family == "saturating":
            v = max(self.r_max - r, 0.0) / self.tau_s
        else:
            raise ValueError(f"unknown hole law {self.family!r}")
        if r >= self.r_limit:
            return 0.0
        return v

    @property
    def r_limit(self) -> float:
        if self.geometry == "disk_edge" and self.disk_radius > 0:
            return 2.0 * self.disk_radius
        return self.cap

    def area(self, r: float) -> float:
        """Hole throat area s_h(r_h) [m2] (circular or the disk_edge lens, docs/model.md Eq. 18)."""
        r = max(r, 0.0)
        if self.geometry == "disk_edge" and self.disk_radius > 0:
            d = self.disk_radius
            x = min(r / d, 2.0)
            return d * d * (math.pi - (2.0 - x * x) * math.acos(x / 2.0) - x * math.sqrt(max(1.0 - x * x / 4.0, 0.0)))
        return math.pi * min(r, self.cap) ** 2
