"""Objective of the model updating and the MAC pairing of measured with FE modes.

Objective (Friswell & Mottershead, *Finite Element Model Updating in Structural Dynamics*,
§5; the thesis' RSM updating): J(θ) = Σ_i w_i ((f_i(θ) − f̃_i) / f̃_i)² over the measured modes
paired by MAC, f̃ measured and f(θ) the response-surface prediction of the paired FE frequency.

The MAC pairs modes at every design point (which tracks mode switching across the domain) and
is reported in the real FE check at each optimum. Optionally (``[update] mac_weight``,
``comac_weight``) the shapes enter J too (:class:`ModalObjective`): the paired FE shapes are
then on response surfaces of their own, one quadratic per ordinate.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from fe_update.fe.modal import mac_matrix
from fe_update.oma.pairing import ModePairing, pair_modes


def pair_by_mac(measured_shapes: np.ndarray, fe_shapes: np.ndarray,
                mac_threshold: float = 0.8) -> ModePairing:
    """One-to-one MAC pairing (``fe_update.oma.pair_modes``, Hungarian method).

    measured_shapes (n_meas, n_sensors), fe_shapes (n_fe, n_sensors); pairs below
    ``mac_threshold`` are dropped.
    """
    return pair_modes(measured_shapes, fe_shapes, mac_threshold=mac_threshold)


def paired_indices(pairing: ModePairing) -> tuple[np.ndarray, np.ndarray]:
    """(measured indices (n_pair,), FE indices (n_pair,)) of a pairing, ascending measured."""
    pairs = sorted(pairing.pairs)
    return np.array([p[0] for p in pairs], int), np.array([p[1] for p in pairs], int)


def track_modes(measured_shapes: np.ndarray, fe_shapes: np.ndarray) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """FE mode matching each measured mode at every design point.

    measured_shapes (n_pair, n_sensors), fe_shapes (n_points, n_fe, n_sensors) ->
    (index (n_points, n_pair) into the FE modes, mac (n_points, n_pair)).
    """
    n_points = fe_shapes.shape[0]
    index = np.zeros((n_points, measured_shapes.shape[0]), int)
    macs = np.zeros_like(index, dtype=float)
    for p in range(n_points):
        mac = mac_matrix(measured_shapes, fe_shapes[p])
        rows, cols = linear_sum_assignment(-mac)
        index[p, rows] = cols
        macs[p, rows] = mac[rows, cols]
    return index, macs


class FrequencyObjective:
    """J = Σ w_i ((f_i − f̃_i)/f̃_i)² for predicted f (n_batch, n_pair) -> (n_batch,)."""

    def __init__(self, measured_hz: np.ndarray, weights: np.ndarray | None = None):
        self.measured_hz = np.asarray(measured_hz, float)
        self.weights = np.ones_like(self.measured_hz) if weights is None \
            else np.asarray(weights, float)

    def relative_errors(self, predicted_hz: np.ndarray) -> np.ndarray:
        """(f − f̃)/f̃, shape like ``predicted_hz`` (…, n_pair)."""
        return (np.asarray(predicted_hz, float) - self.measured_hz) / self.measured_hz

    def residuals(self, predicted_hz: np.ndarray) -> np.ndarray:
        """sqrt(w_i) (f_i − f̃_i)/f̃_i, (n_batch, n_pair); J is the sum of their squares."""
        return np.sqrt(self.weights) * self.relative_errors(np.atleast_2d(predicted_hz))

    def __call__(self, predicted_hz: np.ndarray) -> np.ndarray:
        r = self.relative_errors(np.atleast_2d(predicted_hz))
        return np.einsum("j,ij->i", self.weights, r * r)


def unit_shapes(shapes: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Shapes (..., n_pair, n_sensors) scaled to unit norm, signed to agree with ``reference``
    (n_pair, n_sensors): the form the shape surfaces are fitted to and compared in."""
    shapes = np.asarray(shapes, float)
    sign = np.sign(np.einsum("...ij,ij->...i", shapes, reference))
    sign = np.where(sign == 0, 1.0, sign)
    norm = np.linalg.norm(shapes, axis=-1)
    return shapes * (sign / np.where(norm > 0, norm, 1.0))[..., None]


