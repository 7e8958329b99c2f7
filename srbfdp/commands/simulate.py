"""``srbfdp simulate``: the LDPM forward model (ODE, SDE or the self-consistent iteration) to a firing
file and its ``<stem>.truth.csv``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OptionError
from ..results import Firing
from .common import load_motor


def simulate_to_file(
    motor_path: str | Path,
    out: str | Path,
    *,
    duration: float | None = None,
    rate: float = 1000.0,
    fault: dict[str, Any] | None = None,
    pressure_noise: float = 0.0,
    thrust_noise: float = 0.0,
    process_noise: float = 0.0,
    seed: int | None = None,
    solver: str = "ode",
    force: bool = False,
):
    """``srbfdp simulate``: write a firing and ``<stem>.truth.csv`` beside it; returns the simulation."""
    import pandas as pd

    from ..io.firing import write_firing
    from ..model.ldpm import FaultSpec, simulate

    if fault is not None:  # a breach is a site and an onset; its other settings have defaults
        if fault.get("site") is None:
            raise OptionError("the fault options need a fault site", field="fault site")
        if fault.get("onset") is None:
            raise OptionError("a fault needs an onset time", field="onset")
    out = Path(out)
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise OptionError("the firing must end in .csv or .parquet", field="--out")
    truth_path = out.with_name(out.stem + ".truth.csv")
    from ..io.outputs import check_file_target, check_output_path

    for p in (out, truth_path):
        check_output_path(p, inputs=[motor_path], folder=False)
        check_file_target(p, force=force)
    for name, v in (("pressure noise", pressure_noise), ("thrust noise", thrust_noise), ("process noise", process_noise)):
        if not (0.0 <= v < 0.5):
            raise OptionError(f"must be a fraction between 0 and 0.5, got {v}", field=name)
    if not (np.isfinite(rate) and 0.0 < rate <= 2.0e6):
        raise OptionError(f"must be a positive sampling rate up to 2 MHz, got {rate}", field="sampling rate")
    if duration is not None and not (np.isfinite(duration) and 0.0 < duration <= 3600.0):
        raise OptionError(f"must be between 0 and 3600 s, got {duration}", field="duration")
    if duration is not None and duration * rate > 5.0e7:
        raise OptionError(f"{duration:g} s at {rate:g} Hz is {duration * rate:.3g} samples; keep it under 5e7",
                          field="sampling rate")
    if fault is not None:
        checks = (("onset", fault.get("onset"), 0.0, False), ("initial radius", fault.get("initial_radius"), 0.0, True),
                  ("heating delay", fault.get("delay"), 0.0, False), ("erosion rate", fault.get("erosion_rate"), 0.0, False))
        for name, v, lo, strict in checks:
            if v is None:
                continue
            if not np.isfinite(v) or v < lo or (strict and v == lo):
                raise OptionError(f"must be {'positive' if strict else 'zero or positive'}, got {v}", field=name)
        m_exp = fault.get("erosion_exponent", 0.0)
        if not (np.isfinite(m_exp) and -5.0 <= m_exp <= 5.0):
            raise OptionError(f"must be a number between -5 and 5, got {m_exp}", field="erosion exponent")
    motor = load_motor(motor_path)
    spec = None
    if fault is not None:
        site = motor.site(fault["site"])
        spec = FaultSpec(
            site=site, onset=fault["onset"], initial_radius=fault.get("initial_radius", 1e-3),
            delay=fault.get("delay"), erosion_rate=fault.get("erosion_rate"),
            erosion_exponent=fault.get("erosion_exponent", 0.0),
        )
    if solver == "ode":
        sim = simulate(motor, duration=duration, rate=rate, fault=spec, process_noise=process_noise, seed=seed)
    elif solver == "self-consistent":
        from ..model.selfconsistent import simulate_self_consistent

        if process_noise:
            raise OptionError("process noise needs the ode solver", field="process noise")
        noz = motor.nozzle
        if noz.erosion_coefficient or noz.slag_coefficient:
            # the self-consistent iteration has only the ablation law: refuse rather than drop Eq. 38
            raise OptionError(
                f"the design's throat erosion/slag coefficients ({noz.erosion_coefficient:g} m/(s Pa), "
                f"{noz.slag_coefficient:g} m Pa/s) need the ode solver", field="solver")
        sim = simulate_self_consistent(motor, duration=duration, rate=rate, fault=spec)
    else:
        raise OptionError(f"unknown solver {solver!r}; use ode or self-consistent", field="solver")
    rng = np.random.default_rng(None if seed is None else seed + 1)
    p_meas = sim.pressure + pressure_noise * float(np.max(sim.pressure)) * rng.standard_normal(sim.time.size)
    f_meas = sim.thrust + thrust_noise * float(np.max(np.abs(sim.thrust))) * rng.standard_normal(sim.time.size)
    firing = Firing(time=sim.time, pressure=p_meas, thrust=f_meas, source=str(out))
    truth = pd.DataFrame({
        "time_s": sim.time, "hole_area_m2": sim.hole_area, "throat_area_m2": sim.throat_area,
        "pressure_Pa": sim.pressure, "thrust_N": sim.thrust, "thrust_nozzle_N": sim.thrust_nozzle,
        "thrust_hole_N": sim.thrust_hole, "web_m": sim.web,
    })
    from ..io.outputs import write_file_atomically

    # the truth first: a firing on disk always has its whole truth file beside it
    write_file_atomically(truth_path, lambda tmp: truth.to_csv(tmp, index=False), force=force, command="simulate")
    write_file_atomically(out, lambda tmp: write_firing(firing, tmp, suffix=out.suffix), force=force,
                          command="simulate")
    return sim, motor, truth_path
