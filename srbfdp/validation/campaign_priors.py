"""The stated priors of the validation campaign (docs/validation.md, *Priors*).

:func:`draw` turns a seeded generator and a fault family into a JSON-serialisable parameter
dict that :func:`srbfdp.validation.generator.make_firing` consumes. Every distribution is
written here once; :data:`PRIORS_TEXT` is the same list for people (printed by the campaign).
"""

from __future__ import annotations

import numpy as np

from .grain import draw_coefficients
from .growth import HOLE_LAWS

FAMILIES = ("nominal", "breach", "nozzle", "breach+nozzle")
FAMILY_WEIGHTS = (0.35, 0.35, 0.15, 0.15)
NOZZLE_ANOMALIES = ("fast", "accelerating", "step")

PRIORS_TEXT = """\
fault family         nominal 35 %, breach 35 %, nozzle anomaly 15 %, breach + nozzle anomaly 15 %
grain S_b departure  A ~ U(0.05, 0.20) max relative, g = Legendre P0..P3, c_k ~ N(0, 1/(1+k)^2), normalised max|g| = 1
grain temperature    T ~ U(-20, 50) degC, T_ref = 21 degC, sigma_p ~ N(0.002, 0.0005) /K (clipped >= 0.0005)
c*, rho_p, eta       true/design ~ N(1, 0.01), N(1, 0.003), N(1, 0.005)
erosive burning      e0 ~ U(0, 0.15) extra rate at ignition (Lenoir-Robillard, beta = 53)
port                 J0 = A_t0/A_port0 ~ U(0.08, 0.35), axial-drop factor k_ax ~ U(0.8, 1.2)
throat (no anomaly)  design ablation law x U(0.8, 1.2)
throat anomaly       fast (x U(2, 4)) | accelerating (+U(3, 10) % of r_t0 by burnout, ~t^2) | step (+U(1.5, 5) % of r_t0 at U(0.2, 0.8) of the burn, 20 ms)
hole law             accelerating | heat (delay U(0, 0.4) s) | stalled | saturating, equally likely
hole site            the design's fault sites, equally likely
onset                web fraction ~ U(0.05, 0.95); r_h0 ~ U(0.5, 1.5) mm
hole size            final area / A_t0 ~ logU(0.01, 0.5) (target; the truth table holds the real one)
sampling             f_s ~ logU(20 Hz, max_rate) (100 kHz generator limit; campaign default 5 kHz), jitter ~ U(0, 0.05)/f_s
pressure sensor      lag U(1, 5) ms, offset N(0, 0.003), drift U(-0.005, 0.005), noise logU(0.001, 0.01) of peak, 12/14/16 bit
thrust sensor        present with p = 0.8; lag U(1, 5) ms, offset N(0, 0.003), drift U(-0.005, 0.005), noise logU(0.002, 0.02)
spikes, dropouts     spikes on a channel p = 0.3 (1-5, 5-30 % of peak); dropouts p = 0.3 (1-3 gaps of 1-20 samples)
file                 SI headers 60 %, psi/lbf 25 %, ms time 25 % (independent); pre-ignition U(0, 0.3) s, tail U(0.2, 0.5) s
"""


def _sensor(rng: np.random.Generator, noise_lo: float, noise_hi: float) -> dict:
    spikes = int(rng.integers(1, 6)) if rng.random() < 0.3 else 0
    return {
        "lag": float(rng.uniform(1e-3, 5e-3)),
        "offset": float(rng.normal(0.0, 0.003)),
        "drift": float(rng.uniform(-0.005, 0.005)),
        "noise": float(np.exp(rng.uniform(np.log(noise_lo), np.log(noise_hi)))),
        "bits": int(rng.choice([12, 14, 16])),
        "n_spikes": spikes,
        "spike_size": float(rng.uniform(0.05, 0.3)),
    }


