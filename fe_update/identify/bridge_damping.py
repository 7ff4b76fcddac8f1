"""Modal damping of the identification's bridge, from the measured modes (issue 11).

The VBI keeps every FE mode up to 1.5 x the record's cut-off (~60 Hz at 100 Hz), but a
model file has one damping ratio, and a real deck's damping changes from mode to mode. The
ambient test measures the damping of the first few modes (sheet ``modes`` or OMA). A
Rayleigh law ``zeta(f) = alpha / (4 pi f) + beta pi f`` (Chopra 2012, eq. 11.4.3, with
omega = 2 pi f), fitted to the measured (f, zeta) pairs, gives every kept mode the trend the
measured ones show, including the modes above the last measured one, which an ambient test
does not reach.

The fit is a non-negative least-squares of the ratios themselves, on the measured modes with
a finite ratio in (0, 0.5). Not in relative error: dividing each row by its own noisy
estimate weighs the modes measured too low the most and biases the law low (by ~10 % at the
20 % scatter of OMA damping estimates). It needs two distinct frequencies; otherwise (or when alpha = beta = 0)
there is no law and the model file's ratio stays. The ratios are clipped to
[``ZETA_MIN``, ``ZETA_MAX``]: a few noisy OMA estimates must not make a high mode undamped
or overdamped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import nnls

from fe_update.vbi.direct_fe import rayleigh_damping_ratios

#: bounds of the ratios the law gives a mode
ZETA_MIN, ZETA_MAX = 0.002, 0.15


@dataclass(frozen=True)
class DampingLaw:
    """Rayleigh damping fitted to measured modes: alpha (1/s), beta (s); n_modes measured
    modes used, spanning f_lo..f_hi Hz."""

    alpha: float
    beta: float
    n_modes: int
    f_lo: float
    f_hi: float

    def ratios(self, frequencies_hz) -> np.ndarray:
        """Damping ratios (n,) at frequencies (n,) Hz, clipped to [ZETA_MIN, ZETA_MAX]."""
        zeta = rayleigh_damping_ratios(frequencies_hz, self.alpha, self.beta)
        return np.clip(zeta, ZETA_MIN, ZETA_MAX)

    def sentence(self, frequencies_hz) -> str:
        z = 100 * self.ratios(frequencies_hz)
        return (f"Bridge damping: a Rayleigh law fitted to the damping of the {self.n_modes} "
                f"measured modes ({self.f_lo:.2f}-{self.f_hi:.2f} Hz; alpha = "
                f"{self.alpha:.4g} 1/s, beta = {self.beta:.4g} s), {z.min():.2f}-{z.max():.2f} "
                f"% over the kept modes.")


def rayleigh_fit(frequencies_hz, damping_ratios) -> DampingLaw | None:
    """The law of the module docstring from measured modes (n,), or None when they do not
    determine one."""
    f = np.asarray(frequencies_hz, float).ravel()
    z = np.asarray(damping_ratios, float).ravel()
    ok = np.isfinite(f) & np.isfinite(z) & (f > 0) & (z > 0) & (z < 0.5)
    f, z = f[ok], z[ok]
    if np.unique(np.round(f, 6)).size < 2:
        return None
    A = np.column_stack([1.0 / (4 * np.pi * f), np.pi * f])
    (alpha, beta), _ = nnls(A, z)
    if alpha == 0.0 and beta == 0.0:
        return None
    return DampingLaw(float(alpha), float(beta), int(f.size), float(f.min()), float(f.max()))


def with_damping(bridge, law: DampingLaw | None):
    """The modal bridge with the law's ratio for every mode (the bridge itself without one)."""
    if law is None:
        return bridge
    return replace(bridge, damping_ratios=law.ratios(bridge.frequencies_hz))
