"""Result objects returned by the pipeline. Frozen; they hold arrays (SI) and never plot or write.

The report writers in :mod:`srbfdp.report` turn them into tables, plots and ``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Firing:
    """A measured firing, converted to SI at the reader.

    ``pressure`` is absolute chamber pressure [Pa]; ``thrust`` [N] is None when not measured.
    ``flags`` marks samples the reader repaired (bridged NaN gaps, removed spikes).
    """

    time: np.ndarray  # [s], strictly increasing
    pressure: np.ndarray  # [Pa] absolute
    thrust: np.ndarray | None = None  # [N]
    source: str = ""
    columns: dict[str, str] = field(default_factory=dict)  # role -> column name in the file
    units: dict[str, str] = field(default_factory=dict)  # role -> unit as read
    units_assumed: tuple[str, ...] = ()  # roles whose header named no unit: taken as SI
    flags: np.ndarray | None = None  # bool per sample, True where the reader repaired a value
    notes: tuple[str, ...] = ()
    quality: Any = None  # srbfdp.io.quality.DataQuality: channel health found by the reader

    @property
    def n_samples(self) -> int:
        return int(self.time.size)

    @property
    def has_thrust(self) -> bool:
        return self.thrust is not None


@dataclass(frozen=True)
class Reconstruction:
    """Algorithm C output on the analysed samples (docs/model.md, Algorithm C). All SI."""

    time: np.ndarray  # [s]
    pressure: np.ndarray  # [Pa], as used (after any smoothing for the dynamic variant)
    web: np.ndarray  # R [m]
    burn_area: np.ndarray  # S_b [m2]
    free_volume: np.ndarray  # V [m3]
    nozzle_throat_area: np.ndarray  # s_t from the ablation law [m2]
    effective_throat_area: np.ndarray  # s_et from the mass balance [m2]
    hole_area: np.ndarray  # s_h = s_et - s_t [m2]
    hole_area_lo: np.ndarray  # [m2]
    hole_area_hi: np.ndarray  # [m2]
    pressure_model: np.ndarray  # nominal (no hole) pressure the model predicts [Pa]
    method: str  # "dynamic" or "quasi-steady"
    active: np.ndarray  # bool mask: between ignition and burnout, where s_h is meaningful
    model_sigma: np.ndarray | None = None  # relative one-sigma of s_et from calibration and design shape
    flow_scale: np.ndarray | float = 1.0  # the nominal s_et/s_t divided out (scalar or along the web)
    # the reading's own 95 % bound where hole_area_hi was raised to the hole a firing with no breach
    # found cannot exclude (None: hole_area_hi is the reading's) [m2]
    hole_area_read_hi: np.ndarray | None = None
    hole_area_read_lo: np.ndarray | None = None  # and its 5 % bound, where hole_area_lo was widened [m2]


@dataclass(frozen=True)
class ThrustDecomposition:
    time: np.ndarray  # [s]
    nozzle: np.ndarray  # F_N [N]
    hole: np.ndarray  # F_h, magnitude of the hole jet thrust [N]
    axial_model: np.ndarray  # F_N + sign * F_h, what the load cell should read [N]
    measured: np.ndarray | None = None  # [N]
    site: str | None = None  # the fault site whose jet direction was used


@dataclass(frozen=True)
class Breach:
    detected: bool
    onset_s: float | None
    max_hole_area_m2: float
    time_of_max_s: float | None
    site: str | None = None
    site_confidence: float | None = None  # posterior probability of the site, 0..1
    site_scores: dict[str, float] = field(default_factory=dict)
    detector: dict[str, Any] = field(default_factory=dict)  # name, threshold, statistic max ...
    probability: float | None = None  # posterior probability that a breach has begun, 0..1
    onset_interval_s: tuple[float, float] | None = None  # 5-95 % interval of the onset [s]
    # smallest final hole the firing could reveal, fraction of the throat, by onset web fraction
    detection_limit: dict[str, float] = field(default_factory=dict)
    # with no breach found: the largest hole the data cannot exclude at the end of the analysed burn
    # (95 % quantile given a breach), fraction of the throat [-]; None when a breach is reported
    hole_not_excluded: float | None = None


@dataclass(frozen=True)
class BaselineInfo:
    """The learned nominal correction k(R) an analysis read the hole against (its summary record)."""

    sources: tuple[str, ...]
    web_m: tuple[float, float]  # the web span the baseline covers [m]
    correction_range: tuple[float, float]  # min and max of k(R) [-]
    spread_max: float  # largest relative spread of k(R) [-]
    smoother: str = "cubic smoothing spline, penalty by generalised cross-validation"


@dataclass(frozen=True)
class Calibration:
    """Calibration of the nominal baseline (:mod:`srbfdp.diagnose.calibration`); the report turns it
    into the ``calibration`` block of ``summary.json``."""

    burn_rate_scale: float = 1.0  # f_a on a_ref [-]
    flow_scale: float = 1.0  # k = nominal s_et/s_t [-]
    flow_scale_sigma: float | None = None  # relative one-sigma of k
    thrust_scale: float | None = None  # k_F = nominal s_t(thrust)/s_t(law) [-]
    source: str = "none"
    window_s: tuple[float, float] | None = None  # [s]; None for sister firings (their whole burn)
    notes: tuple[str, ...] = ()
    per_firing: tuple[Calibration, ...] = ()  # each sister firing's own calibration (--calibrate-on)
    baseline: BaselineInfo | None = None  # the learned k(R), when one was used


@dataclass(frozen=True)
class AnalysisResult:
    firing: Firing
    motor_name: str
    motor_source: str
    method: str
    reconstruction: Reconstruction
    thrust: ThrustDecomposition
    breach: Breach
    fault_mode: str  # nominal | case_breach | nozzle_anomaly | case_breach+nozzle_anomaly | burn_area_anomaly | sensor_anomaly | undetermined
    fault_mode_reason: str
    ignition_s: float
    burnout_s: float
    total_impulse_Ns: float | None
    calibration: Calibration = field(default_factory=Calibration)
    notes: tuple[str, ...] = ()
    # abrupt steps of the nozzle throat the load cell showed (srbfdp.diagnose.throat_steps.ThroatStep)
    throat_steps: tuple = ()
    # the load cell's throat growth against the ablation law's (srbfdp.diagnose.throat_growth.ThroatGrowth)
    throat_growth: Any = None
    inputs: dict[str, Any] = field(default_factory=dict)  # complete at construction; never updated after
