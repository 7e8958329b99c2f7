"""The motor design as the physics sees it: frozen dataclasses, SI, no I/O.

Readers in :mod:`srbfdp.io.design` and :mod:`srbfdp.io.ric` build a :class:`Motor` from a file;
everything downstream (simulator, Algorithm C, inference) takes a :class:`Motor`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np


#: Standard reference pressure for burn-rate and ablation laws, 1000 psi. [Pa]
P_REF_DEFAULT = 6.894757e6


@dataclass(frozen=True)
class BurnRateTab:
    """One branch of a burn-rate law, ``r_b = a_ref (p/p_ref)^n`` for ``p_min <= p < p_max``."""

    a_ref: float  # [m/s] burn rate at p_ref
    n: float  # [-] pressure exponent, 0 <= n < 1
    p_ref: float = P_REF_DEFAULT  # [Pa]
    p_min: float = 0.0  # [Pa]
    p_max: float = float("inf")  # [Pa]


@dataclass(frozen=True)
class BurnRateLaw:
    """Saint-Robert/Vieille burn-rate law, possibly piecewise in pressure (KNSB-style tabs).

    ``r_b = a_ref,i (p/p_ref,i)^n_i`` on the pressure range of tab i (docs/model.md, symbols table).
    Below the first tab's range the first tab applies, above the last the last tab applies.
    """

    tabs: tuple[BurnRateTab, ...]

    @classmethod
    def single(cls, a_ref: float, n: float, p_ref: float = P_REF_DEFAULT) -> "BurnRateLaw":
        return cls((BurnRateTab(a_ref=a_ref, n=n, p_ref=p_ref),))

    @property
    def is_single(self) -> bool:
        return len(self.tabs) == 1

    def _tab_index(self, p):
        p = np.asarray(p, dtype=float)
        if self.is_single:
            return np.zeros(p.shape, dtype=int)
        edges = np.array([t.p_min for t in self.tabs[1:]])
        return np.searchsorted(edges, p, side="right")

    def coefficients(self, p):
        """Per-sample ``(a_ref, p_ref, n)`` arrays of the tab that applies at pressure ``p`` [Pa]."""
        idx = self._tab_index(p)
        a = np.array([t.a_ref for t in self.tabs])[idx]
        pr = np.array([t.p_ref for t in self.tabs])[idx]
        n = np.array([t.n for t in self.tabs])[idx]
        return a, pr, n

    def rate(self, p):
        """Burn rate ``r_b = a_ref (p/p_ref)^n`` [m/s] at chamber pressure ``p`` [Pa] (p >= 0)."""
        p = np.maximum(np.asarray(p, dtype=float), 0.0)
        if self.is_single:
            t = self.tabs[0]
            return t.a_ref * (p / t.p_ref) ** t.n
        a, pr, n = self.coefficients(p)
        return a * (p / pr) ** n

    def exponent(self, p):
        """Local pressure exponent n at pressure ``p`` [Pa]."""
        return self.coefficients(p)[2] if not self.is_single else np.full(np.shape(p), self.tabs[0].n)

    def scaled(self, factor: float) -> "BurnRateLaw":
        """The same law with every ``a_ref`` [m/s] multiplied by ``factor`` [-] (calibration).

        ``factor == 1.0`` returns this law itself (no copy), so callers need no special case.
        """
        if factor == 1.0:
            return self
        return BurnRateLaw(tuple(replace(t, a_ref=t.a_ref * factor) for t in self.tabs))


@dataclass(frozen=True)
class Propellant:
    density: float  # rho_p [kg/m3]
    burn_rate: BurnRateLaw
    cstar: float  # c* [m/s]
    gamma: float  # [-]
    flame_temperature: float | None = None  # T0 [K], needed for heat transfer only
    aluminum_fraction: float = 0.0  # [% by mass], radiation absorption (docs/model.md, Q_R)
    name: str = ""


@dataclass(frozen=True)
class Grain:
    """The design curve S_b = f(R) and the free volume it frees (docs/model.md: V = V0 + int f dR)."""

    web: np.ndarray  # R [m], strictly increasing, starts at 0
    area: np.ndarray  # S_b [m2]
    initial_free_volume: float  # V0 [m3]
    description: str = ""

    @property
    def web_thickness(self) -> float:
        """Web at burnout [m]."""
        return float(self.web[-1])

    def burn_area(self, R):
        """S_b = f(R) [m2], linear in the table, 0 past the web (burnout)."""
        R = np.asarray(R, dtype=float)
        s = np.interp(R, self.web, self.area)
        return np.where(R > self.web[-1], 0.0, s)

    def free_volume(self, R):
        """V(R) = V0 + integral_0^R f(R') dR' [m3] (exact for the piecewise-linear table)."""
        R = np.clip(np.asarray(R, dtype=float), 0.0, self.web[-1])
        cum = np.concatenate(([0.0], np.cumsum(0.5 * (self.area[1:] + self.area[:-1]) * np.diff(self.web))))
        i = np.clip(np.searchsorted(self.web, R, side="right") - 1, 0, len(self.web) - 2)
        dR = R - self.web[i]
        slope = (self.area[i + 1] - self.area[i]) / (self.web[i + 1] - self.web[i])
        return self.initial_free_volume + cum[i] + self.area[i] * dR + 0.5 * slope * dR**2

    @property
    def propellant_volume(self) -> float:
        """Volume of propellant that burns from R = 0 to burnout [m3]."""
        return float(self.free_volume(self.web[-1]) - self.initial_free_volume)


@dataclass(frozen=True)
class Ablation:
    """Nozzle (or insulator) ablation: dr/dt = v_ref (p/p_ref)^(1-beta) (r/r0)^(-beta) (Eq. 9, 11)."""

    v_ref: float = 0.0  # [m/s]
    p_ref: float = P_REF_DEFAULT  # [Pa]
    beta: float = 0.2  # [-] Bartz exponent


@dataclass(frozen=True)
class Nozzle:
    throat_radius: float  # r_t0 [m]
    exit_radius: float  # [m]
    efficiency: float = 1.0  # eta, thrust efficiency [-]
    ablation: Ablation = field(default_factory=Ablation)
    # openMotor's nozzle (docs/model.md Eq. 37-38, physics.nozzle_losses): "efficiency" is
    # C_F,eff = eta C_F; "openmotor" adds its divergence, throat-length and skin factors
    loss_model: str = "efficiency"
    divergence_half_angle: float = 0.0  # [deg], used by loss_model "openmotor"
    throat_length: float = 0.0  # L_t [m], used by loss_model "openmotor"
    erosion_coefficient: float = 0.0  # c_e, openMotor erosionCoeff: dr_t/dt += c_e p [m/(s Pa)]
    slag_coefficient: float = 0.0  # c_s, openMotor slagCoeff: dr_t/dt -= c_s / p [m Pa/s]

    @property
    def throat_area(self) -> float:
        return float(np.pi * self.throat_radius**2)

    @property
    def exit_area(self) -> float:
        return float(np.pi * self.exit_radius**2)


@dataclass(frozen=True)
class Material:
    """Case metal or insulator properties for the heat-transfer growth laws (Eq. 28-36)."""

    density: float  # [kg/m3]
    specific_heat: float  # [J/(kg K)]
    conductivity: float  # [W/(m K)]
    melting_point: float  # T_mel [K]
    latent_heat: float = 0.0  # q_m [J/kg]
    initial_temperature: float = 293.15  # T_m0 [K]
    burning_velocity: float = 0.0  # v_fb [m/s], flame erosion of the metal
    thickness: float | None = None  # [m]


@dataclass(frozen=True)
class Case:
    metal: Material | None = None
    insulator: Material | None = None


JetDirection = Literal["forward", "aft", "radial"]


@dataclass(frozen=True)
class FaultSite:
    """A known weak spot where a breach may open (design file ``fault_sites``)."""

    name: str
    geometry: Literal["circular", "disk_edge"]
    jet_direction: JetDirection = "radial"
    disk_radius: float | None = None  # R_d [m], disk_edge only
    max_radius: float | None = None  # geometric limit of a circular hole [m]

    @property
    def axial_sign(self) -> float:
        """Sign of the hole jet's thrust on the load cell relative to the nozzle thrust.

        A forward-closure jet points forward and so pushes the motor aft: it opposes the
        nozzle thrust (-1). A side-wall jet only loads the motor sideways (0). An aft jet adds (+1).
        """
        return {"forward": -1.0, "aft": 1.0, "radial": 0.0}[self.jet_direction]

    @property
    def max_area(self) -> float:
        """Largest hole area the site allows [m2] (inf when unbounded)."""
        if self.geometry == "disk_edge" and self.disk_radius:
            return float(np.pi * self.disk_radius**2)
        if self.max_radius:
            return float(np.pi * self.max_radius**2)
        return float("inf")


@dataclass(frozen=True)
class Uncertainty:
    """One-sigma relative uncertainties of nominal parameters, used for the hole-area band."""

    a_ref: float = 0.0
    cstar: float = 0.0
    density: float = 0.0
    throat_radius: float = 0.0
    efficiency: float = 0.0
    burn_area: float = 0.0
    # shape error of the design's S_b(R) a c* product away from where it was calibrated: the
    # one-sigma relative error grows as burn_area_shape * |R - R_cal| / web (real grains regress
    # unlike their design: erosive burning, slag, the burn-rate law's range)
    burn_area_shape: float = 0.0
    # one-sigma spread of the real grain's local webs, as a fraction of the web: real grains
    # regress unevenly (erosive burning, uneven webs), so where the design's S_b(R) changes steeply
    # (the web end, fins burning out) it is uncertain by its departure from itself blurred by that
    web_spread: float = 0.1


#: Smallest one-sigma relative uncertainty of a design's burning area S_b(R) [-]: a cast grain's
#: S_b(R) is rarely known to better than a few percent. The breach evidence's shape error
#: (srbfdp.diagnose.evidence.SHAPE_FLOOR) and the calibration's level bias
#: (srbfdp.inference.calibrate.design_level_sigma) both start from it.
BURN_AREA_FLOOR = 0.05


#: Shape uncertainty given to openMotor designs: openMotor's predictions of real firings miss
#: peak pressure by 10-25 %, i.e. the product S_b a c* by (1-n) of that, about 6-16 %, and more
#: late in the burn; 0.2 per web thickness covers that at two sigma over the whole web.
RIC_BURN_AREA_SHAPE = 0.2


@dataclass(frozen=True)
class Baseline:
    """Learned correction k(R) of the nominal product S_b a c* along the web (issue: baseline)."""

    web: np.ndarray  # [m]
    correction: np.ndarray  # k(R) [-], multiplies S_b(R) a c*
    spread: np.ndarray  # one-sigma of k(R) [-]
    sources: tuple[str, ...] = ()
    # nominal ratio of the load cell's throat F/(eta C_F p) to the ablation law's along the web [-]
    thrust_correction: np.ndarray | None = None


@dataclass(frozen=True)
class Motor:
    name: str
    propellant: Propellant
    grain: Grain
    nozzle: Nozzle
    case: Case = field(default_factory=Case)
    fault_sites: tuple[FaultSite, ...] = ()
    ambient_pressure: float = 101325.0  # p_a [Pa]
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    baseline: Baseline | None = None
    source: str = ""  # where the design came from (file path), for reports

    def site(self, name: str) -> FaultSite:
        for s in self.fault_sites:
            if s.name == name:
                return s
        from .errors import OptionError

        known = ", ".join(s.name for s in self.fault_sites) or "none"
        raise OptionError(f"no fault site named {name!r} in the design (known: {known})", field="fault site")

    def with_changes(self, **changes) -> "Motor":
        return replace(self, **changes)
