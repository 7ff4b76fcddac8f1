"""Which updating parameters the measured frequencies can actually determine.

The relative sensitivity of the paired frequencies to the parameters at the optimum,
``S_ij = (p_j / f_i) ∂f_i/∂p_j``, comes from the final round's response surfaces (their
gradient in coded units times ``dx_coded/dp = 2 / (upper − lower)`` of that round's domain).
A first-order (Gauss–Newton / Fisher) propagation of an assumed relative frequency
uncertainty σ_f gives the parameter covariance ``σ_f² (SᵀS)⁻¹`` in relative units
(e.g. Friswell & Mottershead 1995, *Finite Element Model Updating in Structural Dynamics*,
§7). A parameter is called identifiable when its linearised relative standard deviation is
below :data:`IDENTIFIABLE_REL_STD`; otherwise the frequencies hardly constrain it and its
updated value is reported but should not be trusted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: relative frequency uncertainty assumed for measured modes (0.1 %, a good OMA)
FREQUENCY_REL_STD = 1e-3
#: a parameter is identifiable when σ_f maps to a relative std below this (1.5 %): its
#: linearised 95 % interval (± 2σ) then lies within ± 3 %, the tolerance of a calibrated stiffness
IDENTIFIABLE_REL_STD = 1.5e-2


@dataclass(frozen=True, eq=False)
class Identifiability:
    """sensitivity (n_pair, n_params) relative; rel_std (n_params,); identifiable (n_params,)."""

    sensitivity: np.ndarray
    rel_std: np.ndarray
    identifiable: np.ndarray
    frequency_rel_std: float = FREQUENCY_REL_STD
    threshold_rel_std: float = IDENTIFIABLE_REL_STD
    rows: np.ndarray | None = None    # all Fisher rows (frequency S, then any shape rows)


def relative_sensitivity(gradients_coded: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                         x: np.ndarray, f: np.ndarray) -> np.ndarray:
    """S_ij = (x_j / f_i) ∂f_i/∂x_j from gradients in coded units (n_pair, n_params)."""
    dcoded_dx = 2.0 / (np.asarray(upper, float) - np.asarray(lower, float))
    return gradients_coded * dcoded_dx[None, :] * np.asarray(x, float)[None, :] \
        / np.asarray(f, float)[:, None]


def linearised_rel_std(S: np.ndarray, frequency_rel_std: float = FREQUENCY_REL_STD
                       ) -> np.ndarray:
    """sqrt(diag(σ_f² (SᵀS)⁻¹)); inf for a direction the frequencies do not see."""
    fisher = S.T @ S
    eigval, eigvec = np.linalg.eigh(fisher)
    scale = max(float(eigval.max()), 1e-300)
    seen = eigval > 1e-12 * scale
    weight = eigvec**2                                  # (n_params, n_directions)
    var = weight[:, seen] @ (1.0 / eigval[seen])
    # a parameter with any share in an unseen direction is not determined
    blind = (weight[:, ~seen] > 1e-12).any(axis=1)
    return frequency_rel_std * np.sqrt(np.where(blind, np.inf, var))


def assess(surfaces, round_lower, round_upper, optimum, optimum_coded,
           frequency_rel_std: float = FREQUENCY_REL_STD,
           threshold: float = IDENTIFIABLE_REL_STD,
           shape_rows: np.ndarray | None = None) -> Identifiability:
    """Identifiability at the optimum from one round's surfaces (one per paired frequency).

    ``shape_rows`` (n_res, n_params): derivatives d r / d ln p of the weighted shape residuals
    of the objective (:class:`fe_update.updating.objective.ModalObjective`); their weights make
    them commensurate with relative frequency residuals, so they join S in the Fisher matrix.
    """
    coded = np.atleast_2d(np.asarray(optimum_coded, float))
    grads = np.vstack([s.gradient(coded)[0] for s in surfaces])
    f = np.array([float(s.predict(coded)[0]) for s in surfaces])
    S = relative_sensitivity(grads, round_lower, round_upper, optimum, f)
    rows = S if shape_rows is None else np.vstack([S, shape_rows])
    rel_std = linearised_rel_std(rows, frequency_rel_std)
    return Identifiability(S, rel_std, rel_std < threshold, frequency_rel_std, threshold, rows)