class ModalObjective(FrequencyObjective):
    """J = Σ w_i r_f,i² + w_MAC Σ_i (1 − MAC_i) + w_COMAC Σ_j (1 − COMAC_j).

    The frequency part is :class:`FrequencyObjective`'s. The shape parts are those FEMtools
    offers (Dascotte, "Model updating for structural dynamics: past, present and future
    outlook", ISMA 2006; Allemang 2003 for MAC, Lieven & Ewins 1988 for COMAC):

    * MAC terms: the residual of mode i is (α_i φ_i − φ̃_i)/‖φ̃_i‖ with the modal scale factor
      α_i = φ_iᵀφ̃_i / φ_iᵀφ_i, whose squared norm is exactly 1 − MAC_i, so the residual vector
      is smooth where 1 − MAC is not;
    * COMAC terms: COMAC_j = (Σ_i |φ_ij φ̃_ij|)² / (Σ_i φ_ij² Σ_i φ̃_ij²) over the paired modes
      at sensor j, shapes unit-norm and MSF-scaled; residual sqrt(w (1 − COMAC_j)). A low
      COMAC marks the sensor where model and test disagree, e.g. near a soft bearing.

    Weights are relative to one squared relative frequency error; a weight
    (σ_f / σ_φ)² treats a shape ordinate scatter σ_φ (unit-norm shapes) like a relative
    frequency scatter σ_f. Predicted shapes are (n_batch, n_pair, n_sensors).
    """

    def __init__(self, measured_hz, measured_shapes, weights=None, mac_weight: float = 0.0,
                 comac_weight: float = 0.0):
        super().__init__(measured_hz, weights)
        self.measured_shapes = unit_shapes(np.asarray(measured_shapes, float),
                                           np.asarray(measured_shapes, float))
        self.mac_weight = float(mac_weight)
        self.comac_weight = float(comac_weight)

    @property
    def uses_shapes(self) -> bool:
        return self.mac_weight > 0 or self.comac_weight > 0

    def shape_residuals(self, shapes: np.ndarray) -> np.ndarray:
        """(n_batch, n_pair * n_sensors) MAC residuals and (n_batch, n_sensors) COMAC ones,
        concatenated (already weighted)."""
        phi = unit_shapes(np.asarray(shapes, float).reshape(-1, *self.measured_shapes.shape),
                          self.measured_shapes)
        ref = self.measured_shapes
        alpha = np.einsum("bij,ij->bi", phi, ref)          # unit norms: MSF = φᵀφ̃
        mac_res = alpha[..., None] * phi - ref[None]
        parts = []
        if self.mac_weight > 0:
            parts.append(np.sqrt(self.mac_weight) * mac_res.reshape(len(phi), -1))
        if self.comac_weight > 0:
            scaled = alpha[..., None] * phi
            num = np.sum(np.abs(scaled * ref[None]), axis=1) ** 2
            den = np.sum(scaled**2, axis=1) * np.sum(ref**2, axis=0)[None]
            comac = np.divide(num, den, out=np.ones_like(num), where=den > 0)
            parts.append(np.sqrt(self.comac_weight * np.clip(1.0 - comac, 0.0, None)))
        return np.concatenate(parts, axis=1) if parts else np.zeros((len(phi), 0))

    def residuals(self, predicted_hz: np.ndarray, shapes: np.ndarray | None = None
                  ) -> np.ndarray:
        r = super().residuals(predicted_hz)
        if shapes is None or not self.uses_shapes:
            return r
        return np.concatenate([r, self.shape_residuals(shapes)], axis=1)

    def __call__(self, predicted_hz: np.ndarray, shapes: np.ndarray | None = None
                 ) -> np.ndarray:
        return np.sum(self.residuals(predicted_hz, shapes) ** 2, axis=1)
