"""The real grain: the design's S_b(R) times a smooth random departure along the web.

    S_b,true(R) = S_b,design(R) (1 + A g(x)),   x = R / w  in [0, 1]                      [m2]
    g(x)        = sum_{k=0..K} c_k P_k(2x - 1),  normalised so that max |g| = 1 on [0, 1]  [-]
    V_true(R)   = V0 + integral_0^R S_b,true(R') dR'                                     [m3]

P_k are Legendre polynomials, c_k ~ N(0, 1) with weights falling as 1/(1+k), A in [0.05, 0.20]
(docs/validation.md, priors). The free volume is integrated here on a fine grid (trapezoid rule),
not taken from the design's own ``free_volume``. Past the web (burnout) S_b = 0 (docs/model.md,
*Burning area and free volume*).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre


@dataclass(frozen=True)
class TrueGrain:
    web: np.ndarray  # R grid [m], 0 .. w
    area: np.ndarray  # S_b,true on the grid [m2]
    volume: np.ndarray  # V_true on the grid [m3]
    design_area: np.ndarray  # S_b,design on the grid [m2]
    amplitude: float  # A, largest relative departure [-]
    coefficients: tuple[float, ...]  # c_k of g (normalised) [-]

    @property
    def web_thickness(self) -> float:
        return float(self.web[-1])

    def _at(self, values, R: float) -> float:
        # linear interpolation on the uniform grid, scalar and fast (the integrator calls it per stage)
        n, w = self._n, self._w
        x = min(max(R, 0.0), w) / w * n
        i = min(int(x), n - 1)
        f = x - i
        return float(values[i] * (1.0 - f) + values[i + 1] * f)

    def burn_area(self, R: float) -> float:
        """S_b,true(R) [m2]; 0 past the web."""
        if R >= self._w:
            return 0.0
        return self._at(self._area_list, R)

    def free_volume(self, R: float) -> float:
        """V_true(R) [m3], constant past the web."""
        return self._at(self._volume_list, R)

    def __post_init__(self):
        object.__setattr__(self, "_area_list", self.area.tolist())
        object.__setattr__(self, "_volume_list", self.volume.tolist())
        object.__setattr__(self, "_w", float(self.web[-1]))
        object.__setattr__(self, "_n", len(self.web) - 1)


def departure(x, coefficients) -> np.ndarray:
    """g(x) = sum c_k P_k(2x - 1) [-] for x in [0, 1]."""
    return legendre.legval(2.0 * np.asarray(x, float) - 1.0, np.asarray(coefficients, float))


def true_grain(motor, amplitude: float, coefficients, n_grid: int = 2001) -> TrueGrain:
    """The real grain of a design: S_b departs by at most ``amplitude`` along the web.

    ``coefficients`` are raw Legendre weights; they are rescaled so that max |g| = 1, so the
    largest relative departure is exactly ``amplitude`` (0 gives the design itself).
    """
    w = motor.grain.web_thickness
    R = np.linspace(0.0, w, n_grid)
    design = np.interp(R, motor.grain.web, motor.grain.area)
    c = np.asarray(coefficients, float)
    g = departure(R / w, c)
    gmax = float(np.max(np.abs(g))) if c.size else 0.0
    if gmax > 0:
        c = c / gmax
        g = g / gmax
    area = design * (1.0 + amplitude * g)
    vol = motor.grain.initial_free_volume + np.concatenate(([0.0], np.cumsum(0.5 * (area[1:] + area[:-1]) * np.diff(R))))
    return TrueGrain(R, area, vol, design, float(amplitude), tuple(float(x) for x in c))


def draw_coefficients(rng: np.random.Generator, order: int = 3) -> np.ndarray:
    """Raw Legendre weights c_k ~ N(0, 1/(1+k)^2), k = 0..order (smooth: low orders dominate)."""
    k = np.arange(order + 1)
    return rng.normal(0.0, 1.0, order + 1) / (1.0 + k)
