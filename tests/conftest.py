"""Shared fixtures: a small simulated firing with its design beside it, and a CLI runner.

The firing is simulated once per session (``srbfdp.commands.simulate.simulate_to_file``, the subscale
demo design at 200 Hz with 0.2 % pressure and 0.3 % thrust noise): about 2 400 rows, so an
``analyze`` of it takes about a second.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
DEMO_DESIGN = REPO / "configs" / "subscale-demo.yaml"


@dataclass(frozen=True)
class SmallFiring:
    """A simulated firing on disk: ``csv`` with ``design`` beside it (``<stem>.yaml``)."""

    csv: Path
    parquet: Path
    design: Path
    truth: Path
    frame: pd.DataFrame  # the CSV as written: time_s, pressure_Pa, thrust_N
    burnout_s: float


@pytest.fixture(scope="session")
def demo_design() -> Path:
    """The shipped subscale demo design (configs/subscale-demo.yaml)."""
    assert DEMO_DESIGN.is_file(), f"expected the demo design at {DEMO_DESIGN}"
    return DEMO_DESIGN


@pytest.fixture(scope="session")
def small_firing(tmp_path_factory, demo_design) -> SmallFiring:
    """A nominal firing of the demo motor, 200 Hz, noisy, with its design beside it.

    Treat the files as read-only; copy them (``copy_firing``) before changing them.
    """
    from srbfdp.commands.simulate import simulate_to_file

    folder = tmp_path_factory.mktemp("small_firing")
    csv = folder / "demo200.csv"
    sim, _motor, truth = simulate_to_file(
        demo_design, csv, rate=200.0, pressure_noise=0.002, thrust_noise=0.003, seed=7,
    )
    design = csv.with_suffix(".yaml")
    shutil.copyfile(demo_design, design)
    frame = pd.read_csv(csv)
    parquet = folder / "demo200.parquet"
    frame.to_parquet(parquet, index=False)
    burnout = float(sim.burnout_s) if sim.burnout_s is not None else float(frame["time_s"].iloc[-1])
    return SmallFiring(csv=csv, parquet=parquet, design=design, truth=truth, frame=frame, burnout_s=burnout)


@pytest.fixture
def copy_firing(small_firing, tmp_path):
    """Copy the small firing (and its beside-design) into this test's folder; returns the CSV path."""

    def copy(name: str = "firing.csv") -> Path:
        dst = tmp_path / name
        shutil.copyfile(small_firing.csv, dst)
        shutil.copyfile(small_firing.design, dst.with_suffix(".yaml"))
        return dst

    return copy