def draw(rng: np.random.Generator, motor, family: str | None = None, max_rate: float = 5000.0) -> dict:
    """One firing's parameters from the priors (family drawn from FAMILY_WEIGHTS unless given)."""
    if family is None:
        family = str(rng.choice(FAMILIES, p=FAMILY_WEIGHTS))
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; use one of {', '.join(FAMILIES)}")
    sites = [s.name for s in motor.fault_sites]
    breach = "breach" in family and bool(sites)
    nozzle = "nozzle" in family
    throat: dict = {"family": "design", "factor": float(rng.uniform(0.8, 1.2))}
    if nozzle:
        kind = str(rng.choice(NOZZLE_ANOMALIES))
        throat = {"family": kind, "factor": float(rng.uniform(2.0, 4.0)) if kind == "fast" else 1.0,
                  "acc_fraction": float(rng.uniform(0.03, 0.10)), "step_fraction": float(rng.uniform(0.015, 0.05)),
                  "t_step_fraction": float(rng.uniform(0.2, 0.8))}
    hole: dict = {"family": "none"}
    if breach:
        law = str(rng.choice(HOLE_LAWS))
        hole = {"family": law, "site": str(rng.choice(sites)),
                "onset_web_fraction": float(rng.uniform(0.05, 0.95)),
                "r0": float(rng.uniform(0.5e-3, 1.5e-3)),
                "final_fraction": float(np.exp(rng.uniform(np.log(0.01), np.log(0.5)))),
                "tau_a_fraction": float(rng.uniform(0.2, 1.0)), "delay": float(rng.uniform(0.0, 0.4)),
                "tau_1_fraction": float(rng.uniform(0.1, 0.4)), "tau_s_fraction": float(rng.uniform(0.1, 0.4)),
                "sat_speed": float(rng.uniform(1.0, 4.0))}
    ms = rng.random() < 0.25
    imperial = rng.random() < 0.25
    return {
        "family": family if (breach or "breach" not in family) else "nominal",
        "grain_amplitude": float(rng.uniform(0.05, 0.20)),
        "grain_coefficients": [float(c) for c in draw_coefficients(rng, 3)],
        "grain_temperature_C": float(rng.uniform(-20.0, 50.0)),
        "reference_temperature_C": 21.0,
        "sigma_p_per_K": float(max(rng.normal(0.002, 0.0005), 0.0005)),
        "cstar_factor": float(rng.normal(1.0, 0.01)),
        "density_factor": float(rng.normal(1.0, 0.003)),
        "eta_factor": float(rng.normal(1.0, 0.005)),
        "erosive_fraction": float(rng.uniform(0.0, 0.15)),
        "port_J0": float(rng.uniform(0.08, 0.35)),
        "k_axial": float(rng.uniform(0.8, 1.2)),
        "throat": throat,
        "hole": hole,
        "rate_Hz": float(np.exp(rng.uniform(np.log(20.0), np.log(max_rate)))),
        "jitter": float(rng.uniform(0.0, 0.05)),
        "pressure_sensor": _sensor(rng, 0.001, 0.01),
        "thrust_sensor": _sensor(rng, 0.002, 0.02) if rng.random() < 0.8 else None,
        "n_dropouts": int(rng.integers(1, 4)) if rng.random() < 0.3 else 0,
        "time_unit": "ms" if ms else "s",
        "units": "imperial" if imperial else "SI",
        "pre_ignition_s": float(rng.uniform(0.0, 0.3)),
        "tail_s": float(rng.uniform(0.2, 0.5)),
    }


def nominal_params(**changes) -> dict:
    """A clean parameter set: the design itself, no fault, no sensor effects (for property tests)."""
    p = {
        "family": "nominal", "grain_amplitude": 0.0, "grain_coefficients": [0.0],
        "grain_temperature_C": 21.0, "reference_temperature_C": 21.0, "sigma_p_per_K": 0.0,
        "cstar_factor": 1.0, "density_factor": 1.0, "eta_factor": 1.0, "erosive_fraction": 0.0,
        "port_J0": 0.3, "k_axial": 0.0, "throat": {"family": "design", "factor": 1.0},
        "hole": {"family": "none"}, "rate_Hz": 1000.0, "jitter": 0.0,
        "pressure_sensor": {}, "thrust_sensor": {}, "n_dropouts": 0, "time_unit": "s", "units": "SI",
        "pre_ignition_s": 0.0, "tail_s": 0.2,
    }
    p.update(changes)
    return p
