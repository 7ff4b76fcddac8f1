"""Priors of the static vehicle parameters: uniform or log-uniform between declared bounds, or
a normal law (mean, std) truncated to declared bounds (e.g. an axle mass from a weighing).

Each parameter is mapped to an unbounded-ish *internal* coordinate in which the particle moves
(Liu-West kernel) act: ``log(theta)`` for a positive parameter (lower bound > 0), ``theta``
otherwise. Shapes: batch axis first, ``(n_particles, n_parameters)``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator


class ParameterPrior(BaseModel):
    """One parameter: ``name`` (a vehicle-file key, e.g. ``rear_suspension_N_m``), its bounds
    and ``scale``: ``uniform`` (flat in theta), ``log`` (flat in log theta, lower > 0) or
    ``normal`` (density of N(mean, std^2) between the bounds)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1)
    lower: float
    upper: float
    scale: Literal["uniform", "log", "normal"] = "uniform"
    mean: float | None = None
    std: float | None = Field(default=None, gt=0.0)

    @model_validator(mode="after")
    def _check(self) -> ParameterPrior:
        if not (np.isfinite(self.lower) and np.isfinite(self.upper) and self.lower < self.upper):
            raise ValueError(
                f"prior '{self.name}': lower={self.lower!r}, upper={self.upper!r}; expected "
                f"finite bounds with lower < upper")
        if self.scale == "log" and not self.lower > 0:
            raise ValueError(
                f"prior '{self.name}': scale 'log' needs lower > 0, got lower={self.lower!r}")
        if (self.scale == "normal") != (self.mean is not None and self.std is not None):
            raise ValueError(f"prior '{self.name}': mean and std go with scale 'normal' (and "
                             f"only with it)")
        return self

    @property
    def positive(self) -> bool:
        """True when the internal coordinate is log(theta)."""
        return self.lower > 0


class PriorSet(BaseModel):
    """The independent priors of all identified parameters, in a fixed order."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    parameters: tuple[ParameterPrior, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique(self) -> PriorSet:
        names = [p.name for p in self.parameters]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"priors: parameter names {dup} appear more than once")
        return self

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    @property
    def lower(self) -> np.ndarray:
        return np.array([p.lower for p in self.parameters])

    @property
    def upper(self) -> np.ndarray:
        return np.array([p.upper for p in self.parameters])

    @property
    def _log_mask(self) -> np.ndarray:
        return np.array([p.positive for p in self.parameters])

    @property
    def _normal(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(is_normal (p,), mean (p,), std (p,)); mean 0 and std 1 where not normal."""
        is_n = np.array([p.scale == "normal" for p in self.parameters])
        mean = np.array([p.mean if p.scale == "normal" else 0.0 for p in self.parameters])
        std = np.array([p.std if p.scale == "normal" else 1.0 for p in self.parameters])
        return is_n, mean, std

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``(n, n_parameters)`` values in natural units (normal ones by inversion of
        the truncated normal CDF)."""
        from scipy.stats import norm

        u = rng.random((int(n), len(self.parameters)))
        lo, hi = self.lower, self.upper
        is_log = np.array([p.scale == "log" for p in self.parameters])
        flat = lo + u * (hi - lo)
        logu = np.exp(np.log(np.where(is_log, lo, 1.0))
                      + u * (np.log(np.where(is_log, hi, 2.0)) - np.log(np.where(is_log, lo, 1.0))))
        out = np.where(is_log, logu, flat)
        is_n, mean, std = self._normal
        if np.any(is_n):
            a, b = norm.cdf((lo - mean) / std), norm.cdf((hi - mean) / std)
            gauss = mean + std * norm.ppf(a + u * (b - a))
            out = np.where(is_n, gauss, out)
        return out

    def log_density_internal(self, z: np.ndarray) -> np.ndarray:
        """Log prior density of internal coordinates z (n, p), up to a constant: ``-inf``
        outside the bounds; for a ``uniform`` or ``normal`` parameter in log coordinates the
        Jacobian ``d theta / dz = theta`` gives ``+ z``."""
        theta = self.to_natural(z)
        inside = np.all((theta >= self.lower) & (theta <= self.upper), axis=1)
        jac = np.array([p.scale != "log" and p.positive for p in self.parameters])
        out = np.sum(np.where(jac, z, 0.0), axis=1)
        is_n, mean, std = self._normal
        if np.any(is_n):
            out = out - 0.5 * np.sum(np.where(is_n, ((theta - mean) / std) ** 2, 0.0), axis=1)
        return np.where(inside, out, -np.inf)

    def to_internal(self, theta: np.ndarray) -> np.ndarray:
        """Natural ``(..., n_parameters)`` -> internal coordinates (log for positive ones)."""
        theta = np.asarray(theta, dtype=float)
        mask = self._log_mask
        return np.where(mask, np.log(np.where(mask, theta, 1.0)), theta)

    def to_natural(self, z: np.ndarray) -> np.ndarray:
        """Internal coordinates ``(..., n_parameters)`` -> natural units."""
        z = np.asarray(z, dtype=float)
        return np.where(self._log_mask, np.exp(z), z)


def relative_priors(nominal: dict[str, float], width: float,
                    scale: Literal["uniform", "log"] = "uniform") -> PriorSet:
    """Priors ``[nominal (1 - width), nominal (1 + width)]`` around nominal values.

    ``width`` is the relative half-width (0 < width < 1), e.g. 0.3 for +-30 %.
    """
    if not 0.0 < width < 1.0:
        raise ValueError(f"prior width: {width!r}; expected a fraction in (0, 1)")
    return PriorSet(parameters=tuple(
        ParameterPrior(name=k, lower=v * (1 - width), upper=v * (1 + width), scale=scale)
        for k, v in nominal.items()))
