"""The posterior of a growth model's parameters, as the fits return it (:class:`GrowthPosterior`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["GrowthPosterior"]


@dataclass(frozen=True)
class GrowthPosterior:
    """Gaussian posterior of a growth model's parameters and its scores.

    ``kind`` is ``polynomial`` or ``physical``; ``mean``/``cov`` are in the model's parameter
    space (a_m, or theta of :class:`.growth.PhysicalGrowth`).
    """

    model: Any
    kind: str
    names: tuple[str, ...]
    mean: np.ndarray
    cov: np.ndarray
    D: float
    log_likelihood: float
    log_prior: float
    log_evidence: float
    bic: float
    K: int
    prior: dict = field(default_factory=dict)
    converged: bool = True
    notes: tuple[str, ...] = ()
    map: np.ndarray | None = None  # maximum of the posterior (physical models)
    laplace_cov: np.ndarray | None = None  # -H^-1 at the maximum
    particles: np.ndarray | None = None  # importance-sampling particles (physical models)
    weights: np.ndarray | None = None  # their normalised weights
    method: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return "polynomial" if self.kind == "polynomial" else self.model.label

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n draws (n, P): resampled importance particles when there are any, else N(mean, cov)."""
        if self.particles is not None:
            idx = rng.choice(self.weights.size, size=n, replace=True, p=self.weights)
            return self.particles[idx]
        L = chol_psd(self.cov)
        return self.mean[None, :] + rng.standard_normal((n, self.mean.size)) @ L.T

    def parameters(self) -> dict[str, Any]:
        """Posterior mean and sd by name, with derived physical quantities (SI) for reports."""
        out: dict[str, Any] = {n: {"mean": float(m), "sd": float(s)} for n, m, s in zip(self.names, self.mean, self.std)}
        if self.kind == "physical":
            m = self.mean
            out["derived"] = {
                "breach_time_s": float(m[0]), "heating_delay_s": float(np.exp(m[1])),
                "erosion_start_s": float(m[0] + np.exp(m[1])), "initial_radius_m": float(np.exp(m[2])),
                "erosion_speed_m_per_s": float(np.exp(m[3])),
                "pressure_exponent": float(m[4]) if len(m) > 4 else self.model.fixed_M,
                "size_exponent": self.model.k, "site": self.model.site.name, "law": self.model.law,
            }
        return out

    def scores(self) -> dict[str, float]:
        return {"log_evidence": self.log_evidence, "bic": self.bic, "log_likelihood": self.log_likelihood,
                "n_params": int(self.mean.size), "K": self.K}


def chol_psd(cov):
    c = 0.5 * (np.asarray(cov) + np.asarray(cov).T)
    w, V = np.linalg.eigh(c)
    w = np.maximum(w, 1e-300)
    return V * np.sqrt(w)
